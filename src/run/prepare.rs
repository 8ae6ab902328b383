//! A suite's data, ready for the methods: generated into the cache (or found there), or
//! imported and validated.

use std::collections::BTreeSet;

use anyhow::{Context, Result};

use crate::cache::{Cache, Origin};
use crate::data::generate::{atrium, quadrotor};
use crate::data::import::import;
use crate::data::{Dataset, manifest};
use crate::render::Mode;
use crate::suite::{DataSpec, Suite};

pub struct PreparedData {
    pub dataset: Dataset,
    /// Splits rendered in `model` mode (counted as rendered, not real, in Table 1).
    pub rendered_splits: BTreeSet<String>,
    /// Whether the data came from the cache (None: imported).
    pub origin: Option<Origin>,
}

/// Cache stage name of generated data sets.
pub const STAGE: &str = "data";

/// The cache key of a suite's generated data (None for imported data).
pub fn data_key(suite: &Suite) -> Option<String> {
    match &suite.data {
        DataSpec::Atrium(c) => Some(atrium::key(c, suite.seed)),
        DataSpec::Quadrotor(c) => Some(quadrotor::key(c, suite.seed)),
        DataSpec::Import(_) => None,
    }
}

pub fn prepare(suite: &Suite, cache: &Cache, quiet: bool) -> Result<PreparedData> {
    let name = &suite.name;
    let seed = suite.seed;
    let (path, origin, rendered_splits) = match &suite.data {
        DataSpec::Import(spec) => {
            let mut dataset = import(spec.format, &spec.path, &spec.options())?;
            apply_random_splits(suite, &mut dataset)?;
            suite
                .check_splits(&split_names(&dataset))
                .context("the suite does not fit its data")?;
            return Ok(PreparedData {
                dataset,
                rendered_splits: BTreeSet::new(),
                origin: None,
            });
        }
        DataSpec::Atrium(config) => {
            let key = data_key(suite).expect("generated");
            let (path, origin) = cache.get_or_build(STAGE, &key, |out| {
                atrium::generate(config, name, seed, out, quiet)
            })?;
            let rendered = config
                .splits()
                .into_iter()
                .filter(|(_, m)| *m == Mode::Model)
                .map(|(s, _)| s)
                .collect();
            (path, origin, rendered)
        }
        DataSpec::Quadrotor(config) => {
            let key = data_key(suite).expect("generated");
            let (path, origin) = cache.get_or_build(STAGE, &key, |out| {
                quadrotor::generate(config, name, seed, out, quiet)
            })?;
            (path, origin, BTreeSet::new())
        }
    };
    let mut dataset = manifest::read(&path)?;
    dataset.name = name.clone();
    apply_random_splits(suite, &mut dataset)?;
    Ok(PreparedData {
        dataset,
        rendered_splits,
        origin: Some(origin),
    })
}

/// Divides the frames of each `[[random_splits]]` entry's split at random (seeded by the
/// suite), keeping the frames' order within each part.
fn apply_random_splits(suite: &Suite, dataset: &mut Dataset) -> Result<()> {
    use rand::seq::SliceRandom;
    for r in &suite.random_splits {
        let mut members: Vec<usize> = (0..dataset.frames.len())
            .filter(|&i| dataset.frames[i].split == r.from)
            .collect();
        anyhow::ensure!(
            !members.is_empty(),
            "random_splits: the data has no split {:?}",
            r.from
        );
        members.shuffle(&mut crate::data::generate::item_rng(suite.seed, &r.from, 0));
        let n_train = ((members.len() as f64) * r.train_fraction).round() as usize;
        for (k, &i) in members.iter().enumerate() {
            dataset.frames[i].split = match k < n_train {
                true => r.train.clone(),
                false => r.test.clone(),
            };
        }
        // The frames keep the camera that took them.
        if let Some(camera) = dataset.split_cameras.remove(&r.from) {
            for split in [&r.train, &r.test] {
                dataset.split_cameras.insert(split.clone(), camera.clone());
            }
        }
    }
    Ok(())
}

pub fn split_names(dataset: &Dataset) -> Vec<String> {
    dataset
        .split_counts()
        .keys()
        .map(|s| s.to_string())
        .collect()
}
