//! The `bench` binary end to end: a suite on imported data, export and re-import, and
//! errors that name the file and line.

use std::path::Path;

mod common;

use common::bench;

/// A tiny Cambridge Landmarks scene: 4 training and 2 test images of 32 x 24 pixels.
fn cambridge_fixture(root: &Path) {
    std::fs::create_dir_all(root.join("seq1")).unwrap();
    let header = "Visual Landmark Dataset V1\nImageFile, Camera Position [X Y Z W P Q R]\n\n";
    let mut train = header.to_string();
    let mut test = header.to_string();
    for i in 0..6 {
        let name = format!("seq1/frame{i:05}.png");
        image::RgbImage::from_pixel(32, 24, image::Rgb([i as u8 * 40, 100, 50]))
            .save(root.join(&name))
            .unwrap();
        let line = format!("{name} {} 0.5 -2 1 0 0 0\n", i as f64);
        if i < 4 {
            train.push_str(&line)
        } else {
            test.push_str(&line)
        }
    }
    std::fs::write(root.join("dataset_train.txt"), train).unwrap();
    std::fs::write(root.join("dataset_test.txt"), test).unwrap();
}

#[test]
fn a_suite_runs_on_imported_cambridge_data_and_exports_to_a_manifest() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("KingsCollege");
    cambridge_fixture(&data);
    let suite = dir.path().join("kings.toml");
    let text = format!(
        "name = \"kings\"\nsequences = [\"test\"]\n[data.import]\nformat = \"cambridge\"\npath = {:?}\nfocal = 30.0\n[[training_sets]]\nname = \"Train\"\nsplits = [\"train\"]\n",
        data.display().to_string()
    );
    std::fs::write(&suite, text).unwrap();
    let cache = dir.path().join("cache");
    let (ok, stdout, stderr) = bench(&["-q", "run", suite.to_str().unwrap()], &cache);
    assert!(ok, "{stderr}");
    // Test cameras at x = 4, 5; the nearest training camera is at x = 3: 1 m and 2 m.
    assert!(
        stdout.contains("| Train | 4 | – | 4 | 1.50 / 1.90 | 0.0 / 0.0 |"),
        "{stdout}"
    );

    let out = dir.path().join("exported");
    let (ok, _, stderr) = bench(
        &[
            "-q",
            "data",
            "export",
            suite.to_str().unwrap(),
            "--to",
            "manifest",
            out.to_str().unwrap(),
        ],
        &cache,
    );
    assert!(ok, "{stderr}");
    let (ok, stdout, stderr) = bench(
        &[
            "data",
            "import",
            "--format",
            "manifest",
            out.to_str().unwrap(),
        ],
        &cache,
    );
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains("split test: 2 images, x [4.00, 5.00]"),
        "{stdout}"
    );
    assert!(
        stdout.contains("split train: 4 images, x [0.00, 3.00]"),
        "{stdout}"
    );
    assert!(stdout.contains("32 x 24 px, fx 30.0"), "{stdout}");
    // Exporting into a folder that holds something is refused rather than mixed.
    let (ok, _, stderr) = bench(
        &[
            "-q",
            "data",
            "export",
            suite.to_str().unwrap(),
            "--to",
            "manifest",
            out.to_str().unwrap(),
        ],
        &cache,
    );
    assert!(!ok && stderr.contains("not empty"), "{stderr}");
}

#[test]
fn bad_input_is_refused_with_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let suite = dir.path().join("bad.toml");
    std::fs::write(
        &suite,
        "name = \"x\"\nsequences = [\"medium\"]\n[data.atrium]\nheight = -3\n",
    )
    .unwrap();
    let (ok, _, stderr) = bench(&["run", suite.to_str().unwrap()], &dir.path().join("cache"));
    assert!(
        !ok && stderr.contains("bad.toml: line 4") && stderr.contains("field data.atrium.height"),
        "{stderr}"
    );
    assert!(!dir.path().join("cache").exists(), "nothing was generated");

    let data = dir.path().join("cam");
    cambridge_fixture(&data);
    let train = data.join("dataset_train.txt");
    let text = std::fs::read_to_string(&train).unwrap().replace(
        "seq1/frame00002.png 2 0.5 -2 1 0 0 0",
        "seq1/frame00002.png 2 0.5 nan 1 0 0 0",
    );
    std::fs::write(&train, text).unwrap();
    let (ok, _, stderr) = bench(
        &[
            "data",
            "import",
            "--format",
            "cambridge",
            "--focal",
            "30",
            data.to_str().unwrap(),
        ],
        &dir.path().join("cache"),
    );
    assert!(
        !ok && stderr.contains("dataset_train.txt:6") && stderr.contains("field Z"),
        "{stderr}"
    );
}

/// A regressor started from torchvision's SqueezeNet 1.1 (the repository's fixture) trains on
/// imported data, and its training log counts the tensors it loaded.
#[test]
fn a_pretrained_start_trains_and_its_log_counts_the_loaded_tensors() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("KingsCollege");
    cambridge_fixture(&data);
    let weights = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/torchvision/squeezenet1_1.safetensors");
    let suite = dir.path().join("pretrained.toml");
    let text = format!(
        "name = \"pretrained\"\nsequences = [\"test\"]\n[data.import]\nformat = \"cambridge\"\npath = {:?}\nfocal = 30.0\n[[training_sets]]\nname = \"Train\"\nsplits = [\"train\"]\n\
         [[learned]]\nname = \"squeezenet\"\nbackbone = \"squeezenet\"\nhead = \"posenet\"\npretrained = {:?}\nwidth = 1.0\ninput = [32, 32]\nepochs = 1\nbatch_size = 4\nlr_decay_epochs = []\n",
        data.display().to_string(),
        weights.display().to_string()
    );
    std::fs::write(&suite, text).unwrap();
    let cache = dir.path().join("cache");
    let reports = dir.path().join("reports");
    let (ok, _, stderr) = bench(
        &[
            "run",
            suite.to_str().unwrap(),
            "--reports",
            reports.to_str().unwrap(),
        ],
        &cache,
    );
    assert!(ok, "{stderr}");
    // The report's setting table says where the weights came from and how pixels were normalized.
    let report = std::fs::read_to_string(reports.join("pretrained/report.md")).unwrap();
    assert!(
        report.contains("torchvision squeezenet1_1 weights (squeezenet1_1.safetensors), head fresh, pixels normalized with ImageNet's mean and std"),
        "{report}"
    );
    assert!(
        report.contains("trained on the CPU from torchvision's pretrained backbones"),
        "{report}"
    );
    let logs: Vec<_> = std::fs::read_dir(cache.join("learned"))
        .unwrap()
        .map(|e| e.unwrap().path().join("log.json"))
        .filter(|p| p.is_file())
        .collect();
    assert_eq!(logs.len(), 1);
    let log: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&logs[0]).unwrap()).unwrap();
    assert_eq!(log["pretrained_tensors"], 50);

    // Weights of another width are refused before anything trains, naming the field.
    let narrow = std::fs::read_to_string(&suite)
        .unwrap()
        .replace("width = 1.0", "width = 0.5");
    std::fs::write(&suite, narrow).unwrap();
    let (ok, _, stderr) = bench(&["-q", "run", suite.to_str().unwrap()], &cache);
    assert!(!ok);
    assert!(
        stderr.contains("pretrained.toml")
            && stderr.contains("field learned[0] (\"squeezenet\")")
            && stderr.contains("width must be 1.0 with pretrained weights"),
        "{stderr}"
    );
}

/// kings_college_pretrained without its weights stops at once and says what to download.
#[test]
fn the_pretrained_suite_without_its_weights_says_what_to_download() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("KingsCollege");
    cambridge_fixture(&data);
    let suite = Path::new(env!("CARGO_MANIFEST_DIR")).join("suites/kings_college_pretrained.toml");
    let run = |weights: Option<&Path>| {
        let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_bench"));
        command
            .args(["-q", "run", suite.to_str().unwrap()])
            .env("LOCBENCH_CACHE", dir.path().join("cache"))
            .env("LOCBENCH_KINGS_COLLEGE", &data)
            .env_remove("LOCBENCH_WEIGHTS");
        if let Some(w) = weights {
            command.env("LOCBENCH_WEIGHTS", w);
        }
        let out = command.output().unwrap();
        assert!(!out.status.success());
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let download = "torch.save(torchvision.models.resnet50(weights='IMAGENET1K_V1').state_dict(), 'resnet50.pth')";
    let stderr = run(None);
    for e in [
        "kings_college_pretrained.toml",
        ".pretrained",
        "LOCBENCH_WEIGHTS",
        "is not set",
        download,
    ] {
        assert!(stderr.contains(e), "{e:?} in {stderr}");
    }
    let empty = dir.path().join("weights");
    std::fs::create_dir_all(&empty).unwrap();
    let stderr = run(Some(&empty));
    let missing = format!(
        "pretrained: {} does not exist",
        empty.join("resnet50.pth").display()
    );
    for e in [
        "field learned[0] (\"resnet50-static\")",
        missing.as_str(),
        download,
    ] {
        assert!(stderr.contains(e), "{e:?} in {stderr}");
    }
    assert!(!dir.path().join("cache").exists(), "nothing was computed");
}
