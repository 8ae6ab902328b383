//! How far locbench's native SURF is from the reference SURF (OpenCV contrib's
//! `xfeatures2d::SURF`, the one most published SURF results come from), issue 17: on the
//! photos under `tests/data/surf/` (their keypoints and descriptors by the reference are the
//! CSV files beside them; `tests/data/surf/README.md` says how they were made), per image:
//!
//! - keypoint counts, both at the reference's `hessianThreshold` (in locbench's units, see
//!   `SurfConfig::hessian_threshold`);
//! - the share of the reference's keypoints that have a locbench keypoint within 1.5 px and
//!   20% in size, and the reverse;
//! - for matched pairs, the median angle difference, the share whose descriptors are
//!   mutual nearest neighbours between the two sets, and the median ratio of the responses
//!   (what `surf::OPENCV_RESPONSE_SCALE` should be).
//!
//! `cargo bench --bench surf_agreement` (env: SURF_REFERENCE_THRESHOLD, OpenCV units,
//! default 100; SURF_RELOCALIZE=0 turns step 4 of `surf` off).

use std::path::Path;

use locbench::classical::features::{Descriptors, Keypoint};
use locbench::classical::surf::{SurfConfig, detect_and_describe, from_opencv_threshold};

struct Reference {
    keypoints: Vec<Keypoint>,
    descriptors: Vec<[f32; 64]>,
}

fn read_reference(path: &Path) -> Reference {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let (mut keypoints, mut descriptors) = (Vec::new(), Vec::new());
    for row in r.records() {
        let row = row.unwrap();
        let f = |i: usize| row[i].parse::<f32>().unwrap();
        keypoints.push(Keypoint {
            x: f(0),
            y: f(1),
            size: f(2),
            angle: f(3),
            response: f(4),
            octave: row[5].parse().unwrap(),
        });
        descriptors.push(std::array::from_fn(|k| f(7 + k)));
    }
    Reference {
        keypoints,
        descriptors,
    }
}

/// For each keypoint of `a`, the index of the nearest keypoint of `b` within 1.5 px whose
/// size is within 20%, if any.
fn close(a: &[Keypoint], b: &[Keypoint]) -> Vec<Option<usize>> {
    a.iter()
        .map(|p| {
            b.iter()
                .enumerate()
                .filter(|(_, q)| (q.size - p.size).abs() <= 0.2 * p.size)
                .map(|(j, q)| (j, (q.x - p.x).hypot(q.y - p.y)))
                .filter(|(_, d)| *d <= 1.5)
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .map(|(j, _)| j)
        })
        .collect()
}

fn nearest(d: &[f32], set: &[&[f32]]) -> usize {
    let dist = |x: &[f32]| x.iter().zip(d).map(|(a, b)| (a - b) * (a - b)).sum::<f32>();
    (0..set.len())
        .min_by(|&i, &j| dist(set[i]).total_cmp(&dist(set[j])))
        .unwrap_or(0)
}

fn main() {
    let threshold: f64 = std::env::var("SURF_REFERENCE_THRESHOLD")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100.0);
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/surf");
    let config = SurfConfig {
        hessian_threshold: from_opencv_threshold(threshold),
        max_features: 0,
        relocalize: std::env::var("SURF_RELOCALIZE").map_or(true, |v| v != "0"),
        ..SurfConfig::default()
    };
    println!(
        "SURF against the reference at hessianThreshold {threshold} (locbench {:.3e}), no cap, relocalization {}",
        config.hessian_threshold,
        if config.relocalize { "on" } else { "off" }
    );
    println!(
        "{:<12} {:>7} {:>7} {:>9} {:>9} {:>10} {:>9} {:>12}",
        "image", "ref", "ours", "ref->us", "us->ref", "angle med", "mutual NN", "resp. ratio"
    );
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    names.sort();
    for png in names {
        let reference = read_reference(&png.with_extension("csv"));
        let grey = image::open(&png).unwrap().to_luma8();
        let ours = detect_and_describe(&grey, &config);
        let Descriptors::Float { dim, data } = &ours.descriptors else {
            panic!("SURF descriptors are real-valued")
        };
        let forward = close(&reference.keypoints, &ours.keypoints);
        let backward = close(&ours.keypoints, &reference.keypoints);
        let share = |v: &[Option<usize>]| {
            100.0 * v.iter().filter(|m| m.is_some()).count() as f64 / v.len().max(1) as f64
        };
        // Matched pairs: angle difference and mutual nearest descriptors.
        let ref_set: Vec<&[f32]> = reference.descriptors.iter().map(|d| &d[..]).collect();
        let our_set: Vec<&[f32]> = data.chunks(*dim).collect();
        let mut angles = Vec::new();
        let mut ratios = Vec::new();
        let mut mutual = 0;
        let pairs: Vec<(usize, usize)> = forward
            .iter()
            .enumerate()
            .filter_map(|(i, m)| m.map(|j| (i, j)))
            .collect();
        for &(i, j) in &pairs {
            let d = (reference.keypoints[i].angle - ours.keypoints[j].angle).rem_euclid(360.0);
            angles.push(d.min(360.0 - d) as f64);
            ratios.push((reference.keypoints[i].response / ours.keypoints[j].response) as f64);
            if nearest(ref_set[i], &our_set) == j && nearest(our_set[j], &ref_set) == i {
                mutual += 1;
            }
        }
        println!(
            "{:<12} {:>7} {:>7} {:>8.1}% {:>8.1}% {:>9.1}° {:>8.1}% {:>12.4e}",
            png.file_stem().unwrap().to_string_lossy(),
            reference.keypoints.len(),
            ours.keypoints.len(),
            share(&forward),
            share(&backward),
            locbench::stats::median(&angles).unwrap_or(f64::NAN),
            100.0 * mutual as f64 / pairs.len().max(1) as f64,
            locbench::stats::median(&ratios).unwrap_or(f64::NAN)
        );
    }
}
