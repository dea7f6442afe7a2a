//! `cadent sweep`: transfer gain against a target parameter (see `crate::orchestrate::sweep`).

use super::input_error;
use super::options::{dedup, method_parser, EnvArgs, RunOpts};
use crate::method::Method;
use crate::orchestrate::runner::{self, TeacherRequest};
use crate::store::Layout;
use anyhow::Result;
use clap::Args;

#[derive(Args, Debug)]
#[command(mut_arg("seeds", |a| a.default_value("3")))]
pub struct SweepArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    /// The target key to vary, e.g. target.physics.gravity or target.slip.
    #[arg(long, value_name = "KEY")]
    pub param: String,
    /// Comma-separated values, e.g. 8,10,12,14,16.
    #[arg(long, value_delimiter = ',', required = true, num_args = 1..)]
    pub values: Vec<f64>,
    /// Methods, comma-separated or repeated (no_transfer is always added as
    /// the reference) [default: cadent, ad, pd].
    #[arg(long = "method", value_name = "METHOD[,METHOD…]", value_delimiter = ',', value_parser = method_parser())]
    pub methods: Vec<Method>,
    /// Seeds per (value, method) and the rest of the run options; runs land in
    /// DIR/<env>/sweep/<key>=<value>/.
    #[command(flatten)]
    pub run: RunOpts,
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
    if !methods.contains(&Method::NoTransfer) {
        methods.push(Method::NoTransfer);
    }
    if a.values.iter().any(|v| !v.is_finite()) {
        return Err(input_error("--values: every value must be a finite number"));
    }
    let layout = Layout::new(&a.run.out);
    let teacher = runner::ensure_teacher(&cfg, &layout, TeacherRequest::default(), false)?;
    let req = a.run.request();
    let plan = crate::orchestrate::sweep::SweepPlan {
        key: a.param.clone(),
        values: a.values.clone(),
        methods,
        seeds: a.run.seed_list(),
    };
    let Some(report) =
        crate::orchestrate::sweep::sweep(&cfg, &overrides, &plan, &layout, &teacher, &req)?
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
