//! Scores across environments (Agarwal et al. 2021): for the methods run in
//! every environment of a results tree, the IQM of the normalized scores
//! over all (environment, seed) runs and the probability of improvement over
//! the reference (the mean over environments of `P(X_e > Y_e)`), with
//! stratified bootstrap intervals (seeds resampled within each environment);
//! and the headline comparison's probability of improvement averaged the
//! same way over the environments that have one.

use super::score;
use super::stats::{fnv1a, Interval};
use super::summary::{EnvSummary, StatsConfig};
use crate::method::table::{self as methods, Role};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The aggregate over environments (`DIR/across.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Across {
    pub environments: Vec<String>,
    /// The method the probability of improvement is measured against.
    pub reference: String,
    /// Methods with scores in every environment, in method-table order.
    pub methods: Vec<AcrossMethod>,
    /// `P(best transfer > strongest baseline)` over the environments with a headline.
    pub headline: Option<AcrossHeadline>,
}

/// One method over every environment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AcrossMethod {
    pub method: String,
    /// (environment, seed) runs.
    pub runs: usize,
    pub iqm: Interval,
    /// `P(method > reference)` (`None` for the reference itself).
    pub vs_reference: Option<Interval>,
}

/// The headline comparisons averaged over environments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AcrossHeadline {
    pub environments: usize,
    /// `(environment, best transfer method, strongest baseline)`.
    pub pairs: Vec<(String, String, String)>,
    pub interval: Interval,
}

fn scores<'a>(e: &'a EnvSummary, method: &str) -> Option<&'a [f64]> {
    e.method(method)?
        .score
        .as_ref()
        .map(|s| s.per_seed.as_slice())
}

/// The aggregate of `summaries` (`None` with fewer than two environments).
pub fn across(summaries: &[EnvSummary], cfg: &StatsConfig) -> Option<Across> {
    if summaries.len() < 2 {
        return None;
    }
    let reference = methods::role_name(Role::Reference).to_string();
    let rng = |tag: &str| ChaCha8Rng::seed_from_u64(cfg.bootstrap_seed ^ fnv1a(tag));
    let (n, level) = (cfg.bootstrap_resamples, cfg.confidence_level);
    let mut out = Vec::new();
    for info in methods::METHODS {
        let strata: Option<Vec<&[f64]>> = summaries.iter().map(|e| scores(e, info.name)).collect();
        let Some(strata) = strata else { continue };
        let iqm = score::stratified_bootstrap(
            &strata,
            n,
            level,
            &mut rng(&format!("across/{}/iqm", info.name)),
            score::pooled_iqm,
        )?;
        let vs_reference = if info.name == reference {
            None
        } else {
            summaries
                .iter()
                .map(|e| scores(e, &reference))
                .collect::<Option<Vec<&[f64]>>>()
                .and_then(|refs| {
                    let pairs: Vec<&[f64]> = strata
                        .iter()
                        .zip(&refs)
                        .flat_map(|(x, y)| [*x, *y])
                        .collect();
                    score::stratified_bootstrap(
                        &pairs,
                        n,
                        level,
                        &mut rng(&format!("across/{}/{reference}", info.name)),
                        score::mean_probability_of_improvement,
                    )
                })
        };
        out.push(AcrossMethod {
            method: info.name.to_string(),
            runs: strata.iter().map(|s| s.len()).sum(),
            iqm,
            vs_reference,
        });
    }
    let mut pairs = Vec::new();
    let mut strata: Vec<&[f64]> = Vec::new();
    for e in summaries {
        let Some(h) = &e.strongest_baseline else {
            continue;
        };
        if let (Some(x), Some(y)) = (
            scores(e, &h.best_transfer),
            scores(e, &h.strongest_baseline),
        ) {
            pairs.push((
                e.env.clone(),
                h.best_transfer.clone(),
                h.strongest_baseline.clone(),
            ));
            strata.extend([x, y]);
        }
    }
    let headline = (!pairs.is_empty())
        .then(|| {
            score::stratified_bootstrap(
                &strata,
                n,
                level,
                &mut rng("across/headline"),
                score::mean_probability_of_improvement,
            )
        })
        .flatten()
        .map(|interval| AcrossHeadline {
            environments: pairs.len(),
            pairs,
            interval,
        });
    Some(Across {
        environments: summaries.iter().map(|e| e.env.clone()).collect(),
        reference,
        methods: out,
        headline,
    })
}
