//! Cache keys hold the code behind each stage (issue 31): the digest of every source file a
//! stage can reach and of the crates it computes with, derived from the sources by the build,
//! checked here against an independent reading of the imports, and shown to move when code
//! that a stage runs is edited, and only then.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use locbench::cache::code::{ModuleCode, modules};
use locbench::cache::code_files;

#[path = "common/source_files.rs"]
mod source_files;

use source_files::{imports, sources};

/// Each cached stage and the module whose code its key holds.
const STAGES: &[(&str, &str)] = &[
    ("data (atrium)", "data::generate::atrium"),
    ("data (quadrotor)", "data::generate::quadrotor"),
    ("features", "classical::extract"),
    ("vocabulary", "classical::vocabulary"),
    ("map", "classical::map"),
    ("classical", "classical::pipeline"),
    ("learned", "learned::train"),
    ("prediction", "learned::predict"),
];

/// Files whose work no cache entry holds, and why.
const NOT_CACHED: &[(&str, &str)] = &[
    (
        "run/",
        "plans and schedules; what it hands a stage is in the stage's key",
    ),
    (
        "suite/",
        "the suite file; what it configures is in each stage's key",
    ),
    ("report/", "runs after the cached stages, every time"),
    ("record/", "runs after the cached stages, every time"),
    ("eval/", "runs after the cached stages, every time"),
    (
        "classical/log.rs",
        "the per-query CSV logs, written at the end of every run",
    ),
    (
        "learned/curve.rs",
        "loss curves for the figures, drawn at the end of every run",
    ),
    (
        "cache/code.rs",
        "the digest itself: any change to what it finds changes the digests",
    ),
    (
        "data/import.rs",
        "imported data is read anew each run; its contents key the stages",
    ),
    ("data/cambridge.rs", "an importer, as above"),
    ("data/sevenscenes.rs", "an importer, as above"),
    ("data/kitti.rs", "an importer, as above"),
    ("data/colmap/", "an importer, as above"),
    ("data/kapture.rs", "an importer, as above"),
    (
        "data/export.rs",
        "writes a data set for the user, nothing a stage reads",
    ),
    ("lib.rs", "module declarations only"),
];

/// Whether a folder's front door only declares and re-exports (no code of its own): every
/// line a comment, a `mod` or `use` line, or the rest of a multi-line `use` (names, paths,
/// braces and commas only).
fn only_declares(file: &str) -> bool {
    let text = std::fs::read_to_string(root().join("src").join(file)).unwrap();
    let items = [
        "struct",
        "enum",
        "fn",
        "impl",
        "const",
        "static",
        "type",
        "trait",
        "macro_rules",
    ];
    text.lines().map(str::trim).all(|l| {
        let declaration = ["pub mod ", "mod ", "pub use ", "use ", "//", "#!["]
            .iter()
            .any(|p| l.starts_with(p));
        let rest_of_a_use = l
            .chars()
            .all(|c| c.is_alphanumeric() || "_:,{}; *".contains(c))
            && !l
                .split_whitespace()
                .any(|w| items.contains(&w) || w == "pub");
        l.is_empty() || declaration || rest_of_a_use
    })
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn every_stage_digest_holds_every_file_its_code_imports() {
    let mut all = Vec::new();
    sources(&root().join("src"), "", &mut all);
    let files: BTreeSet<String> = all.iter().cloned().collect();
    for (stage, module) in STAGES {
        let (_, covered) = code_files(module);
        let covered: BTreeSet<String> = covered.iter().map(|s| s.to_string()).collect();
        for file in &covered {
            let missing: Vec<String> = imports(&root().join("src"), file, &files)
                .into_iter()
                .filter(|f| f != "lib.rs" && !covered.contains(f))
                .collect();
            assert!(
                missing.is_empty(),
                "stage {stage}: {file} imports {missing:?}, which its digest leaves out"
            );
        }
    }
}

#[test]
fn every_source_file_is_in_a_stage_digest_or_computes_nothing_cached() {
    let mut all = Vec::new();
    sources(&root().join("src"), "", &mut all);
    let covered: BTreeSet<&str> = STAGES
        .iter()
        .flat_map(|(_, m)| code_files(m).1.iter().copied())
        .collect();
    let uncovered: Vec<&String> = all
        .iter()
        .filter(|f| *f != "main.rs" && !covered.contains(f.as_str()))
        .filter(|f| !NOT_CACHED.iter().any(|(m, _)| f.starts_with(m)))
        .filter(|f| !(f.ends_with("mod.rs") && only_declares(f)))
        .collect();
    assert!(
        uncovered.is_empty(),
        "no stage's digest covers {uncovered:?}: a cached output could go stale when they change"
    );
}

#[test]
fn the_built_digests_are_those_of_the_sources_on_disk() {
    let now = modules(&root()).unwrap();
    for (_, module) in STAGES {
        assert_eq!(
            code_files(module).0,
            now[*module].digest,
            "{module}: the build's digest is not that of the sources"
        );
    }
}

/// A copy of the crate's sources and manifests in a temporary folder.
fn copy_of_the_tree() -> tempfile::TempDir {
    fn copy(from: &Path, to: &Path) {
        std::fs::create_dir_all(to).unwrap();
        for entry in std::fs::read_dir(from).unwrap() {
            let path = entry.unwrap().path();
            let target = to.join(path.file_name().unwrap());
            match path.is_dir() {
                true => copy(&path, &target),
                false => {
                    std::fs::copy(&path, &target).unwrap();
                }
            }
        }
    }
    let dir = tempfile::tempdir().unwrap();
    copy(&root().join("src"), &dir.path().join("src"));
    for file in ["Cargo.toml", "Cargo.lock"] {
        std::fs::copy(root().join(file), dir.path().join(file)).unwrap();
    }
    dir
}

/// Replaces `from` by `to` once in `file` under the tree at `root`.
fn edit(root: &Path, file: &str, from: &str, to: &str) {
    let path = root.join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(from), "{file} has no {from:?}");
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
}

/// Which stages' digests differ between two analyses.
fn moved(a: &BTreeMap<String, ModuleCode>, b: &BTreeMap<String, ModuleCode>) -> Vec<&'static str> {
    STAGES
        .iter()
        .filter(|(_, m)| a[*m].digest != b[*m].digest)
        .map(|(stage, _)| *stage)
        .collect()
}

#[test]
fn editing_code_a_stage_runs_changes_that_stage_key_and_no_other() {
    let tree = copy_of_the_tree();
    let before = modules(tree.path()).unwrap();
    // How a training target is laid out (called by training and by inference).
    edit(
        tree.path(),
        "src/learned/batch.rs",
        "let p = t.position();",
        "let p = t.position(); // edited",
    );
    let after = modules(tree.path()).unwrap();
    assert_eq!(moved(&before, &after), ["learned", "prediction"]);

    // A SURF detector function: the features and the runs, nothing learned.
    let before = after;
    edit(
        tree.path(),
        "src/classical/surf/detector.rs",
        "use crate::classical::features::Keypoint;",
        "use crate::classical::features::Keypoint; // edited",
    );
    let after = modules(tree.path()).unwrap();
    // The vocabularies and maps are keyed by the features' keys, so they rebuild through
    // those; their own code did not change.
    assert_eq!(moved(&before, &after), ["features", "classical"]);

    // The renderer: both data sets, nothing that only reads images.
    let before = after;
    edit(tree.path(), "src/render/post.rs", "use ", "use  ");
    let after = modules(tree.path()).unwrap();
    assert_eq!(
        moved(&before, &after),
        ["data (atrium)", "data (quadrotor)"]
    );

    // A report table: no cached stage.
    let before = after;
    edit(tree.path(), "src/report/table2.rs", "use ", "use  ");
    let after = modules(tree.path()).unwrap();
    assert!(moved(&before, &after).is_empty());
}

#[test]
fn another_version_of_a_crate_changes_the_keys_of_the_stages_computing_with_it() {
    let tree = copy_of_the_tree();
    let before = modules(tree.path()).unwrap();
    let lock = std::fs::read_to_string(tree.path().join("Cargo.lock")).unwrap();
    // burn's tensor crate, one patch release on: what trains and predicts.
    let version = |name: &str| {
        let at = lock
            .find(&format!("name = \"{name}\"\nversion = \""))
            .unwrap_or_else(|| panic!("{name} in Cargo.lock"));
        let start = at + format!("name = \"{name}\"\nversion = \"").len();
        lock[start..start + lock[start..].find('"').unwrap()].to_string()
    };
    let burn_tensor = version("burn-tensor");
    edit(
        tree.path(),
        "Cargo.lock",
        &format!("name = \"burn-tensor\"\nversion = \"{burn_tensor}\""),
        &format!("name = \"burn-tensor\"\nversion = \"{burn_tensor}-next\""),
    );
    let after = modules(tree.path()).unwrap();
    assert_eq!(moved(&before, &after), ["learned", "prediction"]);
    // linfa-clustering (k-means): the vocabulary and what builds on it.
    let before = after;
    let linfa = version("linfa-clustering");
    edit(
        tree.path(),
        "Cargo.lock",
        &format!("name = \"linfa-clustering\"\nversion = \"{linfa}\""),
        &format!("name = \"linfa-clustering\"\nversion = \"{linfa}-next\""),
    );
    let after = modules(tree.path()).unwrap();
    assert_eq!(moved(&before, &after), ["vocabulary", "classical"]);
}
