//! The OpenCV side of the classical pipeline: ORB and SIFT features (features2d), brute-force
//! matching with Lowe's ratio test, two-view geometry and relative pose with RANSAC, absolute
//! pose with PnP + RANSAC, and triangulation (calib3d). Everything goes in and out as our
//! plain types (`Features`, `Camera`, `Pose`, nalgebra matrices, arrays of f64), so that no
//! other module needs to know OpenCV's.
//!
//! Pixel coordinates are OpenCV's (integer values are pixel centres). When the camera has
//! distortion (k1, k2, p1, p2), `two_view`, `recover_pose` and `triangulate` first undistort
//! the pixels to the ideal pinhole image of the same intrinsics (so a fundamental matrix refers
//! to undistorted pixels); `pnp_ransac` hands the coefficients to OpenCV.
//!
//! Two-view models are refined after OpenCV's RANSAC (which returns its best minimal-sample
//! model unrefined): Levenberg-Marquardt on the inliers' Sampson residuals, then the inliers
//! re-classified with OpenCV's own error and threshold (see `refine`).
//!
//! Determinism: OpenCV 4.x's RANSAC (findEssentialMat, findFundamentalMat, solvePnPRansac)
//! draws its samples from a local RNG with a fixed seed, so the same inputs give the same
//! outputs whatever the run or thread (the tests check this); no `setRNGSeed` is needed.

mod convert;
mod detectors;
mod matching;
mod pnp;
mod refine;
mod triangulate;
mod two_view;

use std::sync::OnceLock;

use anyhow::Result;
use opencv::core;

pub use convert::{gray_to_mat, keypoint_from_cv};
pub use detectors::{OrbConfig, SiftConfig, orb, sift};
pub use matching::{Match, match_ratio};
pub use pnp::{PnpConfig, pnp_ransac};
pub use triangulate::triangulate;
pub use two_view::{Geometry, RansacConfig, TwoView, recover_pose, two_view, two_view_among};

// ---------------------------------------------------------------------------------------------
// Threads

/// Puts OpenCV's own parallel loops on one thread for the rest of the process, once, before the
/// first call that may use them; every entry point of this module calls it, and code that calls
/// OpenCV directly (a test's peer) must too. One thread because the pipeline parallelizes across
/// images with rayon. Once because setNumThreads tears down and rebuilds TBB's arena under any
/// thread inside OpenCV at that moment: a crash or a hang (a test that flipped the count beside
/// another test's matching hung CI for its whole hour).
pub fn opencv_on_one_thread() -> Result<()> {
    static SET: OnceLock<Result<(), String>> = OnceLock::new();
    SET.get_or_init(|| core::set_num_threads(1).map_err(|e| e.to_string()))
        .clone()
        .map_err(|e| anyhow::anyhow!("cv::setNumThreads(1): {e}"))
}
