//! Small building blocks shared by the backbones: convolution + optional batch norm +
//! activation, dense layers, pooling, and an analytic FLOP counter.

use std::cell::Cell;

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::pool::{MaxPool2d, MaxPool2dConfig};
use burn::nn::{BatchNorm, BatchNormConfig, Initializer, Linear, LinearConfig, PaddingConfig2d};
use burn::tensor::module::adaptive_avg_pool2d;
use burn::tensor::{Device, Tensor, activation};

use super::kernels::{Activation, conv_norm_act};

thread_local! {
    static FLOPS: Cell<Option<u64>> = const { Cell::new(None) };
}

/// Runs `f` and returns the multiply-add FLOPs (2 per MAC) of every convolution and dense
/// layer it went through, counted from the layer shapes (activations, norms and pools are
/// not counted: they are a few percent at most).
pub fn count_flops<T>(f: impl FnOnce() -> T) -> (T, u64) {
    FLOPS.with(|c| c.set(Some(0)));
    let out = f();
    let n = FLOPS.with(|c| c.replace(None)).unwrap_or(0);
    (out, n)
}

fn add_flops(n: u64) {
    FLOPS.with(|c| {
        if let Some(v) = c.get() {
            c.set(Some(v + n));
        }
    });
}

/// Channels scaled by the width multiplier, at least `min`.
pub fn scaled(channels: usize, width: f64, min: usize) -> usize {
    ((channels as f64 * width).round() as usize).max(min)
}

/// The negative slope of every leaky ReLU.
const LEAKY_SLOPE: f32 = 0.1;

/// The activation after a convolution. Stored as a plain code in modules.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Act {
    None,
    Relu,
    Relu6,
    Leaky,
    Gelu,
}

impl Act {
    pub fn code(self) -> u8 {
        match self {
            Act::None => 0,
            Act::Relu => 1,
            Act::Relu6 => 2,
            Act::Leaky => 3,
            Act::Gelu => 4,
        }
    }
    pub fn from_code(c: u8) -> Act {
        match c {
            1 => Act::Relu,
            2 => Act::Relu6,
            3 => Act::Leaky,
            4 => Act::Gelu,
            _ => Act::None,
        }
    }
    /// The same activation as the flex kernels take it; `None` for those they lack.
    fn kernel(self) -> Option<Activation> {
        match self {
            Act::None => Some(Activation::Identity),
            Act::Relu => Some(Activation::Relu),
            Act::Relu6 => Some(Activation::Relu6),
            Act::Leaky => Some(Activation::Leaky(LEAKY_SLOPE)),
            Act::Gelu => None,
        }
    }
    pub fn apply<const D: usize>(self, x: Tensor<D>) -> Tensor<D> {
        match self {
            Act::None => x,
            Act::Relu => activation::relu(x),
            Act::Relu6 => activation::relu6(x),
            Act::Leaky => activation::leaky_relu(x, LEAKY_SLOPE as f64),
            Act::Gelu => activation::gelu(x),
        }
    }
}

/// Convolution, optional batch norm, activation.
#[derive(Module, Debug)]
pub struct ConvBn {
    pub conv: Conv2d,
    pub bn: Option<BatchNorm>,
    pub act: u8,
}

/// Options of a [`ConvBn`].
#[derive(Debug, Clone, Copy)]
pub struct ConvSpec {
    pub cin: usize,
    pub cout: usize,
    pub k: usize,
    pub stride: usize,
    pub padding: usize,
    pub groups: usize,
    pub bn: bool,
    pub act: Act,
}

impl ConvSpec {
    pub fn new(cin: usize, cout: usize, k: usize) -> Self {
        ConvSpec {
            cin,
            cout,
            k,
            stride: 1,
            padding: k / 2,
            groups: 1,
            bn: true,
            act: Act::Relu,
        }
    }
    pub fn stride(mut self, s: usize) -> Self {
        self.stride = s;
        self
    }
    pub fn padding(mut self, p: usize) -> Self {
        self.padding = p;
        self
    }
    pub fn groups(mut self, g: usize) -> Self {
        self.groups = g;
        self
    }
    pub fn bn(mut self, bn: bool) -> Self {
        self.bn = bn;
        self
    }
    pub fn act(mut self, act: Act) -> Self {
        self.act = act;
        self
    }
    /// He initialization (normal, gain sqrt 2, fan in) for a ReLU-family conv without batch
    /// norm; burn's default otherwise. Burn's default (PyTorch's: variance 1 / (3 fan_in))
    /// divides the signal's variance by 6 at every ReLU layer, so a plain stack such as
    /// VGG16 (13 convs) or SqueezeNet (17) starts with features that no longer depend on the
    /// input (SqueezeNet on NoRot then stayed at the mean prediction, 2.2 m, for 20 epochs).
    fn initializer(&self) -> Initializer {
        let relu_family = matches!(self.act, Act::Relu | Act::Relu6 | Act::Leaky);
        if self.bn || !relu_family {
            return Conv2dConfig::new([1, 1], [1, 1]).initializer;
        }
        Initializer::KaimingNormal {
            gain: std::f64::consts::SQRT_2,
            fan_out_only: false,
        }
    }

    pub fn init(self, device: &Device) -> ConvBn {
        let p = self.padding;
        let conv = Conv2dConfig::new([self.cin, self.cout], [self.k, self.k])
            .with_stride([self.stride, self.stride])
            .with_groups(self.groups)
            .with_padding(PaddingConfig2d::Explicit(p, p, p, p))
            .with_bias(!self.bn)
            .with_initializer(self.initializer())
            .init(device);
        let bn = self
            .bn
            .then(|| BatchNormConfig::new(self.cout).init(device));
        ConvBn {
            conv,
            bn,
            act: self.act.code(),
        }
    }
}

impl ConvBn {
    /// On flex with autodiff (training), the project's own kernels; burn's modules elsewhere.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let act = Act::from_code(self.act);
        let y =
            conv_norm_act(&self.conv, self.bn.as_ref(), act.kernel(), &x).unwrap_or_else(|| {
                let y = self.conv.forward(x);
                let y = match &self.bn {
                    Some(bn) => bn.forward(y),
                    None => y,
                };
                act.apply(y)
            });
        let [b, cout, h, w] = y.dims();
        let [_, cin_g, kh, kw] = self.conv.weight.dims();
        add_flops(2 * (b * cout * h * w * cin_g * kh * kw) as u64);
        y
    }
}

/// A dense layer that counts its FLOPs.
#[derive(Module, Debug)]
pub struct Dense {
    pub linear: Linear,
}

impl Dense {
    pub fn new(din: usize, dout: usize, device: &Device) -> Self {
        Dense {
            linear: LinearConfig::new(din, dout).init(device),
        }
    }
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let [b, din] = x.dims();
        let [_, dout] = self.linear.weight.dims();
        add_flops(2 * (b * din * dout) as u64);
        self.linear.forward(x)
    }
}

/// Max pooling with the given kernel, stride and symmetric padding.
pub fn max_pool(k: usize, s: usize, p: usize) -> MaxPool2d {
    MaxPool2dConfig::new([k, k])
        .with_strides([s, s])
        .with_padding(PaddingConfig2d::Explicit(p, p, p, p))
        .init()
}

/// Max pooling without padding whose last window may run past the edge (PyTorch's
/// `ceil_mode=True`, as torchvision's SqueezeNet pools).
pub fn max_pool_ceil(k: usize, s: usize) -> MaxPool2d {
    MaxPool2dConfig::new([k, k])
        .with_strides([s, s])
        .with_ceil_mode(true)
        .init()
}

/// Global average pooling to `[batch, channels]`.
pub fn global_avg(x: Tensor<4>) -> Tensor<2> {
    let [b, c, _, _] = x.dims();
    adaptive_avg_pool2d(x, [1, 1]).reshape([b, c])
}
