//! Paper-style tables, each built once as a [`table::Table`] and written as Markdown, CSV
//! and LaTeX, and the `report.md` that gathers them.

pub mod accuracy;
pub mod document;
pub mod figures;
pub mod html;
pub mod references;
pub mod run_report;
pub mod setting;
pub mod summary;
pub mod table;
pub mod table1;
pub mod table2;
pub mod table3;
pub mod table_i;

use std::path::{Path, PathBuf};

use anyhow::Result;

use crate::io::write_atomic;
use document::Report;

/// Writes every table's CSV and LaTeX, then `report.html` (with the figures, whose files must
/// be in `dir` already) and `report.md` (last, so that it only names files that are
/// complete), into `dir`; returns the path of `report.md`.
pub fn write(dir: &Path, report: &Report) -> Result<PathBuf> {
    for sec in &report.sections {
        write_atomic(
            &dir.join(format!("{}.csv", sec.file)),
            sec.table.to_csv().as_bytes(),
        )?;
        write_atomic(
            &dir.join(format!("{}.tex", sec.file)),
            sec.table.to_latex().as_bytes(),
        )?;
    }
    html::write(dir, report, &report.figures)?;
    let path = dir.join("report.md");
    write_atomic(&path, report.to_markdown().as_bytes())?;
    Ok(path)
}
