//! `cadent rollout`: one episode as CSV, one row per step.

use super::{input_error, EnvArgs};
use anyhow::{Context, Result};
use cadent::env::Variant;
use cadent::learn::episode::{derive_seed, streams};
use cadent::store::{self, Layout, QTableFile};
use clap::{Args, ValueEnum};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::io::Write;
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum VariantArg {
    Source,
    Target,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Policy {
    /// Uniformly random actions.
    Random,
    /// The saved teacher: greedy on its Q-table in the source variant;
    /// sampled from the distilled π_teacher(a|q) in the target variant.
    Teacher,
}

#[derive(Args, Debug)]
pub struct RolloutArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    #[arg(long, value_enum, default_value = "target")]
    pub variant: VariantArg,
    /// Seed of reset (and of the random policy).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Comma-separated action indices to play, e.g. 0,3,4.
    #[arg(long, value_delimiter = ',', conflicts_with = "policy")]
    pub actions: Option<Vec<usize>>,
    /// Policy to play when no --actions are given.
    #[arg(long, value_enum, default_value = "random")]
    pub policy: Policy,
    /// Largest number of steps [default: the action list's length, else the env's step limit].
    #[arg(long)]
    pub steps: Option<u64>,
    /// Results directory holding the teacher (for --policy teacher).
    #[arg(long, default_value = "results")]
    pub results: PathBuf,
    /// Write the CSV here instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

enum Actor {
    List(Vec<usize>),
    Random(ChaCha8Rng),
    Greedy(cadent::learn::QTable, ChaCha8Rng),
    Distilled(cadent::learn::TeacherKnowledge, ChaCha8Rng),
}

pub fn rollout(a: RolloutArgs) -> Result<()> {
    let cfg = a.env.load(&[])?;
    let variant = match a.variant {
        VariantArg::Source => Variant::Source,
        VariantArg::Target => Variant::Target,
    };
    let mut env = cfg.build(variant)?;
    let spec = env.spec().clone();
    let rng = ChaCha8Rng::seed_from_u64(derive_seed(a.seed, streams::AGENT, 0));
    let mut actor = match (&a.actions, a.policy) {
        (Some(list), _) => {
            if list.is_empty() {
                return Err(input_error("--actions: give at least one action"));
            }
            if let Some(&bad) = list.iter().find(|&&x| x >= spec.n_actions()) {
                return Err(input_error(format!(
                    "--actions: action {bad} does not exist; allowed 0..{} ({})",
                    spec.n_actions() - 1,
                    spec.actions
                        .iter()
                        .enumerate()
                        .map(|(i, n)| format!("{i}={n}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
            Actor::List(list.clone())
        }
        (None, Policy::Random) => Actor::Random(rng),
        (None, Policy::Teacher) => {
            let layout = Layout::new(&a.results);
            let path = layout.teacher(cfg.name());
            let t = store::read_teacher(&path)?.ok_or_else(|| {
                input_error(format!(
                    "no teacher at {}; train one with `cadent teacher {}` (or pass --results DIR)",
                    path.display(),
                    a.env.env
                ))
            })?;
            if t.teacher_hash != cfg.teacher_hash() {
                return Err(input_error(format!(
                    "{} was trained for a different configuration of the source task",
                    path.display()
                )));
            }
            match variant {
                Variant::Source => {
                    let qp = layout.teacher_q(cfg.name());
                    let bytes =
                        std::fs::read(&qp).with_context(|| format!("reading {}", qp.display()))?;
                    let q = QTableFile::decode(&bytes)
                        .map_err(|e| input_error(format!("{}: {e}", qp.display())))?;
                    Actor::Greedy(q, rng)
                }
                Variant::Target => Actor::Distilled(t.knowledge, rng),
            }
        }
    };
    let limit = a.steps.unwrap_or(match &actor {
        Actor::List(l) => l.len() as u64,
        _ => spec.max_steps as u64,
    });
    let mut out = String::new();
    out.push_str("t,action");
    for d in &spec.obs {
        out.push_str(&format!(",{}", d.name));
    }
    out.push_str(",state_index,reward,labels,dfa_state,terminated,truncated\n");
    let mut obs = env.reset(a.seed);
    let mut s = env.state_index(&obs)?;
    let mut q = cfg.dfa.initial();
    for t in 0..limit {
        let action = match &mut actor {
            Actor::List(l) => match l.get(t as usize) {
                Some(&x) => x,
                None => break,
            },
            Actor::Random(r) => r.random_range(0..spec.n_actions()),
            Actor::Greedy(table, r) => table.greedy(s, q, r),
            Actor::Distilled(k, r) => match k.policy(q) {
                Some(p) => sample(p, r),
                None => r.random_range(0..spec.n_actions()),
            },
        };
        let step = env.step(action)?;
        obs = step.obs;
        s = env.state_index(&obs)?;
        q = cfg.dfa.advance(q, &step.labels);
        out.push_str(&format!("{t},{action}"));
        for v in obs.as_slice() {
            out.push_str(&format!(",{v}"));
        }
        out.push_str(&format!(
            ",{s},{},{},{},{},{}\n",
            step.reward,
            spec.label_names(&step.labels).join("|"),
            cfg.dfa.state_name(q),
            step.terminated as u8,
            step.truncated as u8
        ));
        if step.terminated || step.truncated {
            break;
        }
    }
    match &a.out {
        Some(p) => store::atomic_write(p, out.as_bytes())?,
        None => std::io::stdout().write_all(out.as_bytes())?,
    }
    Ok(())
}

fn sample(p: &[f64], r: &mut ChaCha8Rng) -> usize {
    let u: f64 = r.random();
    let mut acc = 0.0;
    for (i, &x) in p.iter().enumerate() {
        acc += x;
        if u < acc {
            return i;
        }
    }
    p.len() - 1
}
