//! Pretrained starts: each backbone, given torchvision's weights, computes torchvision's
//! features. The fixtures (`scripts/torchvision_reference.py`) hold seeded random torchvision
//! weights, fixed inputs and torchvision's outputs; the small ones are in tests/data/torchvision,
//! and `LOCBENCH_TORCHVISION_FIXTURES=DIR` adds a folder written with `--all` (every backbone).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use burn::tensor::{Device, Tensor, TensorData};
use burn_store::{ModuleStore, SafetensorsStore, bridge};
use locbench::learned::backbone::{Backbone, BackboneKind};
use locbench::learned::pretrained::load_pretrained;

const RELATIVE_TOLERANCE: f32 = 1e-4;

fn fixture_dirs() -> Vec<PathBuf> {
    let mut dirs = vec![Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/torchvision")];
    if let Some(extra) = std::env::var_os("LOCBENCH_TORCHVISION_FIXTURES") {
        dirs.push(PathBuf::from(extra));
    }
    dirs
}

/// The weights file of torchvision network `net`, in the first folder that has it.
fn weights(net: &str) -> Option<PathBuf> {
    fixture_dirs().into_iter().find_map(|d| {
        ["pth", "safetensors"]
            .iter()
            .map(|ext| d.join(format!("{net}.{ext}")))
            .find(|p| p.is_file())
    })
}

fn reference(net: &str) -> BTreeMap<String, (Vec<usize>, Vec<f32>)> {
    let dir = fixture_dirs()
        .into_iter()
        .find(|d| d.join(format!("{net}.reference.safetensors")).is_file())
        .unwrap();
    let mut store = SafetensorsStore::from_file(dir.join(format!("{net}.reference.safetensors")));
    store
        .get_all_tensors()
        .unwrap()
        .iter()
        .map(|(name, t)| {
            let data = bridge::to_data(t).unwrap();
            (
                name.clone(),
                (
                    data.shape().to_vec(),
                    data.convert::<f32>().try_to_vec::<f32>().unwrap(),
                ),
            )
        })
        .collect()
}

fn tensor4(values: &(Vec<usize>, Vec<f32>), device: &Device) -> Tensor<4> {
    Tensor::from_data(TensorData::new(values.1.clone(), values.0.clone()), device)
}

fn values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().convert::<f32>().try_to_vec::<f32>().unwrap()
}

/// max |ours - theirs| / max |theirs|.
fn relative_difference(ours: &[f32], theirs: &[f32]) -> f32 {
    assert_eq!(ours.len(), theirs.len(), "feature lengths differ");
    let scale = theirs.iter().fold(0f32, |m, v| m.max(v.abs()));
    let worst = ours
        .iter()
        .zip(theirs)
        .fold(0f32, |m, (a, b)| m.max((a - b).abs()));
    worst / scale.max(f32::MIN_POSITIVE)
}

/// Our backbone `kind` loaded from torchvision's `net`, run in eval mode on the fixture's
/// input, against the fixture's `key` features; prints and returns the relative difference.
fn compare(kind: BackboneKind, net: &str, key: &str) -> Option<f32> {
    let Some(file) = weights(net) else {
        println!("{}: no {net} fixture here, skipped", kind.name());
        return None;
    };
    let device = Device::flex();
    let (backbone, loaded) =
        load_pretrained(Backbone::new(kind, 1.0, &device), kind, &file).unwrap();
    let reference = reference(net);
    let ours = values(backbone.forward(tensor4(&reference["input"], &device)));
    let d = relative_difference(&ours, &reference[key].1);
    println!(
        "{} from {net} ({loaded} tensors): largest relative difference {d:.2e}",
        kind.name()
    );
    assert!(
        d < RELATIVE_TOLERANCE,
        "{}: relative difference {d}",
        kind.name()
    );
    Some(d)
}

#[test]
fn each_backbone_with_torchvisions_weights_computes_torchvisions_features() {
    use BackboneKind::*;
    let cases = [
        (Squeezenet, "squeezenet1_1", "features"),
        // Seed 001's SqueezePoseNet and VGG16: batch norm and leaky ReLU after every conv.
        (Squeezeposenet, "squeezenet1_1", "features_leaky"),
        (Mobilenetv2, "mobilenet_v2", "features"),
        (Mnasnet, "mnasnet1_0", "features"),
        (Resnet18, "resnet18", "features"),
        (Resnet34, "resnet34", "features"),
        (Resnet50, "resnet50", "features"),
        (Vgg16, "vgg16", "features_leaky"),
        (Vgg16, "vgg16_bn", "features_leaky"),
    ];
    let compared = cases
        .iter()
        .filter_map(|&(kind, net, key)| compare(kind, net, key))
        .count();
    // The repository's own fixtures always run.
    assert!(compared >= 4, "only {compared} backbones compared");
}

#[test]
fn a_training_mode_step_normalizes_with_the_batch_as_torchvision_does() {
    let kind = BackboneKind::Mobilenetv2;
    let file = weights("mobilenet_v2").unwrap();
    let device = Device::flex().autodiff();
    let (backbone, _) = load_pretrained(Backbone::new(kind, 1.0, &device), kind, &file).unwrap();
    let reference = reference("mobilenet_v2");
    let ours = values(backbone.forward(tensor4(&reference["input"], &device)));
    let d = relative_difference(&ours, &reference["train_features"].1);
    println!("mobilenetv2, training mode: largest relative difference {d:.2e}");
    assert!(d < RELATIVE_TOLERANCE, "training-mode features: {d}");
    let Backbone::Mobile(net) = &backbone else {
        unreachable!()
    };
    let bn = net.stem[0].bn.as_ref().unwrap();
    for (name, state) in [("mean", &bn.running_mean), ("var", &bn.running_var)] {
        let ours = values(state.value_sync());
        let d = relative_difference(&ours, &reference[&format!("train_running_{name}")].1);
        println!("mobilenetv2, running {name} after the step: largest relative difference {d:.2e}");
        assert!(d < RELATIVE_TOLERANCE, "running {name}: {d}");
    }
}

#[test]
fn resnet50_cbam_takes_resnet50s_weights_and_starts_its_attention_fresh() {
    let Some(file) = weights("resnet50") else {
        println!("no resnet50 fixture here, skipped");
        return;
    };
    let device = Device::flex();
    let (_, plain) = load_pretrained(
        Backbone::new(BackboneKind::Resnet50, 1.0, &device),
        BackboneKind::Resnet50,
        &file,
    )
    .unwrap();
    let (_, cbam) = load_pretrained(
        Backbone::new(BackboneKind::Resnet50Cbam, 1.0, &device),
        BackboneKind::Resnet50Cbam,
        &file,
    )
    .unwrap();
    assert_eq!(plain, cbam);
}

fn load_error(kind: BackboneKind, width: f64, file: &Path) -> String {
    let device = Device::flex();
    match load_pretrained(Backbone::new(kind, width, &device), kind, file) {
        Ok(_) => panic!("{} loaded {}", kind.name(), file.display()),
        Err(e) => format!("{e:#}"),
    }
}

#[test]
fn wrong_weights_are_refused_naming_the_file_and_the_tensor() {
    let squeezenet = weights("squeezenet1_1").unwrap();
    let mobilenet = weights("mobilenet_v2").unwrap();
    let dir = tempfile::tempdir().unwrap();

    // Another width: the first conv's shape does not fit.
    let e = load_error(BackboneKind::Squeezenet, 0.5, &squeezenet);
    assert!(
        e.contains(&squeezenet.display().to_string())
            && e.contains("`features.0.weight` has shape [64, 3, 3, 3]")
            && e.contains("`conv1.conv.weight` needs [32, 3, 3, 3]")
            && e.contains("width 1.0"),
        "{e}"
    );
    // Weights of another network: MobileNetV2's names are not SqueezeNet's.
    let e = load_error(BackboneKind::Squeezenet, 1.0, &mobilenet);
    assert!(
        e.contains(&mobilenet.display().to_string()) && e.contains("no tensor `features.0.weight`"),
        "{e}"
    );

    // A missing tensor and an unexpected one: the fixture rewritten without one, and with one
    // more.
    let mut store = SafetensorsStore::from_file(&squeezenet);
    let all = store.get_all_tensors().unwrap().clone();
    let write = |name: &str, tensors: Vec<burn_store::burn_pack::Tensor>| {
        let path = dir.path().join(name);
        write_safetensors(&path, &tensors);
        path
    };
    let without = write(
        "without.safetensors",
        all.values()
            .filter(|t| t.name != "features.3.expand3x3.bias")
            .cloned()
            .collect(),
    );
    let e = load_error(BackboneKind::Squeezenet, 1.0, &without);
    assert!(
        e.contains("without.safetensors")
            && e.contains("no tensor `features.3.expand3x3.bias`")
            && e.contains("`fires.0.expand3.conv.bias`"),
        "{e}"
    );
    let mut extra: Vec<_> = all.values().cloned().collect();
    let mut stray = all["features.0.bias"].clone();
    stray.name = "features.2.weight".into();
    extra.push(stray);
    let with = write("with.safetensors", extra);
    let e = load_error(BackboneKind::Squeezenet, 1.0, &with);
    assert!(
        e.contains("with.safetensors") && e.contains("unexpected tensor `features.2.weight`"),
        "{e}"
    );

    // Files that are no state dict.
    let text = dir.path().join("notes.pth");
    std::fs::write(&text, "not a pickle").unwrap();
    let e = load_error(BackboneKind::Squeezenet, 1.0, &text);
    assert!(e.contains("notes.pth is not a PyTorch state dict"), "{e}");
    let renamed = dir.path().join("mobilenet.safetensors");
    std::fs::copy(&mobilenet, &renamed).unwrap();
    let e = load_error(BackboneKind::Mobilenetv2, 1.0, &renamed);
    assert!(
        e.contains("mobilenet.safetensors is not a safetensors state dict"),
        "{e}"
    );
    let e = load_error(
        BackboneKind::Squeezenet,
        1.0,
        &dir.path().join("absent.pth"),
    );
    assert!(e.contains("absent.pth: no such file"), "{e}");
}

/// A safetensors file as its format is documented: the header's length (u64, little-endian),
/// a JSON header of names, dtypes, shapes and byte ranges, then the bytes.
fn write_safetensors(path: &Path, tensors: &[burn_store::burn_pack::Tensor]) {
    let mut header = serde_json::Map::new();
    let mut data = Vec::new();
    for t in tensors {
        let bytes = t.to_bytes().unwrap();
        let dtype = match t.dtype {
            burn::tensor::DType::F16 => "F16",
            burn::tensor::DType::F32 => "F32",
            other => panic!("no safetensors name for {other:?} here"),
        };
        let start = data.len();
        data.extend_from_slice(&bytes);
        header.insert(
            t.name.clone(),
            serde_json::json!({"dtype": dtype, "shape": t.shape.to_vec(), "data_offsets": [start, data.len()]}),
        );
    }
    let header = serde_json::to_vec(&header).unwrap();
    let mut file = (header.len() as u64).to_le_bytes().to_vec();
    file.extend_from_slice(&header);
    file.extend_from_slice(&data);
    std::fs::write(path, file).unwrap();
}
