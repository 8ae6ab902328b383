//! Reference predictors: two rows that need no training, against which a learned row is
//! read: every learned row has its references beside it.
//!
//! - `mean-pose` predicts the training set's mean pose for every query: a network at that
//!   level learned nothing about the image. The mean position is the arithmetic mean; the
//!   mean rotation is the chordal L2 mean, the unit quaternion that is the principal
//!   eigenvector of the sum of `q qᵀ` (blind to the sign of each `q`), which for rotations
//!   about one axis is the rotation by the circular mean of their angles. For seed 002's
//!   (x, y, z, theta) it is the mean xyz and the circular mean of theta.
//! - `nearest-training-pose` predicts, for each query, the training target nearest its
//!   ground-truth position: an oracle, the best that retrieving one training image could
//!   reach.

use nalgebra::{Matrix4, Quaternion, UnitQuaternion, Vector3};

use super::{Family, MethodResult, QueryResult};
use crate::geometry::Pose;
use crate::learned::Target;

pub const MEAN_POSE: &str = "mean-pose";
pub const NEAREST_TRAINING_POSE: &str = "nearest-training-pose";

/// A learned row not at least this much better than `mean-pose` in position (its median
/// position error over mean-pose's above `1 - NOT_LEARNED_MARGIN`) is flagged "not learned".
pub const NOT_LEARNED_MARGIN: f64 = 0.25;

/// The circular mean of angles in degrees, in [0, 360); NaN when they cancel out.
pub fn circular_mean_deg(angles: &[f64]) -> f64 {
    let (s, c) = angles.iter().fold((0.0, 0.0), |(s, c), a| {
        let r = a.to_radians();
        (s + r.sin(), c + r.cos())
    });
    if s.hypot(c) < 1e-12 {
        return f64::NAN;
    }
    s.atan2(c).to_degrees().rem_euclid(360.0)
}

/// The chordal L2 mean of rotations (identity for none).
pub fn mean_rotation(rotations: &[UnitQuaternion<f64>]) -> UnitQuaternion<f64> {
    let mut m = Matrix4::<f64>::zeros();
    for q in rotations {
        let v = q.as_vector();
        m += v * v.transpose();
    }
    let eig = m.symmetric_eigen();
    let (i, _) =
        eig.eigenvalues
            .iter()
            .enumerate()
            .fold((0, f64::NEG_INFINITY), |best, (i, &v)| {
                if v > best.1 { (i, v) } else { best }
            });
    let v = eig.eigenvectors.column(i);
    // nalgebra stores (i, j, k, w).
    let q = Quaternion::new(v[3], v[0], v[1], v[2]);
    if q.norm() < 1e-12 {
        return UnitQuaternion::identity();
    }
    UnitQuaternion::from_quaternion(q)
}

/// The mean of training targets: mean pose, or mean xyz and circular mean theta. None for
/// no targets or a mix of kinds.
pub fn mean_target(train: &[Target]) -> Option<Target> {
    let n = train.len() as f64;
    match train.first()? {
        Target::Pose(_) => {
            let poses: Vec<Pose> = train.iter().map(|t| t.pose()).collect::<Option<_>>()?;
            let position = poses.iter().map(|p| p.position).sum::<Vector3<f64>>() / n;
            let rotations: Vec<UnitQuaternion<f64>> = poses.iter().map(|p| p.rotation).collect();
            Some(Target::Pose(Pose::new(position, mean_rotation(&rotations))))
        }
        Target::XyzTheta { .. } => {
            let mut xyz = [0.0; 3];
            let mut thetas = Vec::with_capacity(train.len());
            for t in train {
                let Target::XyzTheta { xyz: p, theta_deg } = t else {
                    return None;
                };
                for k in 0..3 {
                    xyz[k] += p[k] / n;
                }
                thetas.push(*theta_deg);
            }
            let theta = circular_mean_deg(&thetas);
            Some(Target::XyzTheta {
                xyz,
                theta_deg: if theta.is_nan() { 0.0 } else { theta },
            })
        }
    }
}

/// The training target whose position is nearest `query`'s (first on ties).
pub fn nearest_target(train: &[Target], query: &Target) -> Option<Target> {
    let q = query.position();
    let d2 = |t: &Target| {
        let p = t.position();
        (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>()
    };
    train
        .iter()
        .fold(None, |best: Option<(&Target, f64)>, t| {
            let d = d2(t);
            match best {
                Some((_, b)) if b <= d => best,
                _ => Some((t, d)),
            }
        })
        .map(|(t, _)| *t)
}

/// Both reference rows' per-query results for the queries `test` (name, ground truth) of a
/// training set with targets `train`.
pub fn reference_queries(
    train: &[Target],
    test: &[(String, Target)],
) -> Vec<(&'static str, Vec<QueryResult>)> {
    let mean = mean_target(train);
    let of = |estimate: &dyn Fn(&Target) -> Option<Target>| -> Vec<QueryResult> {
        test.iter()
            .map(|(name, gt)| QueryResult::new(name.clone(), *gt, estimate(gt), false))
            .collect()
    };
    vec![
        (MEAN_POSE, of(&|_| mean)),
        (NEAREST_TRAINING_POSE, of(&|gt| nearest_target(train, gt))),
    ]
}

/// A learned row's median errors over `mean-pose`'s on the same set and sequence:
/// (position, rotation). None when there is no such reference or it is not finite.
pub fn ratio_to_mean_pose(r: &MethodResult, all: &[MethodResult]) -> Option<(f64, f64)> {
    let m = all.iter().find(|m| {
        m.family == Family::Reference
            && m.method == MEAN_POSE
            && m.training_set == r.training_set
            && m.sequence == r.sequence
    })?;
    let ratio = |a: f64, b: f64| (b.is_finite() && b > 0.0).then(|| a / b);
    Some((
        ratio(r.all.median_position_m, m.all.median_position_m)?,
        ratio(r.all.median_rotation_deg, m.all.median_rotation_deg).unwrap_or(f64::NAN),
    ))
}

/// Whether a learned row is no better than predicting the mean pose (by the margin).
pub fn not_learned(position_ratio: f64) -> bool {
    position_ratio > 1.0 - NOT_LEARNED_MARGIN
}

#[cfg(test)]
mod tests {
    use super::*;

    fn yaw(deg: f64) -> UnitQuaternion<f64> {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), deg.to_radians())
    }

    #[test]
    fn the_circular_mean_crosses_zero() {
        // 350° and 10°: 0°, not the arithmetic 180°.
        let m = circular_mean_deg(&[350.0, 10.0]);
        assert!(m.min(360.0 - m) < 1e-9, "{m}");
        assert!((circular_mean_deg(&[80.0, 100.0]) - 90.0).abs() < 1e-9);
        assert!(circular_mean_deg(&[0.0, 180.0]).is_nan());
    }

    #[test]
    fn the_mean_rotation_about_one_axis_is_the_circular_mean_of_its_angles() {
        // 0°, 10°, 50° about z: atan2(sin 0 + sin 10 + sin 50, cos 0 + cos 10 + cos 50)
        // = atan2(0.93969, 2.62760) = 19.678°, not the arithmetic 20°.
        let m = mean_rotation(&[yaw(0.0), yaw(10.0), yaw(50.0)]);
        let (axis, angle) = m.axis_angle().unwrap();
        assert!(axis.z.abs() > 1.0 - 1e-9, "{axis:?}");
        assert!(
            (angle.to_degrees() * axis.z.signum() - 19.678).abs() < 1e-3,
            "{}",
            angle.to_degrees()
        );
        // The sign of a quaternion does not matter.
        let flipped = UnitQuaternion::new_unchecked(-yaw(50.0).into_inner());
        let m2 = mean_rotation(&[yaw(0.0), yaw(10.0), flipped]);
        assert!(m.angle_to(&m2) < 1e-9);
    }

    #[test]
    fn reference_rows_predict_the_mean_and_the_nearest_training_target() {
        let pose = |x: f64, deg: f64| Target::Pose(Pose::new(Vector3::new(x, 0.0, 0.0), yaw(deg)));
        let train = [pose(0.0, 0.0), pose(2.0, 20.0), pose(10.0, 40.0)];
        let test = vec![
            ("a".to_string(), pose(4.0, 20.0)),
            ("b".to_string(), pose(9.0, 35.0)),
        ];
        let rows = reference_queries(&train, &test);
        let (name, mean) = &rows[0];
        assert_eq!(*name, MEAN_POSE);
        // The mean is at x = 4 and rotated by about 20°: query a is on it.
        assert!(mean[0].position_error_m < 1e-12);
        assert!((mean[1].position_error_m - 5.0).abs() < 1e-12);
        assert!(
            mean[0].rotation_error_deg < 0.1,
            "{}",
            mean[0].rotation_error_deg
        );
        let (name, nearest) = &rows[1];
        assert_eq!(*name, NEAREST_TRAINING_POSE);
        // a is 2 m from the camera at x = 2, b 1 m from the one at x = 10 (5° off).
        assert!((nearest[0].position_error_m - 2.0).abs() < 1e-12);
        assert!((nearest[1].position_error_m - 1.0).abs() < 1e-12);
        assert!((nearest[1].rotation_error_deg - 5.0).abs() < 1e-9);
        // Seed 002's targets: the circular mean of theta across 0/360.
        let xt = |x: f64, t: f64| Target::XyzTheta {
            xyz: [x, 1.0, 2.0],
            theta_deg: t,
        };
        let Some(Target::XyzTheta { xyz, theta_deg }) =
            mean_target(&[xt(1.0, 350.0), xt(3.0, 20.0)])
        else {
            panic!("a 4-DoF mean");
        };
        assert_eq!(xyz, [2.0, 1.0, 2.0]);
        assert!((theta_deg - 5.0).abs() < 1e-9, "{theta_deg}");
    }

    #[test]
    fn a_row_at_the_mean_pose_level_is_not_learned() {
        assert!(not_learned(1.0));
        assert!(not_learned(0.8));
        assert!(!not_learned(0.74));
    }
}
