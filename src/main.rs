//! `bench`: the locbench command line.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Parser, Subcommand, ValueEnum};

use locbench::cache::Cache;
use locbench::data::export::export_manifest;
use locbench::data::import::{Format, ImportOptions, import};
use locbench::eval::compare::Tolerances;
use locbench::run::command::{
    After, accept, compare_files, prepare_reporting, print_plan, print_table1, report_and_compare,
    run_suite,
};
use locbench::run::shard;
use locbench::suite::Suite;

#[derive(Parser)]
#[command(
    name = "bench",
    version,
    about = "Benchmark camera localization methods on scenes and sequences"
)]
struct Cli {
    /// No progress bars (for CI logs).
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a suite: prepare its data, print Table 1, run its methods and write
    /// `<reports>/<suite>/results.json` with a per-query CSV per method.
    Run {
        suite: PathBuf,
        /// Run share I of N of the jobs (`--shard 2/4`) and write their outputs to
        /// `<reports>/<suite>/shards/`; `bench merge` makes the report from all shards.
        #[arg(long, value_parser = parse_shard)]
        shard: Option<(usize, usize)>,
        /// Jobs run side by side (default: the number of cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Where runs write (`<reports>/<suite>/`).
        #[arg(long, default_value = "reports")]
        reports: PathBuf,
        /// Train every learned regressor this many times (seeds `seed`, `seed + 1`, ...),
        /// instead of the suite's `repeats`: the spread that `bench compare` tests against.
        #[arg(long)]
        repeats: Option<usize>,
        #[command(flatten)]
        after: AfterRun,
    },
    /// Print a suite's plan of jobs and what of it is cached already.
    Plan { suite: PathBuf },
    /// Gather the shard files of `bench run --shard` into results.json and the report.
    Merge {
        suite: PathBuf,
        #[arg(long, default_value = "reports")]
        reports: PathBuf,
        #[command(flatten)]
        after: AfterRun,
    },
    /// Compare two results.json side by side: exit 0 when no tracked metric is worse than its
    /// tolerance, 2 on a regression, 3 when the results are not comparable.
    Compare {
        baseline: PathBuf,
        new: PathBuf,
        /// Take the tolerances from this suite's `[compare]` table.
        #[arg(long)]
        suite: Option<PathBuf>,
        /// Compare row by row even when the runs come from different suites (to see what a
        /// deliberate change of the suite did).
        #[arg(long)]
        across_suites: bool,
        #[command(flatten)]
        tolerances: ToleranceFlags,
    },
    /// Copy a run's results.json to `<baselines>/<suite>.json`, the reference that later runs
    /// are compared against.
    Accept {
        results: PathBuf,
        #[arg(long, default_value = "baselines")]
        baselines: PathBuf,
    },
    /// Generate, import and export data sets.
    #[command(subcommand)]
    Data(DataCommand),
}

#[derive(Subcommand)]
enum DataCommand {
    /// Render every data set a suite declares (cached) and print Table 1.
    Generate { suite: PathBuf },
    /// Validate a data set in a known format and print a summary.
    Import {
        #[arg(long)]
        format: Format,
        path: PathBuf,
        /// Focal length in pixels (Cambridge Landmarks without reconstruction.nvm).
        #[arg(long)]
        focal: Option<f64>,
    },
    /// Write a data set (a suite's data, or one imported with --format) as another format.
    Export {
        /// A suite file, or a data set folder together with --format.
        source: PathBuf,
        #[arg(long, value_enum)]
        to: ExportFormat,
        out: PathBuf,
        /// The format of SOURCE when it is a data set folder.
        #[arg(long)]
        format: Option<Format>,
        #[arg(long)]
        focal: Option<f64>,
    },
}

/// What happens after a run's report: a comparison against a baseline, acceptance.
#[derive(clap::Args, Clone)]
struct AfterRun {
    /// Compare the results against this baseline afterwards (exit 2 on a regression,
    /// 3 when not comparable).
    #[arg(long)]
    baseline: Option<PathBuf>,
    /// Copy the results to `<baselines>/<suite>.json` afterwards.
    #[arg(long)]
    accept: bool,
    /// Where `--accept` writes baselines.
    #[arg(long, default_value = "baselines")]
    baselines: PathBuf,
    #[command(flatten)]
    tolerances: ToleranceFlags,
}

fn parse_shard(text: &str) -> std::result::Result<(usize, usize), String> {
    let (i, n) = text
        .split_once('/')
        .ok_or_else(|| format!("expected I/N such as 1/4, got {text:?}"))?;
    let parse = |s: &str| s.trim().parse::<usize>().map_err(|e| format!("{s:?}: {e}"));
    let (i, n) = (parse(i)?, parse(n)?);
    if n == 0 || i == 0 || i > n {
        return Err(format!("shard {i}/{n}: I must be in 1..=N"));
    }
    Ok((i, n))
}

/// Overrides of the suite's (or the default) comparison tolerances.
#[derive(clap::Args, Clone, Copy, Default)]
struct ToleranceFlags {
    /// Relative tolerance on median errors (default 0.05 = 5%).
    #[arg(long)]
    tol_relative: Option<f64>,
    /// Absolute floor on the median position error tolerance, metres (default 0.01).
    #[arg(long)]
    tol_position_m: Option<f64>,
    /// Absolute floor on the median rotation error tolerance, degrees (default 0.1).
    #[arg(long)]
    tol_rotation_deg: Option<f64>,
    /// Tolerance on the within-(0.5 m, 5°) share, percentage points (default 1).
    #[arg(long)]
    tol_fraction_pp: Option<f64>,
    /// Family-wise confidence of the tests (default 0.95).
    #[arg(long)]
    confidence: Option<f64>,
}

impl ToleranceFlags {
    fn apply(self, base: Option<Tolerances>) -> Tolerances {
        let mut t = base.unwrap_or_default();
        t.relative = self.tol_relative.unwrap_or(t.relative);
        t.position_m = self.tol_position_m.unwrap_or(t.position_m);
        t.rotation_deg = self.tol_rotation_deg.unwrap_or(t.rotation_deg);
        t.fraction_pp = self.tol_fraction_pp.unwrap_or(t.fraction_pp);
        t.confidence = self.confidence.unwrap_or(t.confidence);
        t
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum ExportFormat {
    Manifest,
}

impl AfterRun {
    /// The comparison and acceptance this run asks for, the suite's tolerances under the
    /// flags'.
    fn resolve(&self, suite: &Suite) -> After {
        After {
            baseline: self.baseline.clone(),
            accept_into: self.accept.then(|| self.baselines.clone()),
            tolerances: self.tolerances.apply(suite.compare),
        }
    }
}

fn main() {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::exit(1);
        }
    }
}

/// The exit status: 0, or a comparison's (see `Verdict::exit_code`).
fn run(cli: Cli) -> Result<i32> {
    let cache = Cache::from_env();
    match cli.command {
        Command::Data(DataCommand::Generate { suite }) => {
            let suite = Suite::load(&suite)?;
            let data = prepare_reporting(&suite, &cache, cli.quiet)?;
            print_table1(&suite, &data);
        }
        Command::Run {
            suite,
            shard,
            jobs,
            reports,
            repeats,
            after,
        } => {
            let mut suite = Suite::load(&suite)?;
            if let Some(n) = repeats {
                anyhow::ensure!(n > 0, "--repeats must be at least 1");
                for l in &mut suite.learned {
                    l.repeats = n;
                }
            }
            let workers =
                jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            let after = after.resolve(&suite);
            return run_suite(&suite, &cache, &reports, shard, workers, cli.quiet, &after);
        }
        Command::Merge {
            suite,
            reports,
            after,
        } => {
            let suite = Suite::load(&suite)?;
            let out = reports.join(&suite.name);
            let outcome = shard::merge(&out, &suite)?;
            let data = prepare_reporting(&suite, &cache, cli.quiet)?;
            return report_and_compare(&suite, &data, &outcome, &out, &after.resolve(&suite));
        }
        Command::Plan { suite } => print_plan(&Suite::load(&suite)?, &cache)?,
        Command::Compare {
            baseline,
            new,
            suite,
            across_suites,
            tolerances,
        } => {
            let suite_tol = match suite {
                Some(s) => Suite::load(&s)?.compare,
                None => None,
            };
            let tol = tolerances.apply(suite_tol);
            return compare_files(&baseline, &new, &tol, across_suites);
        }
        Command::Accept { results, baselines } => {
            let to = accept(&results, &baselines)?;
            println!(
                "accepted {} as the baseline {}",
                results.display(),
                to.display()
            );
        }
        Command::Data(DataCommand::Import {
            format,
            path,
            focal,
        }) => {
            let dataset = import(format, &path, &ImportOptions { focal })?;
            print!("{}", dataset.summary());
        }
        Command::Data(DataCommand::Export {
            source,
            to: ExportFormat::Manifest,
            out,
            format,
            focal,
        }) => {
            let dataset = match format {
                Some(format) => import(format, &source, &ImportOptions { focal })?,
                None => prepare_reporting(&Suite::load(&source)?, &cache, cli.quiet)?.dataset,
            };
            export_manifest(&dataset, &out)?;
            println!(
                "wrote {} images as manifest v1 to {}",
                dataset.frames.len(),
                out.display()
            );
        }
    }
    Ok(0)
}
