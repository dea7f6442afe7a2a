//! The summary of one environment's results (`summary.json`): the entry
//! point [`summarize_env`] reads the runs of [`EnvResults`] and combines
//!
//! - [`super::aggregate`]: per-method curves and summaries, the threshold and
//!   steps/episodes to threshold;
//! - [`super::compare`]: each method against a baseline, with bootstrap
//!   intervals over seeds (sample-efficiency ratio, jumpstart, asymptotic
//!   gain, steps-per-episode reduction);
//! - [`super::claims`]: the paper's claims checked against those comparisons;
//!
//! plus the warnings a reader must see (unequal episode counts, an undefined
//! threshold, flagged Q-tables, single seeds, an unsolved teacher). The
//! definitions are in `docs/METHODS.md` §7 and in the module docs above.

use super::aggregate::{self, Prepared};
pub use super::aggregate::{seeds_text, MethodCurves, MethodSummary, StatsConfig, Threshold};
use super::claims::check_claims;
pub use super::claims::{ClaimCheck, ClaimUnit, Verdict};
use super::compare::compare_all;
pub use super::compare::Comparison;
use super::results::{EnvResults, TeacherInfo};
pub use super::stats::fnv1a;
use crate::error::{Error, Result};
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
    pub threshold: Threshold,
    /// From `teacher.json`, when it is beside the runs.
    pub teacher: Option<TeacherInfo>,
    /// `dfa.dot` found beside the runs.
    pub dfa_present: bool,
    pub warnings: Vec<String>,
    pub claims: Vec<ClaimCheck>,
    pub comparisons: Vec<Comparison>,
    pub methods: Vec<MethodSummary>,
    /// The best transfer method against the strongest baseline, by steps
    /// to threshold (`None` without the threshold or without either side).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strongest_baseline: Option<StrongestBaseline>,
    /// Cumulative steps of the grid the `grid_*` curves are sampled on.
    pub grid: Vec<u64>,
    /// Methods whose runs were recorded outside cadent's learner (manifest
    /// `external`), with what recorded them; their legend labels end in
    /// [`EXTERNAL_MARK`].
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub external: BTreeMap<String, String>,
}

/// The comparison a reader needs to judge "fewer samples than the strongest
/// baseline": among the baselines (the reference and every `Baseline` row of
/// the method table: `no_transfer`, `crm`, `ad`, `ad_blend`, `ad_potential`,
/// `pd`) the one with the fewest steps to threshold, against the transfer
/// method (`cadent`, its extensions and the mapped methods) with the fewest.
/// A method that never reached the threshold ranks after every one that did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StrongestBaseline {
    pub best_transfer: String,
    pub strongest_baseline: String,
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
    let used = aggregate::used_runs(env, &names, &mut warnings);
    let window = aggregate::smoothing_window(&used, cfg);
    let prepared: Vec<Prepared> = used
        .into_iter()
        .map(|(name, runs)| aggregate::prepare(name, runs, window, cfg))
        .collect();
    let threshold = aggregate::threshold(&prepared, cfg.threshold_fraction, &mut warnings);
    let grid = aggregate::grid(&prepared, cfg.grid_points);
    let external = external_methods(env);
    let mut methods: Vec<MethodSummary> = prepared
        .iter()
        .map(|p| aggregate::summarize_method(p, window, threshold.value, &grid, &mut warnings))
        .collect();
    for m in methods
        .iter_mut()
        .filter(|m| external.contains_key(&m.method))
    {
        m.display.push_str(EXTERNAL_MARK);
    }
    aggregate::method_warnings(&methods, &mut warnings);
    let comparisons = compare_all(&env.env, &prepared, threshold.value, cfg);
    let strongest_baseline = strongest(
        &env.env,
        &prepared,
        &methods,
        &comparisons,
        threshold.value,
        cfg,
    );
    let claims = check_claims(&methods, &comparisons, &threshold);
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
        threshold,
        teacher,
        dfa_present: env.dfa_dot.is_some(),
        warnings,
        claims,
        comparisons,
        methods,
        strongest_baseline,
        grid,
        external,
    })
}

/// [`StrongestBaseline`] of one environment.
fn strongest(
    env: &str,
    prepared: &[Prepared],
    methods: &[MethodSummary],
    comparisons: &[Comparison],
    threshold: Option<f64>,
    cfg: &StatsConfig,
) -> Option<StrongestBaseline> {
    threshold?;
    let rank = |m: &MethodSummary| {
        m.steps_to_threshold
            .map(|c| (c.is_censored(), c.steps()))
            .unwrap_or((true, u64::MAX))
    };
    let best_of = |keep: fn(&methods::MethodInfo) -> bool| {
        methods
            .iter()
            .filter(|m| methods::info(&m.method).is_some_and(keep))
            .min_by_key(|m| rank(m))
    };
    let baseline = best_of(|i| i.is_comparison_baseline())?;
    let transfer = best_of(|i| matches!(i.role, Role::Proposed | Role::Extension | Role::Mapped))?;
    let comparison = match comparisons
        .iter()
        .find(|c| c.method == transfer.method && c.baseline == baseline.method)
    {
        Some(c) => c.clone(),
        None => {
            let find = |n: &str| prepared.iter().find(|p| p.name == n);
            super::compare::compare(
                env,
                find(&transfer.method)?,
                find(&baseline.method)?,
                threshold,
                cfg,
            )
        }
    };
    Some(StrongestBaseline {
        best_transfer: transfer.method.clone(),
        strongest_baseline: baseline.method.clone(),
        comparison,
    })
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
