//! One matrix product on f32 slices through the `gemm` crate (the one burn-flex links), with
//! each operand given by its row and column strides so that transposes cost nothing: the
//! training kernels' convolutions and the classical matcher's descriptor distances.

/// A row-major or strided view of a matrix: element (i, j) is `data[i * row + j * col]`.
#[derive(Clone, Copy)]
pub struct View<'a> {
    pub data: &'a [f32],
    pub row: usize,
    pub col: usize,
}

impl<'a> View<'a> {
    /// A row-major matrix with `cols` columns.
    pub fn rows(data: &'a [f32], cols: usize) -> Self {
        View {
            data,
            row: cols,
            col: 1,
        }
    }
    /// The transpose of a row-major matrix with `cols` columns.
    pub fn transposed(data: &'a [f32], cols: usize) -> Self {
        View {
            data,
            row: 1,
            col: cols,
        }
    }
    fn reaches(&self, rows: usize, cols: usize) -> bool {
        rows == 0 || cols == 0 || (rows - 1) * self.row + (cols - 1) * self.col < self.data.len()
    }
}

/// `dst[m x n]` = `a[m x k] * b[k x n]`, added to what `dst` holds when `accumulate`; `dst`
/// is row-major with row stride `ldd`. Single-threaded: callers parallelize over images or
/// fixed blocks, so that every sum runs in the same order whatever the thread count.
///
/// The `gemm` crate is fast when the operand on the destination's contiguous side is
/// contiguous along that side too; a `b` contiguous along `k` (a transposed row-major matrix)
/// with a long `k` runs ten times slower. [`matmul_transposed`] writes the other way round.
#[allow(clippy::too_many_arguments)]
pub fn matmul(
    m: usize,
    n: usize,
    k: usize,
    dst: &mut [f32],
    ldd: usize,
    accumulate: bool,
    a: View,
    b: View,
) {
    product(m, n, k, dst, (ldd, 1), accumulate, a, b)
}

/// As [`matmul`], but `dst` holds the product's transpose: element (i, j) at `dst[j * ldd + i]`.
#[allow(clippy::too_many_arguments)]
pub fn matmul_transposed(
    m: usize,
    n: usize,
    k: usize,
    dst: &mut [f32],
    ldd: usize,
    accumulate: bool,
    a: View,
    b: View,
) {
    product(m, n, k, dst, (1, ldd), accumulate, a, b)
}

#[allow(clippy::too_many_arguments)]
fn product(
    m: usize,
    n: usize,
    k: usize,
    dst: &mut [f32],
    (dst_row, dst_col): (usize, usize),
    accumulate: bool,
    a: View,
    b: View,
) {
    if m == 0 || n == 0 {
        return;
    }
    let out = View {
        data: dst,
        row: dst_row,
        col: dst_col,
    };
    assert!(out.reaches(m, n), "gemm: destination too short");
    assert!(
        a.reaches(m, k) && b.reaches(k, n),
        "gemm: operand too short"
    );
    if k == 0 {
        if !accumulate {
            for i in 0..m {
                for j in 0..n {
                    dst[i * dst_row + j * dst_col] = 0.0;
                }
            }
        }
        return;
    }
    // SAFETY: the asserts above keep every index the product touches inside the slices.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            dst_col as isize,
            dst_row as isize,
            accumulate,
            a.data.as_ptr(),
            a.col as isize,
            a.row as isize,
            b.data.as_ptr(),
            b.col as isize,
            b.row as isize,
            1.0,
            1.0,
            false,
            false,
            false,
            gemm::Parallelism::None,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strided_products_equal_the_textbook_sum() {
        let (m, n, k) = (5, 7, 3);
        let a: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.37).sin()).collect();
        let bt: Vec<f32> = (0..n * k).map(|i| (i as f32 * 0.11).cos()).collect(); // [n, k]
        let mut dst = vec![1.0; m * n];
        matmul(
            m,
            n,
            k,
            &mut dst,
            n,
            true,
            View::rows(&a, k),
            View::transposed(&bt, k),
        );
        let mut dst_t = vec![0.0; m * n];
        matmul_transposed(
            m,
            n,
            k,
            &mut dst_t,
            m,
            false,
            View::rows(&a, k),
            View::transposed(&bt, k),
        );
        for i in 0..m {
            for j in 0..n {
                let want = (0..k).map(|p| a[i * k + p] * bt[j * k + p]).sum::<f32>();
                assert!((dst[i * n + j] - 1.0 - want).abs() < 1e-5, "({i}, {j})");
                assert!(
                    (dst_t[j * m + i] - want).abs() < 1e-5,
                    "transposed ({i}, {j})"
                );
            }
        }
    }
}
