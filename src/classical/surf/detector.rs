//! Steps 2 and 3 of SURF, the Fast-Hessian detector, as the reference SURF computes it
//! (see the module doc of `surf` for where that departs from Bay et al. 2008).

use rayon::prelude::*;

use super::integral::Integral;
use super::{SurfConfig, SurfKeypoint};
use crate::classical::features::Keypoint;

/// Bay et al.'s 9 x 9 box filters (their Figure 1) as lobes `[x0, y0, x1, y1, weight]`:
/// the box `[x0, x1) x [y0, y1)` from the filter's top-left corner.
const DXX_9: [[i32; 5]; 3] = [[0, 2, 3, 7, 1], [3, 2, 6, 7, -2], [6, 2, 9, 7, 1]];
const DYY_9: [[i32; 5]; 3] = [[2, 0, 7, 3, 1], [2, 3, 7, 6, -2], [2, 6, 7, 9, 1]];
const DXY_9: [[i32; 5]; 4] = [
    [1, 1, 4, 4, 1],
    [5, 1, 8, 4, -1],
    [1, 5, 4, 8, -1],
    [5, 5, 8, 8, 1],
];

/// One lobe of a box filter of some size: its box and its weight divided by its own area.
#[derive(Clone, Copy)]
struct Lobe {
    x0: usize,
    y0: usize,
    x1: usize,
    y1: usize,
    weight: f64,
}

/// The 9 x 9 pattern scaled to side `size`: corners scaled by `size / 9` and rounded to
/// whole pixels (never a tie: `size * k / 9` is never an odd multiple of 1/2), and each
/// lobe's weight divided by the area of its scaled box, as the reference does. Bay et al.
/// divide the whole filter by `size^2` instead; the two differ by a factor between 4.5^2
/// and 5.4^2 on `Dxx * Dyy` and by 9^2 on `Dxy^2`, which moves the maxima.
fn scaled<const N: usize>(pattern: &[[i32; 5]; N], size: usize) -> [Lobe; N] {
    let at = |k: i32| ((size as f64 * k as f64) / 9.0).round() as usize;
    pattern.map(|[x0, y0, x1, y1, w]| {
        let (x0, y0, x1, y1) = (at(x0), at(y0), at(x1), at(y1));
        Lobe {
            x0,
            y0,
            x1,
            y1,
            weight: w as f64 / ((x1 - x0) * (y1 - y0)) as f64,
        }
    })
}

/// A lobe as the four integral offsets of its box's corners from the filter's top-left corner
/// (row stride `stride`), so that moving the filter moves one index.
#[derive(Clone, Copy)]
struct Corners {
    top_left: usize,
    top_right: usize,
    bottom_left: usize,
    bottom_right: usize,
    weight: f64,
}

fn corners<const N: usize>(lobes: &[Lobe; N], stride: usize) -> [Corners; N] {
    lobes.map(|l| Corners {
        top_left: l.y0 * stride + l.x0,
        top_right: l.y0 * stride + l.x1,
        bottom_left: l.y1 * stride + l.x0,
        bottom_right: l.y1 * stride + l.x1,
        weight: l.weight,
    })
}

/// The determinant and trace of the Hessian along one row of samples, from the responses of
/// the `[dxx, dyy, dxy]` filters whose top-left corners are integral indices `row + c * step`
/// (most of SURF's time). Compiled for the widest vectors the CPU has: the same operations in
/// the same order (no fused multiply-add), so the same values to the bit.
fn hessian_row(
    data: &[f64],
    filters: [&[Corners]; 3],
    row: usize,
    step: usize,
    out: (&mut [f32], &mut [f32]),
) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx512f") {
        // SAFETY: the CPU has the instructions the function is compiled for.
        return unsafe { hessian_row_avx512(data, filters, row, step, out) };
    }
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: as above.
        return unsafe { hessian_row_avx2(data, filters, row, step, out) };
    }
    hessian_row_portable(data, filters, row, step, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn hessian_row_avx512(
    data: &[f64],
    filters: [&[Corners]; 3],
    row: usize,
    step: usize,
    out: (&mut [f32], &mut [f32]),
) {
    hessian_row_portable(data, filters, row, step, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn hessian_row_avx2(
    data: &[f64],
    filters: [&[Corners]; 3],
    row: usize,
    step: usize,
    out: (&mut [f32], &mut [f32]),
) {
    hessian_row_portable(data, filters, row, step, out)
}

#[inline(always)]
fn hessian_row_portable(
    data: &[f64],
    [dxx, dyy, dxy]: [&[Corners]; 3],
    row: usize,
    step: usize,
    (det, trace): (&mut [f32], &mut [f32]),
) {
    let n = det.len();
    let (mut a, mut b, mut d) = (vec![0.0f64; n], vec![0.0f64; n], vec![0.0f64; n]);
    respond_row(data, dxx, row, step, &mut a);
    respond_row(data, dyy, row, step, &mut b);
    respond_row(data, dxy, row, step, &mut d);
    for c in 0..n {
        det[c] = (a[c] * b[c] - 0.81 * d[c] * d[c]) as f32;
        trace[c] = (a[c] + b[c]) as f32;
    }
}

/// The responses of `lobes` along one row of samples: `out[c]` for the filter whose top-left
/// corner is integral index `row + c * step`. Lobe by lobe over the whole row, so that the box
/// sums vectorize; each sample still adds its lobes' weighted box sums in order. The first
/// octave samples every pixel: its rows are contiguous.
#[inline(always)]
fn respond_row(data: &[f64], lobes: &[Corners], row: usize, step: usize, out: &mut [f64]) {
    if step == 1 {
        respond_contiguous(data, lobes, row, out)
    } else {
        respond_strided(data, lobes, row, step, out)
    }
}

#[inline(always)]
fn respond_contiguous(data: &[f64], lobes: &[Corners], row: usize, out: &mut [f64]) {
    let n = out.len();
    let corner = |offset: usize| &data[row + offset..row + offset + n];
    for (k, l) in lobes.iter().enumerate() {
        let (br, tr) = (corner(l.bottom_right), corner(l.top_right));
        let (bl, tl) = (corner(l.bottom_left), corner(l.top_left));
        for c in 0..n {
            let lobe = l.weight * (br[c] - tr[c] - bl[c] + tl[c]);
            out[c] = if k == 0 { lobe } else { out[c] + lobe };
        }
    }
}

#[inline(always)]
fn respond_strided(data: &[f64], lobes: &[Corners], row: usize, step: usize, out: &mut [f64]) {
    let n = out.len();
    let corner = |offset: usize| &data[row + offset..row + offset + (n - 1) * step + 1];
    for (k, l) in lobes.iter().enumerate() {
        let (br, tr) = (corner(l.bottom_right), corner(l.top_right));
        let (bl, tl) = (corner(l.bottom_left), corner(l.top_left));
        let boxes = br
            .iter()
            .step_by(step)
            .zip(tr.iter().step_by(step))
            .zip(bl.iter().step_by(step).zip(tl.iter().step_by(step)));
        for (o, ((br, tr), (bl, tl))) in out.iter_mut().zip(boxes) {
            let lobe = l.weight * (br - tr - bl + tl);
            *o = if k == 0 { lobe } else { *o + lobe };
        }
    }
}

/// The determinant of the Hessian (and the trace, for the sign of the Laplacian) of one
/// filter size on the sampling grid of its octave.
struct Layer {
    size: usize,
    /// Grid cell (r, c) holds the filter whose top-left corner is the pixel
    /// `((r - margin) * step, (c - margin) * step)`, so that its centre lies near
    /// `(r * step, c * step)` whatever the size. Cells where the filter leaves the image hold 0.
    margin: usize,
    rows: usize,
    cols: usize,
    det: Vec<f32>,
    trace: Vec<f32>,
}

/// The filter side of layer `i` of octave `o`: the reference's `(9 + 6 i) 2^o` (9, 15, 21, 27,
/// 33; 18, 30, 42, 54, 66; ...), not Bay et al.'s `3 (2^(o+1) (i+1) + 1)`.
fn filter_size(octave: usize, layer: usize) -> usize {
    (9 + 6 * layer) << octave
}

fn compute_layer(ii: &Integral, size: usize, step: usize) -> Layer {
    let (rows, cols) = (ii.height / step, ii.width / step);
    let margin = (size / 2) / step;
    let mut det = vec![0.0f32; rows * cols];
    let mut trace = vec![0.0f32; rows * cols];
    if size <= ii.height && size <= ii.width {
        let (stride, data) = ii.raw();
        let (dxx, dyy, dxy) = (
            corners(&scaled(&DXX_9, size), stride),
            corners(&scaled(&DYY_9, size), stride),
            corners(&scaled(&DXY_9, size), stride),
        );
        let samples_r = 1 + (ii.height - size) / step;
        let samples_c = 1 + (ii.width - size) / step;
        det.par_chunks_mut(cols)
            .zip(trace.par_chunks_mut(cols))
            .skip(margin)
            .take(samples_r)
            .enumerate()
            .for_each(|(r, (det_row, trace_row))| {
                let filters = [dxx.as_slice(), dyy.as_slice(), dxy.as_slice()];
                let out = (
                    &mut det_row[margin..margin + samples_c],
                    &mut trace_row[margin..margin + samples_c],
                );
                hessian_row(data, filters, r * step * stride, step, out);
            });
    }
    Layer {
        size,
        margin,
        rows,
        cols,
        det,
        trace,
    }
}

/// Fast-Hessian: every octave whose largest filter fits, maxima in its inner layers,
/// strongest first, capped at `max_features`.
pub(super) fn detect(ii: &Integral, config: &SurfConfig) -> Vec<SurfKeypoint> {
    let mut out: Vec<SurfKeypoint> = Vec::new();
    let n_layers = config.octave_layers.max(1) + 2;
    for o in 0..config.octaves {
        let step = 1usize << o;
        if filter_size(o, n_layers - 1) > ii.width.min(ii.height) {
            break;
        }
        let layers: Vec<Layer> = (0..n_layers)
            .map(|i| compute_layer(ii, filter_size(o, i), step))
            .collect();
        for i in 1..n_layers - 1 {
            let found = find_maxima(&layers[i - 1..=i + 1], step, o, config.hessian_threshold);
            out.extend(found);
        }
    }
    out.sort_by(|a, b| {
        let (a, b) = (&a.keypoint, &b.keypoint);
        b.response
            .abs()
            .total_cmp(&a.response.abs())
            .then(a.y.total_cmp(&b.y))
            .then(a.x.total_cmp(&b.x))
            .then(a.size.total_cmp(&b.size))
    });
    if config.max_features > 0 {
        out.truncate(config.max_features);
    }
    out
}

/// Strict maxima of the middle of three layers over its 26 neighbours on the sampling grid
/// (the same grid cells in the layers below and above), above `threshold`, interpolated.
fn find_maxima(three: &[Layer], step: usize, octave: usize, threshold: f64) -> Vec<SurfKeypoint> {
    let (below, mid, above) = (&three[0], &three[1], &three[2]);
    let cols = mid.cols;
    // Cells whose 3 x 3 neighbourhood lies where the largest filter fits.
    let margin = (above.size / 2) / step + 1;
    if mid.rows <= 2 * margin || cols <= 2 * margin {
        return Vec::new();
    }
    let threshold = threshold as f32;
    (margin..mid.rows - margin)
        .into_par_iter()
        .flat_map_iter(|r| {
            let mut row_out = Vec::new();
            for c in margin..cols - margin {
                let centre = r * cols + c;
                let v = mid.det[centre];
                if v <= threshold {
                    continue;
                }
                let mut n = [0.0f64; 27];
                let mut is_max = true;
                for (li, layer) in [below, mid, above].iter().enumerate() {
                    for dr in 0..3 {
                        for dc in 0..3 {
                            let value = layer.det[(r + dr - 1) * cols + c + dc - 1];
                            let k = li * 9 + dr * 3 + dc;
                            if k != 13 && value >= v {
                                is_max = false;
                            }
                            n[k] = value as f64;
                        }
                    }
                }
                if is_max && let Some(k) = interpolate(&n, mid, below, r, c, step, octave) {
                    row_out.push(SurfKeypoint {
                        laplacian: if mid.trace[centre] > 0.0 { 1 } else { -1 },
                        ..k
                    });
                }
            }
            row_out
        })
        .collect()
}

/// The reference's interpolation: one Newton step of a 3D quadratic fitted to the 27 grid
/// samples `n` (index `layer * 9 + row * 3 + column`, the maximum at 13), kept when the
/// offset is at most one sample in x, y and scale. The position moves by the offset times
/// the sampling step; the size by the offset times the size step of the octave, rounded to
/// a whole pixel; the response stays the sample's.
fn interpolate(
    n: &[f64; 27],
    mid: &Layer,
    below: &Layer,
    r: usize,
    c: usize,
    step: usize,
    octave: usize,
) -> Option<SurfKeypoint> {
    let v = |dx: isize, dy: isize, ds: isize| n[((ds + 1) * 9 + (dy + 1) * 3 + dx + 1) as usize];
    let centre = v(0, 0, 0);
    let g = nalgebra::Vector3::new(
        (v(1, 0, 0) - v(-1, 0, 0)) / 2.0,
        (v(0, 1, 0) - v(0, -1, 0)) / 2.0,
        (v(0, 0, 1) - v(0, 0, -1)) / 2.0,
    );
    let dxx = v(1, 0, 0) + v(-1, 0, 0) - 2.0 * centre;
    let dyy = v(0, 1, 0) + v(0, -1, 0) - 2.0 * centre;
    let dss = v(0, 0, 1) + v(0, 0, -1) - 2.0 * centre;
    let dxy = (v(1, 1, 0) - v(-1, 1, 0) - v(1, -1, 0) + v(-1, -1, 0)) / 4.0;
    let dxs = (v(1, 0, 1) - v(-1, 0, 1) - v(1, 0, -1) + v(-1, 0, -1)) / 4.0;
    let dys = (v(0, 1, 1) - v(0, -1, 1) - v(0, 1, -1) + v(0, -1, -1)) / 4.0;
    let h = nalgebra::Matrix3::new(dxx, dxy, dxs, dxy, dyy, dys, dxs, dys, dss);
    let o = h.lu().solve(&-g)?;
    let inside = o.iter().all(|x| x.is_finite() && x.abs() <= 1.0);
    if !inside || o.iter().all(|&x| x == 0.0) {
        return None;
    }
    // The filter's centre in OpenCV pixel coordinates: its top-left pixel plus (size - 1) / 2.
    let corner = |cell: usize| (step * (cell - mid.margin)) as f64;
    let half = (mid.size as f64 - 1.0) / 2.0;
    let size_step = (mid.size - below.size) as f64;
    Some(SurfKeypoint {
        keypoint: Keypoint {
            x: (corner(c) + half + o[0] * step as f64) as f32,
            y: (corner(r) + half + o[1] * step as f64) as f32,
            size: (mid.size as f64 + o[2] * size_step).round() as f32,
            angle: -1.0,
            response: centre as f32,
            octave: octave as i32,
        },
        laplacian: 0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The rows as the dispatch computes them (the CPU's widest vectors, contiguous on the
    /// first octave) equal, to the bit, the strided loop on baseline x86-64 that every octave
    /// used before: on the integral of a random image, every filter size of two octaves.
    #[test]
    fn the_vector_hessian_rows_equal_the_strided_scalar_ones() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let image = image::GrayImage::from_fn(203, 157, |_, _| image::Luma([rng.r#gen::<u8>()]));
        let ii = Integral::new(&image);
        let (stride, data) = ii.raw();
        for (octave, layer) in [(0, 0), (0, 1), (0, 3), (1, 0), (1, 2)] {
            let (size, step) = (filter_size(octave, layer), 1 << octave);
            let (dxx, dyy, dxy) = (
                corners(&scaled(&DXX_9, size), stride),
                corners(&scaled(&DYY_9, size), stride),
                corners(&scaled(&DXY_9, size), stride),
            );
            let filters: [&[Corners]; 3] = [&dxx, &dyy, &dxy];
            let samples = 1 + (ii.width - size) / step;
            for r in [0, 7, (ii.height - size) / step] {
                let row = r * step * stride;
                let (mut det, mut trace) = (vec![0.0f32; samples], vec![0.0f32; samples]);
                hessian_row(data, filters, row, step, (&mut det, &mut trace));
                let strided = |lobes: &[Corners]| {
                    let mut out = vec![0.0f64; samples];
                    respond_strided(data, lobes, row, step, &mut out);
                    out
                };
                let (a, b, d) = (
                    strided(&filters[0]),
                    strided(&filters[1]),
                    strided(&filters[2]),
                );
                for c in 0..samples {
                    let want = (a[c] * b[c] - 0.81 * d[c] * d[c]) as f32;
                    assert_eq!(
                        det[c].to_bits(),
                        want.to_bits(),
                        "size {size}, row {r}, {c}"
                    );
                    assert_eq!(trace[c].to_bits(), ((a[c] + b[c]) as f32).to_bits());
                }
            }
        }
    }
}
