//! Importing users' data sets: the format names a suite or the command line uses, the one
//! entry point [`import`], and the parsing helpers every importer shares, so that each
//! kind of bad input is refused the same way everywhere, with the file, line and field.
//!
//! Importers only read: they return a validated [`Dataset`] or a [`DataError`], and never
//! write anything, so nothing is ever half-imported.

use std::collections::HashMap;
use std::fmt;
use std::path::{Component, Path, PathBuf};
use std::str::FromStr;

use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

use super::{DataError, Dataset, Frame, cambridge, kitti, manifest, sevenscenes};

/// A data set format that can be imported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Format {
    /// locbench manifest v1 (`poses.csv` + `camera.toml`).
    #[serde(rename = "manifest")]
    Manifest,
    /// Cambridge Landmarks (`dataset_train.txt`, `dataset_test.txt`, `reconstruction.nvm`).
    #[serde(rename = "cambridge")]
    Cambridge,
    /// Microsoft 7-Scenes (`TrainSplit.txt`, `TestSplit.txt`, `seq-XX/`).
    #[serde(rename = "7scenes", alias = "sevenscenes", alias = "7-scenes")]
    SevenScenes,
    /// KITTI odometry (`sequences/NN/`, `poses/NN.txt`).
    #[serde(rename = "kitti")]
    Kitti,
}

impl Format {
    pub const ALL: [Format; 4] = [
        Format::Manifest,
        Format::Cambridge,
        Format::SevenScenes,
        Format::Kitti,
    ];

    /// What a folder in this format holds and where to get such data: the message a user
    /// sees when the folder is missing.
    pub fn layout(self) -> &'static str {
        match self {
            Format::Manifest => {
                "A manifest folder holds poses.csv (image,split,x,y,z,qw,qx,qy,qz[,depth]; camera-to-world) and camera.toml (width, height, fx, fy, cx, cy); `bench data export` writes one."
            }
            Format::Cambridge => {
                "Cambridge Landmarks (e.g. King's College, https://www.repository.cam.ac.uk/handle/1810/251342): unzip a scene so that the folder holds dataset_train.txt, dataset_test.txt, reconstruction.nvm and the seqN/frameNNNNN.png images they list."
            }
            Format::SevenScenes => {
                "Microsoft 7-Scenes (https://www.microsoft.com/en-us/research/project/rgb-d-dataset-7-scenes/): a scene folder with TrainSplit.txt, TestSplit.txt and seq-XX/ folders of frame-XXXXXX.color.png, .pose.txt and .depth.png (the per-sequence zips unzipped in place)."
            }
            Format::Kitti => {
                "KITTI odometry (https://www.cvlibs.net/datasets/kitti/eval_odometry.php): the root holding sequences/NN/{calib.txt, image_0/} and poses/NN.txt, or one sequences/NN folder."
            }
        }
    }

    /// The name suites and the command line use.
    pub fn name(self) -> &'static str {
        match self {
            Format::Manifest => "manifest",
            Format::Cambridge => "cambridge",
            Format::SevenScenes => "7scenes",
            Format::Kitti => "kitti",
        }
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A format name that is none of [`Format::ALL`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownFormat(pub String);

impl fmt::Display for UnknownFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = Format::ALL.iter().map(|f| f.name()).collect();
        write!(
            f,
            "unknown data set format {:?}: expected one of {}",
            self.0,
            names.join(", ")
        )
    }
}

impl std::error::Error for UnknownFormat {}

impl FromStr for Format {
    type Err = UnknownFormat;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "manifest" => Ok(Format::Manifest),
            "cambridge" => Ok(Format::Cambridge),
            "7scenes" | "7-scenes" | "sevenscenes" => Ok(Format::SevenScenes),
            "kitti" => Ok(Format::Kitti),
            _ => Err(UnknownFormat(s.to_string())),
        }
    }
}

/// What an importer cannot find in the data itself.
#[derive(Default, Clone, Debug)]
pub struct ImportOptions {
    /// Focal length in pixels, for Cambridge Landmarks without a `reconstruction.nvm`.
    pub focal: Option<f64>,
}

/// Reads and validates the data set at `path`. Nothing is written.
pub fn import(format: Format, path: &Path, options: &ImportOptions) -> Result<Dataset, DataError> {
    if !path.exists() {
        return Err(DataError::file(
            path,
            format!("not found (importing a {format} data set)"),
        ));
    }
    let dataset = match format {
        Format::Manifest => manifest::read(path),
        Format::Cambridge => cambridge::read(path, options.focal),
        Format::SevenScenes => sevenscenes::read(path),
        Format::Kitti => kitti::read(path),
    }?;
    check_image_sizes(&dataset)?;
    Ok(dataset)
}

/// Every image must have the camera's size and every depth image its colour image's (read
/// from the headers only): intrinsics of another size would give wrong poses silently.
pub fn check_image_sizes(dataset: &Dataset) -> Result<(), DataError> {
    let mut wrong: Vec<(&Frame, (u32, u32), (u32, u32))> = Vec::new();
    let mut sizes = Vec::with_capacity(dataset.frames.len());
    for f in &dataset.frames {
        let camera = dataset.camera_of(&f.split);
        let expected = (camera.width, camera.height);
        let size = image_size(&dataset.root, &f.image)?;
        if size != expected {
            wrong.push((f, size, expected));
        }
        sizes.push(size);
    }
    if let Some(&(first, size, expected)) = wrong.first() {
        let whose = match dataset.split_cameras.contains_key(&first.split) {
            true => format!("the camera of split {}", first.split),
            false => "the camera".to_string(),
        };
        return Err(DataError::file(
            &dataset.root.join(&first.image),
            format!(
                "{} x {} pixels where {whose} is {} x {} ({} of {} images differ): the camera does not fit the images",
                size.0,
                size.1,
                expected.0,
                expected.1,
                wrong.len(),
                dataset.frames.len()
            ),
        ));
    }
    for (f, size) in dataset.frames.iter().zip(sizes) {
        let Some(depth) = &f.depth else { continue };
        let d = image_size(&dataset.root, depth)?;
        if d != size {
            return Err(DataError::file(
                &dataset.root.join(depth),
                format!(
                    "depth image of {} x {} pixels, its colour image {} is {} x {}",
                    d.0,
                    d.1,
                    f.image.display(),
                    size.0,
                    size.1
                ),
            ));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Helpers shared by the importers.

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
