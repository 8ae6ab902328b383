//! A trained network and its checkpoint: `model.bpk` (burn's file format) with a JSON of the
//! config and the normalization beside it.

use std::path::Path;

use anyhow::{Context, Result};
use burn::module::Module;
use burn::tensor::Device;
use serde::{Deserialize, Serialize};

use super::batch::Normalization;
use super::config::LearnedConfig;
use super::device::device_for;
use super::model::Regressor;

/// A trained network with what is needed to use it.
#[derive(Debug, Clone)]
pub struct TrainedModel {
    pub config: LearnedConfig,
    pub norm: Normalization,
    /// The network in inference mode on the config's (non-autodiff) device.
    pub model: Regressor,
    pub device: Device,
}

impl TrainedModel {
    /// Writes `model.bpk` (burn's file format) and `meta.json` (config, its hash,
    /// normalization) into `dir`.
    pub fn save(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        self.model
            .clone()
            .save_file(dir.join(WEIGHTS_FILE))
            .map_err(|e| anyhow::anyhow!("saving weights: {e:?}"))?;
        let meta = Meta {
            config: self.config.clone(),
            config_hash: self.config.hash(),
            norm: self.norm.clone(),
        };
        std::fs::write(dir.join(META_FILE), serde_json::to_vec_pretty(&meta)?)?;
        Ok(())
    }

    /// Loads a checkpoint saved by [`TrainedModel::save`], on `backend` (default: the one in
    /// its config).
    pub fn load(dir: &Path, backend: Option<&str>) -> Result<Self> {
        let meta: Meta = serde_json::from_slice(
            &std::fs::read(dir.join(META_FILE))
                .with_context(|| format!("reading {}", dir.join(META_FILE).display()))?,
        )?;
        let mut config = meta.config;
        if let Some(b) = backend {
            config.backend = b.to_string();
        }
        let device = device_for(&config.backend)?;
        let model = Regressor::new(&config, &device)
            .try_load_file(dir.join(WEIGHTS_FILE))
            .map_err(|e| anyhow::anyhow!("loading {}: {e:?}", dir.join(WEIGHTS_FILE).display()))?
            .valid();
        Ok(TrainedModel {
            config,
            norm: meta.norm,
            model,
            device,
        })
    }
}

pub const WEIGHTS_FILE: &str = "model.bpk";
pub const META_FILE: &str = "meta.json";
pub const LOG_FILE: &str = "log.json";

#[derive(Debug, Serialize, Deserialize)]
struct Meta {
    config: LearnedConfig,
    config_hash: String,
    norm: Normalization,
}
