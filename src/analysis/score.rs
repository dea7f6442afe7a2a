//! A score that needs no threshold, and the statistics Agarwal et al. (2021,
//! "Deep RL at the edge of the statistical precipice") recommend for few
//! runs: interquartile means with stratified bootstrap intervals, the
//! probability of improvement, and performance profiles.
//!
//! # Definitions
//!
//! - **Normalized score** of a run up to a horizon `H` (cumulative steps):
//!   the area under its return-against-cumulative-steps curve over `[0, H]`,
//!   divided by `H`, with each episode's return scaled to `[0, 1]` between
//!   the environment's declared lowest and highest episode returns
//!   (`[evaluation] return_min`, `return_max`) and clipped. Episode `i`
//!   covers the steps `(e_{i−1}, e_i]` (`e` the cumulative steps at its end),
//!   so a long episode weighs by its length: the score is the mean normalized
//!   return per environment step spent, the sample-efficiency reading of
//!   "area under the curve". 1 = the best return the rewards allow from the
//!   first step; 0 = the worst throughout.
//! - **IQM**: [`super::stats::interquartile_mean`] of the runs' scores.
//! - **Stratified bootstrap**: runs are resampled with replacement within
//!   each stratum (a method in one environment), keeping each stratum's size.
//! - **Probability of improvement** `P(X > Y)`: the Mann–Whitney statistic
//!   `(1/(n m)) Σᵢ Σⱼ [xᵢ > yⱼ] + ½[xᵢ = yⱼ]` over the runs of X and Y; across
//!   environments, the mean of the per-environment values (Agarwal et al.).
//! - **Performance profile**: the share of runs whose score is above `τ`,
//!   for `τ` in `[0, 1]`.

use super::stats::{self, Interval};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// The normalized score of a run (see the module doc): `ends` are the
/// cumulative steps at the end of each episode, `returns` the episodes'
/// extrinsic returns. `None` when `horizon` is 0 or `max ≤ min`. A run that
/// stops before `horizon` counts as 0 for the steps it did not take.
pub fn normalized_score(
    ends: &[u64],
    returns: &[f64],
    horizon: u64,
    (min, max): (f64, f64),
) -> Option<f64> {
    if horizon == 0 || !(min.is_finite() && max.is_finite() && min < max) {
        return None;
    }
    let mut area = 0.0;
    let mut start = 0u64;
    for (&end, &r) in ends.iter().zip(returns) {
        if start >= horizon {
            break;
        }
        let len = end.min(horizon).saturating_sub(start);
        let v = ((r - min) / (max - min)).clamp(0.0, 1.0);
        area += len as f64 * v;
        start = end;
    }
    Some(area / horizon as f64)
}

/// `P(X > Y)` over the runs `x` and `y` (ties count ½); `None` if either is empty.
pub fn probability_of_improvement(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.is_empty() || y.is_empty() {
        return None;
    }
    let mut wins = 0.0;
    for &a in x {
        for &b in y {
            if a > b {
                wins += 1.0;
            } else if a == b {
                wins += 0.5;
            }
        }
    }
    Some(wins / (x.len() * y.len()) as f64)
}

/// Indices of a stratified resample: one resample of each stratum's `sizes[k]` runs.
pub fn stratified_indices(sizes: &[usize], rng: &mut ChaCha8Rng) -> Vec<Vec<usize>> {
    sizes
        .iter()
        .map(|&n| (0..n).map(|_| rng.random_range(0..n)).collect())
        .collect()
}

/// The values of `strata` at the indices of a resample.
fn pick<'a>(strata: &'a [&'a [f64]], idx: &[Vec<usize>]) -> Vec<Vec<f64>> {
    strata
        .iter()
        .zip(idx)
        .map(|(s, i)| i.iter().map(|&k| s[k]).collect())
        .collect()
}

/// A statistic of stratified samples with its percentile bootstrap
/// interval: `stat` gets one slice of values per stratum; every resample
/// redraws every stratum. `None` if the statistic is undefined on the data.
pub fn stratified_bootstrap(
    strata: &[&[f64]],
    resamples: usize,
    level: f64,
    rng: &mut ChaCha8Rng,
    stat: impl Fn(&[Vec<f64>]) -> Option<f64>,
) -> Option<Interval> {
    let full: Vec<Vec<f64>> = strata.iter().map(|s| s.to_vec()).collect();
    let estimate = stat(&full)?;
    let sizes: Vec<usize> = strata.iter().map(|s| s.len()).collect();
    let values: Vec<Option<f64>> = (0..resamples)
        .map(|_| {
            let idx = stratified_indices(&sizes, rng);
            stat(&pick(strata, &idx))
        })
        .collect();
    stats::percentile_interval(estimate, &values, level)
}

/// The IQM of all the values of the strata together.
pub fn pooled_iqm(strata: &[Vec<f64>]) -> Option<f64> {
    let all: Vec<f64> = strata.iter().flatten().copied().collect();
    (!all.is_empty()).then(|| stats::interquartile_mean(&all))
}

/// The mean over environments of `P(X_e > Y_e)`: `pairs` alternate the
/// strata of X and Y per environment (`[x_0, y_0, x_1, y_1, …]`).
pub fn mean_probability_of_improvement(pairs: &[Vec<f64>]) -> Option<f64> {
    let per_env: Option<Vec<f64>> = pairs
        .chunks(2)
        .map(|p| probability_of_improvement(&p[0], &p[1]))
        .collect();
    let per_env = per_env?;
    (!per_env.is_empty()).then(|| stats::mean(&per_env))
}

/// The share of `scores` above each `tau` (a performance profile).
pub fn profile(scores: &[f64], taus: &[f64]) -> Vec<f64> {
    let n = scores.len().max(1) as f64;
    taus.iter()
        .map(|&t| scores.iter().filter(|&&s| s > t).count() as f64 / n)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn score_is_the_step_weighted_normalized_return() {
        // Episodes of 10, 30, 60 steps with returns -10, 0, 10 on [-10, 10]:
        // normalized 0, 0.5, 1; to H = 100: (10·0 + 30·0.5 + 60·1)/100.
        let ends = [10, 40, 100];
        let r = [-10.0, 0.0, 10.0];
        assert!((normalized_score(&ends, &r, 100, (-10.0, 10.0)).unwrap() - 0.75).abs() < 1e-12);
        // To H = 70 the last episode counts for 30 steps: (15 + 30)/70.
        let s70 = normalized_score(&ends, &r, 70, (-10.0, 10.0)).unwrap();
        assert!((s70 - 45.0 / 70.0).abs() < 1e-12);
        // Returns outside the declared range are clipped.
        assert_eq!(normalized_score(&[5], &[99.0], 5, (0.0, 1.0)), Some(1.0));
        assert_eq!(normalized_score(&[5], &[1.0], 0, (0.0, 1.0)), None);
        assert_eq!(normalized_score(&[5], &[1.0], 5, (1.0, 1.0)), None);
    }

    #[test]
    fn probability_of_improvement_counts_ties_half() {
        // Pairs: (3>1)(3>2)(3=3) (1=1)(1<2)(1<3): 2 + 0.5 + 0.5 of 6.
        let p = probability_of_improvement(&[3.0, 1.0], &[1.0, 2.0, 3.0]).unwrap();
        assert!((p - 3.0 / 6.0).abs() < 1e-15);
        assert_eq!(probability_of_improvement(&[2.0], &[1.0]), Some(1.0));
        assert_eq!(probability_of_improvement(&[], &[1.0]), None);
        let m = mean_probability_of_improvement(&[vec![2.0], vec![1.0], vec![0.0], vec![1.0]]);
        assert_eq!(m, Some(0.5));
    }

    #[test]
    fn stratified_bootstrap_keeps_strata_apart_and_is_reproducible() {
        let a = [1.0, 1.0, 1.0];
        let b = [5.0, 5.0];
        let run = |seed| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            stratified_bootstrap(&[&a, &b], 200, 0.95, &mut rng, |s| {
                // Each stratum keeps its size and its own values.
                assert_eq!((s[0].len(), s[1].len()), (3, 2));
                assert!(s[0].iter().all(|&x| x == 1.0) && s[1].iter().all(|&x| x == 5.0));
                pooled_iqm(s)
            })
        };
        let i = run(3).unwrap();
        assert_eq!(i, run(3).unwrap());
        // Pooled IQM of [1,1,1,5,5]: trim 1 each end -> mean(1,1,5).
        assert!((i.estimate - 7.0 / 3.0).abs() < 1e-12);
        assert_eq!(i.defined, 200);
    }

    #[test]
    fn profile_is_the_share_above_each_level() {
        assert_eq!(
            profile(&[0.1, 0.5, 0.9, 0.5], &[0.0, 0.5, 0.95]),
            [1.0, 0.25, 0.0]
        );
    }
}
