//! `bench`: the locbench command line.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, Parser, Subcommand, ValueEnum};

use locbench::cache::Cache;
use locbench::data::import::{Format, ImportOptions, import};
use locbench::eval::submission::SubmissionFormat;
use locbench::run::command::{
    AfterRun, ToleranceFlags, accept, compare_files, export, export_results, generate,
    import_estimates, merge, print_plan, run_suite,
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
        #[arg(long, value_parser = shard::parse)]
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
    /// Write a run's estimates for other tools: one file per method, training set and
    /// sequence (`ltvl`: the visual localization benchmark's `name qw qx qy qz tx ty tz`,
    /// world-to-camera, queries without an estimate left out; `kapture`: a kapture with
    /// records_camera.txt and trajectories.txt).
    Export {
        results: PathBuf,
        #[arg(long, value_enum)]
        format: SubmissionArg,
        out: PathBuf,
    },
    /// Add another tool's estimates (a `name qw qx qy qz tx ty tz` file, world-to-camera) to a
    /// run's results.json as a row of family `external`, evaluated against the ground truth
    /// of the sequence's other rows.
    ImportEstimates {
        file: PathBuf,
        #[arg(long, value_enum)]
        format: EstimatesArg,
        /// The row's name in the tables.
        #[arg(long)]
        method: String,
        /// The run's results.json.
        #[arg(long)]
        results: PathBuf,
        /// The training set the row stands in (default: the run's only one).
        #[arg(long)]
        training_set: Option<String>,
        /// The sequence the estimates are of (default: the run's only one).
        #[arg(long)]
        sequence: Option<String>,
    },
    /// Generate, import and export data sets.
    #[command(subcommand)]
    Data(DataCommand),
}

#[derive(Clone, Copy, ValueEnum)]
enum EstimatesArg {
    Ltvl,
}

#[derive(Clone, Copy, ValueEnum)]
enum SubmissionArg {
    Ltvl,
    Kapture,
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
        #[command(flatten)]
        options: ImportFlags,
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
        #[command(flatten)]
        options: ImportFlags,
    },
}

/// What an importer cannot find in the data itself.
#[derive(Args)]
struct ImportFlags {
    /// Focal length in pixels (Cambridge Landmarks without reconstruction.nvm).
    #[arg(long)]
    focal: Option<f64>,
    /// COLMAP: every Nth image in name order is a query (split `test`), the NeRF convention.
    #[arg(long)]
    test_every: Option<usize>,
    /// COLMAP: a file naming the query images, relative to the data set folder.
    #[arg(long)]
    test_list: Option<PathBuf>,
}

impl ImportFlags {
    fn options(self) -> ImportOptions {
        ImportOptions {
            focal: self.focal,
            test_every: self.test_every,
            test_list: self.test_list,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum ExportFormat {
    Manifest,
}

fn main() {
    std::process::exit(run(Cli::parse()).unwrap_or_else(|e| {
        eprintln!("error: {e:#}");
        1
    }));
}

/// The exit status: 0, or a comparison's (see `Verdict::exit_code`).
fn run(cli: Cli) -> Result<i32> {
    let cache = Cache::from_env();
    match cli.command {
        Command::Data(DataCommand::Generate { suite }) => {
            generate(&Suite::load(&suite)?, &cache, cli.quiet)?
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
            suite.set_repeats(repeats)?;
            let after = after.resolve(&suite);
            return run_suite(&suite, &cache, &reports, shard, jobs, cli.quiet, &after);
        }
        Command::Merge {
            suite,
            reports,
            after,
        } => {
            let suite = Suite::load(&suite)?;
            return merge(&suite, &reports, &cache, cli.quiet, &after.resolve(&suite));
        }
        Command::Plan { suite } => print_plan(&Suite::load(&suite)?, &cache)?,
        Command::Compare {
            baseline,
            new,
            suite,
            across_suites,
            tolerances,
        } => {
            let suite_tol = suite
                .map(|s| Suite::load(&s))
                .transpose()?
                .and_then(|s| s.compare);
            return compare_files(&baseline, &new, &tolerances.apply(suite_tol), across_suites);
        }
        Command::Export {
            results,
            format,
            out,
        } => {
            let format = match format {
                SubmissionArg::Ltvl => SubmissionFormat::Ltvl,
                SubmissionArg::Kapture => SubmissionFormat::Kapture,
            };
            export_results(&results, format, &out)?
        }
        Command::ImportEstimates {
            file,
            format: EstimatesArg::Ltvl,
            method,
            results,
            training_set,
            sequence,
        } => import_estimates(
            &results,
            &file,
            &method,
            training_set.as_deref(),
            sequence.as_deref(),
        )?,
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
            options,
        }) => print!("{}", import(format, &path, &options.options())?.summary()),
        Command::Data(DataCommand::Export {
            source,
            to: ExportFormat::Manifest,
            out,
            format,
            options,
        }) => export(
            &source,
            format.map(|f| (f, options.options())),
            &out,
            &cache,
            cli.quiet,
        )?,
    }
    Ok(0)
}
