//! Levenberg-Marquardt refinement of two-view models, written here because OpenCV's RANSAC
//! returns the model of its best minimal sample (5 or 7 points, fitted to their noise, and
//! locally optimized on USAC's own error at most), and Table 3 counts inliers by one error.

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::geometry::Camera;
use serde::{Deserialize, Serialize};

/// The two-view model that RANSAC fits and the refinement polishes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Geometry {
    /// Uncalibrated: x2^T F x1 = 0 in pixels (cv::findFundamentalMat).
    Fundamental,
    /// Calibrated: cv::findEssentialMat with the camera matrix (5-point, RANSAC).
    Essential,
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
pub(super) fn refine(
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
