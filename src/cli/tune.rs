//! `cadent tune`: equal-budget hyperparameter search (see `crate::orchestrate::tune`).

use super::input_error;
use super::options::{method_parser, positive, EnvArgs, RunOpts};
use crate::method::Method;
use crate::orchestrate::tune::{self, TuneOptions};
use crate::orchestrate::tune_snippets;
use crate::store::Layout;
use anyhow::Result;
use clap::Args;

#[derive(Args, Debug)]
#[command(mut_arg("seeds", |a| a
    .default_value("1")
    .help("Tuning seeds per instance: seeds 10000..10000+N, disjoint from the evaluation seeds 0..N of run and experiment (each trial runs every instance × every seed)")))]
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
    /// Validation instances per trial: the first N ids of the file's `validation` split (each taught by the teacher of the source instance its `[instances] pairing` gives it). The hand-made target and the test instances are never read.
    #[arg(long, default_value_t = 3, value_parser = positive::<usize>, conflicts_with = "hand_made_target")]
    pub instances: usize,
    /// Search on the hand-made target instead of validation instances (the protocol of the searches before instances; the only one for an environment without a generator, such as `mountain_car`). Its results are then tuned on the task they evaluate on: use with `--seeds 3` to repeat a search of assets/tuning/.
    #[arg(long)]
    pub hand_made_target: bool,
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
    if cfg.file.uses_instances() {
        return Err(input_error(format!(
            "{}: `source.instance` / `target.instance` are set, but tune chooses its own instances (the first --instances ids of the `validation` split): leave them out",
            cfg.name()
        )));
    }
    let layout = Layout::new(&a.run.out);
    let instances = if a.hand_made_target {
        Vec::new()
    } else {
        tune::validation_instances(&cfg, a.instances)?
    };
    let opts = TuneOptions {
        methods,
        trials: a.trials,
        seeds: a.run.seeds,
        search_seed: a.search_seed,
        instances,
    };
    let Some(report) = tune::tune(&cfg, &layout, &opts, &a.run.request())? else {
        println!("{}", a.run.shard_note().expect("sharded"));
        return Ok(());
    };
    let files = tune::write_outputs(&report, &layout)?;
    let path = &files[0];
    println!(
        "{}: {} trials per method × {} × {} episodes on {}; score = mean return over all episodes",
        cfg.name(),
        a.trials,
        report.runs_label(),
        report.episodes,
        report.where_label()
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
            .map(|(k, v)| format!("{k}={}", tune_snippets::round_sig(*v)))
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
        tune_snippets::toml_snippet(&report),
        tune_snippets::selection_snippet(&report)
    );
    Ok(())
}
