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

    /// The row stride of the integral and its values: a box filter reads them at fixed
    /// offsets from a moving corner (see `detector::Lobe`).
    #[inline(always)]
    pub(super) fn raw(&self) -> (usize, &[f64]) {
        (self.width + 1, &self.data)
    }

    /// The cell of `u` along x: its column and the fraction past it.
    #[inline(always)]
    pub(super) fn column(&self, u: f64) -> (usize, f64) {
        // Truncation is the floor here: every caller keeps u >= 0 (and it inlines, where
        // `floor` is a call into libm on the baseline x86-64).
        let iu = (u as usize).min(self.width - 1);
        (iu, u - iu as f64)
    }

    /// The cell of `v` along y: its row and the fraction past it.
    #[inline(always)]
    pub(super) fn row(&self, v: f64) -> (usize, f64) {
        let iv = (v as usize).min(self.height - 1);
        (iv, v - iv as f64)
    }

    /// The integral at fractional coordinates (u, v) in [0, width] x [0, height] (integral
    /// coordinates: pixel i spans [i, i+1)), given as the cells `column(u)` and `row(v)`, by
    /// bilinear interpolation: exact for the image seen as piecewise constant.
    #[inline(always)]
    pub(super) fn at_cell(&self, (iu, fu): (usize, f64), (iv, fv): (usize, f64)) -> f64 {
        let s = self.width + 1;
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
        // The 3 x 3 points share three columns and three rows.
        let (c0, c1, c2) = (self.column(u0), self.column(u), self.column(u2));
        let (r0, r1, r2) = (self.row(v0), self.row(v), self.row(v2));
        let f00 = self.at_cell(c0, r0);
        let f10 = self.at_cell(c1, r0);
        let f20 = self.at_cell(c2, r0);
        let f01 = self.at_cell(c0, r1);
        let f21 = self.at_cell(c2, r1);
        let f02 = self.at_cell(c0, r2);
        let f12 = self.at_cell(c1, r2);
        let f22 = self.at_cell(c2, r2);
        let left = f12 - f10 - f02 + f00;
        let right = f22 - f20 - f12 + f10;
        let top = f21 - f20 - f01 + f00;
        let bottom = f22 - f21 - f02 + f01;
        (right - left, bottom - top)
    }
}
