//! The configuration of one learned regressor: what the suite embeds as a `[[learned]]` entry.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::backbone::BackboneKind;

/// The pose head.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HeadKind {
    /// Seed 001: a fully connected layer (2048 x width, Leaky ReLU) and two dense output
    /// layers, position (3) and orientation (4, normalized).
    Posenet,
    /// Seed 000: two heads, each Linear(features, 1024 x width), GELU, Linear(., 3 or 4);
    /// the orientation normalized.
    Gelu,
    /// Seed 002: a single dense layer with 4 outputs (x, y, z, theta in radians).
    Xyztheta,
}

/// The training loss.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LossKind {
    /// `L_p + beta * L_o` (seed 001, beta = 500).
    Static,
    /// `L_p exp(-s_p) + s_p + L_o exp(-s_o) + s_o`, s_p and s_o trained with the network
    /// (seed 000).
    Learned,
    /// Seed 002: `|xyz - xyz_hat|^2 + lambda |cos(theta) - cos(theta_hat)|`. Blind to the
    /// sign of theta.
    Cosine,
    /// `|xyz - xyz_hat|^2 + lambda (1 - cos(theta - theta_hat))`: sign-aware.
    Angular,
}

/// Augmentation applied to training images each time they are drawn. All off by default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Augment {
    /// Largest random shift (crop offset), as a fraction of the image side.
    pub shift: f64,
    /// Largest in-plane rotation about the image centre, degrees. A 6-DoF pose label is not
    /// changed (PoseNet's practice); a 4-DoF label's (x, y) turn with the image (the camera
    /// rolled about its optical axis, which leaves z and theta as they are), so it stays
    /// exact.
    pub rotation_deg: f64,
    /// Colour jitter amplitude: brightness, contrast and saturation factors in [1 - j, 1 + j].
    pub jitter: f64,
    /// Random cast shadows: up to two half-planes of the image, each bounded by a random
    /// straight edge, scaled by a factor between `1 - shadow` and `1 / (1 - shadow)`
    /// (uniform in log), as another sun's shadows fall elsewhere. 0 turns it off.
    pub shadow: f64,
    /// Domain randomization (seed 002): contrast in [0.5, 1.5], brightness in [0.6, 1.4] and a
    /// hue rotation uniform over the circle.
    pub randomize: bool,
}

impl Default for Augment {
    fn default() -> Self {
        Augment {
            shift: 0.0,
            rotation_deg: 0.0,
            jitter: 0.0,
            shadow: 0.0,
            randomize: false,
        }
    }
}

impl Augment {
    pub fn is_off(&self) -> bool {
        self.shift == 0.0
            && self.rotation_deg == 0.0
            && self.jitter == 0.0
            && self.shadow == 0.0
            && !self.randomize
    }
}

/// One learned regressor. Defaults follow the papers where they say (seed 002: Adam, lr 1e-4,
/// batch 4, 20 epochs, lr / 10 at epochs 5 and 12; seed 001: beta = 500); the rest (width 1,
/// 224 x 224 input, lambda 1) are ours. No validation split by default: the papers train a
/// fixed schedule and keep the last weights, and a split drawn at random from a walking path
/// holds near-duplicates of the training frames, so it says little about the queries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LearnedConfig {
    pub name: String,
    pub backbone: BackboneKind,
    pub head: HeadKind,
    pub loss: LossKind,
    /// Channel (and head width) multiplier.
    pub width: f64,
    /// Network input `[width, height]` in pixels; images are resized to it once, at load.
    pub input: [usize; 2],
    pub epochs: usize,
    pub batch_size: usize,
    pub lr: f64,
    pub weight_decay: f64,
    /// 0-based epochs from which the learning rate is multiplied by `lr_decay_factor` (as
    /// PyTorch's MultiStepLR).
    pub lr_decay_epochs: Vec<usize>,
    pub lr_decay_factor: f64,
    pub beta: f64,
    pub lambda: f64,
    /// Initial s_p and s_o of the learned loss.
    pub s_p_init: f64,
    pub s_o_init: f64,
    /// The head also sees the previous frame's features (seed 000): its input is doubled.
    pub use_prior: bool,
    pub augment: Augment,
    /// Draw each epoch's batches in a new random order (default). `false` keeps the
    /// training images in data set order, as frames of a video come: seed 002's sequence
    /// test trains both ways. Left out of hashes when on, so that suites from before the
    /// switch keep theirs.
    #[serde(skip_serializing_if = "is_on")]
    pub shuffle: bool,
    /// "flex" (default), "ndarray", "cuda" or "wgpu" (the last two need cargo features).
    pub backend: String,
    /// A share of the training images held out; with it, the epoch of lowest validation loss
    /// is kept instead of the last.
    pub validation_fraction: f64,
    /// A checkpoint folder to initialize the weights from (same architecture).
    pub init_from: Option<String>,
    /// A torchvision state dict (`.pth` or `.safetensors`) to start the backbone from, at width
    /// 1.0; the head starts fresh and pixels are normalized with ImageNet's mean and spread, as
    /// the weights expect. `${VAR}` at its start names a folder through the environment.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pretrained: Option<String>,
    /// In a suite: the training sets (by name) this regressor is trained on; empty: all.
    pub training_sets: Vec<String>,
    /// In a suite: initialize from this same regressor trained on another training set
    /// (seed 001 starts the augmented sets from the weights trained on Real).
    pub init_from_set: Option<String>,
    /// In a suite: the epochs of a training that starts from another training set's weights
    /// (`init_from_set`), its learning-rate steps moved in proportion; default `epochs`. Seed
    /// 001 starts its augmented sets from the Real weights "for faster convergence".
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fine_tune_epochs: Option<usize>,
    pub seed: u64,
    /// In a suite: how many networks to train per training set, with seeds `seed`,
    /// `seed + 1`, ...: the spread between them is the noise `bench compare` measures a
    /// change against. Not part of what a network is (left out of hashes when 1, and
    /// trainings reset it), so that more repeats reuse the ones already trained.
    #[serde(skip_serializing_if = "is_one")]
    pub repeats: usize,
}

fn is_one(n: &usize) -> bool {
    *n == 1
}

fn is_on(b: &bool) -> bool {
    *b
}

impl Default for LearnedConfig {
    fn default() -> Self {
        LearnedConfig {
            name: "learned".into(),
            backbone: BackboneKind::Resnet18,
            head: HeadKind::Gelu,
            loss: LossKind::Static,
            width: 1.0,
            input: [224, 224],
            epochs: 20,
            batch_size: 4,
            lr: 1e-4,
            weight_decay: 0.0,
            lr_decay_epochs: vec![5, 12],
            lr_decay_factor: 0.1,
            beta: 500.0,
            lambda: 1.0,
            s_p_init: 0.0,
            s_o_init: -3.0,
            use_prior: false,
            augment: Augment::default(),
            shuffle: true,
            backend: "flex".into(),
            validation_fraction: 0.0,
            init_from: None,
            pretrained: None,
            training_sets: Vec::new(),
            init_from_set: None,
            fine_tune_epochs: None,
            seed: 0,
            repeats: 1,
        }
    }
}

impl LearnedConfig {
    /// Whether the network regresses seed 002's (x, y, z, theta) instead of a 6-DoF pose.
    pub fn is_xyztheta(&self) -> bool {
        self.head == HeadKind::Xyztheta
    }

    /// Every field's allowed values, in one list: a refusal names the field and its range.
    pub fn validate(&self) -> anyhow::Result<()> {
        use crate::check::{at_least, within};
        let min = self.backbone.min_input();
        anyhow::ensure!(
            self.input[0] >= min && self.input[1] >= min,
            "input must be at least {min} x {min}, got {} x {}",
            self.input[0],
            self.input[1]
        );
        within("width", self.width, "(0, 16]")?;
        at_least("epochs", self.epochs, 1)?;
        at_least("batch_size", self.batch_size, 1)?;
        at_least("repeats", self.repeats, 1)?;
        if let Some(e) = self.fine_tune_epochs {
            at_least("fine_tune_epochs", e, 1)?;
        }
        within("lr", self.lr, "(0, 10]")?;
        within("weight_decay", self.weight_decay, "[0, 1)")?;
        within("lr_decay_factor", self.lr_decay_factor, "(0, 1]")?;
        if let Some(&e) = self.lr_decay_epochs.iter().find(|&&e| e >= self.epochs) {
            anyhow::bail!(
                "lr_decay_epochs must be epochs within 0..{} (0-based), got {e} (the default, [5, 12], is seed 002's schedule for 20 epochs: set lr_decay_epochs for a shorter training)",
                self.epochs
            );
        }
        within("beta", self.beta, "[0, inf)")?;
        within("lambda", self.lambda, "[0, inf)")?;
        within("s_p_init", self.s_p_init, "[-20, 20]")?;
        within("s_o_init", self.s_o_init, "[-20, 20]")?;
        within("validation_fraction", self.validation_fraction, "[0, 1)")?;
        within("augment.shift", self.augment.shift, "[0, 0.5)")?;
        within(
            "augment.rotation_deg",
            self.augment.rotation_deg,
            "[0, 180]",
        )?;
        within("augment.jitter", self.augment.jitter, "[0, 1)")?;
        within("augment.shadow", self.augment.shadow, "[0, 1)")?;
        let pose_loss = matches!(self.loss, LossKind::Static | LossKind::Learned);
        anyhow::ensure!(
            pose_loss != self.is_xyztheta(),
            "loss {:?} does not fit head {:?} (static/learned go with posenet/gelu, cosine/angular with xyztheta)",
            self.loss,
            self.head
        );
        if let Some(path) = &self.pretrained {
            anyhow::ensure!(
                self.width == 1.0,
                "width must be 1.0 with pretrained weights (torchvision's networks are), got {}",
                self.width
            );
            anyhow::ensure!(
                Path::new(path).is_file(),
                "pretrained: {path} does not exist. {}",
                self.backbone.pretrained_download()
            );
        }
        super::device::device_for(&self.backend)?;
        Ok(())
    }

    /// The learning rate in a 0-based epoch.
    pub fn lr_at(&self, epoch: usize) -> f64 {
        let n = self.lr_decay_epochs.iter().filter(|&&d| d <= epoch).count();
        self.lr * self.lr_decay_factor.powi(n as i32)
    }

    /// The config of repeat `r` (0-based) of this regressor: its seed moved by `r`.
    pub fn repeat(&self, r: usize) -> LearnedConfig {
        LearnedConfig {
            seed: self.seed.wrapping_add(r as u64),
            repeats: 1,
            ..self.clone()
        }
    }

    /// The config of a training that starts from another training set's weights: the
    /// `fine_tune_epochs` schedule, each learning-rate step at the same share of the training.
    pub fn fine_tuned(&self) -> LearnedConfig {
        let epochs = self.fine_tune_epochs.unwrap_or(self.epochs);
        let mut lr_decay_epochs: Vec<usize> = self
            .lr_decay_epochs
            .iter()
            .map(|&e| e * epochs / self.epochs)
            .collect();
        lr_decay_epochs.dedup();
        LearnedConfig {
            epochs,
            lr_decay_epochs,
            fine_tune_epochs: None,
            ..self.clone()
        }
    }

    /// The hash of the config (the cache key part that it contributes).
    pub fn hash(&self) -> String {
        crate::cache::key_of(self)
    }
}
