//! The atrium on other days than the training images' and after dark: street furniture
//! moved, posters changed, windows lit. Each change is a new scene built from the training
//! day's, so that the training day's scene stays exactly as it was.

use nalgebra::Vector3;
use rand::Rng;

use super::SIZE;
use crate::scene::texture::{self as tx, Canvas, Glyphs, hsv, lerp, scale, srgb};
use crate::scene::{Scene, Surface, Texture};

/// The scene as found on day `day` (0: the training day, unchanged): about half of the
/// benches, bins, planters and boards moved by up to 0.6 m, one in ten taken away, and a
/// dozen posters on the ground floors that the training day did not have.
pub fn another_day(scene: &Scene, seed: u64, day: u32) -> Scene {
    let mut out = scene.clone();
    if day == 0 {
        return out;
    }
    let mut r = tx::rng(seed, 0xda7 + day as u64);
    for range in &scene.movable {
        let roll: f64 = r.r#gen();
        let shift = Vector3::new(r.gen_range(-0.6..0.6), r.gen_range(-0.6..0.6), 0.0);
        for s in &mut out.surfaces[range.clone()] {
            if roll < 0.1 {
                // A degenerate surface is not drawn.
                s.u = Vector3::zeros();
            } else if roll < 0.55 {
                s.origin += shift;
            }
        }
    }
    let glyphs = Glyphs::new(tx::derive(seed, 0x61 + day as u64), 24);
    for i in 0..12 {
        let ps = tx::derive(seed, 0xd0_0000 + ((day as u64) << 8) + i);
        let texture = out.textures.len();
        out.textures.push(poster(ps, &glyphs));
        out.surfaces.push(on_a_wall(&mut r, 0.8, 1.2, texture));
    }
    out
}

/// A poster quad on a random facade at eye height, 1.5 cm out of the wall, facing in.
fn on_a_wall(r: &mut impl Rng, w: f64, h: f64, texture: usize) -> Surface {
    let (sx, sy) = (SIZE[0], SIZE[1]);
    let z = r.gen_range(1.0..1.6);
    let d = 0.015;
    // (origin at the poster's bottom-left seen from inside, the direction along the wall)
    let (origin, along) = match r.gen_range(0..4) {
        0 => (
            Vector3::new(r.gen_range(2.0..sx - 2.0), d, z),
            -Vector3::x(),
        ),
        1 => (
            Vector3::new(sx - d, r.gen_range(2.0..sy - 2.0), z),
            -Vector3::y(),
        ),
        2 => (
            Vector3::new(r.gen_range(2.0..sx - 2.0), sy - d, z),
            Vector3::x(),
        ),
        _ => (Vector3::new(d, r.gen_range(2.0..sy - 2.0), z), Vector3::y()),
    };
    Surface {
        origin,
        u: along * w,
        v: Vector3::new(0.0, 0.0, h),
        texture,
        detail: true,
    }
}

/// A poster: a coloured ground, a block or two of colour and a few words.
fn poster(seed: u64, g: &Glyphs) -> Texture {
    let mut r = tx::rng(seed, 1);
    let (w, h) = (0.8, 1.2);
    let mut c = Canvas::new(96, 144, w, h);
    let ground = hsv(r.r#gen(), r.gen_range(0.3..0.9), r.gen_range(0.4..0.95));
    let ink = if r.gen_bool(0.5) {
        srgb(0x101010)
    } else {
        srgb(0xf0f0e8)
    };
    c.shade(|x, y| scale(ground, 0.9 + 0.2 * tx::fbm(seed, x * 6.0, y * 6.0, 2)));
    for _ in 0..r.gen_range(1..3) {
        let (x0, y0) = (r.gen_range(0.0..0.5), r.gen_range(0.2..0.8));
        let block = hsv(r.r#gen(), 0.8, 0.8);
        c.fill(
            x0,
            y0,
            x0 + r.gen_range(0.2..0.4),
            y0 + r.gen_range(0.15..0.35),
            block,
        );
    }
    for line in 0..r.gen_range(2..4) {
        let n = r.gen_range(3..7);
        g.word_centred(
            &mut c,
            &mut r,
            n,
            0.4,
            0.1 + 0.14 * line as f64,
            0.09,
            0.18,
            ink,
        );
    }
    c.into_texture()
}

/// Lights `share` of the scene's window panes (seeded by `seed`) with warm interior light:
/// each lit pane becomes a glowing quad just in front of its glass.
pub fn light_windows(scene: &mut Scene, seed: u64, share: f64) {
    let first = scene.textures.len();
    let looks = 6;
    for k in 0..looks {
        let s = tx::derive(seed, 0x11_7e + k as u64);
        let warm = lerp(srgb(0xffd49a), srgb(0xfff2dc), k as f32 / looks as f32);
        let mut c = Canvas::new(16, 16, 1.0, 1.0);
        // A ceiling light: brighter near the top, some furniture in silhouette below.
        c.shade(|x, y| {
            let shade = 0.45 + 0.55 * y as f32 + 0.2 * (tx::fbm(s, x * 3.0, y * 3.0, 2) - 0.5);
            scale(warm, shade.clamp(0.1, 1.0))
        });
        scene.textures.push(c.into_texture());
        scene.glowing.push(first + k);
    }
    let mut r = tx::rng(seed, 0x117);
    let mut lit = Vec::new();
    for p in &scene.panes {
        let (on, look) = (r.gen_bool(share), r.gen_range(0..looks));
        if on {
            lit.push(Surface {
                origin: p.origin + p.normal() * 0.005,
                texture: first + look,
                ..p.clone()
            });
        }
    }
    scene.surfaces.extend(lit);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_training_day_is_the_scene_itself_and_another_day_moves_things() {
        let scene = super::super::build(7);
        let same = another_day(&scene, 7, 0);
        assert_eq!(same.surfaces.len(), scene.surfaces.len());
        let other = another_day(&scene, 7, 1);
        assert_eq!(other.surfaces.len(), scene.surfaces.len() + 12);
        let moved = scene
            .movable
            .iter()
            .filter(|r| scene.surfaces[r.start].origin != other.surfaces[r.start].origin)
            .count();
        let n = scene.movable.len();
        assert!(n >= 10, "{n} movable objects");
        assert!(
            moved * 4 >= n && moved * 4 <= 3 * n,
            "{moved} of {n} objects moved"
        );
    }
}
