//! The training loop, on `burn::optim` (burn-train does not build here).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::decay::WeightDecayConfig;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Device, Tensor, TensorData};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use super::batch::{Normalization, image_batch, row_target, target_row};
use super::checkpoint::{LOG_FILE, TrainedModel, WEIGHTS_FILE};
use super::config::LearnedConfig;
use super::device::device_for;
use super::images::{self, Chw};
use super::model::{Regressor, loss};
use super::pretrained;
use super::targets::{Target, target_errors};
use crate::cache::{Cache, Origin};

/// Options that do not change the result (not part of the config hash).
#[derive(Debug, Clone, Default)]
pub struct TrainOptions {
    pub quiet: bool,
}

/// One epoch of the loss curves. Losses are means over the epoch's batches; `lp` is in
/// metres (mean Euclidean distance, or for cosine/angular the mean squared distance), `lo` is
/// the orientation term before weighting.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpochRecord {
    pub epoch: usize,
    pub lr: f64,
    pub train_loss: f64,
    pub train_lp: f64,
    pub train_lo: f64,
    pub val_loss: Option<f64>,
    pub val_lp: Option<f64>,
    pub val_lo: Option<f64>,
    /// Mean position error on the validation split, metres.
    pub val_position_m: Option<f64>,
    /// Mean orientation error on the validation split, degrees (rotation angle for poses,
    /// |theta - theta_hat| wrapped to [0, 180] for (x, y, z, theta)).
    pub val_angle_deg: Option<f64>,
    /// Mean position error on the training images over the epoch (training mode, augmented
    /// as drawn), metres: with `val_position_m`, tells under-fitting from over-fitting.
    #[serde(default)]
    pub train_position_m: f64,
    /// Mean orientation error on the training images over the epoch, degrees.
    #[serde(default)]
    pub train_angle_deg: f64,
    /// The spread of the predicted positions over the epoch against the targets': the square
    /// root of the ratio of their total variances. Near 0, the network predicts about the same
    /// position for every image, whatever the loss says.
    #[serde(default)]
    pub prediction_spread: f64,
    /// The learned loss's weights after the epoch.
    pub s_p: Option<f64>,
    pub s_o: Option<f64>,
    pub seconds: f64,
    pub images_per_second: f64,
}

/// The per-epoch records of a training run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingLog {
    pub config_hash: String,
    pub train_images: usize,
    pub val_images: usize,
    /// The epoch whose weights were kept: the lowest validation loss, or without a validation
    /// split the last.
    pub best_epoch: usize,
    /// How many tensors a `pretrained` state dict loaded into the backbone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pretrained_tensors: Option<usize>,
    pub epochs: Vec<EpochRecord>,
}

/// The fit of an epoch's predictions on the training images, gathered batch by batch.
#[derive(Default)]
struct Fit {
    position: f64,
    angle: f64,
    predicted: Vec<[f64; 3]>,
    truth: Vec<[f64; 3]>,
}

impl Fit {
    fn add(
        &mut self,
        out: &Tensor<2>,
        truth: &[Target],
        norm: &Normalization,
        xyztheta: bool,
    ) -> Result<()> {
        let d = out.dims()[1];
        let v: Vec<f32> = out
            .clone()
            .into_data()
            .try_to_vec::<f32>()
            .map_err(|e| anyhow::anyhow!("{e:?}"))?;
        for (row, t) in v.chunks(d).zip(truth) {
            let est = row_target(row, norm, xyztheta);
            let (pe, ae) = target_errors(t, &est);
            self.position += pe;
            self.angle += ae;
            self.predicted.push(est.position());
            self.truth.push(t.position());
        }
        Ok(())
    }
    fn n(&self) -> f64 {
        self.predicted.len().max(1) as f64
    }
    fn position_m(&self) -> f64 {
        self.position / self.n()
    }
    fn angle_deg(&self) -> f64 {
        self.angle / self.n()
    }
    /// sqrt(total variance of the predicted positions / total variance of the true ones).
    fn spread(&self) -> f64 {
        let variance = |v: &[[f64; 3]]| {
            (0..3)
                .map(|k| {
                    let m = v.iter().map(|p| p[k]).sum::<f64>() / self.n();
                    v.iter().map(|p| (p[k] - m).powi(2)).sum::<f64>() / self.n()
                })
                .sum::<f64>()
        };
        (variance(&self.predicted) / variance(&self.truth).max(1e-12)).sqrt()
    }
}

fn scalar(t: Tensor<1>) -> f64 {
    t.into_scalar::<f32>() as f64
}

fn target_batch(rows: &[Vec<f32>], device: &Device) -> Tensor<2> {
    let d = rows[0].len();
    let data: Vec<f32> = rows.iter().flatten().copied().collect();
    Tensor::from_data(TensorData::new(data, [rows.len(), d]), device)
}

/// Draws every parameter that burn initializes lazily, so that no draw happens later.
struct InitializeAll;

impl ModuleVisitor for InitializeAll {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let _ = param.val();
    }
}

/// burn's seeded generator is one per process, and it is the only randomness that training
/// takes from burn (weights; no layer here uses dropout; shuffling and augmentation use the
/// training's own generator). Seeding it and drawing every weight under one lock makes each
/// network's initial weights depend on its seed only, so trainings can run side by side.
fn initial_model(cfg: &LearnedConfig, device: &Device) -> Regressor {
    static INIT: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one_at_a_time = INIT.lock().unwrap_or_else(|e| e.into_inner());
    device.seed(cfg.seed);
    let model = Regressor::new(cfg, device);
    model.visit(&mut InitializeAll);
    model
}

/// Trains a regressor on `(image, target)` pairs. Images are loaded once at the input size.
/// With `use_prior`, an image's previous frame is the one before it in `data`.
pub fn train(
    cfg: &LearnedConfig,
    data: &[(PathBuf, Target)],
    opts: &TrainOptions,
) -> Result<(TrainedModel, TrainingLog)> {
    cfg.validate()?;
    anyhow::ensure!(!data.is_empty(), "no training images");
    for (p, t) in data {
        anyhow::ensure!(
            matches!(t, Target::XyzTheta { .. }) == cfg.is_xyztheta(),
            "target of {} does not fit head {:?}",
            p.display(),
            cfg.head
        );
    }
    let paths: Vec<&Path> = data.iter().map(|(p, _)| p.as_path()).collect();
    let loaded = images::load_all(&paths, cfg.input)?;

    // Split.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(cfg.seed);
    let mut order: Vec<usize> = (0..data.len()).collect();
    order.shuffle(&mut rng);
    let n_val = ((data.len() as f64) * cfg.validation_fraction).floor() as usize;
    let n_val = n_val.min(data.len() - 1);
    let val_idx: Vec<usize> = order[..n_val].to_vec();
    let mut train_idx: Vec<usize> = order[n_val..].to_vec();
    train_idx.sort_unstable();

    // Normalization from the training part.
    let train_images: Vec<Chw> = train_idx.iter().map(|&i| loaded[i].clone()).collect();
    // Pretrained weights expect the pixels normalized as they were trained.
    let (pixel_mean, pixel_std) = match cfg.pretrained {
        Some(_) => (pretrained::IMAGENET_MEAN, pretrained::IMAGENET_STD),
        None => images::channel_stats(&train_images),
    };
    drop(train_images);
    let mut pos_mean = [0f64; 3];
    let mut pos_std = [0f64; 3];
    for &i in &train_idx {
        let p = data[i].1.position();
        for k in 0..3 {
            pos_mean[k] += p[k] / train_idx.len() as f64;
        }
    }
    for &i in &train_idx {
        let p = data[i].1.position();
        for k in 0..3 {
            pos_std[k] += (p[k] - pos_mean[k]).powi(2) / train_idx.len() as f64;
        }
    }
    for s in &mut pos_std {
        *s = s.sqrt().max(1e-6);
    }
    let norm = Normalization {
        pos_mean,
        pos_std,
        pixel_mean,
        pixel_std,
    };
    let rows: Vec<Vec<f32>> = data.iter().map(|(_, t)| target_row(t, &norm)).collect();

    let device = device_for(&cfg.backend)?;
    let ad = device.clone().autodiff();
    let mut model = initial_model(cfg, &ad);
    let mut pretrained_tensors = None;
    if let Some(path) = &cfg.pretrained {
        let (backbone, n) =
            pretrained::load_pretrained(model.backbone, cfg.backbone, Path::new(path))?;
        model.backbone = backbone;
        pretrained_tensors = Some(n);
        if !opts.quiet {
            eprintln!(
                "{}: {n} tensors loaded into the {} backbone from {path}",
                cfg.name,
                cfg.backbone.name()
            );
        }
    }
    if let Some(init) = &cfg.init_from {
        let file = Path::new(init).join(WEIGHTS_FILE);
        model = model
            .try_load_file(&file)
            .map_err(|e| anyhow::anyhow!("initializing from {}: {e:?}", file.display()))?;
    }
    let adam = AdamConfig::new().with_weight_decay(
        (cfg.weight_decay > 0.0).then(|| WeightDecayConfig::new(cfg.weight_decay as f32)),
    );
    let mut optim = adam.init();
    // s_p and s_o get their own Adam without weight decay.
    let mut optim_s = AdamConfig::new().init();
    let pos_std_t = |d: &Device| {
        Tensor::<1>::from_floats([pos_std[0] as f32, pos_std[1] as f32, pos_std[2] as f32], d)
    };

    let bar =
        crate::progress::progress_bar((cfg.epochs * train_idx.len()) as u64, &cfg.name, opts.quiet);
    let mut records = Vec::new();
    let mut best: Option<(f64, usize, Regressor)> = None;
    let bs = cfg.batch_size;
    for epoch in 0..cfg.epochs {
        let t0 = Instant::now();
        let lr = cfg.lr_at(epoch);
        let mut idx = train_idx.clone();
        if cfg.shuffle {
            idx.shuffle(&mut rng);
        }
        let (mut sum, mut sum_lp, mut sum_lo, mut batches) = (0.0, 0.0, 0.0, 0usize);
        let mut fit = Fit::default();
        for chunk in idx.chunks(bs) {
            let (augmented, targets): (Vec<Chw>, Vec<Target>) = chunk
                .iter()
                .map(|&i| {
                    let (image, turned) = images::augment(&loaded[i], &cfg.augment, &mut rng);
                    (image, data[i].1.turned_in_image(turned))
                })
                .unzip();
            let refs: Vec<&Chw> = augmented.iter().collect();
            let x = image_batch(&refs, &norm, &ad);
            let prior = cfg.use_prior.then(|| {
                let prev: Vec<&Chw> = chunk
                    .iter()
                    .map(|&i| &loaded[i.saturating_sub(1)])
                    .collect();
                image_batch(&prev, &norm, &ad)
            });
            let target_rows: Vec<Vec<f32>> = targets.iter().map(|t| target_row(t, &norm)).collect();
            let y = target_batch(&target_rows, &ad);
            let out = model.forward(x, prior);
            fit.add(&out, &targets, &norm, cfg.is_xyztheta())?;
            let parts = loss(
                cfg.loss,
                cfg.beta,
                cfg.lambda,
                out,
                y,
                pos_std_t(&ad),
                model.log_vars.as_ref().map(|p| p.val()),
            );
            let mut grads = GradientsParams::from_grads(parts.total.backward(), &model);
            let mut grads_s = GradientsParams::new();
            if let Some(p) = &model.log_vars
                && let Some(g) = grads.remove::<1>(p.id)
            {
                grads_s.register(p.id, g);
            }
            sum += scalar(parts.total);
            sum_lp += scalar(parts.lp);
            sum_lo += scalar(parts.lo);
            batches += 1;
            model = optim.step(lr, model, grads);
            if !grads_s.is_empty() {
                model = optim_s.step(lr, model, grads_s);
            }
            bar.inc(chunk.len() as u64);
        }
        let nb = batches.max(1) as f64;
        let (train_loss, train_lp, train_lo) = (sum / nb, sum_lp / nb, sum_lo / nb);

        // Validation, without augmentation, in inference mode.
        let (mut pos_err, mut ang_err) = (0.0, 0.0);
        let (val_loss, val_lp, val_lo) = if val_idx.is_empty() {
            (None, None, None)
        } else {
            let eval = model.valid();
            let (mut s, mut sp, mut so, mut n) = (0.0, 0.0, 0.0, 0usize);
            for chunk in val_idx.chunks(bs) {
                let refs: Vec<&Chw> = chunk.iter().map(|&i| &loaded[i]).collect();
                let x = image_batch(&refs, &norm, &device);
                let prior = cfg.use_prior.then(|| {
                    let prev: Vec<&Chw> = chunk
                        .iter()
                        .map(|&i| &loaded[i.saturating_sub(1)])
                        .collect();
                    image_batch(&prev, &norm, &device)
                });
                let target_rows: Vec<Vec<f32>> = chunk.iter().map(|&i| rows[i].clone()).collect();
                let y = target_batch(&target_rows, &device);
                let out = eval.forward(x, prior);
                let d = out.dims()[1];
                let v: Vec<f32> = out
                    .clone()
                    .into_data()
                    .try_to_vec::<f32>()
                    .map_err(|e| anyhow::anyhow!("{e:?}"))?;
                for (row, &i) in v.chunks(d).zip(chunk) {
                    let (pe, ae) =
                        target_errors(&data[i].1, &row_target(row, &norm, cfg.is_xyztheta()));
                    pos_err += pe / val_idx.len() as f64;
                    ang_err += ae / val_idx.len() as f64;
                }
                let parts = loss(
                    cfg.loss,
                    cfg.beta,
                    cfg.lambda,
                    out,
                    y,
                    pos_std_t(&device),
                    eval.log_vars.as_ref().map(|p| p.val()),
                );
                let w = chunk.len() as f64;
                s += scalar(parts.total) * w;
                sp += scalar(parts.lp) * w;
                so += scalar(parts.lo) * w;
                n += chunk.len();
            }
            let n = n as f64;
            (Some(s / n), Some(sp / n), Some(so / n))
        };
        let (s_p, s_o) = match &model.log_vars {
            Some(p) => {
                let v: Vec<f32> = p
                    .val()
                    .into_data()
                    .try_to_vec::<f32>()
                    .map_err(|e| anyhow::anyhow!("{e:?}"))?;
                (Some(v[0] as f64), Some(v[1] as f64))
            }
            None => (None, None),
        };
        let seconds = t0.elapsed().as_secs_f64();
        let record = EpochRecord {
            epoch,
            lr,
            train_loss,
            train_lp,
            train_lo,
            val_loss,
            val_lp,
            val_lo,
            val_position_m: val_loss.map(|_| pos_err),
            val_angle_deg: val_loss.map(|_| ang_err),
            train_position_m: fit.position_m(),
            train_angle_deg: fit.angle_deg(),
            prediction_spread: fit.spread(),
            s_p,
            s_o,
            seconds,
            images_per_second: train_idx.len() as f64 / seconds.max(1e-9),
        };
        bar.set_message(format!(
            "{} e{} {:.4}",
            cfg.name,
            epoch + 1,
            val_loss.unwrap_or(train_loss)
        ));
        if let Some(score) = val_loss
            && score.is_finite()
            && best.as_ref().is_none_or(|(b, _, _)| score < *b)
        {
            best = Some((score, epoch, model.clone()));
        }
        records.push(record);
    }
    bar.finish_and_clear();
    let (best_epoch, best_model) = match best {
        Some((_, e, m)) => (e, m),
        None => (cfg.epochs.saturating_sub(1), model),
    };
    let log = TrainingLog {
        config_hash: cfg.hash(),
        train_images: train_idx.len(),
        val_images: val_idx.len(),
        best_epoch,
        pretrained_tensors,
        epochs: records,
    };
    let trained = TrainedModel {
        config: cfg.clone(),
        norm,
        model: best_model.valid(),
        device,
    };
    Ok((trained, log))
}

/// The cache key of a training run (stage `learned`): the config, the training pairs (image
/// contents, not paths, with their targets) and the code the training runs, so that a change
/// to the networks, the training loop or a crate they compute with retrains instead of reusing a stale checkpoint, while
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
    // Pretrained weights by their contents (BLAKE3), wherever the file lies.
    if let Some(path) = &config.pretrained {
        config.pretrained = Some(crate::cache::content_digest(Path::new(path)));
    }
    let data: Vec<(String, &Target)> = data
        .iter()
        .map(|(path, target)| (crate::cache::content_digest(path), target))
        .collect();
    crate::cache::key_of(&(&config, data, crate::cache::code_digest(module_path!())))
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
    use crate::geometry::Pose;
    use nalgebra::{UnitQuaternion, Vector3};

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
        // Pretrained weights enter by their contents: the same file elsewhere keeps the key,
        // other weights change it, and a start from weights is not one from scratch.
        let weights = |name: &str, contents: &[u8]| {
            let path = dir.path().join(name);
            std::fs::write(&path, contents).unwrap();
            LearnedConfig {
                pretrained: Some(path.to_string_lossy().into_owned()),
                ..scratch.clone()
            }
        };
        let pretrained = train_key(&weights("a.pth", b"weights"), &data);
        assert_ne!(pretrained, key);
        assert_eq!(train_key(&weights("b.pth", b"weights"), &data), pretrained);
        assert_ne!(
            train_key(&weights("c.pth", b"other weights"), &data),
            pretrained
        );
    }
}
