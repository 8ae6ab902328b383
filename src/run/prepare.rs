//! A suite's data, ready for the methods: generated into the cache (or found there), or
//! imported and validated.

use std::collections::BTreeSet;

use anyhow::{Context, Result};

use crate::cache::{Cache, Origin, key_of};
use crate::data::generate::render_frames;
use crate::data::import::{ImportOptions, import};
use crate::data::{Dataset, manifest};
use crate::render::Mode;
use crate::scene;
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

/// The generators' own source: part of every data key, so that a change to the scenes, the
/// renderer or the trajectories renders the data again instead of reusing stale images. The
/// quadrotor scene builds on the atrium's scene code, so its key holds every file; the
/// atrium's leaves out the quadrotor-only ones (flag false), so that work on seed 002's data
/// does not render the atrium again.
const GENERATOR_SOURCE: [(&str, bool); 34] = [
    (include_str!("../scene/mod.rs"), true),
    (include_str!("../scene/atrium/mod.rs"), true),
    (include_str!("../scene/atrium/build.rs"), true),
    (include_str!("../scene/atrium/day.rs"), true),
    (include_str!("../scene/atrium/facades/mod.rs"), true),
    (include_str!("../scene/atrium/facades/openings.rs"), true),
    (include_str!("../scene/atrium/facades/painter.rs"), true),
    (include_str!("../scene/atrium/facades/style.rs"), true),
    (include_str!("../scene/atrium/furniture.rs"), true),
    (include_str!("../scene/atrium/ground.rs"), true),
    (include_str!("../scene/atrium/layout.rs"), true),
    (include_str!("../scene/atrium/people.rs"), true),
    (include_str!("../scene/quadrotor/mod.rs"), false),
    (include_str!("../scene/quadrotor/textures.rs"), false),
    (include_str!("../scene/quadrotor/views.rs"), false),
    (include_str!("../scene/texture/mod.rs"), true),
    (include_str!("../scene/texture/canvas.rs"), true),
    (include_str!("../scene/texture/colour.rs"), true),
    (include_str!("../scene/texture/decor.rs"), true),
    (include_str!("../scene/texture/glyphs.rs"), true),
    (include_str!("../scene/texture/materials.rs"), true),
    (include_str!("../scene/texture/noise.rs"), true),
    (include_str!("../render/mod.rs"), true),
    (include_str!("../render/conditions.rs"), true),
    (include_str!("../render/distort.rs"), true),
    (include_str!("../render/post.rs"), true),
    (include_str!("../render/shadow.rs"), true),
    (include_str!("../render/texture.rs"), true),
    (include_str!("../data/generate/mod.rs"), true),
    (include_str!("../data/generate/atrium.rs"), true),
    (include_str!("../data/generate/quadrotor.rs"), false),
    (include_str!("../data/manifest.rs"), true),
    (include_str!("../data/labels.rs"), false),
    (include_str!("../geometry/camera.rs"), true),
];

/// The cache key of a suite's generated data (None for imported data).
pub fn data_key(suite: &Suite) -> Option<String> {
    let source = |atrium: bool| {
        let files: String = GENERATOR_SOURCE
            .iter()
            .filter(|(_, for_atrium)| *for_atrium || !atrium)
            .map(|(text, _)| *text)
            .collect();
        blake3::hash(files.as_bytes()).to_hex().to_string()
    };
    match &suite.data {
        DataSpec::Atrium(c) => Some(key_of(&("atrium", c, suite.seed, source(true)))),
        DataSpec::Quadrotor(c) => Some(key_of(&("quadrotor", c, suite.seed, source(false)))),
        DataSpec::Import(_) => None,
    }
}

pub fn prepare(suite: &Suite, cache: &Cache, quiet: bool) -> Result<PreparedData> {
    let name = &suite.name;
    let seed = suite.seed;
    let (path, origin, rendered_splits) = match &suite.data {
        DataSpec::Import(spec) => {
            let mut dataset = import(
                spec.format,
                &spec.path,
                &ImportOptions { focal: spec.focal },
            )?;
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
                let scene = scene::atrium::build(seed);
                let (frames, captures) = config.plan(&scene, seed);
                let dataset = render_frames(
                    name,
                    &scene,
                    &captures,
                    &config.camera(),
                    &config.split_cameras(),
                    &config.jpeg(),
                    &frames,
                    out,
                    quiet,
                )?;
                manifest::write_index(&dataset, out).context("writing the manifest")?;
                Ok(())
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
                let scene = scene::quadrotor::build(seed, config.cuboid);
                let (frames, labels): (Vec<_>, Vec<_>) =
                    config.plan(&scene, seed).into_iter().unzip();
                let dataset = render_frames(
                    name,
                    &scene,
                    &[Default::default()],
                    &config.camera(),
                    &Default::default(),
                    &Default::default(),
                    &frames,
                    out,
                    quiet,
                )?;
                crate::data::labels::write_labels(out, &labels)?;
                manifest::write_index(&dataset, out).context("writing the manifest")?;
                Ok(())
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
