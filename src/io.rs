//! Files that appear whole or not at all: every writer of a finished output writes to a
//! temporary sibling (`.<name>.tmp-<process id>`, so that two processes never share one)
//! and renames it into place, so that an interrupted run leaves nothing that looks complete.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

/// The temporary sibling that [`write_atomic_with`] writes `path` through.
pub fn temp_sibling(path: &Path) -> Result<PathBuf> {
    let name = path
        .file_name()
        .with_context(|| format!("{} has no file name", path.display()))?
        .to_string_lossy();
    Ok(path.with_file_name(format!(".{name}.tmp-{}", std::process::id())))
}

/// Runs `write` on the temporary sibling of `path` (a file or a folder it creates), then
/// renames that over `path`; on an error the sibling is removed and `path` left as it was.
pub fn write_atomic_with<T>(path: &Path, write: impl FnOnce(&Path) -> Result<T>) -> Result<T> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let tmp = temp_sibling(path)?;
    let remove = |tmp: &Path| {
        let _ = std::fs::remove_file(tmp).or_else(|_| std::fs::remove_dir_all(tmp));
    };
    let value = match write(&tmp) {
        Ok(v) => v,
        Err(e) => {
            remove(&tmp);
            return Err(e);
        }
    };
    std::fs::rename(&tmp, path).with_context(|| format!("moving into {}", path.display()))?;
    Ok(value)
}

/// Writes `bytes` to `path` through [`write_atomic_with`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, |tmp| {
        std::fs::write(tmp, bytes).with_context(|| format!("writing {}", tmp.display()))
    })
}

/// A name usable in a file name: letters, digits, `-`, `_` and `.` kept, others `-`.
pub fn file_part(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            'a'..='z' | 'A'..='Z' | '0'..='9' | '-' | '_' | '.' => c,
            _ => '-',
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_neither_the_file_nor_its_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.json");
        write_atomic(&path, b"old").unwrap();
        let err = write_atomic_with(&path, |tmp| -> Result<()> {
            std::fs::write(tmp, b"half")?;
            anyhow::bail!("interrupted")
        });
        assert!(err.is_err());
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "the temporary was left behind");
    }
}

/// Writes `value` in postcard (the cache entries' compact binary format) to `path`.
pub fn write_postcard<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let bytes = postcard::to_stdvec(value).context("encoding")?;
    std::fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))
}

/// Reads a value that [`write_postcard`] wrote.
pub fn read_postcard<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    postcard::from_bytes(&bytes).with_context(|| format!("decoding {}", path.display()))
}
