//! `Painter`, which paints a facade's canvas: the base material, bands, glass and window
//! frames.

use rand::Rng;

use super::Material;
use super::style::{FABRICS, Glass, Mullion, PLASTERS, Style};
use crate::scene::texture::{
    self as tx, Ashlar, Bricks, Canvas, Glyphs, Rgb, lerp, scale, srgb, vary,
};

pub(super) struct Painter<'a, R: Rng> {
    pub(super) c: Canvas,
    pub(super) r: R,
    pub(super) g: &'a Glyphs,
    pub(super) st: Style,
    pub(super) seed: u64,
    /// Ground-floor rectangles taken by openings and signs: x0, y0, x1, y1.
    pub(super) taken: Vec<[f64; 4]>,
    /// Every glass pane painted: x0, y0, x1, y1 (the windows that light up at night).
    pub(super) panes: Vec<[f64; 4]>,
}

fn overlaps(a: &[f64; 4], b: &[f64; 4]) -> bool {
    a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]
}

impl<R: Rng> Painter<'_, R> {
    pub(super) fn free(&self, rect: &[f64; 4]) -> bool {
        !self.taken.iter().any(|t| overlaps(t, rect))
    }

    /// The base material over the whole canvas.
    pub(super) fn base(&mut self, floors: &[f64], bays: &[f64]) {
        let seed = self.seed;
        let st = self.st.clone();
        match st.material {
            Material::Plaster => self.c.shade(|x, y| tx::plaster(seed, x, y, st.wall)),
            Material::Brick => {
                let b = Bricks {
                    length: self.r.gen_range(0.22..0.26),
                    course: self.r.gen_range(0.075..0.09),
                    joint: 0.012,
                    brick: st.wall,
                    mortar: tx::vpick(&mut self.r, &[0xbdb5a6, 0x8e877a, 0xd6d0c4], 0.05),
                    dark: self.r.gen_range(0.02..0.1),
                };
                let texel = self.c.texel();
                self.c.shade(|x, y| {
                    let c = tx::brick(seed, x, y, &b, texel);
                    scale(
                        c,
                        1.0 + 0.12 * (tx::fbm(seed ^ 77, x * 0.15, y * 0.15, 3) - 0.5),
                    )
                });
            }
            Material::Stone => {
                let (w, h) = (self.c.width_m(), self.c.height_m());
                let ash = Ashlar::new(
                    &mut self.r,
                    w,
                    h,
                    (0.32, 0.55),
                    (0.5, 1.3),
                    st.wall,
                    scale(st.wall, 0.6),
                );
                let texel = self.c.texel();
                self.c.shade(|x, y| ash.at(seed, x, y, texel));
            }
            Material::Panels => {
                // Panels two per bay and two per floor, each with its own tint.
                let fl = floors.to_vec();
                let bx = bays.to_vec();
                let joint_c = scale(st.wall, 0.45);
                let texel = self.c.texel();
                self.c.shade(|x, y| {
                    let fi = fl.partition_point(|&f| f <= y);
                    let (f0, f1) = (
                        if fi == 0 { 0.0 } else { fl[fi - 1] },
                        *fl.get(fi).unwrap_or(&18.0),
                    );
                    let bi = bx.partition_point(|&b| b <= x);
                    let (b0, b1) = (
                        if bi == 0 { 0.0 } else { bx[bi - 1] },
                        *bx.get(bi).unwrap_or(&(bx.last().unwrap() + 1.0)),
                    );
                    let (pw, ph) = ((b1 - b0) * 0.5, (f1 - f0) * 0.5);
                    let (px, py) = ((x - b0) / pw.max(0.1), (y - f0) / ph.max(0.1));
                    let (ix, iy) = (px.floor(), py.floor());
                    let (fx, fy) = ((px - ix) * pw, (py - iy) * ph);
                    let sd = tx::band_sd(fx, 0.014, pw).min(tx::band_sd(fy, 0.014, ph));
                    if sd < -texel {
                        return joint_c;
                    }
                    let h = tx::hash2(seed, bi as i64 * 2 + ix as i64, fi as i64 * 2 + iy as i64);
                    let k = 0.9 + 0.2 * ((h & 0xFFFF) as f32 / 65536.0);
                    let mut c = scale(tx::concrete(seed, x, y, st.wall), k);
                    // Fixings near the corners.
                    let (dx, dy) = (fx.min(pw - fx), fy.min(ph - fy));
                    if (dx - 0.06).abs() < 0.012 && (dy - 0.06).abs() < 0.012 {
                        c = scale(c, 0.5);
                    }
                    tx::joint(c, joint_c, sd, texel)
                });
            }
        }
    }

    pub(super) fn band(&mut self, y0: f64, y1: f64, colour: Rgb, bevel: bool) {
        let w = self.c.width_m();
        let seed = self.seed ^ 0xb4;
        self.c
            .region(0.0, y0, w, y1, |x, y, _| tx::plaster(seed, x, y, colour));
        if bevel {
            let e = ((y1 - y0) * 0.25).min(0.05);
            self.c.bevel(-1.0, y0, w + 1.0, y1, e, true);
            // Shadow under the projecting band.
            self.c.region(0.0, y0 - 0.12, w, y0, |_, y, o| {
                scale(o, 0.7 + 0.3 * ((y0 - y) / 0.12) as f32)
            });
        }
    }

    pub(super) fn glass(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, state: Glass) {
        self.panes.push([x0, y0, x1, y1]);
        let r = &mut self.r;
        let seed: u64 = r.r#gen();
        let (w, h) = (x1 - x0, y1 - y0);
        let sky_lo = srgb(0xdfe5ea);
        let sky_hi = vary(r, srgb(0x9ab8d8), 0.1);
        let interior = vary(r, srgb(0x1e1a16), 0.3);
        let reflect_building = tx::vpick(r, &PLASTERS, 0.15);
        let skyline = y0 + h * r.gen_range(0.25..0.95);
        let tilt: f64 = r.gen_range(-0.6..0.6);
        let hl_pos: f64 = r.gen_range(0.0..1.0);
        let wx: f64 = r.gen_range(0.3..0.6);
        let reflection = move |x: f64, y: f64| -> Rgb {
            let t = ((y - y0) / h) as f32;
            let sl =
                skyline + 0.3 * ((tx::value(seed, x * 1.5, 0.0) * 4.0).floor() as f64 / 4.0 - 0.5);
            let base = if y < sl {
                let (fx, fy) = (((x + 7.0 * tilt) / wx).fract(), ((y + 3.0) / 0.55).fract());
                let win = if fx > 0.35 && fy > 0.3 { 0.35 } else { 1.0 };
                scale(reflect_building, 0.8 * win)
            } else {
                let cloud = tx::fbm(seed ^ 3, x * 0.8, y * 1.6, 3);
                lerp(
                    lerp(sky_lo, sky_hi, t),
                    [0.95, 0.95, 0.95],
                    ((cloud - 0.5) * 2.0).clamp(0.0, 1.0),
                )
            };
            let d = (((x - x0) / w + (y - y0) / h * tilt) - hl_pos).abs();
            let highlight = if d < 0.08 {
                0.35 * (1.0 - (d / 0.08) as f32)
            } else {
                0.0
            };
            lerp(lerp(interior, base, 0.55), [1.0, 1.0, 1.0], highlight)
        };
        let sheen = move |x: f64, y: f64, o: Rgb| -> Rgb { lerp(o, reflection(x, y), 0.2) };
        match state {
            Glass::Reflect => self.c.region(x0, y0, x1, y1, |x, y, _| reflection(x, y)),
            Glass::Curtains => {
                let cc = tx::vpick(r, &FABRICS, 0.12);
                let (a, b) = if r.gen_bool(0.2) {
                    (0.5, 0.5)
                } else {
                    (r.gen_range(0.1..0.45), r.gen_range(0.1..0.45))
                };
                let fold = r.gen_range(0.06..0.12);
                let net = r.gen_bool(0.45);
                let stripes = r.gen_bool(0.2);
                let c2 = tx::vpick(r, &FABRICS, 0.1);
                self.c.region(x0, y0, x1, y1, |x, y, _| {
                    let lx = (x - x0) / w;
                    let o = if lx < a || lx > 1.0 - b {
                        let n = tx::value(seed ^ 5, x * 6.0, y * 2.0) as f64;
                        let f = (0.72
                            + 0.28 * ((x - x0) / fold * std::f64::consts::TAU + 2.0 * n).cos())
                            as f32;
                        let col = if stripes && (((y - y0) / 0.12).floor() as i64) & 1 == 0 {
                            c2
                        } else {
                            cc
                        };
                        scale(col, f)
                    } else if net {
                        let weave = 0.9 + 0.1 * ((x * 150.0).sin() * (y * 150.0).sin()) as f32;
                        scale(lerp(interior, srgb(0xe8e4dc), 0.55), weave)
                    } else {
                        scale(interior, 0.7 + 0.6 * tx::fbm(seed, x * 3.0, y * 3.0, 2))
                    };
                    sheen(x, y, o)
                });
            }
            Glass::Blinds => {
                let bc = tx::vpick(r, &[0xf0f0ea, 0xd9ccb0, 0xb8bcc0, 0x9a7048, 0x6a7078], 0.06);
                let slat = r.gen_range(0.05..0.075);
                let lowered = r.gen_range(0.25..1.0);
                let y_end = y1 - lowered * h;
                self.c.region(x0, y0, x1, y1, |x, y, _| {
                    let o = if y > y_end {
                        let t = (((y1 - y) / slat).fract()) as f32;
                        if y - y_end < 0.03 {
                            scale(bc, 0.55)
                        } else {
                            scale(bc, 0.62 + 0.45 * t)
                        }
                    } else {
                        scale(interior, 0.8 + 0.4 * tx::fbm(seed, x * 3.0, y * 3.0, 2))
                    };
                    sheen(x, y, o)
                });
            }
            Glass::Dark => {
                let lamp = r.gen_bool(0.3).then(|| {
                    (
                        x0 + r.gen_range(0.2..0.8) * w,
                        y0 + r.gen_range(0.5..0.9) * h,
                    )
                });
                let warm = vary(r, srgb(0xffd890), 0.1);
                self.c.region(x0, y0, x1, y1, |x, y, _| {
                    let mut o = scale(interior, 0.6 + 0.8 * tx::fbm(seed, x * 2.0, y * 2.0, 3));
                    if let Some((lx, ly)) = lamp {
                        let d = ((x - lx).powi(2) + (y - ly).powi(2)).sqrt();
                        o = lerp(o, warm, (1.0 - d / (0.35 * w)).clamp(0.0, 1.0) as f32 * 0.8);
                    }
                    sheen(x, y, o)
                });
                if r.gen_bool(0.35) {
                    // A picture or a shelf inside.
                    let (px, py) = (
                        x0 + r.gen_range(0.1..0.5) * w,
                        y0 + r.gen_range(0.3..0.6) * h,
                    );
                    let c = scale(tx::bright(r), 0.25);
                    self.c.fill(px, py, px + 0.3 * w, py + 0.25 * h, c);
                }
                if r.gen_bool(0.25) {
                    for _ in 0..r.gen_range(3..8) {
                        let (px, py) = (
                            x0 + r.gen_range(0.1..0.9) * w,
                            y0 + r.gen_range(0.0..0.2) * h,
                        );
                        let c = scale(tx::hsv(0.3, 0.6, 0.5), r.gen_range(0.5..1.0));
                        self.c.ellipse(px, py, 0.08, 0.1, c, 1.0);
                    }
                }
            }
            Glass::Roller => {
                let sc = tx::vpick(r, &[0xd8d8d0, 0xa8aaa8, 0x8a8070, 0xe8e0c8], 0.06);
                let lowered = r.gen_range(0.3..1.0);
                let y_end = y1 - lowered * h;
                self.c.region(x0, y0, x1, y1, |x, y, _| {
                    if y > y_end {
                        let t = (((y1 - y) / 0.045).fract()) as f32;
                        scale(sc, 0.7 + 0.35 * t) // slats
                    } else {
                        reflection(x, y)
                    }
                });
            }
        }
    }

    /// Mullions and the frame.
    pub(super) fn frame(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, kind: Mullion, colour: Rgb) {
        let f = 0.055;
        let bar = 0.04;
        let (w, h) = (x1 - x0, y1 - y0);
        let mut bars: Vec<[f64; 4]> = Vec::new();
        match kind {
            Mullion::Cross => {
                bars.push([x0 + 0.5 * w - bar / 2.0, y0, x0 + 0.5 * w + bar / 2.0, y1]);
                bars.push([x0, y0 + 0.7 * h - bar / 2.0, x1, y0 + 0.7 * h + bar / 2.0]);
            }
            Mullion::Sash => {
                bars.push([x0 + 0.5 * w - bar / 2.0, y0, x0 + 0.5 * w + bar / 2.0, y1]);
                for k in [1.0 / 3.0, 0.5, 2.0 / 3.0] {
                    let t = if k == 0.5 { bar * 1.5 } else { bar * 0.7 };
                    bars.push([x0, y0 + k * h - t / 2.0, x1, y0 + k * h + t / 2.0]);
                }
            }
            Mullion::Single => {}
            Mullion::Tilt => {
                bars.push([
                    x0 + 0.5 * w - bar / 2.0,
                    y0,
                    x0 + 0.5 * w + bar / 2.0,
                    y0 + 0.78 * h,
                ]);
                bars.push([x0, y0 + 0.78 * h - bar / 2.0, x1, y0 + 0.78 * h + bar / 2.0]);
            }
        }
        for b in bars {
            self.c.fill(b[0], b[1], b[2], b[3], colour);
        }
        self.c.fill(x0, y0, x1, y0 + f, colour);
        self.c.fill(x0, y1 - f, x1, y1, colour);
        self.c.fill(x0, y0, x0 + f, y1, colour);
        self.c.fill(x1 - f, y0, x1, y1, colour);
        self.c.bevel(x0, y0, x1, y1, 0.015, true);
    }
}
