//! `results.json`: what a run measured, the file that baselines are made of and that
//! `bench compare` reads.
//!
//! Format 1 (the `format` field; a reader refuses any other value):
//!
//! ```json
//! {
//!   "format": 1,
//!   "suite": "smoke",                 // the suite's name
//!   "suite_hash": "3f…",              // Suite::hash: only runs with equal hashes compare
//!   "locbench_version": "0.1.0",
//!   "git_revision": "844136b…",       // `git rev-parse HEAD` at run time, or null
//!   "git_dirty": false,               // uncommitted changes, or null without git
//!   "seed": 7,
//!   "machine": { "cores": 2, "cpu_model": "AMD EPYC …", "os": "linux", "arch": "x86_64",
//!                "simd": "avx2", "threads": 2 },
//!   "methods": [
//!     {
//!       "method": "pnp/SIFT",         // <pose method>/<features>, or a [[learned]] name
//!       "family": "classical",        // or "learned", or "reference" (mean-pose,
//!                                     // nearest-training-pose: see eval::reference)
//!       "training_set": "Real", "sequence": "medium",
//!       "queries": 12, "localized": 11, "fallbacks": 1,
//!       "all":            { "median_position_m": 0.21, "mean_position_m": "inf", "p90_position_m": "inf",
//!                           "median_rotation_deg": 1.2, "mean_rotation_deg": "inf", "p90_rotation_deg": "inf" },
//!       "localized_only": { ...the same six over localized queries... },
//!       "within": [ { "position_m": 0.25, "rotation_deg": 2.0, "fraction": 0.5 }, ... ],
//!       "training_seconds": null,      // learned: seconds of training
//!       "inference_ms_per_image": 35.1,
//!       "per_query_csv": "queries-pnp-sift-Real-medium.csv",
//!       "errors": { "queries_hash": "…", "position_mm": [200, "inf", …], "rotation_cdeg": [110, "inf", …] },
//!       // learned rows with repeats >= 2: every network's tracked figures, the first being
//!       // the row's own, and their mean and sd; and the row against mean-pose:
//!       "repeats": [ { "seed": 0, "median_position_m": 7.4, "median_rotation_deg": 13.4,
//!                      "mean_position_m": 8.1, "mean_rotation_deg": 20.2, "within": 0.0 }, … ],
//!       "repeat_spread": { "repeats": 3, "median_position_m": { "mean": 8.4, "sd": 1.0 }, … },
//!       "mean_pose_ratio": { "position": 0.55, "rotation": 0.15, "not_learned": false },
//!       // classical rows: seed 001's Table 3 figures of the run (see eval::MatchingCounts)
//!       "matching": { "matches_max": 412, "matches_avg": 150.2, "inliers_max": 96, "inliers_avg": 40.1 },
//!       // a method that reads what users lack (pnp-depth on rendered depth); absent: false
//!       "oracle": true
//!     }
//!   ]
//! }
//! ```
//!
//! Fields added since the first format-1 files (`errors`, `repeats`, `repeat_spread`,
//! `mean_pose_ratio`, `matching`, `oracle`, `simd`, `threads`) are optional, so older files
//! still read. `localized_only` is left out where every query was localized (it equals
//! `all` then). Per-query errors are kept to 1 mm and 0.01 degrees and written
//! as whole millimetres and hundredths of a degree; older files, which wrote them as
//! `position_m` and `rotation_deg`, read to the same values. Lists of numbers and objects of plain values are written on one line.
//!
//! Errors are metres and degrees. JSON has no infinity: an infinite statistic (a failed query
//! counts as an infinite error, so a mean over all queries with one failure is infinite) is
//! the string `"inf"`, and an undefined one (no queries, or none localized) is `null`.
//! Fractions are 0 to 1 over all queries. Each method's per-query CSV lies beside the file:
//! `query,localized,fallback,position_error_m,rotation_error_deg`, then the ground truth and
//! the estimate as `gt_x,gt_y,gt_z,gt_qw,gt_qx,gt_qy,gt_qz,gt_theta_deg` and the same with
//! `est_` (empty cells where a value does not apply; errors `inf` when not localized).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use super::{MethodResult, QueryResult};
use crate::io::{file_part, write_atomic};
use crate::learned::Target;

pub const FORMAT: u32 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Results {
    pub format: u32,
    pub suite: String,
    pub suite_hash: String,
    pub locbench_version: String,
    pub git_revision: Option<String>,
    pub git_dirty: Option<bool>,
    pub seed: u64,
    pub machine: Machine,
    pub methods: Vec<MethodResult>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Machine {
    pub cores: Option<usize>,
    pub cpu_model: Option<String>,
    pub os: String,
    pub arch: String,
    /// The widest vector instructions this processor offers (`avx512`, `avx2`, `sse4.2`,
    /// `neon`, ...): what runtime-dispatching kernels (burn's, OpenCV's) pick, and so what
    /// decides how their floating-point sums round.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simd: Option<String>,
    /// Threads of the compute pool (rayon) the run used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threads: Option<usize>,
}

impl Machine {
    /// This machine: cores from `available_parallelism`, the CPU model from /proc/cpuinfo.
    pub fn current() -> Self {
        let cpu_model = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        });
        Machine {
            cores: std::thread::available_parallelism().ok().map(|n| n.get()),
            cpu_model,
            os: std::env::consts::OS.to_string(),
            arch: std::env::consts::ARCH.to_string(),
            simd: Some(simd_level().to_string()),
            threads: Some(rayon::current_num_threads()),
        }
    }

    /// What differs between two machines in a way that changes the last bits of floating
    /// point results (processor, vector instructions, threads); empty when nothing does.
    pub fn differences(&self, other: &Machine) -> Vec<String> {
        let mut out = Vec::new();
        let show = |v: &Option<String>| v.clone().unwrap_or_else(|| "unknown".into());
        if self.cpu_model != other.cpu_model {
            out.push(format!(
                "processor {} against {}",
                show(&self.cpu_model),
                show(&other.cpu_model)
            ));
        }
        // An older file does not know these: unknown is no difference.
        if self.simd.is_some() && other.simd.is_some() && self.simd != other.simd {
            out.push(format!(
                "vector instructions {} against {}",
                show(&self.simd),
                show(&other.simd)
            ));
        }
        if self.threads.is_some() && other.threads.is_some() && self.threads != other.threads {
            let t = |v: Option<usize>| v.map_or("unknown".into(), |n| n.to_string());
            out.push(format!(
                "{} threads against {}",
                t(self.threads),
                t(other.threads)
            ));
        }
        if self.arch != other.arch || self.os != other.os {
            out.push(format!(
                "{}/{} against {}/{}",
                self.os, self.arch, other.os, other.arch
            ));
        }
        out
    }
}

/// The widest vector instruction set of this processor, detected at run time.
pub fn simd_level() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return "avx512";
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return "avx2";
        }
        if std::arch::is_x86_feature_detected!("sse4.2") {
            return "sse4.2";
        }
        "sse2"
    }
    #[cfg(target_arch = "aarch64")]
    {
        "neon"
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
    {
        "scalar"
    }
}

/// `git rev-parse HEAD` and whether the work tree has changes, in the current directory;
/// None when git or a repository is not there.
pub fn git_revision() -> (Option<String>, Option<bool>) {
    let run = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .stderr(std::process::Stdio::null())
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let Some(rev) = run(&["rev-parse", "HEAD"]).filter(|r| !r.is_empty()) else {
        return (None, None);
    };
    let dirty = run(&["status", "--porcelain", "--untracked-files=no"]).map(|s| !s.is_empty());
    (Some(rev), dirty)
}

/// A results file that this locbench can read but not compare (another format version).
#[derive(Debug, Clone, PartialEq)]
pub struct NotComparable(pub String);

impl std::fmt::Display for NotComparable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: not comparable", self.0)
    }
}

impl std::error::Error for NotComparable {}

/// The suite a run belongs to, as results record it (`Suite::id`).
#[derive(Debug, Clone, PartialEq)]
pub struct SuiteId {
    pub name: String,
    /// Only runs with equal hashes compare.
    pub hash: String,
    pub seed: u64,
}

impl Results {
    /// The results of a run of `suite` on this machine, now.
    pub fn new(suite: &SuiteId, methods: Vec<MethodResult>) -> Self {
        let (git_revision, git_dirty) = git_revision();
        Results {
            format: FORMAT,
            suite: suite.name.clone(),
            suite_hash: suite.hash.clone(),
            locbench_version: env!("CARGO_PKG_VERSION").to_string(),
            git_revision,
            git_dirty,
            seed: suite.seed,
            machine: Machine::current(),
            methods,
        }
    }

    /// The file's text: one key a line, but every list of numbers and every object of plain
    /// values on one line, so that a baseline is a few hundred lines and a diff of two reads.
    pub fn to_json(&self) -> String {
        let mut value = serde_json::to_value(self).expect("results serialize");
        // Where every query was localized, the statistics over localized queries are those
        // over all: left out, and read back as a copy (`from_json`).
        for m in value["methods"].as_array_mut().into_iter().flatten() {
            if m["localized"] == m["queries"] && m["localized_only"] == m["all"] {
                m.as_object_mut().map(|o| o.remove("localized_only"));
            }
        }
        let mut out = String::new();
        write_compact(&value, 0, &mut out);
        out.push('\n');
        out
    }

    /// Parses a results file, refusing another format version with a message that says so.
    pub fn from_json(text: &str) -> Result<Self> {
        let mut value: serde_json::Value = serde_json::from_str(text).context("not JSON")?;
        match value.get("format").and_then(|f| f.as_u64()) {
            Some(f) if f == FORMAT as u64 => {}
            Some(f) => {
                return Err(NotComparable(format!(
                    "results format {f}, this locbench reads format {FORMAT}"
                ))
                .into());
            }
            None => bail!("no \"format\" field: not a locbench results.json"),
        }
        for m in value["methods"].as_array_mut().into_iter().flatten() {
            if m.get("localized_only").is_none()
                && let Some(all) = m.get("all").cloned()
            {
                m["localized_only"] = all;
            }
        }
        serde_json::from_value(value).context("not a locbench results.json (format 1)")
    }

    pub fn read(path: &Path) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        Results::from_json(&text).with_context(|| format!("reading {}", path.display()))
    }

    /// Writes `results.json` into `dir` (temporary file, then rename).
    pub fn write(&self, dir: &Path) -> Result<PathBuf> {
        let path = dir.join("results.json");
        write_atomic(&path, self.to_json().as_bytes())?;
        Ok(path)
    }
}

/// The file name of a method's per-query CSV: `queries-<method>-<set>-<sequence>.csv`, with
/// the method lowercased and `/` as `-`.
pub fn per_query_name(r: &MethodResult) -> String {
    format!(
        "queries-{}-{}-{}.csv",
        file_part(&r.method.to_lowercase()),
        file_part(&r.training_set),
        file_part(&r.sequence)
    )
}

fn cells(t: Option<&Target>) -> [String; 8] {
    let f = |v: f64| format!("{v}");
    match t {
        None => Default::default(),
        Some(Target::Pose(p)) => {
            let q = p.wxyz();
            [
                f(p.position.x),
                f(p.position.y),
                f(p.position.z),
                f(q[0]),
                f(q[1]),
                f(q[2]),
                f(q[3]),
                String::new(),
            ]
        }
        Some(Target::XyzTheta { xyz, theta_deg }) => [
            f(xyz[0]),
            f(xyz[1]),
            f(xyz[2]),
            String::new(),
            String::new(),
            String::new(),
            String::new(),
            f(*theta_deg),
        ],
    }
}

/// The per-query CSV of one method (see the module documentation for its columns).
pub fn per_query_csv(queries: &[QueryResult]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec![
        "query".to_string(),
        "localized".into(),
        "fallback".into(),
        "position_error_m".into(),
        "rotation_error_deg".into(),
    ];
    for p in ["gt", "est"] {
        for c in ["x", "y", "z", "qw", "qx", "qy", "qz", "theta_deg"] {
            header.push(format!("{p}_{c}"));
        }
    }
    w.write_record(&header)?;
    for q in queries {
        let mut row = vec![
            q.query.clone(),
            q.localized.to_string(),
            q.fallback.to_string(),
            format!("{}", q.position_error_m),
            format!("{}", q.rotation_error_deg),
        ];
        row.extend(cells(Some(&q.ground_truth)));
        row.extend(cells(q.estimate.as_ref()));
        w.write_record(&row)?;
    }
    Ok(w.into_inner().context("finishing a CSV")?)
}

/// Writes each method's per-query CSV (recording its name in the result), then
/// `results.json`, into `dir`; every file goes through a temporary file and a rename, and
/// `results.json` comes last, so that it only ever names CSVs that are complete.
pub fn write_run(
    dir: &Path,
    suite: &SuiteId,
    methods: Vec<(MethodResult, Vec<QueryResult>)>,
) -> Result<(PathBuf, Results)> {
    let mut list = Vec::new();
    for (mut r, queries) in methods {
        let name = per_query_name(&r);
        write_atomic(&dir.join(&name), &per_query_csv(&queries)?)?;
        r.per_query_csv = Some(name);
        list.push(r);
    }
    let results = Results::new(suite, list);
    let path = results.write(dir)?;
    Ok((path, results))
}

/// Whether `v` is written on one line: a scalar, a list of scalars, or an object of scalars.
fn is_flat(v: &serde_json::Value) -> bool {
    use serde_json::Value;
    let scalar = |v: &Value| !matches!(v, Value::Array(_) | Value::Object(_));
    match v {
        Value::Array(a) => a.iter().all(scalar),
        Value::Object(o) => o.values().all(scalar),
        _ => true,
    }
}

/// JSON with two-space indents, flat values on one line (see [`Results::to_json`]).
fn write_compact(v: &serde_json::Value, depth: usize, out: &mut String) {
    use serde_json::Value;
    if is_flat(v) {
        let text = serde_json::to_string(v).expect("JSON values serialize");
        // An object reads better with a space after each separator; a list of numbers (the
        // per-query errors, most of a file) stays as compact as serde_json writes it.
        match v.is_object() {
            true => out.push_str(&spaced(&text)),
            false => out.push_str(&text),
        }
        return;
    }
    let indent = |d: usize| "  ".repeat(d);
    match v {
        Value::Array(items) => {
            out.push_str("[\n");
            for (i, item) in items.iter().enumerate() {
                out.push_str(&indent(depth + 1));
                write_compact(item, depth + 1, out);
                out.push_str(if i + 1 < items.len() { ",\n" } else { "\n" });
            }
            out.push_str(&indent(depth));
            out.push(']');
        }
        Value::Object(fields) => {
            out.push_str("{\n");
            for (i, (key, item)) in fields.iter().enumerate() {
                out.push_str(&indent(depth + 1));
                out.push_str(&serde_json::to_string(key).expect("keys serialize"));
                out.push_str(": ");
                write_compact(item, depth + 1, out);
                out.push_str(if i + 1 < fields.len() { ",\n" } else { "\n" });
            }
            out.push_str(&indent(depth));
            out.push('}');
        }
        _ => unreachable!("scalars are flat"),
    }
}

/// `text` (compact JSON) with a space after every `,` and `:` outside strings.
fn spaced(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + text.len() / 8);
    let (mut in_string, mut escaped) = (false, false);
    for c in text.chars() {
        out.push(c);
        match c {
            _ if escaped => escaped = false,
            '\\' if in_string => escaped = true,
            '"' => in_string = !in_string,
            ',' | ':' if !in_string => out.push(' '),
            _ => {}
        }
    }
    out
}
