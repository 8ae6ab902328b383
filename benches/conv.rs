//! Where a training step's convolution time goes, layer by layer (issue 33): for each
//! convolution of VGG16 and ResNet50 at the learned bench's setting (width 0.25, 64 x 64,
//! batch 8), the forward, the input gradient, the weight gradient and the batch norm (or
//! bias) with its activation, forward and backward together, each in milliseconds, for the
//! project's kernels (learned/kernels) and for burn-flex's own ops side by side.
//! `python3 benches/conv_torch.py` prints the same table for PyTorch.
//!
//! `cargo bench --bench conv` (env: CONV_BENCH_BATCH, CONV_BENCH_SIDE, CONV_BENCH_WIDTH,
//! CONV_BENCH_REPS).

use std::time::Instant;

use burn::backend::Flex;
use burn::backend::flex::FlexTensor;
use burn::backend::ops::ModuleOps;
use burn::tensor::TensorData;
use burn::tensor::ops::ConvOptions;
use locbench::learned::kernels::channel::{self, Activation, Planes};
use locbench::learned::kernels::conv::{self, ConvGeometry};

fn env<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// One convolution of a network: its shape, how often the network has it, and whether batch
/// norm (or a bias) follows it.
#[derive(Clone, Copy)]
struct Layer {
    cin: usize,
    cout: usize,
    k: usize,
    stride: usize,
    side: usize,
    count: usize,
    bn: bool,
}

fn scaled(c: usize, width: f64) -> usize {
    ((c as f64 * width).round() as usize).max(1)
}

fn vgg16(width: f64, side: usize) -> Vec<Layer> {
    let (mut layers, mut cin, mut side) = (Vec::new(), 3, side);
    for (c, n) in [(64, 2), (128, 2), (256, 3), (512, 3), (512, 3)] {
        let c = scaled(c, width);
        for _ in 0..n {
            layers.push(Layer {
                cin,
                cout: c,
                k: 3,
                stride: 1,
                side,
                count: 1,
                bn: false,
            });
            cin = c;
        }
        side /= 2;
    }
    layers
}

fn resnet50(width: f64, side: usize) -> Vec<Layer> {
    let stem = scaled(64, width);
    let mut layers = vec![Layer {
        cin: 3,
        cout: stem,
        k: 7,
        stride: 2,
        side,
        count: 1,
        bn: true,
    }];
    let (mut cin, mut side) = (stem, side / 4);
    for (stage, n) in [3, 4, 6, 3].into_iter().enumerate() {
        let c = scaled(64 << stage, width);
        let s = if stage > 0 { 2 } else { 1 };
        let after = side / s;
        let conv = |cin, cout, k, stride, side, count| Layer {
            cin,
            cout,
            k,
            stride,
            side,
            count,
            bn: true,
        };
        layers.push(conv(cin, c, 1, 1, side, 1));
        layers.push(conv(c, c, 3, s, side, 1));
        layers.push(conv(c, 4 * c, 1, 1, after, 1));
        layers.push(conv(cin, 4 * c, 1, s, side, 1));
        layers.push(conv(4 * c, c, 1, 1, after, n - 1));
        layers.push(conv(c, c, 3, 1, after, n - 1));
        layers.push(conv(c, 4 * c, 1, 1, after, n - 1));
        cin = 4 * c;
        side = after;
    }
    layers
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time_ms<T>(reps: usize, mut f: impl FnMut() -> T) -> f64 {
    std::hint::black_box(f());
    median(
        (0..reps)
            .map(|_| {
                let t = Instant::now();
                std::hint::black_box(f());
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect(),
    )
}

fn random(n: usize, seed: u32) -> Vec<f32> {
    (0..n)
        .map(|i| {
            ((i as u32).wrapping_mul(2654435761).wrapping_add(seed) >> 8) as f32 / (1 << 24) as f32
                - 0.5
        })
        .collect()
}

fn flex(values: &[f32], shape: Vec<usize>) -> FlexTensor {
    FlexTensor::from_data(TensorData::new(values.to_vec(), shape))
}

/// [forward, input gradient, weight gradient, norm] in ms: ours, then burn-flex's.
fn measure(l: Layer, batch: usize, reps: usize) -> ([f64; 4], [f64; 4]) {
    let p = l.k / 2;
    let g = ConvGeometry::new(
        [batch, l.cin, l.side, l.side],
        [l.cout, l.cin, l.k, l.k],
        [l.stride; 2],
        [(p, p); 2],
        [1, 1],
        1,
    );
    let (x, w, dy) = (
        random(g.input_len(), 1),
        random(g.weight_len(), 2),
        random(g.output_len(), 3),
    );
    let planes = Planes {
        batch,
        channels: l.cout,
        plane: g.output[0] * g.output[1],
    };
    let (gamma, beta) = (vec![1.0; l.cout], vec![0.0; l.cout]);
    let ours = [
        time_ms(reps, || conv::forward(&g, &x, &w)),
        time_ms(reps, || conv::input_grad(&g, &w, &dy)),
        time_ms(reps, || conv::weight_grad(&g, &x, &dy)),
        time_ms(reps, || {
            if l.bn {
                let (_, stats) =
                    channel::batch_norm_forward(planes, &dy, &gamma, &beta, 1e-5, Activation::Relu);
                channel::batch_norm_backward(
                    planes,
                    &dy,
                    &gamma,
                    &beta,
                    &stats,
                    1e-5,
                    Activation::Relu,
                    &dy,
                )
                .0
            } else {
                let _ = channel::bias_forward(planes, &dy, &beta, Activation::Relu);
                channel::bias_backward(planes, &dy, &beta, Activation::Relu, &dy).0
            }
        }),
    ];
    let xs = flex(&x, vec![batch, l.cin, l.side, l.side]);
    let ws = flex(&w, vec![l.cout, l.cin, l.k, l.k]);
    let dys = flex(&dy, vec![batch, l.cout, g.output[0], g.output[1]]);
    let options = || ConvOptions::new([l.stride; 2], [p; 2], [1, 1], 1);
    let (gs, bs) = (flex(&gamma, vec![l.cout]), flex(&beta, vec![l.cout]));
    let burn = [
        time_ms(reps, || {
            Flex::conv2d(xs.clone(), ws.clone(), None, options())
        }),
        time_ms(reps, || {
            Flex::conv2d_x_backward(xs.clone(), ws.clone(), dys.clone(), options())
        }),
        time_ms(reps, || {
            Flex::conv2d_weight_backward(xs.clone(), ws.clone(), dys.clone(), options())
        }),
        if l.bn {
            time_ms(reps, || {
                let t = Flex::batch_norm_train(dys.clone(), gs.clone(), bs.clone(), 1e-5);
                Flex::batch_norm_train_backward(
                    dys.clone(),
                    gs.clone(),
                    t.mean,
                    t.variance,
                    1e-5,
                    dys.clone(),
                )
                .x_grad
            })
        } else {
            0.0
        },
    ];
    (ours, burn)
}

fn main() {
    let batch = env("CONV_BENCH_BATCH", 8);
    let side = env("CONV_BENCH_SIDE", 64);
    let width = env("CONV_BENCH_WIDTH", 0.25);
    let reps = env("CONV_BENCH_REPS", 7);
    println!(
        "conv bench: width {width}, {side}x{side}, batch {batch}, {} threads, median of {reps}; ms per layer (times its count)",
        rayon::current_num_threads()
    );
    println!(
        "columns: forward, input gradient, weight gradient, batch norm or bias with ReLU (forward + backward)"
    );
    for (name, layers) in [
        ("vgg16", vgg16(width, side)),
        ("resnet50", resnet50(width, side)),
    ] {
        println!("\n{name}");
        println!(
            "{:>5} {:>5} {:>2} {:>2} {:>4} {:>3} | {:>7} {:>7} {:>7} {:>7} | {:>7} {:>7} {:>7} {:>7}",
            "cin",
            "cout",
            "k",
            "s",
            "side",
            "n",
            "fwd",
            "dx",
            "dw",
            "norm",
            "burn fwd",
            "dx",
            "dw",
            "norm"
        );
        let (mut ours_total, mut burn_total) = ([0.0; 4], [0.0; 4]);
        for l in layers.into_iter().filter(|l| l.count > 0) {
            let (ours, burn) = measure(l, batch, reps);
            let n = l.count as f64;
            for i in 0..4 {
                ours_total[i] += n * ours[i];
                burn_total[i] += n * burn[i];
            }
            let f = |v: [f64; 4]| v.map(|t| format!("{:>7.2}", n * t)).join(" ");
            println!(
                "{:>5} {:>5} {:>2} {:>2} {:>4} {:>3} | {} | {}",
                l.cin,
                l.cout,
                l.k,
                l.stride,
                l.side,
                l.count,
                f(ours),
                f(burn)
            );
        }
        let f = |v: [f64; 4]| v.map(|t| format!("{t:>7.1}")).join(" ");
        println!("{:>27} | {} | {}", "total", f(ours_total), f(burn_total));
        println!(
            "{name}: ours {:.1} ms, burn-flex {:.1} ms per step of these layers",
            ours_total.iter().sum::<f64>(),
            burn_total.iter().sum::<f64>()
        );
    }
}
