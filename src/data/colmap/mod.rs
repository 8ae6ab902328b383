//! COLMAP sparse models (Schönberger and Frahm 2016), what hloc, Nerfstudio, instant-ngp's
//! colmap2nerf and most SfM tutorials end in: `cameras`, `images` and `points3D`, as `.txt` or
//! `.bin` (little endian), with the images they were made from.
//!
//! - `cameras.txt`: `CAMERA_ID MODEL WIDTH HEIGHT PARAMS...`;
//! - `images.txt`: two lines per image, `IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME`, the
//!   world-to-camera pose (x_cam = R(q) x_world + t, OpenCV axes), then its 2D points as
//!   `X Y POINT3D_ID` triples (-1: not triangulated), an empty line for none;
//! - `points3D.txt`: `POINT3D_ID X Y Z R G B ERROR` and the track, `IMAGE_ID POINT2D_IDX` pairs.
//!
//! The binary files hold the same records: `cameras.bin` a u64 count, then per camera u32 id,
//! i32 model id, u64 width and height and the model's f64 parameters; `images.bin` a u64
//! count, then per image u32 id, 4 + 3 f64 pose, u32 camera id, the NUL-terminated name, a u64
//! count of 2D points and per point f64 x, y and u64 point id (u64::MAX: none);
//! `points3D.bin` a u64 count, then per point u64 id, 3 f64, 3 u8 colour, f64 error, u64
//! track length and per element u32 image id and u32 2D point index.
//!
//! COLMAP puts the centre of the upper left pixel at (0.5, 0.5), OpenCV (and locbench) at
//! (0, 0): the principal point and the 2D points move by half a pixel on import.

mod binary;
mod model;
mod text;

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use super::parse::{dataset_name, read_text, relative_path};
use super::{DataError, Dataset, Frame};
use crate::geometry::Camera;

pub use model::{
    At, ModelCamera, ModelImage, Point2D, Point3D, SUPPORTED_MODELS, params_of, supported_model,
    to_camera,
};

/// Where the model may lie under the data set root, in the order they are tried.
pub const MODEL_FOLDERS: [&str; 3] = ["sparse/0", "sparse", "."];
/// The folder the image names are relative to, when the root has one (else the root).
pub const IMAGES_FOLDER: &str = "images";

/// How a suite or the command line splits a model into training images and queries.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum SplitRule {
    /// Every image is a training image (no queries).
    #[default]
    AllTrain,
    /// Every Nth image in name order, starting with the first, is a query (the NeRF
    /// convention, `llffhold = 8`).
    TestEvery(usize),
    /// The images named in this file (one name per line, as in `images.txt`; further fields on
    /// a line, as in hloc's `queries_with_intrinsics.txt`, are ignored) are queries.
    TestList(PathBuf),
}

/// A whole model, cross-checked: every image's camera exists, every observed point exists,
/// every track element names an existing image and 2D point.
#[derive(Debug, Clone)]
pub struct Model {
    pub cameras: BTreeMap<u32, ModelCamera>,
    pub images: Vec<ModelImage>,
    pub points: HashMap<u64, Point3D>,
    /// The files read, for messages.
    pub cameras_file: PathBuf,
    pub images_file: PathBuf,
    pub points_file: PathBuf,
}

/// Reads the COLMAP model under `root` (see [`MODEL_FOLDERS`]) and its images (under
/// `root/images` when there is such a folder, else `root`), split by `rule`.
pub fn read(root: &Path, rule: &SplitRule) -> Result<Dataset, DataError> {
    let dir = find_model(root)?;
    let model = read_model(&dir)?;
    let images_dir = match root.join(IMAGES_FOLDER).is_dir() {
        true => PathBuf::from(IMAGES_FOLDER),
        false => PathBuf::new(),
    };
    let mut images: Vec<&ModelImage> = model.images.iter().collect();
    images.sort_by(|a, b| a.name.cmp(&b.name));
    if images.is_empty() {
        return Err(DataError::file(
            &model.images_file,
            "the model has no registered images",
        ));
    }
    if let Some(pair) = images.windows(2).find(|p| p[0].name == p[1].name) {
        return Err(pair[1].at.error(
            &model.images_file,
            "NAME",
            format!(
                "duplicate image {}: image {} has the same name",
                pair[1].name, pair[0].id
            ),
        ));
    }
    let mut frames = Vec::with_capacity(images.len());
    for image in &images {
        let path = relative_path(&model.images_file, 0, "NAME", &image.name)
            .map_err(|e| image.at.relocate(e))?;
        let path = images_dir.join(path);
        frames.push(Frame {
            image: path,
            split: "train".to_string(),
            pose: image.pose,
            depth: None,
        });
    }
    check_images_exist(root, &model, &images, &frames)?;
    assign_splits(root, rule, &images, &mut frames)?;
    let (camera, split_cameras) = split_cameras(&model, &images, &frames)?;
    Ok(Dataset {
        name: dataset_name(root),
        root: root.to_path_buf(),
        camera,
        split_cameras,
        frames,
    })
}

/// The first of [`MODEL_FOLDERS`] that holds a `cameras.bin` or `cameras.txt`.
pub fn find_model(root: &Path) -> Result<PathBuf, DataError> {
    MODEL_FOLDERS
        .iter()
        .map(|f| root.join(f))
        .find(|d| d.join("cameras.bin").is_file() || d.join("cameras.txt").is_file())
        .ok_or_else(|| {
            DataError::file(
                &root.join("sparse/0/cameras.bin"),
                format!(
                    "not found, nor cameras.txt, nor either in {}: no COLMAP model under {}",
                    MODEL_FOLDERS[1..]
                        .iter()
                        .map(|f| root.join(f).display().to_string())
                        .collect::<Vec<_>>()
                        .join(" or "),
                    root.display()
                ),
            )
        })
}

/// Reads the model in `dir`: the binary files when all three are there (COLMAP prefers
/// them too), else the text files.
pub fn read_model(dir: &Path) -> Result<Model, DataError> {
    let names = ["cameras", "images", "points3D"];
    let has = |ext: &str| {
        names
            .iter()
            .all(|n| dir.join(format!("{n}.{ext}")).is_file())
    };
    let ext = match (has("bin"), has("txt")) {
        (true, _) => "bin",
        (false, true) => "txt",
        (false, false) => {
            let missing = names
                .iter()
                .find(|n| {
                    !dir.join(format!("{n}.bin")).is_file()
                        && !dir.join(format!("{n}.txt")).is_file()
                })
                .unwrap_or(&"points3D");
            return Err(DataError::file(
                &dir.join(format!("{missing}.bin")),
                "not found, nor its .txt: a COLMAP model needs cameras, images and points3D, all .bin or all .txt",
            ));
        }
    };
    let [cameras_file, images_file, points_file] = names.map(|n| dir.join(format!("{n}.{ext}")));
    let (cameras, images, points) = if ext == "bin" {
        (
            binary::read_cameras_bin(&cameras_file)?,
            binary::read_images_bin(&images_file)?,
            binary::read_points_bin(&points_file)?,
        )
    } else {
        (
            text::read_cameras_txt(&cameras_file)?,
            text::read_images_txt(&images_file)?,
            text::read_points_txt(&points_file)?,
        )
    };
    let model = Model {
        cameras,
        images,
        points: points.iter().map(|(id, (p, _))| (*id, p.clone())).collect(),
        cameras_file,
        images_file,
        points_file,
    };
    cross_check(&model, &points)?;
    Ok(model)
}

/// Every image's camera and observed points exist, and every track element names an image
/// and one of its 2D points.
fn cross_check(model: &Model, points: &HashMap<u64, (Point3D, At)>) -> Result<(), DataError> {
    let mut by_id: HashMap<u32, &ModelImage> = HashMap::new();
    for image in &model.images {
        if by_id.insert(image.id, image).is_some() {
            return Err(image.at.error(
                &model.images_file,
                "IMAGE_ID",
                format!("image id {} is listed twice", image.id),
            ));
        }
        if !model.cameras.contains_key(&image.camera_id) {
            return Err(image.at.error(
                &model.images_file,
                "CAMERA_ID",
                format!(
                    "camera {} of image {} is not in {}",
                    image.camera_id,
                    image.name,
                    model.cameras_file.display()
                ),
            ));
        }
        for (k, p) in image.points2d.iter().enumerate() {
            let Some(id) = p.point3d else { continue };
            if !points.contains_key(&id) {
                // The 2D points are on the line after the pose in images.txt.
                let at = match image.at {
                    At::Line(n) => At::Line(n + 1),
                    other => other,
                };
                return Err(at.error(
                    &model.images_file,
                    "POINT3D_ID",
                    format!(
                        "2D point {k} of image {} observes 3D point {id}, which is not in {}",
                        image.name,
                        model.points_file.display()
                    ),
                ));
            }
        }
    }
    for (id, (point, at)) in points {
        for &(image_id, idx) in &point.track {
            let Some(image) = by_id.get(&image_id) else {
                return Err(at.error(
                    &model.points_file,
                    "TRACK",
                    format!(
                        "3D point {id} is observed by image {image_id}, which is not in the model"
                    ),
                ));
            };
            if idx as usize >= image.points2d.len() {
                return Err(at.error(
                    &model.points_file,
                    "TRACK",
                    format!(
                        "3D point {id} is observed by 2D point {idx} of image {image_id}, which has {} 2D points",
                        image.points2d.len()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The first image whose file is missing, at its line (or record) and field NAME, with how
/// many are missing in all.
fn check_images_exist(
    root: &Path,
    model: &Model,
    images: &[&ModelImage],
    frames: &[Frame],
) -> Result<(), DataError> {
    let missing: Vec<usize> = (0..frames.len())
        .filter(|&i| !root.join(&frames[i].image).is_file())
        .collect();
    let Some(&first) = missing.first() else {
        return Ok(());
    };
    Err(images[first].at.error(
        &model.images_file,
        "NAME",
        format!(
            "image file {} not found under {} ({} of the {} registered images are missing)",
            frames[first].image.display(),
            root.display(),
            missing.len(),
            frames.len()
        ),
    ))
}

/// Moves the queries of `rule` into split `test` (frames are in name order).
fn assign_splits(
    root: &Path,
    rule: &SplitRule,
    images: &[&ModelImage],
    frames: &mut [Frame],
) -> Result<(), DataError> {
    match rule {
        SplitRule::AllTrain => {}
        SplitRule::TestEvery(n) => {
            if *n < 2 {
                return Err(DataError::file(
                    root,
                    format!("test_every must be at least 2 (every Nth image is a query), not {n}"),
                ));
            }
            for f in frames.iter_mut().step_by(*n) {
                f.split = "test".to_string();
            }
        }
        SplitRule::TestList(list) => {
            let path = if list.is_absolute() {
                list.clone()
            } else {
                root.join(list)
            };
            let text = read_text(&path)?;
            let index: HashMap<&str, usize> = images
                .iter()
                .enumerate()
                .map(|(i, image)| (image.name.as_str(), i))
                .collect();
            let mut any = false;
            for (i, line) in text.lines().enumerate() {
                let Some(name) = line.split_whitespace().next() else {
                    continue;
                };
                if name.starts_with('#') {
                    continue;
                }
                let Some(&k) = index.get(name) else {
                    return Err(DataError::field(
                        &path,
                        i + 1,
                        "image",
                        format!("{name:?} is not a registered image of the model"),
                    ));
                };
                frames[k].split = "test".to_string();
                any = true;
            }
            if !any {
                return Err(DataError::file(&path, "names no image: no queries"));
            }
        }
    }
    if frames.iter().all(|f| f.split == "test") {
        return Err(DataError::file(
            root,
            "every image is a query: no training images are left",
        ));
    }
    Ok(())
}

/// The data set's camera (that of split `train`) and the cameras of the other splits where
/// they differ. locbench holds one camera per split: cameras of equal values (COLMAP often
/// gives each image its own camera id) are one camera, and a split whose images have
/// different intrinsics is refused at its first image that differs.
fn split_cameras(
    model: &Model,
    images: &[&ModelImage],
    frames: &[Frame],
) -> Result<(Camera, BTreeMap<String, Camera>), DataError> {
    let mut of_split: BTreeMap<&str, (&Camera, &ModelImage)> = BTreeMap::new();
    for (image, frame) in images.iter().zip(frames) {
        let camera = &model.cameras[&image.camera_id].camera;
        match of_split.get(frame.split.as_str()) {
            None => {
                of_split.insert(&frame.split, (camera, image));
            }
            Some((first, first_image)) if *first != camera => {
                return Err(image.at.error(
                    &model.images_file,
                    "CAMERA_ID",
                    format!(
                        "image {} has camera {} ({}) where {} of the same split {:?} has camera {} ({}): locbench \
                         holds one camera per split; undistort the model to one PINHOLE camera \
                         (`colmap image_undistorter`) or split it so that each split has one camera",
                        image.name,
                        image.camera_id,
                        describe(camera),
                        first_image.name,
                        frame.split,
                        first_image.camera_id,
                        describe(first)
                    ),
                ));
            }
            Some(_) => {}
        }
    }
    let main = of_split
        .get("train")
        .or_else(|| of_split.values().next())
        .map(|(c, _)| (*c).clone())
        .expect("at least one image");
    let others = of_split
        .iter()
        .filter(|(_, (c, _))| **c != main)
        .map(|(s, (c, _))| (s.to_string(), (*c).clone()))
        .collect();
    Ok((main, others))
}

fn describe(c: &Camera) -> String {
    format!(
        "{}x{} px, fx {}, fy {}, cx {}, cy {}, k1 {}, k2 {}, p1 {}, p2 {}",
        c.width, c.height, c.fx, c.fy, c.cx, c.cy, c.k1, c.k2, c.p1, c.p2
    )
}
