//! How far locbench's native SURF is from the reference SURF (OpenCV contrib's
//! `xfeatures2d::SURF`, the one most published SURF results come from), issue 17: on the
//! photos under `tests/data/surf/` (their keypoints and descriptors by the reference are the
//! CSV files beside them; `tests/data/surf/README.md` says how they were made), per image:
//!
//! - keypoint counts at the reference's `hessianThreshold` (the same number in locbench);
//! - the share of the reference's keypoints that have a locbench keypoint within 1.5 px and
//!   20% in size, and the reverse;
//! - for matched pairs, the median angle difference, the share whose descriptors are
//!   mutual nearest neighbours between the two sets, and the median ratio of the responses;
//! - locbench's extraction time on one thread (median of 5).
//!
//! `cargo bench --bench surf_agreement` (env: SURF_REFERENCE_THRESHOLD, default 100, the
//! threshold the reference CSVs were made at; SURF_RELOCALIZE=1 turns step 4 of `surf` on).
//! `tests/surf.rs::agrees_with_the_reference_surf` holds the bounds.

#[path = "../tests/common/surf_reference.rs"]
mod surf_reference;

use std::time::Instant;

use locbench::classical::surf::{SurfConfig, detect_and_describe};
use surf_reference::{agreement, photos, read_reference};

fn main() {
    let threshold: f64 = std::env::var("SURF_REFERENCE_THRESHOLD")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100.0);
    let config = SurfConfig {
        hessian_threshold: threshold,
        max_features: 0,
        relocalize: std::env::var("SURF_RELOCALIZE").is_ok_and(|v| v == "1"),
        ..SurfConfig::default()
    };
    println!(
        "SURF against the reference at hessianThreshold {threshold}, no cap, relocalization {}",
        if config.relocalize { "on" } else { "off" }
    );
    println!(
        "{:<12} {:>7} {:>7} {:>9} {:>9} {:>10} {:>9} {:>11} {:>9}",
        "image",
        "ref",
        "ours",
        "ref->us",
        "us->ref",
        "angle med",
        "mutual NN",
        "resp. ratio",
        "ms (1 t)"
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    for png in photos() {
        let reference = read_reference(&png.with_extension("csv"));
        let grey = image::open(&png).unwrap().to_luma8();
        let ours = detect_and_describe(&grey, &config);
        let mut times: Vec<f64> = (0..5)
            .map(|_| {
                let t = Instant::now();
                pool.install(|| detect_and_describe(&grey, &config));
                t.elapsed().as_secs_f64() * 1000.0
            })
            .collect();
        times.sort_by(f64::total_cmp);
        let a = agreement(&reference, &ours);
        println!(
            "{:<12} {:>7} {:>7} {:>8.1}% {:>8.1}% {:>9.1}° {:>8.1}% {:>11.3} {:>9.0}",
            png.file_stem().unwrap().to_string_lossy(),
            a.reference,
            a.ours,
            100.0 * a.forward,
            100.0 * a.backward,
            a.angle_median_deg,
            100.0 * a.mutual,
            a.response_ratio,
            times[2]
        );
    }
}
