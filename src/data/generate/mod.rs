//! Rendered data sets: plan every frame (pose, mode, dynamic objects, seed), render them on
//! all cores, and write them as a locbench manifest v1 into a cache entry.

pub mod atrium;
pub mod quadrotor;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use image::ImageEncoder;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

use crate::data::{Dataset, Frame};
use crate::geometry::Camera;
use crate::geometry::Pose;
use crate::render::{Conditions, Mode, Renderer, jpeg_bytes};
use crate::scene::{Scene, Surface};

/// The scene and conditions of one capture: `None` is the data set's own scene (the
/// training day's).
#[derive(Debug, Clone, Default)]
pub struct CaptureSetup {
    pub scene: Option<Scene>,
    pub conditions: Conditions,
}

/// One image to render.
#[derive(Debug, Clone)]
pub struct PlannedFrame {
    pub split: String,
    pub index: usize,
    pub pose: Pose,
    pub mode: Mode,
    /// Surfaces present in this image only (pedestrians, the quadrotor's target object).
    pub dynamic: Vec<Surface>,
    /// Apply domain randomization (seed 002) after rendering.
    pub randomize: bool,
    pub seed: u64,
    /// Capture mode: index of the `CaptureSetup` this frame is taken under.
    pub capture: usize,
}

impl PlannedFrame {
    pub fn image_path(&self) -> PathBuf {
        PathBuf::from(format!("images/{}/{:05}.png", self.split, self.index))
    }

    pub fn depth_path(&self) -> PathBuf {
        PathBuf::from(format!("depth/{}/{:05}.png", self.split, self.index))
    }
}

/// A seed for one item of a split, independent of the order items are produced in.
pub fn item_seed(seed: u64, split: &str, index: usize) -> u64 {
    let mut h = blake3::Hasher::new();
    h.update(&seed.to_le_bytes());
    h.update(split.as_bytes());
    h.update(&(index as u64).to_le_bytes());
    u64::from_le_bytes(h.finalize().as_bytes()[..8].try_into().unwrap())
}

pub fn item_rng(seed: u64, split: &str, index: usize) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(item_seed(seed, split, index))
}

/// Renders `frames` into `out` (images/, depth/) on all cores and returns the data set's
/// frames in plan order: model frames from `scene`, capture frames under their
/// `captures[f.capture]`, one renderer at a time (each holds its textures and shadows).
/// Every image depends only on its own plan entry, so the bytes are the same whatever the
/// number of threads. Frames of a split in `split_cameras` are taken with that camera
/// instead of `camera`; those of a split in `jpeg` are written as JPEG files
/// (`images/<split>/<index>.jpg`) at that quality, the others as PNG.
#[allow(clippy::too_many_arguments)]
pub fn render_frames(
    name: &str,
    scene: &Scene,
    captures: &[CaptureSetup],
    camera: &Camera,
    split_cameras: &BTreeMap<String, Camera>,
    jpeg: &BTreeMap<String, u8>,
    frames: &[PlannedFrame],
    out: &Path,
    quiet: bool,
) -> Result<Dataset> {
    let image_path = |f: &PlannedFrame| match jpeg.get(&f.split) {
        Some(_) => f.image_path().with_extension("jpg"),
        None => f.image_path(),
    };
    for f in frames {
        for path in [image_path(f), f.depth_path()] {
            std::fs::create_dir_all(out.join(path.parent().unwrap()))?;
        }
    }
    let progress =
        crate::progress::progress_bar(frames.len() as u64, &format!("rendering {name}"), quiet);
    // Groups: model mode, then each capture setup.
    let groups = std::iter::once(None).chain((0..captures.len()).map(Some));
    for group in groups {
        let in_group = |f: &&PlannedFrame| match group {
            None => f.mode == Mode::Model,
            Some(c) => f.mode == Mode::Capture && f.capture == c,
        };
        let todo: Vec<&PlannedFrame> = frames.iter().filter(in_group).collect();
        if todo.is_empty() {
            continue;
        }
        let renderer = match group {
            None => Renderer::new(scene, Mode::Model),
            Some(c) => {
                let setup = &captures[c];
                let scene = setup.scene.as_ref().unwrap_or(scene);
                Renderer::with_conditions(scene, Mode::Capture, &setup.conditions)
            }
        };
        todo.par_iter().try_for_each(|f| -> Result<()> {
            let camera = split_cameras.get(&f.split).unwrap_or(camera);
            let mut rendered = renderer.render(camera, &f.pose, &f.dynamic, f.seed);
            if f.randomize {
                let mut rng = Xoshiro256PlusPlus::seed_from_u64(f.seed ^ 0x5eed_d0a1);
                crate::render::randomize_domain(&mut rendered.rgb, &mut rng);
            }
            let path = out.join(image_path(f));
            match jpeg.get(&f.split) {
                Some(&quality) => std::fs::write(&path, jpeg_bytes(&rendered.rgb, quality))
                    .with_context(|| format!("writing {}", path.display()))?,
                None => write_png_rgb(&path, &rendered.rgb)?,
            }
            write_png_depth(&out.join(f.depth_path()), &rendered.depth_png())?;
            progress.inc(1);
            Ok(())
        })?;
    }
    progress.finish_and_clear();
    Ok(Dataset {
        name: name.to_string(),
        root: out.to_path_buf(),
        camera: camera.clone(),
        split_cameras: split_cameras.clone(),
        frames: frames
            .iter()
            .map(|f| Frame {
                image: image_path(f),
                split: f.split.clone(),
                pose: f.pose,
                depth: Some(f.depth_path()),
            })
            .collect(),
    })
}

/// PNGs filtered by the row above: every image is decoded many times (features per type, the
/// maps, the ground truth of each query), and the png crate unfilters Paeth rows (which the
/// adaptive filter picks for most rows) byte by byte: at 1280 x 960 `Up` decodes a depth image
/// in 4.1 ms against 9.1 and a colour image in 5.7 against 10.6, for files 35% and 9% larger.
fn png_encoder(path: &Path) -> Result<PngEncoder<std::io::BufWriter<std::fs::File>>> {
    let file =
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    Ok(PngEncoder::new_with_quality(
        std::io::BufWriter::new(file),
        CompressionType::Fast,
        FilterType::Up,
    ))
}

fn write_png_rgb(path: &Path, img: &image::RgbImage) -> Result<()> {
    png_encoder(path)?
        .write_image(
            img.as_raw(),
            img.width(),
            img.height(),
            image::ExtendedColorType::Rgb8,
        )
        .with_context(|| format!("writing {}", path.display()))
}

fn write_png_depth(
    path: &Path,
    img: &image::ImageBuffer<image::Luma<u16>, Vec<u16>>,
) -> Result<()> {
    let bytes: Vec<u8> = img.as_raw().iter().flat_map(|v| v.to_ne_bytes()).collect();
    png_encoder(path)?
        .write_image(
            &bytes,
            img.width(),
            img.height(),
            image::ExtendedColorType::L16,
        )
        .with_context(|| format!("writing {}", path.display()))
}
