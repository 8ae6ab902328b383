//! A suite as a plan of jobs: the data, one classical run per feature type, training set and
//! sequence, one training per regressor and distinct list of splits, one prediction per
//! regressor, training set and sequence, and the report. Jobs name the jobs they need; the
//! order of the list is a valid order to run them in.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use anyhow::Result;

use crate::cache::Cache;
use crate::classical::pipeline::{self, FeatureKind};
use crate::data::Dataset;
use crate::learned::{self, LearnedConfig, Target};
use crate::run::prepare::{self, PreparedData};
use crate::suite::Suite;

#[derive(Debug, Clone, PartialEq)]
pub enum JobKind {
    /// Generate (or find cached, or import) the suite's data.
    Data,
    Classical {
        feature: FeatureKind,
        set: String,
        sequence: String,
    },
    /// Train repeat `repeat` (0-based; its seed is the regressor's plus `repeat`) of
    /// `suite.learned[learned]` on `splits`; `init` is the training job whose weights it
    /// starts from (the same repeat on the set named by `init_from_set`).
    Train {
        learned: usize,
        set: String,
        splits: Vec<String>,
        init: Option<usize>,
        repeat: usize,
    },
    /// Predict `sequence` with the model of job `train` and evaluate it.
    Predict {
        learned: usize,
        set: String,
        sequence: String,
        train: usize,
        repeat: usize,
    },
    /// Evaluate everything, write results.json, tables, figures, report and recordings.
    Report,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    pub name: String,
    pub kind: JobKind,
    /// Indices of the jobs this one needs, all before it in the plan.
    pub deps: Vec<usize>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub jobs: Vec<Job>,
}

/// Where a job's output stands before a run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Status {
    Cached,
    ToRun,
    /// Its key needs the data, which is not there yet.
    AfterData,
    /// The report and imported data: always (re)done, cheaply.
    Always,
}

impl Status {
    pub fn label(&self) -> &'static str {
        match self {
            Status::Cached => "cached",
            Status::ToRun => "to run",
            Status::AfterData => "to run (after the data)",
            Status::Always => "always",
        }
    }
}

impl Plan {
    pub fn new(suite: &Suite) -> Plan {
        let mut jobs = vec![Job {
            name: "data".into(),
            kind: JobKind::Data,
            deps: vec![],
        }];
        if let Some(c) = &suite.classical {
            for set in suite.classical_training_sets() {
                for sequence in &suite.sequences {
                    for &feature in &c.features {
                        jobs.push(Job {
                            name: format!("classical {} {} {sequence}", feature.name(), set.name),
                            kind: JobKind::Classical {
                                feature,
                                set: set.name.clone(),
                                sequence: sequence.clone(),
                            },
                            deps: vec![0],
                        });
                    }
                }
            }
        }
        for (li, l) in suite.learned.iter().enumerate() {
            let mut sets = suite.learned_training_sets(l);
            // The set others start from trains first.
            sets.sort_by_key(|s| Some(&s.name) != l.init_from_set.as_ref());
            let mut trains: Vec<(Vec<String>, usize, usize)> = Vec::new();
            let mut predicts = Vec::new();
            for repeat in 0..l.repeats {
                let tag = match l.repeats {
                    1 => String::new(),
                    n => format!(" [repeat {}/{n}]", repeat + 1),
                };
                for set in &sets {
                    for sequence in &suite.sequences {
                        let splits = set.splits_for(sequence);
                        let trained = |s: &[String]| {
                            trains
                                .iter()
                                .find(|(sp, r, _)| sp == s && *r == repeat)
                                .map(|(_, _, j)| *j)
                        };
                        let init = l
                            .init_from_set
                            .as_ref()
                            .filter(|init| **init != set.name)
                            .and_then(|init| suite.splits_of(init, sequence))
                            .and_then(|s| trained(&s));
                        let train = match trained(&splits) {
                            Some(j) => j,
                            None => {
                                let per_sequence =
                                    set.splits.iter().any(|s| s.contains("{sequence}"));
                                let name = match per_sequence {
                                    true => {
                                        format!("train {} {} ({sequence}){tag}", l.name, set.name)
                                    }
                                    false => format!("train {} {}{tag}", l.name, set.name),
                                };
                                jobs.push(Job {
                                    name,
                                    kind: JobKind::Train {
                                        learned: li,
                                        set: set.name.clone(),
                                        splits: splits.clone(),
                                        init,
                                        repeat,
                                    },
                                    deps: std::iter::once(0).chain(init).collect(),
                                });
                                trains.push((splits, repeat, jobs.len() - 1));
                                jobs.len() - 1
                            }
                        };
                        predicts.push(Job {
                            name: format!("predict {} {} {sequence}{tag}", l.name, set.name),
                            kind: JobKind::Predict {
                                learned: li,
                                set: set.name.clone(),
                                sequence: sequence.clone(),
                                train,
                                repeat,
                            },
                            deps: vec![0, train],
                        });
                    }
                }
            }
            jobs.extend(predicts);
        }
        let deps = (0..jobs.len()).collect();
        jobs.push(Job {
            name: "report".into(),
            kind: JobKind::Report,
            deps,
        });
        Plan { jobs }
    }

    /// The jobs shard `index` of `count` (1-based) runs: the work is dealt out round-robin
    /// in groups (a classical run; a training with its predictions), and every shard adds
    /// the data and the trainings its groups start from. The report is left to `bench merge`.
    pub fn shard(&self, index: usize, count: usize) -> BTreeSet<usize> {
        let mut groups: Vec<Vec<usize>> = Vec::new();
        for (i, job) in self.jobs.iter().enumerate() {
            match &job.kind {
                JobKind::Classical { .. } => groups.push(vec![i]),
                JobKind::Train { .. } => {
                    let mut g = vec![i];
                    g.extend(self.jobs.iter().enumerate().filter_map(|(k, j)| {
                        matches!(j.kind, JobKind::Predict { train, .. } if train == i).then_some(k)
                    }));
                    groups.push(g);
                }
                _ => {}
            }
        }
        let mut chosen: BTreeSet<usize> = groups
            .into_iter()
            .enumerate()
            .filter(|(g, _)| g % count == index - 1)
            .flat_map(|(_, g)| g)
            .collect();
        // Dependencies, transitively (they come before their dependents).
        for i in (0..self.jobs.len()).rev() {
            if chosen.contains(&i) {
                chosen.extend(self.jobs[i].deps.iter().copied());
            }
        }
        chosen
    }
}

/// The (x, y, z, theta) labels of seed 002's data, when a regressor of the suite learns them.
pub fn labels(
    suite: &Suite,
    dataset: &Dataset,
) -> Result<std::collections::HashMap<PathBuf, Target>> {
    Ok(match suite.learned.iter().any(|l| l.is_xyztheta()) {
        true => learned::quadrotor_targets(&dataset.root)?
            .into_iter()
            .collect(),
        false => Default::default(),
    })
}

/// Each job's cache stage and key.
#[derive(Debug, Clone)]
pub struct Keys {
    pub stage_key: Vec<Option<(&'static str, String)>>,
}

/// The config a training runs with: the suite's regressor `learned` for `repeat`, and when it
/// starts from another training's checkpoint `init`, fine-tuned from there.
pub fn train_config(
    suite: &Suite,
    learned: usize,
    repeat: usize,
    init: Option<&Path>,
) -> LearnedConfig {
    let config = suite.learned[learned].repeat(repeat);
    match init {
        None => config,
        Some(dir) => LearnedConfig {
            init_from: Some(dir.to_string_lossy().into_owned()),
            ..config.fine_tuned()
        },
    }
}

impl Plan {
    /// Every job's key, from the prepared data.
    pub fn keys(&self, suite: &Suite, dataset: &Dataset, cache: &Cache) -> Result<Keys> {
        let labels = labels(suite, dataset)?;
        let mut stage_key: Vec<Option<(&'static str, String)>> =
            Vec::with_capacity(self.jobs.len());
        for job in &self.jobs {
            let sk = match &job.kind {
                JobKind::Data => prepare::data_key(suite).map(|k| (prepare::STAGE, k)),
                JobKind::Classical {
                    feature,
                    set,
                    sequence,
                } => {
                    let splits = suite.splits_of(set, sequence).unwrap_or_default();
                    let config = suite.classical.as_ref().expect("classical job");
                    let key =
                        pipeline::run_key(dataset, *feature, &splits, sequence, config, suite.seed);
                    Some((pipeline::RUN_STAGE, key))
                }
                JobKind::Train {
                    learned: li,
                    splits,
                    init,
                    repeat,
                    ..
                } => {
                    let init_dir = init.map(|i| {
                        let (stage, key) = stage_key[i].clone().expect("train key");
                        cache.entry_path(stage, &key)
                    });
                    let config = train_config(suite, *li, *repeat, init_dir.as_deref());
                    let pairs = learned::pairs(&config, dataset, &labels, splits)?;
                    Some((learned::TRAIN_STAGE, learned::train_key(&config, &pairs)))
                }
                JobKind::Predict {
                    learned: li,
                    set,
                    sequence,
                    train,
                    ..
                } => {
                    let l = &suite.learned[*li];
                    let (_, train_key) = stage_key[*train].clone().expect("train key");
                    let test = learned::pairs(l, dataset, &labels, std::slice::from_ref(sequence))?;
                    let splits = suite.splits_of(set, sequence).unwrap_or_default();
                    let cameras = learned::query_cameras(dataset, &splits, sequence);
                    let key = learned::predict_key(&train_key, &test, l.batch_size, cameras);
                    Some((learned::PREDICT_STAGE, key))
                }
                JobKind::Report => None,
            };
            stage_key.push(sk);
        }
        Ok(Keys { stage_key })
    }

    /// What is cached already. Without the data (generated and not yet there), only the data
    /// job's status is known.
    pub fn status(
        &self,
        suite: &Suite,
        data: Option<&PreparedData>,
        cache: &Cache,
    ) -> Result<Vec<Status>> {
        let Some(data) = data else {
            let mut s = vec![Status::AfterData; self.jobs.len()];
            s[0] = Status::ToRun;
            *s.last_mut().expect("report") = Status::Always;
            return Ok(s);
        };
        Ok(self.keys(suite, &data.dataset, cache)?.status(cache))
    }
}

impl Keys {
    /// Each job's status: whether its entry is in the cache.
    pub fn status(&self, cache: &Cache) -> Vec<Status> {
        self.stage_key
            .iter()
            .map(|k| match k {
                Some((stage, key)) if cache.contains(stage, key) => Status::Cached,
                Some(_) => Status::ToRun,
                None => Status::Always,
            })
            .collect()
    }
}
