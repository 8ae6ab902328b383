//! A run's figures, each as `<file>.svg` and `<file>.png` (plotters): seed 001's Figure 5
//! (mean errors per training set) and Figure 6 (top views of estimated against ground-truth
//! positions), seed 000's Figure 1 (loss curves, linear and log10) and cumulative
//! position-error curves. Only the figures that the inputs support are drawn.
//!
//! Text is measured (SVG) and drawn (PNG) with a TrueType font read at run time: DejaVu Sans
//! from Debian's `fonts-dejavu-core` (installed by `scripts/setup.sh`), or the file named by
//! `LOCBENCH_FONT`.

use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{Context, Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::register_font;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::eval::{Family, MethodResult, QueryResult};
use crate::io::{file_part, write_atomic};
use crate::learned::{EpochRecord, LossCurve};

/// A figure written as `<file>.svg` and `<file>.png`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Figure {
    pub title: String,
    /// File stem: `fig5` gives `fig5.svg` and `fig5.png`.
    pub file: String,
    pub caption: String,
}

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

/// Share of `errors` at or below `threshold`: what a cumulative error curve shows. A failed
/// query (infinite or NaN error) is never within. NaN for no errors.
pub fn share_within(errors: &[f64], threshold: f64) -> f64 {
    if errors.is_empty() {
        return f64::NAN;
    }
    errors.iter().filter(|&&e| e <= threshold).count() as f64 / errors.len() as f64
}

/// The cumulative error curve of `errors` from 0 to `x_max` as the corners of its staircase:
/// (threshold, share within), starting at (0, 0) and ending at `x_max`. Empty for no errors.
pub fn cdf_steps(errors: &[f64], x_max: f64) -> Vec<(f64, f64)> {
    let n = errors.len() as f64;
    if errors.is_empty() {
        return Vec::new();
    }
    let mut v: Vec<f64> = errors
        .iter()
        .copied()
        .filter(|e| e.is_finite() && *e <= x_max)
        .map(|e| e.max(0.0))
        .collect();
    v.sort_by(f64::total_cmp);
    let mut pts = vec![(0.0, 0.0)];
    let mut k = 0;
    while k < v.len() {
        let j = k + v[k..].iter().take_while(|&&e| e == v[k]).count();
        pts.push((v[k], k as f64 / n));
        pts.push((v[k], j as f64 / n));
        k = j;
    }
    pts.push((x_max, v.len() as f64 / n));
    pts
}

/// The two world axes (0 = x, 1 = y, 2 = z) along which `points` spread most (max - min),
/// in increasing order: the top view of a z-up scene is (0, 1).
pub fn top_view_axes(points: &[[f64; 3]]) -> (usize, usize) {
    let spread = |a: usize| {
        let (lo, hi) = points
            .iter()
            .map(|p| p[a])
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        if hi >= lo { hi - lo } else { 0.0 }
    };
    let mut axes = [0usize, 1, 2];
    // Stable sort: on equal spreads the earlier axis wins.
    axes.sort_by(|&a, &b| spread(b).total_cmp(&spread(a)));
    let (a, b) = (axes[0].min(axes[1]), axes[0].max(axes[1]));
    (a, b)
}

/// Writes every figure the inputs support into `dir` and returns them in report order:
/// Figure 5 (learned methods), Figure 6 per sequence, loss curves, cumulative error curves
/// per sequence. `methods` pairs each result with its per-query results; `sequences` gives
/// the sequences' order (empty: as they first appear in `methods`).
pub fn write_all(
    dir: &Path,
    methods: &[(MethodResult, Vec<QueryResult>)],
    losses: &[LossCurve],
    sequences: &[String],
) -> Result<Vec<Figure>> {
    let seqs = sequence_order(methods, sequences);
    let mut figures = Vec::new();
    figures.extend(figure5(dir, methods, &seqs)?);
    figures.extend(figure6(dir, methods, &seqs)?);
    figures.extend(loss_curves(dir, losses)?);
    figures.extend(cumulative_curves(dir, methods, &seqs)?);
    Ok(figures)
}

fn sequence_order(methods: &[(MethodResult, Vec<QueryResult>)], given: &[String]) -> Vec<String> {
    let mut seqs: Vec<String> = given.to_vec();
    if seqs.is_empty() {
        for (r, _) in methods {
            push_new(&mut seqs, &r.sequence);
        }
    }
    seqs
}

fn push_new(v: &mut Vec<String>, s: &str) {
    if !v.iter().any(|x| x == s) {
        v.push(s.to_string());
    }
}

/// Seed 001's Figure 5: mean position and rotation errors of the learned networks, one bar
/// per training set, grouped by network and sequence. None without learned results.
pub fn figure5(
    dir: &Path,
    methods: &[(MethodResult, Vec<QueryResult>)],
    sequences: &[String],
) -> Result<Option<Figure>> {
    let learned: Vec<&MethodResult> = methods
        .iter()
        .map(|(r, _)| r)
        .filter(|r| r.family == Family::Learned && sequences.contains(&r.sequence))
        .collect();
    let (mut nets, mut sets) = (Vec::new(), Vec::new());
    for r in &learned {
        push_new(&mut nets, &r.method);
        push_new(&mut sets, &r.training_set);
    }
    let mut bars = Bars {
        groups: Vec::new(),
        sets: sets.clone(),
        position: Vec::new(),
        rotation: Vec::new(),
    };
    for net in &nets {
        for seq in sequences {
            let of = |set: &String| {
                learned
                    .iter()
                    .find(|r| &r.method == net && &r.sequence == seq && &r.training_set == set)
            };
            if !sets.iter().any(|s| of(s).is_some()) {
                continue;
            }
            bars.groups.push(format!("{net}, {seq}"));
            bars.position.push(
                sets.iter()
                    .map(|s| of(s).map(|r| r.all.mean_position_m))
                    .collect(),
            );
            bars.rotation.push(
                sets.iter()
                    .map(|s| of(s).map(|r| r.all.mean_rotation_deg))
                    .collect(),
            );
        }
    }
    if bars.groups.is_empty() {
        return Ok(None);
    }
    let infinite = bars
        .position
        .iter()
        .chain(&bars.rotation)
        .flatten()
        .flatten()
        .any(|v| v.is_infinite());
    let mut caption = String::from(
        "Mean position error (m, top) and mean rotation error (°, bottom) over all queries of \
         each learned network, one bar per training set, grouped by network and evaluation \
         sequence (seed 001, Figure 5).",
    );
    if infinite {
        caption +=
            " A bar marked ∞ is infinite (a query was not localized); it is drawn to the cap.";
    }
    let fig = Figure {
        title: "Figure 5: mean errors per training set".into(),
        file: "fig5".into(),
        caption,
    };
    save(dir, &fig.file, &bars)?;
    Ok(Some(fig))
}

/// The results on `sequence` that have per-query results.
fn runs_on<'a>(
    methods: &'a [(MethodResult, Vec<QueryResult>)],
    sequence: &str,
) -> Vec<&'a (MethodResult, Vec<QueryResult>)> {
    methods
        .iter()
        .filter(|(r, q)| r.sequence == sequence && !q.is_empty())
        .collect()
}

/// Seed 001's Figure 6, one file per sequence (`fig6-<sequence>`): a panel per method and
/// training set with the ground-truth positions (blue) and the estimates (red), seen along
/// the axis the ground truth spreads least in.
pub fn figure6(
    dir: &Path,
    methods: &[(MethodResult, Vec<QueryResult>)],
    sequences: &[String],
) -> Result<Vec<Figure>> {
    let mut figures = Vec::new();
    for seq in sequences {
        // The reference predictors' estimates are the mean pose and training cameras: no
        // panel of their own.
        let mut runs = runs_on(methods, seq);
        runs.retain(|(r, _)| r.family != Family::Reference);
        if runs.is_empty() {
            continue;
        }
        let gt3: Vec<[f64; 3]> = runs
            .iter()
            .flat_map(|(_, q)| q.iter().map(|q| q.ground_truth.position()))
            .collect();
        let (a, b) = top_view_axes(&gt3);
        let project = |p: [f64; 3]| [p[a], p[b]];
        let gt: Vec<[f64; 2]> = gt3.iter().map(|&p| project(p)).collect();
        let (lo, hi) = bounds(gt.iter());
        // Estimates far outside the ground truth would squash it: they are left out (and
        // counted) beyond one ground-truth extent (at least a metre) on every side.
        let reach = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1.0);
        let inside = |p: &[f64; 2]| {
            (0..2).all(|i| p[i].is_finite() && p[i] >= lo[i] - reach && p[i] <= hi[i] + reach)
        };
        let mut panels = Vec::new();
        for (r, queries) in &runs {
            let mut panel = TopPanel {
                title: format!("{} ({})", r.method, r.training_set),
                ground_truth: Vec::new(),
                estimates: Vec::new(),
            };
            let (mut missing, mut outside) = (0, 0);
            for q in queries {
                let g = project(q.ground_truth.position());
                panel.ground_truth.push(g);
                match &q.estimate {
                    None => missing += 1,
                    Some(e) => {
                        let e = project(e.position());
                        if inside(&e) {
                            panel.estimates.push((g, e));
                        } else {
                            outside += 1;
                        }
                    }
                }
            }
            let notes: Vec<String> = [(missing, "not localized"), (outside, "off view")]
                .iter()
                .filter(|(n, _)| *n > 0)
                .map(|(n, what)| format!("{n} {what}"))
                .collect();
            if !notes.is_empty() {
                panel.title += &format!(": {}", notes.join(", "));
            }
            panels.push(panel);
        }
        let (elo, ehi) = bounds(panels.iter().flat_map(|p| p.estimates.iter().map(|e| &e.1)));
        let lo = [lo[0].min(elo[0]), lo[1].min(elo[1])];
        let hi = [hi[0].max(ehi[0]), hi[1].max(ehi[1])];
        let names = ["x", "y", "z"];
        let view = TopView {
            title: format!("Figure 6, {seq}: estimates (red) and ground truth (blue)"),
            axes: (names[a], names[b]),
            range: fit_aspect(lo, hi, TopView::PLOT),
            panels,
        };
        let fig = Figure {
            title: format!("Figure 6: estimated and ground-truth positions, {seq}"),
            file: format!("fig6-{}", file_part(seq)),
            caption: format!(
                "Top view (world axes {} and {}, the two the ground truth spreads most along) \
                 of the estimated camera positions (red) against the ground truth (blue) on \
                 sequence {seq}, one panel per method and training set; grey lines join an \
                 estimate to its ground truth (seed 001, Figure 6).",
                names[a], names[b]
            ),
        };
        save(dir, &fig.file, &view)?;
        figures.push(fig);
    }
    Ok(figures)
}

/// Bounding box of the finite points, ([+inf; 2], [-inf; 2]) for none so that it joins
/// with others through min and max.
fn bounds<'a>(points: impl Iterator<Item = &'a [f64; 2]>) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in points.filter(|p| p[0].is_finite() && p[1].is_finite()) {
        for i in 0..2 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    (lo, hi)
}

/// Pads a box by 5 % on each side and widens its shorter side so that a metre is as long on
/// both axes of a plot of `plot` pixels (a top view keeps its shape).
fn fit_aspect(lo: [f64; 2], hi: [f64; 2], plot: (f64, f64)) -> [std::ops::Range<f64>; 2] {
    let mut span = [0.0; 2];
    let mut mid = [0.0; 2];
    for i in 0..2 {
        if lo[i].is_finite() && hi[i].is_finite() {
            (span[i], mid[i]) = (hi[i] - lo[i], (lo[i] + hi[i]) / 2.0);
        }
    }
    let per_px = (span[0] * 1.1 / plot.0).max(span[1] * 1.1 / plot.1);
    // A single point: a metre across the shorter side.
    let per_px = if per_px > 0.0 {
        per_px
    } else {
        1.0 / plot.0.min(plot.1)
    };
    let (w, h) = (per_px * plot.0, per_px * plot.1);
    [
        mid[0] - w / 2.0..mid[0] + w / 2.0,
        mid[1] - h / 2.0..mid[1] + h / 2.0,
    ]
}

/// Seed 000's Figure 1: training (solid) and validation (dashed) loss per epoch of every
/// learned method and training set, linear and log10. None without epochs.
pub fn loss_curves(dir: &Path, curves: &[LossCurve]) -> Result<Option<Figure>> {
    // The same training seen from several sequences is drawn once.
    let mut kept: Vec<&LossCurve> = Vec::new();
    for c in curves
        .iter()
        .filter(|c| c.epochs.iter().any(|e| e.train_loss.is_finite()))
    {
        if !kept.iter().any(|k| {
            k.method == c.method && k.training_set == c.training_set && k.epochs == c.epochs
        }) {
            kept.push(c);
        }
    }
    if kept.is_empty() {
        return Ok(None);
    }
    let lines: Vec<LossLine> = kept
        .iter()
        .map(|c| {
            let mut label = format!("{} ({})", c.method, c.training_set);
            let twin = kept.iter().any(|k| {
                !std::ptr::eq(*k, *c) && k.method == c.method && k.training_set == c.training_set
            });
            if twin && !c.sequence.is_empty() {
                label += &format!(", {}", c.sequence);
            }
            let points = |f: &dyn Fn(&EpochRecord) -> Option<f64>| -> Vec<(f64, f64)> {
                c.epochs
                    .iter()
                    .filter_map(|e| f(e).filter(|v| v.is_finite()).map(|v| (e.epoch as f64, v)))
                    .collect()
            };
            LossLine {
                label,
                train: points(&|e| Some(e.train_loss)),
                val: points(&|e| e.val_loss),
            }
        })
        .collect();
    let dropped = lines
        .iter()
        .flat_map(|l| l.train.iter().chain(&l.val))
        .any(|p| p.1 <= 0.0);
    let mut caption = String::from(
        "Training (solid) and validation (dashed) loss per epoch of each learned method and \
         training set, on a linear (left) and a log10 (right) scale (seed 000, Figure 1).",
    );
    if dropped {
        caption += " Losses at or below zero (the learned-weight loss can be negative) are \
                    left out of the log10 panel.";
    }
    let fig = Figure {
        title: "Loss curves: training and validation loss per epoch".into(),
        file: "loss".into(),
        caption,
    };
    save(dir, &fig.file, &Losses { lines })?;
    Ok(Some(fig))
}

/// Cumulative position-error curves, one file per sequence (`cdf-<sequence>`): the share of
/// all queries localized within each position threshold, one line per method and training
/// set. The x axis ends a little beyond the 95th percentile of the finite errors.
pub fn cumulative_curves(
    dir: &Path,
    methods: &[(MethodResult, Vec<QueryResult>)],
    sequences: &[String],
) -> Result<Vec<Figure>> {
    let mut figures = Vec::new();
    for seq in sequences {
        let runs = runs_on(methods, seq);
        if runs.is_empty() {
            continue;
        }
        let mut finite: Vec<f64> = runs
            .iter()
            .flat_map(|(_, q)| q.iter().map(|q| q.position_error_m))
            .filter(|e| e.is_finite())
            .collect();
        finite.sort_by(f64::total_cmp);
        let x_max = match crate::stats::percentile(&finite, 95.0) {
            Some(p) if p > 0.0 => p * 1.1,
            _ => 1.0,
        };
        let lines = runs
            .iter()
            .map(|(r, q)| {
                let errors: Vec<f64> = q.iter().map(|q| q.position_error_m).collect();
                (
                    format!("{} ({})", r.method, r.training_set),
                    cdf_steps(&errors, x_max),
                )
            })
            .collect();
        let plot = Cdf {
            title: format!("Cumulative position error, {seq}"),
            x_max,
            lines,
        };
        let fig = Figure {
            title: format!("Cumulative position error, {seq}"),
            file: format!("cdf-{}", file_part(seq)),
            caption: format!(
                "Share of all queries of sequence {seq} whose estimated position is within a \
                 threshold of the ground truth, against the threshold, one line per method \
                 and training set; queries not localized are never within."
            ),
        };
        save(dir, &fig.file, &plot)?;
        figures.push(fig);
    }
    Ok(figures)
}

/// Height bins of [`figure7`].
pub const HEIGHT_BINS: usize = 6;

/// The mean of the finite `y` of the points in each of `bins` equal bins of `x` between its
/// smallest and largest value, as (bin centre, mean, count); empty bins are left out.
pub fn binned_means(points: &[(f64, f64)], bins: usize) -> Vec<(f64, f64, usize)> {
    let finite: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let (lo, hi) = span(finite.iter().map(|p| p.0));
    if finite.is_empty() || bins == 0 {
        return Vec::new();
    }
    let width = ((hi - lo) / bins as f64).max(f64::MIN_POSITIVE);
    let mut sums = vec![(0.0, 0usize); bins];
    for (x, y) in finite {
        let b = (((x - lo) / width) as usize).min(bins - 1);
        sums[b].0 += y;
        sums[b].1 += 1;
    }
    sums.into_iter()
        .enumerate()
        .filter(|(_, (_, n))| *n > 0)
        .map(|(b, (sum, n))| (lo + (b as f64 + 0.5) * width, sum / n as f64, n))
        .collect()
}

/// Seed 002's Figure 7: a regressor's errors against the camera's height above the ground.
/// `runs`: (label, per query (camera height m, position error m, angle error deg)), one
/// line each, the mean over each of [`HEIGHT_BINS`] height bins. None when there are none.
pub fn figure7(
    dir: &Path,
    regressor: &str,
    runs: &[(String, Vec<(f64, f64, f64)>)],
) -> Result<Option<Figure>> {
    if runs.iter().all(|(_, q)| q.is_empty()) {
        return Ok(None);
    }
    let panel = |pick: fn(&(f64, f64, f64)) -> f64| -> Vec<(String, Vec<(f64, f64)>)> {
        runs.iter()
            .map(|(label, q)| {
                let pts: Vec<(f64, f64)> = q.iter().map(|p| (p.0, pick(p))).collect();
                let line = binned_means(&pts, HEIGHT_BINS)
                    .into_iter()
                    .map(|(x, y, _)| (x, y))
                    .collect();
                (label.clone(), line)
            })
            .collect()
    };
    let fig = Figure {
        title: format!("Figure 7: {regressor}'s errors against the camera's height"),
        file: "fig7".into(),
        caption: format!(
            "Mean position (m) and angle (°) errors of {regressor} on each data set's test \
             part, over {HEIGHT_BINS} equal bins of the camera's height above the ground \
             (seed 002's Figure 7 plots the error against the quadrotor's elevation)."
        ),
    };
    let plot = Binned {
        title: fig.title.clone(),
        x_desc: "camera height (m)".into(),
        panels: vec![
            ("mean position error (m)".into(), panel(|p| p.1)),
            ("mean angle error (°)".into(), panel(|p| p.2)),
        ],
    };
    save(dir, &fig.file, &plot)?;
    Ok(Some(fig))
}

// ---------------------------------------------------------------------------------------
// Drawing: each figure is a plain description that draws itself on any plotters backend,
// so that the SVG and the PNG come from the same code.

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

trait Plot {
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

fn save(dir: &Path, stem: &str, plot: &impl Plot) -> Result<()> {
    let svg = svg_of(plot)?;
    let png = png_of(plot)?;
    write_atomic(&dir.join(format!("{stem}.svg")), svg.as_bytes())?;
    write_atomic(&dir.join(format!("{stem}.png")), &png)
}

/// Tableau's ten colours, cycled.
const PALETTE: [RGBColor; 10] = [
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

fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

const GRID: RGBColor = RGBColor(225, 225, 225);
const JOIN: RGBColor = RGBColor(190, 190, 190);

/// A tick label with no more decimals than it needs (`15`, `2.5`, `0.25`).
fn tick(v: &f64) -> String {
    let r = (v * 100.0).round() / 100.0;
    format!("{}", r + 0.0)
}

fn text(size: u32) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK)
}

fn bold(size: u32) -> TextStyle<'static> {
    (FONT, size)
        .into_font()
        .style(FontStyle::Bold)
        .color(&BLACK)
}

/// A line of text centred in `area`.
fn centred<DB: DrawingBackend>(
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
enum Mark {
    Line,
    Dashed,
    Block,
}

const LEGEND_ROW: i32 = 20;

/// Legend width for these labels (13 px text is about 7.5 px a character).
fn legend_width(labels: impl Iterator<Item = usize>) -> u32 {
    (labels.max().unwrap_or(0) as u32 * 15 / 2 + 60).max(140)
}

fn draw_legend<DB: DrawingBackend>(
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

/// Figure 5's two panels of grouped bars.
struct Bars {
    groups: Vec<String>,
    sets: Vec<String>,
    /// [group][training set]; None where that combination has no result.
    position: Vec<Vec<Option<f64>>>,
    rotation: Vec<Vec<Option<f64>>>,
}

impl Bars {
    fn group_px(&self) -> u32 {
        let label = self
            .groups
            .iter()
            .map(|g| g.chars().count())
            .max()
            .unwrap_or(0) as u32;
        (24 * self.sets.len() as u32 + 24).max(label * 7 + 16)
    }

    fn legend_px(&self) -> u32 {
        legend_width(self.sets.iter().map(|s| s.chars().count()))
    }

    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        title: &str,
        unit: &str,
        values: &[Vec<Option<f64>>],
    ) -> DrawResult<DB> {
        let (head, body) = area.split_vertically(26);
        centred(&head, title, text(14))?;
        let all = values.iter().flatten().flatten();
        let top = all
            .clone()
            .filter(|v| v.is_finite())
            .fold(0.0f64, |m, &v| m.max(v));
        let top = if top > 0.0 { top } else { 1.0 };
        let infinite = all.clone().any(|v| v.is_infinite());
        // Infinite bars end at a cap above the largest finite one.
        let cap = top * 1.1;
        let y_max = if infinite { top * 1.25 } else { top * 1.1 };
        let n = self.groups.len();
        let mut chart = ChartBuilder::on(&body)
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..n as f64, 0.0..y_max)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .bold_line_style(GRID)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .light_line_style(WHITE)
            .y_desc(unit)
            .label_style(text(12))
            .axis_desc_style(text(13))
            .draw()?;
        // Group names under their centres (plotters' labels go where its ticks fall).
        let base = body.get_base_pixel();
        for (g, name) in self.groups.iter().enumerate() {
            let (x, y) = chart.backend_coord(&(g as f64 + 0.5, 0.0));
            body.draw_text(
                name,
                &text(12).pos(Pos::new(HPos::Center, VPos::Top)),
                (x - base.0, y - base.1 + 8),
            )?;
        }
        let k = self.sets.len().max(1) as f64;
        let width = 0.8 / k;
        for (g, row) in values.iter().enumerate() {
            for (s, v) in row.iter().enumerate() {
                let Some(v) = v.filter(|v| !v.is_nan()) else {
                    continue;
                };
                let x0 = g as f64 + 0.1 + s as f64 * width;
                let x1 = x0 + width * 0.9;
                let c = color(s);
                if v.is_finite() {
                    chart.draw_series([Rectangle::new([(x0, 0.0), (x1, v)], c.filled())])?;
                } else {
                    chart.draw_series([
                        Rectangle::new([(x0, 0.0), (x1, cap)], c.mix(0.3).filled()),
                        Rectangle::new([(x0, 0.0), (x1, cap)], c.stroke_width(1)),
                    ])?;
                    chart.draw_series([Text::new(
                        "∞",
                        ((x0 + x1) / 2.0, cap),
                        text(13).pos(Pos::new(HPos::Center, VPos::Bottom)),
                    )])?;
                }
            }
        }
        Ok(())
    }
}

impl Plot for Bars {
    fn size(&self) -> (u32, u32) {
        (
            80 + self.groups.len() as u32 * self.group_px() + self.legend_px(),
            36 + 2 * 300,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (head, rest) = root.split_vertically(36);
        centred(&head, "Figure 5: mean errors per training set", bold(16))?;
        let (w, _) = rest.dim_in_pixel();
        let (plots, legend) = rest.split_horizontally(w - self.legend_px());
        let (top, bottom) = plots.split_vertically(300);
        self.panel(&top, "Mean position error", "m", &self.position)?;
        self.panel(&bottom, "Mean rotation error", "degrees", &self.rotation)?;
        let entries: Vec<(String, RGBColor, Mark)> = self
            .sets
            .iter()
            .enumerate()
            .map(|(i, s)| (s.clone(), color(i), Mark::Block))
            .collect();
        draw_legend(&legend, &entries)
    }
}

/// One panel of Figure 6.
struct TopPanel {
    title: String,
    ground_truth: Vec<[f64; 2]>,
    /// (ground truth, estimate) of each drawn estimate.
    estimates: Vec<([f64; 2], [f64; 2])>,
}

/// Figure 6 for one sequence: a grid of panels sharing one view.
struct TopView {
    title: String,
    axes: (&'static str, &'static str),
    range: [std::ops::Range<f64>; 2],
    panels: Vec<TopPanel>,
}

impl TopView {
    const PANEL: (u32, u32) = (380, 360);
    const HEAD: u32 = 24;
    const MARGIN: u32 = 8;
    const X_LABELS: u32 = 40;
    const Y_LABELS: u32 = 56;
    /// The plotting area of a panel in pixels, which the view's aspect is fitted to.
    const PLOT: (f64, f64) = (
        (Self::PANEL.0 - 2 * Self::MARGIN - Self::Y_LABELS) as f64,
        (Self::PANEL.1 - Self::HEAD - 2 * Self::MARGIN - Self::X_LABELS) as f64,
    );

    fn grid(&self) -> (u32, u32) {
        let n = self.panels.len().max(1) as u32;
        let cols = (1..=n).find(|c| c * c >= n).unwrap_or(1);
        (n.div_ceil(cols), cols)
    }
}

impl Plot for TopView {
    fn size(&self) -> (u32, u32) {
        let (rows, cols) = self.grid();
        (cols * Self::PANEL.0, 36 + rows * Self::PANEL.1)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (head, rest) = root.split_vertically(36);
        centred(&head, &self.title, bold(16))?;
        let (rows, cols) = self.grid();
        let cells = rest.split_evenly((rows as usize, cols as usize));
        for (panel, cell) in self.panels.iter().zip(&cells) {
            let (head, body) = cell.split_vertically(Self::HEAD);
            centred(&head, &panel.title, text(13))?;
            let mut chart = ChartBuilder::on(&body)
                .margin(Self::MARGIN)
                .x_label_area_size(Self::X_LABELS)
                .y_label_area_size(Self::Y_LABELS)
                .build_cartesian_2d(self.range[0].clone(), self.range[1].clone())?;
            chart
                .configure_mesh()
                .bold_line_style(GRID)
                .x_label_formatter(&tick)
                .y_label_formatter(&tick)
                .light_line_style(WHITE)
                .x_labels(6)
                .y_labels(6)
                .x_desc(format!("{} (m)", self.axes.0))
                .y_desc(format!("{} (m)", self.axes.1))
                .label_style(text(11))
                .axis_desc_style(text(12))
                .draw()?;
            let pt = |p: &[f64; 2]| (p[0], p[1]);
            chart.draw_series(
                panel
                    .estimates
                    .iter()
                    .map(|(g, e)| PathElement::new(vec![pt(g), pt(e)], JOIN.stroke_width(1))),
            )?;
            chart.draw_series(
                panel
                    .ground_truth
                    .iter()
                    .map(|g| Circle::new(pt(g), 3, BLUE.filled())),
            )?;
            chart.draw_series(
                panel
                    .estimates
                    .iter()
                    .map(|(_, e)| Circle::new(pt(e), 3, RED.filled())),
            )?;
        }
        Ok(())
    }
}

/// One method's loss curves, (epoch, loss) points.
struct LossLine {
    label: String,
    train: Vec<(f64, f64)>,
    val: Vec<(f64, f64)>,
}

struct Losses {
    lines: Vec<LossLine>,
}

impl Losses {
    const PANEL: (u32, u32) = (520, 420);

    fn legend_px(&self) -> u32 {
        legend_width(
            self.lines
                .iter()
                .map(|l| l.label.chars().count())
                .chain(["validation (dashed)".len()]),
        )
    }

    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        title: &str,
        log10: bool,
    ) -> DrawResult<DB> {
        let (head, body) = area.split_vertically(26);
        centred(&head, title, text(14))?;
        let map = |pts: &[(f64, f64)]| -> Vec<(f64, f64)> {
            match log10 {
                false => pts.to_vec(),
                true => pts
                    .iter()
                    .filter(|p| p.1 > 0.0)
                    .map(|p| (p.0, p.1.log10()))
                    .collect(),
            }
        };
        let lines: Vec<(Vec<(f64, f64)>, Vec<(f64, f64)>)> = self
            .lines
            .iter()
            .map(|l| (map(&l.train), map(&l.val)))
            .collect();
        let all = lines.iter().flat_map(|(t, v)| t.iter().chain(v));
        let (x_lo, x_hi) = span(all.clone().map(|p| p.0));
        let (mut y_lo, y_hi) = span(all.map(|p| p.1));
        let pad = (y_hi - y_lo) * 0.05;
        if !log10 {
            y_lo = y_lo.min(0.0);
        }
        let mut chart = ChartBuilder::on(&body)
            .margin(8)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(x_lo..x_hi, y_lo - pad..y_hi + pad)?;
        chart
            .configure_mesh()
            .bold_line_style(GRID)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .light_line_style(WHITE)
            .x_desc("epoch")
            .y_desc(if log10 { "log10(loss)" } else { "loss" })
            .label_style(text(12))
            .axis_desc_style(text(13))
            .draw()?;
        for (i, (train, val)) in lines.into_iter().enumerate() {
            let c = color(i);
            chart.draw_series(LineSeries::new(train, c.stroke_width(2)))?;
            chart.draw_series(DashedLineSeries::new(val, 6, 4, c.stroke_width(2)))?;
        }
        Ok(())
    }
}

/// The range of finite values, widened to a unit when there is one value or none.
fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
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

impl Plot for Losses {
    fn size(&self) -> (u32, u32) {
        (2 * Self::PANEL.0 + self.legend_px(), 36 + Self::PANEL.1)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (head, rest) = root.split_vertically(36);
        centred(&head, "Training and validation loss", bold(16))?;
        let (left, rest) = rest.split_horizontally(Self::PANEL.0);
        let (right, legend) = rest.split_horizontally(Self::PANEL.0);
        self.panel(&left, "linear", false)?;
        self.panel(&right, "log10", true)?;
        let mut entries: Vec<(String, RGBColor, Mark)> = vec![
            ("training (solid)".into(), BLACK, Mark::Line),
            ("validation (dashed)".into(), BLACK, Mark::Dashed),
        ];
        for (i, l) in self.lines.iter().enumerate() {
            entries.push((l.label.clone(), color(i), Mark::Line));
        }
        draw_legend(&legend, &entries)
    }
}

/// One sequence's cumulative error curves.
struct Cdf {
    title: String,
    x_max: f64,
    /// (label, staircase of (threshold m, share 0-1)).
    lines: Vec<(String, Vec<(f64, f64)>)>,
}

impl Cdf {
    const PLOT: (u32, u32) = (720, 460);

    fn legend_px(&self) -> u32 {
        legend_width(self.lines.iter().map(|l| l.0.chars().count()))
    }
}

impl Plot for Cdf {
    fn size(&self) -> (u32, u32) {
        let rows = 40 + self.lines.len() as u32 * LEGEND_ROW as u32;
        (Self::PLOT.0 + self.legend_px(), 36 + Self::PLOT.1.max(rows))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (head, rest) = root.split_vertically(36);
        centred(&head, &self.title, bold(16))?;
        let (plot, legend) = rest.split_horizontally(Self::PLOT.0);
        let mut chart = ChartBuilder::on(&plot)
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..self.x_max, 0.0..100.0)?;
        chart
            .configure_mesh()
            .bold_line_style(GRID)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .light_line_style(WHITE)
            .x_desc("position threshold (m)")
            .y_desc("queries within (%)")
            .label_style(text(12))
            .axis_desc_style(text(13))
            .draw()?;
        let mut entries = Vec::new();
        for (i, (label, steps)) in self.lines.iter().enumerate() {
            let c = color(i);
            let pts = steps.iter().map(|&(x, y)| (x, y * 100.0));
            // Past ten lines the colours repeat: dash the repeats.
            if i < PALETTE.len() {
                chart.draw_series(LineSeries::new(pts, c.stroke_width(2)))?;
                entries.push((label.clone(), c, Mark::Line));
            } else {
                chart.draw_series(DashedLineSeries::new(pts, 6, 4, c.stroke_width(2)))?;
                entries.push((label.clone(), c, Mark::Dashed));
            }
        }
        draw_legend(&legend, &entries)
    }
}

/// Lines of binned means, one panel per quantity, panels stacked, one legend.
struct Binned {
    title: String,
    x_desc: String,
    /// (y axis description, lines of (label, points)).
    panels: Vec<(String, Vec<(String, Vec<(f64, f64)>)>)>,
}

impl Binned {
    const PANEL: (u32, u32) = (640, 300);

    fn labels(&self) -> Vec<&String> {
        self.panels
            .first()
            .map(|(_, lines)| lines.iter().map(|l| &l.0).collect())
            .unwrap_or_default()
    }
}

impl Plot for Binned {
    fn size(&self) -> (u32, u32) {
        let legend = legend_width(self.labels().iter().map(|l| l.chars().count()));
        (
            Self::PANEL.0 + legend,
            36 + Self::PANEL.1 * self.panels.len() as u32,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (head, rest) = root.split_vertically(36);
        centred(&head, &self.title, bold(16))?;
        let (plots, legend) = rest.split_horizontally(Self::PANEL.0);
        let points = || {
            self.panels
                .iter()
                .flat_map(|(_, lines)| lines.iter().flat_map(|l| l.1.iter()))
        };
        let (x_lo, x_hi) = span(points().map(|p| p.0));
        let pad = ((x_hi - x_lo) * 0.05).max(0.05);
        for (i, area) in plots
            .split_evenly((self.panels.len().max(1), 1))
            .iter()
            .enumerate()
        {
            let Some((y_desc, lines)) = self.panels.get(i) else {
                continue;
            };
            let top = lines
                .iter()
                .flat_map(|l| l.1.iter().map(|p| p.1))
                .fold(0.0f64, f64::max);
            let mut chart = ChartBuilder::on(area)
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(64)
                .build_cartesian_2d(x_lo - pad..x_hi + pad, 0.0..(top * 1.1).max(1e-6))?;
            chart
                .configure_mesh()
                .bold_line_style(GRID)
                .x_label_formatter(&tick)
                .y_label_formatter(&tick)
                .light_line_style(WHITE)
                .x_desc(self.x_desc.as_str())
                .y_desc(y_desc.as_str())
                .label_style(text(12))
                .axis_desc_style(text(13))
                .draw()?;
            for (k, (_, pts)) in lines.iter().enumerate() {
                let c = color(k);
                chart.draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?;
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))?;
            }
        }
        let entries: Vec<(String, RGBColor, Mark)> = self
            .labels()
            .into_iter()
            .enumerate()
            .map(|(k, l)| (l.clone(), color(k), Mark::Line))
            .collect();
        draw_legend(&legend, &entries)
    }
}
