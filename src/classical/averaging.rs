//! Poses from what retrieval and two-view geometry give: weighted means of training poses,
//! rotation averaging, and the least-squares intersection of rays.

use nalgebra::{Matrix3, Matrix4, Quaternion, UnitQuaternion, Vector3, Vector4};

use crate::geometry::Pose;

/// The weighted average rotation (Markley et al. 2007): the principal eigenvector of
/// sum w q q^T, which is independent of the signs of the quaternions.
pub fn average_rotation(rotations: &[(UnitQuaternion<f64>, f64)]) -> UnitQuaternion<f64> {
    let mut m = Matrix4::zeros();
    for (q, w) in rotations {
        let v: Vector4<f64> = q.as_vector().clone_owned();
        m += v * v.transpose() * *w;
    }
    let eigen = m.symmetric_eigen();
    let best = eigen.eigenvalues.imax();
    let v = eigen.eigenvectors.column(best);
    // as_vector is (i, j, k, w).
    UnitQuaternion::from_quaternion(Quaternion::new(v[3], v[0], v[1], v[2]))
}

/// Similarity-weighted mean of poses: weighted mean of the positions, averaged rotation.
pub fn weighted_mean(poses: &[(Pose, f64)]) -> Option<Pose> {
    let total: f64 = poses.iter().map(|(_, w)| w).sum();
    if poses.is_empty() || total <= 0.0 {
        return None;
    }
    let position = poses
        .iter()
        .map(|(p, w)| p.position * *w)
        .sum::<Vector3<f64>>()
        / total;
    let rotation = average_rotation(
        &poses
            .iter()
            .map(|(p, w)| (p.rotation, *w))
            .collect::<Vec<_>>(),
    );
    Some(Pose::new(position, rotation))
}

/// The point closest to all rays (origin, direction) in the least-squares sense:
/// minimizes sum |(I - d d^T)(x - o)|^2. None with fewer than two rays or when they are
/// (nearly) parallel, which leaves the point along them undetermined.
pub fn intersect_rays(rays: &[(Vector3<f64>, Vector3<f64>)]) -> Option<Vector3<f64>> {
    if rays.len() < 2 {
        return None;
    }
    let mut a = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for (o, d) in rays {
        let d = d.normalize();
        let p = Matrix3::identity() - d * d.transpose();
        a += p;
        b += p * o;
    }
    // The smallest eigenvalue measures how well the rays pin the point down along their
    // common direction: ~ n sin^2(angle between rays).
    let eigen = a.symmetric_eigen();
    if eigen.eigenvalues.min() < 1e-3 * rays.len() as f64 {
        return None;
    }
    a.try_inverse().map(|inv| inv * b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::quaternion_angle_deg;

    #[test]
    fn rays_through_a_point_intersect_there() {
        let x = Vector3::new(1.0, 2.0, 3.0);
        let origins = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(5.0, 0.0, 1.0),
            Vector3::new(0.0, 7.0, -2.0),
        ];
        let rays: Vec<_> = origins.iter().map(|o| (*o, x - o)).collect();
        assert!((intersect_rays(&rays).unwrap() - x).norm() < 1e-9);
        // Two parallel rays do not determine a point.
        let parallel = [
            (Vector3::zeros(), Vector3::x()),
            (Vector3::y(), Vector3::x()),
        ];
        assert!(intersect_rays(&parallel).is_none());
    }

    #[test]
    fn averages_of_rotations_and_poses() {
        let about_z =
            |deg: f64| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), deg.to_radians());
        // Equal weights of +10 and -10 degrees about z average to the identity, also when
        // one quaternion has its sign flipped.
        let flipped = UnitQuaternion::new_unchecked(-about_z(-10.0).into_inner());
        let avg = average_rotation(&[(about_z(10.0), 1.0), (flipped, 1.0)]);
        assert!(quaternion_angle_deg(&avg, &UnitQuaternion::identity()) < 1e-9);
        // Weights 3:1 between 0 and 20 degrees give about 5 degrees.
        let avg = average_rotation(&[(about_z(0.0), 3.0), (about_z(20.0), 1.0)]);
        assert!((quaternion_angle_deg(&avg, &UnitQuaternion::identity()) - 5.0).abs() < 0.1);
        let p = weighted_mean(&[
            (Pose::new(Vector3::new(0.0, 0.0, 0.0), about_z(0.0)), 3.0),
            (Pose::new(Vector3::new(4.0, 0.0, 0.0), about_z(0.0)), 1.0),
        ])
        .unwrap();
        assert!((p.position - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
    }
}
