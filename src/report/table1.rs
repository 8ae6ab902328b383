//! Seed 001's Table 1: per training set and evaluation sequence, the number of real,
//! rendered and all images, with how well the set covers the sequence (distance and
//! rotation from each evaluation camera to its nearest training camera).

use serde::Serialize;

use std::collections::BTreeSet;

use crate::data::Dataset;
use crate::data::coverage::{Coverage, coverage};
use crate::geometry::Pose;
use crate::report::table::{self, Table};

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

/// A training set as Table 1 counts it: its name and, for each sequence in order, the splits
/// it holds when evaluated on that sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct SetSplits {
    pub name: String,
    pub per_sequence: Vec<Vec<String>>,
}

/// Table 1 of `sets` against `sequences` of `dataset`; splits in `rendered` count as
/// rendered images, the others as real ones.
pub fn build(
    sequences: &[String],
    sets: &[SetSplits],
    dataset: &Dataset,
    rendered: &BTreeSet<String>,
) -> Table1 {
    let poses_of = |split: &str| -> Vec<Pose> { dataset.split(split).map(|f| f.pose).collect() };
    let rows = sets
        .iter()
        .map(|set| Row {
            training_set: set.name.clone(),
            cells: sequences
                .iter()
                .zip(&set.per_sequence)
                .map(|(seq, splits)| {
                    let (mut real, mut rendered_count, mut train) = (0, 0, Vec::new());
                    for split in splits {
                        let poses = poses_of(split);
                        if rendered.contains(split) {
                            rendered_count += poses.len();
                        } else {
                            real += poses.len();
                        }
                        train.extend(poses);
                    }
                    Cell {
                        real,
                        rendered: rendered_count,
                        coverage: coverage(&train, &poses_of(seq)),
                    }
                })
                .collect(),
        })
        .collect();
    Table1 {
        sequences: sequences.to_vec(),
        rows,
    }
}

impl Table1 {
    /// The paper's three counts per sequence, then the coverage as "median / 90th
    /// percentile" of the nearest-camera distance and its rotation.
    pub fn to_table(&self) -> Table {
        let mut header = vec!["training set".to_string()];
        for seq in &self.sequences {
            header.extend([
                format!("{seq}: real"),
                "rendered".into(),
                "all".into(),
                "nearest (m)".into(),
                "rotation (°)".into(),
            ]);
        }
        let mut t = Table::new(header);
        let count = |n: usize| match n {
            0 => "–".to_string(),
            n => n.to_string(),
        };
        for row in &self.rows {
            let mut cells = vec![table::Cell::new(row.training_set.clone())];
            for c in &row.cells {
                cells.push(count(c.real).into());
                cells.push(count(c.rendered).into());
                cells.push(c.all().to_string().into());
                match &c.coverage {
                    Some(v) => {
                        cells.push(format!("{:.2} / {:.2}", v.median_m, v.p90_m).into());
                        cells.push(format!("{:.1} / {:.1}", v.median_deg, v.p90_deg).into());
                    }
                    None => cells.extend([table::Cell::new("–"), table::Cell::new("–")]),
                }
            }
            t.push(cells);
        }
        t.note = Some("nearest: distance from each evaluation camera to the nearest training camera, and the rotation to that camera (median / 90th percentile).".into());
        t
    }

    pub fn to_markdown(&self) -> String {
        self.to_table().to_markdown()
    }
}
