//! The OpenCV wrappers against synthetic truth: two-view geometry, relative and absolute pose,
//! triangulation, ORB / SIFT on a rendered image, and determinism.

use std::time::Instant;

use locbench::classical::cv::{
    self, Geometry, OrbConfig, PnpConfig, RansacConfig, SiftConfig, match_ratio, pnp_ransac,
    recover_pose, triangulate, two_view,
};
use locbench::classical::features::{Descriptors, Features, Keypoint};
use locbench::geometry::Camera;
use locbench::geometry::{Pose, position_error, rotation_error_deg};
use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

fn camera() -> Camera {
    Camera::pinhole(640, 480, 550.0)
}

fn poses() -> (Pose, Pose) {
    let pose1 = Pose::look_at(
        Vector3::new(0.0, 0.0, 1.5),
        Vector3::new(0.0, 10.0, 1.5),
        Vector3::z(),
    );
    let pose2 = Pose::look_at(
        Vector3::new(1.2, 0.6, 1.8),
        Vector3::new(-0.5, 10.0, 1.2),
        Vector3::z(),
    );
    (pose1, pose2)
}

struct Scene {
    world: Vec<[f64; 3]>,
    p1: Vec<[f64; 2]>,
    p2: Vec<[f64; 2]>,
    /// Whether correspondence i is a true one (false: p2 replaced by a random pixel).
    truth: Vec<bool>,
}

fn in_image(camera: &Camera, (u, v): (f64, f64)) -> bool {
    u >= 0.0 && v >= 0.0 && u <= camera.width as f64 - 1.0 && v <= camera.height as f64 - 1.0
}

/// `n` points seen by both cameras, pixels with Gaussian noise `sigma`, a fraction `outliers`
/// of the second image's pixels replaced by random ones.
fn scene(n: usize, sigma: f64, outliers: f64, seed: u64) -> Scene {
    let camera = camera();
    let (pose1, pose2) = poses();
    let mut rng = StdRng::seed_from_u64(seed);
    let noise = Normal::new(0.0, sigma.max(1e-300)).unwrap();
    let mut s = Scene {
        world: Vec::new(),
        p1: Vec::new(),
        p2: Vec::new(),
        truth: Vec::new(),
    };
    while s.world.len() < n {
        let x = Vector3::new(
            rng.gen_range(-5.0..5.0),
            rng.gen_range(5.0..15.0),
            rng.gen_range(-1.5..4.5),
        );
        let (Some(a), Some(b)) = (
            camera.project(&pose1.world_to_camera(&x)),
            camera.project(&pose2.world_to_camera(&x)),
        ) else {
            continue;
        };
        if !in_image(&camera, a) || !in_image(&camera, b) {
            continue;
        }
        let jitter = |(u, v): (f64, f64), rng: &mut StdRng| {
            if sigma > 0.0 {
                [u + noise.sample(rng), v + noise.sample(rng)]
            } else {
                [u, v]
            }
        };
        let pa = jitter(a, &mut rng);
        let mut pb = jitter(b, &mut rng);
        let outlier = rng.gen_bool(outliers);
        if outlier {
            pb = [rng.gen_range(0.0..639.0), rng.gen_range(0.0..479.0)];
        }
        s.world.push(x.into());
        s.p1.push(pa);
        s.p2.push(pb);
        s.truth.push(!outlier);
    }
    s
}

/// Fraction of true inliers flagged, fraction of outliers flagged.
fn rates(flags: &[bool], truth: &[bool]) -> (f64, f64) {
    let n_in = truth.iter().filter(|&&t| t).count() as f64;
    let n_out = truth.iter().filter(|&&t| !t).count() as f64;
    let hit = flags.iter().zip(truth).filter(|(f, t)| **f && **t).count() as f64;
    let false_hit = flags.iter().zip(truth).filter(|(f, t)| **f && !**t).count() as f64;
    (hit / n_in, false_hit / n_out)
}

/// x2 = R x1 + t (camera 1 frame to camera 2 frame), t unit.
fn true_relative(pose1: &Pose, pose2: &Pose) -> (Matrix3<f64>, Vector3<f64>) {
    let r1 = pose1.rotation_matrix();
    let r2 = pose2.rotation_matrix();
    (
        r2.transpose() * r1,
        (r2.transpose() * (pose1.position - pose2.position)).normalize(),
    )
}

fn angle_deg(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b)).to_degrees()
}

#[test]
fn essential_and_fundamental_with_outliers() {
    for seed in [7, 1, 2, 17, 18] {
        println!("seed {seed}:");
        essential_and_fundamental(seed);
    }
}

fn essential_and_fundamental(seed: u64) {
    let camera = camera();
    let (pose1, pose2) = poses();
    let s = scene(400, 0.3, 0.3, seed);
    let config = RansacConfig::default();

    let e = two_view(&s.p1, &s.p2, Geometry::Essential, &camera, &config)
        .unwrap()
        .expect("an essential matrix");
    let (inl, out) = rates(&e.inliers, &s.truth);
    println!(
        "essential: {:.1}% of inliers flagged, {:.1}% of outliers",
        100.0 * inl,
        100.0 * out
    );
    assert!(inl >= 0.95, "essential flags {inl} of the inliers");
    assert!(out < 0.05, "essential flags {out} of the outliers");

    let (r, t, good) = recover_pose(&e.matrix, &s.p1, &s.p2, &e.inliers, &camera)
        .unwrap()
        .expect("a relative pose");
    let (r_true, t_true) = true_relative(&pose1, &pose2);
    let r_err = Rotation3::from_matrix(&(r_true.transpose() * r.matrix()))
        .angle()
        .to_degrees();
    let t_err = angle_deg(&t, &t_true);
    let flagged = e.inliers.iter().filter(|&&f| f).count();
    println!(
        "recover_pose: rotation error {r_err:.4} deg, translation direction error {t_err:.3} deg, {good} of {flagged} in front"
    );
    assert!(r_err < 0.5, "rotation error {r_err} deg");
    assert!(t_err < 2.0, "translation direction error {t_err} deg");
    assert!(
        good as f64 >= 0.9 * flagged as f64 && good <= flagged,
        "{good} of {flagged}"
    );
    assert!((t.norm() - 1.0).abs() < 1e-9);

    let f = two_view(&s.p1, &s.p2, Geometry::Fundamental, &camera, &config)
        .unwrap()
        .expect("a fundamental matrix");
    let (f_inl, f_out) = rates(&f.inliers, &s.truth);
    let agree = f
        .inliers
        .iter()
        .zip(&e.inliers)
        .filter(|(a, b)| a == b)
        .count() as f64
        / s.truth.len() as f64;
    println!(
        "fundamental: {:.1}% of inliers flagged, {:.1}% of outliers, {:.1}% agreement with essential",
        100.0 * f_inl,
        100.0 * f_out,
        100.0 * agree
    );
    assert!(f_inl >= 0.90, "fundamental flags {f_inl} of the inliers");
    assert!(f_out < 0.05, "fundamental flags {f_out} of the outliers");
    assert!(agree > 0.9, "agreement {agree}");
    // x2^T F x1 ~ 0: as a distance to the epipolar line in image 2, in pixels.
    let mut distances = Vec::new();
    for i in (0..s.p1.len()).filter(|&i| f.inliers[i]) {
        let x1 = Vector3::new(s.p1[i][0], s.p1[i][1], 1.0);
        let x2 = Vector3::new(s.p2[i][0], s.p2[i][1], 1.0);
        let line = f.matrix * x1;
        distances.push((x2.dot(&line)).abs() / (line.x * line.x + line.y * line.y).sqrt());
    }
    let mean = distances.iter().sum::<f64>() / distances.len() as f64;
    let max = distances.iter().cloned().fold(0.0, f64::max);
    println!("fundamental: epipolar distance of inliers mean {mean:.3} px, max {max:.3} px");
    assert!(mean < 0.6 && max < 3.0, "mean {mean}, max {max}");
    // The essential matrix agrees with the fundamental one: F ~ K^-T E K^-1 up to scale.
    let k = Matrix3::new(
        camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0,
    );
    let k_inv = k.try_inverse().unwrap();
    let f_from_e = k_inv.transpose() * e.matrix * k_inv;
    let (a, b) = (f_from_e.normalize(), f.matrix.normalize());
    let close = (a - b).norm().min((a + b).norm());
    println!("|F/|F| - K^-T E K^-1 / |.|| = {close:.4}");
    assert!(close < 0.02, "{close}");
}

#[test]
fn too_few_points_give_none() {
    let camera = camera();
    let s = scene(7, 0.0, 0.0, 3);
    let config = RansacConfig::default();
    assert!(
        two_view(&s.p1, &s.p2, Geometry::Fundamental, &camera, &config)
            .unwrap()
            .is_none()
    );
    assert!(
        two_view(
            &s.p1[..4],
            &s.p2[..4],
            Geometry::Essential,
            &camera,
            &config
        )
        .unwrap()
        .is_none()
    );
    assert!(
        two_view(&s.p1, &s.p2, Geometry::Essential, &camera, &config)
            .unwrap()
            .is_some()
    );
    let flags = vec![true; 4];
    let e = Matrix3::identity();
    assert!(
        recover_pose(&e, &s.p1[..4], &s.p2[..4], &flags, &camera)
            .unwrap()
            .is_none()
    );
}

#[test]
fn pnp_recovers_the_pose_with_outliers() {
    let camera = camera();
    let (pose1, _) = poses();
    let mut s = scene(400, 0.3, 0.0, 11);
    // 30% gross outliers: pixels of camera 1 replaced by random ones.
    let mut rng = StdRng::seed_from_u64(12);
    for i in 0..s.p1.len() {
        if rng.gen_bool(0.3) {
            s.p1[i] = [rng.gen_range(0.0..639.0), rng.gen_range(0.0..479.0)];
            s.truth[i] = false;
        }
    }
    let config = PnpConfig::default();
    let (pose, inliers) = pnp_ransac(&s.world, &s.p1, &camera, &config)
        .unwrap()
        .expect("a pose");
    let p_err = position_error(&pose1, &pose);
    let r_err = rotation_error_deg(&pose1, &pose);
    let mut flags = vec![false; s.truth.len()];
    for &i in &inliers {
        flags[i] = true;
    }
    let (inl, out) = rates(&flags, &s.truth);
    println!(
        "pnp: position error {:.2} mm, rotation error {r_err:.4} deg, {} inliers: {:.1}% of true inliers, {:.1}% of outliers",
        1000.0 * p_err,
        inliers.len(),
        100.0 * inl,
        100.0 * out
    );
    assert!(p_err < 0.01, "position error {p_err} m");
    assert!(r_err < 0.1, "rotation error {r_err} deg");
    assert!(inl > 0.95, "{inl}");
    assert!(out < 0.05, "{out}");
    assert!(inliers.windows(2).all(|w| w[0] < w[1]));

    let few = PnpConfig {
        min_inliers: 12,
        ..config
    };
    assert!(
        pnp_ransac(&s.world[..11], &s.p1[..11], &camera, &few)
            .unwrap()
            .is_none()
    );
    // Enough points but too few inliers: 20 points of which only 10 are consistent.
    let clean = scene(20, 0.0, 0.0, 13);
    let mut pixels = clean.p1.clone();
    for p in pixels.iter_mut().skip(10) {
        *p = [rng.gen_range(0.0..639.0), rng.gen_range(0.0..479.0)];
    }
    assert!(
        pnp_ransac(&clean.world, &pixels, &camera, &few)
            .unwrap()
            .is_none()
    );
}

#[test]
fn pnp_with_distortion() {
    let mut camera = camera();
    camera.k1 = -0.12;
    camera.k2 = 0.03;
    camera.p1 = 0.001;
    camera.p2 = -0.0005;
    let (pose1, _) = poses();
    let s = scene(200, 0.0, 0.0, 21);
    // Distort the ideal pixels with OpenCV's model.
    let pixels: Vec<[f64; 2]> =
        s.p1.iter()
            .map(|p| {
                let x = (p[0] - camera.cx) / camera.fx;
                let y = (p[1] - camera.cy) / camera.fy;
                let r2 = x * x + y * y;
                let radial = 1.0 + camera.k1 * r2 + camera.k2 * r2 * r2;
                let xd = x * radial + 2.0 * camera.p1 * x * y + camera.p2 * (r2 + 2.0 * x * x);
                let yd = y * radial + camera.p1 * (r2 + 2.0 * y * y) + 2.0 * camera.p2 * x * y;
                [camera.fx * xd + camera.cx, camera.fy * yd + camera.cy]
            })
            .collect();
    let (pose, inliers) = pnp_ransac(&s.world, &pixels, &camera, &PnpConfig::default())
        .unwrap()
        .expect("a pose");
    assert_eq!(inliers.len(), s.world.len());
    assert!(
        position_error(&pose1, &pose) < 1e-3,
        "{}",
        position_error(&pose1, &pose)
    );
    assert!(rotation_error_deg(&pose1, &pose) < 0.01);
    // Triangulation goes through the same model: the error is against the distorted pixels.
    let (_, pose2) = poses();
    let pixels2: Vec<[f64; 2]> = s
        .world
        .iter()
        .map(|w| {
            let c = pose2.world_to_camera(&Vector3::from(*w));
            let (x, y) = (c.x / c.z, c.y / c.z);
            let r2 = x * x + y * y;
            let radial = 1.0 + camera.k1 * r2 + camera.k2 * r2 * r2;
            let xd = x * radial + 2.0 * camera.p1 * x * y + camera.p2 * (r2 + 2.0 * x * x);
            let yd = y * radial + camera.p1 * (r2 + 2.0 * y * y) + 2.0 * camera.p2 * x * y;
            [camera.fx * xd + camera.cx, camera.fy * yd + camera.cy]
        })
        .collect();
    let t = triangulate(&pose1, &pose2, &camera, &pixels, &pixels2).unwrap();
    let worst_px = t.iter().map(|r| r.1).fold(0.0, f64::max);
    let worst_m = t
        .iter()
        .zip(&s.world)
        .map(|(r, w)| (Vector3::from(r.0) - Vector3::from(*w)).norm())
        .fold(0.0, f64::max);
    println!("distorted triangulation: worst {worst_m:.2e} m, {worst_px:.2e} px");
    assert!(
        worst_m < 0.01 && worst_px < 0.05,
        "{worst_m} m, {worst_px} px"
    );
}

#[test]
fn triangulation_is_exact_without_noise() {
    let camera = camera();
    let (pose1, pose2) = poses();
    let s = scene(300, 0.0, 0.0, 5);
    let out = triangulate(&pose1, &pose2, &camera, &s.p1, &s.p2).unwrap();
    assert_eq!(out.len(), s.world.len());
    let mut worst_m: f64 = 0.0;
    let mut worst_px: f64 = 0.0;
    for ((x, err, front), truth) in out.iter().zip(&s.world) {
        worst_m = worst_m.max((Vector3::from(*x) - Vector3::from(*truth)).norm());
        worst_px = worst_px.max(*err);
        assert!(*front);
    }
    println!(
        "triangulation: worst position error {worst_m:.2e} m, worst reprojection {worst_px:.2e} px"
    );
    assert!(worst_m < 0.01, "{worst_m} m");
    assert!(worst_px < 1e-3, "{worst_px} px");
    // A point behind camera 1 (its pixels are those of the mirrored point) is flagged.
    let behind = Vector3::new(0.3, -6.0, 1.2);
    let c2 = pose2.world_to_camera(&behind);
    assert!(c2.z < 0.0);
    let c1 = pose1.world_to_camera(&behind);
    let mirrored = |c: Vector3<f64>| {
        [
            camera.fx * c.x / c.z + camera.cx,
            camera.fy * c.y / c.z + camera.cy,
        ]
    };
    let r = triangulate(&pose1, &pose2, &camera, &[mirrored(c1)], &[mirrored(c2)]).unwrap();
    assert!(!r[0].2, "{:?}", r[0]);
    assert!(
        triangulate(&pose1, &pose2, &camera, &[], &[])
            .unwrap()
            .is_empty()
    );
}

fn atrium_image() -> image::GrayImage {
    atrium_view(Vector3::new(12.0, 10.0, 1.6), Vector3::new(20.0, 36.0, 5.0))
}

/// The grey capture render of the atrium from `eye`, looking at `target`.
fn atrium_view(eye: Vector3<f64>, target: Vector3<f64>) -> image::GrayImage {
    let scene = locbench::scene::atrium::build(2018);
    let img = locbench::render::Renderer::new(&scene, locbench::render::Mode::Capture)
        .render(
            &locbench::render::default_camera(),
            &Pose::look_at(eye, target, Vector3::z()),
            &[],
            1,
        )
        .rgb;
    image::DynamicImage::ImageRgb8(img).to_luma8()
}

/// Ratio-test matches from `shifted` (the image cropped at `(dx, dy)`) to `full`: how many, and
/// the fraction whose keypoints are displaced by (dx, dy) within `tolerance(keypoint)` px.
fn shifted_match_rate(
    full: &Features,
    shifted: &Features,
    dx: f32,
    dy: f32,
    only: impl Fn(&Keypoint) -> bool,
    tolerance: impl Fn(&Keypoint) -> f32,
) -> (usize, f64) {
    let matches: Vec<_> = match_ratio(&shifted.descriptors, &full.descriptors, 0.8)
        .unwrap()
        .into_iter()
        .filter(|m| only(&shifted.keypoints[m.query]))
        .collect();
    let good = matches
        .iter()
        .filter(|m| {
            let q = shifted.keypoints[m.query];
            let t = full.keypoints[m.train];
            ((t.x - q.x - dx).powi(2) + (t.y - q.y - dy).powi(2)).sqrt() <= tolerance(&q)
        })
        .count();
    (matches.len(), good as f64 / matches.len().max(1) as f64)
}

#[test]
fn orb_and_sift_on_a_rendered_image() {
    let gray = atrium_image();
    let (w, h) = gray.dimensions();
    let (dx, dy) = (7u32, 4u32);
    let crop = image::imageops::crop_imm(&gray, dx, dy, w - dx, h - dy).to_image();

    // Warm-up (first calls load OpenCV's tables and threads).
    cv::orb(&gray, &OrbConfig::default()).unwrap();
    let reps = 5;

    let orb_config = OrbConfig::default();
    let t0 = Instant::now();
    let mut orb = None;
    for _ in 0..reps {
        orb = Some(cv::orb(&gray, &orb_config).unwrap());
    }
    let orb_ms = t0.elapsed().as_secs_f64() * 1000.0 / reps as f64;
    let orb = orb.unwrap();
    let orb_crop = cv::orb(&crop, &orb_config).unwrap();

    let sift_config = SiftConfig::default();
    let t0 = Instant::now();
    let mut sift = None;
    for _ in 0..reps {
        sift = Some(cv::sift(&gray, &sift_config).unwrap());
    }
    let sift_ms = t0.elapsed().as_secs_f64() * 1000.0 / reps as f64;
    let sift = sift.unwrap();
    let sift_crop = cv::sift(&crop, &sift_config).unwrap();

    let t0 = Instant::now();
    let _ = match_ratio(&orb_crop.descriptors, &orb.descriptors, 0.8).unwrap();
    let orb_match_ms = t0.elapsed().as_secs_f64() * 1000.0;
    let t0 = Instant::now();
    let _ = match_ratio(&sift_crop.descriptors, &sift.descriptors, 0.8).unwrap();
    let sift_match_ms = t0.elapsed().as_secs_f64() * 1000.0;

    println!(
        "{w}x{h}: ORB {} keypoints, {orb_ms:.1} ms/image; SIFT {} keypoints, {sift_ms:.1} ms/image; \
         matching ORB {orb_match_ms:.1} ms, SIFT {sift_match_ms:.1} ms (OpenCV threads {})",
        orb.keypoints.len(),
        sift.keypoints.len(),
        opencv::core::get_num_threads().unwrap()
    );

    for (name, f, n_max) in [
        ("ORB", &orb, orb_config.n_features),
        ("SIFT", &sift, sift_config.n_features),
    ] {
        let n = f.keypoints.len();
        assert!((200..=n_max).contains(&n), "{name}: {n} keypoints");
        assert_eq!(f.descriptors.len(), n, "{name}");
        for k in &f.keypoints {
            assert!(
                k.x >= 0.0 && k.y >= 0.0 && k.x < w as f32 && k.y < h as f32,
                "{name}: {k:?}"
            );
        }
    }
    match &orb.descriptors {
        Descriptors::Binary { bytes, data } => {
            assert!(*bytes == 32 && data.len() == 32 * orb.keypoints.len())
        }
        d => panic!("ORB gave {d:?}"),
    }
    match &sift.descriptors {
        Descriptors::Float { dim, data } => {
            assert!(*dim == 128 && data.len() == 128 * sift.keypoints.len())
        }
        d => panic!("SIFT gave {d:?}"),
    }

    let all = |_: &Keypoint| true;
    let one_px = |_: &Keypoint| 1.0;
    // SIFT refines keypoints to sub-pixel accuracy at every scale: 1 px for all of them.
    let (n, rate) = shifted_match_rate(&sift, &sift_crop, dx as f32, dy as f32, all, one_px);
    println!(
        "SIFT: {n} ratio-test matches against the image shifted by ({dx}, {dy}), {:.1}% within 1 px",
        100.0 * rate
    );
    assert!(n >= 100, "SIFT: {n} matches");
    assert!(rate > 0.9, "SIFT: {rate}");
    // ORB keypoints sit on the integer grid of their pyramid level (scale 1.2^octave, and the
    // cropped image's levels are rounded to other sizes), so a 7 px shift is exact only at
    // level 0: 1 px there, 1.5 level pixels (1.5 * 1.2^octave px) at the others.
    let (n0, rate0) = shifted_match_rate(
        &orb,
        &orb_crop,
        dx as f32,
        dy as f32,
        |k| k.octave == 0,
        one_px,
    );
    let (n, rate_1px) = shifted_match_rate(&orb, &orb_crop, dx as f32, dy as f32, all, one_px);
    let level_px = |k: &Keypoint| 1.5 * orb_config.scale_factor.powi(k.octave);
    let (_, rate_level) = shifted_match_rate(&orb, &orb_crop, dx as f32, dy as f32, all, level_px);
    println!(
        "ORB: {n} ratio-test matches against the image shifted by ({dx}, {dy}): {:.1}% within 1 px, {:.1}% within 1.5 level px; \
         level 0: {n0} matches, {:.1}% within 1 px",
        100.0 * rate_1px,
        100.0 * rate_level,
        100.0 * rate0
    );
    assert!(n >= 100 && n0 >= 50, "ORB: {n} matches, {n0} at level 0");
    assert!(rate0 > 0.9, "ORB level 0: {rate0}");
    assert!(rate_level > 0.9, "ORB: {rate_level}");

    // Same image, same features, whatever the run or thread.
    let again = std::thread::spawn(move || {
        let g = atrium_image();
        (
            cv::orb(&g, &OrbConfig::default()).unwrap(),
            cv::sift(&g, &SiftConfig::default()).unwrap(),
        )
    })
    .join()
    .unwrap();
    assert_eq!(again.0, orb);
    assert_eq!(again.1, sift);
    // The pipeline parallelizes over images: OpenCV's own loops were put on one thread.
    assert_eq!(opencv::core::get_num_threads().unwrap(), 1);
}

#[test]
fn matching_edge_cases() {
    let one = Descriptors::Binary {
        bytes: 32,
        data: vec![7; 32],
    };
    let three = Descriptors::Binary {
        bytes: 32,
        data: (0..96).map(|i| i as u8).collect(),
    };
    assert!(match_ratio(&one, &three, 0.8).unwrap().is_empty());
    assert!(match_ratio(&three, &one, 0.8).unwrap().is_empty());
    let float = Descriptors::Float {
        dim: 4,
        data: vec![0.0; 8],
    };
    assert!(match_ratio(&three, &float, 0.8).is_err());
    // Exact copies match themselves; distinct rows pass the ratio test.
    let rows = Descriptors::Float {
        dim: 2,
        data: vec![0.0, 0.0, 10.0, 0.0, 0.0, 10.0],
    };
    let m = match_ratio(&rows, &rows, 0.8).unwrap();
    assert_eq!(m.len(), 3);
    for (i, x) in m.iter().enumerate() {
        assert_eq!((x.query, x.train, x.distance), (i, i, 0.0));
    }
    let empty = Descriptors::Float {
        dim: 128,
        data: Vec::new(),
    };
    assert!(match_ratio(&empty, &empty, 0.8).unwrap().is_empty());
}

#[test]
fn estimates_are_deterministic() {
    let camera = camera();
    let s = scene(400, 0.5, 0.4, 99);
    let config = RansacConfig::default();
    let run = {
        let camera = camera.clone();
        move |s: &Scene| {
            let e = two_view(&s.p1, &s.p2, Geometry::Essential, &camera, &config)
                .unwrap()
                .unwrap();
            let f = two_view(&s.p1, &s.p2, Geometry::Fundamental, &camera, &config)
                .unwrap()
                .unwrap();
            let rp = recover_pose(&e.matrix, &s.p1, &s.p2, &e.inliers, &camera)
                .unwrap()
                .unwrap();
            let pnp = pnp_ransac(&s.world, &s.p1, &camera, &PnpConfig::default())
                .unwrap()
                .unwrap();
            (e.matrix, e.inliers, f.matrix, f.inliers, rp, pnp.0, pnp.1)
        }
    };
    let t0 = Instant::now();
    let a = run(&s);
    println!(
        "essential + fundamental + recover_pose + pnp on 400 points: {:.1} ms",
        t0.elapsed().as_secs_f64() * 1000.0
    );
    let b = run(&s);
    assert_eq!(a, b);
    let s2 = scene(400, 0.5, 0.4, 99);
    let run2 = run.clone();
    let c = std::thread::spawn(move || run2(&s2)).join().unwrap();
    assert_eq!(a, c);
}

/// features2d::BFMatcher's 2-NN with the ratio test, as the pipeline matched before it had its
/// own matcher: (query, train, distance) per kept match.
fn opencv_match_ratio(query: &Descriptors, train: &Descriptors, ratio: f32) -> Vec<cv::Match> {
    use opencv::core::{DMatch, Mat, Scalar, Vector};
    use opencv::prelude::*;
    fn to_mat<T: opencv::core::DataType>(rows: usize, cols: usize, data: &[T]) -> Mat {
        let mut mat = Mat::new_rows_cols_with_default(
            rows as i32,
            cols as i32,
            T::opencv_type(),
            Scalar::all(0.0),
        )
        .unwrap();
        mat.data_typed_mut::<T>().unwrap().copy_from_slice(data);
        mat
    }
    let (q, t, norm) = match (query, train) {
        (Descriptors::Float { dim, data: q }, Descriptors::Float { data: t, .. }) => (
            to_mat(q.len() / dim, *dim, q),
            to_mat(t.len() / dim, *dim, t),
            opencv::core::NORM_L2,
        ),
        (Descriptors::Binary { bytes, data: q }, Descriptors::Binary { data: t, .. }) => (
            to_mat(q.len() / bytes, *bytes, q),
            to_mat(t.len() / bytes, *bytes, t),
            opencv::core::NORM_HAMMING,
        ),
        _ => unreachable!(),
    };
    // OpenCV called directly keeps the process's one thread, as the cv module does.
    cv::opencv_on_one_thread().unwrap();
    let matcher = opencv::features2d::BFMatcher::create(norm, false).unwrap();
    let mut knn = Vector::<Vector<DMatch>>::new();
    matcher
        .knn_train_match(&q, &t, &mut knn, 2, &opencv::core::no_array(), false)
        .unwrap();
    knn.iter()
        .filter(|pair| pair.len() == 2)
        .filter_map(|pair| {
            let (best, second) = (pair.get(0).unwrap(), pair.get(1).unwrap());
            (best.distance < ratio * second.distance).then_some(cv::Match {
                query: best.query_idx as usize,
                train: best.train_idx as usize,
                distance: best.distance,
            })
        })
        .collect()
}

#[test]
fn the_matcher_keeps_the_matches_opencvs_bfmatcher_keeps_on_orb_and_sift() {
    // Two views of the atrium a step apart, so that many matches sit near the ratio's edge.
    let gray = atrium_image();
    let other = atrium_view(Vector3::new(13.0, 10.5, 1.6), Vector3::new(18.0, 36.0, 5.5));
    let features = |image: &image::GrayImage| {
        [
            cv::orb(image, &OrbConfig::default()).unwrap(),
            cv::sift(image, &SiftConfig::default()).unwrap(),
        ]
    };
    for (a, b) in features(&gray).iter().zip(features(&other).iter()) {
        let ours = match_ratio(&a.descriptors, &b.descriptors, 0.8).unwrap();
        let theirs = opencv_match_ratio(&a.descriptors, &b.descriptors, 0.8);
        let binary = matches!(a.descriptors, Descriptors::Binary { .. });
        println!(
            "{}: {} matches ours, {} OpenCV's",
            if binary { "ORB" } else { "SIFT" },
            ours.len(),
            theirs.len()
        );
        assert!(
            theirs.len() > 100,
            "only {} matches to compare",
            theirs.len()
        );
        if binary {
            // Integer distances: the same matches exactly.
            assert_eq!(ours, theirs);
        } else {
            // Float sums in another order: the same pairs but where the ratio or a tie is
            // decided in the last bits, distances within 1e-5.
            let same = ours
                .iter()
                .filter(|m| {
                    theirs.iter().any(|t| {
                        t.query == m.query
                            && t.train == m.train
                            && (t.distance - m.distance).abs() <= 1e-5 * t.distance.max(1.0)
                    })
                })
                .count();
            assert!(
                same as f64 >= 0.999 * theirs.len() as f64
                    && ours.len().abs_diff(theirs.len()) <= 1,
                "{same} of {} OpenCV matches found, {} in all",
                theirs.len(),
                ours.len()
            );
        }
    }
}
