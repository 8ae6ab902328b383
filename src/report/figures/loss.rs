//! Seed 000's Figure 1: training and validation loss curves per epoch, linear and log10.

use std::path::Path;

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::Figure;
use super::draw::{
    DrawResult, GRID, Mark, Plot, bold, centred, color, draw_legend, legend_width, save, span,
    text, tick,
};
use crate::learned::{EpochRecord, LossCurve};

/// Seed 000's Figure 1: training (solid) and validation (dashed) loss per epoch of every
/// learned method and training set, linear and log10. None without epochs.
pub fn loss_curves(dir: &Path, curves: &[LossCurve]) -> Result<Option<Figure>> {
    // The same training seen from several sequences is drawn once.
    let mut kept: Vec<&LossCurve> = Vec::new();
    for c in curves
        .iter()
        .filter(|c| c.epochs.iter().any(|e| e.train_loss.is_finite()))
    {
        if !kept.iter().any(|k| {
            k.method == c.method && k.training_set == c.training_set && k.epochs == c.epochs
        }) {
            kept.push(c);
        }
    }
    if kept.is_empty() {
        return Ok(None);
    }
    let lines: Vec<LossLine> = kept
        .iter()
        .map(|c| {
            let mut label = format!("{} ({})", c.method, c.training_set);
            let twin = kept.iter().any(|k| {
                !std::ptr::eq(*k, *c) && k.method == c.method && k.training_set == c.training_set
            });
            if twin && !c.sequence.is_empty() {
                label += &format!(", {}", c.sequence);
            }
            let points = |f: &dyn Fn(&EpochRecord) -> Option<f64>| -> Vec<(f64, f64)> {
                c.epochs
                    .iter()
                    .filter_map(|e| f(e).filter(|v| v.is_finite()).map(|v| (e.epoch as f64, v)))
                    .collect()
            };
            LossLine {
                label,
                train: points(&|e| Some(e.train_loss)),
                val: points(&|e| e.val_loss),
            }
        })
        .collect();
    let dropped = lines
        .iter()
        .flat_map(|l| l.train.iter().chain(&l.val))
        .any(|p| p.1 <= 0.0);
    let mut caption = String::from(
        "Training (solid) and validation (dashed) loss per epoch of each learned method and \
         training set, on a linear (left) and a log10 (right) scale (seed 000, Figure 1).",
    );
    if dropped {
        caption += " Losses at or below zero (the learned-weight loss can be negative) are \
                    left out of the log10 panel.";
    }
    let fig = Figure {
        title: "Loss curves: training and validation loss per epoch".into(),
        file: "loss".into(),
        caption,
    };
    save(dir, &fig.file, &Losses { lines })?;
    Ok(Some(fig))
}

/// One method's loss curves, (epoch, loss) points.
struct LossLine {
    label: String,
    train: Vec<(f64, f64)>,
    val: Vec<(f64, f64)>,
}

struct Losses {
    lines: Vec<LossLine>,
}

impl Losses {
    const PANEL: (u32, u32) = (520, 420);

    fn legend_px(&self) -> u32 {
        legend_width(
            self.lines
                .iter()
                .map(|l| l.label.chars().count())
                .chain(["validation (dashed)".len()]),
        )
    }

    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        title: &str,
        log10: bool,
    ) -> DrawResult<DB> {
        let (head, body) = area.split_vertically(26);
        centred(&head, title, text(14))?;
        let map = |pts: &[(f64, f64)]| -> Vec<(f64, f64)> {
            match log10 {
                false => pts.to_vec(),
                true => pts
                    .iter()
                    .filter(|p| p.1 > 0.0)
                    .map(|p| (p.0, p.1.log10()))
                    .collect(),
            }
        };
        let lines: Vec<(Vec<(f64, f64)>, Vec<(f64, f64)>)> = self
            .lines
            .iter()
            .map(|l| (map(&l.train), map(&l.val)))
            .collect();
        let all = lines.iter().flat_map(|(t, v)| t.iter().chain(v));
        let (x_lo, x_hi) = span(all.clone().map(|p| p.0));
        let (mut y_lo, y_hi) = span(all.map(|p| p.1));
        let pad = (y_hi - y_lo) * 0.05;
        if !log10 {
            y_lo = y_lo.min(0.0);
        }
        let mut chart = ChartBuilder::on(&body)
            .margin(8)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(x_lo..x_hi, y_lo - pad..y_hi + pad)?;
        chart
            .configure_mesh()
            .bold_line_style(GRID)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .light_line_style(WHITE)
            .x_desc("epoch")
            .y_desc(if log10 { "log10(loss)" } else { "loss" })
            .label_style(text(12))
            .axis_desc_style(text(13))
            .draw()?;
        for (i, (train, val)) in lines.into_iter().enumerate() {
            let c = color(i);
            chart.draw_series(LineSeries::new(train, c.stroke_width(2)))?;
            chart.draw_series(DashedLineSeries::new(val, 6, 4, c.stroke_width(2)))?;
        }
        Ok(())
    }
}

impl Plot for Losses {
    fn size(&self) -> (u32, u32) {
        (2 * Self::PANEL.0 + self.legend_px(), 36 + Self::PANEL.1)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (head, rest) = root.split_vertically(36);
        centred(&head, "Training and validation loss", bold(16))?;
        let (left, rest) = rest.split_horizontally(Self::PANEL.0);
        let (right, legend) = rest.split_horizontally(Self::PANEL.0);
        self.panel(&left, "linear", false)?;
        self.panel(&right, "log10", true)?;
        let mut entries: Vec<(String, RGBColor, Mark)> = vec![
            ("training (solid)".into(), BLACK, Mark::Line),
            ("validation (dashed)".into(), BLACK, Mark::Dashed),
        ];
        for (i, l) in self.lines.iter().enumerate() {
            entries.push((l.label.clone(), color(i), Mark::Line));
        }
        draw_legend(&legend, &entries)
    }
}
