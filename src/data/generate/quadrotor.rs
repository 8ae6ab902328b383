//! Seed 002's object data: a red cuboid seen from a quadrotor camera. Sets NoRot (the
//! object's yaw fixed at 0, 3002 images) and Rot (yaw uniform over the circle, 5236 images),
//! optionally a domain-randomized copy of Rot's distribution, and optionally flights in
//! video order for the sequence test. Labels, the object's
//! (x, y, z) in the camera frame and its yaw theta, go to `labels.csv` beside the manifest.

use serde::{Deserialize, Serialize};

use super::{PlannedFrame, item_rng, item_seed};
use crate::data::labels::LabelRow;
use crate::geometry::Camera;
use crate::render::Mode;
use crate::scene::quadrotor::Cuboid;
use crate::scene::{Scene, quadrotor};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuadrotorConfig {
    /// The paper used 640 x 360.
    pub width: u32,
    pub height: u32,
    pub hfov_deg: f64,
    pub norot: usize,
    pub rot: usize,
    /// Images with domain randomization (contrast, hue, lighting), yaw as in Rot; 0 for none.
    pub randomized: usize,
    /// How the cuboid is painted: `marked` (default, theta learnable over the circle) or
    /// `plain` (seed 002's monochromatic object). This and the flights are left out of hashes
    /// at their defaults, so that suites from before them keep theirs.
    #[serde(skip_serializing_if = "is_marked")]
    pub cuboid: Cuboid,
    /// Flights in video order for seed 002's sequence test (`quadrotor::flight`): split
    /// `flights` holds this many, `flights-test` another `test_flights`, each of
    /// `flight_frames` frames. Whole flights are held out, so no test frame has a
    /// neighbour in the training part. 0: none.
    #[serde(skip_serializing_if = "is_zero")]
    pub flights: usize,
    #[serde(skip_serializing_if = "is_zero")]
    pub test_flights: usize,
    #[serde(skip_serializing_if = "is_twenty")]
    pub flight_frames: usize,
}

fn is_marked(c: &Cuboid) -> bool {
    *c == Cuboid::Marked
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

fn is_twenty(n: &usize) -> bool {
    *n == 20
}

impl Default for QuadrotorConfig {
    fn default() -> Self {
        QuadrotorConfig {
            width: 640,
            height: 360,
            hfov_deg: 70.0,
            norot: 3002,
            rot: 5236,
            randomized: 0,
            cuboid: Cuboid::Marked,
            flights: 0,
            test_flights: 0,
            flight_frames: 20,
        }
    }
}

impl QuadrotorConfig {
    pub fn camera(&self) -> Camera {
        Camera::from_hfov(self.width, self.height, self.hfov_deg)
    }

    pub fn splits(&self) -> Vec<(String, usize)> {
        [
            ("norot", self.norot),
            ("rot", self.rot),
            ("randomized", self.randomized),
            ("flights", self.flights * self.flight_frames),
            ("flights-test", self.test_flights * self.flight_frames),
        ]
        .into_iter()
        .filter(|(_, n)| *n > 0)
        .map(|(s, n)| (s.to_string(), n))
        .collect()
    }

    /// Every frame with its label.
    pub fn plan(&self, scene: &Scene, seed: u64) -> Vec<(PlannedFrame, LabelRow)> {
        let mut out = Vec::new();
        for (split, count) in self.splits() {
            let flight = split.starts_with("flights");
            let samples: Vec<quadrotor::Sample> = match flight {
                false => (0..count)
                    .map(|i| {
                        quadrotor::sample(scene, split != "norot", &mut item_rng(seed, &split, i))
                    })
                    .collect(),
                true => (0..count / self.flight_frames)
                    .flat_map(|f| {
                        quadrotor::flight(scene, self.flight_frames, &mut item_rng(seed, &split, f))
                    })
                    .collect(),
            };
            for (index, sample) in samples.into_iter().enumerate() {
                let frame = PlannedFrame {
                    split: split.clone(),
                    index,
                    pose: sample.camera,
                    mode: Mode::Capture,
                    dynamic: sample.dynamic,
                    randomize: split == "randomized",
                    seed: item_seed(seed, &split, index),
                    capture: 0,
                };
                let l = &sample.label;
                let image = frame.image_path().to_string_lossy().into_owned();
                out.push((
                    frame,
                    LabelRow {
                        image,
                        x: l.x,
                        y: l.y,
                        z: l.z,
                        theta_deg: l.theta_deg,
                    },
                ));
            }
        }
        out
    }
}

/// The cache key of seed 002's data set of `config` and `seed`: both, and the code that
/// renders it.
pub fn key(config: &QuadrotorConfig, seed: u64) -> String {
    crate::cache::key_of(&(
        "quadrotor",
        config,
        seed,
        crate::cache::code_digest(module_path!()),
    ))
}

/// Renders seed 002's data set of `config` and `seed` into `out`, with its manifest and
/// `labels.csv`.
pub fn generate(
    config: &QuadrotorConfig,
    name: &str,
    seed: u64,
    out: &std::path::Path,
    quiet: bool,
) -> anyhow::Result<()> {
    use anyhow::Context;
    let scene = quadrotor::build(seed, config.cuboid);
    let (frames, labels): (Vec<_>, Vec<_>) = config.plan(&scene, seed).into_iter().unzip();
    let dataset = super::render_frames(
        name,
        &scene,
        &[Default::default()],
        &config.camera(),
        &Default::default(),
        &Default::default(),
        &frames,
        out,
        quiet,
    )?;
    crate::data::labels::write_labels(out, &labels)?;
    crate::data::manifest::write_index(&dataset, out).context("writing the manifest")
}
