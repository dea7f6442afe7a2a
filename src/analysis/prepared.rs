//! Per-method data prepared once from an environment's runs and shared by
//! the point estimates and every bootstrap resample: each run's step curve,
//! its segments, its time to threshold and its normalized score (the
//! definitions are in [`super::aggregate`]).

use super::options::StatsConfig;
use super::results::{EnvResults, RunData};
use super::score;
use super::stats::{self, StepCurve};
use super::survival::Observation;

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
    /// Per seed: its time to threshold (empty without a threshold).
    pub(super) observations: Vec<Observation>,
    /// Per seed: its normalized score to the horizon (empty without a range).
    pub(super) scores: Vec<f64>,
}

impl Prepared {
    /// The observations of the seeds at `idx` (a bootstrap resample).
    pub(super) fn observations_at(&self, idx: &[usize]) -> Vec<Observation> {
        idx.iter().map(|&i| self.observations[i]).collect()
    }

    /// The scores of the seeds at `idx`.
    pub(super) fn scores_at(&self, idx: &[usize]) -> Vec<f64> {
        idx.iter().map(|&i| self.scores[i]).collect()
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

/// Step curves and per-seed segment statistics of one method; its times to
/// `threshold` when there is one (scores come later, with the horizon:
/// [`set_scores`]).
pub(super) fn prepare(
    name: String,
    runs: Vec<RunData>,
    window: usize,
    threshold: Option<f64>,
    cfg: &StatsConfig,
) -> Prepared {
    let segment = stats::window_for(runs[0].len(), cfg.segment_fraction);
    let curves: Vec<StepCurve> = runs
        .iter()
        .map(|r| {
            StepCurve::new(
                r.cumulative_steps.clone(),
                stats::moving_average(&r.returns, window),
            )
        })
        .collect();
    let observations = match threshold {
        Some(t) => curves
            .iter()
            .map(|c| match c.crossing(t) {
                Some(x) => Observation::reached(x),
                None => Observation::censored(c.end()),
            })
            .collect(),
        None => Vec::new(),
    };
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
        observations,
        scores: Vec::new(),
    }
}

/// The horizon `H` (smallest total step count of any run) and its run.
pub(super) fn horizon(prepared: &[Prepared]) -> (u64, String) {
    prepared
        .iter()
        .flat_map(|p| p.runs.iter())
        .map(|r| (r.total_steps(), format!("{} seed {}", r.method, r.seed)))
        .min_by(|a, b| a.0.cmp(&b.0))
        .unwrap_or((0, String::new()))
}

/// Every run's normalized score to `horizon` over `range`.
pub(super) fn set_scores(p: &mut Prepared, horizon: u64, range: (f64, f64)) {
    p.scores = p
        .runs
        .iter()
        .map(|r| {
            score::normalized_score(&r.cumulative_steps, &r.returns, horizon, range).unwrap_or(0.0)
        })
        .collect();
}

/// The grid of cumulative steps the curves are sampled on: `points` steps
/// up to the longest run of any method.
pub(super) fn grid(prepared: &[Prepared], points: usize) -> Vec<u64> {
    let grid_end = prepared
        .iter()
        .flat_map(|p| p.curves.iter().map(StepCurve::end))
        .max()
        .unwrap_or(0);
    let mut grid: Vec<u64> = (1..=points as u64)
        .map(|k| ((grid_end as u128 * k as u128) / points as u128) as u64)
        .filter(|&x| x > 0)
        .collect();
    grid.dedup();
    grid
}
