//! The condition sweep's figure: each method's accuracy on the medium sequence against the
//! capture condition (`suites/conditions.toml`).

use std::path::Path;

use anyhow::Result;

use super::draw::save;
use super::fig7::Binned;
use super::{Figure, push_new};
use crate::eval::{MethodResult, QueryResult};

/// Medians above this are drawn at it (the atrium is about 40 m across).
const MEDIAN_CAP_M: f64 = 25.0;

/// Share within 0.5 m and 5 degrees (or the suite's first threshold) and median position
/// error per capture condition, one line per method and training set. None with fewer than
/// two conditions.
pub fn condition_sweep(
    dir: &Path,
    methods: &[(MethodResult, Vec<QueryResult>)],
) -> Result<Option<Figure>> {
    let rows: Vec<&MethodResult> = methods
        .iter()
        .map(|(r, _)| r)
        .filter(|r| r.condition.is_some())
        .collect();
    let (mut conditions, mut lines) = (Vec::new(), Vec::new());
    for r in &rows {
        push_new(&mut conditions, r.condition.as_deref().unwrap_or_default());
        push_new(&mut lines, &format!("{} ({})", r.method, r.training_set));
    }
    if conditions.len() < 2 {
        return Ok(None);
    }
    let threshold = rows[0]
        .within
        .iter()
        .find(|w| w.position_m == 0.5 && w.rotation_deg == 5.0)
        .or(rows[0].within.first())
        .map(|w| (w.position_m, w.rotation_deg));
    let panel = |pick: &dyn Fn(&MethodResult) -> Option<f64>| {
        lines
            .iter()
            .map(|line| {
                let pts = conditions
                    .iter()
                    .enumerate()
                    .filter_map(|(i, c)| {
                        rows.iter()
                            .find(|r| {
                                r.condition.as_deref() == Some(c.as_str())
                                    && &format!("{} ({})", r.method, r.training_set) == line
                            })
                            .and_then(|r| pick(r))
                            .map(|y| (i as f64, y))
                    })
                    .collect();
                (line.clone(), pts)
            })
            .collect()
    };
    let (tp, tr) = threshold.unwrap_or((0.5, 5.0));
    let within = panel(&|r: &MethodResult| {
        r.within
            .iter()
            .find(|w| (w.position_m, w.rotation_deg) == (tp, tr))
            .map(|w| 100.0 * w.fraction)
            .filter(|v| v.is_finite())
    });
    let median = panel(&|r: &MethodResult| {
        let m = r.all.median_position_m;
        (!m.is_nan()).then(|| m.min(MEDIAN_CAP_M))
    });
    let fig = Figure {
        title: "Accuracy against the capture condition".into(),
        file: "conditions".into(),
        caption: format!(
            "Each method on the medium sequence rendered under each condition (x axis), \
             trained on the training day's images: the share of queries within {tp} m and \
             {tr}° (top) and the median position error over all queries (bottom; medians \
             above {MEDIAN_CAP_M} m, failures included, are drawn at {MEDIAN_CAP_M} m)."
        ),
    };
    let plot = Binned {
        title: fig.title.clone(),
        x_desc: "condition".into(),
        x_names: conditions,
        panels: vec![
            (format!("within {tp} m, {tr}° (%)"), within),
            ("median position error (m)".into(), median),
        ],
    };
    save(dir, &fig.file, &plot)?;
    Ok(Some(fig))
}
