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
//!
//! `bench import-estimates` goes the other way: another tool's `ltvl` file becomes a row
//! (family `external`) of a run's `results.json`, evaluated against the ground truth that the
//! run's per-query CSVs of the same sequence hold.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use super::results::{Results, per_query_csv, per_query_name};
use super::{Family, MethodResult, QueryResult};
use crate::geometry::Pose;
use crate::io::{file_part, write_atomic};
use crate::learned::Target;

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
    let (mut r, _, columns) =
        open_with_columns(path, &[&["query", "gt_qw"][..], &EST_COLUMNS].concat())?;
    let (query, gt_qw, est) = (columns[0], columns[1], &columns[2..]);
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

/// Reads an `ltvl` file: (name, camera-to-world pose) per line, errors naming the file, line
/// and field.
pub fn read_ltvl(path: &Path) -> Result<Vec<(String, Pose, usize)>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let names = ["name", "qw", "qx", "qy", "qz", "tx", "ty", "tz"];
    let mut poses = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let fields: Vec<&str> = line.split_whitespace().collect();
        if fields.is_empty() || fields[0].starts_with('#') {
            continue;
        }
        if fields.len() != names.len() {
            bail!(
                "{}:{n}: expected {} fields ({}), found {}",
                path.display(),
                names.len(),
                names.join(" "),
                fields.len()
            );
        }
        let mut v = [0.0; 7];
        for ((value, text), name) in v.iter_mut().zip(&fields[1..]).zip(&names[1..]) {
            *value = text
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .with_context(|| {
                    format!(
                        "{}:{n}: field {name}: not a number: {text:?}",
                        path.display()
                    )
                })?;
        }
        let norm = v[..4].iter().map(|x| x * x).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > 1e-2 {
            bail!(
                "{}:{n}: field qw,qx,qy,qz: quaternion norm {norm:.4} is not close to 1: not a rotation",
                path.display()
            );
        }
        let pose = Pose::from_visuallocalization([v[0], v[1], v[2], v[3]], [v[4], v[5], v[6]]);
        poses.push((fields[0].to_string(), pose, n));
    }
    Ok(poses)
}

/// Adds the estimates of the `ltvl` file `file` to the run at `results_path` as row
/// `method` (family `external`) of `training_set` and `sequence`, evaluated against the
/// ground truth of that sequence's rows, with its per-query CSV beside them. A query the
/// file leaves out is a failure; a name that is no query of the sequence is an error.
pub fn import_estimates(
    results_path: &Path,
    file: &Path,
    method: &str,
    training_set: &str,
    sequence: &str,
) -> Result<MethodResult> {
    let mut results = Results::read(results_path)?;
    let dir = results_path.parent().unwrap_or(Path::new("."));
    if results
        .methods
        .iter()
        .any(|r| r.method == method && r.training_set == training_set && r.sequence == sequence)
    {
        bail!(
            "{} already has a row {method} / {training_set} / {sequence}",
            results_path.display()
        );
    }
    // The ground truth and the thresholds of a row of the sequence.
    let Some(source) = results
        .methods
        .iter()
        .find(|r| r.sequence == sequence && r.per_query_csv.is_some())
    else {
        let sequences: std::collections::BTreeSet<&str> = results
            .methods
            .iter()
            .map(|r| r.sequence.as_str())
            .collect();
        bail!(
            "{} has no row of sequence {sequence:?} with per-query results (its sequences: {})",
            results_path.display(),
            sequences.into_iter().collect::<Vec<_>>().join(", ")
        );
    };
    let truth = read_ground_truth(&dir.join(source.per_query_csv.as_ref().expect("found")))?;
    let thresholds: Vec<(f64, f64)> = source
        .within
        .iter()
        .map(|w| (w.position_m, w.rotation_deg))
        .collect();
    let mut estimates: std::collections::HashMap<String, Pose> = std::collections::HashMap::new();
    for (name, pose, line) in read_ltvl(file)? {
        if !truth.iter().any(|(q, _)| *q == name) {
            bail!(
                "{}:{line}: field name: {name:?} is not a query of sequence {sequence}",
                file.display()
            );
        }
        if estimates.insert(name.clone(), pose).is_some() {
            bail!(
                "{}:{line}: field name: {name:?} is listed twice",
                file.display()
            );
        }
    }
    let queries: Vec<QueryResult> = truth
        .into_iter()
        .map(|(name, gt)| {
            let estimate = estimates.get(&name).map(|p| Target::Pose(*p));
            QueryResult::new(name, Target::Pose(gt), estimate, false)
        })
        .collect();
    let mut row = MethodResult::new(
        method.to_string(),
        Family::External,
        training_set.to_string(),
        sequence.to_string(),
        &queries,
        &thresholds,
    );
    let name = per_query_name(&row);
    write_atomic(&dir.join(&name), &per_query_csv(&queries)?)?;
    row.per_query_csv = Some(name);
    results.methods.push(row.clone());
    results.write(dir)?;
    Ok(row)
}

/// (query, ground-truth camera-to-world pose) of a per-query CSV, in its order.
fn read_ground_truth(path: &Path) -> Result<Vec<(String, Pose)>> {
    let names = [
        "query", "gt_x", "gt_y", "gt_z", "gt_qw", "gt_qx", "gt_qy", "gt_qz",
    ];
    let (mut r, header, columns) = open_with_columns(path, &names)?;
    let (query, gt) = (columns[0], &columns[1..]);
    let mut truth = Vec::new();
    for (i, record) in r.records().enumerate() {
        let line = i + 2;
        let record = record.with_context(|| format!("{}:{line}", path.display()))?;
        let mut v = [0.0; 7];
        for (value, &k) in v.iter_mut().zip(gt) {
            let text = record.get(k).unwrap_or("");
            *value = text.parse().with_context(|| {
                format!(
                    "{}:{line}: field {}: not a number: {text:?} (only camera poses can be imported)",
                    path.display(),
                    &header[k]
                )
            })?;
        }
        let q = UnitQuaternion::from_quaternion(Quaternion::new(v[3], v[4], v[5], v[6]));
        truth.push((
            record.get(query).unwrap_or("").to_string(),
            Pose::new(Vector3::new(v[0], v[1], v[2]), q),
        ));
    }
    Ok(truth)
}

/// A per-query CSV opened for reading, its header, and the index of each of `names` in it;
/// a missing column is an error that names the file and the column.
fn open_with_columns(
    path: &Path,
    names: &[&str],
) -> Result<(csv::Reader<std::fs::File>, csv::StringRecord, Vec<usize>)> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    let header = r.headers()?.clone();
    let columns = names
        .iter()
        .map(|name| {
            header
                .iter()
                .position(|h| h == *name)
                .with_context(|| format!("{}: no column {name}", path.display()))
        })
        .collect::<Result<_>>()?;
    Ok((r, header, columns))
}
