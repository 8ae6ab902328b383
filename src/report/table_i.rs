//! Seed 002's Table I: the loss on the test data per backbone (rows) for each data set
//! (training set, columns), with the median position and angle errors of the same regressor
//! beside it.

use crate::eval::MethodResult;
use crate::report::table::{Cell, Table};

fn num(v: Option<f64>, digits: usize) -> Cell {
    match v {
        Some(v) if v.is_nan() => Cell::new("–"),
        Some(v) if v.is_infinite() => Cell::new("inf"),
        Some(v) => Cell::new(format!("{v:.digits$}")),
        None => Cell::new("–"),
    }
}

/// `regressors`: (the `[[learned]]` name, its backbone) of the 4-DoF regressors, in suite
/// order. `columns`: (training set, the sequence it is tested on), one column group each, as
/// seed 002 tests each data set on its own held-out part. A regressor without a result in
/// any column is left out.
pub fn build(
    results: &[MethodResult],
    regressors: &[(String, String)],
    columns: &[(String, String)],
) -> Table {
    let repeated = |t: &String| columns.iter().filter(|(u, _)| u == t).count() > 1;
    let mut header = vec!["backbone".to_string()];
    for (t, s) in columns {
        let name = match repeated(t) {
            false => t.clone(),
            true => format!("{t} ({s})"),
        };
        header.extend([
            format!("{name}: test loss"),
            "position (m)".into(),
            "angle (°)".into(),
        ]);
    }
    let mut table = Table::new(header);
    for (name, backbone) in regressors {
        let label = match name == backbone {
            true => backbone.clone(),
            false => format!("{backbone} ({name})"),
        };
        let found: Vec<Option<&MethodResult>> = columns
            .iter()
            .map(|(t, s)| {
                results
                    .iter()
                    .find(|r| &r.method == name && &r.training_set == t && &r.sequence == s)
            })
            .collect();
        if found.iter().all(Option::is_none) {
            continue;
        }
        let mut cells = vec![Cell::new(label)];
        for r in found {
            cells.push(num(r.and_then(|r| r.test_loss), 4));
            cells.push(num(r.map(|r| r.all.median_position_m), 2));
            cells.push(num(r.map(|r| r.all.median_rotation_deg), 2));
        }
        table.push(cells);
    }
    table.note = Some("test loss: the training loss (squared xyz error plus lambda times the orientation term) averaged over the data set's test part, as seed 002's Table I; position and angle: median errors over the same queries.".into());
    table
}

/// Seed 002's sequence test: each (in order, shuffled) pair of regressors, the first trained
/// on its images in data set order and the second on the same images shuffled, on every
/// sequence both were evaluated on.
pub fn sequence_test(results: &[MethodResult], pairs: &[(String, String)]) -> Table {
    let mut table = Table::new(
        [
            "training set",
            "sequence",
            "order",
            "regressor",
            "test loss",
            "position (m)",
            "angle (°)",
        ]
        .map(String::from)
        .to_vec(),
    );
    for (in_order, shuffled) in pairs {
        for a in results.iter().filter(|r| &r.method == in_order) {
            let Some(b) = results.iter().find(|r| {
                &r.method == shuffled
                    && r.training_set == a.training_set
                    && r.sequence == a.sequence
            }) else {
                continue;
            };
            for (order, r) in [("in order", a), ("shuffled", b)] {
                table.push(vec![
                    Cell::new(r.training_set.clone()),
                    Cell::new(r.sequence.clone()),
                    Cell::new(order),
                    Cell::new(r.method.clone()),
                    num(r.test_loss, 4),
                    num(Some(r.all.median_position_m), 2),
                    num(Some(r.all.median_rotation_deg), 2),
                ]);
            }
        }
    }
    table.note = Some("Seed 002 trains on images in video order and shuffled to see whether the order helps; the two regressors of a pair differ only in `shuffle`. Median errors over the sequence's queries.".into());
    table
}
