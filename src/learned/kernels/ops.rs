//! The kernels as differentiable ops of burn's autodiff backend over flex, through burn's
//! public extension points: `Tensor::try_into_primitive` / `from_primitive` (the `extension`
//! feature) and burn-autodiff's `Backward` trait. Tensors on any other backend, or without
//! autodiff, return `None`, and the caller runs burn's own modules: inference, checkpoints and
//! the other backends are untouched.

use std::borrow::Cow;
use std::sync::atomic::{AtomicBool, Ordering};

use burn::backend::TensorMetadata;
use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::NoCheckpointing;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::flex::FlexTensor;
use burn::backend::tensor::FloatTensor;
use burn::backend::{Autodiff, Flex};
use burn::nn::BatchNorm;
use burn::nn::PaddingConfig2d;
use burn::nn::conv::Conv2d;
use burn::tensor::{DType, Shape, Tensor, TensorData};

use super::channel::{self, Activation, Planes, Statistics};
use super::conv::{self, ConvGeometry};

type Ad = Autodiff<Flex, NoCheckpointing>;

static BURNS_OWN_OPS: AtomicBool = AtomicBool::new(false);

/// For benchmarks that time the kernels against burn's own ops in one process: while set,
/// every layer runs burn's modules. A run never sets it (no cache key holds it).
pub fn use_burns_own_ops(on: bool) {
    BURNS_OWN_OPS.store(on, Ordering::Relaxed);
}

/// The tensor as an autodiff-over-flex f32 primitive, or `None` on any other backend.
fn on_flex<const D: usize>(t: &Tensor<D>) -> Option<FloatTensor<Ad>> {
    let p = t.clone().try_into_primitive::<Ad>().ok()?;
    (p.primitive().dtype() == DType::F32).then_some(p)
}

fn values(t: &FlexTensor) -> Cow<'_, [f32]> {
    match t.as_slice::<f32>() {
        Some(s) => Cow::Borrowed(s),
        None => Cow::Owned(t.to_contiguous().as_slice::<f32>().unwrap().to_vec()),
    }
}

fn tensor(values: Vec<f32>, shape: impl Into<Shape>) -> FlexTensor {
    FlexTensor::from_data(TensorData::new(values, shape))
}

/// `conv`, then `bn` in training mode (updating its running statistics as burn's
/// `BatchNorm` does) or the convolution's bias, then `act`: two ops of the project's own.
/// `None` when the input is not on flex with autodiff, or a part has no kernel here.
pub fn conv_norm_act(
    conv: &Conv2d,
    bn: Option<&BatchNorm>,
    act: Option<Activation>,
    x: &Tensor<4>,
) -> Option<Tensor<4>> {
    if BURNS_OWN_OPS.load(Ordering::Relaxed) {
        return None;
    }
    let act = act?;
    let bn_training = bn.is_none_or(|bn| bn.training.is_enabled());
    if !bn_training || (bn.is_none() && conv.bias.is_none()) {
        return None;
    }
    // Only explicit padding: `Same` is worked out inside burn-nn, out of reach.
    let PaddingConfig2d::Explicit(top, left, bottom, right) = conv.padding else {
        return None;
    };
    // Every tensor converted before anything is computed, so that a `None` wastes nothing.
    let xp = on_flex(x)?;
    let wp = on_flex(&conv.weight.val())?;
    let affine = match bn {
        Some(bn) => (on_flex(&bn.gamma.val())?, Some(on_flex(&bn.beta.val())?)),
        None => (on_flex(&conv.bias.as_ref()?.val())?, None),
    };
    let geometry = ConvGeometry::new(
        x.dims(),
        conv.weight.dims(),
        conv.stride,
        [(top, bottom), (left, right)],
        conv.dilation,
        conv.groups,
    );
    let y = convolution(xp, wp, geometry);
    let planes = Planes {
        batch: geometry.batch,
        channels: geometry.cout,
        plane: geometry.output[0] * geometry.output[1],
    };
    let out = match (bn, affine) {
        (Some(bn), (gamma, Some(beta))) => {
            let (out, stats) = batch_norm(y, gamma, beta, bn.epsilon, act, planes);
            update_running_statistics(bn, &stats, &x.device());
            out
        }
        (_, (b, _)) => bias(y, b, act, planes),
    };
    Some(Tensor::from_primitive::<Ad>(out))
}

/// `running = (1 - momentum) running + momentum batch`, as burn's `BatchNorm::forward_train`.
fn update_running_statistics(bn: &BatchNorm, stats: &Statistics, device: &burn::tensor::Device) {
    let c = stats.mean.len();
    let batch = |v: &[f32]| Tensor::<1>::from_data(TensorData::new(v.to_vec(), [c]), device);
    for (state, value) in [
        (&bn.running_mean, &stats.mean),
        (&bn.running_var, &stats.variance),
    ] {
        let running = state.value_sync().to_device(device);
        let next = running
            .mul_scalar(1.0 - bn.momentum)
            .add(batch(value).mul_scalar(bn.momentum));
        state.update(next.detach());
    }
}

#[derive(Debug)]
struct ConvBackward;

impl Backward<Flex, 2> for ConvBackward {
    type State = (FlexTensor, FlexTensor, ConvGeometry);

    fn backward(self, ops: Ops<Self::State, 2>, grads: &mut Gradients, _: &mut Checkpointer) {
        let [node_x, node_w] = ops.parents;
        let grad = grads.consume::<Flex>(&ops.node);
        let (x, w, g) = ops.state;
        let dy = values(&grad);
        if let Some(node) = node_w {
            let dw = conv::weight_grad(&g, &values(&x), &dy);
            grads.register::<Flex>(node.id, tensor(dw, w.shape()));
        }
        if let Some(node) = node_x {
            let dx = conv::input_grad(&g, &values(&w), &dy);
            grads.register::<Flex>(node.id, tensor(dx, x.shape()));
        }
    }
}

fn convolution(x: FloatTensor<Ad>, w: FloatTensor<Ad>, g: ConvGeometry) -> FloatTensor<Ad> {
    let (xv, wv) = (x.primitive().clone(), w.primitive().clone());
    let shape = [g.batch, g.cout, g.output[0], g.output[1]];
    let y = tensor(conv::forward(&g, &values(&xv), &values(&wv)), shape);
    match ConvBackward
        .prepare::<NoCheckpointing>([x.node(), w.node()])
        .compute_bound()
        .stateful()
    {
        OpsKind::Tracked(prep) => prep.finish((xv, wv, g), y),
        OpsKind::UnTracked(prep) => prep.finish(y),
    }
}

#[derive(Debug)]
struct BatchNormBackward;

#[derive(Debug, Clone)]
struct BatchNormState {
    x: FlexTensor,
    gamma: Vec<f32>,
    beta: Vec<f32>,
    stats: Statistics,
    epsilon: f64,
    act: Activation,
    planes: Planes,
}

impl Backward<Flex, 3> for BatchNormBackward {
    type State = BatchNormState;

    fn backward(self, ops: Ops<Self::State, 3>, grads: &mut Gradients, _: &mut Checkpointer) {
        let [node_x, node_gamma, node_beta] = ops.parents;
        let grad = grads.consume::<Flex>(&ops.node);
        let s = ops.state;
        let (dx, dgamma, dbeta) = channel::batch_norm_backward(
            s.planes,
            &values(&s.x),
            &s.gamma,
            &s.beta,
            &s.stats,
            s.epsilon,
            s.act,
            &values(&grad),
        );
        let c = s.planes.channels;
        for (node, g, shape) in [
            (node_x, dx, s.x.shape()),
            (node_gamma, dgamma, Shape::new([c])),
            (node_beta, dbeta, Shape::new([c])),
        ] {
            if let Some(node) = node {
                grads.register::<Flex>(node.id, tensor(g, shape));
            }
        }
    }
}

fn batch_norm(
    x: FloatTensor<Ad>,
    gamma: FloatTensor<Ad>,
    beta: FloatTensor<Ad>,
    epsilon: f64,
    act: Activation,
    planes: Planes,
) -> (FloatTensor<Ad>, Statistics) {
    let xv = x.primitive().clone();
    let (gv, bv) = (
        values(gamma.primitive()).into_owned(),
        values(beta.primitive()).into_owned(),
    );
    let (y, stats) = channel::batch_norm_forward(planes, &values(&xv), &gv, &bv, epsilon, act);
    let y = tensor(y, xv.shape());
    let out = match BatchNormBackward
        .prepare::<NoCheckpointing>([x.node(), gamma.node(), beta.node()])
        .compute_bound()
        .stateful()
    {
        OpsKind::Tracked(prep) => prep.finish(
            BatchNormState {
                x: xv,
                gamma: gv,
                beta: bv,
                stats: stats.clone(),
                epsilon,
                act,
                planes,
            },
            y,
        ),
        OpsKind::UnTracked(prep) => prep.finish(y),
    };
    (out, stats)
}

#[derive(Debug)]
struct BiasBackward;

impl Backward<Flex, 2> for BiasBackward {
    type State = (FlexTensor, Vec<f32>, Activation, Planes);

    fn backward(self, ops: Ops<Self::State, 2>, grads: &mut Gradients, _: &mut Checkpointer) {
        let [node_x, node_bias] = ops.parents;
        let grad = grads.consume::<Flex>(&ops.node);
        let (x, b, act, planes) = ops.state;
        let (dx, dbias) = channel::bias_backward(planes, &values(&x), &b, act, &values(&grad));
        if let Some(node) = node_x {
            grads.register::<Flex>(node.id, tensor(dx, x.shape()));
        }
        if let Some(node) = node_bias {
            grads.register::<Flex>(node.id, tensor(dbias, [planes.channels]));
        }
    }
}

fn bias(
    x: FloatTensor<Ad>,
    b: FloatTensor<Ad>,
    act: Activation,
    planes: Planes,
) -> FloatTensor<Ad> {
    let xv = x.primitive().clone();
    let bv = values(b.primitive()).into_owned();
    let y = tensor(
        channel::bias_forward(planes, &values(&xv), &bv, act),
        xv.shape(),
    );
    match BiasBackward
        .prepare::<NoCheckpointing>([x.node(), b.node()])
        .compute_bound()
        .stateful()
    {
        OpsKind::Tracked(prep) => prep.finish((xv, bv, act, planes), y),
        OpsKind::UnTracked(prep) => prep.finish(y),
    }
}
