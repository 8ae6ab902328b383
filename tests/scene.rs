//! The synthetic scenes: the atrium (seed 001) and the quadrotor object scene (seed 002).

use std::sync::OnceLock;
use std::time::Instant;

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use locbench::geometry::Pose;
use locbench::scene::{Scene, Surface, Texture, atrium, quadrotor};

fn atrium_7() -> &'static Scene {
    static SCENE: OnceLock<Scene> = OnceLock::new();
    SCENE.get_or_init(|| {
        let t = Instant::now();
        let s = atrium::build(7);
        eprintln!("atrium::build(7): {:.2} s", t.elapsed().as_secs_f64());
        s
    })
}

fn quadrotor_3() -> &'static Scene {
    static SCENE: OnceLock<Scene> = OnceLock::new();
    SCENE.get_or_init(|| {
        let t = Instant::now();
        let s = quadrotor::build(3, quadrotor::Cuboid::Marked);
        eprintln!("quadrotor::build(3): {:.2} s", t.elapsed().as_secs_f64());
        s
    })
}

/// The atrium's facades are its first four surfaces, the ground the fifth.
const FACADES: std::ops::Range<usize> = 0..4;
const GROUND: usize = 4;

fn corners(s: &Surface) -> [Vector3<f64>; 4] {
    [
        s.origin,
        s.origin + s.u,
        s.origin + s.v,
        s.origin + s.u + s.v,
    ]
}

fn same_surfaces(a: &Scene, b: &Scene) -> bool {
    a.surfaces.len() == b.surfaces.len()
        && a.surfaces.iter().zip(&b.surfaces).all(|(x, y)| {
            x.origin == y.origin
                && x.u == y.u
                && x.v == y.v
                && x.texture == y.texture
                && x.detail == y.detail
        })
}

fn same_texels(a: &Texture, b: &Texture) -> bool {
    a.width == b.width && a.height == b.height && a.texels == b.texels
}

#[test]
fn atrium_is_deterministic_for_a_seed_and_differs_between_seeds() {
    let a = atrium_7();
    // Built again on a single thread: the same surfaces and texels.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let b = one.install(|| atrium::build(7));
    assert!(same_surfaces(a, &b));
    assert_eq!(a.textures.len(), b.textures.len());
    assert!(
        a.textures
            .iter()
            .zip(&b.textures)
            .all(|(x, y)| same_texels(x, y))
    );
    assert_eq!(a.sun, b.sun);
    let c = atrium::build(8);
    for i in FACADES.chain([GROUND]) {
        let (ta, tc) = (
            &a.textures[a.surfaces[i].texture],
            &c.textures[c.surfaces[i].texture],
        );
        assert!(
            !same_texels(ta, tc),
            "surface {i} has the same texture for seeds 7 and 8"
        );
    }
    // The layout that `is_free` describes does not depend on the seed: the same
    // non-detail geometry (facades, ground, pillars, roof, fountain, kiosk) stands in both;
    // only the relief follows each seed's window grid.
    let fixed = |s: &Scene| -> Vec<[f64; 9]> {
        s.surfaces
            .iter()
            .filter(|x| !x.detail)
            .map(|x| {
                [
                    x.origin.x, x.origin.y, x.origin.z, x.u.x, x.u.y, x.u.z, x.v.x, x.v.y, x.v.z,
                ]
            })
            .collect()
    };
    assert!(fixed(a).len() > 50);
    assert_eq!(fixed(a), fixed(&c));
}

#[test]
fn facades_span_the_courtyard_exactly_and_the_ground_covers_it() {
    let s = atrium_7();
    assert_eq!(atrium::SIZE, [39.0, 36.0, 18.0]);
    let mut lo = Vector3::repeat(f64::MAX);
    let mut hi = Vector3::repeat(f64::MIN);
    for f in FACADES {
        let surface = &s.surfaces[f];
        let n = surface.normal();
        assert!(n.z.abs() < 1e-12, "facades are vertical");
        for c in corners(surface) {
            lo = lo.inf(&c);
            hi = hi.sup(&c);
        }
        // Each facade is a whole wall: on a wall plane, full width and height.
        let cs = corners(surface);
        let on_wall = |k: usize, v: f64| cs.iter().all(|c| (c[k] - v).abs() < 1e-12);
        assert!(on_wall(0, 0.0) || on_wall(0, 39.0) || on_wall(1, 0.0) || on_wall(1, 36.0));
        assert!((surface.v.z - 18.0).abs() < 1e-12 || (surface.u.z - 18.0).abs() < 1e-12);
        // Front faces point into the courtyard.
        let centre = surface.point(0.5, 0.5);
        assert!(
            (Vector3::new(19.5, 18.0, 9.0) - centre).dot(&n) > 0.0,
            "facade {f} faces outwards"
        );
    }
    assert_eq!(lo, Vector3::zeros());
    assert_eq!(hi, Vector3::new(39.0, 36.0, 18.0));
    let g = &s.surfaces[GROUND];
    assert_eq!(g.origin, Vector3::zeros());
    assert_eq!((g.origin + g.u + g.v), Vector3::new(39.0, 36.0, 0.0));
    assert!(g.normal().z > 0.999);
    // Everything else stands inside the courtyard, and there is no ceiling.
    for (i, surface) in s.surfaces.iter().enumerate() {
        for c in corners(surface) {
            assert!(
                c.x >= -1e-9
                    && c.x <= 39.0 + 1e-9
                    && c.y >= -1e-9
                    && c.y <= 36.0 + 1e-9
                    && c.z >= -1e-9
                    && c.z <= 18.0 + 1e-9,
                "surface {i} at {c:?}"
            );
        }
    }
    assert!(!s.surfaces.iter().any(|x| x.normal().z.abs() > 0.99
        && x.origin.z > 17.0
        && x.u.norm() * x.v.norm() > 100.0));
}

fn check_scene_is_valid(s: &Scene) {
    assert!(!s.surfaces.is_empty());
    for (i, surface) in s.surfaces.iter().enumerate() {
        let finite = surface
            .origin
            .iter()
            .chain(surface.u.iter())
            .chain(surface.v.iter())
            .all(|x| x.is_finite());
        assert!(finite, "surface {i}");
        assert!(
            surface.u.cross(&surface.v).norm() > 1e-6,
            "surface {i} is degenerate"
        );
        assert!(
            surface.texture < s.textures.len(),
            "surface {i} texture {}",
            surface.texture
        );
    }
    for (i, t) in s.textures.iter().enumerate() {
        assert!(
            t.width > 0 && t.height > 0 && t.texels.len() == (t.width * t.height) as usize,
            "texture {i}"
        );
        assert!(
            t.texels
                .iter()
                .flatten()
                .all(|v| v.is_finite() && (0.0..=1.0).contains(v)),
            "texture {i} out of [0, 1]"
        );
    }
    assert!((s.sun.norm() - 1.0).abs() < 1e-9 && s.sun.z > 0.0);
}

#[test]
fn atrium_geometry_is_finite_and_textures_are_valid_and_fit_in_memory() {
    let s = atrium_7();
    check_scene_is_valid(s);
    let bytes: usize = s.textures.iter().map(|t| t.texels.len() * 12).sum();
    eprintln!(
        "atrium: {} surfaces ({} detail), {} textures, {:.0} MB of texels",
        s.surfaces.len(),
        s.surfaces.iter().filter(|x| x.detail).count(),
        s.textures.len(),
        bytes as f64 / 1e6
    );
    assert!(bytes < 300_000_000, "{bytes} bytes of textures");
    // Late-morning sun: elevation 45-55 degrees.
    let el = s.sun.z.asin().to_degrees();
    assert!((45.0..=55.0).contains(&el), "sun elevation {el}");
    // Facades at 1.5-2.5 cm per texel, detail relief present, pillars are not detail.
    for f in FACADES {
        let surface = &s.surfaces[f];
        let t = &s.textures[surface.texture];
        let cm = 100.0 * surface.u.norm() / t.width as f64;
        assert!((1.5..=2.5).contains(&cm), "facade {f}: {cm} cm per texel");
    }
    assert!(s.surfaces.iter().filter(|x| x.detail).count() > 100);
    let pillar_faces = s
        .surfaces
        .iter()
        .filter(|x| !x.detail && x.normal().z.abs() < 1e-9 && (x.v.z - 4.2).abs() < 1e-9)
        .count();
    assert!(pillar_faces >= 24, "{pillar_faces} pillar faces");
}

fn grey(t: &Texture, x: u32, y: u32) -> f64 {
    let c = t.at(x, y);
    (0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]) as f64
}

/// The best normalized cross-correlation of the `n` x `n` patch of `t` at `a` with the
/// patches around `b` (shifted by up to `search` texels each way), on double-centred
/// grey levels.
fn best_ncc(t: &Texture, a: (u32, u32), b: (u32, u32), n: u32, search: i64) -> f64 {
    let patch = |x0: u32, y0: u32| -> Vec<f64> {
        let n = n as usize;
        let mut v: Vec<f64> = (0..n * n)
            .map(|k| grey(t, x0 + (k % n) as u32, y0 + (k / n) as u32))
            .collect();
        // Double centring: without row and column means, straight bands and pipes (1-D
        // structure that matches anywhere along itself) do not count, 2-D structure does.
        for r in 0..n {
            let m = v[r * n..(r + 1) * n].iter().sum::<f64>() / n as f64;
            v[r * n..(r + 1) * n].iter_mut().for_each(|x| *x -= m);
        }
        for c in 0..n {
            let m = (0..n).map(|r| v[r * n + c]).sum::<f64>() / n as f64;
            (0..n).for_each(|r| v[r * n + c] -= m);
        }
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-12);
        v.iter_mut().for_each(|x| *x /= norm);
        v
    };
    let pa = patch(a.0, a.1);
    let mut best = -1.0f64;
    for dy in (-search..=search).step_by(2) {
        for dx in (-search..=search).step_by(2) {
            let (x, y) = (b.0 as i64 + dx, b.1 as i64 + dy);
            if x < 0 || y < 0 || x + n as i64 > t.width as i64 || y + n as i64 > t.height as i64 {
                continue;
            }
            let pb = patch(x as u32, y as u32);
            best = best.max(pa.iter().zip(&pb).map(|(p, q)| p * q).sum());
        }
    }
    best
}

/// With `LOCBENCH_SCENE_DUMP` set, writes the patches that correlate too well.
fn save_crops(t: &Texture, xs: &[u32], y: u32, n: u32, surface: usize) {
    let Ok(dir) = std::env::var("LOCBENCH_SCENE_DUMP") else {
        return;
    };
    for &x in xs {
        let texels = (0..n * n).map(|k| t.at(x + k % n, y + k / n)).collect();
        let path = std::path::Path::new(&dir).join(format!("crop_{surface}_{x}_{y}.png"));
        locbench::scene::texture::write_png(&Texture::new(n, n, texels), &path, true).unwrap();
    }
}

#[test]
fn textures_are_not_one_repeated_tile() {
    // Each patch (84 texels, about 1.6 m) is searched for around a distant patch at the
    // same height (shifts of up to 24 texels): a tiled texture would match almost exactly
    // everywhere. Windows of one type on one facade stay somewhat alike, as on real
    // buildings, so the bound is on the worst pair and on the mean.
    let s = atrium_7();
    for i in FACADES.chain([GROUND]) {
        let t = &s.textures[s.surfaces[i].texture];
        let n = 84;
        let (mut worst, mut sum, mut count) = (0.0f64, 0.0, 0);
        for &fy in &[0.15, 0.3, 0.45, 0.6, 0.75, 0.9] {
            let y = ((t.height - n) as f64 * fy) as u32;
            let xs: Vec<u32> = [0.05, 0.27, 0.5, 0.73, 0.95]
                .iter()
                .map(|f| ((t.width - n) as f64 * f) as u32)
                .collect();
            for (k, &xa) in xs.iter().enumerate() {
                for &xb in &xs[k + 1..] {
                    let v = best_ncc(t, (xa, y), (xb, y), n, 24);
                    if v > 0.9 {
                        eprintln!("  surface {i}: patches at ({xa}, {y}) and ({xb}, {y}): {v:.3}");
                        save_crops(t, &[xa, xb], y, n, i);
                    }
                    worst = worst.max(v);
                    sum += v;
                    count += 1;
                }
            }
        }
        let mean = sum / count as f64;
        eprintln!("surface {i}: best NCC between distant patches: max {worst:.3}, mean {mean:.3}");
        assert!(
            worst < 0.95,
            "surface {i}: distant patches correlate at {worst}"
        );
        assert!(
            mean < 0.7,
            "surface {i}: distant patches correlate at {mean} on average"
        );
    }
}

#[test]
fn is_free_keeps_cameras_out_of_walls_pillars_and_objects() {
    // Open middle and open areas.
    for p in [
        [10.0, 9.5, 1.6],
        [24.0, 10.0, 1.6],
        [17.0, 25.5, 1.5],
        [30.0, 18.0, 9.0],
        [6.5, 27.0, 1.6],
    ] {
        assert!(
            atrium::is_free(&Vector3::from(p), 0.3),
            "{p:?} should be free"
        );
    }
    // Walls and outside.
    for p in [
        [0.2, 18.0, 1.6],
        [38.9, 18.0, 1.6],
        [19.5, 0.1, 1.6],
        [19.5, 35.95, 1.6],
        [-1.0, 18.0, 1.6],
        [19.5, 18.0, 18.5],
        [10.0, 10.0, -0.1],
    ] {
        assert!(
            !atrium::is_free(&Vector3::from(p), 0.3),
            "{p:?} should not be free"
        );
    }
    // Relief: above the ground floor keep clear of the facades by RELIEF_DEPTH too.
    assert!(!atrium::is_free(&Vector3::new(19.5, 0.9, 8.0), 0.3));
    assert!(atrium::is_free(&Vector3::new(19.5, 2.0, 8.0), 0.3));
    // Pillars (west pergola at x = 2.6, east colonnade at x = 34.2), the fountain, the kiosk.
    for p in [
        [2.6, 6.0, 1.0],
        [2.6, 31.0, 3.0],
        [34.2, 3.0, 1.0],
        [34.2, 18.0, 2.0],
        [17.0, 17.5, 0.3],
        [17.0, 17.5, 1.5],
        [21.9, 33.9, 1.5],
    ] {
        assert!(
            !atrium::is_free(&Vector3::from(p), 0.0),
            "{p:?} is inside geometry"
        );
    }
    // The footprint grown by the margin.
    assert!(!atrium::is_free(
        &Vector3::new(2.6 + 0.25 + 0.2, 6.0, 1.0),
        0.3
    ));
    assert!(atrium::is_free(
        &Vector3::new(2.6 + 0.25 + 0.4, 8.5, 1.0),
        0.3
    ));
    // Every box surface of a pillar or object lies outside free space.
    let s = atrium_7();
    for surface in &s.surfaces[5..] {
        let c = surface.point(0.5, 0.5);
        if c.z > 0.05 {
            assert!(
                !atrium::is_free(&c, 0.05),
                "surface centre {c:?} is in free space"
            );
        }
    }
}

#[test]
fn pedestrians_stand_on_the_ground_clear_of_the_camera() {
    let s = atrium_7();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let (mut people, mut ahead, mut views_with) = (0, 0, 0);
    for _ in 0..300 {
        let p = loop {
            let p = Vector3::new(
                rng.gen_range(1.0..38.0),
                rng.gen_range(1.0..35.0),
                rng.gen_range(1.2..10.0),
            );
            if atrium::is_free(&p, 0.5) {
                break p;
            }
        };
        let yaw: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
        let target = p + Vector3::new(yaw.cos(), yaw.sin(), rng.gen_range(-0.6..0.1));
        let camera = Pose::look_at(p, target, Vector3::z());
        let peds = atrium::pedestrians(s, &camera, 4, &mut rng);
        assert_eq!(peds.len() % 15, 0, "three boxes of five faces each");
        assert!(peds.len() <= 4 * 15);
        views_with += (!peds.is_empty()) as usize;
        for person in peds.chunks(15) {
            people += 1;
            let zmin = person
                .iter()
                .flat_map(corners)
                .map(|c| c.z)
                .fold(f64::MAX, f64::min);
            let zmax = person
                .iter()
                .flat_map(corners)
                .map(|c| c.z)
                .fold(f64::MIN, f64::max);
            assert!(zmin.abs() < 1e-9, "feet on the ground: {zmin}");
            assert!((1.5..=1.95).contains(&zmax), "height {zmax}");
            for c in person.iter().flat_map(corners) {
                assert!(
                    (c - p).norm() >= 1.5 - 0.3,
                    "closer than 1.5 m to the camera"
                );
                assert!(c.x > 0.0 && c.x < 39.0 && c.y > 0.0 && c.y < 36.0);
            }
            let foot = person[0].point(0.5, 0.0);
            let centre = Vector3::new(foot.x, foot.y, 0.0);
            let mid: Vector3<f64> = person[..5]
                .iter()
                .map(|f| f.point(0.5, 0.5))
                .sum::<Vector3<f64>>()
                / 5.0;
            let d = (mid.xy() - p.xy()).norm();
            assert!((1.5..=25.5).contains(&d), "distance {d}");
            assert!(
                atrium::is_free(&Vector3::new(mid.x, mid.y, 1.0), 0.3),
                "pedestrian inside geometry at {centre:?}"
            );
            assert!(person.iter().all(|f| f.detail));
            let forward = camera.rotation * Vector3::z();
            ahead += ((mid - p).xy().dot(&forward.xy()) > 0.0) as usize;
            for f in person {
                assert!(f.texture < atrium::HEAD_TEXTURES.end);
            }
        }
    }
    assert!(people > 200, "{people} pedestrians in 300 views");
    assert!(views_with > 150);
    assert!(
        ahead as f64 > 0.75 * people as f64,
        "{ahead} of {people} in front"
    );
}

// ---------------------------------------------------------------------------------------
// Quadrotor

#[test]
fn quadrotor_scene_is_deterministic_and_valid() {
    let a = quadrotor_3();
    check_scene_is_valid(a);
    let b = quadrotor::build(3, quadrotor::Cuboid::Marked);
    assert!(same_surfaces(a, &b));
    assert!(
        a.textures
            .iter()
            .zip(&b.textures)
            .all(|(x, y)| same_texels(x, y))
    );
    let c = quadrotor::build(4, quadrotor::Cuboid::Marked);
    assert!(!same_texels(
        &a.textures[a.surfaces[0].texture],
        &c.textures[c.surfaces[0].texture]
    ));
    // The cuboid's textures are red.
    for t in quadrotor::CUBOID_TEXTURES {
        let tex = &a.textures[t];
        let m = tex
            .texels
            .iter()
            .fold([0.0f32; 3], |m, c| [m[0] + c[0], m[1] + c[1], m[2] + c[2]]);
        if t != 1 {
            assert!(
                m[0] > 3.0 * m[1] && m[0] > 3.0 * m[2],
                "texture {t} is not red: {m:?}"
            );
        }
    }
}

/// The cuboid's centre and its long axis (towards the marked end), from its faces.
fn cuboid_pose(dynamic: &[Surface]) -> (Vector3<f64>, Vector3<f64>) {
    let top = &dynamic[4];
    let centre = top.point(0.5, 0.5) - Vector3::new(0.0, 0.0, 0.5 * quadrotor::CUBOID[2]);
    let front = &dynamic[1];
    let axis = (front.point(0.5, 0.5) - Vector3::new(centre.x, centre.y, front.point(0.5, 0.5).z))
        .normalize();
    assert!(
        (axis - top.u.normalize()).norm() < 1e-9,
        "the top's u points to the front end"
    );
    (centre, axis)
}

#[test]
fn quadrotor_labels_match_the_geometry() {
    let scene = quadrotor_3();
    let camera = quadrotor::camera();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let (mut occluded, mut thetas) = (0, Vec::new());
    for i in 0..600 {
        let rotate = i % 2 == 1;
        let s = quadrotor::sample(scene, rotate, &mut rng);
        let (centre, axis) = cuboid_pose(&s.dynamic);
        // The cuboid stands on the ground with the documented size.
        let zmin = s.dynamic[..5]
            .iter()
            .flat_map(corners)
            .map(|c| c.z)
            .fold(f64::MAX, f64::min);
        assert!(zmin.abs() < 1e-9);
        assert!((s.dynamic[4].u.norm() - quadrotor::CUBOID[0]).abs() < 1e-9);
        // Position label = centre in the camera frame, recomputed by hand.
        let r = s.camera.rotation.to_rotation_matrix();
        let c = r.transpose() * (centre - s.camera.position);
        assert!(
            (c - Vector3::new(s.label.x, s.label.y, s.label.z)).norm() < 1e-9,
            "{c:?} vs {:?}",
            s.label
        );
        assert!(s.label.z > 0.0, "object behind the camera");
        let (u, v) = camera.project(&c).unwrap();
        assert!(
            (0.0..640.0).contains(&u) && (0.0..360.0).contains(&v),
            "object centre at pixel ({u}, {v})"
        );
        // Theta: from the camera's horizontal forward direction to the long axis.
        let f = r * Vector3::z();
        let heading = f.y.atan2(f.x);
        let yaw = axis.y.atan2(axis.x);
        let theta = (yaw - heading).to_degrees();
        let diff = (theta - s.label.theta_deg).rem_euclid(360.0);
        assert!(
            diff.min(360.0 - diff) < 1e-6,
            "theta {theta} vs label {}",
            s.label.theta_deg
        );
        assert!((-180.0..180.0).contains(&s.label.theta_deg));
        if !rotate {
            assert_eq!(s.label.theta_deg, 0.0);
        }
        thetas.push((rotate, s.label.theta_deg));
        let h = s.camera.position.z;
        assert!((0.5..=3.0).contains(&h), "camera height {h}");
        occluded += (s.dynamic.len() > quadrotor::CUBOID_FACES) as usize;
        // Occluders stand on the ground, clear of the object and of the camera.
        for o in &s.dynamic[quadrotor::CUBOID_FACES..] {
            for p in corners(o) {
                assert!(p.z > -1e-9);
                assert!((p.xy() - s.camera.position.xy()).norm() > 0.3);
            }
            assert!(
                o.texture >= quadrotor::OCCLUDER_TEXTURES.start
                    && o.texture < quadrotor::OCCLUDER_TEXTURES.end
            );
        }
        // No static surface stands within 12.5 m of the origin except the ground.
        assert!(s.camera.position.xy().norm() < 12.5);
    }
    assert!(
        occluded > 150 && occluded < 400,
        "{occluded} of 600 views with occluders"
    );
    let rot: Vec<f64> = thetas.iter().filter(|t| t.0).map(|t| t.1).collect();
    assert!(
        rot.iter().any(|&t| t < -150.0)
            && rot.iter().any(|&t| t > 150.0)
            && rot.iter().any(|&t| t.abs() < 30.0)
    );
    for surface in &scene.surfaces {
        let c = surface.point(0.5, 0.5);
        if c.z > 0.01 {
            assert!(c.xy().norm() > 13.0, "static clutter at {c:?}");
        }
    }
}

#[test]
fn theta_wraps_into_the_half_open_range() {
    assert_eq!(quadrotor::wrap_deg(180.0), -180.0);
    assert_eq!(quadrotor::wrap_deg(-180.0), -180.0);
    assert!((quadrotor::wrap_deg(190.0) + 170.0).abs() < 1e-12);
    assert!((quadrotor::wrap_deg(-1e-300)).abs() < 1e-12);
    assert!((quadrotor::wrap_deg(725.0) - 5.0).abs() < 1e-9);
}

#[test]
fn a_flight_keeps_the_cuboid_still_while_the_camera_moves_steadily() {
    let scene = quadrotor_3();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(21);
    for _ in 0..5 {
        let flight = quadrotor::flight(scene, 20, &mut rng);
        assert_eq!(flight.len(), 20);
        let (centre, axis) = cuboid_pose(&flight[0].dynamic);
        let mut path = 0.0;
        for (k, view) in flight.iter().enumerate() {
            // The cuboid only, where it was; the labels are its pose seen from this camera.
            assert_eq!(view.dynamic.len(), quadrotor::CUBOID_FACES);
            let (c, a) = cuboid_pose(&view.dynamic);
            assert!((c - centre).norm() < 1e-9 && (a - axis).norm() < 1e-9);
            let r = view.camera.rotation.to_rotation_matrix();
            let local = r.transpose() * (centre - view.camera.position);
            assert!((local - Vector3::new(view.label.x, view.label.y, view.label.z)).norm() < 1e-9);
            let f = r * Vector3::z();
            let theta = (axis.y.atan2(axis.x) - f.y.atan2(f.x)).to_degrees();
            let diff = (theta - view.label.theta_deg).rem_euclid(360.0);
            assert!(diff.min(360.0 - diff) < 1e-6);
            if k > 0 {
                let step = (view.camera.position - flight[k - 1].camera.position).norm();
                assert!(step < 1.2, "frame {k}: the camera jumped {step:.2} m");
                path += step;
            }
        }
        assert!(path > 0.1, "the camera did not move");
    }
}

#[test]
fn the_plain_cuboid_is_red_all_over_and_the_marked_one_is_not() {
    let plain = quadrotor::build(3, quadrotor::Cuboid::Plain);
    let marked = quadrotor_3();
    let dark_share = |s: &Scene| {
        let texels: Vec<&[f32; 3]> = quadrotor::CUBOID_TEXTURES
            .flat_map(|t| s.textures[t].texels.iter())
            .collect();
        texels.iter().filter(|t| t[0] < 0.15).count() as f64 / texels.len() as f64
    };
    assert!(dark_share(&plain) < 0.01, "plain: {}", dark_share(&plain));
    assert!(dark_share(marked) > 0.1, "marked: {}", dark_share(marked));
}
