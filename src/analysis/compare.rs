//! Method M against baseline B over bootstrap resamples of the seeds: the
//! sample-efficiency ratio and the standard transfer metrics (`docs/METHODS.md`
//! §7; Taylor & Stone 2009).
//!
//! - **Sample-efficiency ratio** of M against B:
//!   `steps_to_threshold(M) / steps_to_threshold(B)`; `< 1` means M needs fewer
//!   samples, "fewer samples" = `1 − ratio`. Its 95% interval: the seeds of M
//!   and of B are resampled with replacement (independently), the mean curves
//!   and crossings recomputed, and a censored curve counts at its end (the
//!   number of resamples where M, B or both were censored is reported;
//!   resamples where both are censored have no ratio and are left out).
//! - **Jumpstart** = initial(M) − initial(B), of the greedy return before
//!   any training when both were evaluated greedily (`learning.eval_every`),
//!   else of the training return's initial segment; **asymptotic gain** =
//!   final(M) − final(B); **steps-per-episode reduction** =
//!   `1 − final_steps(M) / final_steps(B)`; all with intervals from the same
//!   resamples. The transfer metrics are reported for every method against
//!   the reference (`no_transfer`), and every metric for the proposed method
//!   (`cadent`) against every other method (`pairs`).
//! - **Generator.** Each comparison has its own `ChaCha8Rng`, seeded with
//!   `bootstrap_seed` XOR a 64-bit FNV-1a hash of `env/method/baseline`, so a
//!   comparison's interval does not depend on which other methods are present,
//!   nor on the number of threads the comparisons run on (rayon).

use super::aggregate::{Prepared, StatsConfig};
use super::stats::{self, fnv1a, Interval};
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
    /// `steps_to_threshold(M) / steps_to_threshold(B)`.
    pub sample_efficiency_ratio: Option<Interval>,
    /// `1 − ratio`: share of samples M saves.
    pub fewer_samples: Option<Interval>,
    /// On the full data: M / B never reached the threshold (the ratio is
    /// then a bound, not a value).
    pub method_censored: bool,
    pub baseline_censored: bool,
    /// Resamples in which M / B / both never reached the threshold.
    pub resamples_method_censored: usize,
    pub resamples_baseline_censored: usize,
    pub resamples_both_censored: usize,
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
    threshold: Option<f64>,
    cfg: &StatsConfig,
) -> Vec<Comparison> {
    pairs(prepared)
        .par_iter()
        .map(|(m, b)| compare(env, m, b, threshold, cfg))
        .collect()
}

/// The ratio of a comparison on the full data and over the resamples.
struct RatioStats {
    /// On the full data: (ratio, method censored, baseline censored).
    full: Option<(Option<f64>, bool, bool)>,
    /// Per resample (`None` where undefined).
    ratios: Vec<Option<f64>>,
    censored_method: usize,
    censored_baseline: usize,
    censored_both: usize,
}

fn ratio_stats(
    m: &Prepared,
    b: &Prepared,
    threshold: Option<f64>,
    resamples: &[(Vec<usize>, Vec<usize>)],
) -> RatioStats {
    let all_m: Vec<usize> = (0..m.runs.len()).collect();
    let all_b: Vec<usize> = (0..b.runs.len()).collect();
    // Per resample: (ratio, method censored, baseline censored).
    let crossing_ratio = |im: &[usize], ib: &[usize]| -> Option<(Option<f64>, bool, bool)> {
        let t = threshold?;
        let cm = stats::mean_crossing(&m.select(im), t)?;
        let cb = stats::mean_crossing(&b.select(ib), t)?;
        let ratio = if cm.is_censored() && cb.is_censored() || cb.steps() == 0 {
            None
        } else {
            Some(cm.steps() as f64 / cb.steps() as f64)
        };
        Some((ratio, cm.is_censored(), cb.is_censored()))
    };
    let mut out = RatioStats {
        full: crossing_ratio(&all_m, &all_b),
        ratios: Vec::with_capacity(resamples.len()),
        censored_method: 0,
        censored_baseline: 0,
        censored_both: 0,
    };
    for (im, ib) in resamples {
        match crossing_ratio(im, ib) {
            Some((r, a, c)) => {
                out.censored_method += a as usize;
                out.censored_baseline += c as usize;
                out.censored_both += (a && c) as usize;
                out.ratios.push(r);
            }
            None => out.ratios.push(None),
        }
    }
    out
}

/// All metrics of M against B with one shared set of bootstrap resamples.
pub(super) fn compare(
    env: &str,
    m: &Prepared,
    b: &Prepared,
    threshold: Option<f64>,
    cfg: &StatsConfig,
) -> Comparison {
    let seed = cfg.bootstrap_seed ^ fnv1a(&format!("{env}/{}/{}", m.name, b.name));
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (nm, nb) = (m.runs.len(), b.runs.len());
    let resamples = stats::bootstrap_indices(nm, nb, cfg.bootstrap_resamples, &mut rng);
    let all_m: Vec<usize> = (0..nm).collect();
    let all_b: Vec<usize> = (0..nb).collect();

    let r = ratio_stats(m, b, threshold, &resamples);
    let level = cfg.confidence_level;
    let ratio_est = r.full.and_then(|(r, _, _)| r);
    let sample_efficiency_ratio =
        ratio_est.and_then(|e| stats::percentile_interval(e, &r.ratios, level));
    let fewer: Vec<Option<f64>> = r.ratios.iter().map(|r| r.map(|r| 1.0 - r)).collect();
    let fewer_samples = ratio_est.and_then(|e| stats::percentile_interval(1.0 - e, &fewer, level));

    let interval = |f: PairStatistic| -> Option<Interval> {
        let est = f(&all_m, &all_b)?;
        let values: Vec<Option<f64>> = resamples.iter().map(|(im, ib)| f(im, ib)).collect();
        stats::percentile_interval(est, &values, level)
    };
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

    Comparison {
        method: m.name.clone(),
        baseline: b.name.clone(),
        resamples: resamples.len(),
        sample_efficiency_ratio,
        fewer_samples,
        method_censored: r.full.is_some_and(|(_, a, _)| a),
        baseline_censored: r.full.is_some_and(|(_, _, c)| c),
        resamples_method_censored: r.censored_method,
        resamples_baseline_censored: r.censored_baseline,
        resamples_both_censored: r.censored_both,
        steps_per_episode_reduction,
        jumpstart,
        jumpstart_greedy: greedy.is_some(),
        asymptotic_gain,
    }
}
