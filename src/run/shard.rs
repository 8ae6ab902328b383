//! Shard files: the outputs of one share of a suite's jobs (`bench run --shard I/N`), and
//! their merge into one outcome (`bench merge`), so that a scheduler can spread a suite over
//! machines and one of them writes the report.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail, ensure};
use serde::{Deserialize, Serialize};

use super::Outcome;
use crate::io::write_atomic;
use crate::suite::Suite;

/// The format of shard files; merge refuses others.
pub const FORMAT: u32 = 1;

#[derive(Serialize, Deserialize)]
struct ShardFile {
    format: u32,
    suite: String,
    suite_hash: String,
    index: usize,
    count: usize,
    outcome: Outcome,
}

fn dir(out: &Path) -> PathBuf {
    out.join("shards")
}

/// A `--shard I/N` argument: share I (from 1) of N.
pub fn parse(text: &str) -> std::result::Result<(usize, usize), String> {
    let (i, n) = text
        .split_once('/')
        .ok_or_else(|| format!("expected I/N such as 1/4, got {text:?}"))?;
    let parse = |s: &str| s.trim().parse::<usize>().map_err(|e| format!("{s:?}: {e}"));
    let (i, n) = (parse(i)?, parse(n)?);
    if n == 0 || i == 0 || i > n {
        return Err(format!("shard {i}/{n}: I must be in 1..=N"));
    }
    Ok((i, n))
}

/// Writes `<out>/shards/shard-I-of-N.json` atomically; returns its path.
pub fn write(
    out: &Path,
    suite: &Suite,
    index: usize,
    count: usize,
    outcome: &Outcome,
) -> Result<PathBuf> {
    let file = ShardFile {
        format: FORMAT,
        suite: suite.name.clone(),
        suite_hash: suite.hash(),
        index,
        count,
        outcome: outcome.clone(),
    };
    let path = dir(out).join(format!("shard-{index}-of-{count}.json"));
    write_atomic(&path, &serde_json::to_vec(&file)?)?;
    Ok(path)
}

/// Reads every shard file of `suite` under `<out>/shards/` and joins their outcomes in shard
/// order (a job that two shards ran, such as a shared training, counts once). Refuses files
/// of another suite or suite version, and an incomplete set of shards, naming what is wrong.
pub fn merge(out: &Path, suite: &Suite) -> Result<Outcome> {
    let dir = dir(out);
    let mut files = Vec::new();
    let entries = std::fs::read_dir(&dir)
        .with_context(|| format!("reading the shards in {}", dir.display()))?;
    for entry in entries {
        let path = entry?.path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        let file: ShardFile = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a shard file", path.display()))?;
        ensure!(
            file.format == FORMAT,
            "{}: shard format {} (this version reads {FORMAT})",
            path.display(),
            file.format
        );
        ensure!(
            file.suite_hash == suite.hash(),
            "{}: written by another version of suite {:?} (hash {} against {}); rerun that shard",
            path.display(),
            file.suite,
            file.suite_hash,
            suite.hash()
        );
        files.push((path, file));
    }
    let Some(count) = files.first().map(|(_, f)| f.count) else {
        bail!("no shard files in {}", dir.display());
    };
    if let Some((path, f)) = files.iter().find(|(_, f)| f.count != count) {
        bail!(
            "{}: shard of {} where the others are of {count}",
            path.display(),
            f.count
        );
    }
    files.sort_by_key(|(_, f)| f.index);
    let missing: Vec<String> = (1..=count)
        .filter(|i| !files.iter().any(|(_, f)| f.index == *i))
        .map(|i| format!("{i}/{count}"))
        .collect();
    ensure!(
        missing.is_empty(),
        "missing shards {} in {}",
        missing.join(", "),
        dir.display()
    );
    let mut outcome = Outcome::default();
    for (_, f) in files {
        for run in f.outcome.classical {
            let same = |r: &crate::classical::pipeline::ClassicalRun| {
                (r.feature, &r.training_set, &r.sequence)
                    == (run.feature, &run.training_set, &run.sequence)
            };
            if !outcome.classical.iter().any(same) {
                outcome.classical.push(run);
            }
        }
        for run in f.outcome.learned {
            let key = (&run.method, &run.training_set, &run.sequence, run.repeat);
            if !outcome
                .learned
                .iter()
                .any(|r| (&r.method, &r.training_set, &r.sequence, r.repeat) == key)
            {
                outcome.learned.push(run);
            }
        }
    }
    outcome.sort_for(suite);
    Ok(outcome)
}
