//! Bag of visual words (seed 001, section 3.3): k-means (linfa) over descriptors sampled
//! from the training images, nearest-word assignment, L1-normalized histograms compared by
//! histogram intersection, and top-k retrieval.

use anyhow::{Context, Result};
use linfa::DatasetBase;
use linfa::traits::Fit;
use linfa_clustering::{KMeans, KMeansInit};
use rand::SeedableRng;
use rand::seq::index::sample;
use rand_xoshiro::{Xoshiro256Plus, Xoshiro256PlusPlus};
use serde::{Deserialize, Serialize};

use super::features::{Descriptors, Features};
use crate::cache::{Cache, key_of};
use crate::io::{read_postcard, write_postcard};

/// Cache stage of vocabularies.
pub const VOCABULARY_STAGE: &str = "vocabulary";

/// Visual words: k centroids of dimension `dim`, row-major. Binary descriptors are clustered
/// as unpacked bits (`Descriptors::row_f32`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Vocabulary {
    pub dim: usize,
    pub centroids: Vec<f32>,
}

impl Vocabulary {
    /// [`Vocabulary::train`] through the cache (stage [`VOCABULARY_STAGE`]), keyed by the
    /// keys of the feature entries the images' features came from, the parameters, the seed
    /// and the code.
    pub fn train_cached(
        cache: &Cache,
        feature_keys: &[String],
        images: &[&Features],
        words: usize,
        samples: usize,
        max_iterations: u64,
        seed: u64,
    ) -> Result<Vocabulary> {
        let code = crate::cache::code_digest(module_path!());
        let key = key_of(&(feature_keys, words, samples, max_iterations, seed, code));
        let (path, _) = cache.get_or_build(VOCABULARY_STAGE, &key, |out| {
            let v = Vocabulary::train(images, words, samples, max_iterations, seed)?;
            write_postcard(&out.join("vocabulary.bin"), &v)
        })?;
        read_postcard(&path.join("vocabulary.bin"))
    }

    /// k-means with `words` clusters on at most `samples` descriptors drawn (seeded) from
    /// all training images' descriptors.
    pub fn train(
        images: &[&Features],
        words: usize,
        samples: usize,
        max_iterations: u64,
        seed: u64,
    ) -> Result<Vocabulary> {
        let all: Vec<(usize, usize)> = images
            .iter()
            .enumerate()
            .flat_map(|(i, f)| (0..f.descriptors.len()).map(move |k| (i, k)))
            .collect();
        anyhow::ensure!(
            all.len() >= words,
            "{} descriptors in the training images, fewer than {words} words",
            all.len()
        );
        let dim = images
            .iter()
            .find(|f| !f.descriptors.is_empty())
            .map(|f| f.descriptors.row_dim())
            .unwrap_or(0);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut picked = sample(&mut rng, all.len(), samples.min(all.len())).into_vec();
        picked.sort_unstable();
        // k-means and the words in f32: twice the values per vector instruction of f64, and
        // descriptors (bits, or SIFT's and SURF's values) need no more precision.
        let mut data = Vec::with_capacity(picked.len() * dim);
        for &p in &picked {
            let (i, k) = all[p];
            data.extend(images[i].descriptors.row_f32(k));
        }
        let seeds = plus_plus_seeds(&data, dim, words, seed);
        let array = ndarray::Array2::from_shape_vec((picked.len(), dim), data)
            .context("descriptor matrix")?;
        // One seeded run: linfa's default of 10 restarts multiplies the cost by 10.
        let model = KMeans::params_with(words, Xoshiro256Plus::seed_from_u64(seed), LanesL2)
            .n_runs(1)
            .init_method(KMeansInit::Precomputed(seeds))
            .max_n_iterations(max_iterations)
            .tolerance(1e-4)
            .fit(&DatasetBase::from(array))
            .context("k-means on the training descriptors")?;
        Ok(Vocabulary {
            dim,
            centroids: model.centroids().iter().copied().collect(),
        })
    }

    pub fn words(&self) -> usize {
        self.centroids.len() / self.dim.max(1)
    }

    /// The nearest word (squared L2) of one descriptor given as real values.
    pub fn nearest_word(&self, row: &[f32]) -> usize {
        let mut best = (f32::INFINITY, 0);
        for (w, c) in self.centroids.chunks_exact(self.dim).enumerate() {
            let d = squared_l2(c, row);
            if d < best.0 {
                best = (d, w);
            }
        }
        best.1
    }

    /// The L1-normalized word histogram of an image (all zeros without descriptors).
    pub fn histogram(&self, descriptors: &Descriptors) -> Vec<f64> {
        let mut h = vec![0.0; self.words()];
        for i in 0..descriptors.len() {
            h[self.nearest_word(&descriptors.row_f32(i))] += 1.0;
        }
        let total: f64 = h.iter().sum();
        if total > 0.0 {
            h.iter_mut().for_each(|v| *v /= total);
        }
        h
    }
}

/// The k-means++ seeds of `rows` (row-major, `dim` wide) that linfa's `KMeansPlusPlus` picks
/// with the same seed, the same centroids in the same order: each point's squared distance to
/// its nearest seed is kept and lowered by each new seed, where linfa measures it against every
/// seed so far, for 1,275 distances per point at 50 words instead of 49 (a third of the
/// vocabulary's time went there).
fn plus_plus_seeds(rows: &[f32], dim: usize, words: usize, seed: u64) -> ndarray::Array2<f32> {
    use rand::distributions::{Distribution, WeightedIndex};
    use rayon::prelude::*;
    let n = rows.len() / dim;
    let row = |i: usize| &rows[i * dim..(i + 1) * dim];
    // linfa draws from the generator it is given, in this order: the first seed uniformly
    // (unit weights), then each next one in proportion to the squared distance.
    let mut rng = Xoshiro256Plus::seed_from_u64(seed);
    let first = WeightedIndex::new(vec![1.0f32; n].iter())
        .expect("at least one row")
        .sample(&mut rng);
    let mut chosen = vec![first];
    let mut nearest = vec![f32::INFINITY; n];
    while chosen.len() < words {
        let newest = row(*chosen.last().expect("a seed"));
        nearest
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, d)| *d = d.min(squared_l2(newest, row(i))));
        // All distances zero: every point is a seed already, and linfa takes row 0.
        let next = WeightedIndex::new(nearest.iter())
            .map(|w| w.sample(&mut rng))
            .unwrap_or(0);
        chosen.push(next);
    }
    let mut seeds = ndarray::Array2::zeros((words, dim));
    for (k, &i) in chosen.iter().enumerate() {
        seeds.row_mut(k).assign(&ndarray::ArrayView1::from(row(i)));
    }
    seeds
}

/// linfa's L2 distance for f32, computed in independent lanes so that the compiler vectorizes
/// it (linfa's own `L2Dist` folds element by element): k-means spends its time here, 100,000
/// descriptors against 50 words per iteration.
#[derive(Debug, Clone, Copy)]
struct LanesL2;

impl linfa_nn::distance::Distance<f32> for LanesL2 {
    fn distance<D: ndarray::Dimension>(
        &self,
        a: ndarray::ArrayView<f32, D>,
        b: ndarray::ArrayView<f32, D>,
    ) -> f32 {
        self.rdistance(a, b).sqrt()
    }

    fn rdistance<D: ndarray::Dimension>(
        &self,
        a: ndarray::ArrayView<f32, D>,
        b: ndarray::ArrayView<f32, D>,
    ) -> f32 {
        assert_eq!(a.shape(), b.shape(), "points of different dimensions");
        match (a.as_slice(), b.as_slice()) {
            (Some(a), Some(b)) => squared_l2(a, b),
            _ => a.iter().zip(b.iter()).map(|(x, y)| (x - y) * (x - y)).sum(),
        }
    }

    fn rdist_to_dist(&self, rdist: f32) -> f32 {
        rdist.sqrt()
    }

    fn dist_to_rdist(&self, dist: f32) -> f32 {
        dist * dist
    }
}

/// The squared L2 distance of two equal-length slices, with AVX2 where the CPU has it.
fn squared_l2(a: &[f32], b: &[f32]) -> f32 {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has the features the function is compiled for.
        return unsafe { squared_l2_avx2(a, b) };
    }
    squared_l2_lanes(a, b)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn squared_l2_avx2(a: &[f32], b: &[f32]) -> f32 {
    squared_l2_lanes(a, b)
}

#[inline(always)]
fn squared_l2_lanes(a: &[f32], b: &[f32]) -> f32 {
    const LANES: usize = 16;
    let mut acc = [0f32; LANES];
    let (chunks_a, rest_a) = a.as_chunks::<LANES>();
    let (chunks_b, rest_b) = b.as_chunks::<LANES>();
    for (x, y) in chunks_a.iter().zip(chunks_b) {
        for l in 0..LANES {
            let d = x[l] - y[l];
            acc[l] += d * d;
        }
    }
    let tail: f32 = rest_a
        .iter()
        .zip(rest_b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum();
    acc.iter().sum::<f32>() + tail
}

/// Histogram intersection of two L1-normalized histograms: 1 for identical, 0 for disjoint.
pub fn intersection(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x.min(*y)).sum()
}

/// The `k` database histograms most similar to `query`, best first (ties: lower index).
pub fn top_k(query: &[f64], database: &[Vec<f64>], k: usize) -> Vec<(usize, f64)> {
    let mut scored: Vec<(usize, f64)> = database
        .iter()
        .enumerate()
        .map(|(i, h)| (i, intersection(query, h)))
        .collect();
    scored.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    scored.truncate(k);
    scored
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::classical::features::Keypoint;

    fn features(rows: &[[f32; 2]]) -> Features {
        let kp = Keypoint {
            x: 0.0,
            y: 0.0,
            size: 1.0,
            angle: -1.0,
            response: 1.0,
            octave: 0,
        };
        Features {
            keypoints: vec![kp; rows.len()],
            descriptors: Descriptors::Float {
                dim: 2,
                data: rows.iter().flatten().copied().collect(),
            },
        }
    }

    #[test]
    fn the_seeds_are_the_ones_linfas_k_means_plus_plus_picks_bit_for_bit() {
        use rand::Rng;
        // 3,000 points of 32 values around 20 centres, 50 words: ties and near ties included.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let centres: Vec<Vec<f32>> = (0..20)
            .map(|_| (0..32).map(|_| rng.gen_range(0.0..4.0)).collect())
            .collect();
        let rows: Vec<f32> = (0..3000)
            .flat_map(|i| {
                let c = &centres[i % 20];
                (0..32)
                    .map(|k| c[k] + rng.gen_range(-0.5f32..0.5).round() * 0.25)
                    .collect::<Vec<_>>()
            })
            .collect();
        let data = ndarray::Array2::from_shape_vec((3000, 32), rows.clone()).unwrap();
        for seed in [0, 7, 2018] {
            let linfa = KMeans::params_with(50, Xoshiro256Plus::seed_from_u64(seed), LanesL2)
                .n_runs(1)
                .max_n_iterations(1)
                .fit(&DatasetBase::from(data.clone()))
                .unwrap();
            let ours = KMeans::params_with(50, Xoshiro256Plus::seed_from_u64(seed), LanesL2)
                .n_runs(1)
                .init_method(KMeansInit::Precomputed(plus_plus_seeds(
                    &rows, 32, 50, seed,
                )))
                .max_n_iterations(1)
                .fit(&DatasetBase::from(data.clone()))
                .unwrap();
            assert_eq!(linfa.centroids(), ours.centroids(), "seed {seed}");
        }
    }

    #[test]
    fn words_find_separated_clusters_and_histograms_intersect() {
        // Two tight clusters around (0, 0) and (10, 10).
        let a = features(&[[0.0, 0.1], [0.1, 0.0], [0.0, 0.0], [10.0, 10.1]]);
        let b = features(&[[10.0, 10.0], [10.1, 10.0], [9.9, 10.0], [0.1, 0.1]]);
        let v = Vocabulary::train(&[&a, &b], 2, 100, 50, 1).unwrap();
        assert_eq!(v.words(), 2);
        let w0 = v.nearest_word(&[0.0, 0.0]);
        assert_ne!(w0, v.nearest_word(&[10.0, 10.0]));
        let (ha, hb) = (v.histogram(&a.descriptors), v.histogram(&b.descriptors));
        assert!((ha[w0] - 0.75).abs() < 1e-12 && (hb[w0] - 0.25).abs() < 1e-12);
        // min(0.75, 0.25) + min(0.25, 0.75)
        assert!((intersection(&ha, &hb) - 0.5).abs() < 1e-12);
        assert_eq!(top_k(&ha, &[hb.clone(), ha.clone()], 1), vec![(1, 1.0)]);
        // Seeded: the same inputs give the same words.
        assert_eq!(v, Vocabulary::train(&[&a, &b], 2, 100, 50, 1).unwrap());
    }

    #[test]
    fn the_lanes_distance_is_linfas_l2_and_k_means_finds_the_same_words_with_it() {
        use linfa_nn::distance::{Distance, L2Dist};
        use rand::Rng;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        // 37 values: two full lanes of 16 and a tail of 5.
        for dim in [1, 16, 37, 128, 256] {
            let a: Vec<f32> = (0..dim).map(|_| rng.gen_range(-100.0..100.0)).collect();
            let b: Vec<f32> = (0..dim).map(|_| rng.gen_range(-100.0..100.0)).collect();
            let (va, vb) = (ndarray::aview1(&a), ndarray::aview1(&b));
            let ours = LanesL2.rdistance(va, vb);
            let linfa = L2Dist.rdistance(va, vb);
            assert!(
                (ours - linfa).abs() <= 1e-5 * linfa,
                "dim {dim}: {ours} vs {linfa}"
            );
            assert!(
                (LanesL2.distance(va, vb) - L2Dist.distance(va, vb)).abs() <= 1e-5 * linfa.sqrt()
            );
        }
        // Five well-separated clusters in 64 dimensions: the same words as with L2Dist.
        let data: Vec<f32> = (0..500)
            .flat_map(|i| {
                let centre = (i % 5) as f32 * 10.0;
                (0..64)
                    .map(|_| centre + rng.gen_range(-1.0..1.0))
                    .collect::<Vec<f32>>()
            })
            .collect();
        let array = ndarray::Array2::from_shape_vec((500, 64), data).unwrap();
        let fit = |rng: Xoshiro256Plus| {
            KMeans::params_with(5, rng, LanesL2)
                .n_runs(1)
                .fit(&DatasetBase::from(array.clone()))
                .unwrap()
        };
        let ours = fit(Xoshiro256Plus::seed_from_u64(1));
        let linfa = KMeans::params_with_rng(5, Xoshiro256Plus::seed_from_u64(1))
            .n_runs(1)
            .fit(&DatasetBase::from(array.clone()))
            .unwrap();
        let mut a: Vec<f32> = ours.centroids().column(0).to_vec();
        let mut b: Vec<f32> = linfa.centroids().column(0).to_vec();
        a.sort_by(f32::total_cmp);
        b.sort_by(f32::total_cmp);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-3, "centroids {a:?} vs {b:?}");
        }
    }

    #[test]
    fn binary_descriptors_cluster_as_bits() {
        let d = Descriptors::Binary {
            bytes: 1,
            data: vec![0b0000_0101],
        };
        assert_eq!(d.row_f32(0), vec![1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(d.row_dim(), 8);
    }
}
