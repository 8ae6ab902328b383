//! Seed 002's Figure 7: a regressor's errors against the camera's height, in equal bins.

use std::path::Path;

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::Figure;
use super::draw::{
    DrawResult, GRID, Mark, Plot, bold, centred, color, draw_legend, legend_width, save, span,
    text, tick,
};

/// Height bins of [`figure7`].
pub const HEIGHT_BINS: usize = 6;

/// The mean of the finite `y` of the points in each of `bins` equal bins of `x` between its
/// smallest and largest value, as (bin centre, mean, count); empty bins are left out.
pub fn binned_means(points: &[(f64, f64)], bins: usize) -> Vec<(f64, f64, usize)> {
    let finite: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let (lo, hi) = span(finite.iter().map(|p| p.0));
    if finite.is_empty() || bins == 0 {
        return Vec::new();
    }
    let width = ((hi - lo) / bins as f64).max(f64::MIN_POSITIVE);
    let mut sums = vec![(0.0, 0usize); bins];
    for (x, y) in finite {
        let b = (((x - lo) / width) as usize).min(bins - 1);
        sums[b].0 += y;
        sums[b].1 += 1;
    }
    sums.into_iter()
        .enumerate()
        .filter(|(_, (_, n))| *n > 0)
        .map(|(b, (sum, n))| (lo + (b as f64 + 0.5) * width, sum / n as f64, n))
        .collect()
}

/// Seed 002's Figure 7: a regressor's errors against the camera's height above the ground.
/// `runs`: (label, per query (camera height m, position error m, angle error deg)), one
/// line each, the mean over each of [`HEIGHT_BINS`] height bins. None when there are none.
pub fn figure7(
    dir: &Path,
    regressor: &str,
    runs: &[(String, Vec<(f64, f64, f64)>)],
) -> Result<Option<Figure>> {
    if runs.iter().all(|(_, q)| q.is_empty()) {
        return Ok(None);
    }
    let panel = |pick: fn(&(f64, f64, f64)) -> f64| -> Vec<(String, Vec<(f64, f64)>)> {
        runs.iter()
            .map(|(label, q)| {
                let pts: Vec<(f64, f64)> = q.iter().map(|p| (p.0, pick(p))).collect();
                let line = binned_means(&pts, HEIGHT_BINS)
                    .into_iter()
                    .map(|(x, y, _)| (x, y))
                    .collect();
                (label.clone(), line)
            })
            .collect()
    };
    let fig = Figure {
        title: format!("Figure 7: {regressor}'s errors against the camera's height"),
        file: "fig7".into(),
        caption: format!(
            "Mean position (m) and angle (°) errors of {regressor} on each data set's test \
             part, over {HEIGHT_BINS} equal bins of the camera's height above the ground \
             (seed 002's Figure 7 plots the error against the quadrotor's elevation)."
        ),
    };
    let plot = Binned {
        title: fig.title.clone(),
        x_desc: "camera height (m)".into(),
        x_names: Vec::new(),
        panels: vec![
            ("mean position error (m)".into(), panel(|p| p.1)),
            ("mean angle error (°)".into(), panel(|p| p.2)),
        ],
    };
    save(dir, &fig.file, &plot)?;
    Ok(Some(fig))
}

/// Lines of binned means, one panel per quantity, panels stacked, one legend.
pub(super) struct Binned {
    pub(super) title: String,
    pub(super) x_desc: String,
    /// Names of the x positions 0, 1, ... (a categorical axis); empty for a numeric one.
    pub(super) x_names: Vec<String>,
    /// (y axis description, lines of (label, points)).
    pub(super) panels: Vec<(String, Vec<(String, Vec<(f64, f64)>)>)>,
}

impl Binned {
    const PANEL: (u32, u32) = (640, 300);

    fn labels(&self) -> Vec<&String> {
        self.panels
            .first()
            .map(|(_, lines)| lines.iter().map(|l| &l.0).collect())
            .unwrap_or_default()
    }
}

impl Plot for Binned {
    fn size(&self) -> (u32, u32) {
        let legend = legend_width(self.labels().iter().map(|l| l.chars().count()));
        (
            Self::PANEL.0 + legend,
            36 + Self::PANEL.1 * self.panels.len() as u32,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (head, rest) = root.split_vertically(36);
        centred(&head, &self.title, bold(16))?;
        let (plots, legend) = rest.split_horizontally(Self::PANEL.0);
        let points = || {
            self.panels
                .iter()
                .flat_map(|(_, lines)| lines.iter().flat_map(|l| l.1.iter()))
        };
        let (x_lo, x_hi) = span(points().map(|p| p.0));
        let pad = ((x_hi - x_lo) * 0.05).max(0.05);
        for (i, area) in plots
            .split_evenly((self.panels.len().max(1), 1))
            .iter()
            .enumerate()
        {
            let Some((y_desc, lines)) = self.panels.get(i) else {
                continue;
            };
            let top = lines
                .iter()
                .flat_map(|l| l.1.iter().map(|p| p.1))
                .fold(0.0f64, f64::max);
            let mut chart = ChartBuilder::on(area)
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(64)
                .build_cartesian_2d(x_lo - pad..x_hi + pad, 0.0..(top * 1.1).max(1e-6))?;
            let name = |x: &f64| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    self.x_names.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            };
            let x_labels: &dyn Fn(&f64) -> String = if self.x_names.is_empty() {
                &tick
            } else {
                &name
            };
            chart
                .configure_mesh()
                .bold_line_style(GRID)
                .x_labels(if self.x_names.is_empty() {
                    10
                } else {
                    4 * self.x_names.len() + 1
                })
                .x_label_formatter(x_labels)
                .y_label_formatter(&tick)
                .light_line_style(WHITE)
                .x_desc(self.x_desc.as_str())
                .y_desc(y_desc.as_str())
                .label_style(text(12))
                .axis_desc_style(text(13))
                .draw()?;
            for (k, (_, pts)) in lines.iter().enumerate() {
                let c = color(k);
                chart.draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?;
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))?;
            }
        }
        let entries: Vec<(String, RGBColor, Mark)> = self
            .labels()
            .into_iter()
            .enumerate()
            .map(|(k, l)| (l.clone(), color(k), Mark::Line))
            .collect();
        draw_legend(&legend, &entries)
    }
}
