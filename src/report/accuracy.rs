//! Pose accuracy of the classical methods per feature type, method, training set and
//! sequence: how many queries the method itself localized (not its fallback), median
//! errors over all queries (a query without a pose counts as an infinite error), and the
//! share within thresholds.

use std::fmt::Write;

use crate::classical::pipeline::{ClassicalRun, PoseMethod};
use crate::eval::median;
use crate::geometry::{position_error, rotation_error_deg};

#[derive(Debug, Clone, PartialEq)]
pub struct Accuracy {
    pub queries: usize,
    pub localized: usize,
    pub fallbacks: usize,
    pub median_m: f64,
    pub median_deg: f64,
    /// Share of queries within (0.25 m, 2°), (0.5 m, 5°), (5 m, 10°).
    pub within: [f64; 3],
}

pub const THRESHOLDS: [(f64, f64); 3] = [(0.25, 2.0), (0.5, 5.0), (5.0, 10.0)];

pub fn accuracy(run: &ClassicalRun, method: PoseMethod) -> Accuracy {
    let mut errors = Vec::new();
    let (mut localized, mut fallbacks) = (0, 0);
    for q in &run.queries {
        let Some(e) = q.estimates.iter().find(|e| e.method == method) else {
            continue;
        };
        localized += usize::from(e.pose.is_some() && !e.fallback);
        fallbacks += usize::from(e.fallback);
        errors.push(match &e.pose {
            Some(p) => (
                position_error(&q.ground_truth, p),
                rotation_error_deg(&q.ground_truth, p),
            ),
            None => (f64::INFINITY, f64::INFINITY),
        });
    }
    let n = errors.len();
    let pos: Vec<f64> = errors.iter().map(|e| e.0).collect();
    let rot: Vec<f64> = errors.iter().map(|e| e.1).collect();
    let within = THRESHOLDS.map(|(m, d)| {
        errors.iter().filter(|e| e.0 <= m && e.1 <= d).count() as f64 / n.max(1) as f64
    });
    Accuracy {
        queries: n,
        localized,
        fallbacks,
        median_m: median(&pos).unwrap_or(f64::NAN),
        median_deg: median(&rot).unwrap_or(f64::NAN),
        within,
    }
}

pub fn to_markdown(runs: &[ClassicalRun], methods: &[PoseMethod]) -> String {
    let mut s = String::from(
        "| features | training set | sequence | method | localized | fallback | median | ≤0.25 m, 2° | ≤0.5 m, 5° | ≤5 m, 10° |\n|---|---|---|---|---:|---:|---|---:|---:|---:|\n",
    );
    for run in runs {
        for &method in methods {
            let a = accuracy(run, method);
            writeln!(
                s,
                "| {} | {} | {} | {} | {}/{} | {} | {:.2} m, {:.2}° | {:.1}% | {:.1}% | {:.1}% |",
                run.feature.name(),
                run.training_set,
                run.sequence,
                method.name(),
                a.localized,
                a.queries,
                a.fallbacks,
                a.median_m,
                a.median_deg,
                100.0 * a.within[0],
                100.0 * a.within[1],
                100.0 * a.within[2]
            )
            .unwrap();
        }
    }
    s
}

/// Retrieval quality (seed 001 retrieves, this measures): the share of queries whose top k
/// holds a training image within 5 m and 20 degrees of the query.
pub fn retrieval_markdown(runs: &[ClassicalRun]) -> String {
    let mut s = String::from(
        "| features | training set | sequence | top-k within 5 m, 20° |\n|---|---|---|---:|\n",
    );
    for run in runs {
        let q = run.retrieval_quality(5.0, 20.0);
        writeln!(
            s,
            "| {} | {} | {} | {:.1}% |",
            run.feature.name(),
            run.training_set,
            run.sequence,
            100.0 * q
        )
        .unwrap();
    }
    s
}
