//! Images and targets in the network's layout: normalized pixel batches, standardized
//! positions followed by a quaternion or theta, and output rows back to targets.

use burn::tensor::{Device, Tensor, TensorData};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::images;
use super::targets::Target;
use crate::geometry::{Pose, canonical};

/// The normalization a model was trained with, stored beside its weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normalization {
    /// Training mean and spread of the position (or xyz) targets, per axis.
    pub pos_mean: [f64; 3],
    pub pos_std: [f64; 3],
    /// Per-channel pixel mean and spread (pixels in [0, 1]).
    pub pixel_mean: [f32; 3],
    pub pixel_std: [f32; 3],
}

/// Images `[n, 3, h, w]`, normalized, from in-memory images.
pub(crate) fn image_batch(
    images: &[&images::Chw],
    norm: &Normalization,
    device: &Device,
) -> Tensor<4> {
    let (w, h) = (images[0].w, images[0].h);
    let plane = w * h;
    let mut data = Vec::with_capacity(images.len() * 3 * plane);
    for im in images {
        for c in 0..3 {
            let (m, s) = (norm.pixel_mean[c], norm.pixel_std[c]);
            data.extend(
                im.data[c * plane..(c + 1) * plane]
                    .iter()
                    .map(|v| (v - m) / s),
            );
        }
    }
    Tensor::from_data(TensorData::new(data, [images.len(), 3, h, w]), device)
}

/// A target in the network's layout: standardized position, then quaternion (w, x, y, z) or
/// theta in radians.
pub(crate) fn target_row(t: &Target, norm: &Normalization) -> Vec<f32> {
    let p = t.position();
    let mut row: Vec<f32> = (0..3)
        .map(|i| ((p[i] - norm.pos_mean[i]) / norm.pos_std[i]) as f32)
        .collect();
    match t {
        Target::Pose(pose) => {
            let q = canonical(pose.rotation);
            row.extend([q.w as f32, q.i as f32, q.j as f32, q.k as f32]);
        }
        Target::XyzTheta { theta_deg, .. } => row.push(theta_deg.to_radians() as f32),
    }
    row
}

/// A network output row back to a target.
pub(crate) fn row_target(row: &[f32], norm: &Normalization, xyztheta: bool) -> Target {
    let p: Vec<f64> = (0..3)
        .map(|i| row[i] as f64 * norm.pos_std[i] + norm.pos_mean[i])
        .collect();
    if xyztheta {
        let t = row[3] as f64;
        Target::XyzTheta {
            xyz: [p[0], p[1], p[2]],
            theta_deg: t.sin().atan2(t.cos()).to_degrees(),
        }
    } else {
        let q = Quaternion::new(row[3] as f64, row[4] as f64, row[5] as f64, row[6] as f64);
        let q = if q.norm() > 1e-12 {
            UnitQuaternion::from_quaternion(q)
        } else {
            UnitQuaternion::identity()
        };
        Target::Pose(Pose::new(Vector3::new(p[0], p[1], p[2]), canonical(q)))
    }
}
