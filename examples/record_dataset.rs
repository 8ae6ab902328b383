//! Times Rerun recordings of a real data set (formerly `tests/record.rs`'s
//! `dataset_recording_time`, which asserted nothing): a scene from 40 training depth images,
//! 10 fake methods on the `medium` and `low` splits, images at 160 px or none; prints the
//! write time, size and image count of each recording.
//!
//! `cargo run --release --example record_dataset -- <data set root> [out folder]`: the root
//! is a locbench manifest, e.g. a generated atrium under `cache/data/`
//! (`LOCBENCH_RECORD_DATA` when no argument is given). The recordings are kept in the out
//! folder to open (`LOCBENCH_RECORD_OUT`; neither: a temporary folder, removed at the end).

use std::path::{Path, PathBuf};
use std::time::Instant;

use locbench::data::Frame;
use locbench::eval::Family;
use locbench::geometry::Pose;
use locbench::record::{self, BlueprintMode, RunRecording};

#[path = "../tests/common/fake_results.rs"]
mod fake_results;

use fake_results::{result, six_dof};

fn main() {
    let mut args = std::env::args_os().skip(1);
    let Some(root) = args
        .next()
        .or_else(|| std::env::var_os("LOCBENCH_RECORD_DATA"))
    else {
        eprintln!(
            "usage: cargo run --release --example record_dataset -- <data set root> [out folder]"
        );
        std::process::exit(2);
    };
    let out_dir = args
        .next()
        .or_else(|| std::env::var_os("LOCBENCH_RECORD_OUT"));
    let ds = locbench::data::manifest::read(Path::new(&root)).unwrap();
    let train_split = ["real", "train"]
        .into_iter()
        .find(|s| ds.split(s).next().is_some())
        .unwrap();
    let train: Vec<&Frame> = ds.split(train_split).collect();
    let training: Vec<Pose> = train.iter().map(|f| f.pose).collect();
    let sequences: Vec<String> = ["medium", "low"]
        .iter()
        .map(|s| s.to_string())
        .filter(|s| ds.split(s).next().is_some())
        .collect();
    let t = Instant::now();
    let every = (train.len() / 40).max(1);
    let some: Vec<&Frame> = train.iter().step_by(every).copied().collect();
    let scene = record::scene_from_depth(&ds, &some, 20_000, 1).unwrap();
    let scene_s = t.elapsed().as_secs_f64();
    let mut methods = Vec::new();
    for seq in &sequences {
        for k in 0..5 {
            let name = format!("{}/SURF", ["a", "b", "c", "d", "e"][k]);
            methods.push(result(
                &name,
                Family::Classical,
                "Real",
                seq,
                six_dof(&ds, seq, 0.3 * k as f64, &[k, 7]),
            ));
            methods.push(result(
                &format!("net{k}"),
                Family::Learned,
                "Real",
                seq,
                six_dof(&ds, seq, 2.0, &[]),
            ));
        }
    }
    let tmp = tempfile::tempdir().unwrap();
    let dir = out_dir
        .map(PathBuf::from)
        .unwrap_or_else(|| tmp.path().to_path_buf());
    for width in [None, Some(160)] {
        let out = dir.join(format!("{}-{}.rrd", ds.name, width.unwrap_or(0)));
        let s = record::write(
            &out,
            &RunRecording {
                suite: "data",
                dataset: &ds,
                training: &training,
                sequences: &sequences,
                methods: &methods,
                losses: &[],
                scene: scene.as_ref(),
                image_width: width,
                z_up: true,
                blueprint: BlueprintMode::Active,
            },
        )
        .unwrap();
        println!(
            "{}: images {width:?}: write {:.3} s, {:.2} MB, {} images; scene from depth {:.3} s",
            ds.name,
            s.seconds,
            s.bytes as f64 / 1e6,
            s.images,
            scene_s
        );
    }
}
