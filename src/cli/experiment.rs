//! `cadent experiment`, `cadent ablation` and `cadent plot`.

use super::input_error;
use super::options::{EnvArgs, RunOpts};
use crate::config::{dfa_file_override, ltlf_override, EnvConfig};
use crate::env::Variant;
use crate::learn::Method;
use crate::orchestrate::runner::{self, ObtainedTeacher, RunRequest, TeacherRequest};
use crate::store::Layout;
use anyhow::{Context, Result};
use clap::Args;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The four environments of the paper.
pub const PAPER_ENVS: [&str; 4] = [
    "blind_craftsman",
    "dungeon_quest",
    "mountain_car_collection",
    "warehouse_robotics",
];

#[derive(Args, Debug)]
#[command(mut_arg("seeds", |a| a
    .default_value("10")
    .help("Number of seeds per method: seeds 0..N (`--seeds 5` is the paper's protocol)")))]
pub struct ExperimentArgs {
    /// Environments (built-in names or files) [default: the paper's four].
    #[arg(value_name = "ENV")]
    pub envs: Vec<String>,
    /// Override a key of every named environment's file: dotted path = TOML
    /// value (e.g. `learning.alpha=0.2`); a key one of the files lacks is an
    /// error naming that environment. Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Methods to run, comma-separated or repeated, or `all` for every
    /// method of the table [default: the experiment set: every baseline,
    /// `crm`, `cadent`, `cadent_additive` and the mapped methods].
    #[arg(long = "method", value_name = "METHOD[,METHOD…]|all", value_delimiter = ',', value_parser = super::options::method_or_all_parser())]
    pub methods: Vec<String>,
    #[command(flatten)]
    pub run: RunOpts,
    /// Environment that also gets the ablation (cadent_fixed_trust, cadent_ad_only, cadent_pd_only).
    #[arg(long, default_value = "blind_craftsman")]
    pub ablation_env: String,
    /// Skip the ablation.
    #[arg(long)]
    pub no_ablation: bool,
    /// Write summaries only, no figures.
    #[arg(long)]
    pub no_figures: bool,
    /// Replace an environment's [dfa] table with the one in FILE (as
    /// `cadent dfa ENV --infer` writes it); `ENV=FILE` names the
    /// environment, a bare FILE needs a single ENV. Repeatable.
    #[arg(long = "dfa", value_name = "[ENV=]FILE")]
    pub dfa: Vec<String>,
    /// Replace an environment's task with an LTLf formula (as `--ltlf` of
    /// `cadent run`); `ENV=FORMULA` names the environment, a bare FORMULA
    /// needs a single ENV. Repeatable.
    #[arg(long = "ltlf", value_name = "[ENV=]FORMULA")]
    pub ltlf: Vec<String>,
}

#[derive(Args, Debug)]
pub struct AblationArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    #[command(flatten)]
    pub run: RunOpts,
    /// Write summaries only, no figures.
    #[arg(long)]
    pub no_figures: bool,
}

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The merged results directory (created if missing; what it already
    /// holds is kept and must agree with the shards).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// The shards' results directories (`--out` of each `--shard I/N` part).
    #[arg(value_name = "SHARD_DIR", required = true, num_args = 1..)]
    pub shards: Vec<PathBuf>,
    /// Write summaries only, no figures.
    #[arg(long)]
    pub no_figures: bool,
    /// Merge even if a part is missing or unfinished (the report then has
    /// fewer seeds, cells or trials than planned).
    #[arg(long)]
    pub allow_partial: bool,
}

#[derive(Args, Debug)]
pub struct PlotArgs {
    /// Results directory (as written by run, experiment or ablation).
    #[arg(value_name = "DIR", default_value = "results")]
    pub dir: PathBuf,
    /// Write summaries only, no figures.
    #[arg(long)]
    pub no_figures: bool,
    /// Use this threshold (a return that means "solved") in place of the
    /// environment file's `[evaluation] threshold`, for every environment.
    #[arg(long, value_parser = super::options::finite_f64)]
    pub threshold: Option<f64>,
    /// Use this return range for the normalized score in place of the file's
    /// `[evaluation] return_min`, `return_max`: `MIN,MAX`.
    #[arg(long, value_name = "MIN,MAX", value_delimiter = ',', num_args = 2, value_parser = super::options::finite_f64)]
    pub return_range: Option<Vec<f64>>,
}

/// Layout pictures of both variants in `DIR/<env>/figures/`.
fn write_layouts(cfg: &EnvConfig, layout: &Layout) -> Result<()> {
    let dir = layout.env_dir(cfg.name()).join("figures");
    for v in Variant::ALL {
        let env = cfg.build(v)?;
        let scene = env.scene();
        let title = format!("{} — {} variant ({})", cfg.name(), v, env.spec().size);
        for ext in ["svg", "png"] {
            let p = dir.join(format!("layout-{}.{ext}", v.name()));
            crate::plot::render::render_scene(&scene, &[], &title, &p)?;
        }
    }
    Ok(())
}

fn report(dir: &Path, figures: bool) -> Result<()> {
    report_with(dir, figures, crate::analysis::StatsConfig::default())
}

fn report_with(dir: &Path, figures: bool, stats: crate::analysis::StatsConfig) -> Result<()> {
    let opts = crate::orchestrate::report::ReportOptions { figures, stats };
    let r =
        crate::orchestrate::report::write_report_with(dir, &opts).context("writing the report")?;
    println!(
        "report: {} files, summary in {}",
        r.files.len(),
        dir.join("summary.md").display()
    );
    Ok(())
}

/// Teachers for several environments, in parallel (each is single-threaded).
fn teachers(
    cfgs: &[Arc<EnvConfig>],
    layout: &Layout,
    run: &RunOpts,
) -> Result<Vec<ObtainedTeacher>> {
    let pool = run.pool()?;
    println!("teachers: {} environment(s)…", cfgs.len());
    let out: Vec<crate::Result<ObtainedTeacher>> = pool.install(|| {
        cfgs.par_iter()
            .map(|c| runner::obtain_teacher(c, layout, TeacherRequest::default(), true))
            .collect()
    });
    let mut ts = Vec::new();
    for (c, r) in cfgs.iter().zip(out) {
        let obtained = r.with_context(|| format!("teacher of {}", c.name()))?;
        let (t, trained) = (&obtained.artifact, obtained.is_new());
        println!(
            "  {:<26} greedy success {:.2} after {} episodes{}{}",
            c.name(),
            t.greedy_success,
            t.episodes_trained,
            if trained {
                format!(" ({:.1}s)", t.wall_time_s)
            } else {
                " (reused)".into()
            },
            if t.solved {
                ""
            } else {
                "  WARNING: below target success"
            }
        );
        ts.push(obtained);
    }
    Ok(ts)
}

pub fn experiment(a: ExperimentArgs) -> Result<()> {
    a.run.check_out()?;
    let start = std::time::Instant::now();
    let names: Vec<String> = if a.envs.is_empty() {
        PAPER_ENVS.iter().map(|s| s.to_string()).collect()
    } else {
        a.envs.clone()
    };
    let dfa_files = per_env("--dfa", "FILE", &a.dfa, &names)?;
    let formulas = per_env("--ltlf", "FORMULA", &a.ltlf, &names)?;
    let mut cfgs = Vec::new();
    for ((n, dfa), ltlf) in names.iter().zip(&dfa_files).zip(&formulas) {
        if dfa.is_some() && ltlf.is_some() {
            return Err(input_error(format!(
                "environment `{n}` has both --dfa and --ltlf; give one automaton"
            )));
        }
        let mut overrides: Vec<String> = dfa
            .iter()
            .map(|f| dfa_file_override(Path::new(f)))
            .chain(ltlf.iter().map(|f| ltlf_override(f)))
            .collect();
        overrides.extend_from_slice(&a.set);
        overrides.extend(a.run.episodes_override());
        let c = EnvConfig::load(n, &overrides).with_context(|| format!("environment `{n}`"))?;
        if cfgs.iter().any(|x: &Arc<EnvConfig>| x.name() == c.name()) {
            return Err(input_error(format!(
                "environment `{}` is listed twice",
                c.name()
            )));
        }
        cfgs.push(Arc::new(c));
    }
    if !a.no_ablation && !cfgs.iter().any(|c| c.name() == a.ablation_env) {
        println!(
            "note: the ablation environment `{}` is not among the environments; no ablation runs",
            a.ablation_env
        );
    }
    let layout = Layout::new(&a.run.out);
    let ts = teachers(&cfgs, &layout, &a.run)?;
    let seeds = a.run.seed_list();
    let mut jobs = Vec::new();
    let chosen: Vec<Method> = if a.methods.is_empty() {
        Method::experiment_set()
    } else if a.methods.iter().any(|m| m == "all") {
        Method::ALL.to_vec()
    } else {
        super::options::dedup(
            a.methods
                .iter()
                .map(|m| Method::from_name(m).expect("a listed name"))
                .collect(),
        )
    };
    for (c, t) in cfgs.iter().zip(&ts) {
        let mut methods = chosen.clone();
        if !a.no_ablation && c.name() == a.ablation_env {
            for m in Method::ablation_set() {
                if !methods.contains(&m) {
                    methods.push(m);
                }
            }
        }
        jobs.extend(runner::plan(
            c,
            &layout,
            Some(t),
            &methods,
            &seeds,
            a.run.force,
        )?);
    }
    // Every run is planned (and a conflict refused) before anything is written.
    for (c, t) in cfgs.iter().zip(&ts) {
        t.save(c, &layout)?;
    }
    let reports = runner::execute(&jobs, &a.run.request())?;
    let computed = reports.iter().filter(|r| r.computed).count();
    println!(
        "{} runs ({} computed, {} already finished)",
        reports.len(),
        computed,
        reports.len() - computed
    );
    // Layouts also in a part, so a merge has them.
    if !a.no_figures {
        for c in &cfgs {
            write_layouts(c, &layout)?;
        }
    }
    if let Some(note) = a.run.shard_note() {
        println!("{note}");
        return Ok(());
    }
    report(&a.run.out, !a.no_figures)?;
    println!(
        "experiment finished in {:.1}s",
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The value of a per-environment flag (`--dfa`, `--ltlf`) for each
/// environment in `names` (same order): `ENV=VALUE`, or a bare VALUE with a
/// single environment.
fn per_env(
    flag: &str,
    what: &str,
    args: &[String],
    names: &[String],
) -> Result<Vec<Option<String>>> {
    let mut out: Vec<Option<String>> = vec![None; names.len()];
    for arg in args {
        let (i, value) = match arg.split_once('=') {
            Some((env, value)) if names.iter().any(|n| n == env) => {
                (names.iter().position(|n| n == env).expect("listed"), value)
            }
            _ if names.len() == 1 => (0, arg.as_str()),
            _ => {
                return Err(input_error(format!(
                    "{flag} {arg}: with several environments, name the one it is for: {flag} ENV={what}, ENV one of {}",
                    names.join(", ")
                )))
            }
        };
        if out[i].is_some() {
            return Err(input_error(format!(
                "{flag}: two values for environment `{}`",
                names[i]
            )));
        }
        out[i] = Some(value.to_string());
    }
    Ok(out)
}

pub fn ablation(a: AblationArgs) -> Result<()> {
    a.run.check_out()?;
    let cfg = a.env.load(&a.run.episodes_override())?;
    let layout = Layout::new(&a.run.out);
    let t = runner::obtain_teacher(&cfg, &layout, TeacherRequest::default(), false)?;
    let req = RunRequest {
        methods: Method::ablation_set(),
        ..a.run.request()
    };
    let reports = runner::run_methods(&cfg, &layout, Some(&t), &req)?;
    println!("{} ablation runs on {}", reports.len(), cfg.name());
    if !a.no_figures {
        write_layouts(&cfg, &layout)?;
    }
    if let Some(note) = a.run.shard_note() {
        println!("{note}");
        return Ok(());
    }
    report(&a.run.out, !a.no_figures)
}

pub fn plot(a: PlotArgs) -> Result<()> {
    if !a.dir.is_dir() {
        return Err(input_error(format!(
            "{} is not a results directory",
            a.dir.display()
        )));
    }
    let range = match a.return_range.as_deref() {
        Some([lo, hi]) if lo < hi => Some((*lo, *hi)),
        Some(r) => {
            return Err(input_error(format!(
                "--return-range {}: needs MIN,MAX with MIN < MAX",
                r.iter().map(f64::to_string).collect::<Vec<_>>().join(",")
            )))
        }
        None => None,
    };
    let stats = crate::analysis::StatsConfig {
        threshold: a.threshold,
        return_range: range,
        ..Default::default()
    };
    report_with(&a.dir, !a.no_figures, stats)
}

pub fn merge(a: MergeArgs) -> Result<()> {
    super::options::check_out_dir("--out", &a.out)?;
    let m = crate::orchestrate::merge::merge(&a.out, &a.shards, !a.no_figures, a.allow_partial)?;
    println!(
        "merged {} shard(s) into {}: {} files copied, {} found in several shards (identical); {} report files written",
        a.shards.len(),
        a.out.display(),
        m.copied,
        m.duplicates,
        m.written.len()
    );
    Ok(())
}
