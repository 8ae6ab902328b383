//! A keyed, atomic cache of stage outputs. An entry is a folder `<root>/<stage>/<key>/`
//! where `key` is a hash of everything the output depends on. It is built in a temporary
//! sibling folder and renamed into place only when complete, so a killed run leaves no entry
//! that looks finished, and the same inputs again are a no-op.
//!
//! Every entry carries a list of its files with their sizes and BLAKE3 hashes
//! ([`CHECKSUMS`]), written last. An entry is checked against it each time it is used: one
//! that fails (a file truncated, changed or missing) is reported once, moved aside to
//! `<root>/damaged/`, and built again, so that a damaged cache never stops a run. Entries of
//! a locbench from before the checksums get theirs on first use.

pub mod code;

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::{Condvar, Mutex};

use anyhow::{Context, Result};
use serde::Serialize;

/// Bumped when the meaning of cached outputs changes, so that old entries are not reused.
const CACHE_FORMAT: u32 = 1;

/// The file in each entry that lists the others: `<blake3 hex> <size> <relative path>`.
pub const CHECKSUMS: &str = ".checksums";

#[derive(Debug, Clone)]
pub struct Cache {
    root: PathBuf,
}

/// The hash of a stage's inputs: 16 bytes of BLAKE3 over their canonical JSON, in hex.
pub fn key_of(inputs: &impl Serialize) -> String {
    let json = serde_json::to_vec(&(CACHE_FORMAT, env!("CARGO_PKG_VERSION"), inputs))
        .expect("cache inputs serialize to JSON");
    blake3::hash(&json).to_hex()[..32].to_string()
}

mod built {
    include!(concat!(env!("OUT_DIR"), "/code_digests.rs"));
}

/// The digest of the code that module `module` (a path as `module_path!()` gives it, with or
/// without the crate's name) runs: every source file it reaches and the versions of the
/// crates they compute with ([`code`], computed by the build). Part of every stage's key.
pub fn code_digest(module: &str) -> &'static str {
    code_files(module).0
}

/// [`code_digest`] and the files behind it (paths under `src/`).
pub fn code_files(module: &str) -> (&'static str, &'static [&'static str]) {
    let module = module.strip_prefix("locbench::").unwrap_or(module);
    built::MODULES
        .iter()
        .find(|(m, _, _)| *m == module)
        .map(|(_, digest, files)| (*digest, *files))
        .unwrap_or_else(|| panic!("no module {module} in the build's code digests"))
}

/// Where an entry came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    Cached,
    Built,
}

impl Cache {
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Cache { root: root.into() }
    }

    /// `LOCBENCH_CACHE`, or `cache/` in the working directory.
    pub fn from_env() -> Self {
        Cache::new(
            std::env::var_os("LOCBENCH_CACHE")
                .map(PathBuf::from)
                .unwrap_or_else(|| "cache".into()),
        )
    }

    pub fn entry_path(&self, stage: &str, key: &str) -> PathBuf {
        self.root.join(stage).join(key)
    }

    pub fn contains(&self, stage: &str, key: &str) -> bool {
        self.entry_path(stage, key).is_dir()
    }

    /// Removes every temporary folder that a build killed before it finished left behind
    /// (its process no longer runs); returns how many.
    pub fn remove_stale(&self) -> Result<usize> {
        let Ok(stages) = fs::read_dir(&self.root) else {
            return Ok(0);
        };
        let mut removed = 0;
        for stage in stages.flatten().filter(|e| e.path().is_dir()) {
            removed += remove_abandoned(&stage.path(), "")?;
        }
        Ok(removed)
    }

    /// Checks entry `path` against its checksums (writing them when an older locbench left
    /// none); on a mismatch, moves it aside and says what was wrong.
    fn verify(&self, stage: &str, key: &str, path: &Path) -> Result<Option<String>> {
        let listed = match fs::read_to_string(path.join(CHECKSUMS)) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                write_checksums(path)?;
                return Ok(None);
            }
            Err(e) => {
                return Err(e)
                    .with_context(|| format!("reading {}", path.join(CHECKSUMS).display()));
            }
        };
        let problem = match parse_checksums(&listed) {
            None => Some(format!("{CHECKSUMS} is unreadable")),
            Some(files) => files.iter().find_map(|(hash, size, name)| {
                let file = path.join(name);
                match fs::metadata(&file) {
                    Err(_) => Some(format!("{name} is missing")),
                    Ok(m) if m.len() != *size => {
                        Some(format!("{name} has {} bytes, {size} were written", m.len()))
                    }
                    Ok(_) => match hash_file(&file) {
                        Ok(h) if &h == hash => None,
                        Ok(_) => Some(format!("{name} changed since it was written")),
                        Err(e) => Some(format!("{name} cannot be read: {e}")),
                    },
                }
            }),
        };
        let Some(problem) = problem else {
            return Ok(None);
        };
        let damaged = self.root.join("damaged");
        fs::create_dir_all(&damaged)?;
        let aside = damaged.join(format!("{stage}-{key}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&aside);
        match fs::rename(path, &aside) {
            Ok(()) => {}
            // Another process moved it first.
            Err(_) if !path.exists() => {}
            Err(e) => {
                return Err(e)
                    .with_context(|| format!("moving the damaged {} aside", path.display()));
            }
        }
        Ok(Some(format!(
            "cache entry {stage}/{key} is damaged ({problem}): moved to {}, building it again",
            aside.display()
        )))
    }

    /// The entry for `key`, built by `build` into an empty folder when it is not cached.
    /// `build` receives the temporary folder; whatever it writes there becomes the entry.
    pub fn get_or_build(
        &self,
        stage: &str,
        key: &str,
        build: impl FnOnce(&Path) -> Result<()>,
    ) -> Result<(PathBuf, Origin)> {
        let path = self.entry_path(stage, key);
        // Jobs of one run may need the same entry at once (two sequences, one vocabulary):
        // one thread builds (or checks) it, the others wait and take it.
        let _building = Building::claim(&path);
        if path.is_dir() {
            match self.verify(stage, key, &path)? {
                None => return Ok((path, Origin::Cached)),
                Some(message) => eprintln!("warning: {message}"),
            }
        }
        let parent = self.root.join(stage);
        fs::create_dir_all(&parent)
            .with_context(|| format!("creating cache folder {}", parent.display()))?;
        remove_abandoned(&parent, key)?;
        let tmp = parent.join(format!(".tmp-{key}-{}", std::process::id()));
        if tmp.exists() {
            fs::remove_dir_all(&tmp)?;
        }
        fs::create_dir(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        if let Err(e) = build(&tmp).and_then(|()| write_checksums(&tmp)) {
            let _ = fs::remove_dir_all(&tmp);
            return Err(e);
        }
        match fs::rename(&tmp, &path) {
            Ok(()) => Ok((path, Origin::Built)),
            // Another process finished the same entry first: keep theirs.
            Err(_) if path.is_dir() => {
                fs::remove_dir_all(&tmp)?;
                Ok((path, Origin::Cached))
            }
            Err(e) => Err(e).with_context(|| format!("moving {} into place", tmp.display())),
        }
    }
}

/// The entries threads of this process are building; the temporary folder is per process.
static BUILDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
static BUILT: Condvar = Condvar::new();

/// A claim on building one entry, released (and waiters woken) when dropped.
struct Building(PathBuf);

impl Building {
    fn claim(path: &Path) -> Building {
        let mut building = BUILDING.lock().unwrap_or_else(|e| e.into_inner());
        while building.iter().any(|p| p == path) {
            building = BUILT.wait(building).unwrap_or_else(|e| e.into_inner());
        }
        building.push(path.to_path_buf());
        Building(path.to_path_buf())
    }
}

impl Drop for Building {
    fn drop(&mut self) {
        let mut building = BUILDING.lock().unwrap_or_else(|e| e.into_inner());
        building.retain(|p| p != &self.0);
        BUILT.notify_all();
    }
}

/// Removes temporary folders that killed builds of `key` (of any key when empty) left
/// behind: their process is gone. Returns how many.
fn remove_abandoned(parent: &Path, key: &str) -> Result<usize> {
    let prefix = match key {
        "" => ".tmp-".to_string(),
        key => format!(".tmp-{key}-"),
    };
    let Ok(entries) = fs::read_dir(parent) else {
        return Ok(0);
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(rest) = name.strip_prefix(&prefix) else {
            continue;
        };
        // `.tmp-<key>-<pid>`: the process id is after the last dash.
        let Some(pid) = rest.rsplit('-').next().filter(|p| p.parse::<u32>().is_ok()) else {
            continue;
        };
        if !Path::new("/proc").join(pid).exists() {
            fs::remove_dir_all(entry.path())?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// The BLAKE3 hash of a file's contents, remembered for the rest of the process (keys of
/// trainings name their images by content, and a suite keys many trainings on one set).
/// A file that cannot be read gives its path instead, so that the stage that reads it
/// reports the error.
pub fn content_digest(path: &Path) -> String {
    static SEEN: Mutex<BTreeMap<PathBuf, String>> = Mutex::new(BTreeMap::new());
    if let Some(d) = SEEN.lock().expect("digest memo").get(path) {
        return d.clone();
    }
    let digest = hash_file(path).unwrap_or_else(|_| path.display().to_string());
    SEEN.lock()
        .expect("digest memo")
        .insert(path.to_path_buf(), digest.clone());
    digest
}

fn hash_file(path: &Path) -> std::io::Result<String> {
    let mut hasher = blake3::Hasher::new();
    hasher.update_reader(fs::File::open(path)?)?;
    Ok(hasher.finalize().to_hex().to_string())
}

/// Every file under `dir` (but the list itself), as paths relative to it, sorted.
fn files_under(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut todo = vec![PathBuf::new()];
    while let Some(rel) = todo.pop() {
        for entry in fs::read_dir(dir.join(&rel))
            .with_context(|| format!("listing {}", dir.join(&rel).display()))?
        {
            let entry = entry?;
            let name = rel.join(entry.file_name());
            if entry.file_type()?.is_dir() {
                todo.push(name);
            } else if !name.to_string_lossy().starts_with(CHECKSUMS) {
                out.push(name);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Writes [`CHECKSUMS`] into `dir` (through a temporary file and a rename).
fn write_checksums(dir: &Path) -> Result<()> {
    let mut text = String::new();
    for name in files_under(dir)? {
        let file = dir.join(&name);
        let size = fs::metadata(&file)?.len();
        let hash = hash_file(&file).with_context(|| format!("hashing {}", file.display()))?;
        text += &format!("{hash} {size} {}\n", name.to_string_lossy());
    }
    let tmp = dir.join(format!("{CHECKSUMS}.tmp-{}", std::process::id()));
    fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    fs::rename(&tmp, dir.join(CHECKSUMS))
        .with_context(|| format!("writing {}", dir.join(CHECKSUMS).display()))
}

/// `(hash, size, relative path)` per line; None when a line is not of that form.
fn parse_checksums(text: &str) -> Option<Vec<(String, u64, String)>> {
    text.lines()
        .map(|line| {
            let mut parts = line.splitn(3, ' ');
            let hash = parts.next()?.to_string();
            let size = parts.next()?.parse().ok()?;
            let name = parts.next()?.to_string();
            (hash.len() == 64).then_some((hash, size, name))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_entry_is_built_once_and_then_reused() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::new(dir.path());
        let key = key_of(&("stage inputs", 1));
        let mut builds = 0;
        for expected in [Origin::Built, Origin::Cached] {
            let (path, origin) = cache
                .get_or_build("data", &key, |out| {
                    builds += 1;
                    Ok(fs::write(out.join("a.txt"), "hello")?)
                })
                .unwrap();
            assert_eq!(origin, expected);
            assert_eq!(fs::read_to_string(path.join("a.txt")).unwrap(), "hello");
        }
        assert_eq!(builds, 1);
    }

    #[test]
    fn a_failed_or_killed_build_leaves_no_entry() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::new(dir.path());
        let failed = cache.get_or_build("data", "k1", |out| {
            fs::write(out.join("half.txt"), "half")?;
            anyhow::bail!("interrupted")
        });
        assert!(failed.is_err());
        assert!(!cache.contains("data", "k1"));
        assert_eq!(
            fs::read_dir(dir.path().join("data")).unwrap().count(),
            0,
            "temporary folder removed"
        );
        // A build killed mid-way (a temporary folder of a process that no longer exists)
        // does not count as an entry and is cleaned up by the next build of that key.
        let abandoned = dir.path().join("data").join(".tmp-k2-999999999");
        fs::create_dir_all(&abandoned).unwrap();
        assert!(!cache.contains("data", "k2"));
        cache
            .get_or_build("data", "k2", |out| Ok(fs::write(out.join("x"), "1")?))
            .unwrap();
        assert!(!abandoned.exists());
    }

    #[test]
    fn threads_asking_for_one_entry_at_once_build_it_once() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::new(dir.path());
        let builds = std::sync::atomic::AtomicUsize::new(0);
        std::thread::scope(|s| {
            for _ in 0..4 {
                s.spawn(|| {
                    let (path, _) = cache
                        .get_or_build("vocabulary", "shared", |out| {
                            builds.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                            std::thread::sleep(std::time::Duration::from_millis(50));
                            Ok(fs::write(out.join("v.bin"), "words")?)
                        })
                        .unwrap();
                    assert_eq!(fs::read_to_string(path.join("v.bin")).unwrap(), "words");
                });
            }
        });
        assert_eq!(builds.into_inner(), 1);
    }

    #[test]
    fn a_damaged_entry_is_moved_aside_and_built_again() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::new(dir.path());
        let build = |out: &Path| -> Result<()> {
            fs::create_dir(out.join("sub"))?;
            fs::write(out.join("sub/run.bin"), "the whole output")?;
            Ok(fs::write(out.join("log.json"), "{}")?)
        };
        let (path, _) = cache.get_or_build("classical", "k", build).unwrap();
        assert!(
            fs::read_to_string(path.join(CHECKSUMS))
                .unwrap()
                .contains("sub/run.bin")
        );
        // Truncated, changed in place (same size), removed: each is found and rebuilt.
        let damage: [&dyn Fn(&Path); 3] = [
            &|p| fs::write(p.join("sub/run.bin"), "the whole").unwrap(),
            &|p| fs::write(p.join("sub/run.bin"), "THE whole output").unwrap(),
            &|p| fs::remove_file(p.join("log.json")).unwrap(),
        ];
        for (i, d) in damage.iter().enumerate() {
            d(&path);
            let (again, origin) = cache.get_or_build("classical", "k", build).unwrap();
            assert_eq!(origin, Origin::Built, "damage {i}");
            assert_eq!(
                fs::read_to_string(again.join("sub/run.bin")).unwrap(),
                "the whole output"
            );
            assert_eq!(
                cache.get_or_build("classical", "k", build).unwrap().1,
                Origin::Cached
            );
        }
        assert_eq!(fs::read_dir(dir.path().join("damaged")).unwrap().count(), 1);
        // An entry without checksums (an older locbench's) is kept and given them.
        fs::remove_file(path.join(CHECKSUMS)).unwrap();
        assert_eq!(
            cache.get_or_build("classical", "k", build).unwrap().1,
            Origin::Cached
        );
        assert!(path.join(CHECKSUMS).exists());
    }

    #[test]
    fn stale_temporary_folders_are_removed_at_the_start_of_a_run() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::new(dir.path());
        let dead = dir.path().join("learned").join(".tmp-abc-999999999");
        let alive = dir
            .path()
            .join("learned")
            .join(format!(".tmp-def-{}", std::process::id()));
        fs::create_dir_all(&dead).unwrap();
        fs::create_dir_all(&alive).unwrap();
        assert_eq!(cache.remove_stale().unwrap(), 1);
        assert!(!dead.exists() && alive.exists());
    }

    #[test]
    fn keys_change_with_any_input() {
        assert_eq!(key_of(&("a", 1.0)), key_of(&("a", 1.0)));
        assert_ne!(key_of(&("a", 1.0)), key_of(&("a", 1.5)));
        assert_eq!(key_of(&1).len(), 32);
    }
}
