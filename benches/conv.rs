//! Where training time goes in 3 x 3 convolutions (issue 13): burn's `conv2d` on flex (or tch)
//! against the same convolution written as shifted slices of the padded input (im2col)
//! and one matrix product, forward and backward, on VGG16's layers at the learned bench's
//! setting (width 0.25, 64 x 64, batch 8). Both give the same output (checked); the times
//! are medians of side-by-side runs, so their ratio holds on a busy machine.
//!
//! It also prints conv2d's forward alone and the GFLOP/s of each (2 per multiply-add;
//! forward + backward counted as 3x the forward), to show which pass loses.
//!
//! `cargo bench --bench conv` (env: CONV_BENCH_BATCH, CONV_BENCH_REPS, CONV_BENCH_BACKEND: flex
//! by default, or tch with `--features tch`).

use std::time::Instant;

use burn::tensor::module::conv2d;
use burn::tensor::ops::{ConvOptions, PadMode};
use burn::tensor::{Distribution, Tensor};

fn env(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// 3 x 3, stride 1, padding 1, as im2col by shifted slices: `w` is [cout, 9 cin] with
/// column (ky * 3 + kx) * cin + ci.
fn conv3x3_slices(x: Tensor<4>, w: Tensor<2>, b: Tensor<1>) -> Tensor<4> {
    let [n, c, h, wd] = x.dims();
    let cout = w.dims()[0];
    let padded = x.pad((1, 1, 1, 1), PadMode::Constant(0.0));
    let mut shifted = Vec::with_capacity(9);
    for ky in 0..3 {
        for kx in 0..3 {
            shifted.push(padded.clone().slice([0..n, 0..c, ky..ky + h, kx..kx + wd]));
        }
    }
    let cols = Tensor::cat(shifted, 1) // [n, 9c, h, w]
        .swap_dims(0, 1)
        .reshape([9 * c, n * h * wd]);
    let y = w.matmul(cols) + b.reshape([cout, 1]);
    y.reshape([cout, n, h, wd]).swap_dims(0, 1)
}

/// The [cout, cin, 3, 3] kernel as `conv3x3_slices` takes it.
fn as_columns(w: Tensor<4>) -> Tensor<2> {
    let [cout, cin, _, _] = w.dims();
    w.permute([0, 2, 3, 1]).reshape([cout, 9 * cin])
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let batch = env("CONV_BENCH_BATCH", 8);
    let reps = env("CONV_BENCH_REPS", 7);
    let backend = std::env::var("CONV_BENCH_BACKEND").unwrap_or_else(|_| "flex".into());
    let plain = locbench::learned::device_for(&backend).unwrap();
    let device = plain.clone().autodiff();
    // VGG16's convolutions at width 0.25 on a 64 x 64 input: (cin, cout, side).
    let layers = [
        (3, 16, 64),
        (16, 16, 64),
        (16, 32, 32),
        (32, 32, 32),
        (32, 64, 16),
        (64, 64, 16),
        (64, 64, 16),
        (64, 128, 8),
        (128, 128, 8),
        (128, 128, 8),
        (128, 128, 4),
        (128, 128, 4),
        (128, 128, 4),
    ];
    println!(
        "conv bench: 3x3 convolutions of VGG16 at width 0.25 on {backend}, batch {batch}, forward + backward, {} threads, median of {reps}",
        rayon::current_num_threads()
    );
    println!(
        "{:>5} {:>5} {:>5} {:>12} {:>12} {:>7} {:>10} {:>8} {:>8} {:>8}",
        "cin",
        "cout",
        "side",
        "conv2d ms",
        "slices ms",
        "ratio",
        "max |diff|",
        "fwd ms",
        "fwd GF/s",
        "f+b GF/s"
    );
    let (mut total_conv, mut total_slices, mut forwards, mut flops) = (0.0, 0.0, 0.0, 0.0);
    for (cin, cout, side) in layers {
        let x = Tensor::<4>::random(
            [batch, cin, side, side],
            Distribution::Normal(0.0, 1.0),
            &device,
        );
        let w = Tensor::<4>::random([cout, cin, 3, 3], Distribution::Normal(0.0, 0.1), &device);
        let b = Tensor::<1>::random([cout], Distribution::Normal(0.0, 0.1), &device);
        let options = || ConvOptions::new([1, 1], [1, 1], [1, 1], 1);
        let reference = conv2d(x.clone(), w.clone(), Some(b.clone()), options());
        let ours = conv3x3_slices(x.clone(), as_columns(w.clone()), b.clone());
        let diff: f32 = (reference - ours).abs().max().into_scalar();
        let time = |f: &dyn Fn() -> Tensor<4>| {
            median(
                (0..reps)
                    .map(|_| {
                        let t = Instant::now();
                        let _grads = f().sum().backward();
                        t.elapsed().as_secs_f64() * 1e3
                    })
                    .collect(),
            )
        };
        let xg = x.require_grad();
        let wg = w.require_grad();
        let bg = b.require_grad();
        let (mut a_ms, mut b_ms) = (Vec::new(), Vec::new());
        // Interleaved, so that both see the same load.
        for _ in 0..2 {
            a_ms.push(time(&|| {
                conv2d(xg.clone(), wg.clone(), Some(bg.clone()), options())
            }));
            b_ms.push(time(&|| {
                conv3x3_slices(xg.clone(), as_columns(wg.clone()), bg.clone())
            }));
        }
        let (a, s) = (median(a_ms), median(b_ms));
        // burn's conv2d forward alone, without the graph.
        let (xp, wp, bp) = (
            Tensor::<4>::random(
                [batch, cin, side, side],
                Distribution::Normal(0.0, 1.0),
                &plain,
            ),
            Tensor::<4>::random([cout, cin, 3, 3], Distribution::Normal(0.0, 0.1), &plain),
            Tensor::<1>::random([cout], Distribution::Normal(0.0, 0.1), &plain),
        );
        let forward = median(
            (0..reps)
                .map(|_| {
                    let t = Instant::now();
                    let y = conv2d(xp.clone(), wp.clone(), Some(bp.clone()), options());
                    let _ = y.into_data();
                    t.elapsed().as_secs_f64() * 1e3
                })
                .collect(),
        );
        let gflop = 2.0 * (batch * cout * cin * 9 * side * side) as f64 / 1e9;
        forwards += forward;
        flops += gflop;
        total_conv += a;
        total_slices += s;
        println!(
            "{cin:>5} {cout:>5} {side:>5} {a:>12.2} {s:>12.2} {:>7.2} {diff:>10.2e} {forward:>8.2} {:>8.1} {:>8.1}",
            a / s,
            gflop / forward * 1e3,
            3.0 * gflop / a * 1e3
        );
    }
    println!(
        "total {:>29.1} {:>12.1} {:>7.2}  (conv2d / slices: above 1, slices are faster)",
        total_conv,
        total_slices,
        total_conv / total_slices
    );
    println!(
        "conv2d: forward {forwards:.1} ms ({:.1} GFLOP/s), forward + backward {total_conv:.1} ms ({:.1} GFLOP/s counting 3x the forward)",
        flops / forwards * 1e3,
        3.0 * flops / total_conv * 1e3
    );
}
