//! Mipmapped textures and trilinear sampling.

use crate::scene::Texture;

/// One level of a mip chain: linear RGB, row-major.
pub(crate) struct Level {
    width: usize,
    height: usize,
    texels: Vec<[f32; 3]>,
}

impl Level {
    fn from_texture(tex: &Texture) -> Level {
        Level {
            width: tex.width.max(1) as usize,
            height: tex.height.max(1) as usize,
            texels: tex.texels.clone(),
        }
    }

    fn at(&self, x: usize, y: usize) -> [f32; 3] {
        self.texels[y * self.width + x]
    }

    /// Box average over blocks of `f x f` texels (the last block of a row or column may be
    /// partial), giving ceil(width / f) x ceil(height / f) texels.
    fn downsample(&self, f: usize) -> Level {
        let width = self.width.div_ceil(f).max(1);
        let height = self.height.div_ceil(f).max(1);
        let mut texels = Vec::with_capacity(width * height);
        for y in 0..height {
            let (y0, y1) = (y * f, ((y + 1) * f).min(self.height));
            for x in 0..width {
                let (x0, x1) = (x * f, ((x + 1) * f).min(self.width));
                let mut acc = [0.0f32; 3];
                for yy in y0..y1 {
                    for xx in x0..x1 {
                        let c = self.at(xx, yy);
                        acc[0] += c[0];
                        acc[1] += c[1];
                        acc[2] += c[2];
                    }
                }
                let k = 1.0 / ((y1 - y0) * (x1 - x0)) as f32;
                texels.push([acc[0] * k, acc[1] * k, acc[2] * k]);
            }
        }
        Level {
            width,
            height,
            texels,
        }
    }

    /// Separable [1 2 1] / 4 blur, edges clamped, applied `passes` times.
    fn blur(&mut self, passes: usize) {
        let (w, h) = (self.width, self.height);
        let mut tmp = vec![[0.0f32; 3]; w * h];
        for _ in 0..passes {
            for y in 0..h {
                for x in 0..w {
                    let l = self.at(x.saturating_sub(1), y);
                    let c = self.at(x, y);
                    let r = self.at((x + 1).min(w - 1), y);
                    tmp[y * w + x] =
                        std::array::from_fn(|k| 0.25 * l[k] + 0.5 * c[k] + 0.25 * r[k]);
                }
            }
            for y in 0..h {
                for x in 0..w {
                    let u = tmp[y.saturating_sub(1) * w + x];
                    let c = tmp[y * w + x];
                    let d = tmp[(y + 1).min(h - 1) * w + x];
                    self.texels[y * w + x] =
                        std::array::from_fn(|k| 0.25 * u[k] + 0.5 * c[k] + 0.25 * d[k]);
                }
            }
        }
    }

    /// Bilinear sample at texture coordinates (s, t) in [0, 1] (clamped at the borders);
    /// texel centres are at ((i + 0.5) / width, (j + 0.5) / height).
    #[inline]
    fn bilinear(&self, s: f32, t: f32) -> [f32; 3] {
        let x = s * self.width as f32 - 0.5;
        let y = t * self.height as f32 - 0.5;
        let xf = x.floor();
        let yf = y.floor();
        let fx = x - xf;
        let fy = y - yf;
        let xm = self.width as i32 - 1;
        let ym = self.height as i32 - 1;
        let x0 = (xf as i32).clamp(0, xm) as usize;
        let x1 = (xf as i32 + 1).clamp(0, xm) as usize;
        let y0 = (yf as i32).clamp(0, ym) as usize;
        let y1 = (yf as i32 + 1).clamp(0, ym) as usize;
        let r0 = y0 * self.width;
        let r1 = y1 * self.width;
        let a = self.texels[r0 + x0];
        let b = self.texels[r0 + x1];
        let c = self.texels[r1 + x0];
        let d = self.texels[r1 + x1];
        let mut out = [0.0f32; 3];
        for k in 0..3 {
            let top = a[k] + (b[k] - a[k]) * fx;
            let bottom = c[k] + (d[k] - c[k]) * fx;
            out[k] = top + (bottom - top) * fy;
        }
        out
    }
}

/// A texture with its full mip chain (each level half the size of the previous one, down
/// to 1 x 1).
pub(crate) struct MipTexture {
    levels: Vec<Level>,
}

impl MipTexture {
    /// The texture as given, with mipmaps.
    pub(crate) fn new(tex: &Texture) -> MipTexture {
        MipTexture::chain(Level::from_texture(tex))
    }

    /// The texture downsampled by `factor`, blurred, then mipmapped: what a texture baked
    /// into a reconstructed mesh looks like.
    pub(crate) fn degraded(tex: &Texture, factor: usize, blur_passes: usize) -> MipTexture {
        let mut base = Level::from_texture(tex).downsample(factor.max(1));
        base.blur(blur_passes);
        MipTexture::chain(base)
    }

    fn chain(base: Level) -> MipTexture {
        let mut levels = vec![base];
        loop {
            let last = levels.last().unwrap();
            if last.width == 1 && last.height == 1 {
                break;
            }
            let next = last.downsample(2);
            levels.push(next);
        }
        MipTexture { levels }
    }

    /// Size of the finest level in texels.
    pub(crate) fn size(&self) -> (f32, f32) {
        (self.levels[0].width as f32, self.levels[0].height as f32)
    }

    /// Trilinear sample: bilinear within the two levels around `lod` (log2 of the texel
    /// footprint of a pixel at the finest level), blended linearly.
    #[inline]
    pub(crate) fn sample(&self, s: f32, t: f32, lod: f32) -> [f32; 3] {
        let top = (self.levels.len() - 1) as f32;
        // NaN (a degenerate footprint) falls to level 0 too.
        if lod.is_nan() || lod <= 0.0 {
            return self.levels[0].bilinear(s, t);
        }
        if lod >= top {
            return self.levels[self.levels.len() - 1].bilinear(s, t);
        }
        let l0 = lod.floor();
        let f = lod - l0;
        let i = l0 as usize;
        let a = self.levels[i].bilinear(s, t);
        if f < 1.0 / 64.0 {
            return a;
        }
        let b = self.levels[i + 1].bilinear(s, t);
        [
            a[0] + (b[0] - a[0]) * f,
            a[1] + (b[1] - a[1]) * f,
            a[2] + (b[2] - a[2]) * f,
        ]
    }
}
