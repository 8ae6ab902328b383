//! One description per job kind: what a job of the plan works on (resolved once from the
//! suite and the prepared data), its cache stage and key, its estimated cost and how it runs.
//! `bench plan`, the run's status, the ETA and the run itself all read the same [`Work`]s, so
//! that the plan cannot show what the run does not do.

use std::collections::HashMap;
use std::path::PathBuf;

use anyhow::{Context, Result, ensure};

use super::LearnedRun;
use super::plan::{JobKind, Plan, Status, labels};
use crate::cache::Cache;
use crate::classical::pipeline::{self, ClassicalRun, FeatureKind};
use crate::data::Dataset;
use crate::eval::QueryResult;
use crate::geometry::Camera;
use crate::learned::{self, LearnedConfig, Target, TrainingLog};
use crate::suite::Suite;

/// A job with everything it works on.
#[derive(Debug, Clone)]
pub enum Work {
    /// The suite's data, prepared before the jobs (None: imported, not cached).
    Data {
        key: Option<String>,
    },
    Classical {
        feature: FeatureKind,
        set: String,
        splits: Vec<String>,
        sequence: String,
        /// The first run of the plan on its feature type and splits, which builds the
        /// database that later runs read from the cache (for the estimate only).
        builds_database: bool,
        key: String,
    },
    /// A training with the config it runs (fine-tuned from its start's checkpoint, named by
    /// that training's key) and its image and target pairs.
    Train {
        config: Box<LearnedConfig>,
        pairs: Vec<(PathBuf, Target)>,
        /// The pixels of its images, which it decodes once (for the estimate only).
        pixels: f64,
        key: String,
    },
    /// The prediction of a sequence with the model of the training whose key is `train_key`.
    Predict {
        learned: usize,
        set: String,
        sequence: String,
        repeat: usize,
        test: Vec<(PathBuf, Target)>,
        /// The query camera and the training camera, when they differ.
        cameras: Option<(Camera, Camera)>,
        train_key: String,
        /// The network's estimated forward time per image (for the estimate only).
        seconds_per_image: f64,
        key: String,
    },
    Report,
}

/// What a finished job hands to the jobs after it.
pub enum Output {
    Done,
    Classical(Box<ClassicalRun>),
    Train { dir: PathBuf, log: TrainingLog },
    Predict(Box<LearnedRun>),
}

/// Every job's work, in plan order: the one place where a job's inputs and key are worked out.
pub fn resolve(plan: &Plan, suite: &Suite, dataset: &Dataset, cache: &Cache) -> Result<Vec<Work>> {
    let labels = labels(suite, dataset)?;
    let mut works: Vec<Work> = Vec::with_capacity(plan.jobs.len());
    let mut databases = std::collections::HashSet::new();
    for job in &plan.jobs {
        let work = match &job.kind {
            JobKind::Data => Work::Data {
                key: super::prepare::data_key(suite),
            },
            JobKind::Classical {
                feature,
                set,
                sequence,
            } => {
                let splits = suite
                    .splits_of(set, sequence)
                    .with_context(|| format!("training set {set} has no splits for {sequence}"))?;
                let config = suite.classical.as_ref().context("no [classical]")?;
                let key =
                    pipeline::run_key(dataset, *feature, &splits, sequence, config, suite.seed);
                Work::Classical {
                    feature: *feature,
                    set: set.clone(),
                    builds_database: databases.insert((*feature, splits.clone())),
                    splits,
                    sequence: sequence.clone(),
                    key,
                }
            }
            JobKind::Train {
                learned: li,
                splits,
                init,
                repeat,
                ..
            } => {
                let config = suite.learned[*li].repeat(*repeat);
                let config = match init {
                    None => config,
                    Some(i) => LearnedConfig {
                        init_from: Some(train_dir(&works[*i], cache)?.to_string_lossy().into()),
                        ..config.fine_tuned()
                    },
                };
                let pairs = learned::pairs(&config, dataset, &labels, splits)?;
                let key = learned::train_key(&config, &pairs);
                Work::Train {
                    config: Box::new(config),
                    pairs,
                    pixels: splits.iter().map(|s| split_pixels(dataset, s)).sum(),
                    key,
                }
            }
            JobKind::Predict {
                learned: li,
                set,
                sequence,
                train,
                repeat,
            } => {
                let l = &suite.learned[*li];
                let Work::Train { key: train_key, .. } = &works[*train] else {
                    anyhow::bail!("job {:?} predicts with a job that trains nothing", job.name);
                };
                let test = learned::pairs(l, dataset, &labels, std::slice::from_ref(sequence))?;
                let splits = suite.splits_of(set, sequence).unwrap_or_default();
                let cameras = learned::query_cameras(dataset, &splits, sequence)
                    .map(|(q, t)| (q.clone(), t.clone()));
                let key = learned::predict_key(
                    train_key,
                    &test,
                    l.batch_size,
                    cameras.as_ref().map(|(q, t)| (q, t)),
                );
                // A forward pass costs about a third of a training step; each query is
                // decoded, and reprojected when the cameras differ.
                let seconds_per_image = training_seconds_per_image(l) / 3.0
                    + DECODE_SECONDS_PER_PIXEL * pixels(dataset.camera_of(sequence))
                    + cameras.as_ref().map_or(0.0, |(_, training)| {
                        REPROJECT_SECONDS_PER_PIXEL * pixels(training)
                    });
                Work::Predict {
                    learned: *li,
                    set: set.clone(),
                    sequence: sequence.clone(),
                    repeat: *repeat,
                    test,
                    cameras,
                    train_key: train_key.clone(),
                    seconds_per_image,
                    key,
                }
            }
            JobKind::Report => Work::Report,
        };
        works.push(work);
    }
    Ok(works)
}

/// What of `plan` is cached already, from its resolved works. Without them (generated data
/// not yet there), only the data job's status is known.
pub fn status(plan: &Plan, works: Option<&[Work]>, cache: &Cache) -> Vec<Status> {
    match works {
        Some(works) => status_of(works, cache),
        None => {
            let mut s = vec![Status::AfterData; plan.jobs.len()];
            s[0] = Status::ToRun;
            *s.last_mut().expect("report") = Status::Always;
            s
        }
    }
}

/// Each job's status: whether its entry is in the cache.
pub fn status_of(works: &[Work], cache: &Cache) -> Vec<Status> {
    works
        .iter()
        .map(|w| match w.stage_key() {
            Some((stage, key)) if cache.contains(stage, key) => Status::Cached,
            Some(_) => Status::ToRun,
            None => Status::Always,
        })
        .collect()
}

/// Seconds to decode an image and scale it to the network's input, per pixel of its camera:
/// paid once per image by a training, before its epochs, and per query by a prediction
/// (fitted to the atrium from nothing, 2026-12-24: its fine-tunings of a few epochs took
/// about 10 ns per pixel of their images beyond their steps).
const DECODE_SECONDS_PER_PIXEL: f64 = 10e-9;

/// Seconds to reproject a query into the training camera, per pixel of that camera (one of
/// the atrium's 752 x 480 queries into 1280 x 960 took 39 ms on one core, 2026-12-24).
const REPROJECT_SECONDS_PER_PIXEL: f64 = 32e-9;

/// Seconds of a classical job's wall time per 640 x 480 pixels of a training image for its
/// database (features, vocabulary and maps; paid by the first job on a training set) and of
/// a query image (its features, matching, poses and ground-truth verdicts), on one core of
/// two, beside another job. Fitted to the atrium's six classical jobs from nothing
/// (2026-12-24, 2-core AMD EPYC with AVX-512; 852 training images at 1280 x 960, 145 medium
/// and 198 low queries at 752 x 480): ORB 63.1 s and 16.8 s, SURF 203.3 s and 33.6 s, SIFT
/// 277.0 s and 33.7 s on medium, with the database, and low.
fn classical_seconds_per_image(feature: FeatureKind) -> (f64, f64) {
    match feature {
        FeatureKind::Orb => (0.0149, 0.072),
        FeatureKind::Surf => (0.0524, 0.144),
        FeatureKind::Sift => (0.074, 0.145),
    }
}

fn pixels(camera: &Camera) -> f64 {
    (camera.width * camera.height) as f64
}

/// The pixels of a split's images.
fn split_pixels(dataset: &Dataset, split: &str) -> f64 {
    dataset.split(split).count() as f64 * pixels(dataset.camera_of(split))
}

/// A training step's estimated seconds per image: the backbone's figures at 64 x 48, the
/// width's part scaled by the network's size, both by the input's pixels.
fn training_seconds_per_image(config: &LearnedConfig) -> f64 {
    let (fixed_ms, width_ms) = config.backbone.training_ms_per_image();
    let pixels = (config.input[0] * config.input[1]) as f64 / (64.0 * 48.0);
    pixels * (fixed_ms + width_ms * (config.width / 0.25).powi(2)) / 1e3
}

/// Where the checkpoint of a training job lies in the cache.
fn train_dir(work: &Work, cache: &Cache) -> Result<PathBuf> {
    match work.stage_key() {
        Some((learned::TRAIN_STAGE, key)) => Ok(cache.entry_path(learned::TRAIN_STAGE, key)),
        _ => anyhow::bail!("a training starts from a job that trains nothing"),
    }
}

impl Work {
    /// The cache stage and key of the job's output (None: not cached).
    pub fn stage_key(&self) -> Option<(&'static str, &str)> {
        match self {
            Work::Data { key } => key.as_deref().map(|k| (super::prepare::STAGE, k)),
            Work::Classical { key, .. } => Some((pipeline::RUN_STAGE, key)),
            Work::Train { key, .. } => Some((learned::TRAIN_STAGE, key)),
            Work::Predict { key, .. } => Some((learned::PREDICT_STAGE, key)),
            Work::Report => None,
        }
    }

    /// A rough duration from nothing on a 2-core machine running two jobs, for the ETA (the
    /// run corrects it by the rates it measures): per image and feature type for classical
    /// runs, per image, epoch and network size for trainings (the backbone's own rate), and
    /// per pixel for the images a training or a prediction decodes.
    pub fn estimated_seconds(&self, dataset: &Dataset) -> f64 {
        // The classical rates are per 640 x 480 image.
        let images = |splits: &[String]| -> f64 {
            splits.iter().map(|s| split_pixels(dataset, s)).sum::<f64>() / (640.0 * 480.0)
        };
        match self {
            Work::Classical {
                feature,
                splits,
                sequence,
                builds_database,
                ..
            } => {
                let (per_training_image, per_query) = classical_seconds_per_image(*feature);
                let database = match builds_database {
                    true => images(splits) * per_training_image,
                    false => 0.0,
                };
                database + images(std::slice::from_ref(sequence)) * per_query
            }
            Work::Train {
                config,
                pairs,
                pixels,
                ..
            } => {
                pixels * DECODE_SECONDS_PER_PIXEL
                    + pairs.len() as f64 * config.epochs as f64 * training_seconds_per_image(config)
            }
            Work::Predict {
                test,
                seconds_per_image,
                ..
            } => 0.05 + test.len() as f64 * seconds_per_image,
            Work::Data { .. } | Work::Report => 1.0,
        }
    }

    /// The kind of work, for the rates the ETA learns as the run goes (a classical run of
    /// one feature type, a training of one backbone, a prediction).
    pub fn rate_class(&self) -> String {
        match self {
            Work::Classical { feature, .. } => format!("classical {}", feature.name()),
            Work::Train { config, .. } => format!("train {:?}", config.backbone),
            Work::Predict { .. } => "predict".into(),
            Work::Data { .. } | Work::Report => "other".into(),
        }
    }

    /// Runs the job through the cache; a prediction takes the checkpoint and log its
    /// training handed on (`model`, from [`model_from`]).
    pub fn run(
        &self,
        suite: &Suite,
        dataset: &Dataset,
        cache: &Cache,
        model: Option<(PathBuf, TrainingLog)>,
    ) -> Result<Output> {
        // Jobs run side by side: their own progress bars would fight over the terminal.
        let quiet = true;
        match self {
            Work::Data { .. } | Work::Report => Ok(Output::Done),
            Work::Classical {
                feature,
                set,
                splits,
                sequence,
                ..
            } => {
                let config = suite.classical.as_ref().context("no [classical]")?;
                let run = pipeline::run_cached(
                    dataset, *feature, set, splits, sequence, config, suite.seed, cache, quiet,
                )?;
                Ok(Output::Classical(Box::new(run)))
            }
            Work::Train {
                config, pairs, key, ..
            } => {
                let (_, log, _, dir) = learned::train_cached(cache, config, pairs, quiet)?;
                ensure!(
                    dir == cache.entry_path(learned::TRAIN_STAGE, key),
                    "the training was cached under {} where the plan expects key {key}",
                    dir.display()
                );
                Ok(Output::Train { dir, log })
            }
            Work::Predict {
                learned: li,
                set,
                sequence,
                repeat,
                test,
                cameras,
                train_key,
                ..
            } => {
                let (dir, log) = model.context("the training job gave no model")?;
                let l = &suite.learned[*li];
                let p = learned::predict_cached(
                    cache,
                    train_key,
                    &dir,
                    test,
                    &dataset.root,
                    l.batch_size,
                    cameras.as_ref().map(|(q, t)| (q, t)),
                )?;
                let queries = p
                    .queries
                    .into_iter()
                    .map(|q| QueryResult::new(q.image, q.truth, Some(q.estimate), false))
                    .collect();
                Ok(Output::Predict(Box::new(LearnedRun {
                    method: l.name.clone(),
                    training_set: set.clone(),
                    sequence: sequence.clone(),
                    queries,
                    log,
                    ms_per_image: p.ms_per_image,
                    repeat: *repeat,
                    seed: l.repeat(*repeat).seed,
                })))
            }
        }
    }
}

/// The checkpoint and log a prediction job's training handed on, from the outputs so far.
pub fn model_from(
    outputs: &HashMap<usize, Output>,
    train: usize,
) -> Option<(PathBuf, TrainingLog)> {
    match outputs.get(&train) {
        Some(Output::Train { dir, log }) => Some((dir.clone(), log.clone())),
        _ => None,
    }
}
