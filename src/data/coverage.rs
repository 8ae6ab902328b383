//! How well a training set covers an evaluation sequence: for each evaluation camera the
//! distance to the nearest training camera, and the rotation angle to that camera.

use std::num::NonZero;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use serde::Serialize;

use crate::geometry::{Pose, rotation_error_deg};
use crate::stats::percentile;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Coverage {
    pub median_m: f64,
    pub p90_m: f64,
    pub median_deg: f64,
    pub p90_deg: f64,
}

/// Nearest training camera (by position) for each query: (distance in m, angle in degrees).
pub fn nearest(train: &[Pose], queries: &[Pose]) -> Vec<(f64, f64)> {
    if train.is_empty() {
        return queries
            .iter()
            .map(|_| (f64::INFINITY, f64::INFINITY))
            .collect();
    }
    let points: Vec<[f64; 3]> = train.iter().map(|p| p.position.into()).collect();
    let tree: ImmutableKdTree<f64, 3> = ImmutableKdTree::new_from_slice(&points);
    queries
        .iter()
        .map(|q| {
            let found =
                tree.nearest_n::<SquaredEuclidean>(&q.position.into(), NonZero::new(1).unwrap());
            let best = &found[0];
            (
                best.distance.sqrt(),
                rotation_error_deg(&train[best.item as usize], q),
            )
        })
        .collect()
}

pub fn coverage(train: &[Pose], queries: &[Pose]) -> Option<Coverage> {
    let pairs = nearest(train, queries);
    let d: Vec<f64> = pairs.iter().map(|p| p.0).collect();
    let a: Vec<f64> = pairs.iter().map(|p| p.1).collect();
    Some(Coverage {
        median_m: percentile(&d, 50.0)?,
        p90_m: percentile(&d, 90.0)?,
        median_deg: percentile(&a, 50.0)?,
        p90_deg: percentile(&a, 90.0)?,
    })
}
