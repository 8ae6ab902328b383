//! Classical pipeline throughput on the atrium's medium sequence: queries per second and
//! the median milliseconds of each stage (extract, assign, retrieve, match, RANSAC, pose)
//! per feature type, with SURF's native extraction time beside OpenCV's ORB and SIFT on the
//! same images. `cargo bench --bench classical`. Uses the `cache/` of the working directory
//! (set LOCBENCH_CACHE to move it); the first run renders the data and extracts features.

use std::time::Instant;

use locbench::cache::Cache;
use locbench::classical::pipeline::{self, ClassicalConfig};
use locbench::run::prepare::prepare;
use locbench::stats::median;
use locbench::suite::Suite;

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
    let config: ClassicalConfig = suite.classical.clone().unwrap_or_default();
    println!(
        "atrium medium sequence, {} x {}, database: Real",
        data.dataset.camera.width, data.dataset.camera.height
    );
    println!(
        "{:<6} {:>9} {:>10} {:>9} {:>11} {:>9} {:>9} {:>9} {:>9}",
        "", "queries/s", "extract", "assign", "retrieve", "match", "ransac", "pose", "features"
    );
    for &feature in &config.features {
        // Extraction is cached with the features; warm the cache, then time the queries.
        pipeline::run(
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
        let start = Instant::now();
        let run = pipeline::run(
            &data.dataset,
            feature,
            "Real",
            &["real".into()],
            "medium",
            &config,
            suite.seed,
            &cache,
            true,
        )?;
        let wall = start.elapsed().as_secs_f64();
        let (bank, _) = locbench::classical::extract::split_features(
            &data.dataset,
            "medium",
            feature,
            &config,
            &cache,
            true,
        )?;
        let stage = |f: &dyn Fn(&pipeline::StageTimes) -> f64| {
            median(&run.queries.iter().map(|q| f(&q.times)).collect::<Vec<_>>()).unwrap_or(f64::NAN)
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
            "{:<6} {:>9.1} {:>8.1}ms {:>7.2}ms {:>9.2}ms {:>7.1}ms {:>7.1}ms {:>7.1}ms {:>9.0}",
            feature.name(),
            run.queries.len() as f64 / wall,
            stage(&|t| t.extract_ms),
            stage(&|t| t.assign_ms),
            stage(&|t| t.retrieve_ms),
            stage(&|t| t.match_ms),
            stage(&|t| t.ransac_ms),
            stage(&|t| t.pose_ms),
            keypoints
        );
    }
    println!(
        "medians per query; queries/s excludes extraction (cached) and uses all cores; extract = one image on one core"
    );
    Ok(())
}
