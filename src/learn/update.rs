//! The student update rules, each exactly its formula (the methods
//! themselves are declared in [`crate::method::table`]).
//!
//! For a transition `(s, q, a, r, s', q')` with TD error
//! `δ = r + γ·max_a' Q(s', q', a') − Q(s, q, a)` (no bootstrap when terminated):
//!
//! | method | update |
//! |---|---|
//! | `no_transfer` | `Q += α δ` (eq. 2) |
//! | `ad` | `Q += α (r + r_AD + γ max Q(s') − Q)`, `r_AD = λ_AD Q_AD(q,q')` if `q ≠ q'` (eq. 5) |
//! | `ad_blend` | `Q += α (w Q_AD(q,q') + (1−w)(r + γ max Q(s')) − Q)` if `q ≠ q'`, `w = w0 ρ^n` |
//! | `ad_potential` | `Q += α (r + F + γ max Q(s') − Q)`, `F = λ_AD(γΦ(q') − Φ(q))`, `Φ(q') = 0` after a terminating step |
//! | `pd` | `Q += α (δ + λ_PD (π_T(a∣q) − π_S(a∣s)))`, `π_S = softmax(Q(s,·)/τ_S)` (eq. 6) |
//! | `cadent` | Algorithm 1: `V ← (1−η)V + η|δ|` (eq. 7), `ω = σ(−k(V−θ))` (eq. 8), `ΔQ = ω δ + (1−ω)(r_AD + g_PD[a])` (eq. 9), `Q += α ΔQ` (eq. 10) |
//! | `cadent_fixed_trust` | as `cadent` with `ω ≡ fixed_trust` (0.5) |
//! | `cadent_ad_only` | as `cadent` with `λ_PD = 0` |
//! | `cadent_pd_only` | as `cadent` with `λ_AD = 0` |
//! | `cadent_additive` | V, ω, r_AD, g_PD as `cadent`; `ΔQ = δ + (1−ω)(r_AD + g_PD[a])` |
//! | `no_automaton` | as `no_transfer`, on a table over `s` alone (every `q` reads row `s`, [`QTable::ignoring_q`]); the automaton still gives the task's reward and termination |
//! | `crm` | as `no_transfer`, also for every other non-terminal automaton state (counterfactual experience, [`crate::learn::counterfactual`]) |
//! | `q_reuse` | as `no_transfer`, from a table that starts at `β·Q_T(χ(s), q, a)` |
//! | `policy_reuse` | as `no_transfer`; acts on the teacher with probability `ψ·υ^episode` ([`Learner::act_as`]) |
//! | `potential_mapped` | `Q += α (r + F + γ max Q(s') − Q)`, `F = λ_Φ(γΦ(s',q') − Φ(s,q))`, `Φ(s,q) = max_a Q_T(χ(s),q,a)`, `Φ(s',q') = 0` after a terminating step |
//! | `potential_gated` | `Q += α (r + F + γ max Q(s') − Q)`, `F = λ_Φ(γΦ̃(s',q') − Φ̃(s,q))` with the gated potential `Φ̃ = ω_T·Φ`, `ω_T = σ(−k(U − θ))` read before (at `s`) and after (at `s'`) `U(s,q) ← (1−η)U + η·∣r + γΦ(s',q') − Φ(s,q)∣`; `Φ̃(s',q') = 0` after a terminating step |
//! | `shaping_gated` | as `potential_mapped` with `F` scaled by `ω_T(s,q)` after the `U` step (the difference gated: not potential-based) |
//! | `pd_mapped`, `cadent_mapped`, `cadent_additive_mapped` | as `pd`, `cadent`, `cadent_additive` with `π_T(a ∣ χ(s), q)` in `g_PD` |
//!
//! Gated methods read the volatility the `volatility` key chooses: the
//! paper's EMA of `|δ|` (default) or the EMA of `|δ − m|` around the running
//! mean `m` of δ (docs/METHODS.md §5). Every update touches only `(s, q, a)`
//! (and, for gated methods, its volatility).

use crate::config::Learning;
use crate::learn::knowledge::TeacherKnowledge;
use crate::learn::mapped::MappedTeacher;
use crate::learn::qtable::{argmax_random_tie, softmax_at, QTable};
use crate::method::{AutomatonTerm, Gate, Method, Tactics, Transfer, Volatility};
use rand::Rng;
use serde::Serialize;
use std::sync::Arc;

pub use super::transition::{Transition, UpdateInfo};

/// Hyperparameters a learner uses (copied from the environment file).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Hyper {
    pub alpha: f64,
    pub gamma: f64,
    pub transfer: Transfer,
}

impl Hyper {
    pub fn new(l: &Learning, t: &Transfer) -> Self {
        Hyper {
            alpha: l.alpha,
            gamma: l.gamma,
            transfer: *t,
        }
    }
}

/// A student: its Q-table, volatility tracker and transition counts.
#[derive(Clone, Debug)]
pub struct Learner {
    pub method: Method,
    pub hp: Hyper,
    pub q: QTable,
    /// `V(s, q, a)`, same layout as `q` (empty unless gated).
    volatility: Vec<f64>,
    /// Running mean of the TD error per pair (only for `volatility = "deviation"`).
    td_mean: Vec<f64>,
    /// Student counts of automaton transitions `n(q, q')` (`ad_blend`).
    counts: Vec<u64>,
    /// The teacher's knowledge as the updates read it.
    teacher: Option<Guidance>,
    /// The teacher's Q-table through the inter-task mapping (mapped methods).
    mapped: Option<Arc<MappedTeacher>>,
    /// `U(s, q)` of `potential_gated` and `shaping_gated`, at `s·|Q| + q` (empty otherwise).
    residual: Vec<f64>,
    /// `policy_reuse`: the probability `ψ·υ^episode` of acting on the
    /// teacher in the current episode ([`Learner::begin_episode`]).
    reuse_prob: f64,
    /// The rewards that define the automaton's reward of a step, when every
    /// transition is also learned counterfactually for the other automaton
    /// states (`crm`, or `learning.counterfactual = true`).
    counterfactual: Option<crate::env::context::Rewards>,
    lambda_ad: f64,
    lambda_pd: f64,
}

/// A teacher's [`TeacherKnowledge`] on flat arrays, one row per automaton
/// state (the same values: copies, read with one index each).
#[derive(Clone, Debug)]
struct Guidance {
    n_q: usize,
    n_actions: usize,
    /// `Q_AD(q, q')` at `q·|Q| + q'`.
    q_ad: Vec<f64>,
    /// `π_T(a | q)` at `q·|A| + a` (0 outside the domain).
    policy: Vec<f64>,
    /// Whether `q` is in the teacher policy's domain.
    in_domain: Vec<bool>,
    /// `Φ(q)` (0 outside the domain or when the artifact has none).
    potential: Vec<f64>,
}

impl Guidance {
    fn new(k: &TeacherKnowledge) -> Self {
        let (n_q, n_a) = (k.n_q, k.n_actions);
        let shape = |what: &str, ok: bool| {
            assert!(
                ok,
                "teacher knowledge: {what} does not match {n_q} automaton states and {n_a} actions"
            );
        };
        shape(
            "Q_AD",
            k.q_ad.len() == n_q && k.q_ad.iter().all(|r| r.len() == n_q),
        );
        shape(
            "the policy",
            k.policy.len() == n_q && k.policy.iter().flatten().all(|p| p.len() == n_a),
        );
        Guidance {
            n_q,
            n_actions: n_a,
            q_ad: k.q_ad.iter().flatten().copied().collect(),
            policy: k
                .policy
                .iter()
                .flat_map(|p| p.clone().unwrap_or_else(|| vec![0.0; n_a]))
                .collect(),
            in_domain: k.policy.iter().map(Option::is_some).collect(),
            potential: (0..n_q).map(|q| k.potential(q)).collect(),
        }
    }

    #[inline(always)]
    fn q_ad(&self, q: usize, q_next: usize) -> f64 {
        self.q_ad[q * self.n_q + q_next]
    }

    /// `π_T(a | q)`, `None` outside the domain.
    #[inline(always)]
    fn policy(&self, q: usize, a: usize) -> Option<f64> {
        self.in_domain[q].then(|| self.policy[q * self.n_actions + a])
    }
}

impl Learner {
    /// A fresh student. `teacher` is required by every method that needs a
    /// teacher; the mapped methods need [`Learner::with_mapped`].
    pub fn new(
        method: Method,
        hp: Hyper,
        n_states: usize,
        n_q: usize,
        n_actions: usize,
        teacher: Option<Arc<TeacherKnowledge>>,
    ) -> Self {
        Self::with_mapped(method, hp, n_states, n_q, n_actions, teacher, None)
    }

    /// A fresh student, with the teacher's Q-table through the inter-task
    /// mapping for the methods that read it (`q_reuse` starts from it).
    pub fn with_mapped(
        method: Method,
        hp: Hyper,
        n_states: usize,
        n_q: usize,
        n_actions: usize,
        teacher: Option<Arc<TeacherKnowledge>>,
        mapped: Option<Arc<MappedTeacher>>,
    ) -> Self {
        let info = method.info();
        assert!(
            !(info.automaton != AutomatonTerm::None
                || info.policy && info.tactics == Tactics::None)
                || teacher.is_some(),
            "method {method} needs a teacher"
        );
        assert!(
            !info.uses_mapping() || mapped.is_some(),
            "method {method} needs the teacher's Q-table through the inter-task mapping"
        );
        if let Some(t) = &teacher {
            assert_eq!(t.n_q, n_q, "teacher DFA size differs");
            assert_eq!(t.n_actions, n_actions, "teacher action count differs");
        }
        if let Some(m) = &mapped {
            assert_eq!(
                (m.n_states(), m.n_q(), m.n_actions()),
                (n_states, n_q, n_actions),
                "the mapped teacher's shape differs from the student's table"
            );
        }
        let q = match (&mapped, info.tactics) {
            (Some(m), Tactics::ValuePrior) => {
                let beta = hp.transfer.beta;
                QTable::from_values(
                    n_states,
                    n_q,
                    n_actions,
                    m.values().iter().map(|&v| beta * v).collect(),
                )
            }
            _ if !info.product => QTable::ignoring_q(n_states, n_actions),
            _ => QTable::new(n_states, n_q, n_actions, 0.0),
        };
        let teacher = teacher.as_deref().map(Guidance::new);
        let volatility = if matches!(info.gate, Gate::Volatility | Gate::Fixed) {
            vec![hp.transfer.v_init; q.values().len()]
        } else {
            Vec::new()
        };
        let td_mean = if !volatility.is_empty() && hp.transfer.volatility == Volatility::Deviation {
            vec![0.0; q.values().len()]
        } else {
            Vec::new()
        };
        let residual = if info.gate == Gate::Teacher {
            vec![hp.transfer.v_init; n_states * n_q]
        } else {
            Vec::new()
        };
        // A term the method does not use has scale 0 (the ablations).
        let lambda_ad = if info.automaton == AutomatonTerm::None {
            0.0
        } else {
            hp.transfer.lambda_ad
        };
        let lambda_pd = if info.policy {
            hp.transfer.lambda_pd
        } else {
            0.0
        };
        Learner {
            method,
            hp,
            q,
            volatility,
            td_mean,
            counts: vec![0; n_q * n_q],
            teacher,
            mapped,
            residual,
            reuse_prob: 0.0,
            counterfactual: None,
            lambda_ad,
            lambda_pd,
        }
    }

    /// Learns every transition also for the other non-terminal automaton
    /// states, with the automaton's rewards from `rewards` (counterfactual
    /// experience, [`crate::learn::counterfactual`]); `None` turns it off.
    pub fn set_counterfactual(&mut self, rewards: Option<crate::env::context::Rewards>) {
        self.counterfactual = rewards;
    }

    /// The rewards of counterfactual updates, when they are on.
    #[inline(always)]
    pub fn counterfactual(&self) -> Option<&crate::env::context::Rewards> {
        self.counterfactual.as_ref()
    }

    /// Starts episode `episode` (0-based): sets `policy_reuse`'s probability
    /// of acting on the teacher, `ψ·υ^episode`.
    pub fn begin_episode(&mut self, episode: u64) {
        let t = &self.hp.transfer;
        self.reuse_prob = t.psi * t.upsilon.powi(episode.min(i32::MAX as u64) as i32);
    }

    /// `policy_reuse`'s probability of acting on the teacher in this episode.
    pub fn reuse_probability(&self) -> f64 {
        self.reuse_prob
    }

    /// The teacher's Q-table through the mapping, if the method reads it.
    pub fn mapped(&self) -> Option<&Arc<MappedTeacher>> {
        self.mapped.as_ref()
    }

    /// `U(s, q)` of `potential_gated` (empty for other methods).
    pub fn teacher_residuals(&self) -> &[f64] {
        &self.residual
    }

    /// Sets `U(s, q)` of `potential_gated` / `shaping_gated` (one value per
    /// `s·|Q| + q`): with `eta = 0` the trust is then frozen at chosen values,
    /// which is how the tests check that the gated potential telescopes.
    pub fn set_teacher_residuals(&mut self, u: Vec<f64>) {
        assert_eq!(u.len(), self.residual.len(), "one residual per (s, q)");
        self.residual = u;
    }

    /// [`Learner::act_as`] for the learner's own method.
    pub fn act<R: Rng>(&self, s: usize, q: usize, epsilon: f64, rng: &mut R) -> (usize, bool) {
        self.act_as::<0, R>(self.method, s, q, epsilon, rng)
    }

    /// The action in `(s, q)` and whether it was the teacher's: ε-greedy on
    /// the student's table for every method but `policy_reuse`, which first
    /// takes the teacher's greedy action at `χ(s)` (ties broken uniformly at
    /// random) with probability `ψ·υ^episode`, where the teacher has advice
    /// (π-reuse, Fernández & Veloso 2006). Other methods draw exactly what
    /// `no_transfer` draws, and so does `policy_reuse` in an episode whose
    /// probability is exactly 0 (ψ = 0, its search's "off" trial): no draw
    /// is made for the teacher, so it is `no_transfer` byte for byte.
    #[inline(always)]
    pub(crate) fn act_as<const N: usize, R: Rng>(
        &self,
        method: Method,
        s: usize,
        q: usize,
        epsilon: f64,
        rng: &mut R,
    ) -> (usize, bool) {
        if method.info().tactics == Tactics::Reuse {
            if let Some(m) = &self.mapped {
                if self.reuse_prob > 0.0 && rng.random::<f64>() < self.reuse_prob && m.known(s, q) {
                    return (argmax_random_tie(m.row(s, q), rng), true);
                }
            }
        }
        (self.q.epsilon_greedy_w::<N, R>(s, q, epsilon, rng), false)
    }

    /// The volatility table (empty unless gated).
    pub fn volatility(&self) -> &[f64] {
        &self.volatility
    }

    /// The volatility tracker's step (eq. 7) at flat offset `off`; returns
    /// the new `V`. `abs`: `V ← (1−η)V + η|δ|` (the paper). `deviation`:
    /// `m ← (1−η)m + ηδ`, then `V ← (1−η)V + η|δ − m|`.
    #[inline]
    fn track_volatility(&mut self, off: usize, delta: f64) -> f64 {
        let eta = self.hp.transfer.eta;
        let x = match self.hp.transfer.volatility {
            Volatility::Abs => delta.abs(),
            Volatility::Deviation => {
                let m = (1.0 - eta) * self.td_mean[off] + eta * delta;
                self.td_mean[off] = m;
                (delta - m).abs()
            }
        };
        let v = (1.0 - eta) * self.volatility[off] + eta * x;
        self.volatility[off] = v;
        v
    }

    /// The shaping term `λ_AD(γΦ(q') − Φ(q))` of `ad_potential`, with
    /// `Φ(q') = 0` when the step terminated.
    #[inline]
    fn shaping(&self, t: &Transition, gamma: f64) -> f64 {
        let Some(k) = &self.teacher else {
            return 0.0;
        };
        let next = if t.terminated {
            0.0
        } else {
            k.potential[t.q_next]
        };
        self.lambda_ad * (gamma * next - k.potential[t.q])
    }

    /// `λ_AD·Q_AD(q, q')` when `q ≠ q'` (eq. 5), else 0.
    #[inline]
    fn r_ad(&self, q: usize, q_next: usize, lambda_ad: f64) -> f64 {
        if q == q_next || lambda_ad == 0.0 {
            return 0.0;
        }
        match &self.teacher {
            Some(t) => lambda_ad * t.q_ad(q, q_next),
            None => 0.0,
        }
    }

    /// `g_PD[a] = λ_PD (π_T(a|q) − π_S(a|s))` (eq. 6); 0 when `q` is outside
    /// the teacher policy's domain.
    #[inline]
    fn g_pd<const N: usize>(&self, s: usize, q: usize, a: usize, lambda_pd: f64) -> f64 {
        if lambda_pd == 0.0 {
            return 0.0;
        }
        let t = match &self.teacher {
            Some(t) => t,
            None => return 0.0,
        };
        let pi_t = match t.policy(q, a) {
            Some(p) => p,
            None => return 0.0,
        };
        let pi_s = softmax_at(self.q.row_w::<N>(s, q), self.hp.transfer.tau_s, a);
        lambda_pd * (pi_t - pi_s)
    }

    /// `g_PD[a] = λ_PD (π_T(a|χ(s),q) − π_S(a|s))` with the state-mapped
    /// teacher policy; 0 where the teacher has no advice. Returns the term
    /// and `π_T(a|χ(s),q)`.
    #[inline]
    fn g_pd_mapped<const N: usize>(
        &self,
        s: usize,
        q: usize,
        a: usize,
        lambda_pd: f64,
    ) -> (f64, Option<f64>) {
        let Some(m) = &self.mapped else {
            return (0.0, None);
        };
        let pi_t = m.policy(s, q, a);
        match pi_t {
            Some(p) if lambda_pd != 0.0 => {
                let pi_s = softmax_at(self.q.row_w::<N>(s, q), self.hp.transfer.tau_s, a);
                (lambda_pd * (p - pi_s), pi_t)
            }
            _ => (0.0, pi_t),
        }
    }

    /// Applies the method's update for one transition and returns every term.
    #[inline]
    pub fn update(&mut self, t: &Transition) -> UpdateInfo {
        self.update_as::<0>(self.method, t)
    }

    /// [`Learner::update`] with the learner's method passed in and the
    /// action count `N` (0: the table's own; see [`QTable::row_w`]): called
    /// with constants, the match on the method folds away and the row scans
    /// unroll (the learning loop is compiled once per method, see
    /// [`crate::learn::episode::learn_episode`]).
    #[inline(always)]
    pub(crate) fn update_as<const N: usize>(
        &mut self,
        method: Method,
        t: &Transition,
    ) -> UpdateInfo {
        debug_assert_eq!(method, self.method);
        let Hyper {
            alpha,
            gamma,
            transfer,
        } = self.hp;
        let off = self.q.offset_w::<N>(t.s, t.q) + t.a;
        let q_before = self.q.values()[off];
        let max_next_q = if t.terminated {
            0.0
        } else {
            self.q.max_w::<N>(t.s_next, t.q_next)
        };
        let bootstrap = gamma * max_next_q;
        let mut info = UpdateInfo {
            max_next_q,
            trust: 1.0,
            q_before,
            ..UpdateInfo::default()
        };
        let tactics = method.info().tactics;
        if tactics != Tactics::None {
            info.chi = self.mapped.as_ref().map(|m| m.chi(t.s));
        }
        match method {
            Method::NoTransfer
            | Method::NoAutomaton
            | Method::Crm
            | Method::QReuse
            | Method::PolicyReuse => {
                let delta = t.r + bootstrap - q_before;
                info.td_error = delta;
                info.delta_q = delta;
                if tactics == Tactics::ValuePrior {
                    info.prior = self
                        .mapped
                        .as_ref()
                        .map(|m| transfer.beta * m.row(t.s, t.q)[t.a]);
                }
            }
            Method::Ad => {
                let r_ad = self.r_ad(t.q, t.q_next, self.lambda_ad);
                let delta = t.r + r_ad + bootstrap - q_before;
                info.td_error = delta;
                info.r_ad = r_ad;
                info.delta_q = delta;
                info.intrinsic = r_ad;
            }
            Method::AdBlend => {
                let plain = t.r + bootstrap;
                let target = if t.q != t.q_next {
                    let k = t.q * self.q.n_q() + t.q_next;
                    let n = self.counts[k];
                    self.counts[k] += 1;
                    let w = transfer.w0 * transfer.rho.powi(n.min(i32::MAX as u64) as i32);
                    let q_ad = self
                        .teacher
                        .as_ref()
                        .map_or(0.0, |tk| tk.q_ad(t.q, t.q_next));
                    info.blend_w = Some(w);
                    info.intrinsic = w * (q_ad - plain);
                    w * q_ad + (1.0 - w) * plain
                } else {
                    plain
                };
                let delta = target - q_before;
                info.td_error = delta;
                info.delta_q = delta;
            }
            Method::Pd | Method::PdMapped => {
                let delta = t.r + bootstrap - q_before;
                let g = if tactics == Tactics::Policy {
                    let (g, pi_t) = self.g_pd_mapped::<N>(t.s, t.q, t.a, self.lambda_pd);
                    info.pi_t = pi_t;
                    g
                } else {
                    self.g_pd::<N>(t.s, t.q, t.a, self.lambda_pd)
                };
                info.td_error = delta;
                info.g_pd = g;
                info.delta_q = delta + g;
                info.intrinsic = g;
            }
            Method::AdPotential => {
                // Potential-based shaping F = λ_AD(γΦ(q') − Φ(q)), Φ := 0
                // after a terminating step.
                let shaping = self.shaping(t, gamma);
                let delta = t.r + shaping + bootstrap - q_before;
                info.td_error = delta;
                info.r_ad = shaping;
                info.delta_q = delta;
                info.intrinsic = shaping;
            }
            Method::PotentialMapped | Method::ShapingGated => {
                // F = λ_Φ(γΦ(s',q') − Φ(s,q)) with the state potential
                // Φ(s,q) = max_a Q_T(χ(s),q,a), Φ := 0 after a terminating
                // step; shaping_gated scales the difference by ω_T(s,q)
                // (not potential-based: docs/METHODS.md §9).
                let m = self.mapped.as_ref().expect("checked in with_mapped");
                let phi = m.potential(t.s, t.q);
                let phi_next = if t.terminated {
                    0.0
                } else {
                    m.potential(t.s_next, t.q_next)
                };
                let step = gamma * phi_next - phi;
                let omega = if method.info().gate == Gate::Teacher {
                    // U(s,q) ← (1−η)U + η|r + γΦ(s',q') − Φ(s,q)|: how far
                    // the teacher's value at (s,q) is from a one-step
                    // backup over what the student saw happen.
                    let i = t.s * self.q.n_q() + t.q;
                    let eta = transfer.eta;
                    let u = (1.0 - eta) * self.residual[i] + eta * (t.r + step).abs();
                    self.residual[i] = u;
                    info.teacher_residual = Some(u);
                    trust_gate(u, transfer.k, transfer.theta)
                } else {
                    1.0
                };
                let shaping = omega * (transfer.lambda_phi * step);
                let delta = t.r + shaping + bootstrap - q_before;
                info.td_error = delta;
                info.trust = omega;
                info.r_ad = shaping;
                info.phi = Some(phi);
                info.phi_next = Some(phi_next);
                info.delta_q = delta;
                info.intrinsic = shaping;
            }
            Method::PotentialGated => {
                // Potential-based shaping with the gated potential
                // Φ̃(s,q) = ω_T(s,q)·Φ(s,q): F = λ_Φ(γΦ̃(s',q') − Φ̃(s,q)),
                // Φ̃ := 0 after a terminating step. As a potential that
                // changes over time (Devlin & Kudenko 2012), Φ̃(s,q) is read
                // with the trust before this update and Φ̃(s',q') with the
                // trust after it, so the shaping along any path telescopes
                // and a closed loop earns nothing; the terminating step pays
                // back −λ_Φ·Φ̃(s,q) whatever the trust.
                let m = self.mapped.as_ref().expect("checked in with_mapped");
                let nq = self.q.n_q();
                let phi = m.potential(t.s, t.q);
                let phi_next = if t.terminated {
                    0.0
                } else {
                    m.potential(t.s_next, t.q_next)
                };
                let i = t.s * nq + t.q;
                let omega = trust_gate(self.residual[i], transfer.k, transfer.theta);
                let eta = transfer.eta;
                let step = gamma * phi_next - phi;
                let u = (1.0 - eta) * self.residual[i] + eta * (t.r + step).abs();
                self.residual[i] = u;
                let omega_next = if t.terminated {
                    0.0
                } else {
                    let j = t.s_next * nq + t.q_next;
                    trust_gate(self.residual[j], transfer.k, transfer.theta)
                };
                let shaping = transfer.lambda_phi * (gamma * omega_next * phi_next - omega * phi);
                let delta = t.r + shaping + bootstrap - q_before;
                info.teacher_residual = Some(u);
                info.td_error = delta;
                info.trust = omega;
                info.trust_next = Some(omega_next);
                info.r_ad = shaping;
                info.phi = Some(phi);
                info.phi_next = Some(phi_next);
                info.delta_q = delta;
                info.intrinsic = shaping;
            }
            Method::Cadent
            | Method::CadentFixedTrust
            | Method::CadentAdOnly
            | Method::CadentPdOnly
            | Method::CadentAdditive
            | Method::CadentMapped
            | Method::CadentAdditiveMapped => {
                // Algorithm 1, line by line: δ, V (eq. 7), ω (eq. 8),
                // r_AD (eq. 5), g_PD (eq. 6), ΔQ (eq. 9).
                let delta = t.r + bootstrap - q_before;
                let v = self.track_volatility(off, delta);
                let omega = if method.info().gate == Gate::Fixed {
                    transfer.fixed_trust
                } else {
                    trust_gate(v, transfer.k, transfer.theta)
                };
                let r_ad = self.r_ad(t.q, t.q_next, self.lambda_ad);
                let g = if tactics == Tactics::Policy {
                    let (g, pi_t) = self.g_pd_mapped::<N>(t.s, t.q, t.a, self.lambda_pd);
                    info.pi_t = pi_t;
                    g
                } else {
                    self.g_pd::<N>(t.s, t.q, t.a, self.lambda_pd)
                };
                info.td_error = delta;
                info.volatility = Some(v);
                info.trust = omega;
                info.r_ad = r_ad;
                info.g_pd = g;
                info.delta_q = if method.info().td_gated {
                    omega * delta + (1.0 - omega) * (r_ad + g)
                } else {
                    // cadent_additive: the student's own TD error always
                    // applies in full; the gate scales only the teacher's
                    // guidance.
                    delta + (1.0 - omega) * (r_ad + g)
                };
                info.intrinsic = r_ad + g;
            }
        }
        let q_after = q_before + alpha * info.delta_q;
        self.q.set_at(off, q_after);
        info.q_after = q_after;
        info
    }
}

/// The experience gate `ω = σ(−k(V − θ)) = 1 / (1 + exp(k(V − θ)))` (eq. 8).
#[inline]
pub fn trust_gate(volatility: f64, k: f64, theta: f64) -> f64 {
    1.0 / (1.0 + (k * (volatility - theta)).exp())
}
