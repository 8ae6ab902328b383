//! Brute-force descriptor matching with Lowe's ratio test: what features2d::BFMatcher's
//! `knnMatch` with k = 2 computes, written here because it is most of a query's time and of
//! the map's. Binary descriptors compare 64 bits at a time with the CPU's popcount; real ones
//! find their candidates through one matrix product (|q|^2 + |t|^2 - 2 q.t) and report the two
//! nearest distances summed directly, as OpenCV does. `tests/cv.rs` holds it against OpenCV's.

use anyhow::{Result, bail, ensure};

use crate::classical::features::Descriptors;
use crate::gemm::{View, matmul};

/// A putative correspondence: descriptor `query` of the query set and `train` of the train set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Match {
    pub query: usize,
    pub train: usize,
    pub distance: f32,
}

/// Brute-force 2-nearest-neighbour matching with Lowe's ratio test (kept when the nearest is
/// closer than `ratio` times the second): L2 for real descriptors, Hamming for binary ones.
/// Of equally distant train descriptors the first is the nearer. Matches come in query order.
/// Empty when either side has fewer than two descriptors.
pub fn match_ratio(query: &Descriptors, train: &Descriptors, ratio: f32) -> Result<Vec<Match>> {
    let nearest = match (query, train) {
        (Descriptors::Float { dim: a, data: q }, Descriptors::Float { dim: b, data: t }) => {
            ensure!(
                a == b,
                "match_ratio: descriptor dimensions differ ({a} vs {b})"
            );
            if query.len() < 2 || train.len() < 2 {
                return Ok(Vec::new());
            }
            two_nearest_l2(q, t, *a)
        }
        (Descriptors::Binary { bytes: a, data: q }, Descriptors::Binary { bytes: b, data: t }) => {
            ensure!(
                a == b,
                "match_ratio: descriptor lengths differ ({a} vs {b} bytes)"
            );
            if query.len() < 2 || train.len() < 2 {
                return Ok(Vec::new());
            }
            two_nearest_hamming(q, t, *a)
        }
        _ => bail!("match_ratio: cannot match real-valued against binary descriptors"),
    };
    Ok(nearest
        .into_iter()
        .enumerate()
        .filter(|(_, [best, second])| best.0 < ratio * second.0)
        .map(|(query, [best, _])| Match {
            query,
            train: best.1,
            distance: best.0,
        })
        .collect())
}

/// The nearest and second nearest (distance, train index) so far, the first found winning ties.
#[derive(Clone, Copy)]
struct TwoNearest<D> {
    best: (D, usize),
    second: (D, usize),
}

impl<D: PartialOrd + Copy> TwoNearest<D> {
    fn new(far: D) -> Self {
        TwoNearest {
            best: (far, usize::MAX),
            second: (far, usize::MAX),
        }
    }

    #[inline(always)]
    fn offer(&mut self, d: D, j: usize) {
        if d < self.best.0 {
            self.second = self.best;
            self.best = (d, j);
        } else if d < self.second.0 {
            self.second = (d, j);
        }
    }
}

fn two_nearest_hamming(query: &[u8], train: &[u8], bytes: usize) -> Vec<[(f32, usize); 2]> {
    // 64-bit words, the last one zero-padded: padding bits are equal on both sides.
    let words = bytes.div_ceil(8);
    let pack = |data: &[u8]| -> Vec<u64> {
        data.chunks_exact(bytes)
            .flat_map(|row| {
                (0..words).map(move |w| {
                    let mut word = [0u8; 8];
                    let part = &row[w * 8..((w + 1) * 8).min(bytes)];
                    word[..part.len()].copy_from_slice(part);
                    u64::from_le_bytes(word)
                })
            })
            .collect()
    };
    let (q, t) = (pack(query), pack(train));
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("popcnt") {
        // SAFETY: the CPU has the instruction the function is compiled for.
        return unsafe { hamming_popcnt(&q, &t, words) };
    }
    hamming_words(&q, &t, words)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "popcnt")]
fn hamming_popcnt(q: &[u64], t: &[u64], words: usize) -> Vec<[(f32, usize); 2]> {
    hamming_words(q, t, words)
}

#[inline(always)]
fn hamming_words(q: &[u64], t: &[u64], words: usize) -> Vec<[(f32, usize); 2]> {
    q.chunks_exact(words)
        .map(|a| {
            let mut near = TwoNearest::new(u32::MAX);
            for (j, b) in t.chunks_exact(words).enumerate() {
                let d: u32 = a.iter().zip(b).map(|(x, y)| (x ^ y).count_ones()).sum();
                near.offer(d, j);
            }
            [
                (near.best.0 as f32, near.best.1),
                (near.second.0 as f32, near.second.1),
            ]
        })
        .collect()
}

/// Query rows per matrix product: the block of distances stays in the cache.
const QUERY_BLOCK: usize = 64;

fn two_nearest_l2(query: &[f32], train: &[f32], dim: usize) -> Vec<[(f32, usize); 2]> {
    let n_train = train.len() / dim;
    let norm = |row: &[f32]| row.iter().map(|v| v * v).sum::<f32>();
    let train_norms: Vec<f32> = train.chunks_exact(dim).map(norm).collect();
    // The train descriptors as columns, so that the product reads them along their rows.
    let mut columns = vec![0.0f32; dim * n_train];
    for (j, row) in train.chunks_exact(dim).enumerate() {
        for (k, &v) in row.iter().enumerate() {
            columns[k * n_train + j] = v;
        }
    }
    let exact = |a: &[f32], j: usize| -> f32 {
        let b = &train[j * dim..(j + 1) * dim];
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f32>()
            .sqrt()
    };
    let mut dots = vec![0.0f32; QUERY_BLOCK * n_train];
    let mut out = Vec::with_capacity(query.len() / dim);
    for block in query.chunks(QUERY_BLOCK * dim) {
        let rows = block.len() / dim;
        matmul(
            rows,
            n_train,
            dim,
            &mut dots,
            n_train,
            false,
            View::rows(block, dim),
            View::rows(&columns, n_train),
        );
        for (a, dot) in block.chunks_exact(dim).zip(dots.chunks_exact(n_train)) {
            let qn = norm(a);
            let mut near = TwoNearest::new(f32::INFINITY);
            for (j, (&d, &tn)) in dot.iter().zip(&train_norms).enumerate() {
                near.offer(qn + tn - 2.0 * d, j);
            }
            // The product picks the two; their distances are summed as OpenCV sums them, the
            // nearer first.
            let mut two = [
                (exact(a, near.best.1), near.best.1),
                (exact(a, near.second.1), near.second.1),
            ];
            if two[1].0 < two[0].0 || (two[1].0 == two[0].0 && two[1].1 < two[0].1) {
                two.swap(0, 1);
            }
            out.push(two);
        }
    }
    out
}
