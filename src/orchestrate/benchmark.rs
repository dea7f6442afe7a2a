//! Evaluation on held-out instances (`cadent benchmark`, docs/METHODS.md
//! §13): every method on the target instances of a split, each taught by
//! the teacher of the source instance the file's pairing rule gives it, and
//! measured against `no_transfer` on the same (instance, seed) pairs.
//!
//! The runs are an instance study ([`super::study`], kind
//! [`StudyKind::Instances`]): one cell per target instance, its runs in
//! `DIR/<env>/sweep/benchmark-<split>/instance-<id>/`, resumed, sharded and
//! merged like any study. From them, per method:
//!
//! - **per-instance gain**: the threshold-free normalized score
//!   ([`crate::analysis::score`], to the cell's horizon `H`) minus
//!   `no_transfer`'s, per seed; mean and 95% percentile-bootstrap interval
//!   over the paired seeds;
//! - **IQM of the gains** over all (instance, seed) pairs, with a stratified
//!   bootstrap interval (seeds resampled within each instance);
//! - **probability of improvement** `P(X > Y)` over `no_transfer` and over
//!   the file's strongest baseline (chosen on the tuning runs, `[selection]`):
//!   the mean over instances of the per-instance Mann–Whitney statistic over
//!   seeds, with a stratified bootstrap interval;
//! - **negative-transfer rate**: the share of instances whose gain interval
//!   lies below 0, with its 95% Wilson interval;
//! - the mapped teacher's own greedy return on each instance (acting alone
//!   through χ), beside the gains, to show whether a gate refuses advice
//!   where the advice is bad;
//! - with `--randomized-teacher a..b`, the comparison with a second arm in
//!   which one teacher trained on source instances `a..b` teaches every
//!   instance ([`super::randomized`]).

use super::randomized::{self, RandomizedComparison};
use super::study::{cell_instance, gain, Gain, StudyKind, StudyReport};
use crate::analysis::results::load_env;
use crate::analysis::score::{mean_probability_of_improvement, pooled_iqm, stratified_bootstrap};
use crate::analysis::stats::{fnv1a, Interval};
use crate::analysis::summary::{summarize_env, StatsConfig};
use crate::error::{Error, Result};
use crate::method::{Method, Role};
use crate::plot::{Figure, HLine, Panel, Series};
use crate::store::{write_report, Layout};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// One method on one instance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InstanceGain {
    pub instance: u64,
    /// Normalized score minus `no_transfer`'s, per seed.
    pub gain: Gain,
    /// The mapped teacher's greedy return on this instance (acting alone).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teacher_alone: Option<f64>,
}

/// One method over the split.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchmarkMethod {
    pub method: Method,
    /// `baseline` or `transfer` (the method table's role).
    pub role: String,
    pub per_instance: Vec<InstanceGain>,
    /// IQM of the gains over (instance, seed), stratified bootstrap interval.
    pub iqm_gain: Option<Interval>,
    /// `P(method > no_transfer)`, mean over instances.
    pub poi_reference: Option<Interval>,
    /// `P(method > strongest baseline)`, mean over instances.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poi_strongest: Option<Interval>,
    /// Instances whose gain interval lies below 0.
    pub negative: usize,
    /// `negative / instances`, with its 95% Wilson interval.
    pub negative_rate: Rate,
}

/// The benchmark of one environment on one split.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchmarkReport {
    pub env: String,
    pub split: String,
    pub instances: Vec<u64>,
    pub seeds: Vec<u64>,
    /// The file's strongest baseline and best transfer method, as chosen on
    /// the tuning runs (`[selection]`), when it has them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strongest_baseline: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub best_transfer: Option<String>,
    pub methods: Vec<BenchmarkMethod>,
    /// With `--randomized-teacher`: every teacher-reading method again, on
    /// the same instances and seeds, taught by one teacher trained on a
    /// range of source instances ([`super::randomized`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub randomized_teacher: Option<RandomizedComparison>,
}

/// A share with its 95% Wilson score interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rate {
    pub estimate: f64,
    pub low: f64,
    pub high: f64,
}

/// The 95% Wilson score interval of `k` successes in `n`.
pub fn wilson(k: usize, n: usize) -> Rate {
    if n == 0 {
        return Rate {
            estimate: 0.0,
            low: 0.0,
            high: 1.0,
        };
    }
    let (k, n, z) = (k as f64, n as f64, 1.959_963_984_540_054);
    let p = k / n;
    let den = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / den;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / den;
    Rate {
        estimate: p,
        low: (centre - half).max(0.0),
        high: (centre + half).min(1.0),
    }
}

/// The benchmark's report from an instance study's report and its runs.
pub fn report(study: &StudyReport, layout: &Layout) -> Result<BenchmarkReport> {
    let plan = &study.plan;
    debug_assert_eq!(plan.kind, StudyKind::Instances);
    let cfg = StatsConfig::default();
    let reference = plan.reference;
    // Per cell: every method's normalized score per seed (plan seed order).
    let mut scores: Vec<Vec<(Method, Vec<f64>)>> = Vec::new();
    let mut selection = (None, None);
    for c in &plan.cells {
        let dir = plan.cell_layout(layout, c).env_dir(&plan.env);
        let mut env = load_env(&dir)?;
        let names: Vec<&str> = plan.methods.iter().map(|m| m.name()).collect();
        env.methods.retain(|k, _| names.contains(&k.as_str()));
        let summary = summarize_env(&env, &cfg)?;
        if let Some(sb) = &summary.strongest_baseline {
            selection = (
                Some(sb.strongest_baseline.clone()),
                Some(sb.best_transfer.clone()),
            );
        }
        let mut per_method = Vec::new();
        for &m in &plan.methods {
            let ms = summary
                .method(m.name())
                .ok_or_else(|| Error::Input(format!("cell `{}`: no runs of {m}", c.label)))?;
            let score = ms.score.as_ref().ok_or_else(|| {
                Error::Input(format!(
                    "{}: no normalized score (declare [evaluation] return_min and return_max)",
                    plan.env
                ))
            })?;
            let v: Vec<f64> = plan
                .seeds
                .iter()
                .map(|s| {
                    ms.seeds
                        .iter()
                        .position(|x| x == s)
                        .map(|i| score.per_seed[i])
                        .ok_or_else(|| {
                            Error::Input(format!("cell `{}`: no run of {m} seed {s}", c.label))
                        })
                })
                .collect::<Result<_>>()?;
            per_method.push((m, v));
        }
        scores.push(per_method);
    }
    let of = |cell: &[(Method, Vec<f64>)], m: Method| -> Vec<f64> {
        cell.iter()
            .find(|(x, _)| *x == m)
            .map(|(_, v)| v.clone())
            .unwrap_or_default()
    };
    let strongest = selection
        .0
        .as_deref()
        .and_then(|n| plan.methods.iter().copied().find(|m| m.name() == n));
    let mut methods = Vec::new();
    for &m in plan.methods.iter().filter(|&&m| m != reference) {
        let mut per_instance = Vec::new();
        let mut strata = Vec::new();
        for (cell, (c, result)) in scores.iter().zip(plan.cells.iter().zip(&study.cells)) {
            let (x, y) = (of(cell, m), of(cell, reference));
            let d: Vec<f64> = x.iter().zip(&y).map(|(a, b)| a - b).collect();
            let tag = format!("{}/{}/{}/{m}", plan.env, plan.name, c.label);
            per_instance.push(InstanceGain {
                instance: cell_instance(&c.label)?,
                gain: gain(d.clone(), &tag, &cfg),
                teacher_alone: result.teacher_on_target.as_ref().map(|t| t.mean()),
            });
            strata.push(d);
        }
        let seed = |what: &str| {
            ChaCha8Rng::seed_from_u64(
                cfg.bootstrap_seed ^ fnv1a(&format!("{}/{}/{m}/{what}", plan.env, plan.name)),
            )
        };
        let refs: Vec<&[f64]> = strata.iter().map(Vec::as_slice).collect();
        let iqm_gain = stratified_bootstrap(
            &refs,
            cfg.bootstrap_resamples,
            cfg.confidence_level,
            &mut seed("iqm"),
            pooled_iqm,
        );
        let poi = |other: Method, what: &str| {
            let pairs: Vec<Vec<f64>> = scores
                .iter()
                .flat_map(|cell| [of(cell, m), of(cell, other)])
                .collect();
            let refs: Vec<&[f64]> = pairs.iter().map(Vec::as_slice).collect();
            stratified_bootstrap(
                &refs,
                cfg.bootstrap_resamples,
                cfg.confidence_level,
                &mut seed(what),
                mean_probability_of_improvement,
            )
        };
        let negative = per_instance
            .iter()
            .filter(|g| g.gain.interval.as_ref().is_some_and(|i| i.high < 0.0))
            .count();
        methods.push(BenchmarkMethod {
            method: m,
            role: match m.info().role {
                Role::Baseline => "baseline".into(),
                _ => "transfer".into(),
            },
            negative_rate: wilson(negative, per_instance.len()),
            negative,
            per_instance,
            iqm_gain,
            poi_reference: poi(reference, "poi-reference"),
            poi_strongest: strongest
                .filter(|s| *s != m)
                .and_then(|s| poi(s, "poi-strongest")),
        });
    }
    let randomized_teacher = match &plan.randomized {
        Some(name) => {
            let rplan = randomized::load_plan(layout, plan, name)?;
            Some(randomized::compare(study, &rplan, layout)?)
        }
        None => None,
    };
    Ok(BenchmarkReport {
        randomized_teacher,
        env: plan.env.clone(),
        split: plan.name.trim_start_matches("benchmark-").to_string(),
        instances: plan
            .cells
            .iter()
            .map(|c| cell_instance(&c.label))
            .collect::<Result<_>>()?,
        seeds: plan.seeds.clone(),
        strongest_baseline: selection.0,
        best_transfer: selection.1,
        methods,
    })
}

fn interval_text(i: &Option<Interval>, digits: usize) -> String {
    i.as_ref().map_or("—".into(), |i| {
        format!(
            "{:.d$} [{:.d$}, {:.d$}]",
            i.estimate,
            i.low,
            i.high,
            d = digits
        )
    })
}

/// The report as a Markdown table, one row per method.
pub fn markdown(r: &BenchmarkReport) -> String {
    let mut s = format!(
        "### {} — held-out `{}` instances\n\n{} instances ({}) × {} seeds; gain = normalized score − `no_transfer`'s, per (instance, seed); strongest baseline (from the tuning runs): {}.\n\n",
        r.env,
        r.split,
        r.instances.len(),
        ids_text(&r.instances),
        r.seeds.len(),
        r.strongest_baseline
            .as_deref()
            .map_or("none declared".to_string(), |b| format!("`{b}`"))
    );
    s.push_str("| method | role | IQM gain [95% CI] | P(> no_transfer) [95% CI] | P(> strongest baseline) [95% CI] | negative transfer: instances (rate [95% CI]) |\n|---|---|---|---|---|---|\n");
    for m in &r.methods {
        s.push_str(&format!(
            "| `{}` | {} | {} | {} | {} | {}/{} ({:.2} [{:.2}, {:.2}]) |\n",
            m.method.name(),
            m.role,
            interval_text(&m.iqm_gain, 3),
            interval_text(&m.poi_reference, 2),
            interval_text(&m.poi_strongest, 2),
            m.negative,
            m.per_instance.len(),
            m.negative_rate.estimate,
            m.negative_rate.low,
            m.negative_rate.high
        ));
    }
    if let Some(c) = &r.randomized_teacher {
        s.push_str(&randomized::markdown(c));
    }
    s
}

/// `600–604` for a run of ids, else the ids joined.
fn ids_text(ids: &[u64]) -> String {
    match (ids.first(), ids.last()) {
        (Some(a), Some(b)) if ids.len() as u64 == b - a + 1 && a != b => format!("{a}–{b}"),
        _ => ids
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// Two figures: every method's per-instance gains, sorted (the distribution
/// of gains); and each instance's gain against the mapped teacher's own
/// greedy return there (when the study measured it).
pub fn figures(r: &BenchmarkReport) -> Vec<(String, Figure)> {
    let color = |m: Method| crate::plot::style::method_color(m.name());
    let sorted = r
        .methods
        .iter()
        .map(|m| {
            let mut g: Vec<(f64, f64)> = m
                .per_instance
                .iter()
                .map(|g| (g.gain.mean, g.gain.standard_error))
                .collect();
            g.sort_by(|a, b| a.0.total_cmp(&b.0));
            let n = g.len().max(1) as f64;
            Series {
                label: m.method.info().display.to_string(),
                color: color(m.method),
                points: g
                    .iter()
                    .enumerate()
                    .map(|(i, (y, se))| ((i as f64 + 0.5) / n, *y, *se))
                    .collect(),
                dashed: m.role == "baseline",
                markers: true,
            }
        })
        .collect();
    let zero = HLine {
        label: "no gain".into(),
        y: 0.0,
        color: crate::plot::style::THRESHOLD_COLOR,
    };
    let subtitle = format!(
        "{} held-out `{}` instances × {} seeds; gain = normalized score − no_transfer's; each point one instance, mean ± 1 SE over seeds",
        r.instances.len(),
        r.split,
        r.seeds.len()
    );
    let mut out = vec![(
        format!("benchmark-{}-gains", r.split),
        Figure {
            title: format!("Transfer gain over held-out instances — {}", r.env),
            subtitle: subtitle.clone(),
            panels: vec![Panel {
                title: "per-instance gains, sorted (baselines dashed)".into(),
                x_label: "fraction of instances".into(),
                y_label: "gain in normalized score".into(),
                series: sorted,
                hlines: vec![zero.clone()],
                log_x: false,
            }],
            columns: 1,
        },
    )];
    let against: Vec<Series> = r
        .methods
        .iter()
        .filter(|m| m.method.info().uses_mapping())
        .map(|m| Series {
            label: m.method.info().display.to_string(),
            color: color(m.method),
            points: m
                .per_instance
                .iter()
                .filter_map(|g| Some((g.teacher_alone?, g.gain.mean, g.gain.standard_error)))
                .collect(),
            dashed: false,
            markers: true,
        })
        .filter(|s| !s.points.is_empty())
        .collect();
    if !against.is_empty() {
        out.push((
            format!("benchmark-{}-teacher", r.split),
            Figure {
                title: format!("Gain against the teacher's own return — {}", r.env),
                subtitle,
                panels: vec![Panel {
                    title: "mapped methods: does a method gain where the advice is good?".into(),
                    x_label: "mapped teacher's greedy return on the instance (alone, through χ)"
                        .into(),
                    y_label: "gain in normalized score".into(),
                    series: against,
                    hlines: vec![zero],
                    log_x: false,
                }],
                columns: 1,
            },
        ));
    }
    out
}

/// Writes `DIR/<env>/benchmark-<split>.json|md` and the figures; returns the files.
pub fn write_outputs(r: &BenchmarkReport, layout: &Layout) -> Result<Vec<PathBuf>> {
    let dir = layout.env_dir(&r.env);
    let json = dir.join(format!("benchmark-{}.json", r.split));
    let mut files = write_report(&json, r, &markdown(r))?;
    files.extend(crate::plot::write_figures(
        &dir.join("figures"),
        figures(r),
    )?);
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_matches_hand_computed_values() {
        // k = 0 of 10: [0, z²/(n+z²)] = [0, 0.2775].
        let w = wilson(0, 10);
        assert_eq!((w.estimate, w.low), (0.0, 0.0));
        assert!((w.high - 0.277_53).abs() < 1e-4, "{w:?}");
        // k = 5 of 10: 0.5 ± 0.3005 / 1.3841 → [0.2366, 0.7634].
        let w = wilson(5, 10);
        assert!(
            (w.low - 0.236_6).abs() < 1e-3 && (w.high - 0.763_4).abs() < 1e-3,
            "{w:?}"
        );
        assert_eq!(wilson(0, 0).high, 1.0);
    }
}
