//! The classical pipeline end to end on a small rendered atrium: PnP localizes the
//! medium-coverage queries, the run is deterministic, and the map also works without depth
//! (triangulated from the training poses), as it must for data sets that have none.

use std::path::Path;

use locbench::cache::Cache;
use locbench::classical::pipeline::{self, ClassicalConfig, ClassicalRun, FeatureKind, PoseMethod};
use locbench::geometry::{position_error, rotation_error_deg};
use locbench::run::prepare::prepare;
use locbench::suite::Suite;

const SUITE: &str = r#"
name = "classical-test"
seed = 11
sequences = ["medium"]
[data.atrium]
width = 320
height = 240
real = 90
medium = 8
low = 1
diverge_medium = 0
diverge_low = 0
pedestrians = false
# Queries taken on the training day with the training camera: this test is about the map.
[data.atrium.capture.medium]
[[training_sets]]
name = "Real"
splits = ["real"]
"#;

fn config() -> ClassicalConfig {
    ClassicalConfig {
        features: vec![FeatureKind::Sift],
        methods: vec![PoseMethod::Retrieval, PoseMethod::Pnp, PoseMethod::PnpDepth],
        vocabulary_samples: 20_000,
        top_k: 5,
        ..Default::default()
    }
}

/// Queries that `method` put within 0.5 m and 5 degrees.
fn good(run: &ClassicalRun, method: PoseMethod) -> usize {
    run.queries
        .iter()
        .filter(|q| {
            let e = q.estimates.iter().find(|e| e.method == method).unwrap();
            !e.fallback
                && e.pose.is_some_and(|p| {
                    position_error(&q.ground_truth, &p) <= 0.5
                        && rotation_error_deg(&q.ground_truth, &p) <= 5.0
                })
        })
        .count()
}

fn without_times(run: &ClassicalRun) -> String {
    let mut run = run.clone();
    run.queries
        .iter_mut()
        .for_each(|q| q.times = Default::default());
    serde_json::to_string(&run).unwrap()
}

/// The cache key of a SIFT run on Real against the medium sequence.
fn sift_medium_key(d: &locbench::data::Dataset, config: &ClassicalConfig, seed: u64) -> String {
    pipeline::run_key(
        d,
        FeatureKind::Sift,
        &["real".into()],
        "medium",
        config,
        seed,
    )
}

#[test]
fn pnp_localizes_medium_queries_deterministically_on_a_triangulated_and_a_depth_map() {
    let dir = tempfile::tempdir().unwrap();
    let suite = Suite::parse(SUITE, Path::new("classical-test.toml")).unwrap();
    let cache = Cache::new(dir.path().join("cache"));
    let data = prepare(&suite, &cache, true).unwrap();
    let config = config();
    let run = || {
        pipeline::run(
            &data.dataset,
            FeatureKind::Sift,
            "Real",
            &["real".into()],
            "medium",
            &config,
            suite.seed,
            &cache,
            true,
        )
        .unwrap()
    };
    let first = run();
    assert_eq!(first.queries.len(), 8);
    let pnp = good(&first, PoseMethod::Pnp);
    let pnp_depth = good(&first, PoseMethod::PnpDepth);
    println!(
        "pnp on a triangulated map: {pnp}/8 within 0.5 m, 5 deg; on the depth map: {pnp_depth}/8; retrieval: {}/8",
        good(&first, PoseMethod::Retrieval)
    );
    assert!(
        pnp >= 5,
        "pnp on the triangulated map localized only {pnp} of 8"
    );
    assert!(
        pnp_depth >= 6,
        "pnp-depth localized only {pnp_depth} of 8 medium queries"
    );
    // Every query gets an estimate from every method; matches and inliers per retrieved image.
    for q in &first.queries {
        assert_eq!(q.estimates.len(), 3);
        assert_eq!(q.retrieved.len(), 5);
        assert_eq!(q.matches.len(), 5);
        assert!(q.inliers.iter().zip(&q.matches).all(|(i, m)| i <= m));
        // Table 3 counts RANSAC's inliers of the images that pass the two-view check only.
        for (&counted, &ransac) in q.inliers.iter().zip(&q.ransac_inliers) {
            let verified = ransac >= config.min_inliers;
            assert_eq!(counted, if verified { ransac } else { 0 });
        }
    }
    // The rendered data has depth, so every query has its ground truth; the queries are
    // taken on the training day with the training camera, so nearly all verified inliers are
    // right, and the truth says so (a wrong lift or pose convention would put them at 0).
    let truths: Vec<_> = first
        .queries
        .iter()
        .flat_map(|q| q.truth.clone().unwrap())
        .collect();
    assert_eq!(truths.len(), 8 * 5);
    let (inliers, right): (usize, usize) = first
        .queries
        .iter()
        .flat_map(|q| q.inliers.iter().zip(q.truth.as_ref().unwrap()))
        .fold((0, 0), |(a, b), (i, t)| (a + i, b + t.right_inliers));
    assert!(inliers > 0 && right <= inliers);
    assert!(
        right as f64 >= 0.8 * inliers as f64,
        "{right} of {inliers} inliers right"
    );
    assert!(truths.iter().all(|t| (0.0..=1.0).contains(&t.overlap)));
    // The verdict is a stage of its own in the per-query log, beside the others.
    let log = dir.path().join("classical.csv");
    locbench::classical::log::write_csv(&first, &log).unwrap();
    let mut rows = csv::Reader::from_path(&log).unwrap();
    let column = rows.headers().unwrap().iter().position(|h| h == "truth_ms");
    let column = column.expect("a truth_ms column");
    let logged: Vec<f64> = rows
        .records()
        .map(|r| r.unwrap()[column].parse().unwrap())
        .collect();
    let timed: Vec<f64> = first
        .queries
        .iter()
        .flat_map(|q| std::iter::repeat_n(q.times.truth_ms, q.estimates.len()))
        .collect();
    assert_eq!(logged.len(), timed.len());
    assert!(
        logged
            .iter()
            .zip(&timed)
            .all(|(l, t)| (l - t).abs() <= 0.005)
    );
    assert!(
        timed.iter().all(|&t| t > 0.0),
        "every query's verdict timed"
    );

    // Seeded and cached: a second run (features, words and map from the cache) and a run
    // from a fresh cache give the same records.
    assert_eq!(without_times(&first), without_times(&run()));
    let fresh = Cache::new(dir.path().join("fresh"));
    let again = pipeline::run(
        &data.dataset,
        FeatureKind::Sift,
        "Real",
        &["real".into()],
        "medium",
        &config,
        suite.seed,
        &fresh,
        true,
    )
    .unwrap();
    assert_eq!(without_times(&first), without_times(&again));

    // The same images under another root (the data or the cache moved): the same key, so
    // nothing is computed again; another image in a query's place: another key.
    let moved_root = dir.path().join("moved");
    std::os::unix::fs::symlink(&data.dataset.root, &moved_root).unwrap();
    let mut moved = data.dataset.clone();
    moved.root = moved_root;
    let key = |d: &locbench::data::Dataset| sift_medium_key(d, &config, suite.seed);
    assert_eq!(key(&moved), key(&data.dataset));
    let mut swapped = data.dataset.clone();
    let first_query = swapped
        .frames
        .iter()
        .position(|f| f.split == "medium")
        .unwrap();
    let other = swapped
        .frames
        .iter()
        .find(|f| f.split == "real")
        .unwrap()
        .image
        .clone();
    swapped.frames[first_query].image = other;
    assert_ne!(key(&swapped), key(&data.dataset));
    // The ground truth's verdicts read the depth images: other depth, another run; none, too.
    let mut other_depth = data.dataset.clone();
    let real_depth = other_depth
        .frames
        .iter()
        .find(|f| f.split == "real")
        .unwrap();
    other_depth.frames[first_query].depth = real_depth.depth.clone();
    assert_ne!(key(&other_depth), key(&data.dataset));
    let mut no_depth = data.dataset.clone();
    no_depth.frames[first_query].depth = None;
    assert_ne!(key(&no_depth), key(&data.dataset));

    // The same images at other training poses (a user who fixed their poses): the maps are
    // built again at the new poses, not read back from the cache.
    let maps = || {
        std::fs::read_dir(dir.path().join("cache/map"))
            .unwrap()
            .count()
    };
    assert_eq!(maps(), 2, "a triangulated map and one from depth");
    let mut shifted = data.dataset.clone();
    for f in shifted.frames.iter_mut().filter(|f| f.split == "real") {
        f.pose.position.x += 1.0;
    }
    pipeline::run(
        &shifted,
        FeatureKind::Sift,
        "Real",
        &["real".into()],
        "medium",
        &config,
        suite.seed,
        &cache,
        true,
    )
    .unwrap();
    assert_eq!(maps(), 4, "both maps built again at the shifted poses");

    // The same images without depth: pnp gives the same poses (its map never read depth),
    // pnp-depth is refused with the image that lacks it.
    let mut no_depth = data.dataset.clone();
    no_depth.frames.iter_mut().for_each(|f| f.depth = None);
    let run_without_depth = |methods| {
        pipeline::run(
            &no_depth,
            FeatureKind::Sift,
            "Real",
            &["real".into()],
            "medium",
            &ClassicalConfig {
                methods,
                ..config.clone()
            },
            suite.seed,
            &cache,
            true,
        )
    };
    let triangulated = run_without_depth(vec![PoseMethod::Retrieval, PoseMethod::Pnp]).unwrap();
    let pose_of = |run: &ClassicalRun| -> Vec<_> {
        run.queries
            .iter()
            .map(|q| {
                q.estimates
                    .iter()
                    .find(|e| e.method == PoseMethod::Pnp)
                    .unwrap()
                    .pose
            })
            .collect()
    };
    assert_eq!(pose_of(&triangulated), pose_of(&first));
    let e = run_without_depth(vec![PoseMethod::PnpDepth])
        .unwrap_err()
        .to_string();
    assert!(e.contains("pnp-depth") && e.contains(".png"), "{e}");
}

/// Queries taken with another camera (wider, another size, barrel distortion) and stored as
/// JPEG: their keypoints are moved into the training camera, so PnP localizes them as well
/// as same-camera queries, and far better than when they are taken for the main camera's.
#[test]
fn queries_of_another_camera_localize_through_their_own_camera() {
    use std::collections::BTreeMap;

    use locbench::data::generate::atrium::AtriumConfig;
    use locbench::data::generate::render_frames;
    use locbench::data::manifest;
    use locbench::geometry::Camera;

    let dir = tempfile::tempdir().unwrap();
    let seed = 11;
    let atrium = AtriumConfig {
        width: 320,
        height: 240,
        real: 90,
        medium: 8,
        low: 1,
        diverge_medium: 0,
        diverge_low: 0,
        pedestrians: false,
        // The training day's light, so that only the camera differs.
        capture: BTreeMap::new(),
        ..Default::default()
    };
    let scene = locbench::scene::atrium::build(seed);
    let (frames, captures) = atrium.plan(&scene, seed);
    let frames: Vec<_> = frames
        .into_iter()
        .filter(|f| f.split == "real" || f.split == "medium")
        .collect();
    let query = Camera {
        k1: -0.12,
        k2: 0.01,
        ..Camera::from_hfov(360, 270, 68.0)
    };
    let cameras = BTreeMap::from([("medium".to_string(), query.clone())]);
    let jpeg = BTreeMap::from([("medium".to_string(), 92u8)]);
    let out = dir.path().join("data");
    let rendered = render_frames(
        "t",
        &scene,
        &captures,
        &atrium.camera(),
        &cameras,
        &jpeg,
        &frames,
        &out,
        true,
    )
    .unwrap();
    manifest::write_index(&rendered, &out).unwrap();
    let dataset = manifest::read(&out).unwrap();
    assert_eq!(dataset.split_cameras, cameras);
    let q = dataset.split("medium").next().unwrap();
    assert_eq!(q.image.extension().unwrap(), "jpg");
    let bytes = std::fs::read(dataset.image_path(q)).unwrap();
    assert_eq!(&bytes[..2], &[0xFF, 0xD8], "not a JPEG file");
    assert_eq!(image::open(dataset.image_path(q)).unwrap().width(), 360);
    let t = dataset.split("real").next().unwrap();
    assert_eq!(t.image.extension().unwrap(), "png");

    let config = ClassicalConfig {
        methods: vec![PoseMethod::Pnp],
        ..config()
    };
    let cache = Cache::new(dir.path().join("cache"));
    let run = |d: &locbench::data::Dataset| {
        pipeline::run(
            d,
            FeatureKind::Sift,
            "Real",
            &["real".into()],
            "medium",
            &config,
            seed,
            &cache,
            true,
        )
        .unwrap()
    };
    let own = good(&run(&dataset), PoseMethod::Pnp);
    // The same images taken for the main camera's: wrong intrinsics, wrong poses.
    let mut assumed = dataset.clone();
    assumed.split_cameras.clear();
    let wrong = good(&run(&assumed), PoseMethod::Pnp);
    println!("pnp with the queries' camera: {own}/8, with the main camera's: {wrong}/8");
    assert!(own >= 5, "pnp localized only {own} of 8");
    assert!(wrong < own, "{wrong} vs {own}");
    let key = |d: &locbench::data::Dataset| sift_medium_key(d, &config, seed);
    assert_ne!(key(&dataset), key(&assumed));

    // A training split with its own camera is refused.
    let e = pipeline::run(
        &dataset,
        FeatureKind::Sift,
        "Low",
        &["medium".into()],
        "real",
        &config,
        seed,
        &cache,
        true,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("medium") && e.contains("own camera"), "{e}");
}
