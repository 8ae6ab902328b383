//! What the ground truth says of a query's matches, on data with depth images (rendered
//! data, RGB-D sets): which ratio-test matches and RANSAC inliers are right, and how much of
//! what the query sees each retrieved image sees too. Table 3 reports both, so that wrong
//! matches can be told from wrong retrievals, and inliers that only fit a wrong model from
//! inliers on the same surface point.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use anyhow::Result;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::data::depth::DepthImage;
use crate::data::{Dataset, Frame};
use crate::geometry::{Camera, Pose};

/// A match is right when its training keypoint, lifted into the world with that image's
/// depth and pose, lands within this many pixels of the query keypoint at the query's true
/// pose. A few pixels: the detectors' localization at their larger scales, not a neighbouring
/// window of a facade.
pub const RIGHT_MATCH_PX: f64 = 4.0;

/// A retrieved image "sees what the query sees" when it sees at least this share of the
/// query's scene points.
pub const OVERLAP_SHARE: f64 = 0.2;

/// The query's scene points for the overlap: its depth sampled every this many pixels.
const OVERLAP_GRID: usize = 16;

/// A scene point counts as seen by the training image when the depth there agrees with the
/// point's own within this fraction (plus 5 cm): nothing stands in front of it.
const VISIBLE_DEPTH_TOLERANCE: f64 = 0.05;

/// Decoded training depth images, shared by one job's queries, which retrieve some of the
/// same images (a 1280 x 960 depth PNG takes 4 to 9 ms to decode, an ORB query about 50 ms
/// of one core in all). The least recently used go past `budget_bytes`.
pub struct DepthCache {
    budget_bytes: usize,
    held: Mutex<Held>,
}

#[derive(Default)]
struct Held {
    clock: u64,
    bytes: usize,
    images: HashMap<PathBuf, (Arc<DepthImage>, u64)>,
}

impl DepthCache {
    pub fn new(budget_bytes: usize) -> DepthCache {
        DepthCache {
            budget_bytes,
            held: Mutex::default(),
        }
    }

    pub fn read(&self, path: &Path) -> Result<Arc<DepthImage>> {
        {
            let mut held = self.held.lock().expect("no reader panicked");
            held.clock += 1;
            let now = held.clock;
            if let Some((image, used)) = held.images.get_mut(path) {
                *used = now;
                return Ok(image.clone());
            }
        }
        // Decoded outside the lock, so that queries side by side decode side by side.
        let image = Arc::new(DepthImage::read(path)?);
        let mut held = self.held.lock().expect("no reader panicked");
        if !held.images.contains_key(path) {
            held.bytes += bytes_of(&image);
            let now = held.clock;
            held.images.insert(path.to_path_buf(), (image.clone(), now));
        }
        while held.bytes > self.budget_bytes && held.images.len() > 1 {
            let oldest = held
                .images
                .iter()
                .min_by_key(|(_, (_, used))| *used)
                .map(|(p, _)| p.clone())
                .expect("not empty");
            let (evicted, _) = held.images.remove(&oldest).expect("present");
            held.bytes -= bytes_of(&evicted);
        }
        Ok(image)
    }
}

fn bytes_of(image: &DepthImage) -> usize {
    image.width as usize * image.height as usize * std::mem::size_of::<u16>()
}

/// The ground truth of one (query, retrieved image) pair.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairTruth {
    pub right_matches: usize,
    pub right_inliers: usize,
    /// Share of the query's scene points (valid depth samples) the training image sees.
    pub overlap: f64,
}

/// The truth of each retrieved pair, None when the query or a retrieved image has no depth.
/// `pixels[i]` are pair i's matched pixels (training image's, query's), both in the pixels
/// of `camera` (the training images' camera, into which the query keypoints were moved);
/// `inliers[i]` marks pair i's RANSAC inliers (None: no model, no inliers). The training
/// images' depth comes through `depths`.
pub fn judge(
    dataset: &Dataset,
    depths: &DepthCache,
    query: &Frame,
    retrieved: &[&Frame],
    pixels: &[(Vec<[f64; 2]>, Vec<[f64; 2]>)],
    inliers: &[Option<&[bool]>],
    camera: &Camera,
) -> Result<Option<Vec<PairTruth>>> {
    let Some(query_depth) = dataset.depth_path(query) else {
        return Ok(None);
    };
    if retrieved.iter().any(|f| f.depth.is_none()) {
        return Ok(None);
    }
    let query_depth = DepthImage::read(&query_depth)?;
    let scene = scene_points(&query_depth, dataset.camera_of(&query.split), &query.pose);
    retrieved
        .iter()
        .zip(pixels)
        .zip(inliers)
        .map(|((train, (pt, pq)), mask)| {
            let depth = depths.read(&dataset.depth_path(train).expect("checked above"))?;
            let right: Vec<bool> = pt
                .iter()
                .zip(pq)
                .map(|(t, q)| is_right(&depth, camera, &train.pose, &query.pose, *t, *q))
                .collect();
            let right_inliers = mask.map_or(0, |m| {
                m.iter().zip(&right).filter(|(i, r)| **i && **r).count()
            });
            Ok(PairTruth {
                right_matches: right.iter().filter(|r| **r).count(),
                right_inliers,
                overlap: overlap(&scene, &depth, camera, &train.pose),
            })
        })
        .collect::<Result<_>>()
        .map(Some)
}

/// Whether the training pixel `t`, lifted with any depth of its 3x3 neighbourhood (a
/// keypoint on an occluding edge may take either side's), projects into the query within
/// [`RIGHT_MATCH_PX`] of `q`.
fn is_right(
    depth: &DepthImage,
    camera: &Camera,
    train: &Pose,
    query: &Pose,
    t: [f64; 2],
    q: [f64; 2],
) -> bool {
    let (x, y) = (t[0].round() as i64, t[1].round() as i64);
    let [nx, ny] = camera.pixel_to_normalized(t);
    (-1..=1).any(|dy| {
        (-1..=1).any(|dx| {
            let Some(d) = depth.metres(x + dx, y + dy) else {
                return false;
            };
            let world = train.camera_to_world(&Vector3::new(nx * d, ny * d, d));
            camera
                .project_distorted(&query.world_to_camera(&world))
                .is_some_and(|(u, v)| (u - q[0]).hypot(v - q[1]) <= RIGHT_MATCH_PX)
        })
    })
}

/// The world points the query sees, from its depth on a grid of pixels.
fn scene_points(depth: &DepthImage, camera: &Camera, pose: &Pose) -> Vec<Vector3<f64>> {
    let mut points = Vec::new();
    for y in (OVERLAP_GRID / 2..depth.height as usize).step_by(OVERLAP_GRID) {
        for x in (OVERLAP_GRID / 2..depth.width as usize).step_by(OVERLAP_GRID) {
            if let Some(d) = depth.metres(x as i64, y as i64) {
                let [nx, ny] = camera.pixel_to_normalized([x as f64, y as f64]);
                points.push(pose.camera_to_world(&Vector3::new(nx * d, ny * d, d)));
            }
        }
    }
    points
}

/// Share of `scene` that a camera at `pose` sees: in its image, and not hidden behind what
/// its depth image shows there.
fn overlap(scene: &[Vector3<f64>], depth: &DepthImage, camera: &Camera, pose: &Pose) -> f64 {
    let seen = scene
        .iter()
        .filter(|p| {
            let c = pose.world_to_camera(p);
            camera.project_distorted(&c).is_some_and(|(u, v)| {
                depth
                    .metres(u.round() as i64, v.round() as i64)
                    .is_some_and(|d| (d - c.z).abs() <= VISIBLE_DEPTH_TOLERANCE * c.z + 0.05)
            })
        })
        .count();
    seen as f64 / scene.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;
    use std::path::PathBuf;

    /// Cameras 1.5 m above the ground looking north (+y) at a wall 10 m away, or south.
    fn looking(x: f64, north: bool) -> Pose {
        let eye = Vector3::new(x, 0.0, 1.5);
        let ahead = if north { 10.0 } else { -10.0 };
        Pose::look_at(eye, eye + Vector3::new(0.0, ahead, 0.0), Vector3::z())
    }

    /// A data set of frames whose depth images show a constant depth each.
    fn dataset(dir: &std::path::Path, frames: &[(&str, Pose, u16)]) -> Dataset {
        let camera = Camera::from_hfov(640, 480, 60.0);
        let frames = frames
            .iter()
            .map(|(name, pose, mm)| {
                let depth = PathBuf::from(format!("{name}.png"));
                image::ImageBuffer::<image::Luma<u16>, _>::from_pixel(640, 480, image::Luma([*mm]))
                    .save(dir.join(&depth))
                    .unwrap();
                Frame {
                    image: PathBuf::from(format!("{name}.jpg")),
                    split: name.to_string(),
                    pose: *pose,
                    depth: Some(depth),
                }
            })
            .collect();
        Dataset {
            name: "wall".into(),
            root: dir.to_path_buf(),
            camera,
            split_cameras: BTreeMap::new(),
            frames,
        }
    }

    #[test]
    fn a_match_is_right_where_the_wall_point_lands_and_overlap_is_the_shared_view() {
        let dir = tempfile::tempdir().unwrap();
        let d = dataset(
            dir.path(),
            &[
                ("query", looking(1.0, true), 10_000),
                ("train", looking(0.0, true), 10_000),
                // Same place as train, but something stands 5 m in front of it.
                ("blocked", looking(0.0, true), 5_000),
                ("behind", looking(0.0, false), 10_000),
            ],
        );
        let f = |i: usize| &d.frames[i];
        // The train camera's centre pixel sees the wall at (0, 10, 1.5); the query, 1 m to
        // the east, sees it fx / 10 to the left of its centre.
        let shift = d.camera.fx / 10.0;
        let pairs = (
            vec![[320.0, 240.0]; 3],
            vec![
                [320.0 - shift, 240.0],
                [320.0 - shift + 3.0, 240.0],
                [320.0, 240.0],
            ],
        );
        let mask = [true, false, true];
        // Room for one depth image: each pair evicts the last, so a second judgement reads
        // through the cache after evictions and must find the same.
        let depths = DepthCache::new(640 * 480 * 2);
        let judged = || {
            judge(
                &d,
                &depths,
                f(0),
                &[f(1), f(2), f(3)],
                &[pairs.clone(), pairs.clone(), pairs.clone()],
                &[Some(&mask), None, Some(&mask)],
                &d.camera,
            )
            .unwrap()
            .unwrap()
        };
        let truth = judged();
        assert_eq!(judged(), truth);
        assert_eq!(depths.held.lock().unwrap().images.len(), 1);
        // Right: the exact pixel and one 3 px off; wrong: 55 px off. Of the two inliers,
        // one is right.
        assert_eq!((truth[0].right_matches, truth[0].right_inliers), (2, 1));
        // The query sees x in [1 - 10 tan 30°, 1 + 10 tan 30°] of the wall, the train camera
        // [-10 tan 30°, 10 tan 30°]: they share 1 - 1 / (20 tan 30°) of it.
        let shared = 1.0 - 1.0 / (20.0 * 30f64.to_radians().tan());
        assert!(
            (truth[0].overlap - shared).abs() < 0.02,
            "{} against {shared}",
            truth[0].overlap
        );
        // Behind an occluder nothing is seen, and the depth lifts the pixel to the occluder.
        assert_eq!(truth[1].right_matches, 0);
        assert_eq!(truth[1].overlap, 0.0);
        // Looking away: nothing shared.
        assert_eq!(truth[2].overlap, 0.0);
        assert_eq!(truth[2].right_matches, 0);
    }

    #[test]
    fn without_depth_there_is_no_truth() {
        let dir = tempfile::tempdir().unwrap();
        let mut d = dataset(
            dir.path(),
            &[
                ("query", looking(1.0, true), 10_000),
                ("train", looking(0.0, true), 10_000),
            ],
        );
        d.frames[1].depth = None;
        let none = judge(
            &d,
            &DepthCache::new(0),
            &d.frames[0],
            &[&d.frames[1]],
            &[(vec![], vec![])],
            &[None],
            &d.camera,
        );
        assert!(none.unwrap().is_none());
    }
}
