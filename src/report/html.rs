//! `report.html`: the report's tables and figures in one self-contained file (inline CSS,
//! figures inlined as SVG markup or, when that is large, as a PNG data URI; no link to
//! anything), readable offline and attachable.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::io::write_atomic;
use crate::report::document::Report;
use crate::report::figures::Figure;
use crate::report::table::Table;

const STYLE: &str = "\
body { font-family: system-ui, -apple-system, 'Segoe UI', 'DejaVu Sans', sans-serif; \
margin: 2em auto; max-width: 1280px; padding: 0 1em; color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; } h2 { font-size: 1.25em; margin-top: 2em; } h3 { font-size: 1.05em; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.9em; }
th, td { padding: 0.25em 0.7em; border-bottom: 1px solid #ddd; }
thead th { border-bottom: 2px solid #444; text-align: left; }
td.r, th.r { text-align: right; font-variant-numeric: tabular-nums; }
tbody tr:nth-child(even) { background: #f6f6f6; }
.note, .files { color: #555; font-size: 0.85em; }
code { background: #f0f0f0; padding: 0 0.2em; border-radius: 3px; }
figure { margin: 1em 0 2em; }
figure svg, figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { font-size: 0.9em; color: #444; max-width: 60em; }
";

/// `&`, `<`, `>`, `"` and `'` as character references.
pub fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&#39;"),
            c => s.push(c),
        }
    }
    s
}

/// Escaped text with the two Markdown spans the report's prose uses: `code` and **bold**.
fn inline(text: &str) -> String {
    let mut s = String::new();
    for (i, part) in text.split('`').enumerate() {
        // Odd parts sat between backticks (an unpaired last one stays as it was written).
        let closed = i % 2 == 1 && i < text.matches('`').count();
        if closed {
            write!(s, "<code>{}</code>", escape(part)).unwrap();
            continue;
        }
        if i % 2 == 1 {
            s.push('`');
        }
        for (j, bit) in part.split("**").enumerate() {
            let open = j % 2 == 1 && j < part.matches("**").count();
            match (j % 2 == 1, open) {
                (true, true) => write!(s, "<strong>{}</strong>", escape(bit)).unwrap(),
                (true, false) => write!(s, "**{}", escape(bit)).unwrap(),
                _ => s.push_str(&escape(bit)),
            }
        }
    }
    s
}

/// A table as HTML: the first column and those in `left` left-aligned, the others right;
/// bold cells in `<strong>`.
pub fn table_html(table: &Table) -> String {
    let n = table
        .rows
        .iter()
        .map(|r| r.len())
        .chain([table.header.len()])
        .max()
        .unwrap_or(0);
    let class = |i: usize| match i == 0 || table.left.contains(&i) {
        true => "",
        false => " class=\"r\"",
    };
    let mut s = String::from("<table>\n<thead><tr>");
    for i in 0..n {
        let h = table.header.get(i).map_or("", |h| h.as_str());
        write!(s, "<th{}>{}</th>", class(i), escape(h)).unwrap();
    }
    s.push_str("</tr></thead>\n<tbody>\n");
    for row in &table.rows {
        s.push_str("<tr>");
        for i in 0..n {
            match row.get(i) {
                Some(c) if c.bold && !c.text.is_empty() => write!(
                    s,
                    "<td{}><strong>{}</strong></td>",
                    class(i),
                    escape(&c.text)
                )
                .unwrap(),
                Some(c) => write!(s, "<td{}>{}</td>", class(i), escape(&c.text)).unwrap(),
                None => write!(s, "<td{}></td>", class(i)).unwrap(),
            }
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</tbody>\n</table>\n");
    if let Some(note) = &table.note {
        writeln!(s, "<p class=\"note\">{}</p>", inline(note)).unwrap();
    }
    s
}

/// An SVG file's markup for inlining: without an XML declaration or doctype, and without
/// the `xmlns` attribute, which HTML does not need and which would be the page's only URL.
fn inline_svg(svg: &str) -> String {
    let mut s = svg.trim_start();
    while s.starts_with("<?") || s.starts_with("<!") {
        s = s[s.find('>').map_or(s.len(), |i| i + 1)..].trim_start();
    }
    s.replacen(" xmlns=\"http://www.w3.org/2000/svg\"", "", 1)
        .replace(" xmlns:xlink=\"http://www.w3.org/1999/xlink\"", "")
}

/// SVG files larger than this are inlined as their PNG instead when that is smaller (a top
/// view of many queries is mostly markers, which a bitmap holds in less).
pub const SVG_INLINE_LIMIT: usize = 512 * 1024;

/// A figure's markup: its SVG inline, or a PNG data URI when the SVG is large and the PNG
/// smaller.
fn figure_markup(dir: &Path, fig: &Figure) -> Result<String> {
    let path = dir.join(format!("{}.svg", fig.file));
    let svg = std::fs::read_to_string(&path)
        .with_context(|| format!("reading figure {} for report.html", path.display()))?;
    if svg.len() > SVG_INLINE_LIMIT {
        let png_path = dir.join(format!("{}.png", fig.file));
        if let Ok(png) = std::fs::read(&png_path) {
            if png.len() * 4 / 3 < svg.len() {
                return Ok(format!(
                    "<img alt=\"{}\" src=\"data:image/png;base64,{}\">\n",
                    escape(&fig.title),
                    base64(&png)
                ));
            }
        }
    }
    Ok(inline_svg(&svg))
}

/// Standard base64 (RFC 4648, with padding).
pub fn base64(bytes: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for i in 0..4 {
            if i <= chunk.len() {
                s.push(ABC[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// The whole page; each figure's SVG is read from `dir` (written there by
/// [`crate::report::figures::write_all`]).
pub fn to_html(dir: &Path, report: &Report, figures: &[Figure]) -> Result<String> {
    let mut s =
        String::from("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    writeln!(s, "<title>{}</title>", escape(&report.title)).unwrap();
    writeln!(s, "<style>\n{STYLE}</style>\n</head>\n<body>").unwrap();
    writeln!(s, "<h1>{}</h1>", escape(&report.title)).unwrap();
    for p in &report.preamble {
        writeln!(s, "<p>{}</p>", inline(p)).unwrap();
    }
    for sec in &report.sections {
        writeln!(s, "<h2>{}</h2>", escape(&sec.title)).unwrap();
        s += &table_html(&sec.table);
        writeln!(
            s,
            "<p class=\"files\">Also <code>{0}.csv</code>, <code>{0}.tex</code>.</p>",
            escape(&sec.file)
        )
        .unwrap();
    }
    if !figures.is_empty() {
        s.push_str("<h2>Figures</h2>\n");
    }
    for fig in figures {
        let body = figure_markup(dir, fig)?;
        writeln!(
            s,
            "<figure>\n<h3>{title}</h3>\n{svg}<figcaption>{caption} (also <code>{file}.svg</code>, \
             <code>{file}.png</code>)</figcaption>\n</figure>",
            title = escape(&fig.title),
            svg = body,
            caption = inline(&fig.caption),
            file = escape(&fig.file),
        )
        .unwrap();
    }
    s.push_str("</body>\n</html>\n");
    Ok(s)
}

/// Writes `report.html` into `dir` (through a temporary file and a rename) and returns its
/// path. The figures' SVG files must already be in `dir`.
pub fn write(dir: &Path, report: &Report, figures: &[Figure]) -> Result<PathBuf> {
    let html = to_html(dir, report, figures)?;
    let path = dir.join("report.html");
    write_atomic(&path, html.as_bytes())?;
    Ok(path)
}
