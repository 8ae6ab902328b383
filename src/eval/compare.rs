//! Regression tracking: two `results.json` side by side, per method, training set and
//! sequence, with the change of the tracked metrics (median position and rotation error over
//! all queries, share within (0.5 m, 5°)), its interval, the test that decided, and a
//! verdict: pass, regressed, or not comparable.
//!
//! A metric regresses when its change is both *significant* (larger than the noise, by the
//! tests of [`super::significance`], Holm-corrected over every test of the comparison at the
//! `confidence` asked for) and *larger than its tolerance* (a change too small to matter is
//! not a regression however certain). Which test decides depends on the row:
//! - rows whose per-query errors are in both files and evaluate the same queries (the
//!   classical methods; learned rows without repeats) are paired query by query: Wilcoxon's
//!   signed-rank test on position and rotation errors, McNemar's test on the tracked share;
//! - learned rows with repeats (`repeats` >= 2 on at least one side) are compared through
//!   their repeats with Student's t-test: between processors, as between seeds, a network
//!   lands in another minimum, and only the spread of the repeats says how far that goes;
//! - learned rows with one network on each side have no measured noise: they are shown but
//!   not tested, unless they are equal;
//! - rows of an older results file without per-query errors fall back to the tolerance
//!   alone.
//! Rows whose figures are bit-identical on both sides need no test.

use std::fmt::Write;

use serde::{Deserialize, Serialize};

pub use super::TRACKED_WITHIN;
use super::results::Results;
use super::significance::{
    TwoSample, holm, mcnemar_fewer, paired_bootstrap_interval, pooled_t_greater,
    signed_rank_greater,
};
use super::{Family, MatchingCounts, MethodResult, RepeatFigures};
use crate::stats::median;

/// How large a change must be to count as a regression, and at what confidence. A median
/// error regresses only when `new > base + max(relative * base, floor)`; the tracked share
/// only when it drops by more than `fraction_pp` percentage points; and either only when the
/// change is significant at `confidence` (family-wise, over all tests of a comparison). A
/// suite may set these in an optional `[compare]` table; `bench compare` flags override them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Tolerances {
    /// Relative tolerance on the median errors (0.05 = 5%).
    pub relative: f64,
    /// Absolute floor on the median position error, metres.
    pub position_m: f64,
    /// Absolute floor on the median rotation error, degrees.
    pub rotation_deg: f64,
    /// Absolute tolerance on the within-(0.5 m, 5°) share, percentage points.
    pub fraction_pp: f64,
    /// The chance that a comparison of two runs with no real change passes (family-wise:
    /// over all its tests together).
    pub confidence: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            relative: 0.05,
            position_m: 0.01,
            rotation_deg: 0.1,
            fraction_pp: 1.0,
            confidence: 0.95,
        }
    }
}

impl Tolerances {
    /// These tolerances with those of `[relative, position_m, rotation_deg, fraction_pp]` and
    /// the confidence that are given replaced (the command line's overrides).
    pub fn overridden(self, flags: [Option<f64>; 4], confidence: Option<f64>) -> Self {
        let [relative, position_m, rotation_deg, fraction_pp] = flags;
        Tolerances {
            relative: relative.unwrap_or(self.relative),
            position_m: position_m.unwrap_or(self.position_m),
            rotation_deg: rotation_deg.unwrap_or(self.rotation_deg),
            fraction_pp: fraction_pp.unwrap_or(self.fraction_pp),
            confidence: confidence.unwrap_or(self.confidence),
        }
    }

    /// Refuses values that cannot be meant, naming the field.
    pub fn check(&self) -> anyhow::Result<()> {
        anyhow::ensure!(
            self.confidence > 0.0 && self.confidence < 1.0,
            "compare.confidence must be in (0, 1), got {}",
            self.confidence
        );
        for (name, v) in [
            ("relative", self.relative),
            ("position_m", self.position_m),
            ("rotation_deg", self.rotation_deg),
            ("fraction_pp", self.fraction_pp),
        ] {
            anyhow::ensure!(
                v >= 0.0 && v.is_finite(),
                "compare.{name} must be a finite number >= 0, got {v}"
            );
        }
        Ok(())
    }
}

/// The outcome of a comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Every tracked metric is equal, better, or worse by no more than its tolerance.
    Pass,
    /// At least one tracked metric is worse than its tolerance.
    Regressed,
    /// The runs cannot be compared (another suite hash, or a method, training set or
    /// sequence on one side only): never a pass.
    NotComparable,
}

impl Verdict {
    /// The exit status of `bench compare`: 0 pass, 2 regressed, 3 not comparable (1 is
    /// left to errors such as an unreadable file).
    pub fn exit_code(self) -> i32 {
        match self {
            Verdict::Pass => 0,
            Verdict::Regressed => 2,
            Verdict::NotComparable => 3,
        }
    }
}

/// Whether `new` is worse than `base` beyond the tolerance, for an error (lower is better).
/// Infinite medians (half the queries or more failed) compare as equal to each other.
pub fn error_regressed(base: f64, new: f64, relative: f64, floor: f64) -> bool {
    if base.is_nan() || new.is_nan() {
        return base.is_nan() != new.is_nan();
    }
    if new <= base {
        return false;
    }
    if base.is_infinite() {
        return false;
    }
    new > base + (relative * base).max(floor)
}

/// Whether a share (higher is better) dropped by more than `pp` percentage points.
pub fn fraction_regressed(base: f64, new: f64, pp: f64) -> bool {
    if base.is_nan() || new.is_nan() {
        return base.is_nan() != new.is_nan();
    }
    new < base - pp / 100.0 - 1e-12
}

/// The comparison report (printable) and its verdict.
pub struct Comparison {
    pub verdict: Verdict,
    pub text: String,
}

fn show(v: f64, unit: &str) -> String {
    let digits = if unit == "%" { 1 } else { 3 };
    match v {
        v if v.is_nan() => "–".into(),
        v if v.is_infinite() => "inf".into(),
        v => format!("{v:.digits$}{unit}"),
    }
}

fn delta(base: f64, new: f64, unit: &str) -> String {
    let digits = if unit == " pp" { 1 } else { 3 };
    let d = new - base;
    if base.is_infinite() && new.is_infinite() {
        return "0".into();
    }
    match d {
        d if d.is_nan() => "–".into(),
        d if d.is_infinite() => {
            if d > 0.0 {
                "+inf".into()
            } else {
                "-inf".into()
            }
        }
        d => format!("{d:+.digits$}{unit}"),
    }
}

/// One tracked metric of a row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Metric {
    Position,
    Rotation,
    Within,
}

impl Metric {
    const ALL: [Metric; 3] = [Metric::Position, Metric::Rotation, Metric::Within];

    fn name(self) -> &'static str {
        match self {
            Metric::Position => "position",
            Metric::Rotation => "rotation",
            Metric::Within => "within",
        }
    }
}

/// How a row is decided.
#[derive(Debug, Clone, PartialEq)]
enum Decision {
    /// Bit-identical figures: nothing to test.
    Identical,
    /// Per-query pairs (Wilcoxon, McNemar) over this many queries.
    Paired(usize),
    /// Student's t over this many repeats on each side.
    Repeats(usize, usize),
    /// One learned network each side and a difference: the noise is unknown.
    NoSpread,
    /// An older file without per-query errors: the tolerance alone.
    ToleranceOnly,
}

impl Decision {
    fn label(&self) -> String {
        match self {
            Decision::Identical => "identical".into(),
            Decision::Paired(n) => format!("paired over {n} queries (Wilcoxon, McNemar)"),
            Decision::Repeats(b, n) => format!("t-test over {b} + {n} repeats"),
            Decision::NoSpread => {
                "not tested: one network each side, noise unknown (set repeats)".into()
            }
            Decision::ToleranceOnly => "tolerance only (no per-query errors in a file)".into(),
        }
    }
}

/// A metric's figures on both sides and what its test found.
#[derive(Debug, Clone)]
struct Cell {
    base: f64,
    new: f64,
    interval: Option<(f64, f64)>,
    /// One-sided p of "worse"; None when not tested.
    p: Option<f64>,
    /// Whether the change is larger than the tolerance (in the worse direction).
    beyond_tolerance: bool,
}

/// The repeats of a learned row: its `repeats`, or its own figures as one.
fn repeat_figures(r: &MethodResult) -> Vec<RepeatFigures> {
    match r.repeats.is_empty() {
        true => vec![RepeatFigures::of(0, r)],
        false => r.repeats.clone(),
    }
}

fn metric_of(f: &RepeatFigures, m: Metric) -> f64 {
    match m {
        Metric::Position => f.median_position_m,
        Metric::Rotation => f.median_rotation_deg,
        Metric::Within => f.within,
    }
}

fn beyond(m: Metric, base: f64, new: f64, tol: &Tolerances) -> bool {
    match m {
        Metric::Position => error_regressed(base, new, tol.relative, tol.position_m),
        Metric::Rotation => error_regressed(base, new, tol.relative, tol.rotation_deg),
        Metric::Within => fraction_regressed(base, new, tol.fraction_pp),
    }
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}

/// Decides how a row is tested and fills its three cells (p-values not yet corrected).
fn test_row(b: &MethodResult, n: &MethodResult, tol: &Tolerances) -> (Decision, Vec<Cell>) {
    let c = tol.confidence;
    let learned = b.family == Family::Learned || n.family == Family::Learned;
    let (fb, fnew) = (repeat_figures(b), repeat_figures(n));
    let with_repeats = learned && (fb.len() > 1 || fnew.len() > 1);
    if with_repeats {
        let values =
            |f: &[RepeatFigures], m| f.iter().map(|r| metric_of(r, m)).collect::<Vec<f64>>();
        let identical = Metric::ALL
            .iter()
            .all(|&m| same_bits(&values(&fb, m), &values(&fnew, m)));
        let cells = Metric::ALL
            .iter()
            .map(|&m| {
                let (vb, vn) = (values(&fb, m), values(&fnew, m));
                let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
                let (base, new) = (mean(&vb), mean(&vn));
                // For the share, worse is lower: test base > new.
                let t: Option<TwoSample> = match m {
                    Metric::Within => pooled_t_greater(&vn, &vb, c).map(|t| TwoSample {
                        change: -t.change,
                        interval: (-t.interval.1, -t.interval.0),
                        p_greater: t.p_greater,
                    }),
                    _ => pooled_t_greater(&vb, &vn, c),
                };
                Cell {
                    base,
                    new,
                    interval: t.map(|t| t.interval),
                    p: if identical {
                        None
                    } else {
                        t.map(|t| t.p_greater)
                    },
                    beyond_tolerance: beyond(m, base, new, tol),
                }
            })
            .collect();
        let decision = match identical {
            true => Decision::Identical,
            false => Decision::Repeats(fb.len(), fnew.len()),
        };
        return (decision, cells);
    }
    let headline = |r: &MethodResult, m: Metric| match m {
        Metric::Position => r.all.median_position_m,
        Metric::Rotation => r.all.median_rotation_deg,
        Metric::Within => r
            .within(TRACKED_WITHIN.0, TRACKED_WITHIN.1)
            .unwrap_or(f64::NAN),
    };
    let plain = |p: Option<f64>, interval: Option<(f64, f64)>, m: Metric| Cell {
        base: headline(b, m),
        new: headline(n, m),
        interval,
        p,
        beyond_tolerance: beyond(m, headline(b, m), headline(n, m), tol),
    };
    let paired = match (&b.errors, &n.errors) {
        (Some(eb), Some(en))
            if eb.queries_hash == en.queries_hash && eb.position_m.len() == en.position_m.len() =>
        {
            Some((eb, en))
        }
        _ => None,
    };
    let Some((eb, en)) = paired else {
        let identical = Metric::ALL
            .iter()
            .all(|&m| same_bits(&[headline(b, m)], &[headline(n, m)]));
        let cells = Metric::ALL.iter().map(|&m| plain(None, None, m)).collect();
        let decision = match (identical, learned) {
            (true, _) => Decision::Identical,
            (false, true) => Decision::NoSpread,
            (false, false) => Decision::ToleranceOnly,
        };
        return (decision, cells);
    };
    if same_bits(&eb.position_m, &en.position_m) && same_bits(&eb.rotation_deg, &en.rotation_deg) {
        return (
            Decision::Identical,
            Metric::ALL.iter().map(|&m| plain(None, None, m)).collect(),
        );
    }
    if learned {
        // One network per side: the queries are paired, but the seed's noise is not in them.
        return (
            Decision::NoSpread,
            Metric::ALL.iter().map(|&m| plain(None, None, m)).collect(),
        );
    }
    let med = |v: &[f64]| median(v).unwrap_or(f64::NAN);
    let share = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let (wb, wn) = (eb.within(TRACKED_WITHIN), en.within(TRACKED_WITHIN));
    let as_f64 = |w: &[bool]| {
        w.iter()
            .map(|&x| f64::from(u8::from(x)))
            .collect::<Vec<f64>>()
    };
    let cells = Metric::ALL
        .iter()
        .map(|&m| match m {
            // A metric no query changed in gives no test (and does not dilute the others).
            Metric::Position => plain(
                signed_rank_greater(&eb.position_m, &en.position_m),
                Some(paired_bootstrap_interval(
                    &eb.position_m,
                    &en.position_m,
                    med,
                    c,
                )),
                m,
            ),
            Metric::Rotation => plain(
                signed_rank_greater(&eb.rotation_deg, &en.rotation_deg),
                Some(paired_bootstrap_interval(
                    &eb.rotation_deg,
                    &en.rotation_deg,
                    med,
                    c,
                )),
                m,
            ),
            Metric::Within => plain(
                mcnemar_fewer(&wb, &wn),
                Some(paired_bootstrap_interval(
                    &as_f64(&wb),
                    &as_f64(&wn),
                    share,
                    c,
                )),
                m,
            ),
        })
        .collect();
    (Decision::Paired(eb.position_m.len()), cells)
}

fn show_cell(c: &Cell, unit: &str, scale: f64, significant: bool) -> String {
    let (b, n) = (c.base * scale, c.new * scale);
    let d_unit = if unit == "%" { " pp" } else { unit };
    let mut s = format!(
        "{} → {} ({}",
        show(b, unit),
        show(n, unit),
        delta(b, n, d_unit)
    );
    if let Some((lo, hi)) = c.interval {
        let digits = if unit == "%" { 1 } else { 3 };
        let f = |v: f64| match v {
            v if v.is_infinite() && v > 0.0 => "+inf".to_string(),
            v if v.is_infinite() => "-inf".to_string(),
            v => format!("{:+.digits$}", v * scale),
        };
        write!(s, " [{}, {}]", f(lo), f(hi)).unwrap();
    }
    if let Some(p) = c.p {
        write!(
            s,
            ", p {}",
            if p < 1e-4 {
                format!("{p:.1e}")
            } else {
                format!("{p:.4}")
            }
        )
        .unwrap();
        if significant {
            s += " *";
        }
    }
    s + ")"
}

/// Compares `new` against `base`. Runs of different suites are not comparable unless
/// `across_suites` (a deliberate change of the suite, to see what it did).
pub fn compare(base: &Results, new: &Results, tol: &Tolerances, across_suites: bool) -> Comparison {
    let mut text = String::new();
    let mut problems: Vec<String> = Vec::new();
    let mut notes: Vec<String> = Vec::new();
    if base.suite_hash != new.suite_hash {
        let what = format!(
            "suite hash {} (baseline, suite {:?}) differs from {} (new, suite {:?})",
            base.suite_hash, base.suite, new.suite_hash, new.suite
        );
        match across_suites {
            true => notes.push(format!("{what}: compared across suites, as asked")),
            false => problems.push(format!("{what}: the runs used different suites")),
        }
    }
    writeln!(
        text,
        "baseline: suite {} ({}), locbench {}, git {}\nnew:      suite {} ({}), locbench {}, git {}\n\
         a change regresses when it is significant (Holm over every test below, {:.0}% family-wise confidence) and beyond its tolerance: {:.1}% relative, floors {} m and {}°, within-({} m, {}°) share {} pp",
        base.suite,
        base.suite_hash,
        base.locbench_version,
        base.git_revision.as_deref().unwrap_or("unknown"),
        new.suite,
        new.suite_hash,
        new.locbench_version,
        new.git_revision.as_deref().unwrap_or("unknown"),
        100.0 * tol.confidence,
        100.0 * tol.relative,
        tol.position_m,
        tol.rotation_deg,
        TRACKED_WITHIN.0,
        TRACKED_WITHIN.1,
        tol.fraction_pp
    )
    .unwrap();
    let machines = base.machine.differences(&new.machine);
    match machines.is_empty() {
        true => text += "machines: the same (learned rows are bit-exact on one machine)\n\n",
        false => writeln!(
            text,
            "machines differ ({}): learned rows are not bit-exact across machines, so they are decided by their repeats\n",
            machines.join("; ")
        )
        .unwrap(),
    }

    let find = |list: &[MethodResult], k: &(String, String, String)| {
        list.iter().find(|m| &m.key() == k).cloned()
    };
    let mut keys: Vec<(String, String, String)> = base.methods.iter().map(|m| m.key()).collect();
    for m in &new.methods {
        if !keys.contains(&m.key()) {
            keys.push(m.key());
        }
    }
    struct Row {
        key: (String, String, String),
        decision: Decision,
        cells: Vec<Cell>,
    }
    let mut rows: Vec<Row> = Vec::new();
    let mut missing: Vec<((String, String, String), &str)> = Vec::new();
    for k in &keys {
        let (Some(b), Some(n)) = (find(&base.methods, k), find(&new.methods, k)) else {
            let side = if find(&base.methods, k).is_none() {
                "baseline"
            } else {
                "new run"
            };
            // Reference rows are newer than some baselines: new ones are not a change.
            if side == "baseline"
                && find(&new.methods, k).is_some_and(|m| m.family == Family::Reference)
            {
                notes.push(format!(
                    "{} on {} / {}: a reference row the baseline does not have",
                    k.0, k.1, k.2
                ));
                continue;
            }
            problems.push(format!(
                "{} on {} / {}: missing in the {side}",
                k.0, k.1, k.2
            ));
            missing.push((k.clone(), side));
            continue;
        };
        if b.within(TRACKED_WITHIN.0, TRACKED_WITHIN.1).is_none()
            || n.within(TRACKED_WITHIN.0, TRACKED_WITHIN.1).is_none()
        {
            problems.push(format!(
                "{} on {} / {}: no within-(0.5 m, 5°) share on one side",
                k.0, k.1, k.2
            ));
        }
        let (decision, cells) = test_row(&b, &n, tol);
        rows.push(Row {
            key: k.clone(),
            decision,
            cells,
        });
    }

    // Holm over every p-value of the comparison.
    let tested: Vec<(usize, usize)> = rows
        .iter()
        .enumerate()
        .flat_map(|(i, r)| {
            r.cells
                .iter()
                .enumerate()
                .filter(|(_, c)| c.p.is_some())
                .map(move |(j, _)| (i, j))
        })
        .collect();
    let p: Vec<f64> = tested
        .iter()
        .map(|&(i, j)| rows[i].cells[j].p.unwrap())
        .collect();
    let significant_list = holm(&p, 1.0 - tol.confidence);
    let significant = |i: usize, j: usize| {
        tested
            .iter()
            .position(|&t| t == (i, j))
            .is_some_and(|k| significant_list[k])
    };

    text += "| method | training set | sequence | median position (base → new, Δ [interval], p) | median rotation | within 0.5 m, 5° | decided by | status |\n|---|---|---|---|---|---|---|---|\n";
    let mut regressed = false;
    let mut untested = 0;
    let mut untested_unspread = 0;
    for (i, r) in rows.iter().enumerate() {
        let mut worse = Vec::new();
        for (j, m) in Metric::ALL.iter().enumerate() {
            let c = &r.cells[j];
            let decided = match r.decision {
                Decision::Identical => false,
                Decision::NoSpread => false,
                Decision::ToleranceOnly => c.beyond_tolerance,
                Decision::Paired(_) | Decision::Repeats(..) => {
                    significant(i, j) && c.beyond_tolerance
                }
            };
            if decided {
                worse.push(m.name());
            }
        }
        // Repeats without spread on either side leave a changed metric untested.
        let unspread = matches!(r.decision, Decision::Repeats(..))
            && r.cells.iter().any(|c| c.p.is_none() && c.base != c.new);
        if r.decision == Decision::NoSpread {
            untested += 1;
        }
        untested_unspread += usize::from(unspread && worse.is_empty());
        let status = match (worse.is_empty(), &r.decision) {
            (false, _) => {
                regressed = true;
                format!("REGRESSED ({})", worse.join(", "))
            }
            (true, Decision::Identical) => "ok (identical)".into(),
            (true, Decision::NoSpread) => "not tested".into(),
            (true, _) if unspread => "not tested (no spread in the repeats)".into(),
            (true, _) => "ok".into(),
        };
        let units = [(" m", 1.0), ("°", 1.0), ("%", 100.0)];
        let cells: Vec<String> = r
            .cells
            .iter()
            .enumerate()
            .map(|(j, c)| show_cell(c, units[j].0, units[j].1, significant(i, j)))
            .collect();
        writeln!(
            text,
            "| {} | {} | {} | {} | {} | {} | {} | {status} |",
            r.key.0,
            r.key.1,
            r.key.2,
            cells[0],
            cells[1],
            cells[2],
            r.decision.label()
        )
        .unwrap();
    }
    for (k, side) in &missing {
        writeln!(
            text,
            "| {} | {} | {} | | | | | not comparable: missing in the {side} |",
            k.0, k.1, k.2
        )
        .unwrap();
    }
    writeln!(
        text,
        "\n{} tests, {} significant at {:.0}% family-wise (marked *); intervals are {:.0}% two-sided (paired bootstrap, or Student's t over repeats)",
        p.len(),
        significant_list.iter().filter(|s| **s).count(),
        100.0 * tol.confidence,
        100.0 * tol.confidence
    )
    .unwrap();
    if untested > 0 {
        writeln!(
            text,
            "{untested} learned rows differ but have one network on each side: not tested (give them `repeats = N` in the suite, or `--repeats N`)"
        )
        .unwrap();
    }
    if untested_unspread > 0 {
        writeln!(
            text,
            "{untested_unspread} learned rows changed a metric whose repeats agree exactly on each side: that metric is not tested (more repeats measure its noise)"
        )
        .unwrap();
    }
    let (matching, fewer_inliers) = compare_matching(base, new, tol);
    text += &matching;
    regressed |= fewer_inliers;
    for n in &notes {
        writeln!(text, "note: {n}").unwrap();
    }
    let verdict = if !problems.is_empty() {
        text += "\nNOT COMPARABLE:\n";
        for p in &problems {
            writeln!(text, "- {p}").unwrap();
        }
        Verdict::NotComparable
    } else if regressed {
        text += "\nREGRESSION: at least one tracked metric is worse, significantly and beyond its tolerance\n";
        Verdict::Regressed
    } else {
        text += "\nPASS: no tracked metric is worse, significantly and beyond its tolerance\n";
        Verdict::Pass
    };
    Comparison { verdict, text }
}

/// Seed 001's Table 3 figures of the classical runs on both sides, one line per feature
/// type, training set and sequence (its pose methods share them): fewer average inliers
/// than the baseline beyond the tolerance (relative, at least half an inlier) is a
/// regression; average matches that moved beyond it either way are shown as a change.
/// Returns the table (empty when neither side has the figures) and whether inliers fell.
fn compare_matching(base: &Results, new: &Results, tol: &Tolerances) -> (String, bool) {
    let of = |r: &Results| {
        let mut rows: Vec<((String, String, String), MatchingCounts)> = Vec::new();
        for m in &r.methods {
            let feature = m.method.rsplit('/').next().unwrap_or(&m.method).to_string();
            let key = (feature, m.training_set.clone(), m.sequence.clone());
            if let Some(c) = m.matching
                && !rows.iter().any(|(k, _)| *k == key)
            {
                rows.push((key, c));
            }
        }
        rows
    };
    let (b, n) = (of(base), of(new));
    let mut text = String::new();
    let mut fewer = false;
    let beyond = |base: f64, new: f64| (new - base).abs() > (tol.relative * base).max(0.5);
    for (key, cb) in &b {
        let Some((_, cn)) = n.iter().find(|(k, _)| k == key) else {
            continue;
        };
        if text.is_empty() {
            text += "\nmatching (Table 3, averages over query and retrieved image pairs):\n\n| features | training set | sequence | matches avg (base → new) | inliers avg | status |\n|---|---|---|---|---|---|\n";
        }
        let lost = cn.inliers_avg < cb.inliers_avg && beyond(cb.inliers_avg, cn.inliers_avg);
        let moved = beyond(cb.matches_avg, cn.matches_avg);
        fewer |= lost;
        let status = match (lost, moved) {
            (true, _) => "REGRESSED (fewer inliers)",
            (false, true) => "ok (matches changed)",
            (false, false) => "ok",
        };
        writeln!(
            text,
            "| {} | {} | {} | {:.1} → {:.1} | {:.1} → {:.1} | {status} |",
            key.0, key.1, key.2, cb.matches_avg, cn.matches_avg, cb.inliers_avg, cn.inliers_avg
        )
        .unwrap();
    }
    (text, fewer)
}
