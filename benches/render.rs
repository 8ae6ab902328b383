//! Renderer throughput: images per second at 640 x 480 for each mode, on one thread and
//! with rayon over all cores. `cargo bench --bench render`.
//!
//! The scene: an open-topped 40 x 36 x 18 m courtyard (floor and four walls) with 60 boxes
//! inside (5 faces each, a third of them `detail`), 305 surfaces, eight 1024 x 512 textures.
//! `RENDER_BENCH_OUT=dir` saves the first image of each mode there.

use std::time::Instant;

use locbench::data::Camera;
use locbench::geometry::Pose;
use locbench::render::{Mode, Renderer};
use locbench::scene::{Scene, Surface, Texture};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

const REPS: usize = 5;
const IMAGES: usize = 12;

fn texture(rng: &mut Xoshiro256PlusPlus) -> Texture {
    let (w, h) = (1024u32, 512u32);
    let base: [f32; 3] = std::array::from_fn(|_| rng.gen_range(0.2..0.8));
    let (bw, bh) = (rng.gen_range(16..96) as u32, rng.gen_range(8..48) as u32);
    // Bricks of random shade with dark mortar, plus per-texel grain.
    let shades: Vec<f32> = (0..((w / bw + 2) * (h / bh + 2)))
        .map(|_| rng.gen_range(0.7..1.2))
        .collect();
    let mut texels = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        let row = y / bh;
        let shift = if row % 2 == 0 { 0 } else { bw / 2 };
        for x in 0..w {
            let col = (x + shift) / bw;
            let mortar = (x + shift) % bw < 2 || y % bh < 2;
            let k = if mortar {
                0.35
            } else {
                shades[(row * (w / bw + 2) + col) as usize]
            };
            let grain = 1.0 + 0.1 * (((x * 7919 + y * 104729) % 97) as f32 / 97.0 - 0.5);
            texels.push(base.map(|c| (c * k * grain).clamp(0.0, 1.0)));
        }
    }
    Texture::new(w, h, texels)
}

fn bench_scene() -> Scene {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2026);
    let textures: Vec<Texture> = (0..8).map(|_| texture(&mut rng)).collect();
    let (sx, sy, sz) = (40.0, 36.0, 18.0);
    let v = Vector3::new;
    let plain = |origin, u, v, texture| Surface {
        origin,
        u,
        v,
        texture,
        detail: false,
    };
    let mut surfaces = vec![
        plain(v(0.0, 0.0, 0.0), v(sx, 0.0, 0.0), v(0.0, sy, 0.0), 0),
        plain(v(0.0, 0.0, sz), v(sx, 0.0, 0.0), v(0.0, 0.0, -sz), 1),
        plain(v(sx, sy, sz), v(-sx, 0.0, 0.0), v(0.0, 0.0, -sz), 1),
        plain(v(0.0, sy, sz), v(0.0, -sy, 0.0), v(0.0, 0.0, -sz), 2),
        plain(v(sx, 0.0, sz), v(0.0, sy, 0.0), v(0.0, 0.0, -sz), 2),
    ];
    for i in 0..60 {
        let (w, d, h) = (
            rng.gen_range(0.4..3.0),
            rng.gen_range(0.4..3.0),
            rng.gen_range(0.3..4.0),
        );
        let (x, y) = (rng.gen_range(1.0..sx - 4.0), rng.gen_range(1.0..sy - 4.0));
        let texture = rng.gen_range(3..8);
        let detail = i % 3 == 0;
        let o = v(x, y, 0.0);
        let faces = [
            (o + v(0.0, 0.0, h), v(w, 0.0, 0.0), v(0.0, d, 0.0)),
            (o + v(0.0, 0.0, h), v(w, 0.0, 0.0), v(0.0, 0.0, -h)),
            (o + v(w, d, h), v(-w, 0.0, 0.0), v(0.0, 0.0, -h)),
            (o + v(0.0, d, h), v(0.0, -d, 0.0), v(0.0, 0.0, -h)),
            (o + v(w, 0.0, h), v(0.0, d, 0.0), v(0.0, 0.0, -h)),
        ];
        for (origin, u, v) in faces {
            surfaces.push(Surface {
                origin,
                u,
                v,
                texture,
                detail,
            });
        }
    }
    Scene {
        textures,
        surfaces,
        sun: v(0.5, 0.3, 0.8).normalize(),
        sky_horizon: [0.75, 0.8, 0.85],
        sky_zenith: [0.3, 0.45, 0.8],
    }
}

fn poses(n: usize) -> Vec<Pose> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    (0..n)
        .map(|_| {
            let eye = Vector3::new(
                rng.gen_range(3.0..37.0),
                rng.gen_range(3.0..33.0),
                rng.gen_range(1.5..3.0),
            );
            let yaw: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
            let pitch: f64 = rng.gen_range(-0.3..0.4);
            let dir = Vector3::new(
                yaw.cos() * pitch.cos(),
                yaw.sin() * pitch.cos(),
                pitch.sin(),
            );
            Pose::look_at(eye, eye + dir, Vector3::z())
        })
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

fn main() {
    let scene = bench_scene();
    let camera = Camera::from_hfov(640, 480, 60.0);
    let threads = rayon::current_num_threads();
    let details = scene.surfaces.iter().filter(|s| s.detail).count();
    println!(
        "render bench: {} surfaces ({details} detail), {} textures 1024x512, {}x{}, {REPS} repetitions",
        scene.surfaces.len(),
        scene.textures.len(),
        camera.width,
        camera.height
    );
    let single = poses(IMAGES);
    let parallel = poses(IMAGES * threads);
    for (mode, name) in [(Mode::Capture, "capture"), (Mode::Model, "model")] {
        let t = Instant::now();
        let renderer = Renderer::new(&scene, mode);
        println!(
            "{name:>7}: Renderer::new {:.2} s",
            t.elapsed().as_secs_f64()
        );
        // Warm-up; with RENDER_BENCH_OUT=dir, also saves it as dir/<mode>.png to look at.
        let first = renderer.render(&camera, &single[0], &[], 0);
        if let Some(dir) = std::env::var_os("RENDER_BENCH_OUT") {
            let path = std::path::Path::new(&dir).join(format!("{name}.png"));
            first.rgb.save(&path).expect("saving the bench image");
        }
        let one: Vec<f64> = (0..REPS)
            .map(|rep| {
                let t = Instant::now();
                for (i, pose) in single.iter().enumerate() {
                    std::hint::black_box(renderer.render(
                        &camera,
                        pose,
                        &[],
                        (rep * 1000 + i) as u64,
                    ));
                }
                single.len() as f64 / t.elapsed().as_secs_f64()
            })
            .collect();
        println!(
            "{name:>7}: 1 thread:   {:7.1} images/s (median of {REPS} x {} images)",
            median(one),
            single.len()
        );
        let all: Vec<f64> = (0..REPS)
            .map(|rep| {
                let t = Instant::now();
                parallel.par_iter().enumerate().for_each(|(i, pose)| {
                    std::hint::black_box(renderer.render(
                        &camera,
                        pose,
                        &[],
                        (rep * 1000 + i) as u64,
                    ));
                });
                parallel.len() as f64 / t.elapsed().as_secs_f64()
            })
            .collect();
        println!(
            "{name:>7}: {threads} threads:  {:7.1} images/s (median of {REPS} x {} images, rayon)",
            median(all),
            parallel.len()
        );
    }
}
