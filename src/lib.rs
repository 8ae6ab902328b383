//! locbench: a benchmark harness for camera localization.
//!
//! One module per stage of the flow in DESIGN.md: `data` (formats, importers, generation),
//! `scene` and `render` (the synthetic data), `cache` (keyed, atomic outputs), `suite`
//! (the suite file), `report` (tables), and the `bench` CLI on top; `io` (whole-or-nothing
//! files), `progress`, `stats`, `geometry` and `check` are the bottom layer every stage uses.

pub mod cache;
pub mod check;
pub mod classical;
pub mod data;
pub mod eval;
pub mod geometry;
pub mod io;
pub mod learned;
pub mod progress;
pub mod record;
pub mod render;
pub mod report;
pub mod run;
pub mod scene;
pub mod stats;
pub mod suite;
