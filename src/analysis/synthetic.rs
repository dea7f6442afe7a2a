//! Synthetic results trees with known properties, for tests and
//! demonstrations of the statistics and figures (never for results).
//!
//! Each method's learning curve is a logistic rise from `initial_return` to
//! `final_return` centred at episode `midpoint · episodes` (shifted per seed
//! by up to ±`seed_jitter` of the episodes), plus uniform noise of amplitude
//! `noise`; steps per episode fall the same way from `initial_steps` to
//! `final_steps`. The tree has exactly the layout `cadent run` writes
//! ([`super::results`]): CSVs, manifests, `teacher.json` and `dfa.dot`.

use super::stats::fnv1a;
use crate::config::{hash_json, EnvConfig, EnvFile};
use crate::error::{Error, Result};
use crate::learn::student::{csv_text, EpisodeRow, RunDiagnostics};
use crate::method::Method;
use crate::store::{atomic_write, sha256_hex, RunManifest};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

/// One synthetic method.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticMethod {
    pub name: String,
    pub initial_return: f64,
    pub final_return: f64,
    /// Episode of the half-way point, as a fraction of the episodes.
    pub midpoint: f64,
    /// Steps of an episode before and after learning.
    pub initial_steps: f64,
    pub final_steps: f64,
    /// Amplitude of the uniform noise added to each return.
    pub noise: f64,
    /// Logs `mean_trust` (rising from 0.2 to 0.9 as it learns).
    pub gated: bool,
    /// Seeds whose manifest says `q_out_of_range: true`.
    pub q_out_of_range_seeds: Vec<u64>,
}

impl SyntheticMethod {
    /// A method that learns half-way at `midpoint`, rising from −20 to 100
    /// and from 200 to 50 steps, with noise 1.
    pub fn new(name: &str, midpoint: f64) -> SyntheticMethod {
        SyntheticMethod {
            name: name.to_string(),
            initial_return: -20.0,
            final_return: 100.0,
            midpoint,
            initial_steps: 200.0,
            final_steps: 50.0,
            noise: 1.0,
            gated: crate::method::info(name).is_some_and(|m| m.is_gated()),
            q_out_of_range_seeds: Vec::new(),
        }
    }
}

/// A synthetic environment.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticEnv {
    pub env: String,
    pub episodes: usize,
    pub seeds: Vec<u64>,
    /// Per-seed shift of the midpoint, as a fraction of the episodes.
    pub seed_jitter: f64,
    pub methods: Vec<SyntheticMethod>,
    /// Seed of the noise.
    pub seed: u64,
}

const DFA_STATES: [&str; 3] = ["start", "half", "done"];

/// The built-in environment whose file stands in for the `config` of the
/// synthetic manifests (renamed to the synthetic environment).
const CONFIG_OF: &str = "dungeon_quest";

/// Writes `spec` under `root/<env>/`. Every method name must be a method of
/// the table (the manifests are [`RunManifest`]s, which name a [`Method`]).
pub fn write_env(root: &Path, spec: &SyntheticEnv) -> Result<()> {
    let dir = root.join(&spec.env);
    let mut config = EnvConfig::load(CONFIG_OF, &[])?.file;
    config.env.name = spec.env.clone();
    config.learning.episodes = spec.episodes as u64;
    for m in &spec.methods {
        let method = Method::from_name(&m.name).ok_or_else(|| {
            Error::Input(format!(
                "synthetic method `{}` is not in the method table",
                m.name
            ))
        })?;
        for (k, &seed) in spec.seeds.iter().enumerate() {
            let rows = episodes(spec, m, k, seed);
            let csv = csv_text(&rows);
            let mdir = dir.join(&m.name);
            atomic_write(&mdir.join(format!("seed-{seed}.csv")), csv.as_bytes())?;
            let manifest = manifest(spec, m, method, seed, &rows, &csv, &config);
            let json = serde_json::to_string_pretty(&manifest).expect("serializable");
            atomic_write(&mdir.join(format!("seed-{seed}.json")), json.as_bytes())?;
        }
    }
    let teacher = serde_json::json!({
        "format": "synthetic",
        "greedy_success": 1.0,
        "target_success": 0.95,
        "solved": true,
        "episodes_trained": 1200,
    });
    atomic_write(
        &dir.join("teacher.json"),
        serde_json::to_string_pretty(&teacher).unwrap().as_bytes(),
    )?;
    let dot = format!(
        "digraph \"{}\" {{\n  rankdir=LR;\n  q0 [label=\"start\"];\n  q1 [label=\"half\"];\n  q2 [label=\"done\", shape=doublecircle];\n  q0 -> q1 [label=\"a\"];\n  q1 -> q2 [label=\"b\"];\n}}\n",
        spec.env
    );
    atomic_write(&dir.join("dfa.dot"), dot.as_bytes())?;
    Ok(())
}

/// The episodes of method `m` with seed `seed`, the `k`-th seed of `spec`.
fn episodes(spec: &SyntheticEnv, m: &SyntheticMethod, k: usize, seed: u64) -> Vec<EpisodeRow> {
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed ^ fnv1a(&format!("{}/{}", m.name, seed)));
    let n = spec.episodes as f64;
    let shift = if spec.seeds.len() > 1 {
        spec.seed_jitter * (2.0 * k as f64 / (spec.seeds.len() - 1) as f64 - 1.0)
    } else {
        0.0
    };
    let mid = (m.midpoint + shift) * n;
    let width = (n / 20.0).max(1.0);
    let mut cum = 0u64;
    (0..spec.episodes)
        .map(|e| {
            let p = 1.0 / (1.0 + (-(e as f64 - mid) / width).exp());
            let ret = m.initial_return
                + (m.final_return - m.initial_return) * p
                + m.noise * rng.random_range(-1.0..=1.0);
            let steps = (m.initial_steps + (m.final_steps - m.initial_steps) * p)
                .round()
                .max(1.0) as u64;
            cum += steps;
            let success = rng.random::<f64>() < p;
            let state = if success {
                DFA_STATES[2]
            } else {
                DFA_STATES[(p * 2.0) as usize % 2]
            };
            EpisodeRow {
                episode: e as u64,
                ret,
                steps,
                cumulative_steps: cum,
                success: success as u8,
                final_dfa_state: state.to_string(),
                intrinsic_return: if m.name == "no_transfer" { 0.0 } else { p },
                mean_trust: m.gated.then_some(0.2 + 0.7 * p),
            }
        })
        .collect()
}

/// The manifest of one synthetic run, with its diagnostics as the statistics
/// read them (the Q-range flag from `q_out_of_range_seeds`).
fn manifest(
    spec: &SyntheticEnv,
    m: &SyntheticMethod,
    method: Method,
    seed: u64,
    rows: &[EpisodeRow],
    csv: &str,
    config: &EnvFile,
) -> RunManifest {
    let oor = m.q_out_of_range_seeds.contains(&seed);
    let q_max = if oor { 2000.0 } else { m.final_return.abs() };
    let tail = &rows[rows.len() - (rows.len() / 10).max(1)..];
    let tail_mean = |f: fn(&EpisodeRow) -> f64| tail.iter().map(f).sum::<f64>() / tail.len() as f64;
    let first_success = rows.iter().find(|r| r.success == 1);
    let trust: Vec<f64> = rows.iter().filter_map(|r| r.mean_trust).collect();
    let updates = rows.last().map_or(0, |r| r.cumulative_steps);
    let config_hash = hash_json(config);
    RunManifest {
        format: "cadent-run/1".into(),
        crate_version: env!("CARGO_PKG_VERSION").into(),
        env: spec.env.clone(),
        method: method.name().to_string(),
        seed,
        episodes: rows.len() as u64,
        run_hash: hash_json(&(&config_hash, method, seed)),
        config_hash,
        teacher: None,
        csv_sha256: sha256_hex(csv.as_bytes()),
        eval_csv_sha256: None,
        wall_time_s: 0.0,
        diagnostics: RunDiagnostics {
            updates,
            q_max_abs: q_max,
            q_min: m.initial_return.min(0.0),
            q_max,
            q_allowed: (m.initial_return.min(0.0) * 10.0, m.final_return.abs() * 1.1),
            q_out_of_range: oor,
            teacher_dominated_share: if m.gated { 0.25 } else { 0.0 },
            mean_trust: (!trust.is_empty()).then(|| super::stats::mean(&trust)),
            first_success_episode: first_success.map(|r| r.episode),
            first_success_steps: first_success.map(|r| r.cumulative_steps),
            final_success_rate: tail_mean(|r| r.success as f64),
            final_mean_return: tail_mean(|r| r.ret),
            gate: m.gated.then(|| synthetic_gate(seed)),
            counterfactual_updates: 0,
        },
        config: config.clone(),
        external: None,
    }
}

/// Gate telemetry of a synthetic gated run: trust falling with `|δ|` as
/// `ω = 1/(1 + |δ|)`, over `|δ|` from 10⁻² to 10², the largest ones carrying
/// the reward.
fn synthetic_gate(seed: u64) -> crate::learn::telemetry::GateTelemetry {
    let mut g = crate::learn::telemetry::GateSums::new(1.0, true);
    for k in 0..=40 {
        let td = 10f64.powf(-2.0 + k as f64 / 10.0) * (1.0 + 0.01 * seed as f64);
        let r = if td > 50.0 { 99.9 } else { -0.1 };
        g.add(r, td, 1.0 / (1.0 + td));
    }
    g.finish()
}
