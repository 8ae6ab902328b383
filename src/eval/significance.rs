//! The tests `bench compare` decides with: whether a run is worse than a baseline by more
//! than the noise, at a stated confidence.
//!
//! - Deterministic rows (classical methods) share their queries between the two runs, so
//!   they are compared query by query: Wilcoxon's signed-rank test on the per-query errors
//!   (exact distribution with mid-ranks for ties, zero differences dropped) and McNemar's
//!   exact test on "within the threshold or not". Intervals come from a paired bootstrap.
//! - Learned rows are noisy across seeds and processors, so they are compared through their
//!   repeats (one figure per trained network): Student's two-sample t-test with the
//!   variance pooled over both runs (under "no change" both are draws of one recipe).
//! - One comparison runs many tests; Holm's step-down procedure keeps the chance of any
//!   false alarm below `1 - confidence` over all of them.
//!
//! Every p-value here is one-sided: the probability, were nothing changed, of a difference
//! at least as bad for the new run as the one seen.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

/// `new - base` for errors that may be infinite (a query that was not localized): two
/// failures are no difference, a new failure is an infinitely worse one.
pub fn difference(base: f64, new: f64) -> f64 {
    if base == new || (base.is_nan() && new.is_nan()) {
        0.0
    } else {
        new - base
    }
}

/// Above this many non-zero differences the signed-rank statistic's normal approximation is
/// used instead of its exact distribution (which costs n² n operations).
const EXACT_SIGNED_RANK_MAX: usize = 400;

/// Wilcoxon's signed-rank test that `new` is larger (worse, for errors) than `base`, pair by
/// pair. None when every pair is equal (nothing to test).
pub fn signed_rank_greater(base: &[f64], new: &[f64]) -> Option<f64> {
    assert_eq!(base.len(), new.len(), "paired samples");
    let mut d: Vec<f64> = base
        .iter()
        .zip(new)
        .map(|(&b, &n)| difference(b, n))
        .filter(|d| *d != 0.0 && !d.is_nan())
        .collect();
    if d.is_empty() {
        return None;
    }
    d.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
    // Doubled mid-ranks: integers, so that the exact distribution is a table over sums.
    let n = d.len();
    let mut ranks2 = vec![0usize; n];
    let mut i = 0;
    while i < n {
        let mut j = i;
        while j + 1 < n && d[j + 1].abs() == d[i].abs() {
            j += 1;
        }
        // Ranks i+1 ..= j+1 share their mean, (i + j + 2) / 2; doubled: i + j + 2.
        for r in &mut ranks2[i..=j] {
            *r = i + j + 2;
        }
        i = j + 1;
    }
    let w2: usize = d
        .iter()
        .zip(&ranks2)
        .filter(|(d, _)| **d > 0.0)
        .map(|(_, r)| r)
        .sum();
    if n <= EXACT_SIGNED_RANK_MAX {
        // P(W = s) with each rank's sign a fair coin, built one rank at a time.
        let total: usize = ranks2.iter().sum();
        let mut p = vec![0.0f64; total + 1];
        p[0] = 1.0;
        let mut reach = 0;
        for &r in &ranks2 {
            for s in (0..=reach).rev() {
                let v = p[s] * 0.5;
                p[s] = v;
                p[s + r] += v;
            }
            reach += r;
        }
        Some(p[w2..].iter().sum::<f64>().min(1.0))
    } else {
        let nf = n as f64;
        let mean = nf * (nf + 1.0) / 4.0;
        let mut var = nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0;
        // Tie correction: sum of t^3 - t over groups of equal |d|, over 48.
        let mut k = 0;
        while k < n {
            let mut j = k;
            while j + 1 < n && ranks2[j + 1] == ranks2[k] {
                j += 1;
            }
            let t = (j - k + 1) as f64;
            var -= (t * t * t - t) / 48.0;
            k = j + 1;
        }
        let z = (w2 as f64 / 2.0 - mean - 0.5) / var.sqrt();
        Some(1.0 - Normal::standard().cdf(z))
    }
}

/// McNemar's exact test that fewer queries are within a threshold in `new` than in `base`:
/// of the queries that changed side, how unlikely so many lost it if each were a fair coin.
/// None when no query changed side.
pub fn mcnemar_fewer(base: &[bool], new: &[bool]) -> Option<f64> {
    assert_eq!(base.len(), new.len(), "paired samples");
    let lost = base.iter().zip(new).filter(|(b, n)| **b && !**n).count();
    let gained = base.iter().zip(new).filter(|(b, n)| !**b && **n).count();
    let m = lost + gained;
    if m == 0 {
        return None;
    }
    // P(X >= lost), X ~ Binomial(m, 1/2), summed in logs so that large m does not overflow.
    let ln_choose = |k: usize| -> f64 {
        (1..=k)
            .map(|i| ((m - k + i) as f64).ln() - (i as f64).ln())
            .sum()
    };
    let p: f64 = (lost..=m)
        .map(|k| (ln_choose(k) - m as f64 * std::f64::consts::LN_2).exp())
        .sum();
    Some(p.min(1.0))
}

/// A change between two groups of repeats, with its interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoSample {
    /// mean(new) - mean(base).
    pub change: f64,
    /// The two-sided interval of the change at the confidence asked for.
    pub interval: (f64, f64),
    /// One-sided: P(a change at least this large | no change).
    pub p_greater: f64,
}

/// Student's two-sample t-test (pooled variance) that `new` is larger than `base`. Needs
/// three values at least, one side with two; None otherwise, with a non-finite value, or
/// when the values of each side are all the same (no spread to measure the noise by).
pub fn pooled_t_greater(base: &[f64], new: &[f64], confidence: f64) -> Option<TwoSample> {
    let (n1, n2) = (base.len(), new.len());
    if n1 == 0 || n2 == 0 || n1 + n2 < 3 || base.iter().chain(new).any(|v| !v.is_finite()) {
        return None;
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (m1, m2) = (mean(base), mean(new));
    let ss = |v: &[f64], m: f64| v.iter().map(|x| (x - m).powi(2)).sum::<f64>();
    let df = (n1 + n2 - 2) as f64;
    let sp = ((ss(base, m1) + ss(new, m2)) / df).sqrt();
    let se = sp * (1.0 / n1 as f64 + 1.0 / n2 as f64).sqrt();
    let change = m2 - m1;
    if se == 0.0 {
        // No spread within either side: the noise is unmeasured, not zero (two repeats of
        // a share often agree exactly), so nothing can be concluded.
        return None;
    }
    let t = StudentsT::new(0.0, 1.0, df).ok()?;
    let half = t.inverse_cdf(0.5 + confidence / 2.0) * se;
    Some(TwoSample {
        change,
        interval: (change - half, change + half),
        p_greater: 1.0 - t.cdf(change / se),
    })
}

/// Resamples of a paired bootstrap: the interval (two-sided, at `confidence`) of
/// `stat(new) - stat(base)` over queries drawn with replacement, pairs kept together.
/// Seeded, so that the same inputs always give the same interval.
pub fn paired_bootstrap_interval(
    base: &[f64],
    new: &[f64],
    stat: impl Fn(&[f64]) -> f64,
    confidence: f64,
) -> (f64, f64) {
    const RESAMPLES: usize = 1000;
    let n = base.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x5eed);
    let mut changes = Vec::with_capacity(RESAMPLES);
    let (mut b, mut m) = (vec![0.0; n], vec![0.0; n]);
    for _ in 0..RESAMPLES {
        for k in 0..n {
            let i = rng.gen_range(0..n);
            b[k] = base[i];
            m[k] = new[i];
        }
        changes.push(difference(stat(&b), stat(&m)));
    }
    changes.sort_by(|a, b| a.total_cmp(b));
    let tail = (1.0 - confidence) / 2.0;
    let at = |q: f64| changes[((q * (RESAMPLES - 1) as f64).round() as usize).min(RESAMPLES - 1)];
    (at(tail), at(1.0 - tail))
}

/// Holm's step-down procedure: which of `p` are significant with a family-wise error rate
/// of `alpha` (the chance that any of them is a false alarm when nothing changed).
pub fn holm(p: &[f64], alpha: f64) -> Vec<bool> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let mut significant = vec![false; m];
    for (k, &i) in order.iter().enumerate() {
        if p[i] < alpha / (m - k) as f64 {
            significant[i] = true;
        } else {
            break;
        }
    }
    significant
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_rank_matches_the_exact_table() {
        // Five pairs all worse: W+ = 15, the largest of 2^5 equally likely sign patterns.
        let base = [1.0, 2.0, 3.0, 4.0, 5.0];
        let new = [1.1, 2.3, 3.2, 4.5, 5.4];
        let p = signed_rank_greater(&base, &new).unwrap();
        assert!((p - 1.0 / 32.0).abs() < 1e-12, "{p}");
        // Worse by ranks 1, 2, 3 and better by 4, 5: W+ = 6; P(W+ >= 6) = 22 / 32 (the
        // subsets of {1..5} with a sum of at least 6: 32 minus the 10 with 0 to 5).
        let new = [1.1, 2.2, 3.3, 3.6, 4.5];
        let p = signed_rank_greater(&base, &new).unwrap();
        assert!((p - 22.0 / 32.0).abs() < 1e-12, "{p}");
        assert_eq!(signed_rank_greater(&base, &base), None);
    }

    #[test]
    fn signed_rank_counts_new_failures_as_the_largest_differences() {
        let base = [1.0, 2.0, f64::INFINITY, 4.0];
        let new = [f64::INFINITY, 2.0, f64::INFINITY, f64::INFINITY];
        // Two non-zero differences, both +inf: W+ = 1.5 + 1.5 = 3 of 3; p = 1/4.
        let p = signed_rank_greater(&base, &new).unwrap();
        assert!((p - 0.25).abs() < 1e-12, "{p}");
    }

    #[test]
    fn signed_rank_normal_approximation_agrees_with_the_exact_one() {
        // 420 pairs (above the exact limit) against the same values cut to 400 (exact):
        // the two p-values of a similar pattern must be close.
        let make = |n: usize| -> (Vec<f64>, Vec<f64>) {
            let base: Vec<f64> = (0..n).map(|i| i as f64).collect();
            let new: Vec<f64> = (0..n)
                .map(|i| {
                    i as f64
                        + if i % 5 < 3 {
                            0.01 * (i + 1) as f64
                        } else {
                            -0.01 * (i + 1) as f64
                        }
                })
                .collect();
            (base, new)
        };
        let (b, n) = make(420);
        let approx = signed_rank_greater(&b, &n).unwrap();
        let (b, n) = make(400);
        let exact = signed_rank_greater(&b, &n).unwrap();
        assert!(approx < 0.05 && exact < 0.05, "{approx} {exact}");
        assert!((approx.ln() - exact.ln()).abs() < 1.0, "{approx} {exact}");
    }

    #[test]
    fn mcnemar_is_the_binomial_tail() {
        // 3 lost, 0 gained: (1/2)^3.
        let base = [true, true, true, false];
        let new = [false, false, false, false];
        assert!((mcnemar_fewer(&base, &new).unwrap() - 0.125).abs() < 1e-12);
        // 1 lost, 1 gained: P(X >= 1 | 2) = 3/4.
        let base = [true, false];
        let new = [false, true];
        assert!((mcnemar_fewer(&base, &new).unwrap() - 0.75).abs() < 1e-12);
        assert_eq!(mcnemar_fewer(&base, &base), None);
    }

    #[test]
    fn pooled_t_matches_a_hand_computation() {
        // base mean 2, new mean 4, each with sum of squares 2 (n = 3): sp^2 = 4 / 4 = 1,
        // se = sqrt(2/3), t = 2.449 on 4 degrees of freedom: one-sided p = 0.0353
        // (scipy.stats.ttest_ind(new, base, alternative="greater") gives 0.03524).
        let r = pooled_t_greater(&[1.0, 2.0, 3.0], &[3.0, 4.0, 5.0], 0.95).unwrap();
        assert!((r.change - 2.0).abs() < 1e-12);
        assert!((r.p_greater - 0.03525).abs() < 5e-5, "{}", r.p_greater);
        // 95% interval: 2 +- 2.776 * 0.8165.
        assert!(
            (r.interval.0 - (2.0 - 2.2666)).abs() < 1e-3,
            "{:?}",
            r.interval
        );
        assert_eq!(pooled_t_greater(&[1.0], &[2.0], 0.95), None);
        // One network against two that agree exactly: no spread, so no test (not p = 0).
        assert_eq!(pooled_t_greater(&[0.40], &[0.43, 0.43], 0.95), None);
        assert_eq!(pooled_t_greater(&[0.4, 0.4], &[0.43, 0.43], 0.95), None);
    }

    #[test]
    fn holm_steps_down() {
        // alpha 0.05 over 3: 0.01 < 0.0167 yes, 0.02 < 0.025 yes, 0.04 < 0.05 yes.
        assert_eq!(holm(&[0.04, 0.01, 0.02], 0.05), vec![true, true, true]);
        // 0.03 fails 0.025: it and everything after stay not significant.
        assert_eq!(holm(&[0.04, 0.01, 0.03], 0.05), vec![false, true, false]);
    }

    #[test]
    fn paired_bootstrap_covers_a_constant_shift() {
        let base: Vec<f64> = (0..50).map(|i| i as f64).collect();
        let new: Vec<f64> = base.iter().map(|v| v + 2.0).collect();
        let median = |v: &[f64]| crate::stats::median(v).unwrap();
        let (lo, hi) = paired_bootstrap_interval(&base, &new, median, 0.95);
        assert!(lo <= 2.0 + 1e-9 && hi >= 2.0 - 1e-9, "{lo} {hi}");
    }
}
