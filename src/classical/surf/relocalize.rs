//! The optional relocalization (`SurfConfig::relocalize`): keypoints moved to the peaks of
//! the Gaussian determinant of the Hessian, which is rotation covariant where the box
//! filters' is not.

use rayon::prelude::*;

use super::SurfKeypoint;

/// Moves every keypoint to the nearest peak of the determinant of the Hessian of the image
/// smoothed by a Gaussian of the keypoint's scale (see [`relocalize`]); a keypoint that
/// cannot be relocalized keeps its box-filter position.
pub(super) fn relocalize_all(image: &image::GrayImage, kps: &mut [SurfKeypoint]) {
    kps.par_iter_mut().for_each(|k| {
        let kp = &mut k.keypoint;
        if let Some((x, y)) = relocalize(image, kp.x as f64, kp.y as f64, kp.size as f64) {
            (kp.x, kp.y) = (x as f32, y as f32);
        }
    });
}

/// The local maximum of det(H) = Lxx Lyy - Lxy^2 nearest to (x, y), where the second
/// derivatives are central differences of the image smoothed by a Gaussian of sigma
/// `1.2 * size / 9` (the scale of the box filter that found the keypoint). The climb goes
/// pixel by pixel to the highest of the 8 neighbours, and a quadratic fit gives the sub-pixel
/// offset. None when the smoothing window leaves the image or the climb leaves a window of
/// `max(3, ceil(sigma) + 2)` pixels around the start.
///
/// Why: the box filters' determinant is not rotation covariant. Climbed at corresponding
/// filter sizes from exactly corresponding points of an image and its rotation by 30 degrees,
/// its two peaks lay a median 0.75 px apart at sizes below 20, 2.0 px at 20-30 and 3.7 px at
/// 30-45 (0.01 px under a rotation by 90 degrees; measured with Bay et al.'s normalization,
/// before the detector followed the reference). The Gaussian determinant is covariant.
fn relocalize(image: &image::GrayImage, x: f64, y: f64, size: f64) -> Option<(f64, f64)> {
    let sigma = 1.2 * size / 9.0;
    let radius = (3.0 * sigma).ceil() as isize;
    let window = (sigma.ceil() as isize + 2).max(3);
    let (cx, cy) = (x.round() as isize, y.round() as isize);
    // Smoothed values are needed one pixel beyond the window, for the differences.
    let reach = window + 1;
    let (w, h) = (image.width() as isize, image.height() as isize);
    if cx - reach - radius < 0 || cy - reach - radius < 0 {
        return None;
    }
    if cx + reach + radius >= w || cy + reach + radius >= h {
        return None;
    }
    let weights: Vec<f64> = (-radius..=radius)
        .map(|i| (-((i * i) as f64) / (2.0 * sigma * sigma)).exp())
        .collect();
    let total: f64 = weights.iter().sum();
    let weights: Vec<f64> = weights.iter().map(|g| g / total).collect();
    let dot = |values: &[f64]| -> f64 { values.iter().zip(&weights).map(|(v, g)| v * g).sum() };
    // Separable smoothing: rows first (only the columns the window needs, stored column by
    // column so that the second pass reads contiguous values), then columns.
    let inner = 2 * reach + 1;
    let rows = inner + 2 * radius;
    let taps = (2 * radius + 1) as usize;
    let raw = image.as_raw();
    let mut row = vec![0.0f64; (inner + 2 * radius) as usize];
    let mut by_column = vec![0.0f64; (rows * inner) as usize];
    for r in 0..rows {
        let start = ((cy - reach - radius + r) * w + cx - reach - radius) as usize;
        let n = row.len();
        for (v, &p) in row.iter_mut().zip(&raw[start..start + n]) {
            *v = p as f64;
        }
        for q in 0..inner as usize {
            by_column[q * rows as usize + r as usize] = dot(&row[q..q + taps]);
        }
    }
    let mut blurred = vec![0.0f64; (inner * inner) as usize];
    for qy in 0..inner as usize {
        for qx in 0..inner as usize {
            let column = &by_column[qx * rows as usize + qy..];
            blurred[qy * inner as usize + qx] = dot(&column[..taps]);
        }
    }
    // b(dx, dy): the smoothed image at offset (dx, dy) from (cx, cy), |dx|, |dy| <= reach.
    let b = |dx: isize, dy: isize| blurred[((dy + reach) * inner + dx + reach) as usize];
    let det = |dx: isize, dy: isize| {
        let lxx = b(dx + 1, dy) - 2.0 * b(dx, dy) + b(dx - 1, dy);
        let lyy = b(dx, dy + 1) - 2.0 * b(dx, dy) + b(dx, dy - 1);
        let lxy =
            (b(dx + 1, dy + 1) - b(dx - 1, dy + 1) - b(dx + 1, dy - 1) + b(dx - 1, dy - 1)) / 4.0;
        lxx * lyy - lxy * lxy
    };
    let side = 2 * window + 1;
    let dets: Vec<f64> = (0..side * side)
        .map(|i| det(i % side - window, i / side - window))
        .collect();
    let d = |dx: isize, dy: isize| dets[((dy + window) * side + dx + window) as usize];
    let (mut px, mut py) = (0isize, 0isize);
    loop {
        if px.abs() >= window || py.abs() >= window {
            return None;
        }
        let mut best = (px, py);
        for ny in py - 1..=py + 1 {
            for nx in px - 1..=px + 1 {
                if d(nx, ny) > d(best.0, best.1) {
                    best = (nx, ny);
                }
            }
        }
        if best == (px, py) {
            break;
        }
        (px, py) = best;
    }
    // Quadratic fit through the 3x3 values around the maximum; the offset stays inside its
    // pixel (a fit that points further is a flat or skewed peak, where the pixel is better).
    let c = d(px, py);
    let (gx, gy) = (
        (d(px + 1, py) - d(px - 1, py)) / 2.0,
        (d(px, py + 1) - d(px, py - 1)) / 2.0,
    );
    let hxx = d(px + 1, py) + d(px - 1, py) - 2.0 * c;
    let hyy = d(px, py + 1) + d(px, py - 1) - 2.0 * c;
    let hxy = (d(px + 1, py + 1) - d(px - 1, py + 1) - d(px + 1, py - 1) + d(px - 1, py - 1)) / 4.0;
    let hdet = hxx * hyy - hxy * hxy;
    let (ox, oy) = if hdet > 0.0 && hxx < 0.0 {
        (
            ((gy * hxy - gx * hyy) / hdet).clamp(-0.5, 0.5),
            ((gx * hxy - gy * hxx) / hdet).clamp(-0.5, 0.5),
        )
    } else {
        (0.0, 0.0)
    };
    Some(((cx + px) as f64 + ox, (cy + py) as f64 + oy))
}
