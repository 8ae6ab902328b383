//! `bench`: the locbench command line.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand, ValueEnum};

use locbench::cache::{Cache, Origin};
use locbench::classical::{self, pipeline};
use locbench::data::coverage::coverage;
use locbench::data::import::{Format, ImportOptions, import};
use locbench::data::prepare::{PreparedData, prepare};
use locbench::data::{Dataset, manifest};
use locbench::eval::compare::{self, Tolerances, Verdict};
use locbench::eval::results::{self, Results};
use locbench::eval::{DEFAULT_THRESHOLDS, Family, MethodResult, QueryResult, classical_queries};
use locbench::geometry::Pose;
use locbench::learned::{self, LearnedConfig, Target};
use locbench::report::document::Report;
use locbench::report::table::Table;
use locbench::report::{accuracy, summary, table_i, table1, table2, table3};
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
        /// Compare the results against this baseline afterwards (exit 2 on a regression,
        /// 3 when not comparable).
        #[arg(long)]
        baseline: Option<PathBuf>,
        /// Copy the results to `<baselines>/<suite>.json` afterwards.
        #[arg(long)]
        accept: bool,
        /// Where runs write (`<reports>/<suite>/`).
        #[arg(long, default_value = "reports")]
        reports: PathBuf,
        /// Where `--accept` writes baselines.
        #[arg(long, default_value = "baselines")]
        baselines: PathBuf,
        #[command(flatten)]
        tolerances: ToleranceFlags,
    },
    /// Compare two results.json side by side: exit 0 when no tracked metric is worse than its
    /// tolerance, 2 on a regression, 3 when the results are not comparable.
    Compare {
        baseline: PathBuf,
        new: PathBuf,
        /// Take the tolerances from this suite's `[compare]` table.
        #[arg(long)]
        suite: Option<PathBuf>,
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
}

impl ToleranceFlags {
    fn apply(self, base: Option<Tolerances>) -> Tolerances {
        let mut t = base.unwrap_or_default();
        t.relative = self.tol_relative.unwrap_or(t.relative);
        t.position_m = self.tol_position_m.unwrap_or(t.position_m);
        t.rotation_deg = self.tol_rotation_deg.unwrap_or(t.rotation_deg);
        t.fraction_pp = self.tol_fraction_pp.unwrap_or(t.fraction_pp);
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
            baseline,
            accept,
            reports,
            baselines,
            tolerances,
        } => {
            let suite = Suite::load(&suite)?;
            let data = prepare_reporting(&suite, &cache, cli.quiet)?;
            print_table1(&suite, &data);
            let out = reports.join(&suite.name);
            std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
            let (mut methods, table3s) = run_classical(&suite, &data, &cache, &out, cli.quiet)?;
            methods.extend(run_learned(&suite, &data, &cache, cli.quiet)?);
            let (path, results) = results::write_run(&out, &suite, methods)?;
            println!(
                "\nresults of {} methods: {}",
                results.methods.len(),
                path.display()
            );
            let report = build_report(&suite, &data, &results, table3s);
            for sec in report.sections.iter().skip(1) {
                if sec.file == "table2" || sec.file == "tableI" || sec.file == "summary" {
                    println!("\n{}\n\n{}", sec.title, sec.table.to_markdown());
                }
            }
            let report_path = report.write(&out)?;
            println!("report: {}", report_path.display());
            let mut code = 0;
            if let Some(baseline) = baseline {
                println!("\nCompared with {}\n", baseline.display());
                code = match read_comparable(&baseline)? {
                    Err(message) => {
                        println!("{message}");
                        Verdict::NotComparable.exit_code()
                    }
                    Ok(base) => {
                        let c = compare::compare(&base, &results, &tolerances.apply(suite.compare));
                        print!("{}", c.text);
                        c.verdict.exit_code()
                    }
                };
            }
            if accept {
                let to = accept_results(&path, &baselines)?;
                println!("accepted as the baseline {}", to.display());
            }
            return Ok(code);
        }
        Command::Compare {
            baseline,
            new,
            suite,
            tolerances,
        } => {
            let suite_tol = match suite {
                Some(s) => Suite::load(&s)?.compare,
                None => None,
            };
            let tol = tolerances.apply(suite_tol);
            let (base, new) = match (read_comparable(&baseline)?, read_comparable(&new)?) {
                (Ok(b), Ok(n)) => (b, n),
                (Err(message), _) | (_, Err(message)) => {
                    println!("{message}");
                    return Ok(Verdict::NotComparable.exit_code());
                }
            };
            let c = compare::compare(&base, &new, &tol);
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
    println!("{}", table1::build(suite, data).to_markdown());
}

/// `report.md`'s tables: Table 1, Table 2, Table 3 per classical training set, Table I when
/// a regressor learns seed 002's 4-DoF targets, and the classical-against-learned summary.
fn build_report(
    suite: &Suite,
    data: &PreparedData,
    results: &Results,
    table3s: Vec<(String, Table)>,
) -> Report {
    let mut report = Report::new(format!("locbench report: {}", suite.name));
    let mut files = format!(
        "Results: `results.json` (suite hash {}); per-query CSVs:",
        results.suite_hash
    );
    for r in &results.methods {
        if let Some(name) = &r.per_query_csv {
            files += &format!(" `{name}`");
        }
    }
    if results.methods.is_empty() {
        files += " none (no methods ran)";
    }
    report.preamble.push(files);
    report.add(
        format!(
            "Table 1: {} ({} images)",
            suite.name,
            data.dataset.frames.len()
        ),
        "table1",
        table1::build(suite, data).to_table(),
    );
    let sets: Vec<String> = suite.training_sets.iter().map(|t| t.name.clone()).collect();
    // As the paper, the learned regressors' table; the classical methods' when none ran.
    let learned: Vec<MethodResult> = results
        .methods
        .iter()
        .filter(|r| r.family == Family::Learned)
        .cloned()
        .collect();
    let (of, which) = match learned.is_empty() {
        true => (results.methods.clone(), "classical methods"),
        false => (learned, "learned regressors"),
    };
    report.add(
        format!("Table 2: median position and rotation errors per training set ({which})"),
        "table2",
        table2::build(&of, &sets, &suite.sequences),
    );
    let top_k = suite.classical.as_ref().map_or(0, |c| c.top_k);
    let single = table3s.len() == 1;
    for (set, table) in table3s {
        let file = match single {
            true => "table3".to_string(),
            false => format!(
                "table3-{}",
                set.chars()
                    .map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                        c
                    } else {
                        '-'
                    })
                    .collect::<String>()
            ),
        };
        report.add(
            format!(
                "Table 3: matches and inliers with the top-{top_k} images retrieved from {set}"
            ),
            file,
            table,
        );
    }
    let four_dof: Vec<(String, String)> = suite
        .learned
        .iter()
        .filter(|l| l.is_xyztheta())
        .map(|l| {
            let backbone = serde_json::to_value(l.backbone)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_else(|| format!("{:?}", l.backbone));
            (l.name.clone(), backbone)
        })
        .collect();
    if !four_dof.is_empty() {
        report.add(
            "Table I: validation loss for each data set",
            "tableI",
            table_i::build(&results.methods, &four_dof, &sets, &suite.sequences),
        );
    }
    report.add(
        "Classical against learned",
        "summary",
        summary::build(&results.methods, &suite.sequences),
    );
    report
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
    results::write_atomic(&to, text.as_bytes())?;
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

/// Per-method results with their per-query results.
type Evaluated = Vec<(MethodResult, Vec<QueryResult>)>;

/// The classical pipeline for every feature type, training set and sequence: per-query
/// logs under `out` (`reports/<suite>/`), Table 3, and the results of each pose method.
fn run_classical(
    suite: &Suite,
    data: &PreparedData,
    cache: &Cache,
    out: &Path,
    quiet: bool,
) -> Result<(Evaluated, Vec<(String, Table)>)> {
    let Some(config) = &suite.classical else {
        return Ok((Vec::new(), Vec::new()));
    };
    let mut runs = Vec::new();
    for set in suite.classical_training_sets() {
        for sequence in &suite.sequences {
            for &feature in &config.features {
                let start = Instant::now();
                let run = pipeline::run(
                    &data.dataset,
                    feature,
                    &set.name,
                    &set.splits_for(sequence),
                    sequence,
                    config,
                    suite.seed,
                    cache,
                    quiet,
                )?;
                let log = out.join(format!(
                    "classical-{}-{}-{sequence}.csv",
                    feature.name().to_lowercase(),
                    set.name
                ));
                classical::log::write_csv(&run, &log)?;
                eprintln!(
                    "{} on {} / {sequence}: {} queries in {:.1} s, log {}",
                    feature.name(),
                    set.name,
                    run.queries.len(),
                    start.elapsed().as_secs_f64(),
                    log.display()
                );
                runs.push(run);
            }
        }
    }
    let mut table3s = Vec::new();
    for set in suite.classical_training_sets() {
        let of_set: Vec<_> = runs.iter().filter(|r| r.training_set == set.name).collect();
        println!(
            "\nTable 3: matches and inliers with the top-{} images retrieved from {}\n",
            config.top_k, set.name
        );
        let table = table3::build(&of_set, &suite.sequences);
        println!("{}", table.to_markdown());
        table3s.push((set.name.clone(), table));
    }
    println!(
        "\nRetrieval quality\n\n{}",
        accuracy::retrieval_markdown(&runs)
    );
    let mut evaluated = Vec::new();
    for run in &runs {
        // The stages are shared by the pose methods: their sum per query, averaged.
        let ms = run
            .queries
            .iter()
            .map(|q| {
                let t = &q.times;
                t.extract_ms + t.assign_ms + t.retrieve_ms + t.match_ms + t.ransac_ms + t.pose_ms
            })
            .sum::<f64>()
            / run.queries.len().max(1) as f64;
        for &method in &config.methods {
            let queries = classical_queries(run, method);
            let mut r = MethodResult::new(
                format!("{}/{}", method.name(), run.feature.name()),
                Family::Classical,
                run.training_set.clone(),
                run.sequence.clone(),
                &queries,
                &DEFAULT_THRESHOLDS,
            );
            r.inference_ms_per_image = (!run.queries.is_empty()).then_some(ms);
            evaluated.push((r, queries));
        }
    }
    let results: Vec<MethodResult> = evaluated.iter().map(|(r, _)| r.clone()).collect();
    println!("\nClassical pose accuracy (a query without a pose counts as an infinite error)\n");
    println!("{}", accuracy::to_markdown(&results));
    Ok((evaluated, table3s))
}

/// Every learned regressor on each of its training sets, evaluated on every sequence.
/// Augmented sets may start from the same regressor trained on another set (`init_from_set`).
fn run_learned(
    suite: &Suite,
    data: &PreparedData,
    cache: &Cache,
    quiet: bool,
) -> Result<Evaluated> {
    if suite.learned.is_empty() {
        return Ok(Vec::new());
    }
    let mut evaluated = Vec::new();
    let dataset = &data.dataset;
    // Seed 002's regressors learn the object's (x, y, z, theta) from the labels file.
    let labels: std::collections::HashMap<PathBuf, Target> =
        if suite.learned.iter().any(|l| l.is_xyztheta()) {
            learned::quadrotor_targets(&dataset.root)?
                .into_iter()
                .collect()
        } else {
            Default::default()
        };
    let pairs = |l: &LearnedConfig, splits: &[String]| -> Result<Vec<(PathBuf, Target)>> {
        let mut out = Vec::new();
        for split in splits {
            for f in dataset.split(split) {
                let path = dataset.image_path(f);
                let target = match l.is_xyztheta() {
                    true => labels
                        .get(&path)
                        .cloned()
                        .with_context(|| format!("no label for {}", path.display()))?,
                    false => Target::Pose(f.pose),
                };
                out.push((path, target));
            }
        }
        Ok(out)
    };
    let mut table = String::from(
        "| regressor | training set | sequence | median | mean | ≤0.5 m, 5° | ≤5 m, 10° | best epoch | val loss | train s | ms/img |\n|---|---|---|---|---|---:|---:|---:|---:|---:|---:|\n",
    );
    for l in &suite.learned {
        for set in suite.learned_training_sets(l) {
            for sequence in &suite.sequences {
                let mut config = l.clone();
                if let Some(init) = l.init_from_set.as_ref().filter(|init| **init != set.name) {
                    let init_set = suite
                        .training_sets
                        .iter()
                        .find(|t| &t.name == init)
                        .expect("checked by the suite");
                    let (_, _, _, dir) = learned::train_cached(
                        cache,
                        l,
                        &pairs(l, &init_set.splits_for(sequence))?,
                        quiet,
                    )?;
                    config.init_from = Some(dir.to_string_lossy().into_owned());
                }
                let start = Instant::now();
                let (model, log, _, _) = learned::train_cached(
                    cache,
                    &config,
                    &pairs(l, &set.splits_for(sequence))?,
                    quiet,
                )?;
                let train_s = log.epochs.iter().map(|e| e.seconds).sum::<f64>();
                let test = pairs(l, std::slice::from_ref(sequence))?;
                let images: Vec<PathBuf> = test.iter().map(|(p, _)| p.clone()).collect();
                let prediction = model.predict(&images, config.batch_size)?;
                let queries: Vec<QueryResult> = test
                    .iter()
                    .zip(&prediction.targets)
                    .map(|((path, gt), est)| {
                        let name = path.strip_prefix(&dataset.root).unwrap_or(path);
                        QueryResult::new(
                            name.to_string_lossy().into_owned(),
                            *gt,
                            Some(*est),
                            false,
                        )
                    })
                    .collect();
                let mut r = MethodResult::new(
                    l.name.clone(),
                    Family::Learned,
                    set.name.clone(),
                    sequence.clone(),
                    &queries,
                    &DEFAULT_THRESHOLDS,
                );
                r.training_seconds = Some(train_s);
                r.inference_ms_per_image =
                    Some(1e3 * (prediction.seconds_per_image + prediction.load_seconds_per_image));
                r.validation_loss = log
                    .epochs
                    .iter()
                    .find(|e| e.epoch == log.best_epoch)
                    .and_then(|e| e.val_loss);
                let pct = |m: f64, d: f64| 100.0 * r.within(m, d).unwrap_or(f64::NAN);
                let best = log.epochs.iter().find(|e| e.epoch == log.best_epoch);
                table += &format!(
                    "| {} | {} | {sequence} | {:.2} m, {:.2}° | {:.2} m, {:.2}° | {:.1}% | {:.1}% | {} | {:.4} | {train_s:.1} | {:.2} |\n",
                    l.name,
                    set.name,
                    r.all.median_position_m,
                    r.all.median_rotation_deg,
                    r.all.mean_position_m,
                    r.all.mean_rotation_deg,
                    pct(0.5, 5.0),
                    pct(5.0, 10.0),
                    log.best_epoch,
                    best.and_then(|e| e.val_loss).unwrap_or(f64::NAN),
                    r.inference_ms_per_image.unwrap_or(f64::NAN),
                );
                evaluated.push((r, queries));
                eprintln!(
                    "{} on {} / {sequence}: done in {:.1} s",
                    l.name,
                    set.name,
                    start.elapsed().as_secs_f64()
                );
            }
        }
    }
    println!(
        "\nLearned regressors (errors per query: position, rotation or 4-DoF angle)\n\n{table}"
    );
    Ok(evaluated)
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
    let name = out
        .file_name()
        .context("the output needs a folder name")?
        .to_string_lossy();
    let tmp = out.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    std::fs::create_dir_all(&tmp)?;
    let written = manifest::write(dataset, &tmp);
    if let Err(e) = written {
        let _ = std::fs::remove_dir_all(&tmp);
        return Err(e);
    }
    if out.exists() {
        std::fs::remove_dir(out)?;
    }
    std::fs::rename(&tmp, out).with_context(|| format!("moving the export into {}", out.display()))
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
