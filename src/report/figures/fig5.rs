//! Seed 001's Figure 5: mean position and rotation errors per training set, as grouped bars.

use std::path::Path;

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::draw::{
    DrawResult, GRID, Mark, Plot, bold, centred, color, draw_legend, legend_width, save, text, tick,
};
use super::{Figure, push_new};
use crate::eval::{Family, MethodResult, QueryResult};

/// Seed 001's Figure 5: mean position and rotation errors of the learned networks, one bar
/// per training set, grouped by network and sequence. None without learned results.
pub fn figure5(
    dir: &Path,
    methods: &[(MethodResult, Vec<QueryResult>)],
    sequences: &[String],
) -> Result<Option<Figure>> {
    let learned: Vec<&MethodResult> = methods
        .iter()
        .map(|(r, _)| r)
        .filter(|r| r.family == Family::Learned && sequences.contains(&r.sequence))
        .collect();
    let (mut nets, mut sets) = (Vec::new(), Vec::new());
    for r in &learned {
        push_new(&mut nets, &r.method);
        push_new(&mut sets, &r.training_set);
    }
    let mut bars = Bars {
        groups: Vec::new(),
        sets: sets.clone(),
        position: Vec::new(),
        rotation: Vec::new(),
    };
    for net in &nets {
        for seq in sequences {
            let of = |set: &String| {
                learned
                    .iter()
                    .find(|r| &r.method == net && &r.sequence == seq && &r.training_set == set)
            };
            if !sets.iter().any(|s| of(s).is_some()) {
                continue;
            }
            bars.groups.push(format!("{net}, {seq}"));
            bars.position.push(
                sets.iter()
                    .map(|s| of(s).map(|r| r.all.mean_position_m))
                    .collect(),
            );
            bars.rotation.push(
                sets.iter()
                    .map(|s| of(s).map(|r| r.all.mean_rotation_deg))
                    .collect(),
            );
        }
    }
    if bars.groups.is_empty() {
        return Ok(None);
    }
    let infinite = bars
        .position
        .iter()
        .chain(&bars.rotation)
        .flatten()
        .flatten()
        .any(|v| v.is_infinite());
    let mut caption = String::from(
        "Mean position error (m, top) and mean rotation error (°, bottom) over all queries of \
         each learned network, one bar per training set, grouped by network and evaluation \
         sequence (seed 001, Figure 5).",
    );
    if infinite {
        caption +=
            " A bar marked ∞ is infinite (a query was not localized); it is drawn to the cap.";
    }
    let fig = Figure {
        title: "Figure 5: mean errors per training set".into(),
        file: "fig5".into(),
        caption,
    };
    save(dir, &fig.file, &bars)?;
    Ok(Some(fig))
}

/// Figure 5's two panels of grouped bars.
struct Bars {
    groups: Vec<String>,
    sets: Vec<String>,
    /// [group][training set]; None where that combination has no result.
    position: Vec<Vec<Option<f64>>>,
    rotation: Vec<Vec<Option<f64>>>,
}

impl Bars {
    fn group_px(&self) -> u32 {
        let label = self
            .groups
            .iter()
            .map(|g| g.chars().count())
            .max()
            .unwrap_or(0) as u32;
        (24 * self.sets.len() as u32 + 24).max(label * 7 + 16)
    }

    fn legend_px(&self) -> u32 {
        legend_width(self.sets.iter().map(|s| s.chars().count()))
    }

    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        title: &str,
        unit: &str,
        values: &[Vec<Option<f64>>],
    ) -> DrawResult<DB> {
        let (head, body) = area.split_vertically(26);
        centred(&head, title, text(14))?;
        let all = values.iter().flatten().flatten();
        let top = all
            .clone()
            .filter(|v| v.is_finite())
            .fold(0.0f64, |m, &v| m.max(v));
        let top = if top > 0.0 { top } else { 1.0 };
        let infinite = all.clone().any(|v| v.is_infinite());
        // Infinite bars end at a cap above the largest finite one.
        let cap = top * 1.1;
        let y_max = if infinite { top * 1.25 } else { top * 1.1 };
        let n = self.groups.len();
        let mut chart = ChartBuilder::on(&body)
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..n as f64, 0.0..y_max)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .bold_line_style(GRID)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .light_line_style(WHITE)
            .y_desc(unit)
            .label_style(text(12))
            .axis_desc_style(text(13))
            .draw()?;
        // Group names under their centres (plotters' labels go where its ticks fall).
        let base = body.get_base_pixel();
        for (g, name) in self.groups.iter().enumerate() {
            let (x, y) = chart.backend_coord(&(g as f64 + 0.5, 0.0));
            body.draw_text(
                name,
                &text(12).pos(Pos::new(HPos::Center, VPos::Top)),
                (x - base.0, y - base.1 + 8),
            )?;
        }
        let k = self.sets.len().max(1) as f64;
        let width = 0.8 / k;
        for (g, row) in values.iter().enumerate() {
            for (s, v) in row.iter().enumerate() {
                let Some(v) = v.filter(|v| !v.is_nan()) else {
                    continue;
                };
                let x0 = g as f64 + 0.1 + s as f64 * width;
                let x1 = x0 + width * 0.9;
                let c = color(s);
                if v.is_finite() {
                    chart.draw_series([Rectangle::new([(x0, 0.0), (x1, v)], c.filled())])?;
                } else {
                    chart.draw_series([
                        Rectangle::new([(x0, 0.0), (x1, cap)], c.mix(0.3).filled()),
                        Rectangle::new([(x0, 0.0), (x1, cap)], c.stroke_width(1)),
                    ])?;
                    chart.draw_series([Text::new(
                        "∞",
                        ((x0 + x1) / 2.0, cap),
                        text(13).pos(Pos::new(HPos::Center, VPos::Bottom)),
                    )])?;
                }
            }
        }
        Ok(())
    }
}

impl Plot for Bars {
    fn size(&self) -> (u32, u32) {
        (
            80 + self.groups.len() as u32 * self.group_px() + self.legend_px(),
            36 + 2 * 300,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (head, rest) = root.split_vertically(36);
        centred(&head, "Figure 5: mean errors per training set", bold(16))?;
        let (w, _) = rest.dim_in_pixel();
        let (plots, legend) = rest.split_horizontally(w - self.legend_px());
        let (top, bottom) = plots.split_vertically(300);
        self.panel(&top, "Mean position error", "m", &self.position)?;
        self.panel(&bottom, "Mean rotation error", "degrees", &self.rotation)?;
        let entries: Vec<(String, RGBColor, Mark)> = self
            .sets
            .iter()
            .enumerate()
            .map(|(i, s)| (s.clone(), color(i), Mark::Block))
            .collect();
        draw_legend(&legend, &entries)
    }
}
