//! Seed 001's Figure 6: top views of estimated against ground-truth positions, per sequence.

use std::path::Path;

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::draw::{DrawResult, GRID, JOIN, Plot, bold, centred, save, text, tick};
use super::{Figure, runs_on};
use crate::eval::{Family, MethodResult, QueryResult};
use crate::io::file_part;

/// The two world axes (0 = x, 1 = y, 2 = z) along which `points` spread most (max - min),
/// in increasing order: the top view of a z-up scene is (0, 1).
pub fn top_view_axes(points: &[[f64; 3]]) -> (usize, usize) {
    let spread = |a: usize| {
        let (lo, hi) = points
            .iter()
            .map(|p| p[a])
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        if hi >= lo { hi - lo } else { 0.0 }
    };
    let mut axes = [0usize, 1, 2];
    // Stable sort: on equal spreads the earlier axis wins.
    axes.sort_by(|&a, &b| spread(b).total_cmp(&spread(a)));
    let (a, b) = (axes[0].min(axes[1]), axes[0].max(axes[1]));
    (a, b)
}

/// Seed 001's Figure 6, one file per sequence (`fig6-<sequence>`): a panel per method and
/// training set with the ground-truth positions (blue) and the estimates (red), seen along
/// the axis the ground truth spreads least in.
pub fn figure6(
    dir: &Path,
    methods: &[(MethodResult, Vec<QueryResult>)],
    sequences: &[String],
) -> Result<Vec<Figure>> {
    let mut figures = Vec::new();
    for seq in sequences {
        // The reference predictors' estimates are the mean pose and training cameras: no
        // panel of their own.
        let mut runs = runs_on(methods, seq);
        runs.retain(|(r, _)| r.family != Family::Reference);
        if runs.is_empty() {
            continue;
        }
        let gt3: Vec<[f64; 3]> = runs
            .iter()
            .flat_map(|(_, q)| q.iter().map(|q| q.ground_truth.position()))
            .collect();
        let (a, b) = top_view_axes(&gt3);
        let project = |p: [f64; 3]| [p[a], p[b]];
        let gt: Vec<[f64; 2]> = gt3.iter().map(|&p| project(p)).collect();
        let (lo, hi) = bounds(gt.iter());
        // Estimates far outside the ground truth would squash it: they are left out (and
        // counted) beyond one ground-truth extent (at least a metre) on every side.
        let reach = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1.0);
        let inside = |p: &[f64; 2]| {
            (0..2).all(|i| p[i].is_finite() && p[i] >= lo[i] - reach && p[i] <= hi[i] + reach)
        };
        let mut panels = Vec::new();
        for (r, queries) in &runs {
            let mut panel = TopPanel {
                title: format!("{} ({})", r.label(), r.training_set),
                ground_truth: Vec::new(),
                estimates: Vec::new(),
            };
            let (mut missing, mut outside) = (0, 0);
            for q in queries {
                let g = project(q.ground_truth.position());
                panel.ground_truth.push(g);
                match &q.estimate {
                    None => missing += 1,
                    Some(e) => {
                        let e = project(e.position());
                        if inside(&e) {
                            panel.estimates.push((g, e));
                        } else {
                            outside += 1;
                        }
                    }
                }
            }
            let notes: Vec<String> = [(missing, "not localized"), (outside, "off view")]
                .iter()
                .filter(|(n, _)| *n > 0)
                .map(|(n, what)| format!("{n} {what}"))
                .collect();
            if !notes.is_empty() {
                panel.title += &format!(": {}", notes.join(", "));
            }
            panels.push(panel);
        }
        let (elo, ehi) = bounds(panels.iter().flat_map(|p| p.estimates.iter().map(|e| &e.1)));
        let lo = [lo[0].min(elo[0]), lo[1].min(elo[1])];
        let hi = [hi[0].max(ehi[0]), hi[1].max(ehi[1])];
        let names = ["x", "y", "z"];
        let view = TopView {
            title: format!("Figure 6, {seq}: estimates (red) and ground truth (blue)"),
            axes: (names[a], names[b]),
            range: fit_aspect(lo, hi, TopView::PLOT),
            panels,
        };
        let fig = Figure {
            title: format!("Figure 6: estimated and ground-truth positions, {seq}"),
            file: format!("fig6-{}", file_part(seq)),
            caption: format!(
                "Top view (world axes {} and {}, the two the ground truth spreads most along) \
                 of the estimated camera positions (red) against the ground truth (blue) on \
                 sequence {seq}, one panel per method and training set; grey lines join an \
                 estimate to its ground truth (seed 001, Figure 6).",
                names[a], names[b]
            ),
        };
        save(dir, &fig.file, &view)?;
        figures.push(fig);
    }
    Ok(figures)
}

/// Bounding box of the finite points, ([+inf; 2], [-inf; 2]) for none so that it joins
/// with others through min and max.
fn bounds<'a>(points: impl Iterator<Item = &'a [f64; 2]>) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in points.filter(|p| p[0].is_finite() && p[1].is_finite()) {
        for i in 0..2 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    (lo, hi)
}

/// Pads a box by 5 % on each side and widens its shorter side so that a metre is as long on
/// both axes of a plot of `plot` pixels (a top view keeps its shape).
fn fit_aspect(lo: [f64; 2], hi: [f64; 2], plot: (f64, f64)) -> [std::ops::Range<f64>; 2] {
    let mut span = [0.0; 2];
    let mut mid = [0.0; 2];
    for i in 0..2 {
        if lo[i].is_finite() && hi[i].is_finite() {
            (span[i], mid[i]) = (hi[i] - lo[i], (lo[i] + hi[i]) / 2.0);
        }
    }
    let per_px = (span[0] * 1.1 / plot.0).max(span[1] * 1.1 / plot.1);
    // A single point: a metre across the shorter side.
    let per_px = if per_px > 0.0 {
        per_px
    } else {
        1.0 / plot.0.min(plot.1)
    };
    let (w, h) = (per_px * plot.0, per_px * plot.1);
    [
        mid[0] - w / 2.0..mid[0] + w / 2.0,
        mid[1] - h / 2.0..mid[1] + h / 2.0,
    ]
}

/// One panel of Figure 6.
struct TopPanel {
    title: String,
    ground_truth: Vec<[f64; 2]>,
    /// (ground truth, estimate) of each drawn estimate.
    estimates: Vec<([f64; 2], [f64; 2])>,
}

/// Figure 6 for one sequence: a grid of panels sharing one view.
struct TopView {
    title: String,
    axes: (&'static str, &'static str),
    range: [std::ops::Range<f64>; 2],
    panels: Vec<TopPanel>,
}

impl TopView {
    const PANEL: (u32, u32) = (380, 360);
    const HEAD: u32 = 24;
    const MARGIN: u32 = 8;
    const X_LABELS: u32 = 40;
    const Y_LABELS: u32 = 56;
    /// The plotting area of a panel in pixels, which the view's aspect is fitted to.
    const PLOT: (f64, f64) = (
        (Self::PANEL.0 - 2 * Self::MARGIN - Self::Y_LABELS) as f64,
        (Self::PANEL.1 - Self::HEAD - 2 * Self::MARGIN - Self::X_LABELS) as f64,
    );

    fn grid(&self) -> (u32, u32) {
        let n = self.panels.len().max(1) as u32;
        let cols = (1..=n).find(|c| c * c >= n).unwrap_or(1);
        (n.div_ceil(cols), cols)
    }
}

impl Plot for TopView {
    fn size(&self) -> (u32, u32) {
        let (rows, cols) = self.grid();
        (cols * Self::PANEL.0, 36 + rows * Self::PANEL.1)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (head, rest) = root.split_vertically(36);
        centred(&head, &self.title, bold(16))?;
        let (rows, cols) = self.grid();
        let cells = rest.split_evenly((rows as usize, cols as usize));
        for (panel, cell) in self.panels.iter().zip(&cells) {
            let (head, body) = cell.split_vertically(Self::HEAD);
            centred(&head, &panel.title, text(13))?;
            let mut chart = ChartBuilder::on(&body)
                .margin(Self::MARGIN)
                .x_label_area_size(Self::X_LABELS)
                .y_label_area_size(Self::Y_LABELS)
                .build_cartesian_2d(self.range[0].clone(), self.range[1].clone())?;
            chart
                .configure_mesh()
                .bold_line_style(GRID)
                .x_label_formatter(&tick)
                .y_label_formatter(&tick)
                .light_line_style(WHITE)
                .x_labels(6)
                .y_labels(6)
                .x_desc(format!("{} (m)", self.axes.0))
                .y_desc(format!("{} (m)", self.axes.1))
                .label_style(text(11))
                .axis_desc_style(text(12))
                .draw()?;
            let pt = |p: &[f64; 2]| (p[0], p[1]);
            chart.draw_series(
                panel
                    .estimates
                    .iter()
                    .map(|(g, e)| PathElement::new(vec![pt(g), pt(e)], JOIN.stroke_width(1))),
            )?;
            chart.draw_series(
                panel
                    .ground_truth
                    .iter()
                    .map(|g| Circle::new(pt(g), 3, BLUE.filled())),
            )?;
            chart.draw_series(
                panel
                    .estimates
                    .iter()
                    .map(|(_, e)| Circle::new(pt(e), 3, RED.filled())),
            )?;
        }
        Ok(())
    }
}
