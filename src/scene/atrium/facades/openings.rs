//! The facade's openings, painted by `Painter`: windows, shop windows and doors.

use rand::Rng;

use super::painter::Painter;
use super::style::{FRAMES, Glass, Mullion, SHUTTERS};
use super::{FacadeRelief, Material};
use crate::scene::texture::{self as tx, Canvas, lerp, pick, scale, srgb, vary};

impl<R: Rng> Painter<'_, R> {
    /// One window with its surround, glass, frame, shutters and sill band.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn window(
        &mut self,
        x0: f64,
        y0: f64,
        x1: f64,
        y1: f64,
        floor: usize,
        relief: &mut FacadeRelief,
        french: bool,
    ) {
        let st = self.st.clone();
        let w = x1 - x0;
        let r = &mut self.r;
        // Surround.
        if st.surrounds {
            match st.material {
                Material::Brick => {
                    // A lintel: mostly a soldier course, some segmental arches or stone.
                    let lintel = vary(r, st.wall, 0.08);
                    let seed = self.seed ^ 0x11;
                    match r.gen_range(0..10) {
                        0..=6 => self.c.region(x0 - 0.1, y1, x1 + 0.1, y1 + 0.23, |x, y, _| {
                            let j = ((x / 0.08).fract() < 0.15) || (y - y1) < 0.012;
                            if j {
                                srgb(0xb0a898)
                            } else {
                                scale(lintel, 0.85 + 0.3 * tx::unit(seed, (x / 0.08) as i64, 0))
                            }
                        }),
                        7 | 8 => {
                            let (cx, rad) = (0.5 * (x0 + x1), 0.5 * w + 0.12);
                            let cy = y1 - 1.2 * rad;
                            self.c
                                .region(x0 - 0.12, y1 - 0.05, x1 + 0.12, y1 + 0.35, |x, y, o| {
                                    let d = ((x - cx).powi(2) + (y - cy).powi(2)).sqrt();
                                    if d > 1.2 * rad + 0.02 && d < 1.2 * rad + 0.24 && y > y1 - 0.04
                                    {
                                        let a = (y - cy).atan2(x - cx) * 1.2 * rad / 0.08;
                                        if a.fract() < 0.15 {
                                            srgb(0xb0a898)
                                        } else {
                                            scale(lintel, 0.8 + 0.3 * tx::unit(seed, a as i64, 1))
                                        }
                                    } else {
                                        o
                                    }
                                });
                        }
                        _ => {
                            let trim = st.trim;
                            self.c
                                .region(x0 - 0.12, y1, x1 + 0.12, y1 + 0.2, |x, y, _| {
                                    tx::plaster(seed, x, y, trim)
                                });
                            self.c.bevel(x0 - 0.12, y1, x1 + 0.12, y1 + 0.2, 0.02, true);
                        }
                    }
                }
                _ => {
                    let b = if st.material == Material::Stone {
                        0.16
                    } else {
                        0.11
                    };
                    let trim = st.trim;
                    let seed = self.seed ^ 0x12;
                    let trim = if r.gen_bool(0.15) {
                        vary(r, trim, 0.12)
                    } else {
                        trim
                    };
                    self.c.region(x0 - b, y0 - 0.02, x1 + b, y1 + b, |x, y, _| {
                        tx::plaster(seed, x, y, trim)
                    });
                    self.c.bevel(x0 - b, y0 - 0.02, x1 + b, y1 + b, 0.025, true);
                    if r.gen_bool(0.3) {
                        // A keystone.
                        let cx = 0.5 * (x0 + x1);
                        self.c.fill(
                            cx - 0.09,
                            y1 - 0.02,
                            cx + 0.09,
                            y1 + b + 0.06,
                            scale(trim, 1.08),
                        );
                        self.c
                            .bevel(cx - 0.09, y1 - 0.02, cx + 0.09, y1 + b + 0.06, 0.02, true);
                    }
                    if floor == 1 || (floor == 2 && r.gen_bool(0.5)) {
                        // A cornice head over the window, sometimes a pediment.
                        let top = y1 + b;
                        self.c.fill(
                            x0 - b - 0.08,
                            top,
                            x1 + b + 0.08,
                            top + 0.14,
                            scale(trim, 1.05),
                        );
                        self.c
                            .bevel(x0 - b - 0.08, top, x1 + b + 0.08, top + 0.14, 0.03, true);
                        if st.material == Material::Stone && floor == 1 {
                            let (cx, hw) = (0.5 * (x0 + x1), 0.5 * w + b + 0.08);
                            let peak = 0.35;
                            self.c.region(
                                cx - hw,
                                top + 0.14,
                                cx + hw,
                                top + 0.14 + peak,
                                |x, y, o| {
                                    if (y - top - 0.14) < peak * (1.0 - (x - cx).abs() / hw) {
                                        scale(trim, 0.95)
                                    } else {
                                        o
                                    }
                                },
                            );
                        }
                    }
                }
            }
        }
        // Reveal (the shadowed depth of the opening).
        self.c.fill(x0, y0, x1, y1, scale(st.wall, 0.35));
        let (gx0, gy0, gx1, gy1) = (x0 + 0.05, y0 + 0.03, x1 - 0.03, y1 - 0.06);
        let state = if st.material == Material::Panels {
            pick(
                r,
                &[
                    Glass::Reflect,
                    Glass::Reflect,
                    Glass::Blinds,
                    Glass::Blinds,
                    Glass::Dark,
                    Glass::Roller,
                    Glass::Curtains,
                ],
            )
        } else {
            pick(
                r,
                &[
                    Glass::Reflect,
                    Glass::Reflect,
                    Glass::Curtains,
                    Glass::Curtains,
                    Glass::Blinds,
                    Glass::Dark,
                    Glass::Dark,
                    Glass::Roller,
                ],
            )
        };
        let state = if st.shutters && state == Glass::Roller {
            Glass::Curtains
        } else {
            state
        };
        self.glass(gx0, gy0, gx1, gy1, state);
        // Some windows were replaced: another frame colour, another division.
        let frame = if self.r.gen_bool(0.2) {
            tx::vpick(&mut self.r, &FRAMES, 0.05)
        } else {
            vary(&mut self.r, st.frame, 0.04)
        };
        let mullion = if french {
            Mullion::Cross
        } else if self.r.gen_bool(0.25) {
            pick(
                &mut self.r,
                &[
                    Mullion::Cross,
                    Mullion::Sash,
                    Mullion::Single,
                    Mullion::Tilt,
                ],
            )
        } else {
            st.mullion
        };
        self.frame(gx0, gy0, gx1, gy1, mullion, frame);
        let r = &mut self.r;
        if r.gen_bool(0.12) {
            // An open casement: a dark gap and the leaf seen edge-on.
            let gw = gx1 - gx0;
            let left = r.gen_bool(0.5);
            let (a, b) = if left {
                (gx0 + 0.05, gx0 + 0.5 * gw)
            } else {
                (gx0 + 0.5 * gw, gx1 - 0.05)
            };
            let dark = scale(st.wall, 0.12);
            self.c.fill(a, gy0 + 0.06, b, gy1 - 0.06, dark);
            let leaf = if left {
                (a, a + 0.12 * gw)
            } else {
                (b - 0.12 * gw, b)
            };
            self.c
                .fill(leaf.0, gy0 + 0.03, leaf.1, gy1 - 0.03, scale(frame, 0.85));
            let seed: u64 = r.r#gen();
            self.c.region(
                leaf.0 + 0.02,
                gy0 + 0.08,
                leaf.1 - 0.02,
                gy1 - 0.08,
                |x, y, _| {
                    scale(
                        srgb(0x8a9aaa),
                        0.7 + 0.4 * tx::value(seed, x * 9.0, y * 3.0),
                    )
                },
            );
        }
        // Shutters.
        if st.shutters && r.gen_bool(0.8) {
            let sc = if r.gen_bool(0.1) {
                tx::vpick(r, &SHUTTERS, 0.1)
            } else {
                vary(r, st.shutter, 0.04)
            };
            let closed = r.gen_range(0..10);
            let sw = 0.5 * w;
            let seed = self.seed ^ 0x13;
            let leaf = |c: &mut Canvas, a: f64, b: f64| {
                c.region(a, y0, b, y1, |x, y, _| {
                    let t = ((y / 0.06).fract()) as f32;
                    let e = (x - a).min(b - x).min(y - y0).min(y1 - y) < 0.04;
                    let k = if e { 0.85 } else { 0.7 + 0.4 * t };
                    scale(sc, k * (0.9 + 0.2 * tx::value(seed, x * 30.0, y * 2.0)))
                });
            };
            match closed {
                0 => leaf(&mut self.c, x0, x0 + sw),
                1 => leaf(&mut self.c, x0 + sw, x1),
                2 => {
                    leaf(&mut self.c, x0, x0 + sw);
                    leaf(&mut self.c, x0 + sw, x1);
                }
                _ => {}
            }
            if closed != 0 && closed != 2 {
                leaf(&mut self.c, x0 - sw - 0.02, x0 - 0.02);
            }
            if closed != 1 && closed != 2 {
                leaf(&mut self.c, x1 + 0.02, x1 + sw + 0.02);
            }
        }
        let r = &mut self.r;
        // Sill band in the texture (the sill itself is relief geometry).
        if !french {
            let sill = if st.material == Material::Panels {
                scale(st.frame, 0.9)
            } else {
                st.trim
            };
            self.c
                .fill(x0 - 0.06, y0 - 0.07, x1 + 0.06, y0, scale(sill, 0.9));
            relief.sills.push((x0 - 0.06, x1 + 0.06, y0));
            tx::streaks(
                &mut self.c,
                r.r#gen(),
                x0,
                x1,
                y0 - 0.07,
                r.gen_range(0.4..1.6),
                r.gen_range(0.1..0.35),
            );
            if r.gen_bool(0.1) {
                // A flower box.
                let seed: u64 = r.r#gen();
                self.c.region(x0, y0, x1, y0 + 0.22, |x, y, _| {
                    let f = tx::foliage(seed, x, y, 0.5);
                    let flower = tx::unit(seed, (x * 25.0) as i64, (y * 25.0) as i64) > 0.8;
                    if flower {
                        tx::hsv(tx::unit(seed ^ 1, (x * 25.0) as i64, 0), 0.8, 0.9)
                    } else {
                        f
                    }
                });
                self.c
                    .fill(x0, y0, x1, y0 + 0.08, vary(r, srgb(0x8a4a30), 0.1));
            } else if r.gen_bool(0.08) {
                // An air-conditioning unit below the sill.
                let (ax, ay) = (0.5 * (x0 + x1) - 0.4 + r.gen_range(-0.2..0.2), y0 - 0.75);
                self.c.fill(ax, ay, ax + 0.8, ay + 0.55, srgb(0xc8c8c4));
                self.c
                    .ring(ax + 0.52, ay + 0.275, 0.1, 0.2, srgb(0x4a4a4a), 1.0);
                for k in 0..6 {
                    let yy = ay + 0.08 + k as f64 * 0.075;
                    self.c
                        .fill(ax + 0.05, yy, ax + 0.28, yy + 0.02, srgb(0x5a5a5a));
                }
                tx::streaks(&mut self.c, r.r#gen(), ax, ax + 0.8, ay, 1.2, 0.3);
            } else if r.gen_bool(0.1) {
                // Pots on the sill.
                let mut x = x0 + r.gen_range(0.05..0.3);
                while x < x1 - 0.15 {
                    let pw = r.gen_range(0.1..0.18);
                    let pot = tx::vpick(r, &[0xb8603a, 0xe8e4dc, 0x3a5a7a, 0x6a6a66], 0.08);
                    self.c.fill(x, y0, x + pw, y0 + 0.14, pot);
                    let leaf = scale(
                        tx::hsv(r.gen_range(0.2..0.35), 0.6, 0.5),
                        r.gen_range(0.5..1.0),
                    );
                    self.c
                        .ellipse(x + 0.5 * pw, y0 + 0.22, 0.6 * pw, 0.1, leaf, 1.0);
                    x += pw + r.gen_range(0.05..0.3);
                }
            }
        }
        let r = &mut self.r;
        if r.gen_bool(0.08) {
            // A notice stuck inside the glass.
            let (nw, nh) = (r.gen_range(0.2..0.4), r.gen_range(0.25..0.4));
            let (nx, ny) = (
                r.gen_range(gx0 + 0.06..(gx1 - nw - 0.06).max(gx0 + 0.07)),
                r.gen_range(gy0 + 0.06..(gy1 - nh - 0.06).max(gy0 + 0.07)),
            );
            let (bg, fg) = (tx::bright(r), srgb(0x141414));
            tx::sign(&mut self.c, r, self.g, nx, ny, nw, nh, bg, fg);
        }
        if r.gen_bool(0.1) {
            // A cable running down the wall from the window.
            let cx = if r.gen_bool(0.5) {
                x0 - 0.08
            } else {
                x1 + 0.08
            };
            let len = r.gen_range(1.0..4.0);
            let sway = r.gen_range(-0.2..0.2);
            self.c.curve(
                &[(cx, y1), (cx + sway, y1 - 0.5 * len), (cx, y1 - len)],
                0.012,
                srgb(0x1a1a1a),
                1.0,
            );
        }
        if r.gen_bool(0.04) {
            // A satellite dish beside the window.
            let (cx, cy) = (
                if r.gen_bool(0.5) {
                    x0 - 0.35
                } else {
                    x1 + 0.35
                },
                y0 + r.gen_range(0.2..0.9) * (y1 - y0),
            );
            self.c.ellipse(cx, cy, 0.25, 0.28, srgb(0xd8d8d4), 1.0);
            self.c
                .ellipse(cx + 0.04, cy - 0.03, 0.2, 0.22, srgb(0xb8b8b4), 1.0);
            self.c
                .segment((cx, cy), (cx + 0.2, cy - 0.25), 0.02, srgb(0x606060), 1.0);
        }
        if r.gen_bool(0.1) {
            // Bird droppings under the sill.
            let seed: u64 = r.r#gen();
            let cx = r.gen_range(x0..x1);
            self.c
                .region(cx - 0.15, y0 - 0.6, cx + 0.15, y0 - 0.07, |x, y, o| {
                    let k = tx::fbm(seed, x * 40.0, y * 6.0, 2);
                    if k > 0.62 {
                        lerp(o, srgb(0xe8e8e0), 0.7)
                    } else {
                        o
                    }
                });
        }
    }

    pub(super) fn shop_window(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) {
        let r = &mut self.r;
        if r.gen_bool(0.2) {
            // Closed with a roller shutter, often with graffiti on it.
            let sc = vary(r, srgb(0xa8aaa8), 0.1);
            self.c.region(x0, y0, x1, y1, |_, y, _| {
                scale(sc, 0.75 + 0.3 * ((y / 0.08).fract()) as f32)
            });
            if r.gen_bool(0.7) {
                let (gw, gh) = ((x1 - x0) * 0.85, (y1 - y0) * 0.5);
                tx::graffiti(
                    &mut self.c,
                    r,
                    self.g,
                    x0 + 0.05 * (x1 - x0),
                    y0 + 0.2,
                    gw,
                    gh,
                );
            }
            return;
        }
        let interior = vary(r, srgb(0x2a2622), 0.3);
        self.c.fill(x0, y0, x1, y1, interior);
        let kind = r.gen_range(0..4);
        if kind == 1 {
            // A café: a lit counter, tables and chairs, a menu board.
            let warm = vary(r, srgb(0x6a4a30), 0.1);
            self.c.region(x0, y0, x1, y1, |_, y, _| {
                lerp(warm, srgb(0x201810), ((y - y0) / (y1 - y0)) as f32)
            });
            self.c.fill(
                x0,
                y0 + 0.2,
                x1,
                y0 + 1.0,
                scale(vary(r, srgb(0x8a5a3a), 0.1), 0.8),
            );
            for _ in 0..r.gen_range(2..5) {
                let cx = r.gen_range(x0 + 0.2..(x1 - 0.2).max(x0 + 0.21));
                self.c
                    .fill(cx - 0.3, y0 + 0.75, cx + 0.3, y0 + 0.8, srgb(0xd8d0c0));
                self.c
                    .fill(cx - 0.03, y0, cx + 0.03, y0 + 0.75, srgb(0x303030));
            }
            let (mx, my) = (r.gen_range(x0 + 0.1..(x1 - 0.7).max(x0 + 0.11)), y1 - 0.8);
            self.c.fill(mx, my, mx + 0.6, my + 0.6, srgb(0x1a2a1a));
            for l in 0..4 {
                self.g.line(
                    &mut self.c,
                    r,
                    mx + 0.05,
                    mx + 0.55,
                    my + 0.45 - l as f64 * 0.12,
                    0.07,
                    0.2,
                    srgb(0xf0f0e0),
                );
            }
        } else if kind == 2 {
            // Blinds down inside, a poster taped to the glass.
            let bc = tx::vpick(r, &[0xe8e4d8, 0xc8b898, 0x9aa0a6], 0.05);
            self.c.region(x0, y0, x1, y1, |_, y, _| {
                scale(bc, 0.7 + 0.35 * ((y / 0.07).fract()) as f32)
            });
            let (pw, ph) = (r.gen_range(0.4..0.7), r.gen_range(0.5..0.9));
            let px = r.gen_range(x0 + 0.05..(x1 - pw - 0.05).max(x0 + 0.06));
            tx::poster(&mut self.c, r, self.g, px, y0 + 0.6, pw, ph);
        }
        // Shelves with goods.
        let shelves = if kind == 0 || kind == 3 {
            r.gen_range(2..5)
        } else {
            0
        };
        for s in 0..shelves {
            let y = y0 + 0.2 + s as f64 * (y1 - y0 - 0.3) / shelves as f64;
            self.c.fill(x0, y, x1, y + 0.03, srgb(0x8a8580));
            let mut x = x0 + 0.05;
            while x < x1 - 0.1 {
                let gw = r.gen_range(0.05..0.2);
                let gh = r.gen_range(0.08..0.3);
                if r.gen_bool(0.8) {
                    let c = scale(tx::bright(r), r.gen_range(0.4..0.9));
                    self.c.fill(x, y + 0.03, (x + gw).min(x1), y + 0.03 + gh, c);
                }
                x += gw + r.gen_range(0.01..0.08);
            }
        }
        if kind == 3 {
            // A mannequin.
            let cx = r.gen_range(x0 + 0.3..(x1 - 0.3).max(x0 + 0.31));
            let c = tx::bright(r);
            self.c.ellipse(cx, y0 + 1.0, 0.18, 0.45, c, 1.0);
            self.c.ellipse(cx, y0 + 1.6, 0.1, 0.12, srgb(0xd8c8b8), 1.0);
        }
        // Decal lettering and the reflection of the courtyard.
        let ink = if r.gen_bool(0.5) {
            srgb(0xf2f2f2)
        } else {
            tx::bright(r)
        };
        let yy = y0 + (y1 - y0) * r.gen_range(0.55..0.75);
        self.g
            .line(&mut self.c, r, x0 + 0.15, x1 - 0.15, yy, 0.11, 0.15, ink);
        let seed: u64 = r.r#gen();
        self.c.region(x0, y0, x1, y1, |x, y, o| {
            let t = ((y - y0) / (y1 - y0)) as f32;
            let refl = lerp(
                srgb(0x6a6a66),
                srgb(0xc8d4e0),
                t * (0.6 + 0.8 * tx::fbm(seed, x * 0.6, y * 2.0, 3)),
            );
            lerp(o, refl, 0.3)
        });
        let frame = scale(self.st.frame, 0.9);
        self.frame(x0, y0, x1, y1, Mullion::Single, frame);
    }

    pub(super) fn door(&mut self, x0: f64, x1: f64, h: f64, relief: &mut FacadeRelief) {
        let r = &mut self.r;
        let (w, y0, y1) = (x1 - x0, 0.0, h);
        // Surround.
        let trim = self.st.trim;
        self.c.fill(x0 - 0.15, 0.0, x1 + 0.15, y1 + 0.18, trim);
        self.c
            .bevel(x0 - 0.15, 0.0, x1 + 0.15, y1 + 0.18, 0.03, true);
        let kind = r.gen_range(0..3);
        match kind {
            0 => {
                // Wooden double door with raised panels.
                let wood = tx::vpick(r, &[0x5b3a22, 0x7a4e2c, 0x2f4a3a, 0x4a2a22, 0x2e3e5e], 0.08);
                let seed: u64 = r.r#gen();
                self.c
                    .region(x0, y0, x1, y1, |x, y, _| tx::wood(seed, y, x, wood));
                let half = 0.5 * w;
                for leaf in 0..2 {
                    let lx = x0 + leaf as f64 * half;
                    for (a, b) in [(0.15, 0.45), (0.52, 0.92)] {
                        let (px0, py0, px1, py1) =
                            (lx + 0.1, y0 + a * h, lx + half - 0.1, y0 + b * h);
                        self.c.bevel(px0, py0, px1, py1, 0.03, true);
                    }
                    self.c.fill(
                        lx + half - 0.004,
                        y0,
                        lx + half + 0.004,
                        y1,
                        scale(wood, 0.4),
                    );
                }
                self.c
                    .disc(x0 + half - 0.08, y0 + 1.05, 0.025, srgb(0xc8a040));
                self.c
                    .disc(x0 + half + 0.08, y0 + 1.05, 0.025, srgb(0xc8a040));
            }
            1 => {
                // Glass door in a metal frame.
                self.glass(x0, y0, x1, y1, Glass::Reflect);
                let f = scale(self.st.frame, 0.8);
                self.frame(x0, y0, x1, y1, Mullion::Cross, f);
                self.c
                    .fill(x0 + 0.1, y0 + 0.95, x1 - 0.1, y0 + 1.0, srgb(0xb8b8b8));
            }
            _ => {
                // A roll-up door.
                let sc = tx::vpick(r, &[0x8a8f92, 0x4a6a8a, 0x9a4a3a, 0xc8c8c0], 0.08);
                self.c.region(x0, y0, x1, y1, |_, y, _| {
                    scale(sc, 0.75 + 0.3 * ((y / 0.1).fract()) as f32)
                });
                if r.gen_bool(0.6) {
                    tx::graffiti(&mut self.c, r, self.g, x0 + 0.1, 0.3, w - 0.2, 1.2);
                }
            }
        }
        // Transom sign, number plaque, lamps, canopy.
        let r = &mut self.r;
        if r.gen_bool(0.6) {
            let (bg, fg) = (
                tx::bright(r),
                if r.gen_bool(0.5) {
                    srgb(0xf8f8f4)
                } else {
                    srgb(0x181818)
                },
            );
            let sw = (w + 0.6).min(3.0);
            let cx = 0.5 * (x0 + x1);
            tx::sign(
                &mut self.c,
                r,
                self.g,
                cx - 0.5 * sw,
                y1 + 0.3,
                sw,
                0.5,
                bg,
                fg,
            );
            self.taken
                .push([cx - 0.5 * sw, y1 + 0.3, cx + 0.5 * sw, y1 + 0.8]);
        }
        let plaque = [x1 + 0.3, 1.5, x1 + 0.6, 1.75];
        self.c
            .fill(plaque[0], plaque[1], plaque[2], plaque[3], srgb(0x20408a));
        self.g.word_centred(
            &mut self.c,
            r,
            2,
            0.5 * (plaque[0] + plaque[2]),
            1.54,
            0.15,
            0.18,
            srgb(0xf0f0f0),
        );
        for lx in [x0 - 0.45, x1 + 0.3] {
            self.c
                .fill(lx, y1 - 0.2, lx + 0.15, y1 + 0.15, srgb(0x202020));
            self.c
                .fill(lx + 0.03, y1 - 0.15, lx + 0.12, y1 + 0.1, srgb(0xf0e0b0));
        }
        if r.gen_bool(0.5) {
            relief.canopies.push((x0 - 0.3, x1 + 0.3, y1 + 0.25));
        }
        if r.gen_bool(0.4) {
            relief.blades.push((x1 + 0.9, y1 + 0.5));
        }
        self.taken.push([x0 - 0.5, 0.0, x1 + 0.65, y1 + 0.25]);
    }
}
