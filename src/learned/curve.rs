//! A training's loss curve as the figures and the recordings draw it.

use super::train::{EpochRecord, TrainingLog};

/// The per-epoch losses of one learned method trained on one training set (evaluated on
/// `sequence`, which may be empty when training does not depend on it).
#[derive(Debug, Clone, PartialEq)]
pub struct LossCurve {
    pub method: String,
    pub training_set: String,
    pub sequence: String,
    pub epochs: Vec<EpochRecord>,
}

impl LossCurve {
    pub fn from_log(method: &str, training_set: &str, sequence: &str, log: &TrainingLog) -> Self {
        LossCurve {
            method: method.into(),
            training_set: training_set.into(),
            sequence: sequence.into(),
            epochs: log.epochs.clone(),
        }
    }
}
