//! Learned absolute pose regression on burn 0.22 (runtime-dispatch API): backbones from the
//! three seed papers, their heads and losses, a training loop on `burn::optim`, batched
//! inference, and checkpoints in burn's file format with a JSON of the config and the
//! normalization beside them.
//!
//! Stages talk through plain types: training takes `(image path, Target)` pairs and returns a
//! [`TrainedModel`] and a [`TrainingLog`]; prediction takes image paths and returns
//! [`Target`]s (or [`Pose`](crate::geometry::Pose)s) with the time per image. The two cached
//! stages are [`train`] (key [`train_key`]) and [`predict`] (key [`predict_key`]).
//!
//! The files, down the flow: `config` (a `[[learned]]` entry), `kernels` (the project's own
//! training kernels on flex), `layers` and `backbone` (the networks' blocks and backbones), `model` (backbone, head and loss), `images` (loading and
//! augmentation), `targets` (what is regressed, and errors), `batch` (the network's tensor
//! layout), `device` (backends), `checkpoint` (a trained model on disk), `train` (the loop and
//! its cache stage), `inference` (batched prediction), `predict` (its cache stage), `curve`
//! (loss curves for the figures).

pub mod backbone;
pub mod batch;
pub mod checkpoint;
pub mod config;
pub mod curve;
pub mod device;
pub mod images;
pub mod inference;
pub mod kernels;
pub mod layers;
pub mod model;
pub mod predict;
pub mod pretrained;
pub mod targets;
pub mod train;

pub use backbone::BackboneKind;
pub use batch::Normalization;
pub use checkpoint::{LOG_FILE, META_FILE, TrainedModel, WEIGHTS_FILE};
pub use config::{Augment, HeadKind, LearnedConfig, LossKind};
pub use curve::LossCurve;
pub use device::device_for;
pub use inference::Prediction;
pub use model::Regressor;
pub use predict::{
    PREDICT_STAGE, Predicted, Predictions, pairs, predict_cached, predict_key, query_cameras,
};
pub use targets::{Target, quadrotor_targets, target_errors, theta_error_deg, xyztheta_loss};
pub use train::{
    EpochRecord, TRAIN_STAGE, TrainOptions, TrainingLog, train, train_cached, train_key,
};
