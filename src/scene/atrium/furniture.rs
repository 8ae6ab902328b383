//! Textures of the pillars, beams, roof, facade relief, fountain, kiosk and street
//! furniture that `build` places.

use rand::Rng;

use crate::scene::Texture;
use crate::scene::texture::{self as tx, Ashlar, Canvas, Glyphs, Rgb, lerp, scale, srgb};

pub(super) fn pillar_face(
    seed: u64,
    glyphs: &Glyphs,
    w: f64,
    h: f64,
    stone: Rgb,
    number: Option<usize>,
) -> Texture {
    let mut r = tx::rng(seed, 0x9a);
    let mut c = Canvas::new(64, (64.0 * h / w).round() as usize, w, h);
    let ash = Ashlar {
        courses: courses_for(&mut r, h, w),
        stone,
        joint_colour: scale(stone, 0.55),
        joint: 0.01,
    };
    c.shade(|x, y| ash.at(seed, x, y, 0.01));
    // Base and capital.
    let base_h = 0.35;
    c.region(0.0, 0.0, w, base_h, |x, y, _| {
        tx::concrete(seed ^ 1, x, y, scale(stone, 0.75))
    });
    c.bevel(0.0, 0.0, w, base_h, 0.03, true);
    c.region(0.0, h - 0.35, w, h, |x, y, _| {
        tx::plaster(seed ^ 2, x, y, lerp(stone, srgb(0xf0ece0), 0.3))
    });
    c.bevel(0.0, h - 0.35, w, h - 0.2, 0.02, true);
    c.bevel(0.0, h - 0.2, w, h, 0.02, true);
    if let Some(n) = number {
        c.fill(0.1 * w, 2.3, 0.9 * w, 2.3 + 0.7 * w, srgb(0x1e3a6a));
        glyphs.draw(
            &mut c,
            n,
            0.25 * w,
            2.3 + 0.12 * w,
            0.5 * w,
            0.16,
            0.0,
            srgb(0xf0f0f0),
        );
    }
    match r.gen_range(0..6) {
        0 => tx::poster(
            &mut c,
            &mut r,
            glyphs,
            0.06 * w,
            1.2,
            0.88 * w,
            1.1 * w * 1.4,
        ),
        1 => tx::graffiti(&mut c, &mut r, glyphs, 0.0, 0.4, w, 0.9),
        2 => {
            for _ in 0..r.gen_range(3..9) {
                let (sx, sy) = (r.gen_range(0.0..w - 0.1), r.gen_range(0.8..2.2));
                let col = tx::bright(&mut r);
                c.fill(
                    sx,
                    sy,
                    sx + r.gen_range(0.05..0.12),
                    sy + r.gen_range(0.04..0.1),
                    col,
                );
            }
        }
        3 => {
            c.fill(0.2 * w, 1.6, 0.8 * w, 1.6 + 0.6 * w, srgb(0xc02020));
            let gi = r.gen_range(0..glyphs.len());
            glyphs.draw(
                &mut c,
                gi,
                0.32 * w,
                1.6 + 0.1 * w,
                0.4 * w,
                0.18,
                0.0,
                srgb(0xf8f8f8),
            );
        }
        _ => {}
    }
    tx::streaks(
        &mut c,
        seed ^ 3,
        0.0,
        w,
        h - 0.35,
        r.gen_range(0.3..1.5),
        0.25,
    );
    c.map(|x, y, o| {
        let t = (1.0 - y / 0.6).max(0.0) as f32;
        scale(
            o,
            (1.0 - 0.3 * t * tx::fbm(seed ^ 4, x * 5.0, y * 5.0, 2))
                * (1.0 + 0.08 * (tx::value(seed ^ 5, x * 50.0, y * 50.0) - 0.5)),
        )
    });
    c.into_texture()
}

fn courses_for(r: &mut impl Rng, h: f64, w: f64) -> Vec<(f64, f64, Vec<f64>)> {
    let mut v = Vec::new();
    let mut y = 0.0;
    while y < h {
        let ch = r.gen_range(0.35..0.55);
        let split = if r.gen_bool(0.3) {
            vec![-0.01, r.gen_range(0.3..0.7) * w, w + 0.01]
        } else {
            vec![-0.01, w + 0.01]
        };
        v.push((y, y + ch, split));
        y += ch;
    }
    v
}

/// A plain material texture of the given size in metres.
pub(super) fn material(
    seed: u64,
    w: f64,
    h: f64,
    density: f64,
    f: impl Fn(u64, f64, f64) -> Rgb + Sync,
) -> Texture {
    let mut c = Canvas::with_density(w, h, density);
    c.shade(|x, y| f(seed, x, y));
    c.into_texture()
}

pub(super) fn balcony_front(seed: u64, w: f64, kind: u32, wall: Rgb, frame: Rgb) -> Texture {
    let mut c = Canvas::with_density(w, 1.0, 60.0);
    match kind {
        0 => {
            // Solid masonry parapet.
            c.shade(|x, y| tx::plaster(seed, x, y, lerp(wall, srgb(0xf0ece4), 0.3)));
            c.bevel(0.0, 0.88, w, 1.0, 0.03, true);
            tx::streaks(&mut c, seed ^ 1, 0.0, w, 0.88, 0.6, 0.3);
        }
        1 => {
            // Frosted glass in a metal frame.
            c.shade(|x, y| {
                scale(
                    lerp(srgb(0x8aa0b0), srgb(0xd0dce4), y as f32),
                    0.8 + 0.3 * tx::fbm(seed, x * 2.0, y * 2.0, 2),
                )
            });
            c.fill(0.0, 0.92, w, 1.0, frame);
            c.fill(0.0, 0.0, w, 0.05, frame);
            let mut x = 0.0;
            while x <= w {
                c.fill(x - 0.02, 0.0, x + 0.02, 1.0, frame);
                x += 0.9;
            }
        }
        _ => {
            // Painted metal sheet with perforations.
            let col = scale(frame, 0.9);
            c.shade(|x, y| {
                let hole =
                    ((x / 0.04).fract() - 0.5).powi(2) + ((y / 0.04).fract() - 0.5).powi(2) < 0.06;
                if hole {
                    scale(col, 0.3)
                } else {
                    scale(col, 0.9 + 0.2 * tx::value(seed, x * 20.0, y * 20.0))
                }
            });
            c.fill(0.0, 0.94, w, 1.0, scale(col, 0.7));
        }
    }
    c.into_texture()
}

pub(super) fn blade_sign(seed: u64, g: &Glyphs) -> Texture {
    let mut r = tx::rng(seed, 1);
    let mut c = Canvas::new(64, 80, 0.7, 0.9);
    let (bg, fg) = (
        tx::bright(&mut r),
        if r.gen_bool(0.5) {
            srgb(0xf8f8f4)
        } else {
            srgb(0x181818)
        },
    );
    c.fill(0.0, 0.0, 0.7, 0.9, bg);
    c.ring(0.35, 0.5, 0.22, 0.27, fg, 1.0);
    let gi = r.gen_range(0..g.len());
    g.draw(&mut c, gi, 0.26, 0.38, 0.24, 0.18, 0.0, fg);
    g.word_centred(&mut c, &mut r, 3, 0.35, 0.08, 0.12, 0.18, fg);
    c.into_texture()
}

pub(super) fn cornice_texture(seed: u64, w: f64, h: f64, trim: Rgb) -> Texture {
    let mut c = Canvas::new(1024, 16, w, h);
    c.shade(|x, y| tx::plaster(seed, x, y, trim));
    c.bevel(0.0, 0.0, w, h, 0.05, true);
    c.region(0.0, 0.0, w, 0.3, |x, y, o| {
        scale(o, 1.0 - 0.2 * tx::fbm(seed ^ 1, x * 0.5, y, 3))
    });
    c.into_texture()
}

pub(super) fn beam_texture(
    seed: u64,
    w: f64,
    h: f64,
    stone: Rgb,
    g: &Glyphs,
    inscription: bool,
) -> Texture {
    let mut r = tx::rng(seed, 2);
    let mut c = Canvas::new(2048, ((2048.0 * h / w).round() as usize).max(8), w, h);
    let ash = Ashlar::new(&mut r, w, h, (h, h), (1.2, 2.5), stone, scale(stone, 0.6));
    c.shade(|x, y| ash.at(seed, x, y, 0.01));
    c.bevel(0.0, 0.0, w, h, 0.03, true);
    if inscription {
        let ink = scale(stone, 0.4);
        let mut x = 1.0;
        while x < w - 6.0 {
            let n = r.gen_range(4..12);
            let width =
                g.word_centred(&mut c, &mut r, n, x + n as f64 * 0.2, 0.17, 0.28, 0.14, ink);
            x += width + r.gen_range(1.0..5.0);
        }
    }
    tx::streaks(&mut c, seed ^ 1, 0.0, w, h, 0.3, 0.2);
    c.into_texture()
}

pub(super) fn roof_top(seed: u64, w: f64, h: f64) -> Texture {
    let mut r = tx::rng(seed, 3);
    let mut c = Canvas::new(128, 1024, w, h);
    c.shade(|x, y| scale(tx::gravel(seed, x * 0.5, y * 0.5), 0.8));
    let mut y = 2.0;
    while y < h - 3.0 {
        let (x0, x1) = (r.gen_range(0.8..1.5), r.gen_range(3.5..4.4));
        c.fill(x0, y, x1, y + 1.4, srgb(0x2a3440));
        c.bevel(x0, y, x1, y + 1.4, 0.06, true);
        y += r.gen_range(4.0..7.0);
    }
    c.fill(0.0, 0.0, 0.15, h, srgb(0x8a8a86));
    c.into_texture()
}

pub(super) fn ceiling(seed: u64, w: f64, h: f64, stone: Rgb) -> Texture {
    let mut c = Canvas::new(160, 1024, w, h);
    let plaster = lerp(stone, srgb(0xf0ece4), 0.6);
    c.shade(|x, y| tx::plaster(seed, x, y, plaster));
    // Beams over the pillars, lamps between them.
    for i in 0..=9 {
        let y = 3.0 + i as f64 * 3.75 - 3.75;
        c.region(0.0, y - 0.3, w, y + 0.3, |xx, yy, _| {
            scale(tx::concrete(seed ^ 1, xx, yy, stone), 0.8)
        });
        if i < 9 {
            let ly = y + 3.75 * 0.5 + 0.3;
            c.disc(2.6, ly, 0.22, srgb(0x303030));
            c.disc(2.6, ly, 0.17, [1.0, 0.97, 0.85]);
        }
    }
    c.map(|x, y, o| {
        scale(
            o,
            1.0 - 0.25 * ((tx::fbm(seed ^ 2, x * 0.6, y * 0.6, 3) - 0.6) * 3.0).clamp(0.0, 1.0),
        )
    });
    c.into_texture()
}

pub(super) fn water_texture(seed: u64, w: f64, h: f64, stone: Rgb) -> Texture {
    let mut c = Canvas::new(256, 256, w, h);
    let (cx, cy) = (0.5 * w, 0.5 * h);
    c.shade(|x, y| {
        let rim = x.min(w - x).min(y).min(h - y);
        if rim < 0.25 {
            return tx::concrete(seed, x, y, stone);
        }
        let d = ((x - cx).powi(2) + (y - cy).powi(2)).sqrt();
        let ripple = ((d * 14.0 - tx::fbm(seed ^ 1, x * 1.5, y * 1.5, 3) as f64 * 8.0).sin() * 0.5
            + 0.5) as f32;
        let deep = lerp(
            srgb(0x1a4a5a),
            srgb(0x4a8a9a),
            ripple * 0.6 + 0.4 * tx::fbm(seed ^ 2, x * 3.0, y * 3.0, 3),
        );
        let coin = tx::unit(seed ^ 3, (x * 40.0) as i64, (y * 40.0) as i64) > 0.995;
        if coin { srgb(0xb08a30) } else { deep }
    });
    c.into_texture()
}

pub(super) fn kiosk_side(seed: u64, g: &Glyphs, w: f64, h: f64, front: bool) -> Texture {
    let mut r = tx::rng(seed, 4);
    let mut c = Canvas::new(256, ((256.0 * h / w).round() as usize).max(8), w, h);
    let paint = tx::vpick(&mut r, &[0x2f5a3e, 0x6a2424, 0x2e4a6e, 0xd8c8a0], 0.05);
    c.shade(|x, y| {
        let plank = (x / 0.12).fract() < 0.06;
        scale(
            paint,
            if plank {
                0.6
            } else {
                0.9 + 0.2 * tx::fbm(seed, x * 4.0, y * 0.5, 2)
            },
        )
    });
    if front {
        // Serving hatch with goods and an awning stripe.
        let (x0, x1, y0, y1) = (0.4, w - 0.4, 1.0, 2.2);
        c.fill(x0, y0, x1, y1, srgb(0x2a2420));
        for s in 0..3 {
            let y = y0 + 0.1 + s as f64 * 0.38;
            let mut x = x0 + 0.05;
            while x < x1 - 0.12 {
                let gw = r.gen_range(0.06..0.15);
                let col = tx::bright(&mut r);
                c.fill(x, y, x + gw, y + r.gen_range(0.1..0.3), col);
                x += gw + 0.03;
            }
        }
        c.fill(x0 - 0.05, y0 - 0.1, x1 + 0.05, y0, srgb(0xc0c0b8));
        let (a, bcol) = (tx::bright(&mut r), srgb(0xf4f4f0));
        c.region(0.0, y1, w, y1 + 0.35, |x, _, _| {
            if ((x / 0.25).floor() as i64) & 1 == 0 {
                a
            } else {
                bcol
            }
        });
    } else if r.gen_bool(0.5) {
        tx::poster(&mut c, &mut r, g, 0.3, 0.6, w - 0.6, (w - 0.6) * 0.7);
    } else {
        c.fill(0.5, 0.0, 1.3, 2.1, scale(paint, 0.7));
        c.bevel(0.5, 0.0, 1.3, 2.1, 0.03, true);
        tx::graffiti(&mut c, &mut r, g, 1.4, 0.3, (w - 1.5).max(0.3), 1.0);
    }
    c.into_texture()
}

pub(super) fn info_board(seed: u64, g: &Glyphs, w: f64, h: f64, map: bool) -> Texture {
    let mut r = tx::rng(seed, 5);
    let mut c = Canvas::new(128, 160, w, h);
    c.shade(|x, y| {
        scale(
            srgb(0x1e2a36),
            0.9 + 0.2 * tx::value(seed, x * 10.0, y * 10.0),
        )
    });
    if map {
        let (x0, y0, x1, y1) = (0.1, 0.7, w - 0.1, 2.1);
        c.fill(x0, y0, x1, y1, srgb(0xf0ece0));
        for _ in 0..14 {
            let (bx, by) = (r.gen_range(x0..x1 - 0.2), r.gen_range(y0..y1 - 0.2));
            let col = tx::vpick(&mut r, &[0xd8c8a8, 0xa8c898, 0x98b8d8, 0xe8b8a8], 0.05);
            c.fill(
                bx,
                by,
                bx + r.gen_range(0.1..0.4),
                by + r.gen_range(0.1..0.3),
                col,
            );
        }
        for _ in 0..5 {
            let pts: Vec<(f64, f64)> = (0..4)
                .map(|_| (r.gen_range(x0..x1), r.gen_range(y0..y1)))
                .collect();
            c.polyline(&pts, 0.015, srgb(0xc03030), 1.0);
        }
        c.disc(0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.04, srgb(0xe02020));
        g.line(&mut c, &mut r, x0, x1, y1 + 0.05, 0.1, 0.18, srgb(0xf0f0f0));
    } else {
        tx::poster(&mut c, &mut r, g, 0.1, 0.8, 0.75, 1.1);
        tx::poster(&mut c, &mut r, g, 0.95, 0.9, 0.75, 1.0);
    }
    c.into_texture()
}
