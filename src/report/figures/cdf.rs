//! Cumulative position-error curves, one figure per sequence, and the shares they show.

use std::path::Path;

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::draw::{
    DrawResult, GRID, LEGEND_ROW, Mark, PALETTE, Plot, bold, centred, color, draw_legend,
    legend_width, save, text, tick,
};
use super::{Figure, runs_on};
use crate::eval::{MethodResult, QueryResult};
use crate::io::file_part;

/// Share of `errors` at or below `threshold`: what a cumulative error curve shows. A failed
/// query (infinite or NaN error) is never within. NaN for no errors.
pub fn share_within(errors: &[f64], threshold: f64) -> f64 {
    if errors.is_empty() {
        return f64::NAN;
    }
    errors.iter().filter(|&&e| e <= threshold).count() as f64 / errors.len() as f64
}

/// The cumulative error curve of `errors` from 0 to `x_max` as the corners of its staircase:
/// (threshold, share within), starting at (0, 0) and ending at `x_max`. Empty for no errors.
pub fn cdf_steps(errors: &[f64], x_max: f64) -> Vec<(f64, f64)> {
    let n = errors.len() as f64;
    if errors.is_empty() {
        return Vec::new();
    }
    let mut v: Vec<f64> = errors
        .iter()
        .copied()
        .filter(|e| e.is_finite() && *e <= x_max)
        .map(|e| e.max(0.0))
        .collect();
    v.sort_by(f64::total_cmp);
    let mut pts = vec![(0.0, 0.0)];
    let mut k = 0;
    while k < v.len() {
        let j = k + v[k..].iter().take_while(|&&e| e == v[k]).count();
        pts.push((v[k], k as f64 / n));
        pts.push((v[k], j as f64 / n));
        k = j;
    }
    pts.push((x_max, v.len() as f64 / n));
    pts
}

/// Cumulative position-error curves, one file per sequence (`cdf-<sequence>`): the share of
/// all queries localized within each position threshold, one line per method and training
/// set. The x axis ends a little beyond the 95th percentile of the finite errors.
pub fn cumulative_curves(
    dir: &Path,
    methods: &[(MethodResult, Vec<QueryResult>)],
    sequences: &[String],
) -> Result<Vec<Figure>> {
    let mut figures = Vec::new();
    for seq in sequences {
        let runs = runs_on(methods, seq);
        if runs.is_empty() {
            continue;
        }
        let mut finite: Vec<f64> = runs
            .iter()
            .flat_map(|(_, q)| q.iter().map(|q| q.position_error_m))
            .filter(|e| e.is_finite())
            .collect();
        finite.sort_by(f64::total_cmp);
        let x_max = match crate::stats::percentile(&finite, 95.0) {
            Some(p) if p > 0.0 => p * 1.1,
            _ => 1.0,
        };
        let lines = runs
            .iter()
            .map(|(r, q)| {
                let errors: Vec<f64> = q.iter().map(|q| q.position_error_m).collect();
                (
                    format!("{} ({})", r.label(), r.training_set),
                    cdf_steps(&errors, x_max),
                )
            })
            .collect();
        let plot = Cdf {
            title: format!("Cumulative position error, {seq}"),
            x_max,
            lines,
        };
        let fig = Figure {
            title: format!("Cumulative position error, {seq}"),
            file: format!("cdf-{}", file_part(seq)),
            caption: format!(
                "Share of all queries of sequence {seq} whose estimated position is within a \
                 threshold of the ground truth, against the threshold, one line per method \
                 and training set; queries not localized are never within."
            ),
        };
        save(dir, &fig.file, &plot)?;
        figures.push(fig);
    }
    Ok(figures)
}

/// One sequence's cumulative error curves.
struct Cdf {
    title: String,
    x_max: f64,
    /// (label, staircase of (threshold m, share 0-1)).
    lines: Vec<(String, Vec<(f64, f64)>)>,
}

impl Cdf {
    const PLOT: (u32, u32) = (720, 460);

    fn legend_px(&self) -> u32 {
        legend_width(self.lines.iter().map(|l| l.0.chars().count()))
    }
}

impl Plot for Cdf {
    fn size(&self) -> (u32, u32) {
        let rows = 40 + self.lines.len() as u32 * LEGEND_ROW as u32;
        (Self::PLOT.0 + self.legend_px(), 36 + Self::PLOT.1.max(rows))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (head, rest) = root.split_vertically(36);
        centred(&head, &self.title, bold(16))?;
        let (plot, legend) = rest.split_horizontally(Self::PLOT.0);
        let mut chart = ChartBuilder::on(&plot)
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..self.x_max, 0.0..100.0)?;
        chart
            .configure_mesh()
            .bold_line_style(GRID)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .light_line_style(WHITE)
            .x_desc("position threshold (m)")
            .y_desc("queries within (%)")
            .label_style(text(12))
            .axis_desc_style(text(13))
            .draw()?;
        let mut entries = Vec::new();
        for (i, (label, steps)) in self.lines.iter().enumerate() {
            let c = color(i);
            let pts = steps.iter().map(|&(x, y)| (x, y * 100.0));
            // Past ten lines the colours repeat: dash the repeats.
            if i < PALETTE.len() {
                chart.draw_series(LineSeries::new(pts, c.stroke_width(2)))?;
                entries.push((label.clone(), c, Mark::Line));
            } else {
                chart.draw_series(DashedLineSeries::new(pts, 6, 4, c.stroke_width(2)))?;
                entries.push((label.clone(), c, Mark::Dashed));
            }
        }
        draw_legend(&legend, &entries)
    }
}
