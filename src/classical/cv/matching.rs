//! Brute-force descriptor matching with Lowe's ratio test (features2d::BFMatcher).

use anyhow::{Context, Result, bail, ensure};
use opencv::core::{self, DMatch, Vector};
use opencv::features2d;
use opencv::prelude::*;

use super::convert::descriptors_to_mat;
use crate::classical::features::Descriptors;

/// A putative correspondence: descriptor `query` of the query set and `train` of the train set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Match {
    pub query: usize,
    pub train: usize,
    pub distance: f32,
}

/// Brute-force 2-nearest-neighbour matching with Lowe's ratio test (kept when the nearest is
/// closer than `ratio` times the second): L2 for real descriptors, Hamming for binary ones.
/// Matches come in query order. Empty when either side has fewer than two descriptors.
pub fn match_ratio(query: &Descriptors, train: &Descriptors, ratio: f32) -> Result<Vec<Match>> {
    let norm = match (query, train) {
        (Descriptors::Float { dim: a, .. }, Descriptors::Float { dim: b, .. }) => {
            ensure!(
                a == b,
                "match_ratio: descriptor dimensions differ ({a} vs {b})"
            );
            core::NORM_L2
        }
        (Descriptors::Binary { bytes: a, .. }, Descriptors::Binary { bytes: b, .. }) => {
            ensure!(
                a == b,
                "match_ratio: descriptor lengths differ ({a} vs {b} bytes)"
            );
            core::NORM_HAMMING
        }
        _ => bail!("match_ratio: cannot match real-valued against binary descriptors"),
    };
    if query.len() < 2 || train.len() < 2 {
        return Ok(Vec::new());
    }
    let q = descriptors_to_mat(query)?;
    let t = descriptors_to_mat(train)?;
    let matcher = features2d::BFMatcher::create(norm, false).context("BFMatcher::create")?;
    let mut knn = Vector::<Vector<DMatch>>::new();
    matcher
        .knn_train_match(&q, &t, &mut knn, 2, &core::no_array(), false)
        .context("knn_train_match")?;
    let mut out = Vec::new();
    for pair in knn.iter() {
        if pair.len() < 2 {
            continue;
        }
        let (best, second) = (pair.get(0)?, pair.get(1)?);
        if best.distance < ratio * second.distance {
            out.push(Match {
                query: best.query_idx as usize,
                train: best.train_idx as usize,
                distance: best.distance,
            });
        }
    }
    Ok(out)
}
