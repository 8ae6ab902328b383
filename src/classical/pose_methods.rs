//! The geometric pose methods for one query: relative poses from essential matrices, and PnP.

use anyhow::Result;
use nalgebra::Vector3;

use super::averaging::{average_rotation, intersect_rays};
use super::config::ClassicalConfig;
use super::cv;
use super::database::Database;
use super::features::Features;
use super::map::SparseMap;
use crate::geometry::Pose;

/// The query's rotation from each retrieved image's essential matrix, its centre as the
/// least-squares intersection of the baseline rays from the retrieved cameras. `pixels` holds
/// per retrieved image its matches' pixels (training image's, query's).
pub(super) fn essential_pose(
    db: &Database,
    retrieved: &[(usize, f64)],
    pixels: &[(Vec<[f64; 2]>, Vec<[f64; 2]>)],
    essential: &[Option<cv::TwoView>],
    camera: &crate::geometry::Camera,
    config: &ClassicalConfig,
) -> Result<(Option<Pose>, usize)> {
    let mut rays = Vec::new();
    let mut rotations = Vec::new();
    for (((train, _), (pt, pq)), model) in retrieved.iter().zip(pixels).zip(essential) {
        let Some(model) = model else { continue };
        if model.inliers.iter().filter(|&&b| b).count() < config.min_inliers {
            continue;
        }
        // x_query = R x_train + t (camera frames).
        let Some((r, t, good)) = cv::recover_pose(&model.matrix, pt, pq, &model.inliers, camera)?
        else {
            continue;
        };
        if good < config.min_inliers {
            continue;
        }
        let train_pose = &db.frames[*train].pose;
        let r_train = train_pose.rotation;
        let r_rel = nalgebra::UnitQuaternion::from_rotation_matrix(&r);
        // Query camera-to-world: R_train R^T; its centre lies along R_train (-R^T t) from
        // the training camera.
        rotations.push((r_train * r_rel.inverse(), good as f64));
        let direction: Vector3<f64> = r_train * (r_rel.inverse() * (-t));
        rays.push((train_pose.position, direction));
    }
    let support = rays.len();
    let Some(centre) = intersect_rays(&rays) else {
        return Ok((None, support));
    };
    Ok((
        Some(Pose::new(centre, average_rotation(&rotations))),
        support,
    ))
}

/// Essential matrices for the `essential` method, RANSAC drawing only among the fundamental
/// matrices' inliers (`pixels` as in [`essential_pose`]): those are the matches that fit some
/// epipolar geometry, so the calibrated RANSAC stops after a few samples instead of searching
/// all matches, and its refinement then re-classifies every match. An image with fewer than
/// `min_inliers` fundamental inliers is skipped: it did not survive the check that Table 3
/// counts.
pub(super) fn essential_within(
    fundamental: &[Option<cv::TwoView>],
    pixels: &[(Vec<[f64; 2]>, Vec<[f64; 2]>)],
    camera: &crate::geometry::Camera,
    config: &ClassicalConfig,
) -> Result<Vec<Option<cv::TwoView>>> {
    fundamental
        .iter()
        .zip(pixels)
        .map(|(model, (pt, pq))| match model {
            Some(f) if f.inliers.iter().filter(|&&b| b).count() >= config.min_inliers => {
                cv::two_view_among(
                    pt,
                    pq,
                    Some(&f.inliers),
                    cv::Geometry::Essential,
                    camera,
                    &config.ransac,
                )
            }
            _ => Ok(None),
        })
        .collect()
}

/// 2D-3D correspondences through the retrieved images' map points, then PnP with RANSAC.
pub(super) fn pnp_pose(
    map: &SparseMap,
    features: &Features,
    retrieved: &[(usize, f64)],
    matches: &[Vec<cv::Match>],
    camera: &crate::geometry::Camera,
    config: &ClassicalConfig,
) -> Result<(Option<Pose>, usize)> {
    // One correspondence per query keypoint: the closest descriptor match.
    let mut best: std::collections::BTreeMap<usize, (f32, [f64; 3])> = Default::default();
    for ((train, _), m) in retrieved.iter().zip(matches) {
        for m in m {
            if let Some(x) = map.points[*train][m.train] {
                let entry = best.entry(m.query).or_insert((f32::INFINITY, x));
                if m.distance < entry.0 {
                    *entry = (m.distance, x);
                }
            }
        }
    }
    let world: Vec<[f64; 3]> = best.values().map(|(_, x)| *x).collect();
    let pixels: Vec<[f64; 2]> = best.keys().map(|&q| features.pixel(q)).collect();
    Ok(
        match cv::pnp_ransac(&world, &pixels, camera, &config.pnp)? {
            Some((pose, inliers)) if well_conditioned(&pose, &world, &inliers, camera) => {
                (Some(pose), inliers.len())
            }
            _ => (None, 0),
        },
    )
}

/// The largest position uncertainty a PnP solution may have, as a share of its distance to
/// its inliers: the standard deviation of the camera centre along its worst direction, from
/// the reprojection Jacobian at one pixel of noise per inlier. Beyond it the inliers do not
/// pin the camera down along some direction (they sit nearly on one ray, or too few and too
/// close together in the image), and RANSAC can return a camera thousands of kilometres away
/// (seen on the atrium with ORB). Measured in pixels, not angles, it holds for every lens: a
/// telephoto's small field of view spreads its points over as many pixels as a wide lens.
const MAX_POSITION_UNCERTAINTY: f64 = 0.1;

/// Whether a PnP solution is pinned down by its inliers: every inlier in front of the camera,
/// and the camera centre's uncertainty within [`MAX_POSITION_UNCERTAINTY`] of its distance.
fn well_conditioned(
    pose: &Pose,
    world: &[[f64; 3]],
    inliers: &[usize],
    camera: &crate::geometry::Camera,
) -> bool {
    position_uncertainty(pose, world, inliers, camera)
        .is_some_and(|(sigma, distance)| sigma <= MAX_POSITION_UNCERTAINTY * distance)
}

/// The camera centre's largest standard deviation (metres, one pixel of noise per inlier)
/// and its distance to the inliers' centroid; None when an inlier lies behind the camera or
/// the inliers leave the pose unconstrained.
fn position_uncertainty(
    pose: &Pose,
    world: &[[f64; 3]],
    inliers: &[usize],
    camera: &crate::geometry::Camera,
) -> Option<(f64, f64)> {
    use nalgebra::{Matrix2x3, Matrix3, Matrix3x6, Matrix6};
    // World to camera: x_c = R X + t. A small motion x_c -> x_c + w x x_c + dt moves the
    // centre c = -R^T t by -R^T dt, so its covariance is the dt block of the pose's, turned.
    let r = pose.rotation.inverse().to_rotation_matrix();
    let t = -(r * pose.position);
    let mut information = Matrix6::<f64>::zeros();
    let mut centroid = Vector3::zeros();
    for &i in inliers {
        let x = Vector3::from(world[i]);
        centroid += x;
        let xc = r * x + t;
        if xc.z <= 0.0 {
            return None;
        }
        let z = xc.z;
        let projection = Matrix2x3::new(
            camera.fx / z,
            0.0,
            -camera.fx * xc.x / (z * z),
            0.0,
            camera.fy / z,
            -camera.fy * xc.y / (z * z),
        );
        let mut motion = Matrix3x6::<f64>::zeros();
        motion
            .fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(-xc.cross_matrix()));
        motion
            .fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&Matrix3::identity());
        let j = projection * motion;
        information += j.transpose() * j;
    }
    let covariance = information.try_inverse()?;
    let translation: Matrix3<f64> = covariance.fixed_view::<3, 3>(3, 3).into_owned();
    let largest = translation
        .symmetric_eigenvalues()
        .iter()
        .fold(0.0_f64, |m, &v| m.max(v));
    let distance = (pose.position - centroid / inliers.len().max(1) as f64).norm();
    (largest.is_finite()).then(|| (largest.max(0.0).sqrt(), distance))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::classical::features::{Descriptors, Keypoint};
    use crate::geometry::{Camera, position_error};
    use nalgebra::{UnitQuaternion, Vector3};
    use rand::{Rng, SeedableRng};

    /// The seed of the old check: RMS spread over distance under 0.1 was refused.
    fn old_check(pose: &Pose, world: &[[f64; 3]]) -> bool {
        let n = world.len() as f64;
        let centroid = world
            .iter()
            .map(|p| Vector3::from(*p))
            .sum::<Vector3<f64>>()
            / n;
        let rms = (world
            .iter()
            .map(|p| (Vector3::from(*p) - centroid).norm_squared())
            .sum::<f64>()
            / n)
            .sqrt();
        rms >= 0.1 * (pose.position - centroid).norm()
    }

    /// PnP through [`pnp_pose`] for a camera at `truth` that sees `world` (one training
    /// image holds every point), its keypoints the exact projections plus `noise_px`.
    fn localize(world: &[[f64; 3]], truth: &Pose, camera: &Camera, noise_px: f64) -> Option<Pose> {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let r = truth.rotation.inverse();
        let keypoints: Vec<Keypoint> = world
            .iter()
            .map(|p| {
                let c = r * (Vector3::from(*p) - truth.position);
                let mut jitter = || noise_px * (rng.r#gen::<f64>() - 0.5) * 2.0;
                Keypoint {
                    x: (camera.fx * c.x / c.z + camera.cx + jitter()) as f32,
                    y: (camera.fy * c.y / c.z + camera.cy + jitter()) as f32,
                    size: 8.0,
                    angle: -1.0,
                    response: 1.0,
                    octave: 0,
                }
            })
            .collect();
        let n = keypoints.len();
        let features = Features {
            keypoints,
            descriptors: Descriptors::Float {
                dim: 1,
                data: vec![0.0; n],
            },
        };
        let map = SparseMap {
            points: vec![world.iter().map(|p| Some(*p)).collect()],
        };
        let matches: Vec<cv::Match> = (0..n)
            .map(|k| cv::Match {
                query: k,
                train: k,
                distance: 0.0,
            })
            .collect();
        let config = ClassicalConfig::default();
        pnp_pose(&map, &features, &[(0, 1.0)], &[matches], camera, &config)
            .unwrap()
            .0
    }

    /// Points on a slightly uneven wall (z in [depth, depth + relief]) across x, y in
    /// [-half, half], camera at the origin looking down z.
    fn wall(n: usize, half: f64, depth: f64, relief: f64) -> Vec<[f64; 3]> {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
        (0..n)
            .map(|_| {
                [
                    rng.gen_range(-half..half),
                    rng.gen_range(-half..half),
                    depth + rng.gen_range(0.0..relief),
                ]
            })
            .collect()
    }

    #[test]
    fn essential_matrices_from_the_fundamental_inliers_recover_the_relative_pose_as_from_all_matches()
     {
        // 300 matches of points 4 to 10 m ahead between two cameras 1 m apart and turned 5
        // degrees, 40% of them random pixels; each pixel off by up to 0.3 px.
        let camera = Camera::pinhole(640, 480, 500.0);
        let first = Pose::new(Vector3::zeros(), UnitQuaternion::identity());
        let second = Pose::new(
            Vector3::new(1.0, 0.2, 0.3),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 5f64.to_radians()),
        );
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let project =
            |pose: &Pose, x: &Vector3<f64>, rng: &mut rand_xoshiro::Xoshiro256PlusPlus| {
                let c = pose.world_to_camera(x);
                [
                    camera.fx * c.x / c.z + camera.cx + rng.gen_range(-0.3..0.3),
                    camera.fy * c.y / c.z + camera.cy + rng.gen_range(-0.3..0.3),
                ]
            };
        let (mut pt, mut pq, mut truth) = (Vec::new(), Vec::new(), Vec::new());
        while pt.len() < 300 {
            if rng.gen_bool(0.4) {
                pt.push([rng.gen_range(0.0..640.0), rng.gen_range(0.0..480.0)]);
                pq.push([rng.gen_range(0.0..640.0), rng.gen_range(0.0..480.0)]);
                truth.push(false);
                continue;
            }
            let x = Vector3::new(
                rng.gen_range(-3.0..3.0),
                rng.gen_range(-2.0..2.0),
                rng.gen_range(4.0..10.0),
            );
            let (a, b) = (
                project(&first, &x, &mut rng),
                project(&second, &x, &mut rng),
            );
            if [a, b]
                .iter()
                .all(|p| (0.0..640.0).contains(&p[0]) && (0.0..480.0).contains(&p[1]))
            {
                pt.push(a);
                pq.push(b);
                truth.push(true);
            }
        }
        let config = ClassicalConfig::default();
        let pixels = vec![(pt.clone(), pq.clone())];
        let fundamental =
            cv::two_view(&pt, &pq, cv::Geometry::Fundamental, &camera, &config.ransac).unwrap();
        let within = essential_within(&[fundamental], &pixels, &camera, &config)
            .unwrap()
            .remove(0)
            .expect("an essential matrix");
        let all = cv::two_view(&pt, &pq, cv::Geometry::Essential, &camera, &config.ransac)
            .unwrap()
            .expect("an essential matrix");
        // x_second = R x_first + t in camera frames.
        let r_true = second.rotation.inverse() * first.rotation;
        let t_true = (second.rotation.inverse() * (first.position - second.position)).normalize();
        for (name, model) in [("within", &within), ("all", &all)] {
            let kept = |want: bool| {
                let n = truth.iter().filter(|&&t| t == want).count();
                let hit = (0..truth.len())
                    .filter(|&k| truth[k] == want && model.inliers[k])
                    .count();
                hit as f64 / n as f64
            };
            assert!(
                kept(true) >= 0.9,
                "{name}: {} of the true matches",
                kept(true)
            );
            assert!(
                kept(false) <= 0.05,
                "{name}: {} of the wrong ones",
                kept(false)
            );
            let (r, t, _) = cv::recover_pose(&model.matrix, &pt, &pq, &model.inliers, &camera)
                .unwrap()
                .expect("a relative pose");
            let r_err = (UnitQuaternion::from_rotation_matrix(&r).inverse() * r_true)
                .angle()
                .to_degrees();
            let t_err = t.angle(&t_true).to_degrees();
            assert!(r_err < 0.2, "{name}: rotation off by {r_err} deg");
            assert!(
                t_err < 2.0,
                "{name}: translation direction off by {t_err} deg"
            );
        }
    }

    #[test]
    fn a_narrow_lens_localizes_within_a_centimetre_where_the_old_spread_check_refused() {
        // A 10 degree field of view on 640 pixels, a few hundred points of an object 1 m
        // away that fills the view.
        let focal = 320.0 / (5.0_f64).to_radians().tan();
        let camera = Camera::pinhole(640, 480, focal);
        let world = wall(300, 0.08, 1.0, 0.05);
        let truth = Pose::new(Vector3::new(0.002, -0.003, 0.0), UnitQuaternion::identity());
        assert!(
            !old_check(&truth, &world),
            "the old check refused this camera"
        );
        let pose = localize(&world, &truth, &camera, 0.5).expect("localized");
        let error = position_error(&pose, &truth);
        assert!(error < 0.01, "{error} m from the truth");
    }

    #[test]
    fn a_camera_moving_back_from_a_wall_localizes_past_where_the_old_check_refused() {
        let camera = Camera::pinhole(640, 480, 500.0);
        let world = wall(200, 2.0, 0.0, 0.3);
        for distance in [5.0, 12.0, 20.0, 40.0] {
            let truth = Pose::new(
                Vector3::new(0.1, 0.2, -distance),
                UnitQuaternion::identity(),
            );
            let pose = localize(&world, &truth, &camera, 0.5)
                .unwrap_or_else(|| panic!("not localized at {distance} m"));
            let error = position_error(&pose, &truth);
            assert!(error < 0.02 * distance, "{error} m off at {distance} m");
            assert_eq!(
                old_check(&truth, &world),
                distance < 16.0,
                "at {distance} m"
            );
        }
    }

    #[test]
    fn a_camera_far_beyond_what_its_inliers_constrain_or_behind_them_is_refused() {
        // A 3 x 3 grid of points 1 m apart on a wall 5 m ahead, as in the atrium's ORB case.
        let camera = Camera::pinhole(640, 480, 500.0);
        let world: Vec<[f64; 3]> = (0..9)
            .map(|i| [(i % 3) as f64 - 1.0, (i / 3) as f64 - 1.0, 5.0])
            .collect();
        let all: Vec<usize> = (0..9).collect();
        let at = |z: f64| Pose::new(Vector3::new(0.0, 0.0, z), UnitQuaternion::identity());
        assert!(well_conditioned(&at(0.0), &world, &all, &camera));
        // The solution RANSAC returned there: 13,000 km back along the optical axis.
        assert!(!well_conditioned(&at(-1.3e7), &world, &all, &camera));
        // Past the points, which then lie behind the camera.
        assert!(!well_conditioned(&at(6.0), &world, &all, &camera));
        // Too few points to constrain six degrees of freedom.
        assert!(!well_conditioned(&at(0.0), &world, &all[..2], &camera));
    }
}
