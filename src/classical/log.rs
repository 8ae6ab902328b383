//! The per-query log a reviewer opens: one row per query and pose method, with the
//! retrieved images and their similarity, matches and inliers per retrieved image (and
//! where the data has depth, how many of them are right and how much of the query's view
//! each image shares), the estimate (empty when not localized), its errors, and the time of
//! each stage (the ground truth's verdict among them; the pose step's whole, and the row's
//! own method).

use std::path::Path;

use anyhow::{Context, Result};

use super::pipeline::ClassicalRun;
use super::truth::PairTruth;
use crate::geometry::{position_error, rotation_error_deg};

/// Writes the log of `run` at `path`, whole or not at all.
pub fn write_csv(run: &ClassicalRun, path: &Path) -> Result<()> {
    crate::io::write_atomic_with(path, |tmp| write_rows(run, tmp))
}

fn write_rows(run: &ClassicalRun, tmp: &Path) -> Result<()> {
    let mut w =
        csv::Writer::from_path(tmp).with_context(|| format!("creating {}", tmp.display()))?;
    w.write_record([
        "query",
        "method",
        "localized",
        "fallback",
        "support",
        "x",
        "y",
        "z",
        "qw",
        "qx",
        "qy",
        "qz",
        "position_error_m",
        "rotation_error_deg",
        "retrieved",
        "similarity",
        "matches",
        "ransac_inliers",
        "inliers",
        "right_matches",
        "right_inliers",
        "overlap",
        "extract_ms",
        "assign_ms",
        "retrieve_ms",
        "match_ms",
        "ransac_ms",
        "truth_ms",
        "pose_ms",
        "method_ms",
    ])?;
    let join = |v: Vec<String>| v.join(";");
    for q in &run.queries {
        let retrieved = join(
            q.retrieved
                .iter()
                .map(|(i, _)| run.training_images[*i].clone())
                .collect(),
        );
        let similarity = join(q.retrieved.iter().map(|(_, s)| format!("{s:.4}")).collect());
        let matches = join(q.matches.iter().map(|m| m.to_string()).collect());
        let ransac_inliers = join(q.ransac_inliers.iter().map(|m| m.to_string()).collect());
        let inliers = join(q.inliers.iter().map(|m| m.to_string()).collect());
        let truth = |f: &dyn Fn(&PairTruth) -> String| {
            q.truth
                .as_ref()
                .map_or(String::new(), |t| join(t.iter().map(f).collect()))
        };
        let right_matches = truth(&|p| p.right_matches.to_string());
        let right_inliers = truth(&|p| p.right_inliers.to_string());
        let overlap = truth(&|p| format!("{:.3}", p.overlap));
        let t = &q.times;
        for (i, e) in q.estimates.iter().enumerate() {
            let mut row = vec![q.image.clone(), e.method.name().to_string()];
            row.push((e.pose.is_some() && !e.fallback).to_string());
            row.push(e.fallback.to_string());
            row.push(e.support.to_string());
            match &e.pose {
                Some(p) => {
                    row.extend(p.position.iter().map(|v| format!("{v:.4}")));
                    row.extend(p.wxyz().iter().map(|v| format!("{v:.6}")));
                    row.push(format!("{:.4}", position_error(&q.ground_truth, p)));
                    row.push(format!("{:.3}", rotation_error_deg(&q.ground_truth, p)));
                }
                None => row.extend(std::iter::repeat_n(String::new(), 9)),
            }
            row.extend([
                retrieved.clone(),
                similarity.clone(),
                matches.clone(),
                ransac_inliers.clone(),
                inliers.clone(),
                right_matches.clone(),
                right_inliers.clone(),
                overlap.clone(),
            ]);
            row.extend(
                [
                    t.extract_ms,
                    t.assign_ms,
                    t.retrieve_ms,
                    t.match_ms,
                    t.ransac_ms,
                    t.truth_ms,
                    t.pose_ms,
                    t.method_ms.get(i).copied().unwrap_or(f64::NAN),
                ]
                .map(|v| format!("{v:.2}")),
            );
            w.write_record(&row)?;
        }
    }
    w.flush()
        .with_context(|| format!("writing {}", tmp.display()))?;
    Ok(())
}
