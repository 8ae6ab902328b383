//! A run's outcome (what its jobs produced) evaluated into per-method results: each classical
//! pose method per run, each regressor with its repeats, and the reference predictors on
//! every training set, each learned row then read against `mean-pose`.

use std::collections::HashMap;
use std::path::PathBuf;

use anyhow::Result;
use serde::{Deserialize, Serialize};

use super::{
    DEFAULT_THRESHOLDS, Family, MatchingCounts, MeanPoseRatio, MethodResult, QueryResult,
    RepeatFigures, classical_queries, reference,
};
use crate::classical::pipeline::{ClassicalRun, PoseMethod};
use crate::data::Dataset;
use crate::learned::{self, LearnedConfig, Target, TrainingLog};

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

/// Per-method results with their per-query results.
pub type Evaluated = Vec<(MethodResult, Vec<QueryResult>)>;

/// What the evaluation needs to know of a suite.
pub struct Protocol<'a> {
    /// The classical pose methods each classical run gives a row to.
    pub methods: &'a [PoseMethod],
    /// Those of them that read what a user lacks on this data (pnp-depth on rendered depth).
    pub oracles: &'a [PoseMethod],
    /// The regressors (their names, losses and lambda); the first one's targets are the
    /// reference predictors'.
    pub regressors: &'a [LearnedConfig],
    /// The training sets the reference predictors answer from, each with its splits per
    /// sequence (in the order of `sequences`).
    pub reference_sets: Vec<(String, Vec<Vec<String>>)>,
    pub sequences: &'a [String],
    /// Seed 002's (x, y, z, theta) labels by image, when a regressor learns them.
    pub labels: &'a HashMap<PathBuf, Target>,
}

/// Each classical pose method's and each regressor's results, in plan order, then the
/// reference predictors' per training set and sequence (with each learned row's ratio to
/// `mean-pose`).
pub fn evaluate(protocol: &Protocol, dataset: &Dataset, outcome: &Outcome) -> Result<Evaluated> {
    let mut evaluated = Vec::new();
    let methods = protocol.methods;
    for run in &outcome.classical {
        // The stages are shared by the pose methods: their sum per query, averaged (the
        // ground truth's verdict on the matches is no part of localizing).
        let ms = run
            .queries
            .iter()
            .map(|q| {
                let t = &q.times;
                t.extract_ms + t.assign_ms + t.retrieve_ms + t.match_ms + t.ransac_ms + t.pose_ms
            })
            .sum::<f64>()
            / run.queries.len().max(1) as f64;
        for &method in methods {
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
            r.matching = Some(MatchingCounts::of(run));
            r.oracle = protocol.oracles.contains(&method);
            evaluated.push((r, queries));
        }
    }
    // A learned row is its first repeat's network; the others add their figures to it.
    let learned_result = |l: &LearnedRun| {
        let mut r = MethodResult::new(
            l.method.clone(),
            Family::Learned,
            l.training_set.clone(),
            l.sequence.clone(),
            &l.queries,
            &DEFAULT_THRESHOLDS,
        );
        r.training_seconds = Some(l.log.epochs.iter().map(|e| e.seconds).sum());
        r.inference_ms_per_image = Some(l.ms_per_image);
        r.validation_loss = l
            .log
            .epochs
            .iter()
            .find(|e| e.epoch == l.log.best_epoch)
            .and_then(|e| e.val_loss);
        let config = protocol.regressors.iter().find(|c| c.name == l.method);
        let losses: Option<Vec<f64>> = config.and_then(|c| {
            l.queries
                .iter()
                .map(|q| {
                    let est = q.estimate.as_ref()?;
                    learned::xyztheta_loss(c.loss, c.lambda, &q.ground_truth, est)
                })
                .collect()
        });
        r.test_loss = losses
            .filter(|v| !v.is_empty())
            .map(|v| v.iter().sum::<f64>() / v.len() as f64);
        r
    };
    for l in outcome.learned.iter().filter(|l| l.repeat == 0) {
        let repeats: Vec<RepeatFigures> = outcome
            .learned
            .iter()
            .filter(|o| {
                o.method == l.method && o.training_set == l.training_set && o.sequence == l.sequence
            })
            .map(|o| RepeatFigures::of(o.seed, &learned_result(o)))
            .collect();
        let r = learned_result(l).with_repeats(repeats);
        evaluated.push((r, l.queries.clone()));
    }
    evaluated.extend(references(protocol, dataset)?);
    let all: Vec<MethodResult> = evaluated.iter().map(|(r, _)| r.clone()).collect();
    for (r, _) in &mut evaluated {
        if r.family == Family::Learned {
            r.mean_pose_ratio =
                reference::ratio_to_mean_pose(r, &all).map(|(position, rotation)| MeanPoseRatio {
                    position,
                    rotation,
                    not_learned: reference::not_learned(position),
                });
        }
    }
    Ok(evaluated)
}

/// `mean-pose` and `nearest-training-pose` for each of the protocol's reference sets and
/// each sequence, on the
/// targets the regressors learn (poses, or seed 002's (x, y, z, theta)).
fn references(protocol: &Protocol, dataset: &Dataset) -> Result<Evaluated> {
    let kind = protocol.regressors.first().cloned().unwrap_or_default();
    let mut out = Vec::new();
    for (set, per_sequence) in &protocol.reference_sets {
        for (sequence, splits) in protocol.sequences.iter().zip(per_sequence) {
            let targets =
                |splits: &[String]| learned::pairs(&kind, dataset, protocol.labels, splits);
            let train: Vec<_> = targets(splits)?.into_iter().map(|(_, t)| t).collect();
            let test: Vec<(String, _)> = targets(std::slice::from_ref(sequence))?
                .into_iter()
                .map(|(path, t)| {
                    let name = path.strip_prefix(&dataset.root).unwrap_or(&path);
                    (name.to_string_lossy().into_owned(), t)
                })
                .collect();
            for (name, queries) in reference::reference_queries(&train, &test) {
                let r = MethodResult::new(
                    name.to_string(),
                    Family::Reference,
                    set.clone(),
                    sequence.clone(),
                    &queries,
                    &DEFAULT_THRESHOLDS,
                );
                out.push((r, queries));
            }
        }
    }
    Ok(out)
}
