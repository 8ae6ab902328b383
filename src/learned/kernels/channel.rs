//! Per-channel affine and activation on contiguous f32 NCHW buffers, as one op each way:
//! batch norm in training mode (statistics of the batch) or a bias, followed by none, ReLU,
//! ReLU6 or leaky ReLU, in three passes forward and three backward. burn composes batch norm
//! out of about ten passes forward and fifteen backward, and a leaky ReLU out of three
//! recorded ops.
//!
//! Sums run per channel in parallel, over the images in order, in f32 lanes then f64, so the
//! figures do not depend on the thread count.

use rayon::prelude::*;

/// The activation after the affine map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Activation {
    Identity,
    Relu,
    Relu6,
    Leaky(f32),
}

/// `[n, c, h * w]` of a buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Planes {
    pub batch: usize,
    pub channels: usize,
    pub plane: usize,
}

impl Planes {
    fn len(&self) -> usize {
        self.batch * self.channels * self.plane
    }
    fn samples(&self) -> f64 {
        (self.batch * self.plane) as f64
    }
}

/// A batch's statistics per channel: the mean and the biased variance (what burn's
/// `batch_norm_train` returns and its running statistics take).
#[derive(Debug, Clone, PartialEq)]
pub struct Statistics {
    pub mean: Vec<f32>,
    pub variance: Vec<f32>,
}

/// Elements a parallel task takes at least: small planes are grouped.
const MIN_TASK: usize = 1 << 14;

/// `sum(f(a[i], b[i]))` in eight f32 lanes, so that it vectorizes, then f64.
#[inline(always)]
fn lane_sum(a: &[f32], b: &[f32], f: impl Fn(f32, f32) -> f32) -> f64 {
    let mut lanes = [0.0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..8 {
            lanes[l] += f(x[l], y[l]);
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(&x, &y)| f(x, y) as f64).sum();
    lanes.iter().map(|&v| v as f64).sum::<f64>() + tail
}

/// Per-channel `sum(f(c, a[i], b[i]))` over the channel's planes, the images in order.
fn channel_sums(
    p: Planes,
    a: &[f32],
    b: &[f32],
    f: impl Fn(usize, f32, f32) -> f32 + Sync,
) -> Vec<f64> {
    (0..p.channels)
        .into_par_iter()
        .with_min_len((MIN_TASK / (p.batch * p.plane).max(1)).max(1))
        .map(|c| {
            (0..p.batch)
                .map(|n| {
                    let at = (n * p.channels + c) * p.plane..(n * p.channels + c + 1) * p.plane;
                    lane_sum(&a[at.clone()], &b[at], |x, y| f(c, x, y))
                })
                .sum()
        })
        .collect()
}

/// `out[i] = f(c, out[i], x[i])` over every plane `(n, c)`.
fn each_plane(p: Planes, out: &mut [f32], x: &[f32], f: impl Fn(usize, &mut [f32], &[f32]) + Sync) {
    out.par_chunks_mut(p.plane)
        .zip(x.par_chunks(p.plane))
        .with_min_len((MIN_TASK / p.plane.max(1)).max(1))
        .enumerate()
        .for_each(|(plane, (dst, src))| f(plane % p.channels, dst, src));
}

/// `out = act(a * x + b)`, the activation chosen outside the loop so that it vectorizes.
fn affine(act: Activation, out: &mut [f32], x: &[f32], a: f32, b: f32) {
    let pairs = out.iter_mut().zip(x);
    match act {
        Activation::Identity => pairs.for_each(|(o, &v)| *o = a * v + b),
        Activation::Relu => pairs.for_each(|(o, &v)| *o = (a * v + b).max(0.0)),
        Activation::Relu6 => pairs.for_each(|(o, &v)| *o = (a * v + b).clamp(0.0, 6.0)),
        Activation::Leaky(s) => pairs.for_each(|(o, &v)| {
            let z = a * v + b;
            *o = if z >= 0.0 { z } else { s * z }
        }),
    }
}

/// `grad = grad * act'(a * x + b)`, in place.
fn gate(act: Activation, grad: &mut [f32], x: &[f32], a: f32, b: f32) {
    let pairs = grad.iter_mut().zip(x);
    match act {
        Activation::Identity => {}
        Activation::Relu => pairs.for_each(|(g, &v)| *g = if a * v + b > 0.0 { *g } else { 0.0 }),
        Activation::Relu6 => pairs.for_each(|(g, &v)| {
            let z = a * v + b;
            *g = if z > 0.0 && z < 6.0 { *g } else { 0.0 }
        }),
        Activation::Leaky(s) => {
            pairs.for_each(|(g, &v)| *g *= if a * v + b >= 0.0 { 1.0 } else { s })
        }
    }
}

/// The scale and shift that batch norm with these statistics applies, and 1 / std.
fn normalizing(
    stats: &Statistics,
    gamma: &[f32],
    beta: &[f32],
    epsilon: f64,
) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
    let inv_std: Vec<f32> = stats
        .variance
        .iter()
        .map(|&v| (1.0 / (v as f64 + epsilon).sqrt()) as f32)
        .collect();
    let scale: Vec<f32> = gamma.iter().zip(&inv_std).map(|(g, s)| g * s).collect();
    let shift = beta
        .iter()
        .zip(&stats.mean)
        .zip(&scale)
        .map(|((b, m), a)| b - m * a)
        .collect();
    (inv_std, scale, shift)
}

/// Batch norm with the batch's statistics, then `act`. Returns the output and the statistics.
pub fn batch_norm_forward(
    p: Planes,
    x: &[f32],
    gamma: &[f32],
    beta: &[f32],
    epsilon: f64,
    act: Activation,
) -> (Vec<f32>, Statistics) {
    assert_eq!(x.len(), p.len());
    let n = p.samples();
    let mean: Vec<f32> = channel_sums(p, x, x, |_, v, _| v)
        .iter()
        .map(|s| (s / n) as f32)
        .collect();
    let variance: Vec<f32> = channel_sums(p, x, x, |c, v, _| (v - mean[c]) * (v - mean[c]))
        .iter()
        .map(|s| (s / n) as f32)
        .collect();
    let stats = Statistics { mean, variance };
    let (_, scale, shift) = normalizing(&stats, gamma, beta, epsilon);
    let mut y = vec![0.0; p.len()];
    each_plane(p, &mut y, x, |c, out, src| {
        affine(act, out, src, scale[c], shift[c])
    });
    (y, stats)
}

/// Gradients of [`batch_norm_forward`] with respect to `x`, `gamma` and `beta`.
#[allow(clippy::too_many_arguments)]
pub fn batch_norm_backward(
    p: Planes,
    x: &[f32],
    gamma: &[f32],
    beta: &[f32],
    stats: &Statistics,
    epsilon: f64,
    act: Activation,
    dy: &[f32],
) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
    assert_eq!((x.len(), dy.len()), (p.len(), p.len()));
    let (inv_std, scale, shift) = normalizing(stats, gamma, beta, epsilon);
    // g = dy * act'(z), the gradient at the normalized and shifted value.
    let mut dx = dy.to_vec();
    each_plane(p, &mut dx, x, |c, g, src| {
        gate(act, g, src, scale[c], shift[c])
    });
    let mean = &stats.mean;
    let dbeta: Vec<f32> = channel_sums(p, &dx, x, |_, g, _| g)
        .iter()
        .map(|&s| s as f32)
        .collect();
    let dgamma: Vec<f32> = channel_sums(p, &dx, x, |c, g, v| g * (v - mean[c]) * inv_std[c])
        .iter()
        .map(|&s| s as f32)
        .collect();
    let n = p.samples() as f32;
    each_plane(p, &mut dx, x, |c, g, src| {
        let (mg, mgx, s, m, k) = (dbeta[c] / n, dgamma[c] / n, inv_std[c], mean[c], scale[c]);
        g.iter_mut()
            .zip(src)
            .for_each(|(d, &v)| *d = k * (*d - mg - (v - m) * s * mgx));
    });
    (dx, dgamma, dbeta)
}

/// `act(x + bias[c])`.
pub fn bias_forward(p: Planes, x: &[f32], bias: &[f32], act: Activation) -> Vec<f32> {
    assert_eq!(x.len(), p.len());
    let mut y = vec![0.0; p.len()];
    each_plane(p, &mut y, x, |c, out, src| {
        affine(act, out, src, 1.0, bias[c])
    });
    y
}

/// Gradients of [`bias_forward`] with respect to `x` and `bias`.
pub fn bias_backward(
    p: Planes,
    x: &[f32],
    bias: &[f32],
    act: Activation,
    dy: &[f32],
) -> (Vec<f32>, Vec<f32>) {
    assert_eq!((x.len(), dy.len()), (p.len(), p.len()));
    let mut dx = dy.to_vec();
    each_plane(p, &mut dx, x, |c, g, src| gate(act, g, src, 1.0, bias[c]));
    let dbias = channel_sums(p, &dx, &dx, |_, g, _| g)
        .iter()
        .map(|&s| s as f32)
        .collect();
    (dx, dbias)
}
