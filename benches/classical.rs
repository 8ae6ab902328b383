//! Where the classical pipeline's time goes on the atrium's medium sequence (issue 34), per
//! feature type:
//! - per query: queries per second and the median milliseconds of each stage (extract,
//!   assign, retrieve, match, RANSAC, the ground truth's verdict on the matches, pose), SURF's
//!   native extraction beside OpenCV's ORB and SIFT on the same images;
//! - the pose step split by method;
//! - the database side, each part timed here without the cache: the training images'
//!   features (the sum of one core's milliseconds per image, as extracted), the k-means
//!   vocabulary, the histograms, the triangulated map and the depth map.
//!
//! It also prints, per feature type, one `per query:` line for `benches/classical_cv2.py`, the
//! OpenCV peer: the wall time per query as a user runs it (the queries' extraction on all
//! cores, then the queries on all cores, the database read from the cache beforehand, as the
//! peer builds its own before its loop), each stage's median, the mean matches and inliers
//! per retrieved image, and PnP's share localized and median position error. Those queries
//! run without the depth images unless a method needs them: the peer has no ground truth to
//! judge its matches by.
//!
//! `cargo bench --bench classical` (CLASSICAL_BENCH_FEATURES=orb,sift picks feature types,
//! CLASSICAL_BENCH_METHODS=pnp the pose methods).
//! Uses the `cache/` of the working directory (set LOCBENCH_CACHE to move it); the first
//! run renders the data, extracts the features and runs every query once to fill the cache.

use std::time::Instant;

use locbench::cache::Cache;
use locbench::classical::database::database;
use locbench::classical::features::Features;
use locbench::classical::map;
use locbench::classical::pipeline::{self, ClassicalConfig};
use locbench::classical::vocabulary::Vocabulary;
use locbench::run::prepare::prepare;
use locbench::stats::median;
use locbench::suite::Suite;
use rayon::prelude::*;

const SUITE: &str = r#"
name = "bench-classical"
seed = 2018
sequences = ["medium"]
[data.atrium]
diverge_medium = 0
diverge_low = 0
[[training_sets]]
name = "Real"
splits = ["real"]
[classical]
"#;

fn main() -> anyhow::Result<()> {
    let suite = Suite::parse(SUITE, std::path::Path::new("benches/classical.rs"))?;
    let cache = Cache::from_env();
    let data = prepare(&suite, &cache, false)?;
    let mut config: ClassicalConfig = suite.classical.clone().unwrap_or_default();
    if let Ok(names) = std::env::var("CLASSICAL_BENCH_FEATURES") {
        let wanted: Vec<&str> = names.split(',').collect();
        config
            .features
            .retain(|f| wanted.iter().any(|w| w.eq_ignore_ascii_case(f.name())));
    }
    if let Ok(names) = std::env::var("CLASSICAL_BENCH_METHODS") {
        let wanted: Vec<&str> = names.split(',').collect();
        config
            .methods
            .retain(|m| wanted.iter().any(|w| w.eq_ignore_ascii_case(m.name())));
    }
    println!("data: {}", data.dataset.root.display());
    println!(
        "atrium medium sequence, {} x {}, database: Real",
        data.dataset.camera.width, data.dataset.camera.height
    );
    println!(
        "{:<6} {:>9} {:>10} {:>9} {:>11} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "",
        "queries/s",
        "extract",
        "assign",
        "retrieve",
        "match",
        "ransac",
        "truth",
        "pose",
        "features"
    );
    // The peer has no ground truth to judge its matches by: the timed queries run without the
    // depth images where no pose method needs them, so that both sides do the same steps.
    let mut same_steps = data.dataset.clone();
    if !config.methods.contains(&pipeline::PoseMethod::PnpDepth) {
        same_steps.frames.iter_mut().for_each(|f| f.depth = None);
    }
    for &feature in &config.features {
        // Extraction is cached with the features; warm the cache (and time the stages, the
        // ground truth's among them), then time the queries.
        let judged = pipeline::run(
            &data.dataset,
            feature,
            "Real",
            &["real".into()],
            "medium",
            &config,
            suite.seed,
            &cache,
            false,
        )?;
        // The queries alone, as the peer times its loop: the database read beforehand.
        let db = database(
            &same_steps,
            feature,
            &["real".into()],
            &config,
            suite.seed,
            &cache,
            true,
        )?;
        let (bank, _) = locbench::classical::extract::split_features(
            &same_steps,
            "medium",
            feature,
            &config,
            &cache,
            true,
        )?;
        let start = Instant::now();
        let queries =
            pipeline::localize_sequence(&same_steps, &db, "medium", &bank, &config, "", true)?;
        let wall = start.elapsed().as_secs_f64();
        let stage = |f: &dyn Fn(&pipeline::StageTimes) -> f64| {
            let times: Vec<f64> = judged.queries.iter().map(|q| f(&q.times)).collect();
            median(&times).unwrap_or(f64::NAN)
        };
        let keypoints = median(
            &bank
                .features
                .iter()
                .map(|f| f.keypoints.len() as f64)
                .collect::<Vec<_>>(),
        )
        .unwrap_or(0.0);
        println!(
            "{:<6} {:>9.1} {:>8.1}ms {:>7.2}ms {:>9.2}ms {:>7.1}ms {:>7.1}ms {:>7.1}ms {:>7.1}ms {:>9.0}",
            feature.name(),
            queries.len() as f64 / wall,
            stage(&|t| t.extract_ms),
            stage(&|t| t.assign_ms),
            stage(&|t| t.retrieve_ms),
            stage(&|t| t.match_ms),
            stage(&|t| t.ransac_ms),
            stage(&|t| t.truth_ms),
            stage(&|t| t.pose_ms),
            keypoints
        );
        let per_method: Vec<String> = config
            .methods
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let ms = judged
                    .queries
                    .iter()
                    .filter_map(|q| q.times.method_ms.get(i).copied())
                    .collect::<Vec<_>>();
                format!("{} {:.1}ms", m.name(), median(&ms).unwrap_or(f64::NAN))
            })
            .collect();
        println!("{:<6} pose by method: {}", "", per_method.join(", "));
        let extract_wall = query_extraction_seconds(&data.dataset, "medium", feature, &config)?;
        println!(
            "{} per query: {}",
            feature.name(),
            peer_figures(&queries, &config, (extract_wall + wall) * 1e3)
        );
    }
    println!(
        "medians per query; queries/s excludes extraction (cached) and uses all cores; extract = one image on one core; truth = the ground truth's verdict on the matches, left out of queries/s and the per-query lines where no method needs depth"
    );
    for &feature in &config.features {
        database_side(&data.dataset, feature, &config, suite.seed, &cache)?;
    }
    Ok(())
}

/// Seconds to extract every image of `split` on all cores, as the pipeline does without the
/// cache.
fn query_extraction_seconds(
    dataset: &locbench::data::Dataset,
    split: &str,
    feature: locbench::classical::config::FeatureKind,
    config: &ClassicalConfig,
) -> anyhow::Result<f64> {
    let frames: Vec<_> = dataset.split(split).collect();
    let (_, s) = seconds(|| {
        frames
            .par_iter()
            .map(|f| {
                let image = image::open(dataset.image_path(f))?.to_luma8();
                config.extract(feature, &image)
            })
            .collect::<anyhow::Result<Vec<_>>>()
    })?;
    Ok(s)
}

/// The figures `benches/classical_cv2.py` compares, as `name=value` pairs.
fn peer_figures(
    queries: &[pipeline::QueryRecord],
    config: &ClassicalConfig,
    wall_ms: f64,
) -> String {
    let n = queries.len().max(1) as f64;
    let mean = |v: Vec<f64>| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let matches = mean(
        queries
            .iter()
            .flat_map(|q| q.matches.iter().map(|&m| m as f64))
            .collect(),
    );
    let inliers = mean(
        queries
            .iter()
            .flat_map(|q| q.inliers.iter().map(|&m| m as f64))
            .collect(),
    );
    let pnp = config
        .methods
        .iter()
        .position(|m| *m == pipeline::PoseMethod::Pnp);
    let errors: Vec<f64> = queries
        .iter()
        .filter_map(|q| {
            let e = &q.estimates[pnp?];
            let pose = e.pose.filter(|_| !e.fallback)?;
            Some(locbench::geometry::position_error(&pose, &q.ground_truth))
        })
        .collect();
    let stage = |f: &dyn Fn(&pipeline::StageTimes) -> f64| {
        median(&queries.iter().map(|q| f(&q.times)).collect::<Vec<_>>()).unwrap_or(f64::NAN)
    };
    let pnp_ms = stage(&|t| {
        pnp.and_then(|i| t.method_ms.get(i).copied())
            .unwrap_or(f64::NAN)
    });
    format!(
        "wall_ms={:.2} matches={matches:.2} inliers={inliers:.2} localized={:.3} pnp_median_m={:.4} extract_ms={:.2} assign_ms={:.2} retrieve_ms={:.3} match_ms={:.2} ransac_ms={:.2} pnp_ms={pnp_ms:.2}",
        wall_ms / n,
        errors.len() as f64 / n,
        median(&errors).unwrap_or(f64::NAN),
        stage(&|t| t.extract_ms),
        stage(&|t| t.assign_ms),
        stage(&|t| t.retrieve_ms),
        stage(&|t| t.match_ms),
        stage(&|t| t.ransac_ms),
    )
}

fn seconds<T>(f: impl FnOnce() -> anyhow::Result<T>) -> anyhow::Result<(T, f64)> {
    let start = Instant::now();
    let out = f()?;
    Ok((out, start.elapsed().as_secs_f64()))
}

/// The database's parts for one feature type, each timed on all cores without the cache.
fn database_side(
    dataset: &locbench::data::Dataset,
    feature: locbench::classical::config::FeatureKind,
    config: &ClassicalConfig,
    seed: u64,
    cache: &Cache,
) -> anyhow::Result<()> {
    let (bank, _) = locbench::classical::extract::split_features(
        dataset, "real", feature, config, cache, true,
    )?;
    let frames: Vec<_> = dataset.split("real").collect();
    let refs: Vec<&Features> = bank.features.iter().collect();
    let (vocabulary, kmeans) = seconds(|| {
        Vocabulary::train(
            &refs,
            config.words,
            config.vocabulary_samples,
            config.kmeans_iterations,
            seed,
        )
    })?;
    let (_, histograms) = seconds(|| {
        Ok(bank
            .features
            .par_iter()
            .map(|f| vocabulary.histogram(&f.descriptors))
            .collect::<Vec<_>>())
    })?;
    let build = |depth: bool| {
        seconds(|| {
            map::build(
                dataset,
                &frames,
                &bank.features,
                config.ratio,
                &config.ransac,
                &config.map,
                depth,
            )
        })
    };
    let (triangulated, triangulate_s) = build(false)?;
    let (depth_map, depth_s) = build(true)?;
    println!(
        "{} database, {} training images: features {:.1} s on one core ({:.0} ms each), k-means {:.2} s, histograms {:.3} s, triangulated map {:.2} s ({} points), depth map {:.2} s ({} points)",
        feature.name(),
        frames.len(),
        bank.extract_ms.iter().sum::<f64>() / 1e3,
        median(&bank.extract_ms).unwrap_or(f64::NAN),
        kmeans,
        histograms,
        triangulate_s,
        triangulated.len(),
        depth_s,
        depth_map.len()
    );
    Ok(())
}
