//! The episode loop on the product MDP, shared by teacher and students.
//!
//! Per step: ε-greedy over `Q(s, q, ·)` (ties broken uniformly at random),
//! `env.step`, `s' = state_index(obs')`, `q' = δ*(q, labels)` in the reported
//! label order, then the method's update. An episode ends when the
//! environment terminates or truncates; success means the final DFA state is
//! accepting.

use crate::dfa::Dfa;
use crate::env::dispatch::{self, EnvVisitor};
use crate::env::{Env, IndexedStep, Labels, Obs, Step};
use crate::error::{EnvError, Error, Result};
use crate::learn::counterfactual;
use crate::learn::qtable::QTable;
use crate::learn::update::{Learner, Transition, UpdateInfo};
use crate::method::Method;
use rand_chacha::ChaCha8Rng;

/// Seed streams: the environment's starts are independent of the method, so
/// every method of one seed sees the same sequence of episode seeds.
pub mod streams {
    pub const ENV: u64 = 0x0e17;
    pub const AGENT: u64 = 0xa9e7;
    pub const EVAL: u64 = 0xe7a1;
    /// The episode starts of a student's greedy evaluations.
    pub const STUDENT_EVAL: u64 = 0x57e7;
    /// The tie-breaking of a student's greedy evaluations.
    pub const STUDENT_EVAL_TIES: u64 = 0x57e8;
    /// The source instance of each training episode of a randomized teacher
    /// (`teacher.instances`, [`crate::learn::teacher_instances`]).
    pub const TEACHER_INSTANCE: u64 = 0x7e1d;
}

/// SplitMix64 finaliser.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A seed derived from a run seed, a stream and an index (platform-independent).
pub fn derive_seed(seed: u64, stream: u64, index: u64) -> u64 {
    mix(mix(mix(seed) ^ stream) ^ index)
}

/// ε schedule: linear from `start` to `end` over `decay` episodes, then `end`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Epsilon {
    pub start: f64,
    pub end: f64,
    pub decay: u64,
}

impl Epsilon {
    pub fn at(&self, episode: u64) -> f64 {
        if self.decay == 0 {
            return self.end;
        }
        let f = (episode as f64 / self.decay as f64).min(1.0);
        self.start + (self.end - self.start) * f
    }
}

/// What one episode did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EpisodeStats {
    /// Extrinsic return (undiscounted sum of the environment's rewards).
    pub ret: f64,
    pub steps: u64,
    pub success: bool,
    pub final_q: usize,
    /// Sum of the teacher-guidance terms (see [`UpdateInfo::intrinsic`]).
    pub intrinsic: f64,
    /// Sum of ω over updates (gated methods).
    pub trust_sum: f64,
    /// Updates with ω < 0.5 (teacher-dominated).
    pub low_trust: u64,
    /// Counterfactual updates made besides the real ones (CRM).
    pub counterfactual_updates: u64,
    pub terminated: bool,
    pub truncated: bool,
}

impl EpisodeStats {
    /// Counts one transition's reward and step; on the episode's last step
    /// also records how it ended and its final DFA state. Returns whether the
    /// episode ended.
    fn record(&mut self, tr: &Transition, terminated: bool, truncated: bool) -> bool {
        self.ret += tr.r;
        self.steps += 1;
        self.final_q = tr.q_next;
        self.terminated = terminated;
        self.truncated = truncated;
        terminated || truncated
    }

    /// Mean trust over the episode's updates.
    pub fn mean_trust(&self) -> f64 {
        if self.steps == 0 {
            f64::NAN
        } else {
            self.trust_sum / self.steps as f64
        }
    }
}

fn index<E: Env + ?Sized>(env: &E, obs: &Obs) -> Result<usize> {
    let s = env.state_index(obs)?;
    debug_assert!(s < env.spec().n_states);
    Ok(s)
}

#[inline(always)]
fn check_reward(r: f64) -> Result<()> {
    if r.is_finite() {
        Ok(())
    } else {
        Err(non_finite_reward(r))
    }
}

#[cold]
#[inline(never)]
fn non_finite_reward(r: f64) -> Error {
    Error::Env(EnvError::NonFinite {
        what: "reward".into(),
        value: r,
    })
}

/// One product-MDP step: applies `a` in `(s, q)`, checks the reward, indexes
/// the next observation and advances the DFA on the step's labels (in the
/// order the environment reports them). Returns the environment's step (its
/// observation, labels, terminated and truncated) and the transition.
#[inline]
pub fn product_step<E: Env + ?Sized>(
    env: &mut E,
    dfa: &Dfa,
    s: usize,
    q: usize,
    a: usize,
) -> Result<(Step, Transition)> {
    let step = env.step(a)?;
    check_reward(step.reward)?;
    let tr = Transition {
        s,
        q,
        a,
        r: step.reward,
        s_next: index(env, &step.obs)?,
        q_next: dfa.advance(q, &step.labels),
        terminated: step.terminated,
    };
    Ok((step, tr))
}

/// Starts an episode: resets with `env_seed` and returns the start
/// observation, its tabular index and the DFA's initial state.
#[inline]
pub fn product_reset<E: Env + ?Sized>(
    env: &mut E,
    dfa: &Dfa,
    env_seed: u64,
) -> Result<(Obs, usize, usize)> {
    let obs = env.reset(env_seed);
    let s = index(env, &obs)?;
    Ok((obs, s, dfa.initial()))
}

/// [`product_step`] without the observation ([`Env::step_indexed`]): the
/// transition, whether the step was truncated, and its labels.
#[inline(always)]
fn indexed_step<E: Env + ?Sized>(
    env: &mut E,
    dfa: &Dfa,
    s: usize,
    q: usize,
    a: usize,
) -> Result<(Transition, bool, Labels)> {
    let step = env.step_indexed(a)?;
    debug_assert!(step.state < env.spec().n_states);
    indexed_transition(dfa, s, q, a, step)
}

/// The transition of action `a` in `(s, q)` that gave `step`: checks the
/// reward and advances the DFA on the step's labels. Returns the
/// transition, whether the step was truncated, and its labels.
#[inline(always)]
pub fn indexed_transition(
    dfa: &Dfa,
    s: usize,
    q: usize,
    a: usize,
    step: IndexedStep,
) -> Result<(Transition, bool, Labels)> {
    let IndexedStep {
        state,
        reward,
        terminated,
        truncated,
        labels,
    } = step;
    check_reward(reward)?;
    // Most steps report no label.
    let q_next = if labels.is_empty() {
        q
    } else {
        dfa.advance(q, &labels)
    };
    let tr = Transition {
        s,
        q,
        a,
        r: reward,
        s_next: state,
        q_next,
        terminated,
    };
    Ok((tr, truncated, labels))
}

/// [`product_reset`] without the observation: the start's index and the
/// DFA's initial state.
#[inline(always)]
fn indexed_reset<E: Env + ?Sized>(env: &mut E, dfa: &Dfa, env_seed: u64) -> Result<(usize, usize)> {
    let s = env.reset_indexed(env_seed)?;
    debug_assert!(s < env.spec().n_states);
    Ok((s, dfa.initial()))
}

/// Runs one learning episode. `on_update(t, transition, info)` sees every update.
///
/// The loop is compiled once per method and, for the environments
/// [`dispatch::visit`] lists, once per environment type: the update of the
/// learner's method and the step are inlined into it, without a match on
/// the method or a dynamic call per step.
pub fn learn_episode<E: Env + ?Sized>(
    env: &mut E,
    dfa: &Dfa,
    learner: &mut Learner,
    epsilon: f64,
    env_seed: u64,
    rng: &mut ChaCha8Rng,
    on_update: impl FnMut(u64, &Transition, &UpdateInfo),
) -> Result<EpisodeStats> {
    dispatch::visit(
        env,
        Episode {
            dfa,
            learner,
            epsilon,
            env_seed,
            rng,
            on_update,
        },
    )
}

/// The arguments of [`learn_episode`], run on the environment's type.
struct Episode<'a, F> {
    dfa: &'a Dfa,
    learner: &'a mut Learner,
    epsilon: f64,
    env_seed: u64,
    rng: &'a mut ChaCha8Rng,
    on_update: F,
}

impl<F: FnMut(u64, &Transition, &UpdateInfo)> EnvVisitor for Episode<'_, F> {
    type Output = Result<EpisodeStats>;

    #[inline]
    fn visit<E: Env + ?Sized, const N: usize>(self, env: &mut E) -> Result<EpisodeStats> {
        // `N` is the spec's action count; the table's must be it too.
        if N != 0 && self.learner.q.n_actions() != N {
            return self.visit::<E, 0>(env);
        }
        let Episode {
            dfa,
            learner,
            epsilon,
            env_seed,
            rng,
            on_update,
        } = self;
        macro_rules! per_method {
            ($($m:ident),* $(,)?) => {
                match learner.method {
                    $(Method::$m => learn_loop::<E, N>(
                        env,
                        dfa,
                        learner,
                        epsilon,
                        env_seed,
                        rng,
                        on_update,
                        |l, s, q, eps, rng| l.act_as::<N, ChaCha8Rng>(Method::$m, s, q, eps, rng),
                        |l, t| l.update_as::<N>(Method::$m, t),
                    ),)*
                }
            };
        }
        crate::method::table::for_each_method!(per_method)
    }
}

/// The loop of [`learn_episode`] with the update `update`, for `N` actions
/// (0: the table's count).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn learn_loop<E: Env + ?Sized, const N: usize>(
    env: &mut E,
    dfa: &Dfa,
    learner: &mut Learner,
    epsilon: f64,
    env_seed: u64,
    rng: &mut ChaCha8Rng,
    mut on_update: impl FnMut(u64, &Transition, &UpdateInfo),
    act: impl Fn(&Learner, usize, usize, f64, &mut ChaCha8Rng) -> (usize, bool),
    update: impl Fn(&mut Learner, &Transition) -> UpdateInfo,
) -> Result<EpisodeStats> {
    let (s, q) = indexed_reset(env, dfa, env_seed)?;
    let mut cur = LearnCursor::new(learner.method, s, q);
    loop {
        let (a, reused) = act(learner, cur.s, cur.q, epsilon, rng);
        let (tr, truncated, labels) = indexed_step(env, dfa, cur.s, cur.q, a)?;
        if cur.learn(
            learner,
            dfa,
            (tr, truncated, labels),
            reused,
            &mut on_update,
            &update,
        )? {
            break;
        }
    }
    Ok(cur.finish(dfa))
}

/// A learning episode in progress: the current product state and what the
/// episode did so far. [`learn_episode`] drives one through its own
/// environment; the runs of [`crate::learn::lockstep`] drive theirs through
/// a shared world, one step at a time, with the same code per step.
#[derive(Clone, Debug)]
pub struct LearnCursor {
    /// The current environment state index.
    pub s: usize,
    /// The current DFA state.
    pub q: usize,
    st: EpisodeStats,
    /// `policy_reuse`: record whether each action was the teacher's.
    reuse: bool,
}

impl LearnCursor {
    /// An episode of `method` starting in `(s, q)`.
    pub fn new(method: Method, s: usize, q: usize) -> Self {
        LearnCursor {
            s,
            q,
            st: EpisodeStats::default(),
            reuse: method.info().tactics == crate::method::Tactics::Reuse,
        }
    }

    /// The update of one step (the transition, whether it was truncated
    /// and its labels, as [`indexed_transition`] gives them; `reused`:
    /// the action was the teacher's), with the counterfactual updates of
    /// CRM after it. `on_update` sees every update. Returns whether the
    /// episode ended.
    #[inline(always)]
    pub fn learn(
        &mut self,
        learner: &mut Learner,
        dfa: &Dfa,
        (tr, truncated, labels): (Transition, bool, Labels),
        reused: bool,
        on_update: &mut impl FnMut(u64, &Transition, &UpdateInfo),
        update: &impl Fn(&mut Learner, &Transition) -> UpdateInfo,
    ) -> Result<bool> {
        let st = &mut self.st;
        let mut info = update(learner, &tr);
        if !info.q_after.is_finite() {
            return Err(non_finite_q(info.q_after, tr.s, tr.q, tr.a, learner.method));
        }
        if self.reuse {
            info.reused = Some(reused);
        }
        on_update(st.steps, &tr, &info);
        st.intrinsic += info.intrinsic;
        st.trust_sum += info.trust;
        if info.trust < 0.5 {
            st.low_trust += 1;
        }
        if let Some(rewards) = learner.counterfactual().copied() {
            // Counterfactual experience (CRM): the same transition for every
            // other non-terminal automaton state, after the real update.
            for ctr in counterfactual::transitions(dfa, &rewards, &tr, &labels) {
                let mut cinfo = update(learner, &ctr);
                if !cinfo.q_after.is_finite() {
                    return Err(non_finite_q(
                        cinfo.q_after,
                        ctr.s,
                        ctr.q,
                        ctr.a,
                        learner.method,
                    ));
                }
                cinfo.counterfactual = true;
                on_update(st.steps, &ctr, &cinfo);
                st.counterfactual_updates += 1;
            }
        }
        if st.record(&tr, tr.terminated, truncated) {
            return Ok(true);
        }
        (self.s, self.q) = (tr.s_next, tr.q_next);
        Ok(false)
    }

    /// The statistics of the ended episode.
    pub fn finish(self, dfa: &Dfa) -> EpisodeStats {
        let mut st = self.st;
        st.success = dfa.is_accepting(st.final_q);
        st
    }
}

/// The error for a non-finite Q-value (by value: references would make the
/// loop keep the transition and the update in memory).
#[cold]
#[inline(never)]
fn non_finite_q(q_after: f64, s: usize, q: usize, a: usize, method: Method) -> Error {
    Error::Other(format!(
        "non-finite Q-value {q_after} after update at s={s}, q={q}, a={a} ({method}); check the hyperparameters"
    ))
}

/// Runs one greedy episode (no learning). `visit(s, q)` sees every state
/// before its action; `on_step(s, q, a, q')` every transition.
pub fn greedy_episode<E: Env + ?Sized>(
    env: &mut E,
    dfa: &Dfa,
    table: &QTable,
    env_seed: u64,
    rng: &mut ChaCha8Rng,
    mut on_step: impl FnMut(usize, usize, usize, usize),
) -> Result<EpisodeStats> {
    let (mut s, mut q) = indexed_reset(env, dfa, env_seed)?;
    let mut st = EpisodeStats::default();
    loop {
        let a = table.greedy(s, q, rng);
        let (tr, truncated, _) = indexed_step(env, dfa, s, q, a)?;
        on_step(s, q, a, tr.q_next);
        if st.record(&tr, tr.terminated, truncated) {
            break;
        }
        (s, q) = (tr.s_next, tr.q_next);
    }
    st.success = dfa.is_accepting(st.final_q);
    Ok(st)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epsilon_decays_linearly_then_holds() {
        let e = Epsilon {
            start: 1.0,
            end: 0.1,
            decay: 10,
        };
        assert_eq!(e.at(0), 1.0);
        assert!((e.at(5) - 0.55).abs() < 1e-12);
        assert!((e.at(10) - 0.1).abs() < 1e-12);
        assert!((e.at(1000) - 0.1).abs() < 1e-12);
        assert_eq!(
            Epsilon {
                start: 1.0,
                end: 0.2,
                decay: 0
            }
            .at(0),
            0.2
        );
    }

    #[test]
    fn derived_seeds_differ_by_stream_and_index() {
        let a = derive_seed(1, streams::ENV, 0);
        assert_ne!(a, derive_seed(1, streams::ENV, 1));
        assert_ne!(a, derive_seed(1, streams::AGENT, 0));
        assert_ne!(a, derive_seed(2, streams::ENV, 0));
        assert_eq!(a, derive_seed(1, streams::ENV, 0));
    }
}
