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
use locbench::eval::median;
use locbench::geometry::Pose;
use locbench::learned::{self, LearnedConfig, Target};
use locbench::report::{accuracy, table1, table3};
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
    /// Run a suite: prepare its data and print Table 1.
    Run { suite: PathBuf },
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

#[derive(Clone, Copy, ValueEnum)]
enum ExportFormat {
    Manifest,
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = run(cli) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn run(cli: Cli) -> Result<()> {
    let cache = Cache::from_env();
    let full_run = matches!(cli.command, Command::Run { .. });
    match cli.command {
        Command::Run { suite } | Command::Data(DataCommand::Generate { suite }) => {
            let suite = Suite::load(&suite)?;
            let data = prepare_reporting(&suite, &cache, cli.quiet)?;
            println!(
                "\nTable 1: {} ({} images)\n",
                suite.name,
                data.dataset.frames.len()
            );
            println!("{}", table1::build(&suite, &data).to_markdown());
            if full_run {
                run_classical(&suite, &data, &cache, cli.quiet)?;
                run_learned(&suite, &data, &cache, cli.quiet)?;
            }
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
    Ok(())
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

/// The classical pipeline for every feature type, training set and sequence: per-query
/// logs under `reports/<suite>/`, Table 3 and the pose accuracy of each method.
fn run_classical(suite: &Suite, data: &PreparedData, cache: &Cache, quiet: bool) -> Result<()> {
    let Some(config) = &suite.classical else {
        return Ok(());
    };
    let out = PathBuf::from("reports").join(&suite.name);
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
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
    for set in suite.classical_training_sets() {
        let of_set: Vec<_> = runs.iter().filter(|r| r.training_set == set.name).collect();
        println!(
            "\nTable 3: matches and inliers with the top-{} images retrieved from {}\n",
            config.top_k, set.name
        );
        println!("{}", table3::to_markdown(&of_set, &suite.sequences));
    }
    println!(
        "\nRetrieval quality\n\n{}",
        accuracy::retrieval_markdown(&runs)
    );
    println!("\nClassical pose accuracy (a query without a pose counts as an infinite error)\n");
    println!("{}", accuracy::to_markdown(&runs, &config.methods));
    Ok(())
}

/// Every learned regressor on each of its training sets, evaluated on every sequence.
/// Augmented sets may start from the same regressor trained on another set (`init_from_set`).
fn run_learned(suite: &Suite, data: &PreparedData, cache: &Cache, quiet: bool) -> Result<()> {
    if suite.learned.is_empty() {
        return Ok(());
    }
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
                let errors: Vec<(f64, f64)> = test
                    .iter()
                    .zip(&prediction.targets)
                    .map(|((_, gt), est)| learned::target_errors(gt, est))
                    .collect();
                let within = |m: f64, d: f64| {
                    100.0 * errors.iter().filter(|e| e.0 <= m && e.1 <= d).count() as f64
                        / errors.len().max(1) as f64
                };
                let pos: Vec<f64> = errors.iter().map(|e| e.0).collect();
                let rot: Vec<f64> = errors.iter().map(|e| e.1).collect();
                let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
                let best = log.epochs.iter().find(|e| e.epoch == log.best_epoch);
                table += &format!(
                    "| {} | {} | {sequence} | {:.2} m, {:.2}° | {:.2} m, {:.2}° | {:.1}% | {:.1}% | {} | {:.4} | {train_s:.1} | {:.2} |\n",
                    l.name,
                    set.name,
                    median(&pos).unwrap_or(f64::NAN),
                    median(&rot).unwrap_or(f64::NAN),
                    mean(&pos),
                    mean(&rot),
                    within(0.5, 5.0),
                    within(5.0, 10.0),
                    log.best_epoch,
                    best.and_then(|e| e.val_loss).unwrap_or(f64::NAN),
                    1e3 * (prediction.seconds_per_image + prediction.load_seconds_per_image),
                );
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
    Ok(())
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
