//! ORB and SIFT keypoints and descriptors (features2d detect and describe).

use anyhow::{Context, Result, ensure};
use opencv::core::{self, KeyPoint, Mat, Vector};
use opencv::features2d;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

use super::convert::{descriptors_from_mat, gray_to_mat, keypoint_from_cv, to_i32};
use crate::classical::features::{Descriptors, Features, Keypoint};

/// ORB (features2d::ORB): the parameters worth tuning; the rest are OpenCV's
/// defaults (edge threshold 31, first level 0, WTA_K 2, Harris score, patch size 31).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OrbConfig {
    /// Maximum number of keypoints kept (strongest first).
    pub n_features: usize,
    /// Pyramid decimation ratio, > 1.
    pub scale_factor: f32,
    /// Number of pyramid levels.
    pub n_levels: usize,
    /// FAST threshold.
    pub fast_threshold: i32,
}

impl Default for OrbConfig {
    fn default() -> Self {
        OrbConfig {
            n_features: 1000,
            scale_factor: 1.2,
            n_levels: 8,
            fast_threshold: 20,
        }
    }
}

/// SIFT (features2d::SIFT, Lowe 2004).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SiftConfig {
    /// Maximum number of keypoints kept (strongest first); 0 keeps all.
    pub n_features: usize,
    pub n_octave_layers: i32,
    pub contrast_threshold: f64,
    pub edge_threshold: f64,
    /// Gaussian sigma of the first octave.
    pub sigma: f64,
}

impl Default for SiftConfig {
    fn default() -> Self {
        SiftConfig {
            n_features: 1000,
            n_octave_layers: 3,
            contrast_threshold: 0.04,
            edge_threshold: 10.0,
            sigma: 1.6,
        }
    }
}

/// ORB keypoints and 32-byte binary descriptors.
pub fn orb(image: &image::GrayImage, config: &OrbConfig) -> Result<Features> {
    ensure!(config.n_features > 0, "orb: n_features must be positive");
    ensure!(
        config.scale_factor > 1.0,
        "orb: scale_factor must be > 1, got {}",
        config.scale_factor
    );
    ensure!(config.n_levels > 0, "orb: n_levels must be positive");
    let mut detector = features2d::ORB::create(
        to_i32(config.n_features, "orb n_features")?,
        config.scale_factor,
        to_i32(config.n_levels, "orb n_levels")?,
        31,
        0,
        2,
        features2d::ORB_ScoreType::HARRIS_SCORE,
        31,
        config.fast_threshold,
    )
    .context("ORB::create")?;
    detect(&mut detector, image, config.n_features, "ORB")
}

/// SIFT keypoints and 128-float descriptors.
pub fn sift(image: &image::GrayImage, config: &SiftConfig) -> Result<Features> {
    let mut detector = features2d::SIFT::create(
        to_i32(config.n_features, "sift n_features")?,
        config.n_octave_layers,
        config.contrast_threshold,
        config.edge_threshold,
        config.sigma,
    )
    .context("SIFT::create")?;
    detect(&mut detector, image, config.n_features, "SIFT")
}

fn detect(
    detector: &mut impl Feature2DTrait,
    image: &image::GrayImage,
    n_features: usize,
    name: &str,
) -> Result<Features> {
    super::opencv_on_one_thread()?;
    let mat = gray_to_mat(image)?;
    let mut keypoints = Vector::<KeyPoint>::new();
    let mut descriptors = Mat::default();
    detector
        .detect_and_compute(
            &mat,
            &core::no_array(),
            &mut keypoints,
            &mut descriptors,
            false,
        )
        .with_context(|| format!("{name} detect_and_compute"))?;
    let keypoints: Vec<Keypoint> = keypoints.iter().map(|k| keypoint_from_cv(&k)).collect();
    let descriptors = descriptors_from_mat(&descriptors, keypoints.len(), name)?;
    Ok(cap_features(
        Features {
            keypoints,
            descriptors,
        },
        n_features,
    ))
}

/// OpenCV may keep a few more than `n` keypoints when responses tie at the cut (retainBest
/// keeps every tie): keep the `n` strongest (ties broken by detection order) in detection order.
fn cap_features(features: Features, n: usize) -> Features {
    if n == 0 || features.keypoints.len() <= n {
        return features;
    }
    let mut order: Vec<usize> = (0..features.keypoints.len()).collect();
    order.sort_by(|&a, &b| {
        features.keypoints[b]
            .response
            .total_cmp(&features.keypoints[a].response)
            .then(a.cmp(&b))
    });
    order.truncate(n);
    order.sort_unstable();
    let keypoints = order.iter().map(|&i| features.keypoints[i]).collect();
    let descriptors = match &features.descriptors {
        Descriptors::Float { dim, data } => Descriptors::Float {
            dim: *dim,
            data: order
                .iter()
                .flat_map(|&i| data[i * dim..(i + 1) * dim].iter().copied())
                .collect(),
        },
        Descriptors::Binary { bytes, data } => Descriptors::Binary {
            bytes: *bytes,
            data: order
                .iter()
                .flat_map(|&i| data[i * bytes..(i + 1) * bytes].iter().copied())
                .collect(),
        },
    };
    Features {
        keypoints,
        descriptors,
    }
}
