//! Two-view geometry: fundamental and essential matrices with RANSAC, and relative pose.

use anyhow::{Context, Result, ensure};
use nalgebra::{Matrix3, Rotation3, Vector3};
use opencv::calib3d;
use opencv::core::{Mat, Point2d, Vector};
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

use super::convert::{
    camera_matrix, mask_to_flags, mat_from_matrix3, mat_from_rows, matrix3_from_mat, undistorted,
    vector3_from_mat,
};
pub use super::refine::Geometry;
use super::refine::refine;
use crate::geometry::Camera;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RansacConfig {
    /// Inlier threshold in pixels (distance to the epipolar line / Sampson distance).
    pub threshold_px: f64,
    pub confidence: f64,
    /// OpenCV's default for both models: RANSAC stops earlier wherever a model has enough
    /// support, so only pairs with few inliers run this long.
    pub max_iterations: i32,
}

impl Default for RansacConfig {
    fn default() -> Self {
        RansacConfig {
            threshold_px: 1.0,
            confidence: 0.999,
            max_iterations: 1000,
        }
    }
}

/// A fundamental matrix (x2^T F x1 = 0, pixels) or an essential matrix (x2^T E x1 = 0,
/// normalized camera coordinates), with one inlier flag per correspondence.
#[derive(Debug, Clone, PartialEq)]
pub struct TwoView {
    pub matrix: Matrix3<f64>,
    pub inliers: Vec<bool>,
}

/// The epipolar geometry of matched pixels `p1[i]` <-> `p2[i]`: OpenCV's USAC
/// (findFundamentalMat / findEssentialMat with the camera matrix, USAC_DEFAULT: RANSAC with
/// local optimization and a fixed seed), then the model refined on its inliers and the inliers
/// re-classified with the error FM_RANSAC uses (`refine`), so that Table 3 counts the same
/// kind of inlier; the matrix has unit Frobenius norm when refined. None when fewer than 8
/// (fundamental) / 5 (essential) points or OpenCV finds no model. USAC rather than FM_RANSAC
/// and RANSAC: its 7-point solver eliminates where FM_RANSAC's takes an SVD, and its local
/// optimization stops it sooner; on the atrium's medium sequence (`cargo bench --bench classical`)
/// RANSAC took about a third of FM_RANSAC's time, with about 2% more inliers.
pub fn two_view(
    p1: &[[f64; 2]],
    p2: &[[f64; 2]],
    geometry: Geometry,
    camera: &Camera,
    config: &RansacConfig,
) -> Result<Option<TwoView>> {
    two_view_among(p1, p2, None, geometry, camera, config)
}

/// As [`two_view`], with RANSAC drawing its samples and counting its support only among the
/// correspondences flagged in `among` (another model's inliers, say, where few outliers are
/// left and RANSAC stops early), while the refinement re-classifies every correspondence, so
/// that a match the other model wrongly refused still counts.
pub fn two_view_among(
    p1: &[[f64; 2]],
    p2: &[[f64; 2]],
    among: Option<&[bool]>,
    geometry: Geometry,
    camera: &Camera,
    config: &RansacConfig,
) -> Result<Option<TwoView>> {
    super::opencv_on_one_thread()?;
    ensure!(
        p1.len() == p2.len(),
        "two_view: {} points vs {}",
        p1.len(),
        p2.len()
    );
    let candidates: Vec<usize> = match among {
        Some(flags) => {
            ensure!(
                flags.len() == p1.len(),
                "two_view: {} flags for {} points",
                flags.len(),
                p1.len()
            );
            (0..p1.len()).filter(|&k| flags[k]).collect()
        }
        None => (0..p1.len()).collect(),
    };
    let min = match geometry {
        Geometry::Fundamental => 8,
        Geometry::Essential => 5,
    };
    if candidates.len() < min {
        return Ok(None);
    }
    let a = undistorted(p1, camera)?;
    let b = undistorted(p2, camera)?;
    let pick = |all: &Vector<Point2d>| -> Vector<Point2d> {
        candidates
            .iter()
            .map(|&k| all.get(k).expect("index within the points"))
            .collect()
    };
    // Copies only where RANSAC sees a subset.
    let subset = among.map(|_| (pick(&a), pick(&b)));
    let (sample_a, sample_b) = subset.as_ref().map_or((&a, &b), |(x, y)| (x, y));
    let mut mask = Mat::default();
    let m = match geometry {
        Geometry::Fundamental => calib3d::find_fundamental_mat(
            sample_a,
            sample_b,
            calib3d::USAC_DEFAULT,
            config.threshold_px,
            config.confidence,
            config.max_iterations,
            &mut mask,
        )
        .context("findFundamentalMat")?,
        Geometry::Essential => calib3d::find_essential_mat(
            sample_a,
            sample_b,
            &camera_matrix(camera)?,
            calib3d::USAC_DEFAULT,
            config.confidence,
            config.threshold_px,
            config.max_iterations,
            &mut mask,
        )
        .context("findEssentialMat")?,
    };
    // No model: an empty matrix. Several solutions (possible with exactly 5 / 7 points) come
    // stacked as 3k x 3: the first is RANSAC's best.
    if m.empty() || m.rows() < 3 || m.cols() != 3 {
        return Ok(None);
    }
    let matrix = matrix3_from_mat(&m)?;
    if !matrix.iter().all(|v| v.is_finite()) {
        return Ok(None);
    }
    let mut inliers = vec![false; p1.len()];
    for (&k, flag) in candidates
        .iter()
        .zip(mask_to_flags(&mask, candidates.len())?)
    {
        inliers[k] = flag;
    }
    if !inliers.iter().any(|&f| f) {
        return Ok(None);
    }
    let a: Vec<[f64; 2]> = a.iter().map(|p| [p.x, p.y]).collect();
    let b: Vec<[f64; 2]> = b.iter().map(|p| [p.x, p.y]).collect();
    let (matrix, inliers) = refine(
        geometry,
        &a,
        &b,
        camera,
        config.threshold_px,
        matrix,
        inliers,
    );
    Ok(Some(TwoView { matrix, inliers }))
}

/// Relative pose from an essential matrix (cv::recoverPose with the camera matrix): R and unit
/// t with x2 = R x1 + t (camera-1 frame to camera-2 frame), and the number of points flagged in
/// `inliers` that passed the cheirality check. None with fewer than 5 flagged points, or when
/// none passes.
pub fn recover_pose(
    essential: &Matrix3<f64>,
    p1: &[[f64; 2]],
    p2: &[[f64; 2]],
    inliers: &[bool],
    camera: &Camera,
) -> Result<Option<(Rotation3<f64>, Vector3<f64>, usize)>> {
    super::opencv_on_one_thread()?;
    ensure!(
        p1.len() == p2.len(),
        "recover_pose: {} points vs {}",
        p1.len(),
        p2.len()
    );
    ensure!(
        inliers.len() == p1.len(),
        "recover_pose: {} inlier flags for {} points",
        inliers.len(),
        p1.len()
    );
    if inliers.iter().filter(|&&f| f).count() < 5 {
        return Ok(None);
    }
    let a = undistorted(p1, camera)?;
    let b = undistorted(p2, camera)?;
    let e = mat_from_matrix3(essential)?;
    let flags: Vec<u8> = inliers.iter().map(|&f| if f { 255 } else { 0 }).collect();
    let mut mask = mat_from_rows(flags.len(), 1, &flags)?;
    let mut r = Mat::default();
    let mut t = Mat::default();
    let good = calib3d::recover_pose_estimated(
        &e,
        &a,
        &b,
        &camera_matrix(camera)?,
        &mut r,
        &mut t,
        &mut mask,
    )
    .context("recoverPose")?;
    if good <= 0 || r.empty() || t.empty() {
        return Ok(None);
    }
    let r = matrix3_from_mat(&r)?;
    let t = vector3_from_mat(&t)?;
    if !r.iter().chain(t.iter()).all(|v| v.is_finite()) || t.norm() == 0.0 {
        return Ok(None);
    }
    Ok(Some((
        Rotation3::from_matrix(&r),
        t.normalize(),
        good as usize,
    )))
}
