//! Pose accuracy per method, training set and sequence, from [`MethodResult`]s (the same
//! numbers `results.json` holds): how many queries the method itself localized (not its
//! fallback), median errors over all queries (a query without a pose counts as an infinite
//! error) and over the localized ones, and the share within each threshold.

use std::fmt::Write;

use crate::classical::pipeline::ClassicalRun;
use crate::eval::MethodResult;

fn m(v: f64) -> String {
    match v {
        v if v.is_nan() => "–".into(),
        v if v.is_infinite() => "inf".into(),
        v => format!("{v:.2}"),
    }
}

/// "1.00 m, 2.00°", or "–" when undefined (no localized queries).
fn pair(p: f64, r: f64) -> String {
    if p.is_nan() && r.is_nan() {
        return "–".into();
    }
    format!("{} m, {}°", m(p), m(r))
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".into(), |v| format!("{v:.digits$}"))
}

/// One row per result; the threshold columns are those of the first result.
pub fn to_markdown(results: &[MethodResult]) -> String {
    let thresholds = results.first().map_or(Vec::new(), |r| r.within.clone());
    let mut s = String::from(
        "| method | training set | sequence | localized | fallback | median (all) | median (localized) | p90 (all) |",
    );
    for w in &thresholds {
        write!(s, " ≤{} m, {}° |", w.position_m, w.rotation_deg).unwrap();
    }
    s += " train s | ms/img |\n|---|---|---|---:|---:|---|---|---|";
    s += &"---:|".repeat(thresholds.len());
    s += "---:|---:|\n";
    for r in results {
        write!(
            s,
            "| {} | {} | {} | {}/{} | {} | {} | {} | {} |",
            r.label(),
            r.training_set,
            r.sequence,
            r.localized,
            r.queries,
            r.fallbacks,
            pair(r.all.median_position_m, r.all.median_rotation_deg),
            pair(
                r.localized_only.median_position_m,
                r.localized_only.median_rotation_deg
            ),
            pair(r.all.p90_position_m, r.all.p90_rotation_deg),
        )
        .unwrap();
        for w in &thresholds {
            let f = r.within(w.position_m, w.rotation_deg);
            write!(s, " {} |", opt(f.map(|f| 100.0 * f), 1) + "%").unwrap();
        }
        writeln!(
            s,
            " {} | {} |",
            opt(r.training_seconds, 1),
            opt(r.inference_ms_per_image, 2)
        )
        .unwrap();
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
