//! `Canvas`, a texture painted in metres, and `write_png`.

use std::path::Path;

use rayon::prelude::*;

use super::{Rgb, clamp, fbm, lerp, scale, to_srgb, unit};
use crate::scene::Texture;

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
