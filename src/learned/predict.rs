//! The learned stage's cached step after training: the image and target pairs a regressor
//! reads, and its predictions for a sequence through the cache (stage `prediction`),
//! mirroring `classical::pipeline::run_cached`. Evaluating them is `eval`'s work.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use super::checkpoint::TrainedModel;
use super::config::LearnedConfig;
use super::targets::Target;
use crate::cache::Cache;
use crate::data::Dataset;
use crate::geometry::Camera;

/// Cache stage of predictions.
pub const PREDICT_STAGE: &str = "prediction";

const FILE: &str = "prediction.json";

/// `(image, target)` pairs of `splits` for a regressor: 6-DoF poses, or the 4-DoF targets of
/// the labels file (`labels`, by image path).
pub fn pairs(
    config: &LearnedConfig,
    dataset: &Dataset,
    labels: &HashMap<PathBuf, Target>,
    splits: &[String],
) -> Result<Vec<(PathBuf, Target)>> {
    let mut out = Vec::new();
    for split in splits {
        for f in dataset.split(split) {
            let path = dataset.image_path(f);
            let target = match config.is_xyztheta() {
                true => labels
                    .get(&path)
                    .cloned()
                    .with_context(|| format!("no label for {}", path.display()))?,
                false => Target::Pose(f.pose),
            };
            out.push((path, target));
        }
    }
    Ok(out)
}

/// One query's prediction: the image (relative to the data set root), its ground truth and
/// the network's estimate.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Predicted {
    pub image: String,
    pub truth: Target,
    pub estimate: Target,
}

/// A sequence's predictions and the time per image (network and image loading).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Predictions {
    pub queries: Vec<Predicted>,
    pub ms_per_image: f64,
}

/// The query camera and the camera a model trained on `training_splits` saw, when they
/// differ (the queries of `sequence` are then reprojected into the training camera). Training
/// splits of several cameras count as taken with the data set's camera.
pub fn query_cameras<'a>(
    dataset: &'a Dataset,
    training_splits: &[String],
    sequence: &str,
) -> Option<(&'a Camera, &'a Camera)> {
    let mut cameras = training_splits.iter().map(|s| dataset.camera_of(s));
    let first = cameras.next().unwrap_or(&dataset.camera);
    let training = match cameras.all(|c| c == first) {
        true => first,
        false => &dataset.camera,
    };
    let query = dataset.camera_of(sequence);
    (query != training).then_some((query, training))
}

/// The cache key of a prediction: the training's key, the test pairs, the batch size, the
/// query and training cameras when they differ, and the code that loads models and
/// predicts.
pub fn predict_key(
    train_key: &str,
    test: &[(PathBuf, Target)],
    batch_size: usize,
    cameras: Option<(&Camera, &Camera)>,
) -> String {
    crate::cache::key_of(&(
        train_key,
        test,
        batch_size,
        crate::cache::code_digest(module_path!()),
        cameras,
    ))
}

/// Predicts the `test` pairs with the model trained in `model_dir` (whose key is
/// `train_key`) through the cache; `root` is the data set root that image names are
/// written relative to; `cameras` as [`query_cameras`] gives them.
pub fn predict_cached(
    cache: &Cache,
    train_key: &str,
    model_dir: &Path,
    test: &[(PathBuf, Target)],
    root: &Path,
    batch_size: usize,
    cameras: Option<(&Camera, &Camera)>,
) -> Result<Predictions> {
    let key = predict_key(train_key, test, batch_size, cameras);
    let (path, _) = cache.get_or_build(PREDICT_STAGE, &key, |out| {
        let model = TrainedModel::load(model_dir, None)?;
        let images: Vec<PathBuf> = test.iter().map(|(p, _)| p.clone()).collect();
        let prediction = model.predict_in(&images, batch_size, cameras)?;
        let queries = test
            .iter()
            .zip(&prediction.targets)
            .map(|((path, truth), estimate)| Predicted {
                image: path
                    .strip_prefix(root)
                    .unwrap_or(path)
                    .to_string_lossy()
                    .into_owned(),
                truth: *truth,
                estimate: *estimate,
            })
            .collect();
        let p = Predictions {
            queries,
            ms_per_image: 1e3 * (prediction.seconds_per_image + prediction.load_seconds_per_image),
        };
        std::fs::write(out.join(FILE), serde_json::to_vec(&p)?)?;
        Ok(())
    })?;
    let file = path.join(FILE);
    serde_json::from_slice(&std::fs::read(&file)?)
        .with_context(|| format!("reading a cached prediction {}", file.display()))
}
