//! Hashing, seeded generators, value noise, fractal noise and cellular noise.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::{Rgb, lerp};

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
