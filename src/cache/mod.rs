//! A keyed, atomic cache of stage outputs. An entry is a folder `<root>/<stage>/<key>/`
//! where `key` is a hash of everything the output depends on. It is built in a temporary
//! sibling folder and renamed into place only when complete, so a killed run leaves no entry
//! that looks finished, and the same inputs again are a no-op.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::{Condvar, Mutex};

use anyhow::{Context, Result};
use serde::Serialize;

/// Bumped when the meaning of cached outputs changes, so that old entries are not reused.
const CACHE_FORMAT: u32 = 1;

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

    /// The entry for `key`, built by `build` into an empty folder when it is not cached.
    /// `build` receives the temporary folder; whatever it writes there becomes the entry.
    pub fn get_or_build(
        &self,
        stage: &str,
        key: &str,
        build: impl FnOnce(&Path) -> Result<()>,
    ) -> Result<(PathBuf, Origin)> {
        let path = self.entry_path(stage, key);
        if path.is_dir() {
            return Ok((path, Origin::Cached));
        }
        // Jobs of one run may need the same entry at once (two sequences, one vocabulary):
        // one thread builds it, the others wait and take it.
        let _building = Building::claim(&path);
        if path.is_dir() {
            return Ok((path, Origin::Cached));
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
        if let Err(e) = build(&tmp) {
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

/// Removes temporary folders that killed builds of `key` left behind (their process is gone).
fn remove_abandoned(parent: &Path, key: &str) -> Result<()> {
    let prefix = format!(".tmp-{key}-");
    let Ok(entries) = fs::read_dir(parent) else {
        return Ok(());
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if let Some(pid) = name.strip_prefix(&prefix) {
            if !Path::new("/proc").join(pid).exists() {
                fs::remove_dir_all(entry.path())?;
            }
        }
    }
    Ok(())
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
    fn keys_change_with_any_input() {
        assert_eq!(key_of(&("a", 1.0)), key_of(&("a", 1.0)));
        assert_ne!(key_of(&("a", 1.0)), key_of(&("a", 1.5)));
        assert_eq!(key_of(&1).len(), 32);
    }
}
