//! The end of a run: the jobs' outputs evaluated into results (one statistics function for
//! both families), `results.json` with its per-query CSVs, the classical per-query logs, the
//! paper tables in `report.md` and `report.html`, the figures, and the Rerun recording.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use anyhow::Result;

use super::Outcome;
use crate::classical::{self, pipeline::ClassicalRun};
use crate::data::Frame;
use crate::eval::results::{self, Results};
use crate::eval::{
    DEFAULT_THRESHOLDS, Family, MatchingCounts, MeanPoseRatio, MethodResult, QueryResult,
    RepeatFigures, classical_queries, reference,
};
use crate::geometry::Pose;
use crate::learned;
use crate::learned::LossCurve;
use crate::record::{self, RecordingSummary, RunRecording};
use crate::report::document::Report;
use crate::report::figures;
use crate::report::table::Table;
use crate::report::{accuracy, references, setting, summary, table_i, table1, table2, table3};
use crate::run::prepare::PreparedData;
use crate::suite::{DataSpec, Suite};

/// Per-method results with their per-query results.
pub type Evaluated = Vec<(MethodResult, Vec<QueryResult>)>;

/// What a finished run wrote.
pub struct Finished {
    pub results_path: PathBuf,
    pub results: Results,
    pub report: Report,
    pub report_path: PathBuf,
    /// The Rerun recording, when the suite asks for one.
    pub recording: Option<RecordingSummary>,
    /// Printed at the end: the accuracy of the classical methods, retrieval quality.
    pub console: String,
}

/// Each classical pose method's and each regressor's results, in plan order, then the
/// reference predictors' per training set and sequence (with each learned row's ratio to
/// `mean-pose`).
pub fn evaluate(suite: &Suite, data: &PreparedData, outcome: &Outcome) -> Result<Evaluated> {
    let mut evaluated = Vec::new();
    let methods = suite
        .classical
        .as_ref()
        .map(|c| c.methods.clone())
        .unwrap_or_default();
    for run in &outcome.classical {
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
        for &method in &methods {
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
            evaluated.push((r, queries));
        }
    }
    // A learned row is its first repeat's network; the others add their figures to it.
    let learned_result = |l: &super::LearnedRun| {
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
        let config = suite.learned.iter().find(|c| c.name == l.method);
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
    evaluated.extend(references(suite, data)?);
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

/// `mean-pose` and `nearest-training-pose` for each training set a method uses (every set
/// when the suite has regressors, else the classical database) and each sequence, on the
/// targets the regressors learn (poses, or seed 002's (x, y, z, theta)).
fn references(suite: &Suite, data: &PreparedData) -> Result<Evaluated> {
    let dataset = &data.dataset;
    let sets = match suite.learned.is_empty() {
        true => suite.classical_training_sets(),
        false => suite.training_sets.iter().collect(),
    };
    let kind = suite.learned.first().cloned().unwrap_or_default();
    let labels = super::plan::labels(suite, dataset)?;
    let mut out = Vec::new();
    for set in sets {
        for sequence in &suite.sequences {
            let targets =
                |splits: &[String]| crate::learned::pairs(&kind, dataset, &labels, splits);
            let train: Vec<_> = targets(&set.splits_for(sequence))?
                .into_iter()
                .map(|(_, t)| t)
                .collect();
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
                    set.name.clone(),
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

/// Table 3 per classical training set.
fn tables3(suite: &Suite, runs: &[ClassicalRun]) -> Vec<(String, Table)> {
    suite
        .classical_training_sets()
        .into_iter()
        .map(|set| {
            let of_set: Vec<_> = runs.iter().filter(|r| r.training_set == set.name).collect();
            (set.name.clone(), table3::build(&of_set, &suite.sequences))
        })
        .collect()
}

/// Evaluates `outcome` and writes everything a reviewer reads into `out`
/// (`reports/<suite>/`): the classical logs, results.json with per-query CSVs, the report.
pub fn finish(
    suite: &Suite,
    data: &PreparedData,
    outcome: &Outcome,
    out: &Path,
) -> Result<Finished> {
    std::fs::create_dir_all(out)?;
    for run in &outcome.classical {
        let log = out.join(format!(
            "classical-{}-{}-{}.csv",
            run.feature.name().to_lowercase(),
            run.training_set,
            run.sequence
        ));
        classical::log::write_csv(run, &log)?;
    }
    let evaluated = evaluate(suite, data, outcome)?;
    let mut console = String::new();
    if !outcome.classical.is_empty() {
        console += &format!(
            "\nRetrieval quality\n\n{}",
            accuracy::retrieval_markdown(&outcome.classical)
        );
    }
    let all: Vec<MethodResult> = evaluated.iter().map(|(r, _)| r.clone()).collect();
    console += &format!(
        "\nAccuracy (a query without a pose counts as an infinite error)\n\n{}",
        accuracy::to_markdown(&all)
    );
    let losses: Vec<LossCurve> = outcome
        .learned
        .iter()
        .filter(|l| l.repeat == 0)
        .map(|l| LossCurve::from_log(&l.method, &l.training_set, &l.sequence, &l.log))
        .collect();
    let mut figures = figures::write_all(out, &evaluated, &losses, &suite.sequences)?;
    figures.extend(figure7(suite, data, &evaluated, out)?);
    let recording = match suite.recording.enabled {
        true => Some(write_recording(suite, data, &evaluated, &losses, out)?),
        false => None,
    };
    let (results_path, results) = results::write_run(out, &suite.id(), evaluated)?;
    let mut report = build_report(suite, data, &results, tables3(suite, &outcome.classical));
    report.figures = figures;
    if let Some(r) = &recording {
        report.preamble.push(format!(
            "Rerun recording: `{}` ({:.1} MB; open it with `rerun {}`, viewer version 0.36.3).",
            file_name(&r.path),
            r.bytes as f64 / 1e6,
            file_name(&r.path)
        ));
    }
    let report_path = report.write(out)?;
    Ok(Finished {
        results_path,
        results,
        report,
        report_path,
        recording,
        console,
    })
}

fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// `<out>/<suite>.rrd`: the scene (points back-projected from the training images' depth,
/// when the data has depth), the training path, each sequence's ground truth and every
/// method's estimates, errors and losses.
fn write_recording(
    suite: &Suite,
    data: &PreparedData,
    evaluated: &Evaluated,
    losses: &[LossCurve],
    out: &Path,
) -> Result<RecordingSummary> {
    let dataset = &data.dataset;
    // The training path: the classical database, else the first training set (its splits
    // for the first sequence).
    let set = suite
        .classical_training_sets()
        .into_iter()
        .next()
        .or(suite.training_sets.first());
    let splits = set.map_or(Vec::new(), |t| t.splits_for(&suite.sequences[0]));
    let frames: Vec<&Frame> = splits.iter().flat_map(|s| dataset.split(s)).collect();
    let training: Vec<Pose> = frames.iter().map(|f| f.pose).collect();
    // A few dozen frames spread over the path are enough to show the scene's layout.
    let step = (frames.len() / 40).max(1);
    let sampled: Vec<&Frame> = frames.iter().step_by(step).copied().collect();
    let spec = &suite.recording;
    let scene = record::scene_from_depth(dataset, &sampled, spec.scene_points, suite.seed)?;
    let path = out.join(format!("{}.rrd", suite.name));
    record::write(
        &path,
        &RunRecording {
            suite: &suite.name,
            dataset,
            training: &training,
            sequences: &suite.sequences,
            methods: evaluated,
            losses,
            scene: scene.as_ref(),
            image_width: (spec.image_width > 0).then_some(spec.image_width),
            z_up: !matches!(suite.data, DataSpec::Import(_)),
            blueprint: spec.blueprint,
        },
    )
}

/// Table 1 of the suite's training sets and sequences on its data.
pub fn table1(suite: &Suite, data: &PreparedData) -> table1::Table1 {
    let sets: Vec<table1::SetSplits> = suite
        .training_sets
        .iter()
        .map(|t| table1::SetSplits {
            name: t.name.clone(),
            per_sequence: suite.sequences.iter().map(|s| t.splits_for(s)).collect(),
        })
        .collect();
    table1::build(
        &suite.sequences,
        &sets,
        &data.dataset,
        &data.rendered_splits,
    )
}

/// Seed 002's Figure 7 for the suite's first 4-DoF regressor, on each data set's own test
/// part: its errors against the camera's height (z of the camera pose).
fn figure7(
    suite: &Suite,
    data: &PreparedData,
    evaluated: &Evaluated,
    out: &Path,
) -> Result<Option<figures::Figure>> {
    let Some(first) = suite.learned.iter().find(|l| l.is_xyztheta()) else {
        return Ok(None);
    };
    let height: HashMap<String, f64> = data
        .dataset
        .frames
        .iter()
        .map(|f| (f.image.to_string_lossy().into_owned(), f.pose.position.z))
        .collect();
    let runs: Vec<(String, Vec<(f64, f64, f64)>)> = tested_on_own_part(suite)
        .into_iter()
        .filter_map(|(set, seq)| {
            let (_, queries) = evaluated.iter().find(|(r, _)| {
                r.method == first.name && r.training_set == set && r.sequence == seq
            })?;
            let points = queries
                .iter()
                .filter_map(|q| {
                    let z = height.get(&q.query)?;
                    Some((*z, q.position_error_m, q.rotation_error_deg))
                })
                .collect();
            Some((format!("{set} ({seq})"), points))
        })
        .collect();
    figures::figure7(out, &first.name, &runs)
}

/// (training set, sequence) where the set is the training part of a random split and the
/// sequence its test part (seed 002 tests each data set on its own held-out fifth).
fn tested_on_own_part(suite: &Suite) -> Vec<(String, String)> {
    suite
        .training_sets
        .iter()
        .filter_map(|t| {
            let [train] = t.splits.as_slice() else {
                return None;
            };
            suite
                .random_splits
                .iter()
                .find(|r| &r.train == train && suite.sequences.contains(&r.test))
                .map(|r| (t.name.clone(), r.test.clone()))
        })
        .collect()
}

/// (in order, shuffled): each regressor trained with `shuffle = false`, with the first
/// shuffled regressor of the same backbone, head and input that trains on its sets.
fn in_order_pairs(suite: &Suite) -> Vec<(String, String)> {
    let trains_on = |l: &learned::LearnedConfig, set: &String| {
        l.training_sets.is_empty() || l.training_sets.contains(set)
    };
    suite
        .learned
        .iter()
        .filter(|a| !a.shuffle)
        .filter_map(|a| {
            let sets: Vec<&String> = match a.training_sets.is_empty() {
                true => suite.training_sets.iter().map(|t| &t.name).collect(),
                false => a.training_sets.iter().collect(),
            };
            suite
                .learned
                .iter()
                .find(|b| {
                    b.shuffle
                        && (b.backbone, b.head, b.input) == (a.backbone, a.head, a.input)
                        && sets.iter().all(|t| trains_on(b, t))
                })
                .map(|b| (a.name.clone(), b.name.clone()))
        })
        .collect()
}

/// `report.md`'s tables: Table 1, Table 2, Table 3 per classical training set, Table I when
/// a regressor learns seed 002's 4-DoF targets, and the classical-against-learned summary.
pub fn build_report(
    suite: &Suite,
    data: &PreparedData,
    results: &Results,
    table3s: Vec<(String, Table)>,
) -> Report {
    let mut report = Report::new(format!("locbench report: {}", suite.name));
    // A few names and the pattern: a suite has dozens of them.
    let csvs: Vec<&String> = results
        .methods
        .iter()
        .filter_map(|r| r.per_query_csv.as_ref())
        .collect();
    let mut files = format!(
        "Results: `results.json` (suite hash {}); per-query CSVs, `queries-<method>-<training set>-<sequence>.csv`:",
        results.suite_hash
    );
    for name in csvs.iter().take(4) {
        files += &format!(" `{name}`");
    }
    match csvs.len() {
        0 => files += " none (no methods ran)",
        n if n > 4 => files += &format!(" and {} more", n - 4),
        _ => {}
    }
    report.preamble.push(files);
    report.add(
        format!(
            "Table 1: {} ({} images)",
            suite.name,
            data.dataset.frames.len()
        ),
        "table1",
        table1(suite, data).to_table(),
    );
    let sets: Vec<String> = suite.training_sets.iter().map(|t| t.name.clone()).collect();
    if !suite.learned.is_empty() {
        report.add(
            "Setting: the learned regressors",
            "setting-learned",
            setting::learned_table(&suite.learned, &sets),
        );
    }
    if let Some(c) = &suite.classical {
        report.add(
            "Setting: the classical pipeline",
            "setting-classical",
            setting::classical_table(c),
        );
    }
    if let Some(t) = setting::deviations_table(&suite.deviations) {
        report.add("Deviations from the papers", "deviations", t);
    }
    // As the paper, the learned regressors' table; the classical methods' when none ran.
    let learned: Vec<MethodResult> = results
        .methods
        .iter()
        .filter(|r| r.family != Family::Classical)
        .cloned()
        .collect();
    let (of, which) = match learned.iter().any(|r| r.family == Family::Learned) {
        false => (results.methods.clone(), "classical methods"),
        true => (learned, "learned regressors and reference predictors"),
    };
    report.add(
        format!("Table 2: mean position and rotation errors per training set ({which})"),
        "table2",
        table2::build(&of, &sets, &suite.sequences, table2::Statistic::Mean),
    );
    report.add(
        format!(
            "Table 2 (medians): median position and rotation errors per training set ({which})"
        ),
        "table2-median",
        table2::build(&of, &sets, &suite.sequences, table2::Statistic::Median),
    );
    let top_k = suite.classical.as_ref().map_or(0, |c| c.top_k);
    let single = table3s.len() == 1;
    for (set, table) in table3s {
        let file = match single {
            true => "table3".to_string(),
            false => format!("table3-{}", crate::io::file_part(&set)),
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
        let diagonal = tested_on_own_part(suite);
        let columns: Vec<(String, String)> = match diagonal.is_empty() {
            true => sets
                .iter()
                .flat_map(|t| suite.sequences.iter().map(|s| (t.clone(), s.clone())))
                .collect(),
            false => diagonal,
        };
        report.add(
            "Table I: loss on the test data for each data set",
            "tableI",
            table_i::build(&results.methods, &four_dof, &columns),
        );
        let pairs = in_order_pairs(suite);
        if !pairs.is_empty() {
            report.add(
                "Sequence test: training images in video order against shuffled",
                "sequence-test",
                table_i::sequence_test(&results.methods, &pairs),
            );
        }
    }
    if let Some(t) = references::build(&results.methods) {
        report.add("Learned against the reference predictors", "references", t);
    }
    report.add(
        "Classical against learned",
        "summary",
        summary::build(&results.methods, &suite.sequences),
    );
    report
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quadrotor() -> Suite {
        Suite::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("suites/quadrotor.toml"))
            .expect("suites/quadrotor.toml loads")
    }

    #[test]
    fn table_i_tests_each_data_set_on_its_own_held_out_part() {
        let columns = tested_on_own_part(&quadrotor());
        let named: Vec<(&str, &str)> = columns
            .iter()
            .map(|(t, s)| (t.as_str(), s.as_str()))
            .collect();
        // Flights is tested on flights-test, which is no random split's test part: it has
        // its own table.
        assert_eq!(
            named,
            [
                ("No Rotation", "norot-test"),
                ("Rotation", "rot-test"),
                ("Domain Randomization", "randomized-test"),
            ]
        );
    }

    #[test]
    fn the_sequence_test_pairs_the_in_order_regressor_with_its_shuffled_twin() {
        let mut suite = quadrotor();
        assert_eq!(
            in_order_pairs(&suite),
            [("squeezenet-in-order".to_string(), "squeezenet".to_string())]
        );
        // A twin of another input size is no twin.
        for l in &mut suite.learned {
            if l.name == "squeezenet" {
                l.input = [64, 36];
            }
        }
        assert!(in_order_pairs(&suite).is_empty());
    }
}
