//! The training loop, on `burn::optim` (burn-train does not build here).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use burn::module::Module;
use burn::optim::decay::WeightDecayConfig;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Device, Tensor, TensorData};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use super::config::LearnedConfig;
use super::images::{self, Chw};
use super::model::{Regressor, loss};
use super::{
    Normalization, Target, TrainedModel, device_for, image_batch, row_target, target_errors,
    target_row,
};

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
    /// The epoch whose weights were kept (lowest validation loss, or training loss without a
    /// validation split).
    pub best_epoch: usize,
    pub epochs: Vec<EpochRecord>,
}

fn scalar(t: Tensor<1>) -> f64 {
    t.into_scalar::<f32>() as f64
}

fn target_batch(rows: &[Vec<f32>], device: &Device) -> Tensor<2> {
    let d = rows[0].len();
    let data: Vec<f32> = rows.iter().flatten().copied().collect();
    Tensor::from_data(TensorData::new(data, [rows.len(), d]), device)
}

static TRAINING: std::sync::Mutex<()> = std::sync::Mutex::new(());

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
    let (pixel_mean, pixel_std) = images::channel_stats(&train_images);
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

    // Model and optimizer. burn's seeded generator (weights, dropout) is one per process: two
    // trainings at once would draw from it in turn, and their results would depend on timing.
    let _one_training_at_a_time = TRAINING.lock().unwrap_or_else(|e| e.into_inner());
    let device = device_for(&cfg.backend)?;
    device.seed(cfg.seed);
    let ad = device.clone().autodiff();
    let mut model = Regressor::new(cfg, &ad);
    if let Some(init) = &cfg.init_from {
        let file = Path::new(init).join(super::WEIGHTS_FILE);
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

    let bar = crate::data::generate::progress_bar(
        (cfg.epochs * train_idx.len()) as u64,
        &cfg.name,
        opts.quiet,
    );
    let mut records = Vec::new();
    let mut best: Option<(f64, usize, Regressor)> = None;
    let bs = cfg.batch_size;
    for epoch in 0..cfg.epochs {
        let t0 = Instant::now();
        let lr = cfg.lr_at(epoch);
        let mut idx = train_idx.clone();
        idx.shuffle(&mut rng);
        let (mut sum, mut sum_lp, mut sum_lo, mut batches) = (0.0, 0.0, 0.0, 0usize);
        for chunk in idx.chunks(bs) {
            let augmented: Vec<Chw> = chunk
                .iter()
                .map(|&i| images::augment(&loaded[i], &cfg.augment, &mut rng))
                .collect();
            let refs: Vec<&Chw> = augmented.iter().collect();
            let x = image_batch(&refs, &norm, &ad);
            let prior = cfg.use_prior.then(|| {
                let prev: Vec<&Chw> = chunk
                    .iter()
                    .map(|&i| &loaded[i.saturating_sub(1)])
                    .collect();
                image_batch(&prev, &norm, &ad)
            });
            let target_rows: Vec<Vec<f32>> = chunk.iter().map(|&i| rows[i].clone()).collect();
            let y = target_batch(&target_rows, &ad);
            let out = model.forward(x, prior);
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
        let score = val_loss.unwrap_or(train_loss);
        if score.is_finite() && best.as_ref().is_none_or(|(b, _, _)| score < *b) {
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
