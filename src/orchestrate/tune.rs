//! Hyperparameter search with an equal budget per method (docs/METHODS.md
//! §6: the defaults of k, θ, η, λ_AD and λ_PD are chosen per environment by
//! a documented search that gives every method the same budget).
//!
//! Protocol of [`tune`]:
//! - every tuned method (the method table's rows with a search space) gets the
//!   same number of trials. Trial 0 is the method switched *off*: every
//!   transfer strength it searches ([`hyper::STRENGTHS`]: β, ψ, λ_Φ, λ_PD,
//!   λ_AD, w0) at exactly 0, its other values the file's, so a search can
//!   answer "this channel does not help here" instead of stopping at the
//!   bottom of a range. Trial 1 is the file's current values. The others are
//!   drawn by seeded random search from [`space`] (log-uniform where the
//!   scale is unknown), each method from its own generator (seeded by the
//!   search seed and the method's name), so adding a method leaves the
//!   others' trials unchanged;
//! - the untuned methods that need no teacher (`no_transfer`, `crm`) run on
//!   the same seeds as references, so that every baseline has a tuning score
//!   and "strongest baseline" and "best transfer method" can be chosen on
//!   these seeds rather than on the evaluation's ([`selection_snippet`]);
//! - each trial's runs are (instance, seed) pairs: the target instances of
//!   the file's `validation` split that [`TuneOptions::instances`] names
//!   (each taught by the teacher of the source instance the file's pairing
//!   rule gives it, [`EnvConfig::pair`]) × tuning seeds `10000..10000+S`,
//!   for the file's episode budget. The hand-made target and the test
//!   instances are never read, so they stay evaluation-only; the seeds are
//!   disjoint from the evaluation seeds `0..N` of `run` and `experiment`
//!   (which refuse N > 10000). Without instances (an environment with no
//!   generator, or `--hand-made-target`) the pairs are the hand-made
//!   target's seeds, the protocol of the searches before instances existed.
//!   Trials × pairs × episodes is the same for every method;
//! - every trial's runs are ordinary runs in `DIR/<env>/tune/<method>/trial-<k>/`,
//!   under `instance-<id>/` per instance (`no_transfer`'s reference in
//!   `DIR/<env>/tune/no_transfer/`), written and resumed like any other: an
//!   interrupted search continues where it stopped;
//! - the score is the mean extrinsic return over all episodes (the area under
//!   the reward-per-episode curve, which rewards sample efficiency), mean ± SE
//!   over seeds; a trial whose Q-table left the range the rewards allow in any
//!   seed is disqualified (shown, never selected);
//! - each trial records the environment steps its runs used, so the cost of
//!   a method's search is known (`[selection] samples`);
//! - the best trial per method is reported as a `[transfer.<method>]` table,
//!   and [`sensitivity_figures`] draw every trial's score against each searched
//!   value. The CADENT ablations use `cadent`'s table, so they are not tuned.

use super::runner::{self, RunRequest};
use crate::analysis::results::{read_manifest, read_run_csv};
use crate::analysis::stats::{self, fnv1a, MeanSe};
use crate::config::{EnvConfig, TransferOverride};
use crate::error::{Error, Result};
use crate::learn::episode::derive_seed;
use crate::method::hyper::{self, Param};
use crate::method::Method;
use crate::orchestrate::runner::TeacherRequest;
use crate::plot::{Figure, HLine, Panel, Series};
use crate::store::Layout;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::Arc;

/// First tuning seed (evaluation uses 0..N, N at most this).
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
    /// Score per (instance, seed) pair, instance-major (mean return over
    /// all episodes).
    pub scores: Vec<f64>,
    pub mean: f64,
    pub standard_error: f64,
    /// Some seed's Q-table left the allowed range: not selectable.
    pub disqualified: bool,
    /// Mean final success rate (last 10% of episodes) over seeds.
    pub final_success: f64,
    /// Environment steps of the trial's runs, summed over seeds (0 in
    /// searches recorded before this was kept).
    #[serde(default)]
    pub samples: u64,
}

impl Trial {
    /// Trial 0: the method with its transfer strength at exactly 0.
    pub fn is_off(&self) -> bool {
        self.trial == 0 && self.method != Method::reference() && !space(self.method).is_empty()
    }
}

/// The whole search.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TuneReport {
    pub env: String,
    pub config_hash: String,
    pub trials_per_method: usize,
    pub seeds: Vec<u64>,
    /// The validation instances searched on, each with every seed (empty:
    /// the hand-made target).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub instances: Vec<u64>,
    pub episodes: u64,
    pub search_seed: u64,
    /// The `no_transfer` reference score on the same seeds.
    pub no_transfer: Trial,
    /// The other untuned references (`crm`) on the same seeds.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub references: Vec<Trial>,
    pub trials: Vec<Trial>,
    /// Best trial index into `trials` per tuned method.
    pub best: Vec<(Method, usize)>,
}

impl TuneReport {
    /// "3 (instance, seed) pairs" or "3 seeds": what one trial ran.
    pub fn runs_label(&self) -> String {
        let n = self.seeds.len() * self.instances.len().max(1);
        if self.instances.is_empty() {
            format!("{n} seed{}", if n == 1 { "" } else { "s" })
        } else {
            format!("{n} (instance, seed) pair{}", if n == 1 { "" } else { "s" })
        }
    }

    /// Where the trials ran: "validation instances 500–502 × seed 10000" or
    /// "seeds 10000–10002 of the hand-made target".
    pub fn where_label(&self) -> String {
        let range = |v: &[u64], one: &str, many: &str| match (v.first(), v.last()) {
            (Some(a), Some(b)) if a != b && v.len() == (b - a + 1) as usize => {
                format!("{many} {a}–{b}")
            }
            (Some(a), _) if v.len() == 1 => format!("{one} {a}"),
            _ => format!(
                "{many} {}",
                v.iter().map(u64::to_string).collect::<Vec<_>>().join(", ")
            ),
        };
        let seeds = range(&self.seeds, "seed", "seeds");
        if self.instances.is_empty() {
            format!("{seeds} of the hand-made target")
        } else {
            format!(
                "{} × {seeds}",
                range(
                    &self.instances,
                    "validation instance",
                    "validation instances"
                )
            )
        }
    }
}

/// Options of a search.
#[derive(Clone, Debug)]
pub struct TuneOptions {
    pub methods: Vec<Method>,
    pub trials: usize,
    pub seeds: u64,
    pub search_seed: u64,
    /// Target instances to search on (ids of the `validation` split, see
    /// [`validation_instances`]); empty: the hand-made target.
    pub instances: Vec<u64>,
}

/// The first `k` ids of `cfg`'s `validation` split, checked to be
/// instances this environment can generate; an input error when it has no
/// generator or the split holds fewer than `k`.
pub fn validation_instances(cfg: &EnvConfig, k: usize) -> Result<Vec<u64>> {
    use crate::env::generate::splits::Split;
    let ids = cfg.instances(Split::Validation)?;
    if ids.len() < k {
        return Err(Error::Input(format!(
            "--instances {k}: the `validation` split of {} holds {} instance(s)",
            cfg.name(),
            ids.len()
        )));
    }
    let ids: Vec<u64> = ids.into_iter().take(k).collect();
    if let Some(&first) = ids.first() {
        cfg.pair(first).map_err(|e| {
            Error::Input(format!(
                "{e}\n(tune searches on generated validation instances; \
                 `--hand-made-target` searches on the hand-made target instead)"
            ))
        })?;
    }
    Ok(ids)
}

/// One configuration to evaluate.
#[derive(Clone, Debug)]
pub struct Candidate {
    pub method: Method,
    pub trial: usize,
    /// `(key, value)` of the searched hyperparameters.
    pub values: Vec<(String, f64)>,
    /// The method's `[transfer.<table>]` with the values set.
    pub table: Option<TransferOverride>,
}

/// The untuned methods run as references on the tuning seeds:
/// `no_transfer` first, then every other method with no search space that
/// needs no teacher, is not an ablation and is in the default experiment
/// (`crm`; not `no_automaton`).
pub fn reference_methods() -> Vec<Method> {
    let mut out = vec![Method::reference()];
    out.extend(Method::ALL.iter().copied().filter(|m| {
        *m != Method::reference()
            && space(*m).is_empty()
            && !m.needs_teacher()
            && m.info().role == crate::method::Role::Baseline
            && m.info().experiment
    }));
    out
}

/// The references ([`reference_methods`]), then every method's trials:
/// trial 0 off (strengths at 0), trial 1 the file's current values, the
/// others drawn from the method's own generator.
pub fn candidates(cfg: &EnvConfig, opts: &TuneOptions) -> Vec<Candidate> {
    let mut out: Vec<Candidate> = reference_methods()
        .into_iter()
        .map(|method| Candidate {
            method,
            trial: 0,
            values: vec![],
            table: None,
        })
        .collect();
    for &m in &opts.methods {
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(opts.search_seed, fnv1a(m.name()), 0));
        let dims = space(m);
        let current = cfg.file.transfer.for_method(m);
        for trial in 0..opts.trials {
            let mut o = cfg
                .file
                .transfer
                .override_for(m)
                .copied()
                .unwrap_or_default();
            let mut values = Vec::new();
            for p in &dims {
                let d = p.search.expect("searched hyperparameters have a range");
                let v = match trial {
                    0 if p.is_strength() => 0.0,
                    0 | 1 => (p.get)(&current),
                    _ => d.at(rng.random::<f64>()),
                };
                (p.set)(&mut o, v);
                values.push((p.name.to_string(), v));
            }
            out.push(Candidate {
                method: m,
                trial,
                values,
                table: Some(o),
            });
        }
    }
    out
}

/// The results tree of one candidate's runs.
pub fn trial_dir(layout: &Layout, env: &str, c: &Candidate) -> PathBuf {
    let base = layout.env_dir(env).join("tune").join(c.method.name());
    if space(c.method).is_empty() {
        base
    } else {
        base.join(format!("trial-{}", c.trial))
    }
}

/// The results tree of one candidate's runs on one instance (`None`: the
/// hand-made target, the trial's own tree).
fn instance_tree(layout: &Layout, env: &str, c: &Candidate, instance: Option<u64>) -> Layout {
    let dir = trial_dir(layout, env, c);
    Layout::new(match instance {
        Some(id) => dir.join(format!("instance-{id}")),
        None => dir,
    })
}

/// The instances of a search as the trees iterate them: each id, or the
/// hand-made target alone.
fn instance_slots(instances: &[u64]) -> Vec<Option<u64>> {
    if instances.is_empty() {
        vec![None]
    } else {
        instances.iter().map(|&i| Some(i)).collect()
    }
}

/// A search as planned, saved as `DIR/<env>/tune/plan.json` before any run,
/// so its report can be rebuilt from the files alone (after `--shard` parts
/// are joined by `cadent merge`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TunePlanFile {
    pub env: String,
    pub config_hash: String,
    pub trials_per_method: usize,
    pub seeds: Vec<u64>,
    /// The validation instances (empty: the hand-made target).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub instances: Vec<u64>,
    pub episodes: u64,
    pub search_seed: u64,
    pub methods: Vec<Method>,
    /// `(method, trial, searched values)`, `no_transfer`'s reference first.
    pub candidates: Vec<PlannedTrial>,
}

/// `(method, trial, (key, value) of the searched hyperparameters)`.
pub type PlannedTrial = (Method, usize, Vec<(String, f64)>);

/// The plan file of `env`'s search in `layout`.
pub fn plan_path(layout: &Layout, env: &str) -> PathBuf {
    layout.env_dir(env).join("tune").join("plan.json")
}

/// Runs the search: obtains the teacher of every instance's source (the
/// hand-made source's without instances; each in
/// [`runner::teacher_layout`]), plans every candidate's runs
/// (reusing finished ones), saves the plan, runs them in one pool (this
/// shard's part with `req.shard`) and, unless sharded, scores them from
/// their files.
pub fn tune(
    cfg: &EnvConfig,
    layout: &Layout,
    opts: &TuneOptions,
    req: &RunRequest,
) -> Result<Option<TuneReport>> {
    if opts.trials == 0 || opts.seeds == 0 {
        return Err(Error::Input(
            "tune needs at least one trial and one seed".into(),
        ));
    }
    let seeds: Vec<u64> = (0..opts.seeds).map(|i| TUNE_SEED_BASE + i).collect();
    let candidates = candidates(cfg, opts);
    let needs_teacher = candidates.iter().any(|c| c.method.needs_teacher());
    let mut slots = Vec::new();
    for instance in instance_slots(&opts.instances) {
        let slot_cfg = match instance {
            Some(id) => cfg.pair(id)?,
            None => cfg.clone(),
        };
        let teacher = if needs_teacher {
            Some(runner::ensure_teacher(
                &slot_cfg,
                &runner::teacher_layout(layout, cfg, &slot_cfg),
                TeacherRequest::default(),
                false,
            )?)
        } else {
            None
        };
        // One prepared copy of the teacher (its mapped Q-table can be
        // megabytes) for all of the slot's candidates.
        let methods: Vec<Method> = candidates.iter().map(|c| c.method).collect();
        let prepared = runner::prepare_teacher(&slot_cfg, teacher.as_ref(), &methods)?;
        slots.push((instance, slot_cfg, prepared));
    }
    let mut jobs = Vec::new();
    for c in &candidates {
        for (instance, slot_cfg, prepared) in &slots {
            let mut trial_cfg = slot_cfg.clone();
            if let (Some(o), Some(table)) = (c.table, c.method.info().table) {
                trial_cfg.file.transfer.set_table(table, o);
            }
            let tree = instance_tree(layout, cfg.name(), c, *instance);
            let none = runner::PreparedTeacher::default();
            jobs.extend(runner::plan_prepared(
                &Arc::new(trial_cfg),
                &tree,
                if c.method.needs_teacher() {
                    prepared
                } else {
                    &none
                },
                &[c.method],
                &seeds,
                req.force,
            )?);
        }
    }
    let plan = TunePlanFile {
        env: cfg.name().to_string(),
        config_hash: cfg.hash(),
        trials_per_method: opts.trials,
        seeds,
        instances: opts.instances.clone(),
        episodes: cfg.file.learning.episodes,
        search_seed: opts.search_seed,
        methods: opts.methods.clone(),
        candidates: candidates
            .iter()
            .map(|c| (c.method, c.trial, c.values.clone()))
            .collect(),
    };
    crate::store::atomic_write(
        &plan_path(layout, cfg.name()),
        serde_json::to_string_pretty(&plan)
            .expect("serializable")
            .as_bytes(),
    )?;
    runner::execute(&jobs, req)?;
    if req.shard.is_some() {
        return Ok(None);
    }
    report_from_disk(layout, &plan).map(Some)
}

/// The search's report from its plan and the runs on disk.
pub fn report_from_disk(layout: &Layout, plan: &TunePlanFile) -> Result<TuneReport> {
    let mut trials = Vec::with_capacity(plan.candidates.len());
    for (method, trial, values) in &plan.candidates {
        let c = Candidate {
            method: *method,
            trial: *trial,
            values: values.clone(),
            table: None,
        };
        trials.push(score(layout, &plan.env, &c, &plan.instances, &plan.seeds)?);
    }
    let n_ref = trials
        .iter()
        .take_while(|t| space(t.method).is_empty())
        .count();
    let mut references: Vec<Trial> = trials.drain(..n_ref).collect();
    let no_transfer = references.remove(0);
    let best = select_best(&trials, &plan.methods);
    Ok(TuneReport {
        env: plan.env.clone(),
        config_hash: plan.config_hash.clone(),
        trials_per_method: plan.trials_per_method,
        seeds: plan.seeds.clone(),
        instances: plan.instances.clone(),
        episodes: plan.episodes,
        search_seed: plan.search_seed,
        no_transfer,
        references,
        trials,
        best,
    })
}

/// A candidate's trial from its runs' CSVs (the score) and manifests, one
/// score per (instance, seed) pair.
fn score(
    layout: &Layout,
    env: &str,
    c: &Candidate,
    instances: &[u64],
    seeds: &[u64],
) -> Result<Trial> {
    let mut scores = Vec::new();
    let (mut disqualified, mut final_success, mut samples) = (false, 0.0, 0);
    for instance in instance_slots(instances) {
        let tree = instance_tree(layout, env, c, instance);
        for &seed in seeds {
            let m = c.method;
            let run = read_run_csv(&tree.run_csv(env, m, seed), m.name(), seed)?;
            scores.push(stats::mean(&run.returns));
            samples += run.total_steps();
            let d = read_manifest(&tree.run_manifest(env, m, seed))?.diagnostics;
            disqualified |= d.q_out_of_range;
            final_success += d.final_success_rate;
        }
    }
    let score = MeanSe::of(&scores);
    let pairs = scores.len() as f64;
    Ok(Trial {
        method: c.method,
        trial: c.trial,
        values: c.values.clone(),
        scores,
        mean: score.mean,
        standard_error: score.se,
        disqualified,
        final_success: final_success / pairs,
        samples,
    })
}

/// The best trial per method (highest mean score; ties to the lower trial
/// number); disqualified trials are never selected, and a method whose every
/// trial is disqualified has none.
pub fn select_best(trials: &[Trial], methods: &[Method]) -> Vec<(Method, usize)> {
    let mut best = Vec::new();
    for &m in methods {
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
    best
}

/// One figure per tuned method: a panel per searched hyperparameter, each
/// trial's score (mean ± SE over the tuning seeds) against its value, the
/// disqualified ones apart, with the `no_transfer` reference and the chosen
/// trial's score as lines. A method whose good trials sit in a narrow band of
/// values is a needle in a haystack; a flat cloud is robust.
pub fn sensitivity_figures(r: &TuneReport) -> Vec<(String, Figure)> {
    let mut out = Vec::new();
    for &(m, bi) in &r.best {
        let ts: Vec<&Trial> = r.trials.iter().filter(|t| t.method == m).collect();
        let best = &r.trials[bi];
        let panels = space(m)
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let log = p.search.is_some_and(|d| d.log);
                let point = |t: &Trial| {
                    let v = t.values[k].1;
                    (if log { v.log10() } else { v }, t.mean, t.standard_error)
                };
                let group = |label: &str, color, dq: bool| Series {
                    label: label.to_string(),
                    color,
                    points: ts
                        .iter()
                        .filter(|t| t.disqualified == dq)
                        .map(|t| point(t))
                        .collect(),
                    dashed: false,
                    markers: true,
                };
                let mut series = vec![group(
                    "trials",
                    crate::plot::style::method_color(m.name()),
                    false,
                )];
                let dq = group(
                    "disqualified (Q out of range)",
                    crate::plot::style::SUBTLE,
                    true,
                );
                if !dq.points.is_empty() {
                    series.push(dq);
                }
                Panel {
                    title: format!("{} ({})", p.name, if log { "log scale" } else { "linear" }),
                    x_label: p.name.to_string(),
                    y_label: "score: mean return over all episodes".into(),
                    series,
                    hlines: vec![
                        HLine {
                            label: format!("chosen: trial {}", best.trial),
                            y: best.mean,
                            color: crate::plot::style::method_color(m.name()),
                        },
                        HLine {
                            label: Method::reference().name().into(),
                            y: r.no_transfer.mean,
                            color: crate::plot::style::THRESHOLD_COLOR,
                        },
                    ],
                    log_x: log,
                }
            })
            .collect();
        out.push((
            format!("sensitivity-{}", m.name()),
            Figure {
                title: format!("Tuning sensitivity — {} on {}", m.info().display, r.env),
                subtitle: format!(
                    "{} trials × {} × {} episodes; each point one trial, mean ± 1 SE over its runs",
                    r.trials_per_method,
                    r.runs_label(),
                    r.episodes
                ),
                panels,
                columns: 2,
            },
        ));
    }
    out
}

/// Writes `DIR/<env>/tune.json` and the sensitivity figures
/// (`DIR/<env>/figures/sensitivity-<method>.svg|png`); returns the files.
pub fn write_outputs(r: &TuneReport, layout: &Layout) -> Result<Vec<PathBuf>> {
    let dir = layout.env_dir(&r.env);
    let json = dir.join("tune.json");
    crate::store::atomic_write(
        &json,
        serde_json::to_string_pretty(r)
            .expect("serializable")
            .as_bytes(),
    )?;
    let mut files = vec![json];
    files.extend(crate::plot::write_figures(
        &dir.join("figures"),
        sensitivity_figures(r),
    )?);
    Ok(files)
}
