//! The suite file: what data a run uses, which training sets and evaluation sequences it
//! forms from the data's splits, and (in later stages) which methods run on them. A suite is
//! refused before any work starts when it has an unknown key, a wrong type or a reference
//! to something that does not exist, with the file, line and column.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use crate::classical::pipeline::ClassicalConfig;
use crate::data::generate::{atrium::AtriumConfig, quadrotor::QuadrotorConfig};
use crate::data::import::{Format, ImportOptions};
use crate::eval::compare::Tolerances;
use crate::learned::LearnedConfig;
use crate::record::RecordingSpec;
use crate::report::setting::Deviation;

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Suite {
    pub name: String,
    /// Seeds everything random in every stage.
    #[serde(default)]
    pub seed: u64,
    pub data: DataSpec,
    /// Evaluation sequences: split names of the data.
    pub sequences: Vec<String>,
    /// Splits of the data divided at random into two new ones (seed 000's 70/30 split).
    #[serde(default)]
    pub random_splits: Vec<RandomSplit>,
    /// Training sets, in the order tables list them.
    pub training_sets: Vec<TrainingSet>,
    /// The classical pipeline (features, vocabulary, retrieval, matching, pose).
    pub classical: Option<ClassicalConfig>,
    /// Learned regressors, each trained on its training sets and evaluated on every sequence.
    #[serde(default)]
    pub learned: Vec<LearnedConfig>,
    /// Tolerances of `bench compare` against a baseline (optional `[compare]` table; not part
    /// of the suite's hash, so that changing them keeps baselines comparable).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compare: Option<Tolerances>,
    /// What the Rerun recording of a run holds (`[recording]`, optional).
    #[serde(default)]
    pub recording: RecordingSpec,
    /// `[[deviations]]`: where the suite departs from the papers it reproduces; the report
    /// lists them beside the settings (not part of the hash: wording, not what is measured).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub deviations: Vec<Deviation>,
}

/// `[[random_splits]]`: the frames of split `from` divided at random (seeded by the suite's
/// seed) into `train` (a `train_fraction` share) and `test`; `from` itself is gone after it.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomSplit {
    pub from: String,
    pub train: String,
    pub test: String,
    pub train_fraction: f64,
}

/// Where a suite's data comes from: one table under `[data]`, `[data.atrium]`,
/// `[data.quadrotor]` or `[data.import]` (an externally tagged enum, so that toml keeps the
/// line and column of errors inside it).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum DataSpec {
    /// The synthetic atrium of seed 001, rendered.
    Atrium(AtriumConfig),
    /// The quadrotor object scene of seed 002, rendered.
    Quadrotor(QuadrotorConfig),
    /// A data set the user brings.
    Import(ImportSpec),
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImportSpec {
    pub format: Format,
    pub path: PathBuf,
    /// Focal length in pixels, for Cambridge Landmarks without a `reconstruction.nvm`.
    pub focal: Option<f64>,
    /// COLMAP: every Nth image in name order is a query (split `test`), the NeRF convention.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_every: Option<usize>,
    /// COLMAP: a file naming the query images, relative to `path`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_list: Option<PathBuf>,
}

impl ImportSpec {
    pub fn options(&self) -> ImportOptions {
        ImportOptions {
            focal: self.focal,
            test_every: self.test_every,
            test_list: self.test_list.clone(),
        }
    }
}

/// A named union of splits. `{sequence}` in a split name stands for each evaluation
/// sequence in turn, so that `coincide-{sequence}` is a different set per sequence.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingSet {
    pub name: String,
    pub splits: Vec<String>,
}

impl TrainingSet {
    /// The splits this set holds when evaluated on `sequence`.
    pub fn splits_for(&self, sequence: &str) -> Vec<String> {
        self.splits
            .iter()
            .map(|s| s.replace("{sequence}", sequence))
            .collect()
    }
}

impl Suite {
    /// (training set, sequence) where the set is the training part of a random split and the
    /// sequence its test part (seed 002 tests each data set on its own held-out fifth).
    pub fn tested_on_own_part(&self) -> Vec<(String, String)> {
        self.training_sets
            .iter()
            .filter_map(|t| {
                let [train] = t.splits.as_slice() else {
                    return None;
                };
                self.random_splits
                    .iter()
                    .find(|r| &r.train == train && self.sequences.contains(&r.test))
                    .map(|r| (t.name.clone(), r.test.clone()))
            })
            .collect()
    }

    /// (in order, shuffled): each regressor trained with `shuffle = false`, with the first
    /// shuffled regressor of the same backbone, head and input that trains on its sets.
    pub fn in_order_pairs(&self) -> Vec<(String, String)> {
        let trains_on = |l: &LearnedConfig, set: &String| {
            l.training_sets.is_empty() || l.training_sets.contains(set)
        };
        self.learned
            .iter()
            .filter(|a| !a.shuffle)
            .filter_map(|a| {
                let sets: Vec<&String> = match a.training_sets.is_empty() {
                    true => self.training_sets.iter().map(|t| &t.name).collect(),
                    false => a.training_sets.iter().collect(),
                };
                self.learned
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
    /// Trains every learned regressor `n` times when given (`bench run --repeats`).
    pub fn set_repeats(&mut self, n: Option<usize>) -> anyhow::Result<()> {
        let Some(n) = n else { return Ok(()) };
        anyhow::ensure!(n > 0, "--repeats must be at least 1");
        for l in &mut self.learned {
            l.repeats = n;
        }
        Ok(())
    }

    pub fn load(path: &Path) -> Result<Suite> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading suite {}", path.display()))?;
        Suite::parse(&text, path)
    }

    /// Parses and checks a suite; `path` names the file in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Suite> {
        let mut suite: Suite = toml::from_str(text)
            .map_err(|e| anyhow::anyhow!("{}: {}", path.display(), located(&e, text)))?;
        suite
            .expand_paths()
            .with_context(|| format!("{}: invalid suite", path.display()))?;
        suite
            .check()
            .with_context(|| format!("{}: invalid suite", path.display()))?;
        Ok(suite)
    }

    /// The training sets the classical methods use: those named, else the first.
    pub fn classical_training_sets(&self) -> Vec<&TrainingSet> {
        let Some(c) = &self.classical else {
            return Vec::new();
        };
        if c.training_sets.is_empty() {
            return self.training_sets.iter().take(1).collect();
        }
        c.training_sets
            .iter()
            .filter_map(|n| self.training_sets.iter().find(|t| &t.name == n))
            .collect()
    }

    /// The splits of training set `name` when evaluated on `sequence` (None: no such set).
    pub fn splits_of(&self, name: &str, sequence: &str) -> Option<Vec<String>> {
        self.training_sets
            .iter()
            .find(|t| t.name == name)
            .map(|t| t.splits_for(sequence))
    }

    /// The training sets a learned regressor is trained on: those named, else all.
    pub fn learned_training_sets<'a>(&'a self, l: &'a LearnedConfig) -> Vec<&'a TrainingSet> {
        self.training_sets
            .iter()
            .filter(|t| l.training_sets.is_empty() || l.training_sets.contains(&t.name))
            .collect()
    }

    /// What results record of the suite.
    pub fn id(&self) -> crate::eval::results::SuiteId {
        crate::eval::results::SuiteId {
            name: self.name.clone(),
            hash: self.hash(),
            seed: self.seed,
        }
    }

    /// The hash of everything in the suite: results carry it so that only runs of the same
    /// suite are compared. The comparison's tolerances and the number of repeats are left
    /// out: they say how a suite is measured, not what it measures.
    pub fn hash(&self) -> String {
        let mut s = self.clone();
        s.compare = None;
        s.deviations.clear();
        for l in &mut s.learned {
            l.repeats = 1;
        }
        crate::cache::key_of(&s)
    }

    /// The splits that the data of this suite will have, when known before it is prepared
    /// (generated data; imported data only tells once it is read).
    pub fn known_splits(&self) -> Option<Vec<String>> {
        let generated: Vec<String> = match &self.data {
            DataSpec::Atrium(c) => c.splits().into_iter().map(|(name, _)| name).collect(),
            DataSpec::Quadrotor(c) => c.splits().into_iter().map(|(name, _)| name).collect(),
            DataSpec::Import(_) => return None,
        };
        Some(self.after_random_splits(generated))
    }

    /// The split names once `random_splits` divided them.
    pub fn after_random_splits(&self, mut splits: Vec<String>) -> Vec<String> {
        for r in &self.random_splits {
            if let Some(i) = splits.iter().position(|s| s == &r.from) {
                splits.splice(i..=i, [r.train.clone(), r.test.clone()]);
            }
        }
        splits
    }

    /// `${VAR}` at the start of `[data.import]`'s path or of a learned entry's `pretrained`
    /// names a folder through an environment variable, so that a suite for data or weights
    /// users download works on every machine.
    fn expand_paths(&mut self) -> Result<()> {
        if let DataSpec::Import(spec) = &mut self.data {
            let text = spec.path.to_string_lossy().into_owned();
            match expand_env(&text) {
                Ok(path) => spec.path = PathBuf::from(path),
                Err(name) => bail!(
                    "field data.import.path: the environment variable {name} is not set: set it to the data's folder.\n{}",
                    spec.format.layout()
                ),
            }
        }
        for (i, l) in self.learned.iter_mut().enumerate() {
            let Some(text) = &l.pretrained else { continue };
            match expand_env(text) {
                Ok(path) => l.pretrained = Some(path),
                Err(name) => bail!(
                    "field learned[{i}] ({:?}).pretrained: the environment variable {name} is not set: set it to the weights' folder.\n{}",
                    l.name,
                    l.backbone.pretrained_download()
                ),
            }
        }
        Ok(())
    }

    fn check(&self) -> Result<()> {
        if self.name.trim().is_empty() {
            bail!("field name: must not be empty");
        }
        if let DataSpec::Import(ImportSpec { path, format, .. }) = &self.data {
            if !path.exists() {
                bail!(
                    "field data.import.path: {} does not exist.\n{}",
                    path.display(),
                    format.layout()
                );
            }
        }
        if let DataSpec::Atrium(c) = &self.data {
            c.validate()
                .map_err(|e| anyhow::anyhow!("field data.atrium.{e}"))?;
        }
        for (i, r) in self.random_splits.iter().enumerate() {
            if !(r.train_fraction > 0.0 && r.train_fraction < 1.0) {
                bail!("field random_splits[{i}].train_fraction: must be in (0, 1)");
            }
            if r.train == r.test || r.train == r.from || r.test == r.from {
                bail!("field random_splits[{i}]: from, train and test must be three names");
            }
        }
        if let Some(t) = &self.compare {
            t.check().context("field compare")?;
        }
        if self.sequences.is_empty() {
            bail!("field sequences: name at least one evaluation sequence");
        }
        if self.training_sets.is_empty() {
            bail!("field training_sets: name at least one training set");
        }
        if let Some(c) = &self.classical {
            for name in &c.training_sets {
                if !self.training_sets.iter().any(|t| &t.name == name) {
                    let known: Vec<&str> =
                        self.training_sets.iter().map(|t| t.name.as_str()).collect();
                    bail!(
                        "field classical.training_sets: unknown training set {name:?}; the suite has {}",
                        known.join(", ")
                    );
                }
            }
            c.validate().context("field classical")?;
        }
        for (i, l) in self.learned.iter().enumerate() {
            let field = format!("learned[{i}] ({:?})", l.name);
            l.validate().with_context(|| format!("field {field}"))?;
            for name in l.training_sets.iter().chain(&l.init_from_set) {
                if !self.training_sets.iter().any(|t| &t.name == name) {
                    bail!("field {field}: unknown training set {name:?}");
                }
            }
            if self.learned[..i].iter().any(|o| o.name == l.name) {
                bail!(
                    "field {field}: two learned entries share the name {:?}",
                    l.name
                );
            }
        }
        if let Some(splits) = self.known_splits() {
            self.check_splits(&splits)?;
        }
        Ok(())
    }

    /// Every sequence and every training set's split must be one of `splits`.
    pub fn check_splits(&self, splits: &[String]) -> Result<()> {
        let known = || splits.join(", ");
        for s in &self.sequences {
            if !splits.contains(s) {
                bail!(
                    "field sequences: unknown split {s:?}; the data has {}",
                    known()
                );
            }
        }
        for set in &self.training_sets {
            for seq in &self.sequences {
                for split in set.splits_for(seq) {
                    if !splits.contains(&split) {
                        bail!(
                            "training set {:?}: unknown split {split:?}; the data has {}",
                            set.name,
                            known()
                        );
                    }
                }
            }
        }
        Ok(())
    }
}

/// toml's error with its line, column and the field it is about spelled out.
fn located(e: &toml::de::Error, text: &str) -> String {
    let message = e.message();
    let Some(span) = e.span() else {
        return message.to_string();
    };
    let before = &text[..span.start.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    let lines: Vec<&str> = text.lines().collect();
    // `key = value` on that line, inside the last `[table]` above it.
    let key = lines
        .get(line - 1)
        .and_then(|l| l.split_once('='))
        .map(|(k, _)| k.trim())
        .filter(|k| !k.is_empty());
    let table = lines[..line.min(lines.len())]
        .iter()
        .rev()
        .map(|l| l.trim())
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim());
    match (table, key) {
        (Some(t), Some(k)) => format!("line {line}, column {column}: field {t}.{k}: {message}"),
        (None, Some(k)) => format!("line {line}, column {column}: field {k}: {message}"),
        _ => format!("line {line}, column {column}: {message}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn quadrotor() -> Suite {
        Suite::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("suites/quadrotor.toml"))
            .expect("suites/quadrotor.toml loads")
    }

    #[test]
    fn table_i_tests_each_data_set_on_its_own_held_out_part() {
        let columns = quadrotor().tested_on_own_part();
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
            suite.in_order_pairs(),
            [("squeezenet-in-order".to_string(), "squeezenet".to_string())]
        );
        // A twin of another input size is no twin.
        for l in &mut suite.learned {
            if l.name == "squeezenet" {
                l.input = [64, 36];
            }
        }
        assert!(suite.in_order_pairs().is_empty());
    }
}

/// `text` with a leading `${VAR}` replaced by the variable's value; Err(VAR) when it is unset.
fn expand_env(text: &str) -> std::result::Result<String, String> {
    let Some((name, rest)) = text.strip_prefix("${").and_then(|t| t.split_once('}')) else {
        return Ok(text.to_string());
    };
    match std::env::var_os(name) {
        Some(value) => Ok(PathBuf::from(value)
            .join(rest.trim_start_matches('/'))
            .to_string_lossy()
            .into_owned()),
        None => Err(name.to_string()),
    }
}
