//! Seed 001's Table 3: ratio-test matches and RANSAC inliers (max, avg) between each query
//! and its retrieved training images, per sequence and feature type.

use std::fmt::Write;

use serde::Serialize;

use crate::classical::pipeline::ClassicalRun;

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
pub fn to_markdown(runs: &[&ClassicalRun], sequences: &[String]) -> String {
    let mut s = String::from("| features |");
    let mut rule = String::from("|---|");
    for seq in sequences {
        write!(s, " {seq}: matches max | avg | inliers max | avg |").unwrap();
        rule.push_str("---:|---:|---:|---:|");
    }
    writeln!(s, "\n{rule}").unwrap();
    let mut features = Vec::new();
    for r in runs {
        if !features.contains(&r.feature) {
            features.push(r.feature);
        }
    }
    for feature in features {
        write!(s, "| {} |", feature.name()).unwrap();
        for seq in sequences {
            match runs
                .iter()
                .find(|r| r.feature == feature && &r.sequence == seq)
            {
                Some(run) => {
                    let c = counts(run);
                    write!(
                        s,
                        " {} | {:.1} | {} | {:.1} |",
                        c.matches_max, c.matches_avg, c.inliers_max, c.inliers_avg
                    )
                    .unwrap();
                }
                None => s.push_str(" – | – | – | – |"),
            }
        }
        s.push('\n');
    }
    s
}
