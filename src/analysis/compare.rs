//! Method M against baseline B over bootstrap resamples of the seeds: the
//! censored sample-efficiency comparison, the probability of improvement,
//! and the standard transfer metrics (`docs/METHODS.md` §7; Taylor & Stone
//! 2009).
//!
//! - **RMST ratio** of M against B: `RMST_M(H) / RMST_B(H)`, the restricted
//!   mean steps spent below the threshold up to the environment's horizon `H`
//!   ([`super::survival`]); `< 1` means M needs fewer samples, "fewer
//!   samples" = `1 − ratio`. Defined whether or not the runs reached the
//!   threshold: a run that never did counts `H`.
//! - **Median ratio**: `median_M / median_B` of the Kaplan–Meier medians,
//!   where both are defined; its interval is over the resamples where both are
//!   (their number is in `defined`).
//! - Both intervals: the seeds of M and of B are resampled with replacement
//!   (independently), and every resample refits both Kaplan–Meier estimates,
//!   so censoring is handled inside each resample.
//! - **Probability of improvement** `P(M > B)` of the normalized scores
//!   ([`super::score`]), with an interval from the same resamples.
//! - **Jumpstart** = initial(M) − initial(B), of the greedy return before
//!   any training when both were evaluated greedily (`learning.eval_every`),
//!   else of the training return's initial segment; **asymptotic gain** =
//!   final(M) − final(B); **steps-per-episode reduction** =
//!   `1 − final_steps(M) / final_steps(B)`; all with intervals from the same
//!   resamples. The transfer metrics are reported for every method against
//!   the reference (`no_transfer`), and every metric for the proposed method
//!   (`cadent`) and its extensions against every other method (`pairs`).
//! - **Generator.** Each comparison has its own `ChaCha8Rng`, seeded with
//!   `bootstrap_seed` XOR a 64-bit FNV-1a hash of `env/method/baseline`, so a
//!   comparison's interval does not depend on which other methods are present,
//!   nor on the number of threads the comparisons run on (rayon).

use super::options::StatsConfig;
use super::prepared::Prepared;
use super::score;
use super::stats::{self, fnv1a, Interval};
use super::survival::KaplanMeier;
use crate::method::table::{self as methods, Role};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Method M against baseline B, over bootstrap resamples of the seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    pub method: String,
    pub baseline: String,
    /// Bootstrap resamples drawn.
    pub resamples: usize,
    /// `RMST_M(H) / RMST_B(H)` (`None` without a threshold).
    pub rmst_ratio: Option<Interval>,
    /// `1 − rmst_ratio`: the share of samples M saves.
    pub fewer_samples: Option<Interval>,
    /// `median_M / median_B` where both Kaplan–Meier medians are defined.
    pub median_ratio: Option<Interval>,
    /// Seeds of M / of B that reached the threshold, of how many.
    pub method_reached: (usize, usize),
    pub baseline_reached: (usize, usize),
    /// `P(M > B)` of the normalized scores (`None` without a return range).
    pub probability_of_improvement: Option<Interval>,
    /// `1 − final_steps(M) / final_steps(B)`.
    pub steps_per_episode_reduction: Option<Interval>,
    /// `initial(M) − initial(B)`: of the greedy return before any training
    /// when both methods were evaluated greedily ([`Comparison::jumpstart_greedy`]),
    /// else of the mean training return over the first episodes.
    pub jumpstart: Option<Interval>,
    /// The jumpstart compares greedy evaluations before training (the
    /// training return cannot show one while ε ≈ 1).
    #[serde(default)]
    pub jumpstart_greedy: bool,
    /// `final(M) − final(B)`.
    pub asymptotic_gain: Option<Interval>,
}

impl Comparison {
    /// `k/n` of M and of B, e.g. `10/10 vs 3/10`.
    pub fn reached_text(&self) -> String {
        format!(
            "{}/{} vs {}/{}",
            self.method_reached.0,
            self.method_reached.1,
            self.baseline_reached.0,
            self.baseline_reached.1
        )
    }
}

fn mean_of(xs: &[f64], idx: &[usize]) -> f64 {
    idx.iter().map(|&i| xs[i]).sum::<f64>() / idx.len() as f64
}

/// A statistic of index resamples of two methods' seeds.
type PairStatistic<'a> = &'a dyn Fn(&[usize], &[usize]) -> Option<f64>;

/// The pairs compared, in order: each method the claims are about (the
/// proposed method, then its extensions) against every other method, then
/// every other method against the reference.
pub(super) fn pairs(prepared: &[Prepared]) -> Vec<(&Prepared, &Prepared)> {
    let reference = methods::role_name(Role::Reference);
    let subject = |p: &Prepared| methods::info(&p.name).is_some_and(|m| m.is_claim_subject());
    let mut pairs = Vec::new();
    for c in prepared.iter().filter(|p| subject(p)) {
        for p in prepared.iter().filter(|p| p.name != c.name) {
            pairs.push((c, p));
        }
    }
    if let Some(nt) = prepared.iter().find(|p| p.name == reference) {
        for p in prepared
            .iter()
            .filter(|p| p.name != reference && !subject(p))
        {
            pairs.push((p, nt));
        }
    }
    pairs
}

/// Every comparison of [`pairs`], in parallel: each has its own generator,
/// so the result does not depend on the number of threads (collect keeps the
/// order).
pub(super) fn compare_all(
    env: &str,
    prepared: &[Prepared],
    horizon: u64,
    cfg: &StatsConfig,
) -> Vec<Comparison> {
    pairs(prepared)
        .par_iter()
        .map(|(m, b)| compare(env, m, b, horizon, cfg))
        .collect()
}

/// All metrics of M against B with one shared set of bootstrap resamples;
/// `horizon` is the environment's `H`.
pub(super) fn compare(
    env: &str,
    m: &Prepared,
    b: &Prepared,
    horizon: u64,
    cfg: &StatsConfig,
) -> Comparison {
    let seed = cfg.bootstrap_seed ^ fnv1a(&format!("{env}/{}/{}", m.name, b.name));
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (nm, nb) = (m.runs.len(), b.runs.len());
    let resamples = stats::bootstrap_indices(nm, nb, cfg.bootstrap_resamples, &mut rng);
    let all_m: Vec<usize> = (0..nm).collect();
    let all_b: Vec<usize> = (0..nb).collect();
    let level = cfg.confidence_level;
    let interval = |f: PairStatistic| -> Option<Interval> {
        let est = f(&all_m, &all_b)?;
        let values: Vec<Option<f64>> = resamples.iter().map(|(im, ib)| f(im, ib)).collect();
        stats::percentile_interval(est, &values, level)
    };
    let thresholded = !m.observations.is_empty() && !b.observations.is_empty();
    let km = |p: &Prepared, idx: &[usize]| KaplanMeier::fit(&p.observations_at(idx));
    let rmst_ratio = |im: &[usize], ib: &[usize]| -> Option<f64> {
        if !thresholded {
            return None;
        }
        let d = km(b, ib).rmst(horizon);
        (d > 0.0).then(|| km(m, im).rmst(horizon) / d)
    };
    let median_ratio = |im: &[usize], ib: &[usize]| -> Option<f64> {
        if !thresholded {
            return None;
        }
        let (x, y) = (km(m, im).median()?, km(b, ib).median()?);
        (y > 0).then(|| x as f64 / y as f64)
    };
    let rmst = interval(&rmst_ratio);
    let fewer_samples = interval(&|im, ib| rmst_ratio(im, ib).map(|r| 1.0 - r));
    let scored = !m.scores.is_empty() && !b.scores.is_empty();
    let probability_of_improvement = interval(&|im, ib| {
        scored
            .then(|| score::probability_of_improvement(&m.scores_at(im), &b.scores_at(ib)))
            .flatten()
    });
    let steps_per_episode_reduction = interval(&|im, ib| {
        let d = mean_of(&b.final_steps, ib);
        (d > 0.0).then(|| 1.0 - mean_of(&m.final_steps, im) / d)
    });
    let greedy = m.greedy_initial.as_ref().zip(b.greedy_initial.as_ref());
    let jumpstart = match greedy {
        Some((gm, gb)) => interval(&|im, ib| Some(mean_of(gm, im) - mean_of(gb, ib))),
        None => interval(&|im, ib| Some(mean_of(&m.initial, im) - mean_of(&b.initial, ib))),
    };
    let asymptotic_gain =
        interval(&|im, ib| Some(mean_of(&m.final_return, im) - mean_of(&b.final_return, ib)));
    let reached = |p: &Prepared| {
        (
            p.observations.iter().filter(|o| o.reached).count(),
            p.observations.len(),
        )
    };
    Comparison {
        method: m.name.clone(),
        baseline: b.name.clone(),
        resamples: resamples.len(),
        rmst_ratio: rmst,
        fewer_samples,
        median_ratio: interval(&median_ratio),
        method_reached: reached(m),
        baseline_reached: reached(b),
        probability_of_improvement,
        steps_per_episode_reduction,
        jumpstart,
        jumpstart_greedy: greedy.is_some(),
        asymptotic_gain,
    }
}
