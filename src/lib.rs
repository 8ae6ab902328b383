//! locbench: a benchmark harness for camera localization.
//!
//! One module per stage of the flow in `ARCHITECTURE.md`, from the top layer down: `run`
//! (plans, schedules and finishes a suite's jobs; the CLI's commands), `suite` (the suite
//! file), `report` (tables, figures, report.md and report.html), `record` (Rerun recordings),
//! `eval` (per-query errors, statistics, results.json, comparisons), `classical` (features,
//! vocabulary, retrieval, matching, pose methods) and `learned` (burn regressors), `data`
//! (data sets: types, importers, generation), `render` (the rasterizer) and `scene` (the
//! synthetic scenes), and the bottom layer every stage uses: `geometry`, `cache` (keyed,
//! atomic outputs, and the digest of the code behind each), `io` (whole-or-nothing files),
//! `stats`, `progress`, `check` and `gemm` (one matrix product on f32 slices).

pub mod cache;
pub mod check;
pub mod classical;
pub mod data;
pub mod eval;
pub mod gemm;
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
