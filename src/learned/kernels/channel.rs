//! Per-channel affine and activation on contiguous f32 NCHW buffers, in one pass each way:
//! batch norm in training mode (statistics of the batch) or a bias, followed by none, ReLU,
//! ReLU6 or leaky ReLU. burn composes batch norm out of about ten passes forward and fifteen
//! backward, and a leaky ReLU out of three recorded ops.
//!
//! Sums run per plane in parallel, then per channel over the images in order, in f64, so
//! the figures do not depend on the thread count.

use rayon::prelude::*;

/// The activation after the affine map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Activation {
    Identity,
    Relu,
    Relu6,
    Leaky(f32),
}

impl Activation {
    fn apply(self, z: f32) -> f32 {
        match self {
            Activation::Identity => z,
            Activation::Relu => z.max(0.0),
            Activation::Relu6 => z.clamp(0.0, 6.0),
            Activation::Leaky(slope) => {
                if z >= 0.0 {
                    z
                } else {
                    slope * z
                }
            }
        }
    }
    /// The derivative at `z`, as burn's own ops take it at the kinks.
    fn slope(self, z: f32) -> f32 {
        match self {
            Activation::Identity => 1.0,
            Activation::Relu => (z > 0.0) as u8 as f32,
            Activation::Relu6 => (z > 0.0 && z < 6.0) as u8 as f32,
            Activation::Leaky(slope) => {
                if z >= 0.0 {
                    1.0
                } else {
                    slope
                }
            }
        }
    }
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

/// Per-channel sums of `f(channel, index in plane, value)` over every plane, the images
/// added in order.
fn channel_sums<const K: usize>(
    p: Planes,
    x: &[f32],
    f: impl Fn(usize, usize, f32) -> [f64; K] + Sync,
) -> Vec<[f64; K]> {
    let per_plane: Vec<[f64; K]> = x
        .par_chunks(p.plane)
        .enumerate()
        .map(|(i, plane)| {
            let c = i % p.channels;
            let mut sum = [0.0; K];
            for (j, &v) in plane.iter().enumerate() {
                let terms = f(c, i * p.plane + j, v);
                for k in 0..K {
                    sum[k] += terms[k];
                }
            }
            sum
        })
        .collect();
    let mut totals = vec![[0.0; K]; p.channels];
    for (i, s) in per_plane.iter().enumerate() {
        let t = &mut totals[i % p.channels];
        for k in 0..K {
            t[k] += s[k];
        }
    }
    totals
}

/// `y = act(scale[c] * x + shift[c])`.
fn affine_act(p: Planes, x: &[f32], scale: &[f32], shift: &[f32], act: Activation) -> Vec<f32> {
    let mut y = vec![0.0; p.len()];
    y.par_chunks_mut(p.plane)
        .zip(x.par_chunks(p.plane))
        .enumerate()
        .for_each(|(i, (out, src))| {
            let (a, b) = (scale[i % p.channels], shift[i % p.channels]);
            for (o, &v) in out.iter_mut().zip(src) {
                *o = act.apply(a * v + b);
            }
        });
    y
}

/// The scale and shift that batch norm with these statistics applies.
fn normalizing(stats: &Statistics, gamma: &[f32], beta: &[f32], epsilon: f64) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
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
    let mean: Vec<f64> = channel_sums(p, x, |_, _, v| [v as f64])
        .iter()
        .map(|s| s[0] / n)
        .collect();
    let variance: Vec<f32> = channel_sums(p, x, |c, _, v| [(v as f64 - mean[c]).powi(2)])
        .iter()
        .map(|s| (s[0] / n) as f32)
        .collect();
    let stats = Statistics {
        mean: mean.iter().map(|&m| m as f32).collect(),
        variance,
    };
    let (_, scale, shift) = normalizing(&stats, gamma, beta, epsilon);
    (affine_act(p, x, &scale, &shift, act), stats)
}

/// Gradients of [`batch_norm_forward`] with respect to `x`, `gamma` and `beta`.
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
    let local = |c: usize, i: usize, v: f32| {
        let g = dy[i] * act.slope(scale[c] * v + shift[c]);
        (g, (v - stats.mean[c]) * inv_std[c])
    };
    let sums = channel_sums(p, x, |c, i, v| {
        let (g, xhat) = local(c, i, v);
        [g as f64, (g * xhat) as f64]
    });
    let n = p.samples();
    let dbeta: Vec<f32> = sums.iter().map(|s| s[0] as f32).collect();
    let dgamma: Vec<f32> = sums.iter().map(|s| s[1] as f32).collect();
    let (mean_g, mean_gx): (Vec<f32>, Vec<f32>) = sums
        .iter()
        .map(|s| ((s[0] / n) as f32, (s[1] / n) as f32))
        .unzip();
    let mut dx = vec![0.0; p.len()];
    dx.par_chunks_mut(p.plane)
        .enumerate()
        .for_each(|(plane, out)| {
            let c = plane % p.channels;
            for (j, o) in out.iter_mut().enumerate() {
                let i = plane * p.plane + j;
                let (g, xhat) = local(c, i, x[i]);
                *o = scale[c] * (g - mean_g[c] - xhat * mean_gx[c]);
            }
        });
    (dx, dgamma, dbeta)
}

/// `act(x + bias[c])`.
pub fn bias_forward(p: Planes, x: &[f32], bias: &[f32], act: Activation) -> Vec<f32> {
    assert_eq!(x.len(), p.len());
    affine_act(p, x, &vec![1.0; p.channels], bias, act)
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
    let mut dx = vec![0.0; p.len()];
    dx.par_chunks_mut(p.plane)
        .zip(x.par_chunks(p.plane).zip(dy.par_chunks(p.plane)))
        .enumerate()
        .for_each(|(i, (out, (src, grad)))| {
            let b = bias[i % p.channels];
            for ((o, &v), &d) in out.iter_mut().zip(src).zip(grad) {
                *o = d * act.slope(v + b);
            }
        });
    let dbias = channel_sums(p, &dx, |_, _, v| [v as f64])
        .iter()
        .map(|s| s[0] as f32)
        .collect();
    (dx, dbias)
}
