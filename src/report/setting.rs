//! The report's "Setting and deviations" section, generated from the suite so that it cannot
//! go stale: how each method was configured and trained, and where the suite departs from
//! the papers it reproduces.

use serde::{Deserialize, Serialize};

use crate::classical::pipeline::ClassicalConfig;
use crate::learned::{BackboneKind, LearnedConfig, LossKind};
use crate::report::table::{Cell, Table};

/// `[[deviations]]` in a suite: one point where the suite departs from a paper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Deviation {
    /// The paper, as the report names it ("seed 001", "Mueller et al. 2018").
    pub paper: String,
    /// What the paper does.
    pub paper_does: String,
    /// What this suite does instead, and why.
    pub here: String,
}

fn name_of<T: Serialize>(v: &T) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|v| v.as_str().map(String::from))
        .unwrap_or_default()
}

fn list(items: impl IntoIterator<Item = String>) -> String {
    items.into_iter().collect::<Vec<_>>().join(", ")
}

/// One row per learned regressor: what it is and how it was trained.
pub fn learned_table(learned: &[LearnedConfig], training_sets: &[String]) -> Table {
    let header = [
        "method",
        "backbone",
        "width",
        "input",
        "epochs",
        "initialization",
        "loss",
        "optimizer",
        "augmentation",
        "training sets",
        "repeats",
    ];
    let mut t = Table::new(header.iter().map(|h| h.to_string()).collect());
    t.left = vec![1, 5, 6, 7, 8, 9];
    for l in learned {
        let epochs = match (&l.init_from_set, l.fine_tune_epochs) {
            (Some(set), Some(f)) => format!("{} ({f} from {set})", l.epochs),
            _ => l.epochs.to_string(),
        };
        let start = match &l.pretrained {
            Some(path) => format!(
                "torchvision {} weights ({}), head fresh, pixels normalized with ImageNet's mean and std",
                l.backbone.torchvision_name(),
                std::path::Path::new(path)
                    .file_name()
                    .map(|f| f.to_string_lossy().into_owned())
                    .unwrap_or_default()
            ),
            None => "from scratch".to_string(),
        };
        let init = match (&l.init_from_set, &l.pretrained) {
            (Some(set), _) => format!("{start} on {set}; the other sets from its {set} weights"),
            (None, Some(_)) => start,
            (None, None) => "from scratch (random weights)".to_string(),
        };
        let loss = match l.loss {
            LossKind::Static => format!("static, beta {}", l.beta),
            LossKind::Learned => format!(
                "learned weighting (s_p {}, s_o {} at start)",
                l.s_p_init, l.s_o_init
            ),
            LossKind::Cosine | LossKind::Angular => {
                format!("{}, lambda {}", name_of(&l.loss), l.lambda)
            }
        };
        let steps = match l.lr_decay_epochs.is_empty() {
            true => String::new(),
            false => format!(
                ", x{} from epoch {}",
                l.lr_decay_factor,
                list(l.lr_decay_epochs.iter().map(|e| (e + 1).to_string()))
            ),
        };
        let optimizer = format!("Adam, lr {}{steps}, batch {}", l.lr, l.batch_size);
        let a = &l.augment;
        let augmentation = match a.is_off() {
            true => "none".to_string(),
            false => {
                let mut parts = Vec::new();
                if a.shift > 0.0 {
                    parts.push(format!("shift {}", a.shift));
                }
                if a.rotation_deg > 0.0 {
                    parts.push(format!("rotation {}°", a.rotation_deg));
                }
                if a.jitter > 0.0 {
                    parts.push(format!("colour jitter {}", a.jitter));
                }
                if a.shadow > 0.0 {
                    parts.push(format!("cast shadows {}", a.shadow));
                }
                if a.randomize {
                    parts.push("domain randomization".into());
                }
                list(parts)
            }
        };
        let sets = match l.training_sets.is_empty() {
            true => list(training_sets.iter().cloned()),
            false => list(l.training_sets.iter().cloned()),
        };
        t.push(vec![
            Cell::new(l.name.clone()),
            Cell::new(l.backbone.name()),
            Cell::new(format!("{}", l.width)),
            Cell::new(format!("{} x {}", l.input[0], l.input[1])),
            Cell::new(epochs),
            Cell::new(init),
            Cell::new(loss),
            Cell::new(optimizer),
            Cell::new(augmentation),
            Cell::new(sets),
            Cell::new(l.repeats.to_string()),
        ]);
    }
    let pretrained = learned.iter().filter(|l| l.pretrained.is_some()).count();
    let start = match pretrained {
        0 => "from random weights (no ImageNet or Places pretraining)",
        n if n == learned.len() => {
            "from torchvision's pretrained backbones (the initialization column says which)"
        }
        _ => {
            "from random weights or torchvision's pretrained backbones, as the initialization column says"
        }
    };
    t.note = Some(format!(
        "Every network is trained on the CPU {start}; the last epoch's weights are kept{}.",
        match learned.iter().any(|l| l.validation_fraction > 0.0) {
            true => " (with a validation split, the epoch of lowest validation loss)",
            false => "",
        }
    ));
    t
}

/// The classical pipeline's settings, one row.
pub fn classical_table(c: &ClassicalConfig) -> Table {
    let header = [
        "features",
        "words",
        "retrieval",
        "matching",
        "geometry",
        "pose methods",
        "training sets",
    ];
    let mut t = Table::new(header.iter().map(|h| h.to_string()).collect());
    t.left = vec![3, 4, 5, 6];
    t.push(vec![
        Cell::new(list(c.features.iter().map(|f| f.name().to_string()))),
        Cell::new(format!("{} (k-means)", c.words)),
        Cell::new(format!("top {}", c.top_k)),
        Cell::new(format!("ratio test {}", c.ratio)),
        Cell::new(format!("{} RANSAC", name_of(&c.geometry))),
        Cell::new(list(c.methods.iter().map(|m| m.name().to_string()))),
        Cell::new(match c.training_sets.is_empty() {
            true => "all".to_string(),
            false => list(c.training_sets.iter().cloned()),
        }),
    ]);
    t.note = Some(
        "pnp triangulates its map from the training images and their poses; pnp-depth reads it from the data's depth images (exact for rendered data: an oracle).".into(),
    );
    t
}

/// The suite's `[[deviations]]`, one row each, then where each backbone started from
/// torchvision's weights computes otherwise than torchvision's network; `None` when there is
/// neither.
pub fn deviations_table(deviations: &[Deviation], learned: &[LearnedConfig]) -> Option<Table> {
    let mut kinds: Vec<BackboneKind> = Vec::new();
    for l in learned.iter().filter(|l| l.pretrained.is_some()) {
        if !kinds.contains(&l.backbone) {
            kinds.push(l.backbone);
        }
    }
    let generated = kinds.iter().flat_map(|&k| {
        k.torchvision_deviations()
            .into_iter()
            .map(move |(theirs, ours)| Deviation {
                paper: format!("torchvision {}", k.torchvision_name()),
                paper_does: theirs.to_string(),
                here: format!("{}: {ours}", k.name()),
            })
    });
    let deviations: Vec<Deviation> = deviations.iter().cloned().chain(generated).collect();
    if deviations.is_empty() {
        return None;
    }
    let mut t = Table::new(vec![
        "paper".into(),
        "the paper".into(),
        "this suite".into(),
    ]);
    t.left = vec![1, 2];
    for d in &deviations {
        t.push(vec![
            Cell::new(d.paper.clone()),
            Cell::new(d.paper_does.clone()),
            Cell::new(d.here.clone()),
        ]);
    }
    Some(t)
}
