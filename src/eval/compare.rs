//! Regression tracking: two `results.json` side by side, per method, training set and
//! sequence, with deltas of the tracked metrics (median position and rotation error over all
//! queries, share within (0.5 m, 5°)) and a verdict: pass, regressed, or not comparable.

use std::fmt::Write;

use serde::{Deserialize, Serialize};

use super::MethodResult;
use super::results::Results;

/// The threshold whose share of queries is tracked.
pub const TRACKED_WITHIN: (f64, f64) = (0.5, 5.0);

/// How much worse a tracked metric may get before it counts as a regression. A median error
/// regresses when `new > base + max(relative * base, floor)`; the tracked share regresses
/// when it drops by more than `fraction_pp` percentage points. A suite may set these in an
/// optional `[compare]` table; `bench compare` flags override them.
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
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            relative: 0.05,
            position_m: 0.01,
            rotation_deg: 0.1,
            fraction_pp: 1.0,
        }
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

/// Compares `new` against `base` with `tol`.
pub fn compare(base: &Results, new: &Results, tol: &Tolerances) -> Comparison {
    let mut text = String::new();
    let mut problems: Vec<String> = Vec::new();
    if base.suite_hash != new.suite_hash {
        problems.push(format!(
            "suite hash {} (baseline, suite {:?}) differs from {} (new, suite {:?}): the runs used different suites",
            base.suite_hash, base.suite, new.suite_hash, new.suite
        ));
    }
    writeln!(
        text,
        "baseline: suite {} ({}), locbench {}, git {}\nnew:      suite {} ({}), locbench {}, git {}\ntolerances: {:.1}% relative, floors {} m and {}°, within-({} m, {}°) share {} pp\n",
        base.suite,
        base.suite_hash,
        base.locbench_version,
        base.git_revision.as_deref().unwrap_or("unknown"),
        new.suite,
        new.suite_hash,
        new.locbench_version,
        new.git_revision.as_deref().unwrap_or("unknown"),
        100.0 * tol.relative,
        tol.position_m,
        tol.rotation_deg,
        TRACKED_WITHIN.0,
        TRACKED_WITHIN.1,
        tol.fraction_pp
    )
    .unwrap();
    text += "| method | training set | sequence | median position (base → new, Δ) | median rotation (base → new, Δ) | within 0.5 m, 5° (base → new, Δ) | status |\n|---|---|---|---|---|---|---|\n";
    let mut regressed = false;
    let find = |list: &[MethodResult], k: &(String, String, String)| {
        list.iter().find(|m| &m.key() == k).cloned()
    };
    let mut keys: Vec<(String, String, String)> = base.methods.iter().map(|m| m.key()).collect();
    for m in &new.methods {
        if !keys.contains(&m.key()) {
            keys.push(m.key());
        }
    }
    for k in &keys {
        let (b, n) = (find(&base.methods, k), find(&new.methods, k));
        let (Some(b), Some(n)) = (b, n) else {
            let side = if find(&base.methods, k).is_none() {
                "baseline"
            } else {
                "new run"
            };
            problems.push(format!(
                "{} on {} / {}: missing in the {side}",
                k.0, k.1, k.2
            ));
            writeln!(
                text,
                "| {} | {} | {} | | | | not comparable: missing in the {side} |",
                k.0, k.1, k.2
            )
            .unwrap();
            continue;
        };
        let (bp, np) = (b.all.median_position_m, n.all.median_position_m);
        let (br, nr) = (b.all.median_rotation_deg, n.all.median_rotation_deg);
        let (bw, nw) = (
            b.within(TRACKED_WITHIN.0, TRACKED_WITHIN.1),
            n.within(TRACKED_WITHIN.0, TRACKED_WITHIN.1),
        );
        let mut worse = Vec::new();
        if error_regressed(bp, np, tol.relative, tol.position_m) {
            worse.push("position");
        }
        if error_regressed(br, nr, tol.relative, tol.rotation_deg) {
            worse.push("rotation");
        }
        let within_cell = match (bw, nw) {
            (Some(bw), Some(nw)) => {
                if fraction_regressed(bw, nw, tol.fraction_pp) {
                    worse.push("within");
                }
                format!(
                    "{} → {} ({})",
                    show(100.0 * bw, "%"),
                    show(100.0 * nw, "%"),
                    delta(100.0 * bw, 100.0 * nw, " pp")
                )
            }
            _ => {
                problems.push(format!(
                    "{} on {} / {}: no within-(0.5 m, 5°) share on one side",
                    k.0, k.1, k.2
                ));
                "not comparable".into()
            }
        };
        let status = if worse.is_empty() {
            "ok".to_string()
        } else {
            regressed = true;
            format!("REGRESSED ({})", worse.join(", "))
        };
        writeln!(
            text,
            "| {} | {} | {} | {} → {} ({}) | {} → {} ({}) | {within_cell} | {status} |",
            k.0,
            k.1,
            k.2,
            show(bp, " m"),
            show(np, " m"),
            delta(bp, np, " m"),
            show(br, "°"),
            show(nr, "°"),
            delta(br, nr, "°"),
        )
        .unwrap();
    }
    let verdict = if !problems.is_empty() {
        text += "\nNOT COMPARABLE:\n";
        for p in &problems {
            writeln!(text, "- {p}").unwrap();
        }
        Verdict::NotComparable
    } else if regressed {
        text += "\nREGRESSION: at least one tracked metric is worse than its tolerance\n";
        Verdict::Regressed
    } else {
        text += "\nPASS: no tracked metric is worse than its tolerance\n";
        Verdict::Pass
    };
    Comparison { verdict, text }
}
