//! `cadent sweep`: transfer gain against a target parameter (see `cadent::orchestrate::sweep`).

use super::{check_counts, episodes_override, input_error, EnvArgs};
use anyhow::Result;
use cadent::learn::Method;
use cadent::orchestrate::runner::{self, RunRequest, TeacherRequest};
use cadent::store::Layout;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct SweepArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    /// The target key to vary, e.g. target.physics.gravity or target.slip.
    #[arg(long, value_name = "KEY")]
    pub param: String,
    /// Comma-separated values, e.g. 8,10,12,14,16.
    #[arg(long, value_delimiter = ',', required = true, num_args = 1..)]
    pub values: Vec<f64>,
    /// Methods (no_transfer is always added as the reference) [default: cadent, ad, pd].
    #[arg(long = "method", value_delimiter = ',', value_parser = super::method_parser())]
    pub methods: Vec<Method>,
    /// Seeds per (value, method): seeds 0..N.
    #[arg(long, default_value_t = 3)]
    pub seeds: u64,
    /// Student episodes per run [default: the file's learning.episodes].
    #[arg(long)]
    pub episodes: Option<u64>,
    /// Worker threads [default: all cores]. Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Results directory (runs in DIR/<env>/sweep/<key>=<value>/).
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Recompute finished runs.
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: SweepArgs) -> Result<()> {
    check_counts(a.seeds, a.threads, a.episodes)?;
    let mut overrides = a.env.set.clone();
    overrides.extend(episodes_override(a.episodes));
    let cfg = cadent::EnvConfig::load(&a.env.env, &overrides)?;
    let mut methods = if a.methods.is_empty() {
        vec![Method::Cadent, Method::Ad, Method::Pd]
    } else {
        a.methods.clone()
    };
    if !methods.contains(&Method::NoTransfer) {
        methods.push(Method::NoTransfer);
    }
    if a.values.iter().any(|v| !v.is_finite()) {
        return Err(input_error("--values: every value must be a finite number"));
    }
    let layout = Layout::new(&a.out);
    let (teacher, _) = runner::ensure_teacher(&cfg, &layout, TeacherRequest::default(), false)?;
    let req = RunRequest {
        threads: a.threads,
        force: a.force,
        ..Default::default()
    };
    let seeds: Vec<u64> = (0..a.seeds).collect();
    let plan = cadent::orchestrate::sweep::SweepPlan {
        key: a.param.clone(),
        values: a.values.clone(),
        methods,
        seeds,
    };
    let report =
        cadent::orchestrate::sweep::sweep(&cfg, &overrides, &plan, &layout, &teacher, &req)?;
    let files = cadent::orchestrate::sweep::write_outputs(&report, &layout)?;
    print!("{}", cadent::orchestrate::sweep::table(&report));
    for f in files {
        println!("wrote {}", f.display());
    }
    Ok(())
}
