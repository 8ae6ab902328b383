//! SURF tests: agreement with the reference SURF's keypoints on photos, matching and
//! repeatability on a rendered atrium view under a known homography (rotation + scale +
//! brightness), U-SURF under translation and scale, descriptor norms, determinism, blank
//! images and sub-pixel accuracy on synthetic ones. Run with `cargo test --release --test
//! surf -- --nocapture` to see the figures; `cargo bench --bench surf_agreement` times it.

#[path = "common/surf_reference.rs"]
mod surf_reference;

use std::sync::OnceLock;

use image::GrayImage;
use locbench::classical::features::{Descriptors, Features};
use locbench::classical::surf::{
    SurfConfig, detect_and_describe, detect_and_describe_with_laplacian,
};
use locbench::geometry::Pose;
use locbench::render::{Mode, Renderer, default_camera};
use nalgebra::{Matrix3, Vector3};

/// A 640 x 480 capture-mode view of a facade of the atrium, in grey levels (rendered once).
fn atrium_view() -> &'static GrayImage {
    static VIEW: OnceLock<GrayImage> = OnceLock::new();
    VIEW.get_or_init(|| {
        let scene = locbench::scene::atrium::build(2018);
        let pose = Pose::look_at(
            Vector3::new(12.0, 10.0, 1.6),
            Vector3::new(20.0, 36.0, 5.0),
            Vector3::z(),
        );
        let r = Renderer::new(&scene, Mode::Capture).render(&default_camera(), &pose, &[], 1);
        let grey = image::DynamicImage::ImageRgb8(r.rgb).to_luma8();
        if let Ok(dir) = std::env::var("SURF_TEST_SAVE") {
            grey.save(format!("{dir}/surf_atrium.png")).unwrap();
        }
        grey
    })
}

fn apply(h: &Matrix3<f64>, x: f64, y: f64) -> (f64, f64) {
    let p = h * Vector3::new(x, y, 1.0);
    (p.x / p.z, p.y / p.z)
}

/// Similarity about the image centre: p' = c + scale * R(angle) (p - c) + t, as a homography
/// in OpenCV pixel coordinates.
fn similarity(w: u32, h: u32, angle_deg: f64, scale: f64, t: (f64, f64)) -> Matrix3<f64> {
    let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
    let (s, c) = angle_deg.to_radians().sin_cos();
    let to = Matrix3::new(1.0, 0.0, cx + t.0, 0.0, 1.0, cy + t.1, 0.0, 0.0, 1.0);
    let rs = Matrix3::new(
        scale * c,
        -scale * s,
        0.0,
        scale * s,
        scale * c,
        0.0,
        0.0,
        0.0,
        1.0,
    );
    let from = Matrix3::new(1.0, 0.0, -cx, 0.0, 1.0, -cy, 0.0, 0.0, 1.0);
    to * rs * from
}

/// dst(p) = gain * src(H^-1 p) + offset, bilinear, black outside the source.
fn warp(src: &GrayImage, h: &Matrix3<f64>, gain: f64, offset: f64) -> GrayImage {
    let inv = h.try_inverse().unwrap();
    let (w, ht) = src.dimensions();
    GrayImage::from_fn(w, ht, |x, y| {
        let (sx, sy) = apply(&inv, x as f64, y as f64);
        if sx < 0.0 || sy < 0.0 || sx > (w - 1) as f64 || sy > (ht - 1) as f64 {
            return image::Luma([0]);
        }
        let (x0, y0) = (sx.floor() as u32, sy.floor() as u32);
        let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(ht - 1));
        let (fx, fy) = (sx - x0 as f64, sy - y0 as f64);
        let p = |x: u32, y: u32| src.get_pixel(x, y).0[0] as f64;
        let top = p(x0, y0) * (1.0 - fx) + p(x1, y0) * fx;
        let bottom = p(x0, y1) * (1.0 - fx) + p(x1, y1) * fx;
        let v = gain * (top * (1.0 - fy) + bottom * fy) + offset;
        image::Luma([v.round().clamp(0.0, 255.0) as u8])
    })
}

fn rows(f: &Features) -> (usize, &[f32]) {
    match &f.descriptors {
        Descriptors::Float { dim, data } => (*dim, data),
        _ => panic!("SURF descriptors must be Float"),
    }
}

/// Brute-force L2 two-nearest-neighbour matching with Lowe's ratio test: (i in a, j in b).
fn ratio_matches(a: &Features, b: &Features, ratio: f32) -> Vec<(usize, usize)> {
    let (dim, da) = rows(a);
    let (_, db) = rows(b);
    let nb = b.keypoints.len();
    let mut out = Vec::new();
    for i in 0..a.keypoints.len() {
        let q = &da[i * dim..(i + 1) * dim];
        let (mut best, mut second, mut best_j) = (f32::INFINITY, f32::INFINITY, usize::MAX);
        for j in 0..nb {
            let r = &db[j * dim..(j + 1) * dim];
            let d: f32 = q.iter().zip(r).map(|(x, y)| (x - y) * (x - y)).sum();
            if d < best {
                second = best;
                best = d;
                best_j = j;
            } else if d < second {
                second = d;
            }
        }
        // Squared distances: compare with ratio^2.
        if best_j != usize::MAX && best < ratio * ratio * second {
            out.push((i, best_j));
        }
    }
    out
}

struct Figures {
    n1: usize,
    n2: usize,
    /// Image-1 keypoints whose mapped position lies inside image 2 (the common region).
    common: usize,
    /// Ratio-test matches of the image-1 keypoints of the common region.
    matches: usize,
    /// Fraction of those within the tolerance of the mapped position.
    precision: f64,
    /// The same over all ratio-test matches, including keypoints outside the common region
    /// (which cannot be matched correctly).
    matches_all: usize,
    precision_all: f64,
    repeatability: f64,
}

fn evaluate(a: &Features, b: &Features, h: &Matrix3<f64>, w: u32, ht: u32, tol: f64) -> Figures {
    let mapped: Vec<(f64, f64)> = a
        .keypoints
        .iter()
        .map(|k| apply(h, k.x as f64, k.y as f64))
        .collect();
    let inside =
        |&(x, y): &(f64, f64)| x >= 0.0 && y >= 0.0 && x <= (w - 1) as f64 && y <= (ht - 1) as f64;
    let near = |(x, y): (f64, f64), j: usize| {
        let kb = &b.keypoints[j];
        ((x - kb.x as f64).powi(2) + (y - kb.y as f64).powi(2)).sqrt() <= tol
    };
    let matches = ratio_matches(a, b, 0.8);
    let correct_all = matches.iter().filter(|&&(i, j)| near(mapped[i], j)).count();
    let common_matches: Vec<_> = matches
        .iter()
        .filter(|&&(i, _)| inside(&mapped[i]))
        .collect();
    let correct = common_matches
        .iter()
        .filter(|&&&(i, j)| near(mapped[i], j))
        .count();
    let common: Vec<usize> = (0..mapped.len()).filter(|&i| inside(&mapped[i])).collect();
    let repeated = common
        .iter()
        .filter(|&&i| (0..b.keypoints.len()).any(|j| near(mapped[i], j)))
        .count();
    Figures {
        n1: a.keypoints.len(),
        n2: b.keypoints.len(),
        common: common.len(),
        matches: common_matches.len(),
        precision: correct as f64 / common_matches.len().max(1) as f64,
        matches_all: matches.len(),
        precision_all: correct_all as f64 / matches.len().max(1) as f64,
        repeatability: repeated as f64 / common.len().max(1) as f64,
    }
}

fn print(label: &str, f: &Figures) {
    println!(
        "{label}: keypoints {} / {} ({} of image 1 in the common region); ratio-test matches in the \
         common region {}, within 2.5 px {:.1}% (all matches: {}, {:.1}%); repeatability {:.1}%",
        f.n1,
        f.n2,
        f.common,
        f.matches,
        100.0 * f.precision,
        f.matches_all,
        100.0 * f.precision_all,
        100.0 * f.repeatability
    );
}

/// Issue 17's targets, on the four photos of `tests/data/surf/` at the reference's threshold
/// 100 without a cap: at least 80% of the reference's keypoints have one of ours within
/// 1.5 px and 20% in size and the reverse, and the counts are within 10%. Measured: 100%
/// both ways, equal counts and equal responses on every photo (the detector computes what
/// the reference does); the bounds below are tighter than the targets so that a drift shows. Descriptors:
/// 84 to 88% of the pairs are mutual nearest neighbours, the median angle difference is 1.4
/// to 2.1 degrees (the orientation grid is finer than the reference's, see `surf`).
#[test]
fn agrees_with_the_reference_surf() {
    let config = SurfConfig {
        max_features: 0,
        ..SurfConfig::default()
    };
    assert_eq!(config.hessian_threshold, 100.0, "the CSVs were made at 100");
    for png in surf_reference::photos() {
        let reference = surf_reference::read_reference(&png.with_extension("csv"));
        let grey = image::open(&png).unwrap().to_luma8();
        let a = surf_reference::agreement(&reference, &detect_and_describe(&grey, &config));
        let name = png.file_stem().unwrap().to_string_lossy().to_string();
        println!(
            "{name}: reference {} keypoints, ours {}; matched {:.1}% / {:.1}%; angle median {:.1} deg; mutual NN {:.1}%",
            a.reference,
            a.ours,
            100.0 * a.forward,
            100.0 * a.backward,
            a.angle_median_deg,
            100.0 * a.mutual
        );
        let count_ratio = a.ours as f64 / a.reference as f64;
        assert!(
            (0.98..=1.02).contains(&count_ratio),
            "{name}: counts {} against {}",
            a.ours,
            a.reference
        );
        assert!(
            a.forward >= 0.95,
            "{name}: {:.3} of the reference's keypoints matched",
            a.forward
        );
        assert!(
            a.backward >= 0.95,
            "{name}: {:.3} of ours matched",
            a.backward
        );
        assert!(
            a.mutual >= 0.75,
            "{name}: mutual nearest descriptors {:.3}",
            a.mutual
        );
        assert!(
            a.angle_median_deg <= 3.0,
            "{name}: angle median {:.2}",
            a.angle_median_deg
        );
        // The responses, and so `hessian_threshold`, are in the reference's units.
        assert!(
            (a.response_ratio - 1.0).abs() < 0.01,
            "{name}: reference response / ours = {:.4}",
            a.response_ratio
        );
    }
}

/// Rotation by 30 degrees about the centre, scale 1.5, brightness 0.8 x + 20.
///
/// Precision is measured over the ratio-test matches of the image-1 keypoints that the
/// homography maps inside image 2 (the others cannot be matched correctly); the figure over
/// all matches is printed too. The bounds come from what the reference SURF itself reaches
/// on these pairs (OpenCV contrib 4.10's SURF at threshold 100, its 1000 strongest
/// keypoints, the same matching and figures; made once outside the project): 74.3% of the
/// matches within 2.5 px and 52.1% repeatability on this pair, 90.1% on the scale-only pair.
/// locbench measured 73.2% and 52.1% (91.4% on scale only). With `relocalize` on, 87.0% and
/// 64.2% (see `SurfConfig::relocalize`).
#[test]
fn homography_rotation_scale_brightness() {
    let img = atrium_view();
    let (w, h) = img.dimensions();
    let hom = similarity(w, h, 30.0, 1.5, (0.0, 0.0));
    let warped = warp(img, &hom, 0.8, 20.0);
    if let Ok(dir) = std::env::var("SURF_TEST_SAVE") {
        warped
            .save(format!("{dir}/surf_atrium_warped.png"))
            .unwrap();
    }
    let uncapped = SurfConfig {
        max_features: 0,
        ..SurfConfig::default()
    };
    let n_uncapped = detect_and_describe(img, &uncapped).keypoints.len();
    println!("atrium view 640x480: {n_uncapped} keypoints before the cap (default threshold)");
    let config = SurfConfig::default();
    let a = detect_and_describe(img, &config);
    let b = detect_and_describe(&warped, &config);
    let f = evaluate(&a, &b, &hom, w, h, 2.5);
    print("rotation 30 deg + scale 1.5 + brightness 0.8x+20", &f);
    let f5 = evaluate(&a, &b, &hom, w, h, 5.0);
    println!(
        "   with a 5 px tolerance: precision {:.1}%, repeatability {:.1}%",
        100.0 * f5.precision,
        100.0 * f5.repeatability
    );
    println!(
        "   repeatability (common-region keypoints re-detected within 2.5 px): {:.1}%",
        100.0 * f.repeatability
    );
    assert!(f.matches >= 100, "too few matches: {}", f.matches);
    assert!(f.precision >= 0.70, "match precision {:.3}", f.precision);
    assert!(
        f.repeatability >= 0.48,
        "repeatability {:.3}",
        f.repeatability
    );

    let rot0 = similarity(w, h, 0.0, 1.5, (0.0, 0.0));
    let warped0 = warp(img, &rot0, 0.8, 20.0);
    let f0 = evaluate(
        &a,
        &detect_and_describe(&warped0, &config),
        &rot0,
        w,
        h,
        2.5,
    );
    print("scale 1.5 + brightness, no rotation", &f0);
    assert!(f0.precision >= 0.85, "match precision {:.3}", f0.precision);
    let rot30 = similarity(w, h, 30.0, 1.0, (0.0, 0.0));
    let warped30 = warp(img, &rot30, 0.8, 20.0);
    print(
        "rotation 30 deg + brightness, no scale",
        &evaluate(
            &a,
            &detect_and_describe(&warped30, &config),
            &rot30,
            w,
            h,
            2.5,
        ),
    );
}

#[test]
fn upright_translation_scale() {
    let img = atrium_view();
    let (w, h) = img.dimensions();
    let hom = similarity(w, h, 0.0, 1.3, (17.0, -11.0));
    let warped = warp(img, &hom, 1.1, -5.0);
    let config = SurfConfig {
        upright: true,
        ..SurfConfig::default()
    };
    let a = detect_and_describe(img, &config);
    let b = detect_and_describe(&warped, &config);
    assert!(
        a.keypoints
            .iter()
            .chain(&b.keypoints)
            .all(|k| k.angle == -1.0)
    );
    let f = evaluate(&a, &b, &hom, w, h, 2.5);
    print("U-SURF, scale 1.3 + translation (17, -11)", &f);
    assert!(f.matches >= 100, "too few matches: {}", f.matches);
    assert!(f.precision >= 0.8, "match precision {:.3}", f.precision);
    assert!(
        f.repeatability > 0.4,
        "repeatability {:.3}",
        f.repeatability
    );

    let oriented = SurfConfig::default();
    let f = evaluate(
        &detect_and_describe(img, &oriented),
        &detect_and_describe(&warped, &oriented),
        &hom,
        w,
        h,
        2.5,
    );
    print("SURF (oriented), same warp", &f);
}

#[test]
fn descriptors_unit_length_ordered_and_deterministic() {
    let img = atrium_view();
    let config = SurfConfig::default();
    let a = detect_and_describe(img, &config);
    let (dim, data) = rows(&a);
    assert_eq!(dim, 64);
    assert_eq!(data.len(), 64 * a.keypoints.len());
    assert!(!a.keypoints.is_empty() && a.keypoints.len() <= config.max_features);
    for row in data.chunks(64) {
        let n: f32 = row.iter().map(|v| v * v).sum::<f32>().sqrt();
        assert!((n - 1.0).abs() < 1e-4, "descriptor norm {n}");
    }
    for k in &a.keypoints {
        assert!(k.angle >= 0.0 && k.angle < 360.0, "angle {}", k.angle);
        assert!(k.size >= 9.0 * 0.5 && k.response > 0.0);
        assert!(k.x >= 0.0 && k.y >= 0.0 && k.x <= 639.0 && k.y <= 479.0);
    }
    for p in a.keypoints.windows(2) {
        assert!(p[0].response.abs() >= p[1].response.abs());
    }
    // Same bytes on a repeat and on a single thread.
    let b = detect_and_describe(img, &config);
    assert_eq!(a, b);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let c = pool.install(|| detect_and_describe(img, &config));
    assert_eq!(a, c);
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&c).unwrap()
    );
}

#[test]
fn blank_image_has_no_keypoints() {
    for v in [0u8, 128, 255] {
        let img = GrayImage::from_pixel(320, 240, image::Luma([v]));
        let f = detect_and_describe(
            &img,
            &SurfConfig {
                hessian_threshold: 0.0,
                ..SurfConfig::default()
            },
        );
        assert!(f.keypoints.is_empty() && f.descriptors.is_empty());
    }
    // Degenerate sizes do not panic.
    for (w, h) in [(1, 1), (5, 300), (30, 30)] {
        let f = detect_and_describe(&GrayImage::new(w, h), &SurfConfig::default());
        assert!(f.keypoints.is_empty());
    }
}

/// A Gaussian blob of the given sigma and amplitude centred at (cx, cy) (OpenCV pixel
/// coordinates) on a uniform background, supersampled so that the pixel values are the
/// blob's mean over each pixel.
fn blob(
    w: u32,
    h: u32,
    cx: f64,
    cy: f64,
    sigma: f64,
    background: f64,
    amplitude: f64,
) -> GrayImage {
    GrayImage::from_fn(w, h, |x, y| {
        let mut sum = 0.0;
        for sy in 0..4 {
            for sx in 0..4 {
                let px = x as f64 - 0.375 + 0.25 * sx as f64;
                let py = y as f64 - 0.375 + 0.25 * sy as f64;
                sum += (-((px - cx).powi(2) + (py - cy).powi(2)) / (2.0 * sigma * sigma)).exp();
            }
        }
        image::Luma([(background + amplitude * sum / 16.0)
            .round()
            .clamp(0.0, 255.0) as u8])
    })
}

#[test]
fn blob_position_is_sub_pixel_accurate() {
    let config = SurfConfig::default();
    for &(cx, cy, sigma, amplitude) in &[
        (100.3, 87.6, 2.5, 150.0),
        (97.8, 101.45, 3.2, -90.0),
        (120.55, 90.2, 6.0, 160.0),
        (95.1, 104.7, 11.0, 120.0),
    ] {
        let img = blob(220, 200, cx, cy, sigma, 100.0, amplitude);
        let (kps, _) = detect_and_describe_with_laplacian(&img, &config);
        assert!(!kps.is_empty(), "no keypoint for blob sigma {sigma}");
        let best = &kps[0];
        let k = &best.keypoint;
        let err = ((k.x as f64 - cx).powi(2) + (k.y as f64 - cy).powi(2)).sqrt();
        let s = 1.2 * k.size as f64 / 9.0;
        println!(
            "blob sigma {sigma} at ({cx}, {cy}): keypoint ({:.3}, {:.3}), error {err:.3} px, size {:.2} (s = {s:.2}), octave {}, laplacian {}, {} keypoints",
            k.x,
            k.y,
            k.size,
            k.octave,
            best.laplacian,
            kps.len()
        );
        assert!(
            err < 0.5,
            "blob at ({cx}, {cy}) found at ({}, {})",
            k.x,
            k.y
        );
        assert_eq!(best.laplacian, if amplitude > 0.0 { -1 } else { 1 });
        // With the paper's s = 1.2 L / 9, the box filters select s of about 0.75 sigma for a
        // Gaussian blob (the exact determinant of the Hessian would peak at s = sigma).
        assert!(
            s > 0.6 * sigma && s < 1.1 * sigma,
            "scale {s} for sigma {sigma}"
        );
    }
}
