//! Learned absolute pose regression on burn 0.22 (runtime-dispatch API): backbones from the
//! three seed papers, their heads and losses, a training loop on `burn::optim`, batched
//! inference, and checkpoints in burn's file format with a JSON of the config and the
//! normalization beside them.
//!
//! Stages talk through plain types: training takes `(image path, Target)` pairs and returns a
//! [`TrainedModel`] and a [`TrainingLog`]; prediction takes image paths and returns
//! [`Target`]s (or [`Pose`]s) with the time per image.

pub mod backbone;
pub mod config;
pub mod curve;
pub mod images;
pub mod layers;
pub mod model;
mod predict;
mod train;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use burn::module::Module;
use burn::tensor::{Device, Tensor, TensorData};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

pub use backbone::BackboneKind;
pub use config::{Augment, HeadKind, LearnedConfig, LossKind};
pub use curve::LossCurve;
pub use model::Regressor;
pub use predict::{
    PREDICT_STAGE, Predicted, Predictions, pairs, predict_cached, predict_key, query_cameras,
};
pub use train::{EpochRecord, TrainOptions, TrainingLog, train};

use crate::cache::{Cache, Origin};
use crate::geometry::{Camera, Pose, canonical, reproject_image};

/// What a network regresses for one image.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Target {
    /// A 6-DoF camera-to-world pose.
    Pose(Pose),
    /// Seed 002's object position in the camera frame (metres) and yaw (degrees).
    XyzTheta { xyz: [f64; 3], theta_deg: f64 },
}

impl Target {
    pub fn position(&self) -> [f64; 3] {
        match self {
            Target::Pose(p) => [p.position.x, p.position.y, p.position.z],
            Target::XyzTheta { xyz, .. } => *xyz,
        }
    }

    /// The label of the image turned by `angle` radians in its plane about its centre (see
    /// `images::augment`): a 4-DoF object position turns with it, since that is the camera
    /// rolled about its optical axis; a 6-DoF pose stays as it is (PoseNet's practice).
    pub fn turned_in_image(&self, angle: f64) -> Target {
        match *self {
            Target::XyzTheta {
                xyz: [x, y, z],
                theta_deg,
            } if angle != 0.0 => {
                let (s, c) = angle.sin_cos();
                Target::XyzTheta {
                    xyz: [c * x - s * y, s * x + c * y, z],
                    theta_deg,
                }
            }
            _ => *self,
        }
    }

    /// The pose, if this is one.
    pub fn pose(&self) -> Option<Pose> {
        match self {
            Target::Pose(p) => Some(*p),
            _ => None,
        }
    }
}

/// Seed 002's labels (`labels.csv` beside a quadrotor data set) as targets, by image name.
pub fn quadrotor_targets(root: &Path) -> Result<Vec<(PathBuf, Target)>> {
    Ok(crate::data::labels::read_labels(root)?
        .into_iter()
        .map(|l| {
            (
                root.join(&l.image),
                Target::XyzTheta {
                    xyz: [l.x, l.y, l.z],
                    theta_deg: l.theta_deg,
                },
            )
        })
        .collect())
}

/// Angle between two yaws in degrees, in [0, 180].
pub fn theta_error_deg(a_deg: f64, b_deg: f64) -> f64 {
    let d = (a_deg - b_deg).to_radians();
    d.sin().atan2(d.cos()).abs().to_degrees()
}

/// Seed 002's loss of one (x, y, z, theta) estimate, as training computes it: the squared xyz
/// distance plus lambda times the orientation term (`|cos theta - cos theta_hat|` for the
/// cosine loss, `1 - cos(theta - theta_hat)` for the angular one). None for other losses.
pub fn xyztheta_loss(kind: LossKind, lambda: f64, gt: &Target, est: &Target) -> Option<f64> {
    let (
        Target::XyzTheta {
            xyz: a,
            theta_deg: ta,
        },
        Target::XyzTheta {
            xyz: b,
            theta_deg: tb,
        },
    ) = (gt, est)
    else {
        return None;
    };
    let squared: f64 = (0..3).map(|k| (a[k] - b[k]).powi(2)).sum();
    let (ta, tb) = (ta.to_radians(), tb.to_radians());
    let orientation = match kind {
        LossKind::Cosine => (ta.cos() - tb.cos()).abs(),
        LossKind::Angular => 1.0 - (ta - tb).cos(),
        LossKind::Static | LossKind::Learned => return None,
    };
    Some(squared + lambda * orientation)
}

/// Position error (metres) and orientation error (degrees) of an estimate.
pub fn target_errors(gt: &Target, est: &Target) -> (f64, f64) {
    match (gt, est) {
        (Target::Pose(a), Target::Pose(b)) => (
            crate::geometry::position_error(a, b),
            crate::geometry::rotation_error_deg(a, b),
        ),
        (
            Target::XyzTheta {
                xyz: a,
                theta_deg: ta,
            },
            Target::XyzTheta {
                xyz: b,
                theta_deg: tb,
            },
        ) => {
            let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            (d, theta_error_deg(*ta, *tb))
        }
        _ => (f64::INFINITY, f64::INFINITY),
    }
}

/// The normalization a model was trained with, stored beside its weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normalization {
    /// Training mean and spread of the position (or xyz) targets, per axis.
    pub pos_mean: [f64; 3],
    pub pos_std: [f64; 3],
    /// Per-channel pixel mean and spread (pixels in [0, 1]).
    pub pixel_mean: [f32; 3],
    pub pixel_std: [f32; 3],
}

/// A trained network with what is needed to use it.
#[derive(Debug, Clone)]
pub struct TrainedModel {
    pub config: LearnedConfig,
    pub norm: Normalization,
    /// The network in inference mode on the config's (non-autodiff) device.
    pub model: Regressor,
    pub device: Device,
}

/// The device for a backend name.
pub fn device_for(backend: &str) -> Result<Device> {
    match backend {
        "flex" => Ok(Device::flex()),
        #[allow(deprecated)]
        "ndarray" => Ok(Device::ndarray()),
        #[cfg(feature = "cuda")]
        "cuda" => Ok(Device::cuda(0)),
        #[cfg(feature = "wgpu")]
        "wgpu" => Ok(Device::wgpu(burn::tensor::DeviceKind::DefaultDevice)),
        #[cfg(feature = "tch")]
        #[allow(deprecated)]
        "tch" => Ok(Device::libtorch()),
        #[cfg(not(feature = "cuda"))]
        "cuda" => bail!("backend \"cuda\" needs locbench built with the cargo feature \"cuda\""),
        #[cfg(not(feature = "wgpu"))]
        "wgpu" => bail!("backend \"wgpu\" needs locbench built with the cargo feature \"wgpu\""),
        #[cfg(not(feature = "tch"))]
        "tch" => bail!("backend \"tch\" needs locbench built with the cargo feature \"tch\""),
        other => bail!("unknown backend {other:?} (flex, ndarray, tch, cuda, wgpu)"),
    }
}

/// Images `[n, 3, h, w]`, normalized, from in-memory images.
pub(crate) fn image_batch(
    images: &[&images::Chw],
    norm: &Normalization,
    device: &Device,
) -> Tensor<4> {
    let (w, h) = (images[0].w, images[0].h);
    let plane = w * h;
    let mut data = Vec::with_capacity(images.len() * 3 * plane);
    for im in images {
        for c in 0..3 {
            let (m, s) = (norm.pixel_mean[c], norm.pixel_std[c]);
            data.extend(
                im.data[c * plane..(c + 1) * plane]
                    .iter()
                    .map(|v| (v - m) / s),
            );
        }
    }
    Tensor::from_data(TensorData::new(data, [images.len(), 3, h, w]), device)
}

/// A target in the network's layout: standardized position, then quaternion (w, x, y, z) or
/// theta in radians.
pub(crate) fn target_row(t: &Target, norm: &Normalization) -> Vec<f32> {
    let p = t.position();
    let mut row: Vec<f32> = (0..3)
        .map(|i| ((p[i] - norm.pos_mean[i]) / norm.pos_std[i]) as f32)
        .collect();
    match t {
        Target::Pose(pose) => {
            let q = canonical(pose.rotation);
            row.extend([q.w as f32, q.i as f32, q.j as f32, q.k as f32]);
        }
        Target::XyzTheta { theta_deg, .. } => row.push(theta_deg.to_radians() as f32),
    }
    row
}

/// A network output row back to a target.
pub(crate) fn row_target(row: &[f32], norm: &Normalization, xyztheta: bool) -> Target {
    let p: Vec<f64> = (0..3)
        .map(|i| row[i] as f64 * norm.pos_std[i] + norm.pos_mean[i])
        .collect();
    if xyztheta {
        let t = row[3] as f64;
        Target::XyzTheta {
            xyz: [p[0], p[1], p[2]],
            theta_deg: t.sin().atan2(t.cos()).to_degrees(),
        }
    } else {
        let q = Quaternion::new(row[3] as f64, row[4] as f64, row[5] as f64, row[6] as f64);
        let q = if q.norm() > 1e-12 {
            UnitQuaternion::from_quaternion(q)
        } else {
            UnitQuaternion::identity()
        };
        Target::Pose(Pose::new(Vector3::new(p[0], p[1], p[2]), canonical(q)))
    }
}

/// Predictions for a list of images, with timings.
#[derive(Debug, Clone)]
pub struct Prediction {
    pub targets: Vec<Target>,
    /// Network time (forward pass and read-back) per image, seconds.
    pub seconds_per_image: f64,
    /// Image loading and resizing per image, seconds.
    pub load_seconds_per_image: f64,
}

impl TrainedModel {
    /// Predicts targets for images in batches of `batch_size`. With `use_prior`, each image's
    /// previous frame is the one before it in `images` (the first sees itself).
    pub fn predict(&self, images: &[PathBuf], batch_size: usize) -> Result<Prediction> {
        self.predict_in(images, batch_size, None)
    }

    /// [`TrainedModel::predict`] for images taken with camera `from` by a model trained on
    /// images of camera `to` (`cameras` = Some((from, to))): each image is first reprojected
    /// into `to`, so that the network sees the field of view and the lens it learned.
    pub fn predict_in(
        &self,
        images: &[PathBuf],
        batch_size: usize,
        cameras: Option<(&Camera, &Camera)>,
    ) -> Result<Prediction> {
        let t0 = Instant::now();
        let loaded = match cameras {
            None => {
                let paths: Vec<&Path> = images.iter().map(|p| p.as_path()).collect();
                images::load_all(&paths, self.config.input)?
            }
            Some((from, to)) => {
                use rayon::prelude::*;
                images
                    .par_iter()
                    .map(|path| -> Result<images::Chw> {
                        let img = image::open(path)
                            .with_context(|| format!("reading {}", path.display()))?
                            .to_rgb8();
                        if img.dimensions() != (from.width, from.height) {
                            bail!(
                                "{} is {} x {} px, but its camera is {} x {} px",
                                path.display(),
                                img.width(),
                                img.height(),
                                from.width,
                                from.height
                            );
                        }
                        let img = reproject_image(&img, from, to);
                        Ok(images::from_rgb(img, self.config.input))
                    })
                    .collect::<Result<Vec<_>>>()?
            }
        };
        let load = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let mut targets = Vec::with_capacity(images.len());
        let bs = batch_size.max(1);
        for start in (0..loaded.len()).step_by(bs) {
            let end = (start + bs).min(loaded.len());
            let batch: Vec<&images::Chw> = loaded[start..end].iter().collect();
            let x = image_batch(&batch, &self.norm, &self.device);
            let prior = self.config.use_prior.then(|| {
                let prev: Vec<&images::Chw> =
                    (start..end).map(|i| &loaded[i.saturating_sub(1)]).collect();
                image_batch(&prev, &self.norm, &self.device)
            });
            let out = self.model.forward(x, prior);
            let d = out.dims()[1];
            let v: Vec<f32> = out
                .into_data()
                .try_to_vec::<f32>()
                .map_err(|e| anyhow::anyhow!("reading output: {e:?}"))?;
            for row in v.chunks(d) {
                targets.push(row_target(row, &self.norm, self.config.is_xyztheta()));
            }
        }
        let n = images.len().max(1) as f64;
        Ok(Prediction {
            targets,
            seconds_per_image: t1.elapsed().as_secs_f64() / n,
            load_seconds_per_image: load / n,
        })
    }

    /// Poses for images (an error for an (x, y, z, theta) model).
    pub fn predict_poses(&self, images: &[PathBuf], batch_size: usize) -> Result<(Vec<Pose>, f64)> {
        let p = self.predict(images, batch_size)?;
        let poses = p
            .targets
            .iter()
            .map(|t| {
                t.pose()
                    .context("this model regresses (x, y, z, theta), not poses")
            })
            .collect::<Result<_>>()?;
        Ok((poses, p.seconds_per_image))
    }

    /// Writes `model.bpk` (burn's file format) and `meta.json` (config, its hash,
    /// normalization) into `dir`.
    pub fn save(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        self.model
            .clone()
            .save_file(dir.join(WEIGHTS_FILE))
            .map_err(|e| anyhow::anyhow!("saving weights: {e:?}"))?;
        let meta = Meta {
            config: self.config.clone(),
            config_hash: self.config.hash(),
            norm: self.norm.clone(),
        };
        std::fs::write(dir.join(META_FILE), serde_json::to_vec_pretty(&meta)?)?;
        Ok(())
    }

    /// Loads a checkpoint saved by [`TrainedModel::save`], on `backend` (default: the one in
    /// its config).
    pub fn load(dir: &Path, backend: Option<&str>) -> Result<Self> {
        let meta: Meta = serde_json::from_slice(
            &std::fs::read(dir.join(META_FILE))
                .with_context(|| format!("reading {}", dir.join(META_FILE).display()))?,
        )?;
        let mut config = meta.config;
        if let Some(b) = backend {
            config.backend = b.to_string();
        }
        let device = device_for(&config.backend)?;
        let model = Regressor::new(&config, &device)
            .try_load_file(dir.join(WEIGHTS_FILE))
            .map_err(|e| anyhow::anyhow!("loading {}: {e:?}", dir.join(WEIGHTS_FILE).display()))?
            .valid();
        Ok(TrainedModel {
            config,
            norm: meta.norm,
            model,
            device,
        })
    }
}

pub const WEIGHTS_FILE: &str = "model.bpk";
pub const META_FILE: &str = "meta.json";
pub const LOG_FILE: &str = "log.json";

#[derive(Debug, Serialize, Deserialize)]
struct Meta {
    config: LearnedConfig,
    config_hash: String,
    norm: Normalization,
}

/// The cache key of a training run (stage `learned`): the config, the training pairs (image
/// contents, not paths, with their targets) and the regressor's own source, so that a change
/// to the networks or the training loop retrains instead of reusing a stale checkpoint, while
/// a change to the renderer that leaves the training images as they were (a new condition of
/// the evaluation sequences) does not. What only says how other trainings start from this one
/// (`init_from_set`, `fine_tune_epochs`) stays out of a training that starts from scratch, and
/// a checkpoint of the cache that a training starts from enters by its key (its folder's
/// name), not by where the cache lies, so that moving the cache retrains nothing.
pub fn train_key(config: &LearnedConfig, data: &[(PathBuf, Target)]) -> String {
    let mut config = config.clone();
    match config.init_from.as_deref().and_then(cached_training_key) {
        Some(key) => config.init_from = Some(key),
        None if config.init_from.is_none() => {
            config.init_from_set = None;
            config.fine_tune_epochs = None;
        }
        // A checkpoint of the user's own: its path is all that names it.
        None => {}
    }
    let data: Vec<(String, &Target)> = data
        .iter()
        .map(|(path, target)| (crate::cache::content_digest(path), target))
        .collect();
    let source = [
        include_str!("backbone.rs"),
        include_str!("config.rs"),
        include_str!("images.rs"),
        include_str!("layers.rs"),
        include_str!("model.rs"),
        include_str!("train.rs"),
    ]
    .concat();
    crate::cache::key_of(&(
        &config,
        data,
        blake3::hash(source.as_bytes()).to_hex().as_str(),
    ))
}

/// Cache stage of trained regressors.
pub const TRAIN_STAGE: &str = "learned";

/// The key of a training whose cache entry `dir` is (`.../learned/<key>`), else None.
fn cached_training_key(dir: &str) -> Option<String> {
    let dir = Path::new(dir);
    let stage = dir.parent()?.file_name()?;
    let key = dir.file_name()?.to_str()?;
    let is_key = key.len() == 32 && key.bytes().all(|b| b.is_ascii_hexdigit());
    (stage == TRAIN_STAGE && is_key).then(|| key.to_string())
}

/// Trains through the cache (keyed by [`train_key`]); the entry holds the checkpoint and the
/// log.
pub fn train_cached(
    cache: &Cache,
    config: &LearnedConfig,
    data: &[(PathBuf, Target)],
    quiet: bool,
) -> Result<(TrainedModel, TrainingLog, Origin, PathBuf)> {
    let key = train_key(config, data);
    let (dir, origin) = cache.get_or_build(TRAIN_STAGE, &key, |tmp| {
        let (model, log) = train(config, data, &TrainOptions { quiet })?;
        model.save(tmp)?;
        std::fs::write(tmp.join(LOG_FILE), serde_json::to_vec_pretty(&log)?)?;
        Ok(())
    })?;
    let model = TrainedModel::load(&dir, None)?;
    let log: TrainingLog = serde_json::from_slice(&std::fs::read(dir.join(LOG_FILE))?)?;
    Ok((model, log, origin, dir))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_training_key_holds_what_the_training_computes_and_nothing_else() {
        let dir = tempfile::tempdir().unwrap();
        let image = dir.path().join("0.png");
        std::fs::write(&image, b"pixels").unwrap();
        let pose = Pose::new(Vector3::zeros(), UnitQuaternion::identity());
        let data = vec![(image, Target::Pose(pose))];
        let scratch = LearnedConfig::default();
        let key = train_key(&scratch, &data);
        // How other trainings start from this one is not part of it.
        let announced = LearnedConfig {
            init_from_set: Some("Real".into()),
            fine_tune_epochs: Some(4),
            ..scratch.clone()
        };
        assert_eq!(train_key(&announced, &data), key);
        // What it trains with is.
        let longer = LearnedConfig {
            epochs: scratch.epochs + 1,
            ..scratch.clone()
        };
        assert_ne!(train_key(&longer, &data), key);
        // A fine-tuning names its start by the checkpoint's key, wherever the cache lies.
        let from = |dir: &str| LearnedConfig {
            init_from: Some(format!("{dir}/learned/5f8ced9f7c0629339e60667c28a94535")),
            init_from_set: Some("Real".into()),
            ..scratch.clone()
        };
        let tuned = train_key(&from("/home/a/cache"), &data);
        assert_eq!(train_key(&from("/tmp/elsewhere"), &data), tuned);
        assert_ne!(tuned, key);
        let other_start = LearnedConfig {
            init_from: Some("/home/a/cache/learned/27244b38b6b801d12a645411141e5995".into()),
            ..from("/home/a/cache")
        };
        assert_ne!(train_key(&other_start, &data), tuned);
        // A checkpoint of the user's own is named by its whole path.
        let own = |dir: &str| LearnedConfig {
            init_from: Some(format!("{dir}/weights")),
            ..scratch.clone()
        };
        assert_ne!(
            train_key(&own("/home/a"), &data),
            train_key(&own("/home/b"), &data)
        );
    }

    #[test]
    fn a_backend_left_out_of_the_build_names_the_cargo_feature_that_brings_it() {
        let built = [
            ("tch", cfg!(feature = "tch")),
            ("cuda", cfg!(feature = "cuda")),
            ("wgpu", cfg!(feature = "wgpu")),
        ];
        for (backend, _) in built.into_iter().filter(|(_, built)| !built) {
            assert_eq!(
                device_for(backend).unwrap_err().to_string(),
                format!(
                    "backend \"{backend}\" needs locbench built with the cargo feature \"{backend}\""
                )
            );
        }
        let e = device_for("torch").unwrap_err().to_string();
        assert!(
            e.contains("\"torch\"") && e.contains("flex, ndarray, tch, cuda, wgpu"),
            "{e}"
        );
        assert!(device_for("flex").is_ok());
    }
}
