//! Mutation fuzzing of every parser a user's files go through: the manifest (poses.csv,
//! camera.toml), Cambridge Landmarks lists, 7-Scenes poses and split files, KITTI poses and
//! calibration, and suite files. Each case takes a valid file, applies a few random edits
//! (deletions, insertions of tokens that parsers trip on, repeated, swapped and cut lines)
//! and imports it: the answer must be a data set or an error, never a panic.
//!
//! `LOCBENCH_FUZZ_CASES` sets the cases per parser (default 20,000: 120,000 in all, about
//! half a minute on two cores). A panicking input is written to the temporary folder and
//! printed.

use std::fs;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use locbench::data::import::{Format, ImportOptions, import};
use locbench::suite::Suite;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

mod common;

use common::{png, write};

fn cases() -> usize {
    std::env::var("LOCBENCH_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20_000)
}

/// Tokens that parsers of numbers, paths, CSV and TOML are known to trip on.
const TOKENS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1.5.2",
    "9999999999999999999999999",
    "0x10",
    ",",
    ",,",
    " ",
    "\t",
    "\n",
    "\r\n",
    "\"",
    "'",
    "=",
    "[",
    "]",
    "[[",
    "{",
    "}",
    "#",
    "é",
    "\u{0}",
    "\u{feff}",
    "../",
    "/",
    "seq1/",
    "frame",
    ".png",
    "train",
    "test",
    "sequence1",
    "P0:",
    "true",
    "\"\"",
    "x",
    "-",
];

fn mutate(text: &str, rng: &mut Xoshiro256PlusPlus) -> String {
    let mut t: Vec<char> = text.chars().collect();
    for _ in 0..rng.gen_range(1..=4) {
        let n = t.len();
        match rng.gen_range(0..6) {
            0 if n > 0 => {
                let a = rng.gen_range(0..n);
                let b = (a + rng.gen_range(1..=8)).min(n);
                t.drain(a..b);
            }
            1 => {
                let at = rng.gen_range(0..=n);
                let token = TOKENS[rng.gen_range(0..TOKENS.len())];
                t.splice(at..at, token.chars());
            }
            2 if n > 0 => t.truncate(rng.gen_range(0..n)),
            _ => {
                // Line edits: repeat, swap or drop one.
                let s: String = t.iter().collect();
                let mut lines: Vec<&str> = s.split('\n').collect();
                let k = lines.len();
                let i = rng.gen_range(0..k);
                match rng.gen_range(0..3) {
                    0 => lines.insert(i, lines[i]),
                    1 => lines.swap(i, rng.gen_range(0..k)),
                    _ => {
                        lines.remove(i);
                    }
                }
                t = lines.join("\n").chars().collect();
            }
        }
    }
    t.into_iter().collect()
}

/// Fuzzes the files `targets` (relative to `root`, each with its valid text) of a data set
/// in `format`: each case mutates one of them, imports, and puts it back.
fn fuzz_import(
    name: &str,
    format: Format,
    root: &Path,
    targets: &[(&str, String)],
    options: ImportOptions,
) {
    // The valid data set imports.
    import(format, root, &options)
        .unwrap_or_else(|e| panic!("{name}: the fixture itself fails: {e}"));
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(name.len() as u64 * 7919);
    let (mut ok, mut refused) = (0usize, 0usize);
    let start = std::time::Instant::now();
    for case in 0..cases() {
        let (file, valid) = &targets[rng.gen_range(0..targets.len())];
        let text = mutate(valid, &mut rng);
        fs::write(root.join(file), &text).unwrap();
        match catch_unwind(AssertUnwindSafe(|| import(format, root, &options))) {
            Ok(Ok(_)) => ok += 1,
            Ok(Err(_)) => refused += 1,
            Err(_) => {
                let saved = std::env::temp_dir().join(format!("locbench-fuzz-{name}-{case}.txt"));
                fs::write(&saved, &text).unwrap();
                panic!(
                    "{name}: case {case} panicked on {file} (saved to {}):\n{text:?}",
                    saved.display()
                );
            }
        }
        fs::write(root.join(file), valid).unwrap();
    }
    eprintln!(
        "{name}: {} cases in {:.1} s, {ok} imported, {refused} refused, no panic",
        ok + refused,
        start.elapsed().as_secs_f64()
    );
    assert!(
        refused > 0,
        "{name}: no mutation was refused: the fuzzer does not reach the parser"
    );
}

#[test]
fn the_manifest_reader_never_panics() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    let poses = "image,split,x,y,z,qw,qx,qy,qz,depth\n\
                 img/a.png,train,1.0,2.0,3.0,1,0,0,0,depth/a.png\n\
                 img/b.png,test,0,0,0,0.5,0.5,0.5,0.5,\n";
    let camera = "width = 8\nheight = 6\nfx = 10.0\nfy = 10.0\ncx = 4.0\ncy = 3.0\nk1 = 0.01\n";
    write(&root.join("poses.csv"), poses);
    write(&root.join("camera.toml"), camera);
    png(&root.join("img/a.png"), 8, 6);
    png(&root.join("img/b.png"), 8, 6);
    fs::create_dir_all(root.join("depth")).unwrap();
    image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_pixel(8, 6, image::Luma([1000]))
        .save(root.join("depth/a.png"))
        .unwrap();
    fuzz_import(
        "manifest",
        Format::Manifest,
        root,
        &[("poses.csv", poses.into()), ("camera.toml", camera.into())],
        ImportOptions::default(),
    );
}

#[test]
fn the_cambridge_reader_never_panics() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    let header = "Visual Landmark Dataset V1\nImageFile, Camera Position [X Y Z W P Q R]\n\n";
    let train = format!(
        "{header}seq1/frame00001.png 1.0 2.0 3.0 0.7071 0 0 0.7071\nseq1/frame00002.png 0 0 0 1 0 0 0\n"
    );
    let test = format!("{header}seq2/frame00001.png 5 6 7 0.5 0.5 0.5 0.5\n");
    write(&root.join("dataset_train.txt"), &train);
    write(&root.join("dataset_test.txt"), &test);
    for image in [
        "seq1/frame00001.png",
        "seq1/frame00002.png",
        "seq2/frame00001.png",
    ] {
        png(&root.join(image), 8, 6);
    }
    fuzz_import(
        "cambridge",
        Format::Cambridge,
        root,
        &[("dataset_train.txt", train), ("dataset_test.txt", test)],
        ImportOptions {
            focal: Some(10.0),
            ..ImportOptions::default()
        },
    );
}

#[test]
fn the_sevenscenes_reader_never_panics() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    let pose = "1 0 0 0.5\n0 0 -1 1.0\n0 1 0 2.0\n0 0 0 1\n";
    write(&root.join("TrainSplit.txt"), "sequence1\n");
    write(&root.join("TestSplit.txt"), "sequence2\n");
    for frame in [
        "seq-01/frame-000000",
        "seq-01/frame-000001",
        "seq-02/frame-000000",
    ] {
        write(&root.join(format!("{frame}.pose.txt")), pose);
        png(&root.join(format!("{frame}.color.png")), 8, 6);
    }
    fuzz_import(
        "7scenes",
        Format::SevenScenes,
        root,
        &[
            ("seq-01/frame-000000.pose.txt", pose.into()),
            ("TrainSplit.txt", "sequence1\n".into()),
            ("TestSplit.txt", "sequence2\n".into()),
        ],
        ImportOptions::default(),
    );
}

#[test]
fn the_kitti_reader_never_panics() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    let poses = "1 0 0 0 0 1 0 0 0 0 1 0\n0 -1 0 1.5 1 0 0 0 0 0 1 2\n";
    let calib = "P0: 700.0 0.0 600.0 0.0 0.0 701.0 180.0 0.0 0.0 0.0 1.0 0.0\nP1: 700.0 0.0 600.0 -380.0 0.0 701.0 180.0 0.0 0.0 0.0 1.0 0.0\n";
    write(&root.join("poses/00.txt"), poses);
    write(&root.join("sequences/00/calib.txt"), calib);
    for i in 0..2 {
        png(
            &root.join(format!("sequences/00/image_0/{i:06}.png")),
            12,
            4,
        );
    }
    fuzz_import(
        "kitti",
        Format::Kitti,
        root,
        &[
            ("poses/00.txt", poses.into()),
            ("sequences/00/calib.txt", calib.into()),
        ],
        ImportOptions::default(),
    );
}

#[test]
fn the_suite_parser_never_panics() {
    let suites = Path::new(env!("CARGO_MANIFEST_DIR")).join("suites");
    let texts: Vec<(PathBuf, String)> =
        ["smoke.toml", "atrium.toml", "quadrotor.toml", "cbam.toml"]
            .iter()
            .map(|n| (suites.join(n), fs::read_to_string(suites.join(n)).unwrap()))
            .collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2018);
    let (mut ok, mut refused) = (0usize, 0usize);
    for case in 0..cases() {
        let (path, valid) = &texts[rng.gen_range(0..texts.len())];
        let text = mutate(valid, &mut rng);
        match catch_unwind(AssertUnwindSafe(|| Suite::parse(&text, path))) {
            Ok(Ok(_)) => ok += 1,
            Ok(Err(_)) => refused += 1,
            Err(_) => panic!(
                "suite case {case} panicked on {}:\n{text:?}",
                path.display()
            ),
        }
    }
    eprintln!(
        "suites: {} cases, {ok} parsed, {refused} refused, no panic",
        ok + refused
    );
    assert!(refused > 0);
}
