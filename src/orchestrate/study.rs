//! Domain-shift studies over several parameters, on the teacher's side and
//! the student's (`docs/METHODS.md` §7, §12): a set of **cells**, each a set
//! of `KEY=VALUE` overrides of the environment file, where every method runs
//! on the same seeds and is measured against the reference (`no_transfer`,
//! the method table's reference row), paired by seed.
//!
//! - **Grid**: the cartesian product of up to three keys' values (the first
//!   key varies slowest). **Zip**: the values paired element-wise, one axis
//!   along which several parameters move together. **Sample**: `N` contexts
//!   drawn uniformly from each key's `[lo, hi]` by a seeded ChaCha8 stream
//!   (CARL-style context sets). **Misleading teacher**: two cells, the file as
//!   it is and the teacher's source changed by `source.…` overrides.
//! - Keys may be `source.…` (the teacher's world) or `target.…` (the
//!   student's). A cell whose source differs from the file's trains its own
//!   teacher, once per distinct source (by [`EnvConfig::teacher_hash`]), kept
//!   in `DIR/<env>/teachers/<hash>/` and reused on rerun; a cell with the
//!   file's source uses `DIR/<env>/teacher.json` ([`runner::teacher_layout`]).
//! - Each cell's runs are ordinary runs in their own tree (`DIR/<env>/sweep/
//!   <cell>/`, the misleading study's `DIR` itself for the unchanged file and
//!   `DIR/<env>/misleading/` for the other), so they resume, shard and merge
//!   like any other. The plan is saved before any run, so the report can be
//!   rebuilt from the files alone.
//!
//! Per cell and method, against the reference with the same seeds:
//! **transfer gain** (mean extrinsic return over all episodes minus the
//! reference's, per seed; mean ± SE and a 95% percentile-bootstrap interval
//! over the paired seeds), the **steps-to-threshold ratio** with its 95%
//! interval ([`crate::analysis::compare`], on the cell's own threshold over
//! the study's methods), and the **final success rate**. For sampled
//! contexts, each cell's **normalized distance** from the origin:
//! `sqrt(mean_k ((v_k − o_k)/(hi_k − lo_k))²)`, where `o_k` is the value of
//! the key's counterpart on the other side of the transfer (`target.x` ↔
//! `source.x`), or the file's own value of the key when it has none.

use crate::analysis::results::load_env;
use crate::analysis::stats::{self, fnv1a, Interval, MeanSe};
use crate::analysis::summary::{summarize_env, StatsConfig};
use crate::config::EnvConfig;
use crate::error::{Error, Result};
use crate::method::Method;
use crate::orchestrate::runner::{
    self, teacher_layout, ObtainedTeacher, RunRequest, TeacherRequest,
};
use crate::orchestrate::teacher_on_target::{self, TeacherOnTarget};
use crate::store::{atomic_write, Layout};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::Arc;

/// The plan format.
pub const STUDY_FORMAT: &str = "cadent-study/1";

/// How the cells of a study were made.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StudyKind {
    Grid,
    Zip,
    Sample,
    Misleading,
    /// Held-out instances (`cadent benchmark`, [`super::benchmark`]): one
    /// cell per target instance of a split, each with the source instance
    /// the file's pairing rule gives it.
    Instances,
}

/// One cell: its name (also its directory) and its overrides.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyCell {
    /// `key=value,key=value` (`good` / `misleading` for that study).
    pub label: String,
    /// `KEY=VALUE` overrides applied on top of the command's own.
    pub overrides: Vec<String>,
    /// The value of each key, in the plan's key order (empty for a
    /// misleading study, whose overrides need not be numbers).
    pub values: Vec<f64>,
}

/// A study as planned (`DIR/<env>/sweep/plan-<name>.json`, or
/// `DIR/<env>/misleading/plan.json`), saved before any run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyPlan {
    /// [`STUDY_FORMAT`].
    pub format: String,
    pub env: String,
    /// File name part: `sweep-<name>.json`.
    pub name: String,
    pub kind: StudyKind,
    pub keys: Vec<String>,
    /// Each key's value in the unmodified file.
    pub defaults: Vec<Option<f64>>,
    /// What distances are measured from (see the module documentation).
    pub origin: Vec<Option<f64>>,
    /// Sampled contexts: each key's `[lo, hi]`, and the stream's seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ranges: Option<Vec<(f64, f64)>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_seed: Option<u64>,
    pub cells: Vec<StudyCell>,
    pub methods: Vec<Method>,
    /// The method every gain is measured against (the table's reference).
    pub reference: Method,
    pub seeds: Vec<u64>,
    /// A benchmark with a randomized-teacher arm: that arm's study (its
    /// plan `plan-<name>.json` beside this one, [`super::randomized`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub randomized: Option<String>,
    /// A misleading-teacher study's own student side: the overrides (the
    /// environment file's `[misleading] set`, `target.…` and `mapping.…`)
    /// every cell ran with; empty = the file's target, whose good runs are
    /// the ordinary runs of the results directory.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub target: Vec<String>,
}

/// A value as written in a cell label and an override (the shortest exact form).
pub fn value_text(v: f64) -> String {
    format!("{v}")
}

/// The name of a sweep over `keys`: the keys joined by `+`, prefixed by
/// `zip-` or `sample-` for those kinds.
pub fn study_name(kind: StudyKind, keys: &[String]) -> String {
    let joined = keys.join("+");
    match kind {
        StudyKind::Grid => joined,
        StudyKind::Zip => format!("zip-{joined}"),
        StudyKind::Sample => format!("sample-{joined}"),
        StudyKind::Misleading => "misleading".into(),
        StudyKind::Instances => "benchmark".into(),
    }
}

impl StudyPlan {
    /// The results tree of `cell`'s runs. A misleading-teacher study on the
    /// file's target keeps its good runs in the ordinary tree (shared with
    /// `experiment`) and the misleading ones in `<env>/misleading/`; one with
    /// its own target ([`StudyPlan::target`]) keeps both in
    /// `<env>/misleading/<label>/`.
    pub fn cell_layout(&self, layout: &Layout, cell: &StudyCell) -> Layout {
        match self.kind {
            StudyKind::Misleading if !self.target.is_empty() => Layout::new(
                layout
                    .env_dir(&self.env)
                    .join("misleading")
                    .join(&cell.label),
            ),
            StudyKind::Misleading if cell.overrides.is_empty() => layout.clone(),
            StudyKind::Misleading => Layout::new(layout.env_dir(&self.env).join("misleading")),
            StudyKind::Instances => Layout::new(
                layout
                    .env_dir(&self.env)
                    .join("sweep")
                    .join(&self.name)
                    .join(&cell.label),
            ),
            _ => Layout::new(layout.env_dir(&self.env).join("sweep").join(&cell.label)),
        }
    }

    /// Where the plan is saved.
    pub fn path(&self, layout: &Layout) -> PathBuf {
        match self.kind {
            StudyKind::Misleading => layout
                .env_dir(&self.env)
                .join("misleading")
                .join("plan.json"),
            _ => super::sweep::plan_path(layout, &self.env, &self.name),
        }
    }

    /// Where each cell's teacher acting alone on the target is saved
    /// (beside the plan, [`teacher_on_target`]).
    pub fn teacher_path(&self, layout: &Layout) -> PathBuf {
        self.path(layout)
            .with_file_name(format!("teacher-on-target-{}.json", self.name))
    }

    /// Where the report is written.
    pub fn report_path(&self, layout: &Layout) -> PathBuf {
        match self.kind {
            StudyKind::Misleading => layout.env_dir(&self.env).join("misleading.json"),
            _ => layout
                .env_dir(&self.env)
                .join(format!("sweep-{}.json", self.name)),
        }
    }
}

/// The instance id of an instance study's cell (`instance-<id>`).
pub(crate) fn cell_instance(label: &str) -> Result<u64> {
    label
        .strip_prefix("instance-")
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| Error::Input(format!("benchmark cell `{label}`: not instance-<id>")))
}

/// The counterpart of a key on the other side of the transfer.
fn counterpart(key: &str) -> Option<String> {
    if let Some(rest) = key.strip_prefix("target.") {
        Some(format!("source.{rest}"))
    } else {
        key.strip_prefix("source.").map(|r| format!("target.{r}"))
    }
}

/// Plans a study of `cells` on `base` (loaded with `base_overrides`):
/// checks every key and every cell's configuration (an error names the key
/// and the allowed values, and nothing is written), and where distances are
/// measured from.
#[allow(clippy::too_many_arguments)]
pub fn plan_study(
    base: &EnvConfig,
    base_overrides: &[String],
    kind: StudyKind,
    keys: &[String],
    cells: Vec<StudyCell>,
    ranges: Option<Vec<(f64, f64)>>,
    sample_seed: Option<u64>,
    methods: &[Method],
    seeds: &[u64],
) -> Result<(StudyPlan, Vec<Arc<EnvConfig>>)> {
    let reference = Method::reference();
    let mut methods = methods.to_vec();
    if !methods.contains(&reference) {
        methods.push(reference);
    }
    methods.sort();
    // The instance study's key is the instance id, not a number of the file.
    for k in keys.iter().filter(|_| kind != StudyKind::Instances) {
        if !(k.starts_with("source.") || k.starts_with("target.")) {
            return Err(Error::Input(format!(
                "--param `{k}`: a domain-shift study varies the teacher's world (`source.…`) or the student's (`target.…`), e.g. target.physics.gravity"
            )));
        }
        if super::sweep::current_value(base, k).is_none() {
            return Err(Error::Input(format!(
                "--param `{k}`: not a number in {}'s file; see `cadent envs {}` and the file's [source]/[target] tables for the keys",
                base.name(),
                base.name()
            )));
        }
    }
    if cells.is_empty() {
        return Err(Error::Input("the study has no cells".into()));
    }
    // A sampled range must lie within what the key allows at both ends.
    if let Some(rs) = &ranges {
        for (k, (lo, hi)) in keys.iter().zip(rs) {
            for v in [lo, hi] {
                let mut o = base_overrides.to_vec();
                o.push(format!("{k}={}", value_text(*v)));
                EnvConfig::reload(base, &o).map_err(|e| {
                    Error::Input(format!(
                        "--param `{k}={}:{}`: {e}",
                        value_text(*lo),
                        value_text(*hi)
                    ))
                })?;
            }
        }
    }
    let cfgs = cells
        .iter()
        .map(|c| {
            let mut o = base_overrides.to_vec();
            o.extend(c.overrides.iter().cloned());
            EnvConfig::reload(base, &o)
                .map(Arc::new)
                .map_err(|e| Error::Input(format!("cell `{}`: {e}", c.label)))
        })
        .collect::<Result<Vec<_>>>()?;
    let defaults = keys
        .iter()
        .map(|k| super::sweep::current_value(base, k))
        .collect();
    let origin = keys
        .iter()
        .map(|k| {
            counterpart(k)
                .and_then(|c| super::sweep::current_value(base, &c))
                .or_else(|| super::sweep::current_value(base, k))
        })
        .collect();
    let plan = StudyPlan {
        format: STUDY_FORMAT.into(),
        env: base.name().to_string(),
        name: study_name(kind, keys),
        kind,
        keys: keys.to_vec(),
        defaults,
        origin,
        ranges,
        sample_seed,
        cells,
        methods,
        reference,
        seeds: seeds.to_vec(),
        randomized: None,
        target: Vec::new(),
    };
    Ok((plan, cfgs))
}

/// Runs a planned study: obtains one teacher per distinct source (trained
/// in parallel where new), plans every cell's runs (so a refused command
/// writes nothing), saves the plan and the new teachers, runs everything in
/// one pool (this shard's part with `req.shard`) and, unless sharded,
/// builds the report from the files.
pub fn run_study(
    base: &EnvConfig,
    plan: &StudyPlan,
    cfgs: &[Arc<EnvConfig>],
    layout: &Layout,
    teacher_req: TeacherRequest,
    req: &RunRequest,
) -> Result<Option<StudyReport>> {
    use rayon::prelude::*;
    let needs_teacher = plan.methods.iter().any(|m| m.needs_teacher());
    // One configuration per distinct source.
    let mut sources: Vec<(String, Arc<EnvConfig>)> = Vec::new();
    for c in cfgs {
        let h = c.teacher_hash();
        if !sources.iter().any(|(x, _)| *x == h) {
            sources.push((h, c.clone()));
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(req.threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::Other(format!("thread pool: {e}")))?;
    let teachers: Vec<(String, ObtainedTeacher)> = if needs_teacher {
        pool.install(|| {
            sources
                .par_iter()
                .map(|(h, c)| {
                    let tl = teacher_layout(layout, base, c);
                    runner::obtain_teacher(c, &tl, teacher_req, req.quiet).map(|t| (h.clone(), t))
                })
                .collect::<Result<Vec<_>>>()
        })?
    } else {
        Vec::new()
    };
    let teacher_of = |c: &EnvConfig| {
        let h = c.teacher_hash();
        teachers.iter().find(|(x, _)| *x == h).map(|(_, t)| t)
    };
    // Each cell's mapped teacher acting alone on its target (no learning).
    let mut on_target: Vec<(String, TeacherOnTarget)> = Vec::new();
    if plan.methods.iter().any(|m| m.info().uses_mapping()) {
        for (cell, c) in plan.cells.iter().zip(cfgs) {
            if let Some(t) = teacher_of(c) {
                if let Some(v) = teacher_on_target::evaluate(c, t, &plan.seeds)? {
                    on_target.push((cell.label.clone(), v));
                }
            }
        }
    }
    let mut jobs = Vec::new();
    for (cell, c) in plan.cells.iter().zip(cfgs) {
        jobs.extend(runner::plan(
            c,
            &plan.cell_layout(layout, cell),
            teacher_of(c),
            &plan.methods,
            &plan.seeds,
            req.force,
        )?);
    }
    let json = serde_json::to_string_pretty(plan).expect("serializable");
    atomic_write(&plan.path(layout), json.as_bytes())?;
    if !on_target.is_empty() {
        let json = serde_json::to_string_pretty(&on_target).expect("serializable");
        atomic_write(&plan.teacher_path(layout), json.as_bytes())?;
    }
    for (h, t) in &teachers {
        let c = &sources.iter().find(|(x, _)| x == h).expect("a source").1;
        t.save(c, &teacher_layout(layout, base, c))?;
    }
    for (cell, c) in plan.cells.iter().zip(cfgs) {
        let l = plan.cell_layout(layout, cell);
        let dot = c.dfa.to_dot(c.name());
        let path = l.dfa_dot(c.name());
        if std::fs::read(&path).ok().as_deref() != Some(dot.as_bytes()) {
            atomic_write(&path, dot.as_bytes())?;
        }
    }
    runner::execute(&jobs, req)?;
    if req.shard.is_some() {
        return Ok(None);
    }
    report_from_disk(layout, plan).map(Some)
}

/// What a cell's teacher was.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellTeacher {
    pub teacher_hash: String,
    pub greedy_success: f64,
    pub solved: bool,
}

/// A transfer gain: per seed, its mean ± SE, and its 95% interval.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gain {
    /// Method minus reference, mean return over all episodes, per seed.
    pub per_seed: Vec<f64>,
    pub mean: f64,
    pub standard_error: f64,
    /// Percentile bootstrap over the paired seeds.
    pub interval: Option<Interval>,
}

impl Gain {
    /// Whether the interval includes 0 (no interval: it does).
    pub fn includes_zero(&self) -> bool {
        self.interval
            .as_ref()
            .is_none_or(|i| i.low <= 0.0 && i.high >= 0.0)
    }
}

/// One method in one cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellPoint {
    pub method: Method,
    pub gain: Gain,
    /// Restricted mean steps below the threshold to the cell's horizon,
    /// method / reference (RMST ratio), with its 95% interval.
    pub rmst_ratio: Option<Interval>,
    /// Seeds of the method / of the reference that reached the threshold, of how many.
    pub method_reached: (usize, usize),
    pub reference_reached: (usize, usize),
    /// Success rate over the last 10% of episodes, mean ± SE over seeds.
    pub final_success: MeanSe,
}

impl CellPoint {
    /// The RMST ratio as `est [low, high]` with the seeds that reached the
    /// threshold (`k/n vs k/n`), `—` if none.
    pub fn ratio_text(&self) -> String {
        self.rmst_ratio.as_ref().map_or("—".into(), |i| {
            format!(
                "{:.2} [{:.2}, {:.2}] ({}/{} vs {}/{})",
                i.estimate,
                i.low,
                i.high,
                self.method_reached.0,
                self.method_reached.1,
                self.reference_reached.0,
                self.reference_reached.1
            )
        })
    }
}

/// One cell's results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellResult {
    pub label: String,
    pub overrides: Vec<String>,
    pub values: Vec<f64>,
    /// Sampled contexts: the normalized distance from the origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distance: Option<f64>,
    pub teacher: Option<CellTeacher>,
    /// The reference's mean return over all episodes.
    pub reference_return: MeanSe,
    pub points: Vec<CellPoint>,
    /// The cell's mapped teacher acting alone on its target (greedy through
    /// χ, no learning), when the study has mapped methods.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teacher_on_target: Option<TeacherOnTarget>,
}

/// The misleading-teacher study's differences, good − misleading, paired
/// by seed, each with its 95% bootstrap interval.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MisleadingDifference {
    /// The mapped teacher's greedy target return, good − misleading: a
    /// misleading source must make this clearly positive.
    pub teacher_on_target: Option<Gain>,
    /// Per method: its gain with the good teacher − with the misleading one.
    pub gains: Vec<(Method, Gain)>,
}

/// The whole study (`sweep-<name>.json`, `misleading.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyReport {
    pub plan: StudyPlan,
    pub cells: Vec<CellResult>,
    /// The misleading-teacher study: good − misleading.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub difference: Option<MisleadingDifference>,
}

/// The paired gain of `m` over the reference with a bootstrap interval.
pub(crate) fn gain(per_seed: Vec<f64>, tag: &str, cfg: &StatsConfig) -> Gain {
    let n = per_seed.len();
    let ms = MeanSe::of(&per_seed);
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.bootstrap_seed ^ fnv1a(tag));
    let values: Vec<Option<f64>> = (0..cfg.bootstrap_resamples)
        .map(|_| {
            let s: f64 = (0..n).map(|_| per_seed[rng.random_range(0..n)]).sum();
            Some(s / n as f64)
        })
        .collect();
    let interval = (n > 0)
        .then(|| stats::percentile_interval(ms.mean, &values, cfg.confidence_level))
        .flatten();
    Gain {
        per_seed,
        mean: ms.mean,
        standard_error: ms.se,
        interval,
    }
}

/// The study's report from its plan and the runs on disk.
pub fn report_from_disk(layout: &Layout, plan: &StudyPlan) -> Result<StudyReport> {
    let cfg = StatsConfig::default();
    let on_target: Vec<(String, TeacherOnTarget)> = match std::fs::read(plan.teacher_path(layout)) {
        Ok(bytes) => serde_json::from_slice(&bytes).map_err(|e| {
            Error::Input(format!(
                "{}: not a teacher-on-target record: {e}",
                plan.teacher_path(layout).display()
            ))
        })?,
        Err(_) => Vec::new(),
    };
    let mut cells = Vec::with_capacity(plan.cells.len());
    for c in &plan.cells {
        let l = plan.cell_layout(layout, c);
        let mut env = load_env(&l.env_dir(&plan.env))?;
        // Only the study's methods (the horizon is over their runs).
        let names: Vec<&str> = plan.methods.iter().map(|m| m.name()).collect();
        env.methods.retain(|k, _| names.contains(&k.as_str()));
        for m in &plan.methods {
            let have: Vec<u64> = env
                .methods
                .get(m.name())
                .map(|r| r.iter().map(|r| r.seed).collect())
                .unwrap_or_default();
            if let Some(s) = plan.seeds.iter().find(|s| !have.contains(s)) {
                return Err(Error::Input(format!(
                    "cell `{}`: no finished run of {m} seed {s} in {}",
                    c.label,
                    l.env_dir(&plan.env).display()
                )));
            }
        }
        let summary = summarize_env(&env, &cfg)?;
        let mean_return = |m: Method, s: u64| -> f64 {
            let runs = &env.methods[m.name()];
            let r = runs.iter().find(|r| r.seed == s).expect("checked above");
            stats::mean(&r.returns)
        };
        let reference = plan.reference;
        let ref_returns: Vec<f64> = plan
            .seeds
            .iter()
            .map(|&s| mean_return(reference, s))
            .collect();
        let mut points = Vec::new();
        for &m in plan.methods.iter().filter(|&&m| m != reference) {
            let per_seed = plan
                .seeds
                .iter()
                .zip(&ref_returns)
                .map(|(&s, r)| mean_return(m, s) - r)
                .collect();
            let cmp = summary.comparison(m.name(), reference.name());
            let ms = summary.method(m.name()).expect("a summary per method");
            points.push(CellPoint {
                method: m,
                gain: gain(per_seed, &format!("{}/{}/{}", plan.env, c.label, m), &cfg),
                rmst_ratio: cmp.and_then(|c| c.rmst_ratio),
                method_reached: cmp.map_or((0, 0), |c| c.method_reached),
                reference_reached: cmp.map_or((0, 0), |c| c.baseline_reached),
                final_success: ms.final_success,
            });
        }
        let teacher = cell_teacher(layout, plan, c);
        cells.push(CellResult {
            label: c.label.clone(),
            overrides: c.overrides.clone(),
            values: c.values.clone(),
            distance: distance(plan, &c.values),
            teacher,
            reference_return: MeanSe::of(&ref_returns),
            points,
            teacher_on_target: on_target
                .iter()
                .find(|(l, _)| *l == c.label)
                .map(|(_, v)| v.clone()),
        });
    }
    let difference = (plan.kind == StudyKind::Misleading && cells.len() == 2)
        .then(|| misleading_difference(&plan.env, &cells[0], &cells[1], &cfg));
    Ok(StudyReport {
        plan: plan.clone(),
        cells,
        difference,
    })
}

/// Good − misleading per seed, for the teacher alone and every method's gain.
fn misleading_difference(
    env: &str,
    good: &CellResult,
    bad: &CellResult,
    cfg: &StatsConfig,
) -> MisleadingDifference {
    let paired = |a: &[f64], b: &[f64], tag: &str| {
        let d = a.iter().zip(b).map(|(x, y)| x - y).collect();
        gain(d, &format!("{env}/good-misleading/{tag}"), cfg)
    };
    let teacher_on_target = good
        .teacher_on_target
        .as_ref()
        .zip(bad.teacher_on_target.as_ref())
        .map(|(g, b)| paired(&g.per_seed, &b.per_seed, "teacher"));
    let gains = good
        .points
        .iter()
        .filter_map(|p| {
            let q = bad.points.iter().find(|q| q.method == p.method)?;
            Some((
                p.method,
                paired(&p.gain.per_seed, &q.gain.per_seed, p.method.name()),
            ))
        })
        .collect();
    MisleadingDifference {
        teacher_on_target,
        gains,
    }
}

/// The teacher a cell's runs used, from their manifests' teacher reference.
fn cell_teacher(layout: &Layout, plan: &StudyPlan, c: &StudyCell) -> Option<CellTeacher> {
    let l = plan.cell_layout(layout, c);
    let m = plan.methods.iter().find(|m| m.needs_teacher())?;
    let man =
        crate::analysis::results::read_manifest(&l.run_manifest(&plan.env, *m, plan.seeds[0]))
            .ok()?;
    let t = man.teacher?;
    Some(CellTeacher {
        teacher_hash: t.teacher_hash,
        greedy_success: t.greedy_success,
        solved: t.solved,
    })
}

/// A sampled context's normalized distance from the origin.
fn distance(plan: &StudyPlan, values: &[f64]) -> Option<f64> {
    let ranges = plan.ranges.as_ref()?;
    let mut sum = 0.0;
    for ((v, o), (lo, hi)) in values.iter().zip(&plan.origin).zip(ranges) {
        let o = (*o)?;
        sum += ((v - o) / (hi - lo)).powi(2);
    }
    Some((sum / values.len().max(1) as f64).sqrt())
}
