//! The learning loops of `benches/loops.rs`, twice: through the library
//! ([`LibLoop`]: `learn_episode` with the per-update closure of
//! `run_student`) and hand-inlined on flat arrays ([`McLimit`],
//! [`DqLimit`]: the same dynamics, discretization, DFA step, ε-greedy draws
//! from the same generator and the same Q update, in the same floating-point
//! order, without the library's abstractions or checks). The two give the same
//! Q-table bit for bit (`tests/loop_limits.rs`), so their time ratio is the
//! cost of the abstractions alone.
//!
//! Shared by the bench and the test through `#[path]`; not every item is used
//! by both.
#![allow(dead_code)]

use cadent::env::dungeon_quest::{self, CHEST, DRAGON, KEY, SHIELD};
use cadent::env::mountain_car::{
    GOAL_POSITION, GOAL_VELOCITY, MAX_POSITION, MAX_SPEED, MIN_POSITION, START_HIGH, START_LOW,
};
use cadent::env::{Env, Variant};
use cadent::learn::episode::{learn_episode, EpisodeStats};
use cadent::learn::telemetry::{td_bin, GateSums, TD_BINS};
use cadent::learn::{Hyper, Learner, Method, TeacherKnowledge};
use cadent::EnvConfig;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// Exploration rate of every loop bench.
pub const EPSILON: f64 = 0.1;

/// Seed of the agent's generator in every loop.
pub const AGENT_SEED: u64 = 11;

/// The library's loop as `run_student` runs it: the target variant built by
/// the configuration, `learn_episode` with the per-update closure (trace off,
/// gate telemetry for gated methods).
pub struct LibLoop {
    pub cfg: EnvConfig,
    pub env: Box<dyn Env>,
    pub learner: Learner,
    pub rng: ChaCha8Rng,
    pub gate: Option<GateSums>,
}

impl LibLoop {
    pub fn new(cfg: EnvConfig, method: Method) -> Self {
        let env = cfg.build(Variant::Target).unwrap();
        let spec = env.spec().clone();
        let n_q = cfg.dfa.n_states();
        let teacher = method
            .needs_teacher()
            .then(|| Arc::new(TeacherKnowledge::synthetic(n_q, spec.n_actions())));
        let hp = Hyper::new(&cfg.file.learning, &cfg.file.transfer.for_method(method));
        let learner = Learner::new(method, hp, spec.n_states, n_q, spec.n_actions(), teacher);
        let gate = method
            .is_gated()
            .then(|| GateSums::new(cfg.file.rewards.subgoal.abs(), method.info().td_gated));
        LibLoop {
            cfg,
            env,
            learner,
            rng: ChaCha8Rng::seed_from_u64(AGENT_SEED),
            gate,
        }
    }

    /// One learning episode; returns its steps.
    #[inline(never)]
    pub fn episode(&mut self, env_seed: u64) -> EpisodeStats {
        let gate = &mut self.gate;
        learn_episode(
            &mut *self.env,
            &self.cfg.dfa,
            &mut self.learner,
            EPSILON,
            env_seed,
            &mut self.rng,
            |_, tr, u| {
                if let Some(g) = gate {
                    g.add(tr.r, u.td_error, u.trust);
                }
            },
        )
        .unwrap()
    }
}

/// `δ*(q, l)` of the configuration's DFA as a flat table `[q·|Σ| + l]`.
fn dfa_table(cfg: &EnvConfig) -> (Vec<u8>, usize) {
    let d = &cfg.dfa;
    let n_l = d.labels().len();
    let mut t = vec![0u8; d.n_states() * n_l];
    for q in 0..d.n_states() {
        for l in 0..n_l {
            t[q * n_l + l] = d.next(q, l) as u8;
        }
    }
    (t, n_l)
}

/// ε-greedy over one row, with exactly the library's draws.
#[inline(always)]
fn epsilon_greedy(row: &[f64], epsilon: f64, rng: &mut ChaCha8Rng) -> usize {
    if epsilon > 0.0 && rng.random::<f64>() < epsilon {
        return rng.random_range(0..row.len());
    }
    let mut best = f64::NEG_INFINITY;
    let mut count = 0usize;
    let mut first = 0usize;
    for (i, &v) in row.iter().enumerate() {
        if v > best {
            best = v;
            count = 1;
            first = i;
        } else if v == best {
            count += 1;
        }
    }
    if count <= 1 {
        return first;
    }
    let mut k = rng.random_range(0..count);
    for (i, &v) in row.iter().enumerate() {
        if v == best {
            if k == 0 {
                return i;
            }
            k -= 1;
        }
    }
    first
}

#[inline(always)]
fn row_max(row: &[f64]) -> f64 {
    row.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// Equal-width bin with the discretizer's clamping (`floor` without the
/// libm call, as the discretizer computes it).
#[inline(always)]
fn bin(v: f64, low: f64, scale: f64, bins: usize) -> usize {
    let x = (v - low) * scale;
    if x < 1.0 {
        0
    } else if x >= (bins - 1) as f64 {
        bins - 1
    } else {
        x as usize
    }
}

/// Classic mountain car, `no_transfer`, hand-inlined: Gymnasium's
/// transition, the 20×20 discretizer of the built-in file, the DFA
/// `start -goal-> done`, ε-greedy and Q-learning on one flat array.
pub struct McLimit {
    force: f64,
    gravity: f64,
    max_steps: usize,
    r_step: f64,
    r_completion: f64,
    bins: usize,
    p_scale: f64,
    v_scale: f64,
    delta: Vec<u8>,
    n_labels: usize,
    q0: usize,
    n_q: usize,
    alpha: f64,
    gamma: f64,
    pub q: Vec<f64>,
    pub rng: ChaCha8Rng,
}

/// Position and velocity bins of the built-in file's discretizer.
const MC_BINS: usize = 20;

impl McLimit {
    pub fn new(cfg: &EnvConfig) -> Self {
        let p = cadent::env::mountain_car::parse(&cfg.context())
            .unwrap()
            .take(Variant::Target);
        let n_q = cfg.dfa.n_states();
        assert_eq!(p.discretizer.n_states(), MC_BINS * MC_BINS);
        let (delta, n_labels) = dfa_table(cfg);
        McLimit {
            force: p.force,
            gravity: p.gravity,
            max_steps: p.max_steps,
            r_step: p.rewards.step,
            r_completion: p.rewards.completion,
            bins: MC_BINS,
            // As the discretizer computes them: bins / (high − low).
            p_scale: MC_BINS as f64 / (MAX_POSITION - MIN_POSITION),
            v_scale: MC_BINS as f64 / (MAX_SPEED - -MAX_SPEED),
            delta,
            n_labels,
            q0: cfg.dfa.initial(),
            n_q,
            alpha: cfg.file.learning.alpha,
            gamma: cfg.file.learning.gamma,
            q: vec![0.0; MC_BINS * MC_BINS * n_q * 3],
            rng: ChaCha8Rng::seed_from_u64(AGENT_SEED),
        }
    }

    #[inline(always)]
    fn index(&self, p: f64, v: f64) -> usize {
        bin(p, MIN_POSITION, self.p_scale, self.bins) * self.bins
            + bin(v, -MAX_SPEED, self.v_scale, self.bins)
    }

    /// One learning episode; returns (return, steps).
    #[inline(never)]
    pub fn episode(&mut self, env_seed: u64) -> (f64, u64) {
        const N_A: usize = 3;
        let mut pos = ChaCha8Rng::seed_from_u64(env_seed).random_range(START_LOW..START_HIGH);
        let mut vel = 0.0f64;
        let mut s = self.index(pos, vel);
        let mut q = self.q0;
        let (mut ret, mut steps) = (0.0, 0u64);
        loop {
            let o = (s * self.n_q + q) * N_A;
            let a = epsilon_greedy(&self.q[o..o + N_A], EPSILON, &mut self.rng);
            // Gymnasium's transition (as `gym_step`).
            vel += (a as f64 - 1.0) * self.force + (3.0 * pos).cos() * (-self.gravity);
            vel = vel.clamp(-MAX_SPEED, MAX_SPEED);
            pos = (pos + vel).clamp(MIN_POSITION, MAX_POSITION);
            if pos == MIN_POSITION && vel < 0.0 {
                vel = 0.0;
            }
            let terminated = pos >= GOAL_POSITION && vel >= GOAL_VELOCITY;
            steps += 1;
            let truncated = !terminated && steps as usize >= self.max_steps;
            let mut r = self.r_step;
            let mut q2 = q;
            if terminated {
                r += self.r_completion;
                q2 = self.delta[q * self.n_labels] as usize;
            }
            let s2 = self.index(pos, vel);
            let max_next = if terminated {
                0.0
            } else {
                let o2 = (s2 * self.n_q + q2) * N_A;
                row_max(&self.q[o2..o2 + N_A])
            };
            let before = self.q[o + a];
            let delta = r + self.gamma * max_next - before;
            self.q[o + a] = before + self.alpha * delta;
            ret += r;
            if terminated || truncated {
                return (ret, steps);
            }
            (s, q) = (s2, q2);
        }
    }
}

/// The CADENT terms of [`DqLimit`]: the method's hyperparameters and the
/// teacher's knowledge on flat arrays.
struct Cadent {
    eta: f64,
    k: f64,
    theta: f64,
    tau_s: f64,
    lambda_ad: f64,
    lambda_pd: f64,
    /// `V(s, q, a)`, the Q-table's layout.
    v: Vec<f64>,
    /// `Q_AD[q·|Q| + q']`.
    q_ad: Vec<f64>,
    /// `π_T[q·|A| + a]` (every state in the synthetic teacher's domain).
    pi_t: Vec<f64>,
    // Gate telemetry (`GateSums`).
    reward_threshold: f64,
    abs_td: f64,
    blocked_td: f64,
    reward_trust: f64,
    reward_updates: u64,
    bin_updates: [u64; TD_BINS],
    bin_trust: [f64; TD_BINS],
}

/// Dungeon Quest (target), hand-inlined: the map's neighbour and tile
/// tables, the game's rules, the index `cell·6 + inventory code`, the DFA as
/// a flat table, ε-greedy, and the update of `no_transfer` or `cadent`.
pub struct DqLimit {
    next: Vec<[u32; 4]>,
    kind: Vec<u8>,
    start: u32,
    max_steps: usize,
    slip: f64,
    r_step: f64,
    r_subgoal: f64,
    r_completion: f64,
    r_failure: f64,
    delta: Vec<u8>,
    n_labels: usize,
    q0: usize,
    n_q: usize,
    alpha: f64,
    gamma: f64,
    pub q: Vec<f64>,
    pub rng: ChaCha8Rng,
    cadent: Option<Cadent>,
}

const DQ_ACTIONS: usize = 6;
const INTERACT: usize = 5;
const NOOP: usize = 4;

impl DqLimit {
    /// `method` is `no_transfer` or `cadent`.
    pub fn new(cfg: &EnvConfig, method: Method) -> Self {
        let env = dungeon_quest::parse(&cfg.context())
            .unwrap()
            .take(Variant::Target);
        let m = env.map();
        let n_q = cfg.dfa.n_states();
        let n_states = env.spec().n_states;
        assert_eq!(n_states, m.n_cells() * 6);
        let slip = cfg.file_slip();
        let (delta, n_labels) = dfa_table(cfg);
        let cadent = match method {
            Method::NoTransfer => None,
            Method::Cadent => {
                let x = cfg.file.transfer.for_method(method);
                assert_eq!(x.volatility, cadent::method::Volatility::Abs);
                let t = TeacherKnowledge::synthetic(n_q, DQ_ACTIONS);
                Some(Cadent {
                    eta: x.eta,
                    k: x.k,
                    theta: x.theta,
                    tau_s: x.tau_s,
                    lambda_ad: x.lambda_ad,
                    lambda_pd: x.lambda_pd,
                    v: vec![x.v_init; n_states * n_q * DQ_ACTIONS],
                    q_ad: t.q_ad.iter().flatten().copied().collect(),
                    pi_t: t.policy.iter().flat_map(|p| p.clone().unwrap()).collect(),
                    reward_threshold: cfg.file.rewards.subgoal.abs(),
                    abs_td: 0.0,
                    blocked_td: 0.0,
                    reward_trust: 0.0,
                    reward_updates: 0,
                    bin_updates: [0; TD_BINS],
                    bin_trust: [0.0; TD_BINS],
                })
            }
            m => panic!("no limit for {m}"),
        };
        let r = cfg.file.rewards;
        DqLimit {
            next: m.next.clone(),
            kind: m.tiles.iter().map(|t| t.kind).collect(),
            start: m.start,
            max_steps: env.spec().max_steps,
            slip,
            r_step: r.step,
            r_subgoal: r.subgoal,
            r_completion: r.completion,
            r_failure: r.failure,
            delta,
            n_labels,
            q0: cfg.dfa.initial(),
            n_q,
            alpha: cfg.file.learning.alpha,
            gamma: cfg.file.learning.gamma,
            q: vec![0.0; n_states * n_q * DQ_ACTIONS],
            rng: ChaCha8Rng::seed_from_u64(AGENT_SEED),
            cadent,
        }
    }

    /// The volatility table (cadent).
    pub fn volatility(&self) -> &[f64] {
        &self.cadent.as_ref().unwrap().v
    }

    /// The gate telemetry sums (cadent): `(Σ|δ|, Σ(1−ω)|δ|, reward updates)`.
    pub fn gate(&self) -> (f64, f64, u64) {
        let c = self.cadent.as_ref().unwrap();
        (c.abs_td, c.blocked_td, c.reward_updates)
    }

    /// One learning episode; returns (return, steps).
    #[inline(never)]
    pub fn episode(&mut self, env_seed: u64) -> (f64, u64) {
        let mut env_rng = ChaCha8Rng::seed_from_u64(env_seed);
        let (mut cell, mut key, mut sword, mut shield) = (self.start, false, false, false);
        let mut s = cell as usize * 6;
        let mut q = self.q0;
        let (mut ret, mut steps) = (0.0, 0u64);
        loop {
            let o = (s * self.n_q + q) * DQ_ACTIONS;
            let a = epsilon_greedy(&self.q[o..o + DQ_ACTIONS], EPSILON, &mut self.rng);
            // The grid step (slip, move or interact).
            let mut r = self.r_step;
            let mut label = usize::MAX;
            let mut terminated = false;
            if a < NOOP {
                let mut dir = a;
                if self.slip > 0.0 && env_rng.random::<f64>() < self.slip {
                    dir = env_rng.random_range(0..4);
                }
                cell = self.next[cell as usize][dir];
            } else if a == INTERACT {
                match self.kind[cell as usize] {
                    KEY if !key => {
                        key = true;
                        label = 0;
                        r += self.r_subgoal;
                    }
                    CHEST if key && !sword => {
                        sword = true;
                        label = 1;
                        r += self.r_subgoal;
                    }
                    SHIELD if !shield => {
                        shield = true;
                        label = 2;
                        r += self.r_subgoal;
                    }
                    DRAGON => {
                        label = 3;
                        r += if sword && shield {
                            self.r_completion
                        } else {
                            self.r_failure
                        };
                        terminated = true;
                    }
                    _ => {}
                }
            }
            steps += 1;
            let truncated = !terminated && steps as usize >= self.max_steps;
            let s2 = cell as usize * 6 + (key as usize + sword as usize) * 2 + shield as usize;
            let q2 = if label == usize::MAX {
                q
            } else {
                self.delta[q * self.n_labels + label] as usize
            };
            // The update.
            let max_next = if terminated {
                0.0
            } else {
                let o2 = (s2 * self.n_q + q2) * DQ_ACTIONS;
                row_max(&self.q[o2..o2 + DQ_ACTIONS])
            };
            let off = o + a;
            let before = self.q[off];
            let delta = r + self.gamma * max_next - before;
            let dq = match &mut self.cadent {
                None => delta,
                Some(c) => {
                    let v = (1.0 - c.eta) * c.v[off] + c.eta * delta.abs();
                    c.v[off] = v;
                    let omega = 1.0 / (1.0 + (c.k * (v - c.theta)).exp());
                    let r_ad = if q == q2 || c.lambda_ad == 0.0 {
                        0.0
                    } else {
                        c.lambda_ad * c.q_ad[q * self.n_q + q2]
                    };
                    // g_PD: the student softmax at the taken action only.
                    let row = &self.q[o..o + DQ_ACTIONS];
                    let m = row_max(row);
                    let mut e = [0.0; DQ_ACTIONS];
                    let mut sum = 0.0;
                    for (x, &v) in e.iter_mut().zip(row) {
                        *x = ((v - m) / c.tau_s).exp();
                        sum += *x;
                    }
                    let g = c.lambda_pd * (c.pi_t[q * DQ_ACTIONS + a] - e[a] / sum);
                    // Gate telemetry.
                    let abs = delta.abs();
                    c.abs_td += abs;
                    c.blocked_td += (1.0 - omega) * abs;
                    if r.abs() >= c.reward_threshold {
                        c.reward_trust += omega;
                        c.reward_updates += 1;
                    }
                    let b = td_bin(abs);
                    c.bin_updates[b] += 1;
                    c.bin_trust[b] += omega;
                    omega * delta + (1.0 - omega) * (r_ad + g)
                }
            };
            self.q[off] = before + self.alpha * dq;
            ret += r;
            if terminated || truncated {
                return (ret, steps);
            }
            (s, q) = (s2, q2);
        }
    }
}

/// The `slip` of the target variant (read back from the resolved file).
trait FileSlip {
    fn file_slip(&self) -> f64;
}

impl FileSlip for EnvConfig {
    fn file_slip(&self) -> f64 {
        let t: &toml::Table = &self.file.target;
        t.get("slip").and_then(|v| v.as_float()).unwrap_or(0.0)
    }
}
