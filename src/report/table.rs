//! A small table (a header and rows of cells, some bold) that each paper table is built as
//! once and then written three ways: Markdown, CSV and LaTeX (booktabs).

use std::fmt::Write;

/// One cell: its text and whether it is bold (the best of its column, say).
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub text: String,
    pub bold: bool,
}

impl Cell {
    pub fn new(text: impl Into<String>) -> Self {
        Cell {
            text: text.into(),
            bold: false,
        }
    }

    pub fn bold(text: impl Into<String>) -> Self {
        Cell {
            text: text.into(),
            bold: true,
        }
    }
}

impl From<String> for Cell {
    fn from(text: String) -> Self {
        Cell::new(text)
    }
}

impl From<&str> for Cell {
    fn from(text: &str) -> Self {
        Cell::new(text)
    }
}

/// A header and rows of cells. The first column is left-aligned, the others right-aligned
/// unless `left` says otherwise. `note` follows the table in Markdown and LaTeX.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<Cell>>,
    /// Columns (by index) that are left-aligned besides the first.
    pub left: Vec<usize>,
    pub note: Option<String>,
}

impl Table {
    pub fn new(header: Vec<String>) -> Self {
        Table {
            header,
            ..Default::default()
        }
    }

    pub fn push(&mut self, row: Vec<Cell>) {
        self.rows.push(row);
    }

    fn is_left(&self, i: usize) -> bool {
        i == 0 || self.left.contains(&i)
    }

    fn columns(&self) -> usize {
        self.rows
            .iter()
            .map(|r| r.len())
            .chain([self.header.len()])
            .max()
            .unwrap_or(0)
    }

    /// A GitHub-flavoured Markdown table; bold cells as `**text**`, `|` escaped.
    pub fn to_markdown(&self) -> String {
        let n = self.columns();
        let esc = |t: &str| t.replace('|', "\\|");
        let mut s = String::from("|");
        for i in 0..n {
            write!(s, " {} |", esc(self.header.get(i).map_or("", |h| h))).unwrap();
        }
        s.push_str("\n|");
        for i in 0..n {
            s.push_str(if self.is_left(i) { "---|" } else { "---:|" });
        }
        s.push('\n');
        for row in &self.rows {
            s.push('|');
            for i in 0..n {
                match row.get(i) {
                    Some(c) if c.bold && !c.text.is_empty() => {
                        write!(s, " **{}** |", esc(&c.text)).unwrap()
                    }
                    Some(c) => write!(s, " {} |", esc(&c.text)).unwrap(),
                    None => s.push_str("  |"),
                }
            }
            s.push('\n');
        }
        if let Some(note) = &self.note {
            write!(s, "\n{note}\n").unwrap();
        }
        s
    }

    /// CSV: the header, then one record per row (bold is not kept).
    pub fn to_csv(&self) -> String {
        let n = self.columns();
        let mut w = csv::Writer::from_writer(Vec::new());
        let pad = |v: Vec<&str>| -> Vec<String> {
            (0..n)
                .map(|i| v.get(i).copied().unwrap_or("").to_string())
                .collect()
        };
        w.write_record(pad(self.header.iter().map(|h| h.as_str()).collect()))
            .expect("writing to memory");
        for row in &self.rows {
            w.write_record(pad(row.iter().map(|c| c.text.as_str()).collect()))
                .expect("writing to memory");
        }
        String::from_utf8(w.into_inner().expect("writing to memory")).expect("UTF-8 cells")
    }

    /// A LaTeX `tabular` with booktabs rules (`\toprule`, `\midrule`, `\bottomrule`); bold
    /// cells as `\textbf{}`, special characters escaped (see [`latex_escape`]).
    pub fn to_latex(&self) -> String {
        let n = self.columns();
        let spec: String = (0..n)
            .map(|i| if self.is_left(i) { 'l' } else { 'r' })
            .collect();
        let mut s = format!("\\begin{{tabular}}{{{spec}}}\n\\toprule\n");
        let line = |cells: Vec<String>| format!("{} \\\\\n", cells.join(" & "));
        s += &line(
            (0..n)
                .map(|i| latex_escape(self.header.get(i).map_or("", |h| h)))
                .collect(),
        );
        s.push_str("\\midrule\n");
        for row in &self.rows {
            s += &line(
                (0..n)
                    .map(|i| match row.get(i) {
                        Some(c) if c.bold => format!("\\textbf{{{}}}", latex_escape(&c.text)),
                        Some(c) => latex_escape(&c.text),
                        None => String::new(),
                    })
                    .collect(),
            );
        }
        s.push_str("\\bottomrule\n\\end{tabular}\n");
        if let Some(note) = &self.note {
            write!(s, "% {}\n", note.replace('\n', " ")).unwrap();
        }
        s
    }
}

/// Text for LaTeX: `\ { } $ % _ & # ^ ~` escaped, `°` as `\ensuremath{^\circ}`, `≤` as
/// `\ensuremath{\leq}`, `±` as `\ensuremath{\pm}`, `–` as `--`.
pub fn latex_escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '\\' => s.push_str("\\textbackslash{}"),
            '{' | '}' | '$' | '%' | '_' | '&' | '#' => {
                s.push('\\');
                s.push(c);
            }
            '^' => s.push_str("\\textasciicircum{}"),
            '~' => s.push_str("\\textasciitilde{}"),
            '°' => s.push_str("\\ensuremath{^\\circ}"),
            '≤' => s.push_str("\\ensuremath{\\leq}"),
            '±' => s.push_str("\\ensuremath{\\pm}"),
            '–' => s.push_str("--"),
            c => s.push(c),
        }
    }
    s
}
