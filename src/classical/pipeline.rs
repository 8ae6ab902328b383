//! The classical pipeline end to end, per feature type, training set and evaluation
//! sequence: extract features (cached per split), build the vocabulary (cached), retrieve
//! the top-k training images per query, match and verify them with RANSAC, and estimate a
//! pose with each method the suite names. Failures are recorded, never dropped.

use std::time::Instant;

use anyhow::Result;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::averaging::weighted_mean;
pub use super::config::{ClassicalConfig, Fallback, FeatureKind, PoseMethod};
use super::cv::{self, Geometry};
use super::database::{Database, database};
use super::extract::{FeatureBank, image_digest, split_features};
use super::features::{Features, Keypoint};
use super::pose_methods::{essential_pose, essential_within, pnp_pose};
use super::truth::{self, PairTruth};
use super::vocabulary::top_k;
use crate::cache::{Cache, key_of};
use crate::data::{Dataset, Frame};
use crate::geometry::{Camera, Pose, position_error, rotation_error_deg};
use crate::io::{read_postcard, write_postcard};
use crate::progress::progress_bar;

/// Milliseconds per stage for one query.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StageTimes {
    pub extract_ms: f64,
    pub assign_ms: f64,
    pub retrieve_ms: f64,
    pub match_ms: f64,
    pub ransac_ms: f64,
    /// The ground truth's verdict on the matches (data with depth images only): not part of
    /// localizing, so not part of a comparison with another pipeline's time.
    pub truth_ms: f64,
    pub pose_ms: f64,
    /// The pose step split by method, in the order of the query's estimates.
    pub method_ms: Vec<f64>,
}

/// One method's answer for a query.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    pub method: PoseMethod,
    /// None: not localized.
    pub pose: Option<Pose>,
    /// Whether the pose came from the fallback.
    pub fallback: bool,
    /// Inliers of the final model (PnP inliers, rays used, ...).
    pub support: usize,
}

/// Everything the pipeline did for one query.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QueryRecord {
    pub image: String,
    pub ground_truth: Pose,
    /// Retrieved training images (index into the training frames) with their similarity.
    pub retrieved: Vec<(usize, f64)>,
    /// Ratio-test matches per retrieved image, RANSAC's inliers, and those inliers where
    /// the image passes the two-view check (`min_inliers`; 0 where it does not): Table 3's.
    pub matches: Vec<usize>,
    pub ransac_inliers: Vec<usize>,
    pub inliers: Vec<usize>,
    /// What the ground truth says of each retrieved pair (data with depth images only).
    pub truth: Option<Vec<PairTruth>>,
    pub estimates: Vec<Estimate>,
    pub times: StageTimes,
}

/// One feature type on one training set and sequence.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ClassicalRun {
    pub feature: FeatureKind,
    pub training_set: String,
    pub sequence: String,
    pub training_images: Vec<String>,
    pub training_poses: Vec<Pose>,
    pub queries: Vec<QueryRecord>,
}

impl ClassicalRun {
    /// Fraction of queries whose top k holds a training image within `metres` and
    /// `degrees` of the query.
    pub fn retrieval_quality(&self, metres: f64, degrees: f64) -> f64 {
        let training = &self.training_poses;
        let good = self
            .queries
            .iter()
            .filter(|q| {
                q.retrieved.iter().any(|(i, _)| {
                    position_error(&q.ground_truth, &training[*i]) <= metres
                        && rotation_error_deg(&q.ground_truth, &training[*i]) <= degrees
                })
            })
            .count();
        good as f64 / self.queries.len().max(1) as f64
    }
}

/// The cache key of one [`run`]: the frames of its splits (image names under the data's root,
/// contents, poses and depth images' contents: the records name the images, and the ground
/// truth's verdicts read the depth), the feature type, the whole configuration, the seed and
/// the pipeline's source.
pub fn run_key(
    dataset: &Dataset,
    feature: FeatureKind,
    training_splits: &[String],
    sequence: &str,
    config: &ClassicalConfig,
    seed: u64,
) -> String {
    let frames: Vec<(String, String, &Pose, Option<String>)> = training_splits
        .iter()
        .map(String::as_str)
        .chain([sequence])
        .flat_map(|s| dataset.split(s))
        .map(|f| {
            let name = f.image.to_string_lossy().into_owned();
            let depth = dataset
                .depth_path(f)
                .map(|d| crate::cache::content_digest(&d));
            (name, image_digest(dataset, f), &f.pose, depth)
        })
        .collect();
    let code = crate::cache::code_digest(module_path!());
    // The query's keypoints are moved into the main camera, so results depend on its camera.
    let query_camera = Some(dataset.camera_of(sequence)).filter(|c| **c != dataset.camera);
    key_of(&(
        frames,
        training_splits,
        sequence,
        feature,
        config,
        seed,
        code,
        query_camera,
    ))
}

/// `features` with their keypoints moved from the pixels of camera `from` into those of `to`
/// (undistorted with `from`, distorted with `to`), for the geometry that assumes `to`.
fn in_camera(features: &Features, from: &Camera, to: &Camera) -> Features {
    let keypoints = features
        .keypoints
        .iter()
        .map(|k| {
            let [x, y] = from.pixel_into(to, [k.x as f64, k.y as f64]);
            Keypoint {
                x: x as f32,
                y: y as f32,
                ..*k
            }
        })
        .collect();
    Features {
        keypoints,
        descriptors: features.descriptors.clone(),
    }
}

/// [`run`] through the cache (stage `classical`, keyed by [`run_key`]): the second time, the
/// run is read back instead of localized again.
#[allow(clippy::too_many_arguments)]
pub fn run_cached(
    dataset: &Dataset,
    feature: FeatureKind,
    training_set: &str,
    training_splits: &[String],
    sequence: &str,
    config: &ClassicalConfig,
    seed: u64,
    cache: &Cache,
    quiet: bool,
) -> Result<ClassicalRun> {
    let key = run_key(dataset, feature, training_splits, sequence, config, seed);
    let (path, _) = cache.get_or_build(RUN_STAGE, &key, |out| {
        let run = run(
            dataset,
            feature,
            training_set,
            training_splits,
            sequence,
            config,
            seed,
            cache,
            quiet,
        )?;
        write_postcard(&out.join("run.bin"), &run)
    })?;
    let mut run: ClassicalRun = read_postcard(&path.join("run.bin"))?;
    // The set's name is a label, not an input: the same splits under another name are the
    // same run.
    run.training_set = training_set.to_string();
    Ok(run)
}

/// Cache stage of whole classical runs.
pub const RUN_STAGE: &str = "classical";

/// Runs one feature type on one training set (its splits) against one sequence.
#[allow(clippy::too_many_arguments)]
pub fn run(
    dataset: &Dataset,
    feature: FeatureKind,
    training_set: &str,
    training_splits: &[String],
    sequence: &str,
    config: &ClassicalConfig,
    seed: u64,
    cache: &Cache,
    quiet: bool,
) -> Result<ClassicalRun> {
    let db = database(
        dataset,
        feature,
        training_splits,
        config,
        seed,
        cache,
        quiet,
    )?;
    let (queries, _) = split_features(dataset, sequence, feature, config, cache, quiet)?;
    let label = format!("{} {training_set} {sequence}", feature.name());
    let records = localize_sequence(dataset, &db, sequence, &queries, config, &label, quiet)?;
    Ok(ClassicalRun {
        feature,
        training_set: training_set.to_string(),
        sequence: sequence.to_string(),
        training_images: db
            .frames
            .iter()
            .map(|f| f.image.to_string_lossy().into_owned())
            .collect(),
        training_poses: db.frames.iter().map(|f| f.pose).collect(),
        queries: records,
    })
}

/// Localizes every query of `sequence` (its features `queries`, in split order) against `db`,
/// on all cores, with a progress bar named `label`.
pub fn localize_sequence(
    dataset: &Dataset,
    db: &Database,
    sequence: &str,
    queries: &FeatureBank,
    config: &ClassicalConfig,
    label: &str,
    quiet: bool,
) -> Result<Vec<QueryRecord>> {
    let query_frames: Vec<&Frame> = dataset.split(sequence).collect();
    let bar = progress_bar(query_frames.len() as u64, label, quiet);
    let depths = truth::DepthCache::new(DEPTH_CACHE_BYTES);
    let records = query_frames
        .par_iter()
        .zip(queries.features.par_iter().zip(&queries.extract_ms))
        .map(|(frame, (features, extract_ms))| {
            let r = localize(dataset, db, &depths, frame, features, *extract_ms, config);
            bar.inc(1);
            r
        })
        .collect::<Result<Vec<_>>>()?;
    bar.finish_and_clear();
    Ok(records)
}

/// The decoded training depth a job keeps for its queries' ground truth: 100 of the atrium's
/// 1280 x 960 images.
const DEPTH_CACHE_BYTES: usize = 256 << 20;

fn ms_since(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

fn localize(
    dataset: &Dataset,
    db: &Database,
    depths: &truth::DepthCache,
    frame: &Frame,
    features: &Features,
    extract_ms: f64,
    config: &ClassicalConfig,
) -> Result<QueryRecord> {
    let camera = &dataset.camera;
    let query_camera = dataset.camera_of(&frame.split);
    let moved;
    let features = if query_camera != camera {
        moved = in_camera(features, query_camera, camera);
        &moved
    } else {
        features
    };
    let mut times = StageTimes {
        extract_ms,
        ..Default::default()
    };
    let t = Instant::now();
    let histogram = db.vocabulary.histogram(&features.descriptors);
    times.assign_ms = ms_since(t);
    let t = Instant::now();
    let retrieved = top_k(&histogram, &db.histograms, config.top_k);
    times.retrieve_ms = ms_since(t);

    let t = Instant::now();
    let matches: Vec<Vec<cv::Match>> = retrieved
        .iter()
        .map(|(i, _)| {
            cv::match_ratio(
                &features.descriptors,
                &db.features[*i].descriptors,
                config.ratio,
            )
        })
        .collect::<Result<_>>()?;
    times.match_ms = ms_since(t);

    // Inliers of the suite's RANSAC model per retrieved image (Table 3), and essential
    // matrices for the `essential` method.
    let t = Instant::now();
    // Per retrieved image, its matches' pixels: (training image's, query's).
    let pixels: Vec<(Vec<[f64; 2]>, Vec<[f64; 2]>)> = retrieved
        .iter()
        .zip(&matches)
        .map(|((train, _), m)| {
            m.iter()
                .map(|m| (db.features[*train].pixel(m.train), features.pixel(m.query)))
                .unzip()
        })
        .collect();
    let counted: Vec<Option<cv::TwoView>> = pixels
        .iter()
        .map(|(pt, pq)| cv::two_view(pt, pq, config.geometry, camera, &config.ransac))
        .collect::<Result<_>>()?;
    let ransac_inliers: Vec<usize> = counted
        .iter()
        .map(|v| {
            v.as_ref()
                .map_or(0, |v| v.inliers.iter().filter(|&&b| b).count())
        })
        .collect();
    // Table 3 counts an image's inliers only when it passes the two-view check that the pose
    // methods use (`min_inliers`): below it RANSAC's model fits chance matches (on the
    // atrium, 2 to 10% of the inliers of such images are right by the ground truth).
    let verified = |n: usize| n >= config.min_inliers;
    let inliers = ransac_inliers
        .iter()
        .map(|&n| if verified(n) { n } else { 0 })
        .collect();
    times.ransac_ms = ms_since(t);
    let retrieved_frames: Vec<&Frame> = retrieved.iter().map(|(i, _)| db.frames[*i]).collect();
    let masks: Vec<Option<&[bool]>> = counted
        .iter()
        .zip(&ransac_inliers)
        .map(|(v, &n)| {
            v.as_ref()
                .filter(|_| verified(n))
                .map(|v| v.inliers.as_slice())
        })
        .collect();
    let t = Instant::now();
    let truth = truth::judge(
        dataset,
        depths,
        frame,
        &retrieved_frames,
        &pixels,
        &masks,
        camera,
    )?;
    times.truth_ms = ms_since(t);

    let t = Instant::now();
    let top1 = retrieved.first().map(|(i, _)| db.frames[*i].pose);
    let mut estimates = Vec::new();
    for &method in &config.methods {
        let started = Instant::now();
        let (pose, support) = match method {
            PoseMethod::Retrieval => (top1, retrieved.len().min(1)),
            PoseMethod::RetrievalWeighted => {
                let poses: Vec<(Pose, f64)> = retrieved
                    .iter()
                    .map(|(i, s)| (db.frames[*i].pose, *s))
                    .collect();
                (weighted_mean(&poses), poses.len())
            }
            PoseMethod::Essential => {
                let essential = if config.geometry == Geometry::Essential {
                    counted.clone()
                } else {
                    essential_within(&counted, &pixels, camera, config)?
                };
                essential_pose(db, &retrieved, &pixels, &essential, camera, config)?
            }
            PoseMethod::Pnp | PoseMethod::PnpDepth => {
                let map = match method {
                    PoseMethod::Pnp => db.map.as_ref(),
                    _ => db.depth_map.as_ref(),
                };
                let map = map.expect("map built for the methods that run");
                pnp_pose(map, features, &retrieved, &matches, camera, config)?
            }
        };
        let estimate = match (pose, config.fallback) {
            (Some(pose), _) => Estimate {
                method,
                pose: Some(pose),
                fallback: false,
                support,
            },
            (None, Fallback::Retrieval) => Estimate {
                method,
                pose: top1,
                fallback: true,
                support,
            },
            (None, Fallback::None) => Estimate {
                method,
                pose: None,
                fallback: false,
                support,
            },
        };
        estimates.push(estimate);
        times.method_ms.push(ms_since(started));
    }
    times.pose_ms = ms_since(t);
    Ok(QueryRecord {
        image: frame.image.to_string_lossy().into_owned(),
        ground_truth: frame.pose,
        retrieved,
        matches: matches.iter().map(|m| m.len()).collect(),
        ransac_inliers,
        inliers,
        truth,
        estimates,
        times,
    })
}
