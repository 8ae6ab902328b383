//! Running a suite: its [`plan::Plan`] of jobs, run in dependency order with independent jobs
//! side by side (up to the number of cores), each job's output cached under a key of its
//! inputs so that a killed run resumes where it stopped; then the evaluation, results.json,
//! the report and the recording ([`finish`]). A shard runs a share of the jobs and writes
//! their outputs to a shard file, which `bench merge` gathers.

pub mod command;
pub mod finish;
pub mod plan;
pub mod prepare;
pub mod shard;

use std::collections::HashMap;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::{Deserialize, Serialize};

use crate::cache::Cache;
use crate::classical::pipeline::{self, ClassicalRun};
use crate::eval::QueryResult;
use crate::learned::{self, BackboneKind, TrainingLog};
use crate::run::prepare::PreparedData;
use crate::suite::Suite;
use plan::{JobKind, Keys, Plan, Status, labels};

/// One regressor on one training set, evaluated on one sequence.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LearnedRun {
    pub method: String,
    pub training_set: String,
    pub sequence: String,
    pub queries: Vec<QueryResult>,
    pub log: TrainingLog,
    /// Loading and network time per query image.
    pub ms_per_image: f64,
    /// Which repeat (0-based) of the regressor, and the seed it was trained with.
    #[serde(default)]
    pub repeat: usize,
    #[serde(default)]
    pub seed: u64,
}

/// What the jobs of a run (or a shard) produced, before evaluation.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Outcome {
    pub classical: Vec<ClassicalRun>,
    pub learned: Vec<LearnedRun>,
}

impl Outcome {
    /// Puts the runs in the suite's order (training sets, sequences, features; regressors
    /// as listed), so that a sharded run reports exactly as a whole one.
    pub fn sort_for(&mut self, suite: &Suite) {
        let pos = |list: &[String], x: &String| list.iter().position(|y| y == x);
        let sets: Vec<String> = suite.training_sets.iter().map(|t| t.name.clone()).collect();
        let features = suite
            .classical
            .as_ref()
            .map(|c| c.features.clone())
            .unwrap_or_default();
        self.classical.sort_by_key(|r| {
            (
                pos(&sets, &r.training_set),
                pos(&suite.sequences, &r.sequence),
                features.iter().position(|f| *f == r.feature),
            )
        });
        let names: Vec<String> = suite.learned.iter().map(|l| l.name.clone()).collect();
        self.learned.sort_by_key(|r| {
            (
                pos(&names, &r.method),
                pos(&sets, &r.training_set),
                pos(&suite.sequences, &r.sequence),
                r.repeat,
            )
        });
    }
}

/// What a finished job hands to the jobs after it.
enum Output {
    Done,
    Classical(Box<ClassicalRun>),
    Train { dir: PathBuf, log: TrainingLog },
    Predict(Box<LearnedRun>),
}

/// Runs the jobs in `selected` (the whole plan but the report when None) of a suite whose
/// data is prepared, `workers` at a time, and gathers their outputs in plan order.
pub fn run_jobs(
    suite: &Suite,
    data: &PreparedData,
    plan: &Plan,
    selected: Option<&std::collections::BTreeSet<usize>>,
    cache: &Cache,
    workers: usize,
    quiet: bool,
) -> Result<Outcome> {
    let dataset = &data.dataset;
    let keys = plan.keys(suite, dataset, cache)?;
    let status = keys.status(cache);
    let labels = labels(suite, dataset)?;
    let todo: Vec<usize> = (1..plan.jobs.len())
        .filter(|i| !matches!(plan.jobs[*i].kind, JobKind::Report))
        .filter(|i| selected.is_none_or(|s| s.contains(i)))
        .collect();
    let costs: Vec<f64> = (0..plan.jobs.len())
        .map(|i| match status[i] {
            Status::Cached => 0.2,
            _ => estimated_seconds(suite, data, &plan.jobs[i].kind),
        })
        .collect();
    let total: f64 = todo.iter().map(|&i| costs[i]).sum();

    // Bars on a terminal; a log (a file, a pipe, or --quiet) gets a line per finished job
    // with the overall ETA instead, so that it shows where a long run is.
    let bars = !quiet && std::io::stderr().is_terminal();
    let multi = MultiProgress::with_draw_target(match bars {
        false => ProgressDrawTarget::hidden(),
        true => ProgressDrawTarget::stderr(),
    });
    // In tenths of an estimated second, so that cached jobs (a fifth of one) count too.
    let tenths = |seconds: f64| (10.0 * seconds).round() as u64;
    let overall = multi.add(ProgressBar::new(tenths(total).max(1)));
    overall.set_style(
        ProgressStyle::with_template(
            "{prefix:>8} [{bar:30}] {msg} elapsed {elapsed_precise} ETA {eta_precise}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    overall.set_prefix("jobs");
    let cached = todo
        .iter()
        .filter(|&&i| status[i] == Status::Cached)
        .count();
    eprintln!(
        "{} jobs to do ({cached} cached), {workers} at a time",
        todo.len()
    );

    struct State {
        outputs: HashMap<usize, Output>,
        running: Vec<usize>,
        failed: Option<anyhow::Error>,
        done: usize,
        done_seconds: f64,
    }
    let state = Mutex::new(State {
        outputs: HashMap::from([(0, Output::Done)]),
        running: Vec::new(),
        failed: None,
        done: 0,
        done_seconds: 0.0,
    });
    let wake = Condvar::new();
    let n_todo = todo.len();
    overall.set_message(format!("0/{n_todo}"));

    std::thread::scope(|scope| {
        for _ in 0..workers.max(1) {
            scope.spawn(|| {
                loop {
                    let mut st = state.lock().expect("no worker panicked");
                    let next = loop {
                        if st.failed.is_some() {
                            return;
                        }
                        let ready = todo.iter().copied().find(|&i| {
                            !st.outputs.contains_key(&i)
                                && !st.running.contains(&i)
                                && plan.jobs[i].deps.iter().all(|d| st.outputs.contains_key(d))
                        });
                        match ready {
                            Some(i) => break i,
                            None if todo.iter().all(|i| st.outputs.contains_key(i)) => return,
                            None => st = wake.wait(st).expect("no worker panicked"),
                        }
                    };
                    st.running.push(next);
                    let inputs = JobInputs::gather(&st.outputs, &plan.jobs[next].kind);
                    drop(st);

                    let job = &plan.jobs[next];
                    let line = multi.insert_before(&overall, ProgressBar::new_spinner());
                    line.set_style(
                        ProgressStyle::with_template("{spinner} {msg} ({elapsed})")
                            .expect("valid template"),
                    );
                    line.set_message(format!("{} [{}]", job.name, status[next].label()));
                    line.enable_steady_tick(Duration::from_millis(200));
                    let start = Instant::now();
                    let result = run_job(suite, data, &keys, &labels, cache, &job.kind, inputs)
                        .with_context(|| format!("job {:?}", job.name));
                    line.finish_and_clear();
                    multi.remove(&line);

                    let mut st = state.lock().expect("no worker panicked");
                    st.running.retain(|&i| i != next);
                    match result {
                        Ok(out) => {
                            st.done += 1;
                            st.outputs.insert(next, out);
                            st.done_seconds += costs[next];
                            overall.set_position(tenths(st.done_seconds));
                            overall.set_message(format!("{}/{n_todo}", st.done));
                            let msg = format!(
                                "[{}/{n_todo}] {} ({}) in {:.1} s",
                                st.done,
                                job.name,
                                status[next].label(),
                                start.elapsed().as_secs_f64()
                            );
                            match bars {
                                false => eprintln!(
                                    "{msg}; {:.0}% of the estimated work done, {} elapsed, ETA {}",
                                    100.0 * overall.position() as f64
                                        / overall.length().unwrap_or(1).max(1) as f64,
                                    clock(overall.elapsed()),
                                    clock(overall.eta())
                                ),
                                true => multi.println(msg).unwrap_or(()),
                            }
                        }
                        Err(e) => st.failed = Some(e),
                    }
                    wake.notify_all();
                }
            });
        }
    });
    overall.finish_and_clear();
    let mut st = state.into_inner().expect("no worker panicked");
    if let Some(e) = st.failed {
        return Err(e.context(
            "the run stopped; what finished is cached, so running it again resumes from there",
        ));
    }
    let mut outcome = Outcome::default();
    for i in todo {
        match st.outputs.remove(&i) {
            Some(Output::Classical(run)) => outcome.classical.push(*run),
            Some(Output::Predict(run)) => outcome.learned.push(*run),
            _ => {}
        }
    }
    outcome.sort_for(suite);
    Ok(outcome)
}

/// `h:mm:ss`.
fn clock(d: Duration) -> String {
    let s = d.as_secs();
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

/// What a job takes from the jobs before it.
enum JobInputs {
    None,
    /// The checkpoint folder of the training it starts from.
    Init(PathBuf),
    /// The model and training log of its training.
    Model(PathBuf, TrainingLog),
}

impl JobInputs {
    fn gather(outputs: &HashMap<usize, Output>, kind: &JobKind) -> JobInputs {
        match kind {
            JobKind::Train { init: Some(i), .. } => match &outputs[i] {
                Output::Train { dir, .. } => JobInputs::Init(dir.clone()),
                _ => JobInputs::None,
            },
            JobKind::Predict { train, .. } => match &outputs[train] {
                Output::Train { dir, log } => JobInputs::Model(dir.clone(), log.clone()),
                _ => JobInputs::None,
            },
            _ => JobInputs::None,
        }
    }
}

/// Runs a job of kind `kind` through the cache.
fn run_job(
    suite: &Suite,
    data: &PreparedData,
    keys: &Keys,
    labels: &HashMap<PathBuf, learned::Target>,
    cache: &Cache,
    kind: &JobKind,
    inputs: JobInputs,
) -> Result<Output> {
    let dataset = &data.dataset;
    // Jobs run side by side: their own progress bars would fight over the terminal.
    let quiet = true;
    match kind {
        JobKind::Data | JobKind::Report => Ok(Output::Done),
        JobKind::Classical {
            feature,
            set,
            sequence,
        } => {
            let splits = suite
                .splits_of(set, sequence)
                .context("unknown training set")?;
            let config = suite.classical.as_ref().context("no [classical]")?;
            let run = pipeline::run_cached(
                dataset, *feature, set, &splits, sequence, config, suite.seed, cache, quiet,
            )?;
            Ok(Output::Classical(Box::new(run)))
        }
        JobKind::Train {
            learned: li,
            splits,
            repeat,
            ..
        } => {
            let init = match &inputs {
                JobInputs::Init(dir) => Some(dir.as_path()),
                _ => None,
            };
            let config = plan::train_config(suite, *li, *repeat, init);
            let pairs = learned::pairs(&config, dataset, labels, splits)?;
            let (_, log, _, dir) = learned::train_cached(cache, &config, &pairs, quiet)?;
            Ok(Output::Train { dir, log })
        }
        JobKind::Predict {
            learned: li,
            set,
            sequence,
            train,
            repeat,
        } => {
            let JobInputs::Model(dir, log) = inputs else {
                return Err(anyhow!("the training job gave no model"));
            };
            let l = &suite.learned[*li];
            let (_, train_key) = keys.stage_key[*train].clone().context("train key")?;
            let test = learned::pairs(l, dataset, labels, std::slice::from_ref(sequence))?;
            let splits = suite
                .splits_of(set, sequence)
                .context("unknown training set")?;
            let p = learned::predict_cached(
                cache,
                &train_key,
                &dir,
                &test,
                &dataset.root,
                l.batch_size,
                learned::query_cameras(dataset, &splits, sequence),
            )?;
            let queries = p
                .queries
                .into_iter()
                .map(|q| QueryResult::new(q.image, q.truth, Some(q.estimate), false))
                .collect();
            Ok(Output::Predict(Box::new(LearnedRun {
                method: l.name.clone(),
                training_set: set.clone(),
                sequence: sequence.clone(),
                queries,
                log,
                ms_per_image: p.ms_per_image,
                repeat: *repeat,
                seed: l.repeat(*repeat).seed,
            })))
        }
    }
}

/// A rough duration of a job from nothing on one core of a 2-core machine, for the ETA: per
/// image and feature type for classical runs, per image, epoch, backbone and network size
/// for training. Calibrated on the atrium (features: SURF 229 s for the medium run's 852
/// training images and 145 queries; training: images x epochs per second below).
fn estimated_seconds(suite: &Suite, data: &PreparedData, kind: &JobKind) -> f64 {
    let count = |splits: &[String]| -> f64 {
        splits
            .iter()
            .map(|s| data.dataset.split(s).count())
            .sum::<usize>() as f64
    };
    let pixels = (data.dataset.camera.width * data.dataset.camera.height) as f64 / (640.0 * 480.0);
    match kind {
        JobKind::Classical {
            feature,
            set,
            sequence,
        } => {
            let splits = suite.splits_of(set, sequence).unwrap_or_default();
            let per_image = match feature {
                pipeline::FeatureKind::Orb => 0.025,
                pipeline::FeatureKind::Surf => 0.1,
                pipeline::FeatureKind::Sift => 0.25,
            };
            pixels * (count(&splits) * per_image + count(std::slice::from_ref(sequence)) * 1.0)
        }
        JobKind::Train {
            learned: li,
            splits,
            init,
            ..
        } => {
            let l = &suite.learned[*li];
            let size = (l.input[0] * l.input[1]) as f64 / (64.0 * 48.0) * (l.width / 0.25).powi(2);
            let epochs = match init {
                Some(_) => l.fine_tuned().epochs,
                None => l.epochs,
            };
            // Training images per second at width 0.25 and 64 x 48 (measured in the suites).
            let rate = match l.backbone {
                BackboneKind::Vgg16 => 28.0,
                BackboneKind::Resnet18 => 90.0,
                BackboneKind::Resnet34 => 50.0,
                BackboneKind::Resnet50 => 45.0,
                BackboneKind::Resnet50Cbam => 40.0,
                BackboneKind::Mobilenetv2 | BackboneKind::Mnasnet => 200.0,
                BackboneKind::Squeezeposenet | BackboneKind::Squeezenet => 400.0,
            };
            count(splits) * epochs as f64 * size / rate
        }
        JobKind::Predict { sequence, .. } => 0.5 + count(std::slice::from_ref(sequence)) * 0.005,
        JobKind::Data | JobKind::Report => 1.0,
    }
}
