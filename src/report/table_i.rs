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
/// order. With more than one sequence a column group per (training set, sequence).
pub fn build(
    results: &[MethodResult],
    regressors: &[(String, String)],
    training_sets: &[String],
    sequences: &[String],
) -> Table {
    let groups: Vec<(&String, &String)> = training_sets
        .iter()
        .flat_map(|t| sequences.iter().map(move |s| (t, s)))
        .collect();
    let mut header = vec!["backbone".to_string()];
    for (t, s) in &groups {
        let name = match sequences.len() {
            1 => (*t).clone(),
            _ => format!("{t} ({s})"),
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
        let mut cells = vec![Cell::new(label)];
        for (t, s) in &groups {
            let r = results
                .iter()
                .find(|r| &r.method == name && &r.training_set == *t && &r.sequence == *s);
            cells.push(num(r.and_then(|r| r.test_loss), 4));
            cells.push(num(r.map(|r| r.all.median_position_m), 2));
            cells.push(num(r.map(|r| r.all.median_rotation_deg), 2));
        }
        table.push(cells);
    }
    table.note = Some("test loss: the training loss (squared xyz error plus lambda times the orientation term) averaged over the evaluation sequence, as seed 002's Table I; position and angle: median errors over the same queries.".into());
    table
}
