//! What a network regresses (a 6-DoF pose, or seed 002's object position and yaw), how
//! far an estimate is from the truth, and seed 002's labels read as targets.

use std::path::{Path, PathBuf};

use anyhow::Result;
use serde::{Deserialize, Serialize};

use super::config::LossKind;
use crate::geometry::Pose;

/// What a network regresses for one image.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Target {
    /// A 6-DoF camera-to-world pose.
    Pose(Pose),
    /// Seed 002's object position in the camera frame (metres) and yaw (degrees).
    XyzTheta { xyz: [f64; 3], theta_deg: f64 },
}

impl Target {
    pub fn position(&self) -> [f64; 3] {
        match self {
            Target::Pose(p) => [p.position.x, p.position.y, p.position.z],
            Target::XyzTheta { xyz, .. } => *xyz,
        }
    }

    /// The label of the image turned by `angle` radians in its plane about its centre (see
    /// `images::augment`): a 4-DoF object position turns with it, since that is the camera
    /// rolled about its optical axis; a 6-DoF pose stays as it is (PoseNet's practice).
    pub fn turned_in_image(&self, angle: f64) -> Target {
        match *self {
            Target::XyzTheta {
                xyz: [x, y, z],
                theta_deg,
            } if angle != 0.0 => {
                let (s, c) = angle.sin_cos();
                Target::XyzTheta {
                    xyz: [c * x - s * y, s * x + c * y, z],
                    theta_deg,
                }
            }
            _ => *self,
        }
    }

    /// The pose, if this is one.
    pub fn pose(&self) -> Option<Pose> {
        match self {
            Target::Pose(p) => Some(*p),
            _ => None,
        }
    }
}

/// Seed 002's labels (`labels.csv` beside a quadrotor data set) as targets, by image name.
pub fn quadrotor_targets(root: &Path) -> Result<Vec<(PathBuf, Target)>> {
    Ok(crate::data::labels::read_labels(root)?
        .into_iter()
        .map(|l| {
            (
                root.join(&l.image),
                Target::XyzTheta {
                    xyz: [l.x, l.y, l.z],
                    theta_deg: l.theta_deg,
                },
            )
        })
        .collect())
}

/// Angle between two yaws in degrees, in [0, 180].
pub fn theta_error_deg(a_deg: f64, b_deg: f64) -> f64 {
    let d = (a_deg - b_deg).to_radians();
    d.sin().atan2(d.cos()).abs().to_degrees()
}

/// Seed 002's loss of one (x, y, z, theta) estimate, as training computes it: the squared xyz
/// distance plus lambda times the orientation term (`|cos theta - cos theta_hat|` for the
/// cosine loss, `1 - cos(theta - theta_hat)` for the angular one). None for other losses.
pub fn xyztheta_loss(kind: LossKind, lambda: f64, gt: &Target, est: &Target) -> Option<f64> {
    let (
        Target::XyzTheta {
            xyz: a,
            theta_deg: ta,
        },
        Target::XyzTheta {
            xyz: b,
            theta_deg: tb,
        },
    ) = (gt, est)
    else {
        return None;
    };
    let squared: f64 = (0..3).map(|k| (a[k] - b[k]).powi(2)).sum();
    let (ta, tb) = (ta.to_radians(), tb.to_radians());
    let orientation = match kind {
        LossKind::Cosine => (ta.cos() - tb.cos()).abs(),
        LossKind::Angular => 1.0 - (ta - tb).cos(),
        LossKind::Static | LossKind::Learned => return None,
    };
    Some(squared + lambda * orientation)
}

/// Position error (metres) and orientation error (degrees) of an estimate.
pub fn target_errors(gt: &Target, est: &Target) -> (f64, f64) {
    match (gt, est) {
        (Target::Pose(a), Target::Pose(b)) => (
            crate::geometry::position_error(a, b),
            crate::geometry::rotation_error_deg(a, b),
        ),
        (
            Target::XyzTheta {
                xyz: a,
                theta_deg: ta,
            },
            Target::XyzTheta {
                xyz: b,
                theta_deg: tb,
            },
        ) => {
            let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            (d, theta_error_deg(*ta, *tb))
        }
        _ => (f64::INFINITY, f64::INFINITY),
    }
}
