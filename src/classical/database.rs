//! A training database for one feature type: the training splits' features, the vocabulary
//! (k-means, cached), every image's word histogram, and the sparse maps the PnP methods use
//! (cached).

use anyhow::Result;
use rayon::prelude::*;

use super::config::{ClassicalConfig, FeatureKind, PoseMethod};
use super::extract::split_features;
use super::features::Features;
use super::map::{self, SparseMap};
use super::vocabulary::Vocabulary;
use crate::cache::Cache;
use crate::data::{Dataset, Frame};

/// A training database for one feature type: its frames' features, word histograms and
/// the sparse maps that the PnP methods use (triangulated for `pnp`, from depth for
/// `pnp-depth`).
pub struct Database<'a> {
    pub(super) frames: Vec<&'a Frame>,
    pub(super) features: Vec<Features>,
    pub(super) vocabulary: Vocabulary,
    pub(super) histograms: Vec<Vec<f64>>,
    pub(super) map: Option<SparseMap>,
    pub(super) depth_map: Option<SparseMap>,
}

pub fn database<'a>(
    dataset: &'a Dataset,
    feature: FeatureKind,
    splits: &[String],
    config: &ClassicalConfig,
    seed: u64,
    cache: &Cache,
    quiet: bool,
) -> Result<Database<'a>> {
    if config.methods.contains(&PoseMethod::PnpDepth)
        && let Some(f) = splits
            .iter()
            .flat_map(|s| dataset.split(s))
            .find(|f| f.depth.is_none())
    {
        anyhow::bail!(
            "method pnp-depth needs a depth image for every training image, and {} has none (pnp triangulates its map from the images and their poses instead)",
            f.image.display()
        );
    }
    // The map and the two-view geometry take training keypoints in the main camera's pixels.
    if let Some(split) = splits
        .iter()
        .find(|s| dataset.camera_of(s) != &dataset.camera)
    {
        anyhow::bail!(
            "training split {split} was taken with its own camera; the classical pipeline needs its training images taken with the data set's camera (queries may have their own)"
        );
    }
    let mut frames = Vec::new();
    let mut features = Vec::new();
    let mut keys = Vec::new();
    for split in splits {
        let (bank, key) = split_features(dataset, split, feature, config, cache, quiet)?;
        frames.extend(dataset.split(split));
        features.extend(bank.features);
        keys.push(key);
    }
    let refs: Vec<&Features> = features.iter().collect();
    let vocabulary = Vocabulary::train_cached(
        cache,
        &keys,
        &refs,
        config.words,
        config.vocabulary_samples,
        config.kmeans_iterations,
        seed,
    )?;
    let histograms = features
        .par_iter()
        .map(|f| vocabulary.histogram(&f.descriptors))
        .collect();
    let sparse_map = |from_depth: bool| -> Result<Option<SparseMap>> {
        let method = if from_depth {
            PoseMethod::PnpDepth
        } else {
            PoseMethod::Pnp
        };
        if !config.methods.contains(&method) {
            return Ok(None);
        }
        let m = map::build_cached(
            cache,
            &keys,
            dataset,
            &frames,
            &features,
            config.ratio,
            &config.ransac,
            &config.map,
            from_depth,
        )?;
        Ok(Some(m))
    };
    let map = sparse_map(false)?;
    let depth_map = sparse_map(true)?;
    Ok(Database {
        frames,
        features,
        vocabulary,
        histograms,
        map,
        depth_map,
    })
}
