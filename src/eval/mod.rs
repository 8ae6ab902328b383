//! Evaluation: per-query results of every method, the statistics over them (one function
//! for classical and learned methods alike), `results.json` and the comparison of two runs.
//!
//! A query a method does not localize is counted, not dropped: its errors are infinite, so
//! that statistics "over all queries" punish failures, and the same statistics "over
//! localized queries" show how good the poses that were given are.

pub mod compare;
pub mod outcome;
pub mod reference;
pub mod results;
pub mod significance;
pub mod submission;

use serde::{Deserialize, Serialize};

use crate::classical::pipeline::{ClassicalRun, PoseMethod};
use crate::classical::truth::{OVERLAP_SHARE, PairTruth};
use crate::learned::Target;
use crate::stats::{mean, median, percentile};

/// Position and rotation thresholds that tables and results report the share of queries
/// within, by default: (0.25 m, 2°), (0.5 m, 5°), (5 m, 10°).
pub const DEFAULT_THRESHOLDS: [(f64, f64); 3] = [(0.25, 2.0), (0.5, 5.0), (5.0, 10.0)];

/// The threshold whose share of queries `bench compare` tracks.
pub const TRACKED_WITHIN: (f64, f64) = (0.5, 5.0);

/// One method's answer for one query, with its errors against the ground truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QueryResult {
    /// The query image (path relative to the data set root).
    pub query: String,
    /// A 6-DoF pose, or seed 002's object (x, y, z, theta).
    pub ground_truth: Target,
    /// None: not localized.
    pub estimate: Option<Target>,
    /// Metres; infinite when not localized.
    pub position_error_m: f64,
    /// Degrees (the yaw difference for (x, y, z, theta)); infinite when not localized.
    pub rotation_error_deg: f64,
    /// Whether the method itself gave the pose (a fallback does not count).
    pub localized: bool,
    /// Whether the pose came from the method's fallback (e.g. the top-1 retrieved pose).
    pub fallback: bool,
}

impl QueryResult {
    /// A result from an estimate (or none); the errors follow from the two targets.
    pub fn new(
        query: String,
        ground_truth: Target,
        estimate: Option<Target>,
        fallback: bool,
    ) -> Self {
        let (p, r) = match &estimate {
            Some(e) => crate::learned::target_errors(&ground_truth, e),
            None => (f64::INFINITY, f64::INFINITY),
        };
        let localized = estimate.is_some() && !fallback && p.is_finite() && r.is_finite();
        QueryResult {
            query,
            ground_truth,
            estimate,
            position_error_m: p,
            rotation_error_deg: r,
            localized,
            fallback,
        }
    }
}

/// The per-query results of one classical pose method in one run.
pub fn classical_queries(run: &ClassicalRun, method: PoseMethod) -> Vec<QueryResult> {
    run.queries
        .iter()
        .filter_map(|q| {
            let e = q.estimates.iter().find(|e| e.method == method)?;
            Some(QueryResult::new(
                q.image.clone(),
                Target::Pose(q.ground_truth),
                e.pose.map(Target::Pose),
                e.fallback,
            ))
        })
        .collect()
}

/// Whether a method is a classical pipeline or a learned regressor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Family {
    Classical,
    Learned,
    /// The reference predictors (`mean-pose`, `nearest-training-pose`), see [`reference`].
    Reference,
    /// Another tool's estimates, brought in with `bench import-estimates`.
    External,
}

/// Median, mean and 90th percentile of the position (m) and rotation (°) errors of a set of
/// queries. In JSON an infinite value is the string `"inf"` and an undefined one (no
/// queries) is `null`; see [`json_f64`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErrorStats {
    #[serde(with = "json_f64")]
    pub median_position_m: f64,
    #[serde(with = "json_f64")]
    pub mean_position_m: f64,
    #[serde(with = "json_f64")]
    pub p90_position_m: f64,
    #[serde(with = "json_f64")]
    pub median_rotation_deg: f64,
    #[serde(with = "json_f64")]
    pub mean_rotation_deg: f64,
    #[serde(with = "json_f64")]
    pub p90_rotation_deg: f64,
}

impl ErrorStats {
    /// NaN (undefined) for no values.
    pub fn of(errors: &[(f64, f64)]) -> Self {
        let pos: Vec<f64> = errors.iter().map(|e| e.0).collect();
        let rot: Vec<f64> = errors.iter().map(|e| e.1).collect();
        let or_nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
        ErrorStats {
            median_position_m: or_nan(median(&pos)),
            mean_position_m: or_nan(mean(&pos)),
            p90_position_m: or_nan(percentile(&pos, 90.0)),
            median_rotation_deg: or_nan(median(&rot)),
            mean_rotation_deg: or_nan(mean(&rot)),
            p90_rotation_deg: or_nan(percentile(&rot, 90.0)),
        }
    }
}

/// The share of queries within a position and a rotation threshold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Within {
    pub position_m: f64,
    pub rotation_deg: f64,
    /// 0 to 1, over all queries (failed ones are never within); null when there are none.
    #[serde(with = "json_f64")]
    pub fraction: f64,
}

/// The statistics of a list of per-query (position error, rotation error, localized):
/// the one function both families' numbers come from.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    pub queries: usize,
    pub localized: usize,
    /// Over all queries, as given (a failed query has infinite errors).
    pub all: ErrorStats,
    /// Over the localized queries only.
    pub localized_only: ErrorStats,
    pub within: Vec<Within>,
}

pub fn summarize(errors: &[(f64, f64, bool)], thresholds: &[(f64, f64)]) -> Summary {
    let all: Vec<(f64, f64)> = errors.iter().map(|e| (e.0, e.1)).collect();
    let loc: Vec<(f64, f64)> = errors.iter().filter(|e| e.2).map(|e| (e.0, e.1)).collect();
    let n = errors.len();
    Summary {
        queries: n,
        localized: loc.len(),
        all: ErrorStats::of(&all),
        localized_only: ErrorStats::of(&loc),
        within: thresholds
            .iter()
            .map(|&(m, d)| Within {
                position_m: m,
                rotation_deg: d,
                fraction: match n {
                    0 => f64::NAN,
                    _ => all.iter().filter(|e| e.0 <= m && e.1 <= d).count() as f64 / n as f64,
                },
            })
            .collect(),
    }
}

/// One method on one training set and evaluation sequence: what `results.json` lists.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MethodResult {
    /// `<pose method>/<features>` for classical methods (`pnp/SIFT`), the `[[learned]]`
    /// entry's name for learned ones.
    pub method: String,
    pub family: Family,
    pub training_set: String,
    pub sequence: String,
    /// The capture condition of a sweep's sequence (`medium@night` is the medium sequence
    /// at night), as its own column.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub condition: Option<String>,
    pub queries: usize,
    /// Queries the method itself localized.
    pub localized: usize,
    /// Queries whose pose came from the fallback.
    pub fallbacks: usize,
    /// Over all queries (failures infinite).
    pub all: ErrorStats,
    /// Over localized queries only.
    pub localized_only: ErrorStats,
    /// Share of all queries within each threshold.
    pub within: Vec<Within>,
    /// Seconds spent training (learned), None when not measured.
    pub training_seconds: Option<f64>,
    /// Milliseconds per query image at inference (learned: loading and network; classical:
    /// the sum of the pipeline's stages, shared by its pose methods).
    pub inference_ms_per_image: Option<f64>,
    /// The per-query CSV beside `results.json` (file name), when written.
    #[serde(default)]
    pub per_query_csv: Option<String>,
    /// Learned: the validation loss of the kept (best) epoch, when there was a validation
    /// split.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation_loss: Option<f64>,
    /// Learned, 4-DoF targets: the training loss (its kind and lambda) averaged over the
    /// evaluation sequence's queries, as seed 002's Table I reports it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_loss: Option<f64>,
    /// Every query's errors in query order: what `bench compare` pairs between two runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub errors: Option<QueryErrors>,
    /// Learned, with `repeats` > 1: one entry per trained network (seed), the first being
    /// the network whose figures the row shows.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub repeats: Vec<RepeatFigures>,
    /// Mean and standard deviation of the tracked figures over `repeats`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repeat_spread: Option<RepeatSpread>,
    /// Learned: the median errors over `mean-pose`'s on the same set and sequence.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_pose_ratio: Option<MeanPoseRatio>,
    /// Classical: seed 001's Table 3 figures of the run the pose came from (shared by the
    /// pose methods of one feature type, training set and sequence).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub matching: Option<MatchingCounts>,
    /// The method reads what a user does not have (pnp-depth on rendered, exact depth): it
    /// is tracked and compared as any other, but never named the best of its family.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub oracle: bool,
}

/// Ratio-test matches and RANSAC inliers between each query and its retrieved training
/// images (seed 001's Table 3): the largest and the average over all (query, retrieved
/// image) pairs of a classical run. On data with depth images, also what the ground truth
/// says of them (`classical::truth`): the average right matches and right inliers per pair,
/// the share of the inliers that are right, and the share of retrieved images that see what
/// the query sees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MatchingCounts {
    pub matches_max: usize,
    pub matches_avg: f64,
    pub inliers_max: usize,
    pub inliers_avg: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub right_matches_avg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub right_inliers_avg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub right_inlier_share: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub overlap_share: Option<f64>,
}

impl MatchingCounts {
    pub fn of(run: &ClassicalRun) -> Self {
        let matches: Vec<usize> = run
            .queries
            .iter()
            .flat_map(|q| q.matches.iter().copied())
            .collect();
        let inliers: Vec<usize> = run
            .queries
            .iter()
            .flat_map(|q| q.inliers.iter().copied())
            .collect();
        let avg = |v: &[usize]| v.iter().sum::<usize>() as f64 / v.len().max(1) as f64;
        // The truth counts only where every query has it.
        let truth: Option<Vec<&PairTruth>> = run
            .queries
            .iter()
            .map(|q| q.truth.as_ref())
            .collect::<Option<Vec<_>>>()
            .map(|t| t.into_iter().flatten().collect());
        let truth = truth.filter(|t| !t.is_empty());
        let right_matches: Option<Vec<usize>> = truth
            .as_ref()
            .map(|t| t.iter().map(|p| p.right_matches).collect());
        let right: Option<Vec<usize>> = truth
            .as_ref()
            .map(|t| t.iter().map(|p| p.right_inliers).collect());
        let all_inliers: usize = inliers.iter().sum();
        MatchingCounts {
            matches_max: matches.iter().copied().max().unwrap_or(0),
            matches_avg: avg(&matches),
            inliers_max: inliers.iter().copied().max().unwrap_or(0),
            inliers_avg: avg(&inliers),
            right_matches_avg: right_matches.as_deref().map(avg),
            right_inliers_avg: right.as_deref().map(avg),
            right_inlier_share: right
                .as_ref()
                .filter(|_| all_inliers > 0)
                .map(|r| r.iter().sum::<usize>() as f64 / all_inliers as f64),
            overlap_share: truth.as_ref().map(|t| {
                let seen = t.iter().filter(|p| p.overlap >= OVERLAP_SHARE).count();
                seen as f64 / t.len() as f64
            }),
        }
    }

    /// Share of the ratio-test matches that RANSAC keeps.
    pub fn surviving_share(&self) -> f64 {
        if self.matches_avg > 0.0 {
            self.inliers_avg / self.matches_avg
        } else {
            0.0
        }
    }
}

/// A learned row against predicting the mean pose: its median errors over mean-pose's (1:
/// no better than the mean; above `1 - reference::NOT_LEARNED_MARGIN` in position: flagged).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeanPoseRatio {
    #[serde(with = "json_f64")]
    pub position: f64,
    #[serde(with = "json_f64")]
    pub rotation: f64,
    /// Not at least `NOT_LEARNED_MARGIN` better than mean-pose in position.
    pub not_learned: bool,
}

/// Per-query errors of a row, in query order, and a hash of the query names so that two
/// runs are only paired query by query when they evaluated the same queries. The errors are
/// kept to [`POSITION_STEP_M`] and [`ROTATION_STEP_DEG`], ten times finer than the smallest
/// tolerances (`bench compare`'s 0.01 m and 0.1 degrees), and written as whole numbers of
/// those steps (`position_mm`, `rotation_cdeg`), so that a baseline stays small and a rerun
/// from the cache reads back identical. Older files, with metres and degrees
/// (`position_m`, `rotation_deg`), read to the same values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "QueryErrorsFile", into = "QueryErrorsFile")]
pub struct QueryErrors {
    pub queries_hash: String,
    pub position_m: Vec<f64>,
    pub rotation_deg: Vec<f64>,
}

/// The resolution of stored per-query position errors: 1 mm.
pub const POSITION_STEP_M: f64 = 1e-3;
/// The resolution of stored per-query rotation errors: 0.01 degrees.
pub const ROTATION_STEP_DEG: f64 = 1e-2;

/// `v` to a multiple of `step` (a power of ten; infinities and NaN as they are), divided by
/// the exact inverse, so that the value prints as its few decimals.
pub fn round_to(v: f64, step: f64) -> f64 {
    let per_unit = step.recip().round();
    match v.is_finite() {
        true => (v * per_unit).round() / per_unit,
        false => v,
    }
}

/// [`QueryErrors`] as written: whole steps, or (older files) metres and degrees.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct QueryErrorsFile {
    queries_hash: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    position_mm: Option<Vec<Steps>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rotation_cdeg: Option<Vec<Steps>>,
    #[serde(
        default,
        skip_serializing,
        deserialize_with = "json_f64::vec::deserialize_some"
    )]
    position_m: Option<Vec<f64>>,
    #[serde(
        default,
        skip_serializing,
        deserialize_with = "json_f64::vec::deserialize_some"
    )]
    rotation_deg: Option<Vec<f64>>,
}

/// A whole number of steps, or a non-finite value as [`json_f64`] writes it.
#[derive(Clone, Copy, Serialize, Deserialize)]
#[serde(untagged)]
enum Steps {
    Whole(i64),
    Other(#[serde(with = "json_f64")] f64),
}

impl Steps {
    fn of(v: f64, step: f64) -> Steps {
        match v.is_finite() {
            true => Steps::Whole((v * step.recip().round()).round() as i64),
            false => Steps::Other(v),
        }
    }

    /// The value, exactly as [`round_to`] gives it.
    fn value(self, step: f64) -> f64 {
        match self {
            Steps::Whole(n) => n as f64 / step.recip().round(),
            Steps::Other(v) => round_to(v, step),
        }
    }
}

impl From<QueryErrors> for QueryErrorsFile {
    fn from(e: QueryErrors) -> Self {
        let steps = |v: &[f64], step| Some(v.iter().map(|&x| Steps::of(x, step)).collect());
        QueryErrorsFile {
            position_mm: steps(&e.position_m, POSITION_STEP_M),
            rotation_cdeg: steps(&e.rotation_deg, ROTATION_STEP_DEG),
            queries_hash: e.queries_hash,
            position_m: None,
            rotation_deg: None,
        }
    }
}

impl TryFrom<QueryErrorsFile> for QueryErrors {
    type Error = String;

    fn try_from(f: QueryErrorsFile) -> Result<Self, String> {
        let read = |steps: Option<Vec<Steps>>, old: Option<Vec<f64>>, step, names: &str| match (
            steps, old,
        ) {
            (Some(s), None) => Ok(s.into_iter().map(|x| x.value(step)).collect()),
            (None, Some(v)) => Ok(v.into_iter().map(|x| round_to(x, step)).collect()),
            _ => Err(format!("errors: expected exactly one of {names}")),
        };
        Ok(QueryErrors {
            position_m: read(
                f.position_mm,
                f.position_m,
                POSITION_STEP_M,
                "position_mm, position_m",
            )?,
            rotation_deg: read(
                f.rotation_cdeg,
                f.rotation_deg,
                ROTATION_STEP_DEG,
                "rotation_cdeg, rotation_deg",
            )?,
            queries_hash: f.queries_hash,
        })
    }
}

impl QueryErrors {
    pub fn of(queries: &[QueryResult]) -> Self {
        let names: Vec<&str> = queries.iter().map(|q| q.query.as_str()).collect();
        QueryErrors {
            queries_hash: blake3::hash(names.join("\n").as_bytes()).to_hex()[..16].to_string(),
            position_m: queries
                .iter()
                .map(|q| round_to(q.position_error_m, POSITION_STEP_M))
                .collect(),
            rotation_deg: queries
                .iter()
                .map(|q| round_to(q.rotation_error_deg, ROTATION_STEP_DEG))
                .collect(),
        }
    }

    /// Whether each query is within (`m`, `d`).
    pub fn within(&self, (m, d): (f64, f64)) -> Vec<bool> {
        self.position_m
            .iter()
            .zip(&self.rotation_deg)
            .map(|(&p, &r)| p <= m && r <= d)
            .collect()
    }
}

/// The tracked figures of one trained network (one seed) of a learned row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RepeatFigures {
    pub seed: u64,
    #[serde(with = "json_f64")]
    pub median_position_m: f64,
    #[serde(with = "json_f64")]
    pub median_rotation_deg: f64,
    #[serde(with = "json_f64")]
    pub mean_position_m: f64,
    #[serde(with = "json_f64")]
    pub mean_rotation_deg: f64,
    /// Share within [`TRACKED_WITHIN`].
    #[serde(with = "json_f64")]
    pub within: f64,
}

impl RepeatFigures {
    pub fn of(seed: u64, r: &MethodResult) -> Self {
        RepeatFigures {
            seed,
            median_position_m: r.all.median_position_m,
            median_rotation_deg: r.all.median_rotation_deg,
            mean_position_m: r.all.mean_position_m,
            mean_rotation_deg: r.all.mean_rotation_deg,
            within: r
                .within(TRACKED_WITHIN.0, TRACKED_WITHIN.1)
                .unwrap_or(f64::NAN),
        }
    }
}

/// A mean and a (sample) standard deviation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeanSd {
    #[serde(with = "json_f64")]
    pub mean: f64,
    #[serde(with = "json_f64")]
    pub sd: f64,
}

impl MeanSd {
    /// NaN sd for fewer than two values.
    pub fn of(values: &[f64]) -> Self {
        let n = values.len() as f64;
        let mean = mean(values).unwrap_or(f64::NAN);
        let sd = match values.len() {
            0 | 1 => f64::NAN,
            _ => (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt(),
        };
        MeanSd { mean, sd }
    }
}

/// How much a learned row's tracked figures vary between its repeats.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RepeatSpread {
    pub repeats: usize,
    pub median_position_m: MeanSd,
    pub median_rotation_deg: MeanSd,
    pub within: MeanSd,
}

impl RepeatSpread {
    pub fn of(repeats: &[RepeatFigures]) -> Self {
        let of =
            |f: fn(&RepeatFigures) -> f64| MeanSd::of(&repeats.iter().map(f).collect::<Vec<_>>());
        RepeatSpread {
            repeats: repeats.len(),
            median_position_m: of(|r| r.median_position_m),
            median_rotation_deg: of(|r| r.median_rotation_deg),
            within: of(|r| r.within),
        }
    }
}

impl MethodResult {
    /// The method's name, with "(oracle)" after an oracle's: what tables and titles show.
    pub fn label(&self) -> String {
        match self.oracle {
            true => format!("{} (oracle)", self.method),
            false => self.method.clone(),
        }
    }

    /// Statistics of `queries` through [`summarize`].
    pub fn new(
        method: String,
        family: Family,
        training_set: String,
        sequence: String,
        queries: &[QueryResult],
        thresholds: &[(f64, f64)],
    ) -> Self {
        let errors: Vec<(f64, f64, bool)> = queries
            .iter()
            .map(|q| (q.position_error_m, q.rotation_error_deg, q.localized))
            .collect();
        let s = summarize(&errors, thresholds);
        MethodResult {
            method,
            family,
            training_set,
            condition: sequence.split_once('@').map(|(_, c)| c.to_string()),
            sequence,
            queries: s.queries,
            localized: s.localized,
            fallbacks: queries.iter().filter(|q| q.fallback).count(),
            all: s.all,
            localized_only: s.localized_only,
            within: s.within,
            training_seconds: None,
            inference_ms_per_image: None,
            per_query_csv: None,
            validation_loss: None,
            test_loss: None,
            errors: Some(QueryErrors::of(queries)),
            repeats: Vec::new(),
            repeat_spread: None,
            mean_pose_ratio: None,
            matching: None,
            oracle: false,
        }
    }

    /// Records the figures of every repeat of a learned row (`self` being the first).
    pub fn with_repeats(mut self, repeats: Vec<RepeatFigures>) -> Self {
        if repeats.len() > 1 {
            self.repeat_spread = Some(RepeatSpread::of(&repeats));
            self.repeats = repeats;
        }
        self
    }

    /// The share within (`m`, `d`), if it was computed.
    pub fn within(&self, m: f64, d: f64) -> Option<f64> {
        self.within
            .iter()
            .find(|w| w.position_m == m && w.rotation_deg == d)
            .map(|w| w.fraction)
    }

    /// What identifies it across runs: method, training set, sequence.
    pub fn key(&self) -> (String, String, String) {
        (
            self.method.clone(),
            self.training_set.clone(),
            self.sequence.clone(),
        )
    }
}

/// serde for an f64 in JSON, which has no infinity: a finite value is a number, +infinity
/// is the string `"inf"` (-infinity `"-inf"`), NaN (undefined) is `null`.
pub mod json_f64 {
    use serde::{Deserialize, Deserializer, Serializer, de::Error};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_nan() {
            s.serialize_none()
        } else if *v == f64::INFINITY {
            s.serialize_str("inf")
        } else if *v == f64::NEG_INFINITY {
            s.serialize_str("-inf")
        } else {
            s.serialize_f64(*v)
        }
    }

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Repr {
        Number(f64),
        Text(String),
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        match Option::<Repr>::deserialize(d)? {
            None => Ok(f64::NAN),
            Some(Repr::Number(v)) => Ok(v),
            Some(Repr::Text(t)) => match t.as_str() {
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                other => Err(D::Error::custom(format!(
                    "expected a number, \"inf\", \"-inf\" or null, got {other:?}"
                ))),
            },
        }
    }

    /// The same for a list of values.
    pub mod vec {
        use serde::{Deserialize, Deserializer, Serialize, Serializer};

        #[derive(Serialize, Deserialize)]
        #[serde(transparent)]
        struct Value(#[serde(with = "super")] f64);

        pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
            s.collect_seq(v.iter().map(|&x| Value(x)))
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
            Ok(Vec::<Value>::deserialize(d)?
                .into_iter()
                .map(|v| v.0)
                .collect())
        }

        /// For an optional field (absent: `None`, with `#[serde(default)]`).
        pub fn deserialize_some<'de, D: Deserializer<'de>>(
            d: D,
        ) -> Result<Option<Vec<f64>>, D::Error> {
            deserialize(d).map(Some)
        }
    }
}
