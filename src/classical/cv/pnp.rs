//! Absolute pose from 2D-3D correspondences: PnP with RANSAC (calib3d::solvePnPRansac).

use anyhow::{Context, Result, ensure};
use nalgebra::{Rotation3, UnitQuaternion};
use opencv::calib3d;
use opencv::core::{self, Mat, Point2d, Point3d, Vector};
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

use super::convert::{camera_matrix, distortion, matrix3_from_mat, vector3_from_mat};
use crate::geometry::Camera;
use crate::geometry::Pose;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PnpConfig {
    /// RANSAC inlier threshold: reprojection error in pixels.
    pub reprojection_px: f32,
    pub iterations: i32,
    pub confidence: f64,
    /// Fewer inliers than this: no pose.
    pub min_inliers: usize,
}

impl Default for PnpConfig {
    fn default() -> Self {
        PnpConfig {
            reprojection_px: 4.0,
            iterations: 1000,
            confidence: 0.999,
            min_inliers: 12,
        }
    }
}

/// Fewest correspondences handed to solvePnPRansac whatever `min_inliers` says.
const PNP_MIN_POINTS: usize = 6;

/// The camera pose (camera-to-world) from 2D-3D correspondences with cv::solvePnPRansac on
/// AP3P's minimal samples of four points, then Levenberg-Marquardt on the inliers
/// (cv::solvePnPRefineLM), with the camera's distortion, and the indices of the inliers. None
/// with fewer than `min_inliers` inliers (or fewer than 6 correspondences), or when OpenCV finds
/// no pose. AP3P rather than OpenCV's default EPnP on five points: a closed form where EPnP
/// takes a 12 x 12 SVD per sample, and one point fewer per sample, so fewer samples reach the
/// confidence; the pose step spent half of a query's time in EPnP's samples on the atrium.
pub fn pnp_ransac(
    world: &[[f64; 3]],
    pixels: &[[f64; 2]],
    camera: &Camera,
    config: &PnpConfig,
) -> Result<Option<(Pose, Vec<usize>)>> {
    super::opencv_on_one_thread()?;
    ensure!(
        world.len() == pixels.len(),
        "pnp_ransac: {} world points vs {} pixels",
        world.len(),
        pixels.len()
    );
    if world.len() < config.min_inliers.max(PNP_MIN_POINTS) {
        return Ok(None);
    }
    let object: Vector<Point3d> = world
        .iter()
        .map(|p| Point3d::new(p[0], p[1], p[2]))
        .collect();
    let image: Vector<Point2d> = pixels.iter().map(|p| Point2d::new(p[0], p[1])).collect();
    let (k, dist) = (camera_matrix(camera)?, distortion(camera)?);
    let mut rvec = Mat::default();
    let mut tvec = Mat::default();
    let mut inliers = Vector::<i32>::new();
    let found = calib3d::solve_pnp_ransac(
        &object,
        &image,
        &k,
        &dist,
        &mut rvec,
        &mut tvec,
        false,
        config.iterations,
        config.reprojection_px,
        config.confidence,
        &mut inliers,
        calib3d::SOLVEPNP_AP3P,
    )
    .context("solvePnPRansac")?;
    if !found || rvec.empty() || tvec.empty() {
        return Ok(None);
    }
    let mut inliers: Vec<usize> = inliers.iter().map(|i| i as usize).collect();
    inliers.sort_unstable();
    if inliers.len() < config.min_inliers {
        return Ok(None);
    }
    let inlier_object: Vector<Point3d> = inliers
        .iter()
        .map(|&i| object.get(i))
        .collect::<opencv::Result<_>>()?;
    let inlier_image: Vector<Point2d> = inliers
        .iter()
        .map(|&i| image.get(i))
        .collect::<opencv::Result<_>>()?;
    calib3d::solve_pnp_refine_lm_def(
        &inlier_object,
        &inlier_image,
        &k,
        &dist,
        &mut rvec,
        &mut tvec,
    )
    .context("solvePnPRefineLM")?;
    let mut rmat = Mat::default();
    calib3d::rodrigues(&rvec, &mut rmat, &mut core::no_array()).context("Rodrigues")?;
    let r_cw = matrix3_from_mat(&rmat)?;
    let t_cw = vector3_from_mat(&tvec)?;
    if !r_cw.iter().chain(t_cw.iter()).all(|v| v.is_finite()) {
        return Ok(None);
    }
    // OpenCV: x_cam = R x_world + t. Ours: camera-to-world, centre c = -R^T t.
    let r_wc = r_cw.transpose();
    let position = -(r_wc * t_cw);
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&r_wc));
    Ok(Some((Pose::new(position, rotation), inliers)))
}
