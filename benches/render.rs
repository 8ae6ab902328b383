//! Renderer throughput on the synthetic atrium: images per second at 640 x 480 for each
//! mode, on one thread and with rayon over all cores, at poses and with pedestrians taken
//! from the atrium's own plan (Real for capture, Diverge for model).
//! `cargo bench --bench render`; prints medians over `REPS` repetitions.

use std::time::Instant;

use locbench::data::generate::atrium::AtriumConfig;
use locbench::render::{Mode, Renderer};
use locbench::scene::atrium;
use rayon::prelude::*;

const REPS: usize = 5;
const IMAGES: usize = 16;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn main() {
    let seed = 2018;
    let start = Instant::now();
    let scene = atrium::build(seed);
    println!(
        "atrium scene: {} surfaces, {} textures, built in {:.2} s",
        scene.surfaces.len(),
        scene.textures.len(),
        start.elapsed().as_secs_f64()
    );
    let config = AtriumConfig::default();
    let camera = config.camera();
    let plan = config.plan(&scene, seed);
    for (mode, split) in [(Mode::Capture, "real"), (Mode::Model, "diverge-medium")] {
        let start = Instant::now();
        let renderer = Renderer::new(&scene, mode);
        let prepare = start.elapsed().as_secs_f64();
        let frames: Vec<_> = plan
            .iter()
            .filter(|f| f.split == split)
            .step_by(37)
            .take(IMAGES)
            .collect();
        let run = |parallel: bool| {
            let times: Vec<f64> = (0..REPS)
                .map(|_| {
                    let start = Instant::now();
                    let render = |f: &&&locbench::data::generate::PlannedFrame| {
                        std::hint::black_box(renderer.render(&camera, &f.pose, &f.dynamic, f.seed));
                    };
                    if parallel {
                        frames.par_iter().for_each(|f| render(&f))
                    } else {
                        frames.iter().for_each(|f| render(&f))
                    }
                    frames.len() as f64 / start.elapsed().as_secs_f64()
                })
                .collect();
            median(times)
        };
        let one = run(false);
        let all = run(true);
        println!(
            "{mode:?}: prepare {prepare:.2} s; {one:.1} images/s on 1 thread, {all:.1} images/s on {} threads ({:.2}x), 640 x 480, {} images x {REPS} reps, median",
            rayon::current_num_threads(),
            all / one,
            frames.len()
        );
    }
}
