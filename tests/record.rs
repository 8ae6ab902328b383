//! Rerun recordings (issue 6): a recording written from known results is decoded with the
//! SDK's own decoder, and its entity paths, pose counts and positions are those given.
//! `atrium_sized_recording_time` prints the time `write` takes on an atrium-sized run
//! (`cargo test --release --test record -- --nocapture`).
//! The same timing on a real data set: `examples/record_dataset.rs`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use locbench::data::{Dataset, Frame};
use locbench::eval::{Family, QueryResult};
use locbench::geometry::Camera;
use locbench::geometry::Pose;
use locbench::learned::{LossCurve, Target};
use locbench::record::{
    self, BlueprintMode, FRAME, RunRecording, camera_path, error_lines_path, gt_path, image_path,
    method_path, path_part, position_error_path, rotation_error_path,
};
use nalgebra::{UnitQuaternion, Vector3};

mod common;
#[path = "common/fake_results.rs"]
mod fake_results;

use common::epoch;
use fake_results::{result, six_dof};

fn write_rgb(path: &Path, w: u32, h: u32, seed: u32) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    let img = image::RgbImage::from_fn(w, h, |x, y| {
        image::Rgb([
            (x * 255 / w.max(1)) as u8,
            (y * 255 / h.max(1)) as u8,
            (seed * 37 % 256) as u8,
        ])
    });
    img.save(path).unwrap();
}

/// Depth in millimetres: `mm` everywhere except an invalid (0) left column.
fn write_depth(path: &Path, w: u32, h: u32, mm: u16) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    let img = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_fn(w, h, |x, _| {
        image::Luma([if x == 0 { 0 } else { mm }])
    });
    img.save(path).unwrap();
}

fn pose(i: usize, offset: f64) -> Pose {
    let t = i as f64;
    Pose::new(
        Vector3::new(1.0 + 0.5 * t + offset, 2.0 + 0.1 * t * t, 1.6 + offset),
        UnitQuaternion::from_euler_angles(0.1 * t, -0.05 * t, 0.3 + 0.2 * t),
    )
}

/// A data set with `counts` frames per split, images `w` x `h`, depth for train frames.
fn dataset(root: &Path, counts: &[(&str, usize)], w: u32, h: u32, depth: bool) -> Dataset {
    let mut frames = Vec::new();
    for (split, n) in counts {
        for i in 0..*n {
            let image = PathBuf::from(format!("images/{split}/{i:05}.png"));
            write_rgb(&root.join(&image), w, h, i as u32);
            let depth = (depth && *split == "train").then(|| {
                let d = PathBuf::from(format!("depth/{split}/{i:05}.png"));
                write_depth(&root.join(&d), w, h, 2000);
                d
            });
            frames.push(Frame {
                image,
                split: split.to_string(),
                pose: pose(i, if *split == "train" { 0.0 } else { 0.3 }),
                depth,
            });
        }
    }
    Dataset {
        name: "test".into(),
        root: root.to_path_buf(),
        camera: Camera::from_hfov(w, h, 60.0),
        split_cameras: Default::default(),
        frames,
    }
}

fn close3(a: [f32; 3], b: [f64; 3]) -> bool {
    a.iter()
        .zip(b)
        .all(|(x, y)| (*x as f64 - y).abs() <= 1e-6 * (1.0 + y.abs()))
}

/// Per-query results of a 4-DoF (x, y, z, theta) method on `seq`.
fn four_dof(ds: &Dataset, seq: &str) -> Vec<QueryResult> {
    ds.split(seq)
        .enumerate()
        .map(|(i, f)| {
            let t = i as f64;
            QueryResult::new(
                f.image.to_string_lossy().into_owned(),
                Target::XyzTheta {
                    xyz: [0.1 * t, 0.2, 3.0],
                    theta_deg: 10.0 * t,
                },
                Some(Target::XyzTheta {
                    xyz: [0.1 * t + 0.05, 0.25, 3.1],
                    theta_deg: 10.0 * t + 2.0,
                }),
                false,
            )
        })
        .collect()
}

#[test]
fn names_become_one_path_part_each() {
    assert_eq!(path_part("pnp/SIFT"), "pnp-SIFT");
    assert_eq!(path_part("Real-Coincide"), "Real-Coincide");
    assert_eq!(path_part("a b:c"), "a_b_c");
    assert_eq!(path_part(""), "_");
    assert_eq!(
        method_path("essential/ORB", "Real", "medium"),
        "world/essential-ORB/Real/medium"
    );
}

#[test]
fn recording_reads_back_with_the_given_poses() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = dataset(
        tmp.path(),
        &[("train", 12), ("medium", 6), ("low", 5)],
        64,
        48,
        true,
    );
    let sequences = vec!["medium".to_string(), "low".to_string()];
    let methods = vec![
        result(
            "pnp/SIFT",
            Family::Classical,
            "Real",
            "medium",
            six_dof(&ds, "medium", 0.5, &[2]),
        ),
        result(
            "pnp/SIFT",
            Family::Classical,
            "Real",
            "low",
            six_dof(&ds, "low", 1.5, &[0, 4]),
        ),
        result(
            "posenet",
            Family::Learned,
            "Real-Coincide",
            "medium",
            six_dof(&ds, "medium", 3.0, &[]),
        ),
        result(
            "posenet",
            Family::Learned,
            "Real-Coincide",
            "low",
            six_dof(&ds, "low", 0.05, &[]),
        ),
        result("quad", Family::Learned, "Rot", "low", four_dof(&ds, "low")),
    ];
    let losses = vec![LossCurve {
        method: "posenet".into(),
        training_set: "Real-Coincide".into(),
        sequence: "medium".into(),
        epochs: vec![
            epoch(0, 3.0, Some(3.5)),
            epoch(1, 2.0, Some(2.6)),
            epoch(2, 1.5, None),
        ],
    }];
    let train_frames: Vec<&Frame> = ds.split("train").collect();
    let scene = record::scene_from_depth(&ds, &train_frames, 500, 7)
        .unwrap()
        .expect("train frames have depth");
    assert_eq!(scene.len(), 500);
    let training: Vec<Pose> = train_frames.iter().map(|f| f.pose).collect();

    let out = tmp.path().join("report/run.rrd");
    let summary = record::write(
        &out,
        &RunRecording {
            suite: "test suite",
            dataset: &ds,
            training: &training,
            sequences: &sequences,
            methods: &methods,
            losses: &losses,
            scene: Some(&scene),
            image_width: Some(32),
            z_up: true,
            blueprint: BlueprintMode::Active,
        },
    )
    .unwrap();
    assert!(out.is_file());
    assert_eq!(summary.path, out);
    assert!(summary.bytes > 0);
    assert_eq!(summary.images, 11);
    // No temporary file is left beside it.
    let beside: Vec<_> = std::fs::read_dir(out.parent().unwrap()).unwrap().collect();
    assert_eq!(beside.len(), 1);

    let dec = record::read::read(&out).unwrap();
    assert!(dec.has_blueprint && dec.blueprint_active);
    // With `blueprint = "default"` the layout is only the viewer's fallback.
    let fallback = tmp.path().join("report/fallback.rrd");
    record::write(
        &fallback,
        &RunRecording {
            suite: "test suite",
            dataset: &ds,
            training: &training,
            sequences: &sequences,
            methods: &methods,
            losses: &losses,
            scene: None,
            image_width: None,
            z_up: true,
            blueprint: BlueprintMode::Default,
        },
    )
    .unwrap();
    let only_default = record::read::read(&fallback).unwrap();
    assert!(only_default.has_blueprint && !only_default.blueprint_active);
    std::fs::remove_file(&fallback).unwrap();
    assert_eq!(dec.application_id.as_deref(), Some(record::APP_ID));
    let timelines = dec.timelines();
    assert_eq!(
        timelines,
        ["epoch", "frame"].iter().map(|s| s.to_string()).collect()
    );

    // Entity paths: exactly those the summary lists, and the documented ones among them.
    let paths = dec.entity_paths();
    let listed: std::collections::BTreeSet<String> = summary.entities.iter().cloned().collect();
    assert_eq!(paths, listed);
    for p in [
        "world",
        "world/scene",
        "world/train",
        "world/gt/medium",
        "world/gt/medium/camera",
        "world/gt/medium/camera/image",
        "world/gt/low/camera",
        "world/pnp-SIFT/Real/medium",
        "world/pnp-SIFT/Real/medium/camera",
        "world/pnp-SIFT/Real/medium/errors",
        "world/posenet/Real-Coincide/low/camera",
        "world/quad/Rot/low",
        "world/quad/Rot/low/errors",
        "errors/medium/position_m/pnp-SIFT/Real",
        "errors/low/rotation_deg/posenet/Real-Coincide",
        "loss/posenet/Real-Coincide/medium/train",
        "loss/posenet/Real-Coincide/medium/val",
    ] {
        assert!(paths.contains(p), "{p} missing from {paths:?}");
    }
    // A 4-DoF method has positions only, no camera.
    assert!(!paths.contains("world/quad/Rot/low/camera"));

    // The scene and the training path.
    assert_eq!(dec.points("world/scene"), scene.positions);
    let train_points = dec.points("world/train");
    assert_eq!(train_points.len(), 12);
    for (p, f) in train_points.iter().zip(&train_frames) {
        assert!(close3(*p, f.pose.position.into()));
    }
    assert_eq!(dec.strips("world/train").len(), 1);

    // Ground truth: every query of each sequence, its camera per frame and its image.
    for seq in &sequences {
        let frames: Vec<&Frame> = ds.split(seq).collect();
        let gt = gt_path(seq);
        let pts = dec.points(&gt);
        assert_eq!(pts.len(), frames.len());
        let cams = dec.translations(&camera_path(&gt), FRAME);
        assert_eq!(cams.len(), frames.len());
        for (i, ((t, c), f)) in cams.iter().zip(&frames).enumerate() {
            assert_eq!(*t, i as i64);
            assert!(close3(*c, f.pose.position.into()));
            assert!(close3(pts[i], f.pose.position.into()));
        }
        assert_eq!(
            dec.image_count(&image_path(&camera_path(&gt))),
            frames.len()
        );
        assert_eq!(summary.poses[&gt], frames.len());
    }

    // Each method: the estimates' positions, the cameras at the frames that have one, one
    // error line per estimate from estimate to truth, and the errors as scalars.
    for (m, queries) in &methods {
        let traj = method_path(&m.method, &m.training_set, &m.sequence);
        let estimates: Vec<(usize, &QueryResult, [f64; 3])> = queries
            .iter()
            .enumerate()
            .filter_map(|(i, q)| Some((i, q, q.estimate.as_ref()?.position())))
            .collect();
        let pts = dec.points(&traj);
        assert_eq!(pts.len(), estimates.len(), "{traj}");
        assert_eq!(summary.poses[&traj], estimates.len());
        for (p, (_, _, e)) in pts.iter().zip(&estimates) {
            assert!(close3(*p, *e), "{traj}: {p:?} vs {e:?}");
        }
        let lines = dec.strips(&error_lines_path(&traj));
        assert_eq!(lines.len(), estimates.len());
        for (l, (_, q, e)) in lines.iter().zip(&estimates) {
            assert!(close3(l[0], *e) && close3(l[1], q.ground_truth.position()));
        }
        let six = matches!(queries[0].ground_truth, Target::Pose(_));
        let cams = dec.translations(&camera_path(&traj), FRAME);
        if six {
            assert_eq!(cams.len(), estimates.len(), "{traj}");
            for ((t, c), (i, _, e)) in cams.iter().zip(&estimates) {
                assert_eq!(*t, *i as i64);
                assert!(close3(*c, *e));
            }
        } else {
            assert!(cams.is_empty());
        }
        let pos = dec.scalars(
            &position_error_path(&m.method, &m.training_set, &m.sequence),
            FRAME,
        );
        assert_eq!(pos.len(), estimates.len());
        for ((t, v), (i, q, _)) in pos.iter().zip(&estimates) {
            assert_eq!(*t, *i as i64);
            assert!((v - q.position_error_m).abs() < 1e-12);
        }
        let rot = dec.scalars(
            &rotation_error_path(&m.method, &m.training_set, &m.sequence),
            FRAME,
        );
        assert_eq!(rot.len(), estimates.len());
    }
    // The path of pnp/SIFT on low is broken at the missing queries 0 and 4: one strip 1-3.
    assert_eq!(dec.strips("world/pnp-SIFT/Real/low").len(), 1);
    assert_eq!(dec.strips("world/pnp-SIFT/Real/medium").len(), 2);

    // Losses on the epoch timeline.
    let train = dec.scalars("loss/posenet/Real-Coincide/medium/train", record::EPOCH);
    assert_eq!(train, vec![(0, 3.0), (1, 2.0), (2, 1.5)]);
    let val = dec.scalars("loss/posenet/Real-Coincide/medium/val", record::EPOCH);
    assert_eq!(val, vec![(0, 3.5), (1, 2.6)]);
}

#[test]
fn one_file_per_sequence_holds_only_that_sequence() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = dataset(
        tmp.path(),
        &[("train", 3), ("medium", 4), ("low", 3)],
        32,
        24,
        false,
    );
    let methods = vec![
        result(
            "pnp/ORB",
            Family::Classical,
            "Real",
            "medium",
            six_dof(&ds, "medium", 0.2, &[]),
        ),
        result(
            "pnp/ORB",
            Family::Classical,
            "Real",
            "low",
            six_dof(&ds, "low", 0.2, &[]),
        ),
    ];
    let training: Vec<Pose> = ds.split("train").map(|f| f.pose).collect();
    let seq = vec!["low".to_string()];
    let out = tmp.path().join("low.rrd");
    let summary = record::write(
        &out,
        &RunRecording {
            suite: "per sequence",
            dataset: &ds,
            training: &training,
            sequences: &seq,
            methods: &methods,
            losses: &[],
            scene: None,
            image_width: None,
            z_up: false,
            blueprint: BlueprintMode::Active,
        },
    )
    .unwrap();
    assert_eq!(summary.images, 0);
    let paths = record::read::read(&out).unwrap().entity_paths();
    assert!(paths.contains("world/pnp-ORB/Real/low"));
    assert!(!paths.iter().any(|p| p.contains("medium")), "{paths:?}");
    assert!(!paths.contains("world/scene"));
    assert!(!paths.contains("world/gt/low/camera/image"));
}

#[test]
fn no_depth_gives_no_scene_and_depth_back_projects() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = dataset(tmp.path(), &[("train", 2)], 40, 30, false);
    let frames: Vec<&Frame> = ds.split("train").collect();
    assert!(
        record::scene_from_depth(&ds, &frames, 100, 1)
            .unwrap()
            .is_none()
    );

    // A camera at the origin looking along +z sees a wall at z = 2 m.
    let mut ds = dataset(tmp.path(), &[("train", 1)], 40, 30, true);
    ds.frames[0].pose = Pose::new(Vector3::zeros(), UnitQuaternion::identity());
    let frames: Vec<&Frame> = ds.split("train").collect();
    let s = record::scene_from_depth(&ds, &frames, 50, 3)
        .unwrap()
        .unwrap();
    assert_eq!(s.len(), 50);
    assert_eq!(s.colors.len(), 50);
    for p in &s.positions {
        assert!((p[2] - 2.0).abs() < 1e-6, "{p:?}");
    }
    // The same seed gives the same points.
    let again = record::scene_from_depth(&ds, &frames, 50, 3)
        .unwrap()
        .unwrap();
    assert_eq!(s, again);

    let map = record::scene_from_points((0..1000).map(|i| [i as f64, 0.0, 1.0]), 100, 5);
    assert_eq!(map.len(), 100);
    assert!(map.colors.iter().all(|c| *c == record::MAP_COLOR));
}

/// Depth of a split taken with its own camera back-projects through that camera.
#[test]
fn depth_of_a_split_with_its_own_camera_back_projects_through_it() {
    let tmp = tempfile::tempdir().unwrap();
    let mut ds = dataset(tmp.path(), &[("train", 1)], 40, 30, true);
    ds.frames[0].pose = Pose::new(Vector3::zeros(), UnitQuaternion::identity());
    let widest = |ds: &Dataset| {
        let frames: Vec<&Frame> = ds.split("train").collect();
        let s = record::scene_from_depth(ds, &frames, 200, 3)
            .unwrap()
            .unwrap();
        s.positions
            .iter()
            .map(|p| p[0].abs())
            .fold(0.0f32, f32::max)
    };
    // The main camera (60 degrees) sees the 2 m wall up to 2 * 20 / 34.6 = 1.15 m aside.
    assert!(widest(&ds) > 0.9, "{}", widest(&ds));
    // A telephoto of focal 100 px only up to 2 * 20 / 100 = 0.4 m.
    ds.split_cameras
        .insert("train".into(), Camera::pinhole(40, 30, 100.0));
    let w = widest(&ds);
    assert!(w > 0.3 && w <= 0.4 + 1e-6, "{w}");
}

/// The time `write` adds to an atrium-sized run: 852 training poses, 145 + 198 queries,
/// 10 methods (5 classical, 5 learned), 640 x 480 images recorded at 160 px or not at all.
#[test]
fn atrium_sized_recording_time() {
    let tmp = tempfile::tempdir().unwrap();
    let t0 = Instant::now();
    let ds = dataset(
        tmp.path(),
        &[("train", 0), ("medium", 145), ("low", 198)],
        640,
        480,
        false,
    );
    let setup = t0.elapsed().as_secs_f64();
    let training: Vec<Pose> = (0..852).map(|i| pose(i, 0.0)).collect();
    let sequences = vec!["medium".to_string(), "low".to_string()];
    let mut methods = Vec::new();
    for seq in &sequences {
        for k in 0..5 {
            let name = format!(
                "{}/SURF",
                ["retrieval", "essential", "pnp", "top3", "ransac"][k]
            );
            methods.push(result(
                &name,
                Family::Classical,
                "Real",
                seq,
                six_dof(&ds, seq, 0.3 * k as f64, &[k, 7]),
            ));
            let name = format!("posenet{k}");
            methods.push(result(
                &name,
                Family::Learned,
                "Real-Coincide",
                seq,
                six_dof(&ds, seq, 2.0, &[]),
            ));
        }
    }
    let losses: Vec<LossCurve> = (0..5)
        .map(|k| LossCurve {
            method: format!("posenet{k}"),
            training_set: "Real-Coincide".into(),
            sequence: "medium".into(),
            epochs: (0..100)
                .map(|e| epoch(e, 10.0 / (1.0 + e as f64), Some(11.0 / (1.0 + e as f64))))
                .collect(),
        })
        .collect();
    let scene =
        record::scene_from_points((0..20_000).map(|i| [i as f64 * 0.001, 1.0, 2.0]), 20_000, 1);
    for width in [None, Some(160)] {
        let out = tmp.path().join(format!("atrium-{width:?}.rrd"));
        let s = record::write(
            &out,
            &RunRecording {
                suite: "atrium",
                dataset: &ds,
                training: &training,
                sequences: &sequences,
                methods: &methods,
                losses: &losses,
                scene: Some(&scene),
                image_width: width,
                z_up: true,
                blueprint: BlueprintMode::Active,
            },
        )
        .unwrap();
        let t = Instant::now();
        let dec = record::read::read(&out).unwrap();
        let read_s = t.elapsed().as_secs_f64();
        println!(
            "atrium-sized recording, images {width:?}: write {:.3} s, {:.2} MB, {} entities, {} images; decode {:.3} s (writing the 343 test PNGs took {setup:.1} s)",
            s.seconds,
            s.bytes as f64 / 1e6,
            s.entities.len(),
            s.images,
            read_s
        );
        assert_eq!(dec.points("world/pnp-SURF/Real/low").len(), 198 - 2);
        assert_eq!(s.images, if width.is_some() { 343 } else { 0 });
    }
}

#[test]
fn the_first_look_shows_the_best_method_of_each_family_per_sequence() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = dataset(
        tmp.path(),
        &[("train", 4), ("medium", 6), ("low", 5)],
        64,
        48,
        false,
    );
    let all_missed = [0, 1, 2, 3, 4];
    // Shifts of 0.5, 2 and 4 m: the closer method wins whatever its order; one that missed
    // every query (infinite median) loses to any that localized; references never show.
    let methods = vec![
        result(
            "essential/ORB",
            Family::Classical,
            "Real",
            "medium",
            six_dof(&ds, "medium", 2.0, &[]),
        ),
        result(
            "pnp/SIFT",
            Family::Classical,
            "Real",
            "medium",
            six_dof(&ds, "medium", 0.5, &[]),
        ),
        result(
            "vgg16",
            Family::Learned,
            "Real",
            "medium",
            six_dof(&ds, "medium", 4.0, &[]),
        ),
        result(
            "vgg16",
            Family::Learned,
            "Real",
            "low",
            six_dof(&ds, "low", 0.5, &all_missed),
        ),
        result(
            "posenet",
            Family::Learned,
            "Real",
            "low",
            six_dof(&ds, "low", 4.0, &[]),
        ),
        result(
            "mean-pose",
            Family::Reference,
            "Real",
            "medium",
            six_dof(&ds, "medium", 0.0, &[]),
        ),
    ];
    let best = |seq| -> Vec<(String, Family)> {
        record::best_of_each_family(methods.iter().map(|(m, _)| m), seq)
            .into_iter()
            .map(|m| (m.method.clone(), m.family))
            .collect()
    };
    assert_eq!(
        best("medium"),
        [
            ("pnp/SIFT".to_string(), Family::Classical),
            ("vgg16".to_string(), Family::Learned)
        ]
    );
    assert_eq!(best("low"), [("posenet".to_string(), Family::Learned)]);
    // An oracle is never the best of its family, even when it is best: it comes last, its own.
    let mut with_oracle = methods.clone();
    let mut oracle = with_oracle[0].clone();
    oracle.0.method = "pnp-depth/SIFT".into();
    oracle.0.oracle = true;
    oracle.0.all.median_position_m = 0.001;
    with_oracle.push(oracle);
    let best: Vec<(String, bool)> =
        record::best_of_each_family(with_oracle.iter().map(|(m, _)| m), "medium")
            .into_iter()
            .map(|m| (m.method.clone(), m.oracle))
            .collect();
    assert_eq!(
        best,
        [
            ("pnp/SIFT".to_string(), false),
            ("vgg16".to_string(), false),
            ("pnp-depth/SIFT".to_string(), true)
        ]
    );
    // The first look's error plots: those three over mean-pose, not every method.
    let plotted: Vec<String> = record::first_look(with_oracle.iter().map(|(m, _)| m), "medium")
        .into_iter()
        .map(|m| m.method.clone())
        .collect();
    assert_eq!(
        plotted,
        ["pnp/SIFT", "vgg16", "pnp-depth/SIFT", "mean-pose"]
    );
}
