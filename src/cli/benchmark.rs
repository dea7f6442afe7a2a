//! `cadent benchmark`: every method on held-out instances (see
//! `crate::orchestrate::benchmark`).

use super::input_error;
use super::options::{dedup, method_parser, positive, RunOpts, TeacherOpts};
use crate::config::{EnvConfig, IdRange};
use crate::env::generate::splits::Split;
use crate::env::Variant;
use crate::learn::teacher_instances::SourceWorlds;
use crate::method::Method;
use crate::orchestrate::study::{self, StudyCell, StudyKind, StudyPlan};
use crate::orchestrate::{benchmark, randomized};
use crate::store::{atomic_write, Layout};
use anyhow::Result;
use clap::Args;
use std::sync::Arc;

/// The environments `--all` benchmarks: every built-in with a generator.
pub const ALL: [&str; 4] = [
    "blind_craftsman",
    "dungeon_quest",
    "mountain_car_collection",
    "warehouse_robotics",
];

/// The held-out splits (`train` teaches, `validation` tunes).
const HELD_OUT: [Split; 4] = [
    Split::Test,
    Split::TestInterpolation,
    Split::TestExtrapolation,
    Split::TestExtrapolationAll,
];

fn held_out_split(s: &str) -> std::result::Result<Split, String> {
    let names: Vec<&str> = HELD_OUT.iter().map(|s| s.name()).collect();
    match Split::from_name(s) {
        Some(x) if HELD_OUT.contains(&x) => Ok(x),
        Some(x) => Err(format!(
            "`{x}` is not held out ({}): give one of {}",
            if x == Split::Train {
                "teachers train on it"
            } else {
                "tune searches on it"
            },
            names.join(", ")
        )),
        None => Err(format!("unknown split: give one of {}", names.join(", "))),
    }
}

#[derive(Args, Debug)]
#[command(mut_arg("seeds", |a| a
    .default_value("2")
    .help("Seeds per (instance, method): seeds 0..N")))]
#[command(mut_arg("out", |a| a.help("Results directory: each instance's runs in DIR/<env>/sweep/benchmark-<split>/instance-<id>/, the report in DIR/<env>/benchmark-<split>.json|md and its figures")))]
pub struct BenchmarkArgs {
    /// Built-in environment name or path to an environment file.
    #[arg(
        value_name = "ENV",
        required_unless_present = "all",
        conflicts_with = "all"
    )]
    pub env: Option<String>,
    /// Every environment with generated instances (blind_craftsman,
    /// dungeon_quest, mountain_car_collection, warehouse_robotics), one
    /// after the other, and the table of all four in DIR/benchmark-<split>.md.
    #[arg(long)]
    pub all: bool,
    /// Override a key of the environment file(s): dotted path = TOML value. Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Held-out split: test, or a context split of the physics worlds
    /// (test_interpolation, test_extrapolation, test_extrapolation_all).
    #[arg(long, default_value = "test", value_parser = held_out_split)]
    pub split: Split,
    /// Instances: the first N ids of the split, each taught by the teacher
    /// of the source instance the file's `[instances] pairing` gives it.
    #[arg(long, default_value_t = 5, value_parser = positive::<usize>)]
    pub instances: usize,
    /// Methods, comma-separated or repeated (no_transfer is always added as
    /// the reference) [default: the default experiment's methods].
    #[arg(long = "method", value_name = "METHOD[,METHOD…]", value_delimiter = ',', value_parser = method_parser())]
    pub methods: Vec<Method>,
    /// Also run every method that reads a teacher on the same instances and
    /// seeds taught by one teacher trained on the source instances A..B
    /// (ids A to B − 1, inside the training split; a new one per episode:
    /// `teacher.instances`), and compare both teachers in the report.
    #[arg(long, value_name = "A..B", value_parser = IdRange::parse)]
    pub randomized_teacher: Option<IdRange>,
    #[command(flatten)]
    pub run: RunOpts,
    #[command(flatten)]
    pub teacher: TeacherOpts,
}

/// A planned study and its cells' configurations.
type Planned = (StudyPlan, Vec<Arc<EnvConfig>>);

/// The instance study of `env`: one cell per instance of the split; with
/// `--randomized-teacher`, its randomized-teacher arm too.
fn plan(
    a: &BenchmarkArgs,
    env: &str,
    methods: &[Method],
) -> Result<(Planned, EnvConfig, Option<Planned>)> {
    let mut overrides = a.set.clone();
    overrides.extend(a.run.episodes_override());
    let cfg = EnvConfig::load(env, &overrides)?;
    if cfg.file.uses_instances() {
        return Err(input_error(format!(
            "{env}: `source.instance` / `target.instance` are set, but benchmark chooses the instances (the first --instances ids of the split): leave them out"
        )));
    }
    let ids = cfg.instances(a.split)?;
    if ids.len() < a.instances {
        return Err(input_error(format!(
            "--instances {}: the `{}` split of {env} holds {} instance(s)",
            a.instances,
            a.split,
            ids.len()
        )));
    }
    let mut cells = Vec::new();
    for &id in ids.iter().take(a.instances) {
        let pair = cfg.pair(id)?;
        cells.push(StudyCell {
            label: format!("instance-{id}"),
            overrides: EnvConfig::instance_overrides(pair.instance(Variant::Source), Some(id)),
            values: vec![id as f64],
        });
    }
    let keys = ["target.instance".to_string()];
    let (mut plan, cfgs) = study::plan_study(
        &cfg,
        &overrides,
        StudyKind::Instances,
        &keys,
        cells.clone(),
        None,
        None,
        methods,
        &a.run.seed_list(),
    )?;
    plan.name = format!("benchmark-{}", a.split);
    let arm = match a.randomized_teacher {
        Some(r) => {
            let arm = randomized_arm(a, r, &cfg, &overrides, &keys, cells, methods)?;
            plan.randomized = Some(arm.0.name.clone());
            Some(arm)
        }
        None => None,
    };
    Ok(((plan, cfgs), cfg, arm))
}

/// The randomized-teacher arm (`--randomized-teacher r`): the benchmark's
/// cells with `teacher.instances = r`, for the methods that read a teacher;
/// the teacher's worlds are checked here, before anything runs.
fn randomized_arm(
    a: &BenchmarkArgs,
    r: IdRange,
    cfg: &EnvConfig,
    overrides: &[String],
    keys: &[String],
    cells: Vec<StudyCell>,
    methods: &[Method],
) -> Result<Planned> {
    let env = cfg.name();
    if let Some(t) = cfg.teacher_instances() {
        return Err(input_error(format!(
            "--randomized-teacher {r} with teacher.instances = \"{t}\" in {env}'s file (or --set): the usual arm would not be taught by single-source teachers; leave one out"
        )));
    }
    let arm: Vec<Method> = methods
        .iter()
        .copied()
        .filter(|m| m.needs_teacher())
        .collect();
    if arm.is_empty() {
        return Err(input_error(format!(
            "--randomized-teacher {r}: none of the methods ({}) reads a teacher; add one, e.g. --method cadent",
            methods.iter().map(|m| m.name()).collect::<Vec<_>>().join(", ")
        )));
    }
    let key = format!("teacher.instances={r}");
    let cells = cells
        .into_iter()
        .map(|mut c| {
            c.overrides.push(key.clone());
            c
        })
        .collect();
    let (mut plan, cfgs) = study::plan_study(
        cfg,
        overrides,
        StudyKind::Instances,
        keys,
        cells,
        None,
        None,
        &arm,
        &a.run.seed_list(),
    )?;
    plan.name = randomized::study_name(&format!("benchmark-{}", a.split));
    // One state space over the range (refused here, not after the usual arm ran).
    SourceWorlds::new(&cfgs[0], cfg.file.teacher.seed)?;
    Ok((plan, cfgs))
}

pub fn run(a: BenchmarkArgs) -> Result<()> {
    a.run.check_out()?;
    if a.all && a.run.shard.is_some() {
        return Err(input_error(
            "--shard with --all: shard one environment at a time (`cadent benchmark ENV --shard I/N`)",
        ));
    }
    let methods = if a.methods.is_empty() {
        Method::experiment_set()
    } else {
        dedup(a.methods.clone())
    };
    let envs: Vec<String> = match &a.env {
        Some(e) => vec![e.clone()],
        None => ALL.iter().map(|s| s.to_string()).collect(),
    };
    // Every environment is planned (and refused) before anything runs.
    let plans = envs
        .iter()
        .map(|e| plan(&a, e, &methods))
        .collect::<Result<Vec<_>>>()?;
    let layout = Layout::new(&a.run.out);
    let mut tables = String::new();
    for (usual, cfg, arm) in &plans {
        let run = |(plan, cfgs): &Planned| {
            study::run_study(
                cfg,
                plan,
                cfgs,
                &layout,
                a.teacher.request(),
                &a.run.request(),
            )
        };
        let report = run(usual)?;
        let randomized = arm.as_ref().map(run).transpose()?;
        let Some(report) = report else {
            println!("{}", a.run.shard_note().expect("sharded"));
            return Ok(());
        };
        let mut files = Vec::new();
        if let Some(Some(r)) = &randomized {
            files.extend(crate::orchestrate::study_figures::write_outputs(
                r, &layout,
            )?);
        }
        files.extend(crate::orchestrate::study_figures::write_outputs(
            &report, &layout,
        )?);
        let b = benchmark::report(&report, &layout)?;
        let md = benchmark::markdown(&b);
        print!("{md}");
        for f in files {
            println!("wrote {}", f.display());
        }
        println!();
        tables.push_str(&md);
        tables.push('\n');
    }
    if a.all {
        let path = a.run.out.join(format!("benchmark-{}.md", a.split));
        atomic_write(&path, tables.as_bytes())?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
