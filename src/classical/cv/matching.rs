//! Brute-force descriptor matching with Lowe's ratio test: what features2d::BFMatcher's
//! `knnMatch` with k = 2 computes, written here because it is most of a query's time and of
//! the map's. Binary descriptors compare 64 bits at a time with the CPU's popcount (eight
//! train descriptors at a time where the CPU has AVX-512's vector popcount); real ones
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
    if std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx512vpopcntdq")
    {
        // SAFETY: the CPU has the instructions the function is compiled for.
        return unsafe { hamming_avx512(&q, &lanes_of(&t, words), words, t.len() / words) };
    }
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("popcnt") {
        // SAFETY: the CPU has the instruction the function is compiled for.
        return unsafe { hamming_popcnt(&q, &t, words) };
    }
    hamming_words(&q, &t, words)
}

/// Train descriptors word-major, `words` rows of the train count rounded up to 8 (zeros
/// after it): one word of eight descriptors side by side, one vector load.
#[cfg(target_arch = "x86_64")]
fn lanes_of(train: &[u64], words: usize) -> Vec<u64> {
    let n = train.len() / words;
    let stride = n.div_ceil(8) * 8;
    let mut lanes = vec![0u64; words * stride];
    for (j, row) in train.chunks_exact(words).enumerate() {
        for (w, &v) in row.iter().enumerate() {
            lanes[w * stride + j] = v;
        }
    }
    lanes
}

/// [`hamming_words`] eight train descriptors at a time (AVX-512's popcount of 64-bit lanes);
/// only lanes nearer than the second nearest so far are offered, in train order, so the
/// result is the same to the bit. `lanes` is [`lanes_of`] the `n` train descriptors.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vpopcntdq")]
fn hamming_avx512(q: &[u64], lanes: &[u64], words: usize, n: usize) -> Vec<[(f32, usize); 2]> {
    use std::arch::x86_64::*;
    let stride = n.div_ceil(8) * 8;
    q.chunks_exact(words)
        .map(|a| {
            let mut near = TwoNearest::new(u64::MAX);
            for start in (0..stride).step_by(8) {
                let mut sum = _mm512_setzero_si512();
                for (w, &x) in a.iter().enumerate() {
                    // SAFETY: `start + 8 <= stride`, and row w of `lanes` holds `stride` words.
                    let y =
                        unsafe { _mm512_loadu_si512(lanes[w * stride + start..].as_ptr().cast()) };
                    let diff = _mm512_xor_si512(_mm512_set1_epi64(x as i64), y);
                    sum = _mm512_add_epi64(sum, _mm512_popcnt_epi64(diff));
                }
                let nearer = _mm512_cmplt_epu64_mask(sum, _mm512_set1_epi64(near.second.0 as i64));
                if nearer != 0 {
                    let mut d = [0u64; 8];
                    // SAFETY: `d` holds eight 64-bit lanes.
                    unsafe { _mm512_storeu_si512(d.as_mut_ptr().cast(), sum) };
                    for (lane, &d) in d.iter().enumerate() {
                        if nearer & (1 << lane) != 0 && start + lane < n {
                            near.offer(d, start + lane);
                        }
                    }
                }
            }
            [
                (near.best.0 as f32, near.best.1),
                (near.second.0 as f32, near.second.1),
            ]
        })
        .collect()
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The vector path gives what the scalar one gives, ties included: train words that are
    /// a query's but for one bit (so that distances repeat) or random, train
    /// counts that are not a multiple of the eight lanes, and 32- and 64-byte descriptors.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_vector_hamming_path_equals_the_scalar_one() {
        if !(std::is_x86_feature_detected!("avx512f")
            && std::is_x86_feature_detected!("avx512vpopcntdq"))
        {
            eprintln!("no AVX-512 vector popcount here: only the scalar path runs");
            return;
        }
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        for (words, n_query, n_train) in [(4, 50, 203), (4, 9, 8), (8, 31, 2), (4, 64, 1000)] {
            let query: Vec<u64> = (0..n_query * words).map(|_| rng.r#gen()).collect();
            let train: Vec<u64> = (0..n_train * words)
                .map(|i| match rng.gen_range(0..3) {
                    0 => rng.r#gen(),
                    k => {
                        query[(i / words % n_query) * words + i % words]
                            ^ (k << rng.gen_range(0..62))
                    }
                })
                .collect();
            let scalar = hamming_words(&query, &train, words);
            // SAFETY: the CPU has the instructions, checked above.
            let vector =
                unsafe { hamming_avx512(&query, &lanes_of(&train, words), words, n_train) };
            assert_eq!(vector, scalar, "{words} words, {n_train} train descriptors");
        }
    }
}
