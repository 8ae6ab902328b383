//! Evaluation results: statistics on hand-made errors (answers worked out by hand),
//! results.json round trips, and `bench compare` / `bench accept` / `bench run --baseline`
//! as a user calls them.

use std::path::Path;
use std::process::Command;

use locbench::eval::compare::{Tolerances, error_regressed, fraction_regressed};
use locbench::eval::compare::{Verdict, compare};
use locbench::eval::results::{FORMAT, Machine, Results};
use locbench::eval::{
    DEFAULT_THRESHOLDS, Family, MatchingCounts, MethodResult, QueryResult, RepeatFigures, summarize,
};
use locbench::learned::Target;
use locbench::stats::{mean, median, percentile};
use locbench::suite::Suite;

mod common;

use common::pose;

const INF: f64 = f64::INFINITY;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12 || a == b
}

#[test]
fn statistics_count_a_failed_query_as_infinite() {
    // Three localized queries and one failure.
    let e = [
        (1.0, 2.0, true),
        (3.0, 1.0, true),
        (0.2, 0.5, true),
        (INF, INF, false),
    ];
    let s = summarize(&e, &DEFAULT_THRESHOLDS);
    assert_eq!((s.queries, s.localized), (4, 3));
    // All queries, sorted: 0.2, 1, 3, inf -> median (1 + 3) / 2; rotation 0.5, 1, 2, inf.
    assert!(close(s.all.median_position_m, 2.0), "{:?}", s.all);
    assert!(close(s.all.median_rotation_deg, 1.5));
    // A mean with one infinite value is infinite; p90 (rank 2.7) lies between 3 and inf.
    assert_eq!(s.all.mean_position_m, INF);
    assert_eq!(s.all.mean_rotation_deg, INF);
    assert_eq!(s.all.p90_position_m, INF);
    // Localized only: 0.2, 1, 3 -> median 1, mean 4.2 / 3, p90 (rank 1.8) 1 + 0.8 * 2 = 2.6.
    let l = s.localized_only;
    assert!(close(l.median_position_m, 1.0));
    assert!(close(l.mean_position_m, 1.4));
    assert!(close(l.p90_position_m, 2.6));
    // Rotation 0.5, 1, 2 -> median 1, mean 3.5 / 3, p90 1 + 0.8 * 1 = 1.8.
    assert!(close(l.median_rotation_deg, 1.0));
    assert!(close(l.mean_rotation_deg, 3.5 / 3.0));
    assert!(close(l.p90_rotation_deg, 1.8));
    // (0.25 m, 2°): only (0.2, 0.5); (0.5 m, 5°): the same; (5 m, 10°): the three localized.
    let f: Vec<f64> = s.within.iter().map(|w| w.fraction).collect();
    assert_eq!(f, vec![0.25, 0.25, 0.75]);
}

#[test]
fn a_majority_of_failures_makes_the_median_infinite() {
    let s = summarize(
        &[(1.0, 1.0, true), (INF, INF, false), (INF, INF, false)],
        &DEFAULT_THRESHOLDS,
    );
    assert_eq!(s.all.median_position_m, INF);
    assert_eq!(s.all.median_rotation_deg, INF);
    assert!(close(s.localized_only.median_position_m, 1.0));
    assert!(close(s.within[2].fraction, 1.0 / 3.0));
}

#[test]
fn thresholds_are_inclusive_and_need_both_errors() {
    let e = [
        (0.5, 5.0, true),  // on both thresholds: within
        (0.5, 5.01, true), // rotation over
        (0.51, 1.0, true), // position over
        (INF, INF, false), // failed
    ];
    let s = summarize(&e, &[(0.5, 5.0)]);
    assert_eq!(s.within[0].fraction, 0.25);
    assert_eq!(s.within[0].position_m, 0.5);
    assert_eq!(s.within[0].rotation_deg, 5.0);
}

#[test]
fn a_fallback_counts_over_all_queries_but_not_as_localized() {
    let s = summarize(&[(1.0, 1.0, true), (3.0, 3.0, false)], &[(5.0, 10.0)]);
    assert_eq!(s.localized, 1);
    assert!(close(s.all.median_position_m, 2.0));
    assert!(close(s.localized_only.median_position_m, 1.0));
    assert_eq!(s.within[0].fraction, 1.0);
}

#[test]
fn no_queries_give_undefined_statistics() {
    let s = summarize(&[], &DEFAULT_THRESHOLDS);
    assert_eq!(s.queries, 0);
    assert!(s.all.median_position_m.is_nan() && s.within[0].fraction.is_nan());
    let s = summarize(&[(INF, INF, false)], &DEFAULT_THRESHOLDS);
    assert!(s.localized_only.median_position_m.is_nan());
    assert_eq!(s.within[1].fraction, 0.0);
    assert_eq!(mean(&[]), None);
    assert_eq!(mean(&[1.0, 2.0, 6.0]), Some(3.0));
    assert_eq!(median(&[5.0, INF, 1.0, 2.0]), Some(3.5));
    assert_eq!(percentile(&[1.0, 2.0, 3.0, 4.0, 5.0], 90.0), Some(4.6));
}

#[test]
fn query_results_measure_errors_and_failures() {
    let q = QueryResult::new(
        "a.png".into(),
        Target::Pose(pose(0.0, 0.0, 0.0, 0.0)),
        Some(Target::Pose(pose(3.0, 0.0, 0.0, 10.0))),
        false,
    );
    assert!(close(q.position_error_m, 3.0));
    assert!((q.rotation_error_deg - 10.0).abs() < 1e-9);
    assert!(q.localized && !q.fallback);
    let f = QueryResult::new(
        "b.png".into(),
        Target::Pose(pose(0.0, 0.0, 0.0, 0.0)),
        None,
        false,
    );
    assert_eq!((f.position_error_m, f.rotation_error_deg), (INF, INF));
    assert!(!f.localized);
    let fb = QueryResult::new(
        "c.png".into(),
        Target::Pose(pose(0.0, 0.0, 0.0, 0.0)),
        Some(Target::Pose(pose(1.0, 0.0, 0.0, 0.0))),
        true,
    );
    assert!(!fb.localized && fb.fallback && close(fb.position_error_m, 1.0));
    // (x, y, z, theta): position distance and yaw difference across +-180.
    let t = QueryResult::new(
        "d.png".into(),
        Target::XyzTheta {
            xyz: [0.0, 0.0, 1.0],
            theta_deg: 175.0,
        },
        Some(Target::XyzTheta {
            xyz: [0.0, 0.0, 3.0],
            theta_deg: -175.0,
        }),
        false,
    );
    assert!(close(t.position_error_m, 2.0));
    assert!((t.rotation_error_deg - 10.0).abs() < 1e-9);
    let r = MethodResult::new(
        "m".into(),
        Family::Classical,
        "Real".into(),
        "medium".into(),
        &[q, f, fb, t],
        &DEFAULT_THRESHOLDS,
    );
    assert_eq!((r.queries, r.localized, r.fallbacks), (4, 2, 1));
    // All: 1, 2, 3, inf.
    assert!(close(r.all.median_position_m, 2.5));
}

/// A row whose query `i` has the errors `errors[i]` (None: not localized).
fn row(method: &str, family: Family, seq: &str, errors: &[Option<(f64, f64)>]) -> MethodResult {
    let queries: Vec<QueryResult> = errors
        .iter()
        .enumerate()
        .map(|(i, e)| {
            QueryResult::new(
                format!("q{i}.png"),
                Target::Pose(pose(0.0, 0.0, 0.0, 0.0)),
                e.map(|(p, r)| Target::Pose(pose(p, 0.0, 0.0, r))),
                false,
            )
        })
        .collect();
    MethodResult::new(
        method.into(),
        family,
        "Real".into(),
        seq.into(),
        &queries,
        &DEFAULT_THRESHOLDS,
    )
}

/// The classical row of [`sample`]: 12 queries, 0.1 to 1.1 m and 1 to 6° (5 of them within
/// 0.5 m and 5°), the last one not localized; each error scaled by `fp` and `fr`.
fn classical(fp: f64, fr: f64) -> MethodResult {
    let errors: Vec<Option<(f64, f64)>> = (0..12)
        .map(|i| (i < 11).then(|| (0.1 * (i + 1) as f64 * fp, (1.0 + 0.5 * i as f64) * fr)))
        .collect();
    row("pnp/SIFT", Family::Classical, "medium", &errors)
}

/// The learned row of [`sample`]: a network and, with `repeats`, the medians of six seeds
/// around 2 m (spread 0.1 m), moved by `shift` metres.
fn learned(shift: f64, repeats: bool) -> MethodResult {
    let errors: Vec<Option<(f64, f64)>> = (0..12)
        .map(|i| Some((1.0 + 0.2 * i as f64 + shift, 10.0 + i as f64)))
        .collect();
    let mut r = row("squeezeposenet", Family::Learned, "low", &errors);
    r.training_seconds = Some(12.5);
    r.inference_ms_per_image = Some(3.25);
    if repeats {
        let figures: Vec<RepeatFigures> = [0.0, 0.1, -0.1, 0.15, -0.05, -0.1]
            .iter()
            .enumerate()
            .map(|(seed, d)| RepeatFigures {
                seed: seed as u64,
                median_position_m: 2.1 + d + shift,
                median_rotation_deg: 15.5 + 10.0 * d,
                mean_position_m: 2.1 + d + shift,
                mean_rotation_deg: 15.5 + 10.0 * d,
                within: 0.0,
            })
            .collect();
        r = r.with_repeats(figures);
    }
    r
}

fn results(hash: &str, methods: Vec<MethodResult>) -> Results {
    Results {
        format: FORMAT,
        suite: "smoke".into(),
        suite_hash: hash.into(),
        locbench_version: "0.1.0".into(),
        git_revision: None,
        git_dirty: None,
        seed: 7,
        machine: Machine::current(),
        methods,
    }
}

/// A results file with a classical row (one failure: an infinite mean) and a learned row
/// with six repeats.
fn sample(hash: &str) -> Results {
    results(hash, vec![classical(1.0, 1.0), learned(0.0, true)])
}

#[test]
fn results_round_trip_through_json_with_infinite_values() {
    let r = sample("abc");
    let json = r.to_json();
    assert!(json.contains("\"format\": 1"), "{json}");
    assert!(json.contains("\"mean_position_m\": \"inf\""), "{json}");
    let back = Results::from_json(&json).unwrap();
    assert_eq!(back, r);
    assert_eq!(back.to_json(), json);
    // An undefined statistic (nothing localized) is null and comes back as NaN.
    let mut u = sample("abc");
    u.methods[0] = MethodResult::new(
        "none".into(),
        Family::Classical,
        "Real".into(),
        "low".into(),
        &[],
        &DEFAULT_THRESHOLDS,
    );
    let json = u.to_json();
    assert!(json.contains("\"median_position_m\": null"), "{json}");
    let back = Results::from_json(&json).unwrap();
    assert!(back.methods[0].all.median_position_m.is_nan());
    assert_eq!(back.to_json(), json);
    // Another format version is refused with a message that says so.
    let other = r.to_json().replace("\"format\": 1", "\"format\": 2");
    let e = Results::from_json(&other).unwrap_err();
    assert!(format!("{e:#}").contains("not comparable"), "{e:#}");
}

#[test]
fn a_results_file_keeps_lists_on_one_line_and_per_query_errors_to_a_millimetre_and_a_hundredth_of_a_degree()
 {
    // Errors with all their digits, as an older locbench wrote them.
    let errors: Vec<Option<(f64, f64)>> = (0..40)
        .map(|i| Some((0.123456789 * (i + 1) as f64, 1.0 / 3.0 + i as f64)))
        .collect();
    let r = results(
        "abc",
        vec![row("pnp/SIFT", Family::Classical, "medium", &errors)],
    );
    let e = r.methods[0].errors.as_ref().unwrap();
    assert_eq!(e.position_m[0], 0.123);
    assert_eq!(e.rotation_deg[1], 1.33);
    let json = r.to_json();
    // 40 queries, two lists of errors in whole millimetres and hundredths of a degree, each
    // on one line; the whole file a few dozen lines.
    assert!(json.contains("\"position_mm\": [123,247,370,"), "{json}");
    assert!(json.contains("\"rotation_cdeg\": [33,133,233,"), "{json}");
    assert!(json.lines().count() < 40, "{json}");
    // Every query localized: the statistics over localized ones are those over all, and
    // left out of the file.
    assert!(!json.contains("localized_only"), "{json}");
    assert_eq!(Results::from_json(&json).unwrap(), r);
    // An older, pretty-printed file with unrounded errors reads as today's, so that a
    // baseline accepted before compares identical to a rerun now.
    // Those wrote the errors as metres and degrees.
    let mut old: serde_json::Value = serde_json::from_str(&json).unwrap();
    let positions: Vec<f64> = errors.iter().map(|e| e.unwrap().0).collect();
    let rotations: Vec<f64> = errors.iter().map(|e| e.unwrap().1).collect();
    old["methods"][0]["errors"] = serde_json::json!({
        "queries_hash": e.queries_hash, "position_m": positions, "rotation_deg": rotations,
    });
    let old = serde_json::to_string_pretty(&old).unwrap();
    assert!(old.lines().count() > 100);
    assert_eq!(Results::from_json(&old).unwrap(), r);
    // Both spellings at once are refused, naming the fields.
    let both = json.replace(
        "\"position_mm\":",
        "\"position_m\": [0.1],\n\"position_mm\":",
    );
    let err = format!("{:#}", Results::from_json(&both).unwrap_err());
    assert!(err.contains("position_mm, position_m"), "{err}");
    // A statistic reads back to the bit (serde_json's float_roundtrip).
    let mut exact = r.clone();
    exact.methods[0].all.median_position_m = 3.215754239291559;
    let back = Results::from_json(&exact.to_json()).unwrap();
    assert_eq!(
        back.methods[0].all.median_position_m.to_bits(),
        3.215754239291559f64.to_bits()
    );
}

/// Table 3's figures travel in results.json, and `bench compare` catches fewer inliers (beyond
/// 5%, at least half an inlier) as a regression and shows moved matches as a change; the
/// figures of two pose methods of one feature type count once.
#[test]
fn compare_tracks_table3_matches_and_inliers() {
    let with = |matches_avg: f64, inliers_avg: f64| {
        let counts = MatchingCounts {
            matches_max: 200,
            matches_avg,
            inliers_max: 90,
            inliers_avg,
            right_matches_avg: None,
            right_inliers_avg: None,
            right_inlier_share: None,
            overlap_share: None,
        };
        let mut a = classical(1.0, 1.0);
        a.matching = Some(counts);
        let mut b = classical(1.0, 1.0);
        b.method = "retrieval/SIFT".into();
        b.matching = Some(counts);
        results("h", vec![a, b])
    };
    let base = with(150.0, 40.0);
    let json = base.to_json();
    assert!(json.contains("\"inliers_avg\": 40.0"), "{json}");
    assert_eq!(Results::from_json(&json).unwrap(), base);
    let tol = Tolerances::default();
    let same = compare(&base, &with(150.0, 40.0), &tol, false);
    assert_eq!(same.verdict, Verdict::Pass, "{}", same.text);
    assert_eq!(
        same.text.matches("| SIFT | Real | medium |").count(),
        1,
        "{}",
        same.text
    );
    // 40 -> 38.5 is 3.75% fewer: within the 5% tolerance.
    let close = compare(&base, &with(150.0, 38.5), &tol, false);
    assert_eq!(close.verdict, Verdict::Pass, "{}", close.text);
    let fewer = compare(&base, &with(150.0, 37.0), &tol, false);
    assert_eq!(fewer.verdict, Verdict::Regressed, "{}", fewer.text);
    assert!(
        fewer
            .text
            .contains("40.0 → 37.0 | REGRESSED (fewer inliers)"),
        "{}",
        fewer.text
    );
    // More inliers is no regression; matches that moved are shown as a change.
    let moved = compare(&base, &with(120.0, 45.0), &tol, false);
    assert_eq!(moved.verdict, Verdict::Pass, "{}", moved.text);
    assert!(
        moved
            .text
            .contains("150.0 → 120.0 | 40.0 → 45.0 | ok (matches changed)"),
        "{}",
        moved.text
    );
    // A baseline from before the figures compares as before.
    let mut old = base.clone();
    old.methods.iter_mut().for_each(|m| m.matching = None);
    let r = compare(&old, &with(150.0, 10.0), &tol, false);
    assert_eq!(r.verdict, Verdict::Pass, "{}", r.text);
}

#[test]
fn tolerances_have_a_relative_part_and_an_absolute_floor() {
    // 5% of 1 m is 0.05 m; the floor 0.01 m matters below 0.2 m.
    assert!(!error_regressed(1.0, 1.05, 0.05, 0.01));
    assert!(error_regressed(1.0, 1.051, 0.05, 0.01));
    assert!(!error_regressed(0.1, 0.109, 0.05, 0.01));
    assert!(error_regressed(0.1, 0.111, 0.05, 0.01));
    assert!(!error_regressed(1.0, 0.5, 0.05, 0.01));
    assert!(error_regressed(1.0, INF, 0.05, 0.01));
    assert!(!error_regressed(INF, INF, 0.05, 0.01));
    assert!(!error_regressed(INF, 3.0, 0.05, 0.01));
    // Shares: 1 percentage point.
    assert!(!fraction_regressed(0.5, 0.49, 1.0));
    assert!(fraction_regressed(0.5, 0.485, 1.0));
    assert!(!fraction_regressed(0.5, 0.9, 1.0));
}

fn bench(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_bench"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn write(dir: &Path, name: &str, r: &Results) -> String {
    let p = dir.join(name);
    std::fs::write(&p, r.to_json()).unwrap();
    p.to_string_lossy().into_owned()
}

#[test]
fn compare_pairs_deterministic_rows_query_by_query() {
    let dir = tempfile::tempdir().unwrap();
    let base = write(dir.path(), "base.json", &sample("abc"));
    let with = |c: MethodResult, name: &str| {
        write(
            dir.path(),
            name,
            &results("abc", vec![c, learned(0.0, true)]),
        )
    };

    let (code, out, err) = bench(&["compare", &base, &base]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("PASS"), "{out}");
    assert!(
        out.contains("| pnp/SIFT | Real | medium |") && out.contains("ok (identical)"),
        "{out}"
    );
    assert!(out.contains("machines: the same"), "{out}");

    let better = with(classical(0.5, 0.9), "better.json");
    let (code, out, _) = bench(&["compare", &base, &better]);
    assert_eq!(code, 0, "{out}");

    // Every query 10% farther: 11 of 11 worse (Wilcoxon p = 1/2048) and 10% beyond the
    // 5% tolerance. With a 20% tolerance it is certain but too small to count.
    let worse = with(classical(1.10, 1.0), "worse.json");
    let (code, out, _) = bench(&["compare", &base, &worse]);
    assert_eq!(code, 2, "{out}");
    assert!(
        out.contains("REGRESSED (position)") && out.contains("REGRESSION"),
        "{out}"
    );
    assert!(out.contains("paired over 12 queries"), "{out}");
    assert!(out.contains("p 0.0005 *"), "{out}");
    let (code, out, _) = bench(&["compare", &base, &worse, "--tol-relative", "0.2"]);
    assert_eq!(code, 0, "{out}");

    // 3% worse rotation on every query: significant, within the 5% tolerance.
    let slightly = with(classical(1.0, 1.03), "slightly.json");
    assert_eq!(bench(&["compare", &base, &slightly]).0, 0);

    // Two queries near the median much worse: the median moves from 0.65 to 0.85 m, far
    // beyond the tolerance, but two queries of twelve are no evidence (p = 1/4).
    let mut errors: Vec<Option<(f64, f64)>> = (0..12)
        .map(|i| (i < 11).then(|| (0.1 * (i + 1) as f64, 1.0 + 0.5 * i as f64)))
        .collect();
    errors[5] = Some((0.9, 3.5));
    errors[6] = Some((1.0, 4.0));
    let two = with(
        row("pnp/SIFT", Family::Classical, "medium", &errors),
        "two.json",
    );
    let (code, out, _) = bench(&["compare", &base, &two]);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("p 0.2500"), "{out}");

    // Six queries no longer localized: worse in all three metrics.
    let errors: Vec<Option<(f64, f64)>> = (0..12)
        .map(|i| (i < 5).then(|| (0.1 * (i + 1) as f64, 1.0 + 0.5 * i as f64)))
        .collect();
    let failing = with(
        row("pnp/SIFT", Family::Classical, "medium", &errors),
        "failing.json",
    );
    let (code, out, _) = bench(&["compare", &base, &failing]);
    assert_eq!(code, 2, "{out}");
    assert!(out.contains("REGRESSED (position, rotation)"), "{out}");
}

#[test]
fn compare_decides_learned_rows_by_their_repeats() {
    let dir = tempfile::tempdir().unwrap();
    let base = write(dir.path(), "base.json", &sample("abc"));
    let with = |l: MethodResult, name: &str| {
        write(
            dir.path(),
            name,
            &results("abc", vec![classical(1.0, 1.0), l]),
        )
    };
    // 0.12 m worse on average (5.7%, beyond the 5% tolerance), about the seeds' own spread
    // (sd 0.105 m): t = 1.98 on 10 degrees of freedom, p = 0.038, not significant once
    // Holm divides 5% among the row's three tests.
    let noisy = with(learned(0.12, true), "noisy.json");
    let (code, out, _) = bench(&["compare", &base, &noisy]);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("t-test over 6 + 6 repeats"), "{out}");
    // 1 m worse: ten standard deviations.
    let shifted = with(learned(1.0, true), "shifted.json");
    let (code, out, _) = bench(&["compare", &base, &shifted]);
    assert_eq!(code, 2, "{out}");
    assert!(out.contains("REGRESSED (position)"), "{out}");
    // One network against six: the baseline's spread still says what noise is.
    let (code, out, _) = bench(&["compare", &with(learned(1.0, false), "one.json"), &base]);
    assert_eq!(code, 0, "{out}");
    let (code, out, _) = bench(&["compare", &base, &with(learned(1.0, false), "one.json")]);
    assert_eq!(code, 2, "{out}");
    assert!(out.contains("t-test over 6 + 1 repeats"), "{out}");
    // One network on each side: the noise is unknown, so the row is shown but not tested.
    let a = write(
        dir.path(),
        "a.json",
        &results("abc", vec![learned(0.0, false)]),
    );
    let b = write(
        dir.path(),
        "b.json",
        &results("abc", vec![learned(1.0, false)]),
    );
    let (code, out, _) = bench(&["compare", &a, &b]);
    assert_eq!(code, 0, "{out}");
    assert!(
        out.contains("not tested") && out.contains("repeats"),
        "{out}"
    );
    // Repeats whose shares agree exactly on each side (0.5 against 0.4, two networks each)
    // measure no noise in the share: it is not tested, rather than a certain regression of a
    // zero-variance t-test.
    let share = |within: f64, networks: usize| {
        let mut l = learned(0.0, true);
        l.repeats.truncate(networks);
        let figures = l.repeats.iter().map(|f| RepeatFigures {
            within,
            ..f.clone()
        });
        MethodResult {
            repeats: vec![],
            ..l
        }
        .with_repeats(figures.collect())
    };
    let two = write(dir.path(), "two.json", &results("abc", vec![share(0.5, 2)]));
    let lower = write(
        dir.path(),
        "lower.json",
        &results("abc", vec![share(0.4, 2)]),
    );
    let (code, out, _) = bench(&["compare", &two, &lower]);
    assert_eq!(code, 0, "{out}");
    assert!(
        out.contains("not tested (no spread in the repeats)"),
        "{out}"
    );
    assert!(out.contains("1 learned rows changed a metric"), "{out}");
}

#[test]
fn reference_rows_missing_from_an_older_baseline_are_noted_not_refused() {
    let dir = tempfile::tempdir().unwrap();
    let base = write(dir.path(), "base.json", &sample("abc"));
    let mut with = sample("abc");
    let mut reference = classical(2.0, 2.0);
    reference.method = "mean-pose".into();
    reference.family = Family::Reference;
    with.methods.push(reference);
    let with = write(dir.path(), "with.json", &with);
    let (code, out, _) = bench(&["compare", &base, &with]);
    assert_eq!(code, 0, "{out}");
    assert!(
        out.contains("a reference row the baseline does not have"),
        "{out}"
    );
    // A method (not a reference) on one side only is still not comparable.
    let (code, out, _) = bench(&["compare", &with, &base]);
    assert_eq!(code, 3, "{out}");
}

#[test]
fn compare_names_the_machines_that_differ() {
    let dir = tempfile::tempdir().unwrap();
    let base = write(dir.path(), "base.json", &sample("abc"));
    let mut other = sample("abc");
    other.machine.cpu_model = Some("AMD EPYC 7B13".into());
    other.machine.simd = Some("avx2".into());
    let other = write(dir.path(), "other.json", &other);
    let (code, out, _) = bench(&["compare", &base, &other]);
    assert_eq!(code, 0, "{out}");
    assert!(
        out.contains("machines differ") && out.contains("AMD EPYC 7B13"),
        "{out}"
    );
}

#[test]
fn compare_reports_other_suites_and_missing_methods_as_not_comparable() {
    let dir = tempfile::tempdir().unwrap();
    let base = write(dir.path(), "base.json", &sample("abc"));
    let other = write(dir.path(), "other.json", &sample("def"));
    let (code, out, _) = bench(&["compare", &base, &other]);
    assert_eq!(code, 3, "{out}");
    assert!(
        out.contains("NOT COMPARABLE") && out.contains("suite hash"),
        "{out}"
    );
    assert!(!out.contains("PASS"), "{out}");
    // Asked to, it compares across suites row by row.
    let (code, out, _) = bench(&["compare", &base, &other, "--across-suites"]);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("compared across suites"), "{out}");

    let mut missing = sample("abc");
    missing.methods.pop();
    let missing = write(dir.path(), "missing.json", &missing);
    let (code, out, _) = bench(&["compare", &base, &missing]);
    assert_eq!(code, 3, "{out}");
    assert!(out.contains("missing in the new run"), "{out}");
    let (code, out, _) = bench(&["compare", &missing, &base]);
    assert_eq!(code, 3, "{out}");
    assert!(out.contains("missing in the baseline"), "{out}");

    let v2 = dir.path().join("v2.json");
    std::fs::write(
        &v2,
        sample("abc")
            .to_json()
            .replace("\"format\": 1", "\"format\": 2"),
    )
    .unwrap();
    let (code, out, _) = bench(&["compare", &base, v2.to_str().unwrap()]);
    assert_eq!(code, 3, "{out}");
    assert!(
        out.contains("NOT COMPARABLE") && out.contains("format 2"),
        "{out}"
    );

    // An unreadable file is an error (1), not a verdict.
    let (code, _, err) = bench(&["compare", &base, "/no/such/results.json"]);
    assert_eq!(code, 1, "{err}");
}

#[test]
fn a_suite_sets_tolerances_without_changing_its_hash() {
    let text = std::fs::read_to_string("suites/smoke.toml").unwrap();
    let plain = Suite::parse(&text, Path::new("smoke.toml")).unwrap();
    let with = format!("{text}\n[compare]\nrelative = 0.2\nfraction_pp = 5.0\n");
    let tuned = Suite::parse(&with, Path::new("smoke.toml")).unwrap();
    let t = tuned.compare.unwrap();
    assert_eq!(t.relative, 0.2);
    assert_eq!(t.fraction_pp, 5.0);
    assert_eq!(t.position_m, Tolerances::default().position_m);
    assert_eq!(plain.hash(), tuned.hash());
    let bad = format!("{text}\n[compare]\nrelativ = 0.2\n");
    let e = Suite::parse(&bad, Path::new("smoke.toml")).unwrap_err();
    assert!(format!("{e:#}").contains("relativ"), "{e:#}");

    // `bench compare --suite` takes them: 10% worse passes with relative = 0.2.
    let dir = tempfile::tempdir().unwrap();
    let suite = dir.path().join("tuned.toml");
    std::fs::write(&suite, &with).unwrap();
    let base = write(dir.path(), "base.json", &sample("abc"));
    let worse = results("abc", vec![classical(1.10, 1.0), learned(0.0, true)]);
    let worse = write(dir.path(), "worse.json", &worse);
    assert_eq!(bench(&["compare", &base, &worse]).0, 2);
    let (code, out, _) = bench(&["compare", &base, &worse, "--suite", suite.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}");
    // A flag overrides the suite.
    let args = [
        "compare",
        &base,
        &worse,
        "--suite",
        suite.to_str().unwrap(),
        "--tol-relative",
        "0.05",
    ];
    assert_eq!(bench(&args).0, 2);
}

#[test]
fn accept_copies_results_to_the_baselines() {
    let dir = tempfile::tempdir().unwrap();
    let r = write(dir.path(), "results.json", &sample("abc"));
    let baselines = dir.path().join("baselines");
    let (code, out, err) = bench(&["accept", &r, "--baselines", baselines.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    let copied = std::fs::read_to_string(baselines.join("smoke.json")).unwrap();
    assert_eq!(copied, std::fs::read_to_string(&r).unwrap());
    // A file of an older locbench is accepted in today's layout, with the same contents.
    let old = dir.path().join("old.json");
    let pretty = serde_json::to_string_pretty(&sample("abc")).unwrap();
    std::fs::write(&old, &pretty).unwrap();
    let (code, out, err) = bench(&[
        "accept",
        old.to_str().unwrap(),
        "--baselines",
        baselines.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let copied = std::fs::read_to_string(baselines.join("smoke.json")).unwrap();
    assert!(copied.lines().count() < pretty.lines().count() / 2);
    assert_eq!(Results::from_json(&copied).unwrap(), sample("abc"));
    // Not a results file: refused.
    let junk = dir.path().join("junk.json");
    std::fs::write(&junk, "{}").unwrap();
    let (code, _, _) = bench(&[
        "accept",
        junk.to_str().unwrap(),
        "--baselines",
        baselines.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
}

/// `bench run --accept` then `bench run --baseline` on a tiny imported scene (no methods:
/// the plumbing, not the numbers).
#[test]
fn run_writes_results_accepts_and_compares() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("scene");
    std::fs::create_dir_all(root.join("images")).unwrap();
    let mut poses = String::from("image,split,x,y,z,qw,qx,qy,qz\n");
    for i in 0..4 {
        let name = format!("images/{i}.png");
        image::RgbImage::from_pixel(16, 12, image::Rgb([i as u8 * 50, 90, 30]))
            .save(root.join(&name))
            .unwrap();
        let split = if i < 3 { "train" } else { "test" };
        poses += &format!("{name},{split},{i},0,0,1,0,0,0\n");
    }
    std::fs::write(root.join("poses.csv"), poses).unwrap();
    std::fs::write(
        root.join("camera.toml"),
        "width = 16\nheight = 12\nfx = 10.0\nfy = 10.0\ncx = 8.0\ncy = 6.0\n",
    )
    .unwrap();
    let suite = dir.path().join("tiny.toml");
    std::fs::write(
        &suite,
        format!(
            "name = \"tiny\"\nsequences = [\"test\"]\n[data.import]\nformat = \"manifest\"\npath = {:?}\n[[training_sets]]\nname = \"Train\"\nsplits = [\"train\"]\n",
            root.display().to_string()
        ),
    )
    .unwrap();
    let reports = dir.path().join("reports");
    let baselines = dir.path().join("baselines");
    let common = [
        "-q",
        "run",
        suite.to_str().unwrap(),
        "--reports",
        reports.to_str().unwrap(),
        "--baselines",
        baselines.to_str().unwrap(),
    ];
    let mut first = common.to_vec();
    first.push("--accept");
    let (code, out, err) = bench(&first);
    assert_eq!(code, 0, "{out}{err}");
    let results = reports.join("tiny/results.json");
    assert!(out.contains(&results.display().to_string()), "{out}");
    let r = Results::read(&results).unwrap();
    assert_eq!((r.format, r.suite.as_str()), (1, "tiny"));
    assert_eq!(r.suite_hash, Suite::load(&suite).unwrap().hash());
    assert!(baselines.join("tiny.json").exists());
    let baseline = baselines.join("tiny.json");
    let mut second = common.to_vec();
    second.extend(["--baseline", baseline.to_str().unwrap()]);
    let (code, out, err) = bench(&second);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("PASS"), "{out}");
}

// ---------------------------------------------------------------------------------------
// bench export: submissions for other tools

/// A camera-to-world pose at (x, y, z) turned by `deg` about `axis`.
fn posed(x: f64, y: f64, z: f64, axis: [f64; 3], deg: f64) -> locbench::geometry::Pose {
    locbench::geometry::Pose::new(
        nalgebra::Vector3::new(x, y, z),
        nalgebra::UnitQuaternion::from_axis_angle(
            &nalgebra::Unit::new_normalize(nalgebra::Vector3::from(axis)),
            deg.to_radians(),
        ),
    )
}

/// A run with a classical row of four queries (q1 not localized, q2 by the fallback), a
/// learned row and a reference row, written as `bench run` writes it.
fn export_run(dir: &Path) -> (Vec<QueryResult>, std::path::PathBuf) {
    let gt = [
        posed(0.0, 0.0, 0.0, [0.0, 0.0, 1.0], 0.0),
        posed(1.0, 0.0, 0.0, [0.0, 1.0, 0.0], 30.0),
        posed(2.0, 1.0, 0.5, [1.0, 0.0, 0.0], -20.0),
        posed(3.0, -1.0, 0.2, [0.3, 1.0, 0.2], 75.0),
    ];
    let est = [
        Some(posed(0.1, 0.0, -0.05, [0.0, 0.0, 1.0], 2.0)),
        None,
        Some(posed(2.5, 1.2, 0.5, [1.0, 0.2, 0.0], -25.0)),
        Some(posed(2.9, -1.1, 0.3, [0.3, 1.0, 0.1], 170.0)),
    ];
    let queries: Vec<QueryResult> = (0..4)
        .map(|i| {
            QueryResult::new(
                format!("seq1/q{i}.png"),
                Target::Pose(gt[i]),
                est[i].map(Target::Pose),
                i == 2,
            )
        })
        .collect();
    let row = |method: &str, family| {
        MethodResult::new(
            method.into(),
            family,
            "Train".into(),
            "test".into(),
            &queries,
            &DEFAULT_THRESHOLDS,
        )
    };
    let suite = locbench::eval::results::SuiteId {
        name: "s".into(),
        hash: "h".into(),
        seed: 0,
    };
    let (path, _) = locbench::eval::results::write_run(
        dir,
        &suite,
        vec![
            (row("pnp/SIFT", Family::Classical), queries.clone()),
            (row("posenet", Family::Learned), queries.clone()),
            (row("mean-pose", Family::Reference), queries.clone()),
        ],
    )
    .unwrap();
    (queries, path)
}

#[test]
fn export_writes_ltvl_world_to_camera_lines_without_failures_and_kapture_trajectories() {
    let dir = tempfile::tempdir().unwrap();
    let (queries, results) = export_run(dir.path());
    let out = dir.path().join("ltvl");
    let (ok, stdout, stderr) = common::bench(
        &[
            "export",
            results.to_str().unwrap(),
            "--format",
            "ltvl",
            out.to_str().unwrap(),
        ],
        &dir.path().join("cache"),
    );
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains("pnp/SIFT / Train / test: 3 of 4 queries with an estimate"),
        "{stdout}"
    );
    let mut files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    files.sort();
    // The reference row is not a method to submit.
    assert_eq!(files, ["pnp-sift-Train-test.txt", "posenet-Train-test.txt"]);
    let text = std::fs::read_to_string(out.join("pnp-sift-Train-test.txt")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let names: Vec<&str> = lines.iter().map(|l| l.split(' ').next().unwrap()).collect();
    assert_eq!(names, ["seq1/q0.png", "seq1/q2.png", "seq1/q3.png"]);
    for line in &lines {
        let f: Vec<&str> = line.split(' ').collect();
        assert_eq!(f.len(), 8, "{line}");
        let v: Vec<f64> = f[1..].iter().map(|s| s.parse().unwrap()).collect();
        let q = queries.iter().find(|q| q.query == f[0]).unwrap();
        let Some(Target::Pose(e)) = &q.estimate else {
            panic!()
        };
        // World-to-camera, worked independently: R_wc = R_cw^T, t = -R_wc c.
        let r_wc = e.rotation_matrix().transpose();
        let t = -(r_wc * e.position);
        let q_line = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            v[0], v[1], v[2], v[3],
        ));
        let diff = (q_line.to_rotation_matrix().into_inner() - r_wc)
            .abs()
            .max();
        assert!(diff < 1e-12, "{line}: rotation off by {diff}");
        assert!(
            (nalgebra::Vector3::new(v[4], v[5], v[6]) - t).norm() < 1e-12,
            "{line}"
        );
        // Read back as the benchmark reads it, the line gives the row's errors.
        let back = locbench::geometry::Pose::from_visuallocalization(
            [v[0], v[1], v[2], v[3]],
            [v[4], v[5], v[6]],
        );
        let Target::Pose(g) = &q.ground_truth else {
            panic!()
        };
        let p_err = locbench::geometry::position_error(g, &back);
        let r_err = locbench::geometry::rotation_error_deg(g, &back);
        assert!((p_err - q.position_error_m).abs() < 1e-9, "{line}");
        assert!((r_err - q.rotation_error_deg).abs() < 1e-9, "{line}");
    }
    // An existing folder with files in it is refused.
    let (ok, _, stderr) = common::bench(
        &[
            "export",
            results.to_str().unwrap(),
            "--format",
            "ltvl",
            out.to_str().unwrap(),
        ],
        &dir.path().join("cache"),
    );
    assert!(!ok && stderr.contains("not empty"), "{stderr}");

    // kapture: every query recorded, the estimates as world-to-camera trajectories.
    let out = dir.path().join("kapture");
    let (ok, _, stderr) = common::bench(
        &[
            "export",
            results.to_str().unwrap(),
            "--format",
            "kapture",
            out.to_str().unwrap(),
        ],
        &dir.path().join("cache"),
    );
    assert!(ok, "{stderr}");
    let sensors = out.join("pnp-sift-Train-test/sensors");
    let records = std::fs::read_to_string(sensors.join("records_camera.txt")).unwrap();
    let records: Vec<&str> = records.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(
        records,
        [
            "0, query, seq1/q0.png",
            "1, query, seq1/q1.png",
            "2, query, seq1/q2.png",
            "3, query, seq1/q3.png"
        ]
    );
    let traj = std::fs::read_to_string(sensors.join("trajectories.txt")).unwrap();
    let traj: Vec<Vec<&str>> = traj
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split(", ").collect())
        .collect();
    let stamps: Vec<&str> = traj.iter().map(|f| f[0]).collect();
    assert_eq!(stamps, ["0", "2", "3"]);
    // The same numbers as the ltvl line of q3.
    let q3 = lines[2].split(' ').skip(1).collect::<Vec<_>>();
    assert_eq!(traj[2][2..], q3[..]);
    assert!(
        std::fs::read_to_string(sensors.join("sensors.txt"))
            .unwrap()
            .contains("query, locbench, camera")
    );
}

#[test]
fn exported_ltvl_reimported_with_import_estimates_gives_the_original_errors() {
    let dir = tempfile::tempdir().unwrap();
    let (queries, results) = export_run(dir.path());
    let out = dir.path().join("ltvl");
    let cache = dir.path().join("cache");
    let r = results.to_str().unwrap();
    let (ok, _, stderr) = common::bench(
        &["export", r, "--format", "ltvl", out.to_str().unwrap()],
        &cache,
    );
    assert!(ok, "{stderr}");
    let file = out.join("pnp-sift-Train-test.txt");
    let f = file.to_str().unwrap();
    let (ok, stdout, stderr) = common::bench(
        &[
            "import-estimates",
            f,
            "--format",
            "ltvl",
            "--method",
            "hloc",
            "--results",
            r,
        ],
        &cache,
    );
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains("added hloc / Train / test") && stdout.contains("3 of 4 queries"),
        "{stdout}"
    );
    let run = Results::read(&results).unwrap();
    let original = run.methods.iter().find(|m| m.method == "pnp/SIFT").unwrap();
    let external = run.methods.iter().find(|m| m.method == "hloc").unwrap();
    assert_eq!(external.family, Family::External);
    // The same per-query errors (q1, left out of the file, a failure in both), to the
    // precision results.json keeps them.
    let (a, b) = (
        original.errors.as_ref().unwrap(),
        external.errors.as_ref().unwrap(),
    );
    assert_eq!(a.queries_hash, b.queries_hash);
    assert_eq!(a.position_m.len(), 4);
    for i in 0..4 {
        let (p, q) = (a.position_m[i], b.position_m[i]);
        assert!(p == q || (p - q).abs() < 1e-9, "query {i}: {p} vs {q}");
        let (p, q) = (a.rotation_deg[i], b.rotation_deg[i]);
        assert!(p == q || (p - q).abs() < 1e-9, "query {i}: {p} vs {q}");
    }
    assert!(a.position_m[1].is_infinite() && b.position_m[1].is_infinite());
    // And the unrounded errors, from the per-query CSV, against the original queries'.
    let csv =
        std::fs::read_to_string(dir.path().join(external.per_query_csv.as_ref().unwrap())).unwrap();
    for (line, q) in csv.lines().skip(1).zip(&queries) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f[0], q.query);
        let (p, r): (f64, f64) = (f[3].parse().unwrap(), f[4].parse().unwrap());
        assert!(
            p == q.position_error_m || (p - q.position_error_m).abs() < 1e-9,
            "{line}"
        );
        assert!(
            r == q.rotation_error_deg || (r - q.rotation_error_deg).abs() < 1e-9,
            "{line}"
        );
    }
    // The fallback's estimate counts as localized here: another tool's file says no more.
    assert_eq!((original.localized, external.localized), (2, 3));
    assert!((original.all.median_position_m - external.all.median_position_m).abs() < 1e-9);
    // The same row twice, a name that is no query and a bad number are refused.
    let (ok, _, stderr) = common::bench(
        &[
            "import-estimates",
            f,
            "--format",
            "ltvl",
            "--method",
            "hloc",
            "--results",
            r,
        ],
        &cache,
    );
    assert!(
        !ok && stderr.contains("already has a row hloc / Train / test"),
        "{stderr}"
    );
    let text = std::fs::read_to_string(&file).unwrap();
    std::fs::write(&file, format!("{text}seq9/nope.png 1 0 0 0 0 0 0\n")).unwrap();
    let (ok, _, stderr) = common::bench(
        &[
            "import-estimates",
            f,
            "--format",
            "ltvl",
            "--method",
            "other",
            "--results",
            r,
        ],
        &cache,
    );
    assert!(!ok && stderr.contains("pnp-sift-Train-test.txt:4: field name: \"seq9/nope.png\" is not a query of sequence test"), "{stderr}");
    std::fs::write(&file, text.replacen(' ', " x", 1)).unwrap();
    let (ok, _, stderr) = common::bench(
        &[
            "import-estimates",
            f,
            "--format",
            "ltvl",
            "--method",
            "other",
            "--results",
            r,
        ],
        &cache,
    );
    assert!(
        !ok && stderr.contains(":1: field qw: not a number"),
        "{stderr}"
    );
}

/// Every committed baseline reads, and stays small enough that a diff of it can be read
/// (per-query errors in whole steps, lists on one line).
#[test]
fn committed_baselines_read_and_stay_under_300_kb() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("baselines");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.len() < 300_000,
            "{}: {} bytes",
            path.display(),
            text.len()
        );
        let r = Results::from_json(&text).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
        assert!(!r.methods.is_empty(), "{}", path.display());
        seen += 1;
    }
    assert!(seen >= 6, "baselines found: {seen}");
}
