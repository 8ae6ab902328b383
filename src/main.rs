//! `bench`: the locbench command line.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand, ValueEnum};

use locbench::cache::{Cache, Origin};
use locbench::data::coverage::coverage;
use locbench::data::import::{Format, ImportOptions, import};
use locbench::data::{Dataset, manifest};
use locbench::eval::compare::{self, Tolerances, Verdict};
use locbench::eval::results::Results;
use locbench::geometry::Pose;
use locbench::run::plan::{Plan, Status};
use locbench::run::prepare::{PreparedData, STAGE, data_key, prepare};
use locbench::run::{Outcome, finish, run_jobs, shard};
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
            let stale = cache.remove_stale()?;
            if stale > 0 {
                eprintln!("removed {stale} temporary folders that killed runs left in the cache");
            }
            if let Some(n) = repeats {
                anyhow::ensure!(n > 0, "--repeats must be at least 1");
                for l in &mut suite.learned {
                    l.repeats = n;
                }
            }
            let data = prepare_reporting(&suite, &cache, cli.quiet)?;
            print_table1(&suite, &data);
            let plan = Plan::new(&suite);
            let workers =
                jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            let out = reports.join(&suite.name);
            let start = Instant::now();
            if let Some((index, count)) = shard {
                let chosen = plan.shard(index, count);
                let outcome = run_jobs(
                    &suite,
                    &data,
                    &plan,
                    Some(&chosen),
                    &cache,
                    workers,
                    cli.quiet,
                )?;
                let path = shard::write(&out, &suite, index, count, &outcome)?;
                println!(
                    "shard {index}/{count}: {} jobs in {:.1} s, outputs in {}; run `bench merge` when every shard is done",
                    chosen.len(),
                    start.elapsed().as_secs_f64(),
                    path.display()
                );
                return Ok(0);
            }
            let outcome = run_jobs(&suite, &data, &plan, None, &cache, workers, cli.quiet)?;
            eprintln!("jobs done in {:.1} s", start.elapsed().as_secs_f64());
            return report_and_compare(&suite, &data, &outcome, &out, &after);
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
            return report_and_compare(&suite, &data, &outcome, &out, &after);
        }
        Command::Plan { suite } => {
            let suite = Suite::load(&suite)?;
            let plan = Plan::new(&suite);
            // Imported data is read (cheap); generated data only when it is cached.
            let data = match data_key(&suite) {
                Some(key) if !cache.contains(STAGE, &key) => None,
                _ => Some(prepare(&suite, &cache, true)?),
            };
            let status = plan.status(&suite, data.as_ref(), &cache)?;
            println!("plan of {} ({} jobs):", suite.name, plan.jobs.len());
            for (i, (job, s)) in plan.jobs.iter().zip(&status).enumerate() {
                let deps: Vec<String> = job.deps.iter().map(|d| d.to_string()).collect();
                let after = match deps.len() {
                    0 => "-".to_string(),
                    n if n == i && n > 2 => "every job before".to_string(),
                    _ => deps.join(","),
                };
                println!("{i:>4}  {:<48} {:<24} after {after}", job.name, s.label());
            }
            let cached = status.iter().filter(|s| **s == Status::Cached).count();
            println!("{cached} of {} jobs cached", plan.jobs.len());
        }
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
            tol.check()?;
            let (base, new) = match (read_comparable(&baseline)?, read_comparable(&new)?) {
                (Ok(b), Ok(n)) => (b, n),
                (Err(message), _) | (_, Err(message)) => {
                    println!("{message}");
                    return Ok(Verdict::NotComparable.exit_code());
                }
            };
            let c = compare::compare(&base, &new, &tol, across_suites);
            print!("{}", c.text);
            return Ok(c.verdict.exit_code());
        }
        Command::Accept { results, baselines } => {
            let to = accept_results(&results, &baselines)?;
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
            print!("{}", summary(&dataset));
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

fn print_table1(suite: &Suite, data: &PreparedData) {
    println!(
        "\nTable 1: {} ({} images)\n",
        suite.name,
        data.dataset.frames.len()
    );
    println!(
        "{}",
        locbench::run::finish::table1(suite, data).to_markdown()
    );
}

/// The report of a run's outcome, its headline tables on the console, and the comparison
/// with a baseline and acceptance that `after` asks for; returns the exit status.
fn report_and_compare(
    suite: &Suite,
    data: &PreparedData,
    outcome: &Outcome,
    out: &Path,
    after: &AfterRun,
) -> Result<i32> {
    let done = finish::finish(suite, data, outcome, out)?;
    print!("{}", done.console);
    for sec in done.report.sections.iter().skip(1) {
        if ["table2", "tableI", "references", "summary"].contains(&sec.file.as_str()) {
            println!("\n{}\n\n{}", sec.title, sec.table.to_markdown());
        }
    }
    for w in locbench::report::references::warnings(&done.results.methods) {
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
            Err(message) => {
                println!("{message}");
                Verdict::NotComparable.exit_code()
            }
            Ok(base) => {
                let c = compare::compare(
                    &base,
                    &done.results,
                    &after.tolerances.apply(suite.compare),
                    false,
                );
                print!("{}", c.text);
                c.verdict.exit_code()
            }
        };
    }
    if after.accept {
        let to = accept_results(&done.results_path, &after.baselines)?;
        println!("accepted as the baseline {}", to.display());
    }
    Ok(code)
}

/// A results file, Ok(Err(message)) when it has another format version (not comparable),
/// and an error when it cannot be read or is not a results file at all.
fn read_comparable(path: &Path) -> Result<std::result::Result<Results, String>> {
    match Results::read(path) {
        Ok(r) => Ok(Ok(r)),
        Err(e) if format!("{e:#}").contains("not comparable") => {
            Ok(Err(format!("NOT COMPARABLE: {e:#}")))
        }
        Err(e) => Err(e),
    }
}

/// Copies a results.json (checked to be one) to `<baselines>/<suite>.json`, atomically.
fn accept_results(path: &Path, baselines: &Path) -> Result<PathBuf> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let r = Results::from_json(&text).with_context(|| format!("reading {}", path.display()))?;
    let to = baselines.join(format!("{}.json", r.suite));
    locbench::io::write_atomic(&to, text.as_bytes())?;
    Ok(to)
}

fn prepare_reporting(suite: &Suite, cache: &Cache, quiet: bool) -> Result<PreparedData> {
    let start = Instant::now();
    let data = prepare(suite, cache, quiet)?;
    let took = start.elapsed().as_secs_f64();
    match data.origin {
        Some(Origin::Built) => eprintln!(
            "generated {} images in {took:.1} s ({:.1} images/s) into {}",
            data.dataset.frames.len(),
            data.dataset.frames.len() as f64 / took,
            data.dataset.root.display()
        ),
        Some(Origin::Cached) => eprintln!("data cached at {}", data.dataset.root.display()),
        None => eprintln!(
            "imported {} images from {}",
            data.dataset.frames.len(),
            data.dataset.root.display()
        ),
    }
    Ok(data)
}

/// Writes into a temporary sibling first, so that an interrupted export leaves no folder
/// that looks like a complete data set.
fn export_manifest(dataset: &Dataset, out: &Path) -> Result<()> {
    if out.exists() && std::fs::read_dir(out)?.next().is_some() {
        bail!(
            "{} exists and is not empty: choose a new folder",
            out.display()
        );
    }
    // An empty folder the user made stays theirs until the export is whole.
    locbench::io::write_atomic_with(out, |tmp| {
        std::fs::create_dir_all(tmp)?;
        manifest::write(dataset, tmp)?;
        if out.exists() {
            std::fs::remove_dir(out)?;
        }
        Ok(())
    })
}

/// Images per split, position bounds, camera, and coverage of each split by `train`.
fn summary(dataset: &Dataset) -> String {
    let mut s = format!("data set {} at {}\n", dataset.name, dataset.root.display());
    let c = &dataset.camera;
    s += &format!(
        "camera: {} x {} px, fx {:.1}, fy {:.1}, cx {:.1}, cy {:.1}, k1 {}, k2 {}, p1 {}, p2 {}\n",
        c.width, c.height, c.fx, c.fy, c.cx, c.cy, c.k1, c.k2, c.p1, c.p2
    );
    let poses = |split: &str| -> Vec<Pose> { dataset.split(split).map(|f| f.pose).collect() };
    let train = poses("train");
    for (split, count) in dataset.split_counts() {
        let p = poses(split);
        let lo = p.iter().fold([f64::INFINITY; 3], |m, q| {
            std::array::from_fn(|i| m[i].min(q.position[i]))
        });
        let hi = p.iter().fold([f64::NEG_INFINITY; 3], |m, q| {
            std::array::from_fn(|i| m[i].max(q.position[i]))
        });
        s += &format!(
            "split {split}: {count} images, x [{:.2}, {:.2}], y [{:.2}, {:.2}], z [{:.2}, {:.2}] m",
            lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]
        );
        if split != "train" && !train.is_empty() {
            if let Some(cov) = coverage(&train, &p) {
                s += &format!(
                    "; nearest train camera {:.2} m median ({:.2} m p90), rotation {:.1}° median ({:.1}° p90)",
                    cov.median_m, cov.p90_m, cov.median_deg, cov.p90_deg
                );
            }
        }
        s.push('\n');
    }
    s
}
