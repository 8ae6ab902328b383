//! The integral image that every SURF box filter and Haar wavelet is read from.

/// Integral image: `at(x, y)` = sum of the pixels of columns < x and rows < y.
pub(super) struct Integral {
    pub(super) width: usize,
    pub(super) height: usize,
    /// (width + 1) x (height + 1), row-major.
    data: Vec<f64>,
}

impl Integral {
    pub(super) fn new(image: &image::GrayImage) -> Self {
        let (width, height) = (image.width() as usize, image.height() as usize);
        let stride = width + 1;
        let mut data = vec![0.0f64; stride * (height + 1)];
        let raw = image.as_raw();
        for y in 0..height {
            let mut row_sum = 0.0f64;
            for x in 0..width {
                row_sum += raw[y * width + x] as f64;
                data[(y + 1) * stride + x + 1] = data[y * stride + x + 1] + row_sum;
            }
        }
        Integral {
            width,
            height,
            data,
        }
    }

    /// Sum of pixels in columns [x0, x1) and rows [y0, y1) (whole-pixel bounds).
    #[inline(always)]
    pub(super) fn rect(&self, x0: usize, y0: usize, x1: usize, y1: usize) -> f64 {
        let s = self.width + 1;
        let d = &self.data;
        d[y1 * s + x1] - d[y0 * s + x1] - d[y1 * s + x0] + d[y0 * s + x0]
    }

    /// The integral at fractional coordinates (u, v) in [0, width] x [0, height] (integral
    /// coordinates: pixel i spans [i, i+1)), by bilinear interpolation: exact for the image
    /// seen as piecewise constant.
    #[inline(always)]
    pub(super) fn at(&self, u: f64, v: f64) -> f64 {
        let s = self.width + 1;
        let iu = (u.floor() as usize).min(self.width - 1);
        let iv = (v.floor() as usize).min(self.height - 1);
        let fu = u - iu as f64;
        let fv = v - iv as f64;
        let d = &self.data;
        let i = iv * s + iu;
        let top = d[i] + fu * (d[i + 1] - d[i]);
        let bottom = d[i + s] + fu * (d[i + s + 1] - d[i + s]);
        top + fv * (bottom - top)
    }

    /// Haar wavelet responses (dx: right half minus left half, dy: bottom minus top) of a
    /// square of side `2h` centred at OpenCV coordinates (x, y); (0, 0) when the square
    /// leaves the image. Not normalized (the callers' results are scale-free).
    #[inline(always)]
    pub(super) fn haar(&self, x: f64, y: f64, h: f64) -> (f64, f64) {
        let (u, v) = (x + 0.5, y + 0.5);
        let (u0, u2, v0, v2) = (u - h, u + h, v - h, v + h);
        if !(u0 >= 0.0 && v0 >= 0.0 && u2 <= self.width as f64 && v2 <= self.height as f64) {
            return (0.0, 0.0);
        }
        let f00 = self.at(u0, v0);
        let f10 = self.at(u, v0);
        let f20 = self.at(u2, v0);
        let f01 = self.at(u0, v);
        let f21 = self.at(u2, v);
        let f02 = self.at(u0, v2);
        let f12 = self.at(u, v2);
        let f22 = self.at(u2, v2);
        let left = f12 - f10 - f02 + f00;
        let right = f22 - f20 - f12 + f10;
        let top = f21 - f20 - f01 + f00;
        let bottom = f22 - f21 - f02 + f01;
        (right - left, bottom - top)
    }
}
