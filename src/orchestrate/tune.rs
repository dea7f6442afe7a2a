//! Hyperparameter search with an equal budget per method (`docs/METHODS.md`
//! §6: the defaults of k, θ, η, λ_AD and λ_PD are chosen per environment by
//! a documented search that gives every method the same budget).
//!
//! Protocol of [`tune`]:
//! - every transfer method family (`ad`, `ad_blend`, `pd`, `cadent`) gets the
//!   same number of trials; trial 0 is the file's current values, the others
//!   are drawn by seeded random search from [`space`] (log-uniform where the
//!   scale is unknown);
//! - each trial runs the method on the target variant for the file's episode
//!   budget on tuning seeds `10000..10000+S`, disjoint from the evaluation
//!   seeds `0..N` of `run` and `experiment`, so the search does not fit them;
//! - the score is the mean extrinsic return over all episodes (the area under
//!   the reward-per-episode curve, which rewards sample efficiency), averaged
//!   over seeds; a trial whose Q-table left the range the rewards allow in any
//!   seed is disqualified (shown, never selected);
//! - the best trial per method is reported as a `[transfer.<method>]` table.
//!   The CADENT ablations use `cadent`'s table, so they are not tuned separately.

use crate::analysis::stats::MeanSe;
use crate::config::{EnvConfig, TransferOverride};
use crate::error::Result;
use crate::learn::student::run_student;
use crate::learn::TeacherKnowledge;
use crate::method::hyper::{self, Param};
use crate::method::Method;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// First tuning seed (evaluation uses 0..N).
pub const TUNE_SEED_BASE: u64 = 10_000;

/// The hyperparameters searched for `m`, with their ranges, in draw order
/// (from the method table's `search` list and the hyperparameter table).
pub fn space(m: Method) -> Vec<&'static Param> {
    m.info()
        .search
        .iter()
        .map(|k| hyper::param(k).expect("the method table names hyperparameters"))
        .collect()
}

/// One evaluated configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trial {
    pub method: Method,
    pub trial: usize,
    /// `(key, value)` of the searched hyperparameters.
    pub values: Vec<(String, f64)>,
    /// Score per tuning seed (mean return over all episodes).
    pub scores: Vec<f64>,
    pub mean: f64,
    pub standard_error: f64,
    /// Some seed's Q-table left the allowed range: not selectable.
    pub disqualified: bool,
    /// Mean final success rate (last 10% of episodes) over seeds.
    pub final_success: f64,
}

/// The whole search.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TuneReport {
    pub env: String,
    pub config_hash: String,
    pub trials_per_method: usize,
    pub seeds: Vec<u64>,
    pub episodes: u64,
    pub search_seed: u64,
    /// The `no_transfer` reference score on the same seeds.
    pub no_transfer: Trial,
    pub trials: Vec<Trial>,
    /// Best trial index into `trials` per tuned method.
    pub best: Vec<(Method, usize)>,
}

/// Options of a search.
#[derive(Clone, Debug)]
pub struct TuneOptions {
    pub methods: Vec<Method>,
    pub trials: usize,
    pub seeds: u64,
    pub search_seed: u64,
}

/// (method, trial, searched values, override table) of one trial.
type Candidate = (Method, usize, Vec<(String, f64)>, Option<TransferOverride>);

/// Runs the search (all runs in parallel on the current rayon pool).
pub fn tune(
    cfg: &EnvConfig,
    teacher: &TeacherKnowledge,
    opts: &TuneOptions,
    progress: impl Fn() + Sync,
) -> Result<TuneReport> {
    let knowledge = Arc::new(teacher.clone());
    let mut rng = ChaCha8Rng::seed_from_u64(opts.search_seed);
    let mut configs: Vec<Candidate> = vec![(Method::NoTransfer, 0, vec![], None)];
    for &m in &opts.methods {
        let dims = space(m);
        for trial in 0..opts.trials {
            let mut o = cfg
                .file
                .transfer
                .override_for(m)
                .copied()
                .unwrap_or_default();
            let current = cfg.file.transfer.for_method(m);
            let mut values = Vec::new();
            for p in &dims {
                let d = p.search.expect("searched hyperparameters have a range");
                let v = if trial == 0 {
                    (p.get)(&current)
                } else if d.log {
                    (d.low.ln() + rng.random::<f64>() * (d.high.ln() - d.low.ln())).exp()
                } else {
                    d.low + rng.random::<f64>() * (d.high - d.low)
                };
                (p.set)(&mut o, v);
                values.push((p.name.to_string(), v));
            }
            configs.push((m, trial, values, Some(o)));
        }
    }
    let seeds: Vec<u64> = (0..opts.seeds).map(|i| TUNE_SEED_BASE + i).collect();
    let episodes = cfg.file.learning.episodes;
    let jobs: Vec<(usize, u64)> = (0..configs.len())
        .flat_map(|c| seeds.iter().map(move |&s| (c, s)))
        .collect();
    let results: Vec<Result<(f64, bool, f64)>> = jobs
        .par_iter()
        .map(|&(c, seed)| {
            let (m, _, _, o) = &configs[c];
            let mut trial_cfg = cfg.clone();
            if let (Some(o), Some(table)) = (o, m.info().table) {
                trial_cfg.file.transfer.set_table(table, *o);
            }
            let k = m.needs_teacher().then(|| knowledge.clone());
            let out = run_student(&trial_cfg, *m, seed, episodes, k, None, |_| {})?;
            progress();
            let score = out.rows.iter().map(|r| r.ret).sum::<f64>() / out.rows.len() as f64;
            Ok((
                score,
                out.diagnostics.q_out_of_range,
                out.diagnostics.final_success_rate,
            ))
        })
        .collect();
    let mut per: Vec<Vec<(f64, bool, f64)>> = vec![Vec::new(); configs.len()];
    for (&(c, _), r) in jobs.iter().zip(results) {
        per[c].push(r?);
    }
    let mut trials: Vec<Trial> = configs
        .iter()
        .zip(&per)
        .map(|((m, trial, values, _), rs)| {
            let scores: Vec<f64> = rs.iter().map(|r| r.0).collect();
            let score = MeanSe::of_by_variance(&scores);
            Trial {
                method: *m,
                trial: *trial,
                values: values.clone(),
                scores,
                mean: score.mean,
                standard_error: score.se,
                disqualified: rs.iter().any(|r| r.1),
                final_success: rs.iter().map(|r| r.2).sum::<f64>() / rs.len() as f64,
            }
        })
        .collect();
    let no_transfer = trials.remove(0);
    let mut best = Vec::new();
    for &m in &opts.methods {
        let pick = trials
            .iter()
            .enumerate()
            .filter(|(_, t)| t.method == m && !t.disqualified)
            .max_by(|a, b| {
                a.1.mean
                    .total_cmp(&b.1.mean)
                    .then(b.1.trial.cmp(&a.1.trial))
            });
        if let Some((i, _)) = pick {
            best.push((m, i));
        }
    }
    Ok(TuneReport {
        env: cfg.name().to_string(),
        config_hash: cfg.hash(),
        trials_per_method: opts.trials,
        seeds,
        episodes,
        search_seed: opts.search_seed,
        no_transfer,
        trials,
        best,
    })
}

/// The best values as TOML tables to paste into the environment file.
pub fn toml_snippet(r: &TuneReport) -> String {
    let mut s = String::new();
    for (m, i) in &r.best {
        let t = &r.trials[*i];
        s.push_str(&format!(
            "# chosen by `cadent tune {}`: mean return {:.3} ± {:.3} (no_transfer {:.3})\n[transfer.{}]\n",
            r.env,
            t.mean,
            t.standard_error,
            r.no_transfer.mean,
            m.name()
        ));
        for (k, v) in &t.values {
            s.push_str(&format!("{k} = {}\n", round_sig(*v)));
        }
        s.push('\n');
    }
    s
}

/// Rounds to 3 significant digits (tuned values are not meaningful beyond that).
pub fn round_sig(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let d = 3 - 1 - v.abs().log10().floor() as i32;
    let f = 10f64.powi(d);
    (v * f).round() / f
}
