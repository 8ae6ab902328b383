//! Cambridge Landmarks (Kendall et al., PoseNet): `dataset_train.txt` and `dataset_test.txt`
//! (3 header lines, then `seqN/frameNNNNN.png X Y Z W P Q R`, camera centre and
//! world-to-camera quaternion), and `reconstruction.nvm` (the VisualSFM model the poses
//! come from) for the focal length.

use std::path::Path;

use super::parse::{
    UniqueImages, check_column_count, dataset_name, image_size, parse_number, parse_numbers,
    read_text, relative_path, split_fields, unit_quaternion,
};
use super::{DataError, Dataset, Frame, check_files_exist};
use crate::geometry::Camera;
use crate::geometry::Pose;

pub const TRAIN_FILE: &str = "dataset_train.txt";
pub const TEST_FILE: &str = "dataset_test.txt";
pub const NVM_FILE: &str = "reconstruction.nvm";

/// Lines before the first frame in the list files.
const HEADER_LINES: usize = 3;
const COLUMNS: [&str; 8] = ["image", "X", "Y", "Z", "W", "P", "Q", "R"];

/// How far (as a fraction) the nvm's feature measurements may reach beyond the half-size of
/// the images on disk before the nvm is taken to refer to larger images.
const NVM_EXTENT_SLACK: f64 = 0.02;

/// Reads a Cambridge Landmarks scene. The focal length comes from `reconstruction.nvm`
/// when the scene has one, else from `focal` (pixels, for the images on disk).
pub fn read(root: &Path, focal: Option<f64>) -> Result<Dataset, DataError> {
    let lists = super::parse::split_lists(root, TRAIN_FILE, TEST_FILE, "Cambridge Landmarks")?;
    let mut unique = UniqueImages::new();
    let mut frames = Vec::new();
    for (file, split) in lists {
        let path = root.join(file);
        let listed = read_list(&path, split, &mut unique)?;
        check_files_exist(root, &path, &listed)?;
        frames.extend(listed);
    }
    let (width, height) = image_size(root, &frames[0].image)?;
    let focal = focal_length(root, width, height, focal)?;
    Ok(Dataset {
        name: dataset_name(root),
        root: root.to_path_buf(),
        camera: Camera::pinhole(width, height, focal),
        split_cameras: Default::default(),
        frames,
    })
}

/// One list file's frames, all in `split`.
fn read_list(path: &Path, split: &str, unique: &mut UniqueImages) -> Result<Vec<Frame>, DataError> {
    let text = read_text(path)?;
    let mut frames = Vec::new();
    for (i, line) in text.lines().enumerate().skip(HEADER_LINES) {
        let n = i + 1;
        let fields = split_fields(line);
        if fields.is_empty() {
            continue;
        }
        check_column_count(path, n, &fields, &COLUMNS)?;
        let image = relative_path(path, n, "image", fields[0])?;
        let [x, y, z, w, p, q, r] =
            parse_numbers(path, n, &fields[1..], ["X", "Y", "Z", "W", "P", "Q", "R"])?;
        let wpqr = unit_quaternion(path, n, "W,P,Q,R", [w, p, q, r])?;
        unique.insert(&image, path, n)?;
        frames.push(Frame {
            image,
            split: split.to_string(),
            pose: Pose::from_cambridge([x, y, z], wpqr),
            depth: None,
        });
    }
    if frames.is_empty() {
        return Err(DataError::file(
            path,
            format!("no frames after the {HEADER_LINES} header lines"),
        ));
    }
    Ok(frames)
}

/// The focal length in pixels of the `width` x `height` images on disk.
///
/// From `reconstruction.nvm` when present: the median of its cameras' focal lengths. An NVM
/// file does not record the size of the images it was made from, so it is taken to be the
/// size of the images on disk (true of the distributed scenes: King's College's nvm refers to
/// 1920x1080 images and the images are 1920x1080). That assumption is checked with the
/// nvm's feature measurements, which are pixel offsets from the image centre: if they reach
/// beyond the images on disk, the images were downscaled after the reconstruction, the
/// scale factor cannot be known exactly, and the caller's `focal` is used instead (or, with
/// none given, an error asks for it). Without an nvm, the caller's `focal`.
fn focal_length(
    root: &Path,
    width: u32,
    height: u32,
    focal: Option<f64>,
) -> Result<f64, DataError> {
    let nvm_path = root.join(NVM_FILE);
    let given = match focal {
        Some(f) if !(f.is_finite() && f > 0.0) => {
            return Err(DataError::file(
                root,
                format!("the focal length must be a positive number of pixels, not {f}"),
            ));
        }
        other => other,
    };
    if !nvm_path.is_file() {
        return given.ok_or_else(|| {
            DataError::file(
                &nvm_path,
                "not found, so the focal length is unknown: give it in pixels of the images on disk \
                 (`focal` in the suite, --focal on the command line)",
            )
        });
    }
    let nvm = read_nvm(&nvm_path)?;
    let median = crate::stats::median(&nvm.focals).unwrap_or(f64::NAN);
    let (half_w, half_h) = (0.5 * width as f64, 0.5 * height as f64);
    let larger = nvm.extent.filter(|(x, y)| {
        *x > half_w * (1.0 + NVM_EXTENT_SLACK) || *y > half_h * (1.0 + NVM_EXTENT_SLACK)
    });
    match (larger, given) {
        (None, _) => Ok(median),
        (Some(_), Some(f)) => Ok(f),
        (Some((x, y)), None) => Err(DataError::file(
            &nvm_path,
            format!(
                "its feature measurements reach {x:.0} x {y:.0} px from the image centre, beyond the \
                 {width}x{height} images on disk: the images look downscaled from the reconstruction's, so \
                 its focal length ({median:.1} px) does not apply; give the focal length in pixels of the \
                 images on disk (`focal` in the suite, --focal on the command line)"
            ),
        )),
    }
}

/// What the importer needs of an NVM_V3 file (its first model).
#[derive(Debug)]
struct Nvm {
    /// Each camera's focal length in pixels.
    focals: Vec<f64>,
    /// Largest |x| and |y| of the feature measurements (pixels from the image centre),
    /// None when the file has no (readable) points.
    extent: Option<(f64, f64)>,
}

const NVM_CAMERA_COLUMNS: [&str; 11] = [
    "file", "focal", "qw", "qx", "qy", "qz", "cx", "cy", "cz", "radial", "zero",
];

/// NVM_V3: line 1 `NVM_V3` (maybe followed by options), then (after blank lines) the camera
/// count N and N lines `<file> <focal> <qw> <qx> <qy> <qz> <cx> <cy> <cz> <radial> 0`, then
/// the point count M and M lines `<x y z> <r g b> <n> n x <image> <feature> <mx> <my>`.
fn read_nvm(path: &Path) -> Result<Nvm, DataError> {
    let text = read_text(path)?;
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    match lines.next() {
        Some((_, first)) if first.trim_start().starts_with("NVM_V3") => {}
        _ => {
            return Err(DataError::line(
                path,
                1,
                "expected NVM_V3 on the first line",
            ));
        }
    }
    let mut next_nonblank = || lines.by_ref().find(|(_, l)| !l.trim().is_empty());
    let Some((n, count_line)) = next_nonblank() else {
        return Err(DataError::file(
            path,
            "no camera count after the NVM_V3 line",
        ));
    };
    let count: usize = count_line.trim().parse().map_err(|_| {
        DataError::field(
            path,
            n,
            "camera count",
            format!("not a count: {:?}", count_line.trim()),
        )
    })?;
    if count == 0 {
        return Err(DataError::field(
            path,
            n,
            "camera count",
            "the model has no cameras",
        ));
    }
    let mut focals = Vec::with_capacity(count);
    for _ in 0..count {
        let Some((n, line)) = next_nonblank() else {
            return Err(DataError::file(
                path,
                format!(
                    "ends after {} of the {count} cameras it announces",
                    focals.len()
                ),
            ));
        };
        let fields = split_fields(line);
        check_column_count(path, n, &fields, &NVM_CAMERA_COLUMNS)?;
        let focal = parse_number(path, n, "focal", fields[1])?;
        if focal <= 0.0 {
            return Err(DataError::field(
                path,
                n,
                "focal",
                format!("must be positive, found {focal}"),
            ));
        }
        focals.push(focal);
    }
    // The points only serve to check the image size, so a file without (well-formed)
    // points still gives its focal length.
    let extent = next_nonblank()
        .and_then(|(_, l)| l.trim().parse::<usize>().ok())
        .and_then(|points| {
            let mut extent = (0.0f64, 0.0f64);
            let mut measured = false;
            for _ in 0..points {
                let (_, line) = next_nonblank()?;
                let fields = split_fields(line);
                let n: usize = fields.get(6)?.parse().ok()?;
                if fields.len() != 7 + 4 * n {
                    return None;
                }
                for m in fields[7..].chunks(4) {
                    let (x, y): (f64, f64) = (m[2].parse().ok()?, m[3].parse().ok()?);
                    if !(x.is_finite() && y.is_finite()) {
                        return None;
                    }
                    extent = (extent.0.max(x.abs()), extent.1.max(y.abs()));
                    measured = true;
                }
            }
            measured.then_some(extent)
        });
    Ok(Nvm { focals, extent })
}
