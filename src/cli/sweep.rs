//! `cadent sweep` (domain-shift studies over one to three keys of either
//! variant, zipped keys or sampled contexts; see `crate::orchestrate::study`,
//! and `crate::orchestrate::sweep` for the original one-key form) and
//! `cadent misleading` (the misleading-teacher study).

use super::input_error;
use super::options::{dedup, method_parser, EnvArgs, RunOpts, TeacherOpts};
use crate::method::Method;
use crate::orchestrate::runner::{self, TeacherRequest};
use crate::orchestrate::study::{self, StudyKind};
use crate::store::Layout;
use anyhow::Result;
use clap::Args;

#[derive(Args, Debug)]
#[command(mut_arg("seeds", |a| a.default_value("3")))]
pub struct SweepArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    /// A key to vary and its values: `KEY=v1,v2,…` (repeat for a grid of
    /// up to 3 keys, or with --zip), `KEY=lo:hi` with --sample. Keys are
    /// `source.…` (the teacher's world: one teacher per source value, kept
    /// and reused) or `target.…`. The original form `--param KEY --values
    /// v1,v2,…` (one target key) keeps its output.
    #[arg(long = "param", value_name = "KEY=VALUES", required = true)]
    pub params: Vec<String>,
    /// Values of the one `--param KEY` (the original form), e.g. 8,10,12.
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    pub values: Vec<f64>,
    /// Pair the keys' values element-wise (one axis along which several
    /// parameters move together) instead of the cartesian grid.
    #[arg(long, conflicts_with = "sample")]
    pub zip: bool,
    /// Draw N contexts uniformly from the `KEY=lo:hi` ranges (CARL-style),
    /// from a seeded stream (--sample-seed).
    #[arg(long, value_name = "N", value_parser = super::options::positive::<usize>)]
    pub sample: Option<usize>,
    /// Seed of the stream the sampled contexts are drawn from.
    #[arg(long, default_value_t = 0, requires = "sample")]
    pub sample_seed: u64,
    /// Methods, comma-separated or repeated (no_transfer is always added as
    /// the reference) [default: cadent, ad, pd].
    #[arg(long = "method", value_name = "METHOD[,METHOD…]", value_delimiter = ',', value_parser = method_parser())]
    pub methods: Vec<Method>,
    /// Seeds per (cell, method) and the rest of the run options; runs land in
    /// DIR/<env>/sweep/<key>=<value>[,<key>=<value>…]/.
    #[command(flatten)]
    pub run: RunOpts,
    #[command(flatten)]
    pub teacher: TeacherOpts,
}

/// The largest number of keys of a grid.
const MAX_GRID_KEYS: usize = 3;

/// One `--param KEY=SPEC`.
enum ParamSpec {
    List(Vec<f64>),
    Range(f64, f64),
}

fn parse_param(p: &str) -> Result<(String, ParamSpec)> {
    let (key, spec) = p.split_once('=').ok_or_else(|| {
        input_error(format!(
            "--param `{p}`: expected KEY=v1,v2,… or KEY=lo:hi (or KEY with --values)"
        ))
    })?;
    let key = key.trim().to_string();
    let num = |s: &str| -> Result<f64> {
        let v: f64 = s
            .trim()
            .parse()
            .map_err(|_| input_error(format!("--param `{key}`: `{s}` is not a number")))?;
        if !v.is_finite() {
            return Err(input_error(format!(
                "--param `{key}`: `{s}` is not a finite number"
            )));
        }
        Ok(v)
    };
    if let Some((lo, hi)) = spec.split_once(':') {
        let (lo, hi) = (num(lo)?, num(hi)?);
        if lo >= hi {
            return Err(input_error(format!(
                "--param `{key}={spec}`: the range lo:hi needs lo < hi"
            )));
        }
        return Ok((key, ParamSpec::Range(lo, hi)));
    }
    let values = spec.split(',').map(num).collect::<Result<Vec<f64>>>()?;
    if values.is_empty() {
        return Err(input_error(format!("--param `{key}`: no values")));
    }
    Ok((key, ParamSpec::List(values)))
}

pub fn run(a: SweepArgs) -> Result<()> {
    a.run.check_out()?;
    let overrides = a.env.overrides(&a.run.episodes_override());
    let cfg = crate::EnvConfig::load(&a.env.env, &overrides)?;
    let mut methods = if a.methods.is_empty() {
        vec![Method::Cadent, Method::Ad, Method::Pd]
    } else {
        dedup(a.methods.clone())
    };
    if !a.values.is_empty() {
        return legacy(&a, &cfg, &overrides, methods);
    }
    let mut axes: Vec<(String, ParamSpec)> = Vec::new();
    for p in &a.params {
        let (k, spec) = parse_param(p)?;
        if axes.iter().any(|(x, _)| *x == k) {
            return Err(input_error(format!("--param `{k}` is given twice")));
        }
        axes.push((k, spec));
    }
    let keys: Vec<String> = axes.iter().map(|(k, _)| k.clone()).collect();
    let (kind, cells, ranges) = if let Some(n) = a.sample {
        let ranges = axes
            .iter()
            .map(|(k, s)| match s {
                ParamSpec::Range(lo, hi) => Ok((k.clone(), (*lo, *hi))),
                ParamSpec::List(_) => Err(input_error(format!(
                    "--param `{k}`: --sample draws from a range, give KEY=lo:hi"
                ))),
            })
            .collect::<Result<Vec<_>>>()?;
        let cells = crate::orchestrate::study_cells::sample_cells(&ranges, n, a.sample_seed);
        (
            StudyKind::Sample,
            cells,
            Some(ranges.into_iter().map(|(_, r)| r).collect()),
        )
    } else {
        let lists = axes
            .iter()
            .map(|(k, s)| match s {
                ParamSpec::List(v) => Ok((k.clone(), v.clone())),
                ParamSpec::Range(..) => Err(input_error(format!(
                    "--param `{k}`: a range lo:hi needs --sample N; a grid takes KEY=v1,v2,…"
                ))),
            })
            .collect::<Result<Vec<_>>>()?;
        if a.zip {
            let n = lists[0].1.len();
            if let Some((k, v)) = lists.iter().find(|(_, v)| v.len() != n) {
                return Err(input_error(format!(
                    "--zip pairs the values element-wise: `{}` has {n} values but `{k}` has {}",
                    lists[0].0,
                    v.len()
                )));
            }
            (
                StudyKind::Zip,
                crate::orchestrate::study_cells::zip_cells(&lists),
                None,
            )
        } else {
            if lists.len() > MAX_GRID_KEYS {
                return Err(input_error(format!(
                    "a grid takes at most {MAX_GRID_KEYS} keys ({} given); use --zip for one axis of several parameters, or --sample",
                    lists.len()
                )));
            }
            (
                StudyKind::Grid,
                crate::orchestrate::study_cells::grid_cells(&lists),
                None,
            )
        }
    };
    let seed = (kind == StudyKind::Sample).then_some(a.sample_seed);
    if !methods.contains(&Method::reference()) {
        methods.push(Method::reference());
    }
    let (plan, cfgs) = study::plan_study(
        &cfg,
        &overrides,
        kind,
        &keys,
        cells,
        ranges,
        seed,
        &methods,
        &a.run.seed_list(),
    )?;
    finish(&a.run, &cfg, &plan, &cfgs, a.teacher.request())
}

/// Runs a planned study and prints its table and files.
fn finish(
    run: &RunOpts,
    cfg: &crate::EnvConfig,
    plan: &study::StudyPlan,
    cfgs: &[std::sync::Arc<crate::EnvConfig>],
    teacher: TeacherRequest,
) -> Result<()> {
    let layout = Layout::new(&run.out);
    let Some(report) = study::run_study(cfg, plan, cfgs, &layout, teacher, &run.request())? else {
        println!("{}", run.shard_note().expect("sharded"));
        return Ok(());
    };
    let files = crate::orchestrate::study_figures::write_outputs(&report, &layout)?;
    print!("{}", crate::orchestrate::study_figures::table(&report));
    for f in files {
        println!("wrote {}", f.display());
    }
    Ok(())
}

/// `--param KEY --values …`: the original one-key sweep and its output.
fn legacy(
    a: &SweepArgs,
    cfg: &crate::EnvConfig,
    overrides: &[String],
    mut methods: Vec<Method>,
) -> Result<()> {
    let [key] = a.params.as_slice() else {
        return Err(input_error(
            "--values goes with one --param KEY; for several keys give --param KEY=v1,v2,… each",
        ));
    };
    if key.contains('=') {
        return Err(input_error(format!(
            "--param `{key}` with --values: give the key alone (--param KEY --values v1,v2), or the values in the key (--param KEY=v1,v2)"
        )));
    }
    if !methods.contains(&Method::reference()) {
        methods.push(Method::reference());
    }
    if a.values.iter().any(|v| !v.is_finite()) {
        return Err(input_error("--values: every value must be a finite number"));
    }
    let layout = Layout::new(&a.run.out);
    let teacher = runner::ensure_teacher(cfg, &layout, a.teacher.request(), false)?;
    let req = a.run.request();
    let plan = crate::orchestrate::sweep::SweepPlan {
        key: key.clone(),
        values: a.values.clone(),
        methods,
        seeds: a.run.seed_list(),
    };
    let Some(report) =
        crate::orchestrate::sweep::sweep(cfg, overrides, &plan, &layout, &teacher, &req)?
    else {
        println!("{}", a.run.shard_note().expect("sharded"));
        return Ok(());
    };
    let files = crate::orchestrate::sweep::write_outputs(&report, &layout)?;
    print!("{}", crate::orchestrate::sweep::table(&report));
    for f in files {
        println!("wrote {}", f.display());
    }
    Ok(())
}

#[derive(Args, Debug)]
#[command(mut_arg("seeds", |a| a.default_value("10")))]
pub struct MisleadingArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    /// A change of the teacher's source task that makes its mapped advice
    /// wrong in part of the student's state space, `source.KEY=VALUE`
    /// (repeatable), e.g. `source.items.sensor_array=-4.0` or
    /// `source.map=dungeon_quest_source_moved.txt`; the student's target
    /// stays the file's [default: the environment file's built-in study,
    /// its `[misleading]` table: that source change, on the study's own
    /// target `[misleading] set`].
    #[arg(long = "source-set", value_name = "source.KEY=VALUE")]
    pub source_set: Vec<String>,
    /// Methods, comma-separated or repeated (no_transfer is always added as
    /// the reference) [default: the default experiment's methods].
    #[arg(long = "method", value_name = "METHOD[,METHOD…]", value_delimiter = ',', value_parser = method_parser())]
    pub methods: Vec<Method>,
    /// Seeds per method and the rest of the run options. On the file's
    /// target the good teacher's runs are the ordinary runs in DIR/<env>/
    /// (shared with `experiment`) and the misleading teacher's are in
    /// DIR/<env>/misleading/; the built-in study with its own target keeps
    /// both in DIR/<env>/misleading/good/ and misleading/.
    #[command(flatten)]
    pub run: RunOpts,
    #[command(flatten)]
    pub teacher: TeacherOpts,
}

pub fn misleading(a: MisleadingArgs) -> Result<()> {
    a.run.check_out()?;
    for s in &a.source_set {
        if !s.starts_with("source.") || !s.contains('=') {
            return Err(input_error(format!(
                "--source-set `{s}`: give source.KEY=VALUE (the misleading teacher's source task; the student's target stays as it is)"
            )));
        }
    }
    let mut overrides = a.env.overrides(&a.run.episodes_override());
    // Without --source-set: the file's built-in study, on its own target.
    let (source_set, target) = if a.source_set.is_empty() {
        let file = crate::EnvConfig::load(&a.env.env, &overrides)?;
        let m = file.file.misleading.clone();
        if m.source.is_empty() {
            return Err(input_error(format!(
                "{} has no built-in misleading study (no [misleading] table): give --source-set source.KEY=VALUE",
                a.env.env
            )));
        }
        (m.source, m.set)
    } else {
        (a.source_set.clone(), Vec::new())
    };
    // The study's target first, so that the command's --set can change it.
    overrides.splice(0..0, target.iter().cloned());
    let cfg = match crate::EnvConfig::load(&a.env.env, &overrides) {
        Err(e) if !target.is_empty() => {
            return Err(input_error(format!(
                "the study's target ([misleading] set = {target:?}): {e}"
            )))
        }
        r => r?,
    };
    let mut methods = if a.methods.is_empty() {
        Method::experiment_set()
    } else {
        dedup(a.methods.clone())
    };
    if !methods.contains(&Method::reference()) {
        methods.push(Method::reference());
    }
    let (mut plan, cfgs) = study::plan_study(
        &cfg,
        &overrides,
        StudyKind::Misleading,
        &[],
        crate::orchestrate::study_cells::misleading_cells(&source_set),
        None,
        None,
        &methods,
        &a.run.seed_list(),
    )?;
    plan.target = target;
    if cfgs[1].teacher_hash() == cfg.teacher_hash() {
        return Err(input_error(
            "the source change does not change the teacher's source task (same source configuration)",
        ));
    }
    finish(&a.run, &cfg, &plan, &cfgs, a.teacher.request())
}
