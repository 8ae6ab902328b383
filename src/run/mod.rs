//! Running a suite: its [`plan::Plan`] of jobs, run in dependency order with independent jobs
//! side by side (up to the number of cores), each job's output cached under a key of its
//! inputs so that a killed run resumes where it stopped; then the evaluation, results.json,
//! the report and the recording ([`finish`]). A shard runs a share of the jobs and writes
//! their outputs to a shard file, which `bench merge` gathers.

pub mod command;
pub mod eta;
pub mod finish;
pub mod job;
pub mod plan;
pub mod prepare;
pub mod shard;

use std::collections::HashMap;
use std::io::IsTerminal;
use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::cache::Cache;
pub use crate::eval::outcome::{LearnedRun, Outcome};
use crate::run::prepare::PreparedData;
use crate::suite::Suite;
use eta::Eta;
use job::Output;
use plan::{JobKind, Plan, Status};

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
    let works = job::resolve(plan, suite, dataset, cache)?;
    let status = job::status_of(&works, cache);
    let todo = jobs_to_do(plan, selected);
    let to_run = todo
        .iter()
        .filter(|&&i| status[i] != Status::Cached)
        .count();
    let workers = workers.clamp(1, to_run.max(1));
    // Jobs side by side each run on a pool of their worker's own, with their share of the
    // threads: on one shared pool, two jobs took each other's threads unevenly (one ran at
    // three times its usual time while the other ran faster), so no job's time could be
    // foreseen, and a prediction took every thread from the training beside it.
    let threads_per_worker = (rayon::current_num_threads() / workers).max(1);
    let eta = eta_of(plan, &works, &status, &todo, dataset, workers);

    // Bars on a terminal; a log (a file, a pipe, or --quiet) gets a line per finished job
    // with the overall ETA instead, so that it shows where a long run is.
    let bars = !quiet && std::io::stderr().is_terminal();
    let multi = MultiProgress::with_draw_target(match bars {
        false => ProgressDrawTarget::hidden(),
        true => ProgressDrawTarget::stderr(),
    });
    let overall = multi.add(ProgressBar::new(todo.len().max(1) as u64));
    overall.set_style(
        ProgressStyle::with_template("{prefix:>8} [{bar:30}] {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    overall.set_prefix("jobs");
    let cached = todo.len() - to_run;
    eprintln!(
        "{} jobs to do ({cached} cached), {workers} at a time",
        todo.len()
    );

    struct State {
        outputs: HashMap<usize, Output>,
        running: Vec<usize>,
        failed: Option<anyhow::Error>,
        eta: Eta,
    }
    let state = Mutex::new(State {
        outputs: HashMap::from([(0, Output::Done)]),
        running: Vec::new(),
        failed: None,
        eta,
    });
    let wake = Condvar::new();
    let n_todo = todo.len();
    overall.set_message(format!("0/{n_todo}"));

    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                let own_pool = (workers > 1)
                    .then(|| {
                        rayon::ThreadPoolBuilder::new()
                            .num_threads(threads_per_worker)
                            .build()
                            .ok()
                    })
                    .flatten();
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
                    st.eta.start(next);
                    let model = match &plan.jobs[next].kind {
                        JobKind::Predict { train, .. } => job::model_from(&st.outputs, *train),
                        _ => None,
                    };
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
                    let run = || works[next].run(suite, dataset, cache, model);
                    let result = match &own_pool {
                        Some(pool) => pool.install(run),
                        None => run(),
                    }
                    .with_context(|| format!("job {:?}", job.name));
                    line.finish_and_clear();
                    multi.remove(&line);

                    let mut st = state.lock().expect("no worker panicked");
                    st.running.retain(|&i| i != next);
                    match result {
                        Ok(out) => {
                            st.outputs.insert(next, out);
                            st.eta.finish(next);
                            let done = st.eta.done();
                            let remaining = clock(st.eta.remaining());
                            overall.set_position(done as u64);
                            overall.set_message(format!(
                                "{done}/{n_todo} elapsed {} ETA {remaining}",
                                clock(st.eta.elapsed())
                            ));
                            let msg = format!(
                                "[{done}/{n_todo}] {} ({}) in {:.1} s",
                                job.name,
                                status[next].label(),
                                start.elapsed().as_secs_f64()
                            );
                            match bars {
                                false => eprintln!(
                                    "{msg}; {} elapsed, ETA {remaining}",
                                    clock(st.eta.elapsed()),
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

/// The jobs a run does: those in `selected` (every one when None), the data and the report
/// apart.
fn jobs_to_do(plan: &Plan, selected: Option<&std::collections::BTreeSet<usize>>) -> Vec<usize> {
    (1..plan.jobs.len())
        .filter(|i| !matches!(plan.jobs[*i].kind, JobKind::Report))
        .filter(|i| selected.is_none_or(|s| s.contains(i)))
        .collect()
}

/// The ETA of jobs `todo` of a plan, before any has run: each job's estimate, or a moment
/// for one in the cache.
fn eta_of(
    plan: &Plan,
    works: &[job::Work],
    status: &[Status],
    todo: &[usize],
    dataset: &crate::data::Dataset,
    workers: usize,
) -> Eta {
    let mut eta = Eta::new(workers);
    for &i in todo {
        let (class, seconds) = match status[i] {
            Status::Cached => ("cached".to_string(), 0.2),
            _ => (works[i].rate_class(), works[i].estimated_seconds(dataset)),
        };
        eta.add(i, class, seconds, &plan.jobs[i].deps);
    }
    eta
}

/// Jobs at a time when the user names none: one per core.
fn default_workers() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// `h:mm:ss`.
fn clock(d: Duration) -> String {
    let s = d.as_secs();
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}
