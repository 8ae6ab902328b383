//! SURF, "Speeded-Up Robust Features" (Bay, Ess, Tuytelaars, Van Gool, CVIU 2008), written
//! natively from the paper's description (Debian's OpenCV has no `xfeatures2d`).
//!
//! Pipeline:
//! 1. Integral image of the 8-bit input, in `f64` (every entry is an integer below 2^53, so
//!    box sums are exact).
//! 2. Fast-Hessian detector: box-filter approximations `Dxx`, `Dyy`, `Dxy` of the second
//!    derivatives of filter side `L = 3 * (2^(o+1) * (i+1) + 1)` for octave `o` and layer `i`
//!    (9, 15, 21, 27; then 15, 27, 39, 51; then 27, 51, 75, 99; ...), evaluated on a grid of
//!    step `2^o` pixels. Each response is normalized by the filter area `L^2` and computed
//!    with intensities scaled to [0, 1]; the detector response is
//!    `det(H) = Dxx * Dyy - (0.9 * Dxy)^2`. Layers shared by two octaves (octave `o` layer `i`
//!    is octave `o-1` layer `2i+1`) are computed once and subsampled.
//! 3. 3x3x3 non-maximum suppression in (x, y, layer) over the inner layers of every octave on
//!    its sampling grid, and the Hessian threshold. Each maximum is then refined by fitting a
//!    3D quadratic to the determinant at 3x3 neighbouring *pixels* (spacing 1 px, whatever the
//!    octave's sampling step) and the three filter sizes of its layer and the layers around
//!    it; while the fitted peak is more than half a pixel away, the centre moves towards it
//!    and the fit is repeated (points whose last fit is still more than a pixel away, or whose
//!    scale offset exceeds one layer, are dropped; keeping a last fit within one pixel keeps
//!    the 12-15% of maxima whose centre oscillates between two pixels). Refining at pixel
//!    rather than grid spacing is our choice: it localizes the keypoints of the coarser
//!    octaves better than a fit on the grid samples (on the rotation + scale test pair, match
//!    precision 65% -> 72%). The sign of the Laplacian (`Dxx + Dyy`) is kept
//!    ([`SurfKeypoint::laplacian`]).
//! 4. Relocalization (our addition, after the cap on the number of keypoints): each keypoint
//!    moves to the nearest peak of the determinant of the Hessian of the image smoothed by a
//!    Gaussian of its scale `s`, with second derivatives by central differences. The box
//!    filters' determinant is not rotation covariant: climbing it at corresponding filter
//!    sizes from exactly corresponding points of an image and its rotation by 30 degrees,
//!    the two peaks lie a median 0.75 px apart at sizes below 20, 2.0 px at 20-30 and 3.7 px
//!    at 30-45 (0.01 px under a rotation by 90 degrees, 0.4-0.6 px under a scale change
//!    alone). On the rotation + scale + brightness test pair this step raises the share of
//!    ratio-test matches within 2.5 px from 73% to 88% and the repeatability from 52% to 66%,
//!    at some cost (one-thread medians of five interleaved runs of the `timing` test on a loaded
//!    machine: 89 -> 126 ms per 640 x 480 image; U-SURF 59 -> 78 ms). Detection, scale and
//!    response stay Bay et al.'s.
//! 5. Orientation: Haar wavelet responses of side `4s` at the points of a grid of step `s/2`
//!    (the paper: `s`; the finer grid is less sensitive to rotation) inside a circle of radius
//!    `6s`, weighted by a Gaussian of sigma `2s`; the sums of the responses inside a sliding
//!    window of angle pi/3 (moved in steps of 1 degree over the responses summed in 1-degree
//!    bins) give candidate vectors and the longest one gives the orientation.
//! 6. Descriptor: a `20s` square window along the orientation, 4x4 subregions, each with
//!    5x5 samples (step `s`) of Haar responses of side `2s` expressed in the window's frame
//!    and Gaussian-weighted (sigma `3.3s`); each subregion gives
//!    `(sum dx, sum dy, sum |dx|, sum |dy|)`, and the 64 values are scaled to unit length.
//!    Layout: subregion (row r, column c) fills entries `4 * (4r + c) ..`, c running along
//!    the orientation (dx) and r across it (dy, 90 degrees clockwise on screen).
//!    U-SURF (`upright`) skips step 5 and uses orientation 0 (reported as angle -1).
//!
//! The sampling positions and Haar sizes of steps 5 and 6 are not rounded to whole pixels:
//! box sums at fractional coordinates are read from the integral image by bilinear
//! interpolation, which is the exact area integral of the image seen as piecewise constant
//! over its pixels. A Haar response whose box leaves the image counts as zero.
//!
//! Conventions of the output ([`Keypoint`]):
//! - `x`, `y`: OpenCV pixel coordinates (integer values are pixel centres).
//! - `size`: OpenCV's convention for SURF, the side `L` of the (interpolated) box filter, so
//!   that the scale is `s = 1.2 * size / 9` (the descriptor window is `20s = 2.667 * size`).
//! - `angle`: degrees in [0, 360), measured in the image frame (x right, y down, i.e.
//!   clockwise on screen), `atan2(sum dy, sum dx)` of the dominant Haar response; -1 upright.
//! - `response`: the interpolated normalized determinant of the Hessian (intensities in [0, 1]).
//! - `octave`: the octave index `o` (0 for filters 9..27).
//!
//! Output order: decreasing response, ties broken by y, then x, then size. The output is a
//! pure function of the image and the configuration (same bytes whatever the thread count).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::classical::features::{Descriptors, Features, Keypoint};

/// Length of a SURF descriptor.
pub const DESCRIPTOR_DIM: usize = 64;

/// SURF parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SurfConfig {
    /// Minimum normalized determinant of the Hessian, computed with intensities in [0, 1]
    /// and each box-filter response divided by the filter area. OpenCV's `hessianThreshold`
    /// (8-bit intensities, same area normalization) is this value times 255^2 = 65025, so
    /// OpenCV's usual 100 is 0.0015 here. The default, 0.0003 (OpenCV's ~20), gives about
    /// 1450 keypoints before the cap on a 640 x 480 rendered atrium view: the renders have
    /// less fine texture than photos, and `max_features` (by response, so unaffected by a
    /// global contrast change) does the final selection.
    pub hessian_threshold: f64,
    /// Number of octaves (default 4); octaves whose filters do not fit in the image are skipped.
    pub octaves: usize,
    /// Scale levels (filter sizes) per octave, default 4 (the paper's 9, 15, 21, 27); maxima
    /// are searched in the inner `layers - 2` levels. Values below 3 are treated as 3.
    pub layers: usize,
    /// U-SURF: no orientation assignment, every keypoint gets angle -1.
    pub upright: bool,
    /// Keep the strongest N keypoints by |response| (default 1000); 0 = no cap.
    pub max_features: usize,
    /// Step 4, the relocalization (default on). Left out of hashes when on, so that suites
    /// from before the switch keep theirs.
    #[serde(skip_serializing_if = "is_on")]
    pub relocalize: bool,
}

fn is_on(b: &bool) -> bool {
    *b
}

impl Default for SurfConfig {
    fn default() -> Self {
        SurfConfig {
            hessian_threshold: 0.0003,
            octaves: 4,
            layers: 4,
            upright: false,
            max_features: 1000,
            relocalize: true,
        }
    }
}

/// OpenCV contrib's SURF response (`KeyPoint::response`, and so its `hessianThreshold`) over
/// locbench's for the same keypoint: OpenCV works on 8-bit intensities (255^2) and divides
/// each filter lobe by its own area rather than the whole filter by `L^2`. The median ratio
/// over keypoints both find within 1.5 px and 20% in size (`cargo bench --bench
/// surf_agreement` prints it per image).
pub const OPENCV_RESPONSE_SCALE: f64 = 23.6 * 65025.0;

/// OpenCV's `hessianThreshold` in locbench's units (OpenCV's common 100 is about 6.5e-5).
pub fn from_opencv_threshold(opencv: f64) -> f64 {
    opencv / OPENCV_RESPONSE_SCALE
}

/// A SURF keypoint with the sign of the Laplacian, which [`Keypoint`] has no field for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfKeypoint {
    pub keypoint: Keypoint,
    /// Sign of `Dxx + Dyy` at the detection: -1 for a bright blob on a dark background,
    /// +1 for a dark blob on a bright one (OpenCV stores it in `class_id`). Matching can skip
    /// pairs of different signs.
    pub laplacian: i8,
}

/// Detects SURF keypoints and computes their 64-dimensional descriptors.
pub fn detect_and_describe(image: &image::GrayImage, config: &SurfConfig) -> Features {
    let (kps, descriptors) = detect_and_describe_with_laplacian(image, config);
    Features {
        keypoints: kps.into_iter().map(|k| k.keypoint).collect(),
        descriptors,
    }
}

/// [`detect_and_describe`], also returning the sign of the Laplacian of every keypoint.
pub fn detect_and_describe_with_laplacian(
    image: &image::GrayImage,
    config: &SurfConfig,
) -> (Vec<SurfKeypoint>, Descriptors) {
    let integral = Integral::new(image);
    let mut kps = detect_on(&integral, config);
    if config.relocalize {
        relocalize_all(image, &mut kps);
    }
    let data: Vec<f32> = kps
        .par_iter_mut()
        .flat_map_iter(|k| {
            let s = 1.2 * k.keypoint.size as f64 / 9.0;
            let (x, y) = (k.keypoint.x as f64, k.keypoint.y as f64);
            let theta = if config.upright {
                k.keypoint.angle = -1.0;
                0.0
            } else {
                let t = orientation(&integral, x, y, s);
                let mut deg = (t.to_degrees() as f32).rem_euclid(360.0);
                if deg >= 360.0 {
                    deg = 0.0;
                }
                k.keypoint.angle = deg;
                t
            };
            descriptor(&integral, x, y, s, theta)
        })
        .collect();
    (
        kps,
        Descriptors::Float {
            dim: DESCRIPTOR_DIM,
            data,
        },
    )
}

/// Detection only (Fast-Hessian, then relocalization), strongest first, capped at
/// `max_features`; the angle of every keypoint is -1 (no orientation computed).
pub fn detect(image: &image::GrayImage, config: &SurfConfig) -> Vec<SurfKeypoint> {
    let mut kps = detect_on(&Integral::new(image), config);
    if config.relocalize {
        relocalize_all(image, &mut kps);
    }
    kps
}

/// Moves every keypoint to the nearest peak of the determinant of the Hessian of the image
/// smoothed by a Gaussian of the keypoint's scale (see [`relocalize`]); a keypoint that
/// cannot be relocalized keeps its box-filter position.
fn relocalize_all(image: &image::GrayImage, kps: &mut [SurfKeypoint]) {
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
/// Why: the box filters' determinant is not rotation covariant, so its peaks move under an
/// in-plane rotation by up to several pixels for large keypoints (see the module doc); the
/// Gaussian determinant is.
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

/// Integral image: `at(x, y)` = sum of the pixels of columns < x and rows < y.
struct Integral {
    width: usize,
    height: usize,
    /// (width + 1) x (height + 1), row-major.
    data: Vec<f64>,
}

impl Integral {
    fn new(image: &image::GrayImage) -> Self {
        let (width, height) = (image.width() as usize, image.height() as usize);
        let stride = width + 1;
        let mut data = vec![0.0f64; stride * (height + 1)];
        let raw = image.as_raw();
        for y in 0..height {
            let mut row_sum = 0.0f64;
            for x in 0..width {
                row_sum += raw[y * width + x] as f64;
                data[(y + 1) * stride + x + 1] = data[y * stride + x + 1] + row_sum;
            }
        }
        Integral {
            width,
            height,
            data,
        }
    }

    /// Sum of pixels in columns [x0, x1) and rows [y0, y1) (whole-pixel bounds).
    #[inline(always)]
    fn rect(&self, x0: usize, y0: usize, x1: usize, y1: usize) -> f64 {
        let s = self.width + 1;
        let d = &self.data;
        d[y1 * s + x1] - d[y0 * s + x1] - d[y1 * s + x0] + d[y0 * s + x0]
    }

    /// The integral at fractional coordinates (u, v) in [0, width] x [0, height] (integral
    /// coordinates: pixel i spans [i, i+1)), by bilinear interpolation: exact for the image
    /// seen as piecewise constant.
    #[inline(always)]
    fn at(&self, u: f64, v: f64) -> f64 {
        let s = self.width + 1;
        let iu = (u.floor() as usize).min(self.width - 1);
        let iv = (v.floor() as usize).min(self.height - 1);
        let fu = u - iu as f64;
        let fv = v - iv as f64;
        let d = &self.data;
        let i = iv * s + iu;
        let top = d[i] + fu * (d[i + 1] - d[i]);
        let bottom = d[i + s] + fu * (d[i + s + 1] - d[i + s]);
        top + fv * (bottom - top)
    }

    /// Haar wavelet responses (dx: right half minus left half, dy: bottom minus top) of a
    /// square of side `2h` centred at OpenCV coordinates (x, y); (0, 0) when the square
    /// leaves the image. Not normalized (the callers' results are scale-free).
    #[inline(always)]
    fn haar(&self, x: f64, y: f64, h: f64) -> (f64, f64) {
        let (u, v) = (x + 0.5, y + 0.5);
        let (u0, u2, v0, v2) = (u - h, u + h, v - h, v + h);
        if !(u0 >= 0.0 && v0 >= 0.0 && u2 <= self.width as f64 && v2 <= self.height as f64) {
            return (0.0, 0.0);
        }
        let f00 = self.at(u0, v0);
        let f10 = self.at(u, v0);
        let f20 = self.at(u2, v0);
        let f01 = self.at(u0, v);
        let f21 = self.at(u2, v);
        let f02 = self.at(u0, v2);
        let f12 = self.at(u, v2);
        let f22 = self.at(u2, v2);
        let left = f12 - f10 - f02 + f00;
        let right = f22 - f20 - f12 + f10;
        let top = f21 - f20 - f01 + f00;
        let bottom = f22 - f21 - f02 + f01;
        (right - left, bottom - top)
    }
}

/// Determinant-of-Hessian responses of one filter size on one sampling grid.
struct Layer {
    /// Filter side L.
    size: usize,
    /// Grid step in pixels; sample (kx, ky) is pixel (kx * step, ky * step).
    step: usize,
    nx: usize,
    ny: usize,
    /// Range of samples where the filter fits in the image, inclusive; empty if lo > hi.
    kx: (usize, usize),
    ky: (usize, usize),
    /// nx * ny, row-major; 0 outside the valid range.
    det: Vec<f32>,
}

/// Inclusive range of grid indices k with k*step - margin >= 0 and k*step + margin <= n - 1.
fn valid_range(n: usize, step: usize, margin: usize) -> (usize, usize) {
    let lo = margin.div_ceil(step);
    if n < 2 * margin + 1 {
        return (1, 0);
    }
    (lo, (n - 1 - margin) / step)
}

/// Box-filter responses (unnormalized) Dxx, Dyy, Dxy of side L = 3l at pixel (x, y), which
/// must be at least (L-1)/2 from every border.
#[inline(always)]
fn hessian_raw(ii: &Integral, x: usize, y: usize, l: usize) -> (f64, f64, f64) {
    let half = (3 * l - 1) / 2; // (L - 1) / 2
    let w = l - 1; // half width of the outer lobes' short side: 2l - 1 = 2w + 1
    let m = (l - 1) / 2; // half of the middle lobe
    // Dyy: columns x-w..=x+w; all rows y-half..=y+half minus 3x the middle rows y-m..=y+m.
    let dyy = ii.rect(x - w, y - half, x + w + 1, y + half + 1)
        - 3.0 * ii.rect(x - w, y - m, x + w + 1, y + m + 1);
    let dxx = ii.rect(x - half, y - w, x + half + 1, y + w + 1)
        - 3.0 * ii.rect(x - m, y - w, x + m + 1, y + w + 1);
    // Dxy: four l x l lobes around a one-pixel cross.
    let tl = ii.rect(x - l, y - l, x, y);
    let tr = ii.rect(x + 1, y - l, x + l + 1, y);
    let bl = ii.rect(x - l, y + 1, x, y + l + 1);
    let br = ii.rect(x + 1, y + 1, x + l + 1, y + l + 1);
    (dxx, dyy, tl + br - tr - bl)
}

fn compute_layer(ii: &Integral, size: usize, step: usize) -> Layer {
    let nx = (ii.width - 1) / step + 1;
    let ny = (ii.height - 1) / step + 1;
    let margin = (size - 1) / 2;
    let kx = valid_range(ii.width, step, margin);
    let ky = valid_range(ii.height, step, margin);
    let mut det = vec![0.0f32; nx * ny];
    let l = size / 3;
    let norm = 1.0 / (255.0 * (size * size) as f64);
    if kx.0 <= kx.1 && ky.0 <= ky.1 {
        det.par_chunks_mut(nx)
            .enumerate()
            .skip(ky.0)
            .take(ky.1 + 1 - ky.0)
            .for_each(|(gy, row)| {
                let y = gy * step;
                for (gx, d) in row.iter_mut().enumerate().take(kx.1 + 1).skip(kx.0) {
                    let (dxx, dyy, dxy) = hessian_raw(ii, gx * step, y, l);
                    let (dxx, dyy, dxy) = (dxx * norm, dyy * norm, dxy * norm);
                    *d = (dxx * dyy - 0.81 * dxy * dxy) as f32;
                }
            });
    }
    Layer {
        size,
        step,
        nx,
        ny,
        kx,
        ky,
        det,
    }
}

/// Every second sample of `layer` (the same filter on a grid of twice the step).
fn subsample(layer: &Layer) -> Layer {
    let step = layer.step * 2;
    let nx = (layer.nx - 1) / 2 + 1;
    let ny = (layer.ny - 1) / 2 + 1;
    let mut det = vec![0.0f32; nx * ny];
    for gy in 0..ny {
        for gx in 0..nx {
            det[gy * nx + gx] = layer.det[2 * gy * layer.nx + 2 * gx];
        }
    }
    let kx = (layer.kx.0.div_ceil(2), layer.kx.1 / 2);
    let ky = (layer.ky.0.div_ceil(2), layer.ky.1 / 2);
    Layer {
        size: layer.size,
        step,
        nx,
        ny,
        kx,
        ky,
        det,
    }
}

fn filter_size(octave: usize, layer: usize) -> usize {
    3 * ((2usize << octave) * (layer + 1) + 1)
}

fn detect_on(ii: &Integral, config: &SurfConfig) -> Vec<SurfKeypoint> {
    let mut out: Vec<SurfKeypoint> = Vec::new();
    if ii.width == 0 || ii.height == 0 {
        return out;
    }
    let n_layers = config.layers.max(3);
    let threshold = config.hessian_threshold as f32;
    let mut previous: Vec<Layer> = Vec::new();
    for o in 0..config.octaves {
        let step = 1usize << o;
        let largest = filter_size(o, n_layers - 1);
        if largest > ii.width.min(ii.height) {
            break;
        }
        let layers: Vec<Layer> = (0..n_layers)
            .map(|i| {
                let size = filter_size(o, i);
                match previous.get(2 * i + 1) {
                    Some(p) if o > 0 => {
                        debug_assert_eq!(p.size, size);
                        subsample(p)
                    }
                    _ => compute_layer(ii, size, step),
                }
            })
            .collect();
        for i in 1..n_layers - 1 {
            find_maxima(ii, &layers, i, o, threshold, &mut out);
        }
        previous = layers;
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

/// Local maxima of layer `i` over its 26 neighbours, refined; appended to `out`.
fn find_maxima(
    ii: &Integral,
    layers: &[Layer],
    i: usize,
    octave: usize,
    threshold: f32,
    out: &mut Vec<SurfKeypoint>,
) {
    let (below, mid, above) = (&layers[i - 1], &layers[i], &layers[i + 1]);
    // The largest filter (above) must be valid at every neighbour.
    let (x_lo, x_hi) = (above.kx.0 + 1, above.kx.1.saturating_sub(1));
    let (y_lo, y_hi) = (above.ky.0 + 1, above.ky.1.saturating_sub(1));
    if x_lo > x_hi || y_lo > y_hi {
        return;
    }
    let nx = mid.nx;
    let found: Vec<SurfKeypoint> = (y_lo..=y_hi)
        .into_par_iter()
        .flat_map_iter(|gy| {
            let mut row_out = Vec::new();
            for gx in x_lo..=x_hi {
                let c = gy * nx + gx;
                let v = mid.det[c];
                if v <= threshold {
                    continue;
                }
                // Strict maximum over the 26 neighbours (the centre of `mid` excluded).
                let is_max = [below, mid, above].iter().enumerate().all(|(li, layer)| {
                    [c - nx, c, c + nx]
                        .iter()
                        .flat_map(|&r| [r - 1, r, r + 1])
                        .all(|j| (li == 1 && j == c) || layer.det[j] < v)
                });
                if is_max && let Some(k) = refine(ii, below, mid, above, gx, gy, octave) {
                    row_out.push(k);
                }
            }
            row_out
        })
        .collect();
    out.extend(found);
}

/// Fits a 3D quadratic to the 3x3x3 values `v(dx, dy, ds)` (each in -1..=1) and returns
/// the offset of its stationary point and the interpolated value there.
fn quadratic_peak(v: impl Fn(isize, isize, isize) -> f64) -> Option<([f64; 3], f64)> {
    let c = v(0, 0, 0);
    let g = nalgebra::Vector3::new(
        (v(1, 0, 0) - v(-1, 0, 0)) / 2.0,
        (v(0, 1, 0) - v(0, -1, 0)) / 2.0,
        (v(0, 0, 1) - v(0, 0, -1)) / 2.0,
    );
    let dxx = v(1, 0, 0) + v(-1, 0, 0) - 2.0 * c;
    let dyy = v(0, 1, 0) + v(0, -1, 0) - 2.0 * c;
    let dss = v(0, 0, 1) + v(0, 0, -1) - 2.0 * c;
    let dxy = (v(1, 1, 0) - v(-1, 1, 0) - v(1, -1, 0) + v(-1, -1, 0)) / 4.0;
    let dxs = (v(1, 0, 1) - v(-1, 0, 1) - v(1, 0, -1) + v(-1, 0, -1)) / 4.0;
    let dys = (v(0, 1, 1) - v(0, -1, 1) - v(0, 1, -1) + v(0, -1, -1)) / 4.0;
    let h = nalgebra::Matrix3::new(dxx, dxy, dxs, dxy, dyy, dys, dxs, dys, dss);
    let o = h.lu().solve(&-g)?;
    if !o.iter().all(|x| x.is_finite()) {
        return None;
    }
    Some(([o[0], o[1], o[2]], c + 0.5 * g.dot(&o)))
}

/// Normalized determinant of the Hessian at pixel (x, y) for filter side `size`, or None
/// where the filter leaves the image.
fn det_at(ii: &Integral, x: isize, y: isize, size: usize) -> Option<f64> {
    let m = ((size - 1) / 2) as isize;
    if x < m || y < m || x + m > ii.width as isize - 1 || y + m > ii.height as isize - 1 {
        return None;
    }
    let (dxx, dyy, dxy) = hessian_raw(ii, x as usize, y as usize, size / 3);
    let norm = 1.0 / (255.0 * (size * size) as f64);
    let (dxx, dyy, dxy) = (dxx * norm, dyy * norm, dxy * norm);
    Some(dxx * dyy - 0.81 * dxy * dxy)
}

/// Refines the grid maximum at sample (gx, gy) of `mid` (octave `octave`, layers `below`,
/// `mid`, `above`) by fitting a 3D quadratic to the determinant at 3x3 pixels (spacing 1 px,
/// whatever the octave's sampling step) and the three filter sizes of the layers. While the
/// fitted peak lies more than half a pixel away, the centre moves to the nearest pixel of the
/// peak (at most one sampling step per move) and the fit is repeated. Returns None when the
/// fit is degenerate, does not converge (after the last move the fitted peak must lie within
/// one pixel), leaves the image, or puts the peak more than one layer away in scale.
fn refine(
    ii: &Integral,
    below: &Layer,
    mid: &Layer,
    above: &Layer,
    gx: usize,
    gy: usize,
    octave: usize,
) -> Option<SurfKeypoint> {
    debug_assert_eq!(mid.size - below.size, above.size - mid.size);
    let step = mid.step as isize;
    let sizes = [below.size, mid.size, above.size];
    let (mut x, mut y) = ((gx * mid.step) as isize, (gy * mid.step) as isize);
    let mut vals = [0.0f64; 27];
    let index = |dx: isize, dy: isize, ds: isize| ((ds + 1) * 9 + (dy + 1) * 3 + dx + 1) as usize;
    let iterations = 4 + step;
    for it in 0..iterations {
        for (si, &size) in sizes.iter().enumerate() {
            for dy in -1..=1isize {
                for dx in -1..=1isize {
                    vals[index(dx, dy, si as isize - 1)] = det_at(ii, x + dx, y + dy, size)?;
                }
            }
        }
        let (o, response) = quadratic_peak(|dx, dy, ds| vals[index(dx, dy, ds)])?;
        if o[2].abs() > 1.0 {
            return None;
        }
        // A peak near the midpoint of two pixels makes the centre oscillate between them; the
        // last fit is kept when it stays within one pixel (dropping those points lost 12-15%
        // of the candidates and cost repeatability).
        let off = o[0].abs().max(o[1].abs());
        if off > 0.5 && !(it + 1 == iterations && off <= 1.0) {
            let mv = |v: f64| {
                if v.abs() > 0.5 {
                    (v.round() as isize).clamp(-step, step)
                } else {
                    0
                }
            };
            x += mv(o[0]);
            y += mv(o[1]);
            continue;
        }
        let size = mid.size as f64 + o[2] * (above.size - mid.size) as f64;
        let (lxx, lyy, _) = hessian_raw(ii, x as usize, y as usize, mid.size / 3);
        return Some(SurfKeypoint {
            keypoint: Keypoint {
                x: (x as f64 + o[0]) as f32,
                y: (y as f64 + o[1]) as f32,
                size: size as f32,
                angle: -1.0,
                response: response as f32,
                octave: octave as i32,
            },
            laplacian: if lxx + lyy < 0.0 { -1 } else { 1 },
        });
    }
    None
}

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
fn orientation(ii: &Integral, x: f64, y: f64, s: f64) -> f64 {
    // Every corner and mid-edge point of the wavelets lies on the sampling grid, so the
    // integral image is read once per grid point (33 x 33) instead of 8 times per wavelet.
    const M: i32 = ORIENTATION_RADIUS + ORIENTATION_HALF_HAAR;
    const SIDE: usize = (2 * M + 1) as usize;
    let d = s / ORIENTATION_SUBSTEPS as f64;
    let (u0, v0) = (x + 0.5, y + 0.5);
    let (w, h) = (ii.width as f64, ii.height as f64);
    let mut table = [0.0f64; SIDE * SIDE];
    for (r, row) in table.chunks_exact_mut(SIDE).enumerate() {
        let v = (v0 + (r as i32 - M) as f64 * d).clamp(0.0, h);
        for (c, t) in row.iter_mut().enumerate() {
            let u = (u0 + (c as i32 - M) as f64 * d).clamp(0.0, w);
            *t = ii.at(u, v);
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

/// 64-dimensional unit-length descriptor at (x, y), scale s, orientation theta (radians).
fn descriptor(ii: &Integral, x: f64, y: f64, s: f64, theta: f64) -> [f32; DESCRIPTOR_DIM] {
    let (sin, cos) = theta.sin_cos();
    let mut d = [0.0f64; DESCRIPTOR_DIM];
    let inv_two_sigma2 = 1.0 / (2.0 * 3.3 * 3.3);
    for j in 0..20 {
        let v = j as f64 - 9.5;
        for i in 0..20 {
            let u = i as f64 - 9.5;
            let w = (-(u * u + v * v) * inv_two_sigma2).exp();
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
