//! Rerun recordings of a run (issue 6): where each method put each query and how far that
//! was from the truth, as `.rrd` files (rerun 0.36.3) next to the report.
//!
//! Entity paths, colours and timelines are fixed (see the `*_path` functions and the colour
//! constants), so that recordings of two releases can be opened side by side:
//!
//! - `world/scene`: Points3D, static (sparse map or depth samples).
//! - `world/train`: Points3D and LineStrips3D of the training camera centres, static.
//! - `world/gt/{seq}`: Points3D and LineStrips3D of the ground-truth centres, static;
//!   `world/gt/{seq}/camera`: Pinhole (static) and Transform3D per frame;
//!   `world/gt/{seq}/camera/image`: the query image per frame, when asked for.
//! - `world/{method}/{training set}/{seq}`: Points3D of the estimates and LineStrips3D of
//!   their path (broken where a query was not localized), static;
//!   `.../camera`: Transform3D and Pinhole per frame (6-DoF only; Clear where none);
//!   `.../errors`: LineStrips3D from each estimate to its ground truth, coloured by error.
//! - `errors/{seq}/position_m/{method}/{training set}` and
//!   `errors/{seq}/rotation_deg/{method}/{training set}`: Scalars on `frame` (finite errors
//!   only), with a static SeriesLines giving the method's colour and name.
//! - `loss/{method}/{training set}/train` and `.../val`: Scalars on `epoch`.
//!
//! A 4-DoF method's (x, y, z, theta) targets are object positions in the camera frame: they
//! are logged as they are (points, path, error lines to their own truth), without a camera,
//! and do not line up with `world/gt`.
//!
//! `frame` is the index of the query in its sequence (the split's order in the data set);
//! `log_time` and `log_tick` are turned off so that these are the only timelines.
//! Names become path parts through [`path_part`]: `/` becomes `-` (`pnp/SIFT` ->
//! `pnp-SIFT`), any character outside `[A-Za-z0-9._-]` becomes `_`.

mod blueprint;
pub mod read;
pub mod scene;

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use rayon::prelude::*;
use rerun::components::{PinholeProjection, Radius};
use rerun::{
    Clear, EncodedImage, LineStrips3D, MediaType, Pinhole, Points3D, Quaternion, RecordingStream,
    RecordingStreamBuilder, Scalars, SeriesLines, Transform3D, ViewCoordinates,
};
use serde::{Deserialize, Serialize};

pub use blueprint::{best_of_each_family, first_look};
pub use scene::{MAP_COLOR, ScenePoints, scene_from_depth, scene_from_points};

use crate::data::{Dataset, Frame};
use crate::eval::{Family, MethodResult, QueryResult};
use crate::geometry::Camera;
use crate::geometry::Pose;
use crate::learned::{LossCurve, Target};

/// The application id every recording carries (the viewer groups recordings by it and
/// keeps one default blueprint per id).
pub const APP_ID: &str = "locbench";
/// Query index in its sequence.
pub const FRAME: &str = "frame";
/// Training epoch.
pub const EPOCH: &str = "epoch";

pub const GT_COLOR: [u8; 3] = [31, 119, 230];
pub const TRAIN_COLOR: [u8; 3] = [120, 120, 120];
/// Classical methods: warm colours, picked by a hash of the method name.
pub const CLASSICAL_PALETTE: [[u8; 3]; 6] = [
    [230, 25, 75],
    [245, 130, 48],
    [240, 50, 230],
    [128, 0, 0],
    [255, 200, 25],
    [170, 110, 40],
];
/// Learned methods: greens and purples, picked by a hash of the method name.
pub const LEARNED_PALETTE: [[u8; 3]; 6] = [
    [60, 180, 75],
    [145, 30, 180],
    [0, 128, 128],
    [170, 220, 50],
    [200, 150, 255],
    [70, 240, 200],
];
/// Reference predictors: greys (they are yardsticks, not methods).
pub const REFERENCE_PALETTE: [[u8; 3]; 2] = [[128, 128, 128], [190, 190, 190]];
/// Oracles (methods that read what users lack): violet, apart from both families.
pub const ORACLE_COLOR: [u8; 3] = [150, 70, 200];
/// Error lines: green at or below this many metres ...
pub const ERROR_GOOD_M: f64 = 0.1;
/// ... red at or above this many, yellow at their geometric mean (1 m), on a log scale.
pub const ERROR_BAD_M: f64 = 10.0;

/// How the recording's layout meets the viewer's own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BlueprintMode {
    /// The designed layout opens, whatever the viewer last showed for this app.
    #[default]
    Active,
    /// The designed layout is only the default: a layout the user arranged for this app in
    /// the viewer wins (and a viewer that has seen the app keeps its own).
    Default,
}

/// Everything one recording shows. Only methods whose `sequence` is in `sequences` are
/// recorded, so one call per sequence (with the same other fields) gives one small file per
/// sequence.
#[derive(Debug, Clone, Copy)]
pub struct RunRecording<'a> {
    /// The recording's name in the viewer (e.g. suite name and release).
    pub suite: &'a str,
    pub dataset: &'a Dataset,
    /// Training camera poses in path order.
    pub training: &'a [Pose],
    /// Evaluation sequences (split names).
    pub sequences: &'a [String],
    /// Each method's result with its per-query results.
    pub methods: &'a [(MethodResult, Vec<QueryResult>)],
    pub losses: &'a [LossCurve],
    pub scene: Option<&'a ScenePoints>,
    /// Query images downscaled to this width (never upscaled), stored as PNG; None or 0: no
    /// images.
    pub image_width: Option<u32>,
    /// The world's z axis points up (the synthetic scenes); sets the 3D view's up axis.
    pub z_up: bool,
    pub blueprint: BlueprintMode,
}

/// `[recording]`: whether a run writes a Rerun recording and how big its query images are.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecordingSpec {
    pub enabled: bool,
    /// Query images go into the recording downscaled to this width (pixels); 0: no images.
    pub image_width: u32,
    /// Scene points sampled from the training images' depth (when the data has depth).
    pub scene_points: usize,
    /// "active" (the designed layout opens) or "default" (a layout the user arranged in the
    /// viewer for this app wins).
    pub blueprint: BlueprintMode,
}

impl Default for RecordingSpec {
    fn default() -> Self {
        RecordingSpec {
            enabled: true,
            image_width: 160,
            scene_points: 50_000,
            blueprint: BlueprintMode::Active,
        }
    }
}

/// Writes `<out>/<name>.rrd` as `spec` asks: `rec` with the scene drawn from the depth of a
/// few dozen of the training frames (when the data has depth).
pub fn write_run(
    out: &Path,
    spec: &RecordingSpec,
    seed: u64,
    training_frames: &[&Frame],
    rec: RunRecording,
) -> Result<RecordingSummary> {
    // A few dozen frames spread over the path are enough to show the scene's layout.
    let step = (training_frames.len() / 40).max(1);
    let sampled: Vec<&Frame> = training_frames.iter().step_by(step).copied().collect();
    let scene = scene_from_depth(rec.dataset, &sampled, spec.scene_points, seed)?;
    write(
        &out.join(format!("{}.rrd", rec.suite)),
        &RunRecording {
            scene: scene.as_ref(),
            image_width: (spec.image_width > 0).then_some(spec.image_width),
            blueprint: spec.blueprint,
            ..rec
        },
    )
}

/// What [`write`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingSummary {
    pub path: PathBuf,
    pub bytes: u64,
    /// Wall time of [`write`], images included.
    pub seconds: f64,
    /// Every entity path logged to, sorted.
    pub entities: Vec<String>,
    /// Trajectory entity (`world/gt/{seq}`, `world/{m}/{t}/{seq}`) -> positions logged there.
    pub poses: BTreeMap<String, usize>,
    /// Camera entity -> Transform3D rows logged on `frame`.
    pub cameras: BTreeMap<String, usize>,
    pub images: usize,
    /// Whether a default blueprint went in (always, with rerun 0.36.3).
    pub blueprint: bool,
}

/// A name as one entity path part: `/` -> `-`, other characters outside `[A-Za-z0-9._-]`
/// -> `_`, empty -> `_`. Stable, so paths agree between releases.
pub fn path_part(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| match c {
            '/' => '-',
            c if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') => c,
            _ => '_',
        })
        .collect();
    if s.is_empty() || s == "." || s == ".." {
        format!("_{s}")
    } else {
        s
    }
}

pub fn gt_path(sequence: &str) -> String {
    format!("world/gt/{}", path_part(sequence))
}

pub fn method_path(method: &str, training_set: &str, sequence: &str) -> String {
    format!(
        "world/{}/{}/{}",
        path_part(method),
        path_part(training_set),
        path_part(sequence)
    )
}

/// The camera under a trajectory entity.
pub fn camera_path(trajectory: &str) -> String {
    format!("{trajectory}/camera")
}

/// The query image under a camera entity.
pub fn image_path(camera: &str) -> String {
    format!("{camera}/image")
}

/// The estimate-to-truth lines under a trajectory entity.
pub fn error_lines_path(trajectory: &str) -> String {
    format!("{trajectory}/errors")
}

/// The sequence's error plots (its frame indices are its own, so each has its own).
pub fn errors_path(sequence: &str) -> String {
    format!("errors/{}", path_part(sequence))
}

pub fn position_error_path(method: &str, training_set: &str, sequence: &str) -> String {
    format!(
        "{}/position_m/{}/{}",
        errors_path(sequence),
        path_part(method),
        path_part(training_set)
    )
}

pub fn rotation_error_path(method: &str, training_set: &str, sequence: &str) -> String {
    format!(
        "{}/rotation_deg/{}/{}",
        errors_path(sequence),
        path_part(method),
        path_part(training_set)
    )
}

/// `which` is `train` or `val`. Per sequence, since a training set such as Coincide holds
/// other images for each sequence.
pub fn loss_path(method: &str, training_set: &str, sequence: &str, which: &str) -> String {
    format!(
        "loss/{}/{}/{}/{which}",
        path_part(method),
        path_part(training_set),
        path_part(sequence)
    )
}

/// A method's colour: fixed per name (FNV-1a hash into its family's palette).
pub fn method_color(method: &str, family: Family) -> [u8; 3] {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in method.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    let palette: &[[u8; 3]] = match family {
        Family::Classical => &CLASSICAL_PALETTE,
        Family::Learned => &LEARNED_PALETTE,
        // Another tool's rows are drawn as references are: beside the methods, not among them.
        Family::Reference | Family::External => &REFERENCE_PALETTE,
    };
    palette[(h % palette.len() as u64) as usize]
}

/// Green at [`ERROR_GOOD_M`] through yellow to red at [`ERROR_BAD_M`], log scale; dark red
/// for an infinite or undefined error.
pub fn error_color(metres: f64) -> [u8; 3] {
    if !metres.is_finite() {
        return [110, 0, 0];
    }
    let (lo, hi) = (ERROR_GOOD_M.log10(), ERROR_BAD_M.log10());
    let t = ((metres.max(1e-9).log10() - lo) / (hi - lo)).clamp(0.0, 1.0);
    if t < 0.5 {
        [(510.0 * t) as u8, 200, 0]
    } else {
        [255, (200.0 * (2.0 - 2.0 * t)) as u8, 0]
    }
}

fn f32x3(p: [f64; 3]) -> [f32; 3] {
    [p[0] as f32, p[1] as f32, p[2] as f32]
}

fn lighter(c: [u8; 3]) -> [u8; 3] {
    c.map(|v| ((v as u16 + 255) / 2) as u8)
}

/// Transform3D from a camera-to-world pose (our quaternion is w, x, y, z; rerun's x, y, z, w).
fn transform(pose: &Pose) -> Transform3D {
    let [w, x, y, z] = pose.wxyz();
    Transform3D::from_translation_rotation(
        f32x3(pose.position.into()),
        Quaternion::from_xyzw([x as f32, y as f32, z as f32, w as f32]),
    )
}

/// The camera's pinhole, scaled to an image of `width` x `height` (the same frustum).
fn pinhole(cam: &Camera, width: u32, height: u32, color: [u8; 3]) -> Pinhole {
    let sx = width as f64 / cam.width.max(1) as f64;
    let sy = height as f64 / cam.height.max(1) as f64;
    Pinhole::new(PinholeProjection::from_focal_length_and_principal_point(
        [(cam.fx * sx) as f32, (cam.fy * sy) as f32],
        [(cam.cx * sx) as f32, (cam.cy * sy) as f32],
    ))
    .with_resolution([width as f32, height as f32])
    .with_camera_xyz(rerun::components::ViewCoordinates::RDF)
    .with_color(color)
}

/// The size images are shown at: `width` (at most the camera's), height in proportion.
fn image_size(cam: &Camera, width: Option<u32>) -> (u32, u32) {
    match width {
        Some(w) if w > 0 && w < cam.width => {
            let h = (cam.height as f64 * w as f64 / cam.width as f64).round() as u32;
            (w, h.max(1))
        }
        _ => (cam.width, cam.height),
    }
}

/// Writes one `.rrd` at `path` (through a temporary sibling renamed into place, so that a
/// reader never sees half a file) and says what went in.
pub fn write(path: &Path, rec: &RunRecording) -> Result<RecordingSummary> {
    let start = Instant::now();
    let mut summary = crate::io::write_atomic_with(path, |tmp| write_to(tmp, rec))?;
    summary.path = path.to_path_buf();
    summary.bytes = std::fs::metadata(path)?.len();
    summary.seconds = start.elapsed().as_secs_f64();
    Ok(summary)
}

/// Records entity paths and counts as they are logged.
struct Logger {
    stream: RecordingStream,
    entities: BTreeSet<String>,
}

impl Logger {
    fn log(&mut self, entity: &str, what: &impl rerun::AsComponents) -> Result<()> {
        self.entities.insert(entity.to_string());
        self.stream
            .log(entity, what)
            .with_context(|| format!("logging {entity}"))
    }

    fn log_static(&mut self, entity: &str, what: &impl rerun::AsComponents) -> Result<()> {
        self.entities.insert(entity.to_string());
        self.stream
            .log_static(entity, what)
            .with_context(|| format!("logging {entity}"))
    }

    /// Positions as points and their path as line strips broken at `None`, `width` UI points
    /// wide.
    fn trajectory(
        &mut self,
        entity: &str,
        positions: &[Option<[f32; 3]>],
        color: [u8; 3],
        width: f32,
    ) -> Result<usize> {
        let points: Vec<[f32; 3]> = positions.iter().flatten().copied().collect();
        let strips: Vec<Vec<[f32; 3]>> = positions
            .split(|p| p.is_none())
            .filter(|s| s.len() > 1)
            .map(|s| s.iter().flatten().copied().collect())
            .collect();
        self.log_static(
            entity,
            &Points3D::new(points.iter().copied())
                .with_colors([color])
                .with_radii([Radius::new_ui_points(3.0)]),
        )?;
        self.log_static(
            entity,
            &LineStrips3D::new(strips)
                .with_colors([color])
                .with_radii([Radius::new_ui_points(width)]),
        )?;
        Ok(points.len())
    }
}

/// A query image loaded, resized to (w, h) and encoded as PNG (fast deflate with adaptive
/// filters: about half the size of raw RGB on rendered images, which LZ4 barely shrinks).
fn load_image(dataset: &Dataset, relative: &Path, w: u32, h: u32) -> Result<Vec<u8>> {
    use image::ImageEncoder as _;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    let path = dataset.root.join(relative);
    let img = image::open(&path)
        .with_context(|| format!("reading {}", path.display()))?
        .into_rgb8();
    let img = if img.dimensions() == (w, h) {
        img
    } else {
        image::imageops::resize(&img, w, h, image::imageops::FilterType::Triangle)
    };
    let mut png = Vec::new();
    PngEncoder::new_with_quality(&mut png, CompressionType::Fast, FilterType::Adaptive)
        .write_image(img.as_raw(), w, h, image::ExtendedColorType::Rgb8)
        .with_context(|| format!("encoding {}", path.display()))?;
    Ok(png)
}

fn write_to(tmp: &Path, rec: &RunRecording) -> Result<RecordingSummary> {
    let ds = rec.dataset;

    // Paths must not collide after `path_part`, or two methods would draw into one entity.
    let mut seen = HashMap::new();
    for (m, _) in rec.methods {
        let p = method_path(&m.method, &m.training_set, &m.sequence);
        if let Some(other) = seen.insert(p.clone(), (&m.method, &m.training_set, &m.sequence)) {
            if other != (&m.method, &m.training_set, &m.sequence) {
                bail!(
                    "methods {other:?} and {:?} share the recording path {p}",
                    (&m.method, &m.training_set, &m.sequence)
                );
            }
        }
    }

    let builder = RecordingStreamBuilder::new(APP_ID)
        .enabled(true)
        .recording_name(rec.suite);
    // Active, not only the default: a viewer keeps the layout it made itself for an app it
    // has seen unless the file says to show this one.
    let builder = match rec.blueprint {
        BlueprintMode::Active => builder.with_blueprint(blueprint::blueprint(rec)),
        BlueprintMode::Default => builder.with_default_blueprint(blueprint::blueprint(rec)),
    };
    let stream = builder
        .save(tmp)
        .with_context(|| format!("creating {}", tmp.display()))?;
    stream.set_log_time_enabled(false);
    stream.set_log_tick_enabled(false);
    let mut lg = Logger {
        stream,
        entities: BTreeSet::new(),
    };
    let mut poses = BTreeMap::new();
    let mut cameras = BTreeMap::new();
    let mut images = 0;

    if rec.z_up {
        lg.log_static("world", &ViewCoordinates::RIGHT_HAND_Z_UP())?;
    }
    if let Some(scene) = rec.scene {
        lg.log_static(
            "world/scene",
            &Points3D::new(scene.positions.iter().copied())
                .with_colors(scene.colors.iter().copied())
                .with_radii([Radius::new_ui_points(1.5)]),
        )?;
    }
    if !rec.training.is_empty() {
        let train: Vec<Option<[f32; 3]>> = rec
            .training
            .iter()
            .map(|p| Some(f32x3(p.position.into())))
            .collect();
        lg.trajectory("world/train", &train, TRAIN_COLOR, 1.0)?;
    }

    for seq in rec.sequences {
        // A sequence may have been taken with its own camera.
        let cam = ds.camera_of(seq);
        let (iw, ih) = image_size(cam, rec.image_width);
        let frames: Vec<_> = ds.split(seq).collect();
        let index: HashMap<String, usize> = frames
            .iter()
            .enumerate()
            .map(|(i, f)| (f.image.to_string_lossy().into_owned(), i))
            .collect();

        // Ground truth: the split's camera poses, the camera per frame, and its image.
        let gt = gt_path(seq);
        let gt_positions: Vec<Option<[f32; 3]>> = frames
            .iter()
            .map(|f| Some(f32x3(f.pose.position.into())))
            .collect();
        poses.insert(
            gt.clone(),
            lg.trajectory(&gt, &gt_positions, GT_COLOR, 3.0)?,
        );
        let gt_cam = camera_path(&gt);
        if !frames.is_empty() {
            lg.log_static(&gt_cam, &pinhole(cam, iw, ih, GT_COLOR))?;
        }
        let pixels: Vec<Option<Vec<u8>>> = match rec.image_width.filter(|w| *w > 0) {
            Some(_) => frames
                .par_iter()
                .map(|f| load_image(ds, &f.image, iw, ih).map(Some))
                .collect::<Result<_>>()?,
            None => vec![None; frames.len()],
        };
        let gt_img = image_path(&gt_cam);
        for (i, (f, px)) in frames.iter().zip(pixels).enumerate() {
            lg.stream.set_time_sequence(FRAME, i as i64);
            lg.log(&gt_cam, &transform(&f.pose))?;
            if let Some(px) = px {
                lg.log(
                    &gt_img,
                    &EncodedImage::new(px).with_media_type(MediaType::PNG),
                )?;
                images += 1;
            }
        }
        if !frames.is_empty() {
            cameras.insert(gt_cam, frames.len());
        }
        lg.stream.reset_time();

        for (m, queries) in rec.methods.iter().filter(|(m, _)| &m.sequence == seq) {
            let color = match m.oracle {
                true => ORACLE_COLOR,
                false => method_color(&m.method, m.family),
            };
            let traj = method_path(&m.method, &m.training_set, seq);
            // Queries by their frame index (their list position when not in the split).
            let mut ordered: Vec<(usize, &QueryResult)> = queries
                .iter()
                .enumerate()
                .map(|(k, q)| (index.get(&q.query).copied().unwrap_or(k), q))
                .collect();
            ordered.sort_by_key(|(i, _)| *i);

            let positions: Vec<Option<[f32; 3]>> = ordered
                .iter()
                .map(|(_, q)| q.estimate.as_ref().map(|e| f32x3(e.position())))
                .collect();
            poses.insert(traj.clone(), lg.trajectory(&traj, &positions, color, 1.0)?);

            // Thin and translucent: with dozens of methods, opaque error lines hide the paths.
            let (lines, colors): (Vec<Vec<[f32; 3]>>, Vec<[u8; 4]>) = ordered
                .iter()
                .filter_map(|(_, q)| {
                    let e = q.estimate.as_ref()?;
                    Some((
                        vec![f32x3(e.position()), f32x3(q.ground_truth.position())],
                        {
                            let [r, g, b] = error_color(q.position_error_m);
                            [r, g, b, 90]
                        },
                    ))
                })
                .unzip();
            lg.log_static(
                &error_lines_path(&traj),
                &LineStrips3D::new(lines)
                    .with_colors(colors)
                    .with_radii([Radius::new_ui_points(0.5)]),
            )?;

            let pos_path = position_error_path(&m.method, &m.training_set, seq);
            let rot_path = rotation_error_path(&m.method, &m.training_set, seq);
            let series = format!("{} ({})", m.label(), m.training_set);
            for p in [&pos_path, &rot_path] {
                lg.log_static(
                    p,
                    &SeriesLines::new()
                        .with_colors([color])
                        .with_names([series.as_str()]),
                )?;
            }

            let cam_path = camera_path(&traj);
            let six_dof = ordered
                .iter()
                .any(|(_, q)| matches!(q.estimate, Some(Target::Pose(_))));
            let cam_pinhole = pinhole(cam, iw, ih, color);
            let mut logged = 0;
            for (i, q) in &ordered {
                lg.stream.set_time_sequence(FRAME, *i as i64);
                if six_dof {
                    match &q.estimate {
                        Some(Target::Pose(p)) => {
                            lg.log(&cam_path, &transform(p))?;
                            lg.log(&cam_path, &cam_pinhole)?;
                            logged += 1;
                        }
                        _ => lg.log(&cam_path, &Clear::flat())?,
                    }
                }
                if q.position_error_m.is_finite() {
                    lg.log(&pos_path, &Scalars::single(q.position_error_m))?;
                }
                if q.rotation_error_deg.is_finite() {
                    lg.log(&rot_path, &Scalars::single(q.rotation_error_deg))?;
                }
            }
            if six_dof {
                cameras.insert(cam_path, logged);
            }
            lg.stream.reset_time();
        }
    }

    for curve in rec.losses {
        let color = method_color(&curve.method, Family::Learned);
        let train = loss_path(&curve.method, &curve.training_set, &curve.sequence, "train");
        let val = loss_path(&curve.method, &curve.training_set, &curve.sequence, "val");
        let name = format!("{} ({})", curve.method, curve.training_set);
        lg.log_static(
            &train,
            &SeriesLines::new()
                .with_colors([color])
                .with_names([format!("{name} train")]),
        )?;
        if curve.epochs.iter().any(|e| e.val_loss.is_some()) {
            lg.log_static(
                &val,
                &SeriesLines::new()
                    .with_colors([lighter(color)])
                    .with_names([format!("{name} val")]),
            )?;
        }
        for e in &curve.epochs {
            lg.stream.set_time_sequence(EPOCH, e.epoch as i64);
            if e.train_loss.is_finite() {
                lg.log(&train, &Scalars::single(e.train_loss))?;
            }
            if let Some(v) = e.val_loss.filter(|v| v.is_finite()) {
                lg.log(&val, &Scalars::single(v))?;
            }
        }
        lg.stream.reset_time();
    }

    let Logger { stream, entities } = lg;
    stream
        .flush_blocking()
        .map_err(|e| anyhow::anyhow!("flushing {}: {e}", tmp.display()))?;
    // Drops the file sink, whose writer thread then writes the footer and ends.
    stream.finalize_deferred_sinks();
    drop(stream);

    Ok(RecordingSummary {
        path: tmp.to_path_buf(),
        bytes: 0,
        seconds: 0.0,
        entities: entities.into_iter().collect(),
        poses,
        cameras,
        images,
        blueprint: true,
    })
}
