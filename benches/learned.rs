//! Throughput of the learned regressors at a small suite size on this machine: training and
//! inference images per second and analytic FLOPs per image (convolutions and dense layers,
//! 2 per multiply-add; training counted as 3x the forward pass), so GFLOP/s shows. Then one
//! small network on flex and ndarray (and tch, when built with it) side by side. On flex,
//! each backbone also trains on burn's own modules right after (the speed before the
//! project's kernels, learned/kernels, with today's build of gemm).
//!
//! `cargo bench --bench learned` (env: LEARNED_BENCH_WIDTH, LEARNED_BENCH_INPUT, LEARNED_BENCH_N,
//! LEARNED_BENCH_ONLY, LEARNED_BENCH_BACKEND: flex by default, or tch with `--features tch`).

use std::path::{Path, PathBuf};

use burn::tensor::{Device, Tensor};
use locbench::learned::backbone::BackboneKind;
use locbench::learned::kernels::use_burns_own_ops;
use locbench::learned::layers::count_flops;
use locbench::learned::{
    HeadKind, LearnedConfig, LossKind, Regressor, Target, TrainOptions, train,
};

fn env<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn images(dir: &Path, n: usize, side: usize) -> Vec<(PathBuf, Target)> {
    (0..n)
        .map(|i| {
            let img = image::RgbImage::from_fn(side as u32, side as u32, |x, y| {
                image::Rgb([
                    (x * 7 + i as u32 * 13) as u8,
                    (y * 5) as u8,
                    ((x ^ y) * 3) as u8,
                ])
            });
            let path = dir.join(format!("{i}.png"));
            img.save(&path).unwrap();
            let pose = locbench::geometry::Pose::new(
                nalgebra::Vector3::new(i as f64, (i % 3) as f64, 0.5),
                nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, i as f64 * 0.1),
            );
            (path, Target::Pose(pose))
        })
        .collect()
}

fn forward_flops(cfg: &LearnedConfig) -> u64 {
    let device = Device::flex();
    let m = Regressor::new(cfg, &device);
    let x = Tensor::<4>::zeros([1, 3, cfg.input[1], cfg.input[0]], &device);
    count_flops(|| m.forward(x, None)).1
}

fn run(cfg: &LearnedConfig, data: &[(PathBuf, Target)]) -> (f64, f64) {
    let (model, log) = train(cfg, data, &TrainOptions { quiet: true }).unwrap();
    let train_ips = log.epochs.last().unwrap().images_per_second;
    let paths: Vec<PathBuf> = data.iter().map(|(p, _)| p.clone()).collect();
    let _ = model
        .predict(&paths[..cfg.batch_size.min(paths.len())], cfg.batch_size)
        .unwrap();
    let p = model.predict(&paths, 16).unwrap();
    (train_ips, 1.0 / p.seconds_per_image)
}

fn main() {
    let width: f64 = env("LEARNED_BENCH_WIDTH", 0.25);
    let side: usize = env("LEARNED_BENCH_INPUT", 64);
    let n: usize = env("LEARNED_BENCH_N", 32);
    let backend: String = env("LEARNED_BENCH_BACKEND", "flex".to_string());
    let dir = tempfile::tempdir().unwrap();
    let data = images(dir.path(), n, side);
    let base = LearnedConfig {
        width,
        input: [side, side],
        epochs: 2,
        lr_decay_epochs: vec![],
        batch_size: 8,
        lr: 1e-4,
        validation_fraction: 0.0,
        head: HeadKind::Gelu,
        loss: LossKind::Static,
        backend: backend.clone(),
        ..Default::default()
    };
    println!(
        "learned bench: backend {backend}, width {width}, input {side}x{side}, {n} images, batch 8, {} threads",
        rayon::current_num_threads()
    );
    println!(
        "{:<16} {:>10} {:>10} {:>10} {:>12} {:>12} {:>14}",
        "backbone",
        "MFLOP/img",
        "train/s",
        "infer/s",
        "train GF/s",
        "infer GF/s",
        "burn ops train/s"
    );
    // LEARNED_BENCH_ONLY=vgg16 (a backbone name) times that one alone, e.g. under a profiler.
    let only = std::env::var("LEARNED_BENCH_ONLY").ok();
    for kind in BackboneKind::ALL
        .into_iter()
        .filter(|k| only.as_deref().is_none_or(|o| o == k.name()))
    {
        let cfg = LearnedConfig {
            backbone: kind,
            name: kind.name().into(),
            ..base.clone()
        };
        let flops = forward_flops(&cfg) as f64;
        let (t, i) = run(&cfg, &data);
        // The same training on burn's own modules (before the project's kernels), right after.
        let burn = (backend == "flex").then(|| {
            use_burns_own_ops(true);
            let (t, _) = run(&cfg, &data);
            use_burns_own_ops(false);
            format!("{t:>16.2}")
        });
        println!(
            "{:<16} {:>10.1} {:>10.2} {:>10.2} {:>12.2} {:>12.2} {}",
            kind.name(),
            flops / 1e6,
            t,
            i,
            3.0 * flops * t / 1e9,
            flops * i / 1e9,
            burn.unwrap_or_default()
        );
    }
    if only.is_some() {
        return;
    }
    side_by_side(&base, &data);
    println!("\nbackends, squeezeposenet at width {width}, {side}x{side}:");
    let backends: &[&str] = if cfg!(feature = "tch") {
        &["flex", "ndarray", "tch"]
    } else {
        &["flex", "ndarray"]
    };
    for &backend in backends {
        let cfg = LearnedConfig {
            backbone: BackboneKind::Squeezeposenet,
            head: HeadKind::Posenet,
            backend: backend.into(),
            ..base.clone()
        };
        let flops = forward_flops(&cfg) as f64;
        let (t, i) = run(&cfg, &data);
        println!(
            "{:<8} train {:>8.1} img/s ({:.2} GFLOP/s)  infer {:>8.1} img/s ({:.2} GFLOP/s)",
            backend,
            t,
            3.0 * flops * t / 1e9,
            i,
            flops * i / 1e9
        );
    }
}

/// Two trainings (VGG16 and ResNet18): one after the other on every thread, side by side
/// sharing the thread pool (how a suite's two workers run them), and side by side on one
/// thread each. Prints the wall time of each arrangement, so the scheduler's choice can be
/// checked on this machine.
fn side_by_side(base: &LearnedConfig, data: &[(PathBuf, Target)]) {
    let configs: Vec<LearnedConfig> = [BackboneKind::Vgg16, BackboneKind::Resnet18]
        .into_iter()
        .map(|kind| LearnedConfig {
            backbone: kind,
            name: kind.name().into(),
            ..base.clone()
        })
        .collect();
    let train_one = |cfg: &LearnedConfig| {
        train(cfg, data, &TrainOptions { quiet: true }).unwrap();
    };
    let timed = |f: &dyn Fn()| {
        let t = std::time::Instant::now();
        f();
        t.elapsed().as_secs_f64()
    };
    let pools: Vec<rayon::ThreadPool> = (0..2)
        .map(|_| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .unwrap()
        })
        .collect();
    let (mut after, mut shared, mut own) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..3 {
        after.push(timed(&|| configs.iter().for_each(train_one)));
        shared.push(timed(&|| {
            std::thread::scope(|s| {
                for cfg in &configs {
                    s.spawn(|| train_one(cfg));
                }
            })
        }));
        own.push(timed(&|| {
            std::thread::scope(|s| {
                for (cfg, pool) in configs.iter().zip(&pools) {
                    s.spawn(|| pool.install(|| train_one(cfg)));
                }
            })
        }));
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    println!("\ntwo trainings (vgg16, resnet18), seconds, median of 3:");
    println!(
        "one after the other, {} threads each   {:>7.2}",
        rayon::current_num_threads(),
        median(after)
    );
    println!(
        "side by side, sharing the pool         {:>7.2}",
        median(shared)
    );
    println!(
        "side by side, one thread each          {:>7.2}",
        median(own)
    );
}
