//! Per-environment aggregation: curves (mean ± standard error over seeds per
//! episode and on a common cumulative-steps grid), final performance,
//! thresholds, standard transfer metrics, the sample-efficiency ratio of one
//! method against another with a bootstrap confidence interval over seeds,
//! and the paper's claims checked against the measurements.
//!
//! The primitives and their exact definitions are in [`super::stats`]. What
//! this module adds:
//!
//! - **Episodes used.** Seeds of one method normally have the same episode
//!   budget; if they do not, only the first `min` episodes of every seed are
//!   used, with a warning.
//! - **Smoothing.** Each run's return (and steps, and trust) is smoothed with
//!   a trailing moving average over `w = max(1, ⌊smoothing_fraction · n⌋)`
//!   episodes, `n` the largest episode count in the environment (default 10%);
//!   `w` is stated in every figure title and in `summary.md`.
//! - **Initial / final performance** of a run: mean raw return over its
//!   first / last `max(1, ⌊segment_fraction · n⌋)` episodes (default 10%). For
//!   a method, the mean over seeds (± standard error) and the interquartile
//!   mean over seeds. Equal to the mean over the first/last episodes of the
//!   mean-over-seeds curve.
//! - **Threshold.** On a normalized scale between the worst initial
//!   performance `L` (lowest over methods) and the best final performance `H`
//!   (highest over methods): `T = L + threshold_fraction · (H − L)` (default
//!   80%), so it is meaningful for returns of either sign. Undefined when
//!   `H ≤ L`. All methods present in the environment take part in `L` and `H`.
//! - **Steps to threshold** of a method: the first cumulative step at which
//!   the mean over seeds of the smoothed-return step curves reaches `T`
//!   ([`super::stats::mean_crossing`]), censored at the end of the common
//!   domain if never. **Episodes to threshold** (Taylor & Stone's "time to
//!   threshold" in episodes): first episode at which the mean smoothed return
//!   reaches `T`.
//! - **Sample-efficiency ratio** of method M against baseline B:
//!   `steps_to_threshold(M) / steps_to_threshold(B)`; `< 1` means M needs fewer
//!   samples, "fewer samples" = `1 − ratio`. Its 95% interval: the seeds of M
//!   and of B are resampled with replacement (independently), the mean curves
//!   and crossings recomputed, and a censored curve counts at its end (the
//!   number of resamples where M, B or both were censored is reported;
//!   resamples where both are censored have no ratio and are left out).
//! - **Jumpstart** = initial(M) − initial(B); **asymptotic gain** =
//!   final(M) − final(B); **steps-per-episode reduction** =
//!   `1 − final_steps(M) / final_steps(B)`; all with intervals from the same
//!   resamples. The transfer metrics are reported for every method against
//!   `no_transfer`, and every metric for `cadent` against every other method.
//! - **Generator.** Each comparison has its own `ChaCha8Rng`, seeded with
//!   `bootstrap_seed` XOR a 64-bit FNV-1a hash of `env/method/baseline`, so a
//!   comparison's interval does not depend on which other methods are present,
//!   nor on the number of threads the comparisons run on (rayon).
//! - **Q out of range.** Runs whose manifest sets `q_out_of_range` stay in
//!   the statistics (dropping them would flatter the method) and are listed
//!   per method, in the warnings, and in the notes of every claim that
//!   involves the method; figure legends mark them.

use super::results::{EnvResults, RunData, TeacherInfo};
use super::stats::{self, Crossing, Interval, MeanSe, StepCurve};
use crate::error::{Error, Result};
use crate::method::table::{self as methods, MethodInfo, Role, METHODS};
use crate::method::Ablates;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// How statistics are computed (all documented in the module doc). Written
/// into every `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StatsConfig {
    /// Smoothing window as a fraction of the episodes, in (0, 1]; at least one episode.
    pub smoothing_fraction: f64,
    /// Length of the initial and final segments as a fraction of the episodes, in (0, 1].
    pub segment_fraction: f64,
    /// Threshold position between worst initial and best final performance, in (0, 1].
    pub threshold_fraction: f64,
    /// Bootstrap resamples per comparison, in [1, 1000000].
    pub bootstrap_resamples: usize,
    /// Seed of the bootstrap generators (ChaCha8).
    pub bootstrap_seed: u64,
    /// Confidence level of the intervals, in (0, 1).
    pub confidence_level: f64,
    /// Points of the common cumulative-steps grid of the curves, in [2, 100000].
    pub grid_points: usize,
}

impl Default for StatsConfig {
    fn default() -> Self {
        StatsConfig {
            smoothing_fraction: 0.1,
            segment_fraction: 0.1,
            threshold_fraction: 0.8,
            bootstrap_resamples: 2000,
            bootstrap_seed: 0,
            confidence_level: 0.95,
            grid_points: 200,
        }
    }
}

impl StatsConfig {
    /// Checks every value; errors name the option and its allowed range.
    pub fn validate(&self) -> Result<()> {
        let frac = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 && v <= 1.0 {
                Ok(())
            } else {
                Err(Error::Input(format!(
                    "statistics option `{name}`: {v} is out of range: must be in (0, 1]"
                )))
            }
        };
        frac("smoothing_fraction", self.smoothing_fraction)?;
        frac("segment_fraction", self.segment_fraction)?;
        frac("threshold_fraction", self.threshold_fraction)?;
        if !(self.confidence_level.is_finite()
            && self.confidence_level > 0.0
            && self.confidence_level < 1.0)
        {
            return Err(Error::Input(format!(
                "statistics option `confidence_level`: {} is out of range: must be in (0, 1)",
                self.confidence_level
            )));
        }
        if !(1..=1_000_000).contains(&self.bootstrap_resamples) {
            return Err(Error::Input(format!(
                "statistics option `bootstrap_resamples`: {} is out of range: must be an integer in [1, 1000000]",
                self.bootstrap_resamples
            )));
        }
        if !(2..=100_000).contains(&self.grid_points) {
            return Err(Error::Input(format!(
                "statistics option `grid_points`: {} is out of range: must be an integer in [2, 100000]",
                self.grid_points
            )));
        }
        Ok(())
    }
}

/// Mean ± standard error over seeds per episode (and smoothed), and on the
/// environment's cumulative-steps grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodCurves {
    /// Raw extrinsic return per episode: mean over seeds.
    pub return_mean: Vec<f64>,
    pub return_se: Vec<f64>,
    /// Smoothed return per episode: mean over seeds of each seed's moving average.
    pub return_smoothed_mean: Vec<f64>,
    pub return_smoothed_se: Vec<f64>,
    /// Steps per episode (raw and smoothed).
    pub steps_mean: Vec<f64>,
    pub steps_se: Vec<f64>,
    pub steps_smoothed_mean: Vec<f64>,
    pub steps_smoothed_se: Vec<f64>,
    /// Share of seeds that succeeded, per episode.
    pub success_mean: Vec<f64>,
    /// Smoothed mean trust ω per episode (gated methods only).
    pub trust_smoothed_mean: Option<Vec<f64>>,
    pub trust_smoothed_se: Option<Vec<f64>>,
    /// Smoothed return on [`EnvSummary::grid`]; `null` where not every seed has data.
    pub grid_return_smoothed_mean: Vec<Option<f64>>,
    pub grid_return_smoothed_se: Vec<Option<f64>>,
}

/// Everything measured for one method in one environment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodSummary {
    pub method: String,
    /// Legend label.
    pub display: String,
    pub seeds: Vec<u64>,
    /// Episodes used per seed.
    pub episodes: usize,
    /// Episodes in the initial and final segments.
    pub segment_episodes: usize,
    /// Total environment steps per seed.
    pub total_steps: MeanSe,
    pub initial_return: MeanSe,
    pub final_return: MeanSe,
    /// Interquartile mean of the seeds' final returns.
    pub final_return_iqm: f64,
    pub final_steps: MeanSe,
    pub final_success: MeanSe,
    /// Final mean trust ω (gated methods).
    pub final_trust: Option<MeanSe>,
    /// First episode at which the mean smoothed return reaches the threshold.
    pub episodes_to_threshold: Option<usize>,
    /// Where the mean smoothed-return step curve reaches the threshold.
    pub steps_to_threshold: Option<Crossing>,
    /// The same for each seed on its own (in `seeds` order).
    pub seed_steps_to_threshold: Vec<Crossing>,
    /// Seeds whose manifest flags the Q-table as out of range.
    pub q_out_of_range_seeds: Vec<u64>,
    /// Seeds without a manifest (nothing known about their Q-table).
    pub seeds_without_manifest: Vec<u64>,
    /// Largest |Q| over seeds (from the manifests).
    pub q_max_abs: Option<f64>,
    /// Smallest / largest Q-value over seeds, and the range the rewards allow.
    pub q_min: Option<f64>,
    pub q_max: Option<f64>,
    pub q_allowed: Option<(f64, f64)>,
    /// Share of updates with ω < 0.5 (from the manifests).
    pub teacher_dominated_share: Option<MeanSe>,
    pub curves: MethodCurves,
}

impl MethodSummary {
    /// Legend label with the out-of-range flag when a seed is flagged.
    pub fn legend_label(&self) -> String {
        if self.q_out_of_range_seeds.is_empty() {
            self.display.clone()
        } else {
            format!(
                "{} [Q out of range: {}/{} seeds]",
                self.display,
                self.q_out_of_range_seeds.len(),
                self.seeds.len()
            )
        }
    }
}

/// The threshold level and where it came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Threshold {
    pub fraction: f64,
    /// Worst initial performance and its method.
    pub low: f64,
    pub low_method: String,
    /// Best final performance and its method.
    pub high: f64,
    pub high_method: String,
    /// `low + fraction·(high − low)`; `null` when `high ≤ low`.
    pub value: Option<f64>,
}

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
    /// `initial(M) − initial(B)`.
    pub jumpstart: Option<Interval>,
    /// `final(M) − final(B)`.
    pub asymptotic_gain: Option<Interval>,
}

/// The outcome of checking a claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The interval lies above the claimed range.
    SupportedLarger,
    /// The interval overlaps the claimed range (or is above 0 for a
    /// directional claim) and excludes no effect.
    Supported,
    /// A clear effect in the claimed direction, but smaller than claimed.
    Smaller,
    /// The interval includes no effect and overlaps the claimed range.
    Inconclusive,
    /// The interval includes no effect and lies below the claimed range.
    NotSupported,
    /// A clear effect in the opposite direction.
    Contradicted,
    /// The metric could not be computed (see the note).
    NotMeasurable,
}

impl Verdict {
    /// Plain words for tables.
    pub fn text(self) -> &'static str {
        match self {
            Verdict::SupportedLarger => "supported (larger than claimed)",
            Verdict::Supported => "supported",
            Verdict::Smaller => "partly: a real effect, smaller than claimed",
            Verdict::Inconclusive => "inconclusive: the interval includes no effect",
            Verdict::NotSupported => "not supported: no clear effect",
            Verdict::Contradicted => "contradicted: the opposite holds",
            Verdict::NotMeasurable => "not measurable",
        }
    }

    /// The verdict for a measured interval against a claimed range
    /// `[lo, hi]` of a quantity that is positive when the claim's direction
    /// holds, or against "> 0" when `claimed` is `None`.
    pub fn judge(measured: &Interval, claimed: Option<(f64, f64)>) -> Verdict {
        let (l, h) = (measured.low, measured.high);
        if h < 0.0 {
            return Verdict::Contradicted;
        }
        match claimed {
            None => {
                if l > 0.0 {
                    Verdict::Supported
                } else {
                    Verdict::Inconclusive
                }
            }
            Some((clo, chi)) => {
                if l > chi {
                    Verdict::SupportedLarger
                } else if h >= clo {
                    if l > 0.0 {
                        Verdict::Supported
                    } else {
                        Verdict::Inconclusive
                    }
                } else if l > 0.0 {
                    Verdict::Smaller
                } else {
                    Verdict::NotSupported
                }
            }
        }
    }
}

/// Unit of a claim's metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClaimUnit {
    /// A share (0.4 = 40%).
    Share,
    /// Return units of the environment.
    Return,
}

/// One claim of the paper (or SPEC §4) beside the measured value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClaimCheck {
    /// The claim in the paper's words.
    pub claim: String,
    /// Where it is made.
    pub source: String,
    pub method: String,
    pub baseline: String,
    /// What is measured (positive = the claim's direction).
    pub metric: String,
    /// Unit of `claimed` and `measured`.
    pub unit: ClaimUnit,
    /// Claimed range of the metric, if the claim gives one.
    pub claimed: Option<(f64, f64)>,
    pub measured: Option<Interval>,
    pub verdict: Verdict,
    /// Censoring, flagged Q-tables, too few seeds, or why it is not measurable.
    pub notes: Vec<String>,
}

/// Everything measured in one environment: the content of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvSummary {
    pub env: String,
    /// Crate version that computed it.
    pub cadent_version: String,
    pub config: StatsConfig,
    /// Smoothing window in episodes.
    pub smoothing_window: usize,
    pub threshold: Threshold,
    /// From `teacher.json`, when it is beside the runs.
    pub teacher: Option<TeacherInfo>,
    /// `dfa.dot` found beside the runs.
    pub dfa_present: bool,
    pub warnings: Vec<String>,
    pub claims: Vec<ClaimCheck>,
    pub comparisons: Vec<Comparison>,
    pub methods: Vec<MethodSummary>,
    /// Cumulative steps of the grid the `grid_*` curves are sampled on.
    pub grid: Vec<u64>,
}

impl EnvSummary {
    pub fn method(&self, name: &str) -> Option<&MethodSummary> {
        self.methods.iter().find(|m| m.method == name)
    }

    pub fn comparison(&self, method: &str, baseline: &str) -> Option<&Comparison> {
        self.comparisons
            .iter()
            .find(|c| c.method == method && c.baseline == baseline)
    }
}

/// Per-method data prepared once and shared by the point estimates and
/// every bootstrap resample.
struct Prepared {
    name: String,
    runs: Vec<RunData>,
    /// Smoothed-return step curve per seed.
    curves: Vec<StepCurve>,
    initial: Vec<f64>,
    final_return: Vec<f64>,
    final_steps: Vec<f64>,
    segment: usize,
}

impl Prepared {
    fn select<'a>(&'a self, idx: &[usize]) -> Vec<&'a StepCurve> {
        idx.iter().map(|&i| &self.curves[i]).collect()
    }
}

fn mean_of(xs: &[f64], idx: &[usize]) -> f64 {
    idx.iter().map(|&i| xs[i]).sum::<f64>() / idx.len() as f64
}

/// 64-bit FNV-1a: a stable hash for deriving generator seeds from names.
pub fn fnv1a(text: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Computes the summary of one environment's results.
pub fn summarize_env(env: &EnvResults, cfg: &StatsConfig) -> Result<EnvSummary> {
    cfg.validate()?;
    let mut warnings = Vec::new();
    let names = env.method_names();
    if names.is_empty() {
        return Err(Error::Input(format!(
            "environment `{}` has no runs",
            env.env
        )));
    }

    // Episodes used per method (the common length of its seeds).
    let mut used: Vec<(String, Vec<RunData>)> = Vec::new();
    for name in &names {
        let runs = &env.methods[name];
        let min = runs.iter().map(RunData::len).min().unwrap();
        let max = runs.iter().map(RunData::len).max().unwrap();
        if min != max {
            warnings.push(format!(
                "{name}: seeds have between {min} and {max} episodes; statistics use the first {min} of each"
            ));
        }
        used.push((
            name.clone(),
            runs.iter().map(|r| r.truncated(min)).collect(),
        ));
    }
    let n_max = used.iter().map(|(_, r)| r[0].len()).max().unwrap();
    let window = stats::window_for(n_max, cfg.smoothing_fraction);

    let prepared: Vec<Prepared> = used
        .into_iter()
        .map(|(name, runs)| {
            let segment = stats::window_for(runs[0].len(), cfg.segment_fraction);
            let curves = runs
                .iter()
                .map(|r| {
                    StepCurve::new(
                        r.cumulative_steps.clone(),
                        stats::moving_average(&r.returns, window),
                    )
                })
                .collect();
            let steps_f = |r: &RunData| r.steps.iter().map(|&s| s as f64).collect::<Vec<_>>();
            Prepared {
                initial: runs
                    .iter()
                    .map(|r| stats::initial_mean(&r.returns, cfg.segment_fraction))
                    .collect(),
                final_return: runs
                    .iter()
                    .map(|r| stats::final_mean(&r.returns, cfg.segment_fraction))
                    .collect(),
                final_steps: runs
                    .iter()
                    .map(|r| stats::final_mean(&steps_f(r), cfg.segment_fraction))
                    .collect(),
                name,
                runs,
                curves,
                segment,
            }
        })
        .collect();

    // Threshold on the normalized scale.
    let (mut low, mut low_method) = (f64::INFINITY, String::new());
    let (mut high, mut high_method) = (f64::NEG_INFINITY, String::new());
    for p in &prepared {
        let i = stats::mean(&p.initial);
        let f = stats::mean(&p.final_return);
        if i < low {
            (low, low_method) = (i, p.name.clone());
        }
        if f > high {
            (high, high_method) = (f, p.name.clone());
        }
    }
    let threshold_value = stats::normalized_threshold(low, high, cfg.threshold_fraction);
    if threshold_value.is_none() {
        warnings.push(format!(
            "no method improved on the worst initial return ({low} by {low_method}; best final {high} by {high_method}): the threshold and every steps-to-threshold metric are undefined"
        ));
    }
    let threshold = Threshold {
        fraction: cfg.threshold_fraction,
        low,
        low_method,
        high,
        high_method,
        value: threshold_value,
    };

    // The common cumulative-steps grid.
    let grid_end = prepared
        .iter()
        .filter_map(|p| stats::common_domain(&p.curves.iter().collect::<Vec<_>>()))
        .map(|(_, e)| e)
        .max()
        .unwrap_or(0);
    let mut grid: Vec<u64> = (1..=cfg.grid_points as u64)
        .map(|k| ((grid_end as u128 * k as u128) / cfg.grid_points as u128) as u64)
        .filter(|&x| x > 0)
        .collect();
    grid.dedup();

    let methods: Vec<MethodSummary> = prepared
        .iter()
        .map(|p| summarize_method(p, window, threshold_value, &grid, &mut warnings))
        .collect();

    for m in &methods {
        if !m.q_out_of_range_seeds.is_empty() {
            let range = match (m.q_min, m.q_max, m.q_allowed) {
                (Some(lo), Some(hi), Some((alo, ahi))) => {
                    format!(" (Q in [{lo}, {hi}], allowed [{alo}, {ahi}])")
                }
                _ => m
                    .q_max_abs
                    .map_or(String::new(), |x| format!(" (max |Q| = {x})")),
            };
            warnings.push(format!(
                "{}: the Q-table left the range the rewards allow in {}/{} seeds (seed {}){range}; these runs are kept in every statistic and marked in figure legends",
                m.method,
                m.q_out_of_range_seeds.len(),
                m.seeds.len(),
                seeds_text(&m.q_out_of_range_seeds)
            ));
        }
        if m.seeds.len() < 2 {
            warnings.push(format!(
                "{}: only {} seed; standard errors are 0 and bootstrap intervals are degenerate",
                m.method,
                m.seeds.len()
            ));
        }
    }

    // Comparisons: cadent against every other method, then every other
    // method against no_transfer.
    let find = |n: &str| prepared.iter().find(|p| p.name == n);
    let mut pairs: Vec<(&Prepared, &Prepared)> = Vec::new();
    if let Some(c) = find(methods::role_name(Role::Proposed)) {
        for p in prepared
            .iter()
            .filter(|p| p.name != methods::role_name(Role::Proposed))
        {
            pairs.push((c, p));
        }
    }
    if let Some(nt) = find(methods::role_name(Role::Reference)) {
        for p in prepared.iter().filter(|p| {
            p.name != methods::role_name(Role::Reference)
                && p.name != methods::role_name(Role::Proposed)
        }) {
            pairs.push((p, nt));
        }
    }
    // In parallel: each comparison has its own generator, so the result does
    // not depend on the number of threads (collect keeps the order).
    let comparisons: Vec<Comparison> = pairs
        .par_iter()
        .map(|(m, b)| compare(&env.env, m, b, threshold_value, cfg))
        .collect();

    let claims = check_claims(&methods, &comparisons, &threshold);
    if let Some(t) = env.teacher.as_ref().map(TeacherInfo::from_json) {
        if t.solved == Some(false) {
            warnings.push(format!(
                "the teacher did not reach its target success (greedy success {} < target {}): every transfer method learns from an unsolved teacher",
                t.greedy_success.map_or("?".into(), |x| x.to_string()),
                t.target_success.map_or("?".into(), |x| x.to_string())
            ));
        }
    }
    if find(methods::role_name(Role::Proposed)).is_none() {
        warnings.push("no `cadent` runs: the paper's claims cannot be checked".to_string());
    }

    Ok(EnvSummary {
        env: env.env.clone(),
        cadent_version: env!("CARGO_PKG_VERSION").to_string(),
        config: cfg.clone(),
        smoothing_window: window,
        threshold,
        teacher: env.teacher.as_ref().map(TeacherInfo::from_json),
        dfa_present: env.dfa_dot.is_some(),
        warnings,
        claims,
        comparisons,
        methods,
        grid,
    })
}

/// `0, 3, 4` for a list of seeds.
pub fn seeds_text(seeds: &[u64]) -> String {
    seeds
        .iter()
        .map(u64::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

fn summarize_method(
    p: &Prepared,
    window: usize,
    threshold: Option<f64>,
    grid: &[u64],
    warnings: &mut Vec<String>,
) -> MethodSummary {
    let runs = &p.runs;
    let to_f = |v: &[u64]| v.iter().map(|&x| x as f64).collect::<Vec<f64>>();
    let returns: Vec<&[f64]> = runs.iter().map(|r| r.returns.as_slice()).collect();
    let smoothed: Vec<&[f64]> = p.curves.iter().map(|c| c.values.as_slice()).collect();
    let steps: Vec<Vec<f64>> = runs.iter().map(|r| to_f(&r.steps)).collect();
    let steps_sm: Vec<Vec<f64>> = steps
        .iter()
        .map(|s| stats::moving_average(s, window))
        .collect();
    let success: Vec<Vec<f64>> = runs
        .iter()
        .map(|r| r.success.iter().map(|&s| s as u8 as f64).collect())
        .collect();

    let (return_mean, return_se) = stats::mean_se_curve(&returns);
    let (return_smoothed_mean, return_smoothed_se) = stats::mean_se_curve(&smoothed);
    let (steps_mean, steps_se) = stats::mean_se_curve(&as_slices(&steps));
    let (steps_smoothed_mean, steps_smoothed_se) = stats::mean_se_curve(&as_slices(&steps_sm));
    let (success_mean, _) = stats::mean_se_curve(&as_slices(&success));

    // Trust: only runs that logged it for every episode.
    let has_any_trust = runs
        .iter()
        .any(|r| r.mean_trust.iter().any(Option::is_some));
    let full_trust: Vec<Vec<f64>> = runs
        .iter()
        .filter_map(|r| r.mean_trust.iter().copied().collect::<Option<Vec<f64>>>())
        .collect();
    let (trust_smoothed_mean, trust_smoothed_se, final_trust) = if full_trust.is_empty() {
        if has_any_trust {
            warnings.push(format!(
                "{}: `mean_trust` is missing in some episodes of every seed; no trust curve",
                p.name
            ));
        }
        (None, None, None)
    } else {
        if full_trust.len() < runs.len() {
            warnings.push(format!(
                "{}: {} of {} seeds log `mean_trust` in every episode; the trust curve uses those",
                p.name,
                full_trust.len(),
                runs.len()
            ));
        }
        let sm: Vec<Vec<f64>> = full_trust
            .iter()
            .map(|t| stats::moving_average(t, window))
            .collect();
        let (m, s) = stats::mean_se_curve(&as_slices(&sm));
        let finals: Vec<f64> = full_trust
            .iter()
            .map(|t| stats::tail_mean(t, p.segment))
            .collect();
        (Some(m), Some(s), Some(MeanSe::of(&finals)))
    };

    // Smoothed return on the grid.
    let curve_refs: Vec<&StepCurve> = p.curves.iter().collect();
    let domain = stats::common_domain(&curve_refs);
    let mut grid_mean = Vec::with_capacity(grid.len());
    let mut grid_se = Vec::with_capacity(grid.len());
    let mut col = Vec::with_capacity(p.curves.len());
    for &x in grid {
        let inside = domain.is_some_and(|(s, e)| x >= s && x <= e);
        if inside {
            col.clear();
            col.extend(p.curves.iter().map(|c| c.value_at(x).unwrap()));
            grid_mean.push(Some(stats::mean(&col)));
            grid_se.push(Some(stats::standard_error(&col)));
        } else {
            grid_mean.push(None);
            grid_se.push(None);
        }
    }

    let manifests: Vec<_> = runs.iter().map(|r| r.manifest.as_ref()).collect();
    let fold = |f: fn(&super::results::RunManifest) -> Option<f64>, pick: fn(f64, f64) -> f64| {
        manifests
            .iter()
            .flatten()
            .filter_map(|m| f(m))
            .fold(None, |acc: Option<f64>, x| {
                Some(acc.map_or(x, |a| pick(a, x)))
            })
    };
    let q_max_abs = fold(|m| Some(m.diagnostics.q_max_abs), f64::max);
    let q_min = fold(|m| Some(m.diagnostics.q_min), f64::min);
    let q_max = fold(|m| Some(m.diagnostics.q_max), f64::max);
    let q_allowed = manifests
        .iter()
        .flatten()
        .map(|m| m.diagnostics.q_allowed)
        .next();
    // `cadent run` writes 0 for ungated methods: only gated ones have a share.
    let gated = methods::info(&p.name).is_some_and(|m| m.is_gated()) || has_any_trust;
    let shares: Vec<f64> = manifests
        .iter()
        .flatten()
        .map(|m| m.diagnostics.teacher_dominated_share)
        .filter(|_| gated)
        .collect();

    MethodSummary {
        method: p.name.clone(),
        display: methods::display_name(&p.name).to_string(),
        seeds: runs.iter().map(|r| r.seed).collect(),
        episodes: runs[0].len(),
        segment_episodes: p.segment,
        total_steps: MeanSe::of(
            &runs
                .iter()
                .map(|r| r.total_steps() as f64)
                .collect::<Vec<_>>(),
        ),
        initial_return: MeanSe::of(&p.initial),
        final_return: MeanSe::of(&p.final_return),
        final_return_iqm: stats::interquartile_mean(&p.final_return),
        final_steps: MeanSe::of(&p.final_steps),
        final_success: MeanSe::of(
            &success
                .iter()
                .map(|s| stats::tail_mean(s, p.segment))
                .collect::<Vec<_>>(),
        ),
        final_trust,
        episodes_to_threshold: threshold
            .and_then(|t| stats::first_crossing(&return_smoothed_mean, t)),
        steps_to_threshold: threshold.and_then(|t| stats::mean_crossing(&curve_refs, t)),
        seed_steps_to_threshold: threshold
            .map(|t| p.curves.iter().map(|c| c.crossing(t)).collect())
            .unwrap_or_default(),
        q_out_of_range_seeds: runs
            .iter()
            .filter(|r| r.q_out_of_range())
            .map(|r| r.seed)
            .collect(),
        seeds_without_manifest: runs
            .iter()
            .filter(|r| r.manifest.is_none())
            .map(|r| r.seed)
            .collect(),
        q_max_abs,
        q_min,
        q_max,
        q_allowed,
        teacher_dominated_share: (!shares.is_empty()).then(|| MeanSe::of(&shares)),
        curves: MethodCurves {
            return_mean,
            return_se,
            return_smoothed_mean,
            return_smoothed_se,
            steps_mean,
            steps_se,
            steps_smoothed_mean,
            steps_smoothed_se,
            success_mean,
            trust_smoothed_mean,
            trust_smoothed_se,
            grid_return_smoothed_mean: grid_mean,
            grid_return_smoothed_se: grid_se,
        },
    }
}

fn as_slices(v: &[Vec<f64>]) -> Vec<&[f64]> {
    v.iter().map(Vec::as_slice).collect()
}

/// A statistic of index resamples of two methods' seeds.
type PairStatistic<'a> = &'a dyn Fn(&[usize], &[usize]) -> Option<f64>;

/// All metrics of M against B with one shared set of bootstrap resamples.
fn compare(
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
    let full = crossing_ratio(&all_m, &all_b);
    let mut ratios = Vec::with_capacity(resamples.len());
    let (mut cens_m, mut cens_b, mut cens_both) = (0, 0, 0);
    for (im, ib) in &resamples {
        match crossing_ratio(im, ib) {
            Some((r, a, c)) => {
                cens_m += a as usize;
                cens_b += c as usize;
                cens_both += (a && c) as usize;
                ratios.push(r);
            }
            None => ratios.push(None),
        }
    }
    let level = cfg.confidence_level;
    let ratio_est = full.and_then(|(r, _, _)| r);
    let sample_efficiency_ratio =
        ratio_est.and_then(|e| stats::percentile_interval(e, &ratios, level));
    let fewer: Vec<Option<f64>> = ratios.iter().map(|r| r.map(|r| 1.0 - r)).collect();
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
    let jumpstart = interval(&|im, ib| Some(mean_of(&m.initial, im) - mean_of(&b.initial, ib)));
    let asymptotic_gain =
        interval(&|im, ib| Some(mean_of(&m.final_return, im) - mean_of(&b.final_return, ib)));

    Comparison {
        method: m.name.clone(),
        baseline: b.name.clone(),
        resamples: resamples.len(),
        sample_efficiency_ratio,
        fewer_samples,
        method_censored: full.is_some_and(|(_, a, _)| a),
        baseline_censored: full.is_some_and(|(_, _, c)| c),
        resamples_method_censored: cens_m,
        resamples_baseline_censored: cens_b,
        resamples_both_censored: cens_both,
        steps_per_episode_reduction,
        jumpstart,
        asymptotic_gain,
    }
}

/// The claims checked in every environment (SPEC §4 and the paper's §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Metric {
    FewerSamples,
    StepsReduction,
    AsymptoticGain,
}

struct ClaimSpec {
    claim: &'static str,
    source: &'static str,
    metric: Metric,
    claimed: Option<(f64, f64)>,
    /// Which methods the claim compares the proposed method against.
    against: fn(&MethodInfo) -> bool,
}

const CLAIMS: [ClaimSpec; 4] = [
    ClaimSpec {
        claim: "40–60% fewer samples",
        source: "SPEC §4; paper §5, Key Findings (1)",
        metric: Metric::FewerSamples,
        claimed: Some((0.4, 0.6)),
        against: MethodInfo::is_comparison_baseline,
    },
    ClaimSpec {
        claim: "20–40% fewer steps per episode than No Transfer",
        source: "SPEC §4; paper §5, Steps per Episode",
        metric: Metric::StepsReduction,
        claimed: Some((0.2, 0.4)),
        against: |m| m.role == Role::Reference,
    },
    ClaimSpec {
        claim: "superior asymptotic performance",
        source: "paper abstract and §5, Key Findings (2)",
        metric: Metric::AsymptoticGain,
        claimed: None,
        against: MethodInfo::is_comparison_baseline,
    },
    ClaimSpec {
        claim: "AD Only and PD Only learn slower than full CADENT",
        source: "paper §5, Ablation Study",
        metric: Metric::FewerSamples,
        claimed: None,
        against: |m| {
            matches!(
                m.role,
                Role::Ablation(Ablates::AutomatonTerm | Ablates::PolicyTerm)
            )
        },
    },
];

/// "No Trust Gate ... suboptimal final performance" (paper §5, Ablation).
const FIXED_TRUST_CLAIM: ClaimSpec = ClaimSpec {
    claim: "No Trust Gate reaches a lower final performance than CADENT",
    source: "paper §5, Ablation Study",
    metric: Metric::AsymptoticGain,
    claimed: None,
    against: |m| m.role == Role::Ablation(Ablates::Gate),
};

fn check_claims(
    methods: &[MethodSummary],
    comparisons: &[Comparison],
    threshold: &Threshold,
) -> Vec<ClaimCheck> {
    let mut out = Vec::new();
    let Some(cadent) = methods
        .iter()
        .find(|m| m.method == methods::role_name(Role::Proposed))
    else {
        return out;
    };
    for spec in CLAIMS.iter().chain(std::iter::once(&FIXED_TRUST_CLAIM)) {
        for base in METHODS.iter().filter(|m| (spec.against)(m)).map(|m| m.name) {
            let Some(bm) = methods.iter().find(|m| m.method == base) else {
                continue;
            };
            let cmp = comparisons
                .iter()
                .find(|c| c.method == methods::role_name(Role::Proposed) && c.baseline == base)
                .expect("cadent is compared with every method");
            let mut notes = Vec::new();
            let (metric, measured) = match spec.metric {
                Metric::FewerSamples => {
                    let what = "fewer samples to threshold: 1 − steps_to_threshold(cadent)/steps_to_threshold(baseline)";
                    if threshold.value.is_none() {
                        notes.push("threshold undefined: no method improved".to_string());
                    } else if cmp.method_censored && cmp.baseline_censored {
                        notes.push("neither method reached the threshold".to_string());
                    } else if cmp.method_censored {
                        notes.push("CADENT never reached the threshold: the value is a bound (CADENT's total steps)".to_string());
                    } else if cmp.baseline_censored {
                        notes.push(format!("{} never reached the threshold: the value is a bound (its total steps)", bm.display));
                    }
                    let n = cmp.resamples;
                    if cmp.resamples_method_censored + cmp.resamples_baseline_censored > 0 {
                        notes.push(format!(
                            "censored resamples of {n}: CADENT {}, baseline {}, both {} (excluded)",
                            cmp.resamples_method_censored,
                            cmp.resamples_baseline_censored,
                            cmp.resamples_both_censored
                        ));
                    }
                    (what, cmp.fewer_samples)
                }
                Metric::StepsReduction => {
                    let (sc, sb) = (cadent.final_success.mean, bm.final_success.mean);
                    if (sc - sb).abs() > 0.1 {
                        notes.push(format!(
                            "final success differs (CADENT {:.0}%, {} {:.0}%): episodes that end in failure or at the step limit also change the step count",
                            sc * 100.0,
                            bm.display,
                            sb * 100.0
                        ));
                    }
                    (
                        "1 − final_steps(cadent)/final_steps(baseline), final = last 10% of episodes",
                        cmp.steps_per_episode_reduction,
                    )
                }
                Metric::AsymptoticGain => (
                    "asymptotic gain: final_return(cadent) − final_return(baseline)",
                    cmp.asymptotic_gain,
                ),
            };
            for m in [cadent, bm] {
                if !m.q_out_of_range_seeds.is_empty() {
                    notes.push(format!(
                        "{}: Q out of range in {}/{} seeds",
                        m.display,
                        m.q_out_of_range_seeds.len(),
                        m.seeds.len()
                    ));
                }
            }
            if cadent.seeds.len() < 2 || bm.seeds.len() < 2 {
                notes.push("fewer than 2 seeds: the interval is degenerate".to_string());
            }
            let unit = match spec.metric {
                Metric::AsymptoticGain => ClaimUnit::Return,
                _ => ClaimUnit::Share,
            };
            let verdict = match &measured {
                Some(iv) => Verdict::judge(iv, spec.claimed),
                None => Verdict::NotMeasurable,
            };
            out.push(ClaimCheck {
                claim: spec.claim.to_string(),
                source: spec.source.to_string(),
                method: methods::role_name(Role::Proposed).to_string(),
                baseline: base.to_string(),
                metric: metric.to_string(),
                unit,
                claimed: spec.claimed,
                measured,
                verdict,
                notes,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn iv(low: f64, high: f64) -> Interval {
        Interval {
            estimate: (low + high) / 2.0,
            low,
            high,
            level: 0.95,
            resamples: 10,
            defined: 10,
        }
    }

    #[test]
    fn verdicts_against_a_range() {
        let r = Some((0.4, 0.6));
        assert_eq!(Verdict::judge(&iv(0.65, 0.8), r), Verdict::SupportedLarger);
        assert_eq!(Verdict::judge(&iv(0.3, 0.5), r), Verdict::Supported);
        assert_eq!(Verdict::judge(&iv(0.1, 0.3), r), Verdict::Smaller);
        assert_eq!(Verdict::judge(&iv(-0.1, 0.5), r), Verdict::Inconclusive);
        assert_eq!(Verdict::judge(&iv(-0.1, 0.2), r), Verdict::NotSupported);
        assert_eq!(Verdict::judge(&iv(-0.3, -0.1), r), Verdict::Contradicted);
        assert_eq!(Verdict::judge(&iv(0.1, 0.2), None), Verdict::Supported);
        assert_eq!(Verdict::judge(&iv(-0.1, 0.2), None), Verdict::Inconclusive);
    }

    #[test]
    fn fnv_is_stable() {
        // Reference value of FNV-1a 64 for "a".
        assert_eq!(fnv1a("a"), 0xaf63_dc4c_8601_ec8c);
    }
}
