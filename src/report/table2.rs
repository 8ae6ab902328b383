//! Seed 001's Table 2: mean position and rotation errors over all queries per training set
//! (rows, in suite order) and method x sequence (columns), the best training set of each
//! column in bold, and an "Improvement" row: that best set against the first training set
//! (Real), in percent per component. The best set is the one whose relative improvements
//! over the first set, position plus rotation, sum highest: the rule that gives seed 001's
//! bold cells from its own numbers (lowest position error alone would pick Real-Diverge,
//! 3.89 m, 19.90°, over the paper's Real-Coincide, 3.91 m, 19.01°, for SqueezePoseNet on
//! medium). The same table of medians (`table2-median`) is what most later work reports.

use crate::eval::{Family, MethodResult};
use crate::report::table::{Cell, Table};

/// "4.91 m, 33.30°" (two decimals, as the paper), `inf` for a failure majority, `–` when
/// undefined.
pub fn errors_cell(position_m: f64, rotation_deg: f64) -> String {
    let f = |v: f64| match v {
        v if v.is_nan() => "–".to_string(),
        v if v.is_infinite() => "inf".to_string(),
        v => format!("{v:.2}"),
    };
    if position_m.is_nan() && rotation_deg.is_nan() {
        return "–".into();
    }
    format!("{} m, {}°", f(position_m), f(rotation_deg))
}

/// (real - best) / real * 100, None when either is not finite or real is not positive.
pub fn improvement(real: f64, best: f64) -> Option<f64> {
    (real.is_finite() && best.is_finite() && real > 0.0).then(|| (real - best) / real * 100.0)
}

/// "36.05 %, 44.74 %", with `–` for a component that cannot be computed (and `–` alone
/// when neither can).
pub fn improvement_cell(real: Option<(f64, f64)>, best: Option<(f64, f64)>) -> String {
    let (Some(r), Some(b)) = (real, best) else {
        return "–".into();
    };
    let f = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.2} %"));
    let (p, d) = (improvement(r.0, b.0), improvement(r.1, b.1));
    if p.is_none() && d.is_none() {
        return "–".into();
    }
    format!("{}, {}", f(p), f(d))
}

/// The methods of `results` in order of first appearance.
pub fn methods(results: &[MethodResult]) -> Vec<String> {
    let mut m: Vec<String> = Vec::new();
    for r in results {
        if !m.contains(&r.method) {
            m.push(r.method.clone());
        }
    }
    m
}

/// Which statistic of the errors over all queries a table shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Statistic {
    /// Seed 001's Table 2 and Figure 5.
    Mean,
    Median,
}

impl Statistic {
    pub fn name(self) -> &'static str {
        match self {
            Statistic::Mean => "mean",
            Statistic::Median => "median",
        }
    }

    fn of(self, r: &MethodResult) -> (f64, f64) {
        match self {
            Statistic::Mean => (r.all.mean_position_m, r.all.mean_rotation_deg),
            Statistic::Median => (r.all.median_position_m, r.all.median_rotation_deg),
        }
    }
}

/// The sum of the relative improvements of `e` over `first` (position and rotation); None
/// when `e` is not finite. Without a usable first row, minus the position error.
fn improvement_score(first: Option<(f64, f64)>, e: (f64, f64)) -> Option<f64> {
    if !e.0.is_finite() {
        return None;
    }
    match first {
        Some(f)
            if f.0.is_finite() && f.0 > 0.0 && f.1.is_finite() && f.1 > 0.0 && e.1.is_finite() =>
        {
            Some((f.0 - e.0) / f.0 + (f.1 - e.1) / f.1)
        }
        _ => Some(-e.0),
    }
}

/// Columns: for each sequence, each method (as the paper: sequence outer, method inner);
/// rows: `training_sets` in order, then "Improvement" against the first of them.
pub fn build(
    results: &[MethodResult],
    training_sets: &[String],
    sequences: &[String],
    statistic: Statistic,
) -> Table {
    let methods = methods(results);
    let columns: Vec<(&String, &String)> = sequences
        .iter()
        .flat_map(|s| methods.iter().map(move |m| (m, s)))
        .collect();
    let mut header = vec!["training set".to_string()];
    let is_oracle = |m: &str| results.iter().any(|r| r.method == m && r.oracle);
    header.extend(columns.iter().map(|(m, s)| match is_oracle(m) {
        true => format!("{m} (oracle) ({s})"),
        false => format!("{m} ({s})"),
    }));
    let mut t = Table::new(header);
    // Reference predictors' columns are yardsticks: no best set, no improvement.
    let is_reference = |m: &str| {
        results
            .iter()
            .any(|r| r.method == m && r.family == Family::Reference)
    };
    let find = |set: &str, m: &str, s: &str| {
        results
            .iter()
            .find(|r| r.training_set == set && r.method == m && r.sequence == s)
            .map(|r| statistic.of(r))
    };
    // The best row per column: the highest sum of relative improvements over the first
    // set, first on ties.
    let best: Vec<Option<usize>> = columns
        .iter()
        .map(|(m, s)| {
            if is_reference(m) {
                return None;
            }
            let first = training_sets.first().and_then(|set| find(set, m, s));
            let mut best: Option<(usize, f64)> = None;
            for (i, set) in training_sets.iter().enumerate() {
                if let Some(score) = find(set, m, s).and_then(|e| improvement_score(first, e)) {
                    if best.is_none_or(|b| score > b.1) {
                        best = Some((i, score));
                    }
                }
            }
            best.map(|b| b.0)
        })
        .collect();
    for (i, set) in training_sets.iter().enumerate() {
        let mut cells = vec![Cell::new(set.clone())];
        for (c, (m, s)) in columns.iter().enumerate() {
            let text = find(set, m, s).map_or("–".to_string(), |e| errors_cell(e.0, e.1));
            cells.push(Cell {
                text,
                bold: best[c] == Some(i),
            });
        }
        t.push(cells);
    }
    let mut cells = vec![Cell::new("Improvement")];
    for (c, (m, s)) in columns.iter().enumerate() {
        let real = training_sets.first().and_then(|set| find(set, m, s));
        let b = best[c].and_then(|i| find(&training_sets[i], m, s));
        cells.push(Cell::new(match is_reference(m) {
            true => "–".to_string(),
            false => improvement_cell(real, b),
        }));
    }
    t.push(cells);
    let references = match methods.iter().any(|m| is_reference(m)) {
        true => {
            " mean-pose and nearest-training-pose are reference predictors, not trained: the training set's mean pose for every query, and the training camera nearest each query (an oracle)."
        }
        false => "",
    };
    t.note = Some(format!(
        "{} position and rotation errors over all queries (a failed query counts as an infinite error){}; the best training set per column in bold: the highest sum of its relative improvements in position and rotation over {first} (the rule that gives seed 001's bold cells); Improvement: that set against {first}, per component, (first - best) / first.{references}",
        match statistic {
            Statistic::Mean => "Mean",
            Statistic::Median => "Median",
        },
        match statistic {
            Statistic::Mean => ", as in seed 001's Table 2",
            Statistic::Median => "",
        },
        first = training_sets
            .first()
            .map_or("the first training set", |s| s.as_str())
    ));
    t
}
