//! Images kept in memory at the network's input size, and their augmentation.

use std::path::Path;

use anyhow::{Context, Result};
use rand::Rng;
use rayon::prelude::*;

use super::config::Augment;

/// An RGB image as `[3, h, w]` floats in [0, 1].
#[derive(Debug, Clone)]
pub struct Chw {
    pub w: usize,
    pub h: usize,
    pub data: Vec<f32>,
}

/// Loads and resizes one image to `[w, h]`.
pub fn load(path: &Path, input: [usize; 2]) -> Result<Chw> {
    let img = image::open(path)
        .with_context(|| format!("reading {}", path.display()))?
        .to_rgb8();
    Ok(from_rgb(img, input))
}

/// Resizes an image to `[w, h]`.
pub fn from_rgb(img: image::RgbImage, input: [usize; 2]) -> Chw {
    let (w, h) = (input[0], input[1]);
    let img = if img.width() as usize == w && img.height() as usize == h {
        img
    } else {
        image::imageops::resize(
            &img,
            w as u32,
            h as u32,
            image::imageops::FilterType::Triangle,
        )
    };
    let mut data = vec![0f32; 3 * w * h];
    for (x, y, p) in img.enumerate_pixels() {
        let i = y as usize * w + x as usize;
        for c in 0..3 {
            data[c * w * h + i] = p.0[c] as f32 / 255.0;
        }
    }
    Chw { w, h, data }
}

/// Loads all images in parallel.
pub fn load_all(paths: &[&Path], input: [usize; 2]) -> Result<Vec<Chw>> {
    paths.par_iter().map(|p| load(p, input)).collect()
}

/// Per-channel mean and standard deviation over images.
pub fn channel_stats(images: &[Chw]) -> ([f32; 3], [f32; 3]) {
    let mut sum = [0f64; 3];
    let mut sq = [0f64; 3];
    let mut n = 0f64;
    for im in images {
        let plane = im.w * im.h;
        for c in 0..3 {
            for &v in &im.data[c * plane..(c + 1) * plane] {
                sum[c] += v as f64;
                sq[c] += (v as f64) * (v as f64);
            }
        }
        n += plane as f64;
    }
    let mut mean = [0.5f32; 3];
    let mut std = [0.25f32; 3];
    if n > 0.0 {
        for c in 0..3 {
            let m = sum[c] / n;
            mean[c] = m as f32;
            std[c] = ((sq[c] / n - m * m).max(0.0).sqrt().max(1e-3)) as f32;
        }
    }
    (mean, std)
}

/// A randomly augmented copy of `im`, and the angle (radians) by which its content turned
/// in the image plane (clockwise on screen, as x right and y down turn).
pub fn augment(im: &Chw, aug: &Augment, rng: &mut impl Rng) -> (Chw, f64) {
    if aug.is_off() {
        return (im.clone(), 0.0);
    }
    let (w, h) = (im.w, im.h);
    let plane = w * h;
    let mut out = im.clone();
    let mut turned = 0.0;
    // Geometry: shift and rotation about the centre, bilinear, edges clamped.
    if aug.shift > 0.0 || aug.rotation_deg > 0.0 {
        let dx = if aug.shift > 0.0 {
            rng.gen_range(-aug.shift..=aug.shift) * w as f64
        } else {
            0.0
        };
        let dy = if aug.shift > 0.0 {
            rng.gen_range(-aug.shift..=aug.shift) * h as f64
        } else {
            0.0
        };
        let a = if aug.rotation_deg > 0.0 {
            rng.gen_range(-aug.rotation_deg..=aug.rotation_deg)
                .to_radians()
        } else {
            0.0
        };
        turned = a;
        // The source offset (u, v) from the centre lands at (c u - s v, s u + c v) + shift.
        let (s, c) = a.sin_cos();
        let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
        for y in 0..h {
            for x in 0..w {
                // Inverse map: output pixel to source pixel.
                let (u, v) = (x as f64 - cx - dx, y as f64 - cy - dy);
                let sx = (c * u + s * v + cx).clamp(0.0, w as f64 - 1.0);
                let sy = (-s * u + c * v + cy).clamp(0.0, h as f64 - 1.0);
                let (x0, y0) = (sx.floor() as usize, sy.floor() as usize);
                let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
                let (fx, fy) = ((sx - x0 as f64) as f32, (sy - y0 as f64) as f32);
                for ch in 0..3 {
                    let p = &im.data[ch * plane..(ch + 1) * plane];
                    let top = p[y0 * w + x0] * (1.0 - fx) + p[y0 * w + x1] * fx;
                    let bot = p[y1 * w + x0] * (1.0 - fx) + p[y1 * w + x1] * fx;
                    out.data[ch * plane + y * w + x] = top * (1.0 - fy) + bot * fy;
                }
            }
        }
    }
    if aug.shadow > 0.0 {
        cast_shadows(&mut out, aug.shadow, rng);
    }
    // Photometric: brightness, contrast, saturation, hue.
    let mut brightness = 1.0f32;
    let mut contrast = 1.0f32;
    let mut saturation = 1.0f32;
    let mut hue = 0.0f32;
    if aug.jitter > 0.0 {
        let j = aug.jitter as f32;
        brightness *= rng.gen_range(1.0 - j..=1.0 + j);
        contrast *= rng.gen_range(1.0 - j..=1.0 + j);
        saturation *= rng.gen_range(1.0 - j..=1.0 + j);
    }
    if aug.randomize {
        brightness *= rng.gen_range(0.6..=1.4f32);
        contrast *= rng.gen_range(0.5..=1.5f32);
        hue = rng.gen_range(-std::f32::consts::PI..std::f32::consts::PI);
    }
    if brightness != 1.0 || contrast != 1.0 || saturation != 1.0 || hue != 0.0 {
        // Hue: rotation about the grey axis (1, 1, 1) / sqrt(3).
        let (s, c) = hue.sin_cos();
        let k = (1.0 - c) / 3.0;
        let r3 = s / 3f32.sqrt();
        let m = [
            [c + k, k - r3, k + r3],
            [k + r3, c + k, k - r3],
            [k - r3, k + r3, c + k],
        ];
        let mean: f32 = out.data.iter().sum::<f32>() / out.data.len().max(1) as f32;
        for i in 0..plane {
            let rgb = [out.data[i], out.data[plane + i], out.data[2 * plane + i]];
            let grey = (rgb[0] + rgb[1] + rgb[2]) / 3.0;
            let mut v = [0f32; 3];
            for ch in 0..3 {
                let rot = m[ch][0] * rgb[0] + m[ch][1] * rgb[1] + m[ch][2] * rgb[2];
                let sat = grey + (rot - grey) * saturation;
                v[ch] = (((sat - mean) * contrast + mean) * brightness).clamp(0.0, 1.0);
            }
            for (ch, value) in v.into_iter().enumerate() {
                out.data[ch * plane + i] = value;
            }
        }
    }
    (out, turned)
}

/// Scales up to two random half-planes of `im` by factors in `[1 - strength, 1 / (1 -
/// strength)]`, uniform in log so that darker and brighter are as likely: a shadow that
/// falls where the training day had sun, or sun where it had shadow. Where the two overlap
/// the second one's factor holds, as two shadows on one wall are no darker than one.
fn cast_shadows(im: &mut Chw, strength: f64, rng: &mut impl Rng) {
    let (w, h) = (im.w, im.h);
    let plane = w * h;
    let span = (1.0 - strength).ln().abs();
    let mut factors = vec![1f32; plane];
    for _ in 0..rng.gen_range(0..=2) {
        // The edge passes through a random point of the image at a random angle.
        let (px, py) = (rng.gen_range(0.0..w as f64), rng.gen_range(0.0..h as f64));
        let (s, c) = rng.gen_range(0.0..std::f64::consts::TAU).sin_cos();
        let factor = rng.gen_range(-span..=span).exp() as f32;
        for y in 0..h {
            for x in 0..w {
                if (x as f64 - px) * c + (y as f64 - py) * s > 0.0 {
                    factors[y * w + x] = factor;
                }
            }
        }
    }
    for ch in 0..3 {
        for (v, f) in im.data[ch * plane..(ch + 1) * plane]
            .iter_mut()
            .zip(&factors)
        {
            *v = (*v * f).min(1.0);
        }
    }
}
