//! The facades: `facade` paints one facade in a seeded style and says where its relief
//! (sills, balconies, canopies, blade signs, cornice) goes.

mod openings;
mod painter;
mod style;

use rand::Rng;

use crate::scene::Texture;
use crate::scene::texture::{self as tx, Bricks, Canvas, Glyphs, Rgb, lerp, scale, srgb};
use painter::Painter;
pub(super) use style::STONES;
use style::style;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Material {
    Plaster,
    Brick,
    Stone,
    Panels,
}

/// What a facade generator needs.
pub(crate) struct FacadeSpec {
    pub width: f64,
    pub height: f64,
    pub tex_w: usize,
    pub tex_h: usize,
    pub material: Material,
    pub seed: u64,
    /// Where the main door should be (metres from the facade's left edge).
    pub door_at: Option<f64>,
    /// Floors above the ground floor (None: the style decides).
    pub floors: Option<usize>,
}

/// Relief to build as geometry, in facade coordinates (x from the left edge, y up).
#[derive(Debug, Clone, Default)]
pub(crate) struct FacadeRelief {
    /// Window sills: x0, x1, top y.
    pub sills: Vec<(f64, f64, f64)>,
    /// Balconies: x0, x1, floor y, depth.
    pub balconies: Vec<(f64, f64, f64, f64)>,
    /// Canopies over doors: x0, x1, y.
    pub canopies: Vec<(f64, f64, f64)>,
    /// Blade signs: x, bottom y.
    pub blades: Vec<(f64, f64)>,
    /// Cornice: bottom y, height.
    pub cornice: (f64, f64),
    /// Glass panes: x0, y0, x1, y1.
    pub panes: Vec<[f64; 4]>,
    pub wall: Rgb,
    pub trim: Rgb,
    pub frame: Rgb,
}

/// Paints one facade (see `FacadeSpec`) and says where its relief goes.
pub(crate) fn facade(spec: &FacadeSpec, glyphs: &Glyphs) -> (Texture, FacadeRelief) {
    let mut r = tx::rng(spec.seed, 0xfa);
    let st = style(spec.material, &mut r);
    let (w, h) = (spec.width, spec.height);
    let ground_h = r.gen_range(4.2..5.0);
    let parapet = r.gen_range(1.0..1.6);
    let floors = spec.floors.unwrap_or(if spec.material == Material::Stone {
        3
    } else {
        4
    });
    let floor_h = (h - ground_h - parapet) / floors as f64;
    let margin = r.gen_range(0.6..1.4);
    let pitch = match spec.material {
        Material::Stone => r.gen_range(3.4..4.0),
        Material::Panels => r.gen_range(2.4..3.0),
        _ => r.gen_range(2.9..3.5),
    };
    let nb = ((w - 2.0 * margin) / pitch).round().max(1.0) as usize;
    let bw = (w - 2.0 * margin) / nb as f64;
    let bay_edges: Vec<f64> = (0..=nb).map(|i| margin + i as f64 * bw).collect();
    let floor_lines: Vec<f64> = (0..=floors)
        .map(|f| ground_h + f as f64 * floor_h)
        .collect();
    let ww = bw
        * if spec.material == Material::Panels {
            r.gen_range(0.72..0.85)
        } else {
            r.gen_range(0.4..0.52)
        };
    let wh = floor_h
        * if spec.material == Material::Stone {
            r.gen_range(0.55..0.62)
        } else {
            r.gen_range(0.48..0.58)
        };
    let sill = if spec.material == Material::Panels {
        0.75
    } else {
        r.gen_range(0.85..1.0)
    };
    // Special bays: a stair tower (staggered small windows) and a blank bay with a mural
    // or a banner.
    let door_bay = spec
        .door_at
        .map(|d| (((d - margin) / bw).floor().clamp(0.0, nb as f64 - 1.0)) as usize);
    let inner =
        |r: &mut rand_xoshiro::Xoshiro256PlusPlus| if nb > 2 { r.gen_range(1..nb - 1) } else { 0 };
    let stair = r
        .gen_bool(0.6)
        .then(|| inner(&mut r))
        .filter(|b| Some(*b) != door_bay);
    let blank = r
        .gen_bool(0.6)
        .then(|| inner(&mut r))
        .filter(|b| Some(*b) != stair);
    let balcony_floor = st.balconies.then(|| r.gen_range(1..=floors.min(2)));
    let balcony_all = r.gen_bool(0.5);

    let canvas = Canvas::new(spec.tex_w, spec.tex_h, w, h);
    let mut p = Painter {
        c: canvas,
        r,
        g: glyphs,
        st: st.clone(),
        seed: spec.seed,
        taken: Vec::new(),
        panes: Vec::new(),
    };
    let mut relief = FacadeRelief {
        cornice: (h - parapet, 0.35),
        wall: st.wall,
        trim: st.trim,
        frame: st.frame,
        ..Default::default()
    };
    p.base(&floor_lines, &bay_edges);

    // Plaster: rusticated ground floor, repaint patches, plaster fallen off.
    if st.material == Material::Plaster {
        let seed = spec.seed ^ 0x21;
        let rust = scale(st.wall, 0.92);
        p.c.region(0.0, 0.0, w, ground_h, |x, y, _| {
            let groove = (y / 0.42).fract() < 0.06;
            if groove {
                scale(rust, 0.7)
            } else {
                tx::plaster(seed, x, y, rust)
            }
        });
        for _ in 0..p.r.gen_range(1..4) {
            let (x0, y0) = (p.r.gen_range(0.0..w - 3.0), p.r.gen_range(0.5..h - 4.0));
            let (pw, ph) = (p.r.gen_range(1.0..4.0), p.r.gen_range(1.0..3.5));
            let k = p.r.gen_range(0.9..1.1);
            p.c.darken(x0, y0, x0 + pw, y0 + ph, k);
        }
        let b = Bricks {
            length: 0.24,
            course: 0.08,
            joint: 0.012,
            brick: srgb(0x9b4a35),
            mortar: srgb(0xb8b0a0),
            dark: 0.05,
        };
        for _ in 0..p.r.gen_range(2..5) {
            let (cx, cy) = (p.r.gen_range(1.0..w - 1.0), p.r.gen_range(0.5..h - 2.0));
            let (rx, ry) = (p.r.gen_range(0.3..1.0), p.r.gen_range(0.2..0.7));
            let s: u64 = p.r.r#gen();
            p.c.region(cx - rx, cy - ry, cx + rx, cy + ry, |x, y, o| {
                let d = ((x - cx) / rx).powi(2) + ((y - cy) / ry).powi(2);
                let n = tx::fbm(s, x * 3.0, y * 3.0, 3) as f64;
                if d < 0.5 + 0.6 * n {
                    tx::brick(s, x, y, &b, 0.02)
                } else {
                    o
                }
            });
        }
    }
    // Cracks, everywhere but on panels (windows drawn later cover some).
    if st.material != Material::Panels {
        let crack_c = scale(st.wall, 0.45);
        for _ in 0..p.r.gen_range(15..35) {
            let (x, y) = (p.r.gen_range(0.2..w - 0.2), p.r.gen_range(0.3..h - 2.0));
            let len = p.r.gen_range(0.3..2.0);
            tx::crack(&mut p.c, &mut p.r, x, y, len, crack_c);
        }
    }
    // Plinth.
    let plinth_h = if st.material == Material::Panels {
        0.3
    } else {
        p.r.gen_range(0.35..0.6)
    };
    let plinth = st.plinth;
    let ps = spec.seed ^ 0x22;
    p.c.region(0.0, 0.0, w, plinth_h, |x, y, _| {
        tx::concrete(ps, x, y, plinth)
    });
    p.c.bevel(-1.0, 0.0, w + 1.0, plinth_h, 0.03, true);
    // String courses at the floor lines.
    if st.material != Material::Panels {
        let course_h = p.r.gen_range(0.12..0.25);
        for &fy in &floor_lines[..floors] {
            p.band(fy - 0.5 * course_h, fy + 0.5 * course_h, st.trim, true);
        }
    } else {
        // A dark ribbon between floors.
        for &fy in &floor_lines[..floors] {
            p.c.fill(0.0, fy - 0.04, w, fy + 0.04, scale(st.wall, 0.4));
        }
    }

    // Ground floor.
    let extra_doors: Vec<usize> = (0..p.r.gen_range(0..3))
        .map(|_| p.r.gen_range(0..nb))
        .collect();
    for b in 0..nb {
        let cx = margin + (b as f64 + 0.5) * bw;
        let is_door = Some(b) == door_bay || extra_doors.contains(&b);
        if Some(b) == blank {
            continue;
        }
        if is_door {
            let dw = p.r.gen_range(1.3f64..1.9).min(bw - 0.6);
            let dh = p.r.gen_range(2.4f64..2.9).min(ground_h - 1.0);
            p.door(cx - 0.5 * dw, cx + 0.5 * dw, dh, &mut relief);
            continue;
        }
        if st.arches {
            let aw = bw * p.r.gen_range(0.55..0.68);
            let rad = 0.5 * aw;
            let spring = ground_h - 0.55 - rad;
            let bottom = p.r.gen_range(0.4..0.7);
            let ring = 0.26;
            let voussoir = if st.material == Material::Brick {
                st.wall
            } else {
                st.trim
            };
            let seed = spec.seed ^ b as u64;
            p.c.region(
                cx - rad - ring,
                spring,
                cx + rad + ring,
                spring + rad + ring,
                |x, y, o| {
                    let d = ((x - cx).powi(2) + (y - spring).powi(2)).sqrt();
                    if d > rad && d < rad + ring {
                        let a = (y - spring).atan2(x - cx);
                        let seg = a * (rad + 0.13) / 0.22;
                        let joint = (seg.fract() < 0.08) || (d - rad) > ring - 0.02;
                        if joint {
                            scale(voussoir, 0.6)
                        } else {
                            scale(
                                tx::plaster(seed, x, y, voussoir),
                                0.95 + 0.1 * tx::unit(seed, seg as i64, 0),
                            )
                        }
                    } else {
                        o
                    }
                },
            );
            p.c.fill(
                cx - 0.14,
                spring + rad - 0.02,
                cx + 0.14,
                spring + rad + ring + 0.06,
                scale(voussoir, 1.1),
            );
            p.c.bevel(
                cx - 0.14,
                spring + rad - 0.02,
                cx + 0.14,
                spring + rad + ring + 0.06,
                0.02,
                true,
            );
            // The opening: shop window below, fanlight above.
            p.shop_window(cx - rad, bottom, cx + rad, spring);
            let frame = st.frame;
            let fan: u64 = p.r.r#gen();
            p.c.region(cx - rad, spring, cx + rad, spring + rad, |x, y, o| {
                let d = ((x - cx).powi(2) + (y - spring).powi(2)).sqrt();
                if d >= rad {
                    return o;
                }
                let a = (y - spring).atan2(x - cx);
                let spoke = ((a / (std::f64::consts::PI / 6.0)).fract() - 0.5).abs() * d < 0.025;
                if spoke || d < 0.3 * rad && d > 0.3 * rad - 0.04 || d > rad - 0.05 {
                    frame
                } else {
                    let t = (y - spring) / rad;
                    scale(
                        lerp(
                            srgb(0x303438),
                            srgb(0x98aabb),
                            (t as f32) * tx::fbm(fan, x, y, 2) * 1.5,
                        ),
                        0.8,
                    )
                }
            });
            p.taken
                .push([cx - rad - ring, 0.0, cx + rad + ring, spring + rad + ring]);
        } else {
            let sw = bw * p.r.gen_range(0.7..0.86);
            let (sy0, sy1) = (0.45, ground_h - 1.25);
            p.shop_window(cx - 0.5 * sw, sy0, cx + 0.5 * sw, sy1);
            // Fascia sign over the shop.
            let (bg, fg) = (
                tx::bright(&mut p.r),
                if p.r.gen_bool(0.5) {
                    srgb(0xf8f8f4)
                } else {
                    srgb(0x141414)
                },
            );
            if p.r.gen_bool(0.75) {
                tx::sign(
                    &mut p.c,
                    &mut p.r,
                    glyphs,
                    cx - 0.5 * bw + 0.1,
                    ground_h - 1.05,
                    bw - 0.2,
                    0.6,
                    bg,
                    fg,
                );
            }
            p.taken
                .push([cx - 0.5 * bw, 0.0, cx + 0.5 * bw, ground_h - 0.4]);
        }
    }
    // The blank bay: a mural, a banner or a big sign down the upper floors.
    if let Some(b) = blank {
        let (x0, x1) = (
            margin + b as f64 * bw + 0.2,
            margin + (b + 1) as f64 * bw - 0.2,
        );
        let (y0, y1) = (
            ground_h + 0.3,
            (ground_h + floor_h * floors.min(3) as f64) - 0.3,
        );
        if p.r.gen_bool(0.5) {
            let (a, c, d) = (
                tx::bright(&mut p.r),
                tx::bright(&mut p.r),
                tx::bright(&mut p.r),
            );
            let s: u64 = p.r.r#gen();
            p.c.region(x0, y0, x1, y1, |x, y, _| {
                let n = tx::fbm(s, x * 0.6, y * 0.6, 4);
                let m = tx::fbm(s ^ 1, x * 2.0, y * 2.0, 3);
                if n < 0.45 {
                    lerp(a, c, m)
                } else if n < 0.55 {
                    d
                } else {
                    lerp(c, scale(d, 0.5), m)
                }
            });
            for _ in 0..4 {
                let (cx, cy) = (p.r.gen_range(x0..x1), p.r.gen_range(y0..y1));
                let rad = p.r.gen_range(0.2..0.6) * (x1 - x0);
                let col = tx::bright(&mut p.r);
                p.c.ellipse(cx, cy, rad, rad * 0.8, col, 0.8);
            }
        } else {
            let bg = tx::bright(&mut p.r);
            let fg = srgb(0xf8f8f4);
            p.c.fill(x0, y0, x1, y1, bg);
            let size = (x1 - x0) * 0.6;
            let mut y = y1 - size - 0.3;
            while y > y0 + 0.2 {
                let gi = p.r.gen_range(0..glyphs.len());
                glyphs.draw(
                    &mut p.c,
                    gi,
                    0.5 * (x0 + x1) - 0.35 * size,
                    y,
                    size,
                    0.17,
                    0.0,
                    fg,
                );
                y -= size * 1.2;
            }
        }
        // Its ground floor: a wall with a plaque and posters (left to the poster pass).
        let cx = 0.5 * (x0 + x1);
        p.c.fill(cx - 0.35, 2.0, cx + 0.35, 2.5, srgb(0xb89a50));
        glyphs.line(
            &mut p.c,
            &mut p.r,
            cx - 0.3,
            cx + 0.3,
            2.1,
            0.08,
            0.2,
            srgb(0x302810),
        );
    }

    // Upper floors.
    for (f, &fy) in floor_lines[..floors].iter().enumerate() {
        for b in 0..nb {
            if Some(b) == blank && f < 3 {
                continue;
            }
            let cx = margin + (b as f64 + 0.5) * bw + p.r.gen_range(-0.07..0.07);
            if Some(b) == stair {
                let (sw, sh) = (0.6 * ww, 0.5 * wh);
                let y0 = fy + 0.5 * floor_h + 0.2;
                p.window(
                    cx - 0.5 * sw,
                    y0,
                    cx + 0.5 * sw,
                    y0 + sh,
                    f + 1,
                    &mut relief,
                    false,
                );
                continue;
            }
            let roll: f64 = p.r.gen_range(0.0..1.0);
            if roll < 0.03 {
                // A blind window, painted on.
                let (x0, y0) = (cx - 0.5 * ww, fy + sill);
                let c = scale(st.wall, 0.8);
                p.c.fill(x0, y0, x0 + ww, y0 + wh, c);
                p.c.bevel(x0, y0, x0 + ww, y0 + wh, 0.04, false);
                continue;
            }
            let french = balcony_floor == Some(f + 1) && (balcony_all || p.r.gen_bool(0.35));
            let w_i = ww * (1.0 + p.r.gen_range(-0.1..0.1));
            let h_i = wh * (1.0 + p.r.gen_range(-0.06..0.06));
            if french {
                let (x0, x1) = (cx - 0.5 * w_i, cx + 0.5 * w_i);
                let y1 = fy + sill + h_i;
                p.window(x0, fy + 0.12, x1, y1, f + 1, &mut relief, true);
                relief
                    .balconies
                    .push((x0 - 0.35, x1 + 0.35, fy, p.r.gen_range(0.7..0.95)));
            } else {
                let small = roll > 0.95;
                let (ww2, wh2) = if small {
                    (0.6 * w_i, 0.6 * h_i)
                } else {
                    (w_i, h_i)
                };
                let y0 = fy + sill + p.r.gen_range(-0.02..0.02) + if small { 0.3 } else { 0.0 };
                p.window(
                    cx - 0.5 * ww2,
                    y0,
                    cx + 0.5 * ww2,
                    y0 + wh2,
                    f + 1,
                    &mut relief,
                    false,
                );
            }
        }
    }

    // Cornice and parapet.
    let (cy, ch) = (h - parapet, parapet);
    let trim = st.trim;
    let cs = spec.seed ^ 0x31;
    p.c.region(0.0, cy, w, h, |x, y, _| tx::plaster(cs, x, y, trim));
    p.c.bevel(-1.0, cy, w + 1.0, cy + 0.3, 0.05, true);
    p.c.region(0.0, cy - 0.2, w, cy, |_, y, o| {
        scale(o, 0.55 + 0.45 * ((cy - y) / 0.2) as f32)
    });
    if st.material != Material::Panels {
        // Dentils.
        let dy = cy + 0.35;
        let mut x = 0.05;
        while x < w {
            p.c.fill(x, dy, x + 0.1, dy + 0.12, scale(trim, 1.05));
            p.c.fill(x + 0.1, dy, x + 0.2, dy + 0.12, scale(trim, 0.6));
            x += 0.2;
        }
    }
    p.c.bevel(-1.0, h - 0.12, w + 1.0, h, 0.03, true);
    if p.r.gen_bool(0.5) && ch > 1.1 {
        // An inscription in the frieze: the building's name.
        let n = ((w * 0.5) / (0.95 * 0.4)).floor() as usize;
        let n = p.r.gen_range(6..n.max(7));
        let ink = scale(trim, 0.45);
        let cx = 0.5 * w + p.r.gen_range(-3.0..3.0);
        glyphs.word_centred(&mut p.c, &mut p.r, n, cx, cy + 0.55, 0.42, 0.14, ink);
    }
    // Rain streaks from the cornice.
    let mut x = 0.0;
    while x < w {
        let sw = p.r.gen_range(0.3..2.5);
        let len = p.r.gen_range(0.3..3.0);
        let k = p.r.gen_range(0.05..0.3);
        tx::streaks(&mut p.c, p.r.r#gen(), x, x + sw, cy - 0.2, len, k);
        x += sw + p.r.gen_range(0.0..2.0);
    }

    // Drainpipes at some bay edges.
    let pipe = tx::vpick(&mut p.r, &[0x6a6e70, 0x3a3a3a, 0x8a5a3a, 0xb8b8b0], 0.05);
    for _ in 0..p.r.gen_range(2..4) {
        let e = p.r.gen_range(0..=nb);
        let px = (bay_edges[e]
            + if e == 0 {
                -0.3
            } else if e == nb {
                0.3
            } else {
                0.0
            })
        .clamp(0.2, w - 0.2);
        let top = cy;
        let seed: u64 = p.r.r#gen();
        p.c.region(px - 0.05, 0.0, px + 0.05, top, |x, y, _| {
            let t = ((x - px) / 0.05) as f32;
            let shade = 1.15 - 0.5 * (t + 0.3).powi(2);
            scale(
                pipe,
                shade * (0.9 + 0.15 * tx::fbm(seed, x * 10.0, y * 0.5, 2)),
            )
        });
        p.c.fill(px - 0.13, top - 0.35, px + 0.13, top, scale(pipe, 0.9));
        let mut y = 1.0;
        while y < top - 0.5 {
            p.c.fill(px - 0.07, y, px + 0.07, y + 0.04, scale(pipe, 0.6));
            y += p.r.gen_range(1.6..2.2);
        }
        p.c.fill(px - 0.09, 0.0, px + 0.09, 0.25, scale(pipe, 0.8));
        tx::streaks(
            &mut p.c,
            seed ^ 1,
            px - 0.35,
            px + 0.35,
            top - 0.35,
            p.r.gen_range(1.0..4.0),
            0.18,
        );
        p.taken.push([px - 0.15, 0.0, px + 0.15, top]);
    }

    // Posters, graffiti and small fixtures on the ground floor.
    let mut placed = 0;
    let want = p.r.gen_range(4..11);
    for _ in 0..200 {
        if placed >= want {
            break;
        }
        let big = p.r.gen_bool(0.15);
        let (pw, ph) = if big {
            (p.r.gen_range(1.4..2.4), p.r.gen_range(1.0..1.6))
        } else {
            (p.r.gen_range(0.42..0.85), p.r.gen_range(0.6..1.2))
        };
        let (x0, y0) = (
            p.r.gen_range(0.1..w - pw - 0.1),
            p.r.gen_range(0.7..(ground_h - ph - 0.6).max(0.71)),
        );
        let rect = [x0, y0, x0 + pw, y0 + ph];
        if p.free(&rect) {
            tx::poster(&mut p.c, &mut p.r, glyphs, x0, y0, pw, ph);
            placed += 1;
            if p.r.gen_bool(0.7) {
                p.taken.push(rect);
            }
        }
    }
    let mut tags = p.r.gen_range(1..4);
    for _ in 0..200 {
        if tags == 0 {
            break;
        }
        let (gw, gh) = (p.r.gen_range(1.2..4.0), p.r.gen_range(0.5..1.3));
        let (x0, y0) = (p.r.gen_range(0.1..w - gw - 0.1), p.r.gen_range(0.2..0.8));
        if p.free(&[x0, y0, x0 + gw, y0 + gh]) {
            tx::graffiti(&mut p.c, &mut p.r, glyphs, x0, y0, gw, gh);
            tags -= 1;
        }
    }
    for _ in 0..p.r.gen_range(2..6) {
        // Vents, meter boxes, CCTV.
        let (bw2, bh2) = (p.r.gen_range(0.2..0.6), p.r.gen_range(0.2..0.7));
        let (x0, y0) = (
            p.r.gen_range(0.1..w - bw2 - 0.1),
            p.r.gen_range(0.4..ground_h - bh2 - 0.3),
        );
        if p.free(&[x0, y0, x0 + bw2, y0 + bh2]) {
            let col = tx::vpick(&mut p.r, &[0xb8b8b0, 0x707478, 0xd8d0b8, 0x404448], 0.05);
            p.c.fill(x0, y0, x0 + bw2, y0 + bh2, col);
            p.c.bevel(x0, y0, x0 + bw2, y0 + bh2, 0.015, true);
            if p.r.gen_bool(0.5) {
                let mut yy = y0 + 0.04;
                while yy < y0 + bh2 - 0.04 {
                    p.c.fill(x0 + 0.03, yy, x0 + bw2 - 0.03, yy + 0.015, scale(col, 0.4));
                    yy += 0.04;
                }
            }
            p.taken.push([x0, y0, x0 + bw2, y0 + bh2]);
        }
    }
    if p.r.gen_bool(0.35) {
        // A clock high on the facade.
        let pier = bay_edges[p.r.gen_range(1..nb.max(2))];
        let (cx, cyy) = (pier, floor_lines[floors.min(2)] + 0.5 * floor_h);
        p.c.disc(cx, cyy, 0.55, srgb(0x202020));
        p.c.disc(cx, cyy, 0.5, srgb(0xf0ece0));
        for k in 0..12 {
            let a = k as f64 * std::f64::consts::TAU / 12.0;
            p.c.segment(
                (cx + 0.4 * a.cos(), cyy + 0.4 * a.sin()),
                (cx + 0.47 * a.cos(), cyy + 0.47 * a.sin()),
                0.03,
                srgb(0x202020),
                1.0,
            );
        }
        let (ha, ma) = (
            p.r.gen_range(0.0..std::f64::consts::TAU),
            p.r.gen_range(0.0..std::f64::consts::TAU),
        );
        p.c.segment(
            (cx, cyy),
            (cx + 0.25 * ha.cos(), cyy + 0.25 * ha.sin()),
            0.04,
            srgb(0x101010),
            1.0,
        );
        p.c.segment(
            (cx, cyy),
            (cx + 0.4 * ma.cos(), cyy + 0.4 * ma.sin()),
            0.025,
            srgb(0x101010),
            1.0,
        );
    }

    // Weathering: dirt and splashes at the foot, damp patches, moss on stone, grain.
    let seed = spec.seed ^ 0x41;
    let moss = st.material == Material::Stone;
    p.c.map(|x, y, o| {
        let mut o = o;
        if y < 0.8 {
            let t = (1.0 - y / 0.8) as f32;
            let n = tx::fbm(seed, x * 3.0, y * 6.0, 3);
            o = scale(o, 1.0 - 0.35 * t * t * (0.5 + n));
            if moss {
                o = lerp(
                    o,
                    srgb(0x4a5a30),
                    0.3 * t * ((n - 0.4) * 3.0).clamp(0.0, 1.0),
                );
            }
        }
        let damp = tx::fbm(seed ^ 2, x * 0.25, y * 0.4, 4);
        if damp > 0.62 {
            o = scale(o, 1.0 - 0.6 * (damp - 0.62));
        }
        let large = tx::fbm(seed ^ 3, x * 0.07, y * 0.07, 2) - 0.5;
        let g = tx::unit(seed ^ 4, (x * 70.0) as i64, (y * 70.0) as i64) - 0.5;
        scale(o, (1.0 + 0.16 * large) * (1.0 + 0.06 * g))
    });
    relief.panes = p.panes;
    (p.c.into_texture(), relief)
}
