//! Batched inference with a trained network, optionally through a reprojection of each
//! image into the camera the network was trained with.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};

use super::batch::{image_batch, row_target};
use super::checkpoint::TrainedModel;
use super::images;
use super::targets::Target;
use crate::geometry::{Camera, Pose, Reprojection};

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
                let reprojection = Reprojection::new(from, to);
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
                        let img = reprojection.apply(&img);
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
}
