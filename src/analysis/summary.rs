//! The summary of one environment's results (`summary.json`): the entry
//! point [`summarize_env`] reads the runs of [`EnvResults`] and combines
//!
//! - [`super::protocol`]: the threshold and the score's return range, as the
//!   environment file declares them;
//! - [`super::aggregate`]: per-method curves and summaries, each run's time
//!   to threshold (Kaplan–Meier per method) and normalized score;
//! - [`super::compare`]: each method against a baseline, with bootstrap
//!   intervals over seeds (RMST and median ratios, probability of
//!   improvement, jumpstart, asymptotic gain, steps-per-episode reduction);
//! - the headline comparison: the best transfer method against the strongest
//!   baseline, both chosen by their scores on the tuning runs (the file's
//!   `[selection]`), never on the seeds that evaluate them;
//! - [`super::claims`]: the paper's claims checked against those comparisons;
//!
//! plus the warnings a reader must see (unequal episode counts, an undefined
//! threshold, flagged Q-tables, single seeds, an unsolved teacher). The
//! definitions are in `docs/METHODS.md` §7 and in the module docs above.

use super::aggregate;
pub use super::aggregate::{seeds_text, MethodCurves, MethodSummary, Protocol, StatsConfig};
use super::claims::check_claims;
pub use super::claims::{ClaimCheck, ClaimUnit, Verdict};
use super::compare::compare_all;
pub use super::compare::Comparison;
use super::prepared::{self, Prepared};
use super::results::{EnvResults, TeacherInfo};
pub use super::stats::fnv1a;
use crate::error::{Error, Result};
use crate::evaluation::Selection;
use crate::method::table::{self as methods, Role};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Everything measured in one environment: the content of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvSummary {
    pub env: String,
    /// Crate version that computed it.
    pub cadent_version: String,
    pub config: StatsConfig,
    /// Smoothing window in episodes.
    pub smoothing_window: usize,
    /// The threshold, the score's range and the horizon.
    pub protocol: Protocol,
    /// From `teacher.json`, when it is beside the runs.
    pub teacher: Option<TeacherInfo>,
    /// `dfa.dot` found beside the runs.
    pub dfa_present: bool,
    pub warnings: Vec<String>,
    pub claims: Vec<ClaimCheck>,
    pub comparisons: Vec<Comparison>,
    pub methods: Vec<MethodSummary>,
    /// The best transfer method against the strongest baseline, both
    /// chosen on the tuning runs (`None` without a `[selection]` that scores
    /// a method of each side).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strongest_baseline: Option<StrongestBaseline>,
    /// `P(X > Y)` of the normalized scores for every pair of methods, in
    /// `methods` order (`[x][y]`; `None` on the diagonal or without scores).
    #[serde(default)]
    pub probability_of_improvement: Vec<Vec<Option<f64>>>,
    /// The environment file's `[selection]`: tuning scores and search costs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tuning: Option<Selection>,
    /// Cumulative steps of the grid the `grid_*` curves are sampled on.
    pub grid: Vec<u64>,
    /// Methods whose runs were recorded outside cadent's learner (manifest
    /// `external`), with what recorded them; their legend labels end in
    /// [`EXTERNAL_MARK`].
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub external: BTreeMap<String, String>,
}

/// The comparison a reader needs to judge "fewer samples than the strongest
/// baseline": among the baselines present (the rows of the method table
/// with the reference or baseline role: `no_transfer`, `crm`, `ad`,
/// `ad_blend`, `ad_potential`, `pd`, and the classic mapped transfers
/// `q_reuse`, `policy_reuse`, `potential_mapped`, `pd_mapped`) the one whose
/// chosen values scored best on its tuning runs, against the transfer
/// method (`cadent`, its extensions, `potential_gated`, `shaping_gated` and
/// the mapped CADENT variants) that did. Chosen before the evaluation seeds
/// are looked at, so the comparison's interval is not inflated by picking
/// the best of many on the same seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StrongestBaseline {
    pub best_transfer: String,
    pub strongest_baseline: String,
    /// Their tuning scores, and which runs they are from.
    pub transfer_score: f64,
    pub baseline_score: f64,
    pub selection_runs: String,
    /// `best_transfer` against `strongest_baseline`.
    pub comparison: Comparison,
}

/// What the legend label of an external method ends with.
pub const EXTERNAL_MARK: &str = " (external)";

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
    let used = prepared::used_runs(env, &names, &mut warnings);
    let window = prepared::smoothing_window(&used, cfg);
    let declared = super::protocol::declared(env, cfg, &mut warnings);
    let mut prepared: Vec<Prepared> = used
        .into_iter()
        .map(|(name, runs)| prepared::prepare(name, runs, window, declared.threshold, cfg))
        .collect();
    let (horizon, horizon_run) = prepared::horizon(&prepared);
    if let Some(range) = declared.return_range {
        for p in &mut prepared {
            prepared::set_scores(p, horizon, range);
        }
    }
    let protocol = Protocol {
        threshold: declared.threshold,
        threshold_source: declared.threshold_source.clone(),
        return_range: declared.return_range,
        return_range_source: declared.return_range_source.clone(),
        horizon,
        horizon_run,
    };
    let grid = prepared::grid(&prepared, cfg.grid_points);
    let external = external_methods(env);
    let mut methods: Vec<MethodSummary> = prepared
        .iter()
        .map(|p| {
            aggregate::summarize_method(&env.env, p, window, &protocol, &grid, cfg, &mut warnings)
        })
        .collect();
    for m in methods
        .iter_mut()
        .filter(|m| external.contains_key(&m.method))
    {
        m.display.push_str(EXTERNAL_MARK);
    }
    aggregate::method_warnings(&methods, &mut warnings);
    let comparisons = compare_all(&env.env, &prepared, horizon, cfg);
    let strongest_baseline = strongest(
        &env.env,
        &prepared,
        &comparisons,
        declared.selection.as_ref(),
        horizon,
        cfg,
        &mut warnings,
    );
    let probability_of_improvement = poi_matrix(&prepared);
    let claims = check_claims(&methods, &comparisons, &protocol);
    let teacher = env.teacher.as_ref().map(TeacherInfo::from_json);
    if let Some(t) = teacher.as_ref().filter(|t| t.solved == Some(false)) {
        warnings.push(format!(
            "the teacher did not reach its target success (greedy success {} < target {}): every transfer method learns from an unsolved teacher",
            t.greedy_success.map_or("?".into(), |x| x.to_string()),
            t.target_success.map_or("?".into(), |x| x.to_string())
        ));
    }
    if !prepared
        .iter()
        .any(|p| p.name == methods::role_name(Role::Proposed))
    {
        warnings.push("no `cadent` runs: the paper's claims cannot be checked".to_string());
    }
    Ok(EnvSummary {
        env: env.env.clone(),
        cadent_version: env!("CARGO_PKG_VERSION").to_string(),
        config: cfg.clone(),
        smoothing_window: window,
        protocol,
        teacher,
        dfa_present: env.dfa_dot.is_some(),
        warnings,
        claims,
        comparisons,
        methods,
        strongest_baseline,
        probability_of_improvement,
        tuning: declared.selection.clone().filter(|s| !s.is_empty()),
        grid,
        external,
    })
}

/// [`StrongestBaseline`] of one environment, from the tuning scores of
/// `selection` (a warning says why when there is none).
fn strongest(
    env: &str,
    prepared: &[Prepared],
    comparisons: &[Comparison],
    selection: Option<&Selection>,
    horizon: u64,
    cfg: &StatsConfig,
    warnings: &mut Vec<String>,
) -> Option<StrongestBaseline> {
    let of_side = |keep: fn(&methods::MethodInfo) -> bool| -> Vec<&str> {
        prepared
            .iter()
            .map(|p| p.name.as_str())
            .filter(|n| methods::info(n).is_some_and(keep))
            .collect()
    };
    let baselines = of_side(|i| i.is_comparison_baseline());
    let transfers = of_side(|i| i.is_transfer_candidate());
    if baselines.is_empty() || transfers.is_empty() {
        return None;
    }
    let Some(sel) = selection.filter(|s| !s.score.is_empty()) else {
        warnings.push(
            "no `[selection]` scores from tuning runs in the environment file: the best transfer method and the strongest baseline are not chosen (choosing them on the evaluation seeds would fit those seeds)".to_string(),
        );
        return None;
    };
    let (Some(transfer), Some(baseline)) = (sel.best(&transfers), sel.best(&baselines)) else {
        warnings.push(
            "the environment file's `[selection]` scores no method of this comparison's baselines or of its transfer methods: no headline comparison".to_string(),
        );
        return None;
    };
    let comparison = match comparisons
        .iter()
        .find(|c| c.method == transfer && c.baseline == baseline)
    {
        Some(c) => c.clone(),
        None => {
            let find = |n: &str| prepared.iter().find(|p| p.name == n);
            super::compare::compare(env, find(transfer)?, find(baseline)?, horizon, cfg)
        }
    };
    Some(StrongestBaseline {
        best_transfer: transfer.to_string(),
        strongest_baseline: baseline.to_string(),
        transfer_score: sel.score[transfer],
        baseline_score: sel.score[baseline],
        selection_runs: sel.runs.clone(),
        comparison,
    })
}

/// `P(X > Y)` of the normalized scores for every ordered pair.
fn poi_matrix(prepared: &[Prepared]) -> Vec<Vec<Option<f64>>> {
    prepared
        .iter()
        .map(|x| {
            prepared
                .iter()
                .map(|y| {
                    (x.name != y.name)
                        .then(|| super::score::probability_of_improvement(&x.scores, &y.scores))
                        .flatten()
                })
                .collect()
        })
        .collect()
}

/// The methods whose manifests mark them external, with their recorder.
fn external_methods(env: &EnvResults) -> BTreeMap<String, String> {
    env.methods
        .iter()
        .filter_map(|(name, runs)| {
            runs.iter()
                .find_map(|r| r.manifest.as_ref()?.external.as_ref())
                .map(|x| (name.clone(), x.recorder.clone()))
        })
        .collect()
}
