//! Synthetic results trees with known properties, for tests and
//! demonstrations of the statistics and figures (never for results).
//!
//! Each method's learning curve is a logistic rise from `initial_return` to
//! `final_return` centred at episode `midpoint · episodes` (shifted per seed
//! by up to ±`seed_jitter` of the episodes), plus uniform noise of amplitude
//! `noise`; steps per episode fall the same way from `initial_steps` to
//! `final_steps`. The tree has exactly the layout `cadent run` writes
//! ([`super::results`]): CSVs, manifests, `teacher.json` and `dfa.dot`.

use super::results::write_atomic;
use super::summary::fnv1a;
use crate::error::Result;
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

/// Writes `spec` under `root/<env>/`.
pub fn write_env(root: &Path, spec: &SyntheticEnv) -> Result<()> {
    let dir = root.join(&spec.env);
    for m in &spec.methods {
        for (k, &seed) in spec.seeds.iter().enumerate() {
            let mut rng =
                ChaCha8Rng::seed_from_u64(spec.seed ^ fnv1a(&format!("{}/{}", m.name, seed)));
            let n = spec.episodes as f64;
            let shift = if spec.seeds.len() > 1 {
                spec.seed_jitter * (2.0 * k as f64 / (spec.seeds.len() - 1) as f64 - 1.0)
            } else {
                0.0
            };
            let mid = (m.midpoint + shift) * n;
            let width = (n / 20.0).max(1.0);
            let mut csv = String::from(
                "episode,return,steps,cumulative_steps,success,final_dfa_state,intrinsic_return,mean_trust\n",
            );
            let mut cum = 0u64;
            for e in 0..spec.episodes {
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
                let intrinsic = if m.name == "no_transfer" { 0.0 } else { p };
                let trust = if m.gated {
                    format!("{}", 0.2 + 0.7 * p)
                } else {
                    String::new()
                };
                csv.push_str(&format!(
                    "{e},{ret},{steps},{cum},{},{state},{intrinsic},{trust}\n",
                    success as u8
                ));
            }
            let mdir = dir.join(&m.name);
            write_atomic(&mdir.join(format!("seed-{seed}.csv")), csv.as_bytes())?;
            let oor = m.q_out_of_range_seeds.contains(&seed);
            // The diagnostics nested as `cadent run` writes them.
            let q_max = if oor { 2000.0 } else { m.final_return.abs() };
            let manifest = serde_json::json!({
                "format": "synthetic",
                "env": spec.env,
                "method": m.name,
                "seed": seed,
                "episodes": spec.episodes,
                "diagnostics": {
                    "q_max_abs": q_max,
                    "q_min": m.initial_return.min(0.0),
                    "q_max": q_max,
                    "q_allowed": [m.initial_return.min(0.0) * 10.0, m.final_return.abs() * 1.1],
                    "q_out_of_range": oor,
                    "teacher_dominated_share": if m.gated { 0.25 } else { 0.0 },
                },
            });
            write_atomic(
                &mdir.join(format!("seed-{seed}.json")),
                serde_json::to_string_pretty(&manifest).unwrap().as_bytes(),
            )?;
        }
    }
    let teacher = serde_json::json!({
        "format": "synthetic",
        "greedy_success": 1.0,
        "target_success": 0.95,
        "solved": true,
        "episodes_trained": 1200,
    });
    write_atomic(
        &dir.join("teacher.json"),
        serde_json::to_string_pretty(&teacher).unwrap().as_bytes(),
    )?;
    let dot = format!(
        "digraph \"{}\" {{\n  rankdir=LR;\n  q0 [label=\"start\"];\n  q1 [label=\"half\"];\n  q2 [label=\"done\", shape=doublecircle];\n  q0 -> q1 [label=\"a\"];\n  q1 -> q2 [label=\"b\"];\n}}\n",
        spec.env
    );
    write_atomic(&dir.join("dfa.dot"), dot.as_bytes())?;
    Ok(())
}
