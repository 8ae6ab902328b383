//! Materials: colour as a function of position (metres) for whole-surface fills.

use rand::Rng;

use super::{Rgb, band_sd, cellular, fbm, hash2, hsv, joint, lerp, scale, srgb, unit, value};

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
