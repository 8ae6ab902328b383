//! Helpers shared by the integration tests (`mod common;` in each test file that needs them):
//! running the `bench` binary, writing fixture files, poses and loss-curve epochs.
//! Each test crate uses only some of them, hence `dead_code` is allowed.

#![allow(dead_code)]

use std::fs;
use std::path::Path;
use std::process::Command;

use locbench::geometry::Pose;
use locbench::learned::EpochRecord;
use nalgebra::{UnitQuaternion, Vector3};

/// Runs the `bench` binary with `args`, its cache in `cache` and no King's College data set
/// named: (succeeded, stdout, stderr).
pub fn bench(args: &[&str], cache: &Path) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_bench"))
        .args(args)
        .env("LOCBENCH_CACHE", cache)
        .env_remove("LOCBENCH_KINGS_COLLEGE")
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Writes `text` to `path`, creating its folder.
pub fn write(path: &Path, text: &str) {
    fs::create_dir_all(path.parent().unwrap()).unwrap();
    fs::write(path, text).unwrap();
}

/// Writes a `width` x `height` grey PNG (a fixed gradient) to `path`, creating its folder.
pub fn png(path: &Path, width: u32, height: u32) {
    fs::create_dir_all(path.parent().unwrap()).unwrap();
    image::GrayImage::from_fn(width, height, |x, y| image::Luma([(x * 7 + y * 13) as u8]))
        .save(path)
        .unwrap();
}

/// A camera at (x, y, z) turned `yaw_deg` about z.
pub fn pose(x: f64, y: f64, z: f64, yaw_deg: f64) -> Pose {
    Pose::new(
        Vector3::new(x, y, z),
        UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_deg.to_radians()),
    )
}

/// An epoch of a loss curve with only its losses set.
pub fn epoch(epoch: usize, train: f64, val: Option<f64>) -> EpochRecord {
    EpochRecord {
        epoch,
        lr: 1e-3,
        train_loss: train,
        train_lp: train,
        train_lo: 0.0,
        val_loss: val,
        val_lp: val,
        val_lo: val.map(|_| 0.0),
        val_position_m: None,
        val_angle_deg: None,
        train_position_m: 1.0,
        train_angle_deg: 1.0,
        prediction_spread: 1.0,
        s_p: None,
        s_o: None,
        seconds: 1.0,
        images_per_second: 10.0,
    }
}
