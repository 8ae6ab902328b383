//! `report.md` and `report.html`: a run's paper tables, the classical-against-learned
//! summary and the figures, each table also written as `<name>.csv` and `<name>.tex` beside
//! them, all through a temporary file and a rename.

use std::path::{Path, PathBuf};

use anyhow::Result;

use crate::io::write_atomic;
use crate::report::figures::Figure;
use crate::report::html;
use crate::report::table::Table;

/// One table of the report: a heading, the file stem of its CSV and LaTeX copies
/// (`table2` gives `table2.csv`, `table2.tex`), and the table.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    pub title: String,
    pub file: String,
    pub table: Table,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct Report {
    pub title: String,
    /// Paragraphs before the tables (what else the run wrote, say).
    pub preamble: Vec<String>,
    pub sections: Vec<Section>,
    /// Figures already written into the report's folder (see
    /// [`crate::report::figures::write_all`]), after the tables.
    pub figures: Vec<Figure>,
}

impl Report {
    pub fn new(title: impl Into<String>) -> Self {
        Report {
            title: title.into(),
            ..Default::default()
        }
    }

    pub fn add(&mut self, title: impl Into<String>, file: impl Into<String>, table: Table) {
        self.sections.push(Section {
            title: title.into(),
            file: file.into(),
            table,
        });
    }

    pub fn to_markdown(&self) -> String {
        let mut s = format!("# {}\n\n", self.title);
        for p in &self.preamble {
            s += p;
            s += "\n\n";
        }
        for sec in &self.sections {
            s += &format!(
                "## {}\n\n{}\n(also `{}.csv`, `{}.tex`)\n\n",
                sec.title,
                sec.table.to_markdown(),
                sec.file,
                sec.file
            );
        }
        if !self.figures.is_empty() {
            s += "## Figures\n\n";
        }
        for fig in &self.figures {
            s += &format!(
                "### {0}\n\n![{0}]({1}.svg)\n\n{2} (also `{1}.png`)\n\n",
                fig.title, fig.file, fig.caption
            );
        }
        s
    }

    /// Writes every table's CSV and LaTeX, then `report.html` (with the figures, whose files
    /// must be in `dir` already) and `report.md` (last, so that it only names files that are
    /// complete), into `dir`; returns the path of `report.md`.
    pub fn write(&self, dir: &Path) -> Result<PathBuf> {
        for sec in &self.sections {
            write_atomic(
                &dir.join(format!("{}.csv", sec.file)),
                sec.table.to_csv().as_bytes(),
            )?;
            write_atomic(
                &dir.join(format!("{}.tex", sec.file)),
                sec.table.to_latex().as_bytes(),
            )?;
        }
        html::write(dir, self, &self.figures)?;
        let path = dir.join("report.md");
        write_atomic(&path, self.to_markdown().as_bytes())?;
        Ok(path)
    }
}
