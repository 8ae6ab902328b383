//! `bench data export`: a data set written out as manifest v1, whole or not at all.

use std::path::Path;

use anyhow::{Result, bail};

use super::{Dataset, manifest};

/// Writes into a temporary sibling first, so that an interrupted export leaves no folder
/// that looks like a complete data set.
pub fn export_manifest(dataset: &Dataset, out: &Path) -> Result<()> {
    if out.exists() && std::fs::read_dir(out)?.next().is_some() {
        bail!(
            "{} exists and is not empty: choose a new folder",
            out.display()
        );
    }
    // An empty folder the user made stays theirs until the export is whole.
    crate::io::write_atomic_with(out, |tmp| {
        std::fs::create_dir_all(tmp)?;
        manifest::write(dataset, tmp)?;
        if out.exists() {
            std::fs::remove_dir(out)?;
        }
        Ok(())
    })
}
