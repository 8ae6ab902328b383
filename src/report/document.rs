//! The report as a document: a run's paper tables, the classical-against-learned summary and
//! the figures, and its Markdown (`report.md`); [`crate::report::write`] writes it with its
//! HTML page and each table as CSV and LaTeX.

use crate::report::figures::Figure;
use crate::report::table::Table;

/// One table of the report: a heading, the file stem of its CSV and LaTeX copies
/// (`table2` gives `table2.csv`, `table2.tex`), and the table.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    pub title: String,
    pub file: String,
    pub table: Table,
    /// Also printed on the console at the end of a run.
    pub headline: bool,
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
            headline: false,
        });
    }

    /// [`Report::add`] for a table the console also shows at the end of a run.
    pub fn add_headline(
        &mut self,
        title: impl Into<String>,
        file: impl Into<String>,
        table: Table,
    ) {
        self.add(title, file, table);
        if let Some(s) = self.sections.last_mut() {
            s.headline = true;
        }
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
}
