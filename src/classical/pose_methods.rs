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
/// least-squares intersection of the baseline rays from the retrieved cameras.
pub(super) fn essential_pose(
    db: &Database,
    features: &Features,
    retrieved: &[(usize, f64)],
    matches: &[Vec<cv::Match>],
    essential: &[Option<cv::TwoView>],
    camera: &crate::geometry::Camera,
    config: &ClassicalConfig,
) -> Result<(Option<Pose>, usize)> {
    let mut rays = Vec::new();
    let mut rotations = Vec::new();
    for (((train, _), m), model) in retrieved.iter().zip(matches).zip(essential) {
        let (pt, pq): (Vec<[f64; 2]>, Vec<[f64; 2]>) = m
            .iter()
            .map(|m| (db.features[*train].pixel(m.train), features.pixel(m.query)))
            .unzip();
        let Some(model) = model else { continue };
        if model.inliers.iter().filter(|&&b| b).count() < config.min_inliers {
            continue;
        }
        // x_query = R x_train + t (camera frames).
        let Some((r, t, good)) = cv::recover_pose(&model.matrix, &pt, &pq, &model.inliers, camera)?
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
            Some((pose, inliers)) if well_conditioned(&pose, &world, &inliers) => {
                (Some(pose), inliers.len())
            }
            _ => (None, 0),
        },
    )
}

/// The smallest spread of a PnP solution's inliers, as seen from its camera: the RMS distance
/// of the points from their centroid over the camera's distance to it (0.1 is about 6
/// degrees). Below it the inliers sit nearly on one ray, the solution slides along it, and
/// RANSAC can return a camera thousands of kilometres away (seen on the atrium with ORB).
const MIN_INLIER_SPREAD: f64 = 0.1;

fn well_conditioned(pose: &Pose, world: &[[f64; 3]], inliers: &[usize]) -> bool {
    let points: Vec<nalgebra::Vector3<f64>> = inliers
        .iter()
        .map(|&i| nalgebra::Vector3::from(world[i]))
        .collect();
    let n = points.len().max(1) as f64;
    let centroid = points.iter().sum::<nalgebra::Vector3<f64>>() / n;
    let rms = (points
        .iter()
        .map(|p| (p - centroid).norm_squared())
        .sum::<f64>()
        / n)
        .sqrt();
    let distance = (pose.position - centroid).norm();
    rms >= MIN_INLIER_SPREAD * distance
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{UnitQuaternion, Vector3};

    #[test]
    fn a_pnp_camera_far_beyond_its_inliers_spread_is_refused() {
        // A 3 x 3 grid of points 1 m apart on a wall 5 m ahead: RMS spread sqrt(4/3) m.
        let world: Vec<[f64; 3]> = (0..9)
            .map(|i| [(i % 3) as f64 - 1.0, (i / 3) as f64 - 1.0, 5.0])
            .collect();
        let all: Vec<usize> = (0..9).collect();
        let at = |z: f64| Pose::new(Vector3::new(0.0, 0.0, z), UnitQuaternion::identity());
        assert!(well_conditioned(&at(0.0), &world, &all));
        // 1.155 / 0.1 = 11.55 m is the farthest a camera may be from their centroid.
        assert!(well_conditioned(&at(5.0 - 11.4), &world, &all));
        assert!(!well_conditioned(&at(5.0 - 11.7), &world, &all));
        assert!(!well_conditioned(&at(-1.3e7), &world, &all));
    }
}
