//! Domain-shift study (`docs/METHODS.md` §7): vary one target parameter over
//! a range, run the methods at each value, and measure transfer gain against
//! the shift.
//!
//! The teacher is trained once on the unchanged source variant (a `target.…`
//! key does not change [`EnvConfig::teacher_hash`]). Each value's runs live in
//! their own results tree `DIR/<env>/sweep/<key>=<value>/`, so they resume and
//! can be summarised with `cadent plot` like any other results.
//!
//! **Transfer gain** of a method at one value is the paired difference, per
//! seed, between its mean extrinsic return over all episodes (the area under
//! its reward-per-episode curve divided by the episode count) and that of
//! `no_transfer` with the same seed; the point is the mean over seeds, with
//! its standard error. The returns are read back
//! from the run CSVs with the analysis reader ([`read_run_csv`]), so a
//! corrupted CSV is an error naming its file and line.

use crate::analysis::results::{read_manifest, read_run_csv};
use crate::analysis::stats::{self, MeanSe};
use crate::config::EnvConfig;
use crate::error::{Error, Result};
use crate::learn::Method;
use crate::orchestrate::runner::ObtainedTeacher;
use crate::orchestrate::runner::{self, RunRequest};
use crate::plot::{Figure, Panel, Series};
use crate::store::{atomic_write, Layout};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// One point of the study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GainPoint {
    pub value: f64,
    pub method: Method,
    /// Paired gain per seed (method − no_transfer, mean return over all episodes).
    pub per_seed: Vec<f64>,
    pub mean: f64,
    pub standard_error: f64,
    /// Mean over seeds of the method's final success rate.
    pub final_success: f64,
}

/// The whole study (`DIR/<env>/sweep-<key>.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepReport {
    pub env: String,
    pub key: String,
    /// The parameter's value in the unmodified file.
    pub default_value: Option<f64>,
    pub values: Vec<f64>,
    pub seeds: Vec<u64>,
    pub points: Vec<GainPoint>,
}

/// The directory of one value's results.
pub fn value_dir(layout: &Layout, env: &str, key: &str, value: f64) -> std::path::PathBuf {
    layout
        .env_dir(env)
        .join("sweep")
        .join(format!("{key}={value}"))
}

/// Reads a dotted key's number from the resolved file, if it is one.
pub fn current_value(cfg: &EnvConfig, key: &str) -> Option<f64> {
    let v = toml::Value::try_from(&cfg.file).ok()?;
    let mut cur = &v;
    for part in key.split('.') {
        cur = cur.get(part)?;
    }
    cur.as_float()
        .or_else(|| cur.as_integer().map(|i| i as f64))
}

/// What a sweep varies and runs.
#[derive(Clone, Debug)]
pub struct SweepPlan {
    /// A `target.…` key.
    pub key: String,
    pub values: Vec<f64>,
    /// Must include `no_transfer`, the reference of the gain.
    pub methods: Vec<Method>,
    pub seeds: Vec<u64>,
}

/// A sweep as planned, saved as `DIR/<env>/sweep/plan-<key>.json` before any
/// run, so its report can be rebuilt from the files alone (after `--shard`
/// parts are joined by `cadent merge`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepPlanFile {
    pub env: String,
    pub key: String,
    /// The parameter's value in the unmodified file.
    pub default_value: Option<f64>,
    pub values: Vec<f64>,
    pub methods: Vec<Method>,
    pub seeds: Vec<u64>,
}

/// The plan file of `key` in `layout`.
pub fn plan_path(layout: &Layout, env: &str, key: &str) -> std::path::PathBuf {
    layout
        .env_dir(env)
        .join("sweep")
        .join(format!("plan-{key}.json"))
}

/// Validates every value (each a full configuration load with
/// `base_overrides` plus `key=value`), saves the plan, runs every (value,
/// method, seed) — this shard's part with `req.shard` — and, unless sharded,
/// computes the gains from the files.
pub fn sweep(
    base: &EnvConfig,
    base_overrides: &[String],
    plan: &SweepPlan,
    layout: &Layout,
    teacher: &ObtainedTeacher,
    req: &RunRequest,
) -> Result<Option<SweepReport>> {
    check_plan(plan)?;
    let cfgs = value_configs(base, base_overrides, plan)?;
    let mut jobs = Vec::new();
    for (c, &v) in cfgs.iter().zip(&plan.values) {
        let l = Layout::new(value_dir(layout, base.name(), &plan.key, v));
        jobs.extend(runner::plan(
            c,
            &l,
            Some(teacher),
            &plan.methods,
            &plan.seeds,
            req.force,
        )?);
    }
    let file = SweepPlanFile {
        env: base.name().to_string(),
        key: plan.key.clone(),
        default_value: current_value(base, &plan.key),
        values: plan.values.clone(),
        methods: plan.methods.clone(),
        seeds: plan.seeds.clone(),
    };
    let json = serde_json::to_string_pretty(&file).expect("serializable");
    atomic_write(&plan_path(layout, base.name(), &plan.key), json.as_bytes())?;
    for &v in &plan.values {
        let l = Layout::new(value_dir(layout, base.name(), &plan.key, v));
        atomic_write(
            &l.dfa_dot(base.name()),
            base.dfa.to_dot(base.name()).as_bytes(),
        )?;
    }
    // Every value's runs in one pool (each job writes into its value's tree).
    runner::execute(&jobs, req)?;
    if req.shard.is_some() {
        return Ok(None);
    }
    report_from_disk(layout, &file).map(Some)
}

/// The sweep's report from its plan and the runs on disk.
pub fn report_from_disk(layout: &Layout, plan: &SweepPlanFile) -> Result<SweepReport> {
    let mut points = Vec::new();
    for &v in &plan.values {
        let l = Layout::new(value_dir(layout, &plan.env, &plan.key, v));
        points.extend(gain_points(&plan.env, plan, v, &l)?);
    }
    Ok(SweepReport {
        env: plan.env.clone(),
        key: plan.key.clone(),
        default_value: plan.default_value,
        values: plan.values.clone(),
        seeds: plan.seeds.clone(),
        points,
    })
}

/// The key is a target key, the values finite, and `no_transfer` is run.
fn check_plan(plan: &SweepPlan) -> Result<()> {
    let key = plan.key.as_str();
    if !key.starts_with("target.") {
        return Err(Error::Input(format!(
            "--param `{key}`: a domain-shift sweep varies the target variant; use a `target.…` key (e.g. target.physics.gravity)"
        )));
    }
    if plan.values.is_empty() || plan.values.iter().any(|v| !v.is_finite()) {
        return Err(Error::Input(
            "--values: give one or more finite numbers".into(),
        ));
    }
    if !plan.methods.contains(&Method::reference()) {
        return Err(Error::Input(
            "the sweep needs no_transfer as the reference of the gain".into(),
        ));
    }
    Ok(())
}

/// The configuration of every value (the base file re-read with
/// `base_overrides` and `key=value`); the source task must not change.
fn value_configs(
    base: &EnvConfig,
    base_overrides: &[String],
    plan: &SweepPlan,
) -> Result<Vec<Arc<EnvConfig>>> {
    let key = plan.key.as_str();
    let mut cfgs = Vec::new();
    for &v in &plan.values {
        let mut o = base_overrides.to_vec();
        o.push(format!("{key}={v}"));
        let cfg = EnvConfig::reload(base, &o)?;
        if cfg.teacher_hash() != base.teacher_hash() {
            return Err(Error::Input(format!(
                "--param `{key}` changes the source task; sweep target keys only"
            )));
        }
        cfgs.push(Arc::new(cfg));
    }
    Ok(cfgs)
}

/// The gain of every method at one value, from the runs in `layout`.
fn gain_points(
    env: &str,
    plan: &SweepPlanFile,
    value: f64,
    layout: &Layout,
) -> Result<Vec<GainPoint>> {
    // Mean return over all episodes (read back from the CSV), and the final
    // success rate of the manifest.
    let ret = |m: Method, s: u64| -> Result<(f64, f64)> {
        let run = read_run_csv(&layout.run_csv(env, m, s), m.name(), s)?;
        let manifest = read_manifest(&layout.run_manifest(env, m, s))?;
        Ok((
            stats::mean(&run.returns),
            manifest.diagnostics.final_success_rate,
        ))
    };
    let seeds = &plan.seeds;
    let mut points = Vec::new();
    for &m in plan.methods.iter().filter(|&&m| m != Method::reference()) {
        let mut per_seed = Vec::new();
        let mut succ = 0.0;
        for &s in seeds {
            let (a, sr) = ret(m, s)?;
            let (b, _) = ret(Method::reference(), s)?;
            per_seed.push(a - b);
            succ += sr / seeds.len() as f64;
        }
        let gain = MeanSe::of(&per_seed);
        points.push(GainPoint {
            value,
            method: m,
            per_seed,
            mean: gain.mean,
            standard_error: gain.se,
            final_success: succ,
        });
    }
    Ok(points)
}

/// Writes the report as JSON and the gain-against-shift figure (SVG and PNG).
pub fn write_outputs(r: &SweepReport, layout: &Layout) -> Result<Vec<std::path::PathBuf>> {
    let dir = layout.env_dir(&r.env);
    let json = dir.join(format!("sweep-{}.json", r.key));
    atomic_write(
        &json,
        serde_json::to_string_pretty(r)
            .expect("serializable")
            .as_bytes(),
    )?;
    let mut methods: Vec<Method> = r.points.iter().map(|p| p.method).collect();
    methods.sort();
    methods.dedup();
    let series = methods
        .iter()
        .map(|&m| Series {
            label: m.info().display.to_string(),
            color: crate::plot::style::method_color(m.name()),
            points: r
                .points
                .iter()
                .filter(|p| p.method == m)
                .map(|p| (p.value, p.mean, p.standard_error))
                .collect(),
            dashed: false,
            markers: false,
        })
        .collect();
    let fig = Figure::stacked(
        format!("{}: transfer gain against domain shift in {}", r.env, r.key),
        format!(
            "gain = mean return over all episodes minus no_transfer's, paired by seed · mean ± 1 SE over {} seeds{}",
            r.seeds.len(),
            r.default_value.map(|d| format!(" · file default {d}")).unwrap_or_default()
        ),
        vec![Panel {
            title: String::new(),
            x_label: r.key.clone(),
            y_label: "transfer gain (return)".into(),
            series,
            hlines: vec![],
            log_x: false,
        }],
    );
    let fig_dir = dir.join("figures");
    let svg = fig_dir.join(format!("sweep-{}.svg", r.key));
    let png = fig_dir.join(format!("sweep-{}.png", r.key));
    fig.write_svg(&svg)?;
    fig.write_png(&png)?;
    Ok(vec![json, svg, png])
}

/// A plain table of the gains.
pub fn table(r: &SweepReport) -> String {
    let mut s = format!(
        "{:>12} {:<20} {:>10} {:>8} {:>9}\n",
        r.key.rsplit('.').next().unwrap_or(""),
        "METHOD",
        "GAIN",
        "±SE",
        "FINAL_SR"
    );
    for p in &r.points {
        s.push_str(&format!(
            "{:>12} {:<20} {:>10.3} {:>8.3} {:>9.2}\n",
            p.value,
            p.method.name(),
            p.mean,
            p.standard_error,
            p.final_success
        ));
    }
    s
}
