//! 2-D convolution on contiguous f32 NCHW buffers, forward and both gradients, as im2col and
//! one matrix product per image (burn-flex computes the weight gradient as a convolution with
//! the output gradient for its kernel: one thin product per input channel). A 1 x 1 kernel
//! with stride 1 reads the input as its own column matrix; a depthwise kernel runs direct.
//!
//! Large planes go through in tiles of output rows, so that a tile's column matrix stays in
//! cache while its product reads it; small planes are batched over images. Work splits over
//! images, or fixed chunks of images whose partial weight gradients are added in order, so
//! every figure is the same whatever the thread count.

use std::ops::Range;

use rayon::prelude::*;

use crate::gemm::{View, matmul, matmul_transposed};

/// Columns a product gathers at once: small planes are batched over images so that the
/// product's long side stays long (a plane of 4 x 4 alone fills a third of gemm's kernel).
const PRODUCT_COLUMNS: usize = 1024;

/// Floats of a column-matrix tile: 512 KiB, within one core's L2 cache.
const TILE_FLOATS: usize = 1 << 17;

/// The shapes and options of one convolution. Padding is (before, after) per axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConvGeometry {
    pub batch: usize,
    pub cin: usize,
    pub input: [usize; 2],
    pub cout: usize,
    pub kernel: [usize; 2],
    pub stride: [usize; 2],
    pub padding: [(usize, usize); 2],
    pub dilation: [usize; 2],
    pub groups: usize,
    pub output: [usize; 2],
}

impl ConvGeometry {
    /// From the input's `[n, c, h, w]` and the weight's `[cout, cin / groups, kh, kw]`.
    pub fn new(
        x: [usize; 4],
        w: [usize; 4],
        stride: [usize; 2],
        padding: [(usize, usize); 2],
        dilation: [usize; 2],
        groups: usize,
    ) -> Self {
        let out = |i: usize| {
            let span = dilation[i] * (w[2 + i] - 1) + 1;
            (x[2 + i] + padding[i].0 + padding[i].1 - span) / stride[i] + 1
        };
        ConvGeometry {
            batch: x[0],
            cin: x[1],
            input: [x[2], x[3]],
            cout: w[0],
            kernel: [w[2], w[3]],
            stride,
            padding,
            dilation,
            groups,
            output: [out(0), out(1)],
        }
    }
    fn cin_per_group(&self) -> usize {
        self.cin / self.groups
    }
    fn cout_per_group(&self) -> usize {
        self.cout / self.groups
    }
    fn taps(&self) -> usize {
        self.kernel[0] * self.kernel[1]
    }
    /// Rows of one group's column matrix: its input channels times the kernel's taps.
    fn rows(&self) -> usize {
        self.cin_per_group() * self.taps()
    }
    fn plane_in(&self) -> usize {
        self.input[0] * self.input[1]
    }
    fn plane_out(&self) -> usize {
        self.output[0] * self.output[1]
    }
    pub fn input_len(&self) -> usize {
        self.batch * self.cin * self.plane_in()
    }
    pub fn output_len(&self) -> usize {
        self.batch * self.cout * self.plane_out()
    }
    pub fn weight_len(&self) -> usize {
        self.cout * self.rows()
    }
    /// The input is its own column matrix.
    fn pointwise(&self) -> bool {
        self.kernel == [1, 1] && self.stride == [1, 1] && self.output == self.input
    }
    /// At most half the batch, so that there are two products to share among the threads.
    fn images_per_product(&self) -> usize {
        PRODUCT_COLUMNS
            .div_ceil(self.plane_out())
            .min(self.batch.div_ceil(2))
            .max(1)
    }
    fn chunks(&self) -> Vec<Range<usize>> {
        let per = self.images_per_product();
        (0..self.batch)
            .step_by(per)
            .map(|first| first..(first + per).min(self.batch))
            .collect()
    }
    /// The output rows in tiles whose column matrix (`rows` high) fits [`TILE_FLOATS`].
    fn tiles(&self, rows: usize) -> Vec<Range<usize>> {
        let per = (TILE_FLOATS / (rows * self.output[1]).max(1)).max(1);
        (0..self.output[0])
            .step_by(per)
            .map(|first| first..(first + per).min(self.output[0]))
            .collect()
    }
    fn depthwise(&self) -> bool {
        self.groups > 1 && self.cin_per_group() == 1 && self.cout_per_group() == 1
    }
    /// The output positions along `axis` whose tap `t` lands inside the input, and the input
    /// index of each: `first..end`, input = `o * stride + t * dilation - before`.
    fn valid(&self, axis: usize, t: usize) -> (usize, usize) {
        let (s, offset) = (self.stride[axis], t * self.dilation[axis]);
        let before = self.padding[axis].0;
        let first = before.saturating_sub(offset).div_ceil(s);
        let limit = self.input[axis] + before;
        let end = if limit > offset {
            (limit - offset).div_ceil(s)
        } else {
            0
        };
        (first.min(self.output[axis]), end.min(self.output[axis]))
    }
    fn source(&self, axis: usize, o: usize, t: usize) -> usize {
        o * self.stride[axis] + t * self.dilation[axis] - self.padding[axis].0
    }
}

/// Fills rows `count * taps` of a column matrix (row stride `ld`, this image's columns from
/// `col0`) from one image's channels `first..first + count`, for the output rows `out_rows`.
#[allow(clippy::too_many_arguments)]
fn im2col(
    g: &ConvGeometry,
    image: &[f32],
    first: usize,
    count: usize,
    out_rows: Range<usize>,
    cols: &mut [f32],
    ld: usize,
    col0: usize,
) {
    let ([h, w], ow, [kh, kw]) = (g.input, g.output[1], g.kernel);
    for (r, row) in cols.chunks_mut(ld).take(count * kh * kw).enumerate() {
        let (ci, ky, kx) = (first + r / (kh * kw), (r / kw) % kh, r % kw);
        let src = &image[ci * h * w..(ci + 1) * h * w];
        let dst = &mut row[col0..col0 + out_rows.len() * ow];
        let (y0, y1) = g.valid(0, ky);
        let (x0, x1) = g.valid(1, kx);
        for (t, oy) in out_rows.clone().enumerate() {
            let out = &mut dst[t * ow..(t + 1) * ow];
            if oy < y0 || oy >= y1 {
                out.fill(0.0);
                continue;
            }
            let line = &src[g.source(0, oy, ky) * w..][..w];
            out[..x0].fill(0.0);
            out[x1.max(x0)..].fill(0.0);
            if g.stride[1] == 1 && x1 > x0 {
                let start = g.source(1, x0, kx);
                out[x0..x1].copy_from_slice(&line[start..start + x1 - x0]);
            } else {
                for ox in x0..x1 {
                    out[ox] = line[g.source(1, ox, kx)];
                }
            }
        }
    }
}

/// Adds a column matrix's rows (the gradient of `im2col`'s output) back onto the image.
#[allow(clippy::too_many_arguments)]
fn col2im(
    g: &ConvGeometry,
    cols: &[f32],
    ld: usize,
    col0: usize,
    first: usize,
    count: usize,
    out_rows: Range<usize>,
    image: &mut [f32],
) {
    let ([h, w], ow, [kh, kw]) = (g.input, g.output[1], g.kernel);
    for (r, row) in cols.chunks(ld).take(count * kh * kw).enumerate() {
        let (ci, ky, kx) = (first + r / (kh * kw), (r / kw) % kh, r % kw);
        let dst = &mut image[ci * h * w..(ci + 1) * h * w];
        let (y0, y1) = g.valid(0, ky);
        let (x0, x1) = g.valid(1, kx);
        for (t, oy) in out_rows.clone().enumerate() {
            if oy < y0 || oy >= y1 {
                continue;
            }
            let line = &mut dst[g.source(0, oy, ky) * w..][..w];
            let src = &row[col0 + t * ow..col0 + (t + 1) * ow];
            if g.stride[1] == 1 && x1 > x0 {
                let start = g.source(1, x0, kx);
                let span = &mut line[start..start + x1 - x0];
                span.iter_mut().zip(&src[x0..x1]).for_each(|(d, v)| *d += v);
            } else {
                for ox in x0..x1 {
                    line[g.source(1, ox, kx)] += src[ox];
                }
            }
        }
    }
}

/// The convolution of `x` `[n, cin, h, w]` with `w` `[cout, cin / groups, kh, kw]`, no bias.
pub fn forward(g: &ConvGeometry, x: &[f32], w: &[f32]) -> Vec<f32> {
    assert_eq!((x.len(), w.len()), (g.input_len(), g.weight_len()));
    let mut y = vec![0.0; g.output_len()];
    if g.depthwise() {
        depthwise_forward(g, x, w, &mut y);
        return y;
    }
    if g.images_per_product() > 1 {
        forward_batched(g, x, w, &mut y);
        return y;
    }
    let (rows, plane, cpg, cin_g, ow) = (
        g.rows(),
        g.plane_out(),
        g.cout_per_group(),
        g.cin_per_group(),
        g.output[1],
    );
    let tiles = g.tiles(rows);
    y.par_chunks_mut(g.cout * plane)
        .zip(x.par_chunks(g.cin * g.plane_in()))
        .for_each(|(out, image)| {
            let mut cols = vec![
                0.0;
                if g.pointwise() {
                    0
                } else {
                    rows * tiles[0].len() * ow
                }
            ];
            for group in 0..g.groups {
                let weights = View::rows(&w[group * cpg * rows..(group + 1) * cpg * rows], rows);
                let out = &mut out[group * cpg * plane..(group + 1) * cpg * plane];
                if g.pointwise() {
                    let b = View::rows(
                        &image[group * cin_g * plane..(group + 1) * cin_g * plane],
                        plane,
                    );
                    matmul(cpg, plane, rows, out, plane, false, weights, b);
                    continue;
                }
                for tile in &tiles {
                    let n = tile.len() * ow;
                    im2col(
                        g,
                        image,
                        group * cin_g,
                        cin_g,
                        tile.clone(),
                        &mut cols,
                        n,
                        0,
                    );
                    let dst = &mut out[tile.start * ow..];
                    matmul(
                        cpg,
                        n,
                        rows,
                        dst,
                        plane,
                        false,
                        weights,
                        View::rows(&cols[..rows * n], n),
                    );
                }
            }
        });
    y
}

/// The gradient with respect to the input, given the output's gradient `dy`.
pub fn input_grad(g: &ConvGeometry, w: &[f32], dy: &[f32]) -> Vec<f32> {
    assert_eq!((dy.len(), w.len()), (g.output_len(), g.weight_len()));
    let mut dx = vec![0.0; g.input_len()];
    if g.depthwise() {
        depthwise_input_grad(g, w, dy, &mut dx);
        return dx;
    }
    if g.images_per_product() > 1 {
        input_grad_batched(g, w, dy, &mut dx);
        return dx;
    }
    let (rows, plane, cpg, cin_g, ow) = (
        g.rows(),
        g.plane_out(),
        g.cout_per_group(),
        g.cin_per_group(),
        g.output[1],
    );
    let tiles = g.tiles(rows);
    dx.par_chunks_mut(g.cin * g.plane_in())
        .zip(dy.par_chunks(g.cout * plane))
        .for_each(|(image, grad)| {
            let mut cols = vec![
                0.0;
                if g.pointwise() {
                    0
                } else {
                    rows * tiles[0].len() * ow
                }
            ];
            for group in 0..g.groups {
                // W_g^T [rows, cout_g] x dY_g [cout_g, columns].
                let wt = View::transposed(&w[group * cpg * rows..(group + 1) * cpg * rows], rows);
                let grad = &grad[group * cpg * plane..(group + 1) * cpg * plane];
                if g.pointwise() {
                    let dst = &mut image[group * cin_g * plane..(group + 1) * cin_g * plane];
                    matmul(
                        rows,
                        plane,
                        cpg,
                        dst,
                        plane,
                        false,
                        wt,
                        View::rows(grad, plane),
                    );
                    continue;
                }
                for tile in &tiles {
                    let n = tile.len() * ow;
                    let dyg = View {
                        data: &grad[tile.start * ow..],
                        row: plane,
                        col: 1,
                    };
                    matmul(rows, n, cpg, &mut cols, n, false, wt, dyg);
                    col2im(g, &cols, n, 0, group * cin_g, cin_g, tile.clone(), image);
                }
            }
        });
    dx
}

/// `work` on each chunk of images, the chunks in parallel.
fn chunked<T: Send>(
    g: &ConvGeometry,
    work: impl Fn(Range<usize>) -> T + Sync,
) -> Vec<(Range<usize>, T)> {
    g.chunks()
        .into_par_iter()
        .map(|c| (c.clone(), work(c)))
        .collect()
}

fn forward_batched(g: &ConvGeometry, x: &[f32], w: &[f32], y: &mut [f32]) {
    let (rows, plane, cpg, cin_g) = (
        g.rows(),
        g.plane_out(),
        g.cout_per_group(),
        g.cin_per_group(),
    );
    let image_in = g.cin * g.plane_in();
    let outputs = chunked(g, |images| {
        let k = images.len() * plane;
        // [cout, k]: each group's product over this chunk's columns.
        let mut out = vec![0.0; g.cout * k];
        let mut cols = vec![0.0; rows * k];
        for group in 0..g.groups {
            for (j, n) in images.clone().enumerate() {
                let image = &x[n * image_in..(n + 1) * image_in];
                im2col(
                    g,
                    image,
                    group * cin_g,
                    cin_g,
                    0..g.output[0],
                    &mut cols,
                    k,
                    j * plane,
                );
            }
            let weights = View::rows(&w[group * cpg * rows..(group + 1) * cpg * rows], rows);
            let dst = &mut out[group * cpg * k..(group + 1) * cpg * k];
            matmul(cpg, k, rows, dst, k, false, weights, View::rows(&cols, k));
        }
        out
    });
    let image_out = g.cout * plane;
    for (images, out) in outputs {
        let k = images.len() * plane;
        for (j, n) in images.enumerate() {
            for (c, dst) in y[n * image_out..(n + 1) * image_out]
                .chunks_mut(plane)
                .enumerate()
            {
                dst.copy_from_slice(&out[c * k + j * plane..][..plane]);
            }
        }
    }
}

fn input_grad_batched(g: &ConvGeometry, w: &[f32], dy: &[f32], dx: &mut [f32]) {
    let (rows, plane, cpg, cin_g) = (
        g.rows(),
        g.plane_out(),
        g.cout_per_group(),
        g.cin_per_group(),
    );
    let (image_in, image_out) = (g.cin * g.plane_in(), g.cout * plane);
    let images_grads = chunked(g, |images| {
        let k = images.len() * plane;
        // This chunk's output gradient [cout, k].
        let mut grad = vec![0.0; g.cout * k];
        for (j, n) in images.clone().enumerate() {
            for (c, row) in grad.chunks_mut(k).enumerate() {
                row[j * plane..(j + 1) * plane]
                    .copy_from_slice(&dy[n * image_out + c * plane..][..plane]);
            }
        }
        let mut grads = vec![0.0; images.len() * image_in];
        let mut cols = vec![0.0; rows * k];
        for group in 0..g.groups {
            // W_g^T [rows, cout_g] x dY_g [cout_g, k].
            let wt = View::transposed(&w[group * cpg * rows..(group + 1) * cpg * rows], rows);
            let dyg = View::rows(&grad[group * cpg * k..(group + 1) * cpg * k], k);
            matmul(rows, k, cpg, &mut cols, k, false, wt, dyg);
            for (j, image) in grads.chunks_mut(image_in).enumerate() {
                col2im(
                    g,
                    &cols,
                    k,
                    j * plane,
                    group * cin_g,
                    cin_g,
                    0..g.output[0],
                    image,
                );
            }
        }
        grads
    });
    for (images, grads) in images_grads {
        dx[images.start * image_in..images.end * image_in].copy_from_slice(&grads);
    }
}

/// The gradient with respect to the weight, `[cout, cin / groups, kh, kw]`.
///
/// Chunks of images (a number fixed by the plane's size) run in parallel, a single image in
/// tiles of output rows; each tile or chunk is one product per group, and the chunks'
/// partial gradients are added in order, so the sums do not depend on the thread count.
pub fn weight_grad(g: &ConvGeometry, x: &[f32], dy: &[f32]) -> Vec<f32> {
    assert_eq!((x.len(), dy.len()), (g.input_len(), g.output_len()));
    if g.depthwise() {
        return depthwise_weight_grad(g, x, dy);
    }
    let partials: Vec<Vec<f32>> = g
        .chunks()
        .into_par_iter()
        .map(|images| {
            let whole = std::iter::once(0..g.output[0]).collect();
            let tiles = if images.len() == 1 {
                g.tiles(g.cin * g.taps())
            } else {
                whole
            };
            // Per group, element (co, r) at r * cout_g + co: see `weight_product`.
            let mut transposed = vec![0.0; g.weight_len()];
            for (i, tile) in tiles.into_iter().enumerate() {
                let (cols, grad_t) = gather(g, x, dy, images.clone(), tile);
                weight_product(g, &cols, &grad_t, &mut transposed, i > 0);
            }
            untranspose(g, &transposed)
        })
        .collect();
    let mut partials = partials.into_iter();
    let mut dw = partials.next().unwrap_or_else(|| vec![0.0; g.weight_len()]);
    for p in partials {
        dw.iter_mut().zip(p).for_each(|(t, v)| *t += v);
    }
    dw
}

/// Some images' output rows `out_rows` as the column matrix `[cin * taps, k]` and the output
/// gradient transposed, `[k, cout]`, `k` = images times the rows' output positions.
fn gather(
    g: &ConvGeometry,
    x: &[f32],
    dy: &[f32],
    images: Range<usize>,
    out_rows: Range<usize>,
) -> (Vec<f32>, Vec<f32>) {
    let (plane, ow) = (g.plane_out(), g.output[1]);
    let (image_in, image_out) = (g.cin * g.plane_in(), g.cout * plane);
    let span = out_rows.len() * ow;
    let k = images.len() * span;
    let mut cols = vec![0.0; g.cin * g.taps() * k];
    let mut grad_t = vec![0.0; k * g.cout];
    for (j, n) in images.enumerate() {
        let image = &x[n * image_in..(n + 1) * image_in];
        im2col(g, image, 0, g.cin, out_rows.clone(), &mut cols, k, j * span);
        let grad = &dy[n * image_out..(n + 1) * image_out];
        let first = out_rows.start * ow;
        for (p, row) in grad_t[j * span * g.cout..(j + 1) * span * g.cout]
            .chunks_mut(g.cout)
            .enumerate()
        {
            for (c, v) in row.iter_mut().enumerate() {
                *v = grad[c * plane + first + p];
            }
        }
    }
    (cols, grad_t)
}

/// Per group, dY_g `[cout_g, k]` times cols_g^T `[k, cin / groups * taps]`, written (or added,
/// with `accumulate`) transposed: `gemm` then reads both operands along their contiguous
/// side (see `gemm::matmul`).
fn weight_product(
    g: &ConvGeometry,
    cols: &[f32],
    grad_t: &[f32],
    transposed: &mut [f32],
    accumulate: bool,
) {
    let (rows, cpg) = (g.rows(), g.cout_per_group());
    let k = grad_t.len() / g.cout;
    for (group, block) in transposed.chunks_mut(cpg * rows).enumerate() {
        matmul_transposed(
            cpg,
            rows,
            k,
            block,
            cpg,
            accumulate,
            View {
                data: &grad_t[group * cpg..],
                row: 1,
                col: g.cout,
            },
            View::transposed(&cols[group * rows * k..(group + 1) * rows * k], k),
        );
    }
}

/// The weight gradient `[cout, rows]` out of `weight_product`'s per-group transposes.
fn untranspose(g: &ConvGeometry, transposed: &[f32]) -> Vec<f32> {
    let (rows, cpg) = (g.rows(), g.cout_per_group());
    let mut dw = vec![0.0; g.weight_len()];
    for (block, out) in transposed.chunks(cpg * rows).zip(dw.chunks_mut(cpg * rows)) {
        for (co, dst) in out.chunks_mut(rows).enumerate() {
            for (r, v) in dst.iter_mut().enumerate() {
                *v = block[r * cpg + co];
            }
        }
    }
    dw
}

/// Calls `f(ky, kx, oy, x0, x1)` for every tap and every output row it reaches, with the
/// output columns `x0..x1` it reaches on that row.
fn each_tap(g: &ConvGeometry, mut f: impl FnMut(usize, usize, usize, usize, usize)) {
    for ky in 0..g.kernel[0] {
        let (y0, y1) = g.valid(0, ky);
        for kx in 0..g.kernel[1] {
            let (x0, x1) = g.valid(1, kx);
            for oy in y0..y1 {
                f(ky, kx, oy, x0, x1);
            }
        }
    }
}

fn depthwise_forward(g: &ConvGeometry, x: &[f32], w: &[f32], y: &mut [f32]) {
    let (pin, pout, ow, iw, taps) = (
        g.plane_in(),
        g.plane_out(),
        g.output[1],
        g.input[1],
        g.taps(),
    );
    y.par_chunks_mut(pout).enumerate().for_each(|(i, out)| {
        let c = i % g.cout;
        let src = &x[i * pin..(i + 1) * pin];
        let kernel = &w[c * taps..(c + 1) * taps];
        each_tap(g, |ky, kx, oy, x0, x1| {
            let weight = kernel[ky * g.kernel[1] + kx];
            let line = &src[g.source(0, oy, ky) * iw..][..iw];
            for ox in x0..x1 {
                out[oy * ow + ox] += weight * line[g.source(1, ox, kx)];
            }
        });
    });
}

fn depthwise_input_grad(g: &ConvGeometry, w: &[f32], dy: &[f32], dx: &mut [f32]) {
    let (pin, pout, ow, iw, taps) = (
        g.plane_in(),
        g.plane_out(),
        g.output[1],
        g.input[1],
        g.taps(),
    );
    dx.par_chunks_mut(pin).enumerate().for_each(|(i, image)| {
        let c = i % g.cin;
        let grad = &dy[i * pout..(i + 1) * pout];
        let kernel = &w[c * taps..(c + 1) * taps];
        each_tap(g, |ky, kx, oy, x0, x1| {
            let weight = kernel[ky * g.kernel[1] + kx];
            let line = &mut image[g.source(0, oy, ky) * iw..][..iw];
            for ox in x0..x1 {
                line[g.source(1, ox, kx)] += weight * grad[oy * ow + ox];
            }
        });
    });
}

fn depthwise_weight_grad(g: &ConvGeometry, x: &[f32], dy: &[f32]) -> Vec<f32> {
    let (pin, pout, ow, iw, taps) = (
        g.plane_in(),
        g.plane_out(),
        g.output[1],
        g.input[1],
        g.taps(),
    );
    let mut dw = vec![0.0; g.weight_len()];
    dw.par_chunks_mut(taps).enumerate().for_each(|(c, kernel)| {
        for n in 0..g.batch {
            let i = n * g.cin + c;
            let (src, grad) = (&x[i * pin..(i + 1) * pin], &dy[i * pout..(i + 1) * pout]);
            each_tap(g, |ky, kx, oy, x0, x1| {
                let line = &src[g.source(0, oy, ky) * iw..][..iw];
                let mut sum = 0.0;
                for ox in x0..x1 {
                    sum += grad[oy * ow + ox] * line[g.source(1, ox, kx)];
                }
                kernel[ky * g.kernel[1] + kx] += sum;
            });
        }
    });
    dw
}
