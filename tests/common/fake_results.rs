//! Fake per-query results on a data set's splits, for the recording tests and the
//! `record_dataset` example.

use locbench::data::Dataset;
use locbench::eval::{DEFAULT_THRESHOLDS, Family, MethodResult, QueryResult};
use locbench::learned::Target;
use nalgebra::Vector3;

/// Per-query results of a 6-DoF method on `seq`: estimate = truth moved by `shift` metres,
/// none for the queries in `missing`.
pub fn six_dof(ds: &Dataset, seq: &str, shift: f64, missing: &[usize]) -> Vec<QueryResult> {
    ds.split(seq)
        .enumerate()
        .map(|(i, f)| {
            let est = (!missing.contains(&i)).then(|| {
                let mut p = f.pose;
                p.position += Vector3::new(shift, -0.5 * shift, 0.1 * i as f64);
                Target::Pose(p)
            });
            QueryResult::new(
                f.image.to_string_lossy().into_owned(),
                Target::Pose(f.pose),
                est,
                false,
            )
        })
        .collect()
}

pub fn result(
    m: &str,
    family: Family,
    t: &str,
    s: &str,
    q: Vec<QueryResult>,
) -> (MethodResult, Vec<QueryResult>) {
    (
        MethodResult::new(
            m.into(),
            family,
            t.into(),
            s.into(),
            &q,
            &DEFAULT_THRESHOLDS,
        ),
        q,
    )
}
