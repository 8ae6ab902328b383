//! Learned rows against the reference predictors: each regressor's median errors beside
//! `mean-pose` (predicting the training set's mean pose) and `nearest-training-pose` (the
//! nearest training camera, an oracle), its ratio to mean-pose, and a flag a reader cannot
//! miss when it is no better than the mean.

use crate::eval::reference::{MEAN_POSE, NEAREST_TRAINING_POSE, NOT_LEARNED_MARGIN};
use crate::eval::{Family, MethodResult};
use crate::report::table::{Cell, Table};
use crate::report::table2::errors_cell;

/// The words a learned row not better than mean-pose is flagged with.
pub const NOT_LEARNED: &str = "NOT LEARNED";

/// One row per learned result; None when there are none.
pub fn build(results: &[MethodResult]) -> Option<Table> {
    let learned: Vec<&MethodResult> = results
        .iter()
        .filter(|r| r.family == Family::Learned)
        .collect();
    if learned.is_empty() {
        return None;
    }
    let reference = |r: &MethodResult, name: &str| {
        results
            .iter()
            .find(|m| {
                m.family == Family::Reference
                    && m.method == name
                    && m.training_set == r.training_set
                    && m.sequence == r.sequence
            })
            .map_or("–".to_string(), |m| {
                errors_cell(m.all.median_position_m, m.all.median_rotation_deg)
            })
    };
    let mut t = Table::new(
        [
            "method",
            "training set",
            "sequence",
            "median",
            MEAN_POSE,
            NEAREST_TRAINING_POSE,
            "over mean-pose (position, rotation)",
            "verdict",
        ]
        .map(String::from)
        .to_vec(),
    );
    for r in learned {
        let (ratio, verdict) = match &r.mean_pose_ratio {
            None => ("–".to_string(), Cell::new("–")),
            Some(m) => (
                {
                    let f = |v: f64| {
                        if v.is_finite() {
                            format!("{v:.2}")
                        } else {
                            "–".into()
                        }
                    };
                    format!("{}, {}", f(m.position), f(m.rotation))
                },
                match m.not_learned {
                    true => Cell::bold(format!(
                        "{NOT_LEARNED}: no better than predicting the mean pose"
                    )),
                    false => Cell::new("learned"),
                },
            ),
        };
        t.push(vec![
            Cell::new(r.method.clone()),
            Cell::new(r.training_set.clone()),
            Cell::new(r.sequence.clone()),
            Cell::new(errors_cell(
                r.all.median_position_m,
                r.all.median_rotation_deg,
            )),
            Cell::new(reference(r, MEAN_POSE)),
            Cell::new(reference(r, NEAREST_TRAINING_POSE)),
            Cell::new(ratio),
            verdict,
        ]);
    }
    t.note = Some(format!(
        "Median position and rotation errors over all queries. {MEAN_POSE}: the training set's mean pose predicted for every query (a network at that level learned nothing from the image); {NEAREST_TRAINING_POSE}: the training camera nearest each query's true position (an oracle: the best one retrieved image could give). A learned row not at least {:.0}% better than {MEAN_POSE} in position is flagged {NOT_LEARNED}.",
        100.0 * NOT_LEARNED_MARGIN
    ));
    Some(t)
}

/// One line per flagged row, for the console; empty when none is flagged.
pub fn warnings(results: &[MethodResult]) -> Vec<String> {
    results
        .iter()
        .filter_map(|r| {
            let m = r.mean_pose_ratio.as_ref().filter(|m| m.not_learned)?;
            Some(format!(
                "{NOT_LEARNED}: {} on {} / {}: median position {:.2} m is {:.0}% of {MEAN_POSE}'s",
                r.method,
                r.training_set,
                r.sequence,
                r.all.median_position_m,
                100.0 * m.position
            ))
        })
        .collect()
}
