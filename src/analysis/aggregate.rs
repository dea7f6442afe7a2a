//! Aggregation of one environment's runs per method: curves (mean ± standard
//! error over seeds per episode and on a cumulative-steps grid), initial and
//! final performance, each run's own time to threshold with the
//! Kaplan–Meier summary over seeds, and the threshold-free normalized score
//! (the paper's §5 metrics, with the statistics of `docs/METHODS.md` §7).
//!
//! The primitives and their exact definitions are in [`super::stats`],
//! [`super::survival`] and [`super::score`]. What this module adds:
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
//!   mean over seeds.
//! - **Threshold** (the environment file's `[evaluation] threshold`, a return
//!   that means "solved"; [`Protocol`]): declared, so it does not move with
//!   the set of methods. **Time to threshold** of a run: the first cumulative
//!   step at which its own smoothed return reaches it, or censored at its
//!   total steps ([`super::survival::Observation`]). Per method: the
//!   Kaplan–Meier estimate over seeds, its median, and the RMST to the
//!   environment's horizon `H`, the smallest total step count of any run, so
//!   that every run was observed up to `H`.
//! - **Normalized score** of a run ([`super::score::normalized_score`]) to
//!   the same `H`, with the file's `[evaluation] return_min/return_max`; per
//!   method its IQM with a bootstrap interval and its performance profile.
//! - **Cumulative-steps grid**: up to the longest run; at each point the mean
//!   over the seeds that have run that far, with their count, so a curve
//!   shows where seeds drop out instead of stopping at the shortest one.
//! - **Q out of range.** Runs whose manifest sets `q_out_of_range` stay in
//!   the statistics (dropping them would flatter the method) and are listed
//!   per method and in the warnings; figure legends mark them, and the
//!   claims that involve the method say so ([`super::claims`]).
//! - **Intervals** of one method (median, RMST, IQM): percentile bootstrap
//!   over its seeds, every resample recomputing the estimate, from a
//!   generator seeded with `bootstrap_seed` XOR the FNV-1a hash of
//!   `env/method/<statistic>`.

use super::diagnostics::{self, GateSummary, GreedySummary};
pub use super::options::StatsConfig;
use super::prepared::Prepared;
use super::results::RunData;
use super::score;
use super::stats::{self, fnv1a, Interval, MeanSe};
use super::survival::{KaplanMeier, KmStep, Observation};
use crate::method::table as methods;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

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
    /// Smoothed return on [`super::EnvSummary::grid`], over the seeds that
    /// have run that far; `null` where none has (or a running seed has not
    /// finished an episode yet).
    pub grid_return_smoothed_mean: Vec<Option<f64>>,
    pub grid_return_smoothed_se: Vec<Option<f64>>,
    /// Seeds behind each grid point: where it falls, seeds have stopped.
    #[serde(default)]
    pub grid_seeds: Vec<usize>,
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
    /// Each seed's own time to threshold (in `seeds` order): the first
    /// cumulative step at which its smoothed return reached the threshold,
    /// or censored at its total steps. Empty without a threshold.
    pub time_to_threshold: Vec<Observation>,
    /// Kaplan–Meier summary of those times (`None` without a threshold).
    pub survival: Option<SurvivalSummary>,
    /// The normalized score per seed and its summary (`None` without a return range).
    pub score: Option<ScoreSummary>,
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

/// The Kaplan–Meier summary of one method's times to threshold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SurvivalSummary {
    /// Seeds that reached the threshold, of `runs`.
    pub reached: usize,
    pub runs: usize,
    /// Kaplan–Meier median (`None`: fewer than half are known to have reached it).
    pub median: Option<u64>,
    /// Its interval over the resamples in which it is defined (`defined` of `resamples`).
    pub median_interval: Option<Interval>,
    /// Restricted mean time below the threshold up to the horizon, with its interval.
    pub rmst: Interval,
    /// The estimate's steps.
    pub km: Vec<KmStep>,
}

impl SurvivalSummary {
    /// `k/n` reached.
    pub fn reached_text(&self) -> String {
        format!("{}/{}", self.reached, self.runs)
    }
}

/// The normalized score of one method's runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScoreSummary {
    /// Per seed, in `seeds` order.
    pub per_seed: Vec<f64>,
    pub mean: MeanSe,
    /// IQM over seeds with its bootstrap interval.
    pub iqm: Interval,
    /// Share of seeds above each level of [`profile_levels`] (performance profile).
    pub profile: Vec<f64>,
}

/// The levels `τ` of the performance profiles: 0, 0.01, …, 1.
pub fn profile_levels() -> Vec<f64> {
    (0..=100).map(|k| k as f64 / 100.0).collect()
}

/// The evaluation protocol of an environment's summary: the threshold, the
/// score's return range, where each came from, and the common horizon.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Protocol {
    /// The return that means "solved" (`None`: none could be found).
    pub threshold: Option<f64>,
    /// Where it came from (the environment file, its default, an option).
    pub threshold_source: String,
    /// `[return_min, return_max]` of the normalized score.
    pub return_range: Option<(f64, f64)>,
    pub return_range_source: String,
    /// `H`: the smallest total step count of any run in the environment;
    /// RMST and scores are taken to it.
    pub horizon: u64,
    /// The run that sets it (`method seed N`).
    pub horizon_run: String,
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
        grid_seeds: Vec::new(),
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

/// The mean smoothed return (and SE) of a method at each grid point over
/// the seeds that have run that far, and how many they are (`None` where
/// no seed has finished an episode by then or every seed has stopped).
fn grid_curve(p: &Prepared, grid: &[u64]) -> (Vec<Option<f64>>, Vec<Option<f64>>, Vec<usize>) {
    let mut grid_mean = Vec::with_capacity(grid.len());
    let mut grid_se = Vec::with_capacity(grid.len());
    let mut grid_seeds = Vec::with_capacity(grid.len());
    let mut col = Vec::with_capacity(p.curves.len());
    for &x in grid {
        col.clear();
        // A seed that stopped before x has no value there; one that has
        // not finished its first episode has none yet.
        col.extend(
            p.curves
                .iter()
                .filter(|c| c.end() >= x)
                .filter_map(|c| c.value_at(x)),
        );
        let running = p.curves.iter().filter(|c| c.end() >= x).count();
        if col.is_empty() || col.len() < running {
            grid_mean.push(None);
            grid_se.push(None);
        } else {
            grid_mean.push(Some(stats::mean(&col)));
            grid_se.push(Some(stats::standard_error(&col)));
        }
        grid_seeds.push(col.len());
    }
    (grid_mean, grid_se, grid_seeds)
}

/// A method's generator for the interval of `statistic`.
fn method_rng(cfg: &StatsConfig, env: &str, method: &str, statistic: &str) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(cfg.bootstrap_seed ^ fnv1a(&format!("{env}/{method}/{statistic}")))
}

/// One-sample bootstrap resamples of `n` seeds.
fn resamples(n: usize, count: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<usize>> {
    stats::bootstrap_indices(n, 0, count, rng)
        .into_iter()
        .map(|(a, _)| a)
        .collect()
}

/// The Kaplan–Meier summary of a method (see the module doc).
fn survival_summary(p: &Prepared, env: &str, horizon: u64, cfg: &StatsConfig) -> SurvivalSummary {
    let km = KaplanMeier::fit(&p.observations);
    let mut rng = method_rng(cfg, env, &p.name, "survival");
    let idx = resamples(p.observations.len(), cfg.bootstrap_resamples, &mut rng);
    let fits: Vec<KaplanMeier> = idx
        .iter()
        .map(|i| KaplanMeier::fit(&p.observations_at(i)))
        .collect();
    let level = cfg.confidence_level;
    let rmst_values: Vec<Option<f64>> = fits.iter().map(|k| Some(k.rmst(horizon))).collect();
    let medians: Vec<Option<f64>> = fits.iter().map(|k| k.median().map(|m| m as f64)).collect();
    let median = km.median();
    SurvivalSummary {
        reached: km.reached(),
        runs: km.n,
        median,
        median_interval: median.and_then(|m| stats::percentile_interval(m as f64, &medians, level)),
        rmst: stats::percentile_interval(km.rmst(horizon), &rmst_values, level)
            .expect("every resample has an RMST"),
        km: km.steps,
    }
}

/// The score summary of a method (see the module doc).
fn score_summary(p: &Prepared, env: &str, cfg: &StatsConfig) -> ScoreSummary {
    let mut rng = method_rng(cfg, env, &p.name, "score");
    let iqm = score::stratified_bootstrap(
        &[&p.scores],
        cfg.bootstrap_resamples,
        cfg.confidence_level,
        &mut rng,
        score::pooled_iqm,
    )
    .expect("a method has runs");
    ScoreSummary {
        per_seed: p.scores.clone(),
        mean: MeanSe::of(&p.scores),
        iqm,
        profile: score::profile(&p.scores, &profile_levels()),
    }
}

/// Everything measured for one method (trust warnings go to `warnings`).
pub(super) fn summarize_method(
    env: &str,
    p: &Prepared,
    window: usize,
    protocol: &Protocol,
    grid: &[u64],
    cfg: &StatsConfig,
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
        curves.grid_seeds,
    ) = grid_curve(p, grid);
    let facts = diagnostics::manifest_facts(p, has_any_trust);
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
        time_to_threshold: p.observations.clone(),
        survival: protocol
            .threshold
            .map(|_| survival_summary(p, env, protocol.horizon, cfg)),
        score: protocol.return_range.map(|_| score_summary(p, env, cfg)),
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
        greedy: diagnostics::greedy_summary(p),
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
