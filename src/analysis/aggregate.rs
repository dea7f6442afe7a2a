//! Aggregation of one environment's runs per method: curves (mean ± standard
//! error over seeds per episode and on a common cumulative-steps grid),
//! initial and final performance, the threshold, and steps and episodes to
//! threshold (the paper's §5 metrics, defined in `docs/METHODS.md` §7).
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
//! - **Q out of range.** Runs whose manifest sets `q_out_of_range` stay in
//!   the statistics (dropping them would flatter the method) and are listed
//!   per method and in the warnings; figure legends mark them, and the
//!   claims that involve the method say so ([`super::claims`]).

use super::results::{EnvResults, RunData, RunManifest};
use super::stats::{self, Crossing, MeanSe, StepCurve};
use crate::error::{Error, Result};
use crate::learn::telemetry::GateTelemetry;
use crate::method::table as methods;
use serde::{Deserialize, Serialize};

/// How statistics are computed (documented in this module and in
/// [`super::compare`]). Written into every `summary.json`.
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
    /// Smoothed return on [`super::EnvSummary::grid`]; `null` where not every seed has data.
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
    /// Mean extrinsic return over all episodes (the tuning score's definition).
    pub mean_return: MeanSe,
    /// Gate telemetry over the seeds whose manifests carry it (gated methods).
    pub gate: Option<GateSummary>,
    /// The greedy evaluations (runs with `learning.eval_every > 0`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub greedy: Option<GreedySummary>,
    pub curves: MethodCurves,
}

/// A method's greedy evaluations (ε = 0, no updates, not training samples):
/// mean ± SE over seeds at the evaluation points every seed has.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GreedySummary {
    /// Seeds with evaluations.
    pub seeds: usize,
    /// Training episodes before each evaluation.
    pub episodes: Vec<u64>,
    /// Training steps before each evaluation, mean over seeds.
    pub cumulative_steps: Vec<f64>,
    pub return_mean: Vec<f64>,
    pub return_se: Vec<f64>,
    pub success_mean: Vec<f64>,
    /// Greedy return before any training (`None` without an evaluation at
    /// episode 0): the basis of the jumpstart when present.
    pub initial_return: Option<MeanSe>,
}

/// The trust gate's telemetry of one method, mean ± SE over seeds
/// (docs/METHODS.md §8).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GateSummary {
    /// Seeds that recorded it.
    pub seeds: usize,
    /// `Σ(1−ω)|δ| / Σ|δ|`: the share of the student's own TD signal the gate discarded.
    pub blocked_td_share: MeanSe,
    /// Mean ω at the updates whose |reward| is at least the subgoal reward
    /// (over the seeds that had such updates).
    pub reward_update_trust: Option<MeanSe>,
    /// Such updates per seed.
    pub reward_updates: MeanSe,
    /// Mean ω per `|δ|` bin: mean ± SE over the seeds with updates in the bin.
    pub trust_by_td_error: Vec<TrustBinSummary>,
}

/// One `|δ|` bin of [`GateSummary::trust_by_td_error`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrustBinSummary {
    pub td_error_low: f64,
    pub td_error_high: Option<f64>,
    /// Updates in the bin, summed over seeds.
    pub updates: u64,
    /// Mean over seeds of each seed's mean ω in the bin (`None`: no seed had one).
    pub mean_trust: Option<MeanSe>,
}

/// Aggregates the gate telemetry of the manifests that have it.
fn gate_summary(manifests: &[&RunManifest]) -> Option<GateSummary> {
    let gates: Vec<&GateTelemetry> = manifests
        .iter()
        .filter_map(|m| m.diagnostics.gate.as_ref())
        .collect();
    let first = gates.first()?;
    let of = |f: fn(&GateTelemetry) -> Option<f64>| {
        let v: Vec<f64> = gates.iter().filter_map(|g| f(g)).collect();
        (!v.is_empty()).then(|| MeanSe::of(&v))
    };
    let bins = (0..first.trust_by_td_error.len())
        .map(|b| {
            let of_seed: Vec<&crate::learn::telemetry::TrustBin> = gates
                .iter()
                .filter_map(|g| g.trust_by_td_error.get(b))
                .collect();
            let means: Vec<f64> = of_seed.iter().filter_map(|t| t.mean_trust).collect();
            TrustBinSummary {
                td_error_low: first.trust_by_td_error[b].td_error_low,
                td_error_high: first.trust_by_td_error[b].td_error_high,
                updates: of_seed.iter().map(|t| t.updates).sum(),
                mean_trust: (!means.is_empty()).then(|| MeanSe::of(&means)),
            }
        })
        .collect();
    Some(GateSummary {
        seeds: gates.len(),
        blocked_td_share: of(|g| Some(g.blocked_td_share))?,
        reward_update_trust: of(|g| g.reward_update_trust),
        reward_updates: of(|g| Some(g.reward_updates as f64))?,
        trust_by_td_error: bins,
    })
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

/// Per-method data prepared once and shared by the point estimates and
/// every bootstrap resample ([`super::compare`]).
pub(super) struct Prepared {
    pub(super) name: String,
    pub(super) runs: Vec<RunData>,
    /// Smoothed-return step curve per seed.
    pub(super) curves: Vec<StepCurve>,
    pub(super) initial: Vec<f64>,
    pub(super) final_return: Vec<f64>,
    pub(super) final_steps: Vec<f64>,
    pub(super) segment: usize,
    /// Greedy return before any training per seed, when every seed was
    /// evaluated at episode 0 (the jumpstart's basis, [`super::compare`]).
    pub(super) greedy_initial: Option<Vec<f64>>,
}

impl Prepared {
    /// The step curves of the seeds at `idx` (a bootstrap resample).
    pub(super) fn select<'a>(&'a self, idx: &[usize]) -> Vec<&'a StepCurve> {
        idx.iter().map(|&i| &self.curves[i]).collect()
    }
}

/// The runs of each method in `names`, cut to the common length of its
/// seeds (with a warning when they differ).
pub(super) fn used_runs(
    env: &EnvResults,
    names: &[String],
    warnings: &mut Vec<String>,
) -> Vec<(String, Vec<RunData>)> {
    let mut used = Vec::new();
    for name in names {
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
    used
}

/// The smoothing window for the environment: from the largest episode count.
pub(super) fn smoothing_window(used: &[(String, Vec<RunData>)], cfg: &StatsConfig) -> usize {
    let n_max = used.iter().map(|(_, r)| r[0].len()).max().unwrap();
    stats::window_for(n_max, cfg.smoothing_fraction)
}

/// Step curves and per-seed segment statistics of one method.
pub(super) fn prepare(
    name: String,
    runs: Vec<RunData>,
    window: usize,
    cfg: &StatsConfig,
) -> Prepared {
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
    let greedy_initial = runs
        .iter()
        .map(|r| {
            r.eval
                .as_ref()
                .and_then(|e| e.first())
                .filter(|e| e.episode == 0)
                .map(|e| e.ret)
        })
        .collect::<Option<Vec<f64>>>();
    Prepared {
        greedy_initial,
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
}

/// The threshold on the normalized scale (a warning when it is undefined).
pub(super) fn threshold(
    prepared: &[Prepared],
    fraction: f64,
    warnings: &mut Vec<String>,
) -> Threshold {
    let (mut low, mut low_method) = (f64::INFINITY, String::new());
    let (mut high, mut high_method) = (f64::NEG_INFINITY, String::new());
    for p in prepared {
        let i = stats::mean(&p.initial);
        let f = stats::mean(&p.final_return);
        if i < low {
            (low, low_method) = (i, p.name.clone());
        }
        if f > high {
            (high, high_method) = (f, p.name.clone());
        }
    }
    let value = stats::normalized_threshold(low, high, fraction);
    if value.is_none() {
        warnings.push(format!(
            "no method improved on the worst initial return ({low} by {low_method}; best final {high} by {high_method}): the threshold and every steps-to-threshold metric are undefined"
        ));
    }
    Threshold {
        fraction,
        low,
        low_method,
        high,
        high_method,
        value,
    }
}

/// The common cumulative-steps grid: `points` steps up to the longest
/// common domain of any method.
pub(super) fn grid(prepared: &[Prepared], points: usize) -> Vec<u64> {
    let grid_end = prepared
        .iter()
        .filter_map(|p| stats::common_domain(&p.curves.iter().collect::<Vec<_>>()))
        .map(|(_, e)| e)
        .max()
        .unwrap_or(0);
    let mut grid: Vec<u64> = (1..=points as u64)
        .map(|k| ((grid_end as u128 * k as u128) / points as u128) as u64)
        .filter(|&x| x > 0)
        .collect();
    grid.dedup();
    grid
}

/// Below this mean trust at the reward-carrying updates, the gate counts as locked.
pub const LOCKED_TRUST: f64 = 0.1;

/// Warnings about the methods: flagged Q-tables, a locked gate, single seeds.
pub(super) fn method_warnings(methods: &[MethodSummary], warnings: &mut Vec<String>) {
    for m in methods {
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
        // A gate that scales only the teacher's term (cadent_additive) cannot
        // withhold δ: a low ω there means full guidance, not a lock.
        let td_gated = methods::info(&m.method).is_some_and(|x| x.td_gated);
        if let Some(t) = m
            .gate
            .as_ref()
            .filter(|_| td_gated)
            .and_then(|g| g.reward_update_trust)
            .filter(|t| t.mean < LOCKED_TRUST)
        {
            warnings.push(format!(
                "{}: the trust gate is locked where the task reward is: mean ω at the reward-carrying updates is {:.2e} (< {LOCKED_TRUST}), so the student barely learns from its own TD error there (docs/METHODS.md §8)",
                m.method, t.mean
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
}

fn as_slices(v: &[Vec<f64>]) -> Vec<&[f64]> {
    v.iter().map(Vec::as_slice).collect()
}

/// The per-episode curves of a method, and its seeds' success per episode.
fn episode_curves(p: &Prepared, window: usize) -> (MethodCurves, Vec<Vec<f64>>) {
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
    let curves = MethodCurves {
        return_mean,
        return_se,
        return_smoothed_mean,
        return_smoothed_se,
        steps_mean,
        steps_se,
        steps_smoothed_mean,
        steps_smoothed_se,
        success_mean,
        trust_smoothed_mean: None,
        trust_smoothed_se: None,
        grid_return_smoothed_mean: Vec::new(),
        grid_return_smoothed_se: Vec::new(),
    };
    (curves, success)
}

/// The smoothed trust curve (mean, SE) and final trust, from the seeds that
/// logged `mean_trust` in every episode.
type TrustCurves = (Option<Vec<f64>>, Option<Vec<f64>>, Option<MeanSe>);

fn trust_curves(
    p: &Prepared,
    window: usize,
    has_any_trust: bool,
    warnings: &mut Vec<String>,
) -> TrustCurves {
    let runs = &p.runs;
    let full_trust: Vec<Vec<f64>> = runs
        .iter()
        .filter_map(|r| r.mean_trust.iter().copied().collect::<Option<Vec<f64>>>())
        .collect();
    if full_trust.is_empty() {
        if has_any_trust {
            warnings.push(format!(
                "{}: `mean_trust` is missing in some episodes of every seed; no trust curve",
                p.name
            ));
        }
        return (None, None, None);
    }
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
}

/// The mean smoothed return (and SE) of a method at each grid point;
/// `None` outside the steps every seed has run.
fn grid_curve(p: &Prepared, grid: &[u64]) -> (Vec<Option<f64>>, Vec<Option<f64>>) {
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
    (grid_mean, grid_se)
}

/// The greedy evaluations of a method at the points every evaluated seed has.
fn greedy_summary(p: &Prepared) -> Option<GreedySummary> {
    let evals: Vec<&Vec<crate::learn::student::EvalRow>> =
        p.runs.iter().filter_map(|r| r.eval.as_ref()).collect();
    let first = evals.first()?;
    let episodes: Vec<u64> = first
        .iter()
        .map(|e| e.episode)
        .filter(|ep| evals.iter().all(|e| e.iter().any(|r| r.episode == *ep)))
        .collect();
    if episodes.is_empty() {
        return None;
    }
    let at = |ep: u64, f: fn(&crate::learn::student::EvalRow) -> f64| -> Vec<f64> {
        evals
            .iter()
            .map(|e| f(e.iter().find(|r| r.episode == ep).expect("common point")))
            .collect()
    };
    let mut out = GreedySummary {
        seeds: evals.len(),
        episodes: episodes.clone(),
        cumulative_steps: Vec::new(),
        return_mean: Vec::new(),
        return_se: Vec::new(),
        success_mean: Vec::new(),
        initial_return: p.greedy_initial.as_ref().map(|g| MeanSe::of(g)),
    };
    for &ep in &episodes {
        let r = MeanSe::of(&at(ep, |e| e.ret));
        out.cumulative_steps
            .push(stats::mean(&at(ep, |e| e.cumulative_steps as f64)));
        out.return_mean.push(r.mean);
        out.return_se.push(r.se);
        out.success_mean
            .push(stats::mean(&at(ep, |e| e.success_rate)));
    }
    Some(out)
}

/// What the manifests of a method's runs say about its Q-tables and gate.
struct ManifestFacts {
    q_max_abs: Option<f64>,
    q_min: Option<f64>,
    q_max: Option<f64>,
    q_allowed: Option<(f64, f64)>,
    teacher_dominated_share: Option<MeanSe>,
    gate: Option<GateSummary>,
}

fn manifest_facts(p: &Prepared, has_any_trust: bool) -> ManifestFacts {
    let manifests: Vec<&RunManifest> = p.runs.iter().filter_map(|r| r.manifest.as_ref()).collect();
    let fold = |f: fn(&RunManifest) -> f64, pick: fn(f64, f64) -> f64| {
        manifests
            .iter()
            .map(|m| f(m))
            .fold(None, |acc: Option<f64>, x| {
                Some(acc.map_or(x, |a| pick(a, x)))
            })
    };
    // `cadent run` writes 0 for ungated methods: only gated ones have a share.
    let gated = methods::info(&p.name).is_some_and(|m| m.is_gated()) || has_any_trust;
    let shares: Vec<f64> = manifests
        .iter()
        .map(|m| m.diagnostics.teacher_dominated_share)
        .filter(|_| gated)
        .collect();
    ManifestFacts {
        q_max_abs: fold(|m| m.diagnostics.q_max_abs, f64::max),
        q_min: fold(|m| m.diagnostics.q_min, f64::min),
        q_max: fold(|m| m.diagnostics.q_max, f64::max),
        q_allowed: manifests.first().map(|m| m.diagnostics.q_allowed),
        teacher_dominated_share: (!shares.is_empty()).then(|| MeanSe::of(&shares)),
        gate: gate_summary(&manifests),
    }
}

/// Everything measured for one method (trust warnings go to `warnings`).
pub(super) fn summarize_method(
    p: &Prepared,
    window: usize,
    threshold: Option<f64>,
    grid: &[u64],
    warnings: &mut Vec<String>,
) -> MethodSummary {
    let runs = &p.runs;
    let (mut curves, success) = episode_curves(p, window);
    // Trust: only runs that logged it for every episode.
    let has_any_trust = runs
        .iter()
        .any(|r| r.mean_trust.iter().any(Option::is_some));
    let (trust_mean, trust_se, final_trust) = trust_curves(p, window, has_any_trust, warnings);
    curves.trust_smoothed_mean = trust_mean;
    curves.trust_smoothed_se = trust_se;
    (
        curves.grid_return_smoothed_mean,
        curves.grid_return_smoothed_se,
    ) = grid_curve(p, grid);
    let facts = manifest_facts(p, has_any_trust);
    let curve_refs: Vec<&StepCurve> = p.curves.iter().collect();
    let seeds_where =
        |f: fn(&RunData) -> bool| runs.iter().filter(|r| f(r)).map(|r| r.seed).collect();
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
            .and_then(|t| stats::first_crossing(&curves.return_smoothed_mean, t)),
        steps_to_threshold: threshold.and_then(|t| stats::mean_crossing(&curve_refs, t)),
        seed_steps_to_threshold: threshold
            .map(|t| p.curves.iter().map(|c| c.crossing(t)).collect())
            .unwrap_or_default(),
        q_out_of_range_seeds: seeds_where(RunData::q_out_of_range),
        seeds_without_manifest: seeds_where(|r| r.manifest.is_none()),
        q_max_abs: facts.q_max_abs,
        q_min: facts.q_min,
        q_max: facts.q_max,
        q_allowed: facts.q_allowed,
        teacher_dominated_share: facts.teacher_dominated_share,
        mean_return: MeanSe::of(
            &runs
                .iter()
                .map(|r| stats::mean(&r.returns))
                .collect::<Vec<_>>(),
        ),
        gate: facts.gate,
        greedy: greedy_summary(p),
        curves,
    }
}

/// `0, 3, 4` for a list of seeds.
pub fn seeds_text(seeds: &[u64]) -> String {
    seeds
        .iter()
        .map(u64::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}
