//! The labels file of a 4-DoF object data set (seed 002): one row per image with the
//! object position in the camera frame (x, y, z, metres) and its heading theta (degrees).

use std::path::Path;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

/// The label of one image.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct LabelRow {
    pub image: String,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub theta_deg: f64,
}

pub const LABELS_FILE: &str = "labels.csv";

/// Writes `labels.csv` into the data set folder `out`, whole or not at all.
pub fn write_labels(out: &Path, labels: &[LabelRow]) -> Result<()> {
    crate::io::write_atomic_with(&out.join(LABELS_FILE), |tmp| {
        let mut w =
            csv::Writer::from_path(tmp).with_context(|| format!("creating {}", tmp.display()))?;
        for l in labels {
            w.serialize(l)?;
        }
        w.flush()?;
        Ok(())
    })
}

/// Reads `labels.csv` from the data set folder `root`; errors name the file and line.
pub fn read_labels(root: &Path) -> Result<Vec<LabelRow>> {
    let path = root.join(LABELS_FILE);
    let mut r =
        csv::Reader::from_path(&path).with_context(|| format!("reading {}", path.display()))?;
    r.deserialize()
        .enumerate()
        .map(|(i, row)| row.with_context(|| format!("{}:{}", path.display(), i + 2)))
        .collect()
}
