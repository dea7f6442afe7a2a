//! The `cadent` command line (clap derive). Options are converted into the
//! library's validated types here; CLI types stay out of the core.

mod benchmark;
mod dfa;
mod envs;
mod experiment;
mod options;
mod rollout;
mod run;
mod sweep;
mod tune;

use crate::Error;
use anyhow::Result;
use clap::{Parser, Subcommand};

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
    Envs(envs::EnvsArgs),
    /// Print or draw an environment's task automaton (DFA), or infer one
    /// from traces (`--infer`).
    Dfa(dfa::DfaArgs),
    /// Train a teacher on the source variant and save DIR/<env>/teacher.json.
    Teacher(run::TeacherArgs),
    /// Run student methods × seeds on the target variant (reusing or training the teacher).
    Run(run::RunArgs),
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
    /// Join the results directories of `--shard I/N` parts into one, with its report.
    Merge(experiment::MergeArgs),
    /// Search transfer hyperparameters with the same budget for every method.
    Tune(tune::TuneArgs),
    /// Domain-shift study: transfer gain against one to three parameters of
    /// the teacher's or the student's world (grid, zipped or sampled contexts).
    Sweep(sweep::SweepArgs),
    /// Misleading-teacher study: every method's transfer gain with the
    /// file's teacher and with one whose source was changed (the file's
    /// built-in study `[misleading]`, or --source-set).
    Misleading(sweep::MisleadingArgs),
    /// Every method on held-out generated instances (a split's first N):
    /// per-instance gains, IQM, probability of improvement and the
    /// negative-transfer rate.
    Benchmark(benchmark::BenchmarkArgs),
}

/// Parses the process's command line and runs it.
pub fn main() -> std::process::ExitCode {
    main_with(std::env::args_os())
}

/// Parses `args` (the program name first) and runs the command: what the
/// `cadent` binary and the Python package's `cadent` command both do.
pub fn main_with<I, T>(args: I) -> std::process::ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let args: Vec<std::ffi::OsString> = args.into_iter().map(Into::into).collect();
    crate::orchestrate::part::set_command(
        args.iter()
            .skip(1)
            .map(|a| a.to_string_lossy().into_owned())
            .collect(),
    );
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return std::process::ExitCode::from(e.exit_code().clamp(0, 255) as u8);
        }
    };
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

fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Envs(a) => envs::envs(a),
        Command::Dfa(a) => dfa::dfa(a),
        Command::Teacher(a) => run::teacher(a),
        Command::Run(a) => run::run(a),
        Command::Rollout(a) => rollout::rollout(a),
        Command::Render(a) => rollout::render(a),
        Command::Tune(a) => tune::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Misleading(a) => sweep::misleading(a),
        Command::Benchmark(a) => benchmark::run(a),
        Command::Experiment(a) => experiment::experiment(a),
        Command::Ablation(a) => experiment::ablation(a),
        Command::Plot(a) => experiment::plot(a),
        Command::Merge(a) => experiment::merge(a),
    }
}
