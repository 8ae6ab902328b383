//! Microsoft 7-Scenes (Shotton et al. 2013): `TrainSplit.txt` / `TestSplit.txt` list
//! `sequenceN` lines naming folders `seq-0N`, each holding `frame-XXXXXX.color.png`,
//! `.depth.png` (16-bit millimetres) and `.pose.txt` (4x4 camera-to-world matrix).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Matrix4};

use super::parse::{
    check_rotation, dataset_name, image_size, parse_numbers, read_text, split_fields,
};
use super::{DataError, Dataset, Frame, check_files_exist};
use crate::geometry::Camera;
use crate::geometry::Pose;

pub const TRAIN_FILE: &str = "TrainSplit.txt";
pub const TEST_FILE: &str = "TestSplit.txt";

/// The Kinect intrinsics every 7-Scenes paper uses, for 640x480 images.
pub const WIDTH: u32 = 640;
pub const HEIGHT: u32 = 480;
pub const FOCAL: f64 = 585.0;

const ROW_NAMES: [[&str; 4]; 4] = [
    ["m11", "m12", "m13", "m14"],
    ["m21", "m22", "m23", "m24"],
    ["m31", "m32", "m33", "m34"],
    ["m41", "m42", "m43", "m44"],
];

/// How far the last row of a pose matrix may be from `0 0 0 1`.
const LAST_ROW_TOLERANCE: f64 = 1e-6;

/// Reads a 7-Scenes scene: splits `train` (TrainSplit.txt) and `test` (TestSplit.txt),
/// either list may be absent but not both. Depth maps are required for every frame unless
/// the scene has none at all (then frames have no depth).
pub fn read(root: &Path) -> Result<Dataset, DataError> {
    let lists = super::parse::split_lists(root, TRAIN_FILE, TEST_FILE, "7-Scenes")?;
    // A sequence listed twice (in one list or both) would list its images twice.
    let mut listed: HashMap<u32, (PathBuf, usize)> = HashMap::new();
    let mut groups: Vec<(PathBuf, Vec<Frame>)> = Vec::new();
    for (file, split) in lists {
        let path = root.join(file);
        let text = read_text(&path)?;
        let mut frames = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let n = i + 1;
            let entry = line.trim();
            if entry.is_empty() {
                continue;
            }
            let number = entry
                .to_ascii_lowercase()
                .strip_prefix("sequence")
                .and_then(|d| d.trim().parse::<u32>().ok())
                .ok_or_else(|| {
                    DataError::field(
                        &path,
                        n,
                        "sequence",
                        format!("expected `sequenceN`, found {entry:?}"),
                    )
                })?;
            if let Some((first_file, first_line)) = listed.get(&number) {
                let first = if *first_file == path {
                    format!("line {first_line}")
                } else {
                    format!("{}:{first_line}", first_file.display())
                };
                return Err(DataError::field(
                    &path,
                    n,
                    "sequence",
                    format!("duplicate images: sequence{number} is already listed on {first}"),
                ));
            }
            listed.insert(number, (path.clone(), n));
            let folder = PathBuf::from(format!("seq-{number:02}"));
            if !root.join(&folder).is_dir() {
                return Err(DataError::field(
                    &path,
                    n,
                    "sequence",
                    format!(
                        "folder {} not found under {}",
                        folder.display(),
                        root.display()
                    ),
                ));
            }
            frames.extend(read_sequence(root, &folder, split)?);
        }
        if frames.is_empty() {
            return Err(DataError::file(&path, "lists no sequences: no frames"));
        }
        groups.push((path, frames));
    }

    let has_depth = groups
        .iter()
        .flat_map(|(_, f)| f)
        .any(|f| f.depth.as_ref().is_some_and(|d| root.join(d).is_file()));
    let mut frames = Vec::new();
    for (path, mut group) in groups {
        if !has_depth {
            group.iter_mut().for_each(|f| f.depth = None);
        }
        check_files_exist(root, &path, &group)?;
        frames.extend(group);
    }
    let camera = camera_for(root, &frames[0].image)?;
    Ok(Dataset {
        name: dataset_name(root),
        root: root.to_path_buf(),
        camera,
        split_cameras: Default::default(),
        frames,
    })
}

/// The standard intrinsics for 640x480 images, scaled to the images on disk when they were
/// resized (same 4:3 aspect only: anything else is no resize of 7-Scenes images).
fn camera_for(root: &Path, first_image: &Path) -> Result<Camera, DataError> {
    let (width, height) = image_size(root, first_image)?;
    if (width, height) == (WIDTH, HEIGHT) {
        return Ok(Camera::pinhole(WIDTH, HEIGHT, FOCAL));
    }
    if width as u64 * HEIGHT as u64 != height as u64 * WIDTH as u64 {
        return Err(DataError::file(
            &root.join(first_image),
            format!(
                "is {width}x{height}: 7-Scenes images are {WIDTH}x{HEIGHT} (or resized at 4:3)"
            ),
        ));
    }
    let scale = width as f64 / WIDTH as f64;
    Ok(Camera::pinhole(width, height, FOCAL * scale))
}

/// The frames of one sequence folder, in frame order, one per `frame-XXXXXX.pose.txt`.
fn read_sequence(root: &Path, folder: &Path, split: &str) -> Result<Vec<Frame>, DataError> {
    let dir = root.join(folder);
    let entries =
        std::fs::read_dir(&dir).map_err(|e| DataError::file(&dir, format!("cannot list: {e}")))?;
    let mut stems: Vec<(u64, String)> = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| DataError::file(&dir, format!("cannot list: {e}")))?;
        let name = entry.file_name();
        let Some(stem) = name.to_str().and_then(|n| n.strip_suffix(".pose.txt")) else {
            continue;
        };
        if let Some(index) = stem
            .strip_prefix("frame-")
            .and_then(|d| d.parse::<u64>().ok())
        {
            stems.push((index, stem.to_string()));
        }
    }
    if stems.is_empty() {
        return Err(DataError::file(
            &dir,
            "no frames: no frame-XXXXXX.pose.txt files",
        ));
    }
    stems.sort();
    stems
        .into_iter()
        .map(|(_, stem)| {
            let pose = read_pose(&dir.join(format!("{stem}.pose.txt")))?;
            Ok(Frame {
                image: folder.join(format!("{stem}.color.png")),
                split: split.to_string(),
                pose,
                depth: Some(folder.join(format!("{stem}.depth.png"))),
            })
        })
        .collect()
}

/// A `.pose.txt`: 4 lines of 4 numbers, a camera-to-world matrix whose rotation block is
/// close to a rotation and whose last row is `0 0 0 1`.
pub fn read_pose(path: &Path) -> Result<Pose, DataError> {
    let text = read_text(path)?;
    let mut m = Matrix4::zeros();
    let mut row_lines = [0usize; 4];
    let mut rows = 0;
    let mut last_line = 0;
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        last_line = n;
        let fields = split_fields(line);
        if fields.is_empty() {
            continue;
        }
        if rows == 4 {
            return Err(DataError::line(
                path,
                n,
                "unexpected extra line: a 4x4 matrix has 4 rows",
            ));
        }
        let values = parse_numbers(path, n, &fields, ROW_NAMES[rows])?;
        for (c, v) in values.into_iter().enumerate() {
            m[(rows, c)] = v;
        }
        row_lines[rows] = n;
        rows += 1;
    }
    if rows < 4 {
        return Err(DataError::field(
            path,
            last_line + 1,
            &format!("row {}", rows + 1),
            format!("missing: expected 4 rows of 4 numbers, found {rows}"),
        ));
    }
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    check_rotation(path, row_lines[0], "rotation m11..m33", &r)?;
    let last = [m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)] - 1.0];
    if last.iter().any(|v| v.abs() > LAST_ROW_TOLERANCE) {
        return Err(DataError::field(
            path,
            row_lines[3],
            "m41..m44",
            format!(
                "the last row must be 0 0 0 1, found {} {} {} {}",
                m[(3, 0)],
                m[(3, 1)],
                m[(3, 2)],
                m[(3, 3)]
            ),
        ));
    }
    Ok(Pose::from_matrix(&m))
}
