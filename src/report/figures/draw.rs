//! Shared drawing helpers: the font, the `Plot` trait, SVG and PNG output, colours, text, legends.

use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{Context, Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::register_font;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::io::write_atomic;

/// Environment variable naming a `.ttf`/`.otf` file to use instead of DejaVu Sans.
pub const FONT_ENV: &str = "LOCBENCH_FONT";
/// Where DejaVu Sans is looked for: Debian/Ubuntu (`fonts-dejavu-core`), Arch, Fedora.
pub const FONT_PATHS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
];
const FONT: &str = "sans-serif";

/// Registers the figures' font with plotters, once per process. Both backends need it:
/// plotters measures text to lay out labels even for SVG.
pub fn ensure_font() -> Result<()> {
    static LOADED: OnceLock<Result<(), String>> = OnceLock::new();
    LOADED
        .get_or_init(load_font)
        .clone()
        .map_err(|e| anyhow!(e))
}

fn load_font() -> Result<(), String> {
    let path = match std::env::var_os(FONT_ENV) {
        Some(p) => PathBuf::from(p),
        None => FONT_PATHS
            .iter()
            .map(PathBuf::from)
            .find(|p| p.is_file())
            .ok_or_else(|| {
                format!(
                    "figures need a font: {} not found (Debian: `apt-get install fonts-dejavu-core`, \
                     which scripts/setup.sh does; elsewhere set {FONT_ENV} to a .ttf file)",
                    FONT_PATHS[0]
                )
            })?,
    };
    let register = |p: &Path, style: FontStyle| -> Result<(), String> {
        let bytes = std::fs::read(p).map_err(|e| format!("reading font {}: {e}", p.display()))?;
        // plotters keeps fonts for the whole process; this is read once.
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        register_font(FONT, style, bytes)
            .map_err(|_| format!("{} is not a TrueType/OpenType font", p.display()))
    };
    register(&path, FontStyle::Normal)?;
    // Bold titles when the bold face sits beside the regular one (else plotters falls back).
    let bold = path.with_file_name(format!(
        "{}-Bold.ttf",
        path.file_stem().unwrap_or_default().to_string_lossy()
    ));
    if bold.is_file() {
        register(&bold, FontStyle::Bold)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Drawing: each figure is a plain description that draws itself on any plotters backend,
// so that the SVG and the PNG come from the same code.

pub(super) type DrawResult<DB> =
    Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

pub(super) trait Plot {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

fn drawing_error<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> anyhow::Error {
    anyhow!("drawing a figure: {e}")
}

/// The SVG document of a plot.
fn svg_of(plot: &impl Plot) -> Result<String> {
    ensure_font()?;
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, plot.size()).into_drawing_area();
        root.fill(&WHITE).map_err(drawing_error)?;
        plot.draw(&root).map_err(drawing_error)?;
        root.present().map_err(drawing_error)?;
    }
    Ok(s)
}

/// The PNG file of a plot (RGB, the SVG's size in pixels).
fn png_of(plot: &impl Plot) -> Result<Vec<u8>> {
    ensure_font()?;
    let (w, h) = plot.size();
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(drawing_error)?;
        plot.draw(&root).map_err(drawing_error)?;
        root.present().map_err(drawing_error)?;
    }
    let img = image::RgbImage::from_raw(w, h, buf).context("figure buffer size")?;
    let mut png = Cursor::new(Vec::new());
    img.write_to(&mut png, image::ImageFormat::Png)
        .context("encoding a PNG")?;
    Ok(png.into_inner())
}

pub(super) fn save(dir: &Path, stem: &str, plot: &impl Plot) -> Result<()> {
    let svg = svg_of(plot)?;
    let png = png_of(plot)?;
    write_atomic(&dir.join(format!("{stem}.svg")), svg.as_bytes())?;
    write_atomic(&dir.join(format!("{stem}.png")), &png)
}

/// Tableau's ten colours, cycled.
pub(super) const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

pub(super) fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

pub(super) const GRID: RGBColor = RGBColor(225, 225, 225);
pub(super) const JOIN: RGBColor = RGBColor(190, 190, 190);

/// A tick label with no more decimals than it needs (`15`, `2.5`, `0.25`).
pub(super) fn tick(v: &f64) -> String {
    let r = (v * 100.0).round() / 100.0;
    format!("{}", r + 0.0)
}

pub(super) fn text(size: u32) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK)
}

pub(super) fn bold(size: u32) -> TextStyle<'static> {
    (FONT, size)
        .into_font()
        .style(FontStyle::Bold)
        .color(&BLACK)
}

/// A line of text centred in `area`.
pub(super) fn centred<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    s: &str,
    style: TextStyle,
) -> DrawResult<DB> {
    let (w, h) = area.dim_in_pixel();
    area.draw_text(
        s,
        &style.pos(Pos::new(HPos::Center, VPos::Center)),
        (w as i32 / 2, h as i32 / 2),
    )
}

#[derive(Clone, Copy)]
pub(super) enum Mark {
    Line,
    Dashed,
    Block,
}

pub(super) const LEGEND_ROW: i32 = 20;

/// Legend width for these labels (13 px text is about 7.5 px a character).
pub(super) fn legend_width(labels: impl Iterator<Item = usize>) -> u32 {
    (labels.max().unwrap_or(0) as u32 * 15 / 2 + 60).max(140)
}

pub(super) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, RGBColor, Mark)],
) -> DrawResult<DB> {
    for (i, (label, c, mark)) in entries.iter().enumerate() {
        let y = 40 + i as i32 * LEGEND_ROW;
        match mark {
            Mark::Line => {
                area.draw(&PathElement::new(vec![(10, y), (38, y)], c.stroke_width(2)))?
            }
            Mark::Dashed => {
                for x in [10, 20, 30] {
                    area.draw(&PathElement::new(
                        vec![(x, y), (x + 7, y)],
                        c.stroke_width(2),
                    ))?;
                }
            }
            Mark::Block => area.draw(&Rectangle::new([(14, y - 6), (34, y + 6)], c.filled()))?,
        }
        area.draw_text(
            label,
            &text(13).pos(Pos::new(HPos::Left, VPos::Center)),
            (46, y),
        )?;
    }
    Ok(())
}

/// The range of finite values, widened to a unit when there is one value or none.
pub(super) fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !(hi > lo) {
        let m = if lo.is_finite() { lo } else { 0.0 };
        return (m - 0.5, m + 0.5);
    }
    (lo, hi)
}
