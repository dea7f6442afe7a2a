//! `cadent rollout`: one episode as CSV, one row per step.

use super::input_error;
use super::options::EnvArgs;
use crate::config::EnvConfig;
use crate::env::Variant;
use crate::learn::episode::{derive_seed, product_reset, product_step, streams};
use crate::store::{self, Layout, QTableFile};
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::io::Write;
use std::path::{Path, PathBuf};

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
    /// Play generated instance N of the variant instead of the hand-made
    /// world; the same as `--set <variant>.instance=N`.
    #[arg(long, value_name = "N")]
    pub instance: Option<u64>,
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
    Greedy(crate::learn::QTable, ChaCha8Rng),
    Distilled(crate::learn::TeacherKnowledge, ChaCha8Rng),
}

/// One step of a played episode.
pub struct Row {
    pub t: u64,
    pub action: usize,
    pub obs: crate::Obs,
    pub s: usize,
    pub reward: f64,
    pub labels: crate::Labels,
    pub q: usize,
    pub terminated: bool,
    pub truncated: bool,
}

/// The actor for `--actions` / `--policy`, validated against the environment.
fn actor(
    cfg: &EnvConfig,
    variant: Variant,
    spec: &crate::env::EnvSpec,
    seed: u64,
    actions: Option<&Vec<usize>>,
    policy: Policy,
    results: &Path,
) -> Result<Actor> {
    let rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, streams::AGENT, 0));
    Ok(match (actions, policy) {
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
            let layout = Layout::new(results);
            let path = layout.teacher(cfg.name());
            let t = store::read_teacher(&path)?.ok_or_else(|| {
                input_error(format!(
                    "no teacher at {}; train one with `cadent teacher {}` (or pass --results DIR)",
                    path.display(),
                    match &cfg.origin {
                        crate::config::Origin::Builtin(n) => n.to_string(),
                        crate::config::Origin::Path(p) => p.display().to_string(),
                    }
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
                    if crate::store::sha256_hex(&bytes) != t.q_sha256 {
                        return Err(input_error(format!(
                            "{} does not belong to {} (an interrupted save?); train the teacher again with `cadent teacher`",
                            qp.display(),
                            path.display()
                        )));
                    }
                    let q = QTableFile::decode(&bytes)
                        .map_err(|e| input_error(format!("{}: {e}", qp.display())))?;
                    // A randomized teacher's table is over its instances' states.
                    let q = crate::learn::teacher_instances::on_source(cfg, t.instances, &q)?;
                    Actor::Greedy(q, rng)
                }
                Variant::Target => Actor::Distilled(t.knowledge, rng),
            }
        }
    })
}

/// Plays one episode (at most `limit` steps, or the action list's length).
fn play(
    cfg: &EnvConfig,
    env: &mut dyn crate::Env,
    seed: u64,
    mut actor: Actor,
    limit: Option<u64>,
) -> Result<(crate::Obs, Vec<Row>)> {
    let spec = env.spec().clone();
    let limit = limit.unwrap_or(match &actor {
        Actor::List(l) => l.len() as u64,
        _ => spec.max_steps as u64,
    });
    let (start, mut s, mut q) = product_reset(env, &cfg.dfa, seed)?;
    let mut rows = Vec::new();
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
        let (step, tr) = product_step(env, &cfg.dfa, s, q, action)?;
        (s, q) = (tr.s_next, tr.q_next);
        rows.push(Row {
            t,
            action,
            obs: step.obs,
            s,
            reward: step.reward,
            labels: step.labels,
            q,
            terminated: step.terminated,
            truncated: step.truncated,
        });
        if step.terminated || step.truncated {
            break;
        }
    }
    Ok((start, rows))
}

/// The `--set` that `--instance N` stands for.
fn instance_override(v: Variant, instance: Option<u64>) -> Vec<String> {
    match v {
        Variant::Source => EnvConfig::instance_overrides(instance, None),
        Variant::Target => EnvConfig::instance_overrides(None, instance),
    }
}

fn variant_of(v: VariantArg) -> Variant {
    match v {
        VariantArg::Source => Variant::Source,
        VariantArg::Target => Variant::Target,
    }
}

pub fn rollout(a: RolloutArgs) -> Result<()> {
    if let Some(p) = &a.out {
        super::options::check_out_file("--out", p)?;
    }
    let variant = variant_of(a.variant);
    let cfg = a.env.load(&instance_override(variant, a.instance))?;
    let mut env = cfg.build(variant)?;
    let spec = env.spec().clone();
    let act = actor(
        &cfg,
        variant,
        &spec,
        a.seed,
        a.actions.as_ref(),
        a.policy,
        &a.results,
    )?;
    let (_, rows) = play(&cfg, &mut *env, a.seed, act, a.steps)?;
    let mut out = String::new();
    out.push_str("t,action");
    for d in &spec.obs {
        out.push_str(&format!(",{}", d.name));
    }
    out.push_str(",state_index,reward,labels,dfa_state,terminated,truncated\n");
    for r in &rows {
        out.push_str(&format!("{},{}", r.t, r.action));
        for v in r.obs.as_slice() {
            out.push_str(&format!(",{v}"));
        }
        out.push_str(&format!(
            ",{},{},{},{},{},{}\n",
            r.s,
            r.reward,
            spec.label_names(&r.labels).join("|"),
            cfg.dfa.state_name(r.q),
            r.terminated as u8,
            r.truncated as u8
        ));
    }
    match &a.out {
        Some(p) => store::atomic_write(p, out.as_bytes())?,
        None => std::io::stdout().write_all(out.as_bytes())?,
    }
    Ok(())
}

#[derive(Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    #[arg(long, value_enum, default_value = "target")]
    pub variant: VariantArg,
    /// Draw generated instance N of the variant (`[generator]`, the same
    /// world on every machine) instead of the hand-made one; the same as
    /// `--set <variant>.instance=N`.
    #[arg(long, value_name = "N")]
    pub instance: Option<u64>,
    /// Draw one rollout's path with this policy.
    #[arg(long, value_enum)]
    pub rollout_policy: Option<Policy>,
    /// Seed of the rollout.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Results directory holding the teacher (for --rollout-policy teacher).
    #[arg(long, default_value = "results")]
    pub results: PathBuf,
    /// Output image (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

pub fn render(a: RenderArgs) -> Result<()> {
    super::options::check_out_file("--out", &a.out)?;
    crate::plot::render::ImageFormat::from_path(&a.out)?;
    let variant = variant_of(a.variant);
    let cfg = a.env.load(&instance_override(variant, a.instance))?;
    let mut env = cfg.build(variant)?;
    let spec = env.spec().clone();
    let scene = env.scene();
    let mut path = Vec::new();
    let mut title = match cfg.instance(variant) {
        Some(n) => format!("{} ({} instance {n}, {})", cfg.name(), variant, spec.size),
        None => format!("{} ({}, {})", cfg.name(), variant, spec.size),
    };
    if let Some(p) = a.rollout_policy {
        let act = actor(&cfg, variant, &spec, a.seed, None, p, &a.results)?;
        let (start, rows) = play(&cfg, &mut *env, a.seed, act, None)?;
        let (ix, iy) = scene.position_dims;
        path.push((start[ix], start[iy]));
        path.extend(rows.iter().map(|r| (r.obs[ix], r.obs[iy])));
        let last = rows.last().map(|r| cfg.dfa.state_name(r.q)).unwrap_or("-");
        title.push_str(
            &format!(
                " — {:?} rollout, seed {}: {} steps, final DFA state {last}",
                p,
                a.seed,
                rows.len()
            )
            .to_lowercase(),
        );
    }
    crate::plot::render::render_scene(&scene, &path, &title, &a.out)?;
    println!("wrote {}", a.out.display());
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
