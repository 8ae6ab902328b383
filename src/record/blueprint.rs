//! The recording's layout: one tab per sequence with the best of each family (and the best
//! oracle) in 3D beside the query image and their errors over mean-pose, a tab with every
//! method, and one of losses.

use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    Blueprint, ContainerLike, Horizontal, SelectionPanel, Spatial2DView, Spatial3DView, Tabs,
    TimePanel, TimeSeriesView, Vertical,
};

use super::{
    FRAME, RunRecording, camera_path, error_lines_path, errors_path, gt_path, method_path,
    position_error_path, rotation_error_path,
};
use crate::eval::{Family, MethodResult};

/// The classical and the learned method with the lowest median position error (over all
/// queries) on `sequence`, oracles left out, then the best oracle (a method that reads what
/// users lack), in that order; a family without a method on it is left out. With dozens of
/// methods (the atrium has 60 per sequence), every path together buries the ground truth:
/// these are what a reviewer compares first.
pub fn best_of_each_family<'m>(
    methods: impl Iterator<Item = &'m MethodResult> + Clone,
    sequence: &str,
) -> Vec<&'m MethodResult> {
    [
        (Family::Classical, false),
        (Family::Learned, false),
        (Family::Classical, true),
    ]
    .into_iter()
    .filter_map(|(family, oracle)| {
        methods
            .clone()
            .filter(|m| m.sequence == sequence && m.family == family && m.oracle == oracle)
            .min_by(|a, b| a.all.median_position_m.total_cmp(&b.all.median_position_m))
    })
    .collect()
}

/// What a sequence tab's error plots hold: what its 3D view shows ([`best_of_each_family`]),
/// over mean-pose (grey) on the training set of the best learned method (or of the first
/// shown) as the floor. At most four series, where a plot of every method holds dozens.
pub fn first_look<'m>(
    methods: impl Iterator<Item = &'m MethodResult> + Clone,
    sequence: &str,
) -> Vec<&'m MethodResult> {
    let best = best_of_each_family(methods.clone(), sequence);
    let floor_set = best
        .iter()
        .find(|m| m.family == Family::Learned)
        .or(best.first())
        .map(|m| m.training_set.clone());
    let floor = methods.clone().find(|m| {
        m.sequence == sequence
            && m.method == crate::eval::reference::MEAN_POSE
            && floor_set.as_ref().is_none_or(|t| m.training_set == *t)
    });
    best.into_iter().chain(floor).collect()
}

/// One tab per sequence: a 3D view of the ground truth, the training path and the best
/// method of each family (and the best oracle) beside the query image above their position
/// and rotation errors, with mean-pose's as the floor. Then a tab with every method's path, and one of losses (shown when the time
/// panel is on `epoch`).
pub(super) fn blueprint(rec: &RunRecording) -> Blueprint {
    let recorded = || {
        rec.methods
            .iter()
            .map(|(m, _)| m)
            .filter(|m| rec.sequences.contains(&m.sequence))
    };
    let path_of = |m: &MethodResult| method_path(&m.method, &m.training_set, &m.sequence);
    let mut tabs: Vec<ContainerLike> = rec
        .sequences
        .iter()
        .map(|s| {
            let errors = errors_path(s);
            let best = best_of_each_family(recorded(), s);
            let mut contents = vec![
                format!("+ /{}/**", gt_path(s)),
                "+ /world/train/**".to_string(),
            ];
            for m in &best {
                let p = path_of(m);
                contents.push(format!("+ /{p}/**"));
                contents.push(format!("- /{}", error_lines_path(&p)));
            }
            let named = |m: &&MethodResult| format!("{} ({})", m.method, m.training_set);
            let mut title = format!("paths {s}: ground truth");
            let best_of: Vec<String> = best.iter().filter(|m| !m.oracle).map(named).collect();
            if !best_of.is_empty() {
                title += &format!(", best {}", best_of.join(", "));
            }
            if let Some(oracle) = best.iter().find(|m| m.oracle) {
                title += &format!("; oracle {}", named(oracle));
            }
            let plotted = first_look(recorded(), s);
            let plot = |name: String, path: fn(&str, &str, &str) -> String, axis: &str| {
                TimeSeriesView::new(name)
                    .with_origin(format!("{errors}/{axis}").as_str())
                    .with_contents(
                        plotted
                            .iter()
                            .map(|m| format!("+ /{}/**", path(&m.method, &m.training_set, s)))
                            .collect::<Vec<_>>(),
                    )
            };
            Horizontal::new([
                Spatial3DView::new(title)
                    .with_origin("world")
                    .with_contents(contents)
                    .into(),
                Vertical::new([
                    Spatial2DView::new(format!("query {s}"))
                        .with_origin(camera_path(&gt_path(s)).as_str())
                        .into(),
                    plot(
                        format!("position error {s} (m)"),
                        position_error_path,
                        "position_m",
                    )
                    .into(),
                    plot(
                        format!("rotation error {s} (deg)"),
                        rotation_error_path,
                        "rotation_deg",
                    )
                    .into(),
                ])
                .into(),
            ])
            .with_column_shares([1.2, 1.0])
            .with_name(s.as_str())
            .into()
        })
        .collect();
    // Every path; the error lines (still in the file, one click away in the blueprint
    // panel) are left out of the first look.
    let mut all = vec!["+ $origin/**".to_string()];
    all.extend(recorded().map(|m| format!("- /{}", error_lines_path(&path_of(m)))));
    // ... and every method's errors, one plot per sequence.
    let plots: Vec<ContainerLike> = rec
        .sequences
        .iter()
        .map(|s| {
            TimeSeriesView::new(format!("position error {s} (m), every method"))
                .with_origin(format!("{}/position_m", errors_path(s)).as_str())
                .into()
        })
        .collect();
    tabs.push(
        Horizontal::new([
            Spatial3DView::new("all methods")
                .with_origin("world")
                .with_contents(all)
                .into(),
            Vertical::new(plots).into(),
        ])
        .with_column_shares([1.2, 1.0])
        .with_name("all methods")
        .into(),
    );
    if !rec.losses.is_empty() {
        tabs.push(
            TimeSeriesView::new("loss (epoch timeline)")
                .with_origin("loss")
                .into(),
        );
    }
    Blueprint::new(Tabs::new(tabs))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
        .with_time_panel(TimePanel::new().with_timeline(FRAME))
}
