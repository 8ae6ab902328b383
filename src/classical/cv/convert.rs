//! Conversions between OpenCV's types (Mat, KeyPoint, points) and ours.

use anyhow::{Context, Result, bail, ensure};
use nalgebra::{Matrix3, Vector3};
use opencv::calib3d;
use opencv::core::{self, KeyPoint, Mat, Point2d, Scalar, Vector};
use opencv::prelude::*;

use crate::classical::features::{Descriptors, Keypoint};
use crate::geometry::Camera;
use crate::geometry::Pose;

/// A CV_8UC1 Mat with its own (OpenCV-allocated, OpenCV-aligned) buffer, filled row by row.
pub fn gray_to_mat(image: &image::GrayImage) -> Result<Mat> {
    let (w, h) = image.dimensions();
    ensure!(w > 0 && h > 0, "empty image ({w} x {h})");
    let mut mat = Mat::new_rows_cols_with_default(
        to_i32(h as usize, "height")?,
        to_i32(w as usize, "width")?,
        core::CV_8UC1,
        Scalar::all(0.0),
    )?;
    let raw = image.as_raw();
    let w = w as usize;
    for y in 0..h as usize {
        let row = mat.at_row_mut::<u8>(y as i32)?;
        row.copy_from_slice(&raw[y * w..(y + 1) * w]);
    }
    Ok(mat)
}

pub fn keypoint_from_cv(k: &KeyPoint) -> Keypoint {
    let pt = k.pt();
    Keypoint {
        x: pt.x,
        y: pt.y,
        size: k.size(),
        angle: k.angle(),
        response: k.response(),
        octave: k.octave(),
    }
}

/// Descriptor rows of a CV_8U (binary) or CV_32F (real) Mat.
pub(super) fn descriptors_from_mat(mat: &Mat, n: usize, name: &str) -> Result<Descriptors> {
    if n == 0 || mat.empty() {
        ensure!(n == 0, "{name}: {n} keypoints but no descriptors");
        // An empty set still says which kind of descriptor it is.
        return Ok(match name {
            "ORB" => Descriptors::Binary {
                bytes: 32,
                data: Vec::new(),
            },
            _ => Descriptors::Float {
                dim: 128,
                data: Vec::new(),
            },
        });
    }
    ensure!(
        mat.rows() as usize == n,
        "{name}: {} descriptor rows for {n} keypoints",
        mat.rows()
    );
    ensure!(
        mat.channels() == 1,
        "{name}: descriptors with {} channels",
        mat.channels()
    );
    let cols = mat.cols() as usize;
    match mat.depth() {
        core::CV_8U => {
            let mut data = Vec::with_capacity(n * cols);
            for r in 0..n {
                data.extend_from_slice(mat.at_row::<u8>(r as i32)?);
            }
            Ok(Descriptors::Binary { bytes: cols, data })
        }
        core::CV_32F => {
            let mut data = Vec::with_capacity(n * cols);
            for r in 0..n {
                data.extend_from_slice(mat.at_row::<f32>(r as i32)?);
            }
            Ok(Descriptors::Float { dim: cols, data })
        }
        d => bail!("{name}: unexpected descriptor depth {d}"),
    }
}

/// A Mat (rows x cols, one channel) holding a copy of row-major `data`.
pub(super) fn mat_from_rows<T: opencv::core::DataType>(
    rows: usize,
    cols: usize,
    data: &[T],
) -> Result<Mat> {
    ensure!(
        data.len() == rows * cols,
        "{} values for {rows} x {cols}",
        data.len()
    );
    let mut mat = Mat::new_rows_cols_with_default(
        to_i32(rows, "rows")?,
        to_i32(cols, "cols")?,
        T::opencv_type(),
        Scalar::all(0.0),
    )?;
    for r in 0..rows {
        mat.at_row_mut::<T>(r as i32)?
            .copy_from_slice(&data[r * cols..(r + 1) * cols]);
    }
    Ok(mat)
}

pub(super) fn to_i32(v: usize, what: &str) -> Result<i32> {
    i32::try_from(v).with_context(|| format!("{what} = {v} does not fit in an i32"))
}

pub(super) fn has_distortion(camera: &Camera) -> bool {
    camera.k1 != 0.0 || camera.k2 != 0.0 || camera.p1 != 0.0 || camera.p2 != 0.0
}

pub(super) fn camera_matrix(camera: &Camera) -> Result<Mat> {
    Ok(Mat::from_slice_2d(&[
        [camera.fx, 0.0, camera.cx],
        [0.0, camera.fy, camera.cy],
        [0.0, 0.0, 1.0],
    ])?)
}

/// 1 x 4 (k1, k2, p1, p2).
pub(super) fn distortion(camera: &Camera) -> Result<Mat> {
    Ok(Mat::from_slice_2d(&[[
        camera.k1, camera.k2, camera.p1, camera.p2,
    ]])?)
}

/// Pixels as OpenCV points, undistorted to the ideal pinhole image of the same K when the
/// camera has distortion.
pub(super) fn undistorted(points: &[[f64; 2]], camera: &Camera) -> Result<Vector<Point2d>> {
    let pts: Vector<Point2d> = points.iter().map(|p| Point2d::new(p[0], p[1])).collect();
    if !has_distortion(camera) || pts.is_empty() {
        return Ok(pts);
    }
    let k = camera_matrix(camera)?;
    let mut out = Vector::<Point2d>::new();
    calib3d::undistort_points(
        &pts,
        &mut out,
        &k,
        &distortion(camera)?,
        &core::no_array(),
        &k,
    )
    .context("undistortPoints")?;
    ensure!(
        out.len() == pts.len(),
        "undistortPoints gave {} points for {}",
        out.len(),
        pts.len()
    );
    Ok(out)
}

/// K [R|t] with R, t world-to-camera, 3 x 4.
pub(super) fn projection_matrix(pose: &Pose, camera: &Camera) -> Result<Mat> {
    let r = pose.rotation_matrix().transpose();
    let t = -(r * pose.position);
    let k = Matrix3::new(
        camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0,
    );
    let kr = k * r;
    let kt = k * t;
    let rows: [[f64; 4]; 3] = std::array::from_fn(|i| [kr[(i, 0)], kr[(i, 1)], kr[(i, 2)], kt[i]]);
    Ok(Mat::from_slice_2d(&rows)?)
}

pub(super) fn mat_from_matrix3(m: &Matrix3<f64>) -> Result<Mat> {
    let rows: [[f64; 3]; 3] = std::array::from_fn(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]]);
    Ok(Mat::from_slice_2d(&rows)?)
}

/// The top 3 x 3 block of a one-channel Mat, converted to f64.
pub(super) fn matrix3_from_mat(mat: &Mat) -> Result<Matrix3<f64>> {
    ensure!(
        mat.rows() >= 3 && mat.cols() == 3 && mat.channels() == 1,
        "expected a 3 x 3 matrix, got {} x {}",
        mat.rows(),
        mat.cols()
    );
    let mut m64 = Mat::default();
    mat.convert_to(&mut m64, core::CV_64F, 1.0, 0.0)?;
    let mut out = Matrix3::zeros();
    for r in 0..3 {
        let row = m64.at_row::<f64>(r as i32)?;
        for c in 0..3 {
            out[(r, c)] = row[c];
        }
    }
    Ok(out)
}

/// A 3-vector stored as 3 x 1 or 1 x 3, converted to f64.
pub(super) fn vector3_from_mat(mat: &Mat) -> Result<Vector3<f64>> {
    ensure!(
        mat.total() == 3 && mat.channels() == 1,
        "expected a 3-vector, got {} x {} x {}",
        mat.rows(),
        mat.cols(),
        mat.channels()
    );
    let mut m64 = Mat::default();
    mat.convert_to(&mut m64, core::CV_64F, 1.0, 0.0)?;
    let m64 = m64.reshape(1, 1)?;
    let v = m64.at_row::<f64>(0)?;
    Ok(Vector3::new(v[0], v[1], v[2]))
}

/// An OpenCV inlier mask (N x 1 or 1 x N CV_8U, non-zero = inlier) as flags.
pub(super) fn mask_to_flags(mask: &Mat, n: usize) -> Result<Vec<bool>> {
    if mask.empty() {
        return Ok(vec![false; n]);
    }
    ensure!(
        mask.total() == n,
        "mask of {} entries for {n} points",
        mask.total()
    );
    let mut m8 = Mat::default();
    mask.convert_to(&mut m8, core::CV_8U, 1.0, 0.0)?;
    let flat = m8.reshape(1, 1)?;
    Ok(flat.at_row::<u8>(0)?.iter().map(|&v| v != 0).collect())
}
