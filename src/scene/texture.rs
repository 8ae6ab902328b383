//! Procedural texture helpers: hashed value and cellular noise, colour utilities, a seeded
//! pseudo-alphabet of glyphs, and `Canvas`, a texture painted in metres that becomes a
//! `Texture`.
//!
//! A canvas covers `width_m x height_m` metres: x runs along the texture's width (the
//! surface's `u`), y along its rows (the surface's `v`), and row 0 is at y = 0. Vertical
//! surfaces in this crate put their origin at the bottom, so on a wall y is the height
//! above the wall's foot. All noise is a pure function of (seed, position), so textures are
//! identical whatever the number of threads that paint them.

use std::path::Path;

use rand::Rng;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

use super::Texture;

/// Linear RGB.
pub type Rgb = [f32; 3];

const K1: u64 = 0x9E37_79B9_7F4A_7C15;
const K2: u64 = 0xC2B2_AE3D_27D4_EB4F;

/// SplitMix64's finalizer: a good 64-bit mixing function.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A hash of a seed and an integer lattice point.
#[inline]
pub fn hash2(seed: u64, x: i64, y: i64) -> u64 {
    mix64(seed ^ (x as u64).wrapping_mul(K1) ^ (y as u64).wrapping_mul(K2).rotate_left(29))
}

/// Blends a joint colour over a stone colour by the joint's coverage of a texel, from the
/// signed distance `sd` (metres, negative inside the joint) and the texel size: analytic
/// anti-aliasing, so that joints thinner than a texel neither vanish nor alias.
#[inline]
pub fn joint(stone: Rgb, joint: Rgb, sd: f64, texel: f64) -> Rgb {
    let cov = (0.5 - sd / texel).clamp(0.0, 1.0) as f32;
    if cov <= 0.0 {
        stone
    } else {
        lerp(stone, joint, cov)
    }
}

/// Signed distance from `f` in [0, period) to the joint band [0, width) that starts each
/// period (negative inside it).
#[inline]
pub fn band_sd(f: f64, width: f64, period: f64) -> f64 {
    if f < width {
        -(f.min(width - f))
    } else {
        (f - width).min(period - f)
    }
}

/// A new seed derived from `seed` and a tag (stable across runs).
pub fn derive(seed: u64, tag: u64) -> u64 {
    mix64(seed.wrapping_add(mix64(tag.wrapping_add(K1))))
}

/// A seeded random generator for painting.
pub fn rng(seed: u64, tag: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(derive(seed, tag))
}

/// Uniform in [0, 1) from a lattice point.
#[inline]
pub fn unit(seed: u64, x: i64, y: i64) -> f32 {
    (hash2(seed, x, y) >> 40) as f32 * (1.0 / 16_777_216.0)
}

#[inline]
fn smooth(t: f32) -> f32 {
    t * t * (3.0 - 2.0 * t)
}

/// Smooth value noise in [0, 1] with unit lattice spacing.
pub fn value(seed: u64, x: f64, y: f64) -> f32 {
    let (fx, fy) = (x.floor(), y.floor());
    let (ix, iy) = (fx as i64, fy as i64);
    let (tx, ty) = (smooth((x - fx) as f32), smooth((y - fy) as f32));
    let a = unit(seed, ix, iy);
    let b = unit(seed, ix + 1, iy);
    let c = unit(seed, ix, iy + 1);
    let d = unit(seed, ix + 1, iy + 1);
    let lo = a + (b - a) * tx;
    let hi = c + (d - c) * tx;
    lo + (hi - lo) * ty
}

/// Fractal sum of `octaves` value-noise octaves (each twice the frequency, half the
/// amplitude, rotated against the last to hide the lattice), normalized to [0, 1].
pub fn fbm(seed: u64, x: f64, y: f64, octaves: u32) -> f32 {
    let (mut x, mut y) = (x, y);
    let (mut amp, mut sum, mut norm) = (1.0f32, 0.0f32, 0.0f32);
    for i in 0..octaves {
        sum += amp * value(seed.wrapping_add((i as u64).wrapping_mul(K2)), x, y);
        norm += amp;
        amp *= 0.5;
        let nx = 1.6 * x - 1.2 * y + 17.31;
        let ny = 1.2 * x + 1.6 * y - 9.13;
        x = nx;
        y = ny;
    }
    sum / norm
}

/// The nearest and second-nearest feature points of jittered cellular (Worley) noise with
/// unit cells.
#[derive(Debug, Clone, Copy)]
pub struct Cell {
    /// Distance to the nearest feature point.
    pub f1: f64,
    /// Distance to the second nearest.
    pub f2: f64,
    /// A hash identifying the nearest point's cell.
    pub id: u64,
}

pub fn cellular(seed: u64, x: f64, y: f64, jitter: f64) -> Cell {
    let (ix, iy) = (x.floor() as i64, y.floor() as i64);
    let (mut f1, mut f2, mut id) = (f64::MAX, f64::MAX, 0u64);
    for dy in -1..=1 {
        for dx in -1..=1 {
            let (cx, cy) = (ix + dx, iy + dy);
            let h = hash2(seed, cx, cy);
            let ox = ((h & 0xFFFF) as f64 / 65536.0 - 0.5) * jitter;
            let oy = (((h >> 16) & 0xFFFF) as f64 / 65536.0 - 0.5) * jitter;
            let (px, py) = (cx as f64 + 0.5 + ox, cy as f64 + 0.5 + oy);
            let d = (px - x).powi(2) + (py - y).powi(2);
            if d < f1 {
                f2 = f1;
                f1 = d;
                id = h;
            } else if d < f2 {
                f2 = d;
            }
        }
    }
    Cell {
        f1: f1.sqrt(),
        f2: f2.sqrt(),
        id,
    }
}

// ---------------------------------------------------------------------------------------
// Colour

pub fn to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

pub fn to_srgb(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// An sRGB colour written as 0xRRGGBB, in linear RGB.
pub fn srgb(hex: u32) -> Rgb {
    let ch = |s: u32| to_linear(((hex >> s) & 0xFF) as f32 / 255.0);
    [ch(16), ch(8), ch(0)]
}

/// Hue (turns), saturation and value in sRGB terms, returned linear.
pub fn hsv(h: f32, s: f32, v: f32) -> Rgb {
    let h = h.rem_euclid(1.0) * 6.0;
    let c = v * s;
    let x = c * (1.0 - ((h % 2.0) - 1.0).abs());
    let (r, g, b) = match h as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    [to_linear(r + m), to_linear(g + m), to_linear(b + m)]
}

#[inline]
pub fn lerp(a: Rgb, b: Rgb, t: f32) -> Rgb {
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
    ]
}

#[inline]
pub fn scale(a: Rgb, k: f32) -> Rgb {
    [a[0] * k, a[1] * k, a[2] * k]
}

#[inline]
pub fn clamp(a: Rgb) -> Rgb {
    [
        a[0].clamp(0.0, 1.0),
        a[1].clamp(0.0, 1.0),
        a[2].clamp(0.0, 1.0),
    ]
}

/// `c` with its brightness scaled by up to +-`amount` and each channel by a third of that.
pub fn vary(rng: &mut impl Rng, c: Rgb, amount: f32) -> Rgb {
    let k = 1.0 + rng.gen_range(-amount..=amount);
    let a = amount / 3.0;
    clamp([
        c[0] * k * (1.0 + rng.gen_range(-a..=a)),
        c[1] * k * (1.0 + rng.gen_range(-a..=a)),
        c[2] * k * (1.0 + rng.gen_range(-a..=a)),
    ])
}

/// A colour picked from sRGB hex values and varied by `amount` (see `vary`).
pub fn vpick(rng: &mut impl Rng, hex: &[u32], amount: f32) -> Rgb {
    let c = srgb(pick(rng, hex));
    vary(rng, c, amount)
}

pub fn pick<T: Copy>(rng: &mut impl Rng, items: &[T]) -> T {
    items[rng.gen_range(0..items.len())]
}

/// Grey level of a linear colour.
pub fn luma(c: Rgb) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

// ---------------------------------------------------------------------------------------
// Canvas

/// A texture being painted, addressed in metres (see the module documentation).
#[derive(Debug, Clone)]
pub struct Canvas {
    pub w: usize,
    pub h: usize,
    /// Texels per metre along x and y.
    pub sx: f64,
    pub sy: f64,
    pub px: Vec<Rgb>,
}

impl Canvas {
    pub fn new(w: usize, h: usize, width_m: f64, height_m: f64) -> Self {
        assert!(
            w > 0 && h > 0 && width_m > 0.0 && height_m > 0.0,
            "canvas size"
        );
        Canvas {
            w,
            h,
            sx: w as f64 / width_m,
            sy: h as f64 / height_m,
            px: vec![[0.5; 3]; w * h],
        }
    }

    /// A canvas with about `density` texels per metre (at least 4 texels a side).
    pub fn with_density(width_m: f64, height_m: f64, density: f64) -> Self {
        let w = ((width_m * density).round() as usize).max(4);
        let h = ((height_m * density).round() as usize).max(4);
        Canvas::new(w, h, width_m, height_m)
    }

    /// The larger texel side in metres.
    pub fn texel(&self) -> f64 {
        1.0 / self.sx.min(self.sy)
    }

    pub fn width_m(&self) -> f64 {
        self.w as f64 / self.sx
    }

    pub fn height_m(&self) -> f64 {
        self.h as f64 / self.sy
    }

    /// Sets every texel from its centre's position, rows in parallel.
    pub fn shade<F: Fn(f64, f64) -> Rgb + Sync>(&mut self, f: F) {
        let (sx, sy, w) = (self.sx, self.sy, self.w);
        self.px.par_chunks_mut(w).enumerate().for_each(|(j, row)| {
            let y = (j as f64 + 0.5) / sy;
            for (i, p) in row.iter_mut().enumerate() {
                *p = f((i as f64 + 0.5) / sx, y);
            }
        });
    }

    /// Like `shade`, averaging n x n samples per texel (for patterns with fine joints).
    pub fn shade_ss<F: Fn(f64, f64) -> Rgb + Sync>(&mut self, n: usize, f: F) {
        let (sx, sy, w) = (self.sx, self.sy, self.w);
        let inv = 1.0 / (n * n) as f32;
        self.px.par_chunks_mut(w).enumerate().for_each(|(j, row)| {
            for (i, p) in row.iter_mut().enumerate() {
                let mut acc = [0.0f32; 3];
                for a in 0..n {
                    let y = (j as f64 + (a as f64 + 0.5) / n as f64) / sy;
                    for b in 0..n {
                        let x = (i as f64 + (b as f64 + 0.5) / n as f64) / sx;
                        let c = f(x, y);
                        acc[0] += c[0];
                        acc[1] += c[1];
                        acc[2] += c[2];
                    }
                }
                *p = scale(acc, inv);
            }
        });
    }

    /// Replaces every texel by `f(x, y, old)`, rows in parallel.
    pub fn map<F: Fn(f64, f64, Rgb) -> Rgb + Sync>(&mut self, f: F) {
        let (sx, sy, w) = (self.sx, self.sy, self.w);
        self.px.par_chunks_mut(w).enumerate().for_each(|(j, row)| {
            let y = (j as f64 + 0.5) / sy;
            for (i, p) in row.iter_mut().enumerate() {
                *p = f((i as f64 + 0.5) / sx, y, *p);
            }
        });
    }

    fn span(lo: f64, hi: f64, scale: f64, n: usize) -> (usize, usize) {
        let a = (lo * scale - 0.5).ceil().max(0.0) as usize;
        let b = ((hi * scale - 0.5).floor() + 1.0).clamp(0.0, n as f64) as usize;
        (a.min(n), b)
    }

    /// Replaces the texels whose centres lie in [x0, x1) x [y0, y1) by `f(x, y, old)`.
    pub fn region<F: FnMut(f64, f64, Rgb) -> Rgb>(
        &mut self,
        x0: f64,
        y0: f64,
        x1: f64,
        y1: f64,
        mut f: F,
    ) {
        let (i0, i1) = Self::span(x0.min(x1), x0.max(x1), self.sx, self.w);
        let (j0, j1) = Self::span(y0.min(y1), y0.max(y1), self.sy, self.h);
        for j in j0..j1 {
            let y = (j as f64 + 0.5) / self.sy;
            for i in i0..i1 {
                let x = (i as f64 + 0.5) / self.sx;
                let p = &mut self.px[j * self.w + i];
                *p = f(x, y, *p);
            }
        }
    }

    pub fn fill(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, c: Rgb) {
        self.region(x0, y0, x1, y1, |_, _, _| c);
    }

    pub fn blend(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, c: Rgb, a: f32) {
        self.region(x0, y0, x1, y1, |_, _, o| lerp(o, c, a));
    }

    /// Multiplies the texels of a rectangle by `k`.
    pub fn darken(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, k: f32) {
        self.region(x0, y0, x1, y1, |_, _, o| scale(o, k));
    }

    /// A filled ellipse with a soft edge about one texel wide.
    pub fn ellipse(&mut self, cx: f64, cy: f64, rx: f64, ry: f64, c: Rgb, a: f32) {
        let texel = 1.0 / self.sx.min(self.sy);
        let r = rx.min(ry).max(1e-6);
        self.region(
            cx - rx - texel,
            cy - ry - texel,
            cx + rx + texel,
            cy + ry + texel,
            |x, y, o| {
                let d = (((x - cx) / rx).powi(2) + ((y - cy) / ry).powi(2)).sqrt();
                let cov = (((1.0 - d) * r / texel) + 0.5).clamp(0.0, 1.0) as f32;
                lerp(o, c, cov * a)
            },
        );
    }

    pub fn disc(&mut self, cx: f64, cy: f64, r: f64, c: Rgb) {
        self.ellipse(cx, cy, r, r, c, 1.0);
    }

    /// A ring between radii r0 < r1.
    pub fn ring(&mut self, cx: f64, cy: f64, r0: f64, r1: f64, c: Rgb, a: f32) {
        let texel = 1.0 / self.sx.min(self.sy);
        self.region(
            cx - r1 - texel,
            cy - r1 - texel,
            cx + r1 + texel,
            cy + r1 + texel,
            |x, y, o| {
                let d = ((x - cx).powi(2) + (y - cy).powi(2)).sqrt();
                let inside = ((r1 - d) / texel + 0.5).clamp(0.0, 1.0)
                    * ((d - r0) / texel + 0.5).clamp(0.0, 1.0);
                lerp(o, c, inside as f32 * a)
            },
        );
    }

    /// A thick line segment with round caps and a soft edge.
    pub fn segment(&mut self, a: (f64, f64), b: (f64, f64), width: f64, c: Rgb, alpha: f32) {
        let texel = 1.0 / self.sx.min(self.sy);
        let hw = 0.5 * width.max(0.5 * texel);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = (dx * dx + dy * dy).max(1e-12);
        let pad = hw + texel;
        self.region(
            a.0.min(b.0) - pad,
            a.1.min(b.1) - pad,
            a.0.max(b.0) + pad,
            a.1.max(b.1) + pad,
            |x, y, o| {
                let t = (((x - a.0) * dx + (y - a.1) * dy) / len2).clamp(0.0, 1.0);
                let d = ((x - a.0 - t * dx).powi(2) + (y - a.1 - t * dy).powi(2)).sqrt();
                let cov = ((hw - d) / texel + 0.5).clamp(0.0, 1.0) as f32;
                if cov > 0.0 {
                    lerp(o, c, cov * alpha)
                } else {
                    o
                }
            },
        );
    }

    pub fn polyline(&mut self, pts: &[(f64, f64)], width: f64, c: Rgb, alpha: f32) {
        for w in pts.windows(2) {
            self.segment(w[0], w[1], width, c, alpha);
        }
    }

    /// A smooth Catmull-Rom curve through `ctrl`.
    pub fn curve(&mut self, ctrl: &[(f64, f64)], width: f64, c: Rgb, alpha: f32) {
        if ctrl.len() < 2 {
            return;
        }
        let mut pts = Vec::new();
        let n = ctrl.len();
        for i in 0..n - 1 {
            let p0 = ctrl[i.saturating_sub(1)];
            let (p1, p2) = (ctrl[i], ctrl[i + 1]);
            let p3 = ctrl[(i + 2).min(n - 1)];
            for k in 0..8 {
                let t = k as f64 / 8.0;
                let (t2, t3) = (t * t, t * t * t);
                let f = |a: f64, b: f64, c: f64, d: f64| {
                    0.5 * (2.0 * b
                        + (-a + c) * t
                        + (2.0 * a - 5.0 * b + 4.0 * c - d) * t2
                        + (-a + 3.0 * b - 3.0 * c + d) * t3)
                };
                pts.push((f(p0.0, p1.0, p2.0, p3.0), f(p0.1, p1.1, p2.1, p3.1)));
            }
        }
        pts.push(ctrl[n - 1]);
        // Draw with a little overlap suppression: alpha < 1 strokes would double at joints,
        // acceptable for paint.
        self.polyline(&pts, width, c, alpha);
    }

    /// A bevelled rectangle: lighter top and left edges, darker bottom and right, as a
    /// raised (`raised = true`) or sunken panel lit from above.
    pub fn bevel(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, edge: f64, raised: bool) {
        let (hi, lo) = if raised { (1.18, 0.72) } else { (0.72, 1.15) };
        self.region(x0, y1 - edge, x1, y1, |_, _, o| scale(o, hi));
        self.region(x0, y0, x1, y0 + edge, |_, _, o| scale(o, lo));
        self.region(x0, y0 + edge, x0 + edge, y1 - edge, |_, _, o| {
            scale(o, 0.5 * (hi + 1.0))
        });
        self.region(x1 - edge, y0 + edge, x1, y1 - edge, |_, _, o| {
            scale(o, 0.5 * (lo + 1.0))
        });
    }

    /// Adds per-texel grain (+-`amount`, multiplicative) and a mid-scale mottling.
    pub fn grain(&mut self, seed: u64, amount: f32, mottle: f32, mottle_scale: f64) {
        let (sx, sy) = (self.sx, self.sy);
        self.map(|x, y, o| {
            let g = unit(seed, (x * sx) as i64, (y * sy) as i64) - 0.5;
            let m = fbm(seed ^ 0x55, x / mottle_scale, y / mottle_scale, 3) - 0.5;
            scale(o, (1.0 + 2.0 * amount * g) * (1.0 + 2.0 * mottle * m))
        });
    }

    pub fn into_texture(self) -> Texture {
        let texels = self.px.into_iter().map(clamp).collect();
        Texture::new(self.w as u32, self.h as u32, texels)
    }
}

/// Writes a texture as an 8-bit sRGB PNG (for looking at textures while developing).
/// `flip` puts row 0 at the bottom of the image, as on a wall.
pub fn write_png(texture: &Texture, path: &Path, flip: bool) -> image::ImageResult<()> {
    let (w, h) = (texture.width, texture.height);
    let mut img = image::RgbImage::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let c = texture.at(x, if flip { h - 1 - y } else { y });
            let q = |v: f32| (to_srgb(v) * 255.0 + 0.5) as u8;
            img.put_pixel(x, y, image::Rgb([q(c[0]), q(c[1]), q(c[2])]));
        }
    }
    img.save(path)
}

// ---------------------------------------------------------------------------------------
// Glyphs: a seeded pseudo-alphabet, so that signs and posters carry text-like structure
// without being legible.

/// A straight stroke of a glyph, from one point to another.
type Stroke = ((f64, f64), (f64, f64));

#[derive(Debug, Clone)]
pub struct Glyphs {
    /// Per glyph, strokes between points of a unit box (x in [0, 0.7], y in [0, 1]).
    strokes: Vec<Vec<Stroke>>,
}

impl Glyphs {
    pub fn new(seed: u64, count: usize) -> Self {
        let mut r = rng(seed, 0x91f);
        let node = |i: i32, j: i32| (i as f64 * 0.35, j as f64 * 0.25);
        let strokes = (0..count)
            .map(|_| {
                let n = r.gen_range(2..=4);
                let mut at = (r.gen_range(0..3), r.gen_range(0..5));
                let mut s = Vec::with_capacity(n);
                for _ in 0..n {
                    if r.gen_bool(0.35) {
                        at = (r.gen_range(0..3), r.gen_range(0..5));
                    }
                    let mut to = at;
                    while to == at {
                        to = (
                            (at.0 + r.gen_range(-2..=2)).clamp(0, 2),
                            (at.1 + r.gen_range(-4..=4)).clamp(0, 4),
                        );
                    }
                    s.push((node(at.0, at.1), node(to.0, to.1)));
                    at = to;
                }
                s
            })
            .collect();
        Glyphs { strokes }
    }

    pub fn len(&self) -> usize {
        self.strokes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.strokes.is_empty()
    }

    /// Draws glyph `g` with its lower-left corner at (x, y) and height `size`; `italic`
    /// slants it. Returns the advance.
    #[allow(clippy::too_many_arguments)]
    pub fn draw(
        &self,
        c: &mut Canvas,
        g: usize,
        x: f64,
        y: f64,
        size: f64,
        weight: f64,
        italic: f64,
        colour: Rgb,
    ) -> f64 {
        for &((ax, ay), (bx, by)) in &self.strokes[g % self.strokes.len()] {
            let p = (x + (ax + italic * ay) * size, y + ay * size);
            let q = (x + (bx + italic * by) * size, y + by * size);
            c.segment(p, q, weight * size, colour, 1.0);
        }
        0.95 * size
    }

    /// A line of random words from x0 to at most x1 at baseline y; returns the end x.
    #[allow(clippy::too_many_arguments)]
    pub fn line(
        &self,
        c: &mut Canvas,
        r: &mut impl Rng,
        x0: f64,
        x1: f64,
        y: f64,
        size: f64,
        weight: f64,
        colour: Rgb,
    ) -> f64 {
        let mut x = x0;
        loop {
            let word = r.gen_range(2..=7);
            if x + word as f64 * 0.95 * size > x1 {
                return x;
            }
            for _ in 0..word {
                x += self.draw(
                    c,
                    r.gen_range(0..self.len()),
                    x,
                    y,
                    size,
                    weight,
                    0.0,
                    colour,
                );
            }
            x += 0.6 * size;
        }
    }

    /// A word of `n` random glyphs centred on (cx, y); returns its width.
    #[allow(clippy::too_many_arguments)]
    pub fn word_centred(
        &self,
        c: &mut Canvas,
        r: &mut impl Rng,
        n: usize,
        cx: f64,
        y: f64,
        size: f64,
        weight: f64,
        colour: Rgb,
    ) -> f64 {
        let w = n as f64 * 0.95 * size;
        let mut x = cx - 0.5 * w;
        for _ in 0..n {
            x += self.draw(
                c,
                r.gen_range(0..self.len()),
                x,
                y,
                size,
                weight,
                0.0,
                colour,
            );
        }
        w
    }
}

// ---------------------------------------------------------------------------------------
// Materials: colour as a function of position (metres) for whole-surface fills.

/// Plaster or render: `base` with large repaint patches, mid-scale mottling and grain.
pub fn plaster(seed: u64, x: f64, y: f64, base: Rgb) -> Rgb {
    let large = fbm(seed, x * 0.12, y * 0.12, 3) - 0.5;
    let mid = fbm(seed ^ 1, x * 1.3, y * 1.3, 3) - 0.5;
    let fine = value(seed ^ 2, x * 40.0, y * 40.0) - 0.5;
    scale(base, 1.0 + 0.22 * large + 0.10 * mid + 0.07 * fine)
}

/// Brick bond parameters.
#[derive(Debug, Clone, Copy)]
pub struct Bricks {
    pub length: f64,
    pub course: f64,
    pub joint: f64,
    pub brick: Rgb,
    pub mortar: Rgb,
    /// Fraction of dark (over-burnt) bricks.
    pub dark: f32,
}

/// Running-bond brickwork; `texel` is the texel size in metres (for anti-aliased joints).
pub fn brick(seed: u64, x: f64, y: f64, b: &Bricks, texel: f64) -> Rgb {
    let row = (y / b.course).floor();
    let shift = if (row as i64) & 1 == 0 {
        0.0
    } else {
        0.5 * b.length
    };
    let xs = x + shift;
    let col = (xs / b.length).floor();
    let (fx, fy) = (xs - col * b.length, y - row * b.course);
    let h = hash2(seed, col as i64, row as i64);
    let noise = value(seed ^ 7, x * 25.0, y * 25.0) - 0.5;
    let sd = band_sd(fx, b.joint, b.length).min(band_sd(fy, b.joint, b.course));
    // Mortar weathers towards the brick colour, unevenly.
    let weather = 0.25 + 0.35 * value(seed ^ 11, x * 1.5, y * 1.5);
    let mortar = scale(lerp(b.mortar, b.brick, weather), 1.0 + 0.25 * noise);
    if sd < -texel {
        return mortar;
    }
    let r = ((h >> 8) & 0xFFFF) as f32 / 65536.0;
    let g = ((h >> 24) & 0xFFFF) as f32 / 65536.0;
    let mut c = scale(b.brick, 0.66 + 0.62 * r * r);
    c[0] *= 0.95 + 0.1 * g;
    c[2] *= 1.05 - 0.1 * g;
    if ((h >> 40) & 0xFFFF) as f32 / 65536.0 < b.dark {
        c = scale(c, 0.55);
    }
    // Texture within the brick and darker arrises.
    let edge = (sd / 0.012).clamp(0.0, 1.0) as f32;
    let c = scale(c, (0.86 + 0.14 * edge) * (1.0 + 0.3 * noise));
    joint(c, mortar, sd, texel)
}

/// Courses of dressed stone with irregular block lengths: per course (bottom y, top y,
/// the block boundaries along x).
#[derive(Debug, Clone)]
pub struct Ashlar {
    pub courses: Vec<(f64, f64, Vec<f64>)>,
    pub stone: Rgb,
    pub joint_colour: Rgb,
    pub joint: f64,
}

impl Ashlar {
    pub fn new(
        r: &mut impl Rng,
        width: f64,
        height: f64,
        course: (f64, f64),
        block: (f64, f64),
        stone: Rgb,
        joint_colour: Rgb,
    ) -> Self {
        let mut courses = Vec::new();
        let mut y = 0.0;
        while y < height {
            let h = r.gen_range(course.0..=course.1);
            let mut xs = vec![-r.gen_range(0.0..block.0)];
            while *xs.last().unwrap() < width {
                let l = r.gen_range(block.0..=block.1);
                xs.push(xs.last().unwrap() + l);
            }
            courses.push((y, y + h, xs));
            y += h;
        }
        Ashlar {
            courses,
            stone,
            joint_colour,
            joint: 0.012,
        }
    }

    /// The colour at (x, y); `texel` is the texel size in metres.
    pub fn at(&self, seed: u64, x: f64, y: f64, texel: f64) -> Rgb {
        let ci = self
            .courses
            .partition_point(|c| c.1 <= y)
            .min(self.courses.len() - 1);
        let (y0, y1, xs) = &self.courses[ci];
        let bi = xs.partition_point(|&b| b <= x).max(1) - 1;
        let (x0, x1) = (xs[bi], xs[(bi + 1).min(xs.len() - 1)]);
        let d = (x - x0).min(x1 - x).min(y - y0).min(y1 - y);
        let sd = d - self.joint;
        let n = fbm(seed ^ 3, x * 6.0, y * 6.0, 2) - 0.5;
        let jc = scale(self.joint_colour, 1.0 + 0.3 * n);
        if sd < -texel {
            return jc;
        }
        let h = hash2(seed, bi as i64, ci as i64);
        let k = 0.82 + 0.32 * ((h & 0xFFFF) as f32 / 65536.0);
        let hue = ((h >> 16) & 0xFFFF) as f32 / 65536.0 - 0.5;
        let stone = [
            self.stone[0] * (1.0 + 0.1 * hue),
            self.stone[1],
            self.stone[2] * (1.0 - 0.12 * hue),
        ];
        let within = fbm(seed ^ h, x * 2.5, y * 2.5, 3) - 0.5;
        let pits = if unit(seed ^ 9, (x * 60.0) as i64, (y * 60.0) as i64) > 0.985 {
            0.7
        } else {
            1.0
        };
        let arris = (sd / 0.03).clamp(0.0, 1.0) as f32;
        // Weathering: darker towards the bottom of each block.
        let low = (1.0 - ((y - y0) / (y1 - y0)) as f32).powi(3) * 0.12;
        let c = scale(
            stone,
            k * (1.0 + 0.25 * within + 0.1 * n) * (0.85 + 0.15 * arris) * (1.0 - low) * pits,
        );
        joint(c, jc, sd, texel)
    }
}

/// Concrete: grey with aggregate speckle, formwork tie holes optional.
pub fn concrete(seed: u64, x: f64, y: f64, base: Rgb) -> Rgb {
    let m = fbm(seed, x * 0.8, y * 0.8, 4) - 0.5;
    let s = unit(seed ^ 5, (x * 80.0) as i64, (y * 80.0) as i64);
    let speck = if s > 0.93 {
        0.82
    } else if s < 0.05 {
        1.12
    } else {
        1.0
    };
    scale(base, (1.0 + 0.22 * m) * speck)
}

/// Wood with grain along x.
pub fn wood(seed: u64, x: f64, y: f64, base: Rgb) -> Rgb {
    let warp = fbm(seed, x * 0.7, y * 3.0, 3) as f64;
    let rings = ((y * 38.0 + warp * 6.0).sin() * 0.5 + 0.5) as f32;
    let fine = value(seed ^ 4, x * 4.0, y * 120.0) - 0.5;
    scale(base, 0.82 + 0.22 * rings + 0.12 * fine)
}

/// Grass seen from above.
pub fn grass(seed: u64, x: f64, y: f64) -> Rgb {
    let patch = fbm(seed, x * 0.35, y * 0.35, 4);
    let clump = fbm(seed ^ 1, x * 4.0, y * 4.0, 3);
    let blade = unit(seed ^ 2, (x * 90.0) as i64, (y * 90.0) as i64);
    let dry = ((patch - 0.55) * 4.0).clamp(0.0, 1.0);
    let green = lerp(srgb(0x4f7a2c), srgb(0x7d8a3a), dry);
    let mut c = scale(green, 0.6 + 0.55 * clump + 0.35 * (blade - 0.5));
    if blade > 0.995 {
        c = lerp(c, srgb(0xe8e2c0), 0.8); // a daisy
    }
    c
}

/// Gravel: small stones of varied colour.
pub fn gravel(seed: u64, x: f64, y: f64) -> Rgb {
    let cell = cellular(seed, x * 28.0, y * 28.0, 0.9);
    let h = cell.id;
    let tone = 0.55 + 0.6 * ((h & 0xFFFF) as f32 / 65536.0);
    let hue = ((h >> 16) & 0xFF) as f32 / 255.0;
    let base = lerp(srgb(0xb8ab94), srgb(0x8c8d8a), hue);
    let gap = ((cell.f2 - cell.f1) * 6.0).min(1.0) as f32;
    let shade = 1.0 - (cell.f1 as f32 * 0.6);
    scale(
        base,
        tone * (0.45 + 0.55 * gap) * shade * (0.85 + 0.3 * fbm(seed ^ 3, x * 0.5, y * 0.5, 2)),
    )
}

/// Asphalt: dark with light aggregate.
pub fn asphalt(seed: u64, x: f64, y: f64) -> Rgb {
    let m = fbm(seed, x * 0.25, y * 0.25, 4) - 0.5;
    let s = unit(seed ^ 8, (x * 70.0) as i64, (y * 70.0) as i64);
    let speck = if s > 0.9 { 1.6 } else { 0.9 + 0.2 * s };
    scale(srgb(0x4a4a4a), (1.0 + 0.35 * m) * speck)
}

/// Earth / soil.
pub fn soil(seed: u64, x: f64, y: f64) -> Rgb {
    let m = fbm(seed, x * 2.0, y * 2.0, 4);
    let s = unit(seed ^ 6, (x * 70.0) as i64, (y * 70.0) as i64);
    scale(srgb(0x5a4030), 0.6 + 0.6 * m + 0.2 * (s - 0.5))
}

/// Foliage seen from above or the side: clustered leaves.
pub fn foliage(seed: u64, x: f64, y: f64, hue: f32) -> Rgb {
    let cell = cellular(seed, x * 14.0, y * 14.0, 1.0);
    let tone = ((cell.id & 0xFFFF) as f32 / 65536.0) * 0.5 + 0.5;
    let lit = 1.0 - cell.f1 as f32 * 0.8;
    let big = fbm(seed ^ 2, x * 1.5, y * 1.5, 3);
    let leaf = hsv(
        0.22 + 0.08 * hue + 0.04 * (tone - 0.75),
        0.6,
        0.25 + 0.35 * tone,
    );
    scale(leaf, lit * (0.5 + big))
}

// ---------------------------------------------------------------------------------------
// Decorations painted onto canvases.

/// A bright palette for signs, posters and graffiti.
pub fn bright(r: &mut impl Rng) -> Rgb {
    hsv(
        r.gen_range(0.0..1.0),
        r.gen_range(0.55..0.95),
        r.gen_range(0.6..0.98),
    )
}

/// A poster: coloured background, a picture (shapes), a title and lines of small text;
/// sometimes faded, torn or stuck over.
#[allow(clippy::too_many_arguments)]
pub fn poster(c: &mut Canvas, r: &mut impl Rng, glyphs: &Glyphs, x0: f64, y0: f64, w: f64, h: f64) {
    let bg = if r.gen_bool(0.4) {
        srgb(0xf0ede4)
    } else {
        bright(r)
    };
    let seed = r.r#gen::<u64>();
    c.region(x0, y0, x0 + w, y0 + h, |x, y, _| {
        scale(bg, 0.92 + 0.16 * fbm(seed, x * 3.0, y * 3.0, 2))
    });
    // Picture.
    let (px0, py0, px1, py1) = (x0 + 0.08 * w, y0 + 0.3 * h, x0 + 0.92 * w, y0 + 0.78 * h);
    match r.gen_range(0..4) {
        0 => {
            let (a, b) = (bright(r), bright(r));
            let s2 = r.r#gen::<u64>();
            c.region(px0, py0, px1, py1, |x, y, _| {
                lerp(a, b, fbm(s2, x * 2.5, y * 2.5, 4))
            });
        }
        1 => {
            c.fill(px0, py0, px1, py1, bright(r));
            for _ in 0..r.gen_range(2..6) {
                let rad = r.gen_range(0.08..0.3) * w;
                let (cx, cy) = (r.gen_range(px0..px1), r.gen_range(py0..py1));
                c.ellipse(cx, cy, rad, rad, bright(r), 1.0);
            }
            c.region(px1, py0, px1 + 0.09 * w, py1, |_, _, _| bg);
            c.region(px0 - 0.09 * w, py0, px0, py1, |_, _, _| bg);
        }
        2 => {
            let n = r.gen_range(3..8);
            let cols: Vec<Rgb> = (0..n).map(|_| bright(r)).collect();
            let ang: f64 = r.gen_range(-1.0..1.0);
            c.region(px0, py0, px1, py1, |x, y, _| {
                let k = (((x + ang * y) / (0.06 * w)).floor() as i64).rem_euclid(n as i64) as usize;
                cols[k]
            });
        }
        _ => {
            // A face-like or figure-like silhouette on a gradient.
            let (a, b, s) = (bright(r), bright(r), scale(bright(r), 0.3));
            c.region(px0, py0, px1, py1, |_, y, _| {
                lerp(a, b, ((y - py0) / (py1 - py0)) as f32)
            });
            let cx = 0.5 * (px0 + px1) + r.gen_range(-0.15..0.15) * w;
            c.ellipse(
                cx,
                py0 + 0.62 * (py1 - py0),
                0.13 * w,
                0.13 * w * 1.2,
                s,
                1.0,
            );
            c.ellipse(
                cx,
                py0 + 0.12 * (py1 - py0),
                0.3 * w,
                0.35 * (py1 - py0),
                s,
                1.0,
            );
            c.region(px0, py0 - 0.01, px1, py0, |_, _, _| bg);
        }
    }
    let ink = if luma(bg) > 0.3 {
        srgb(0x1a1a1a)
    } else {
        srgb(0xf4f4f0)
    };
    let title = 0.09 * h;
    let n = ((0.84 * w) / (0.95 * title)).floor().clamp(2.0, 9.0) as usize;
    let n = r.gen_range(2..=n);
    glyphs.word_centred(c, r, n, x0 + 0.5 * w, y0 + 0.82 * h, title, 0.16, ink);
    let small = 0.028 * h;
    let mut y = y0 + 0.2 * h;
    while y > y0 + 0.04 * h {
        glyphs.line(c, r, x0 + 0.08 * w, x0 + 0.92 * w, y, small, 0.18, ink);
        y -= 2.0 * small;
    }
    if r.gen_bool(0.3) {
        // Faded by the sun.
        c.region(x0, y0, x0 + w, y0 + h, |_, _, o| {
            lerp(o, [0.75, 0.75, 0.72], 0.35)
        });
    }
    if r.gen_bool(0.35) {
        // A torn corner showing what is beneath (darkened paper).
        let t = r.gen_range(0.15..0.4) * w.min(h);
        let (cx, cy) = (
            if r.gen_bool(0.5) { x0 } else { x0 + w },
            if r.gen_bool(0.5) { y0 } else { y0 + h },
        );
        let paper = srgb(0xd8d2c0);
        c.region(cx - t, cy - t, cx + t, cy + t, |x, y, o| {
            if (x - cx).abs() + (y - cy).abs()
                < t * (0.8 + 0.4 * value(seed, x * 40.0, y * 40.0) as f64)
            {
                paper
            } else {
                o
            }
        });
    }
}

/// A sign board: background, a border and one or two lines of large glyphs.
#[allow(clippy::too_many_arguments)]
pub fn sign(
    c: &mut Canvas,
    r: &mut impl Rng,
    glyphs: &Glyphs,
    x0: f64,
    y0: f64,
    w: f64,
    h: f64,
    bg: Rgb,
    fg: Rgb,
) {
    c.fill(x0, y0, x0 + w, y0 + h, bg);
    let b = 0.06 * h.min(w);
    c.fill(x0, y0, x0 + w, y0 + b, fg);
    c.fill(x0, y0 + h - b, x0 + w, y0 + h, fg);
    c.fill(x0, y0, x0 + b, y0 + h, fg);
    c.fill(x0 + w - b, y0, x0 + w, y0 + h, fg);
    let lines = if h > 0.35 * w && r.gen_bool(0.6) {
        2
    } else {
        1
    };
    let size = (0.62 * h / lines as f64).min(0.9 * w / 3.0);
    for l in 0..lines {
        let max = ((w - 4.0 * b) / (0.95 * size)).floor().max(1.0) as usize;
        let n = r.gen_range(max.clamp(1, 2)..=max.max(1));
        let y = y0 + h - (l as f64 + 1.0) * h / lines as f64 + 0.5 * (h / lines as f64 - size);
        glyphs.word_centred(c, r, n, x0 + 0.5 * w, y, size, 0.17, fg);
    }
    // A little logo disc on some signs.
    if r.gen_bool(0.4) && w > 3.0 * h {
        c.disc(x0 + 0.6 * h, y0 + 0.5 * h, 0.3 * h, bright(r));
    }
}

/// Graffiti: a couple of fat outlined tags and some thin scribbles.
pub fn graffiti(
    c: &mut Canvas,
    r: &mut impl Rng,
    glyphs: &Glyphs,
    x0: f64,
    y0: f64,
    w: f64,
    h: f64,
) {
    let fill = bright(r);
    let outline = if r.gen_bool(0.5) {
        srgb(0x101010)
    } else {
        bright(r)
    };
    let size = r.gen_range(0.45..0.85) * h;
    let mut x = x0;
    let italic = r.gen_range(-0.2..0.35);
    let y = y0 + r.gen_range(0.0..(h - size).max(0.01));
    let ids: Vec<usize> = (0..r.gen_range(3..7))
        .map(|_| r.gen_range(0..glyphs.len()))
        .collect();
    for &g in &ids {
        if x + size > x0 + w {
            break;
        }
        glyphs.draw(c, g, x, y, size, 0.3, italic, outline);
        x += 0.8 * size;
    }
    x = x0;
    for &g in &ids {
        if x + size > x0 + w {
            break;
        }
        glyphs.draw(c, g, x, y, size, 0.2, italic, fill);
        x += 0.8 * size;
    }
    for _ in 0..r.gen_range(1..4) {
        let col = bright(r);
        let pts: Vec<(f64, f64)> = (0..r.gen_range(3..7))
            .map(|_| (x0 + r.gen_range(0.0..w), y0 + r.gen_range(0.0..h)))
            .collect();
        c.curve(&pts, r.gen_range(0.01..0.03), col, 0.9);
    }
}

/// Dark streaks running down from y_top (rain washing dirt from a sill or cornice).
pub fn streaks(
    c: &mut Canvas,
    seed: u64,
    x0: f64,
    x1: f64,
    y_top: f64,
    length: f64,
    strength: f32,
) {
    c.region(x0, y_top - length, x1, y_top, |x, y, o| {
        let along = ((y_top - y) / length) as f32;
        let s = fbm(seed, x * 18.0, y * 0.8, 3);
        let edge = (((x - x0).min(x1 - x) / (0.15 * (x1 - x0)).max(1e-3)) as f32).min(1.0);
        let k = strength * ((s - 0.35) * 2.5).clamp(0.0, 1.0) * (1.0 - along).powf(1.5) * edge;
        scale(o, 1.0 - k)
    });
}

/// A crack: a jagged dark line wandering from (x, y) for about `length` metres, with a
/// branch or two.
pub fn crack(c: &mut Canvas, r: &mut impl Rng, x: f64, y: f64, length: f64, colour: Rgb) {
    let mut stack = vec![(x, y, r.gen_range(0.0..std::f64::consts::TAU), length, 0.012)];
    while let Some((mut px, mut py, mut a, len, width)) = stack.pop() {
        let mut pts = vec![(px, py)];
        let mut done = 0.0;
        while done < len {
            let step = r.gen_range(0.03..0.12);
            a += r.gen_range(-0.6..0.6);
            px += step * a.cos();
            py += step * a.sin();
            pts.push((px, py));
            done += step;
            if r.gen_bool(0.04) && stack.len() < 4 {
                stack.push((
                    px,
                    py,
                    a + r.gen_range(-1.2..1.2),
                    (len - done) * 0.5,
                    width * 0.7,
                ));
            }
        }
        c.polyline(&pts, width, colour, 0.75);
    }
}

/// A cast-iron manhole cover of radius `rad` centred at (cx, cy), with a rim, a pattern
/// and a ring of glyphs.
pub fn manhole(c: &mut Canvas, r: &mut impl Rng, glyphs: &Glyphs, cx: f64, cy: f64, rad: f64) {
    let iron = srgb(0x3c3a38);
    let seed = r.r#gen::<u64>();
    let pattern = r.gen_range(0..3);
    c.region(cx - rad, cy - rad, cx + rad, cy + rad, |x, y, o| {
        let (dx, dy) = (x - cx, y - cy);
        let d = (dx * dx + dy * dy).sqrt();
        if d > rad {
            return o;
        }
        let rust = fbm(seed, x * 8.0, y * 8.0, 3);
        let mut col = lerp(iron, srgb(0x6b4a32), ((rust - 0.55) * 3.0).clamp(0.0, 1.0));
        let raised = match pattern {
            0 => ((dx / 0.04).floor() as i64 + (dy / 0.04).floor() as i64) & 1 == 0,
            1 => ((d / 0.035).floor() as i64) & 1 == 0,
            _ => {
                let a = dy.atan2(dx);
                ((a * 8.0 / std::f64::consts::PI).floor() as i64 + (d / 0.06).floor() as i64) & 1
                    == 0
            }
        };
        if raised {
            col = scale(col, 1.35);
        }
        if d > rad - 0.03 {
            col = scale(srgb(0x5a5854), 1.0 + 0.4 * (rust - 0.5));
        }
        col
    });
    let n = 6;
    let size = 0.12 * rad;
    let ink = srgb(0x77736d);
    for i in 0..n {
        let a = std::f64::consts::PI * (0.3 + 0.4 * i as f64 / (n - 1) as f64);
        let (x, y) = (cx + 0.72 * rad * a.cos(), cy + 0.72 * rad * a.sin());
        glyphs.draw(
            c,
            r.gen_range(0..glyphs.len()),
            x - 0.35 * size,
            y - 0.5 * size,
            size,
            0.2,
            0.0,
            ink,
        );
    }
}
