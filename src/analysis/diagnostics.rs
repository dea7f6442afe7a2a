//! What a method's runs say beyond their returns: the greedy evaluations
//! (`learning.eval_every`) and the manifests' diagnostics (Q-table range,
//! trust-gate telemetry, docs/METHODS.md §8), aggregated over seeds.

use super::prepared::Prepared;
use super::results::RunManifest;
use super::stats::{self, MeanSe};
use crate::learn::telemetry::GateTelemetry;
use crate::method::table as methods;
use serde::{Deserialize, Serialize};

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
pub(super) fn gate_summary(manifests: &[&RunManifest]) -> Option<GateSummary> {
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

/// The greedy evaluations of a method at the points every evaluated seed has.
pub(super) fn greedy_summary(p: &Prepared) -> Option<GreedySummary> {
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
pub(super) struct ManifestFacts {
    pub(super) q_max_abs: Option<f64>,
    pub(super) q_min: Option<f64>,
    pub(super) q_max: Option<f64>,
    pub(super) q_allowed: Option<(f64, f64)>,
    pub(super) teacher_dominated_share: Option<MeanSe>,
    pub(super) gate: Option<GateSummary>,
}

pub(super) fn manifest_facts(p: &Prepared, has_any_trust: bool) -> ManifestFacts {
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
