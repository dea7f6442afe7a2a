//! `cadent tune`: equal-budget hyperparameter search (see `crate::orchestrate::tune`).

use super::input_error;
use super::options::{method_parser, positive, EnvArgs, RunOpts};
use crate::method::Method;
use crate::orchestrate::runner::{self, TeacherRequest};
use crate::orchestrate::tune::{self, TuneOptions};
use crate::store::Layout;
use anyhow::Result;
use clap::Args;

#[derive(Args, Debug)]
#[command(mut_arg("seeds", |a| a
    .default_value("3")
    .help("Tuning seeds per trial: seeds 10000..10000+N, disjoint from the evaluation seeds 0..N of run and experiment")))]
#[command(mut_arg("out", |a| a.help("Results directory: the teacher, every trial's runs in DIR/<env>/tune/, DIR/<env>/tune.json and the sensitivity figures")))]
#[command(mut_arg("force", |a| a.help("Recompute trials whose runs are already finished")))]
pub struct TuneArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    /// Methods to tune, comma-separated or repeated [default: every method with a search space].
    #[arg(long = "method", value_name = "METHOD[,METHOD…]", value_delimiter = ',', value_parser = method_parser())]
    pub methods: Vec<Method>,
    /// Trials per method (trial 0: the transfer strength at 0, "off"; trial 1: the file's current values): the same budget for every method.
    #[arg(long, default_value_t = 24, value_parser = positive::<usize>)]
    pub trials: usize,
    /// Seed of the random search.
    #[arg(long, default_value_t = 0)]
    pub search_seed: u64,
    #[command(flatten)]
    pub run: RunOpts,
}

pub fn run(a: TuneArgs) -> Result<()> {
    a.run.check_out()?;
    let methods = if a.methods.is_empty() {
        Method::tuned()
    } else {
        a.methods.clone()
    };
    let tuned = Method::tuned();
    if let Some(m) = methods.iter().find(|m| !tuned.contains(m)) {
        let names: Vec<&str> = tuned.iter().map(|m| m.name()).collect();
        return Err(input_error(format!(
            "--method {m}: only {} are tuned (an ablation uses the values of its method's table)",
            names.join(", ")
        )));
    }
    let cfg = a.env.load(&a.run.episodes_override())?;
    let layout = Layout::new(&a.run.out);
    let teacher = runner::ensure_teacher(&cfg, &layout, TeacherRequest::default(), false)?;
    let opts = TuneOptions {
        methods,
        trials: a.trials,
        seeds: a.run.seeds,
        search_seed: a.search_seed,
    };
    let Some(report) = tune::tune(&cfg, &teacher, &layout, &opts, &a.run.request())? else {
        println!("{}", a.run.shard_note().expect("sharded"));
        return Ok(());
    };
    let files = tune::write_outputs(&report, &layout)?;
    let path = &files[0];
    println!(
        "{}: {} trials per method × {} seeds × {} episodes; score = mean return over all episodes",
        cfg.name(),
        a.trials,
        a.run.seeds,
        report.episodes
    );
    println!(
        "{:<12} {:>5} {:>10} {:>8} {:>7}  values",
        "METHOD", "TRIAL", "SCORE", "±SE", "FINAL_SR"
    );
    for r in std::iter::once(&report.no_transfer).chain(&report.references) {
        println!(
            "{:<12} {:>5} {:>10.3} {:>8.3} {:>7.2}  (reference)",
            r.method.name(),
            "-",
            r.mean,
            r.standard_error,
            r.final_success
        );
    }
    for (m, i) in &report.best {
        let t = &report.trials[*i];
        let vals: Vec<String> = t
            .values
            .iter()
            .map(|(k, v)| format!("{k}={}", tune::round_sig(*v)))
            .collect();
        println!(
            "{:<12} {:>5} {:>10.3} {:>8.3} {:>7.2}  {}{}",
            m.name(),
            t.trial,
            t.mean,
            t.standard_error,
            t.final_success,
            vals.join(" "),
            if t.is_off() { "  (off)" } else { "" }
        );
    }
    let dq = report.trials.iter().filter(|t| t.disqualified).count();
    if dq > 0 {
        println!("{dq} trial(s) disqualified: a Q-table left the range the rewards allow");
    }
    for f in &files[1..] {
        println!("wrote {}", f.display());
    }
    println!(
        "\nall trials in {}; paste into the environment file:\n\n{}\n{}",
        path.display(),
        tune::toml_snippet(&report),
        tune::selection_snippet(&report)
    );
    Ok(())
}
