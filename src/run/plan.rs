//! A suite as a plan of jobs: the data, one classical run per feature type, training set and
//! sequence, one training per regressor and distinct list of splits, one prediction per
//! regressor, training set and sequence, and the report. Jobs name the jobs they need; the
//! order of the list is a valid order to run them in.

use std::collections::BTreeSet;
use std::path::PathBuf;

use anyhow::Result;

use crate::classical::pipeline::FeatureKind;
use crate::data::Dataset;
use crate::learned::{self, Target};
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
                // The job that builds a feature type's database on these splits: the jobs of
                // later sequences on the same splits wait for it in the queue, not on a worker.
                let mut builders: Vec<(FeatureKind, Vec<String>, usize)> = Vec::new();
                for sequence in &suite.sequences {
                    for &feature in &c.features {
                        let splits = set.splits_for(sequence);
                        let builder = builders
                            .iter()
                            .find(|(f, s, _)| *f == feature && *s == splits)
                            .map(|(_, _, j)| *j);
                        if builder.is_none() {
                            builders.push((feature, splits, jobs.len()));
                        }
                        jobs.push(Job {
                            name: format!("classical {} {} {sequence}", feature.name(), set.name),
                            kind: JobKind::Classical {
                                feature,
                                set: set.name.clone(),
                                sequence: sequence.clone(),
                            },
                            deps: std::iter::once(0).chain(builder).collect(),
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
    /// in groups (the classical runs on one database; a training with its predictions), and
    /// every shard adds the data and the trainings its groups start from. The report is left
    /// to `bench merge`.
    pub fn shard(&self, index: usize, count: usize) -> BTreeSet<usize> {
        let mut groups: Vec<Vec<usize>> = Vec::new();
        for (i, job) in self.jobs.iter().enumerate() {
            match &job.kind {
                // A classical run goes with the run that builds its database.
                JobKind::Classical { .. } => {
                    let builder = job
                        .deps
                        .iter()
                        .find(|&&d| matches!(self.jobs[d].kind, JobKind::Classical { .. }));
                    match builder.and_then(|d| groups.iter_mut().find(|g| g.contains(d))) {
                        Some(group) => group.push(i),
                        None => groups.push(vec![i]),
                    }
                }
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
