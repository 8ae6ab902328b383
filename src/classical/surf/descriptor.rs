//! Steps 5 and 6 of SURF: the dominant orientation and the 64-dimensional descriptor.

use super::DESCRIPTOR_DIM;
use super::integral::Integral;

/// Orientation responses are sampled every `s / ORIENTATION_SUBSTEPS`.
const ORIENTATION_SUBSTEPS: i32 = 2;
/// The radius of the sampling circle (6s) and the half side of the Haar wavelet (2s), in
/// sampling steps.
const ORIENTATION_RADIUS: i32 = 6 * ORIENTATION_SUBSTEPS;
const ORIENTATION_HALF_HAAR: i32 = 2 * ORIENTATION_SUBSTEPS;

/// Grid offsets (i, j) (in sampling steps) inside the circle of radius 6s and their Gaussian
/// weights (sigma 2s). The paper samples at step s; at step s/2 the axis-aligned grid matters
/// less when the image rotates (orientation error at corresponding points under a 30 degree
/// rotation: median 3.0 -> 2.6 degrees, share within 5 degrees 67% -> 74%).
fn orientation_samples() -> &'static [(i32, i32, f64)] {
    static SAMPLES: std::sync::OnceLock<Vec<(i32, i32, f64)>> = std::sync::OnceLock::new();
    SAMPLES.get_or_init(|| {
        let n = ORIENTATION_RADIUS;
        let unit = 1.0 / ORIENTATION_SUBSTEPS as f64;
        let mut v = Vec::new();
        for j in -n..=n {
            for i in -n..=n {
                if i * i + j * j < n * n {
                    let r2 = ((i * i + j * j) as f64) * unit * unit;
                    v.push((i, j, (-r2 / (2.0 * 2.0 * 2.0)).exp()));
                }
            }
        }
        v
    })
}

/// Dominant orientation (radians, image frame) at (x, y) of scale s.
pub(super) fn orientation(ii: &Integral, x: f64, y: f64, s: f64) -> f64 {
    // Every corner and mid-edge point of the wavelets lies on the sampling grid, so the
    // integral image is read once per grid point (33 x 33) instead of 8 times per wavelet.
    const M: i32 = ORIENTATION_RADIUS + ORIENTATION_HALF_HAAR;
    const SIDE: usize = (2 * M + 1) as usize;
    let d = s / ORIENTATION_SUBSTEPS as f64;
    let (u0, v0) = (x + 0.5, y + 0.5);
    let (w, h) = (ii.width as f64, ii.height as f64);
    let mut table = [0.0f64; SIDE * SIDE];
    let columns: [_; SIDE] =
        std::array::from_fn(|c| ii.column((u0 + (c as i32 - M) as f64 * d).clamp(0.0, w)));
    for (r, row) in table.chunks_exact_mut(SIDE).enumerate() {
        let cell_row = ii.row((v0 + (r as i32 - M) as f64 * d).clamp(0.0, h));
        for (t, &column) in row.iter_mut().zip(&columns) {
            *t = ii.at_cell(column, cell_row);
        }
    }
    let at = |i: i32, j: i32| table[(j + M) as usize * SIDE + (i + M) as usize];
    let k = ORIENTATION_HALF_HAAR;
    // Responses summed into bins of 1 degree; the pi/3 window slides over them in steps of
    // one bin (a window's sum is a difference of two prefix sums), instead of sorting the
    // ~450 responses.
    const BINS: usize = 360;
    const WINDOW: usize = BINS / 6;
    let mut bins = [(0.0f64, 0.0f64); BINS];
    let mut any = false;
    let samples = orientation_samples();
    for &(i, j, wgt) in samples {
        // Wavelets whose square leaves the image count as zero (as in `Integral::haar`).
        let (ul, ur) = (u0 + (i - k) as f64 * d, u0 + (i + k) as f64 * d);
        let (vt, vb) = (v0 + (j - k) as f64 * d, v0 + (j + k) as f64 * d);
        if !(ul >= 0.0 && vt >= 0.0 && ur <= w && vb <= h) {
            continue;
        }
        let (f00, f10, f20) = (at(i - k, j - k), at(i, j - k), at(i + k, j - k));
        let (f01, f21) = (at(i - k, j), at(i + k, j));
        let (f02, f12, f22) = (at(i - k, j + k), at(i, j + k), at(i + k, j + k));
        let left = f12 - f10 - f02 + f00;
        let right = f22 - f20 - f12 + f10;
        let top = f21 - f20 - f01 + f00;
        let bottom = f22 - f21 - f02 + f01;
        let (dx, dy) = (right - left, bottom - top);
        if dx != 0.0 || dy != 0.0 {
            let (dx, dy) = (dx * wgt, dy * wgt);
            let t = (dy.atan2(dx) + std::f64::consts::PI) / std::f64::consts::TAU;
            let b = ((t * BINS as f64) as usize).min(BINS - 1);
            bins[b].0 += dx;
            bins[b].1 += dy;
            any = true;
        }
    }
    if !any {
        return 0.0;
    }
    let mut prefix = [(0.0f64, 0.0f64); 2 * BINS + 1];
    for idx in 0..2 * BINS {
        let (bx, by) = bins[idx % BINS];
        prefix[idx + 1] = (prefix[idx].0 + bx, prefix[idx].1 + by);
    }
    let (mut best, mut best_xy) = (-1.0f64, (0.0, 0.0));
    for start in 0..BINS {
        let end = start + WINDOW;
        let (wx, wy) = (
            prefix[end].0 - prefix[start].0,
            prefix[end].1 - prefix[start].1,
        );
        let norm = wx * wx + wy * wy;
        if norm > best {
            best = norm;
            best_xy = (wx, wy);
        }
    }
    best_xy.1.atan2(best_xy.0)
}

/// The Gaussian weights (sigma 3.3 samples) of the descriptor's 20 x 20 samples, row by row:
/// the same for every keypoint, so computed once.
fn descriptor_weights() -> &'static [f64; 400] {
    static WEIGHTS: std::sync::OnceLock<[f64; 400]> = std::sync::OnceLock::new();
    WEIGHTS.get_or_init(|| {
        let inv_two_sigma2 = 1.0 / (2.0 * 3.3 * 3.3);
        std::array::from_fn(|k| {
            let (u, v) = ((k % 20) as f64 - 9.5, (k / 20) as f64 - 9.5);
            (-(u * u + v * v) * inv_two_sigma2).exp()
        })
    })
}

/// 64-dimensional unit-length descriptor at (x, y), scale s, orientation theta (radians).
pub(super) fn descriptor(
    ii: &Integral,
    x: f64,
    y: f64,
    s: f64,
    theta: f64,
) -> [f32; DESCRIPTOR_DIM] {
    let (sin, cos) = theta.sin_cos();
    let mut d = [0.0f64; DESCRIPTOR_DIM];
    let weights = descriptor_weights();
    for j in 0..20 {
        let v = j as f64 - 9.5;
        for i in 0..20 {
            let u = i as f64 - 9.5;
            let w = weights[j * 20 + i];
            let px = x + s * (u * cos - v * sin);
            let py = y + s * (u * sin + v * cos);
            let (dx, dy) = ii.haar(px, py, s);
            let du = w * (dx * cos + dy * sin);
            let dv = w * (-dx * sin + dy * cos);
            let b = 4 * ((j / 5) * 4 + i / 5);
            d[b] += du;
            d[b + 1] += dv;
            d[b + 2] += du.abs();
            d[b + 3] += dv.abs();
        }
    }
    let norm = d.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut out = [0.0f32; DESCRIPTOR_DIM];
    if norm > 0.0 {
        for (o, v) in out.iter_mut().zip(d.iter()) {
            *o = (v / norm) as f32;
        }
    }
    out
}
