//! Seed 001's Table 1: per training set and evaluation sequence, the number of real,
//! rendered and all images, with how well the set covers the sequence (distance and
//! rotation from each evaluation camera to its nearest training camera).

use std::fmt::Write;

use serde::Serialize;

use crate::data::coverage::{Coverage, coverage};
use crate::data::prepare::PreparedData;
use crate::geometry::Pose;
use crate::suite::Suite;

#[derive(Debug, Clone, Serialize)]
pub struct Table1 {
    pub sequences: Vec<String>,
    pub rows: Vec<Row>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub training_set: String,
    /// One cell per sequence, in `sequences` order.
    pub cells: Vec<Cell>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    pub real: usize,
    pub rendered: usize,
    pub coverage: Option<Coverage>,
}

impl Cell {
    pub fn all(&self) -> usize {
        self.real + self.rendered
    }
}

pub fn build(suite: &Suite, data: &PreparedData) -> Table1 {
    let poses_of =
        |split: &str| -> Vec<Pose> { data.dataset.split(split).map(|f| f.pose).collect() };
    let rows = suite
        .training_sets
        .iter()
        .map(|set| Row {
            training_set: set.name.clone(),
            cells: suite
                .sequences
                .iter()
                .map(|seq| {
                    let (mut real, mut rendered, mut train) = (0, 0, Vec::new());
                    for split in set.splits_for(seq) {
                        let poses = poses_of(&split);
                        if data.rendered_splits.contains(&split) {
                            rendered += poses.len();
                        } else {
                            real += poses.len();
                        }
                        train.extend(poses);
                    }
                    Cell {
                        real,
                        rendered,
                        coverage: coverage(&train, &poses_of(seq)),
                    }
                })
                .collect(),
        })
        .collect();
    Table1 {
        sequences: suite.sequences.clone(),
        rows,
    }
}

impl Table1 {
    /// Markdown: the paper's three counts per sequence, then the coverage as
    /// "median / 90th percentile" of the nearest-camera distance and its rotation.
    pub fn to_markdown(&self) -> String {
        let mut s = String::new();
        let mut header = String::from("| training set |");
        let mut rule = String::from("|---|");
        for seq in &self.sequences {
            write!(
                header,
                " {seq}: real | rendered | all | nearest (m) | rotation (°) |"
            )
            .unwrap();
            rule.push_str("---:|---:|---:|---:|---:|");
        }
        writeln!(s, "{header}\n{rule}").unwrap();
        for row in &self.rows {
            write!(s, "| {} |", row.training_set).unwrap();
            for c in &row.cells {
                let count = |n: usize| {
                    if n == 0 {
                        "–".to_string()
                    } else {
                        n.to_string()
                    }
                };
                let cov = match &c.coverage {
                    Some(v) => format!(
                        " {:.2} / {:.2} | {:.1} / {:.1} |",
                        v.median_m, v.p90_m, v.median_deg, v.p90_deg
                    ),
                    None => " – | – |".to_string(),
                };
                write!(
                    s,
                    " {} | {} | {} |{cov}",
                    count(c.real),
                    count(c.rendered),
                    c.all()
                )
                .unwrap();
            }
            s.push('\n');
        }
        s.push_str("\nnearest: distance from each evaluation camera to the nearest training camera, and the rotation to that camera (median / 90th percentile).\n");
        s
    }
}
