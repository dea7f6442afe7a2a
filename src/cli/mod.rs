//! The `cadent` command line (clap derive). Options are converted into the
//! library's validated types here; CLI types stay out of the core.

mod experiment;
mod rollout;
mod sweep;
mod tune;

use anyhow::{Context, Result};
use cadent::config::EnvConfig;
use cadent::env::{EnvKind, Variant};
use cadent::learn::teacher::describe_knowledge;
use cadent::learn::Method;
use cadent::orchestrate::runner::{self, RunReport, RunRequest, TeacherRequest};
use cadent::store::Layout;
use cadent::Error;
use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// cadent: a physics-backed transfer-learning benchmark and the reference
/// implementation of CADENT (gated hybrid distillation).
///
/// ENV is a built-in environment name (see `cadent envs`) or a path to an
/// environment file. Exit codes: 0 success, 2 bad input, 1 other failures.
#[derive(Parser, Debug)]
#[command(name = "cadent", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// List environments: variants, sizes, action and state counts; with ENV,
    /// its observation, action and label tables.
    Envs(EnvsArgs),
    /// Print an environment's task automaton (DFA).
    Dfa(DfaArgs),
    /// Train a teacher on the source variant and save DIR/<env>/teacher.json.
    Teacher(TeacherArgs),
    /// Run student methods × seeds on the target variant (reusing or training the teacher).
    Run(RunArgs),
    /// Roll out a policy or an action list and print one CSV row per step.
    Rollout(rollout::RolloutArgs),
    /// Draw a variant's layout or terrain (and optionally one rollout) to SVG or PNG.
    Render(rollout::RenderArgs),
    /// The paper's suite: teachers, the main methods × seeds on every
    /// environment, the ablation, statistics and figures (resumable).
    Experiment(experiment::ExperimentArgs),
    /// CADENT and its three ablations on one environment, with statistics and figures.
    Ablation(experiment::AblationArgs),
    /// Rebuild summary.json, summary.md and every figure from the CSVs of a results directory.
    Plot(experiment::PlotArgs),
    /// Search transfer hyperparameters with the same budget for every method.
    Tune(tune::TuneArgs),
    /// Domain-shift study: transfer gain against one target parameter.
    Sweep(sweep::SweepArgs),
}

/// Options shared by every command that loads an environment.
#[derive(Args, Debug, Clone)]
pub struct EnvArgs {
    /// Built-in environment name or path to an environment file.
    #[arg(value_name = "ENV")]
    pub env: String,
    /// Override a key of the environment file: dotted path = TOML value
    /// (e.g. `learning.alpha=0.2`, `target.slip=0.1`). Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

impl EnvArgs {
    pub fn load(&self, extra: &[String]) -> Result<EnvConfig> {
        let mut all = self.set.clone();
        all.extend_from_slice(extra);
        Ok(EnvConfig::load(&self.env, &all)?)
    }
}

#[derive(Args, Debug)]
pub struct EnvsArgs {
    /// Show the observation, action and label tables of this environment.
    #[arg(value_name = "ENV")]
    pub env: Option<String>,
    /// Overrides for ENV (as in `run`).
    #[arg(long = "set", value_name = "KEY=VALUE", requires = "env")]
    pub set: Vec<String>,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum DfaFormat {
    /// Graphviz DOT.
    Dot,
    /// A readable table.
    Text,
}

#[derive(Args, Debug)]
pub struct DfaArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    #[arg(long, value_enum, default_value = "text")]
    pub format: DfaFormat,
}

#[derive(Args, Debug)]
pub struct TeacherArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    /// Teacher seed [default: the file's teacher.seed].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Training budget in episodes [default: the file's teacher.episodes].
    #[arg(long)]
    pub episodes: Option<u64>,
    /// Results directory.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
}

pub(crate) fn method_parser() -> impl TypedValueParser<Value = Method> {
    PossibleValuesParser::new(cadent::method::table::names())
        .map(|s| Method::from_name(&s).expect("listed"))
}

#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    /// Methods to run (repeat or comma-separate) [default: all eight].
    #[arg(long = "method", value_delimiter = ',', value_parser = method_parser())]
    pub methods: Vec<Method>,
    /// Number of seeds: runs seeds 0..N.
    #[arg(long, default_value_t = 5)]
    pub seeds: u64,
    /// Student episodes per run [default: the file's learning.episodes].
    #[arg(long)]
    pub episodes: Option<u64>,
    /// Results directory.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Write one JSON object per line per Q update (every term of the update rule).
    #[arg(long, value_name = "FILE")]
    pub trace: Option<PathBuf>,
    /// Worker threads [default: all cores]. Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Recompute and overwrite finished runs (also runs with another configuration).
    #[arg(long)]
    pub force: bool,
    /// Train a new teacher even if DIR/<env>/teacher.json exists.
    #[arg(long)]
    pub retrain_teacher: bool,
    /// Teacher seed when a teacher is trained [default: the file's teacher.seed].
    #[arg(long)]
    pub teacher_seed: Option<u64>,
    /// Teacher budget when a teacher is trained [default: the file's teacher.episodes].
    #[arg(long)]
    pub teacher_episodes: Option<u64>,
}

/// Parses the command line and runs it.
pub fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            let input = e.chain().any(|c| {
                c.downcast_ref::<Error>().is_some_and(Error::is_input)
                    || c.downcast_ref::<InputError>().is_some()
            });
            std::process::ExitCode::from(if input { 2 } else { 1 })
        }
    }
}

/// A bad command-line value found after parsing (exit code 2).
#[derive(Debug)]
pub struct InputError(pub String);

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

pub fn input_error(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(InputError(msg.into()))
}

/// `--episodes N` as the override `learning.episodes=N` (so manifests show the resolved budget).
pub(crate) fn episodes_override(episodes: Option<u64>) -> Vec<String> {
    episodes
        .map(|e| vec![format!("learning.episodes={e}")])
        .unwrap_or_default()
}

/// Rejects zero counts of the options every long-running command shares.
pub(crate) fn check_counts(
    seeds: u64,
    threads: Option<usize>,
    episodes: Option<u64>,
) -> Result<()> {
    if seeds == 0 {
        return Err(input_error("--seeds must be at least 1"));
    }
    if threads == Some(0) {
        return Err(input_error("--threads must be at least 1"));
    }
    if episodes == Some(0) {
        return Err(input_error(
            "--episodes must be at least 1 (learning.episodes)",
        ));
    }
    Ok(())
}

fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Envs(a) => match a.env {
            Some(e) => env_detail(&EnvArgs { env: e, set: a.set }),
            None => envs(),
        },
        Command::Dfa(a) => {
            let cfg = a.env.load(&[])?;
            match a.format {
                DfaFormat::Dot => print!("{}", cfg.dfa.to_dot(cfg.name())),
                DfaFormat::Text => print!("{}", cfg.dfa.to_text()),
            }
            Ok(())
        }
        Command::Teacher(a) => teacher(a),
        Command::Run(a) => run(a),
        Command::Rollout(a) => rollout::rollout(a),
        Command::Render(a) => rollout::render(a),
        Command::Tune(a) => tune::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Experiment(a) => experiment::experiment(a),
        Command::Ablation(a) => experiment::ablation(a),
        Command::Plot(a) => experiment::plot(a),
    }
}

fn envs() -> Result<()> {
    let header = [
        "ENV",
        "VARIANT",
        "SIZE",
        "ACTIONS",
        "OBS",
        "STATES",
        "|Q|",
        "STATES×|Q|",
        "MAX_STEPS",
    ];
    let mut rows: Vec<[String; 9]> = Vec::new();
    for name in cadent::env::registry::env_names() {
        let cfg = EnvConfig::load(name, &[])?;
        for v in Variant::ALL {
            let env = cfg.build(v)?;
            let s = env.spec();
            rows.push([
                name.to_string(),
                v.name().to_string(),
                s.size.clone(),
                s.n_actions().to_string(),
                s.obs.len().to_string(),
                s.n_states.to_string(),
                cfg.dfa.n_states().to_string(),
                (s.n_states * cfg.dfa.n_states()).to_string(),
                s.max_steps.to_string(),
            ]);
        }
    }
    let width: Vec<usize> = (0..9)
        .map(|i| {
            rows.iter()
                .map(|r| r[i].chars().count())
                .chain([header[i].chars().count()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |cells: &[&str]| {
        let parts: Vec<String> = cells
            .iter()
            .enumerate()
            .map(|(i, c)| {
                if i < 3 {
                    format!("{c:<w$}", w = width[i])
                } else {
                    format!("{c:>w$}", w = width[i])
                }
            })
            .collect();
        println!("{}", parts.join("  ").trim_end());
    };
    line(&header);
    for r in &rows {
        line(&r.iter().map(String::as_str).collect::<Vec<_>>());
    }
    println!();
    println!("kinds: {}", EnvKind::ALL.map(|k| k.name()).join(", "));
    println!("methods: {}", cadent::method::table::names().join(", "));
    Ok(())
}

/// Markdown tables of one environment's variants.
fn env_detail(a: &EnvArgs) -> Result<()> {
    let cfg = a.load(&[])?;
    println!("# {}\n\n{}\n", cfg.name(), cfg.file.env.description);
    for v in Variant::ALL {
        let env = cfg.build(v)?;
        let s = env.spec();
        println!("## {v}: {}\n", s.size);
        println!(
            "{} tabular states × {} automaton states × {} actions; step limit {}; return bounds [{}, {}]\n",
            s.n_states,
            cfg.dfa.n_states(),
            s.n_actions(),
            s.max_steps,
            s.return_bounds.0,
            s.return_bounds.1
        );
        println!("| index | observation | min | max | unit |\n|---|---|---|---|---|");
        for (i, d) in s.obs.iter().enumerate() {
            println!("| {i} | {} | {} | {} | {} |", d.name, d.low, d.high, d.unit);
        }
        println!("\n| action | name |\n|---|---|");
        for (i, n) in s.actions.iter().enumerate() {
            println!("| {i} | {n} |");
        }
        println!("\nlabels (in reporting order): {}\n", s.labels.join(", "));
    }
    Ok(())
}

fn teacher(a: TeacherArgs) -> Result<()> {
    let cfg = a.env.load(&[])?;
    if a.episodes == Some(0) {
        return Err(input_error("--episodes must be at least 1"));
    }
    let layout = Layout::new(&a.out);
    let (t, _) = runner::ensure_teacher(
        &cfg,
        &layout,
        TeacherRequest {
            seed: a.seed,
            episodes: a.episodes,
            retrain: true,
        },
        false,
    )?;
    print_teacher(&t, &layout);
    print!("{}", describe_knowledge(&t));
    Ok(())
}

fn print_teacher(t: &cadent::learn::TeacherArtifact, layout: &Layout) {
    println!(
        "teacher {} (seed {}): greedy success {:.2} over {} rollouts after {} episodes ({} steps, {:.1}s){}",
        t.env,
        t.seed,
        t.greedy_success,
        t.evaluations.last().map(|_| "the evaluation").unwrap_or("the"),
        t.episodes_trained,
        t.total_steps,
        t.wall_time_s,
        if t.solved {
            String::new()
        } else {
            format!(" — WARNING: below the target success {:.2}; transfer from this teacher is weak", t.target_success)
        }
    );
    println!("  saved {}", layout.teacher(&t.env).display());
}

fn run(a: RunArgs) -> Result<()> {
    check_counts(a.seeds, a.threads, a.episodes)?;
    let extra = episodes_override(a.episodes);
    let cfg = a.env.load(&extra)?;
    let methods = if a.methods.is_empty() {
        Method::ALL.to_vec()
    } else {
        dedup(a.methods)
    };
    let layout = Layout::new(&a.out);
    let teacher = if methods.iter().any(|m| m.needs_teacher()) {
        let (t, trained) = runner::ensure_teacher(
            &cfg,
            &layout,
            TeacherRequest {
                seed: a.teacher_seed,
                episodes: a.teacher_episodes,
                retrain: a.retrain_teacher,
            },
            false,
        )
        .context("obtaining the teacher")?;
        if trained {
            print_teacher(&t, &layout);
        } else {
            println!(
                "reusing teacher {} (seed {}, greedy success {:.2})",
                layout.teacher(&t.env).display(),
                t.seed,
                t.greedy_success
            );
        }
        Some(t)
    } else {
        None
    };
    let req = RunRequest {
        methods,
        seeds: (0..a.seeds).collect(),
        force: a.force,
        threads: a.threads,
        trace: a.trace.clone(),
        quiet: false,
    };
    let start = std::time::Instant::now();
    let reports = runner::run_methods(&cfg, &layout, teacher.as_ref(), &req)?;
    print_summary(&cfg, &reports);
    let computed = reports.iter().filter(|r| r.computed).count();
    println!(
        "{} runs ({} computed, {} already finished) in {:.1}s; results in {}",
        reports.len(),
        computed,
        reports.len() - computed,
        start.elapsed().as_secs_f64(),
        layout.env_dir(cfg.name()).display()
    );
    if let Some(t) = &a.trace {
        println!("trace written to {}", t.display());
    }
    Ok(())
}

fn dedup(v: Vec<Method>) -> Vec<Method> {
    let mut out: Vec<Method> = Vec::new();
    for m in v {
        if !out.contains(&m) {
            out.push(m);
        }
    }
    out
}

/// Per-method summary over seeds.
fn print_summary(cfg: &EnvConfig, reports: &[RunReport]) {
    let mut methods: Vec<Method> = reports.iter().map(|r| r.method).collect();
    methods.dedup();
    println!(
        "\n{} (target, {} episodes per run)\n{:<20} {:>5} {:>14} {:>9} {:>16} {:>18} {:>10} {:>8}",
        cfg.name(),
        cfg.file.learning.episodes,
        "METHOD",
        "SEEDS",
        "FINAL_RETURN",
        "FINAL_SR",
        "FIRST_SUCCESS_EP",
        "FIRST_SUCCESS_STEPS",
        "ω<0.5",
        "Q_RANGE"
    );
    for m in methods {
        let rs: Vec<&RunReport> = reports.iter().filter(|r| r.method == m).collect();
        let n = rs.len() as f64;
        let mut final_ret = 0.0;
        let mut final_sr = 0.0;
        let mut firsts = Vec::new();
        let mut first_steps = Vec::new();
        let mut low = 0.0;
        let mut bad = 0;
        for r in &rs {
            let d = &r.manifest.diagnostics;
            final_sr += d.final_success_rate / n;
            low += d.teacher_dominated_share / n;
            if d.q_out_of_range {
                bad += 1;
            }
            if let (Some(e), Some(s)) = (d.first_success_episode, d.first_success_steps) {
                firsts.push(e as f64);
                first_steps.push(s as f64);
            }
            final_ret += d.final_mean_return / n;
        }
        let mean = |v: &[f64]| {
            if v.is_empty() {
                "never".to_string()
            } else {
                format!(
                    "{:.0} ({}/{})",
                    v.iter().sum::<f64>() / v.len() as f64,
                    v.len(),
                    rs.len()
                )
            }
        };
        println!(
            "{:<20} {:>5} {:>14.2} {:>9.2} {:>16} {:>18} {:>10} {:>8}",
            m.name(),
            rs.len(),
            final_ret,
            final_sr,
            mean(&firsts),
            mean(&first_steps),
            if m.is_gated() {
                format!("{:.2}", low)
            } else {
                "-".into()
            },
            if bad > 0 {
                format!("{bad} OUT")
            } else {
                "ok".into()
            }
        );
    }
    println!("FINAL_* = mean over the last 10% of episodes; FIRST_SUCCESS_* = mean over seeds that succeeded (count/seeds); Q_RANGE flags Q-tables outside what the rewards allow.");
}
