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
