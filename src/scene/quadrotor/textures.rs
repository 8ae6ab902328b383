//! Textures of the cuboid, the occluders, the ground and the cars.

use rand::Rng;

use crate::scene::Texture;
use crate::scene::texture::{self as tx, Canvas, Glyphs, scale, srgb};

const RED: u32 = 0xc41c1c;
pub(super) const MARK: f64 = 0.18;

/// A face of the cuboid, `w` x `h` metres; `mark` is the range of s (0..1) painted dark.
pub(super) fn cuboid_face(
    seed: u64,
    w: f64,
    h: f64,
    mark: Option<(f64, f64)>,
    arrow: bool,
    end: bool,
) -> Texture {
    let mut c = Canvas::with_density(w, h, 200.0);
    let red = srgb(RED);
    let dark = srgb(0x1c1a1a);
    c.shade(|x, y| {
        let s = x / w;
        let edge = (x.min(w - x).min(y).min(h - y) / 0.02).min(1.0) as f32;
        let base = if end {
            if x.min(w - x).min(y).min(h - y) < 0.05 {
                red
            } else {
                dark
            }
        } else {
            red
        };
        let base = match mark {
            Some((a, b)) if s >= a && s <= b => dark,
            _ => base,
        };
        scale(
            base,
            (0.8 + 0.2 * edge) * (0.94 + 0.12 * tx::fbm(seed, x * 8.0, y * 8.0, 3)),
        )
    });
    if arrow {
        // Pointing to +s (the front), centred on the top.
        let white = srgb(0xf0f0ea);
        let (y0, len) = (0.5 * h, 0.45 * w);
        let x0 = 0.5 * w - 0.5 * len;
        c.segment((x0, y0), (x0 + len, y0), 0.05, white, 1.0);
        c.segment(
            (x0 + len, y0),
            (x0 + len - 0.12, y0 + 0.1),
            0.05,
            white,
            1.0,
        );
        c.segment(
            (x0 + len, y0),
            (x0 + len - 0.12, y0 - 0.1),
            0.05,
            white,
            1.0,
        );
    }
    c.into_texture()
}

pub(super) fn occluder_texture(kind: usize, seed: u64) -> Texture {
    let mut c = Canvas::new(64, 128, 0.5, 1.0);
    match kind {
        0 => c.shade(|x, y| {
            let band = ((y / 0.25).floor() as i64) % 4 == 0;
            if band {
                srgb(0xe8e8e0)
            } else {
                scale(
                    srgb(0x8a8e90),
                    0.85 + 0.3 * tx::fbm(seed, x * 20.0, y * 4.0, 2),
                )
            }
        }),
        1 => c.shade(|x, y| {
            let plank = (y / 0.12).fract() < 0.07 || !(0.03..=0.47).contains(&x);
            let w = tx::wood(seed, x, y, srgb(0xb08a5a));
            if plank { scale(w, 0.55) } else { w }
        }),
        2 => c.shade(|x, y| {
            let tape = (x - 0.25).abs() < 0.04;
            let base = scale(
                srgb(0xb89a6a),
                0.9 + 0.15 * tx::fbm(seed, x * 6.0, y * 6.0, 3),
            );
            if tape { scale(base, 1.2) } else { base }
        }),
        3 => c.shade(|x, y| tx::concrete(seed, x, y, srgb(0xa0a09a))),
        _ => c.shade(|x, y| {
            let stripe = (((x + y) / 0.2).floor() as i64) & 1 == 0;
            scale(
                if stripe {
                    srgb(0xd02020)
                } else {
                    srgb(0xf0f0ea)
                },
                0.9 + 0.1 * tx::value(seed, x * 20.0, y * 20.0),
            )
        }),
    }
    c.into_texture()
}

/// The central 24 x 24 m ground: a paved plaza and a car park with markings, a grass
/// strip and a sidewalk, with patches, cracks, stains and manholes.
pub(super) fn centre_ground(seed: u64, glyphs: &Glyphs) -> Texture {
    let mut r = tx::rng(seed, 1);
    let half = 12.0;
    let mut c = Canvas::new(2048, 2048, 2.0 * half, 2.0 * half);
    let tile = tx::vpick(&mut r, &[0xb0aca4, 0xa89c8c, 0x9c9ca0], 0.05);
    let tile2 = tx::vpick(&mut r, &[0x8a6a5a, 0x6a6a70, 0xc0b8a8], 0.05);
    let s = seed;
    let texel = c.texel();
    c.shade(|x, y| {
        let (wx, wy) = (x - half, y - half);
        let zone = tx::fbm(s ^ 1, wx * 0.05, wy * 0.05, 2);
        if wy > 7.0 + 0.6 * (zone as f64 - 0.5) {
            return tx::grass(s ^ 2, wx, wy);
        }
        if wy > 5.0 {
            // Sidewalk of square tiles.
            let (i, j) = ((wx / 0.3).floor() as i64, (wy / 0.3).floor() as i64);
            let sd = tx::band_sd((wx / 0.3).rem_euclid(1.0) * 0.3, 0.009, 0.3).min(tx::band_sd(
                (wy / 0.3).rem_euclid(1.0) * 0.3,
                0.009,
                0.3,
            ));
            let base = if tx::hash2(s ^ 3, i, j).is_multiple_of(7) {
                tile2
            } else {
                tile
            };
            return tx::joint(
                scale(base, 0.85 + 0.3 * tx::unit(s ^ 4, i, j)),
                srgb(0x5a5856),
                sd,
                texel,
            );
        }
        if wx < -4.5 {
            // Herringbone-ish pavers.
            let j = (wy / 0.1).floor() as i64;
            let shift = if j & 1 == 0 { 0.0 } else { 0.1 };
            let i = ((wx + shift) / 0.2).floor() as i64;
            let sd = tx::band_sd(((wx + shift) / 0.2).rem_euclid(1.0) * 0.2, 0.012, 0.2)
                .min(tx::band_sd((wy / 0.1).rem_euclid(1.0) * 0.1, 0.01, 0.1));
            return tx::joint(
                scale(tile2, 0.75 + 0.45 * tx::unit(s ^ 5, i, j)),
                srgb(0x4a4642),
                sd,
                texel,
            );
        }
        let a = tx::asphalt(s ^ 6, wx, wy);
        let patch = tx::fbm(s ^ 7, wx * 0.3, wy * 0.3, 3);
        if patch > 0.66 { scale(a, 0.75) } else { a }
    });
    // Parking bays: white lines every 2.5 m along y = -9 .. -4 and 0 .. 4.5 (metres from
    // the centre), offset so that no two views see the same arrangement.
    let white = srgb(0xe8e8e0);
    for row in [(-9.5, -4.5), (-0.5, 4.5)] {
        let mut x = -4.0 + r.gen_range(0.0..1.0);
        while x < half - 0.5 {
            let fade = r.gen_range(0.5..0.95);
            c.segment(
                (x + half, row.0 + half),
                (x + half, row.1 + half),
                0.1,
                white,
                fade,
            );
            if r.gen_bool(0.25) {
                let gi = r.gen_range(0..glyphs.len());
                glyphs.draw(
                    &mut c,
                    gi,
                    x + half + 0.8,
                    row.0 + half + 0.6,
                    0.8,
                    0.12,
                    0.0,
                    white,
                );
            }
            x += r.gen_range(2.4..2.7);
        }
    }
    c.segment(
        (-4.5 + half, -2.5 + half),
        (half, -2.5 + half),
        0.12,
        srgb(0xe0b020),
        0.9,
    );
    for _ in 0..6 {
        let (mx, my) = (r.gen_range(1.0..23.0), r.gen_range(1.0..17.0));
        let rad = r.gen_range(0.3..0.36);
        tx::manhole(&mut c, &mut r, glyphs, mx, my, rad);
    }
    for _ in 0..40 {
        let (cx, cy) = (r.gen_range(0.5..23.5), r.gen_range(0.5..23.5));
        let (ax, ay) = (r.gen_range(0.2..1.4), r.gen_range(0.2..1.0));
        let k = r.gen_range(0.1..0.35);
        let s2: u64 = r.r#gen();
        c.region(cx - ax, cy - ay, cx + ax, cy + ay, |x, y, o| {
            let d = ((x - cx) / ax).powi(2) + ((y - cy) / ay).powi(2);
            if d < 0.4 + 0.8 * tx::fbm(s2, x * 2.0, y * 2.0, 4) as f64 {
                scale(o, 1.0 - k)
            } else {
                o
            }
        });
    }
    for _ in 0..70 {
        let mut p = (r.gen_range(0.5..23.5), r.gen_range(0.5..23.5));
        let mut a: f64 = r.gen_range(0.0..std::f64::consts::TAU);
        let mut pts = vec![p];
        for _ in 0..r.gen_range(3..14) {
            a += r.gen_range(-0.7..0.7);
            let l = r.gen_range(0.05..0.4);
            p = (p.0 + l * a.cos(), p.1 + l * a.sin());
            pts.push(p);
        }
        c.polyline(&pts, 0.015, srgb(0x1e1e1e), 0.8);
    }
    c.into_texture()
}

pub(super) fn outer_ground(seed: u64, w: f64, h: f64, x0: f64, y0: f64) -> Texture {
    let mut c = Canvas::with_density(w, h, 9.0);
    c.shade(|x, y| {
        let (wx, wy) = (x + x0, y + y0);
        let z = tx::fbm(seed, wx * 0.03, wy * 0.03, 3);
        let road = (wx.abs() - 16.0).abs() < 3.5 || (wy.abs() - 16.0).abs() < 3.5;
        if road {
            tx::asphalt(seed ^ 1, wx, wy)
        } else if z > 0.5 {
            tx::grass(seed ^ 2, wx, wy)
        } else {
            scale(tx::soil(seed ^ 3, wx, wy), 1.3)
        }
    });
    c.into_texture()
}

pub(super) fn car_texture(seed: u64, w: f64, h: f64, side: bool) -> Texture {
    let mut r = tx::rng(seed, 2);
    let paint = tx::hsv(
        r.gen_range(0.0..1.0),
        r.gen_range(0.0..0.8),
        r.gen_range(0.2..0.9),
    );
    let mut c = Canvas::with_density(w, h, 60.0);
    c.shade(|x, y| scale(paint, 0.9 + 0.2 * tx::fbm(seed, x * 2.0, y * 2.0, 2)));
    let glass = srgb(0x2a3440);
    if side {
        c.fill(0.2 * w, 0.62 * h, 0.8 * w, 0.92 * h, glass);
        c.fill(0.49 * w, 0.62 * h, 0.51 * w, 0.92 * h, scale(paint, 0.6));
        for wx in [0.2 * w, 0.8 * w] {
            c.disc(wx, 0.18 * h, 0.3, srgb(0x141414));
            c.disc(wx, 0.18 * h, 0.15, srgb(0x9a9a9a));
        }
    } else {
        c.fill(0.1 * w, 0.6 * h, 0.9 * w, 0.9 * h, glass);
        c.disc(0.15 * w, 0.4 * h, 0.08, srgb(0xf0f0d0));
        c.disc(0.85 * w, 0.4 * h, 0.08, srgb(0xf0f0d0));
        c.fill(0.35 * w, 0.15 * h, 0.65 * w, 0.27 * h, srgb(0xf0f0f0));
    }
    c.into_texture()
}
