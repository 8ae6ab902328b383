//! The project's flex training kernels (learned/kernels) against burn's own modules on the
//! same device: for each case of a convolution (stride 2, padding, groups, depthwise, 1 x 1,
//! 7 x 7, a batch of one, odd sizes) followed by batch norm or a bias and each activation,
//! the output, every gradient and the running statistics agree with burn's unfused path
//! within a stated tolerance. And the kernels give the same bits run to run and whatever
//! the thread count.

use burn::tensor::{Device, Distribution, Tensor};
use locbench::learned::layers::{Act, ConvBn, ConvSpec};

/// Relative to the largest magnitude of the reference: f32 sums taken in another order.
const TOLERANCE: f32 = 2e-4;

struct Case {
    name: &'static str,
    batch: usize,
    cin: usize,
    cout: usize,
    k: usize,
    stride: usize,
    groups: usize,
    side: [usize; 2],
}

#[rustfmt::skip]
const CASES: &[Case] = &[
    Case { name: "3x3", batch: 3, cin: 4, cout: 6, k: 3, stride: 1, groups: 1, side: [8, 8] },
    Case { name: "3x3 stride 2, odd sizes", batch: 2, cin: 3, cout: 5, k: 3, stride: 2, groups: 1, side: [9, 7] },
    Case { name: "1x1", batch: 2, cin: 6, cout: 4, k: 1, stride: 1, groups: 1, side: [5, 6] },
    Case { name: "1x1 stride 2", batch: 2, cin: 4, cout: 8, k: 1, stride: 2, groups: 1, side: [7, 8] },
    Case { name: "7x7 stride 2", batch: 2, cin: 3, cout: 4, k: 7, stride: 2, groups: 1, side: [11, 13] },
    Case { name: "groups", batch: 2, cin: 6, cout: 9, k: 3, stride: 1, groups: 3, side: [6, 5] },
    Case { name: "depthwise", batch: 2, cin: 5, cout: 5, k: 3, stride: 1, groups: 5, side: [7, 6] },
    Case { name: "depthwise 5x5 stride 2", batch: 2, cin: 4, cout: 4, k: 5, stride: 2, groups: 4, side: [9, 10] },
    Case { name: "images in chunks", batch: 5, cin: 3, cout: 4, k: 3, stride: 1, groups: 1, side: [20, 20] },
    Case { name: "one product per image", batch: 2, cin: 3, cout: 4, k: 3, stride: 1, groups: 1, side: [33, 34] },
    Case { name: "tiles of output rows", batch: 2, cin: 16, cout: 4, k: 3, stride: 1, groups: 1, side: [33, 34] },
    Case { name: "tiles of output rows, stride 2, groups", batch: 2, cin: 32, cout: 8, k: 3, stride: 2, groups: 2, side: [65, 64] },
    Case { name: "1x1, one product per image", batch: 2, cin: 4, cout: 6, k: 1, stride: 1, groups: 1, side: [32, 33] },
    Case { name: "batch of 1", batch: 1, cin: 3, cout: 4, k: 3, stride: 1, groups: 1, side: [5, 5] },
];

const ACTS: [Act; 4] = [Act::None, Act::Relu, Act::Relu6, Act::Leaky];

fn device() -> Device {
    Device::flex().autodiff()
}

/// burn's own modules, as `ConvBn::forward` runs them off flex.
fn burn_path(layer: &ConvBn, x: Tensor<4>) -> Tensor<4> {
    let y = layer.conv.forward(x);
    let y = match &layer.bn {
        Some(bn) => bn.forward(y),
        None => y,
    };
    Act::from_code(layer.act).apply(y)
}

fn values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_to_vec::<f32>().unwrap()
}

fn assert_close(what: &str, ours: Vec<f32>, reference: Vec<f32>) {
    assert_eq!(ours.len(), reference.len(), "{what}: lengths");
    let scale = reference.iter().fold(1e-3f32, |m, v| m.max(v.abs()));
    let worst = ours
        .iter()
        .zip(&reference)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(
        worst <= TOLERANCE * scale,
        "{what}: largest difference {worst:e} against a largest magnitude {scale:e}"
    );
}

fn running(layer: &ConvBn) -> (Vec<f32>, Vec<f32>) {
    let bn = layer.bn.as_ref().unwrap();
    (
        values(bn.running_mean.value_sync()),
        values(bn.running_var.value_sync()),
    )
}

fn check(case: &Case, bn: bool, act: Act) {
    let device = device();
    let what = format!("{} (bn {bn}, {act:?})", case.name);
    let layer = ConvSpec::new(case.cin, case.cout, case.k)
        .stride(case.stride)
        .groups(case.groups)
        .bn(bn)
        .act(act)
        .init(&device);
    // Relu6's kink at 6 is reached by scaling the input up.
    let spread = if act == Act::Relu6 { 8.0 } else { 1.0 };
    let shape = [case.batch, case.cin, case.side[0], case.side[1]];
    let x = Tensor::<4>::random(shape, Distribution::Normal(0.0, spread), &device).require_grad();

    let before = bn.then(|| running(&layer));
    let ours = layer.forward(x.clone());
    let after_ours = bn.then(|| running(&layer));
    let reference = burn_path(&layer, x.clone());
    let after_reference = bn.then(|| running(&layer));
    assert_eq!(ours.dims(), reference.dims(), "{what}: output shape");
    assert_close(
        &format!("{what}: output"),
        values(ours.clone()),
        values(reference.clone()),
    );

    // Each path moved the running statistics by momentum 0.1 toward its batch statistics.
    if let (Some(b), Some(o), Some(r)) = (before, after_ours, after_reference) {
        let batch = |from: &[f32], to: &[f32]| -> Vec<f32> {
            from.iter()
                .zip(to)
                .map(|(f, t)| (t - 0.9 * f) / 0.1)
                .collect()
        };
        assert_close(
            &format!("{what}: batch mean"),
            batch(&b.0, &o.0),
            batch(&o.0, &r.0),
        );
        assert_close(
            &format!("{what}: batch variance"),
            batch(&b.1, &o.1),
            batch(&o.1, &r.1),
        );
    }

    let upstream = Tensor::<4>::random(ours.dims(), Distribution::Normal(0.0, 1.0), &device);
    let g_ours = (ours * upstream.clone()).sum().backward();
    let g_ref = (reference * upstream).sum().backward();
    let grad = |t: &Tensor<4>, g| values(t.grad(g).unwrap());
    assert_close(
        &format!("{what}: input gradient"),
        grad(&x, &g_ours),
        grad(&x, &g_ref),
    );
    let w = layer.conv.weight.val();
    assert_close(
        &format!("{what}: weight gradient"),
        grad(&w, &g_ours),
        grad(&w, &g_ref),
    );
    let vectors: Vec<(&str, Tensor<1>)> = match &layer.bn {
        Some(bn) => vec![("gamma", bn.gamma.val()), ("beta", bn.beta.val())],
        None => vec![("bias", layer.conv.bias.as_ref().unwrap().val())],
    };
    for (name, v) in vectors {
        let (a, b) = (v.grad(&g_ours).unwrap(), v.grad(&g_ref).unwrap());
        assert_close(&format!("{what}: {name} gradient"), values(a), values(b));
    }
}

#[test]
fn every_case_agrees_with_burns_own_modules_forward_and_backward() {
    for case in CASES {
        for bn in [true, false] {
            for act in ACTS {
                check(case, bn, act);
            }
        }
    }
}

/// The output and the weight gradient of one layer, as bits.
fn run_once(layer: &ConvBn, x: &Tensor<4>) -> (Vec<u32>, Vec<u32>) {
    let y = layer.forward(x.clone());
    let grads = y.clone().powi_scalar(2).sum().backward();
    let w = layer.conv.weight.val().grad(&grads).unwrap();
    let bits = |t: Tensor<4>| values(t).iter().map(|v| v.to_bits()).collect();
    (bits(y), bits(w))
}

#[test]
fn the_kernels_give_the_same_bits_run_to_run_and_on_one_or_two_threads() {
    let device = device();
    // A plane small enough that the weight gradient batches images into chunks.
    for (side, k) in [(6, 3), (20, 3), (9, 1)] {
        let layer = ConvSpec::new(8, 16, k).init(&device);
        let x = Tensor::<4>::random([5, 8, side, side], Distribution::Normal(0.0, 1.0), &device);
        let first = run_once(&layer, &x);
        assert_eq!(first, run_once(&layer, &x), "side {side}: run to run");
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            assert_eq!(
                first,
                pool.install(|| run_once(&layer, &x)),
                "side {side}: {threads} threads"
            );
        }
    }
}

#[test]
fn off_flex_or_without_autodiff_the_layer_runs_burns_modules() {
    // Inference on plain flex takes burn's path: the same output as the modules themselves.
    let device = Device::flex();
    let layer = ConvSpec::new(3, 4, 3).init(&device);
    let x = Tensor::<4>::random([2, 3, 6, 6], Distribution::Normal(0.0, 1.0), &device);
    assert_eq!(
        values(layer.forward(x.clone())),
        values(burn_path(&layer, x))
    );
}
