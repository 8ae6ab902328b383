//! Importing users' data sets: the format names a suite or the command line uses and the one
//! entry point [`import`], which dispatches to each format's reader (they share the parsing
//! helpers of [`super::parse`], so that each kind of bad input is refused the same way
//! everywhere, with the file, line and field).
//!
//! Importers only read: they return a validated [`Dataset`] or a [`DataError`], and never
//! write anything, so nothing is ever half-imported.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::colmap::SplitRule;
use super::parse::image_size;
use super::{DataError, Dataset, Frame, cambridge, colmap, kapture, kitti, manifest, sevenscenes};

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
    /// A COLMAP sparse model (`sparse/0/{cameras,images,points3D}.{bin,txt}`, `images/`).
    #[serde(rename = "colmap")]
    Colmap,
    /// kapture (`mapping/` and `query/`, each with `sensors/`).
    #[serde(rename = "kapture")]
    Kapture,
}

impl Format {
    pub const ALL: [Format; 6] = [
        Format::Manifest,
        Format::Cambridge,
        Format::SevenScenes,
        Format::Kitti,
        Format::Colmap,
        Format::Kapture,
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
            Format::Colmap => {
                "A COLMAP project (https://colmap.github.io/format.html): the folder holding sparse/0/ (or sparse/, or itself) with cameras, images and points3D as .bin or .txt, and images/ with the images they name; split it with test_every = N or test_list = \"FILE\"."
            }
            Format::Kapture => {
                "A kapture (https://github.com/naver/kapture/blob/main/kapture_format.adoc), e.g. a converted benchmark from kapture-localization: the folder holding mapping/ and query/, each with sensors/{sensors.txt, records_camera.txt, trajectories.txt, records_data/} (rigs.txt where present), or a folder holding sensors/ itself."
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
            Format::Colmap => "colmap",
            Format::Kapture => "kapture",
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
            "colmap" => Ok(Format::Colmap),
            "kapture" => Ok(Format::Kapture),
            _ => Err(UnknownFormat(s.to_string())),
        }
    }
}

/// What an importer cannot find in the data itself.
#[derive(Default, Clone, Debug)]
pub struct ImportOptions {
    /// Focal length in pixels, for Cambridge Landmarks without a `reconstruction.nvm`.
    pub focal: Option<f64>,
    /// COLMAP: every Nth image in name order is a query (split `test`), the NeRF convention.
    pub test_every: Option<usize>,
    /// COLMAP: a file naming the query images (relative to the data set root).
    pub test_list: Option<PathBuf>,
}

impl ImportOptions {
    /// How a COLMAP model is split, refused for the formats that have their own splits.
    fn split_rule(&self, format: Format, path: &Path) -> Result<SplitRule, DataError> {
        match (self.test_every, &self.test_list) {
            (None, None) => Ok(SplitRule::AllTrain),
            _ if format != Format::Colmap => Err(DataError::file(
                path,
                format!(
                    "test_every and test_list split a COLMAP model: a {format} data set has its own splits"
                ),
            )),
            (Some(_), Some(_)) => Err(DataError::file(
                path,
                "give test_every or test_list, not both",
            )),
            (Some(n), None) => Ok(SplitRule::TestEvery(n)),
            (None, Some(list)) => Ok(SplitRule::TestList(list.clone())),
        }
    }
}

/// Reads and validates the data set at `path`. Nothing is written.
pub fn import(format: Format, path: &Path, options: &ImportOptions) -> Result<Dataset, DataError> {
    if !path.exists() {
        return Err(DataError::file(
            path,
            format!("not found (importing a {format} data set)"),
        ));
    }
    let rule = options.split_rule(format, path)?;
    let dataset = match format {
        Format::Manifest => manifest::read(path),
        Format::Cambridge => cambridge::read(path, options.focal),
        Format::SevenScenes => sevenscenes::read(path),
        Format::Kitti => kitti::read(path),
        Format::Colmap => colmap::read(path, &rule),
        Format::Kapture => kapture::read(path),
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
