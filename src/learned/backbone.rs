//! Backbones: feature extractors that map `[batch, 3, h, w]` images to `[batch, features]`.
//! Each follows its paper's structure; channel counts are scaled by the width multiplier.

use burn::module::Module;
use burn::tensor::{Device, Tensor, activation};
use serde::{Deserialize, Serialize};

use super::layers::{Act, ConvBn, ConvSpec, Dense, global_avg, max_pool, max_pool_ceil, scaled};

/// The backbone names a config accepts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BackboneKind {
    /// PoseNet-style modified VGG16 (seed 001): 13 convs in 5 blocks, batch norm after each
    /// conv, Leaky ReLU, flattened features.
    Vgg16,
    /// SqueezePoseNet (seed 001): SqueezeNet 1.1 fire modules, batch norm after each conv,
    /// Leaky ReLU.
    Squeezeposenet,
    Resnet18,
    Resnet34,
    Resnet50,
    /// ResNet50 whose bottleneck blocks apply CBAM before the residual addition (seed 000).
    #[serde(rename = "resnet50-cbam")]
    Resnet50Cbam,
    /// SqueezeNet 1.1 (seed 002): fire modules, ReLU, no batch norm.
    Squeezenet,
    /// MobileNetV2 (seed 002): inverted residuals, ReLU6.
    Mobilenetv2,
    /// MnasNet-B1 (seed 002), as in torchvision: MBConv 3x3/5x5 blocks, ReLU, no SE.
    Mnasnet,
}

impl BackboneKind {
    /// Milliseconds of a training step per image at 64 x 48, on the 2-core machine running two
    /// jobs: a part that the width does not shrink (the graph's and the data's work per
    /// layer) and the part at width 0.25, which scales as the square of the width. The run's
    /// first guess at a training's duration, which it corrects by what it measures; decoding
    /// the images is counted apart (`run::job`). VGG16 and SqueezePoseNet are fitted by least
    /// squares to every training of two atrium runs from nothing (2026-12-24, 2-core AMD EPYC
    /// with AVX-512, two jobs at a time): VGG16 at widths 0.125 and 0.25, SqueezePoseNet at
    /// 0.5 and 1, each from scratch on Real and fine-tuned on the other sets. Their Real
    /// trainings took 132 to 202 s and 427 to 486 s (VGG16), 163 to 171 s and 553 to 557 s
    /// (SqueezePoseNet). SqueezeNet keeps the figures first fitted with SqueezePoseNet's (the
    /// quadrotor's ETA held with them: 44 min left printed after its first job, 41 left). The
    /// others are their measured rates at width 0.25 (cbam's ResNet50 and ResNet50-CBAM, the
    /// kernel bench for the rest), all in the width's part.
    pub fn training_ms_per_image(self) -> (f64, f64) {
        match self {
            BackboneKind::Vgg16 => (1.2, 9.5),
            BackboneKind::Squeezeposenet => (0.33, 0.43),
            BackboneKind::Resnet18 => (0.0, 5.6),
            BackboneKind::Resnet34 => (0.0, 11.8),
            BackboneKind::Resnet50 => (0.0, 10.5),
            BackboneKind::Resnet50Cbam => (0.0, 9.1),
            BackboneKind::Mobilenetv2 | BackboneKind::Mnasnet => (0.0, 2.9),
            BackboneKind::Squeezenet => (2.8, 0.1),
        }
    }

    pub const ALL: [BackboneKind; 9] = [
        BackboneKind::Vgg16,
        BackboneKind::Squeezeposenet,
        BackboneKind::Resnet18,
        BackboneKind::Resnet34,
        BackboneKind::Resnet50,
        BackboneKind::Resnet50Cbam,
        BackboneKind::Squeezenet,
        BackboneKind::Mobilenetv2,
        BackboneKind::Mnasnet,
    ];

    pub fn name(self) -> &'static str {
        match self {
            BackboneKind::Vgg16 => "vgg16",
            BackboneKind::Squeezeposenet => "squeezeposenet",
            BackboneKind::Resnet18 => "resnet18",
            BackboneKind::Resnet34 => "resnet34",
            BackboneKind::Resnet50 => "resnet50",
            BackboneKind::Resnet50Cbam => "resnet50-cbam",
            BackboneKind::Squeezenet => "squeezenet",
            BackboneKind::Mobilenetv2 => "mobilenetv2",
            BackboneKind::Mnasnet => "mnasnet",
        }
    }

    /// The length of the feature vector for this width and input `[w, h]`.
    pub fn out_dim(self, width: f64, input: [usize; 2]) -> usize {
        match self {
            BackboneKind::Vgg16 => {
                let (mut w, mut h) = (input[0], input[1]);
                for _ in 0..5 {
                    w /= 2;
                    h /= 2;
                }
                scaled(512, width, 1) * w * h
            }
            BackboneKind::Squeezeposenet | BackboneKind::Squeezenet => 2 * scaled(256, width, 1),
            BackboneKind::Resnet18 | BackboneKind::Resnet34 => scaled(512, width, 1),
            BackboneKind::Resnet50 | BackboneKind::Resnet50Cbam => 4 * scaled(512, width, 1),
            BackboneKind::Mobilenetv2 | BackboneKind::Mnasnet => scaled(1280, width, 1),
        }
    }

    /// The torchvision network whose weights this backbone takes (`pretrained`).
    pub fn torchvision_name(self) -> &'static str {
        match self {
            BackboneKind::Vgg16 => "vgg16",
            BackboneKind::Squeezeposenet | BackboneKind::Squeezenet => "squeezenet1_1",
            BackboneKind::Resnet18 => "resnet18",
            BackboneKind::Resnet34 => "resnet34",
            BackboneKind::Resnet50 | BackboneKind::Resnet50Cbam => "resnet50",
            BackboneKind::Mobilenetv2 => "mobilenet_v2",
            BackboneKind::Mnasnet => "mnasnet1_0",
        }
    }

    /// Where this backbone, started from torchvision's weights, computes otherwise than
    /// torchvision's network (ARCHITECTURE.md, *Backbones against torchvision's*): what
    /// torchvision does, and what locbench does instead.
    pub fn torchvision_deviations(self) -> Vec<(&'static str, &'static str)> {
        let mut out = Vec::new();
        match self {
            BackboneKind::Vgg16 => out.push((
                "vgg16: no batch norm, ReLU (vgg16_bn: ReLU, a bias before each norm)",
                "seed 001's VGG16: a batch norm after every conv, starting as the identity from vgg16's weights (vgg16_bn's biases folded into the norms' running means), and leaky ReLU 0.1",
            )),
            BackboneKind::Squeezeposenet => out.push((
                "squeezenet1_1: no batch norm, ReLU",
                "seed 001's SqueezePoseNet: a batch norm after every conv, starting as the identity, and leaky ReLU 0.1",
            )),
            BackboneKind::Mnasnet => out.push((
                "batch norm momentum 0.0003",
                "momentum 0.1 (burn's default)",
            )),
            _ => {}
        }
        if self != BackboneKind::Squeezenet {
            out.push((
                "a batch norm's running variance moves toward the unbiased batch variance",
                "toward the biased one (burn's): n / (n - 1) apart, 5e-4 of the batch's share at 2,170 values per channel, a few percent on the last layers' small planes",
            ));
        }
        out
    }

    /// The one line that downloads this backbone's ImageNet weights as a state dict.
    pub fn pretrained_download(self) -> String {
        let net = self.torchvision_name();
        format!(
            "Download torchvision's ImageNet weights for {} with\n    python3 -c \"import torch, torchvision; torch.save(torchvision.models.{net}(weights='IMAGENET1K_V1').state_dict(), '{net}.pth')\"\n(pip install torch torchvision) and give that file's path.",
            self.name()
        )
    }

    /// The smallest input side this backbone accepts.
    pub fn min_input(self) -> usize {
        32
    }
}

/// Any backbone.
#[derive(Module, Debug)]
#[allow(clippy::large_enum_variant)]
pub enum Backbone {
    Vgg(Vgg16),
    Squeeze(SqueezeNet),
    Res(ResNet),
    Mobile(MobileNet),
}

impl Backbone {
    pub fn new(kind: BackboneKind, width: f64, device: &Device) -> Self {
        match kind {
            BackboneKind::Vgg16 => Backbone::Vgg(Vgg16::new(width, device)),
            BackboneKind::Squeezeposenet => Backbone::Squeeze(SqueezeNet::new(width, true, device)),
            BackboneKind::Squeezenet => Backbone::Squeeze(SqueezeNet::new(width, false, device)),
            BackboneKind::Resnet18 => {
                Backbone::Res(ResNet::new(&[2, 2, 2, 2], false, false, width, device))
            }
            BackboneKind::Resnet34 => {
                Backbone::Res(ResNet::new(&[3, 4, 6, 3], false, false, width, device))
            }
            BackboneKind::Resnet50 => {
                Backbone::Res(ResNet::new(&[3, 4, 6, 3], true, false, width, device))
            }
            BackboneKind::Resnet50Cbam => {
                Backbone::Res(ResNet::new(&[3, 4, 6, 3], true, true, width, device))
            }
            BackboneKind::Mobilenetv2 => Backbone::Mobile(MobileNet::mobilenetv2(width, device)),
            BackboneKind::Mnasnet => Backbone::Mobile(MobileNet::mnasnet(width, device)),
        }
    }

    /// `[batch, 3, h, w]` to `[batch, features]`.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        match self {
            Backbone::Vgg(m) => m.forward(x),
            Backbone::Squeeze(m) => m.forward(x),
            Backbone::Res(m) => m.forward(x),
            Backbone::Mobile(m) => m.forward(x),
        }
    }
}

/// VGG16's convolutional part (configuration D): blocks of 2, 2, 3, 3, 3 3x3 convs with
/// 64, 128, 256, 512, 512 channels, each block followed by 2x2 max pooling; as seed 001 (section
/// 3.1) modifies both of its networks, batch norm and Leaky ReLU after every conv. The pose layers
/// (the fully connected layer and the two dense outputs) are the `posenet` head.
#[derive(Module, Debug)]
pub struct Vgg16 {
    pub convs: Vec<ConvBn>,
}

const VGG_BLOCKS: [(usize, usize); 5] = [(64, 2), (128, 2), (256, 3), (512, 3), (512, 3)];

impl Vgg16 {
    pub fn new(width: f64, device: &Device) -> Self {
        let mut convs = Vec::new();
        let mut cin = 3;
        for (c, n) in VGG_BLOCKS {
            let c = scaled(c, width, 1);
            for _ in 0..n {
                convs.push(ConvSpec::new(cin, c, 3).act(Act::Leaky).init(device));
                cin = c;
            }
        }
        Vgg16 { convs }
    }

    pub fn forward(&self, mut x: Tensor<4>) -> Tensor<2> {
        let pool = max_pool(2, 2, 0);
        let mut i = 0;
        for (_, n) in VGG_BLOCKS {
            for _ in 0..n {
                x = self.convs[i].forward(x);
                i += 1;
            }
            x = pool.forward(x);
        }
        let [b, c, h, w] = x.dims();
        x.reshape([b, c * h * w])
    }
}

/// A fire module: a 1x1 squeeze, then 1x1 and 3x3 expands concatenated.
#[derive(Module, Debug)]
pub struct Fire {
    pub squeeze: ConvBn,
    pub expand1: ConvBn,
    pub expand3: ConvBn,
}

impl Fire {
    fn new(cin: usize, s: usize, e: usize, bn: bool, act: Act, device: &Device) -> Self {
        Fire {
            squeeze: ConvSpec::new(cin, s, 1).bn(bn).act(act).init(device),
            expand1: ConvSpec::new(s, e, 1).bn(bn).act(act).init(device),
            expand3: ConvSpec::new(s, e, 3).bn(bn).act(act).init(device),
        }
    }

    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let s = self.squeeze.forward(x);
        Tensor::cat(
            vec![self.expand1.forward(s.clone()), self.expand3.forward(s)],
            1,
        )
    }
}

/// SqueezeNet 1.1, as torchvision's `squeezenet1_1`: 3x3/2 conv (64) without padding, max pool
/// (3x3/2, its last window running past the edge, as all three pools), fire 2-3 (16, 64), max pool, fire 4-5 (32, 128),
/// max pool, fire 6-7 (48, 192), fire 8-9 (64, 256), global average pooling. With
/// `posenet = true` (SqueezePoseNet) every conv has batch norm and Leaky ReLU.
#[derive(Module, Debug)]
pub struct SqueezeNet {
    pub conv1: ConvBn,
    pub fires: Vec<Fire>,
}

const FIRES: [(usize, usize); 8] = [
    (16, 64),
    (16, 64),
    (32, 128),
    (32, 128),
    (48, 192),
    (48, 192),
    (64, 256),
    (64, 256),
];

impl SqueezeNet {
    pub fn new(width: f64, posenet: bool, device: &Device) -> Self {
        let act = if posenet { Act::Leaky } else { Act::Relu };
        let c1 = scaled(64, width, 1);
        let conv1 = ConvSpec::new(3, c1, 3)
            .stride(2)
            .padding(0)
            .bn(posenet)
            .act(act)
            .init(device);
        let mut fires = Vec::new();
        let mut cin = c1;
        for (s, e) in FIRES {
            let (s, e) = (scaled(s, width, 1), scaled(e, width, 1));
            fires.push(Fire::new(cin, s, e, posenet, act, device));
            cin = 2 * e;
        }
        SqueezeNet { conv1, fires }
    }

    pub fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        let pool = max_pool_ceil(3, 2);
        let mut x = pool.forward(self.conv1.forward(x));
        for (i, f) in self.fires.iter().enumerate() {
            x = f.forward(x);
            if i == 1 || i == 3 {
                x = pool.forward(x);
            }
        }
        global_avg(x)
    }
}

/// Convolutional block attention (Woo et al. 2018) as in seed 000: channel attention from
/// average- and max-pooled features through a shared two-layer MLP (reduction 16), then
/// spatial attention from a 7x7 conv over the channel-wise average and max.
#[derive(Module, Debug)]
pub struct Cbam {
    pub mlp1: Dense,
    pub mlp2: Dense,
    pub spatial: ConvBn,
}

impl Cbam {
    pub fn new(channels: usize, device: &Device) -> Self {
        let hidden = (channels / 16).max(1);
        Cbam {
            mlp1: Dense::new(channels, hidden, device),
            mlp2: Dense::new(hidden, channels, device),
            spatial: ConvSpec::new(2, 1, 7).bn(false).act(Act::None).init(device),
        }
    }

    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let [b, c, h, w] = x.dims();
        let avg = global_avg(x.clone());
        let max = x.clone().max_dim(3).max_dim(2).reshape([b, c]);
        let mlp = |v: Tensor<2>| self.mlp2.forward(activation::relu(self.mlp1.forward(v)));
        let channel = activation::sigmoid(mlp(avg) + mlp(max)).reshape([b, c, 1, 1]);
        let x = x * channel;
        let pooled = Tensor::cat(vec![x.clone().mean_dim(1), x.clone().max_dim(1)], 1);
        let spatial = activation::sigmoid(self.spatial.forward(pooled));
        let _ = (h, w);
        x * spatial
    }
}

/// A residual block: basic (two 3x3 convs) or bottleneck (1x1, 3x3, 1x1 with 4x expansion),
/// optionally with CBAM on the residual branch before the addition.
#[derive(Module, Debug)]
pub struct Block {
    pub c1: ConvBn,
    pub c2: ConvBn,
    pub c3: Option<ConvBn>,
    pub cbam: Option<Cbam>,
    pub down: Option<ConvBn>,
}

impl Block {
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let identity = match &self.down {
            Some(d) => d.forward(x.clone()),
            None => x.clone(),
        };
        let mut y = self.c2.forward(self.c1.forward(x));
        if let Some(c3) = &self.c3 {
            y = c3.forward(y);
        }
        if let Some(cbam) = &self.cbam {
            y = cbam.forward(y);
        }
        activation::relu(y + identity)
    }
}

/// ResNet (He et al. 2016): 7x7/2 stem, 3x3/2 max pool, four stages of 64, 128, 256, 512
/// (times 4 for bottlenecks) channels, global average pooling.
#[derive(Module, Debug)]
pub struct ResNet {
    pub stem: ConvBn,
    pub blocks: Vec<Block>,
}

impl ResNet {
    pub fn new(
        layers: &[usize; 4],
        bottleneck: bool,
        cbam: bool,
        width: f64,
        device: &Device,
    ) -> Self {
        let stem_c = scaled(64, width, 1);
        let stem = ConvSpec::new(3, stem_c, 7).stride(2).init(device);
        let expansion = if bottleneck { 4 } else { 1 };
        let mut blocks = Vec::new();
        let mut cin = stem_c;
        for (stage, &n) in layers.iter().enumerate() {
            let c = scaled(64 << stage, width, 1);
            let cout = c * expansion;
            for i in 0..n {
                let stride = if i == 0 && stage > 0 { 2 } else { 1 };
                let down = (stride != 1 || cin != cout).then(|| {
                    ConvSpec::new(cin, cout, 1)
                        .stride(stride)
                        .act(Act::None)
                        .init(device)
                });
                let block = if bottleneck {
                    Block {
                        c1: ConvSpec::new(cin, c, 1).init(device),
                        c2: ConvSpec::new(c, c, 3).stride(stride).init(device),
                        c3: Some(ConvSpec::new(c, cout, 1).act(Act::None).init(device)),
                        cbam: cbam.then(|| Cbam::new(cout, device)),
                        down,
                    }
                } else {
                    Block {
                        c1: ConvSpec::new(cin, c, 3).stride(stride).init(device),
                        c2: ConvSpec::new(c, c, 3).act(Act::None).init(device),
                        c3: None,
                        cbam: cbam.then(|| Cbam::new(cout, device)),
                        down,
                    }
                };
                blocks.push(block);
                cin = cout;
            }
        }
        ResNet { stem, blocks }
    }

    pub fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        let mut x = max_pool(3, 2, 1).forward(self.stem.forward(x));
        for b in &self.blocks {
            x = b.forward(x);
        }
        global_avg(x)
    }
}

/// An inverted residual (MobileNetV2) / MBConv (MnasNet) block: 1x1 expansion, depthwise
/// kxk, linear 1x1 projection, identity shortcut when shapes allow.
#[derive(Module, Debug)]
pub struct InvertedResidual {
    pub expand: Option<ConvBn>,
    pub dw: ConvBn,
    pub project: ConvBn,
    pub residual: bool,
}

impl InvertedResidual {
    #[allow(clippy::too_many_arguments)]
    fn new(
        cin: usize,
        cout: usize,
        t: usize,
        k: usize,
        stride: usize,
        act: Act,
        device: &Device,
    ) -> Self {
        let hidden = cin * t;
        InvertedResidual {
            expand: (t != 1).then(|| ConvSpec::new(cin, hidden, 1).act(act).init(device)),
            dw: ConvSpec::new(hidden, hidden, k)
                .stride(stride)
                .groups(hidden)
                .act(act)
                .init(device),
            project: ConvSpec::new(hidden, cout, 1).act(Act::None).init(device),
            residual: stride == 1 && cin == cout,
        }
    }

    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let mut y = x.clone();
        if let Some(e) = &self.expand {
            y = e.forward(y);
        }
        y = self.project.forward(self.dw.forward(y));
        if self.residual { y + x } else { y }
    }
}

/// MobileNetV2 or MnasNet-B1: a stem, inverted residual stages, a 1x1 conv to 1280 channels
/// (scaled by the width too, unlike torchvision, so that tiny widths stay tiny), global
/// average pooling.
#[derive(Module, Debug)]
pub struct MobileNet {
    pub stem: Vec<ConvBn>,
    pub blocks: Vec<InvertedResidual>,
    pub last: ConvBn,
}

impl MobileNet {
    /// Sandler et al. 2018, table 2: (t, c, n, s).
    pub fn mobilenetv2(width: f64, device: &Device) -> Self {
        let table = [
            (1, 16, 1, 1),
            (6, 24, 2, 2),
            (6, 32, 3, 2),
            (6, 64, 4, 2),
            (6, 96, 3, 1),
            (6, 160, 3, 2),
            (6, 320, 1, 1),
        ];
        let c0 = scaled(32, width, 1);
        let stem = vec![
            ConvSpec::new(3, c0, 3)
                .stride(2)
                .act(Act::Relu6)
                .init(device),
        ];
        let mut blocks = Vec::new();
        let mut cin = c0;
        for (t, c, n, s) in table {
            let c = scaled(c, width, 1);
            for i in 0..n {
                blocks.push(InvertedResidual::new(
                    cin,
                    c,
                    t,
                    3,
                    if i == 0 { s } else { 1 },
                    Act::Relu6,
                    device,
                ));
                cin = c;
            }
        }
        let last = ConvSpec::new(cin, scaled(1280, width, 1), 1)
            .act(Act::Relu6)
            .init(device);
        MobileNet { stem, blocks, last }
    }

    /// Tan et al. 2019, MnasNet-B1 (torchvision's `mnasnet1_0`): stem 3x3/2 (32), separable
    /// 3x3 to 16, then (t, k, c, n, s) stages.
    pub fn mnasnet(width: f64, device: &Device) -> Self {
        let table = [
            (3, 3, 24, 3, 2),
            (3, 5, 40, 3, 2),
            (6, 5, 80, 3, 2),
            (6, 3, 96, 2, 1),
            (6, 5, 192, 4, 2),
            (6, 3, 320, 1, 1),
        ];
        let c0 = scaled(32, width, 1);
        let c1 = scaled(16, width, 1);
        let stem = vec![
            ConvSpec::new(3, c0, 3).stride(2).init(device),
            ConvSpec::new(c0, c0, 3).groups(c0).init(device),
            ConvSpec::new(c0, c1, 1).act(Act::None).init(device),
        ];
        let mut blocks = Vec::new();
        let mut cin = c1;
        for (t, k, c, n, s) in table {
            let c = scaled(c, width, 1);
            for i in 0..n {
                blocks.push(InvertedResidual::new(
                    cin,
                    c,
                    t,
                    k,
                    if i == 0 { s } else { 1 },
                    Act::Relu,
                    device,
                ));
                cin = c;
            }
        }
        let last = ConvSpec::new(cin, scaled(1280, width, 1), 1).init(device);
        MobileNet { stem, blocks, last }
    }

    pub fn forward(&self, mut x: Tensor<4>) -> Tensor<2> {
        for s in &self.stem {
            x = s.forward(x);
        }
        for b in &self.blocks {
            x = b.forward(x);
        }
        global_avg(self.last.forward(x))
    }
}
