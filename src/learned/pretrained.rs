//! A backbone started from a torchvision state dict (`pretrained = "PATH"`), as all three
//! papers start theirs from ImageNet or Places weights. burn-store reads the file (a `.pth`
//! saved by `torch.save(model.state_dict())`, or `.safetensors`); a key map per backbone names,
//! for each of our conv + batch-norm layers, the torchvision conv and batch norm it takes.
//!
//! Two of our backbones are seed 001's modifications, with a batch norm after convs that
//! torchvision's have none after: VGG16 and SqueezePoseNet. They take the conv's bias as the
//! norm's shift over unit statistics, which is the torchvision layer exactly in eval mode.
//! vgg16_bn's convs keep a bias before their norm, folded into its running mean. The
//! classifier is left out (the pose head starts fresh), as are the CBAM modules of
//! resnet50-cbam (seed 000 adds them to an ImageNet ResNet50). `tests/pretrained.rs` holds
//! each backbone against torchvision's features.

use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use anyhow::{Context, Result, bail, ensure};
use burn::tensor::TensorData;
use burn_store::{ModuleSnapshot, ModuleStore, PytorchStore, SafetensorsStore, bridge};

use super::backbone::{Backbone, BackboneKind};

/// The per-channel pixel mean and standard deviation that torchvision's weights expect
/// (pixels in [0, 1]).
pub const IMAGENET_MEAN: [f32; 3] = [0.485, 0.456, 0.406];
pub const IMAGENET_STD: [f32; 3] = [0.229, 0.224, 0.225];

/// The epsilon of every batch norm (burn's default and PyTorch's): a norm over unit statistics
/// stores a variance of 1 - epsilon.
const BN_EPSILON: f32 = 1e-5;

/// One of our conv + batch-norm layers and the torchvision layers it takes.
struct Layer {
    ours: String,
    conv: String,
    /// The torchvision batch norm after the conv, if it has one.
    norm: Option<String>,
}

fn layer(ours: impl Into<String>, conv: impl Into<String>, norm: Option<String>) -> Layer {
    Layer {
        ours: ours.into(),
        conv: conv.into(),
        norm,
    }
}

/// Loads `path` into `backbone` (built at width 1.0 for `kind`) and returns it with the number
/// of tensors loaded.
pub fn load_pretrained(
    backbone: Backbone,
    kind: BackboneKind,
    path: &Path,
) -> Result<(Backbone, usize)> {
    let file = path.display();
    let theirs = read_state_dict(path)?;
    let mut backbone = backbone;
    let ours: BTreeMap<String, Vec<usize>> = backbone
        .collect(None, None, true)
        .into_iter()
        .map(|t| (t.name, t.shape.to_vec()))
        .collect();
    let layers = key_map(kind, &ours, &theirs);
    let used = RefCell::new(BTreeSet::new());
    let take = |key: &str, for_ours: &str| -> Result<&(Vec<usize>, Vec<f32>)> {
        used.borrow_mut().insert(key.to_string());
        theirs.get(key).with_context(|| {
            format!(
                "{file}: no tensor `{key}` (the {} backbone takes it as its `{for_ours}`)",
                kind.name()
            )
        })
    };
    let mut loaded: Vec<(String, Vec<usize>, Vec<f32>)> = Vec::new();
    for l in &layers {
        let weight = format!("{}.conv.weight", l.ours);
        let (shape, w) = take(&format!("{}.weight", l.conv), &weight)?.clone();
        loaded.push((weight, shape, w));
        let conv_bias = theirs
            .get(&format!("{}.bias", l.conv))
            .map(|(_, b)| b.clone());
        if conv_bias.is_some() {
            used.borrow_mut().insert(format!("{}.bias", l.conv));
        }
        let our_bias = format!("{}.conv.bias", l.ours);
        let our_norm = format!("{}.bn", l.ours);
        let has_norm = ours.contains_key(&format!("{our_norm}.gamma"));
        match (&l.norm, has_norm) {
            (None, false) => {
                let (shape, b) = take(&format!("{}.bias", l.conv), &our_bias)?.clone();
                loaded.push((our_bias, shape, b));
            }
            (Some(norm), true) => {
                let gamma = take(&format!("{norm}.weight"), &format!("{our_norm}.gamma"))?.clone();
                let beta = take(&format!("{norm}.bias"), &format!("{our_norm}.beta"))?.clone();
                let mean = take(
                    &format!("{norm}.running_mean"),
                    &format!("{our_norm}.running_mean"),
                )?
                .clone();
                let var = take(
                    &format!("{norm}.running_var"),
                    &format!("{our_norm}.running_var"),
                )?
                .clone();
                used.borrow_mut()
                    .insert(format!("{norm}.num_batches_tracked"));
                // A bias before the norm only moves the mean it subtracts.
                let mean = match &conv_bias {
                    Some(b) if b.len() == mean.1.len() => {
                        (mean.0, mean.1.iter().zip(b).map(|(m, b)| m - b).collect())
                    }
                    _ => mean,
                };
                for (name, (shape, v)) in [
                    ("gamma", gamma),
                    ("beta", beta),
                    ("running_mean", mean),
                    ("running_var", var),
                ] {
                    loaded.push((format!("{our_norm}.{name}"), shape, v));
                }
            }
            (None, true) => {
                // Seed 001's added norm: the conv's bias as its shift, unit statistics.
                let n = ours[&format!("{our_norm}.gamma")][0];
                let b = conv_bias.unwrap_or_else(|| vec![0.0; n]);
                let c = b.len();
                loaded.push((format!("{our_norm}.gamma"), vec![c], vec![1.0; c]));
                loaded.push((format!("{our_norm}.beta"), vec![c], b));
                loaded.push((format!("{our_norm}.running_mean"), vec![c], vec![0.0; c]));
                loaded.push((
                    format!("{our_norm}.running_var"),
                    vec![c],
                    vec![1.0 - BN_EPSILON; c],
                ));
            }
            (Some(norm), false) => bail!(
                "{file}: `{norm}` is a batch norm after `{}`, which the {} backbone has none after: weights of another network?",
                l.conv,
                kind.name()
            ),
        }
    }
    let fresh = |name: &str| name.contains(".cbam.");
    for (name, shape, _) in &loaded {
        let Some(want) = ours.get(name) else {
            bail!(
                "the {} backbone has no tensor `{name}` (a key map out of date)",
                kind.name()
            );
        };
        ensure!(
            want == shape,
            "{file}: `{}` has shape {shape:?}, the {} backbone's `{name}` needs {want:?} (pretrained weights fit width 1.0 only; or weights of another network?)",
            source_of(&layers, name),
            kind.name()
        );
    }
    let used = used.into_inner();
    let unexpected: Vec<&String> = theirs
        .keys()
        .filter(|k| !used.contains(*k) && !is_classifier(kind, k))
        .collect();
    if let Some(first) = unexpected.first() {
        bail!(
            "{file}: unexpected tensor `{first}` ({} in all) that the {} backbone has no place for: weights of another network?",
            unexpected.len(),
            kind.name()
        );
    }
    let missing: Vec<&String> = ours
        .keys()
        .filter(|k| !fresh(k) && !loaded.iter().any(|(n, _, _)| n == *k))
        .collect();
    if let Some(first) = missing.first() {
        bail!(
            "{file}: nothing loads the {} backbone's `{first}` (a key map out of date)",
            kind.name()
        );
    }
    let count = loaded.len();
    let tensors = loaded
        .into_iter()
        .map(|(name, shape, values)| bridge::from_data(TensorData::new(values, shape), name, None))
        .collect();
    let result = backbone.apply(tensors, None, None, true);
    ensure!(result.errors.is_empty(), "{file}: {:?}", result.errors);
    Ok((backbone, count))
}

/// The torchvision tensor that loads our `name` (for messages).
fn source_of(layers: &[Layer], name: &str) -> String {
    layers
        .iter()
        .find(|l| name.starts_with(&format!("{}.", l.ours)))
        .map(|l| {
            if name.ends_with(".conv.weight") {
                format!("{}.weight", l.conv)
            } else {
                l.norm.clone().unwrap_or_else(|| l.conv.clone())
            }
        })
        .unwrap_or_else(|| name.to_string())
}

/// The classifier that torchvision's state dicts carry and the pose head replaces.
fn is_classifier(kind: BackboneKind, key: &str) -> bool {
    match kind {
        BackboneKind::Resnet18
        | BackboneKind::Resnet34
        | BackboneKind::Resnet50
        | BackboneKind::Resnet50Cbam => key.starts_with("fc."),
        _ => key.starts_with("classifier."),
    }
}

/// Every tensor of a state dict as (shape, f32 values), by its name in the file (burn-store's
/// renumbering of sequential indices is off: the key maps name torchvision's own).
fn read_state_dict(path: &Path) -> Result<BTreeMap<String, (Vec<usize>, Vec<f32>)>> {
    let file = path.display();
    ensure!(path.is_file(), "pretrained weights {file}: no such file");
    let is_safetensors = path.extension().is_some_and(|e| e == "safetensors");
    let tensors = if is_safetensors {
        SafetensorsStore::from_file(path)
            .map_indices_contiguous(false)
            .get_all_tensors()
            .map(|t| t.clone())
            .map_err(|e| anyhow::anyhow!("{file} is not a safetensors state dict: {e}"))?
    } else {
        PytorchStore::from_file(path)
            .map_indices_contiguous(false)
            .get_all_tensors()
            .map(|t| t.clone())
            .map_err(|e| {
                anyhow::anyhow!(
                    "{file} is not a PyTorch state dict (torch.save(model.state_dict())): {e}"
                )
            })?
    };
    ensure!(
        !tensors.is_empty(),
        "{file} holds no tensors: not a state dict"
    );
    tensors
        .into_iter()
        .map(|(name, t)| {
            let shape = t.shape.to_vec();
            let data =
                bridge::into_data(t).map_err(|e| anyhow::anyhow!("{file}: `{name}`: {e}"))?;
            let values = data
                .convert::<f32>()
                .try_into_vec::<f32>()
                .map_err(|e| anyhow::anyhow!("{file}: `{name}`: {e:?}"))?;
            Ok((name, (shape, values)))
        })
        .collect()
}

/// Our layers and torchvision's, per backbone. `ours` (our tensor names) says which optional
/// layers a block has; `theirs` tells vgg16 from vgg16_bn.
fn key_map(
    kind: BackboneKind,
    ours: &BTreeMap<String, Vec<usize>>,
    theirs: &BTreeMap<String, (Vec<usize>, Vec<f32>)>,
) -> Vec<Layer> {
    let has = |prefix: &str| ours.contains_key(&format!("{prefix}.conv.weight"));
    let both = |conv: String, norm: String| (conv, Some(norm));
    let mut layers = Vec::new();
    match kind {
        BackboneKind::Vgg16 => {
            // Configuration D as torchvision lays it out: conv (+ norm) + ReLU per conv, one
            // max pool per block.
            let bn = theirs.contains_key("features.1.running_mean");
            let mut i = 0;
            let mut conv = 0;
            for n in [2, 2, 3, 3, 3] {
                for _ in 0..n {
                    let norm = bn.then(|| format!("features.{}", i + 1));
                    layers.push(layer(
                        format!("convs.{conv}"),
                        format!("features.{i}"),
                        norm,
                    ));
                    i += if bn { 3 } else { 2 };
                    conv += 1;
                }
                i += 1;
            }
        }
        BackboneKind::Squeezenet | BackboneKind::Squeezeposenet => {
            layers.push(layer("conv1", "features.0", None));
            for (f, i) in [3, 4, 6, 7, 9, 10, 11, 12].into_iter().enumerate() {
                for (ours, theirs) in [
                    ("squeeze", "squeeze"),
                    ("expand1", "expand1x1"),
                    ("expand3", "expand3x3"),
                ] {
                    layers.push(layer(
                        format!("fires.{f}.{ours}"),
                        format!("features.{i}.{theirs}"),
                        None,
                    ));
                }
            }
        }
        BackboneKind::Resnet18
        | BackboneKind::Resnet34
        | BackboneKind::Resnet50
        | BackboneKind::Resnet50Cbam => {
            layers.push(layer("stem", "conv1", Some("bn1".into())));
            let depths = if kind == BackboneKind::Resnet18 {
                [2, 2, 2, 2]
            } else {
                [3, 4, 6, 3]
            };
            let mut g = 0;
            for (s, n) in depths.into_iter().enumerate() {
                for i in 0..n {
                    let theirs = format!("layer{}.{i}", s + 1);
                    for c in 1..=3 {
                        let ours = format!("blocks.{g}.c{c}");
                        if has(&ours) {
                            layers.push(layer(
                                ours,
                                format!("{theirs}.conv{c}"),
                                Some(format!("{theirs}.bn{c}")),
                            ));
                        }
                    }
                    let down = format!("blocks.{g}.down");
                    if has(&down) {
                        layers.push(layer(
                            down,
                            format!("{theirs}.downsample.0"),
                            Some(format!("{theirs}.downsample.1")),
                        ));
                    }
                    g += 1;
                }
            }
        }
        BackboneKind::Mobilenetv2 => {
            layers.push(layer("stem.0", "features.0.0", Some("features.0.1".into())));
            let mut b = 0;
            while has(&format!("blocks.{b}.dw")) {
                let theirs = format!("features.{}.conv", b + 1);
                let mut parts =
                    vec![("dw", both(format!("{theirs}.0.0"), format!("{theirs}.0.1")))];
                let mut project = (format!("{theirs}.1"), Some(format!("{theirs}.2")));
                if has(&format!("blocks.{b}.expand")) {
                    parts = vec![
                        (
                            "expand",
                            both(format!("{theirs}.0.0"), format!("{theirs}.0.1")),
                        ),
                        ("dw", both(format!("{theirs}.1.0"), format!("{theirs}.1.1"))),
                    ];
                    project = (format!("{theirs}.2"), Some(format!("{theirs}.3")));
                }
                parts.push(("project", project));
                for (ours, (conv, norm)) in parts {
                    layers.push(layer(format!("blocks.{b}.{ours}"), conv, norm));
                }
                b += 1;
            }
            let last = b + 1;
            layers.push(layer(
                "last",
                format!("features.{last}.0"),
                Some(format!("features.{last}.1")),
            ));
        }
        BackboneKind::Mnasnet => {
            for (s, (conv, norm)) in [(0, 1), (3, 4), (6, 7)].into_iter().enumerate() {
                layers.push(layer(
                    format!("stem.{s}"),
                    format!("layers.{conv}"),
                    Some(format!("layers.{norm}")),
                ));
            }
            let mut g = 0;
            for (stack, n) in [3, 3, 3, 2, 4, 1].into_iter().enumerate() {
                for i in 0..n {
                    let theirs = format!("layers.{}.{i}.layers", 8 + stack);
                    for (ours, conv, norm) in [("expand", 0, 1), ("dw", 3, 4), ("project", 6, 7)] {
                        layers.push(layer(
                            format!("blocks.{g}.{ours}"),
                            format!("{theirs}.{conv}"),
                            Some(format!("{theirs}.{norm}")),
                        ));
                    }
                    g += 1;
                }
            }
            layers.push(layer("last", "layers.14", Some("layers.15".into())));
        }
    }
    layers
}
