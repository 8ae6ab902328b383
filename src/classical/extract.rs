//! The features stage: the features of one split's images, extracted on all cores and cached
//! per feature type and its parameters, with each image's extraction time.

use std::time::Instant;

use anyhow::{Context, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::config::{ClassicalConfig, FeatureKind};
use super::features::Features;
use crate::cache::{Cache, key_of};
use crate::data::{Dataset, Frame};
use crate::io::{read_postcard, write_postcard};
use crate::progress::progress_bar;

/// Cache stage of a split's features.
pub const FEATURES_STAGE: &str = "features";

/// Features of a list of frames, with the extraction time of each in milliseconds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FeatureBank {
    pub features: Vec<Features>,
    pub extract_ms: Vec<f64>,
}

/// Features of one split, from the cache or extracted on all cores.
pub fn split_features(
    dataset: &Dataset,
    split: &str,
    kind: FeatureKind,
    config: &ClassicalConfig,
    cache: &Cache,
    quiet: bool,
) -> Result<(FeatureBank, String)> {
    let frames: Vec<&Frame> = dataset.split(split).collect();
    let images: Vec<String> = frames.iter().map(|f| image_digest(dataset, f)).collect();
    let code = crate::cache::code_digest(module_path!());
    let key = key_of(&(&images, kind, config.feature_params(kind), code));
    let (path, _) = cache.get_or_build(FEATURES_STAGE, &key, |out| {
        let bar = progress_bar(
            frames.len() as u64,
            &format!("{} {split}", kind.name()),
            quiet,
        );
        let extracted: Vec<(Features, f64)> = frames
            .par_iter()
            .map(|f| {
                let path = dataset.image_path(f);
                let start = Instant::now();
                let image = image::open(&path)
                    .with_context(|| format!("reading {}", path.display()))?
                    .to_luma8();
                let features = config
                    .extract(kind, &image)
                    .with_context(|| format!("{} features of {}", kind.name(), path.display()))?;
                bar.inc(1);
                Ok((features, start.elapsed().as_secs_f64() * 1e3))
            })
            .collect::<Result<_>>()?;
        bar.finish_and_clear();
        let (features, extract_ms) = extracted.into_iter().unzip();
        write_postcard(
            &out.join("features.bin"),
            &FeatureBank {
                features,
                extract_ms,
            },
        )
    })?;
    Ok((read_postcard(&path.join("features.bin"))?, key))
}

/// An image by its content, so that a key holds wherever the data or the cache lie.
pub(super) fn image_digest(dataset: &Dataset, frame: &Frame) -> String {
    crate::cache::content_digest(&dataset.image_path(frame))
}
