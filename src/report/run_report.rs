//! The report of one run: its paper tables in order (Table 1, the settings, the deviations,
//! Table 2, Table 3 per classical training set, Table I and the sequence test for 4-DoF
//! regressors, the references and the summary) and seed 002's Figure 7.

use std::collections::HashMap;
use std::path::Path;

use anyhow::Result;

use super::document::Report;
use super::figures;
use super::setting::{self, Deviation};
use super::table::Table;
use super::{references, summary, table_i, table1, table2};
use crate::classical::pipeline::ClassicalConfig;
use crate::data::Dataset;
use crate::eval::outcome::Evaluated;
use crate::eval::results::Results;
use crate::eval::{Family, MethodResult};
use crate::learned::LearnedConfig;

/// What the report says of the suite that ran.
pub struct RunDescription<'a> {
    pub name: &'a str,
    /// Images in the data set.
    pub images: usize,
    pub table1: table1::Table1,
    pub training_sets: Vec<String>,
    pub sequences: &'a [String],
    pub regressors: &'a [LearnedConfig],
    pub classical: Option<&'a ClassicalConfig>,
    pub deviations: &'a [Deviation],
    /// (training set, sequence) where the sequence is the set's own held-out part.
    pub own_parts: Vec<(String, String)>,
    /// (in order, shuffled) twins for the sequence test.
    pub in_order: Vec<(String, String)>,
}

/// `report.md`'s tables: Table 1, Table 2, Table 3 per classical training set, Table I when
/// a regressor learns seed 002's 4-DoF targets, and the classical-against-learned summary.
pub fn build(run: &RunDescription, results: &Results, table3s: Vec<(String, Table)>) -> Report {
    let mut report = Report::new(format!("locbench report: {}", run.name));
    // A few names and the pattern: a suite has dozens of them.
    let csvs: Vec<&String> = results
        .methods
        .iter()
        .filter_map(|r| r.per_query_csv.as_ref())
        .collect();
    let mut files = format!(
        "Results: `results.json` (suite hash {}); per-query CSVs, `queries-<method>-<training set>-<sequence>.csv`:",
        results.suite_hash
    );
    for name in csvs.iter().take(4) {
        files += &format!(" `{name}`");
    }
    match csvs.len() {
        0 => files += " none (no methods ran)",
        n if n > 4 => files += &format!(" and {} more", n - 4),
        _ => {}
    }
    report.preamble.push(files);
    report.add(
        format!("Table 1: {} ({} images)", run.name, run.images),
        "table1",
        run.table1.to_table(),
    );
    let sets = &run.training_sets;
    if !run.regressors.is_empty() {
        report.add(
            "Setting: the learned regressors",
            "setting-learned",
            setting::learned_table(run.regressors, sets),
        );
    }
    if let Some(c) = run.classical {
        report.add(
            "Setting: the classical pipeline",
            "setting-classical",
            setting::classical_table(c),
        );
    }
    if let Some(t) = setting::deviations_table(run.deviations, run.regressors) {
        report.add("Deviations from the papers", "deviations", t);
    }
    // As the paper, the learned regressors' table; the classical methods' when none ran.
    let learned: Vec<MethodResult> = results
        .methods
        .iter()
        .filter(|r| r.family != Family::Classical)
        .cloned()
        .collect();
    let (of, which) = match learned.iter().any(|r| r.family == Family::Learned) {
        false => (results.methods.clone(), "classical methods"),
        true => (learned, "learned regressors and reference predictors"),
    };
    report.add_headline(
        format!("Table 2: mean position and rotation errors per training set ({which})"),
        "table2",
        table2::build(&of, sets, run.sequences, table2::Statistic::Mean),
    );
    report.add(
        format!(
            "Table 2 (medians): median position and rotation errors per training set ({which})"
        ),
        "table2-median",
        table2::build(&of, sets, run.sequences, table2::Statistic::Median),
    );
    let top_k = run.classical.map_or(0, |c| c.top_k);
    let single = table3s.len() == 1;
    for (set, table) in table3s {
        let file = match single {
            true => "table3".to_string(),
            false => format!("table3-{}", crate::io::file_part(&set)),
        };
        report.add(
            format!(
                "Table 3: matches and inliers with the top-{top_k} images retrieved from {set}"
            ),
            file,
            table,
        );
    }
    let four_dof: Vec<(String, String)> = run
        .regressors
        .iter()
        .filter(|l| l.is_xyztheta())
        .map(|l| {
            let backbone = serde_json::to_value(l.backbone)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_else(|| format!("{:?}", l.backbone));
            (l.name.clone(), backbone)
        })
        .collect();
    if !four_dof.is_empty() {
        let diagonal = run.own_parts.clone();
        let columns: Vec<(String, String)> = match diagonal.is_empty() {
            true => sets
                .iter()
                .flat_map(|t| run.sequences.iter().map(|s| (t.clone(), s.clone())))
                .collect(),
            false => diagonal,
        };
        report.add_headline(
            "Table I: loss on the test data for each data set",
            "tableI",
            table_i::build(&results.methods, &four_dof, &columns),
        );
        let pairs = &run.in_order;
        if !pairs.is_empty() {
            report.add(
                "Sequence test: training images in video order against shuffled",
                "sequence-test",
                table_i::sequence_test(&results.methods, pairs),
            );
        }
    }
    if let Some(t) = references::build(&results.methods) {
        report.add_headline("Learned against the reference predictors", "references", t);
    }
    report.add_headline(
        "Classical against learned",
        "summary",
        summary::build(&results.methods, run.sequences),
    );
    report
}

/// Seed 002's Figure 7 for the run's first 4-DoF regressor, on each data set's own test
/// part: its errors against the camera's height (z of the camera pose).
pub fn figure7(
    run: &RunDescription,
    dataset: &Dataset,
    evaluated: &Evaluated,
    out: &Path,
) -> Result<Option<figures::Figure>> {
    let Some(first) = run.regressors.iter().find(|l| l.is_xyztheta()) else {
        return Ok(None);
    };
    let height: HashMap<String, f64> = dataset
        .frames
        .iter()
        .map(|f| (f.image.to_string_lossy().into_owned(), f.pose.position.z))
        .collect();
    let runs: Vec<(String, Vec<(f64, f64, f64)>)> = run
        .own_parts
        .iter()
        .filter_map(|(set, seq)| {
            let (_, queries) = evaluated.iter().find(|(r, _)| {
                r.method == first.name && r.training_set == *set && r.sequence == *seq
            })?;
            let points = queries
                .iter()
                .filter_map(|q| {
                    let z = height.get(&q.query)?;
                    Some((*z, q.position_error_m, q.rotation_error_deg))
                })
                .collect();
            Some((format!("{set} ({seq})"), points))
        })
        .collect();
    figures::figure7(out, &first.name, &runs)
}

/// Names the run's Rerun recording (`path`, `bytes` long) in the report's preamble.
pub fn note_recording(report: &mut Report, path: &Path, bytes: u64) {
    let name = path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    report.preamble.push(format!(
        "Rerun recording: `{name}` ({:.1} MB; open it with `rerun {name}`, viewer version 0.36.3).",
        bytes as f64 / 1e6,
    ));
}
