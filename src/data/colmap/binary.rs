//! The binary model: `cameras.bin`, `images.bin` and `points3D.bin`, little endian (see the
//! folder's front door for their records).

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use super::super::DataError;
use super::super::parse::unit_quaternion;
use super::model::{
    At, IMAGE_COLUMNS, MODEL_NAMES, ModelCamera, ModelImage, Point2D, Point3D, params_of,
    supported_model, to_camera,
};
use crate::geometry::Pose;

/// The invalid point id of `images.bin` (-1 in `images.txt`).
const NO_POINT: u64 = u64::MAX;

/// A little-endian reader over a whole binary file that names the file, the record and the
/// value where the file ends too early.
struct Bytes<'a> {
    file: &'a Path,
    data: Vec<u8>,
    pos: usize,
}

impl<'a> Bytes<'a> {
    fn open(file: &'a Path) -> Result<Self, DataError> {
        let data =
            std::fs::read(file).map_err(|e| DataError::file(file, format!("cannot read: {e}")))?;
        Ok(Bytes { file, data, pos: 0 })
    }

    fn take<const N: usize>(&mut self, at: At, what: &str) -> Result<[u8; N], DataError> {
        let Some(bytes) = self.data.get(self.pos..self.pos + N) else {
            return Err(at.error(
                self.file,
                what,
                format!(
                    "the value at byte {} needs {N} bytes and the file ends at byte {}: truncated, or not a COLMAP model",
                    self.pos,
                    self.data.len()
                ),
            ));
        };
        self.pos += N;
        Ok(bytes.try_into().expect("N bytes"))
    }

    fn u64(&mut self, at: At, what: &str) -> Result<u64, DataError> {
        self.take(at, what).map(u64::from_le_bytes)
    }

    fn u32(&mut self, at: At, what: &str) -> Result<u32, DataError> {
        self.take(at, what).map(u32::from_le_bytes)
    }

    fn i32(&mut self, at: At, what: &str) -> Result<i32, DataError> {
        self.take(at, what).map(i32::from_le_bytes)
    }

    /// A double that must be finite (NaN and infinities are refused as in the text files).
    fn f64(&mut self, at: At, what: &str) -> Result<f64, DataError> {
        let v = self.take(at, what).map(f64::from_le_bytes)?;
        if !v.is_finite() {
            return Err(at.error(self.file, what, format!("{v} is not allowed")));
        }
        Ok(v)
    }

    /// A count of records of at least `record_bytes` each, refused when the rest of the file
    /// cannot hold them (so that a corrupt count allocates nothing).
    fn count(&mut self, at: At, what: &str, record_bytes: usize) -> Result<usize, DataError> {
        let n = self.u64(at, what)?;
        let left = (self.data.len() - self.pos) as u64;
        if n.saturating_mul(record_bytes as u64) > left {
            return Err(at.error(
                self.file,
                what,
                format!(
                    "{n} records of at least {record_bytes} bytes do not fit in the {left} bytes left: truncated, or not a COLMAP model"
                ),
            ));
        }
        Ok(n as usize)
    }

    /// A NUL-terminated UTF-8 string.
    fn name(&mut self, at: At, what: &str) -> Result<String, DataError> {
        let rest = &self.data[self.pos..];
        let Some(end) = rest.iter().position(|&b| b == 0) else {
            return Err(at.error(self.file, what, "the name has no terminating NUL byte"));
        };
        let name = std::str::from_utf8(&rest[..end])
            .map_err(|_| at.error(self.file, what, "the name is not UTF-8"))?
            .to_string();
        self.pos += end + 1;
        Ok(name)
    }
}

pub(super) fn read_cameras_bin(path: &Path) -> Result<BTreeMap<u32, ModelCamera>, DataError> {
    let mut b = Bytes::open(path)?;
    let n = b.count(At::Record(0), "camera count", 24)?;
    let mut cameras = BTreeMap::new();
    for i in 1..=n {
        let at = At::Record(i);
        let id = b.u32(at, "CAMERA_ID")?;
        let model_id = b.i32(at, "MODEL")?;
        let name = usize::try_from(model_id)
            .ok()
            .and_then(|k| MODEL_NAMES.get(k))
            .map_or_else(|| format!("model id {model_id}"), |s| s.to_string());
        let model = supported_model(path, at, &name)?;
        let width = b.u64(at, "WIDTH")?;
        let height = b.u64(at, "HEIGHT")?;
        let params = params_of(model)
            .expect("supported")
            .iter()
            .map(|p| b.f64(at, &format!("PARAMS {p}")))
            .collect::<Result<Vec<f64>, _>>()?;
        let camera = to_camera(path, at, model, width, height, &params)?;
        if cameras.insert(id, ModelCamera { model, camera }).is_some() {
            return Err(at.error(path, "CAMERA_ID", format!("camera id {id} is listed twice")));
        }
    }
    Ok(cameras)
}

pub(super) fn read_images_bin(path: &Path) -> Result<Vec<ModelImage>, DataError> {
    let mut b = Bytes::open(path)?;
    let n = b.count(At::Record(0), "image count", 4 + 7 * 8 + 4 + 1 + 8)?;
    let mut images = Vec::with_capacity(n);
    for i in 1..=n {
        let at = At::Record(i);
        let id = b.u32(at, "IMAGE_ID")?;
        let mut v = [0.0; 7];
        for (k, value) in v.iter_mut().enumerate() {
            *value = b.f64(at, IMAGE_COLUMNS[k + 1])?;
        }
        let camera_id = b.u32(at, "CAMERA_ID")?;
        let name = b.name(at, "NAME")?;
        let q = unit_quaternion(path, 0, "QW,QX,QY,QZ", [v[0], v[1], v[2], v[3]])
            .map_err(|e| at.relocate(e))?;
        let count = b.count(at, "POINTS2D count", 24)?;
        let mut points2d = Vec::with_capacity(count);
        for _ in 0..count {
            let x = b.f64(at, "POINTS2D X")?;
            let y = b.f64(at, "POINTS2D Y")?;
            let point = b.u64(at, "POINT3D_ID")?;
            points2d.push(Point2D {
                xy: [x - 0.5, y - 0.5],
                point3d: (point != NO_POINT).then_some(point),
            });
        }
        images.push(ModelImage {
            id,
            name,
            camera_id,
            pose: Pose::from_visuallocalization(q, [v[4], v[5], v[6]]),
            points2d,
            at,
        });
    }
    Ok(images)
}

pub(super) fn read_points_bin(path: &Path) -> Result<HashMap<u64, (Point3D, At)>, DataError> {
    let mut b = Bytes::open(path)?;
    let n = b.count(At::Record(0), "point count", 8 + 24 + 3 + 8 + 8)?;
    let mut points = HashMap::with_capacity(n);
    for i in 1..=n {
        let at = At::Record(i);
        let id = b.u64(at, "POINT3D_ID")?;
        let xyz = [b.f64(at, "X")?, b.f64(at, "Y")?, b.f64(at, "Z")?];
        let _rgb: [u8; 3] = b.take(at, "R,G,B")?;
        let _error = b.take::<8>(at, "ERROR")?;
        let length = b.count(at, "TRACK length", 8)?;
        let mut track = Vec::with_capacity(length);
        for _ in 0..length {
            track.push((
                b.u32(at, "TRACK IMAGE_ID")?,
                b.u32(at, "TRACK POINT2D_IDX")?,
            ));
        }
        if points.insert(id, (Point3D { xyz, track }, at)).is_some() {
            return Err(at.error(path, "POINT3D_ID", format!("point id {id} is listed twice")));
        }
    }
    Ok(points)
}
