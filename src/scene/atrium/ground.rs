//! The courtyard's ground texture: paving, lawn, gravel, paths, markings and manholes.

use rand::Rng;

use super::SIZE;
use super::layout::{FOUNTAIN, GRAVEL, LAWN, PLAZA_RADIUS, ROOF_X};
use crate::scene::Texture;
use crate::scene::texture::{self as tx, Canvas, Glyphs, Rgb, lerp, scale, srgb, vary};

pub(super) fn ground(seed: u64, glyphs: &Glyphs) -> Texture {
    let mut r = tx::rng(seed, 0x6d);
    let mut c = Canvas::new(2048, 2048, SIZE[0], SIZE[1]);
    // Palettes.
    let slab_tones: Vec<Rgb> = (0..3)
        .map(|_| {
            tx::vpick(
                &mut r,
                &[0xb8b4aa, 0xc9bfa8, 0xa8a49c, 0xc4b4a4, 0xb0a898],
                0.05,
            )
        })
        .collect();
    let accent = tx::vpick(&mut r, &[0x6e6a66, 0x8a5a4a, 0x5a6470], 0.05);
    let accent_rows: Vec<i64> = {
        let mut v = Vec::new();
        let mut k = r.gen_range(3..8);
        while k < 100 {
            v.push(k);
            k += r.gen_range(6..14);
        }
        v
    };
    let sett = vary(&mut r, srgb(0x5a5856), 0.1);
    let brick_path = tx::vpick(&mut r, &[0x9a5040, 0x8a6a5a, 0xa07050], 0.06);
    let (tile_a, tile_b) = if r.gen_bool(0.5) {
        (srgb(0xa8704e), srgb(0xd0c4ac))
    } else {
        (srgb(0x7a7a76), srgb(0xc8c6c0))
    };
    let tile_c = tx::vpick(&mut r, &[0x5a6a7a, 0x8a5a3a, 0xe8e0d0], 0.05);
    let plaza_dark = vary(&mut r, srgb(0x4a4a4c), 0.05);
    let plaza_light = vary(&mut r, srgb(0xbab4a8), 0.05);
    let plaza_red = vary(&mut r, srgb(0x8a4a3e), 0.05);
    let s = seed;
    let [fx, fy] = FOUNTAIN;
    let texel = c.texel();
    let zone = move |x: f64, y: f64| -> Rgb {
        let in_rect = |rc: [f64; 4]| x >= rc[0] && x < rc[2] && y >= rc[1] && y < rc[3];
        // Under the east arcade: a chequer of tiles.
        if x >= ROOF_X - 0.3 {
            let (i, j) = ((x / 0.5).floor() as i64, (y / 0.5).floor() as i64);
            let (u, v) = ((x / 0.5).fract() * 0.5, (y / 0.5).fract() * 0.5);
            let sd = tx::band_sd(u, 0.006, 0.5).min(tx::band_sd(v, 0.006, 0.5));
            let h = tx::hash2(s ^ 1, i, j);
            let base = if (i + j) & 1 == 0 { tile_a } else { tile_b };
            // A few tiles replaced by odd ones, some cracked.
            let base = if h.is_multiple_of(41) { tile_c } else { base };
            let k = 0.82 + 0.3 * ((h >> 8 & 0xFFFF) as f32 / 65536.0);
            let wear = 1.0 - 0.15 * tx::fbm(s ^ 2, x * 0.4, y * 0.4, 3);
            let c = scale(
                base,
                k * wear * (0.92 + 0.16 * tx::value(s ^ 3, x * 30.0, y * 30.0)),
            );
            return tx::joint(c, srgb(0x8a8680), sd, texel);
        }
        // Basketweave brick paths to the north, south and west doors.
        let path = in_rect([16.0, fy + PLAZA_RADIUS - 0.3, 18.0, 34.8])
            || in_rect([16.0, 1.2, 18.0, fy - PLAZA_RADIUS + 0.3])
            || in_rect([1.2, 16.5, fx - PLAZA_RADIUS + 0.3, 18.5]);
        let dx = x - fx;
        let dy = y - fy;
        let d = (dx * dx + dy * dy).sqrt();
        if d < PLAZA_RADIUS {
            // Rings of setts around the fountain with a rose of darker and red wedges.
            if d > PLAZA_RADIUS - 0.3 {
                let a = dy.atan2(dx);
                let q = a * PLAZA_RADIUS / 0.5;
                let seg = q.floor() as i64;
                let sd = tx::band_sd(q.fract() * 0.5, 0.01, 0.5);
                let c = scale(srgb(0x9c9a94), 0.9 + 0.2 * tx::unit(s ^ 4, seg, 0));
                return tx::joint(c, srgb(0x606060), sd, texel);
            }
            let ring = (d / 0.14).floor() as i64;
            let a = dy.atan2(dx) + std::f64::consts::PI;
            let circ = d * 0.14f64.recip();
            let q = a * circ / (0.16 / 0.14) + ring as f64 * 0.37;
            let seg = q.floor() as i64;
            let sd = tx::band_sd((d / 0.14).fract() * 0.14, 0.011, 0.14).min(tx::band_sd(
                q.fract() * 0.16,
                0.012,
                0.16,
            ));
            let wedge = ((a / (std::f64::consts::PI / 8.0)).floor() as i64) & 1;
            let band = ring % 9;
            let base = if band < 2 {
                plaza_dark
            } else if wedge == 0 && ring % 18 > 10 {
                plaza_red
            } else {
                plaza_light
            };
            let k = 0.82 + 0.3 * tx::unit(s ^ 5, seg, ring);
            let c = scale(
                base,
                k * (0.92 + 0.16 * tx::value(s ^ 6, x * 20.0, y * 20.0)),
            );
            return tx::joint(c, srgb(0x4a4844), sd, texel);
        }
        if path {
            let (i, j) = ((x / 0.2).floor() as i64, (y / 0.2).floor() as i64);
            let (u, v) = ((x / 0.2).fract(), (y / 0.2).fract());
            let (along, across) = if (i + j) & 1 == 0 { (u, v) } else { (v, u) };
            let half = (across * 2.0).floor() as i64;
            let sd = tx::band_sd((across * 2.0).fract() * 0.1, 0.007, 0.1).min(tx::band_sd(
                along * 0.2,
                0.007,
                0.2,
            ));
            let k = 0.78 + 0.4 * tx::unit(s ^ 7, i * 2 + half, j);
            let c = scale(
                brick_path,
                k * (0.92 + 0.16 * tx::value(s ^ 8, x * 25.0, y * 25.0)),
            );
            return tx::joint(c, srgb(0x6a645c), sd, texel);
        }
        if in_rect(LAWN) {
            let e = (x - LAWN[0])
                .min(LAWN[2] - x)
                .min(y - LAWN[1])
                .min(LAWN[3] - y);
            if e < 0.12 {
                return tx::concrete(s ^ 9, x, y, srgb(0xa8a6a0));
            }
            return tx::grass(s ^ 10, x, y);
        }
        if in_rect(GRAVEL) {
            let e = (x - GRAVEL[0])
                .min(GRAVEL[2] - x)
                .min(y - GRAVEL[1])
                .min(GRAVEL[3] - y);
            if e < 0.03 {
                return srgb(0x3a3430);
            }
            return tx::gravel(s ^ 11, x, y);
        }
        // A band of small setts along the walls.
        let wall_d = x.min(y).min(SIZE[1] - y);
        if wall_d < 1.2 {
            let (i, j) = ((x / 0.1).floor() as i64, (y / 0.1).floor() as i64);
            let (u, v) = ((x / 0.1).fract() * 0.1, (y / 0.1).fract() * 0.1);
            let sd = tx::band_sd(u, 0.01, 0.1).min(tx::band_sd(v, 0.01, 0.1));
            let k = 0.7 + 0.6 * tx::unit(s ^ 12, i, j);
            let c = scale(
                sett,
                k * (0.9 + 0.2 * tx::value(s ^ 13, x * 30.0, y * 30.0)),
            );
            return tx::joint(c, srgb(0x3c3a38), sd, texel);
        }
        // Large slabs in running bond.
        let row = (y / 0.4).floor() as i64;
        let off = if row & 1 == 0 { 0.0 } else { 0.3 };
        let col = ((x + off) / 0.6).floor() as i64;
        let (u, v) = (((x + off) / 0.6).fract() * 0.6, (y / 0.4).fract() * 0.4);
        let sd = tx::band_sd(u, 0.008, 0.6).min(tx::band_sd(v, 0.008, 0.4));
        let h = tx::hash2(s ^ 14, col, row);
        let mut base = slab_tones[(h % 3) as usize];
        if accent_rows.contains(&row) || (h >> 8).is_multiple_of(53) {
            base = accent;
        }
        if (h >> 16).is_multiple_of(61) {
            base = scale(base, 1.25); // a replaced, newer slab
        }
        let k = 0.88 + 0.24 * (((h >> 24) & 0xFFFF) as f32 / 65536.0);
        let grain = tx::fbm(s ^ h, x * 5.0, y * 5.0, 3) - 0.5;
        let speck = tx::unit(s ^ 15, (x * 60.0) as i64, (y * 60.0) as i64);
        let sp = if speck > 0.97 {
            0.8
        } else if speck < 0.03 {
            1.15
        } else {
            1.0
        };
        tx::joint(
            scale(base, k * (1.0 + 0.2 * grain) * sp),
            srgb(0x6e6a64),
            sd,
            texel,
        )
    };
    c.shade(zone);

    // Linear drains along the south and west setts, and square gullies.
    for (a, b) in [((1.2, 1.2), (ROOF_X - 0.3, 1.2)), ((1.2, 1.2), (1.2, 34.8))] {
        let (x0, y0, x1, y1) = (a.0 - 0.07, a.1 - 0.07, b.0 + 0.07, b.1 + 0.07);
        c.region(x0, y0, x1, y1, |x, y, _| {
            let along = if x1 - x0 > y1 - y0 { x } else { y };
            if (along / 0.05).fract() < 0.45 {
                srgb(0x1a1a1a)
            } else {
                srgb(0x6a6864)
            }
        });
    }
    for (gx, gy) in [
        (10.0, 10.0),
        (24.5, 24.5),
        (26.0, 10.5),
        (9.5, 26.0),
        (29.0, 20.0),
    ] {
        c.region(gx - 0.2, gy - 0.2, gx + 0.2, gy + 0.2, |x, y, _| {
            let e = (x - gx).abs().max((y - gy).abs());
            if e > 0.17 {
                srgb(0x5a5854)
            } else if ((x - gx + 0.2) / 0.04).fract() < 0.5 {
                srgb(0x141414)
            } else {
                srgb(0x4a4846)
            }
        });
    }
    for (mx, my) in [
        (6.5, 6.5),
        (24.5, 8.0),
        (26.0, 27.5),
        (12.5, 31.0),
        (31.5, 20.0),
        (36.5, 12.0),
    ] {
        let rad = r.gen_range(0.3..0.36);
        let (mx, my) = (mx + r.gen_range(-0.2..0.2), my + r.gen_range(-0.2..0.2));
        tx::manhole(&mut c, &mut r, glyphs, mx, my, rad);
    }
    // A yellow hatched no-parking box by the kiosk and painted glyphs in it.
    let yellow = srgb(0xe0b020);
    let (hx0, hy0, hx1, hy1) = (24.5, 31.6, 29.5, 34.4);
    c.region(hx0, hy0, hx1, hy1, |x, y, o| {
        let e = (x - hx0).min(hx1 - x).min(y - hy0).min(hy1 - y);
        if e < 0.1 || ((x + y) / 0.5).fract() < 0.25 {
            lerp(o, yellow, 0.85)
        } else {
            o
        }
    });
    // Tactile paving along the arcade's edge.
    c.region(ROOF_X - 0.7, 1.2, ROOF_X - 0.4, 34.8, |x, y, _| {
        let (u, v) = ((x / 0.05).fract() - 0.5, (y / 0.05).fract() - 0.5);
        let dot = u * u + v * v < 0.09;
        scale(srgb(0xd8b030), if dot { 1.2 } else { 0.85 })
    });
    // A white arrow and a painted word on the south path, a hopscotch by the lawn.
    let white = srgb(0xe8e8e2);
    c.segment((16.4, 8.0), (16.4, 10.0), 0.08, white, 0.9);
    c.segment((16.4, 10.0), (16.1, 9.6), 0.08, white, 0.9);
    c.segment((16.4, 10.0), (16.7, 9.6), 0.08, white, 0.9);
    glyphs.line(&mut c, &mut r, 26.0, 29.0, 31.7, 0.5, 0.14, white);
    for k in 0..8 {
        let (x0, y0) = (
            4.2 + if k % 3 == 1 { 0.45 } else { 0.0 },
            25.0 + k as f64 * 0.5,
        );
        for (a, b) in [
            ((x0, y0), (x0 + 0.45, y0)),
            ((x0, y0), (x0, y0 + 0.45)),
            ((x0 + 0.45, y0), (x0 + 0.45, y0 + 0.45)),
            ((x0, y0 + 0.45), (x0 + 0.45, y0 + 0.45)),
        ] {
            c.segment(a, b, 0.03, white, 0.7);
        }
        let gi = r.gen_range(0..glyphs.len());
        glyphs.draw(&mut c, gi, x0 + 0.12, y0 + 0.1, 0.25, 0.12, 0.0, white);
    }
    // A bronze compass rose inlay.
    let (rx, ry) = (26.5, 4.5);
    c.ring(rx, ry, 0.95, 1.05, srgb(0x8a6a30), 1.0);
    for k in 0..8 {
        let a = k as f64 * std::f64::consts::FRAC_PI_4;
        let len = if k % 2 == 0 { 0.95 } else { 0.55 };
        c.segment(
            (rx, ry),
            (rx + len * a.cos(), ry + len * a.sin()),
            if k % 2 == 0 { 0.12 } else { 0.07 },
            srgb(0xa07c3c),
            1.0,
        );
    }
    // Stains, leaves, cracks and gum.
    for _ in 0..45 {
        let (cx, cy) = (r.gen_range(1.0..38.0), r.gen_range(1.0..35.0));
        let (ax, ay) = (r.gen_range(0.2..1.5), r.gen_range(0.2..1.2));
        let k = r.gen_range(0.1..0.35);
        let s2: u64 = r.r#gen();
        c.region(cx - ax, cy - ay, cx + ax, cy + ay, |x, y, o| {
            let d = ((x - cx) / ax).powi(2) + ((y - cy) / ay).powi(2);
            let n = tx::fbm(s2, x * 2.0, y * 2.0, 4) as f64;
            if d < 0.4 + 0.8 * n {
                scale(o, 1.0 - k)
            } else {
                o
            }
        });
    }
    for _ in 0..400 {
        let (cx, cy) = (
            r.gen_range(LAWN[0] - 2.5..LAWN[2] + 2.5),
            r.gen_range(LAWN[1] - 2.5..LAWN[3] + 2.5),
        );
        let col = tx::hsv(
            r.gen_range(0.04..0.14),
            r.gen_range(0.5..0.9),
            r.gen_range(0.35..0.8),
        );
        let a: f64 = r.gen_range(0.0..std::f64::consts::PI);
        let l = r.gen_range(0.03..0.07);
        c.segment(
            (cx, cy),
            (cx + l * a.cos(), cy + l * a.sin()),
            0.035,
            col,
            1.0,
        );
    }
    for _ in 0..60 {
        let mut p = (r.gen_range(1.0..38.0), r.gen_range(1.0..35.0));
        let mut a: f64 = r.gen_range(0.0..std::f64::consts::TAU);
        let mut pts = vec![p];
        for _ in 0..r.gen_range(3..12) {
            a += r.gen_range(-0.7..0.7);
            let l = r.gen_range(0.05..0.3);
            p = (p.0 + l * a.cos(), p.1 + l * a.sin());
            pts.push(p);
        }
        c.polyline(&pts, 0.012, srgb(0x2a2826), 0.7);
    }
    let gs = seed ^ 0x77;
    c.map(|x, y, o| {
        let g = tx::unit(gs, (x * 30.0) as i64, (y * 30.0) as i64);
        let o = if g > 0.9992 {
            srgb(0x9a9a96)
        } else if g < 0.0006 {
            srgb(0x2a2a2a)
        } else {
            o
        };
        scale(o, 1.0 + 0.14 * (tx::fbm(gs ^ 1, x * 0.1, y * 0.1, 3) - 0.5))
    });
    c.into_texture()
}
