//! Figures and report.html on small hand-made results: which files are written and that they
//! are valid SVG and PNG, Figure 6's markers (counted in the SVG, located in the PNG), the
//! cumulative error curve against hand-worked shares, the self-contained HTML, determinism.

use std::path::Path;

use locbench::eval::{DEFAULT_THRESHOLDS, Family, MethodResult, QueryResult};
use locbench::learned::LossCurve;
use locbench::learned::Target;
use locbench::report::document::Report;
use locbench::report::figures::{self, cdf_steps, share_within, top_view_axes};
use locbench::report::table::{Cell, Table};

mod common;

use common::{epoch, pose};

/// A method on one training set and sequence: ground truth on a 4 x 3 grid at 1.5 m height
/// (z up), each estimate shifted by `shift` (x, y) and 5° of yaw; queries whose index is in
/// `failed` are not localized.
fn run(
    method: &str,
    family: Family,
    set: &str,
    seq: &str,
    shift: (f64, f64),
    failed: &[usize],
) -> (MethodResult, Vec<QueryResult>) {
    let queries: Vec<QueryResult> = (0..12)
        .map(|i| {
            let (x, y) = ((i % 4) as f64 * 2.0, (i / 4) as f64 * 2.0);
            let gt = pose(x, y, 1.5, 0.0);
            let est = (!failed.contains(&i))
                .then(|| Target::Pose(pose(x + shift.0, y + shift.1, 1.5, 5.0)));
            QueryResult::new(format!("q{i}.png"), Target::Pose(gt), est, false)
        })
        .collect();
    let r = MethodResult::new(
        method.into(),
        family,
        set.into(),
        seq.into(),
        &queries,
        &DEFAULT_THRESHOLDS,
    );
    (r, queries)
}

fn losses() -> Vec<LossCurve> {
    let curve = |set: &str, scale: f64| LossCurve {
        method: "squeezeposenet".into(),
        training_set: set.into(),
        sequence: "medium".into(),
        // The last epochs go negative, as the learned-weight loss may.
        epochs: (1..=6)
            .map(|e| epoch(e, scale * (2.0 - e as f64 * 0.35), Some(scale / e as f64)))
            .collect(),
    };
    vec![curve("Real", 10.0), curve("Real-Coincide", 6.0)]
}

fn suite_results() -> Vec<(MethodResult, Vec<QueryResult>)> {
    let l = Family::Learned;
    vec![
        run("vgg16", l, "Real", "medium", (1.0, 0.5), &[]),
        run("vgg16", l, "Real-Coincide", "medium", (0.5, 0.2), &[]),
        run("vgg16", l, "Real", "low", (2.0, 1.0), &[]),
        run("squeezeposenet", l, "Real", "medium", (0.8, 0.0), &[]),
        // A failed query makes the mean infinite: drawn to the cap and marked.
        run(
            "squeezeposenet",
            l,
            "Real-Coincide",
            "medium",
            (0.3, 0.0),
            &[2],
        ),
        run(
            "pnp/SIFT",
            Family::Classical,
            "Real",
            "medium",
            (0.05, 0.0),
            &[0, 5],
        ),
    ]
}

fn seqs() -> Vec<String> {
    vec!["medium".into(), "low".into()]
}

fn svg_size(svg: &str) -> (u32, u32) {
    let attr = |name: &str| -> u32 {
        let start = svg.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
        let end = start + svg[start..].find('"').unwrap();
        svg[start..end].parse().unwrap()
    };
    (attr("width"), attr("height"))
}

/// The figure's SVG is a complete document and its PNG decodes to the same size.
fn check_pair(dir: &Path, stem: &str) {
    let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg")))
        .unwrap_or_else(|e| panic!("{stem}.svg: {e}"));
    assert!(svg.trim_start().starts_with("<svg"), "{stem}.svg");
    assert!(svg.trim_end().ends_with("</svg>"), "{stem}.svg");
    assert!(svg.contains("<text"), "{stem}.svg has no text");
    let (w, h) = svg_size(&svg);
    let png = image::open(dir.join(format!("{stem}.png")))
        .unwrap_or_else(|e| panic!("{stem}.png: {e}"))
        .to_rgb8();
    assert_eq!(png.dimensions(), (w, h), "{stem}.png");
    assert!(w >= 300 && h >= 300, "{stem}: {w} x {h}");
    // Not blank: some dark (text, axes) pixels.
    assert!(png.pixels().filter(|p| p.0.iter().all(|&c| c < 80)).count() > 100);
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn share_within_and_cdf_steps_match_hand_worked_values() {
    let e = [0.3, 0.1, f64::INFINITY, 0.3];
    assert_eq!(share_within(&e, 0.05), 0.0);
    assert_eq!(share_within(&e, 0.1), 0.25);
    assert_eq!(share_within(&e, 0.2), 0.25);
    assert_eq!(share_within(&e, 0.3), 0.75);
    // The failed query is never within.
    assert_eq!(share_within(&e, 1e9), 0.75);
    assert_eq!(share_within(&[f64::NAN, 1.0], 2.0), 0.5);
    assert!(share_within(&[], 1.0).is_nan());
    assert_eq!(
        cdf_steps(&e, 0.5),
        vec![
            (0.0, 0.0),
            (0.1, 0.0),
            (0.1, 0.25),
            (0.3, 0.25),
            (0.3, 0.75),
            (0.5, 0.75)
        ]
    );
    // Errors past the end of the axis are cut off.
    assert_eq!(
        cdf_steps(&e, 0.2),
        vec![(0.0, 0.0), (0.1, 0.0), (0.1, 0.25), (0.2, 0.25)]
    );
    assert!(cdf_steps(&[], 1.0).is_empty());
}

#[test]
fn base64_matches_rfc_4648() {
    use locbench::report::html::base64;
    assert_eq!(base64(b""), "");
    assert_eq!(base64(b"f"), "Zg==");
    assert_eq!(base64(b"fo"), "Zm8=");
    assert_eq!(base64(b"foo"), "Zm9v");
    assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    assert_eq!(base64(&[0xff, 0xfe, 0x00]), "//4A");
}

#[test]
fn top_view_uses_the_two_axes_of_largest_spread() {
    // z up: spread in x and y.
    let z_up = [[0.0, 0.0, 1.5], [10.0, 3.0, 1.6], [5.0, 8.0, 1.4]];
    assert_eq!(top_view_axes(&z_up), (0, 1));
    // y up (as imported data may be): spread in x and z.
    let y_up = [[0.0, 1.5, 0.0], [10.0, 1.6, 3.0], [5.0, 1.4, 8.0]];
    assert_eq!(top_view_axes(&y_up), (0, 2));
    let x_up = [[1.0, 0.0, 0.0], [1.1, 4.0, 3.0]];
    assert_eq!(top_view_axes(&x_up), (1, 2));
}

#[test]
fn write_all_writes_every_supported_figure_as_svg_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let figs = figures::write_all(dir.path(), &suite_results(), &losses(), &seqs()).unwrap();
    let stems: Vec<&str> = figs.iter().map(|f| f.file.as_str()).collect();
    assert_eq!(
        stems,
        [
            "fig5",
            "fig6-medium",
            "fig6-low",
            "loss",
            "cdf-medium",
            "cdf-low"
        ]
    );
    for f in &figs {
        check_pair(dir.path(), &f.file);
        assert!(!f.title.is_empty() && !f.caption.is_empty());
    }
    let mut expected: Vec<String> = stems
        .iter()
        .flat_map(|s| [format!("{s}.png"), format!("{s}.svg")])
        .collect();
    expected.sort();
    // Nothing else, no temporary files.
    assert_eq!(files(dir.path()), expected);

    // Figure 5: the infinite mean is marked and said so; two groups per network on medium
    // and low where vgg16 has both.
    let fig5 = std::fs::read_to_string(dir.path().join("fig5.svg")).unwrap();
    assert!(fig5.contains("∞"), "no infinite mark");
    assert!(figs[0].caption.contains("∞"));
    for label in ["vgg16, medium", "vgg16, low", "squeezeposenet, medium"] {
        assert!(fig5.contains(label), "{label}");
    }
    assert!(!fig5.contains("squeezeposenet, low"));
    assert!(
        !fig5.contains("pnp/SIFT"),
        "classical methods are not in Figure 5"
    );
    // The log10 panel leaves the negative losses out, and says so.
    assert!(figs[3].caption.contains("log10"));
    // Every method of the sequence has a line in its cumulative curves.
    let cdf = std::fs::read_to_string(dir.path().join("cdf-medium.svg")).unwrap();
    for label in [
        "vgg16 (Real)",
        "vgg16 (Real-Coincide)",
        "squeezeposenet (Real)",
        "pnp/SIFT (Real)",
    ] {
        assert!(cdf.contains(label), "{label}");
    }
}

#[test]
fn classical_only_runs_get_no_figure_5_and_no_loss_curves() {
    let dir = tempfile::tempdir().unwrap();
    let methods = vec![run(
        "retrieval/ORB",
        Family::Classical,
        "Train",
        "test",
        (0.5, 0.0),
        &[1],
    )];
    let figs = figures::write_all(dir.path(), &methods, &[], &[]).unwrap();
    let stems: Vec<&str> = figs.iter().map(|f| f.file.as_str()).collect();
    assert_eq!(stems, ["fig6-test", "cdf-test"]);
    for s in stems {
        check_pair(dir.path(), s);
    }
    // Nothing at all to draw.
    let empty = tempfile::tempdir().unwrap();
    assert!(
        figures::write_all(empty.path(), &[], &[], &seqs())
            .unwrap()
            .is_empty()
    );
    assert!(files(empty.path()).is_empty());
}

/// Mean (x, y) of the pixels that `keep` selects, and how many there are.
fn centroid(img: &image::RgbImage, keep: impl Fn([u8; 3]) -> bool) -> (f64, f64, usize) {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0);
    for (x, y, p) in img.enumerate_pixels() {
        if keep(p.0) {
            sx += x as f64;
            sy += y as f64;
            n += 1;
        }
    }
    (sx / n.max(1) as f64, sy / n.max(1) as f64, n)
}

#[test]
fn figure_6_draws_ground_truth_blue_and_estimates_red() {
    let dir = tempfile::tempdir().unwrap();
    // Estimates 5 m east of the ground truth (x 0..6, y 0..4): the red marks sit right of
    // the blue ones, at the same height. Two queries failed.
    let methods = vec![run(
        "vgg16",
        Family::Learned,
        "Real",
        "medium",
        (5.0, 0.0),
        &[3, 7],
    )];
    let figs = figures::figure6(dir.path(), &methods, &["medium".to_string()]).unwrap();
    assert_eq!(figs.len(), 1);
    assert!(figs[0].caption.contains("x and y"), "{}", figs[0].caption);
    let svg = std::fs::read_to_string(dir.path().join("fig6-medium.svg")).unwrap();
    let circles = |fill: &str| {
        svg.lines()
            .filter(|l| l.contains("<circle") && l.contains(&format!("fill=\"{fill}\"")))
            .count()
    };
    assert_eq!(circles("#0000FF"), 12, "ground truth markers");
    assert_eq!(circles("#FF0000"), 10, "estimate markers");
    assert!(svg.contains("2 not localized"));

    let png = image::open(dir.path().join("fig6-medium.png"))
        .unwrap()
        .to_rgb8();
    let (rx, ry, rn) = centroid(&png, |[r, g, b]| r > 200 && g < 60 && b < 60);
    let (bx, by, bn) = centroid(&png, |[r, g, b]| b > 200 && r < 60 && g < 60);
    assert!(rn > 50 && bn > 50, "red {rn} blue {bn} pixels");
    assert!(rx > bx + 60.0, "red at x {rx}, blue at x {bx}");
    // Same mean y on the ground (the failed queries take a little off the red centroid).
    assert!((ry - by).abs() < 20.0, "red at y {ry}, blue at y {by}");
    // The blue marks span the ground truth's 6 m like the red ones: widths within 10 %.
    let width = |keep: &dyn Fn([u8; 3]) -> bool| {
        let xs: Vec<u32> = png
            .enumerate_pixels()
            .filter(|p| keep(p.2.0))
            .map(|p| p.0)
            .collect();
        (xs.iter().max().unwrap() - xs.iter().min().unwrap()) as f64
    };
    let rw = width(&|[r, g, b]| r > 200 && g < 60 && b < 60);
    let bw = width(&|[r, g, b]| b > 200 && r < 60 && g < 60);
    assert!((rw - bw).abs() < 0.1 * bw, "red {rw} px wide, blue {bw} px");
}

fn report_with(figs: Vec<figures::Figure>) -> Report {
    let mut report = Report::new("locbench report: <atrium> & co");
    report
        .preamble
        .push("Results: `results.json`; **bold** words.".into());
    let mut t = Table::new(vec!["training set".into(), "vgg16 (medium)".into()]);
    t.push(vec![Cell::new("Real"), Cell::new("4.91 m, 33.30°")]);
    t.push(vec![
        Cell::new("Real-Coincide"),
        Cell::bold("3.37 m, 19.63°"),
    ]);
    t.push(vec![Cell::new("a<b & c"), Cell::new("∞")]);
    t.note = Some("Best in **bold**.".into());
    report.add("Table 2: median errors", "table2", t);
    report.figures = figs;
    report
}

#[test]
fn report_html_is_self_contained_with_every_cell_and_figure() {
    let dir = tempfile::tempdir().unwrap();
    let figs = figures::write_all(dir.path(), &suite_results(), &losses(), &seqs()).unwrap();
    let report = report_with(figs.clone());
    let md = locbench::report::write(dir.path(), &report).unwrap();
    let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(html.contains("<title>locbench report: &lt;atrium&gt; &amp; co</title>"));
    for cell in [
        "training set",
        "vgg16 (medium)",
        "Real",
        "4.91 m, 33.30°",
        "a&lt;b &amp; c",
        "∞",
    ] {
        assert!(html.contains(&format!(">{cell}</")), "{cell}");
    }
    assert!(html.contains("<td class=\"r\"><strong>3.37 m, 19.63°</strong></td>"));
    assert!(html.contains("<code>results.json</code>") && html.contains("<strong>bold</strong>"));
    assert!(html.contains("<code>table2.csv</code>"));
    assert_eq!(html.matches("<svg").count(), figs.len());
    assert_eq!(html.matches("</svg>").count(), figs.len());
    for f in &figs {
        assert!(html.contains(&f.title), "{}", f.title);
    }
    // Nothing to fetch: no URL, no reference to another file.
    for bad in ["http://", "https://", "href=", "url("] {
        assert!(!html.contains(bad), "report.html contains {bad}");
    }
    assert_eq!(
        html.matches("src=").count(),
        html.matches("src=\"data:image/png;base64,").count()
    );
    // report.md links the figures.
    let text = std::fs::read_to_string(md).unwrap();
    for f in &figs {
        assert!(text.contains(&format!("![{}]({}.svg)", f.title, f.file)));
    }
    assert!(text.contains("## Table 2: median errors"));
    let leftovers: Vec<String> = files(dir.path())
        .into_iter()
        .filter(|f| f.contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn the_same_input_gives_the_same_bytes() {
    let write = || {
        let dir = tempfile::tempdir().unwrap();
        let figs = figures::write_all(dir.path(), &suite_results(), &losses(), &seqs()).unwrap();
        locbench::report::write(dir.path(), &report_with(figs)).unwrap();
        dir
    };
    let (a, b) = (write(), write());
    let names = files(a.path());
    assert_eq!(names, files(b.path()));
    assert!(names.iter().any(|n| n.ends_with(".svg")) && names.contains(&"report.html".into()));
    for n in names {
        let read = |d: &Path| std::fs::read(d.join(&n)).unwrap();
        assert!(read(a.path()) == read(b.path()), "{n} differs between runs");
    }
}

#[test]
fn binned_means_average_each_equal_bin_and_skip_empty_ones() {
    use locbench::report::figures::binned_means;
    // Heights 0..3 in 3 bins of 1 m; the last point (x = 3) falls in the last bin; an
    // infinite error is left out; nothing falls in [1, 2).
    let pts = [
        (0.0, 1.0),
        (0.5, 3.0),
        (2.2, 10.0),
        (3.0, 20.0),
        (2.5, f64::INFINITY),
    ];
    let b = binned_means(&pts, 3);
    assert_eq!(b, vec![(0.5, 2.0, 2), (2.5, 15.0, 2)]);
    assert!(binned_means(&[], 3).is_empty());
}
