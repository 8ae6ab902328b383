//! Camera poses and the conventions of ARCHITECTURE.md: camera-to-world, OpenCV camera axes
//! (x right, y down, z forward), unit quaternions (w, x, y, z) stored with w >= 0.

mod camera;
mod reproject;

pub use camera::Camera;
pub use reproject::{Reprojection, reproject_image};

use nalgebra::{Matrix3, Matrix4, Quaternion, Rotation3, UnitQuaternion, Vector3};

/// A camera pose: `position` is the camera centre in world coordinates (metres),
/// `rotation` rotates camera axes into world axes.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(into = "PoseRecord", from = "PoseRecord")]
pub struct Pose {
    pub position: Vector3<f64>,
    pub rotation: UnitQuaternion<f64>,
}

/// How a pose is written in JSON and caches: position and (w, x, y, z).
#[derive(serde::Serialize, serde::Deserialize)]
struct PoseRecord {
    position: [f64; 3],
    wxyz: [f64; 4],
}

impl From<Pose> for PoseRecord {
    fn from(p: Pose) -> Self {
        PoseRecord {
            position: p.position.into(),
            wxyz: p.wxyz(),
        }
    }
}

impl From<PoseRecord> for Pose {
    fn from(r: PoseRecord) -> Self {
        let [w, x, y, z] = r.wxyz;
        Pose::new(
            Vector3::from(r.position),
            UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
        )
    }
}

impl Pose {
    pub fn new(position: Vector3<f64>, rotation: UnitQuaternion<f64>) -> Self {
        Pose {
            position,
            rotation: canonical(rotation),
        }
    }

    /// A camera at `eye` whose optical axis points at `target`, with image "up" towards `up`.
    pub fn look_at(eye: Vector3<f64>, target: Vector3<f64>, up: Vector3<f64>) -> Self {
        let forward = (target - eye).normalize();
        let right = forward.cross(&up).normalize();
        let down = forward.cross(&right);
        let m = Matrix3::from_columns(&[right, down, forward]);
        Pose::new(
            eye,
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m)),
        )
    }

    /// (w, x, y, z) with w >= 0.
    pub fn wxyz(&self) -> [f64; 4] {
        let q = self.rotation.quaternion();
        [q.w, q.i, q.j, q.k]
    }

    pub fn rotation_matrix(&self) -> Matrix3<f64> {
        self.rotation.to_rotation_matrix().into_inner()
    }

    /// World point to camera coordinates.
    pub fn world_to_camera(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation.inverse_transform_vector(&(p - self.position))
    }

    /// Camera-frame point to world coordinates.
    pub fn camera_to_world(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation.transform_vector(p) + self.position
    }

    /// 4x4 camera-to-world matrix (7-Scenes `.pose.txt`).
    pub fn to_matrix(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&self.rotation_matrix());
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.position);
        m
    }

    /// From a camera-to-world matrix whose upper-left block is a rotation (re-orthonormalized,
    /// so that a matrix written with a few decimals still gives a unit quaternion).
    pub fn from_matrix(m: &Matrix4<f64>) -> Self {
        let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
        let t: Vector3<f64> = m.fixed_view::<3, 1>(0, 3).into_owned();
        Pose::new(t, UnitQuaternion::from_matrix(&r))
    }

    /// Cambridge Landmarks: `X Y Z` is the camera centre, `W P Q R` the world-to-camera
    /// rotation in w, x, y, z order.
    pub fn from_cambridge(xyz: [f64; 3], wpqr: [f64; 4]) -> Self {
        let q_wc =
            UnitQuaternion::from_quaternion(Quaternion::new(wpqr[0], wpqr[1], wpqr[2], wpqr[3]));
        Pose::new(Vector3::from(xyz), q_wc.inverse())
    }

    pub fn to_cambridge(&self) -> ([f64; 3], [f64; 4]) {
        let q = canonical(self.rotation.inverse());
        let q = q.quaternion();
        (self.position.into(), [q.w, q.i, q.j, q.k])
    }

    /// KITTI odometry: 12 numbers, a row-major 3x4 camera-to-world matrix.
    pub fn from_kitti(row: &[f64; 12]) -> Self {
        let mut m = Matrix4::identity();
        for r in 0..3 {
            for c in 0..4 {
                m[(r, c)] = row[r * 4 + c];
            }
        }
        Pose::from_matrix(&m)
    }

    pub fn to_kitti(&self) -> [f64; 12] {
        let m = self.to_matrix();
        std::array::from_fn(|i| m[(i / 4, i % 4)])
    }

    /// visuallocalization.net (Aachen, RobotCar Seasons, ...): `qw qx qy qz tx ty tz`, the
    /// world-to-camera rotation and translation, so that x_cam = R x_world + t.
    pub fn from_visuallocalization(wxyz: [f64; 4], t: [f64; 3]) -> Self {
        let q_wc =
            UnitQuaternion::from_quaternion(Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]));
        let rotation = q_wc.inverse();
        let position = -(rotation.transform_vector(&Vector3::from(t)));
        Pose::new(position, rotation)
    }

    pub fn to_visuallocalization(&self) -> ([f64; 4], [f64; 3]) {
        let q_wc = canonical(self.rotation.inverse());
        let t = -(q_wc.transform_vector(&self.position));
        let q = q_wc.quaternion();
        ([q.w, q.i, q.j, q.k], t.into())
    }
}

/// The representative with w >= 0 (q and -q are the same rotation).
pub fn canonical(q: UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    if q.quaternion().w < 0.0 {
        UnitQuaternion::new_unchecked(-q.into_inner())
    } else {
        q
    }
}

/// |c_est - c_gt| in metres.
pub fn position_error(gt: &Pose, est: &Pose) -> f64 {
    (est.position - gt.position).norm()
}

/// Angle of R_gt^T R_est in degrees, as 2 atan2(|v|, |w|) of q_gt^-1 q_est: stable near 0 and
/// 180 degrees and insensitive to the sign of either quaternion.
pub fn rotation_error_deg(gt: &Pose, est: &Pose) -> f64 {
    quaternion_angle_deg(&gt.rotation, &est.rotation)
}

pub fn quaternion_angle_deg(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    let d = a.inverse() * b;
    let q = d.quaternion();
    2.0 * q.imag().norm().atan2(q.w.abs()).to_degrees()
}

/// Spherical interpolation of poses: linear in position, slerp in rotation.
pub fn interpolate(a: &Pose, b: &Pose, t: f64) -> Pose {
    let position = a.position.lerp(&b.position, t);
    let rotation = a
        .rotation
        .try_slerp(&b.rotation, t, 1e-9)
        .unwrap_or(a.rotation);
    Pose::new(position, rotation)
}
