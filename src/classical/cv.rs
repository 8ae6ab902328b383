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

use anyhow::{Context, Result, bail, ensure};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use opencv::core::{self, DMatch, KeyPoint, Mat, Point2d, Point3d, Scalar, Vector};
use opencv::prelude::*;
use opencv::{calib3d, features2d};
use serde::{Deserialize, Serialize};

use crate::classical::features::{Descriptors, Features, Keypoint};
use crate::geometry::Camera;
use crate::geometry::Pose;

// ---------------------------------------------------------------------------------------------
// Features

/// ORB (features2d::ORB): the parameters worth tuning; the rest are OpenCV's
/// defaults (edge threshold 31, first level 0, WTA_K 2, Harris score, patch size 31).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OrbConfig {
    /// Maximum number of keypoints kept (strongest first).
    pub n_features: usize,
    /// Pyramid decimation ratio, > 1.
    pub scale_factor: f32,
    /// Number of pyramid levels.
    pub n_levels: usize,
    /// FAST threshold.
    pub fast_threshold: i32,
}

impl Default for OrbConfig {
    fn default() -> Self {
        OrbConfig {
            n_features: 1000,
            scale_factor: 1.2,
            n_levels: 8,
            fast_threshold: 20,
        }
    }
}

/// SIFT (features2d::SIFT, Lowe 2004).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SiftConfig {
    /// Maximum number of keypoints kept (strongest first); 0 keeps all.
    pub n_features: usize,
    pub n_octave_layers: i32,
    pub contrast_threshold: f64,
    pub edge_threshold: f64,
    /// Gaussian sigma of the first octave.
    pub sigma: f64,
}

impl Default for SiftConfig {
    fn default() -> Self {
        SiftConfig {
            n_features: 1000,
            n_octave_layers: 3,
            contrast_threshold: 0.04,
            edge_threshold: 10.0,
            sigma: 1.6,
        }
    }
}

/// ORB keypoints and 32-byte binary descriptors.
pub fn orb(image: &image::GrayImage, config: &OrbConfig) -> Result<Features> {
    ensure!(config.n_features > 0, "orb: n_features must be positive");
    ensure!(
        config.scale_factor > 1.0,
        "orb: scale_factor must be > 1, got {}",
        config.scale_factor
    );
    ensure!(config.n_levels > 0, "orb: n_levels must be positive");
    let mut detector = features2d::ORB::create(
        to_i32(config.n_features, "orb n_features")?,
        config.scale_factor,
        to_i32(config.n_levels, "orb n_levels")?,
        31,
        0,
        2,
        features2d::ORB_ScoreType::HARRIS_SCORE,
        31,
        config.fast_threshold,
    )
    .context("ORB::create")?;
    detect(&mut detector, image, config.n_features, "ORB")
}

/// SIFT keypoints and 128-float descriptors.
pub fn sift(image: &image::GrayImage, config: &SiftConfig) -> Result<Features> {
    let mut detector = features2d::SIFT::create(
        to_i32(config.n_features, "sift n_features")?,
        config.n_octave_layers,
        config.contrast_threshold,
        config.edge_threshold,
        config.sigma,
    )
    .context("SIFT::create")?;
    detect(&mut detector, image, config.n_features, "SIFT")
}

fn detect(
    detector: &mut impl Feature2DTrait,
    image: &image::GrayImage,
    n_features: usize,
    name: &str,
) -> Result<Features> {
    let mat = gray_to_mat(image)?;
    let mut keypoints = Vector::<KeyPoint>::new();
    let mut descriptors = Mat::default();
    detector
        .detect_and_compute(
            &mat,
            &core::no_array(),
            &mut keypoints,
            &mut descriptors,
            false,
        )
        .with_context(|| format!("{name} detect_and_compute"))?;
    let keypoints: Vec<Keypoint> = keypoints.iter().map(|k| keypoint_from_cv(&k)).collect();
    let descriptors = descriptors_from_mat(&descriptors, keypoints.len(), name)?;
    Ok(cap_features(
        Features {
            keypoints,
            descriptors,
        },
        n_features,
    ))
}

/// OpenCV may keep a few more than `n` keypoints when responses tie at the cut (retainBest
/// keeps every tie): keep the `n` strongest (ties broken by detection order) in detection order.
fn cap_features(features: Features, n: usize) -> Features {
    if n == 0 || features.keypoints.len() <= n {
        return features;
    }
    let mut order: Vec<usize> = (0..features.keypoints.len()).collect();
    order.sort_by(|&a, &b| {
        features.keypoints[b]
            .response
            .total_cmp(&features.keypoints[a].response)
            .then(a.cmp(&b))
    });
    order.truncate(n);
    order.sort_unstable();
    let keypoints = order.iter().map(|&i| features.keypoints[i]).collect();
    let descriptors = match &features.descriptors {
        Descriptors::Float { dim, data } => Descriptors::Float {
            dim: *dim,
            data: order
                .iter()
                .flat_map(|&i| data[i * dim..(i + 1) * dim].iter().copied())
                .collect(),
        },
        Descriptors::Binary { bytes, data } => Descriptors::Binary {
            bytes: *bytes,
            data: order
                .iter()
                .flat_map(|&i| data[i * bytes..(i + 1) * bytes].iter().copied())
                .collect(),
        },
    };
    Features {
        keypoints,
        descriptors,
    }
}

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
fn descriptors_from_mat(mat: &Mat, n: usize, name: &str) -> Result<Descriptors> {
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
fn mat_from_rows<T: opencv::core::DataType>(rows: usize, cols: usize, data: &[T]) -> Result<Mat> {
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

fn descriptors_to_mat(d: &Descriptors) -> Result<Mat> {
    match d {
        Descriptors::Float { dim, data } => mat_from_rows(d.len(), *dim, &data[..d.len() * dim]),
        Descriptors::Binary { bytes, data } => {
            mat_from_rows(d.len(), *bytes, &data[..d.len() * bytes])
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Matching

/// A putative correspondence: descriptor `query` of the query set and `train` of the train set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Match {
    pub query: usize,
    pub train: usize,
    pub distance: f32,
}

/// Brute-force 2-nearest-neighbour matching with Lowe's ratio test (kept when the nearest is
/// closer than `ratio` times the second): L2 for real descriptors, Hamming for binary ones.
/// Matches come in query order. Empty when either side has fewer than two descriptors.
pub fn match_ratio(query: &Descriptors, train: &Descriptors, ratio: f32) -> Result<Vec<Match>> {
    let norm = match (query, train) {
        (Descriptors::Float { dim: a, .. }, Descriptors::Float { dim: b, .. }) => {
            ensure!(
                a == b,
                "match_ratio: descriptor dimensions differ ({a} vs {b})"
            );
            core::NORM_L2
        }
        (Descriptors::Binary { bytes: a, .. }, Descriptors::Binary { bytes: b, .. }) => {
            ensure!(
                a == b,
                "match_ratio: descriptor lengths differ ({a} vs {b} bytes)"
            );
            core::NORM_HAMMING
        }
        _ => bail!("match_ratio: cannot match real-valued against binary descriptors"),
    };
    if query.len() < 2 || train.len() < 2 {
        return Ok(Vec::new());
    }
    let q = descriptors_to_mat(query)?;
    let t = descriptors_to_mat(train)?;
    let matcher = features2d::BFMatcher::create(norm, false).context("BFMatcher::create")?;
    let mut knn = Vector::<Vector<DMatch>>::new();
    matcher
        .knn_train_match(&q, &t, &mut knn, 2, &core::no_array(), false)
        .context("knn_train_match")?;
    let mut out = Vec::new();
    for pair in knn.iter() {
        if pair.len() < 2 {
            continue;
        }
        let (best, second) = (pair.get(0)?, pair.get(1)?);
        if best.distance < ratio * second.distance {
            out.push(Match {
                query: best.query_idx as usize,
                train: best.train_idx as usize,
                distance: best.distance,
            });
        }
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// Two-view geometry

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Geometry {
    /// Uncalibrated: x2^T F x1 = 0 in pixels (cv::findFundamentalMat, FM_RANSAC).
    Fundamental,
    /// Calibrated: cv::findEssentialMat with the camera matrix (5-point, RANSAC).
    Essential,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RansacConfig {
    /// Inlier threshold in pixels (distance to the epipolar line / Sampson distance).
    pub threshold_px: f64,
    pub confidence: f64,
    pub max_iterations: i32,
}

impl Default for RansacConfig {
    fn default() -> Self {
        RansacConfig {
            threshold_px: 1.0,
            confidence: 0.999,
            max_iterations: 2000,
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

/// The epipolar geometry of matched pixels `p1[i]` <-> `p2[i]`: OpenCV's RANSAC
/// (findFundamentalMat FM_RANSAC / findEssentialMat RANSAC with the camera matrix), then the
/// model refined on its inliers and the inliers re-classified (`refine`); the matrix has unit
/// Frobenius norm when refined. None when fewer than 8 (fundamental) / 5 (essential) points or
/// OpenCV finds no model.
pub fn two_view(
    p1: &[[f64; 2]],
    p2: &[[f64; 2]],
    geometry: Geometry,
    camera: &Camera,
    config: &RansacConfig,
) -> Result<Option<TwoView>> {
    ensure!(
        p1.len() == p2.len(),
        "two_view: {} points vs {}",
        p1.len(),
        p2.len()
    );
    let min = match geometry {
        Geometry::Fundamental => 8,
        Geometry::Essential => 5,
    };
    if p1.len() < min {
        return Ok(None);
    }
    let a = undistorted(p1, camera)?;
    let b = undistorted(p2, camera)?;
    let mut mask = Mat::default();
    let m = match geometry {
        Geometry::Fundamental => calib3d::find_fundamental_mat(
            &a,
            &b,
            calib3d::FM_RANSAC,
            config.threshold_px,
            config.confidence,
            config.max_iterations,
            &mut mask,
        )
        .context("findFundamentalMat")?,
        Geometry::Essential => calib3d::find_essential_mat(
            &a,
            &b,
            &camera_matrix(camera)?,
            calib3d::RANSAC,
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
    let inliers = mask_to_flags(&mask, p1.len())?;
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

/// Most refinement rounds after RANSAC.
const REFINE_ROUNDS: usize = 5;
/// Most Levenberg-Marquardt iterations per round.
const LM_ITERATIONS: usize = 30;

/// Local optimization after OpenCV's RANSAC, which returns the model of its best minimal
/// sample as it is (a 5- or 7-point solution, fitted to the noise of those few points):
/// Levenberg-Marquardt on the Sampson residuals of the inliers, over the essential manifold
/// (5 degrees of freedom) or rank-2 matrices (7), then every point re-classified with OpenCV's
/// own error and threshold (essential: Sampson distance; fundamental: the larger distance to
/// the two epipolar lines; both in pixels); repeated while the MSAC score (errors truncated at
/// the threshold, summed) decreases. `a`, `b` are (undistorted) pixels. The result has unit
/// Frobenius norm.
fn refine(
    geometry: Geometry,
    a: &[[f64; 2]],
    b: &[[f64; 2]],
    camera: &Camera,
    threshold_px: f64,
    matrix: Matrix3<f64>,
    inliers: Vec<bool>,
) -> (Matrix3<f64>, Vec<bool>) {
    // Coordinates x' = T x where the numbers are O(1) and one pixel is the same length `s`
    // everywhere: the normalized camera coordinates K^-1 x for E (s = 1 / mean focal length, as
    // OpenCV measures it), and for F the pixels centred per image and scaled by one common
    // factor. The matrix there is M' = T2^-T M T1^-1 (E itself for the essential matrix).
    let (t1, t2, s) = match geometry {
        Geometry::Essential => {
            let k_inv = Matrix3::new(
                1.0 / camera.fx,
                0.0,
                -camera.cx / camera.fx,
                0.0,
                1.0 / camera.fy,
                -camera.cy / camera.fy,
                0.0,
                0.0,
                1.0,
            );
            (k_inv, k_inv, 2.0 / (camera.fx + camera.fy))
        }
        Geometry::Fundamental => {
            let centroid = |p: &[[f64; 2]]| {
                let n = p.len() as f64;
                [
                    p.iter().map(|v| v[0]).sum::<f64>() / n,
                    p.iter().map(|v| v[1]).sum::<f64>() / n,
                ]
            };
            let (ca, cb) = (centroid(a), centroid(b));
            let spread = a
                .iter()
                .map(|p| (p[0] - ca[0]).hypot(p[1] - ca[1]))
                .sum::<f64>()
                + b.iter()
                    .map(|p| (p[0] - cb[0]).hypot(p[1] - cb[1]))
                    .sum::<f64>();
            let s = if spread > 0.0 {
                std::f64::consts::SQRT_2 * 2.0 * a.len() as f64 / spread
            } else {
                1.0
            };
            let t = |c: [f64; 2]| Matrix3::new(s, 0.0, -s * c[0], 0.0, s, -s * c[1], 0.0, 0.0, 1.0);
            (t(ca), t(cb), s)
        }
    };
    let apply = |t: &Matrix3<f64>, p: &[f64; 2]| {
        [t[(0, 0)] * p[0] + t[(0, 2)], t[(1, 1)] * p[1] + t[(1, 2)]]
    };
    let a: Vec<[f64; 2]> = a.iter().map(|p| apply(&t1, p)).collect();
    let b: Vec<[f64; 2]> = b.iter().map(|p| apply(&t2, p)).collect();
    let back = |m: &Matrix3<f64>| -> Matrix3<f64> {
        let m = match geometry {
            Geometry::Essential => *m,
            Geometry::Fundamental => t2.transpose() * m * t1,
        };
        m / m.norm()
    };
    let (Some(t1_inv), Some(t2_inv)) = (t1.try_inverse(), t2.try_inverse()) else {
        return (matrix, inliers);
    };
    let start = match geometry {
        Geometry::Essential => matrix,
        Geometry::Fundamental => t2_inv.transpose() * matrix * t1_inv,
    };
    let threshold2 = (threshold_px * s).powi(2);
    let errors = |m: &Matrix3<f64>| -> Vec<f64> {
        a.iter()
            .zip(&b)
            .map(|(p, q)| match geometry {
                Geometry::Fundamental => epipolar_distance2(m, p, q),
                Geometry::Essential => sampson2(m, p, q),
            })
            .collect()
    };
    let score = |e: &[f64]| {
        e.iter()
            .map(|&v| if v <= threshold2 { v } else { threshold2 })
            .sum::<f64>()
    };
    let min_points = match geometry {
        Geometry::Fundamental => 8,
        Geometry::Essential => 6,
    };
    let (mut m, mut flags, mut best) = (start, inliers.clone(), score(&errors(&start)));
    for _ in 0..REFINE_ROUNDS {
        let (x1, x2): (Vec<[f64; 2]>, Vec<[f64; 2]>) = a
            .iter()
            .zip(&b)
            .zip(&flags)
            .filter(|(_, f)| **f)
            .map(|((p, q), _)| (*p, *q))
            .unzip();
        if x1.len() < min_points {
            break;
        }
        let Some(fit) = levenberg_marquardt(&m, &x1, &x2, geometry) else {
            break;
        };
        let e = errors(&fit);
        let fit_score = score(&e);
        if !(fit_score < best) {
            break;
        }
        let new_flags: Vec<bool> = e.iter().map(|&v| v <= threshold2).collect();
        let stable = new_flags == flags;
        (m, flags, best) = (fit, new_flags, fit_score);
        if stable {
            break;
        }
    }
    if m == start {
        return (matrix, inliers);
    }
    (back(&m), flags)
}

/// Squared Sampson distance of (p, q) to x2^T M x1 = 0.
fn sampson2(m: &Matrix3<f64>, p: &[f64; 2], q: &[f64; 2]) -> f64 {
    sampson(m, p, q).powi(2)
}

/// Signed Sampson residual of (p, q) for x2^T M x1 = 0.
fn sampson(m: &Matrix3<f64>, p: &[f64; 2], q: &[f64; 2]) -> f64 {
    let x1 = Vector3::new(p[0], p[1], 1.0);
    let x2 = Vector3::new(q[0], q[1], 1.0);
    let l2 = m * x1;
    let l1 = m.transpose() * x2;
    let e = x2.dot(&l2);
    let d = (l2.x * l2.x + l2.y * l2.y + l1.x * l1.x + l1.y * l1.y).sqrt();
    if d > 0.0 { e / d } else { e }
}

/// The larger squared distance of p to its epipolar line M^T x2 and of q to M x1.
fn epipolar_distance2(m: &Matrix3<f64>, p: &[f64; 2], q: &[f64; 2]) -> f64 {
    let x1 = Vector3::new(p[0], p[1], 1.0);
    let x2 = Vector3::new(q[0], q[1], 1.0);
    let l2 = m * x1;
    let l1 = m.transpose() * x2;
    let e = x2.dot(&l2);
    (e * e / (l2.x * l2.x + l2.y * l2.y)).max(e * e / (l1.x * l1.x + l1.y * l1.y))
}

/// M = U diag(s1, s2, s3) V^T with U, V rotations and s1 >= s2 >= s3 >= 0 (M up to sign).
fn rotations_svd(m: &Matrix3<f64>) -> Option<(Matrix3<f64>, [f64; 3], Matrix3<f64>)> {
    let svd = m.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
    let mut u_sorted = Matrix3::zeros();
    let mut v_sorted = Matrix3::zeros();
    for (k, &i) in order.iter().enumerate() {
        u_sorted.set_column(k, &u.column(i));
        v_sorted.set_column(k, &v_t.row(i).transpose());
    }
    if u_sorted.determinant() < 0.0 {
        u_sorted = -u_sorted;
    }
    if v_sorted.determinant() < 0.0 {
        v_sorted = -v_sorted;
    }
    Some((u_sorted, order.map(|i| svd.singular_values[i]), v_sorted))
}

/// Minimizes the sum of squared Sampson residuals of x2^T M x1 = 0 over M = U R(a) D (V R(b))^T
/// with D = diag(1, 1, 0) (essential) or diag(1, s, 0) (fundamental), starting from `m0`.
fn levenberg_marquardt(
    m0: &Matrix3<f64>,
    x1: &[[f64; 2]],
    x2: &[[f64; 2]],
    geometry: Geometry,
) -> Option<Matrix3<f64>> {
    let (u0, sv, v0) = rotations_svd(m0)?;
    if !(sv[0] > 0.0) {
        return None;
    }
    let s0 = sv[1] / sv[0];
    let n_params = match geometry {
        Geometry::Essential => 6,
        Geometry::Fundamental => 7,
    };
    let model = |p: &[f64]| -> Matrix3<f64> {
        let u = u0 * Rotation3::new(Vector3::new(p[0], p[1], p[2])).into_inner();
        let v = v0 * Rotation3::new(Vector3::new(p[3], p[4], p[5])).into_inner();
        let s = match geometry {
            Geometry::Essential => 1.0,
            Geometry::Fundamental => s0 * p[6].exp(),
        };
        u * Matrix3::from_diagonal(&Vector3::new(1.0, s, 0.0)) * v.transpose()
    };
    let residuals = |p: &[f64]| -> nalgebra::DVector<f64> {
        let m = model(p);
        nalgebra::DVector::from_iterator(
            x1.len(),
            x1.iter().zip(x2).map(|(a, b)| sampson(&m, a, b)),
        )
    };
    let mut p = vec![0.0; n_params];
    let mut r = residuals(&p);
    let mut cost = r.norm_squared();
    let mut lambda = 1e-3;
    let h = 1e-7;
    for _ in 0..LM_ITERATIONS {
        let mut jac = nalgebra::DMatrix::<f64>::zeros(r.len(), n_params);
        for k in 0..n_params {
            let mut plus = p.clone();
            plus[k] += h;
            let mut minus = p.clone();
            minus[k] -= h;
            jac.set_column(k, &((residuals(&plus) - residuals(&minus)) / (2.0 * h)));
        }
        let jtj = jac.transpose() * &jac;
        let jtr = jac.transpose() * &r;
        let mut improved = false;
        for _ in 0..12 {
            let mut damped = jtj.clone();
            for k in 0..n_params {
                damped[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
            }
            let Some(chol) = damped.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let delta = chol.solve(&(-&jtr));
            let candidate: Vec<f64> = p.iter().zip(delta.iter()).map(|(a, d)| a + d).collect();
            let r_c = residuals(&candidate);
            let c = r_c.norm_squared();
            if c.is_finite() && c < cost {
                let decrease = (cost - c) / cost.max(f64::MIN_POSITIVE);
                (p, r, cost) = (candidate, r_c, c);
                lambda = (lambda * 0.1).max(1e-12);
                improved = decrease > 1e-12;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    let m = model(&p);
    m.iter().all(|v| v.is_finite()).then_some(m)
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

// ---------------------------------------------------------------------------------------------
// Absolute pose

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

/// The camera pose (camera-to-world) from 2D-3D correspondences with cv::solvePnPRansac
/// (EPnP on minimal samples, then Levenberg-Marquardt on the inliers: SOLVEPNP_ITERATIVE), with
/// the camera's distortion, and the indices of the inliers. None with fewer than `min_inliers`
/// inliers (or fewer than 6 correspondences), or when OpenCV finds no pose.
pub fn pnp_ransac(
    world: &[[f64; 3]],
    pixels: &[[f64; 2]],
    camera: &Camera,
    config: &PnpConfig,
) -> Result<Option<(Pose, Vec<usize>)>> {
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
    let mut rvec = Mat::default();
    let mut tvec = Mat::default();
    let mut inliers = Vector::<i32>::new();
    let found = calib3d::solve_pnp_ransac(
        &object,
        &image,
        &camera_matrix(camera)?,
        &distortion(camera)?,
        &mut rvec,
        &mut tvec,
        false,
        config.iterations,
        config.reprojection_px,
        config.confidence,
        &mut inliers,
        calib3d::SOLVEPNP_ITERATIVE,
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

// ---------------------------------------------------------------------------------------------
// Triangulation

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

// ---------------------------------------------------------------------------------------------
// Threads

/// Sets the number of threads OpenCV's own parallel loops use (the pipeline parallelizes
/// across images with rayon and sets 1). 0 disables OpenCV's threading as well; negative
/// restores the default.
pub fn set_opencv_threads(n: i32) -> Result<()> {
    core::set_num_threads(n).context("cv::setNumThreads")?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Conversions

fn to_i32(v: usize, what: &str) -> Result<i32> {
    i32::try_from(v).with_context(|| format!("{what} = {v} does not fit in an i32"))
}

fn has_distortion(camera: &Camera) -> bool {
    camera.k1 != 0.0 || camera.k2 != 0.0 || camera.p1 != 0.0 || camera.p2 != 0.0
}

fn camera_matrix(camera: &Camera) -> Result<Mat> {
    Ok(Mat::from_slice_2d(&[
        [camera.fx, 0.0, camera.cx],
        [0.0, camera.fy, camera.cy],
        [0.0, 0.0, 1.0],
    ])?)
}

/// 1 x 4 (k1, k2, p1, p2).
fn distortion(camera: &Camera) -> Result<Mat> {
    Ok(Mat::from_slice_2d(&[[
        camera.k1, camera.k2, camera.p1, camera.p2,
    ]])?)
}

/// Pixels as OpenCV points, undistorted to the ideal pinhole image of the same K when the
/// camera has distortion.
fn undistorted(points: &[[f64; 2]], camera: &Camera) -> Result<Vector<Point2d>> {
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
fn projection_matrix(pose: &Pose, camera: &Camera) -> Result<Mat> {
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

fn mat_from_matrix3(m: &Matrix3<f64>) -> Result<Mat> {
    let rows: [[f64; 3]; 3] = std::array::from_fn(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]]);
    Ok(Mat::from_slice_2d(&rows)?)
}

/// The top 3 x 3 block of a one-channel Mat, converted to f64.
fn matrix3_from_mat(mat: &Mat) -> Result<Matrix3<f64>> {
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
fn vector3_from_mat(mat: &Mat) -> Result<Vector3<f64>> {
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
fn mask_to_flags(mask: &Mat, n: usize) -> Result<Vec<bool>> {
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
