//! Heads, the whole regressor, and the losses.

use burn::module::{Module, Param};
use burn::tensor::{Device, Tensor, activation};

use super::backbone::Backbone;
use super::config::{HeadKind, LearnedConfig, LossKind};
use super::layers::{Dense, scaled};

/// Divides each row of the orientation `[batch, 4]` by its norm.
pub fn normalize_rows(q: Tensor<2>) -> Tensor<2> {
    let norm = (q.clone() * q.clone()).sum_dim(1).sqrt().add_scalar(1e-8);
    q / norm
}

/// Seed 001's pose layers: a fully connected layer, then two dense outputs.
#[derive(Module, Debug)]
pub struct PosenetHead {
    pub fc: Dense,
    pub position: Dense,
    pub orientation: Dense,
}

/// Seed 000's heads: for each of position and orientation, Linear, GELU, Linear.
#[derive(Module, Debug)]
pub struct GeluHead {
    pub p_hidden: Dense,
    pub p_out: Dense,
    pub o_hidden: Dense,
    pub o_out: Dense,
}

/// Seed 002's single 4-output layer (x, y, z, theta).
#[derive(Module, Debug)]
pub struct XyzThetaHead {
    pub out: Dense,
}

#[derive(Module, Debug)]
pub enum Head {
    Posenet(PosenetHead),
    Gelu(GeluHead),
    XyzTheta(XyzThetaHead),
}

impl Head {
    pub fn new(kind: HeadKind, input: usize, width: f64, device: &Device) -> Self {
        match kind {
            HeadKind::Posenet => {
                let fc = scaled(2048, width, 4);
                Head::Posenet(PosenetHead {
                    fc: Dense::new(input, fc, device),
                    position: Dense::new(fc, 3, device),
                    orientation: Dense::new(fc, 4, device),
                })
            }
            HeadKind::Gelu => {
                let h = scaled(1024, width, 4);
                Head::Gelu(GeluHead {
                    p_hidden: Dense::new(input, h, device),
                    p_out: Dense::new(h, 3, device),
                    o_hidden: Dense::new(input, h, device),
                    o_out: Dense::new(h, 4, device),
                })
            }
            HeadKind::Xyztheta => Head::XyzTheta(XyzThetaHead {
                out: Dense::new(input, 4, device),
            }),
        }
    }

    /// `[batch, features]` to `[batch, 7]` (position, unit quaternion) or `[batch, 4]`.
    pub fn forward(&self, f: Tensor<2>) -> Tensor<2> {
        match self {
            Head::Posenet(h) => {
                let z = activation::leaky_relu(h.fc.forward(f), 0.1);
                let p = h.position.forward(z.clone());
                let q = normalize_rows(h.orientation.forward(z));
                Tensor::cat(vec![p, q], 1)
            }
            Head::Gelu(h) => {
                let p = h
                    .p_out
                    .forward(activation::gelu(h.p_hidden.forward(f.clone())));
                let q = normalize_rows(h.o_out.forward(activation::gelu(h.o_hidden.forward(f))));
                Tensor::cat(vec![p, q], 1)
            }
            Head::XyzTheta(h) => h.out.forward(f),
        }
    }
}

/// Backbone, head and (for the learned loss) the weights s_p, s_o.
#[derive(Module, Debug)]
pub struct Regressor {
    pub backbone: Backbone,
    pub head: Head,
    /// `[s_p, s_o]` for the learned loss, trained by the same Adam as the network.
    pub log_vars: Option<Param<Tensor<1>>>,
    pub use_prior: bool,
}

impl Regressor {
    pub fn new(cfg: &LearnedConfig, device: &Device) -> Self {
        let features = cfg.backbone.out_dim(cfg.width, cfg.input);
        let input = if cfg.use_prior {
            2 * features
        } else {
            features
        };
        let log_vars = (cfg.loss == LossKind::Learned).then(|| {
            Param::from_tensor(Tensor::<1>::from_floats(
                [cfg.s_p_init as f32, cfg.s_o_init as f32],
                device,
            ))
        });
        Regressor {
            backbone: Backbone::new(cfg.backbone, cfg.width, device),
            head: Head::new(cfg.head, input, cfg.width, device),
            log_vars,
            use_prior: cfg.use_prior,
        }
    }

    /// Images `[batch, 3, h, w]` (and, with `use_prior`, the previous frames) to outputs.
    pub fn forward(&self, images: Tensor<4>, prior: Option<Tensor<4>>) -> Tensor<2> {
        let f = match (self.use_prior, prior) {
            (true, Some(prior)) => {
                let b = images.dims()[0];
                let both = self.backbone.forward(Tensor::cat(vec![images, prior], 0));
                let d = both.dims()[1];
                let cur = both.clone().slice([0..b, 0..d]);
                let prev = both.slice([b..2 * b, 0..d]);
                Tensor::cat(vec![cur, prev], 1)
            }
            (true, None) => {
                let f = self.backbone.forward(images);
                Tensor::cat(vec![f.clone(), f], 1)
            }
            (false, _) => self.backbone.forward(images),
        };
        self.head.forward(f)
    }
}

/// A loss and its components, each a 1-element tensor.
#[derive(Debug, Clone)]
pub struct LossParts {
    pub total: Tensor<1>,
    pub lp: Tensor<1>,
    pub lo: Tensor<1>,
}

/// Seed 000's learned weighting: `L_p exp(-s_p) + s_p + L_o exp(-s_o) + s_o` with
/// `s = [s_p, s_o]`.
pub fn learned_loss(lp: Tensor<1>, lo: Tensor<1>, s: Tensor<1>) -> Tensor<1> {
    let sp = s.clone().narrow(0, 0, 1);
    let so = s.narrow(0, 1, 1);
    lp * sp.clone().neg().exp() + sp + lo * so.clone().neg().exp() + so
}

/// The loss of outputs against targets (both in the network's layout: standardized position
/// or xyz, then unit quaternion or theta in radians). `pos_std` `[3]` turns standardized
/// position differences back into metres, so that L_p is in metres and beta keeps its meaning.
pub fn loss(
    kind: LossKind,
    beta: f64,
    lambda: f64,
    out: Tensor<2>,
    target: Tensor<2>,
    pos_std: Tensor<1>,
    log_vars: Option<Tensor<1>>,
) -> LossParts {
    let [b, d] = out.dims();
    let dp = (out.clone().slice([0..b, 0..3]) - target.clone().slice([0..b, 0..3]))
        * pos_std.reshape([1, 3]);
    let sq = (dp.clone() * dp).sum_dim(1).reshape([b]);
    match kind {
        LossKind::Static | LossKind::Learned => {
            let lp = sq.add_scalar(1e-9).sqrt().mean();
            let dq = out.slice([0..b, 3..d]) - target.slice([0..b, 3..d]);
            let lo = (dq.clone() * dq)
                .sum_dim(1)
                .reshape([b])
                .add_scalar(1e-9)
                .sqrt()
                .mean();
            let total = match (kind, log_vars) {
                (LossKind::Learned, Some(s)) => learned_loss(lp.clone(), lo.clone(), s),
                _ => lp.clone() + lo.clone().mul_scalar(beta),
            };
            LossParts { total, lp, lo }
        }
        LossKind::Cosine | LossKind::Angular => {
            let lp = sq.mean();
            let t = out.slice([0..b, 3..4]).reshape([b]);
            let t_gt = target.slice([0..b, 3..4]).reshape([b]);
            let lo = if kind == LossKind::Cosine {
                (t.cos() - t_gt.cos()).abs().mean()
            } else {
                (t - t_gt).cos().neg().add_scalar(1.0).mean()
            };
            let total = lp.clone() + lo.clone().mul_scalar(lambda);
            LossParts { total, lp, lo }
        }
    }
}
