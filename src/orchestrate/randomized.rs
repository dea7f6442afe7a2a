//! The randomized-teacher arm of `cadent benchmark` (`--randomized-teacher
//! a..b`, docs/METHODS.md §14): beside the usual arm, where each target
//! instance is taught by the teacher of its paired source instance, every
//! method that reads a teacher runs again on the same instances and seeds,
//! taught by one teacher trained on the source instances `a..b` of the
//! training split (`teacher.instances`, [`crate::learn::teacher_instances`]).
//!
//! The arm is an instance study of its own (plan
//! `DIR/<env>/sweep/plan-benchmark-<split>-randomized.json`, runs under
//! `sweep/benchmark-<split>-randomized/instance-<id>/`), so it resumes,
//! shards and merges like the usual one; its cells are the usual cells with
//! `teacher.instances` added, so χ (and the hand-made-world landmarks it
//! follows) is the same in both arms and only the teacher differs. Its one
//! teacher lies in `DIR/<env>/teachers/<hash>/` (the key is in the teacher
//! hash and the source instance is not).
//!
//! Per method, on each instance's common horizon `H` (the fewest total steps
//! of any run of either arm there, so that neither arm's scores count steps
//! it did not take), with the normalized score `S` (§7) and the usual arm's
//! `no_transfer` as the reference (it reads no teacher, so the arms' runs of
//! it are the same):
//!
//! - the IQM of the gains `S − S(no_transfer)` over (instance, seed) with
//!   the single-source teachers and with the randomized teacher, each with a
//!   stratified bootstrap interval (seeds resampled within instances);
//! - the IQM of the paired differences `d = S_randomized − S_single` per
//!   (instance, seed) (not the difference of the two IQMs), stratified
//!   bootstrap interval, and per instance the mean `d` with a percentile
//!   bootstrap interval over its seeds;
//! - `P(randomized > single)`: the mean over instances of the Mann–Whitney
//!   statistic over seeds, stratified bootstrap interval;
//! - the mapped teacher's greedy return on each instance, acting alone
//!   through χ, for the paired teacher and for the randomized one.

use super::study::{
    cell_instance, gain, report_from_disk, CellTeacher, Gain, StudyPlan, StudyReport,
};
use crate::analysis::results::{load_env, EnvResults};
use crate::analysis::score::{
    mean_probability_of_improvement, normalized_score, pooled_iqm, stratified_bootstrap,
};
use crate::analysis::stats::{fnv1a, Interval};
use crate::analysis::summary::{summarize_env, StatsConfig};
use crate::config::IdRange;
use crate::error::{Error, Result};
use crate::method::Method;
use crate::store::Layout;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The name of the randomized arm's study beside the benchmark study `name`.
pub fn study_name(name: &str) -> String {
    format!("{name}-randomized")
}

/// One method's randomized − single difference on one instance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InstanceDifference {
    pub instance: u64,
    /// `S_randomized − S_single` per seed, with a percentile bootstrap interval.
    pub difference: Gain,
}

/// One method in both arms.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RandomizedMethod {
    pub method: Method,
    /// IQM of the gains over `no_transfer` with the paired single-source teachers.
    pub iqm_single: Option<Interval>,
    /// IQM of the gains over `no_transfer` with the randomized teacher.
    pub iqm_randomized: Option<Interval>,
    /// IQM of the paired differences randomized − single.
    pub iqm_difference: Option<Interval>,
    /// `P(randomized > single)`, mean over instances.
    pub poi: Option<Interval>,
    pub per_instance: Vec<InstanceDifference>,
}

/// The mapped teacher acting alone on one instance, for both teachers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TeacherAlone {
    pub instance: u64,
    /// The paired source instance's teacher: mean greedy return over seeds.
    pub single: Option<f64>,
    /// The randomized teacher.
    pub randomized: Option<f64>,
}

/// The benchmark report's randomized-teacher section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RandomizedComparison {
    /// `teacher.instances` of the randomized teacher.
    pub instances: IdRange,
    /// The arm's study (its plan is `sweep/plan-<study>.json`).
    pub study: String,
    /// The randomized teacher (one for every instance).
    pub teacher: Option<CellTeacher>,
    /// Per instance: the horizon both arms are scored to.
    pub horizons: Vec<(u64, u64)>,
    pub methods: Vec<RandomizedMethod>,
    /// Empty when the study has no mapped method.
    pub teacher_alone: Vec<TeacherAlone>,
}

/// The randomized arm's plan, saved beside the usual arm's.
pub fn load_plan(layout: &Layout, usual: &StudyPlan, name: &str) -> Result<StudyPlan> {
    let path = super::sweep::plan_path(layout, &usual.env, name);
    let bytes = std::fs::read(&path).map_err(|e| {
        Error::Input(format!(
            "{}: the randomized-teacher arm's plan is missing ({e}); rerun `cadent benchmark {} --randomized-teacher …`",
            path.display(),
            usual.env
        ))
    })?;
    serde_json::from_slice(&bytes)
        .map_err(|e| Error::Input(format!("{}: not a study plan: {e}", path.display())))
}

/// `teacher.instances` of a randomized arm's cell overrides.
fn instances_of(plan: &StudyPlan) -> Result<IdRange> {
    plan.cells
        .first()
        .and_then(|c| {
            c.overrides
                .iter()
                .find_map(|o| o.strip_prefix("teacher.instances="))
        })
        .and_then(|r| IdRange::parse(r).ok())
        .ok_or_else(|| {
            Error::Input(format!(
                "{}: plan `{}` has no `teacher.instances` cell override: not a randomized-teacher arm",
                plan.env, plan.name
            ))
        })
}

/// The runs of `plan`'s methods in one cell's results tree.
fn cell_runs(layout: &Layout, plan: &StudyPlan, cell: usize) -> Result<EnvResults> {
    let c = &plan.cells[cell];
    let mut env = load_env(&plan.cell_layout(layout, c).env_dir(&plan.env))?;
    let names: Vec<&str> = plan.methods.iter().map(|m| m.name()).collect();
    env.methods.retain(|k, _| names.contains(&k.as_str()));
    Ok(env)
}

/// Per seed of `seeds`: the normalized score of `m`'s run to `horizon`.
fn scores(
    env: &EnvResults,
    m: Method,
    seeds: &[u64],
    horizon: u64,
    range: (f64, f64),
    label: &str,
) -> Result<Vec<f64>> {
    let runs = env.methods.get(m.name());
    seeds
        .iter()
        .map(|s| {
            let r = runs
                .and_then(|rs| rs.iter().find(|r| r.seed == *s))
                .ok_or_else(|| Error::Input(format!("cell `{label}`: no run of {m} seed {s}")))?;
            Ok(normalized_score(&r.cumulative_steps, &r.returns, horizon, range).unwrap_or(0.0))
        })
        .collect()
}

/// The section comparing the usual benchmark study with its randomized arm
/// (`rplan`); both read from the files.
pub fn compare(
    usual: &StudyReport,
    rplan: &StudyPlan,
    layout: &Layout,
) -> Result<RandomizedComparison> {
    let plan = &usual.plan;
    let rstudy = report_from_disk(layout, rplan)?;
    let instances = instances_of(rplan)?;
    if rplan
        .cells
        .iter()
        .map(|c| &c.label)
        .ne(plan.cells.iter().map(|c| &c.label))
        || rplan.seeds != plan.seeds
    {
        return Err(Error::Input(format!(
            "{}: the randomized-teacher arm `{}` has other instances or seeds than `{}`: rerun the benchmark with the same --instances and --seeds",
            plan.env, rplan.name, plan.name
        )));
    }
    let cfg = StatsConfig::default();
    let reference = plan.reference;
    let methods: Vec<Method> = plan
        .methods
        .iter()
        .copied()
        .filter(|m| *m != reference && rplan.methods.contains(m))
        .collect();
    // Per cell: (instance, horizon, reference scores, per method (single, randomized)).
    type Cell = (u64, u64, Vec<f64>, Vec<(Vec<f64>, Vec<f64>)>);
    let mut cells: Vec<Cell> = Vec::new();
    for (k, c) in plan.cells.iter().enumerate() {
        let instance = cell_instance(&c.label)?;
        let single = cell_runs(layout, plan, k)?;
        let randomized = cell_runs(layout, rplan, k)?;
        let range = summarize_env(&single, &cfg)?
            .protocol
            .return_range
            .ok_or_else(|| {
                Error::Input(format!(
                    "{}: no normalized score (declare [evaluation] return_min and return_max)",
                    plan.env
                ))
            })?;
        let horizon = [&single, &randomized]
            .iter()
            .flat_map(|e| e.methods.values().flatten())
            .map(|r| r.cumulative_steps.last().copied().unwrap_or(0))
            .min()
            .unwrap_or(0);
        let score =
            |env: &EnvResults, m: Method| scores(env, m, &plan.seeds, horizon, range, &c.label);
        let per_method = methods
            .iter()
            .map(|&m| Ok((score(&single, m)?, score(&randomized, m)?)))
            .collect::<Result<Vec<_>>>()?;
        cells.push((instance, horizon, score(&single, reference)?, per_method));
    }
    let bootstrap = |m: Method, what: &str| {
        ChaCha8Rng::seed_from_u64(
            cfg.bootstrap_seed ^ fnv1a(&format!("{}/{}/{m}/{what}", plan.env, rplan.name)),
        )
    };
    let interval =
        |strata: &[Vec<f64>], m: Method, what: &str, stat: fn(&[Vec<f64>]) -> Option<f64>| {
            let refs: Vec<&[f64]> = strata.iter().map(Vec::as_slice).collect();
            stratified_bootstrap(
                &refs,
                cfg.bootstrap_resamples,
                cfg.confidence_level,
                &mut bootstrap(m, what),
                stat,
            )
        };
    let minus =
        |a: &[f64], b: &[f64]| -> Vec<f64> { a.iter().zip(b).map(|(x, y)| x - y).collect() };
    let mut out = Vec::new();
    for (j, &m) in methods.iter().enumerate() {
        let (mut gs, mut gr, mut d, mut pairs) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut per_instance = Vec::new();
        for (instance, _, reference, per_method) in &cells {
            let (s, r) = &per_method[j];
            gs.push(minus(s, reference));
            gr.push(minus(r, reference));
            let dm = minus(r, s);
            let tag = format!("{}/{}/instance-{instance}/{m}", plan.env, rplan.name);
            per_instance.push(InstanceDifference {
                instance: *instance,
                difference: gain(dm.clone(), &tag, &cfg),
            });
            d.push(dm);
            pairs.push(r.clone());
            pairs.push(s.clone());
        }
        out.push(RandomizedMethod {
            method: m,
            iqm_single: interval(&gs, m, "iqm-single", pooled_iqm),
            iqm_randomized: interval(&gr, m, "iqm-randomized", pooled_iqm),
            iqm_difference: interval(&d, m, "iqm-difference", pooled_iqm),
            poi: interval(&pairs, m, "poi", mean_probability_of_improvement),
            per_instance,
        });
    }
    let teacher_alone = cells
        .iter()
        .zip(usual.cells.iter().zip(&rstudy.cells))
        .filter_map(|((instance, ..), (u, r))| {
            let single = u.teacher_on_target.as_ref().map(|t| t.mean());
            let randomized = r.teacher_on_target.as_ref().map(|t| t.mean());
            (single.is_some() || randomized.is_some()).then_some(TeacherAlone {
                instance: *instance,
                single,
                randomized,
            })
        })
        .collect();
    Ok(RandomizedComparison {
        instances,
        study: rplan.name.clone(),
        teacher: rstudy.cells.first().and_then(|c| c.teacher.clone()),
        horizons: cells.iter().map(|(i, h, ..)| (*i, *h)).collect(),
        methods: out,
        teacher_alone,
    })
}

fn interval_text(i: &Option<Interval>, d: usize) -> String {
    i.as_ref().map_or("—".into(), |i| {
        format!("{:.d$} [{:.d$}, {:.d$}]", i.estimate, i.low, i.high)
    })
}

fn return_text(v: Option<f64>) -> String {
    v.map_or("—".into(), |v| format!("{v:.2}"))
}

/// The section as Markdown (appended to the benchmark's table).
pub fn markdown(r: &RandomizedComparison) -> String {
    let teacher = r.teacher.as_ref().map_or(String::new(), |t| {
        format!(
            " (teacher `{}…`, greedy success {:.2} on its own rollouts{})",
            &t.teacher_hash[..12.min(t.teacher_hash.len())],
            t.greedy_success,
            if t.solved { "" } else { ", not solved" }
        )
    });
    let mut s = format!(
        "\n#### Randomized teacher: `teacher.instances = \"{}\"`\n\nEvery method that reads a teacher ran again on the same instances and seeds, taught by one teacher trained on source instances {} of the training split, a new one per episode{teacher}, instead of each instance's paired source teacher. Both arms are scored to each instance's common horizon (the fewest total steps of any run of either arm), so the single-source column can differ slightly from the table above. Difference = randomized − single, per (instance, seed); its IQM with a stratified bootstrap 95% CI; P(randomized > single) = mean over instances of P(X > Y) over seeds.\n\n",
        r.instances, r.instances
    );
    s.push_str("| method | IQM gain, single-source teachers [95% CI] | IQM gain, randomized teacher [95% CI] | IQM of randomized − single [95% CI] | P(randomized > single) [95% CI] |\n|---|---|---|---|---|\n");
    for m in &r.methods {
        s.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            m.method.name(),
            interval_text(&m.iqm_single, 3),
            interval_text(&m.iqm_randomized, 3),
            interval_text(&m.iqm_difference, 3),
            interval_text(&m.poi, 2),
        ));
    }
    if !r.teacher_alone.is_empty() {
        s.push_str("\nThe mapped teacher alone on each instance (greedy return through χ, no learning, mean over seeds):\n\n| instance | paired source teacher | randomized teacher |\n|---|---|---|\n");
        for t in &r.teacher_alone {
            s.push_str(&format!(
                "| {} | {} | {} |\n",
                t.instance,
                return_text(t.single),
                return_text(t.randomized)
            ));
        }
    }
    s
}
