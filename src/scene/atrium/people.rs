//! Pedestrians: their textures and `pedestrians`, which places a few for one capture
//! image.

use nalgebra::{Vector2, Vector3};
use rand::Rng;

use super::{BoxTextures, HEAD_TEXTURES, LEG_TEXTURES, TORSO_TEXTURES, is_free, yawed_box};
use crate::geometry::Pose;
use crate::scene::texture::{self as tx, Canvas, Glyphs, lerp, pick, scale, srgb, vary};
use crate::scene::{Scene, Surface, Texture};

pub(super) fn torso_texture(seed: u64, glyphs: &Glyphs) -> Texture {
    let mut r = tx::rng(seed, 0x70);
    let (w, h) = (0.44, 0.62);
    let mut c = Canvas::new(48, 64, w, h);
    let shirt = tx::hsv(
        r.gen_range(0.0..1.0),
        r.gen_range(0.1..0.85),
        r.gen_range(0.2..0.95),
    );
    let second = tx::hsv(
        r.gen_range(0.0..1.0),
        r.gen_range(0.1..0.85),
        r.gen_range(0.2..0.95),
    );
    let pattern = r.gen_range(0..5);
    let s = seed;
    c.shade(|x, y| {
        let base = match pattern {
            0 if ((y / 0.06).floor() as i64) & 1 == 0 => second,
            1 if (((x / 0.05).floor() as i64) + ((y / 0.05).floor() as i64)) & 1 == 0 => {
                lerp(shirt, second, 0.5)
            }
            _ => shirt,
        };
        let fold = 0.85 + 0.15 * tx::fbm(s, x * 12.0, y * 6.0, 2);
        scale(base, fold)
    });
    // Arms: darker strips at the sides; a collar and sometimes a print.
    c.darken(0.0, 0.05, 0.07, h, 0.75);
    c.darken(w - 0.07, 0.05, w, h, 0.75);
    c.fill(0.16, h - 0.05, 0.28, h, srgb(0xd0a080));
    if pattern == 2 {
        let col = tx::bright(&mut r);
        glyphs.word_centred(&mut c, &mut r, 3, 0.5 * w, 0.32, 0.08, 0.2, col);
    }
    if r.gen_bool(0.3) {
        // A bag strap.
        c.segment((0.05, h), (w - 0.05, 0.1), 0.04, srgb(0x2a2420), 1.0);
    }
    c.into_texture()
}

pub(super) fn legs_texture(seed: u64) -> Texture {
    let mut r = tx::rng(seed, 0x71);
    let (w, h) = (0.34, 0.82);
    let mut c = Canvas::new(32, 80, w, h);
    let cloth = pick(
        &mut r,
        &[
            0x2a3a5a, 0x1a1a1a, 0x5a5048, 0x3a4a3a, 0x8a7a60, 0x6a6a70, 0x2a4a7a, 0x7a2a2a,
        ],
    );
    let cloth = vary(&mut r, srgb(cloth), 0.1);
    let skirt = r.gen_bool(0.2);
    let s = seed;
    c.shade(|x, y| {
        let gap = !skirt && (x - 0.5 * w).abs() < 0.025 && y < 0.62 * h;
        let shoe = y < 0.08;
        let base = if shoe {
            srgb(0x1a1816)
        } else if skirt && y < 0.5 * h {
            srgb(0xc09070)
        } else {
            scale(cloth, 0.85 + 0.2 * tx::fbm(s, x * 10.0, y * 10.0, 2))
        };
        if gap { scale(base, 0.4) } else { base }
    });
    c.into_texture()
}

pub(super) fn head_texture(seed: u64) -> Texture {
    let mut r = tx::rng(seed, 0x72);
    let mut c = Canvas::new(24, 32, 0.2, 0.26);
    let skin = tx::vpick(
        &mut r,
        &[0xe8c0a0, 0xc89870, 0x8a5a3a, 0x5a3a2a, 0xf0d0b8],
        0.05,
    );
    let hair = tx::vpick(
        &mut r,
        &[0x1a1410, 0x4a3020, 0x8a6a40, 0xc8b890, 0x6a6a6a],
        0.1,
    );
    let hat = r.gen_bool(0.15).then(|| tx::bright(&mut r));
    let line = r.gen_range(0.6..0.85) * 0.26;
    c.shade(|_, y| if y > line { hat.unwrap_or(hair) } else { skin });
    c.into_texture()
}

/// A few pedestrians (0 to `most`; 4 on the training day) for one capture image: standing on the ground inside the
/// courtyard, clear of pillars and objects, mostly in front of the camera at 2-25 m
/// (horizontal distance), never closer than 1.5 m to the camera position. Each is three
/// boxes (legs, torso, head) textured from `TORSO_TEXTURES`, `LEG_TEXTURES` and
/// `HEAD_TEXTURES` of a scene from `build`, marked `detail = true`.
pub fn pedestrians(scene: &Scene, camera: &Pose, most: usize, rng: &mut impl Rng) -> Vec<Surface> {
    assert!(
        scene.textures.len() >= HEAD_TEXTURES.end,
        "not an atrium scene: too few textures"
    );
    let forward = camera.rotation * Vector3::z();
    let heading = if forward.x.hypot(forward.y) > 1e-6 {
        forward.y.atan2(forward.x)
    } else {
        rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI)
    };
    let count = rng.gen_range(0..=most);
    let mut out = Vec::new();
    let mut placed: Vec<Vector2<f64>> = Vec::new();
    for _ in 0..count {
        for _try in 0..20 {
            let ahead = rng.gen_bool(0.85);
            let a = heading
                + if ahead {
                    rng.gen_range(-0.55..0.55)
                } else {
                    rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI)
                };
            let d = rng.gen_range(2.0..25.0);
            let p = Vector2::new(
                camera.position.x + d * a.cos(),
                camera.position.y + d * a.sin(),
            );
            let foot = Vector3::new(p.x, p.y, 1.0);
            if !is_free(&foot, 0.35)
                || (foot.xy() - camera.position.xy()).norm() < 1.5
                || (Vector3::new(p.x, p.y, 0.0) - camera.position).norm() < 1.5
            {
                continue;
            }
            if placed.iter().any(|q| (q - p).norm() < 0.7) {
                continue;
            }
            placed.push(p);
            let height = rng.gen_range(1.55..1.92);
            let yaw = rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI);
            let torso = TORSO_TEXTURES.start + rng.gen_range(0..TORSO_TEXTURES.len());
            let legs = LEG_TEXTURES.start + rng.gen_range(0..LEG_TEXTURES.len());
            let head = HEAD_TEXTURES.start + rng.gen_range(0..HEAD_TEXTURES.len());
            let (lh, th, hh) = (0.47 * height, 0.37 * height, 0.16 * height);
            let girth = rng.gen_range(0.9..1.15);
            let bt = |t: usize| BoxTextures {
                sides: [Some(t); 4],
                top: Some(t),
                bottom: None,
            };
            out.extend(yawed_box(
                p,
                0.0,
                [0.22 * girth, 0.34 * girth, lh],
                yaw,
                &bt(legs),
                true,
            ));
            out.extend(yawed_box(
                p,
                lh,
                [0.26 * girth, 0.44 * girth, th],
                yaw,
                &bt(torso),
                true,
            ));
            out.extend(yawed_box(
                p,
                lh + th,
                [0.21, 0.19, hh],
                yaw,
                &bt(head),
                true,
            ));
            break;
        }
    }
    out
}
