//! Statistics primitives for learning curves: mean ± standard error, moving
//! averages, final/initial performance, interquartile mean, a run's
//! threshold crossing on its cumulative-step curve, and a seeded two-sample
//! percentile bootstrap.
//!
//! Everything here is a pure function of its inputs (the bootstrap takes its
//! generator explicitly), sums run in a fixed order, and nothing allocates
//! per element beyond the output, so the same inputs give bit-identical
//! results. The aggregation per environment that uses these lives in
//! [`super::aggregate`] and [`super::compare`].
//!
//! # Definitions
//!
//! - **Standard error** of `n` values: sample standard deviation (divisor
//!   `n − 1`) over `√n`; 0 when `n < 2` (one seed has no spread to report).
//! - **Moving average** (smoothing) with window `w`: trailing, value at
//!   episode `i` = mean of episodes `max(0, i−w+1) ..= i`. Trailing rather than
//!   centred, so a smoothed curve never uses episodes that have not happened
//!   yet and a threshold crossing is a point the learner had really reached.
//! - **Window** for a fraction `f` of `n` episodes: `max(1, ⌊f·n⌋)`. The same
//!   rule sizes the initial and final segments.
//! - **Final performance**: mean over the last `max(1, ⌊f·n⌋)` episodes
//!   (default `f` = 10%). **Initial performance**: mean over the first ones.
//! - **Interquartile mean (IQM)**: mean of the values left after removing
//!   `⌊n/4⌋` from each end of the sorted values (SciPy `trim_mean(x, 0.25)`,
//!   as used by Agarwal et al. 2021, "Deep RL at the edge of the statistical
//!   precipice"). For `n < 4` nothing is trimmed.
//! - **Quantile** `p` of sorted values: linear interpolation between order
//!   statistics at position `p·(n−1)` (Hyndman–Fan type 7, NumPy's default).
//! - **Step curve**: a run's (smoothed) return as a function of cumulative
//!   environment steps `x`: the value of the last episode that had finished by
//!   step `x` (`cumulative_steps[i] ≤ x`); undefined before the first episode
//!   ends.
//! - **Threshold crossing** of a run's step curve: the first cumulative step
//!   at which its value is ≥ the threshold. A run that never gets there is
//!   *censored* at its total steps ([`super::survival`] takes it from there:
//!   the statistics of times to threshold are per run, never read off a
//!   mean curve).
//! - **Bootstrap**: two independent samples (the seeds of two methods) are
//!   each resampled with replacement, a statistic is recomputed per resample,
//!   and the 2.5% and 97.5% quantiles of its values form the 95% percentile
//!   interval. Resamples where the statistic is undefined are counted and
//!   left out of the interval.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Mean of `xs` (0 for an empty slice).
pub fn mean(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        return 0.0;
    }
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// Sample variance (divisor `n − 1`): `Σ (x − mean)² / (n − 1)`, summed in
/// index order; 0 when `n < 2`.
pub fn sample_variance(xs: &[f64]) -> f64 {
    let n = xs.len();
    if n < 2 {
        return 0.0;
    }
    let m = mean(xs);
    let ss: f64 = xs.iter().map(|x| (x - m) * (x - m)).sum();
    ss / (n - 1) as f64
}

/// Sample standard deviation (divisor `n − 1`); 0 when `n < 2`.
pub fn sample_std(xs: &[f64]) -> f64 {
    sample_variance(xs).sqrt()
}

/// Standard error of the mean: `sample_std / √n`; 0 when `n < 2`.
pub fn standard_error(xs: &[f64]) -> f64 {
    if xs.len() < 2 {
        return 0.0;
    }
    sample_std(xs) / (xs.len() as f64).sqrt()
}

/// A mean with its standard error over `n` samples (seeds).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanSe {
    pub mean: f64,
    pub se: f64,
    pub n: usize,
}

impl MeanSe {
    /// Mean and standard error `sample_std / √n` (the summaries' rounding).
    pub fn of(xs: &[f64]) -> MeanSe {
        MeanSe {
            mean: mean(xs),
            se: standard_error(xs),
            n: xs.len(),
        }
    }

    /// The same mean and sample variance, with the standard error rounded as
    /// `√(variance / n)`: mathematically equal to [`MeanSe::of`], but the
    /// square root of one quotient differs from the quotient of two square
    /// roots in the last bits for about 40% of inputs. `cadent sweep` and
    /// `cadent tune` have always reported this rounding, so their JSON stays
    /// byte-identical; the summaries use [`MeanSe::of`].
    pub fn of_by_variance(xs: &[f64]) -> MeanSe {
        let se = if xs.len() < 2 {
            0.0
        } else {
            (sample_variance(xs) / xs.len() as f64).sqrt()
        };
        MeanSe {
            mean: mean(xs),
            se,
            n: xs.len(),
        }
    }
}

/// 64-bit FNV-1a: a stable hash for deriving generator seeds (and figure
/// colours) from names.
pub fn fnv1a(text: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Mean and standard error across runs at each index: `runs[r][i]` →
/// `(mean_i, se_i)`, computed on a seeds × episodes `ndarray` matrix (sample
/// standard deviation with divisor `n − 1`; SE 0 with fewer than two runs).
/// All runs must have the same length.
pub fn mean_se_curve(runs: &[&[f64]]) -> (Vec<f64>, Vec<f64>) {
    let n = runs.first().map_or(0, |r| r.len());
    debug_assert!(runs.iter().all(|r| r.len() == n));
    let k = runs.len();
    if k == 0 || n == 0 {
        return (vec![0.0; n], vec![0.0; n]);
    }
    let m = ndarray::Array2::from_shape_fn((k, n), |(r, i)| runs[r][i]);
    let means = m.mean_axis(ndarray::Axis(0)).expect("at least one run");
    let ses = if k < 2 {
        ndarray::Array1::zeros(n)
    } else {
        m.std_axis(ndarray::Axis(0), 1.0) / (k as f64).sqrt()
    };
    (means.to_vec(), ses.to_vec())
}

/// `max(1, ⌊fraction·n⌋)`: the smoothing window and the initial/final
/// segment length for `n` episodes.
pub fn window_for(n: usize, fraction: f64) -> usize {
    ((fraction * n as f64).floor() as usize).max(1)
}

/// Trailing moving average with window `w ≥ 1` (see the module doc).
pub fn moving_average(xs: &[f64], w: usize) -> Vec<f64> {
    let w = w.max(1);
    let mut out = Vec::with_capacity(xs.len());
    for i in 0..xs.len() {
        let lo = (i + 1).saturating_sub(w);
        out.push(mean(&xs[lo..=i]));
    }
    out
}

/// Mean over the last `max(1, ⌊fraction·n⌋)` values: final performance.
pub fn final_mean(xs: &[f64], fraction: f64) -> f64 {
    tail_mean(xs, window_for(xs.len(), fraction))
}

/// Mean over the first `max(1, ⌊fraction·n⌋)` values: initial performance.
pub fn initial_mean(xs: &[f64], fraction: f64) -> f64 {
    head_mean(xs, window_for(xs.len(), fraction))
}

/// Mean over the last `k` values (all of them if there are fewer).
pub fn tail_mean(xs: &[f64], k: usize) -> f64 {
    mean(&xs[xs.len() - k.min(xs.len())..])
}

/// Mean over the first `k` values (all of them if there are fewer).
pub fn head_mean(xs: &[f64], k: usize) -> f64 {
    mean(&xs[..k.min(xs.len())])
}

/// Interquartile mean: trims `⌊n/4⌋` values from each end of the sorted
/// values and averages the rest (0 for an empty slice).
pub fn interquartile_mean(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        return 0.0;
    }
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let cut = v.len() / 4;
    mean(&v[cut..v.len() - cut])
}

/// Quantile `p ∈ [0, 1]` of already sorted values (type 7); `None` if empty.
pub fn quantile_sorted(sorted: &[f64], p: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let h = p.clamp(0.0, 1.0) * (n - 1) as f64;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// A run's value as a function of cumulative steps (see "Step curve" in the
/// module doc). Episodes of zero steps share their end with the episode
/// before; the last of them holds the value at that step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepCurve {
    /// Cumulative steps at the end of each episode (non-decreasing).
    pub ends: Vec<u64>,
    /// Value of each episode (e.g. smoothed return).
    pub values: Vec<f64>,
}

impl StepCurve {
    pub fn new(ends: Vec<u64>, values: Vec<f64>) -> StepCurve {
        assert_eq!(ends.len(), values.len(), "one value per episode");
        assert!(!ends.is_empty(), "a step curve needs at least one episode");
        StepCurve { ends, values }
    }

    /// Cumulative steps at which the first episode ended.
    pub fn start(&self) -> u64 {
        self.ends[0]
    }

    /// Total steps of the run.
    pub fn end(&self) -> u64 {
        *self.ends.last().unwrap()
    }

    /// Index of the last episode finished by step `x`, if any.
    fn index_at(&self, x: u64) -> Option<usize> {
        self.ends.partition_point(|&e| e <= x).checked_sub(1)
    }

    /// The value at cumulative step `x` (`None` before the first episode ends).
    pub fn value_at(&self, x: u64) -> Option<f64> {
        self.index_at(x).map(|i| self.values[i])
    }

    /// First cumulative step at which this run's value is ≥ `threshold`
    /// (`None`: never; the run is censored at [`StepCurve::end`]).
    pub fn crossing(&self, threshold: f64) -> Option<u64> {
        self.values
            .iter()
            .position(|&v| v >= threshold)
            .map(|i| self.ends[i])
    }
}

/// A statistic with a bootstrap percentile confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// The statistic on the full samples.
    pub estimate: f64,
    /// Lower end of the interval (quantile `(1 − level)/2`).
    pub low: f64,
    /// Upper end of the interval (quantile `(1 + level)/2`).
    pub high: f64,
    /// Confidence level (0.95).
    pub level: f64,
    /// Resamples drawn.
    pub resamples: usize,
    /// Resamples where the statistic was defined (the interval is over these).
    pub defined: usize,
}

/// Draws `resamples` pairs of index resamples (`n_a` indices into sample A,
/// `n_b` into sample B, with replacement) from `rng`, in a fixed order.
/// The same generator state gives the same resamples.
pub fn bootstrap_indices(
    n_a: usize,
    n_b: usize,
    resamples: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<(Vec<usize>, Vec<usize>)> {
    (0..resamples)
        .map(|_| {
            let a = (0..n_a).map(|_| rng.random_range(0..n_a)).collect();
            let b = (0..n_b).map(|_| rng.random_range(0..n_b)).collect();
            (a, b)
        })
        .collect()
}

/// Percentile interval of `values` at `level` around `estimate`; `None` when
/// no value is defined.
pub fn percentile_interval(estimate: f64, values: &[Option<f64>], level: f64) -> Option<Interval> {
    let mut v: Vec<f64> = values.iter().flatten().copied().collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let alpha = (1.0 - level) / 2.0;
    Some(Interval {
        estimate,
        low: quantile_sorted(&v, alpha)?,
        high: quantile_sorted(&v, 1.0 - alpha)?,
        level,
        resamples: values.len(),
        defined: v.len(),
    })
}

/// Two-sample percentile bootstrap of one statistic: `stat(a, b)` receives
/// index resamples of sample A (`n_a` items) and sample B (`n_b` items) and
/// returns the statistic, or `None` where undefined. The estimate is
/// `stat(0..n_a, 0..n_b)`; `None` if it is undefined or no resample is.
pub fn bootstrap_two_sample(
    n_a: usize,
    n_b: usize,
    resamples: usize,
    level: f64,
    rng: &mut ChaCha8Rng,
    mut stat: impl FnMut(&[usize], &[usize]) -> Option<f64>,
) -> Option<Interval> {
    let all_a: Vec<usize> = (0..n_a).collect();
    let all_b: Vec<usize> = (0..n_b).collect();
    let estimate = stat(&all_a, &all_b)?;
    let values: Vec<Option<f64>> = bootstrap_indices(n_a, n_b, resamples, rng)
        .iter()
        .map(|(a, b)| stat(a, b))
        .collect();
    percentile_interval(estimate, &values, level)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_is_stable() {
        // Reference value of FNV-1a 64 for "a".
        assert_eq!(fnv1a("a"), 0xaf63_dc4c_8601_ec8c);
    }

    /// The formula `cadent sweep` and `cadent tune` used before they shared
    /// this module (kept verbatim as the reference).
    fn old_orchestrate_mean_se(xs: &[f64]) -> (f64, f64) {
        let n = xs.len() as f64;
        let m = xs.iter().sum::<f64>() / n;
        if xs.len() < 2 {
            return (m, 0.0);
        }
        let var = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
        (m, (var / n).sqrt())
    }

    #[test]
    fn of_by_variance_is_bit_identical_to_the_old_orchestrate_formula() {
        use rand::SeedableRng;
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut differs_from_of = 0;
        for _ in 0..20_000 {
            let n = rng.random_range(1..8);
            let xs: Vec<f64> = (0..n).map(|_| rng.random_range(-100.0..100.0)).collect();
            let a = MeanSe::of_by_variance(&xs);
            let (m, se) = old_orchestrate_mean_se(&xs);
            assert_eq!(
                (a.mean.to_bits(), a.se.to_bits()),
                (m.to_bits(), se.to_bits())
            );
            let b = MeanSe::of(&xs);
            assert_eq!(a.mean.to_bits(), b.mean.to_bits());
            differs_from_of += (a.se != b.se) as usize;
        }
        // Why there are two roundings: they do differ in the last bits.
        assert!(differs_from_of > 0);
        let x = [-0.6900000000000261, -0.10000000000000142];
        assert_ne!(MeanSe::of(&x).se, MeanSe::of_by_variance(&x).se);
    }
}
