//! kapture (NAVER LABS, format 1.1), the format of kapture-localization and of the converted
//! public benchmarks (Aachen Day-Night, RobotCar Seasons, Extended CMU Seasons, ...): a root
//! with `mapping/` and `query/`, each a kapture with
//!
//! - `sensors/sensors.txt`: `sensor_device_id, name, sensor_type, model, w, h, params...`
//!   (camera models and parameters as COLMAP's);
//! - `sensors/records_camera.txt`: `timestamp, device_id, image_path`, the path relative to
//!   `sensors/records_data/`;
//! - `sensors/trajectories.txt`: `timestamp, device_id, qw, qx, qy, qz, tx, ty, tz`, the
//!   world-to-device pose (x_device = R(q) x_world + t) of a camera or a rig;
//! - `sensors/rigs.txt` (optional): `rig_device_id, sensor_device_id, qw, qx, qy, qz, tx, ty,
//!   tz`, the rig-to-sensor transform (x_sensor = R(q) x_rig + t).
//!
//! Values are comma separated (spaces around commas ignored), `#` starts a comment line.
//! `mapping/` becomes split `train`, `query/` split `test`; a root that is itself a kapture
//! (holding `sensors/`) is all `train`. kapture takes COLMAP's cameras unchanged (its
//! keypoints put (0, 0) at the upper left corner of the image), so the principal point moves
//! by half a pixel as on a COLMAP import.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use super::colmap::{At, params_of, supported_model, to_camera};
use super::parse::{
    UniqueImages, check_column_count, dataset_name, parse_number, read_text, relative_path,
    unit_quaternion,
};
use super::{DataError, Dataset, Frame};
use crate::geometry::{Camera, Pose};

/// The parts of a kapture root and the splits they become.
pub const PARTS: [(&str, &str); 2] = [("mapping", "train"), ("query", "test")];

const POSE_COLUMNS: [&str; 7] = ["qw", "qx", "qy", "qz", "tx", "ty", "tz"];

/// Reads the kapture at `root`: its `mapping/` and `query/` parts, or the root itself when it
/// holds `sensors/`.
pub fn read(root: &Path) -> Result<Dataset, DataError> {
    let parts: Vec<(PathBuf, &str)> = if root.join("sensors").is_dir() {
        vec![(PathBuf::new(), "train")]
    } else {
        PARTS
            .iter()
            .filter(|(folder, _)| root.join(folder).join("sensors").is_dir())
            .map(|(folder, split)| (PathBuf::from(folder), *split))
            .collect()
    };
    if parts.is_empty() {
        return Err(DataError::file(
            &root.join("mapping/sensors/sensors.txt"),
            format!(
                "not found, nor query/sensors/, nor sensors/: {} is not a kapture",
                root.display()
            ),
        ));
    }
    let mut unique = UniqueImages::new();
    let mut frames = Vec::new();
    let mut split_cameras: BTreeMap<String, Camera> = BTreeMap::new();
    for (folder, split) in parts {
        let (camera, part) = read_part(root, &folder, split, &mut unique)?;
        split_cameras.insert(split.to_string(), camera);
        frames.extend(part);
    }
    let camera = split_cameras
        .get("train")
        .or_else(|| split_cameras.values().next())
        .cloned()
        .expect("one part at least");
    split_cameras.retain(|_, c| *c != camera);
    Ok(Dataset {
        name: dataset_name(root),
        root: root.to_path_buf(),
        camera,
        split_cameras,
        frames,
    })
}

/// One kapture (`root/folder/sensors/...`): its camera (one for the whole part) and frames.
fn read_part(
    root: &Path,
    folder: &Path,
    split: &str,
    unique: &mut UniqueImages,
) -> Result<(Camera, Vec<Frame>), DataError> {
    let sensors_dir = root.join(folder).join("sensors");
    let sensors_file = sensors_dir.join("sensors.txt");
    let cameras = read_sensors(&sensors_file)?;
    let rigs_file = sensors_dir.join("rigs.txt");
    let rigs = match rigs_file.is_file() {
        true => read_rigs(&rigs_file, &cameras)?,
        false => HashMap::new(),
    };
    let trajectories_file = sensors_dir.join("trajectories.txt");
    let trajectories = match trajectories_file.is_file() {
        true => read_trajectories(&trajectories_file)?,
        false => HashMap::new(),
    };
    let records_file = sensors_dir.join("records_camera.txt");
    let data_dir = folder.join("sensors").join("records_data");
    let text = read_text(&records_file)?;
    let mut frames = Vec::new();
    let mut part_camera: Option<(&str, usize)> = None;
    for (n, fields) in data_lines(&text) {
        check_column_count(
            &records_file,
            n,
            &fields,
            &["timestamp", "device_id", "image_path"],
        )?;
        let timestamp = parse_timestamp(&records_file, n, fields[0])?;
        let device = fields[1];
        let Some((camera, _)) = cameras.get(device) else {
            return Err(DataError::field(
                &records_file,
                n,
                "device_id",
                format!("camera {device:?} is not in {}", sensors_file.display()),
            ));
        };
        match part_camera {
            None => part_camera = Some((device, n)),
            Some((first, line)) if cameras[first].0 != *camera => {
                return Err(DataError::field(
                    &records_file,
                    n,
                    "device_id",
                    format!(
                        "camera {device:?} has other intrinsics than camera {first:?} (line {line}): locbench holds one \
                         camera per split, and this part is split {split:?}"
                    ),
                ));
            }
            Some(_) => {}
        }
        let image = data_dir.join(relative_path(&records_file, n, "image_path", fields[2])?);
        unique.insert(&image, &records_file, n)?;
        if !root.join(&image).is_file() {
            return Err(DataError::field(
                &records_file,
                n,
                "image_path",
                format!(
                    "image file {} not found under {}",
                    image.display(),
                    root.display()
                ),
            ));
        }
        let Some(pose) = pose_of(timestamp, device, &trajectories, &rigs) else {
            return Err(DataError::field(
                &records_file,
                n,
                "image_path",
                format!(
                    "image {} has no pose: {} has no line for timestamp {timestamp} and camera {device:?} or a rig \
                     holding it. locbench evaluates every query against its ground truth pose, so a data set \
                     without one (a benchmark's hidden queries) cannot be imported",
                    fields[2],
                    trajectories_file.display()
                ),
            ));
        };
        frames.push(Frame {
            image,
            split: split.to_string(),
            pose,
            depth: None,
        });
    }
    let Some((first, _)) = part_camera else {
        return Err(DataError::file(&records_file, "no images recorded"));
    };
    Ok((cameras[first].0.clone(), frames))
}

/// The camera-to-world pose of the image of `device` at `timestamp`: its own trajectory, or
/// that of a rig holding it composed with the rig-to-sensor transform.
fn pose_of(
    timestamp: u64,
    device: &str,
    trajectories: &HashMap<(u64, String), Rigid>,
    rigs: &HashMap<String, Vec<(String, Rigid)>>,
) -> Option<Pose> {
    let world_to_camera = trajectories
        .get(&(timestamp, device.to_string()))
        .copied()
        .or_else(|| {
            rigs.iter().find_map(|(rig, sensors)| {
                let (_, rig_to_sensor) = sensors.iter().find(|(s, _)| s == device)?;
                let world_to_rig = trajectories.get(&(timestamp, rig.clone()))?;
                Some(rig_to_sensor.after(world_to_rig))
            })
        })?;
    let q = world_to_camera.rotation.quaternion();
    Some(Pose::from_visuallocalization(
        [q.w, q.i, q.j, q.k],
        world_to_camera.translation.into(),
    ))
}

/// A rigid transform x' = R x + t.
#[derive(Debug, Clone, Copy)]
struct Rigid {
    rotation: UnitQuaternion<f64>,
    translation: Vector3<f64>,
}

impl Rigid {
    /// `self` applied after `first`.
    fn after(&self, first: &Rigid) -> Rigid {
        Rigid {
            rotation: self.rotation * first.rotation,
            translation: self.rotation.transform_vector(&first.translation) + self.translation,
        }
    }
}

/// The lines that hold data, split at commas with the spaces around them trimmed (empty
/// values kept: a sensor's name may be empty).
fn data_lines(text: &str) -> impl Iterator<Item = (usize, Vec<&str>)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
        .map(|(n, l)| (n, l.split(',').map(str::trim).collect()))
}

fn parse_timestamp(file: &Path, line: usize, text: &str) -> Result<u64, DataError> {
    text.parse().map_err(|_| {
        DataError::field(
            file,
            line,
            "timestamp",
            format!("not a non-negative integer: {text:?}"),
        )
    })
}

/// `qw, qx, qy, qz, tx, ty, tz` from `fields`, the quaternion checked.
fn parse_rigid(file: &Path, line: usize, fields: &[&str]) -> Result<Rigid, DataError> {
    let mut v = [0.0; 7];
    for ((value, name), text) in v.iter_mut().zip(POSE_COLUMNS).zip(fields) {
        *value = parse_number(file, line, name, text)?;
    }
    let [w, x, y, z] = unit_quaternion(file, line, "qw,qx,qy,qz", [v[0], v[1], v[2], v[3]])?;
    Ok(Rigid {
        rotation: UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z)),
        translation: Vector3::new(v[4], v[5], v[6]),
    })
}

/// The cameras of `sensors.txt` by id, with their line; other sensors are skipped.
fn read_sensors(path: &Path) -> Result<HashMap<String, (Camera, usize)>, DataError> {
    let text = read_text(path)?;
    let mut cameras = HashMap::new();
    for (n, fields) in data_lines(&text) {
        let head = ["sensor_device_id", "name", "sensor_type"];
        if fields.len() < head.len() {
            check_column_count(path, n, &fields, &head)?;
        }
        if fields[2] != "camera" {
            continue;
        }
        let Some(&name) = fields.get(3) else {
            return Err(DataError::field(
                path,
                n,
                "model",
                "missing: a camera needs its model",
            ));
        };
        let model = supported_model(path, At::Line(n), name).map_err(|e| DataError {
            field: Some("model".into()),
            ..e
        })?;
        let columns: Vec<String> = head
            .iter()
            .chain(&["model", "w", "h"])
            .map(|s| s.to_string())
            .chain(
                params_of(model)
                    .expect("supported")
                    .iter()
                    .map(|p| p.to_string()),
            )
            .collect();
        let columns: Vec<&str> = columns.iter().map(String::as_str).collect();
        check_column_count(path, n, &fields, &columns)?;
        let size = |k: usize| -> Result<u64, DataError> {
            fields[k].parse().map_err(|_| {
                DataError::field(
                    path,
                    n,
                    columns[k],
                    format!("not a size in pixels: {:?}", fields[k]),
                )
            })
        };
        let (w, h) = (size(4)?, size(5)?);
        let params = fields[6..]
            .iter()
            .zip(&columns[6..])
            .map(|(t, name)| parse_number(path, n, name, t))
            .collect::<Result<Vec<f64>, _>>()?;
        let camera = to_camera(path, At::Line(n), model, w, h, &params)?;
        if cameras.insert(fields[0].to_string(), (camera, n)).is_some() {
            return Err(DataError::field(
                path,
                n,
                "sensor_device_id",
                format!("sensor {:?} is listed twice", fields[0]),
            ));
        }
    }
    if cameras.is_empty() {
        return Err(DataError::file(path, "lists no camera"));
    }
    Ok(cameras)
}

/// Rig id -> (sensor id, rig-to-sensor transform).
fn read_rigs(
    path: &Path,
    cameras: &HashMap<String, (Camera, usize)>,
) -> Result<HashMap<String, Vec<(String, Rigid)>>, DataError> {
    let text = read_text(path)?;
    let mut rigs: HashMap<String, Vec<(String, Rigid)>> = HashMap::new();
    let columns = [
        "rig_device_id",
        "sensor_device_id",
        "qw",
        "qx",
        "qy",
        "qz",
        "tx",
        "ty",
        "tz",
    ];
    for (n, fields) in data_lines(&text) {
        check_column_count(path, n, &fields, &columns)?;
        if cameras.contains_key(fields[0]) {
            return Err(DataError::field(
                path,
                n,
                "rig_device_id",
                format!("{:?} is a sensor of sensors.txt, not a rig", fields[0]),
            ));
        }
        let transform = parse_rigid(path, n, &fields[2..])?;
        rigs.entry(fields[0].to_string())
            .or_default()
            .push((fields[1].to_string(), transform));
    }
    Ok(rigs)
}

/// (timestamp, device id) -> world-to-device transform.
fn read_trajectories(path: &Path) -> Result<HashMap<(u64, String), Rigid>, DataError> {
    let text = read_text(path)?;
    let mut poses = HashMap::new();
    let columns = [
        "timestamp",
        "device_id",
        "qw",
        "qx",
        "qy",
        "qz",
        "tx",
        "ty",
        "tz",
    ];
    for (n, fields) in data_lines(&text) {
        check_column_count(path, n, &fields, &columns)?;
        let timestamp = parse_timestamp(path, n, fields[0])?;
        let transform = parse_rigid(path, n, &fields[2..])?;
        if poses
            .insert((timestamp, fields[1].to_string()), transform)
            .is_some()
        {
            return Err(DataError::field(
                path,
                n,
                "timestamp",
                format!(
                    "timestamp {timestamp} of device {:?} is listed twice",
                    fields[1]
                ),
            ));
        }
    }
    Ok(poses)
}
