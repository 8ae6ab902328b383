//! Renderer throughput on the synthetic atrium: images per second for each mode and capture
//! condition (at each split's camera), on one thread and with rayon over all cores, at poses and
//! with pedestrians taken from the atrium's own plan (Real for the training day's capture,
//! the medium sequence for the other conditions, Diverge for model mode). Each line gives
//! its speed relative to the training day's capture, measured in the same run.
//! `cargo bench --bench render`; prints medians over `REPS` repetitions.

use std::time::Instant;

use locbench::data::generate::atrium::{AtriumConfig, Capture};
use locbench::render::{Light, Mode, Renderer};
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
    let mut config = AtriumConfig::default();
    for (name, light, wet) in [
        ("overcast", Light::Overcast, false),
        ("dusk", Light::Dusk, false),
        ("night", Light::Night, false),
        ("wet", Light::Overcast, true),
    ] {
        let c = Capture {
            light,
            wet,
            ..Capture::another_day()
        };
        config.conditions.insert(name.to_string(), c);
    }
    let main_camera = config.camera();
    let split_cameras = config.split_cameras();
    let (plan, setups) = config.plan(&scene, seed);
    let mut cases = vec![
        ("capture, training day".to_string(), "real".to_string()),
        ("capture, another day".to_string(), "medium".to_string()),
    ];
    for name in config.conditions.keys() {
        cases.push((format!("capture, {name}"), format!("medium@{name}")));
    }
    cases.push(("model".to_string(), "diverge-medium".to_string()));
    let mut reference = None;
    for (label, split) in cases {
        let frames: Vec<_> = plan
            .iter()
            .filter(|f| f.split == split)
            .step_by(7)
            .take(IMAGES)
            .collect();
        let first = frames[0];
        // The split's own camera where it has one (the default sequences' video camera).
        let camera = split_cameras.get(&split).unwrap_or(&main_camera);
        let start = Instant::now();
        let renderer = match first.mode {
            Mode::Model => Renderer::new(&scene, Mode::Model),
            Mode::Capture => {
                let setup = &setups[first.capture];
                let scene = setup.scene.as_ref().unwrap_or(&scene);
                Renderer::with_conditions(scene, Mode::Capture, &setup.conditions)
            }
        };
        let prepare = start.elapsed().as_secs_f64();
        let run = |parallel: bool| {
            let times: Vec<f64> = (0..REPS)
                .map(|_| {
                    let start = Instant::now();
                    let render = |f: &&&locbench::data::generate::PlannedFrame| {
                        std::hint::black_box(renderer.render(camera, &f.pose, &f.dynamic, f.seed));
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
        let base = *reference.get_or_insert(one);
        println!(
            "{label}: prepare {prepare:.2} s; {one:.1} images/s on 1 thread ({:.2}x the training day's), {all:.1} images/s on {} threads ({:.2}x), {} x {}{}, {} images x {REPS} reps, median",
            one / base,
            rayon::current_num_threads(),
            all / one,
            camera.width,
            camera.height,
            if camera.has_distortion() {
                " with distortion"
            } else {
                ""
            },
            frames.len()
        );
    }
}
