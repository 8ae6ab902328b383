//! What the `bench` commands do once their arguments are parsed: prepare the data with a
//! line saying where it came from, report a run and compare it with a baseline, compare two
//! results files, accept a baseline, print a plan. `main.rs` only parses and dispatches.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;

use super::finish;
use super::plan::{Plan, Status};
use super::prepare::{PreparedData, STAGE, data_key, prepare};
use super::{Outcome, run_jobs};
use crate::cache::{Cache, Origin};
use crate::data::import::{Format, ImportOptions};
use crate::eval::compare::{self, Tolerances, Verdict};
use crate::eval::results::{NotComparable, Results};
use crate::eval::submission::SubmissionFormat;
use crate::suite::Suite;

/// What happens after a run's report.
#[derive(Debug, Clone, Default)]
pub struct After {
    /// Compare the results against this baseline.
    pub baseline: Option<PathBuf>,
    /// Copy the results into this folder of baselines as `<suite>.json`.
    pub accept_into: Option<PathBuf>,
    pub tolerances: Tolerances,
}

/// The suite's data, with a line on stderr saying whether it was generated (and how fast),
/// found in the cache, or imported.
pub fn prepare_reporting(suite: &Suite, cache: &Cache, quiet: bool) -> Result<PreparedData> {
    let start = Instant::now();
    let data = prepare(suite, cache, quiet)?;
    let took = start.elapsed().as_secs_f64();
    let n = data.dataset.frames.len();
    let root = data.dataset.root.display();
    match data.origin {
        Some(Origin::Built) => eprintln!(
            "generated {n} images in {took:.1} s ({:.1} images/s) into {root}",
            n as f64 / took
        ),
        Some(Origin::Cached) => eprintln!("data cached at {root}"),
        None => eprintln!("imported {n} images from {root}"),
    }
    Ok(data)
}

pub fn print_table1(suite: &Suite, data: &PreparedData) {
    println!(
        "\nTable 1: {} ({} images)\n",
        suite.name,
        data.dataset.frames.len()
    );
    println!("{}", finish::table1(suite, data).to_markdown());
}

/// `bench plan`: every job with what is already cached. Generated data is only read when it
/// is cached (imported data always: it is cheap).
pub fn print_plan(suite: &Suite, cache: &Cache) -> Result<()> {
    let plan = Plan::new(suite);
    let data = match data_key(suite) {
        Some(key) if !cache.contains(STAGE, &key) => None,
        _ => Some(prepare(suite, cache, true)?),
    };
    let works = match &data {
        Some(d) => Some(super::job::resolve(&plan, suite, &d.dataset, cache)?),
        None => None,
    };
    let status = super::job::status(&plan, works.as_deref(), cache);
    // Each job's estimated seconds from nothing, known once the data is there.
    let estimates: Vec<Option<f64>> = match (&data, &works) {
        (Some(d), Some(works)) => works
            .iter()
            .map(|w| Some(w.estimated_seconds(&d.dataset)))
            .collect(),
        _ => vec![None; plan.jobs.len()],
    };
    println!("plan of {} ({} jobs):", suite.name, plan.jobs.len());
    for (i, ((job, s), estimate)) in plan.jobs.iter().zip(&status).zip(&estimates).enumerate() {
        let deps: Vec<String> = job.deps.iter().map(|d| d.to_string()).collect();
        let after = match deps.len() {
            0 => "-".to_string(),
            n if n == i && n > 2 => "every job before".to_string(),
            _ => deps.join(","),
        };
        let estimate = estimate.map_or("-".into(), |e| format!("{e:.0} s"));
        println!(
            "{i:>4}  {:<48} {:<24} {estimate:>7}  after {after}",
            job.name,
            s.label()
        );
    }
    let cached = status.iter().filter(|s| **s == Status::Cached).count();
    println!("{cached} of {} jobs cached", plan.jobs.len());
    if let (Some(d), Some(works)) = (&data, &works) {
        let workers = super::default_workers();
        let todo = super::jobs_to_do(&plan, None);
        let eta = super::eta_of(&plan, works, &status, &todo, &d.dataset, workers);
        println!(
            "about {} to run, {workers} jobs at a time (a first guess: a run corrects it as it goes)",
            super::clock(eta.remaining())
        );
    } else {
        println!("the estimates follow once the data is generated (the run's first step)");
    }
    Ok(())
}

/// `bench run`: the suite's data and Table 1, its jobs (`workers` at a time; only shard
/// `(index, count)`'s when given, written for `bench merge`), then the report and what
/// `after` asks for. Returns the exit status.
pub fn run_suite(
    suite: &Suite,
    cache: &Cache,
    reports: &Path,
    shard: Option<(usize, usize)>,
    jobs: Option<usize>,
    quiet: bool,
    after: &After,
) -> Result<i32> {
    let workers = jobs.unwrap_or_else(super::default_workers);
    let stale = cache.remove_stale()?;
    if stale > 0 {
        eprintln!("removed {stale} temporary folders that killed runs left in the cache");
    }
    let data = prepare_reporting(suite, cache, quiet)?;
    print_table1(suite, &data);
    let plan = Plan::new(suite);
    let out = reports.join(&suite.name);
    let start = Instant::now();
    if let Some((index, count)) = shard {
        let chosen = plan.shard(index, count);
        let outcome = run_jobs(suite, &data, &plan, Some(&chosen), cache, workers, quiet)?;
        let path = super::shard::write(&out, suite, index, count, &outcome)?;
        println!(
            "shard {index}/{count}: {} jobs in {:.1} s, outputs in {}; run `bench merge` when every shard is done",
            chosen.len(),
            start.elapsed().as_secs_f64(),
            path.display()
        );
        return Ok(0);
    }
    let outcome = run_jobs(suite, &data, &plan, None, cache, workers, quiet)?;
    eprintln!("jobs done in {:.1} s", start.elapsed().as_secs_f64());
    report_and_compare(suite, &data, &outcome, &out, after)
}

/// The report of a run's outcome, its headline tables on the console, and the comparison
/// with a baseline and acceptance that `after` asks for; returns the exit status.
pub fn report_and_compare(
    suite: &Suite,
    data: &PreparedData,
    outcome: &Outcome,
    out: &Path,
    after: &After,
) -> Result<i32> {
    let done = finish::finish(suite, data, outcome, out)?;
    print!("{}", done.console);
    for sec in done.report.sections.iter().filter(|s| s.headline) {
        println!("\n{}\n\n{}", sec.title, sec.table.to_markdown());
    }
    for w in crate::report::references::warnings(&done.results.methods) {
        println!("{w}");
    }
    println!(
        "\nresults of {} methods: {}\nreport: {} (and report.html)",
        done.results.methods.len(),
        done.results_path.display(),
        done.report_path.display()
    );
    if let Some(r) = &done.recording {
        println!(
            "recording: {} ({:.1} MB, written in {:.1} s; open with `rerun {}`)",
            r.path.display(),
            r.bytes as f64 / 1e6,
            r.seconds,
            r.path.display()
        );
    }
    let mut code = 0;
    if let Some(baseline) = &after.baseline {
        println!("\nCompared with {}\n", baseline.display());
        code = match read_comparable(baseline)? {
            Err(not) => {
                println!("NOT COMPARABLE: reading {}: {not}", baseline.display());
                Verdict::NotComparable.exit_code()
            }
            Ok(base) => {
                let c = compare::compare(&base, &done.results, &after.tolerances, false);
                print!("{}", c.text);
                c.verdict.exit_code()
            }
        };
    }
    if let Some(dir) = &after.accept_into {
        let to = accept(&done.results_path, dir)?;
        println!("accepted as the baseline {}", to.display());
    }
    Ok(code)
}

/// `bench compare`: prints the comparison and returns its exit status.
pub fn compare_files(
    baseline: &Path,
    new: &Path,
    tolerances: &Tolerances,
    across_suites: bool,
) -> Result<i32> {
    tolerances.check()?;
    let (base, new) = match (read_comparable(baseline)?, read_comparable(new)?) {
        (Ok(b), Ok(n)) => (b, n),
        (Err(not), _) | (_, Err(not)) => {
            println!("NOT COMPARABLE: {not}");
            return Ok(Verdict::NotComparable.exit_code());
        }
    };
    let c = compare::compare(&base, &new, tolerances, across_suites);
    print!("{}", c.text);
    Ok(c.verdict.exit_code())
}

/// A results file; Ok(Err) when it has another format version (readable, not comparable),
/// and an error when it cannot be read or is not a results file at all.
pub fn read_comparable(path: &Path) -> Result<std::result::Result<Results, NotComparable>> {
    match Results::read(path) {
        Ok(r) => Ok(Ok(r)),
        Err(e) => match e.downcast_ref::<NotComparable>() {
            Some(not) => Ok(Err(NotComparable(format!("{}: {}", path.display(), not.0)))),
            None => Err(e),
        },
    }
}

/// Copies a results.json (checked to be one) to `<baselines>/<suite>.json`, atomically.
pub fn accept(path: &Path, baselines: &Path) -> Result<PathBuf> {
    use anyhow::Context;
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let r = Results::from_json(&text).with_context(|| format!("reading {}", path.display()))?;
    let to = baselines.join(format!("{}.json", r.suite));
    // Written anew, so that a file of an older locbench is accepted in today's layout.
    crate::io::write_atomic(&to, r.to_json().as_bytes())?;
    Ok(to)
}

/// `bench data export`: the data set of a suite (`source` a suite file) or of a user's
/// folder (`import` its format and options) written as manifest v1 to `out`.
pub fn export(
    source: &Path,
    import: Option<(Format, ImportOptions)>,
    out: &Path,
    cache: &Cache,
    quiet: bool,
) -> Result<()> {
    let dataset = match import {
        Some((format, options)) => crate::data::import::import(format, source, &options)?,
        None => prepare_reporting(&Suite::load(source)?, cache, quiet)?.dataset,
    };
    crate::data::export::export_manifest(&dataset, out)?;
    println!(
        "wrote {} images as manifest v1 to {}",
        dataset.frames.len(),
        out.display()
    );
    Ok(())
}

/// `bench export`: a run's estimates in another tool's format, one line per file written.
pub fn export_results(results: &Path, format: SubmissionFormat, out: &Path) -> Result<()> {
    for e in crate::eval::submission::export(results, format, out)? {
        println!(
            "{} / {} / {}: {} of {} queries with an estimate -> {}",
            e.method,
            e.training_set,
            e.sequence,
            e.estimates,
            e.queries,
            e.path.display()
        );
    }
    Ok(())
}

/// `bench import-estimates`: another tool's ltvl file as a row of the run at `results`; the
/// training set and sequence default to the run's only ones.
pub fn import_estimates(
    results: &Path,
    file: &Path,
    method: &str,
    training_set: Option<&str>,
    sequence: Option<&str>,
) -> Result<()> {
    let run = Results::read(results)?;
    let only = |what: &str, given: Option<&str>, of: fn(&crate::eval::MethodResult) -> &str| {
        if let Some(g) = given {
            return Ok(g.to_string());
        }
        let all: std::collections::BTreeSet<&str> = run.methods.iter().map(of).collect();
        match all.len() {
            1 => Ok(all.into_iter().next().expect("one").to_string()),
            _ => anyhow::bail!(
                "{} has {} {what}s ({}): name one with --{what}",
                results.display(),
                all.len(),
                all.into_iter().collect::<Vec<_>>().join(", ")
            ),
        }
    };
    let set = only("training-set", training_set, |r| &r.training_set)?;
    let sequence = only("sequence", sequence, |r| &r.sequence)?;
    let row = crate::eval::submission::import_estimates(results, file, method, &set, &sequence)?;
    println!(
        "added {method} / {set} / {sequence} to {}: {} of {} queries estimated, median {:.3} m, {:.2}°",
        results.display(),
        row.localized,
        row.queries,
        row.all.median_position_m,
        row.all.median_rotation_deg
    );
    Ok(())
}

/// `bench data generate`: the suite's data, then Table 1.
pub fn generate(suite: &Suite, cache: &Cache, quiet: bool) -> Result<()> {
    let data = prepare_reporting(suite, cache, quiet)?;
    print_table1(suite, &data);
    Ok(())
}

/// `bench merge`: the outcomes of a sharded run's shard files, reported and compared.
pub fn merge(
    suite: &Suite,
    reports: &Path,
    cache: &Cache,
    quiet: bool,
    after: &After,
) -> Result<i32> {
    let out = reports.join(&suite.name);
    let outcome = super::shard::merge(&out, suite)?;
    let data = prepare_reporting(suite, cache, quiet)?;
    report_and_compare(suite, &data, &outcome, &out, after)
}

// The options of `bench run`, `merge` and `compare` that this module resolves: clap derives
// them here so that main stays definitions and dispatch.

/// What happens after a run's report: a comparison against a baseline, acceptance.
#[derive(clap::Args, Clone)]
pub struct AfterRun {
    /// Compare the results against this baseline afterwards (exit 2 on a regression,
    /// 3 when not comparable).
    #[arg(long)]
    pub baseline: Option<PathBuf>,
    /// Copy the results to `<baselines>/<suite>.json` afterwards.
    #[arg(long)]
    pub accept: bool,
    /// Where `--accept` writes baselines.
    #[arg(long, default_value = "baselines")]
    pub baselines: PathBuf,
    #[command(flatten)]
    pub tolerances: ToleranceFlags,
}

/// Overrides of the suite's (or the default) comparison tolerances.
#[derive(clap::Args, Clone, Copy, Default)]
pub struct ToleranceFlags {
    /// Relative tolerance on median errors (default 0.05 = 5%).
    #[arg(long)]
    pub tol_relative: Option<f64>,
    /// Absolute floor on the median position error tolerance, metres (default 0.01).
    #[arg(long)]
    pub tol_position_m: Option<f64>,
    /// Absolute floor on the median rotation error tolerance, degrees (default 0.1).
    #[arg(long)]
    pub tol_rotation_deg: Option<f64>,
    /// Tolerance on the within-(0.5 m, 5°) share, percentage points (default 1).
    #[arg(long)]
    pub tol_fraction_pp: Option<f64>,
    /// Family-wise confidence of the tests (default 0.95).
    #[arg(long)]
    pub confidence: Option<f64>,
}

impl ToleranceFlags {
    pub fn apply(self, base: Option<Tolerances>) -> Tolerances {
        let s = self;
        let flags = [
            s.tol_relative,
            s.tol_position_m,
            s.tol_rotation_deg,
            s.tol_fraction_pp,
        ];
        base.unwrap_or_default().overridden(flags, s.confidence)
    }
}

impl AfterRun {
    /// The comparison and acceptance this run asks for, the suite's tolerances under the
    /// flags'.
    pub fn resolve(&self, suite: &Suite) -> After {
        After {
            baseline: self.baseline.clone(),
            accept_into: self.accept.then(|| self.baselines.clone()),
            tolerances: self.tolerances.apply(suite.compare),
        }
    }
}
