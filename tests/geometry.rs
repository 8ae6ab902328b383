//! Pose conventions and errors against values derived by hand.

use std::f64::consts::FRAC_1_SQRT_2;

use locbench::geometry::{Pose, position_error, rotation_error_deg};
use nalgebra::{Matrix4, Quaternion, UnitQuaternion, Vector3};

fn pose_wxyz(w: f64, x: f64, y: f64, z: f64) -> Pose {
    Pose::new(
        Vector3::zeros(),
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
    )
}

fn about_z(deg: f64) -> Pose {
    let h = 0.5 * deg.to_radians();
    pose_wxyz(h.cos(), 0.0, 0.0, h.sin())
}

#[test]
fn a_quarter_turn_is_ninety_degrees() {
    let e = rotation_error_deg(
        &pose_wxyz(1.0, 0.0, 0.0, 0.0),
        &pose_wxyz(FRAC_1_SQRT_2, 0.0, 0.0, FRAC_1_SQRT_2),
    );
    assert!((e - 90.0).abs() < 1e-9, "{e}");
}

#[test]
fn q_and_minus_q_are_the_same_rotation() {
    let q = Quaternion::new(0.3, -0.5, 0.6, 0.2);
    let a = Pose {
        position: Vector3::zeros(),
        rotation: UnitQuaternion::from_quaternion(q),
    };
    let b = Pose {
        position: Vector3::zeros(),
        rotation: UnitQuaternion::from_quaternion(-q),
    };
    assert!(rotation_error_deg(&a, &b).abs() < 1e-9);
}

#[test]
fn small_and_near_half_turn_angles_are_accurate() {
    for deg in [1e-4, 1e-3, 0.01, 0.5, 179.0, 179.99, 179.999, 180.0] {
        let e = rotation_error_deg(&about_z(0.0), &about_z(deg));
        assert!((e - deg).abs() < 1e-4, "{deg}: {e}");
        // The same angle about an oblique axis, composed with an arbitrary base rotation.
        let axis = nalgebra::Unit::new_normalize(Vector3::new(1.0, -2.0, 0.5));
        let base = UnitQuaternion::from_euler_angles(0.3, -1.1, 2.0);
        let a = Pose::new(Vector3::zeros(), base);
        let b = Pose::new(
            Vector3::zeros(),
            base * UnitQuaternion::from_axis_angle(&axis, deg.to_radians()),
        );
        let e = rotation_error_deg(&a, &b);
        assert!((e - deg).abs() < 1e-4, "oblique {deg}: {e}");
    }
}

#[test]
fn position_error_is_euclidean() {
    let a = Pose::new(Vector3::new(1.0, 2.0, 3.0), UnitQuaternion::identity());
    let b = Pose::new(Vector3::new(4.0, 6.0, 3.0), UnitQuaternion::identity());
    assert_eq!(position_error(&a, &b), 5.0);
}

#[test]
fn cambridge_line_maps_to_the_hand_computed_pose() {
    // `seq1/frame00001.png 10 20 30 0.7071068 0 0 0.7071068`: the world-to-camera rotation
    // is +90 degrees about z, so camera-to-world is -90 degrees about z: (c45, 0, 0, -s45).
    let p = Pose::from_cambridge([10.0, 20.0, 30.0], [FRAC_1_SQRT_2, 0.0, 0.0, FRAC_1_SQRT_2]);
    assert_eq!(p.position, Vector3::new(10.0, 20.0, 30.0));
    let [w, x, y, z] = p.wxyz();
    assert!((w - FRAC_1_SQRT_2).abs() < 1e-12 && x.abs() < 1e-12 && y.abs() < 1e-12);
    assert!((z + FRAC_1_SQRT_2).abs() < 1e-12);
    // The camera's x axis (right) is the world's -y axis: R_cw e_x = Rz(-90) e_x = (0, -1, 0).
    let right = p.rotation * Vector3::x();
    assert!((right - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
    // And back to the file's numbers.
    let (xyz, wpqr) = p.to_cambridge();
    assert_eq!(xyz, [10.0, 20.0, 30.0]);
    assert!((wpqr[0] - FRAC_1_SQRT_2).abs() < 1e-12 && (wpqr[3] - FRAC_1_SQRT_2).abs() < 1e-12);
}

#[test]
fn seven_scenes_matrix_maps_to_the_hand_computed_pose() {
    // Camera-to-world: rotation of +90 degrees about x, camera centre (1, 2, 3).
    #[rustfmt::skip]
    let m = Matrix4::new(
        1.0, 0.0, 0.0, 1.0,
        0.0, 0.0, -1.0, 2.0,
        0.0, 1.0, 0.0, 3.0,
        0.0, 0.0, 0.0, 1.0,
    );
    let p = Pose::from_matrix(&m);
    assert_eq!(p.position, Vector3::new(1.0, 2.0, 3.0));
    let [w, x, y, z] = p.wxyz();
    assert!(
        (w - FRAC_1_SQRT_2).abs() < 1e-12
            && (x - FRAC_1_SQRT_2).abs() < 1e-12
            && y.abs() < 1e-12
            && z.abs() < 1e-12
    );
    assert!((p.to_matrix() - m).norm() < 1e-12);
    // The optical axis (camera z) points along world -y... R e_z = third column = (0, -1, 0).
    assert!((p.rotation * Vector3::z() - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
}

#[test]
fn kitti_and_visuallocalization_round_trip() {
    let p = Pose::new(
        Vector3::new(-3.0, 0.5, 12.0),
        UnitQuaternion::from_euler_angles(0.2, 0.4, -2.5),
    );
    let back = Pose::from_kitti(&p.to_kitti());
    assert!(position_error(&p, &back) < 1e-12 && rotation_error_deg(&p, &back) < 1e-9);
    let (q, t) = p.to_visuallocalization();
    // x_cam = R_wc x_world + t, so the camera centre maps to the origin.
    let r_wc = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
    assert!((r_wc * p.position + Vector3::from(t)).norm() < 1e-12);
    let back = Pose::from_visuallocalization(q, t);
    assert!(position_error(&p, &back) < 1e-12 && rotation_error_deg(&p, &back) < 1e-9);
}

#[test]
fn quaternions_are_stored_with_non_negative_w() {
    let p = pose_wxyz(-0.5, 0.5, 0.5, 0.5);
    assert!(p.wxyz()[0] > 0.0);
    assert!(rotation_error_deg(&p, &pose_wxyz(0.5, -0.5, -0.5, -0.5)) < 1e-9);
}

#[test]
fn look_at_points_the_optical_axis_at_the_target() {
    let eye = Vector3::new(1.0, 1.0, 1.6);
    let p = Pose::look_at(eye, Vector3::new(11.0, 1.0, 1.6), Vector3::z());
    let c = p.world_to_camera(&Vector3::new(11.0, 1.0, 1.6));
    assert!((c - Vector3::new(0.0, 0.0, 10.0)).norm() < 1e-12);
    // Camera y is down: a point above the target has negative y.
    assert!(p.world_to_camera(&Vector3::new(11.0, 1.0, 2.6)).y < 0.0);
    // Camera x is right: looking along +x, right is -y in the world.
    assert!(p.world_to_camera(&Vector3::new(11.0, 0.0, 1.6)).x > 0.0);
}
