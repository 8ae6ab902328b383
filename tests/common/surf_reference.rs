//! The reference SURF's keypoints of `tests/data/surf/` (OpenCV contrib's, see the README
//! there) and how far locbench's SURF is from them. Shared by `tests/surf.rs` (bounds) and
//! `benches/surf_agreement.rs` (figures).

use std::path::{Path, PathBuf};

use locbench::classical::features::{Descriptors, Features, Keypoint};

pub struct Reference {
    pub keypoints: Vec<Keypoint>,
    pub descriptors: Vec<[f32; 64]>,
}

/// The photos, sorted by name, each with the CSV of its reference keypoints beside it.
pub fn photos() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/surf");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    names.sort();
    names
}

/// Reads `x,y,size,angle,response,octave,laplacian,d0..d63` rows.
pub fn read_reference(path: &Path) -> Reference {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let (mut keypoints, mut descriptors) = (Vec::new(), Vec::new());
    for (line, row) in r.records().enumerate() {
        let row = row.unwrap_or_else(|e| panic!("{}:{}: {e}", path.display(), line + 2));
        let f = |i: usize| {
            row[i]
                .parse::<f32>()
                .unwrap_or_else(|e| panic!("{}:{} field {i}: {e}", path.display(), line + 2))
        };
        keypoints.push(Keypoint {
            x: f(0),
            y: f(1),
            size: f(2),
            angle: f(3),
            response: f(4),
            octave: f(5) as i32,
        });
        descriptors.push(std::array::from_fn(|k| f(7 + k)));
    }
    Reference {
        keypoints,
        descriptors,
    }
}

/// For each keypoint of `a`, the index of the nearest keypoint of `b` within 1.5 px whose
/// size is within 20% of its own, if any.
pub fn close(a: &[Keypoint], b: &[Keypoint]) -> Vec<Option<usize>> {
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

/// How locbench's features of one photo compare with the reference's.
pub struct Agreement {
    pub reference: usize,
    pub ours: usize,
    /// Share of the reference's keypoints with one of ours within 1.5 px and 20% in size.
    pub forward: f64,
    /// The same from ours to the reference's.
    pub backward: f64,
    /// Over the forward pairs: the median angle difference (degrees), the share whose
    /// descriptors are mutual nearest neighbours between the two sets, and the median
    /// response ratio (reference over ours).
    pub angle_median_deg: f64,
    pub mutual: f64,
    pub response_ratio: f64,
}

pub fn agreement(reference: &Reference, ours: &Features) -> Agreement {
    let Descriptors::Float { dim, data } = &ours.descriptors else {
        panic!("SURF descriptors are real-valued")
    };
    let forward = close(&reference.keypoints, &ours.keypoints);
    let backward = close(&ours.keypoints, &reference.keypoints);
    let share = |v: &[Option<usize>]| {
        v.iter().filter(|m| m.is_some()).count() as f64 / v.len().max(1) as f64
    };
    let ref_set: Vec<&[f32]> = reference.descriptors.iter().map(|d| &d[..]).collect();
    let our_set: Vec<&[f32]> = data.chunks(*dim).collect();
    let (mut angles, mut ratios, mut mutual) = (Vec::new(), Vec::new(), 0);
    let pairs: Vec<(usize, usize)> = forward
        .iter()
        .enumerate()
        .filter_map(|(i, m)| m.map(|j| (i, j)))
        .collect();
    for &(i, j) in &pairs {
        let (r, o) = (&reference.keypoints[i], &ours.keypoints[j]);
        let d = (r.angle - o.angle).rem_euclid(360.0);
        angles.push(d.min(360.0 - d) as f64);
        ratios.push((r.response / o.response) as f64);
        if nearest(ref_set[i], &our_set) == j && nearest(our_set[j], &ref_set) == i {
            mutual += 1;
        }
    }
    Agreement {
        reference: reference.keypoints.len(),
        ours: ours.keypoints.len(),
        forward: share(&forward),
        backward: share(&backward),
        angle_median_deg: locbench::stats::median(&angles).unwrap_or(f64::NAN),
        mutual: mutual as f64 / pairs.len().max(1) as f64,
        response_ratio: locbench::stats::median(&ratios).unwrap_or(f64::NAN),
    }
}

fn nearest(d: &[f32], set: &[&[f32]]) -> usize {
    let dist = |x: &[f32]| x.iter().zip(d).map(|(a, b)| (a - b) * (a - b)).sum::<f32>();
    (0..set.len())
        .min_by(|&i, &j| dist(set[i]).total_cmp(&dist(set[j])))
        .unwrap_or(0)
}
