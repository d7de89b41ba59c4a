//! Summary statistics over repetitions: mean, sample standard deviation, and 95 %
//! confidence intervals: t-based for means of continuous values (times), Wilson score for
//! proportions (collision and goal rates), and percentile bootstrap (fixed seed) for means
//! of counts (collisions per series, which a t-interval would take below zero) and for
//! ratios of means.
//!
//! What it leaves out: tests of significance and any correction for multiple comparisons;
//! the report gives intervals and lets the reader compare.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::Serialize;

/// A mean with its spread and interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Estimate {
    /// Number of values.
    pub n: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation (`n - 1` in the denominator); 0 for one value.
    pub sd: f64,
    /// 95 % confidence interval of the mean, `mean ± t(0.975, n - 1) sd / sqrt(n)`; the
    /// mean itself for one value.
    pub ci95: [f64; 2],
}

/// Two-sided 95 % quantiles `t(0.975, df)` of Student's t for df = 1..=30.
const T975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
    2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
    2.052, 2.048, 2.045, 2.042,
];

/// `t(0.975, df)`: the table for df <= 30, beyond it the Cornish-Fisher expansion around
/// the normal quantile 1.959964 (error below 1e-4 for df > 30).
pub fn t975(df: usize) -> f64 {
    match df {
        0 => f64::INFINITY,
        1..=30 => T975[df - 1],
        _ => {
            let z: f64 = 1.959_964;
            let v = df as f64;
            z + (z.powi(3) + z) / (4.0 * v)
                + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * v * v)
        }
    }
}

/// Mean, standard deviation and t-based 95 % interval of `xs`; `None` if empty.
///
/// # Example
/// ```
/// let e = veer_experiment::statistics::estimate(&[1.0, 2.0, 3.0]).unwrap();
/// assert_eq!(e.mean, 2.0);
/// assert_eq!(e.sd, 1.0);
/// // t(0.975, 2) = 4.303: 2 ± 4.303 / sqrt(3)
/// assert!((e.ci95[1] - (2.0 + 4.303 / 3f64.sqrt())).abs() < 1e-12);
/// ```
pub fn estimate(xs: &[f64]) -> Option<Estimate> {
    let n = xs.len();
    if n == 0 {
        return None;
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    let sd = if n > 1 {
        (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    let half = if n > 1 {
        t975(n - 1) * sd / (n as f64).sqrt()
    } else {
        0.0
    };
    Some(Estimate {
        n,
        mean,
        sd,
        ci95: [mean - half, mean + half],
    })
}

/// Mean of `xs`, `NaN` if empty.
pub fn mean(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        f64::NAN
    } else {
        xs.iter().sum::<f64>() / xs.len() as f64
    }
}

/// Ratio of means `mean(a) / mean(b)` over paired units `(a_i, b_i)`, with a percentile
/// bootstrap 95 % interval: `resamples` resamples of the units with replacement, drawn
/// from a PCG generator seeded with `seed`, so the interval is reproducible. `None` if
/// there is no pair.
pub fn ratio_of_means(pairs: &[(f64, f64)], resamples: u32, seed: u64) -> Option<(f64, [f64; 2])> {
    if pairs.is_empty() {
        return None;
    }
    let ratio = |it: &mut dyn Iterator<Item = (f64, f64)>| {
        let (sa, sb) = it.fold((0.0, 0.0), |(sa, sb), (a, b)| (sa + a, sb + b));
        sa / sb
    };
    let point = ratio(&mut pairs.iter().copied());
    if resamples == 0 {
        return Some((point, [point, point]));
    }
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let n = pairs.len();
    let mut rs: Vec<f64> = (0..resamples)
        .map(|_| {
            let mut it = (0..n).map(|_| pairs[rng.random_range(0..n)]);
            ratio(&mut it)
        })
        .collect();
    rs.sort_by(f64::total_cmp);
    let q = |p: f64| rs[((p * (rs.len() - 1) as f64).round() as usize).min(rs.len() - 1)];
    Some((point, [q(0.025), q(0.975)]))
}

/// Wilson score 95 % interval of a proportion `k / n` (`z = 1.96`): inside `[0, 1]`, and
/// not of zero width at `k = 0` or `k = n`, as the normal approximation is. `None` for
/// `n = 0`.
///
/// # Example
/// ```
/// let [lo, hi] = veer_experiment::statistics::wilson95(0, 900).unwrap();
/// assert_eq!(lo, 0.0);
/// assert!((hi - 0.00425).abs() < 1e-5); // at most 0.4 %, not "exactly 0"
/// ```
pub fn wilson95(k: usize, n: usize) -> Option<[f64; 2]> {
    if n == 0 {
        return None;
    }
    let z = 1.959_964f64;
    let (k, n) = (k.min(n) as f64, n as f64);
    let p = k / n;
    let centre = (p + z * z / (2.0 * n)) / (1.0 + z * z / n);
    let half = z / (1.0 + z * z / n) * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
    Some([(centre - half).max(0.0), (centre + half).min(1.0)])
}

/// Two-sided exact sign test (McNemar's exact test) of paired outcomes: the chance, if
/// neither side of each pair were likelier to be the one that fails, of a split of the
/// `a + b` discordant pairs at least as uneven as `a` against `b`. 1 when there are none.
///
/// Used where runs are paired by seed (a fault against none): the pairs that collided on
/// one side only are what tell the two apart; the rest say nothing.
///
/// # Example
/// ```
/// // 13 runs collided only with the fault, 1 only without it.
/// let p = veer_experiment::statistics::sign_test_p(13, 1);
/// assert!((p - 0.001831).abs() < 1e-6);
/// ```
pub fn sign_test_p(a: usize, b: usize) -> f64 {
    let n = a + b;
    let k = a.min(b);
    // Binomial(n, 1/2) terms in logarithms, so that no term underflows before summing.
    let mut ln_term = -(n as f64) * core::f64::consts::LN_2;
    let mut tail = ln_term.exp();
    for i in 1..=k {
        ln_term += ((n - i + 1) as f64 / i as f64).ln();
        tail += ln_term.exp();
    }
    (2.0 * tail).min(1.0)
}

/// Percentile bootstrap 95 % interval of the mean of `xs` (`resamples` resamples, a PCG
/// generator seeded with `seed`): always within the values' range, so a mean of counts
/// never gets a negative bound. `None` if empty; the mean itself for `resamples = 0`.
pub fn mean_ci_bootstrap(xs: &[f64], resamples: u32, seed: u64) -> Option<[f64; 2]> {
    let pairs: Vec<(f64, f64)> = xs.iter().map(|&x| (x, 1.0)).collect();
    ratio_of_means(&pairs, resamples, seed).map(|(_, ci)| ci)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sign_test_matches_exact_binomial_sums() {
        // References: 2 * sum_{i <= min} C(n, i) / 2^n in exact integer arithmetic.
        for (a, b, p) in [
            (5, 0, 0.0625),
            (6, 4, 0.75390625),
            (41, 23, 0.0327657590988232),
            (13, 1, 0.0018310546875),
            (57, 40, 0.10376938287271786),
            (700, 650, 0.18231034946700564),
        ] {
            let got = sign_test_p(a, b);
            assert!((got - p).abs() <= 1e-9 * p, "{a} vs {b}: {got} against {p}");
            assert_eq!(got, sign_test_p(b, a), "symmetric");
        }
        // No discordant pair, or one: nothing to tell the sides apart.
        assert_eq!(sign_test_p(0, 0), 1.0);
        assert_eq!(sign_test_p(1, 0), 1.0);
        // Thousands of pairs: no underflow to 0 or overflow to NaN.
        let p = sign_test_p(3000, 2000);
        assert!(p > 0.0 && p < 1e-40, "{p}");
    }

    #[test]
    fn wilson_intervals_match_the_formula_and_stay_in_range() {
        // 3 of 10: the textbook value 0.108-0.603.
        let [lo, hi] = wilson95(3, 10).unwrap();
        assert!(
            (lo - 0.1078).abs() < 1e-3 && (hi - 0.6032).abs() < 1e-3,
            "{lo} {hi}"
        );
        let [lo, hi] = wilson95(10, 10).unwrap();
        // 10 of 10: 0.722-1.
        assert!(
            (hi - 1.0).abs() < 1e-12 && (lo - 0.7225).abs() < 1e-3,
            "{lo} {hi}"
        );
        assert!(wilson95(0, 0).is_none());
    }

    #[test]
    fn bootstrap_means_of_counts_stay_at_or_above_zero() {
        // Mostly zeros with a few large counts: the t-interval goes below zero.
        let xs = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0, 0.0];
        let t = estimate(&xs).unwrap();
        assert!(t.ci95[0] < 0.0);
        let [lo, hi] = mean_ci_bootstrap(&xs, 2000, 7).unwrap();
        assert!(lo >= 0.0 && hi > 0.3 && hi <= 3.0, "{lo} {hi}");
    }

    #[test]
    fn t_quantiles_join_smoothly() {
        assert_eq!(t975(1), 12.706);
        assert!((t975(31) - 2.0395).abs() < 1e-3);
        assert!((t975(120) - 1.9799).abs() < 1e-3);
        assert!(t975(31) < t975(30));
    }

    #[test]
    fn estimate_of_one_and_none() {
        assert!(estimate(&[]).is_none());
        let e = estimate(&[4.0]).unwrap();
        assert_eq!((e.mean, e.sd, e.ci95), (4.0, 0.0, [4.0, 4.0]));
    }

    #[test]
    fn bootstrap_is_reproducible_and_brackets_the_ratio() {
        let pairs: Vec<(f64, f64)> = (0..40)
            .map(|i| (10.0 + (i % 7) as f64 * 0.1, 9.0 + (i % 5) as f64 * 0.2))
            .collect();
        let a = ratio_of_means(&pairs, 500, 3).unwrap();
        let b = ratio_of_means(&pairs, 500, 3).unwrap();
        assert_eq!(a, b);
        assert!(a.1[0] <= a.0 && a.0 <= a.1[1]);
    }
}
