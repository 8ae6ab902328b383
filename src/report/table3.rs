//! Seed 001's Table 3: ratio-test matches and RANSAC inliers (max, avg) between each query
//! and its retrieved training images, per sequence and feature type.

use serde::Serialize;

use crate::classical::pipeline::ClassicalRun;
use crate::report::table::{Cell, Table};

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Counts {
    pub matches_max: usize,
    pub matches_avg: f64,
    pub inliers_max: usize,
    pub inliers_avg: f64,
}

/// Over all (query, retrieved image) pairs of a run.
pub fn counts(run: &ClassicalRun) -> Counts {
    let matches: Vec<usize> = run
        .queries
        .iter()
        .flat_map(|q| q.matches.iter().copied())
        .collect();
    let inliers: Vec<usize> = run
        .queries
        .iter()
        .flat_map(|q| q.inliers.iter().copied())
        .collect();
    let avg = |v: &[usize]| v.iter().sum::<usize>() as f64 / v.len().max(1) as f64;
    Counts {
        matches_max: matches.iter().copied().max().unwrap_or(0),
        matches_avg: avg(&matches),
        inliers_max: inliers.iter().copied().max().unwrap_or(0),
        inliers_avg: avg(&inliers),
    }
}

/// Rows: feature types; columns: per sequence, matches and inliers (max, avg). `runs` are
/// those of one training set.
pub fn build(runs: &[&ClassicalRun], sequences: &[String]) -> Table {
    let mut header = vec!["features".to_string()];
    for seq in sequences {
        header.extend([
            format!("{seq}: matches max"),
            "avg".into(),
            "inliers max".into(),
            "avg".into(),
        ]);
    }
    let mut t = Table::new(header);
    let mut features = Vec::new();
    for r in runs {
        if !features.contains(&r.feature) {
            features.push(r.feature);
        }
    }
    for feature in features {
        let mut cells = vec![Cell::new(feature.name())];
        for seq in sequences {
            match runs
                .iter()
                .find(|r| r.feature == feature && &r.sequence == seq)
            {
                Some(run) => {
                    let c = counts(run);
                    cells.extend([
                        Cell::new(c.matches_max.to_string()),
                        Cell::new(format!("{:.1}", c.matches_avg)),
                        Cell::new(c.inliers_max.to_string()),
                        Cell::new(format!("{:.1}", c.inliers_avg)),
                    ]);
                }
                None => cells.extend((0..4).map(|_| Cell::new("–"))),
            }
        }
        t.push(cells);
    }
    t
}

pub fn to_markdown(runs: &[&ClassicalRun], sequences: &[String]) -> String {
    build(runs, sequences).to_markdown()
}
