//! Local features: keypoints and descriptors, the plain types every classical stage
//! exchanges, whatever detector produced them.

use serde::{Deserialize, Serialize};

/// A detected keypoint in OpenCV pixel coordinates (integer values are pixel centres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Keypoint {
    pub x: f32,
    pub y: f32,
    /// Diameter of the meaningful neighbourhood, in pixels (OpenCV's `KeyPoint::size`).
    pub size: f32,
    /// Dominant orientation in degrees in [0, 360), or -1 when not computed (upright).
    pub angle: f32,
    /// Detector response: larger is stronger.
    pub response: f32,
    /// Pyramid octave the keypoint was found in.
    pub octave: i32,
}

/// One descriptor per keypoint, row-major.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Descriptors {
    /// Real-valued descriptors (SURF: 64, SIFT: 128), compared with L2.
    Float { dim: usize, data: Vec<f32> },
    /// Binary descriptors (ORB: 32 bytes), compared with the Hamming distance.
    Binary { bytes: usize, data: Vec<u8> },
}

impl Descriptors {
    pub fn len(&self) -> usize {
        match self {
            Descriptors::Float { dim, data } => data.len().checked_div(*dim).unwrap_or(0),
            Descriptors::Binary { bytes, data } => data.len().checked_div(*bytes).unwrap_or(0),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Descriptor `i` as real values: binary descriptors are unpacked to one 0/1 value per
    /// bit (least significant bit first), as k-means needs.
    pub fn row_f32(&self, i: usize) -> Vec<f32> {
        match self {
            Descriptors::Float { dim, data } => data[i * dim..(i + 1) * dim].to_vec(),
            Descriptors::Binary { bytes, data } => data[i * bytes..(i + 1) * bytes]
                .iter()
                .flat_map(|b| (0..8).map(move |k| ((b >> k) & 1) as f32))
                .collect(),
        }
    }

    /// Length of `row_f32`.
    pub fn row_dim(&self) -> usize {
        match self {
            Descriptors::Float { dim, .. } => *dim,
            Descriptors::Binary { bytes, .. } => bytes * 8,
        }
    }
}

/// Keypoints and their descriptors, in the same order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Features {
    pub keypoints: Vec<Keypoint>,
    pub descriptors: Descriptors,
}

impl Features {
    /// The pixel position of keypoint `i`.
    pub fn pixel(&self, i: usize) -> [f64; 2] {
        let k = &self.keypoints[i];
        [k.x as f64, k.y as f64]
    }
}
