//! The records of a COLMAP model as locbench holds them, where each was read (for messages),
//! and COLMAP's camera models mapped onto locbench's camera.

use std::path::Path;

use super::super::DataError;
use crate::geometry::{Camera, Pose};

/// The camera models locbench holds (OpenCV's radial-tangential distortion covers them all),
/// with the names of their parameters in COLMAP's order.
pub const SUPPORTED_MODELS: [(&str, &[&str]); 5] = [
    ("SIMPLE_PINHOLE", &["f", "cx", "cy"]),
    ("PINHOLE", &["fx", "fy", "cx", "cy"]),
    ("SIMPLE_RADIAL", &["f", "cx", "cy", "k"]),
    ("RADIAL", &["f", "cx", "cy", "k1", "k2"]),
    ("OPENCV", &["fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2"]),
];

/// COLMAP's model ids (`cameras.bin`), index = id, so that a refused one is named.
pub(super) const MODEL_NAMES: [&str; 12] = [
    "SIMPLE_PINHOLE",
    "PINHOLE",
    "SIMPLE_RADIAL",
    "RADIAL",
    "OPENCV",
    "OPENCV_FISHEYE",
    "FULL_OPENCV",
    "FOV",
    "SIMPLE_RADIAL_FISHEYE",
    "RADIAL_FISHEYE",
    "THIN_PRISM_FISHEYE",
    "RAD_TAN_THIN_PRISM_FISHEYE",
];

pub(super) const IMAGE_COLUMNS: [&str; 10] = [
    "IMAGE_ID",
    "QW",
    "QX",
    "QY",
    "QZ",
    "TX",
    "TY",
    "TZ",
    "CAMERA_ID",
    "NAME",
];

/// Where a record of the model was read: a line of a text file, or the n-th record (from 1)
/// of a binary file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum At {
    Line(usize),
    Record(usize),
}

impl At {
    /// An error naming `file`, the line or record and `field`.
    pub(super) fn error(self, file: &Path, field: &str, message: impl Into<String>) -> DataError {
        match self {
            At::Line(n) => DataError::field(file, n, field, message),
            At::Record(i) => DataError {
                field: Some(format!("{field} of record {i}")),
                ..DataError::file(file, message)
            },
        }
    }

    /// `e` (an error of a line-based helper, called with line 0) moved to this place.
    pub(super) fn relocate(self, e: DataError) -> DataError {
        let field = e.field.unwrap_or_default();
        self.error(&e.file, &field, e.message)
    }
}

/// A camera of the model, converted.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelCamera {
    pub model: &'static str,
    pub camera: Camera,
}

/// A 2D point of an image, in locbench's pixels (the upper left pixel's centre at (0, 0)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point2D {
    pub xy: [f64; 2],
    /// The 3D point it observes, None when it was not triangulated.
    pub point3d: Option<u64>,
}

/// A registered image of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelImage {
    pub id: u32,
    /// As `images.txt` names it, relative to the images folder.
    pub name: String,
    pub camera_id: u32,
    /// Camera-to-world, converted from COLMAP's world-to-camera.
    pub pose: Pose,
    pub points2d: Vec<Point2D>,
    /// Its line (the pose line) in `images.txt`, or its record in `images.bin`.
    pub at: At,
}

/// A 3D point and the (image id, 2D point index) pairs that observe it.
#[derive(Debug, Clone, PartialEq)]
pub struct Point3D {
    pub xyz: [f64; 3],
    pub track: Vec<(u32, u32)>,
}

/// A COLMAP camera as locbench's: the parameters of a supported model onto the pinhole and
/// OpenCV distortion, the principal point moved to OpenCV's pixel centres. `params` are
/// already counted for `model`.
pub fn to_camera(
    file: &Path,
    at: At,
    model: &str,
    width: u64,
    height: u64,
    params: &[f64],
) -> Result<Camera, DataError> {
    let size = |field: &str, v: u64| {
        u32::try_from(v).ok().filter(|v| *v > 0).ok_or_else(|| {
            at.error(
                file,
                field,
                format!("must be 1 to {} pixels, found {v}", u32::MAX),
            )
        })
    };
    let (width, height) = (size("WIDTH", width)?, size("HEIGHT", height)?);
    // Every value is finite already (parsed so); the focal lengths, first in every model,
    // must be positive too.
    let names = params_of(model).expect("supported");
    let focals = if names[1] == "fy" { 2 } else { 1 };
    for (value, name) in params[..focals].iter().zip(names) {
        if *value <= 0.0 {
            return Err(at.error(
                file,
                &format!("PARAMS {name}"),
                format!("the focal length must be a positive number of pixels, found {value}"),
            ));
        }
    }
    let p = |i: usize| params[i];
    let (fx, fy, cx, cy, k1, k2, p1, p2) = match model {
        "SIMPLE_PINHOLE" => (p(0), p(0), p(1), p(2), 0.0, 0.0, 0.0, 0.0),
        "PINHOLE" => (p(0), p(1), p(2), p(3), 0.0, 0.0, 0.0, 0.0),
        "SIMPLE_RADIAL" => (p(0), p(0), p(1), p(2), p(3), 0.0, 0.0, 0.0),
        "RADIAL" => (p(0), p(0), p(1), p(2), p(3), p(4), 0.0, 0.0),
        "OPENCV" => (p(0), p(1), p(2), p(3), p(4), p(5), p(6), p(7)),
        _ => unreachable!("only supported models are converted"),
    };
    let camera = Camera {
        width,
        height,
        fx,
        fy,
        cx: cx - 0.5,
        cy: cy - 0.5,
        k1,
        k2,
        p1,
        p2,
    };
    Ok(camera)
}

/// The parameter names of a supported model, None for any other.
pub fn params_of(model: &str) -> Option<&'static [&'static str]> {
    SUPPORTED_MODELS
        .iter()
        .find(|(name, _)| *name == model)
        .map(|(_, params)| *params)
}

/// The model `name` if locbench takes it, else the error that refuses it by name.
pub fn supported_model(file: &Path, at: At, name: &str) -> Result<&'static str, DataError> {
    if let Some((model, _)) = SUPPORTED_MODELS.iter().find(|(m, _)| *m == name) {
        return Ok(model);
    }
    let supported: Vec<&str> = SUPPORTED_MODELS.iter().map(|(m, _)| *m).collect();
    let what = match MODEL_NAMES.contains(&name) {
        true => format!("camera model {name} is not supported"),
        false => format!("unknown camera model {name:?}"),
    };
    Err(at.error(
        file,
        "MODEL",
        format!(
            "{what}: locbench takes {} (for another model, undistort the images to a PINHOLE model with `colmap image_undistorter`)",
            supported.join(", ")
        ),
    ))
}
