//! A run's estimates as other tools read them (`bench export`): one file per method,
//! training set and sequence, from each row's per-query CSV beside `results.json`.
//!
//! - `ltvl`: the visual localization benchmark's submission format (visuallocalization.net):
//!   one line `name qw qx qy qz tx ty tz` per query with an estimate, world-to-camera
//!   (x_cam = R(q) x_world + t); queries without one are left out, as the benchmark expects.
//! - `kapture`: a kapture per row with `sensors/records_camera.txt` (every query, timestamp =
//!   its place in the sequence) and `sensors/trajectories.txt` (the estimates,
//!   world-to-camera), the form kapture-localization writes its results in.
//!
//! A query's name is its image path relative to the data set root, as the CSV holds it. An
//! estimate the method gave through its fallback is exported: it is the pose the row was
//! evaluated with. Rows of the reference predictors and of 4-DoF targets are not exported.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use super::Family;
use super::results::Results;
use crate::geometry::Pose;
use crate::io::{file_part, write_atomic};

/// The formats `bench export` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SubmissionFormat {
    Ltvl,
    Kapture,
}

/// The device id of every query in an exported kapture.
pub const KAPTURE_CAMERA: &str = "query";

/// One query of a per-query CSV: its name and the camera-to-world estimate, None when the
/// method gave none.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    pub query: String,
    pub pose: Option<Pose>,
}

/// What one exported row wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Exported {
    pub method: String,
    pub training_set: String,
    pub sequence: String,
    pub path: PathBuf,
    pub estimates: usize,
    pub queries: usize,
}

const EST_COLUMNS: [&str; 7] = [
    "est_x", "est_y", "est_z", "est_qw", "est_qx", "est_qy", "est_qz",
];

/// Reads the estimates of a per-query CSV (see `eval::results`), None when its targets are
/// not camera poses (seed 002's 4-DoF object targets, whose ground truth has no quaternion).
/// An error names the file, line and column of a value that does not read.
pub fn read_estimates(path: &Path) -> Result<Option<Vec<Estimate>>> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    let header = r.headers()?.clone();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .with_context(|| format!("{}: no column {name}", path.display()))
    };
    let query = column("query")?;
    let gt_qw = column("gt_qw")?;
    let est: Vec<usize> = EST_COLUMNS
        .iter()
        .map(|c| column(c))
        .collect::<Result<_>>()?;
    let mut estimates = Vec::new();
    for (i, record) in r.records().enumerate() {
        let line = i + 2;
        let record = record.with_context(|| format!("{}:{line}", path.display()))?;
        if record.get(gt_qw).unwrap_or("").is_empty() {
            return Ok(None);
        }
        let cells: Vec<&str> = est.iter().map(|&k| record.get(k).unwrap_or("")).collect();
        let pose = match cells.iter().all(|c| c.is_empty()) {
            true => None,
            false => {
                let mut v = [0.0; 7];
                for ((value, text), name) in v.iter_mut().zip(&cells).zip(EST_COLUMNS) {
                    *value = text.parse().with_context(|| {
                        format!(
                            "{}:{line}: field {name}: not a number: {text:?}",
                            path.display()
                        )
                    })?;
                }
                let q = UnitQuaternion::from_quaternion(Quaternion::new(v[3], v[4], v[5], v[6]));
                Some(Pose::new(Vector3::new(v[0], v[1], v[2]), q))
            }
        };
        estimates.push(Estimate {
            query: record.get(query).unwrap_or("").to_string(),
            pose,
        });
    }
    Ok(Some(estimates))
}

/// The ltvl lines of `estimates`: one per estimate, world-to-camera, in full precision.
pub fn ltvl_lines(estimates: &[Estimate]) -> String {
    let mut s = String::new();
    for e in estimates {
        let Some(pose) = &e.pose else { continue };
        let ([qw, qx, qy, qz], [tx, ty, tz]) = pose.to_visuallocalization();
        s += &format!("{} {qw} {qx} {qy} {qz} {tx} {ty} {tz}\n", e.query);
    }
    s
}

/// Writes every exportable row of the run at `results_path` into `out` (new or empty) in
/// `format`.
pub fn export(results_path: &Path, format: SubmissionFormat, out: &Path) -> Result<Vec<Exported>> {
    let results = Results::read(results_path)?;
    if out.exists() && std::fs::read_dir(out)?.next().is_some() {
        bail!(
            "{} exists and is not empty: choose a new folder",
            out.display()
        );
    }
    let dir = results_path.parent().unwrap_or(Path::new("."));
    let mut written = Vec::new();
    for r in &results.methods {
        if r.family == Family::Reference {
            continue;
        }
        let Some(csv) = &r.per_query_csv else {
            continue;
        };
        // 4-DoF rows (seed 002's object targets) have no camera pose to submit.
        let Some(estimates) = read_estimates(&dir.join(csv))? else {
            continue;
        };
        let base = format!(
            "{}-{}-{}",
            file_part(&r.method.to_lowercase()),
            file_part(&r.training_set),
            file_part(&r.sequence)
        );
        let path = match format {
            SubmissionFormat::Ltvl => {
                let path = out.join(format!("{base}.txt"));
                write_atomic(&path, ltvl_lines(&estimates).as_bytes())?;
                path
            }
            SubmissionFormat::Kapture => {
                let root = out.join(&base);
                write_kapture(&root, &estimates)?;
                root
            }
        };
        written.push(Exported {
            method: r.method.clone(),
            training_set: r.training_set.clone(),
            sequence: r.sequence.clone(),
            path,
            estimates: estimates.iter().filter(|e| e.pose.is_some()).count(),
            queries: estimates.len(),
        });
    }
    if written.is_empty() {
        bail!(
            "{} has no row with per-query camera poses to export",
            results_path.display()
        );
    }
    Ok(written)
}

/// A kapture of the queries and their estimates. results.json does not hold the camera, so
/// `sensors.txt` names it as kapture's UNKNOWN_CAMERA.
fn write_kapture(root: &Path, estimates: &[Estimate]) -> Result<()> {
    let sensors = root.join("sensors");
    std::fs::create_dir_all(&sensors)?;
    let version = "# kapture format: 1.1\n";
    write_atomic(
        &sensors.join("sensors.txt"),
        format!(
            "{version}# sensor_device_id, name, sensor_type, [sensor_params]+\n{KAPTURE_CAMERA}, locbench, camera, UNKNOWN_CAMERA, 0, 0\n"
        )
        .as_bytes(),
    )?;
    let mut records = format!("{version}# timestamp, device_id, image_path\n");
    let mut trajectories = format!("{version}# timestamp, device_id, qw, qx, qy, qz, tx, ty, tz\n");
    for (t, e) in estimates.iter().enumerate() {
        records += &format!("{t}, {KAPTURE_CAMERA}, {}\n", e.query);
        if let Some(pose) = &e.pose {
            let ([qw, qx, qy, qz], [tx, ty, tz]) = pose.to_visuallocalization();
            trajectories +=
                &format!("{t}, {KAPTURE_CAMERA}, {qw}, {qx}, {qy}, {qz}, {tx}, {ty}, {tz}\n");
        }
    }
    write_atomic(&sensors.join("records_camera.txt"), records.as_bytes())?;
    write_atomic(&sensors.join("trajectories.txt"), trajectories.as_bytes())?;
    Ok(())
}
