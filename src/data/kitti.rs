//! KITTI odometry (Geiger et al. 2012): `sequences/NN/image_0/NNNNNN.png` with
//! `sequences/NN/calib.txt`, and ground truth `poses/NN.txt`, one line per frame of 12
//! numbers, a row-major 3x4 camera-to-world matrix (the first frame is the world frame).

use std::path::{Path, PathBuf};

use nalgebra::Matrix3;

use super::parse::{
    check_rotation, dataset_name, image_size, parse_numbers, read_text, split_fields,
};
use super::{DataError, Dataset, Frame, check_files_exist};
use crate::geometry::Camera;
use crate::geometry::Pose;

const POSE_NAMES: [&str; 12] = [
    "r11", "r12", "r13", "tx", "r21", "r22", "r23", "ty", "r31", "r32", "r33", "tz",
];
const P_NAMES: [&str; 12] = [
    "P[0]", "P[1]", "P[2]", "P[3]", "P[4]", "P[5]", "P[6]", "P[7]", "P[8]", "P[9]", "P[10]",
    "P[11]",
];

/// One sequence to read: its split name, its folder relative to the data set root and its
/// poses file.
struct Sequence {
    name: String,
    folder: PathBuf,
    poses: PathBuf,
}

/// Reads a KITTI odometry root (every sequence under `sequences/` that has a
/// `poses/NN.txt` becomes a split `NN`) or one sequence folder `sequences/NN` (poses from
/// `../../poses/NN.txt`, else `poses.txt` inside it). All sequences must share one camera.
pub fn read(path: &Path) -> Result<Dataset, DataError> {
    if path.join("sequences").is_dir() {
        read_root(path)
    } else if path.join("image_0").is_dir() {
        read_sequence_folder(path)
    } else {
        Err(DataError::file(
            path,
            "neither a KITTI odometry root (no sequences/ folder) nor a sequence folder (no image_0/ folder)",
        ))
    }
}

fn read_root(root: &Path) -> Result<Dataset, DataError> {
    let dir = root.join("sequences");
    let entries =
        std::fs::read_dir(&dir).map_err(|e| DataError::file(&dir, format!("cannot list: {e}")))?;
    let mut sequences = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| DataError::file(&dir, format!("cannot list: {e}")))?;
        let Ok(name) = entry.file_name().into_string() else {
            continue;
        };
        if !entry.path().is_dir() {
            continue;
        }
        let poses = root.join("poses").join(format!("{name}.txt"));
        if poses.is_file() {
            sequences.push(Sequence {
                folder: Path::new("sequences").join(&name),
                name,
                poses,
            });
        }
    }
    if sequences.is_empty() {
        return Err(DataError::file(
            &root.join("poses"),
            format!(
                "no sequence under {} has a poses file poses/NN.txt",
                dir.display()
            ),
        ));
    }
    sequences.sort_by(|a, b| a.name.cmp(&b.name));
    load(root, &sequences)
}

fn read_sequence_folder(folder: &Path) -> Result<Dataset, DataError> {
    let name = dataset_name(folder);
    let resolved = std::fs::canonicalize(folder).unwrap_or_else(|_| folder.to_path_buf());
    let candidates: Vec<PathBuf> = resolved
        .parent()
        .and_then(Path::parent)
        .map(|root| root.join("poses").join(format!("{name}.txt")))
        .into_iter()
        .chain([folder.join("poses.txt")])
        .collect();
    let Some(poses) = candidates.iter().find(|p| p.is_file()).cloned() else {
        return Err(DataError::file(
            &folder.join("poses.txt"),
            format!(
                "not found, and neither is ../../poses/{name}.txt: sequence {name} has no ground truth poses"
            ),
        ));
    };
    load(
        folder,
        &[Sequence {
            name,
            folder: PathBuf::new(),
            poses,
        }],
    )
}

fn load(root: &Path, sequences: &[Sequence]) -> Result<Dataset, DataError> {
    let mut frames = Vec::new();
    let mut shared: Option<(Camera, &str)> = None;
    for sequence in sequences {
        let listed = read_poses(sequence)?;
        check_files_exist(root, &sequence.poses, &listed)?;
        let calib = root.join(&sequence.folder).join("calib.txt");
        let [fx, fy, cx, cy] = read_calib(&calib)?;
        let (width, height) = image_size(root, &listed[0].image)?;
        let camera = Camera {
            width,
            height,
            fx,
            fy,
            cx,
            cy,
            k1: 0.0,
            k2: 0.0,
            p1: 0.0,
            p2: 0.0,
        };
        match &shared {
            None => shared = Some((camera, &sequence.name)),
            Some((first, first_name)) if *first != camera => {
                return Err(DataError::file(
                    &calib,
                    format!(
                        "sequence {} has another camera ({}) than sequence {first_name} ({}): all sequences of a \
                         data set must share one camera; import one sequence folder (sequences/NN) at a time",
                        sequence.name,
                        describe(&camera),
                        describe(first)
                    ),
                ));
            }
            Some(_) => {}
        }
        frames.extend(listed);
    }
    let (camera, _) = shared.expect("at least one sequence");
    Ok(Dataset {
        name: dataset_name(root),
        root: root.to_path_buf(),
        camera,
        split_cameras: Default::default(),
        frames,
    })
}

fn describe(c: &Camera) -> String {
    format!(
        "{}x{} px, fx {}, fy {}, cx {}, cy {}",
        c.width, c.height, c.fx, c.fy, c.cx, c.cy
    )
}

/// One frame per pose line: frame i is `image_0/{i:06}.png`. Blank lines may only end the
/// file (one inside would shift every later frame onto the wrong pose).
fn read_poses(sequence: &Sequence) -> Result<Vec<Frame>, DataError> {
    let path = &sequence.poses;
    let text = read_text(path)?;
    let mut frames = Vec::new();
    let mut blank = None;
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let fields = split_fields(line);
        if fields.is_empty() {
            blank.get_or_insert(n);
            continue;
        }
        if let Some(b) = blank {
            return Err(DataError::line(
                path,
                b,
                format!(
                    "blank line between poses: frame {} would get the pose of line {n}",
                    frames.len()
                ),
            ));
        }
        let v = parse_numbers(path, n, &fields, POSE_NAMES)?;
        let r = Matrix3::new(v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10]);
        check_rotation(path, n, "rotation r11..r33", &r)?;
        let image = sequence
            .folder
            .join("image_0")
            .join(format!("{:06}.png", frames.len()));
        frames.push(Frame {
            image,
            split: sequence.name.clone(),
            pose: Pose::from_kitti(&v),
            depth: None,
        });
    }
    if frames.is_empty() {
        return Err(DataError::file(path, "no frames: the file has no poses"));
    }
    Ok(frames)
}

/// `[fx, fy, cx, cy]` from the `P0:` line of `calib.txt` (or its first line when that names
/// no camera): the 3x4 projection matrix, fx = P[0], cx = P[2], fy = P[5], cy = P[6].
fn read_calib(path: &Path) -> Result<[f64; 4], DataError> {
    let text = read_text(path)?;
    let lines: Vec<(usize, Vec<&str>)> = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, split_fields(l)))
        .filter(|(_, f)| !f.is_empty())
        .collect();
    let named = lines
        .iter()
        .find(|(_, f)| f[0] == "P0:")
        .map(|(n, f)| (*n, &f[1..]));
    let unnamed = || {
        lines
            .first()
            .filter(|(_, f)| !f[0].ends_with(':'))
            .map(|(n, f)| (*n, &f[..]))
    };
    let Some((n, fields)) = named.or_else(unnamed) else {
        return Err(DataError::file(
            path,
            "no `P0:` line (nor an unnamed first line) with the projection matrix",
        ));
    };
    let p = parse_numbers(path, n, fields, P_NAMES)?;
    for (i, name) in [(0, "P[0]"), (5, "P[5]")] {
        if p[i] <= 0.0 {
            return Err(DataError::field(
                path,
                n,
                name,
                format!("the focal length must be positive, found {}", p[i]),
            ));
        }
    }
    Ok([p[0], p[5], p[2], p[6]])
}
