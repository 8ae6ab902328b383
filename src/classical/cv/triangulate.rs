//! Triangulation of matched pixels from two known camera poses (calib3d::triangulatePoints).

use anyhow::{Context, Result, ensure};
use nalgebra::Vector3;
use opencv::calib3d;
use opencv::core::{self, Mat};
use opencv::prelude::*;

use super::convert::{projection_matrix, undistorted};
use crate::geometry::Camera;
use crate::geometry::Pose;

/// Triangulates matched pixels seen by two cameras with known poses (cv::triangulatePoints with
/// P = K [R|t] world-to-camera, after undistortion): per correspondence, the world point, the
/// larger of its two reprojection errors in pixels (through the camera's distortion, against the
/// given pixels), and whether it lies in front of both cameras. A point at infinity gets an
/// infinite error and `false`.
pub fn triangulate(
    pose1: &Pose,
    pose2: &Pose,
    camera: &Camera,
    p1: &[[f64; 2]],
    p2: &[[f64; 2]],
) -> Result<Vec<([f64; 3], f64, bool)>> {
    super::opencv_on_one_thread()?;
    ensure!(
        p1.len() == p2.len(),
        "triangulate: {} points vs {}",
        p1.len(),
        p2.len()
    );
    if p1.is_empty() {
        return Ok(Vec::new());
    }
    let a = undistorted(p1, camera)?;
    let b = undistorted(p2, camera)?;
    let proj1 = projection_matrix(pose1, camera)?;
    let proj2 = projection_matrix(pose2, camera)?;
    let mut homogeneous = Mat::default();
    calib3d::triangulate_points(&proj1, &proj2, &a, &b, &mut homogeneous)
        .context("triangulatePoints")?;
    let mut h = Mat::default();
    homogeneous.convert_to(&mut h, core::CV_64F, 1.0, 0.0)?;
    ensure!(
        h.rows() == 4 && h.cols() as usize == p1.len(),
        "triangulatePoints gave {} x {}",
        h.rows(),
        h.cols()
    );
    let rows: Vec<&[f64]> = (0..4)
        .map(|r| h.at_row::<f64>(r))
        .collect::<Result<_, _>>()?;
    let mut out = Vec::with_capacity(p1.len());
    for i in 0..p1.len() {
        let w = rows[3][i];
        let x = Vector3::new(rows[0][i] / w, rows[1][i] / w, rows[2][i] / w);
        if w == 0.0 || !x.iter().all(|v| v.is_finite()) {
            out.push(([f64::INFINITY; 3], f64::INFINITY, false));
            continue;
        }
        let c1 = pose1.world_to_camera(&x);
        let c2 = pose2.world_to_camera(&x);
        let in_front = c1.z > 0.0 && c2.z > 0.0;
        let e1 = reprojection_error(camera, &c1, p1[i]);
        let e2 = reprojection_error(camera, &c2, p2[i]);
        out.push((x.into(), e1.max(e2), in_front));
    }
    Ok(out)
}

/// Pixel distance between `observed` and the projection (with distortion) of camera-frame `p`.
fn reprojection_error(camera: &Camera, p: &Vector3<f64>, observed: [f64; 2]) -> f64 {
    if p.z == 0.0 {
        return f64::INFINITY;
    }
    let (x, y) = (p.x / p.z, p.y / p.z);
    let r2 = x * x + y * y;
    let radial = 1.0 + camera.k1 * r2 + camera.k2 * r2 * r2;
    let xd = x * radial + 2.0 * camera.p1 * x * y + camera.p2 * (r2 + 2.0 * x * x);
    let yd = y * radial + camera.p1 * (r2 + 2.0 * y * y) + 2.0 * camera.p2 * x * y;
    let u = camera.fx * xd + camera.cx;
    let v = camera.fy * yd + camera.cy;
    ((u - observed[0]).powi(2) + (v - observed[1]).powi(2)).sqrt()
}
