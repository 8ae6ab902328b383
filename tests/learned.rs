//! Learned regressors: shapes, CBAM by hand, the learned loss's gradient, a small fit,
//! checkpoints, input-dependent features at initialization.
//!
//! The trainings run on flex, or on the backend LOCBENCH_TEST_BACKEND names (for example
//! `LOCBENCH_TEST_BACKEND=tch cargo test --release --features tch --test learned`).

use std::path::{Path, PathBuf};

use burn::module::Param;
use burn::tensor::{Device, Tensor, TensorData};
use locbench::geometry::Pose;
use locbench::learned::backbone::{Backbone, BackboneKind, Cbam};
use locbench::learned::layers::count_flops;
use locbench::learned::model::learned_loss;
use locbench::learned::{
    HeadKind, LearnedConfig, LossKind, Regressor, Target, TrainOptions, TrainedModel, train,
};
use nalgebra::{UnitQuaternion, Vector3};

fn to_vec<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_to_vec::<f32>().unwrap()
}

#[test]
fn every_backbone_gives_its_feature_length_and_the_model_seven_outputs() {
    let device = Device::flex();
    device.seed(1);
    for kind in BackboneKind::ALL {
        let width = 0.125;
        let input = [32, 40];
        let backbone = Backbone::new(kind, width, &device);
        let x = Tensor::<4>::random(
            [2, 3, input[1], input[0]],
            burn::tensor::Distribution::Default,
            &device,
        );
        let (f, flops) = count_flops(|| backbone.forward(x.clone()));
        assert_eq!(f.dims(), [2, kind.out_dim(width, input)], "{}", kind.name());
        assert!(flops > 0, "{}", kind.name());
        let cfg = LearnedConfig {
            backbone: kind,
            width,
            input,
            head: HeadKind::Posenet,
            ..Default::default()
        };
        let out = Regressor::new(&cfg, &device).forward(x.clone(), None);
        assert_eq!(out.dims(), [2, 7], "{}", kind.name());
        let v = to_vec(out);
        for row in v.chunks(7) {
            let n: f32 = row[3..].iter().map(|q| q * q).sum::<f32>().sqrt();
            assert!(
                (n - 1.0).abs() < 1e-4,
                "{} orientation not normalized: {n}",
                kind.name()
            );
        }
    }
    // Seed 002's head, and use_prior doubling the head's input.
    let cfg = LearnedConfig {
        backbone: BackboneKind::Squeezenet,
        width: 0.125,
        input: [32, 32],
        head: HeadKind::Xyztheta,
        loss: LossKind::Angular,
        use_prior: true,
        ..Default::default()
    };
    let m = Regressor::new(&cfg, &device);
    let x = Tensor::<4>::zeros([3, 3, 32, 32], &device);
    assert_eq!(m.forward(x.clone(), Some(x),).dims(), [3, 4]);
}

/// At initialization every backbone's features must depend on its input. Burn's default conv
/// initialization divides the variance by 6 at every ReLU layer, which left the plain stacks
/// without batch norm (VGG16: 13 convs, SqueezeNet: 17) with the same features for every
/// image (VGG16: relative spread 7e-5 against 9e-2 now), and they trained to the mean.
#[test]
fn every_backbone_starts_with_input_dependent_features() {
    let device = Device::flex();
    device.seed(3);
    let batch = 4;
    for kind in BackboneKind::ALL {
        let backbone = Backbone::new(kind, 0.25, &device);
        let x = Tensor::<4>::random(
            [batch, 3, 48, 64],
            burn::tensor::Distribution::Normal(0.0, 1.0),
            &device,
        );
        let f = to_vec(backbone.forward(x));
        let d = f.len() / batch;
        let (mut spread, mut magnitude) = (0.0f64, 0.0f64);
        for j in 0..d {
            let column: Vec<f64> = (0..batch).map(|i| f[i * d + j] as f64).collect();
            let mean = column.iter().sum::<f64>() / batch as f64;
            let var = column.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / batch as f64;
            spread += var.sqrt();
            magnitude += column.iter().map(|v| v.abs()).sum::<f64>() / batch as f64;
        }
        let relative = spread / magnitude.max(1e-30);
        println!(
            "{}: relative spread of the features across images {relative:.2e}",
            kind.name()
        );
        assert!(
            relative > 0.02,
            "{}: features hardly depend on the input at initialization (relative spread {relative:.2e})",
            kind.name()
        );
    }
}

#[test]
fn cbam_matches_a_hand_computation() {
    let device = Device::flex();
    let mut cbam = Cbam::new(2, &device);
    // Shared MLP 2 -> 1 -> 2: hidden = x0 + x1, outputs (h, -h); no biases.
    cbam.mlp1.linear.weight = Param::from_tensor(Tensor::from_floats([[1.0], [1.0]], &device));
    cbam.mlp1.linear.bias = Some(Param::from_tensor(Tensor::from_floats([0.0], &device)));
    cbam.mlp2.linear.weight = Param::from_tensor(Tensor::from_floats([[1.0, -1.0]], &device));
    cbam.mlp2.linear.bias = Some(Param::from_tensor(Tensor::from_floats([0.0, 0.0], &device)));
    // 7x7 spatial conv: only the centre taps, 1 on the average map and 0.5 on the max map.
    let mut w = vec![0f32; 2 * 49];
    w[24] = 1.0;
    w[49 + 24] = 0.5;
    cbam.spatial.conv.weight =
        Param::from_tensor(Tensor::from_data(TensorData::new(w, [1, 2, 7, 7]), &device));
    cbam.spatial.conv.bias = Some(Param::from_tensor(Tensor::from_floats([0.25], &device)));

    let c0 = [1.0, 2.0, 3.0, 4.0];
    let c1 = [-1.0, 0.0, 1.0, 2.0];
    let x = Tensor::<1>::from_floats([1.0, 2.0, 3.0, 4.0, -1.0, 0.0, 1.0, 2.0], &device)
        .reshape([1, 2, 2, 2]);
    let got = to_vec(cbam.forward(x));

    let sig = |v: f64| 1.0 / (1.0 + (-v).exp());
    // Channel attention: avg = (2.5, 0.5), max = (4, 2); hidden 3 and 6 (ReLU keeps them);
    // MLP outputs (3, -3) + (6, -6) = (9, -9).
    let a = [sig(9.0), sig(-9.0)];
    let mut want = vec![0f64; 8];
    for p in 0..4 {
        let y0 = c0[p] * a[0];
        let y1 = c1[p] * a[1];
        let s = sig(0.25 + (y0 + y1) / 2.0 + 0.5 * f64::max(y0, y1));
        want[p] = y0 * s;
        want[4 + p] = y1 * s;
    }
    for (g, w) in got.iter().zip(&want) {
        assert!((*g as f64 - w).abs() < 1e-5, "got {got:?}, want {want:?}");
    }
}

#[test]
fn learned_loss_gradient_wrt_s_p_is_one_minus_lp_exp_minus_s_p() {
    let device = Device::flex().autodiff();
    let (sp, so, lp, lo) = (0.3f32, -1.0f32, 2.0f32, 0.5f32);
    let s = Tensor::<1>::from_floats([sp, so], &device).require_grad();
    let loss = learned_loss(
        Tensor::from_floats([lp], &device),
        Tensor::from_floats([lo], &device),
        s.clone(),
    );
    let grads = loss.backward();
    let g = to_vec(s.grad(&grads).expect("gradient of s"));
    assert!((g[0] - (1.0 - lp * (-sp).exp())).abs() < 1e-5, "{g:?}");
    assert!((g[1] - (1.0 - lo * (-so).exp())).abs() < 1e-5, "{g:?}");
}

/// 32 images of a bright square on a dark background; the target position is the square's
/// centre, the orientation a yaw proportional to its size.
fn synthetic(dir: &Path, n: usize) -> Vec<(PathBuf, Target)> {
    let mut out = Vec::new();
    for i in 0..n {
        let cx = 8 + (i * 7) % 16;
        let cy = 8 + (i * 5) % 16;
        let r = 3 + i % 4;
        let mut img = image::RgbImage::new(32, 32);
        for y in 0..32usize {
            for x in 0..32usize {
                let inside = x.abs_diff(cx) <= r && y.abs_diff(cy) <= r;
                let v = if inside {
                    [230, 200, 40]
                } else {
                    [20, 30 + (x as u8), 60]
                };
                img.put_pixel(x as u32, y as u32, image::Rgb(v));
            }
        }
        let path = dir.join(format!("{i:03}.png"));
        img.save(&path).unwrap();
        let yaw = (r as f64 - 4.5) * 0.3;
        let pose = Pose::new(
            Vector3::new(cx as f64 / 4.0, cy as f64 / 4.0, 1.0),
            UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
        );
        out.push((path, Target::Pose(pose)));
    }
    out
}

fn small_config() -> LearnedConfig {
    LearnedConfig {
        name: "tiny".into(),
        backbone: BackboneKind::Resnet18,
        head: HeadKind::Gelu,
        loss: LossKind::Static,
        beta: 1.0,
        width: 0.125,
        input: [32, 32],
        epochs: 12,
        batch_size: 8,
        lr: 3e-3,
        lr_decay_epochs: vec![9],
        validation_fraction: 0.0,
        backend: std::env::var("LOCBENCH_TEST_BACKEND").unwrap_or_else(|_| "flex".into()),
        ..Default::default()
    }
}

#[test]
fn a_small_regressor_fits_synthetic_images_and_its_checkpoint_reloads() {
    let dir = tempfile::tempdir().unwrap();
    let data = synthetic(dir.path(), 32);
    let cfg = small_config();
    let t = std::time::Instant::now();
    let (model, log) = train(&cfg, &data, &TrainOptions { quiet: true }).unwrap();
    eprintln!("trained in {:.1} s", t.elapsed().as_secs_f64());
    assert_eq!(log.epochs.len(), cfg.epochs);
    let first = log.epochs[0].train_loss;
    let last = log.epochs.last().unwrap().train_loss;
    eprintln!(
        "train loss {first:.4} -> {last:.4}; {:.0} img/s",
        log.epochs.last().unwrap().images_per_second
    );
    assert!(last < 0.5 * first, "loss {first} -> {last}");

    let images: Vec<PathBuf> = data.iter().map(|(p, _)| p.clone()).collect();
    let a = model.predict(&images, 5).unwrap();
    let ckpt = dir.path().join("ckpt");
    model.save(&ckpt).unwrap();
    let loaded = TrainedModel::load(&ckpt, None).unwrap();
    assert_eq!(loaded.norm, model.norm);
    assert_eq!(loaded.config, model.config);
    let b = loaded.predict(&images, 5).unwrap();
    assert_eq!(a.targets, b.targets);
    assert!(a.seconds_per_image > 0.0);
    let (poses, _) = loaded.predict_poses(&images, 32).unwrap();
    assert_eq!(poses.len(), 32);
    for p in &poses {
        assert!(p.rotation.w >= 0.0);
    }

    // Initialization from the checkpoint starts where it ended.
    let again = LearnedConfig {
        epochs: 1,
        lr_decay_epochs: vec![],
        lr: 1e-9,
        init_from: Some(ckpt.display().to_string()),
        ..cfg.clone()
    };
    let (_, log2) = train(&again, &data, &TrainOptions { quiet: true }).unwrap();
    assert!(
        log2.epochs[0].train_loss < 0.7 * first,
        "{} vs {first}",
        log2.epochs[0].train_loss
    );
}

#[test]
fn learned_loss_and_xyztheta_training_record_their_components_and_are_seeded() {
    let dir = tempfile::tempdir().unwrap();
    let data = synthetic(dir.path(), 16);
    let cfg = LearnedConfig {
        loss: LossKind::Learned,
        epochs: 2,
        lr_decay_epochs: vec![],
        validation_fraction: 0.25,
        ..small_config()
    };
    let (_, log) = train(&cfg, &data, &TrainOptions { quiet: true }).unwrap();
    assert_eq!((log.train_images, log.val_images), (12, 4));
    for e in &log.epochs {
        assert!(e.s_p.is_some() && e.s_o.is_some() && e.val_loss.is_some() && e.val_lp.is_some());
        let deg = e.val_angle_deg.unwrap();
        assert!(
            (0.0..=180.0).contains(&deg) && e.val_position_m.unwrap() >= 0.0,
            "{e:?}"
        );
    }
    // s_o starts at -3; its gradient 1 - L_o e^3 is negative for L_o > 0.05, so it rises.
    assert!(log.epochs[1].s_o.unwrap() > -3.0);
    let (_, again) = train(&cfg, &data, &TrainOptions { quiet: true }).unwrap();
    let losses = |l: &locbench::learned::TrainingLog| {
        l.epochs
            .iter()
            .map(|e| (e.train_loss, e.val_loss))
            .collect::<Vec<_>>()
    };
    assert_eq!(losses(&log), losses(&again), "same config, same curve");

    let xyzt: Vec<(PathBuf, Target)> = data
        .iter()
        .enumerate()
        .map(|(i, (p, t))| {
            (
                p.clone(),
                Target::XyzTheta {
                    xyz: t.position(),
                    theta_deg: -170.0 + 20.0 * i as f64,
                },
            )
        })
        .collect();
    for loss in [LossKind::Cosine, LossKind::Angular] {
        let cfg = LearnedConfig {
            backbone: BackboneKind::Mobilenetv2,
            head: HeadKind::Xyztheta,
            loss,
            epochs: 1,
            lr_decay_epochs: vec![],
            augment: locbench::learned::Augment {
                shift: 0.1,
                rotation_deg: 5.0,
                jitter: 0.2,
                shadow: 0.3,
                randomize: true,
            },
            ..small_config()
        };
        let (m, log) = train(&cfg, &xyzt, &TrainOptions { quiet: true }).unwrap();
        assert!(log.epochs[0].train_loss.is_finite());
        let p = m.predict(&[xyzt[0].0.clone()], 1).unwrap();
        assert!(
            matches!(p.targets[0], Target::XyzTheta { theta_deg, .. } if (-180.0..=180.0).contains(&theta_deg))
        );
    }
    // Through the cache: built once, then reused.
    let cache = locbench::cache::Cache::new(dir.path().join("cache"));
    let cfg = LearnedConfig {
        epochs: 1,
        lr_decay_epochs: vec![],
        ..small_config()
    };
    let (m1, l1, o1, _) = locbench::learned::train_cached(&cache, &cfg, &data, true).unwrap();
    let (m2, l2, o2, _) = locbench::learned::train_cached(&cache, &cfg, &data, true).unwrap();
    assert_eq!(
        (o1, o2),
        (
            locbench::cache::Origin::Built,
            locbench::cache::Origin::Cached
        )
    );
    assert_eq!(l1, l2);
    let img = [data[0].0.clone()];
    assert_eq!(
        m1.predict(&img, 1).unwrap().targets,
        m2.predict(&img, 1).unwrap().targets
    );

    // A head that does not fit the loss is refused.
    let bad = LearnedConfig {
        loss: LossKind::Cosine,
        ..small_config()
    };
    assert!(bad.validate().is_err());
    assert_eq!(
        locbench::learned::theta_error_deg(170.0, -170.0).round(),
        20.0
    );
}

#[test]
fn config_parses_with_defaults_and_refuses_unknown_fields() {
    let cfg: LearnedConfig =
        toml::from_str("name = \"a\"\nbackbone = \"resnet50-cbam\"\ninput = [64, 48]\n").unwrap();
    assert_eq!(cfg.backbone, BackboneKind::Resnet50Cbam);
    assert_eq!(cfg.lr_decay_epochs, vec![5, 12]);
    assert_eq!(cfg.lr_at(4), 1e-4);
    assert!((cfg.lr_at(5) - 1e-5).abs() < 1e-12);
    assert!(toml::from_str::<LearnedConfig>("nope = 1").is_err());
    assert!(locbench::learned::device_for("ndarray").is_ok());
    assert!(locbench::learned::device_for("tpu").is_err());

    // A training from another set's weights: fewer epochs, the steps at the same share.
    let cfg: LearnedConfig =
        toml::from_str("epochs = 30\nlr_decay_epochs = [22]\nfine_tune_epochs = 10\n").unwrap();
    let tuned = cfg.fine_tuned();
    assert_eq!((tuned.epochs, tuned.lr_decay_epochs), (10, vec![7]));
    let plain: LearnedConfig = toml::from_str("epochs = 30\nlr_decay_epochs = [22]\n").unwrap();
    assert_eq!(plain.fine_tuned(), plain);
    let bad: LearnedConfig = toml::from_str("fine_tune_epochs = 0").unwrap();
    let e = bad.validate().unwrap_err().to_string();
    assert!(e.contains("fine_tune_epochs"), "{e}");
}

/// The mean over `data` of the distance from each position to `predicted[i]`.
fn mean_position_error(data: &[(PathBuf, Target)], predicted: &[[f64; 3]]) -> f64 {
    let n = data.len() as f64;
    data.iter()
        .zip(predicted)
        .map(|((_, t), p)| {
            let g = t.position();
            ((g[0] - p[0]).powi(2) + (g[1] - p[1]).powi(2) + (g[2] - p[2]).powi(2)).sqrt()
        })
        .sum::<f64>()
        / n
}

#[test]
fn a_small_network_fits_its_training_images_far_better_than_their_mean_pose() {
    let dir = tempfile::tempdir().unwrap();
    let data = synthetic(dir.path(), 32);
    let cfg = LearnedConfig {
        backbone: BackboneKind::Vgg16,
        head: HeadKind::Posenet,
        width: 0.25,
        epochs: 40,
        lr: 1e-3,
        lr_decay_epochs: vec![30],
        ..small_config()
    };
    let (model, _) = train(&cfg, &data, &TrainOptions { quiet: true }).unwrap();
    let images: Vec<PathBuf> = data.iter().map(|(p, _)| p.clone()).collect();
    let fitted: Vec<[f64; 3]> = model
        .predict(&images, 8)
        .unwrap()
        .targets
        .iter()
        .map(|t| t.position())
        .collect();
    // The mean pose, worked out here from the targets themselves.
    let mut mean = [0.0; 3];
    for (_, t) in &data {
        for k in 0..3 {
            mean[k] += t.position()[k] / data.len() as f64;
        }
    }
    let network = mean_position_error(&data, &fitted);
    let constant = mean_position_error(&data, &vec![mean; data.len()]);
    eprintln!("training position error {network:.3} m against the mean pose's {constant:.3} m");
    assert!(network < 0.1 * constant, "{network} vs {constant}");
}

#[test]
fn two_trainings_at_once_give_the_weights_each_gives_alone() {
    let dir = tempfile::tempdir().unwrap();
    let data = synthetic(dir.path(), 16);
    let cfg = |seed| LearnedConfig {
        epochs: 2,
        lr_decay_epochs: vec![],
        seed,
        ..small_config()
    };
    let images: Vec<PathBuf> = data.iter().map(|(p, _)| p.clone()).collect();
    let outputs = |seed| {
        let (m, _) = train(&cfg(seed), &data, &TrainOptions { quiet: true }).unwrap();
        m.predict(&images, 8).unwrap().targets
    };
    let alone = [outputs(1), outputs(2)];
    assert_ne!(alone[0], alone[1], "another seed, another network");
    let together = std::thread::scope(|s| {
        let a = s.spawn(|| outputs(1));
        let b = s.spawn(|| outputs(2));
        [a.join().unwrap(), b.join().unwrap()]
    });
    assert_eq!(alone, together);
}

#[test]
fn seed_001s_vgg16_has_batch_norm_and_leaky_relu_after_every_conv() {
    use locbench::learned::backbone::Vgg16;
    use locbench::learned::layers::Act;
    let vgg = Vgg16::new(0.125, &Device::flex());
    assert_eq!(vgg.convs.len(), 13);
    for (i, c) in vgg.convs.iter().enumerate() {
        assert!(c.bn.is_some(), "conv {i} has no batch norm");
        assert_eq!(Act::from_code(c.act), Act::Leaky, "conv {i}");
    }
}

#[test]
fn the_4dof_loss_on_test_data_matches_a_hand_computation() {
    use locbench::learned::xyztheta_loss;
    let gt = Target::XyzTheta {
        xyz: [1.0, 2.0, 3.0],
        theta_deg: 170.0,
    };
    let est = Target::XyzTheta {
        xyz: [1.0, 2.0, 4.0],
        theta_deg: -170.0,
    };
    // cos 170 = cos -170: the cosine loss sees only the squared 1 m.
    let cosine = xyztheta_loss(LossKind::Cosine, 2.0, &gt, &est).unwrap();
    assert!((cosine - 1.0).abs() < 1e-12, "{cosine}");
    // 20 degrees apart across the wrap: 1 + 2 (1 - cos 20).
    let angular = xyztheta_loss(LossKind::Angular, 2.0, &gt, &est).unwrap();
    let by_hand = 1.0 + 2.0 * (1.0 - 20f64.to_radians().cos());
    assert!((angular - by_hand).abs() < 1e-12, "{angular} vs {by_hand}");
    assert_eq!(xyztheta_loss(LossKind::Static, 2.0, &gt, &est), None);
}

/// Rotation augmentation turns a 4-DoF label with the image: the object's centre, drawn as
/// a bright blob where the label projects, is found where the turned label projects.
#[test]
fn rotation_augmentation_turns_the_object_label_with_the_image() {
    use locbench::learned::config::Augment;
    use locbench::learned::images::{Chw, augment};
    use rand::SeedableRng;
    let (w, h, f) = (96usize, 54usize, 70.0);
    let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
    let label = Target::XyzTheta {
        xyz: [0.9, -0.35, 4.0],
        theta_deg: 40.0,
    };
    let project = |t: &Target| {
        let [x, y, z] = t.position();
        (cx + f * x / z, cy + f * y / z)
    };
    let (u0, v0) = project(&label);
    let mut data = vec![0f32; 3 * w * h];
    for y in 0..h {
        for x in 0..w {
            let d2 = (x as f64 - u0).powi(2) + (y as f64 - v0).powi(2);
            for ch in 0..3 {
                data[ch * w * h + y * w + x] = (-d2 / 2.0).exp() as f32;
            }
        }
    }
    let image = Chw { w, h, data };
    let aug = Augment {
        rotation_deg: 25.0,
        ..Augment::default()
    };
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
    let mut checked = 0;
    for _ in 0..6 {
        let (out, turned) = augment(&image, &aug, &mut rng);
        if turned.to_degrees().abs() < 5.0 {
            continue;
        }
        // The blob's centroid in the output.
        let (mut sum, mut su, mut sv) = (0.0, 0.0, 0.0);
        for y in 0..h {
            for x in 0..w {
                let v = out.data[y * w + x] as f64;
                sum += v;
                su += v * x as f64;
                sv += v * y as f64;
            }
        }
        let (u, v) = (su / sum, sv / sum);
        let (pu, pv) = project(&label.turned_in_image(turned));
        assert!(
            (u - pu).hypot(v - pv) < 0.3,
            "turned by {:.1} deg: blob at ({u:.2}, {v:.2}), label projects to ({pu:.2}, {pv:.2}), unturned ({u0:.2}, {v0:.2})",
            turned.to_degrees()
        );
        // z and theta are unchanged; a 6-DoF label is not turned.
        let Target::XyzTheta { xyz, theta_deg } = label.turned_in_image(turned) else {
            unreachable!()
        };
        assert_eq!((xyz[2], theta_deg), (4.0, 40.0));
        checked += 1;
    }
    assert!(checked >= 3, "too few rotations drawn: {checked}");
}

/// A query taken with another camera is reprojected into the training camera before the
/// network sees it: predicting it equals predicting the reprojected image, and the
/// prediction's cache key names the cameras.
#[test]
fn queries_of_another_camera_are_reprojected_into_the_training_camera() {
    use locbench::data::{Dataset, Frame};
    use locbench::geometry::{Camera, reproject_image};
    let dir = tempfile::tempdir().unwrap();
    let data = synthetic(dir.path(), 8);
    let cfg = LearnedConfig {
        epochs: 1,
        lr_decay_epochs: vec![],
        ..small_config()
    };
    let (model, _) = train(&cfg, &data, &TrainOptions { quiet: true }).unwrap();
    let training = Camera::pinhole(32, 32, 30.0);
    let query = Camera {
        k1: -0.15,
        ..Camera::pinhole(40, 30, 26.0)
    };
    // Query images: a gradient with a bright block, at the query camera's size.
    let mut queries = Vec::new();
    let mut by_hand = Vec::new();
    for i in 0..3u32 {
        let img = image::RgbImage::from_fn(40, 30, |x, y| {
            let block = x.abs_diff(10 + 8 * i) < 4 && y.abs_diff(12 + 3 * i) < 4;
            match block {
                true => image::Rgb([240, 220, 50]),
                false => image::Rgb([(x * 6) as u8, (y * 8) as u8, 90]),
            }
        });
        let path = dir.path().join(format!("query{i}.png"));
        img.save(&path).unwrap();
        queries.push(path);
        let moved = dir.path().join(format!("moved{i}.png"));
        reproject_image(&img, &query, &training)
            .save(&moved)
            .unwrap();
        by_hand.push(moved);
    }
    let cameras = Some((&query, &training));
    let reprojected = model.predict_in(&queries, 2, cameras).unwrap();
    assert_eq!(
        reprojected.targets,
        model.predict(&by_hand, 2).unwrap().targets
    );
    assert_ne!(
        reprojected.targets,
        model.predict(&queries, 2).unwrap().targets
    );
    // An image of another size than its camera is refused, naming both.
    let e = model
        .predict_in(&by_hand, 2, cameras)
        .unwrap_err()
        .to_string();
    assert!(e.contains("32 x 32 px") && e.contains("40 x 30 px"), "{e}");

    // Which cameras a prediction involves, and its key.
    let frame = |split: &str, image: &Path| Frame {
        image: image.to_path_buf(),
        split: split.into(),
        pose: data[0].1.pose().unwrap(),
        depth: None,
    };
    let mut dataset = Dataset {
        name: "x".into(),
        root: dir.path().to_path_buf(),
        camera: training.clone(),
        split_cameras: Default::default(),
        frames: vec![frame("train", &data[0].0), frame("test", &queries[0])],
    };
    let train = ["train".to_string()];
    assert_eq!(
        locbench::learned::query_cameras(&dataset, &train, "test"),
        None
    );
    dataset.split_cameras.insert("test".into(), query.clone());
    assert_eq!(
        locbench::learned::query_cameras(&dataset, &train, "test"),
        cameras
    );
    let test = [data[0].clone()];
    assert_ne!(
        locbench::learned::predict_key("k", &test, 2, None),
        locbench::learned::predict_key("k", &test, 2, cameras)
    );
}

/// Shadow augmentation scales straight-edged regions of the image and nothing else: on a
/// uniform grey image every pixel's factor lies in [1 - s, 1 / (1 - s)], the channels of a
/// pixel alike, at most three distinct factors (two edges, the second over the first), and over many draws shadows, lit
/// patches and untouched images all occur.
#[test]
fn shadow_augmentation_scales_half_planes_darker_and_brighter() {
    use locbench::learned::config::Augment;
    use locbench::learned::images::{Chw, augment};
    use rand::SeedableRng;
    let (w, h) = (64usize, 48usize);
    let grey = 0.4f32;
    let image = Chw {
        w,
        h,
        data: vec![grey; 3 * w * h],
    };
    let s = 0.5;
    let aug = Augment {
        shadow: s,
        ..Augment::default()
    };
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
    let (mut darker, mut brighter, mut untouched) = (0, 0, 0);
    for _ in 0..60 {
        let (out, turned) = augment(&image, &aug, &mut rng);
        assert_eq!(turned, 0.0);
        let mut factors: Vec<f32> = Vec::new();
        for (i, &v) in out.data.iter().enumerate() {
            let f = v / grey;
            assert!(
                f >= (1.0 - s) as f32 - 1e-5 && f <= (1.0 / (1.0 - s)) as f32 + 1e-5,
                "pixel {i}: factor {f}"
            );
            // The three channels of a pixel are scaled alike.
            assert_eq!(v, out.data[i % (w * h)]);
            if !factors.iter().any(|g| (g - f).abs() < 1e-6) {
                factors.push(f);
            }
        }
        assert!(factors.len() <= 3, "{} distinct factors", factors.len());
        if factors.len() == 1 && (factors[0] - 1.0).abs() < 1e-6 {
            untouched += 1;
        }
        darker += factors.iter().any(|&f| f < 0.9) as usize;
        brighter += factors.iter().any(|&f| f > 1.1) as usize;
    }
    assert!(
        darker >= 10 && brighter >= 10 && untouched >= 5,
        "darker {darker}, brighter {brighter}, untouched {untouched}"
    );
}

#[test]
fn the_flex_kernels_train_to_the_loss_burns_own_ops_reach() {
    // The same small ResNet18 trained on flex (the project's kernels) and on ndarray (burn's
    // own convolution and batch norm), three seeds each: the final training losses agree
    // within the spread that the seeds give.
    let dir = tempfile::tempdir().unwrap();
    let data = synthetic(dir.path(), 24);
    let losses = |backend: &str| -> Vec<f64> {
        (1..=3)
            .map(|seed| {
                let cfg = LearnedConfig {
                    backend: backend.into(),
                    epochs: 6,
                    lr_decay_epochs: vec![],
                    seed,
                    ..small_config()
                };
                let (_, log) = train(&cfg, &data, &TrainOptions { quiet: true }).unwrap();
                log.epochs.last().unwrap().train_loss
            })
            .collect()
    };
    let (flex, burn) = (losses("flex"), losses("ndarray"));
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let spread = |v: &[f64]| {
        let m = mean(v);
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    };
    let noise = spread(&flex).max(spread(&burn));
    eprintln!(
        "final losses: flex {flex:?}, burn's ops on ndarray {burn:?}; seed spread {noise:.4}"
    );
    assert!(
        (mean(&flex) - mean(&burn)).abs() <= 3.0 * noise,
        "flex {flex:?} against burn's ops {burn:?}"
    );
}
