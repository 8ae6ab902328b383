//! SURF, "Speeded-Up Robust Features" (Bay, Ess, Tuytelaars, Van Gool, CVIU 2008), written
//! natively (Debian's OpenCV has no `xfeatures2d`). A benchmark's SURF row is read as "SURF",
//! and most published SURF results come from OpenCV contrib's `xfeatures2d::SURF` (MATLAB's
//! follows it), so where the paper leaves room or that implementation departs from it, this
//! one follows the reference, and `cargo bench --bench surf_agreement` measures how closely
//! against its keypoints on the photos of `tests/data/surf/`.
//!
//! Pipeline:
//! 1. Integral image of the 8-bit input ([`integral`]), in `f64`: every entry is an integer
//!    below 2^53, so box sums are exact.
//! 2. Fast-Hessian detector ([`detector`]): the box-filter approximations `Dxx`, `Dyy`, `Dxy`
//!    of the paper's Figure 1 at filter side `L`, evaluated on a grid of step `2^o` pixels
//!    in octave `o`, and `det(H) = Dxx * Dyy - (0.9 * Dxy)^2`. Two choices follow the
//!    reference rather than the paper:
//!    - the filter sides are `(9 + 6 i) 2^o` for layer `i` of octave `o` (9, 15, 21, 27, 33;
//!      18, 30, 42, 54, 66; ...), where the paper has `3 (2^(o+1) (i+1) + 1)` (9, 15, 21, 27;
//!      15, 27, 39, 51; ...) with layers shared between octaves;
//!    - every lobe of a filter is divided by its own area, on 8-bit intensities, where the
//!      paper divides the filter by `L^2`. This weighs `Dxy` against `Dxx * Dyy` differently
//!      (by 9^2 against 4.5^2 to 5.4^2), which moves the maxima, and it is what makes
//!      `hessian_threshold` mean what it means to an OpenCV or MATLAB user.
//! 3. Strict 3x3x3 maxima in (x, y, layer) over the inner layers of every octave on its
//!    sampling grid, above the Hessian threshold, then the reference's interpolation: one
//!    Newton step of a 3D quadratic fitted to the 27 grid samples, kept when the offset is
//!    at most one sample in x, y and scale; the size is rounded to a whole pixel and the
//!    response is the grid sample's. The sign of the Laplacian (`Dxx + Dyy`) is kept
//!    ([`SurfKeypoint::laplacian`]).
//! 4. Optional relocalization ([`relocalize`], `SurfConfig::relocalize`, off by default):
//!    each keypoint moves to the nearest peak of the determinant of the Hessian of the image
//!    smoothed by a Gaussian of its scale. The box filters' determinant is not rotation
//!    covariant, and this step makes matching under in-plane rotation more precise, at the
//!    cost of agreement with the reference (figures at `SurfConfig::relocalize`).
//! 5. Orientation ([`descriptor`]): Haar wavelet responses of side `4s` at the points of a
//!    grid of step `s/2` (the paper: `s`; the finer grid is less sensitive to rotation)
//!    inside a circle of radius `6s`, weighted by a Gaussian of sigma `2s`; the sums of the
//!    responses inside a sliding window of angle pi/3 (moved in steps of 1 degree over the
//!    responses summed in 1-degree bins) give candidate vectors and the longest one gives
//!    the orientation.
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
//! - `response`: the determinant of the Hessian at the grid maximum, in the reference's units.
//! - `octave`: the octave index `o` (0 for filters 9..33).
//!
//! Output order: decreasing response, ties broken by y, then x, then size. The output is a
//! pure function of the image and the configuration (same bytes whatever the thread count).

mod descriptor;
mod detector;
mod integral;
mod relocalize;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::classical::features::{Descriptors, Features, Keypoint};
use descriptor::{descriptor, orientation};
use integral::Integral;

/// Length of a SURF descriptor.
pub const DESCRIPTOR_DIM: usize = 64;

/// SURF parameters; the defaults are the reference's (`SURF::create()`), with a cap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SurfConfig {
    /// Minimum determinant of the Hessian, in the units of OpenCV's and MATLAB's SURF
    /// (`hessianThreshold`, `MetricThreshold`): 8-bit intensities, each filter lobe divided by
    /// its own area. Default 100, OpenCV's default; MATLAB's is 1000.
    pub hessian_threshold: f64,
    /// Number of octaves (default 4); octaves whose largest filter does not fit are skipped.
    pub octaves: usize,
    /// Layers per octave in which maxima are searched (OpenCV's `nOctaveLayers`, default 3);
    /// each octave evaluates `octave_layers + 2` filter sizes.
    pub octave_layers: usize,
    /// U-SURF: no orientation assignment, every keypoint gets angle -1.
    pub upright: bool,
    /// Keep the strongest N keypoints by |response| (default 1000); 0 = no cap. The reference
    /// has no cap; suites keep one so that the matching cost per image is bounded.
    pub max_features: usize,
    /// Step 4, the relocalization (default off). Measured with it on: on the rendered pair of
    /// `tests/surf.rs` under rotation 30 degrees + scale 1.5, 87.0% of the ratio-test matches
    /// within 2.5 px and 64.2% repeatability (off: 73.2% and 52.1%; the reference SURF: 74.3%
    /// and 52.1%); but only 30 to 38% of the reference's keypoints on the photos of
    /// `tests/data/surf/` keep a keypoint within 1.5 px (off: 100%).
    pub relocalize: bool,
}

impl Default for SurfConfig {
    fn default() -> Self {
        SurfConfig {
            hessian_threshold: 100.0,
            octaves: 4,
            octave_layers: 3,
            upright: false,
            max_features: 1000,
            relocalize: false,
        }
    }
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
    let mut kps = detect_on(image, &integral, config);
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

/// Detection only (Fast-Hessian, then the relocalization if on), strongest first, capped at
/// `max_features`; the angle of every keypoint is -1 (no orientation computed).
pub fn detect(image: &image::GrayImage, config: &SurfConfig) -> Vec<SurfKeypoint> {
    detect_on(image, &Integral::new(image), config)
}

fn detect_on(image: &image::GrayImage, ii: &Integral, config: &SurfConfig) -> Vec<SurfKeypoint> {
    let mut kps = detector::detect(ii, config);
    if config.relocalize {
        relocalize::relocalize_all(image, &mut kps);
    }
    kps
}
