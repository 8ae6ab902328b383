//! The parsing helpers every importer shares: numbers and fields with their file, line and
//! field named on failure, quaternions and rotation blocks checked, paths kept under the
//! data's root, and image sizes from the headers.

use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};

use nalgebra::Matrix3;

use super::DataError;

/// How far from 1 a quaternion's norm may be and still be taken (and normalized).
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-2;

/// How far from orthonormal (largest entry of |R^T R - I|) a rotation block may be.
pub const ROTATION_TOLERANCE: f64 = 1e-2;

/// Reads a whole text file, naming it on failure.
pub fn read_text(path: &Path) -> Result<String, DataError> {
    std::fs::read_to_string(path).map_err(|e| DataError::file(path, format!("cannot read: {e}")))
}

/// The fields of a line separated by whitespace and/or commas (empty ones dropped).
pub fn split_fields(line: &str) -> Vec<&str> {
    line.split(|c: char| c.is_whitespace() || c == ',')
        .filter(|s| !s.is_empty())
        .collect()
}

/// Parses one numeric field: an error naming `field` unless it is a finite number.
pub fn parse_number(file: &Path, line: usize, field: &str, text: &str) -> Result<f64, DataError> {
    let text = text.trim();
    if text.is_empty() {
        return Err(DataError::field(
            file,
            line,
            field,
            "empty, expected a number",
        ));
    }
    let value: f64 = text
        .parse()
        .map_err(|_| DataError::field(file, line, field, format!("not a number: {text:?}")))?;
    if value.is_nan() {
        return Err(DataError::field(
            file,
            line,
            field,
            format!("NaN is not allowed: {text:?}"),
        ));
    }
    if value.is_infinite() {
        return Err(DataError::field(
            file,
            line,
            field,
            format!("infinite value is not allowed: {text:?}"),
        ));
    }
    Ok(value)
}

/// Checks that a line has exactly the columns `names`. Too few: the error names the first
/// missing column; too many: the first extra one, by its 1-based position.
pub fn check_column_count(
    file: &Path,
    line: usize,
    fields: &[&str],
    names: &[&str],
) -> Result<(), DataError> {
    let (found, expected) = (fields.len(), names.len());
    if found == expected {
        return Ok(());
    }
    let want = format!(
        "expected {expected} columns ({}), found {found}",
        names.join(" ")
    );
    if found < expected {
        Err(DataError::field(
            file,
            line,
            names[found],
            format!("missing: {want}"),
        ))
    } else {
        let extra = fields[expected];
        Err(DataError::field(
            file,
            line,
            &format!("column {}", expected + 1),
            format!("unexpected extra value {extra:?}: {want}"),
        ))
    }
}

/// Parses exactly `N` numeric fields named `names` (count checked first).
pub fn parse_numbers<const N: usize>(
    file: &Path,
    line: usize,
    fields: &[&str],
    names: [&str; N],
) -> Result<[f64; N], DataError> {
    check_column_count(file, line, fields, &names)?;
    let mut values = [0.0; N];
    for ((value, name), text) in values.iter_mut().zip(names).zip(fields) {
        *value = parse_number(file, line, name, text)?;
    }
    Ok(values)
}

/// A quaternion (w, x, y, z) that should be a rotation: with a norm within
/// [`QUATERNION_NORM_TOLERANCE`] of 1 it is returned normalized (untouched when it already
/// is unit to rounding, so that writing and reading a pose gives the same bits); otherwise
/// an error naming `fields` and the norm.
pub fn unit_quaternion(
    file: &Path,
    line: usize,
    fields: &str,
    wxyz: [f64; 4],
) -> Result<[f64; 4], DataError> {
    let norm = wxyz.iter().map(|v| v * v).sum::<f64>().sqrt();
    let off = (norm - 1.0).abs();
    if off.is_nan() || off > QUATERNION_NORM_TOLERANCE {
        return Err(DataError::field(
            file,
            line,
            fields,
            format!(
                "quaternion norm {norm:.4} is not close to 1 (allowed 1 ± {QUATERNION_NORM_TOLERANCE}): not a rotation"
            ),
        ));
    }
    if off <= 4.0 * f64::EPSILON {
        Ok(wxyz)
    } else {
        Ok(wxyz.map(|v| v / norm))
    }
}

/// Checks that `r` is close to a rotation: orthonormal within [`ROTATION_TOLERANCE`] and
/// with a positive determinant (not a reflection).
pub fn check_rotation(
    file: &Path,
    line: usize,
    field: &str,
    r: &Matrix3<f64>,
) -> Result<(), DataError> {
    let deviation = (r.transpose() * r - Matrix3::identity()).abs().max();
    if deviation.is_nan() || deviation > ROTATION_TOLERANCE {
        return Err(DataError::field(
            file,
            line,
            field,
            format!(
                "not a rotation: R^T R differs from the identity by up to {deviation:.3e} (allowed {ROTATION_TOLERANCE})"
            ),
        ));
    }
    let det = r.determinant();
    if det.is_nan() || det <= 0.0 {
        return Err(DataError::field(
            file,
            line,
            field,
            format!("not a rotation: determinant {det:.4} (a reflection, expected +1)"),
        ));
    }
    Ok(())
}

/// A path relative to a data set root, as a data file names it: not empty, not absolute,
/// no `..` (so that it can neither escape the root on reading nor on export).
pub fn relative_path(
    file: &Path,
    line: usize,
    field: &str,
    text: &str,
) -> Result<PathBuf, DataError> {
    let text = text.trim();
    if text.is_empty() {
        return Err(DataError::field(file, line, field, "empty path"));
    }
    let path = Path::new(text);
    let mut clean = PathBuf::new();
    for component in path.components() {
        match component {
            Component::Normal(part) => clean.push(part),
            Component::CurDir => {}
            Component::ParentDir | Component::RootDir | Component::Prefix(_) => {
                return Err(DataError::field(
                    file,
                    line,
                    field,
                    format!("path {text:?} must be relative to the data set root, without `..`"),
                ));
            }
        }
    }
    if clean.as_os_str().is_empty() {
        return Err(DataError::field(
            file,
            line,
            field,
            format!("path {text:?} names no file"),
        ));
    }
    Ok(clean)
}

/// Refuses an image path listed twice, naming both places.
#[derive(Debug, Default)]
pub struct UniqueImages {
    seen: HashMap<PathBuf, (PathBuf, usize)>,
}

impl UniqueImages {
    pub fn new() -> Self {
        Self::default()
    }

    /// Records `image` as listed on `file:line`, or the error naming both lines.
    pub fn insert(&mut self, image: &Path, file: &Path, line: usize) -> Result<(), DataError> {
        let key: PathBuf = image
            .components()
            .filter(|c| !matches!(c, Component::CurDir))
            .collect();
        if let Some((first_file, first_line)) = self.seen.get(&key) {
            let first = if first_file == file {
                format!("line {first_line}")
            } else {
                format!("{}:{first_line}", first_file.display())
            };
            return Err(DataError::field(
                file,
                line,
                "image",
                format!(
                    "duplicate image {}: already listed on {first}",
                    image.display()
                ),
            ));
        }
        self.seen.insert(key, (file.to_path_buf(), line));
        Ok(())
    }
}

/// The name of a data set: its folder's name (`.` and the like resolved first).
pub fn dataset_name(root: &Path) -> String {
    let resolved = std::fs::canonicalize(root).unwrap_or_else(|_| root.to_path_buf());
    resolved
        .file_name()
        .or_else(|| root.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "dataset".to_string())
}

/// Width and height of the image at `root/image`, read from its header.
pub fn image_size(root: &Path, image: &Path) -> Result<(u32, u32), DataError> {
    let path = root.join(image);
    image::image_dimensions(&path)
        .map_err(|e| DataError::file(&path, format!("cannot read the image size: {e}")))
}

/// The split lists of a scene that has a train and a test list, as (file name, split), for
/// those present; an error naming the train list when neither is, so that a wrong folder is
/// refused with what was expected there.
pub fn split_lists<'a>(
    root: &Path,
    train: &'a str,
    test: &'a str,
    kind: &str,
) -> Result<Vec<(&'a str, &'static str)>, DataError> {
    let lists: Vec<(&str, &str)> = [(train, "train"), (test, "test")]
        .into_iter()
        .filter(|(f, _)| root.join(f).is_file())
        .collect();
    if lists.is_empty() {
        return Err(DataError::file(
            &root.join(train),
            format!(
                "not found, and neither is {test}: {} is not a {kind} scene",
                root.display()
            ),
        ));
    }
    Ok(lists)
}
