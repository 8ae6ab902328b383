//! Seed 001's Table 3: ratio-test matches and RANSAC inliers (max, avg) between each query
//! and its retrieved training images, per sequence and feature type.

use crate::classical::pipeline::ClassicalRun;
use crate::eval::MatchingCounts;
use crate::report::table::{Cell, Table};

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
                    let c = MatchingCounts::of(run);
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
