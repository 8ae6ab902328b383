//! Writes the atrium's (seed 7) and the quadrotor scene's (seed 3) large textures, rendered
//! atrium views (capture and model mode) and quadrotor samples as PNGs into a folder: a
//! development aid to look at, formerly `tests/scene.rs`'s ignored `dump_textures`, which
//! asserted nothing.
//!
//! `cargo run --release --example dump_textures -- <folder>` (`LOCBENCH_SCENE_DUMP` when no
//! argument is given).

use std::time::Instant;

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use locbench::geometry::{Camera, Pose};
use locbench::render::{Mode, Renderer};
use locbench::scene::{atrium, quadrotor};

fn main() {
    let Some(dir) = std::env::args_os()
        .nth(1)
        .or_else(|| std::env::var_os("LOCBENCH_SCENE_DUMP"))
    else {
        eprintln!("usage: cargo run --release --example dump_textures -- <folder>");
        std::process::exit(2);
    };
    let dir = std::path::PathBuf::from(dir);
    std::fs::create_dir_all(&dir).unwrap();
    let t0 = Instant::now();
    let atrium = atrium::build(7);
    eprintln!("atrium::build(7): {:.2} s", t0.elapsed().as_secs_f64());
    let s = &atrium;
    for (i, surface) in s.surfaces.iter().enumerate().take(5) {
        let t = &s.textures[surface.texture];
        locbench::scene::texture::write_png(t, &dir.join(format!("atrium_{i}.png")), i < 4)
            .unwrap();
    }
    for (i, t) in s.textures.iter().enumerate().skip(35) {
        if t.width * t.height >= 4096 {
            locbench::scene::texture::write_png(t, &dir.join(format!("atrium_tex{i}.png")), true)
                .unwrap();
        }
    }
    for (i, t) in s.textures.iter().enumerate().take(30) {
        locbench::scene::texture::write_png(t, &dir.join(format!("ped_{i}.png")), true).unwrap();
    }
    // Rendered views of the atrium (capture and model mode) and of quadrotor samples.
    let camera = Camera::from_hfov(640, 480, 60.0);
    let views: [([f64; 3], [f64; 3]); 11] = [
        ([17.0, 9.0, 1.6], [17.0, 36.0, 6.0]),
        ([17.0, 26.0, 1.6], [17.0, 0.0, 6.0]),
        ([10.0, 17.0, 1.6], [0.0, 17.0, 6.0]),
        ([24.0, 17.0, 1.6], [39.0, 17.0, 5.0]),
        ([30.0, 18.0, 10.0], [5.0, 18.0, 0.0]),
        ([6.5, 10.0, 1.6], [30.0, 30.0, 2.0]),
        ([12.0, 30.0, 1.5], [12.0, 36.0, 2.5]),
        ([28.0, 8.0, 9.0], [10.0, 28.0, 0.0]),
        ([22.0, 12.0, 1.6], [17.0, 17.5, 0.5]),
        ([29.0, 28.0, 1.6], [36.0, 20.0, 2.0]),
        ([20.0, 30.0, 14.0], [17.0, 5.0, 0.0]),
    ];
    let t0 = Instant::now();
    let capture = Renderer::new(s, Mode::Capture);
    let model = Renderer::new(s, Mode::Model);
    eprintln!("renderers ready in {:.1} s", t0.elapsed().as_secs_f64());
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    for (i, (eye, target)) in views.iter().enumerate() {
        let pose = Pose::look_at(Vector3::from(*eye), Vector3::from(*target), Vector3::z());
        let peds = atrium::pedestrians(s, &pose, 4, &mut rng);
        capture
            .render(&camera, &pose, &peds, i as u64)
            .rgb
            .save(dir.join(format!("view_{i}_capture.png")))
            .unwrap();
        model
            .render(&camera, &pose, &[], i as u64)
            .rgb
            .save(dir.join(format!("view_{i}_model.png")))
            .unwrap();
    }
    let t0 = Instant::now();
    let quad = quadrotor::build(3, quadrotor::Cuboid::Marked);
    eprintln!("quadrotor::build(3): {:.2} s", t0.elapsed().as_secs_f64());
    let q = &quad;
    let qr = Renderer::new(q, Mode::Capture);
    let qc = quadrotor::camera();
    for i in 0..8 {
        let smp = quadrotor::sample(q, i % 2 == 1, &mut rng);
        let mut img = qr.render(&qc, &smp.camera, &smp.dynamic, i as u64).rgb;
        if let Some((u, v)) = qc.project(&Vector3::new(smp.label.x, smp.label.y, smp.label.z)) {
            for d in -4i64..=4 {
                for (x, y) in [(u as i64 + d, v as i64), (u as i64, v as i64 + d)] {
                    if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
                        img.put_pixel(x as u32, y as u32, image::Rgb([255, 255, 0]));
                    }
                }
            }
        }
        img.save(dir.join(format!("quad_view_{i}_theta{:.0}.png", smp.label.theta_deg)))
            .unwrap();
    }
    for (i, t) in q.textures.iter().enumerate() {
        if t.width * t.height >= 4096 || i < 10 {
            locbench::scene::texture::write_png(t, &dir.join(format!("quad_tex{i}.png")), true)
                .unwrap();
        }
    }
}
