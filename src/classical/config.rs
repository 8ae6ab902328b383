//! The classical pipeline's settings: feature types, pose methods, the fallback, and the
//! `[classical]` table of a suite.

use anyhow::Result;
use serde::{Deserialize, Serialize};

use super::cv::{self, Geometry, OrbConfig, PnpConfig, RansacConfig, SiftConfig};
use super::features::Features;
use super::map::MapConfig;
use super::surf::{self, SurfConfig};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FeatureKind {
    Surf,
    Orb,
    Sift,
}

impl FeatureKind {
    pub fn name(self) -> &'static str {
        match self {
            FeatureKind::Surf => "SURF",
            FeatureKind::Orb => "ORB",
            FeatureKind::Sift => "SIFT",
        }
    }
}

/// How a query's pose is estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PoseMethod {
    /// The pose of the top-1 retrieved image.
    Retrieval,
    /// The similarity-weighted mean of the top-k retrieved poses.
    RetrievalWeighted,
    /// Relative poses from essential matrices; centre from intersecting rays.
    Essential,
    /// 2D-3D matches against a sparse map triangulated from the training images and their
    /// poses (what a user with posed images has), PnP with RANSAC.
    Pnp,
    /// As `pnp`, on a map read from the data set's depth images: for rendered data that is
    /// exact depth, an oracle that a user with images and poses does not have.
    PnpDepth,
}

impl PoseMethod {
    pub fn name(self) -> &'static str {
        match self {
            PoseMethod::Retrieval => "retrieval",
            PoseMethod::RetrievalWeighted => "retrieval-weighted",
            PoseMethod::Essential => "essential",
            PoseMethod::Pnp => "pnp",
            PoseMethod::PnpDepth => "pnp-depth",
        }
    }
}

/// What a method does with a query it cannot localize.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Fallback {
    /// Use the top-1 retrieved pose (recorded as a fallback).
    Retrieval,
    /// Leave the query unlocalized.
    None,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClassicalConfig {
    pub features: Vec<FeatureKind>,
    /// Training sets (by name) the classical methods use as their database.
    pub training_sets: Vec<String>,
    pub methods: Vec<PoseMethod>,
    /// Visual words (seed 001: 50).
    pub words: usize,
    /// Descriptors sampled from the training images for k-means.
    pub vocabulary_samples: usize,
    pub kmeans_iterations: u64,
    /// Retrieved training images per query (seed 001: 3).
    pub top_k: usize,
    /// Lowe's ratio test.
    pub ratio: f32,
    /// RANSAC model for counting inliers (seed 001: fundamental).
    pub geometry: Geometry,
    /// The two-view check (COLMAP's `min_num_inliers`, 15): a retrieved image whose RANSAC
    /// model has fewer inliers is not verified. Table 3 counts 0 inliers for it, and
    /// `essential` uses only verified images with as many essential-matrix inliers.
    pub min_inliers: usize,
    pub fallback: Fallback,
    pub ransac: RansacConfig,
    pub pnp: PnpConfig,
    pub map: MapConfig,
    pub surf: SurfConfig,
    pub orb: OrbConfig,
    pub sift: SiftConfig,
}

impl ClassicalConfig {
    /// Every field's allowed values, in one list: a refusal names the field and its range.
    pub fn validate(&self) -> anyhow::Result<()> {
        use crate::check::{at_least, within};
        anyhow::ensure!(
            !self.features.is_empty() && !self.methods.is_empty(),
            "name at least one feature type and one method"
        );
        at_least("words", self.words, 1)?;
        at_least("top_k", self.top_k, 1)?;
        at_least("vocabulary_samples", self.vocabulary_samples, self.words)?;
        at_least("kmeans_iterations", self.kmeans_iterations, 1)?;
        // A ratio of 1 keeps every match whose second neighbour is no closer: no test at all
        // above it.
        within("ratio", self.ratio as f64, "(0, 1]")?;
        at_least("min_inliers", self.min_inliers, 1)?;
        within("ransac.threshold_px", self.ransac.threshold_px, "(0, 100]")?;
        within("ransac.confidence", self.ransac.confidence, "(0, 1)")?;
        at_least("ransac.max_iterations", self.ransac.max_iterations, 1)?;
        within(
            "pnp.reprojection_px",
            self.pnp.reprojection_px as f64,
            "(0, 100]",
        )?;
        within("pnp.confidence", self.pnp.confidence, "(0, 1)")?;
        at_least("pnp.iterations", self.pnp.iterations, 1)?;
        at_least("pnp.min_inliers", self.pnp.min_inliers, 4)?;
        at_least("map.covisible", self.map.covisible, 1)?;
        within(
            "map.max_view_angle_deg",
            self.map.max_view_angle_deg,
            "(0, 180]",
        )?;
        within(
            "map.max_reprojection_px",
            self.map.max_reprojection_px,
            "(0, 100]",
        )?;
        within("map.max_depth_step", self.map.max_depth_step, "(0, 1]")?;
        within(
            "surf.hessian_threshold",
            self.surf.hessian_threshold,
            "[0, inf)",
        )?;
        at_least("surf.octaves", self.surf.octaves, 1)?;
        at_least("surf.octave_layers", self.surf.octave_layers, 1)?;
        at_least("orb.n_features", self.orb.n_features, 1)?;
        within("orb.scale_factor", self.orb.scale_factor as f64, "(1, 4]")?;
        at_least("orb.n_levels", self.orb.n_levels, 1)?;
        at_least("orb.fast_threshold", self.orb.fast_threshold, 1)?;
        at_least("sift.n_octave_layers", self.sift.n_octave_layers, 1)?;
        within(
            "sift.contrast_threshold",
            self.sift.contrast_threshold,
            "(0, 1)",
        )?;
        within("sift.edge_threshold", self.sift.edge_threshold, "(0, inf)")?;
        within("sift.sigma", self.sift.sigma, "(0, 10]")?;
        Ok(())
    }
}

impl Default for ClassicalConfig {
    fn default() -> Self {
        ClassicalConfig {
            features: vec![FeatureKind::Surf, FeatureKind::Orb, FeatureKind::Sift],
            training_sets: Vec::new(),
            methods: vec![
                PoseMethod::Retrieval,
                PoseMethod::RetrievalWeighted,
                PoseMethod::Essential,
                PoseMethod::Pnp,
            ],
            words: 50,
            vocabulary_samples: 100_000,
            kmeans_iterations: 100,
            top_k: 3,
            ratio: 0.8,
            geometry: Geometry::Fundamental,
            min_inliers: 15,
            fallback: Fallback::Retrieval,
            ransac: RansacConfig::default(),
            pnp: PnpConfig::default(),
            map: MapConfig::default(),
            surf: SurfConfig::default(),
            orb: OrbConfig::default(),
            sift: SiftConfig::default(),
        }
    }
}

impl ClassicalConfig {
    pub fn extract(&self, kind: FeatureKind, image: &image::GrayImage) -> Result<Features> {
        match kind {
            FeatureKind::Surf => Ok(surf::detect_and_describe(image, &self.surf)),
            FeatureKind::Orb => cv::orb(image, &self.orb),
            FeatureKind::Sift => cv::sift(image, &self.sift),
        }
    }

    pub(super) fn feature_params(&self, kind: FeatureKind) -> serde_json::Value {
        match kind {
            FeatureKind::Surf => serde_json::to_value(&self.surf),
            FeatureKind::Orb => serde_json::to_value(&self.orb),
            FeatureKind::Sift => serde_json::to_value(&self.sift),
        }
        .expect("configs serialize")
    }
}
