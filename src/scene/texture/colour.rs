//! Colour utilities: sRGB conversion, HSV, blending and seeded picks.

use rand::Rng;

use super::Rgb;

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
