//! Suites as plans of jobs: the atrium suite's plan, shards that share the work out without
//! loss, a sharded run merged into the same results as a whole one, a second run served from
//! the cache, and suites refused before any work with the file, line and field.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

use locbench::run::plan::{JobKind, Plan};
use locbench::suite::Suite;

mod common;

use common::bench;

fn suite_file(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("suites")
        .join(name)
}

#[test]
fn the_atrium_plan_trains_each_distinct_set_once_and_starts_augmented_sets_from_real() {
    let suite = Suite::load(&suite_file("atrium.toml")).unwrap();
    let plan = Plan::new(&suite);
    let count = |f: fn(&JobKind) -> bool| plan.jobs.iter().filter(|j| f(&j.kind)).count();
    assert!(suite.learned.iter().all(|l| l.repeats == 2));
    // 3 features x 1 database x 2 sequences.
    assert_eq!(count(|k| matches!(k, JobKind::Classical { .. })), 6);
    // Per network and repeat: Real once (the same splits for both sequences), the four
    // other sets per sequence.
    assert_eq!(
        count(|k| matches!(k, JobKind::Train { .. })),
        2 * 2 * (1 + 4 * 2)
    );
    // 2 networks x 2 repeats x 5 sets x 2 sequences.
    assert_eq!(count(|k| matches!(k, JobKind::Predict { .. })), 40);
    for (i, job) in plan.jobs.iter().enumerate() {
        assert!(
            job.deps.iter().all(|&d| d < i),
            "{} runs after its deps",
            job.name
        );
        if let JobKind::Train {
            set, init, repeat, ..
        } = &job.kind
        {
            // A repeat starts from the same repeat on Real.
            let r = *repeat;
            match init {
                None => assert_eq!(set, "Real", "{}", job.name),
                Some(j) => assert!(
                    matches!(&plan.jobs[*j].kind, JobKind::Train { set, repeat, .. } if set == "Real" && *repeat == r),
                    "{} starts from Real",
                    job.name
                ),
            }
        }
        if let JobKind::Predict { train, repeat, .. } = &job.kind {
            assert!(
                matches!(plan.jobs[*train].kind, JobKind::Train { repeat: r, .. } if r == *repeat)
            );
        }
    }
    assert!(matches!(plan.jobs.last().unwrap().kind, JobKind::Report));
    // Repeats say how a suite is measured, not what it measures: the hash ignores them.
    let mut once = suite.clone();
    for l in &mut once.learned {
        l.repeats = 1;
    }
    assert_eq!(once.hash(), suite.hash());
}

#[test]
fn shards_share_every_job_out_and_keep_their_dependencies() {
    let suite = Suite::load(&suite_file("atrium.toml")).unwrap();
    let plan = Plan::new(&suite);
    let work: BTreeSet<usize> = plan
        .jobs
        .iter()
        .enumerate()
        .filter(|(_, j)| matches!(j.kind, JobKind::Classical { .. } | JobKind::Predict { .. }))
        .map(|(i, _)| i)
        .collect();
    for n in 1..=5 {
        let shards: Vec<BTreeSet<usize>> = (1..=n).map(|i| plan.shard(i, n)).collect();
        for &w in &work {
            let holders = shards.iter().filter(|s| s.contains(&w)).count();
            assert_eq!(
                holders, 1,
                "job {} in {holders} of {n} shards",
                plan.jobs[w].name
            );
        }
        for s in &shards {
            for &i in s {
                assert!(plan.jobs[i].deps.iter().all(|d| s.contains(d)));
                assert!(!matches!(plan.jobs[i].kind, JobKind::Report));
            }
        }
        let sizes: Vec<usize> = shards
            .iter()
            .map(|s| s.iter().filter(|i| work.contains(i)).count())
            .collect();
        assert!(
            sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 6,
            "{n} shards: {sizes:?}"
        );
    }
}

#[test]
fn a_classical_run_on_a_database_another_run_builds_waits_for_it_in_the_queue_and_its_shard() {
    let suite = Suite::load(&suite_file("atrium.toml")).unwrap();
    let plan = Plan::new(&suite);
    let classical = |feature: &str, sequence: &str| {
        plan.jobs
            .iter()
            .position(|j| {
                matches!(&j.kind, JobKind::Classical { feature: f, set, sequence: s }
                    if f.name() == feature && set == "Real" && s == sequence)
            })
            .unwrap_or_else(|| panic!("no classical {feature} {sequence} job"))
    };
    for feature in ["SURF", "ORB", "SIFT"] {
        let (medium, low) = (classical(feature, "medium"), classical(feature, "low"));
        assert_eq!(plan.jobs[medium].deps, vec![0], "{feature} medium");
        assert_eq!(plan.jobs[low].deps, vec![0, medium], "{feature} low");
        for n in 1..=4 {
            for i in 1..=n {
                let shard = plan.shard(i, n);
                assert_eq!(
                    shard.contains(&medium),
                    shard.contains(&low),
                    "{feature}: shard {i}/{n} holds one of its two runs"
                );
            }
        }
    }
}

/// A tiny manifest data set with textured 96 x 72 images along a line: 8 training images, 4
/// test images between them.
fn manifest_fixture(root: &Path) {
    use rand::{Rng, SeedableRng};
    std::fs::create_dir_all(root.join("img")).unwrap();
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
    // One wide random texture, viewed through a window that slides with the camera.
    let wide = image::RgbImage::from_fn(400, 72, |_, _| {
        let v: u8 = rng.r#gen();
        image::Rgb([v, v / 2, 255 - v])
    });
    let mut csv = String::from("image,split,x,y,z,qw,qx,qy,qz\n");
    for i in 0..12 {
        let split = if i % 3 == 2 { "test" } else { "train" };
        let name = format!("img/{i:02}.png");
        image::imageops::crop_imm(&wide, (i * 20) as u32, 0, 96, 72)
            .to_image()
            .save(root.join(&name))
            .unwrap();
        csv += &format!("{name},{split},{},0,0,1,0,0,0\n", i as f64 * 0.2);
    }
    std::fs::write(root.join("poses.csv"), csv).unwrap();
    std::fs::write(
        root.join("camera.toml"),
        "width = 96\nheight = 72\nfx = 80.0\nfy = 80.0\ncx = 47.5\ncy = 35.5\n",
    )
    .unwrap();
}

/// Equal but for the last bits of floating point: reductions over threads may add in
/// another order from run to run.
fn assert_close(a: &serde_json::Value, b: &serde_json::Value, at: &str) {
    use serde_json::Value::*;
    match (a, b) {
        (Number(x), Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1e-6),
                "{at}: {x} against {y}"
            );
        }
        (Array(x), Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}");
            for (i, (x, y)) in x.iter().zip(y).enumerate() {
                assert_close(x, y, &format!("{at}[{i}]"));
            }
        }
        (Object(x), Object(y)) => {
            assert_eq!(
                x.keys().collect::<Vec<_>>(),
                y.keys().collect::<Vec<_>>(),
                "{at}"
            );
            for (k, v) in x {
                assert_close(v, &y[k], &format!("{at}.{k}"));
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

/// The methods of a results.json without their timings, which differ from run to run
/// (everything else must not).
fn strip(mut m: Vec<serde_json::Value>) -> Vec<serde_json::Value> {
    for r in &mut m {
        r.as_object_mut().unwrap().remove("training_seconds");
        r.as_object_mut().unwrap().remove("inference_ms_per_image");
    }
    m
}

fn results_methods(path: &Path) -> Vec<serde_json::Value> {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v["methods"].as_array().unwrap().clone()
}

/// The tiny suite on [`manifest_fixture`]'s data: ORB and SIFT with retrieval and PnP, and
/// a small regressor trained twice (two repeats).
fn line_suite(dir: &Path) -> std::path::PathBuf {
    let data = dir.join("line");
    manifest_fixture(&data);
    let suite = dir.join("line.toml");
    std::fs::write(
        &suite,
        format!(
            r#"name = "line"
seed = 5
sequences = ["test"]
[recording]
image_width = 32
[data.import]
format = "manifest"
path = {:?}
[[training_sets]]
name = "Train"
splits = ["train"]
[classical]
features = ["orb", "sift"]
methods = ["retrieval", "pnp"]
words = 8
top_k = 2
[[learned]]
name = "tiny"
backbone = "squeezeposenet"
head = "posenet"
width = 0.25
input = [48, 36]
epochs = 2
batch_size = 4
lr = 1e-3
lr_decay_epochs = []
repeats = 2
"#,
            data.display().to_string()
        ),
    )
    .unwrap();
    suite
}

#[test]
fn a_sharded_run_merges_into_the_results_of_a_whole_run_and_a_rerun_is_cached() {
    let dir = tempfile::tempdir().unwrap();
    let suite = line_suite(dir.path());
    let s = suite.to_str().unwrap();
    let cache = dir.path().join("cache");
    let whole = dir.path().join("whole");
    let (ok, _, stderr) = bench(
        &["-q", "run", s, "--reports", whole.to_str().unwrap()],
        &cache,
    );
    assert!(ok, "{stderr}");

    // Shards on a second cache, as on other machines, then the merge.
    let cache2 = dir.path().join("cache2");
    let sharded = dir.path().join("sharded");
    let r = sharded.to_str().unwrap();
    let (ok, _, stderr) = bench(&["-q", "run", s, "--shard", "1/2", "--reports", r], &cache2);
    assert!(ok, "{stderr}");
    let (ok, _, stderr) = bench(&["-q", "merge", s, "--reports", r], &cache2);
    assert!(!ok && stderr.contains("missing shards 2/2"), "{stderr}");
    let (ok, _, stderr) = bench(&["-q", "run", s, "--shard", "2/2", "--reports", r], &cache2);
    assert!(ok, "{stderr}");
    let (ok, _, stderr) = bench(&["-q", "merge", s, "--reports", r], &cache2);
    assert!(ok, "{stderr}");
    let a = strip(results_methods(&whole.join("line/results.json")));
    let b = strip(results_methods(&sharded.join("line/results.json")));
    assert_eq!(
        a.len(),
        2 * 2 + 1 + 2,
        "two classical methods x two features, one regressor, two reference predictors"
    );
    assert_close(&a.clone().into(), &b.into(), "methods");
    // The learned row is the first repeat's network, with both repeats' figures beside it.
    let tiny = a.iter().find(|m| m["method"] == "tiny").unwrap();
    let repeats = tiny["repeats"].as_array().unwrap();
    let seeds: Vec<u64> = repeats
        .iter()
        .map(|r| r["seed"].as_u64().unwrap())
        .collect();
    assert_eq!(seeds, vec![0, 1]);
    assert_eq!(
        repeats[0]["median_position_m"],
        tiny["all"]["median_position_m"]
    );
    assert_ne!(
        repeats[0]["median_position_m"],
        repeats[1]["median_position_m"]
    );
    assert_eq!(tiny["repeat_spread"]["repeats"], 2);
    assert!(sharded.join("line/report.md").exists());
    // The recording holds the ground truth and each method's four estimates.
    let rec = locbench::record::read::read(&whole.join("line/line.rrd")).unwrap();
    assert_eq!(rec.points("world/gt/test").len(), 4);
    for m in ["pnp-SIFT", "retrieval-ORB", "tiny"] {
        let path = format!("world/{m}/Train/test");
        assert!(rec.entity_paths().contains(&path), "{path}");
    }

    // Everything is cached now: the plan says so, and a rerun gives the same numbers.
    let (ok, stdout, stderr) = bench(&["plan", s], &cache);
    assert!(ok, "{stderr}");
    let jobs = stdout.lines().filter(|l| l.starts_with(' ')).count();
    // All but the imported data and the report, which are always (cheaply) redone.
    assert!(
        stdout.contains(&format!("{} of {jobs} jobs cached", jobs - 2)),
        "{stdout}"
    );
    let again = dir.path().join("again");
    let (ok, _, stderr) = bench(
        &["-q", "run", s, "--reports", again.to_str().unwrap()],
        &cache,
    );
    assert!(ok, "{stderr}");
    assert!(stderr.contains("(cached)"), "{stderr}");
    assert_eq!(a, strip(results_methods(&again.join("line/results.json"))));
}

#[test]
fn bad_suites_are_refused_before_any_work_with_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let base = "name = \"x\"\nsequences = [\"medium\"]\n[data.atrium]\nwidth = 64\nheight = 48\n[[training_sets]]\nname = \"Real\"\nsplits = [\"real\"]\n";
    let cases = [
        (
            format!("{base}[classical]\nfeatures = [\"brisk\"]\n"),
            vec!["line 10", "field classical.features", "brisk"],
        ),
        (
            format!("{base}[[learned]]\nname = \"n\"\nbackbone = \"alexnet\"\n"),
            vec!["line 11", "field learned.backbone", "alexnet"],
        ),
        (
            format!("{base}[[learned]]\nname = \"n\"\nepochs = \"many\"\n"),
            vec!["line 11", "field learned.epochs"],
        ),
        (
            format!("{base}[classical]\nwords = 50\ncolour = true\n"),
            vec!["line 11", "colour"],
        ),
        // Values that parse but cannot be meant: each named with its allowed range.
        (
            format!("{base}[[learned]]\nname = \"n\"\nepochs = 0\n"),
            vec!["field learned[0] (\"n\")", "epochs must be at least 1, got 0"],
        ),
        (
            format!("{base}[[learned]]\nname = \"n\"\nlr = -1.0\n"),
            vec!["field learned[0] (\"n\")", "lr must be in (0, 10], got -1"],
        ),
        (
            format!("{base}[[learned]]\nname = \"n\"\nepochs = 5\nlr_decay_epochs = [7]\n"),
            vec!["lr_decay_epochs must be epochs within 0..5", "got 7"],
        ),
        (
            format!("{base}[classical]\nratio = 1.5\n"),
            vec!["field classical", "ratio must be in (0, 1], got 1.5"],
        ),
        (
            format!("{base}[classical]\n[classical.ransac]\nconfidence = 1.0\n"),
            vec!["field classical", "ransac.confidence must be in (0, 1), got 1"],
        ),
        (
            format!("{base}[compare]\nconfidence = 1.5\n"),
            vec!["field compare", "compare.confidence must be in (0, 1), got 1.5"],
        ),
        (
            "name = \"x\"\nsequences = [\"test\"]\n[data.import]\nformat = \"cambridge\"\npath = \"/no/such/folder\"\n[[training_sets]]\nname = \"T\"\nsplits = [\"train\"]\n".to_string(),
            vec!["field data.import.path", "/no/such/folder", "dataset_train.txt"],
        ),
    ];
    for (text, expected) in cases {
        let file = dir.path().join("bad.toml");
        std::fs::write(&file, &text).unwrap();
        let (ok, _, stderr) = bench(&["-q", "run", file.to_str().unwrap()], &cache);
        assert!(!ok, "{text}");
        assert!(stderr.contains("bad.toml"), "{stderr}");
        for e in expected {
            assert!(stderr.contains(e), "{e:?} in {stderr}");
        }
    }
    assert!(!cache.exists(), "nothing was generated");

    // King's College without its location stops at once and says what to get.
    let (ok, _, stderr) = bench(
        &["run", suite_file("kings_college.toml").to_str().unwrap()],
        &cache,
    );
    assert!(!ok);
    for e in [
        "LOCBENCH_KINGS_COLLEGE",
        "is not set",
        "dataset_train.txt",
        "repository.cam.ac.uk",
    ] {
        assert!(stderr.contains(e), "{e:?} in {stderr}");
    }
    // So does the suite for a user's own COLMAP model.
    let (ok, _, stderr) = bench(
        &["run", suite_file("colmap.toml").to_str().unwrap()],
        &cache,
    );
    assert!(!ok);
    for e in ["LOCBENCH_COLMAP", "is not set", "sparse/0/", "test_every"] {
        assert!(stderr.contains(e), "{e:?} in {stderr}");
    }
}

#[test]
fn every_suite_in_the_repository_parses_and_plans() {
    for entry in std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("suites")).unwrap() {
        let path = entry.unwrap().path();
        if path
            .file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with("kings_college")
            || path.ends_with("colmap.toml")
        {
            continue;
        }
        let suite = Suite::load(&path).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
        assert!(Plan::new(&suite).jobs.len() > 2, "{}", path.display());
    }
}

#[test]
fn a_damaged_cache_entry_of_any_stage_is_rebuilt_and_the_run_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let suite = line_suite(dir.path());
    let s = suite.to_str().unwrap();
    let cache = dir.path().join("cache");
    let first = dir.path().join("first");
    let (ok, _, stderr) = bench(
        &["-q", "run", s, "--reports", first.to_str().unwrap()],
        &cache,
    );
    assert!(ok, "{stderr}");
    // Truncate the largest file of every entry of every stage: the run reads each stage
    // again (a damaged classical run rebuilds from its features, vocabulary and map).
    let mut stages = Vec::new();
    for stage in std::fs::read_dir(&cache).unwrap().flatten() {
        for entry in std::fs::read_dir(stage.path()).unwrap().flatten() {
            let mut files: Vec<(u64, std::path::PathBuf)> = walk(&entry.path())
                .into_iter()
                .filter(|p| !p.ends_with(".checksums"))
                .map(|p| (std::fs::metadata(&p).unwrap().len(), p))
                .collect();
            files.sort();
            let (size, largest) = files.pop().unwrap();
            std::fs::OpenOptions::new()
                .write(true)
                .open(&largest)
                .unwrap()
                .set_len(size / 2)
                .unwrap();
        }
        stages.push(stage.file_name().to_string_lossy().into_owned());
    }
    stages.sort();
    assert_eq!(
        stages,
        [
            "classical",
            "features",
            "learned",
            "map",
            "prediction",
            "vocabulary"
        ]
    );
    let second = dir.path().join("second");
    let (ok, _, stderr) = bench(
        &["-q", "run", s, "--reports", second.to_str().unwrap()],
        &cache,
    );
    assert!(ok, "{stderr}");
    for stage in &stages {
        assert!(
            stderr.contains(&format!("cache entry {stage}/")),
            "{stage}: {stderr}"
        );
    }
    assert!(
        stderr.contains("is damaged") && stderr.contains("building it again"),
        "{stderr}"
    );
    assert_eq!(
        strip(results_methods(&first.join("line/results.json"))),
        strip(results_methods(&second.join("line/results.json")))
    );
    // A third run finds everything sound.
    let (ok, _, stderr) = bench(
        &["-q", "run", s, "--reports", second.to_str().unwrap()],
        &cache,
    );
    assert!(ok && !stderr.contains("damaged"), "{stderr}");
}

fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        match e.file_type().unwrap().is_dir() {
            true => out.extend(walk(&e.path())),
            false => out.push(e.path()),
        }
    }
    out
}

#[test]
fn runs_killed_at_random_points_resume_to_the_uninterrupted_results() {
    use rand::{Rng, SeedableRng};
    let dir = tempfile::tempdir().unwrap();
    let suite = line_suite(dir.path());
    let s = suite.to_str().unwrap();
    let whole = dir.path().join("whole");
    let (ok, _, stderr) = bench(
        &["-q", "run", s, "--reports", whole.to_str().unwrap()],
        &dir.path().join("cache1"),
    );
    assert!(ok, "{stderr}");
    // Piped (not a terminal) and without --quiet, the log still shows each finished job.
    assert!(stderr.contains("[1/") && stderr.contains("ETA"), "{stderr}");

    let cache = dir.path().join("cache2");
    let killed = dir.path().join("killed");
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
    for _ in 0..6 {
        let mut child = Command::new(env!("CARGO_BIN_EXE_bench"))
            .args(["-q", "run", s, "--reports", killed.to_str().unwrap()])
            .env("LOCBENCH_CACHE", &cache)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(rng.gen_range(100..1500)));
        let _ = child.kill();
        child.wait().unwrap();
    }
    let (ok, _, stderr) = bench(
        &["-q", "run", s, "--reports", killed.to_str().unwrap()],
        &cache,
    );
    assert!(ok, "{stderr}");
    assert_eq!(
        strip(results_methods(&whole.join("line/results.json"))),
        strip(results_methods(&killed.join("line/results.json")))
    );
    // Nothing of the killed runs is left in the cache.
    let leftovers: Vec<_> = walk(&cache)
        .into_iter()
        .filter(|p| p.to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// A stand-in for a suite's data: two small distinct images in every split the suite names,
/// poses along a line, and seed 002's labels, enough to work out every job's inputs and key.
fn stand_in_data(suite: &Suite, root: &Path) -> locbench::data::Dataset {
    use locbench::data::labels::{LabelRow, write_labels};
    use locbench::data::{Dataset, Frame};
    use locbench::geometry::{Camera, Pose};
    let mut splits: BTreeSet<String> = suite.sequences.iter().cloned().collect();
    for set in &suite.training_sets {
        for sequence in &suite.sequences {
            splits.extend(set.splits_for(sequence));
        }
    }
    let (mut frames, mut labels) = (Vec::new(), Vec::new());
    for (s, split) in splits.iter().enumerate() {
        for k in 0..2 {
            let image = format!("{split}-{k}.png");
            let shade = (16 * s + 7 * k) as u8;
            image::RgbImage::from_pixel(8, 6, image::Rgb([shade, 255 - shade, k as u8]))
                .save(root.join(&image))
                .unwrap();
            let at = nalgebra::Vector3::new(s as f64, k as f64, 1.5);
            frames.push(Frame {
                image: image.clone().into(),
                split: split.clone(),
                pose: Pose::new(at, nalgebra::UnitQuaternion::identity()),
                depth: None,
            });
            labels.push(LabelRow {
                image,
                x: s as f64,
                y: k as f64,
                z: 2.0,
                theta_deg: 10.0 * k as f64,
            });
        }
    }
    write_labels(root, &labels).unwrap();
    Dataset {
        name: suite.name.clone(),
        root: root.to_path_buf(),
        camera: Camera::pinhole(8, 6, 6.0),
        split_cameras: Default::default(),
        frames,
    }
}

#[test]
fn plan_status_and_run_take_every_job_key_of_every_committed_suite_from_one_resolution() {
    use locbench::learned::{self, TRAIN_STAGE};
    use locbench::run::job::{Work, resolve, status_of};
    let dir = tempfile::tempdir().unwrap();
    let cache = locbench::cache::Cache::new(dir.path().join("cache"));
    let mut suites: Vec<_> = std::fs::read_dir(suite_file(""))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    suites.sort();
    assert!(suites.len() >= 7, "{suites:?}");
    // King's College's and the COLMAP model's folders and the pretrained weights come from
    // the environment: any folder, and any file of the weights' name, do here.
    let weights = dir.path().join("weights");
    std::fs::create_dir_all(&weights).unwrap();
    std::fs::write(weights.join("resnet50.pth"), "stand-in").unwrap();
    for path in suites {
        let text = std::fs::read_to_string(&path)
            .unwrap()
            .replace("${LOCBENCH_KINGS_COLLEGE}", dir.path().to_str().unwrap())
            .replace("${LOCBENCH_COLMAP}", dir.path().to_str().unwrap())
            .replace("${LOCBENCH_WEIGHTS}", weights.to_str().unwrap());
        let suite = Suite::parse(&text, &path).unwrap();
        let root = dir.path().join(&suite.name);
        std::fs::create_dir_all(&root).unwrap();
        let dataset = stand_in_data(&suite, &root);
        let plan = Plan::new(&suite);
        let works = resolve(&plan, &suite, &dataset, &cache).unwrap();
        assert_eq!(works.len(), plan.jobs.len());
        let name = |i: usize| format!("{}: job {:?}", suite.name, plan.jobs[i].name);
        let mut seen = BTreeSet::new();
        for (i, (job, work)) in plan.jobs.iter().zip(&works).enumerate() {
            if let Some((stage, key)) = work.stage_key() {
                assert!(
                    seen.insert((stage, key.to_string())),
                    "{} shares its key",
                    name(i)
                );
            }
            match (&job.kind, work) {
                (JobKind::Data, Work::Data { .. }) | (JobKind::Report, Work::Report) => {}
                (
                    JobKind::Classical {
                        feature, sequence, ..
                    },
                    Work::Classical { splits, key, .. },
                ) => {
                    let config = suite.classical.as_ref().unwrap();
                    let run_key = locbench::classical::pipeline::run_key(
                        &dataset, *feature, splits, sequence, config, suite.seed,
                    );
                    assert_eq!(*key, run_key, "{}", name(i));
                }
                (
                    JobKind::Train { init, .. },
                    Work::Train {
                        config, pairs, key, ..
                    },
                ) => {
                    // What the run's cache stage keys the training by.
                    assert_eq!(*key, learned::train_key(config, pairs), "{}", name(i));
                    match init {
                        None => assert_eq!(config.init_from, None, "{}", name(i)),
                        Some(j) => {
                            let (_, start) = works[*j].stage_key().unwrap();
                            let dir = cache.entry_path(TRAIN_STAGE, start);
                            assert_eq!(
                                config.init_from.as_deref(),
                                Some(dir.to_str().unwrap()),
                                "{} starts from its start's entry",
                                name(i)
                            );
                        }
                    }
                }
                (JobKind::Predict { train, .. }, Work::Predict { train_key, .. }) => {
                    let (_, key) = works[*train].stage_key().unwrap();
                    assert_eq!(train_key, key, "{}", name(i));
                }
                (kind, work) => panic!("{}: {kind:?} resolved as {work:?}", name(i)),
            }
        }
        // Nothing is cached yet, and the plan says so for every job it can key.
        let status = status_of(&works, &cache);
        for (i, s) in status.iter().enumerate() {
            let expected = match works[i].stage_key() {
                Some(_) => locbench::run::plan::Status::ToRun,
                None => locbench::run::plan::Status::Always,
            };
            assert_eq!(*s, expected, "{}", name(i));
        }
    }
}
