//! The importers (manifest v1, Cambridge Landmarks, 7-Scenes, KITTI odometry, COLMAP,
//! kapture) on small fixtures written here: valid data gives poses computed by hand, bad data
//! gives an error naming the file, the line and the field.

use std::fs;
use std::path::{Path, PathBuf};

use locbench::data::import::{Format, ImportOptions, import};
use locbench::data::{DataError, Dataset, Frame, manifest};
use locbench::geometry::Camera;
use locbench::geometry::Pose;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use tempfile::TempDir;

mod common;

use common::{png, write};

const H: f64 = std::f64::consts::FRAC_1_SQRT_2;

fn png16(path: &Path, width: u32, height: u32) {
    fs::create_dir_all(path.parent().unwrap()).unwrap();
    image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_pixel(
        width,
        height,
        image::Luma([1234]),
    )
    .save(path)
    .unwrap();
}

fn error(result: Result<Dataset, DataError>) -> String {
    match result {
        Ok(d) => panic!("expected an error, imported {} frames", d.frames.len()),
        Err(e) => e.to_string(),
    }
}

#[track_caller]
fn assert_has(message: &str, parts: &[&str]) {
    for part in parts {
        assert!(message.contains(part), "{part:?} not in error {message:?}");
    }
}

#[track_caller]
fn assert_rotation(pose: &Pose, expected: [[f64; 3]; 3], tol: f64) {
    let m = pose.rotation_matrix();
    for r in 0..3 {
        for c in 0..3 {
            assert!(
                (m[(r, c)] - expected[r][c]).abs() < tol,
                "R[{r}][{c}] = {} in\n{m}",
                m[(r, c)]
            );
        }
    }
}

#[track_caller]
fn assert_wxyz(pose: &Pose, expected: [f64; 4], tol: f64) {
    let q = pose.wxyz();
    for i in 0..4 {
        assert!(
            (q[i] - expected[i]).abs() < tol,
            "q = {q:?}, expected {expected:?}"
        );
    }
}

#[track_caller]
fn assert_position(pose: &Pose, expected: [f64; 3]) {
    assert!(
        (pose.position - Vector3::from(expected)).norm() < 1e-12,
        "position {}",
        pose.position
    );
}

// ---------------------------------------------------------------------------------------
// Formats

#[test]
fn format_names_parse_display_and_deserialize() {
    for (name, format) in [
        ("manifest", Format::Manifest),
        ("cambridge", Format::Cambridge),
        ("7scenes", Format::SevenScenes),
        ("kitti", Format::Kitti),
        ("colmap", Format::Colmap),
        ("kapture", Format::Kapture),
    ] {
        assert_eq!(name.parse::<Format>().unwrap(), format);
        assert_eq!(format.to_string(), name);
        #[derive(serde::Deserialize)]
        struct Spec {
            format: Format,
        }
        let spec: Spec = toml::from_str(&format!("format = \"{name}\"")).unwrap();
        assert_eq!(spec.format, format);
    }
    let e = "nvm".parse::<Format>().unwrap_err().to_string();
    assert_has(
        &e,
        &[
            "nvm",
            "manifest, cambridge, 7scenes, kitti, colmap, kapture",
        ],
    );
}

#[test]
fn import_of_a_missing_path_names_it() {
    let dir = TempDir::new().unwrap();
    let e = error(import(
        Format::Kitti,
        &dir.path().join("nowhere"),
        &ImportOptions::default(),
    ));
    assert_has(&e, &["nowhere", "not found"]);
}

// ---------------------------------------------------------------------------------------
// Manifest v1

const CAMERA_TOML: &str =
    "width = 4\nheight = 3\nfx = 10.0\nfy = 11.0\ncx = 2.0\ncy = 1.5\nk1 = 0.125\n";
const HEADER: &str = "image,split,x,y,z,qw,qx,qy,qz";

/// A manifest with images a.png (train) and b.png (test), and `poses` as poses.csv.
fn manifest_fixture(poses: &str) -> TempDir {
    let dir = TempDir::new().unwrap();
    let root = dir.path();
    write(&root.join("camera.toml"), CAMERA_TOML);
    write(&root.join("poses.csv"), poses);
    png(&root.join("images/a.png"), 4, 3);
    png(&root.join("images/b.png"), 4, 3);
    png16(&root.join("depth/a.png"), 4, 3);
    dir
}

/// A manifest whose line 3 is `row` (line 2 is a valid frame).
fn manifest_error(row: &str) -> String {
    let dir = manifest_fixture(&format!(
        "{HEADER}\nimages/a.png,train,0,0,0,1,0,0,0\n{row}\n"
    ));
    error(import(
        Format::Manifest,
        dir.path(),
        &ImportOptions::default(),
    ))
}

#[test]
fn manifest_imports_poses_camera_and_depth() {
    let dir = manifest_fixture(&format!(
        "{HEADER},depth\n\
         images/a.png,train,1,2,3,1,0,0,0,depth/a.png\n\
         images/b.png,test,0.5,-1,2.25,-{H},0,0,{H},\n"
    ));
    let d = import(Format::Manifest, dir.path(), &ImportOptions::default()).unwrap();
    assert_eq!(d.name, dir.path().file_name().unwrap().to_string_lossy());
    assert_eq!(d.root, dir.path());
    assert_eq!(
        d.camera,
        Camera {
            width: 4,
            height: 3,
            fx: 10.0,
            fy: 11.0,
            cx: 2.0,
            cy: 1.5,
            k1: 0.125,
            k2: 0.0,
            p1: 0.0,
            p2: 0.0
        }
    );
    assert_eq!(d.frames.len(), 2);
    let (a, b) = (&d.frames[0], &d.frames[1]);
    assert_eq!(
        (a.image.as_path(), a.split.as_str()),
        (Path::new("images/a.png"), "train")
    );
    assert_eq!(a.depth.as_deref(), Some(Path::new("depth/a.png")));
    assert_position(&a.pose, [1.0, 2.0, 3.0]);
    assert_eq!(a.pose.wxyz(), [1.0, 0.0, 0.0, 0.0]);
    assert_eq!((b.split.as_str(), b.depth.as_ref()), ("test", None));
    assert_position(&b.pose, [0.5, -1.0, 2.25]);
    // (-h, 0, 0, h) is stored as (h, 0, 0, -h): a -90 degree turn about z, camera to world.
    assert_wxyz(&b.pose, [H, 0.0, 0.0, -H], 1e-15);
    assert_rotation(
        &b.pose,
        [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
        1e-15,
    );
    assert_eq!(
        d.split_counts().into_iter().collect::<Vec<_>>(),
        [("test", 1), ("train", 1)]
    );
}

#[test]
fn manifest_round_trip_is_exact() {
    // Awkward numbers: many rotations, positions that print with many digits.
    let dir = TempDir::new().unwrap();
    let src = dir.path().join("src");
    let mut frames = Vec::new();
    for i in 0..60 {
        let t = i as f64;
        let image = PathBuf::from(format!("img/{i:03}.png"));
        png(&src.join(&image), 2, 2);
        let depth = (i % 3 == 0).then(|| PathBuf::from(format!("depth/{i:03}.png")));
        if let Some(d) = &depth {
            png16(&src.join(d), 2, 2);
        }
        let rotation = UnitQuaternion::from_euler_angles(0.37 * t, -1.1 + 0.05 * t, 2.9 - 0.11 * t);
        let position = Vector3::new(0.1 + 0.2 * t, 1e-7 / (t + 1.0), -123.456789 * t.sqrt());
        let split = if i % 4 == 0 { "test" } else { "train" };
        frames.push(Frame {
            image,
            split: split.into(),
            pose: Pose::new(position, rotation),
            depth,
        });
    }
    let camera = Camera {
        k2: -0.01,
        p1: 1e-4,
        ..Camera::from_hfov(640, 480, 63.7)
    };
    let original = Dataset {
        name: "src".into(),
        root: src.clone(),
        camera,
        split_cameras: Default::default(),
        frames,
    };

    let (out1, out2) = (dir.path().join("out1"), dir.path().join("out2"));
    manifest::write(&original, &out1).unwrap();
    let read1 = manifest::read(&out1).unwrap();
    assert_eq!(read1.frames, original.frames);
    assert_eq!(read1.camera, original.camera);
    assert_eq!(read1.name, "out1");
    for f in &original.frames {
        assert_eq!(
            fs::read(src.join(&f.image)).unwrap(),
            fs::read(out1.join(&f.image)).unwrap()
        );
    }

    manifest::write(&read1, &out2).unwrap();
    for file in ["poses.csv", "camera.toml"] {
        assert_eq!(
            fs::read(out1.join(file)).unwrap(),
            fs::read(out2.join(file)).unwrap(),
            "{file}"
        );
    }
    let text = fs::read_to_string(out1.join("poses.csv")).unwrap();
    assert!(
        text.starts_with("image,split,x,y,z,qw,qx,qy,qz,depth\n"),
        "{text}"
    );
    for line in text.lines().skip(1) {
        let qw: f64 = line.split(',').nth(5).unwrap().parse().unwrap();
        assert!(qw >= 0.0, "{line}");
    }

    // Writing into the data set's own root only adds the index.
    let gen_root = dir.path().join("gen");
    png(&gen_root.join("img/000.png"), 2, 2);
    let generated = Dataset {
        name: "gen".into(),
        root: gen_root.clone(),
        camera: original.camera.clone(),
        split_cameras: Default::default(),
        frames: vec![Frame {
            depth: None,
            ..original.frames[1].clone()
        }],
    };
    let generated = Dataset {
        frames: vec![Frame {
            image: "img/000.png".into(),
            ..generated.frames[0].clone()
        }],
        ..generated
    };
    manifest::write(&generated, &gen_root).unwrap();
    let back = manifest::read(&gen_root).unwrap();
    assert_eq!(back.frames, generated.frames);
    manifest::write_index(&back, &gen_root).unwrap();
    assert_eq!(manifest::read(&gen_root).unwrap().frames, generated.frames);
}

#[test]
fn manifest_wrong_column_count() {
    let e = manifest_error("images/b.png,train,1,2,3,1,0,0");
    assert_has(
        &e,
        &["poses.csv:3: field qz", "expected 9 columns", "found 8"],
    );
    let e = manifest_error("images/b.png,train,1,2,3,1,0,0,0,5");
    assert_has(&e, &["poses.csv:3: field column 10", "\"5\""]);
}

#[test]
fn manifest_non_numeric_nan_inf() {
    assert_has(
        &manifest_error("images/b.png,train,abc,2,3,1,0,0,0"),
        &["poses.csv:3: field x", "not a number", "abc"],
    );
    assert_has(
        &manifest_error("images/b.png,train,1,2,3,NaN,0,0,0"),
        &["poses.csv:3: field qw", "NaN"],
    );
    assert_has(
        &manifest_error("images/b.png,train,1,inf,3,1,0,0,0"),
        &["poses.csv:3: field y", "infinite"],
    );
    assert_has(
        &manifest_error("images/b.png,train,1,2,-Infinity,1,0,0,0"),
        &["poses.csv:3: field z", "infinite"],
    );
    assert_has(
        &manifest_error("images/b.png,train,1,2,3,1,0,,0"),
        &["poses.csv:3: field qy", "empty"],
    );
}

#[test]
fn manifest_quaternion_norm() {
    let e = manifest_error("images/b.png,train,1,2,3,1.5,0,0,0");
    assert_has(&e, &["poses.csv:3: field qw,qx,qy,qz", "norm 1.5"]);
    let e = manifest_error("images/b.png,train,1,2,3,0,0,0,0");
    assert_has(&e, &["poses.csv:3: field qw,qx,qy,qz", "norm 0.0"]);

    // Norm 1.004: normalized.
    let (w, x) = (0.6 * 1.004, 0.8 * 1.004);
    let dir = manifest_fixture(&format!("{HEADER}\nimages/a.png,train,0,0,0,{w},{x},0,0\n"));
    let d = manifest::read(dir.path()).unwrap();
    assert_wxyz(&d.frames[0].pose, [0.6, 0.8, 0.0, 0.0], 1e-12);
    assert!((d.frames[0].pose.rotation.quaternion().norm() - 1.0).abs() < 1e-15);
}

#[test]
fn manifest_missing_images_give_count_and_paths() {
    let dir = manifest_fixture(&format!(
        "{HEADER}\nimages/a.png,train,0,0,0,1,0,0,0\nimages/x.png,test,0,0,0,1,0,0,0\nimages/y.png,test,0,0,0,1,0,0,0\n"
    ));
    let e = error(manifest::read(dir.path()));
    assert_has(
        &e,
        &[
            "poses.csv",
            "2 image file(s) missing",
            "images/x.png",
            "images/y.png",
        ],
    );
}

#[test]
fn manifest_duplicates_splits_paths_header() {
    let e = manifest_error("./images/a.png,test,0,0,0,1,0,0,0");
    assert_has(
        &e,
        &["poses.csv:3: field image", "duplicate image", "line 2"],
    );
    assert_has(
        &manifest_error("images/b.png,,0,0,0,1,0,0,0"),
        &["poses.csv:3: field split", "empty split"],
    );
    assert_has(
        &manifest_error("../b.png,test,0,0,0,1,0,0,0"),
        &["poses.csv:3: field image", "relative"],
    );
    assert_has(
        &manifest_error("/etc/b.png,test,0,0,0,1,0,0,0"),
        &["poses.csv:3: field image", "relative"],
    );

    let dir = manifest_fixture("image,split,x,y,z,qx,qy,qz,qw\nimages/a.png,train,0,0,0,0,0,0,1\n");
    assert_has(
        &error(manifest::read(dir.path())),
        &["poses.csv:1: ", "header"],
    );
    let dir = manifest_fixture(&format!("{HEADER}\n"));
    assert_has(
        &error(manifest::read(dir.path())),
        &["poses.csv", "no frames"],
    );
    let dir = manifest_fixture(&format!("\n{HEADER}\nimages/a.png,train,0,0,0,1,0,0,0\n"));
    assert_has(
        &error(manifest::read(dir.path())),
        &["poses.csv:1: ", "header"],
    );

    // Blank lines are skipped and do not shift the reported line.
    let dir = manifest_fixture(&format!(
        "{HEADER}\nimages/a.png,train,0,0,0,1,0,0,0\n\n\nimages/b.png,train,0,0,0,x,0,0,0\n"
    ));
    assert_has(
        &error(manifest::read(dir.path())),
        &["poses.csv:5: field qw"],
    );
}

#[test]
fn manifest_camera_errors() {
    let poses = format!("{HEADER}\nimages/a.png,train,0,0,0,1,0,0,0\n");
    let case = |camera: &str| {
        let dir = manifest_fixture(&poses);
        write(&dir.path().join("camera.toml"), camera);
        error(manifest::read(dir.path()))
    };
    let e = case(&format!("{CAMERA_TOML}focal = 3.0\n"));
    assert_has(&e, &["camera.toml:8: field focal", "unknown field"]);
    let e = case("width = 4\nheight = 3\nfx = \"ten\"\nfy = 11.0\ncx = 2.0\ncy = 1.5\n");
    assert_has(&e, &["camera.toml:3: field fx"]);
    let e = case("width = 4\nheight = 3\nfx = 10.0\ncx = 2.0\ncy = 1.5\n");
    assert_has(&e, &["camera.toml:", "field fy", "missing"]);
    let e = case("width = 4\nheight = 3\nfx = 10.0\nfy = nan\ncx = 2.0\ncy = 1.5\n");
    assert_has(&e, &["camera.toml:4: field fy", "positive"]);
    let e = case("width = 0\nheight = 3\nfx = 10.0\nfy = 1.0\ncx = 2.0\ncy = 1.5\n");
    assert_has(&e, &["camera.toml:1: field width"]);
}

/// A test camera of its own: another size and lens than `CAMERA_TOML`'s.
const SPLIT_CAMERA_TOML: &str = "\n[splits.test]\nwidth = 6\nheight = 3\nfx = 12.0\nfy = 12.5\ncx = 3.0\ncy = 1.5\nk1 = -0.2\np2 = 0.001\n";

#[test]
fn manifest_split_camera_reads_shows_and_round_trips() {
    let poses =
        format!("{HEADER}\nimages/a.png,train,0,0,0,1,0,0,0\nimages/b.png,test,1,0,0,1,0,0,0\n");
    let dir = manifest_fixture(&poses);
    write(
        &dir.path().join("camera.toml"),
        &format!("{CAMERA_TOML}{SPLIT_CAMERA_TOML}"),
    );
    png(&dir.path().join("images/b.png"), 6, 3);
    // Through the importer, which checks each image against its split's camera.
    let d = import(Format::Manifest, dir.path(), &ImportOptions::default()).unwrap();
    let test = Camera {
        k1: -0.2,
        p2: 0.001,
        fy: 12.5,
        ..Camera::pinhole(6, 3, 12.0)
    };
    assert_eq!(d.camera.width, 4);
    assert_eq!(d.split_cameras.len(), 1);
    assert_eq!(d.split_cameras["test"], test);
    assert_eq!(d.camera_of("test"), &test);
    assert_eq!(d.camera_of("train"), &d.camera);
    let summary = d.summary();
    assert!(
        summary.contains("camera: 4 x 3 px")
            && summary.contains("camera of split test: 6 x 3 px, fx 12.0, fy 12.5, cx 3.0, cy 1.5, k1 -0.2, k2 0, p1 0, p2 0.001"),
        "{summary}"
    );

    let out = TempDir::new().unwrap();
    let out = out.path().join("copy");
    locbench::data::export::export_manifest(&d, &out).unwrap();
    let back = manifest::read(&out).unwrap();
    assert_eq!(back.camera, d.camera);
    assert_eq!(back.split_cameras, d.split_cameras);
    assert_eq!(back.frames, d.frames);

    // A data set without split cameras writes camera.toml as before: one table.
    let plain = Dataset {
        split_cameras: Default::default(),
        frames: vec![d.frames[0].clone()],
        ..d
    };
    let out2 = dir.path().join("plain");
    manifest::write(&plain, &out2).unwrap();
    let text = fs::read_to_string(out2.join("camera.toml")).unwrap();
    assert!(!text.contains('['), "{text}");
    assert!(manifest::read(&out2).unwrap().split_cameras.is_empty());
}

#[test]
fn manifest_split_camera_errors_name_the_table_and_key() {
    let poses =
        format!("{HEADER}\nimages/a.png,train,0,0,0,1,0,0,0\nimages/b.png,test,1,0,0,1,0,0,0\n");
    let case = |split_table: &str| {
        let dir = manifest_fixture(&poses);
        write(
            &dir.path().join("camera.toml"),
            &format!("{CAMERA_TOML}{split_table}"),
        );
        error(manifest::read(dir.path()))
    };
    // CAMERA_TOML has 7 lines, then a blank one and the table's header on line 9.
    let e = case(&format!("{SPLIT_CAMERA_TOML}focal = 3.0\n"));
    assert_has(
        &e,
        &["camera.toml:18: field splits.test.focal", "unknown field"],
    );
    let e = case(&SPLIT_CAMERA_TOML.replace("fx = 12.0", "fx = \"ten\""));
    assert_has(
        &e,
        &["camera.toml:12: field splits.test.fx", "invalid type"],
    );
    let e = case(&SPLIT_CAMERA_TOML.replace("fy = 12.5", "fy = -1.0"));
    assert_has(&e, &["camera.toml:13: field splits.test.fy", "positive"]);
    let e = case(&SPLIT_CAMERA_TOML.replace("width = 6", "width = 0"));
    assert_has(
        &e,
        &["camera.toml:10: field splits.test.width", "at least 1"],
    );
    let e = case(&SPLIT_CAMERA_TOML.replace("cy = 1.5\n", ""));
    assert_has(&e, &["camera.toml:", "field splits.test.cy", "missing"]);
    let e = case(&SPLIT_CAMERA_TOML.replace("k1 = -0.2", "k1 = nan"));
    assert_has(&e, &["camera.toml:16: field splits.test.k1", "finite"]);
    // A table for a split that poses.csv does not have.
    let e = case(&SPLIT_CAMERA_TOML.replace("[splits.test]", "[splits.tset]"));
    assert_has(
        &e,
        &[
            "camera.toml:9: field splits.tset",
            "poses.csv has no split \"tset\"",
        ],
    );
    // The top level is still checked as before, whatever follows it.
    let e = case(&SPLIT_CAMERA_TOML.replacen("\n[splits", "focal = 1.0\n[splits", 1));
    assert_has(&e, &["camera.toml:8: field focal", "unknown field"]);
}

// ---------------------------------------------------------------------------------------
// Cambridge Landmarks

const CAMBRIDGE_HEADER: &str = "Visual Landmark Dataset V1\nImageFile, Camera Position [X Y Z], Camera Orientation [W P Q R]\n\n";

/// Train: two frames (line 4: a 90 degree world-to-camera turn about z), test: one.
fn cambridge_fixture() -> TempDir {
    let dir = TempDir::new().unwrap();
    let root = dir.path();
    write(
        &root.join("dataset_train.txt"),
        &format!(
            "{CAMBRIDGE_HEADER}seq1/frame00001.png 1.0 2.0 3.0 {H} 0 0 {H}\nseq1/frame00002.png 0 0 0 1 0 0 0\n"
        ),
    );
    write(
        &root.join("dataset_test.txt"),
        &format!("{CAMBRIDGE_HEADER}seq2/frame00001.png 5 6 7 0.5 0.5 0.5 0.5\n"),
    );
    for image in [
        "seq1/frame00001.png",
        "seq1/frame00002.png",
        "seq2/frame00001.png",
    ] {
        png(&root.join(image), 8, 6);
    }
    dir
}

/// An nvm with focal lengths 100, 120, 110 and measurements reaching (`mx`, `my`).
fn nvm(mx: f64, my: f64) -> String {
    format!(
        "NVM_V3\n\n3\n\
         seq1/frame00001.jpg 100 1 0 0 0 0 0 0 0 0\n\
         seq1/frame00002.jpg 120 1 0 0 0 0 0 0 0 0\n\
         seq2/frame00001.jpg 110 1 0 0 0 0 0 0 0 0\n\n\
         2\n\
         0 0 0 255 255 255 1 0 0 1.5 -0.5\n\
         1 1 1 0 0 0 2 0 1 {mx} 0.25 1 2 -1 -{my}\n\n0\n"
    )
}

#[test]
fn cambridge_with_nvm() {
    let dir = cambridge_fixture();
    write(&dir.path().join("reconstruction.nvm"), &nvm(3.9, 2.9));
    let d = import(
        Format::Cambridge,
        dir.path(),
        &ImportOptions {
            focal: Some(999.0),
            ..ImportOptions::default()
        },
    )
    .unwrap();
    // The nvm wins over the caller's value; median of 100, 120, 110; centre of 8x6.
    assert_eq!(d.camera, Camera::pinhole(8, 6, 110.0));
    assert_eq!(d.frames.len(), 3);
    let f = &d.frames[0];
    assert_eq!(
        (f.image.as_path(), f.split.as_str()),
        (Path::new("seq1/frame00001.png"), "train")
    );
    assert_position(&f.pose, [1.0, 2.0, 3.0]);
    // World-to-camera (h, 0, 0, h) is R_wc = [[0,-1,0],[1,0,0],[0,0,1]] (90 degrees about z);
    // camera-to-world is its transpose, -90 degrees about z: (h, 0, 0, -h).
    assert_rotation(
        &f.pose,
        [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
        1e-15,
    );
    assert_wxyz(&f.pose, [H, 0.0, 0.0, -H], 1e-15);
    // So the camera's x axis points along world -y, and the world point c + (0, -1, 0) is at
    // camera (1, 0, 0).
    let p = f.pose.world_to_camera(&Vector3::new(1.0, 1.0, 3.0));
    assert!((p - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-15, "{p}");
    assert_eq!(d.frames[1].pose.wxyz(), [1.0, 0.0, 0.0, 0.0]);
    // (0.5, 0.5, 0.5, 0.5) world-to-camera is R_wc = [[0,0,1],[1,0,0],[0,1,0]].
    let t = &d.frames[2];
    assert_eq!(t.split, "test");
    assert_position(&t.pose, [5.0, 6.0, 7.0]);
    assert_rotation(
        &t.pose,
        [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]],
        1e-15,
    );
}

#[test]
fn cambridge_focal_without_nvm_or_downscaled() {
    let dir = cambridge_fixture();
    let d = cambridge_read(dir.path(), Some(50.0)).unwrap();
    assert_eq!(d.camera, Camera::pinhole(8, 6, 50.0));
    let e = error(cambridge_read(dir.path(), None));
    assert_has(&e, &["reconstruction.nvm", "focal"]);
    assert_has(
        &error(cambridge_read(dir.path(), Some(-3.0))),
        &["focal length must be a positive"],
    );

    // Measurements reaching 40 x 30 px from the centre: made from images larger than 8x6.
    write(&dir.path().join("reconstruction.nvm"), &nvm(40.0, 30.0));
    let e = error(cambridge_read(dir.path(), None));
    assert_has(&e, &["reconstruction.nvm", "downscaled", "focal"]);
    assert_eq!(
        cambridge_read(dir.path(), Some(25.0)).unwrap().camera.fx,
        25.0
    );

    // Only a test list.
    fs::remove_file(dir.path().join("dataset_train.txt")).unwrap();
    let d = cambridge_read(dir.path(), Some(25.0)).unwrap();
    assert_eq!(
        d.split_counts().into_iter().collect::<Vec<_>>(),
        [("test", 1)]
    );
    fs::remove_file(dir.path().join("dataset_test.txt")).unwrap();
    assert_has(
        &error(cambridge_read(dir.path(), Some(25.0))),
        &["dataset_train.txt", "dataset_test.txt"],
    );
}

fn cambridge_read(root: &Path, focal: Option<f64>) -> Result<Dataset, DataError> {
    locbench::data::cambridge::read(root, focal)
}

/// The fixture with `line` appended to dataset_train.txt (as line 6).
fn cambridge_error(line: &str) -> String {
    let dir = cambridge_fixture();
    let path = dir.path().join("dataset_train.txt");
    let text = fs::read_to_string(&path).unwrap();
    write(&path, &format!("{text}{line}\n"));
    png(&dir.path().join("seq3/frame00001.png"), 8, 6);
    error(cambridge_read(dir.path(), Some(10.0)))
}

#[test]
fn cambridge_bad_input() {
    assert_has(
        &cambridge_error("seq3/frame00001.png 1 2 3 1 0 0"),
        &["dataset_train.txt:6: field R", "expected 8"],
    );
    assert_has(
        &cambridge_error("seq3/frame00001.png 1 2 x 1 0 0 0"),
        &["dataset_train.txt:6: field Z", "not a number"],
    );
    assert_has(
        &cambridge_error("seq3/frame00001.png 1 2 3 nan 0 0 0"),
        &["dataset_train.txt:6: field W", "NaN"],
    );
    assert_has(
        &cambridge_error("seq3/frame00001.png inf 2 3 1 0 0 0"),
        &["dataset_train.txt:6: field X", "infinite"],
    );
    assert_has(
        &cambridge_error("seq3/frame00001.png 1 2 3 0 0 1.5 0"),
        &["dataset_train.txt:6: field W,P,Q,R", "1.5"],
    );
    let e = cambridge_error("seq2/frame00001.png 1 2 3 1 0 0 0");
    // Listed in train (line 6) and, read later, in test (line 4).
    assert_has(
        &e,
        &[
            "dataset_test.txt:4: field image",
            "duplicate image",
            "dataset_train.txt:6",
        ],
    );
    let e = cambridge_error("seq1/frame00002.png 1 2 3 1 0 0 0");
    assert_has(&e, &["dataset_train.txt:6: field image", "line 5"]);
    let e = cambridge_error("seq9/frame00001.png 1 2 3 1 0 0 0");
    assert_has(
        &e,
        &[
            "dataset_train.txt",
            "1 image file(s) missing",
            "seq9/frame00001.png",
        ],
    );
    // Normalized when close to unit.
    let dir = cambridge_fixture();
    write(
        &dir.path().join("dataset_test.txt"),
        &format!("{CAMBRIDGE_HEADER}seq2/frame00001.png 5 6 7 1.004 0 0 0\n"),
    );
    assert_eq!(
        cambridge_read(dir.path(), Some(10.0)).unwrap().frames[2]
            .pose
            .wxyz(),
        [1.0, 0.0, 0.0, 0.0]
    );
    // No frames.
    write(&dir.path().join("dataset_test.txt"), CAMBRIDGE_HEADER);
    assert_has(
        &error(cambridge_read(dir.path(), Some(10.0))),
        &["dataset_test.txt", "no frames"],
    );
}

#[test]
fn cambridge_bad_nvm() {
    let dir = cambridge_fixture();
    let bad = nvm(1.0, 1.0).replace("seq1/frame00002.jpg 120", "seq1/frame00002.jpg abc");
    write(&dir.path().join("reconstruction.nvm"), &bad);
    assert_has(
        &error(cambridge_read(dir.path(), None)),
        &["reconstruction.nvm:5: field focal", "not a number"],
    );
    let bad = nvm(1.0, 1.0).replace(
        "seq1/frame00002.jpg 120 1 0 0 0 0 0 0 0 0",
        "seq1/frame00002.jpg 120 1 0",
    );
    write(&dir.path().join("reconstruction.nvm"), &bad);
    assert_has(
        &error(cambridge_read(dir.path(), None)),
        &["reconstruction.nvm:5: field qy", "found 4"],
    );
    write(&dir.path().join("reconstruction.nvm"), "NVM_V2\n");
    assert_has(
        &error(cambridge_read(dir.path(), None)),
        &["reconstruction.nvm:1: ", "NVM_V3"],
    );
    // Without points the focal length still counts.
    write(
        &dir.path().join("reconstruction.nvm"),
        "NVM_V3\n\n1\nx.jpg 321.5 1 0 0 0 0 0 0 0 0\n",
    );
    assert_eq!(cambridge_read(dir.path(), None).unwrap().camera.fx, 321.5);
}

// ---------------------------------------------------------------------------------------
// 7-Scenes

/// Camera-to-world: 90 degrees about x, centre (0.5, -0.25, 1.5).
const POSE_X90: &str = "1.0000000e+00 0.0000000e+00 0.0000000e+00 5.0000000e-01\n\
                        0.0000000e+00 0.0000000e+00 -1.0000000e+00 -2.5000000e-01\n\
                        0.0000000e+00 1.0000000e+00 0.0000000e+00 1.5000000e+00\n\
                        0.0000000e+00 0.0000000e+00 0.0000000e+00 1.0000000e+00\n";
/// Camera-to-world Rz(90) Ry(45), written with 7 digits as 7-Scenes does, centre (1, 2, 3).
const POSE_ZY: &str = "0.0000000 -1.0000000 0.0000000 1\n0.7071068 0 0.7071068 2\n-0.7071068 0.0 0.7071068 3\n0 0 0 1\n";
const IDENTITY: &str = "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";

/// seq-01 (train) with frames 0 and 1, seq-02 (test) with frame 0, images `size`.
fn sevenscenes_fixture(size: (u32, u32)) -> TempDir {
    let dir = TempDir::new().unwrap();
    let root = dir.path();
    write(&root.join("TrainSplit.txt"), "sequence1\n");
    write(&root.join("TestSplit.txt"), "sequence2\n\n");
    for (frame, pose) in [
        ("seq-01/frame-000000", POSE_X90),
        ("seq-01/frame-000001", POSE_ZY),
        ("seq-02/frame-000000", IDENTITY),
    ] {
        write(&root.join(format!("{frame}.pose.txt")), pose);
        png(&root.join(format!("{frame}.color.png")), size.0, size.1);
        png16(&root.join(format!("{frame}.depth.png")), size.0, size.1);
    }
    dir
}

#[test]
fn sevenscenes_imports_poses_and_camera() {
    let dir = sevenscenes_fixture((640, 480));
    let d = import(Format::SevenScenes, dir.path(), &ImportOptions::default()).unwrap();
    assert_eq!(d.camera, Camera::pinhole(640, 480, 585.0));
    assert_eq!((d.camera.cx, d.camera.cy), (320.0, 240.0));
    let names: Vec<_> = d
        .frames
        .iter()
        .map(|f| (f.image.to_str().unwrap(), f.split.as_str()))
        .collect();
    assert_eq!(
        names,
        [
            ("seq-01/frame-000000.color.png", "train"),
            ("seq-01/frame-000001.color.png", "train"),
            ("seq-02/frame-000000.color.png", "test")
        ]
    );
    assert_eq!(
        d.frames[0].depth.as_deref(),
        Some(Path::new("seq-01/frame-000000.depth.png"))
    );
    let p = &d.frames[0].pose;
    assert_position(p, [0.5, -0.25, 1.5]);
    assert_rotation(
        p,
        [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]],
        1e-12,
    );
    assert_wxyz(p, [H, H, 0.0, 0.0], 1e-12);
    let p = &d.frames[1].pose;
    assert_position(p, [1.0, 2.0, 3.0]);
    // Rz(90) Ry(45) = [[0,-1,0],[h,0,h],[-h,0,h]], re-orthonormalized from 7 digits.
    let m = Matrix3::new(0.0, -1.0, 0.0, H, 0.0, H, -H, 0.0, H);
    assert!(
        (p.rotation_matrix() - m).abs().max() < 1e-6,
        "{}",
        p.rotation_matrix()
    );
    assert!((p.rotation.quaternion().norm() - 1.0).abs() < 1e-12);
    assert_eq!(d.frames[2].pose.wxyz(), [1.0, 0.0, 0.0, 0.0]);
}

#[test]
fn sevenscenes_resized_and_without_depth() {
    let dir = sevenscenes_fixture((64, 48));
    for frame in [
        "seq-01/frame-000000",
        "seq-01/frame-000001",
        "seq-02/frame-000000",
    ] {
        fs::remove_file(dir.path().join(format!("{frame}.depth.png"))).unwrap();
    }
    let d = sevenscenes::read(dir.path()).unwrap();
    assert_eq!(d.camera, Camera::pinhole(64, 48, 58.5));
    assert!(d.frames.iter().all(|f| f.depth.is_none()));
}

use locbench::data::sevenscenes;

fn sevenscenes_pose_error(pose: &str) -> String {
    let dir = sevenscenes_fixture((8, 6));
    write(&dir.path().join("seq-01/frame-000001.pose.txt"), pose);
    error(sevenscenes::read(dir.path()))
}

#[test]
fn sevenscenes_bad_poses() {
    let e = sevenscenes_pose_error("1 0 0 0\n0 1 0\n0 0 1 0\n0 0 0 1\n");
    assert_has(
        &e,
        &["frame-000001.pose.txt:2: field m24", "expected 4 columns"],
    );
    let e = sevenscenes_pose_error("1 0 0 0\n0 1 0 0\n0 x 1 0\n0 0 0 1\n");
    assert_has(&e, &["frame-000001.pose.txt:3: field m32", "not a number"]);
    let e = sevenscenes_pose_error("1 0 0 0\n0 1 0 -inf\n0 0 1 0\n0 0 0 1\n");
    assert_has(&e, &["frame-000001.pose.txt:2: field m24", "infinite"]);
    let e = sevenscenes_pose_error("1 0 0 NaN\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
    assert_has(&e, &["frame-000001.pose.txt:1: field m14", "NaN"]);
    let e = sevenscenes_pose_error("2 0 0 0\n0 2 0 0\n0 0 2 0\n0 0 0 1\n");
    assert_has(
        &e,
        &["frame-000001.pose.txt:1: field rotation", "not a rotation"],
    );
    let e = sevenscenes_pose_error("1 0 0 0\n0 1 0 0\n0 0 -1 0\n0 0 0 1\n");
    assert_has(
        &e,
        &["frame-000001.pose.txt:1: field rotation", "determinant"],
    );
    let e = sevenscenes_pose_error("1 0 0 0\n0 1 0 0\n0 0 1 0\n");
    assert_has(&e, &["frame-000001.pose.txt:4: field row 4", "found 3"]);
    let e = sevenscenes_pose_error("1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n0 0 0 1\n");
    assert_has(&e, &["frame-000001.pose.txt:5: ", "extra line"]);
    let e = sevenscenes_pose_error("1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 1 1\n");
    assert_has(&e, &["frame-000001.pose.txt:4: field m41..m44", "0 0 0 1"]);
}

#[test]
fn sevenscenes_bad_lists_and_files() {
    let dir = sevenscenes_fixture((8, 6));
    write(&dir.path().join("TestSplit.txt"), "sequence2\nsequence1\n");
    assert_has(
        &error(sevenscenes::read(dir.path())),
        &[
            "TestSplit.txt:2: field sequence",
            "TrainSplit.txt:1",
            "duplicate",
        ],
    );
    write(&dir.path().join("TestSplit.txt"), "seq2\n");
    assert_has(
        &error(sevenscenes::read(dir.path())),
        &["TestSplit.txt:1: field sequence", "sequenceN"],
    );
    write(&dir.path().join("TestSplit.txt"), "sequence7\n");
    assert_has(
        &error(sevenscenes::read(dir.path())),
        &["TestSplit.txt:1: field sequence", "seq-07"],
    );
    write(&dir.path().join("TestSplit.txt"), "\n");
    assert_has(
        &error(sevenscenes::read(dir.path())),
        &["TestSplit.txt", "no frames"],
    );
    write(&dir.path().join("TestSplit.txt"), "sequence2\n");
    fs::remove_file(dir.path().join("seq-01/frame-000001.color.png")).unwrap();
    fs::remove_file(dir.path().join("seq-01/frame-000000.depth.png")).unwrap();
    let e = error(sevenscenes::read(dir.path()));
    assert_has(
        &e,
        &[
            "TrainSplit.txt",
            "2 image file(s) missing",
            "seq-01/frame-000000.depth.png",
            "seq-01/frame-000001.color.png",
        ],
    );
}

// ---------------------------------------------------------------------------------------
// KITTI odometry

const CALIB: &str =
    "P0: 7.0e+02 0 6.0e+02 0 0 701 180 0 0 0 1 0\nP1: 7.0e+02 0 6.0e+02 -386 0 701 180 0 0 0 1 0\n";
const KITTI_IDENTITY: &str = "1 0 0 0 0 1 0 0 0 0 1 0";
/// Camera-to-world 90 degrees about z, centre (1.5, -2, 3.25).
const KITTI_Z90: &str = "0.000000e+00 -1.000000e+00 0.000000e+00 1.500000e+00 1.000000e+00 0.000000e+00 0.000000e+00 -2.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 3.250000e+00";

/// Sequences 00 (2 frames) and 01 (1 frame) with poses, 11 without.
fn kitti_fixture() -> TempDir {
    let dir = TempDir::new().unwrap();
    let root = dir.path();
    write(
        &root.join("poses/00.txt"),
        &format!("{KITTI_IDENTITY}\n{KITTI_Z90}\n"),
    );
    write(&root.join("poses/01.txt"), &format!("{KITTI_Z90}\n\n"));
    for (seq, frames) in [("00", 2), ("01", 1), ("11", 1)] {
        write(&root.join(format!("sequences/{seq}/calib.txt")), CALIB);
        for i in 0..frames {
            png(
                &root.join(format!("sequences/{seq}/image_0/{i:06}.png")),
                12,
                4,
            );
        }
    }
    dir
}

use locbench::data::kitti;

#[test]
fn kitti_root_and_sequence_folder() {
    let dir = kitti_fixture();
    let d = import(Format::Kitti, dir.path(), &ImportOptions::default()).unwrap();
    let camera = Camera {
        fy: 701.0,
        cy: 180.0,
        ..Camera::pinhole(12, 4, 700.0)
    };
    let camera = Camera {
        cx: 600.0,
        ..camera
    };
    assert_eq!(d.camera, camera);
    let names: Vec<_> = d
        .frames
        .iter()
        .map(|f| (f.image.to_str().unwrap(), f.split.as_str()))
        .collect();
    assert_eq!(
        names,
        [
            ("sequences/00/image_0/000000.png", "00"),
            ("sequences/00/image_0/000001.png", "00"),
            ("sequences/01/image_0/000000.png", "01")
        ]
    );
    assert_eq!(d.frames[0].pose.wxyz(), [1.0, 0.0, 0.0, 0.0]);
    assert_position(&d.frames[0].pose, [0.0, 0.0, 0.0]);
    let p = &d.frames[1].pose;
    assert_position(p, [1.5, -2.0, 3.25]);
    assert_rotation(
        p,
        [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
        1e-12,
    );
    assert_wxyz(p, [H, 0.0, 0.0, H], 1e-12);

    // One sequence folder: poses from ../../poses/01.txt, names relative to the folder.
    let d = kitti::read(&dir.path().join("sequences/01")).unwrap();
    assert_eq!(d.root, dir.path().join("sequences/01"));
    assert_eq!(d.frames.len(), 1);
    assert_eq!(
        (
            d.frames[0].image.to_str().unwrap(),
            d.frames[0].split.as_str()
        ),
        ("image_0/000000.png", "01")
    );
    assert_eq!(d.frames[0].pose, *p);

    // A standalone sequence folder with its own poses.txt and an unnamed calib line.
    let solo = dir.path().join("solo/05");
    write(&solo.join("poses.txt"), &format!("{KITTI_Z90}\n"));
    write(&solo.join("calib.txt"), "700 0 600 0 0 701 180 0 0 0 1 0\n");
    png(&solo.join("image_0/000000.png"), 12, 4);
    let d = kitti::read(&solo).unwrap();
    assert_eq!(
        (d.camera.clone(), d.frames[0].split.as_str()),
        (camera, "05")
    );
    fs::remove_file(solo.join("poses.txt")).unwrap();
    assert_has(&error(kitti::read(&solo)), &["poses.txt", "not found"]);
    assert_has(
        &error(kitti::read(dir.path().join("poses").as_path())),
        &["neither a KITTI odometry root"],
    );
}

#[test]
fn kitti_bad_input() {
    let case = |file: &str, text: &str| {
        let dir = kitti_fixture();
        write(&dir.path().join(file), text);
        error(kitti::read(dir.path()))
    };
    let e = case(
        "poses/00.txt",
        &format!("{KITTI_IDENTITY}\n1 0 0 0 0 1 0 0 0 0 1\n"),
    );
    assert_has(&e, &["00.txt:2: field tz", "expected 12 columns"]);
    let e = case(
        "poses/00.txt",
        &format!("{KITTI_IDENTITY}\n1 0 0 0 0 1 0 ty 0 0 1 0\n"),
    );
    assert_has(&e, &["00.txt:2: field ty", "not a number"]);
    let e = case(
        "poses/00.txt",
        &format!("{KITTI_IDENTITY}\n1 0 0 0 0 1 0 0 0 0 1 nan\n"),
    );
    assert_has(&e, &["00.txt:2: field tz", "NaN"]);
    let e = case(
        "poses/00.txt",
        &format!("{KITTI_IDENTITY}\n1 0 0 inf 0 1 0 0 0 0 1 0\n"),
    );
    assert_has(&e, &["00.txt:2: field tx", "infinite"]);
    let e = case(
        "poses/00.txt",
        &format!("{KITTI_IDENTITY}\n1 0 0 0 0 1.5 0 0 0 0 1 0\n"),
    );
    assert_has(&e, &["00.txt:2: field rotation", "not a rotation"]);
    let e = case(
        "poses/00.txt",
        &format!("{KITTI_IDENTITY}\n\n{KITTI_IDENTITY}\n"),
    );
    assert_has(&e, &["00.txt:2: ", "blank line"]);
    let e = case(
        "poses/00.txt",
        &format!("{KITTI_IDENTITY}\n{KITTI_IDENTITY}\n{KITTI_IDENTITY}\n{KITTI_IDENTITY}\n"),
    );
    assert_has(
        &e,
        &[
            "00.txt",
            "2 image file(s) missing",
            "sequences/00/image_0/000002.png",
        ],
    );
    let e = case("poses/01.txt", "\n");
    assert_has(&e, &["01.txt", "no frames"]);
    let e = case(
        "sequences/01/calib.txt",
        "P0: 718.856 0 607.1928 0 0 718.856 185.2157 0 0 0 1 0\n",
    );
    assert_has(
        &e,
        &["sequences/01/calib.txt", "share one camera", "sequence 00"],
    );
    let e = case(
        "sequences/00/calib.txt",
        "P0: 700 0 600 0 0 701 180 0 0 0 1\n",
    );
    assert_has(&e, &["calib.txt:1: field P[11]"]);
    let e = case(
        "sequences/00/calib.txt",
        "P1: 700 0 600 0 0 701 180 0 0 0 1 0\n",
    );
    assert_has(&e, &["calib.txt", "P0:"]);
}

#[test]
fn manifest_write_refuses_paths_outside_the_root() {
    let dir = TempDir::new().unwrap();
    let frame = Frame {
        image: PathBuf::from("/etc/passwd"),
        split: "train".into(),
        pose: Pose::new(Vector3::zeros(), UnitQuaternion::identity()),
        depth: None,
    };
    let dataset = Dataset {
        name: "x".into(),
        root: dir.path().join("a"),
        camera: Camera::pinhole(2, 2, 1.0),
        split_cameras: Default::default(),
        frames: vec![frame],
    };
    let e = manifest::write(&dataset, &dir.path().join("b")).unwrap_err();
    assert!(e.to_string().contains("not a path relative"), "{e}");
}

#[test]
fn images_that_do_not_fit_the_camera_are_refused_with_both_sizes() {
    // The manifest's camera says 4 x 3; image b is 6 x 3.
    let poses =
        format!("{HEADER}\nimages/a.png,train,0,0,0,1,0,0,0\nimages/b.png,test,1,0,0,1,0,0,0\n");
    let imported = |dir: &TempDir| {
        error(import(
            Format::Manifest,
            dir.path(),
            &ImportOptions::default(),
        ))
    };
    let dir = manifest_fixture(&poses);
    png(&dir.path().join("images/b.png"), 6, 3);
    let e = imported(&dir);
    assert_has(
        &e,
        &[
            "images/b.png",
            "6 x 3 pixels where the camera is 4 x 3",
            "1 of 2 images",
        ],
    );
    // A depth image of another size than its colour image.
    let poses = format!("{HEADER},depth\nimages/a.png,train,0,0,0,1,0,0,0,depth/a.png\n");
    let dir = manifest_fixture(&poses);
    png16(&dir.path().join("depth/a.png"), 2, 3);
    let e = imported(&dir);
    assert_has(
        &e,
        &[
            "depth/a.png",
            "depth image of 2 x 3 pixels",
            "images/a.png is 4 x 3",
        ],
    );
    // 7-Scenes takes its camera from the first image: a later one of another size is named.
    let dir = sevenscenes_fixture((8, 6));
    png(&dir.path().join("seq-02/frame-000000.color.png"), 10, 6);
    let e = error(import(
        Format::SevenScenes,
        dir.path(),
        &ImportOptions::default(),
    ));
    assert_has(
        &e,
        &[
            "seq-02/frame-000000.color.png",
            "10 x 6 pixels where the camera is 8 x 6",
        ],
    );
}

// ---------------------------------------------------------------------------------------
// COLMAP

use locbench::data::colmap;

/// (id, world-to-camera rotation (w, x, y, z), translation, camera id, name).
type ColmapImage = (u32, [f64; 4], [f64; 3], u32, &'static str);

/// A COLMAP model the tests write as text and as binary files: cameras in COLMAP's pixel
/// convention (the upper left pixel's centre at (0.5, 0.5)), world-to-camera poses, and 2D
/// points computed here with COLMAP's projection from the 3D points.
struct ColmapModel {
    /// (id, model, params).
    cameras: Vec<(u32, &'static str, Vec<f64>)>,
    images: Vec<ColmapImage>,
    /// (id, xyz).
    points: Vec<(u64, [f64; 3])>,
    /// Per image: its 2D points as (x, y, point id), -1 for a point not triangulated.
    observations: Vec<Vec<(f64, f64, i64)>>,
}

const COLMAP_W: u32 = 64;
const COLMAP_H: u32 = 48;

/// COLMAP's projection, written from its documentation of the models: x_cam = R(q) X + t,
/// (u, v) = (x/z, y/z) distorted by the model, then f * u + c.
fn colmap_project(model: &str, p: &[f64], q: [f64; 4], t: [f64; 3], x: [f64; 3]) -> (f64, f64) {
    let r = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
    let c = r.transform_vector(&Vector3::from(x)) + Vector3::from(t);
    let (u, v) = (c.x / c.z, c.y / c.z);
    let (fx, fy, cx, cy, k1, k2, p1, p2) = match model {
        "SIMPLE_PINHOLE" => (p[0], p[0], p[1], p[2], 0.0, 0.0, 0.0, 0.0),
        "PINHOLE" => (p[0], p[1], p[2], p[3], 0.0, 0.0, 0.0, 0.0),
        "SIMPLE_RADIAL" => (p[0], p[0], p[1], p[2], p[3], 0.0, 0.0, 0.0),
        "RADIAL" => (p[0], p[0], p[1], p[2], p[3], p[4], 0.0, 0.0),
        "OPENCV" => (p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]),
        m => panic!("{m}"),
    };
    let r2 = u * u + v * v;
    let radial = k1 * r2 + k2 * r2 * r2;
    let du = u * radial + 2.0 * p1 * u * v + p2 * (r2 + 2.0 * u * u);
    let dv = v * radial + 2.0 * p2 * u * v + p1 * (r2 + 2.0 * v * v);
    (fx * (u + du) + cx, fy * (v + dv) + cy)
}

impl ColmapModel {
    /// Five images a..e; camera 1 (OPENCV) takes a, b, c, camera 3 (the same values under
    /// another id, as COLMAP gives each image its own camera) takes e, and d takes
    /// `d_camera`: 2 (SIMPLE_RADIAL), or 1.
    fn new(d_camera: u32) -> Self {
        let cameras = vec![
            (
                1,
                "OPENCV",
                vec![50.0, 52.0, 32.5, 24.25, -0.1, 0.02, 0.001, -0.002],
            ),
            (2, "SIMPLE_RADIAL", vec![55.0, 31.0, 23.0, 0.05]),
            (
                3,
                "OPENCV",
                vec![50.0, 52.0, 32.5, 24.25, -0.1, 0.02, 0.001, -0.002],
            ),
        ];
        let turn = |axis: Vector3<f64>, deg: f64| -> [f64; 4] {
            let q = UnitQuaternion::from_axis_angle(
                &nalgebra::Unit::new_normalize(axis),
                deg.to_radians(),
            );
            let q = q.quaternion();
            [q.w, q.i, q.j, q.k]
        };
        // Image ids out of name order, as COLMAP's are.
        let images = vec![
            (7, [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 5.0], 1, "a.png"),
            (
                3,
                turn(Vector3::new(0.0, 1.0, 0.0), 10.0),
                [0.5, -0.2, 5.5],
                1,
                "b.png",
            ),
            (
                12,
                turn(Vector3::new(1.0, 0.3, 0.0), -8.0),
                [-0.4, 0.3, 4.8],
                1,
                "c.png",
            ),
            (
                5,
                turn(Vector3::new(0.2, 1.0, 0.4), 15.0),
                [0.2, 0.1, 6.0],
                d_camera,
                "d.png",
            ),
            // A quaternion with w < 0 (the same rotation as its negative).
            (
                9,
                turn(Vector3::new(0.0, 0.0, 1.0), 200.0),
                [0.1, 0.2, 5.2],
                3,
                "e.png",
            ),
        ];
        let points = vec![
            (101, [0.0, 0.0, 0.0]),
            (102, [1.0, 0.5, 0.3]),
            (205, [-0.8, 0.6, -0.4]),
            (230, [0.4, -0.9, 0.7]),
            (311, [-0.6, -0.5, 0.2]),
        ];
        let observations = images
            .iter()
            .map(|&(_, q, t, cam, _)| {
                let (_, model, params) = cameras.iter().find(|c| c.0 == cam).unwrap();
                let mut obs: Vec<(f64, f64, i64)> = points
                    .iter()
                    .map(|&(id, x)| {
                        let (u, v) = colmap_project(model, params, q, t, x);
                        (u, v, id as i64)
                    })
                    .collect();
                // A feature that was not triangulated.
                obs.insert(1, (10.0, 11.0, -1));
                obs
            })
            .collect();
        ColmapModel {
            cameras,
            images,
            points,
            observations,
        }
    }

    /// The track of each point: (image id, 2D point index).
    fn track(&self, point: u64) -> Vec<(u32, u32)> {
        self.images
            .iter()
            .zip(&self.observations)
            .flat_map(|(image, obs)| {
                obs.iter()
                    .enumerate()
                    .filter(move |(_, o)| o.2 == point as i64)
                    .map(move |(k, _)| (image.0, k as u32))
            })
            .collect()
    }

    fn cameras_txt(&self) -> String {
        let mut s = String::from(
            "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n",
        );
        for (id, model, params) in &self.cameras {
            let p: Vec<String> = params.iter().map(|v| v.to_string()).collect();
            s += &format!("{id} {model} {COLMAP_W} {COLMAP_H} {}\n", p.join(" "));
        }
        s
    }

    fn images_txt(&self) -> String {
        let mut s = String::from(
            "# Image list with two lines of data per image:\n#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n#   POINTS2D[] as (X, Y, POINT3D_ID)\n",
        );
        for ((id, q, t, cam, name), obs) in self.images.iter().zip(&self.observations) {
            s += &format!(
                "{id} {} {} {} {} {} {} {} {cam} {name}\n",
                q[0], q[1], q[2], q[3], t[0], t[1], t[2]
            );
            let o: Vec<String> = obs.iter().map(|(x, y, p)| format!("{x} {y} {p}")).collect();
            s += &o.join(" ");
            s.push('\n');
        }
        s
    }

    fn points_txt(&self) -> String {
        let mut s = String::from("# 3D point list with one line of data per point:\n");
        for (id, x) in &self.points {
            let track: Vec<String> = self
                .track(*id)
                .iter()
                .map(|(i, k)| format!("{i} {k}"))
                .collect();
            s += &format!(
                "{id} {} {} {} 200 100 50 0.25 {}\n",
                x[0],
                x[1],
                x[2],
                track.join(" ")
            );
        }
        s
    }

    fn cameras_bin(&self) -> Vec<u8> {
        let mut b = (self.cameras.len() as u64).to_le_bytes().to_vec();
        for (id, model, params) in &self.cameras {
            let model_id: i32 = match *model {
                "SIMPLE_PINHOLE" => 0,
                "PINHOLE" => 1,
                "SIMPLE_RADIAL" => 2,
                "RADIAL" => 3,
                "OPENCV" => 4,
                m => panic!("{m}"),
            };
            b.extend(id.to_le_bytes());
            b.extend(model_id.to_le_bytes());
            b.extend((COLMAP_W as u64).to_le_bytes());
            b.extend((COLMAP_H as u64).to_le_bytes());
            params.iter().for_each(|p| b.extend(p.to_le_bytes()));
        }
        b
    }

    fn images_bin(&self) -> Vec<u8> {
        let mut b = (self.images.len() as u64).to_le_bytes().to_vec();
        for ((id, q, t, cam, name), obs) in self.images.iter().zip(&self.observations) {
            b.extend(id.to_le_bytes());
            q.iter().chain(t).for_each(|v| b.extend(v.to_le_bytes()));
            b.extend(cam.to_le_bytes());
            b.extend(name.as_bytes());
            b.push(0);
            b.extend((obs.len() as u64).to_le_bytes());
            for (x, y, p) in obs {
                b.extend(x.to_le_bytes());
                b.extend(y.to_le_bytes());
                b.extend((*p as u64).to_le_bytes());
            }
        }
        b
    }

    fn points_bin(&self) -> Vec<u8> {
        let mut b = (self.points.len() as u64).to_le_bytes().to_vec();
        for (id, x) in &self.points {
            b.extend(id.to_le_bytes());
            x.iter().for_each(|v| b.extend(v.to_le_bytes()));
            b.extend([200u8, 100, 50]);
            b.extend(0.25f64.to_le_bytes());
            let track = self.track(*id);
            b.extend((track.len() as u64).to_le_bytes());
            for (i, k) in track {
                b.extend(i.to_le_bytes());
                b.extend(k.to_le_bytes());
            }
        }
        b
    }

    /// A project folder: `sparse/0/` with the model as `ext` ("txt" or "bin"), `images/`.
    fn write(&self, ext: &str) -> TempDir {
        let dir = TempDir::new().unwrap();
        let sparse = dir.path().join("sparse/0");
        fs::create_dir_all(&sparse).unwrap();
        if ext == "txt" {
            fs::write(sparse.join("cameras.txt"), self.cameras_txt()).unwrap();
            fs::write(sparse.join("images.txt"), self.images_txt()).unwrap();
            fs::write(sparse.join("points3D.txt"), self.points_txt()).unwrap();
        } else {
            fs::write(sparse.join("cameras.bin"), self.cameras_bin()).unwrap();
            fs::write(sparse.join("images.bin"), self.images_bin()).unwrap();
            fs::write(sparse.join("points3D.bin"), self.points_bin()).unwrap();
        }
        for (_, _, _, _, name) in &self.images {
            png(&dir.path().join("images").join(name), COLMAP_W, COLMAP_H);
        }
        dir
    }
}

fn colmap_options(test_every: Option<usize>, test_list: Option<&str>) -> ImportOptions {
    ImportOptions {
        test_every,
        test_list: test_list.map(PathBuf::from),
        ..ImportOptions::default()
    }
}

#[test]
fn colmap_points_reproject_to_their_observations_through_the_imported_poses_and_cameras() {
    let m = ColmapModel::new(2);
    for ext in ["txt", "bin"] {
        let dir = m.write(ext);
        write(&dir.path().join("queries.txt"), "# queries\nd.png\n");
        let d = import(
            Format::Colmap,
            dir.path(),
            &colmap_options(None, Some("queries.txt")),
        )
        .unwrap();
        let names: Vec<(&str, &str)> = d
            .frames
            .iter()
            .map(|f| (f.image.to_str().unwrap(), f.split.as_str()))
            .collect();
        assert_eq!(
            names,
            [
                ("images/a.png", "train"),
                ("images/b.png", "train"),
                ("images/c.png", "train"),
                ("images/d.png", "test"),
                ("images/e.png", "train"),
            ],
            "{ext}"
        );
        // Camera 1 with the principal point moved to OpenCV's pixel centres; camera 3 (the
        // same values) is the same camera, camera 2 is the query split's.
        assert_eq!(
            d.camera,
            Camera {
                width: COLMAP_W,
                height: COLMAP_H,
                fx: 50.0,
                fy: 52.0,
                cx: 32.0,
                cy: 23.75,
                k1: -0.1,
                k2: 0.02,
                p1: 0.001,
                p2: -0.002,
            }
        );
        assert_eq!(
            d.split_cameras.get("test"),
            Some(&Camera {
                k1: 0.05,
                cx: 30.5,
                cy: 22.5,
                ..Camera::pinhole(COLMAP_W, COLMAP_H, 55.0)
            })
        );
        // Every triangulated 2D point, less COLMAP's half pixel, is where the imported camera
        // sees its 3D point from the imported camera-to-world pose.
        let mut checked = 0;
        for (image, obs) in m.images.iter().zip(&m.observations) {
            let frame = d
                .frames
                .iter()
                .find(|f| f.image.ends_with(image.4))
                .unwrap();
            let camera = d.camera_of(&frame.split);
            for &(x, y, id) in obs.iter().filter(|o| o.2 >= 0) {
                let point = m.points.iter().find(|p| p.0 == id as u64).unwrap().1;
                let seen = frame.pose.world_to_camera(&Vector3::from(point));
                let (u, v) = camera.project_distorted(&seen).unwrap();
                let err = ((u - (x - 0.5)).powi(2) + (v - (y - 0.5)).powi(2)).sqrt();
                assert!(err < 1e-6, "{ext} {}: point {id} off by {err} px", image.4);
                checked += 1;
            }
            // The camera centre is -R^T t.
            let r = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                image.1[0], image.1[1], image.1[2], image.1[3],
            ));
            let centre = -(r.inverse_transform_vector(&Vector3::from(image.2)));
            assert!((frame.pose.position - centre).norm() < 1e-12, "{ext}");
            assert!(frame.pose.wxyz()[0] >= 0.0);
        }
        assert_eq!(checked, 25);
        // The model itself: 2D points in locbench's pixels, the tracks as written.
        let model = colmap::read_model(&dir.path().join("sparse/0")).unwrap();
        let a = model.images.iter().find(|i| i.name == "a.png").unwrap();
        assert_eq!((a.id, a.camera_id, a.points2d.len()), (7, 1, 6));
        assert_eq!(a.points2d[1].point3d, None);
        assert_eq!(a.points2d[1].xy, [9.5, 10.5]);
        assert_eq!(model.points[&205].xyz, [-0.8, 0.6, -0.4]);
        assert_eq!(model.points[&205].track, m.track(205));
        assert_eq!(model.points[&205].track.len(), 5);
        let s = d.summary();
        assert!(
            s.contains("split train: 4 images") && s.contains("split test: 1 images"),
            "{s}"
        );
        assert!(
            s.contains("camera of split test: 64 x 48 px, fx 55.0"),
            "{s}"
        );
    }
    // The text and binary models give the same data set, bit for bit.
    let (t, b) = (m.write("txt"), m.write("bin"));
    let opts = colmap_options(Some(5), None);
    let dt = import(Format::Colmap, t.path(), &opts);
    let db = import(Format::Colmap, b.path(), &opts);
    // test_every = 5 makes a (the first in name order) the one query, and leaves d (camera
    // 2) in train with camera 1's images: refused (see the next test); with d on camera 1:
    assert!(dt.is_err() && db.is_err());
    let m1 = ColmapModel::new(1);
    let (t, b) = (m1.write("txt"), m1.write("bin"));
    let dt = import(Format::Colmap, t.path(), &opts).unwrap();
    let db = import(Format::Colmap, b.path(), &opts).unwrap();
    let strip = |d: &Dataset| -> Vec<Frame> { d.frames.clone() };
    assert_eq!(strip(&dt), strip(&db));
    assert_eq!(dt.camera, db.camera);
    assert!(dt.split_cameras.is_empty());
    let splits: Vec<&str> = dt.frames.iter().map(|f| f.split.as_str()).collect();
    assert_eq!(splits, ["test", "train", "train", "train", "train"]);
    let opts = colmap_options(Some(2), None);
    let d = import(Format::Colmap, t.path(), &opts).unwrap();
    let splits: Vec<&str> = d.frames.iter().map(|f| f.split.as_str()).collect();
    assert_eq!(splits, ["test", "train", "test", "train", "test"]);
    // Without a rule, every image is a training image.
    let d = import(Format::Colmap, t.path(), &ImportOptions::default()).unwrap();
    assert!(d.frames.iter().all(|f| f.split == "train"));

    // The command line summarizes it, nearest training camera included, and a suite takes
    // the rule.
    let dir = t.path().to_str().unwrap();
    let (ok, out, err) = common::bench(
        &[
            "data",
            "import",
            "--format",
            "colmap",
            dir,
            "--test-every",
            "2",
        ],
        &t.path().join("cache"),
    );
    assert!(ok, "{err}");
    assert!(out.contains("split train: 2 images"), "{out}");
    assert!(
        out.contains("split test: 3 images") && out.contains("nearest train camera"),
        "{out}"
    );
    let (ok, _, err) = common::bench(
        &[
            "data",
            "import",
            "--format",
            "colmap",
            dir,
            "--test-list",
            "missing.txt",
        ],
        &t.path().join("cache"),
    );
    assert!(
        !ok && err.contains("missing.txt") && err.contains("cannot read"),
        "{err}"
    );
    let suite = locbench::suite::Suite::parse(
        &format!("name = \"c\"\nsequences = [\"test\"]\n[data.import]\nformat = \"colmap\"\npath = {dir:?}\ntest_every = 2\n[[training_sets]]\nname = \"Train\"\nsplits = [\"train\"]\n"),
        Path::new("c.toml"),
    )
    .unwrap();
    let locbench::suite::DataSpec::Import(spec) = &suite.data else {
        panic!("import")
    };
    let d = import(spec.format, &spec.path, &spec.options()).unwrap();
    assert_eq!(d.split_counts().get("test"), Some(&3));

    // The committed suite for a user's own model plans every job on this one: classical
    // per feature type, and each network trained and predicted.
    let text = fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("suites/colmap.toml"))
        .unwrap()
        .replace("${LOCBENCH_COLMAP}", dir);
    let suite = locbench::suite::Suite::parse(&text, Path::new("colmap.toml")).unwrap();
    use locbench::run::plan::{JobKind, Plan};
    let plan = Plan::new(&suite);
    let count = |is: fn(&JobKind) -> bool| plan.jobs.iter().filter(|j| is(&j.kind)).count();
    assert_eq!(count(|k| matches!(k, JobKind::Classical { .. })), 3);
    assert_eq!(count(|k| matches!(k, JobKind::Train { .. })), 2);
    assert_eq!(count(|k| matches!(k, JobKind::Predict { .. })), 2);

    // Table 1's coverage of the queries (a, c, e) by the training cameras (b, d): the median
    // over the queries of the distance to the nearest training centre, by brute force here.
    let centre = |name: &str| {
        let (_, q, t, _, _) = m1.images.iter().find(|i| i.4 == name).unwrap();
        let r = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
        -(r.inverse_transform_vector(&Vector3::from(*t)))
    };
    let mut nearest: Vec<f64> = ["a.png", "c.png", "e.png"]
        .iter()
        .map(|q| {
            ["b.png", "d.png"]
                .iter()
                .map(|t| (centre(q) - centre(t)).norm())
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    nearest.sort_by(f64::total_cmp);
    let table = locbench::report::table1::build(
        &["test".to_string()],
        &[locbench::report::table1::SetSplits {
            name: "Train".into(),
            per_sequence: vec![vec!["train".into()]],
        }],
        &d,
        &Default::default(),
    );
    let cell = &table.rows[0].cells[0];
    assert_eq!((cell.real, cell.rendered), (2, 0));
    let median = cell.coverage.unwrap().median_m;
    assert!(
        (median - nearest[1]).abs() < 1e-9,
        "{median} vs {nearest:?}"
    );
}

/// The model of `ColmapModel::new(1)` as text with one file edited by `edit`; the error.
fn colmap_txt_error(file: &str, edit: impl Fn(String) -> String) -> String {
    let m = ColmapModel::new(1);
    let dir = m.write("txt");
    let path = dir.path().join("sparse/0").join(file);
    let text = fs::read_to_string(&path).unwrap();
    fs::write(&path, edit(text)).unwrap();
    error(import(
        Format::Colmap,
        dir.path(),
        &ImportOptions::default(),
    ))
}

/// The same with a binary file edited.
fn colmap_bin_error(file: &str, edit: impl Fn(&mut Vec<u8>)) -> String {
    let m = ColmapModel::new(1);
    let dir = m.write("bin");
    let path = dir.path().join("sparse/0").join(file);
    let mut bytes = fs::read(&path).unwrap();
    edit(&mut bytes);
    fs::write(&path, bytes).unwrap();
    error(import(
        Format::Colmap,
        dir.path(),
        &ImportOptions::default(),
    ))
}

#[test]
fn colmap_bad_input_names_file_line_and_field() {
    // An unknown camera model and one COLMAP has but locbench does not take (line 4 is
    // camera 2's: two comment lines, then cameras 1 and 2).
    let e = colmap_txt_error("cameras.txt", |t| t.replace("SIMPLE_RADIAL", "WEIRD_LENS"));
    assert_has(
        &e,
        &[
            "cameras.txt:4: field MODEL",
            "unknown camera model \"WEIRD_LENS\"",
            "SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV",
        ],
    );
    let e = colmap_txt_error("cameras.txt", |t| {
        t.replace(
            "SIMPLE_RADIAL 64 48 55 31 23 0.05",
            "OPENCV_FISHEYE 64 48 55 55 31 23 0.1 0 0 0",
        )
    });
    assert_has(
        &e,
        &[
            "cameras.txt:4: field MODEL",
            "camera model OPENCV_FISHEYE is not supported",
        ],
    );
    let e = colmap_txt_error("cameras.txt", |t| t.replace("31 23 0.05", "31 23"));
    assert_has(&e, &["cameras.txt:4: field PARAMS k", "missing"]);
    let e = colmap_txt_error("cameras.txt", |t| {
        t.replace("2 SIMPLE_RADIAL 64 48 55", "2 SIMPLE_RADIAL 64 48 -55")
    });
    assert_has(&e, &["cameras.txt:4: field PARAMS f", "positive"]);
    // images.txt: 3 comment lines, then two lines per image (a on lines 4-5, b on 6-7, ...).
    let e = colmap_txt_error("images.txt", |t| {
        let mut lines: Vec<String> = t.lines().map(str::to_string).collect();
        lines[6] = lines[6].replacen(" 101", " 999", 1);
        lines.join("\n")
    });
    assert_has(
        &e,
        &[
            "images.txt:7: field POINT3D_ID",
            "2D point 0 of image b.png observes 3D point 999, which is not in",
            "points3D.txt",
        ],
    );
    let e = colmap_txt_error("images.txt", |t| t.replacen("7 1 0 0 0", "7 1.2 0 0 0", 1));
    assert_has(
        &e,
        &["images.txt:4: field QW,QX,QY,QZ", "quaternion norm 1.2000"],
    );
    let e = colmap_txt_error("images.txt", |t| t.replacen(" 1 c.png", " 4 c.png", 1));
    assert_has(
        &e,
        &[
            "images.txt:8: field CAMERA_ID",
            "camera 4 of image c.png is not in",
            "cameras.txt",
        ],
    );
    let e = colmap_txt_error("images.txt", |t| t.replacen(" 10 11 -1", " 10 11", 1));
    assert_has(
        &e,
        &[
            "images.txt:5: field POINTS2D",
            "17 values, expected X Y POINT3D_ID triples",
        ],
    );
    let e = colmap_txt_error("images.txt", |t| t.replacen(" 1 c.png", " 1 b.png", 1));
    assert_has(&e, &["images.txt:", "field NAME", "duplicate image b.png"]);
    let e = colmap_txt_error("images.txt", |t| t.replacen(" 1 c.png", " 1 ../c.png", 1));
    assert_has(&e, &["images.txt:8: field NAME", "without `..`"]);
    let e = colmap_txt_error("points3D.txt", |t| t.replacen(" 0.25 7 0", " 0.25 8 0", 1));
    assert_has(
        &e,
        &[
            "points3D.txt:2: field TRACK",
            "3D point 101 is observed by image 8, which is not in the model",
        ],
    );
    let e = colmap_txt_error("points3D.txt", |t| t.replacen(" 0.25 7 0", " 0.25 7 40", 1));
    assert_has(
        &e,
        &[
            "points3D.txt:2: field TRACK",
            "2D point 40 of image 7, which has 6 2D points",
        ],
    );
    // An image missing on disk, at its line.
    let m = ColmapModel::new(1);
    let dir = m.write("txt");
    fs::remove_file(dir.path().join("images/c.png")).unwrap();
    let e = error(import(
        Format::Colmap,
        dir.path(),
        &ImportOptions::default(),
    ));
    assert_has(
        &e,
        &[
            "images.txt:8: field NAME",
            "image file images/c.png not found",
            "1 of the 5",
        ],
    );
    // Split rules: an unknown query name at its line, and a split with two cameras.
    write(&dir.path().join("images/c.png"), "");
    png(&dir.path().join("images/c.png"), COLMAP_W, COLMAP_H);
    write(&dir.path().join("q.txt"), "a.png\n\nzz.png\n");
    let e = error(import(
        Format::Colmap,
        dir.path(),
        &colmap_options(None, Some("q.txt")),
    ));
    assert_has(
        &e,
        &[
            "q.txt:3: field image",
            "\"zz.png\" is not a registered image",
        ],
    );
    let e = error(import(
        Format::Colmap,
        dir.path(),
        &colmap_options(Some(1), None),
    ));
    assert_has(&e, &["test_every must be at least 2"]);
    let e = error(import(
        Format::Colmap,
        dir.path(),
        &colmap_options(Some(2), Some("q.txt")),
    ));
    assert_has(&e, &["not both"]);
    let e = error(import(
        Format::Cambridge,
        dir.path(),
        &colmap_options(Some(2), None),
    ));
    assert_has(&e, &["split a COLMAP model", "cambridge"]);
    let m2 = ColmapModel::new(2);
    let dir = m2.write("txt");
    let e = error(import(
        Format::Colmap,
        dir.path(),
        &colmap_options(Some(2), None),
    ));
    assert_has(
        &e,
        &[
            "images.txt:10: field CAMERA_ID",
            "image d.png has camera 2",
            "b.png of the same split \"train\" has camera 1",
            "one camera per split",
        ],
    );
    // No model at all.
    let empty = TempDir::new().unwrap();
    let e = error(import(
        Format::Colmap,
        empty.path(),
        &ImportOptions::default(),
    ));
    assert_has(&e, &["sparse/0/cameras.bin", "no COLMAP model"]);
}

#[test]
fn colmap_bad_binary_input_names_file_record_and_field() {
    // Camera 2's model id (after the count, camera 1's 4 + 4 + 16 + 64 bytes and camera
    // 2's id) is an unsupported model.
    let e = colmap_bin_error("cameras.bin", |b| {
        b[8 + 88 + 4..8 + 88 + 8].copy_from_slice(&5i32.to_le_bytes())
    });
    assert_has(
        &e,
        &[
            "cameras.bin: field MODEL of record 2",
            "camera model OPENCV_FISHEYE is not supported",
        ],
    );
    let e = colmap_bin_error("cameras.bin", |b| {
        b[8 + 88 + 4..8 + 88 + 8].copy_from_slice(&42i32.to_le_bytes())
    });
    assert_has(
        &e,
        &[
            "cameras.bin: field MODEL of record 2",
            "unknown camera model \"model id 42\"",
        ],
    );
    // Image a's qw (after the count and its id) made 1.2.
    let e = colmap_bin_error("images.bin", |b| {
        b[12..20].copy_from_slice(&1.2f64.to_le_bytes())
    });
    assert_has(
        &e,
        &[
            "images.bin: field QW,QX,QY,QZ of record 1",
            "quaternion norm 1.2000",
        ],
    );
    // Image a's first 2D point's point id: after the count, id, pose, camera id, "a.png\0"
    // and the point count, then x and y.
    let at = 8 + 4 + 56 + 4 + 6 + 8 + 16;
    let e = colmap_bin_error("images.bin", |b| {
        b[at..at + 8].copy_from_slice(&999u64.to_le_bytes())
    });
    assert_has(
        &e,
        &[
            "images.bin: field POINT3D_ID of record 1",
            "observes 3D point 999, which is not in",
            "points3D.bin",
        ],
    );
    let e = colmap_bin_error("images.bin", |b| b.truncate(b.len() - 3));
    assert_has(
        &e,
        &[
            "images.bin: field POINTS2D count of record 5",
            "6 records of at least 24 bytes do not fit",
        ],
    );
    let e = colmap_bin_error("cameras.bin", |b| b.truncate(b.len() - 3));
    assert_has(
        &e,
        &[
            "cameras.bin: field PARAMS p2 of record 3",
            "the value at byte 232 needs 8 bytes and the file ends at byte 237",
        ],
    );
    let e = colmap_bin_error("points3D.bin", |b| {
        b[..8].copy_from_slice(&(1u64 << 40).to_le_bytes())
    });
    assert_has(&e, &["points3D.bin: field point count", "do not fit"]);
    // An image missing on disk: its record and NAME.
    let m = ColmapModel::new(1);
    let dir = m.write("bin");
    fs::remove_file(dir.path().join("images/e.png")).unwrap();
    let e = error(import(
        Format::Colmap,
        dir.path(),
        &ImportOptions::default(),
    ));
    assert_has(
        &e,
        &[
            "images.bin: field NAME of record 5",
            "image file images/e.png not found",
        ],
    );
}

// ---------------------------------------------------------------------------------------
// kapture

/// A kapture root: `mapping/` with camera cam01 on its own trajectory (timestamp 0) and
/// camera cam02 on rig `rig` (timestamp 1), `query/` with camera q (timestamp 5).
fn kapture_fixture() -> TempDir {
    let dir = TempDir::new().unwrap();
    let root = dir.path();
    let m = root.join("mapping/sensors");
    write(
        &m.join("sensors.txt"),
        "# kapture format: 1.1\n# sensor_device_id, name, sensor_type, [sensor_params]+\n\
         cam01, Hero7, camera, PINHOLE, 40, 30, 35, 36, 20, 15\n\
         cam02, , camera, PINHOLE, 40, 30, 35, 36, 20, 15\n\
         wifi0, , wifi\n",
    );
    // Rig to sensor: 90 degrees about x, then (0.5, 0, 0).
    write(
        &m.join("rigs.txt"),
        &format!("# kapture format: 1.1\nrig, cam02, {H}, {H}, 0, 0, 0.5, 0, 0\n"),
    );
    // World to device: 90 degrees about z, then (1, 2, 3), for cam01 at 0 and the rig at 1.
    write(
        &m.join("trajectories.txt"),
        &format!(
            "# kapture format: 1.1\n0, cam01, {H}, 0, 0, {H}, 1, 2, 3\n1, rig, {H}, 0, 0, {H}, 1, 2, 3\n"
        ),
    );
    write(
        &m.join("records_camera.txt"),
        "# kapture format: 1.1\n# timestamp, device_id, image_path\n0, cam01, mapping/cam01/0.png\n1, cam02, mapping/cam02/1.png\n",
    );
    png(&m.join("records_data/mapping/cam01/0.png"), 40, 30);
    png(&m.join("records_data/mapping/cam02/1.png"), 40, 30);
    let q = root.join("query/sensors");
    write(
        &q.join("sensors.txt"),
        "# kapture format: 1.1\nq, phone, camera, SIMPLE_RADIAL, 40, 30, 30, 20.5, 15.5, -0.02\n",
    );
    write(
        &q.join("trajectories.txt"),
        "# kapture format: 1.1\n5, q, 1, 0, 0, 0, 0, 0, 0\n",
    );
    write(
        &q.join("records_camera.txt"),
        "# kapture format: 1.1\n5, q, query/q5.png\n",
    );
    png(&q.join("records_data/query/q5.png"), 40, 30);
    dir
}

#[test]
fn kapture_poses_are_converted_to_camera_to_world_with_rigs() {
    let dir = kapture_fixture();
    let d = import(Format::Kapture, dir.path(), &ImportOptions::default()).unwrap();
    let names: Vec<(&str, &str)> = d
        .frames
        .iter()
        .map(|f| (f.image.to_str().unwrap(), f.split.as_str()))
        .collect();
    assert_eq!(
        names,
        [
            ("mapping/sensors/records_data/mapping/cam01/0.png", "train"),
            ("mapping/sensors/records_data/mapping/cam02/1.png", "train"),
            ("query/sensors/records_data/query/q5.png", "test"),
        ]
    );
    // cam01, worked by hand: world-to-camera R = Rz(90) = [[0,-1,0],[1,0,0],[0,0,1]],
    // t = (1, 2, 3); camera-to-world R^T = [[0,1,0],[-1,0,0],[0,0,1]], centre
    // -R^T t = -(2, -1, 3) = (-2, 1, -3), quaternion (H, 0, 0, -H).
    let p = &d.frames[0].pose;
    assert_position(p, [-2.0, 1.0, -3.0]);
    assert_rotation(
        p,
        [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
        1e-12,
    );
    assert_wxyz(p, [H, 0.0, 0.0, -H], 1e-12);
    // cam02 on the rig: world-to-camera R = Rx(90) Rz(90) = [[0,-1,0],[0,0,-1],[1,0,0]],
    // t = Rx(90) (1, 2, 3) + (0.5, 0, 0) = (1.5, -3, 2); camera-to-world R^T =
    // [[0,0,1],[-1,0,0],[0,-1,0]], centre -R^T t = -(2, -1.5, 3) = (-2, 1.5, -3): the rig's
    // centre (-2, 1, -3) moved by Rz(90)^T (-0.5, 0, 0) = (0, 0.5, 0).
    let p = &d.frames[1].pose;
    assert!(
        (p.position - Vector3::new(-2.0, 1.5, -3.0)).norm() < 1e-12,
        "{}",
        p.position
    );
    assert_rotation(
        p,
        [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]],
        1e-12,
    );
    // The identity.
    assert_position(&d.frames[2].pose, [0.0, 0.0, 0.0]);
    // The cameras: COLMAP's models, pixel centres moved by half a pixel.
    assert_eq!(
        d.camera,
        Camera {
            fy: 36.0,
            cx: 19.5,
            cy: 14.5,
            ..Camera::pinhole(40, 30, 35.0)
        }
    );
    assert_eq!(
        d.split_cameras.get("test"),
        Some(&Camera {
            k1: -0.02,
            cx: 20.0,
            cy: 15.0,
            ..Camera::pinhole(40, 30, 30.0)
        })
    );
    // A root that is itself one kapture: all train.
    let d = import(
        Format::Kapture,
        &dir.path().join("mapping"),
        &ImportOptions::default(),
    )
    .unwrap();
    assert_eq!(d.split_counts().get("train"), Some(&2));
    assert_eq!(
        d.frames[0].image,
        Path::new("sensors/records_data/mapping/cam01/0.png")
    );
}

#[test]
fn kapture_bad_input_names_file_line_and_field() {
    let case = |file: &str, edit: &dyn Fn(String) -> String| {
        let dir = kapture_fixture();
        let path = dir.path().join(file);
        let text = fs::read_to_string(&path).unwrap();
        fs::write(&path, edit(text)).unwrap();
        error(import(
            Format::Kapture,
            dir.path(),
            &ImportOptions::default(),
        ))
    };
    // A query without its pose: nothing to evaluate against.
    let e = case("query/sensors/trajectories.txt", &|_| {
        "# kapture format: 1.1\n".into()
    });
    assert_has(
        &e,
        &[
            "query/sensors/records_camera.txt:2: field image_path",
            "query/q5.png has no pose",
            "timestamp 5",
            "cannot be imported",
        ],
    );
    let e = case("query/sensors/sensors.txt", &|t| {
        t.replace("SIMPLE_RADIAL", "FISHEYE624")
    });
    assert_has(
        &e,
        &[
            "query/sensors/sensors.txt:2: field model",
            "unknown camera model \"FISHEYE624\"",
        ],
    );
    let e = case("query/sensors/sensors.txt", &|t| {
        t.replace("SIMPLE_RADIAL", "OPENCV_FISHEYE")
    });
    assert_has(
        &e,
        &[
            "sensors.txt:2: field model",
            "OPENCV_FISHEYE is not supported",
        ],
    );
    let e = case("mapping/sensors/trajectories.txt", &|t| {
        t.replacen(", 0, 0, ", ", 0.3, 0, ", 1)
    });
    assert_has(
        &e,
        &[
            "mapping/sensors/trajectories.txt:2: field qw,qx,qy,qz",
            "quaternion norm",
        ],
    );
    let e = case("mapping/sensors/rigs.txt", &|t| {
        t.replace("0.5, 0, 0", "0.5, 0")
    });
    assert_has(&e, &["rigs.txt:2: field tz", "missing"]);
    let e = case("mapping/sensors/records_camera.txt", &|t| {
        t.replace("1, cam02", "1, cam03")
    });
    assert_has(
        &e,
        &[
            "records_camera.txt:4: field device_id",
            "camera \"cam03\" is not in",
        ],
    );
    let e = case("mapping/sensors/records_camera.txt", &|t| {
        t.replace("cam02/1.png", "cam02/9.png")
    });
    assert_has(
        &e,
        &[
            "mapping/sensors/records_camera.txt:4: field image_path",
            "mapping/cam02/9.png not found",
        ],
    );
    let e = case("mapping/sensors/sensors.txt", &|t| {
        t.replace(
            "cam02, , camera, PINHOLE, 40, 30, 35",
            "cam02, , camera, PINHOLE, 40, 30, 34",
        )
    });
    assert_has(
        &e,
        &[
            "records_camera.txt:4: field device_id",
            "other intrinsics than camera \"cam01\" (line 3)",
        ],
    );
    let e = case("mapping/sensors/records_camera.txt", &|t| {
        t.replace("0, cam01", "x, cam01")
    });
    assert_has(
        &e,
        &[
            "records_camera.txt:3: field timestamp",
            "not a non-negative integer",
        ],
    );
    let empty = TempDir::new().unwrap();
    assert_has(
        &error(import(
            Format::Kapture,
            empty.path(),
            &ImportOptions::default(),
        )),
        &["mapping/sensors/sensors.txt", "not a kapture"],
    );
}
