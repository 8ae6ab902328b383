//! Classical against learned: per sequence, the best classical method and the best learned
//! one (lowest median position error over all queries, any training set) side by side, oracles
//! (methods that read what users lack) left out of that choice and shown on their own row.

use crate::eval::{Family, MethodResult};
use crate::report::table::{Cell, Table};
use crate::report::table2::errors_cell;

/// The result of `family` on `sequence` with the lowest finite median position error (first
/// on ties), or else the first one there is; among oracles only when `oracle`, else among
/// the others.
pub fn best<'a>(
    results: &'a [MethodResult],
    family: Family,
    sequence: &str,
    oracle: bool,
) -> Option<&'a MethodResult> {
    let mut of: Vec<&MethodResult> = results
        .iter()
        .filter(|r| r.family == family && r.sequence == sequence && r.oracle == oracle)
        .collect();
    let key = |r: &MethodResult| match r.all.median_position_m {
        v if v.is_nan() => f64::INFINITY,
        v => v,
    };
    let first = of.first().copied();
    of.retain(|r| key(r).is_finite());
    let mut best: Option<&MethodResult> = None;
    for r in of {
        if best.is_none_or(|b| key(r) < key(b)) {
            best = Some(r);
        }
    }
    best.or(first)
}

fn cells(r: Option<&MethodResult>) -> [Cell; 3] {
    match r {
        None => [Cell::new("–"), Cell::new("–"), Cell::new("–")],
        Some(r) => [
            Cell::new(format!("{} ({})", r.label(), r.training_set)),
            Cell::new(errors_cell(
                r.all.median_position_m,
                r.all.median_rotation_deg,
            )),
            Cell::new(
                r.within(0.5, 5.0)
                    .filter(|f| !f.is_nan())
                    .map_or("–".to_string(), |f| format!("{:.1}%", 100.0 * f)),
            ),
        ],
    }
}

pub fn build(results: &[MethodResult], sequences: &[String]) -> Table {
    let mut t = Table::new(
        [
            "sequence",
            "classical (training set)",
            "median",
            "≤0.5 m, 5°",
            "learned (training set)",
            "median",
            "≤0.5 m, 5°",
        ]
        .map(String::from)
        .to_vec(),
    );
    t.left = vec![1, 4];
    let mut oracles = false;
    for seq in sequences {
        let mut row = vec![Cell::new(seq.clone())];
        row.extend(cells(best(results, Family::Classical, seq, false)));
        row.extend(cells(best(results, Family::Learned, seq, false)));
        t.push(row);
        if let Some(oracle) = best(results, Family::Classical, seq, true) {
            oracles = true;
            let mut row = vec![Cell::new(format!("{seq}, oracle"))];
            row.extend(cells(Some(oracle)));
            row.extend(cells(None));
            t.push(row);
        }
    }
    let mut note = "The best of each family per sequence: lowest median position error over all queries, any training set.".to_string();
    if oracles {
        note += " An oracle reads what a user does not have (pnp-depth: the rendered, exact depth): it is never the best of its family, and its best is on a row of its own.";
    }
    t.note = Some(note);
    t
}
