//! Seed 001's Table 1: per training set and evaluation sequence, the number of real,
//! rendered and all images, with how well the set covers the sequence (distance and
//! rotation from each evaluation camera to its nearest training camera).

use serde::Serialize;

use crate::data::coverage::{Coverage, coverage};
use crate::data::prepare::PreparedData;
use crate::geometry::Pose;
use crate::report::table::{self, Table};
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
