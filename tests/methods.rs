//! Every method's update equals its formula (docs/METHODS.md §4–5) on
//! hand-made transitions, and Algorithm 1's documented behaviour (the gate
//! lock, docs/METHODS.md §8) is reproduced.

use cadent::config::{Learning, Transfer};
use cadent::learn::mapped::MappedTeacher;
use cadent::learn::update::trust_gate;
use cadent::learn::{Hyper, Learner, Method, QTable, TeacherKnowledge, Transition};
use cadent::method::Volatility;
use std::sync::Arc;

const N_S: usize = 4;
const N_Q: usize = 3;
const N_A: usize = 3;

fn transfer() -> Transfer {
    Transfer {
        lambda_ad: 0.5,
        lambda_pd: 2.0,
        eta: 0.2,
        k: 3.0,
        theta: 0.7,
        v_init: 0.4,
        tau_s: 1.5,
        w0: 0.8,
        rho: 0.9,
        fixed_trust: 0.5,
        beta: 0.8,
        psi: 0.6,
        upsilon: 0.9,
        lambda_phi: 0.7,
        volatility: Volatility::Abs,
    }
}

fn hyper() -> Hyper {
    hyper_with(&transfer())
}

fn hyper_with(t: &Transfer) -> Hyper {
    Hyper::new(
        &Learning {
            alpha: 0.3,
            gamma: 0.9,
            epsilon_start: 1.0,
            epsilon_end: 0.1,
            epsilon_decay_episodes: 10,
            episodes: 10,
            eval_every: 0,
            eval_episodes: 1,
            counterfactual: false,
        },
        t,
    )
}

fn teacher() -> Arc<TeacherKnowledge> {
    let mut q_ad = vec![vec![0.0; N_Q]; N_Q];
    q_ad[0][1] = 7.0;
    q_ad[1][2] = 40.0;
    let mut policy = vec![None; N_Q];
    policy[0] = Some(vec![0.6, 0.3, 0.1]);
    policy[1] = Some(vec![0.2, 0.2, 0.6]);
    Arc::new(TeacherKnowledge {
        n_q: N_Q,
        n_actions: N_A,
        q_ad,
        q_ad_count: vec![vec![1; N_Q]; N_Q],
        policy,
        policy_count: vec![1, 1, 0],
        potential: vec![Some(20.0), Some(55.0), None],
    })
}

/// The teacher's Q-table over 3 source states: distinct values, except
/// that source state 1 was never updated in automaton state 2 (no advice).
fn teacher_q() -> QTable {
    let mut t = QTable::new(3, N_Q, N_A, 0.0);
    for s in 0..3 {
        for q in 0..N_Q {
            if (s, q) == (1, 2) {
                continue;
            }
            for a in 0..N_A {
                t.set(
                    s,
                    q,
                    a,
                    10.0 * s as f64 + 3.0 * q as f64 - 2.0 * a as f64 + 0.5,
                );
            }
        }
    }
    t
}

/// χ of the student's states 0..4: source states 2, 0, 1, 1.
const CHI: [u32; N_S] = [2, 0, 1, 1];

fn mapped() -> Arc<MappedTeacher> {
    Arc::new(MappedTeacher::new(&teacher_q(), CHI.to_vec(), 2.0))
}

/// A fresh learner with the test teacher and its mapped Q-table.
fn fresh(m: Method, h: Hyper) -> Learner {
    Learner::with_mapped(m, h, N_S, N_Q, N_A, Some(teacher()), Some(mapped()))
}

/// A learner whose table holds distinct, known values.
fn learner(m: Method) -> Learner {
    let mut l = fresh(m, hyper());
    for s in 0..N_S {
        for q in 0..N_Q {
            for a in 0..N_A {
                l.q.set(s, q, a, (s * 7 + q * 3 + a) as f64 * 0.25 - 1.0);
            }
        }
    }
    l
}

fn softmax(v: &[f64], tau: f64) -> Vec<f64> {
    let e: Vec<f64> = v.iter().map(|x| (x / tau).exp()).collect();
    let z: f64 = e.iter().sum();
    e.iter().map(|x| x / z).collect()
}

fn close(a: f64, b: f64) {
    assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{a} != {b}");
}

/// Transitions: automaton progress 0→1 (bootstrap), self-loop in q=1,
/// progress 1→2 terminated, and a step in q=2 (outside π_T's domain).
fn transitions() -> Vec<Transition> {
    vec![
        Transition {
            s: 1,
            q: 0,
            a: 2,
            r: -0.1,
            s_next: 2,
            q_next: 1,
            terminated: false,
        },
        Transition {
            s: 2,
            q: 1,
            a: 0,
            r: 1.0,
            s_next: 3,
            q_next: 1,
            terminated: false,
        },
        Transition {
            s: 3,
            q: 1,
            a: 1,
            r: 100.0,
            s_next: 0,
            q_next: 2,
            terminated: true,
        },
        Transition {
            s: 0,
            q: 2,
            a: 1,
            r: -0.1,
            s_next: 1,
            q_next: 2,
            terminated: false,
        },
    ]
}

struct Expect {
    delta: f64,
    max_next: f64,
    q0: f64,
}

fn basics(l: &Learner, t: &Transition) -> Expect {
    let h = hyper();
    let q0 = l.q.get(t.s, t.q, t.a);
    let max_next = if t.terminated {
        0.0
    } else {
        l.q.max(t.s_next, t.q_next)
    };
    Expect {
        delta: t.r + h.gamma * max_next - q0,
        max_next,
        q0,
    }
}

fn r_ad(t: &Transition, lambda: f64) -> f64 {
    if t.q != t.q_next {
        lambda * teacher().q_ad[t.q][t.q_next]
    } else {
        0.0
    }
}

fn g_pd(l: &Learner, t: &Transition, lambda: f64) -> f64 {
    if l.method.info().tactics == cadent::method::Tactics::Policy {
        return g_pd_mapped(l, t, lambda);
    }
    match &teacher().policy[t.q] {
        Some(p) => lambda * (p[t.a] - softmax(l.q.row(t.s, t.q), transfer().tau_s)[t.a]),
        None => 0.0,
    }
}

/// `λ(π_T(a | χ(s), q) − π_S(a | s))` with `π_T = softmax(Q_T(χ(s), q, ·)/2)`,
/// 0 where the teacher row is all zeros.
fn g_pd_mapped(l: &Learner, t: &Transition, lambda: f64) -> f64 {
    let tq = teacher_q();
    let row = tq.row(CHI[t.s] as usize, t.q);
    if row.iter().all(|&v| v == 0.0) {
        return 0.0;
    }
    lambda * (softmax(row, 2.0)[t.a] - softmax(l.q.row(t.s, t.q), transfer().tau_s)[t.a])
}

#[test]
fn no_transfer_is_q_learning() {
    let mut l = learner(Method::NoTransfer);
    for t in transitions() {
        let e = basics(&l, &t);
        let u = l.update(&t);
        close(u.td_error, e.delta);
        close(u.max_next_q, e.max_next);
        close(u.q_after, e.q0 + 0.3 * e.delta);
        close(l.q.get(t.s, t.q, t.a), e.q0 + 0.3 * e.delta);
        assert_eq!(u.trust, 1.0);
        assert_eq!(u.volatility, None);
    }
}

#[test]
fn ad_adds_lambda_q_ad_on_automaton_progress() {
    let mut l = learner(Method::Ad);
    for t in transitions() {
        let e = basics(&l, &t);
        let bonus = r_ad(&t, 0.5);
        let u = l.update(&t);
        close(u.r_ad, bonus);
        close(u.q_after, e.q0 + 0.3 * (e.delta + bonus));
    }
}

#[test]
fn ad_blend_mixes_q_ad_into_the_target_with_decaying_weight() {
    let mut l = learner(Method::AdBlend);
    let t = transitions()[0];
    for n in 0..4 {
        let e = basics(&l, &t);
        let w = 0.8 * 0.9f64.powi(n);
        let target = w * 7.0 + (1.0 - w) * (t.r + 0.9 * e.max_next);
        let u = l.update(&t);
        close(u.blend_w.unwrap(), w);
        close(u.q_after, e.q0 + 0.3 * (target - e.q0));
    }
    // No automaton progress: plain Q-learning target.
    let t = transitions()[1];
    let e = basics(&l, &t);
    let u = l.update(&t);
    assert_eq!(u.blend_w, None);
    close(u.q_after, e.q0 + 0.3 * e.delta);
}

#[test]
fn pd_adds_the_policy_gap() {
    let mut l = learner(Method::Pd);
    for t in transitions() {
        let e = basics(&l, &t);
        let g = g_pd(&l, &t, 2.0);
        let u = l.update(&t);
        close(u.g_pd, g);
        close(u.q_after, e.q0 + 0.3 * (e.delta + g));
    }
}

/// Algorithm 1: V ← (1−η)V + η|δ|, ω = σ(−k(V−θ)), ΔQ = ωδ + (1−ω)(r_AD + g_PD[a]).
fn check_gated(m: Method, lambda_ad: f64, lambda_pd: f64, fixed: Option<f64>) {
    check_gated_with(m, Volatility::Abs, lambda_ad, lambda_pd, fixed)
}

/// Replays Algorithm 1 (or `cadent_additive`) by hand for three rounds of
/// transitions and compares every term of every update.
fn check_gated_with(
    m: Method,
    volatility: Volatility,
    lambda_ad: f64,
    lambda_pd: f64,
    fixed: Option<f64>,
) {
    let x = Transfer {
        volatility,
        ..transfer()
    };
    let mut h = hyper();
    h.transfer = x;
    let mut l = fresh(m, h);
    l.q = learner(m).q;
    let mut vol = vec![x.v_init; N_S * N_Q * N_A];
    let mut mean = vec![0.0; N_S * N_Q * N_A];
    for round in 0..3 {
        for t in transitions() {
            let e = basics(&l, &t);
            let i = (t.s * N_Q + t.q) * N_A + t.a;
            let spread = match volatility {
                Volatility::Abs => e.delta.abs(),
                Volatility::Deviation => {
                    mean[i] = (1.0 - x.eta) * mean[i] + x.eta * e.delta;
                    (e.delta - mean[i]).abs()
                }
            };
            vol[i] = (1.0 - x.eta) * vol[i] + x.eta * spread;
            let omega = fixed.unwrap_or(1.0 / (1.0 + (x.k * (vol[i] - x.theta)).exp()));
            let ra = r_ad(&t, lambda_ad);
            let g = g_pd(&l, &t, lambda_pd);
            let dq = if !m.info().td_gated && fixed.is_none() {
                e.delta + (1.0 - omega) * (ra + g)
            } else {
                omega * e.delta + (1.0 - omega) * (ra + g)
            };
            let u = l.update(&t);
            close(u.volatility.unwrap(), vol[i]);
            close(u.trust, omega);
            close(u.r_ad, ra);
            close(u.g_pd, g);
            close(u.delta_q, dq);
            close(u.q_after, e.q0 + 0.3 * dq);
            assert_eq!(l.volatility()[i], u.volatility.unwrap(), "round {round}");
        }
    }
}

#[test]
fn cadent_additive_always_applies_the_td_error() {
    check_gated(Method::CadentAdditive, 0.5, 2.0, None);
}

#[test]
fn deviation_volatility_tracks_the_spread_around_the_mean_td_error() {
    check_gated_with(
        Method::CadentAdditive,
        Volatility::Deviation,
        0.5,
        2.0,
        None,
    );
    check_gated_with(Method::Cadent, Volatility::Deviation, 0.5, 2.0, None);
}

#[test]
fn ad_potential_adds_potential_based_shaping() {
    let mut l = learner(Method::AdPotential);
    let phi = [20.0, 55.0, 0.0];
    for t in transitions() {
        let e = basics(&l, &t);
        let next = if t.terminated { 0.0 } else { phi[t.q_next] };
        let f = 0.5 * (0.9 * next - phi[t.q]);
        let u = l.update(&t);
        close(u.r_ad, f);
        close(u.td_error, e.delta + f);
        close(u.delta_q, e.delta + f);
        close(u.q_after, e.q0 + 0.3 * (e.delta + f));
        close(u.intrinsic, f);
        assert_eq!(u.trust, 1.0);
    }
}

/// Φ(s, q) = max_a Q_T(χ(s), q, a) of the test teacher (0 without advice).
fn phi(s: usize, q: usize) -> f64 {
    let tq = teacher_q();
    let row = tq.row(CHI[s] as usize, q);
    if row.iter().all(|&v| v == 0.0) {
        0.0
    } else {
        row.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }
}

/// `(Φ(s,q), Φ(s',q'))` of a transition, `Φ(s',q') = 0` after a terminating step.
fn potentials(t: &Transition) -> (f64, f64) {
    let next = if t.terminated {
        0.0
    } else {
        phi(t.s_next, t.q_next)
    };
    (phi(t.s, t.q), next)
}

#[test]
fn q_reuse_starts_from_beta_times_the_mapped_teacher_then_q_learns() {
    let l = fresh(Method::QReuse, hyper());
    let tq = teacher_q();
    for (s, &chi) in CHI.iter().enumerate() {
        for q in 0..N_Q {
            for a in 0..N_A {
                assert_eq!(
                    l.q.get(s, q, a),
                    0.8 * tq.get(chi as usize, q, a),
                    "Q_S({s},{q},{a}) = β·Q_T(χ(s),q,a)"
                );
            }
        }
    }
    let mut l = learner(Method::QReuse);
    for t in transitions() {
        let e = basics(&l, &t);
        let u = l.update(&t);
        close(u.q_after, e.q0 + 0.3 * e.delta);
        assert_eq!(u.chi, Some(CHI[t.s]));
        assert_eq!(u.prior, Some(0.8 * tq.get(CHI[t.s] as usize, t.q, t.a)));
        assert_eq!(u.intrinsic, 0.0);
    }
}

#[test]
fn policy_reuse_acts_on_the_teacher_with_probability_psi_upsilon_to_the_episode() {
    use rand::SeedableRng;
    let mut l = fresh(Method::PolicyReuse, hyper());
    l.begin_episode(0);
    close(l.reuse_probability(), 0.6);
    l.begin_episode(3);
    close(l.reuse_probability(), 0.6 * 0.9f64.powi(3));
    // ψ = 1, υ = 1: always the teacher's greedy action where it has advice.
    let mut h = hyper();
    h.transfer.psi = 1.0;
    h.transfer.upsilon = 1.0;
    let mut l = fresh(Method::PolicyReuse, h);
    l.begin_episode(10);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    for (s, &chi) in CHI.iter().enumerate() {
        for q in 0..N_Q {
            let (a, reused) = l.act(s, q, 1.0, &mut rng);
            if (chi, q) == (1, 2) {
                assert!(!reused, "no advice at ({s}, {q}): ε-greedy");
            } else {
                assert!(reused);
                assert_eq!(a, 0, "Q_T decreases in a: the teacher's greedy action is 0");
            }
        }
    }
    // ψ = 0: never the teacher, and no coin for it: exactly no_transfer's
    // draws (the search's off trial is no_transfer byte for byte).
    h.transfer.psi = 0.0;
    let mut reuse = fresh(Method::PolicyReuse, h);
    reuse.begin_episode(0);
    let plain = fresh(Method::NoTransfer, h);
    let mut r1 = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut r2 = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    for i in 0..50 {
        let (a, reused) = reuse.act(i % N_S, i % N_Q, 0.5, &mut r1);
        let (b, _) = plain.act(i % N_S, i % N_Q, 0.5, &mut r2);
        assert!(!reused);
        assert_eq!(a, b);
    }
    // The update is plain Q-learning.
    let mut l = learner(Method::PolicyReuse);
    for t in transitions() {
        let e = basics(&l, &t);
        let u = l.update(&t);
        close(u.q_after, e.q0 + 0.3 * e.delta);
        assert_eq!(u.chi, Some(CHI[t.s]));
    }
}

#[test]
fn potential_mapped_shapes_with_the_state_potential() {
    let mut l = learner(Method::PotentialMapped);
    for t in transitions() {
        let e = basics(&l, &t);
        let next = if t.terminated {
            0.0
        } else {
            phi(t.s_next, t.q_next)
        };
        let f = 0.7 * (0.9 * next - phi(t.s, t.q));
        let u = l.update(&t);
        close(u.r_ad, f);
        assert_eq!(u.phi, Some(phi(t.s, t.q)));
        assert_eq!(u.phi_next, Some(next));
        close(u.td_error, e.delta + f);
        close(u.q_after, e.q0 + 0.3 * (e.delta + f));
        assert_eq!(u.trust, 1.0);
        assert_eq!(u.teacher_residual, None);
    }
}

/// `shaping_gated` (the old `potential_gated`): the shaping *difference*
/// scaled by the trust at `(s, q)`, `F = ω_T(s,q)·λ(γΦ' − Φ)`, with ω_T read
/// after `U(s,q)` is updated.
#[test]
fn shaping_gated_scales_the_shaping_difference_by_the_trust_in_the_teacher() {
    let mut l = learner(Method::ShapingGated);
    let x = transfer();
    let mut u_tab = [x.v_init; N_S * N_Q];
    for round in 0..3 {
        for t in transitions() {
            let e = basics(&l, &t);
            let (p, next) = potentials(&t);
            // U ← (1−η)U + η|r + γΦ(s',q') − Φ(s,q)|; ω_T = σ(−k(U − θ)).
            let i = t.s * N_Q + t.q;
            u_tab[i] = (1.0 - x.eta) * u_tab[i] + x.eta * (t.r + 0.9 * next - p).abs();
            let w = 1.0 / (1.0 + (x.k * (u_tab[i] - x.theta)).exp());
            let f = w * (0.7 * (0.9 * next - p));
            let u = l.update(&t);
            assert_eq!(u.teacher_residual, Some(u_tab[i]), "round {round}");
            close(u.trust, w);
            close(u.r_ad, f);
            close(u.q_after, e.q0 + 0.3 * (e.delta + f));
            assert_eq!(l.teacher_residuals()[i], u_tab[i]);
        }
    }
}

fn gate(u: f64) -> f64 {
    let x = transfer();
    1.0 / (1.0 + (x.k * (u - x.theta)).exp())
}

/// `potential_gated`: shaping with the gated potential Φ̃ = ω_T·Φ,
/// `F = λ(γΦ̃(s',q') − Φ̃(s,q))`, ω_T(s,q) read before `U(s,q)` is updated
/// and ω_T(s',q') after, Φ̃ = 0 after a terminating step (an exact replay).
#[test]
fn potential_gated_shapes_with_the_gated_potential() {
    let mut l = learner(Method::PotentialGated);
    let x = transfer();
    let mut u_tab = [x.v_init; N_S * N_Q];
    for round in 0..3 {
        for t in transitions() {
            let e = basics(&l, &t);
            let (p, next) = potentials(&t);
            let i = t.s * N_Q + t.q;
            let w = gate(u_tab[i]);
            u_tab[i] = (1.0 - x.eta) * u_tab[i] + x.eta * (t.r + 0.9 * next - p).abs();
            let w_next = if t.terminated {
                0.0
            } else {
                gate(u_tab[t.s_next * N_Q + t.q_next])
            };
            let f = 0.7 * (0.9 * w_next * next - w * p);
            let u = l.update(&t);
            assert_eq!(u.teacher_residual, Some(u_tab[i]), "round {round}");
            close(u.trust, w);
            close(u.trust_next.unwrap(), w_next);
            close(u.r_ad, f);
            close(u.q_after, e.q0 + 0.3 * (e.delta + f));
        }
    }
}

/// A path through the student's states, one `(s, q)` per step, as
/// transitions (terminating at the end when `terminal`).
fn path(states: &[(usize, usize)], terminal: bool) -> Vec<Transition> {
    states
        .windows(2)
        .enumerate()
        .map(|(i, w)| Transition {
            s: w[0].0,
            q: w[0].1,
            a: i % N_A,
            r: -0.1,
            s_next: w[1].0,
            q_next: w[1].1,
            terminated: terminal && i + 2 == states.len(),
        })
        .collect()
}

/// With the trust frozen (η = 0, so U never moves) but different in every
/// state, the discounted shaping along any path telescopes:
/// `Σ_t γ^t F_t = λ(γ^T Φ̃(s_T) − Φ̃(s_0))`, whatever happens in between, so a
/// loop that returns to its start earns exactly what standing still would.
/// `shaping_gated` does not: on the loop s₁ → s₂ → s₁ it earns about
/// `λ(ω₁ − ω₂)(Φ₂ − Φ₁)` more.
#[test]
fn potential_gated_telescopes_and_shaping_gated_does_not() {
    let frozen = |m: Method| {
        let mut t = transfer();
        t.eta = 0.0;
        let mut l = fresh(m, hyper_with(&t));
        // U differs per (s, q): ω_T from about 0.99 down to about 0.0001.
        let u: Vec<f64> = (0..N_S * N_Q)
            .map(|i| 0.1 * i as f64 * i as f64 / 4.0)
            .collect();
        l.set_teacher_residuals(u.clone());
        (l, u)
    };
    let gamma: f64 = 0.9;
    let lambda = transfer().lambda_phi;
    let walk = [
        (1, 0),
        (2, 0),
        (1, 0),
        (2, 0),
        (3, 1),
        (1, 1),
        (3, 1),
        (0, 1),
        (2, 1),
    ];
    let (mut l, u) = frozen(Method::PotentialGated);
    let tilde = |s: usize, q: usize| gate(u[s * N_Q + q]) * phi(s, q);
    let mut sum = 0.0;
    for (t, tr) in path(&walk, false).iter().enumerate() {
        sum += gamma.powi(t as i32) * l.update(tr).r_ad;
    }
    let (s0, s_t) = (walk[0], walk[walk.len() - 1]);
    let steps = (walk.len() - 1) as i32;
    close(
        sum,
        lambda * (gamma.powi(steps) * tilde(s_t.0, s_t.1) - tilde(s0.0, s0.1)),
    );
    // A loop s₁ → s₂ → s₁ with γ = 1 in the bookkeeping: F₀ + F₁ with the
    // discount put back is λ(γ²Φ̃₁ − Φ̃₁); shaping_gated's differs from it.
    let lp = [(1, 0), (2, 0), (1, 0)];
    let loop_sum = |m: Method| {
        let (mut l, _) = frozen(m);
        let f: Vec<f64> = path(&lp, false).iter().map(|t| l.update(t).r_ad).collect();
        f[0] + gamma * f[1]
    };
    let want = lambda * (gamma * gamma - 1.0) * tilde(1, 0);
    close(loop_sum(Method::PotentialGated), want);
    let (w1, w2) = (gate(u[N_Q]), gate(u[2 * N_Q]));
    let (p1, p2) = (phi(1, 0), phi(2, 0));
    let shaping = loop_sum(Method::ShapingGated);
    // ω₁λ(γΦ₂ − Φ₁) + γω₂λ(γΦ₁ − Φ₂).
    close(
        shaping,
        lambda * (w1 * (gamma * p2 - p1) + gamma * w2 * (gamma * p1 - p2)),
    );
    assert!((shaping - want).abs() > 1e-3, "{shaping} vs {want}");
}

/// The terminating step pays back −λΦ̃(s,q) with the trust at (s,q), however
/// low the trust after it: Φ̃ = 0 after a terminating step, and a gate
/// closed at the goal no longer hides the payback (a completion bonus).
#[test]
fn the_terminating_step_pays_back_the_gated_potential() {
    let mut l = learner(Method::PotentialGated);
    let x = transfer();
    let n = N_S * N_Q;
    // The trust at (3, 1) is about 0.5; every other state's is about 0.
    let mut u = vec![1e6; n];
    u[3 * N_Q + 1] = x.theta;
    l.set_teacher_residuals(u);
    let t = Transition {
        s: 3,
        q: 1,
        a: 1,
        r: 100.0,
        s_next: 0,
        q_next: 2,
        terminated: true,
    };
    let step = l.update(&t);
    close(step.trust, 0.5);
    assert_eq!(step.trust_next, Some(0.0));
    close(step.r_ad, -x.lambda_phi * 0.5 * phi(3, 1));
    assert!(phi(3, 1).abs() > 1.0, "a potential worth paying back");
    // shaping_gated with the gate closed at the goal: no payback at all.
    let mut l = learner(Method::ShapingGated);
    l.set_teacher_residuals(vec![1e6; n]);
    assert!(l.update(&t).r_ad.abs() < 1e-12);
}

#[test]
fn pd_mapped_uses_the_state_mapped_teacher_policy() {
    let mut l = learner(Method::PdMapped);
    for t in transitions() {
        let e = basics(&l, &t);
        let g = g_pd_mapped(&l, &t, 2.0);
        let u = l.update(&t);
        close(u.g_pd, g);
        close(u.q_after, e.q0 + 0.3 * (e.delta + g));
        assert_eq!(u.chi, Some(CHI[t.s]));
    }
}

#[test]
fn cadent_mapped_is_algorithm_1_with_the_mapped_policy() {
    check_gated(Method::CadentMapped, 0.5, 2.0, None);
    check_gated(Method::CadentAdditiveMapped, 0.5, 2.0, None);
}

#[test]
fn cadent_is_algorithm_1() {
    check_gated(Method::Cadent, 0.5, 2.0, None);
}

#[test]
fn cadent_fixed_trust_uses_half() {
    check_gated(Method::CadentFixedTrust, 0.5, 2.0, Some(0.5));
}

#[test]
fn cadent_ad_only_drops_the_policy_term() {
    check_gated(Method::CadentAdOnly, 0.5, 0.0, None);
}

#[test]
fn cadent_pd_only_drops_the_automaton_term() {
    check_gated(Method::CadentPdOnly, 0.0, 2.0, None);
}

#[test]
fn updates_touch_only_the_visited_pair() {
    for &m in Method::ALL {
        let mut l = learner(m);
        let before = l.q.clone();
        let t = transitions()[0];
        l.update(&t);
        for s in 0..N_S {
            for q in 0..N_Q {
                for a in 0..N_A {
                    // no_automaton's table has one row per s: every q reads it.
                    let visited = if m.info().product {
                        (s, q, a) == (t.s, t.q, t.a)
                    } else {
                        (s, a) == (t.s, t.a)
                    };
                    if !visited {
                        assert_eq!(l.q.get(s, q, a), before.get(s, q, a), "{m}");
                    }
                }
            }
        }
    }
}

#[test]
fn trust_gate_is_a_decreasing_sigmoid_around_theta() {
    close(trust_gate(0.7, 3.0, 0.7), 0.5);
    assert!(trust_gate(0.0, 3.0, 0.7) > 0.88);
    assert!(trust_gate(5.0, 3.0, 0.7) < 1e-5);
    assert!(trust_gate(1.0, 3.0, 0.7) < trust_gate(0.9, 3.0, 0.7));
}

/// The gate lock (docs/METHODS.md §8): on a single pair with target 10
/// (k = 10, θ = 0.5, η = 0.1, α = 0.1, 20,000 visits), r_AD = 0.1 settles at
/// the target with ω ≈ 0.99, while r_AD = 1 grows to Q ≈ 2000 with ω ≈ 0.
/// `cadent_additive` cannot lock: it stays within r_AD of the target (AD's
/// fixed point is target + r_AD), and with the deviation volatility within 1%.
fn single_pair(m: Method, volatility: Volatility, r_ad_value: f64) -> (f64, f64) {
    let x = Transfer {
        lambda_ad: 1.0,
        lambda_pd: 0.0,
        eta: 0.1,
        k: 10.0,
        theta: 0.5,
        v_init: 0.0,
        tau_s: 1.0,
        w0: 0.0,
        rho: 1.0,
        fixed_trust: 0.5,
        beta: 0.8,
        psi: 0.6,
        upsilon: 0.9,
        lambda_phi: 0.7,
        volatility,
    };
    let h = Hyper {
        alpha: 0.1,
        gamma: 0.0,
        transfer: x,
    };
    let mut q_ad = vec![vec![0.0; 2]; 2];
    q_ad[0][1] = r_ad_value;
    let k = Arc::new(TeacherKnowledge {
        n_q: 2,
        n_actions: 1,
        q_ad,
        q_ad_count: vec![vec![1; 2]; 2],
        policy: vec![None, None],
        policy_count: vec![0, 0],
        potential: vec![None, None],
    });
    let mut l = Learner::new(m, h, 1, 2, 1, Some(k));
    let t = Transition {
        s: 0,
        q: 0,
        a: 0,
        r: 10.0,
        s_next: 0,
        q_next: 1,
        terminated: true,
    };
    let mut last = None;
    for _ in 0..20_000 {
        last = Some(l.update(&t));
    }
    let u = last.unwrap();
    (u.q_after, u.trust)
}

#[test]
fn single_pair_gate_lock() {
    use Method::{CadentAdOnly, CadentAdditive};
    use Volatility::{Abs, Deviation};
    let (q, w) = single_pair(CadentAdOnly, Abs, 0.1);
    assert!((q - 10.0).abs() < 0.2, "settles near the target: {q}");
    assert!(w > 0.98, "trust ≈ 0.99: {w}");
    let (q, w) = single_pair(CadentAdOnly, Abs, 1.0);
    assert!((1900.0..2100.0).contains(&q), "grows without bound: {q}");
    assert!(w < 1e-15, "gate collapsed: {w}");
    let (q, _) = single_pair(CadentAdOnly, Abs, 5.0);
    assert!((9_500.0..10_500.0).contains(&q), "r_AD = 5: {q}");

    // cadent_additive: within r_AD of the target (abs), within 1% (deviation).
    for r_ad in [0.1, 1.0, 5.0] {
        let (q, _) = single_pair(CadentAdditive, Abs, r_ad);
        assert!(
            (10.0..=10.0 + r_ad + 1e-9).contains(&q),
            "abs, r_AD = {r_ad}: {q}"
        );
        let (q, w) = single_pair(CadentAdditive, Deviation, r_ad);
        assert!((q - 10.0).abs() < 0.1, "deviation, r_AD = {r_ad}: {q}");
        assert!(
            w > 0.99,
            "deviation: the gate trusts the settled student: {w}"
        );
    }
    // The values docs/METHODS.md quotes.
    let (q, _) = single_pair(CadentAdditive, Abs, 1.0);
    assert!((q - 10.99).abs() < 0.01, "{q}");
    let (q, _) = single_pair(CadentAdditive, Abs, 5.0);
    assert!((q - 15.0).abs() < 0.01, "{q}");
    let (q, _) = single_pair(CadentAdditive, Deviation, 1.0);
    assert!((q - 10.01).abs() < 0.005, "{q}");
    let (q, _) = single_pair(CadentAdditive, Deviation, 5.0);
    assert!((q - 10.03).abs() < 0.005, "{q}");
}
#[test]
fn per_method_transfer_tables_override_the_shared_values() {
    let sets = [
        "transfer.cadent.theta=42".to_string(),
        "transfer.pd.lambda_pd=0.25".to_string(),
    ];
    let cfg = cadent::EnvConfig::load("dungeon_quest", &sets).unwrap();
    let plain = cadent::EnvConfig::load("dungeon_quest", &[]).unwrap();
    let (t, p) = (&cfg.file.transfer, &plain.file.transfer);
    assert_eq!(t.for_method(Method::Cadent).theta, 42.0);
    assert_eq!(
        t.for_method(Method::CadentPdOnly).theta,
        42.0,
        "ablations share cadent's table"
    );
    assert_eq!(
        t.for_method(Method::Ad),
        p.for_method(Method::Ad),
        "other methods unchanged"
    );
    assert_eq!(t.for_method(Method::Pd).lambda_pd, 0.25);
    assert_eq!(
        t.for_method(Method::Cadent).lambda_pd,
        p.for_method(Method::Cadent).lambda_pd,
        "only the keys set change"
    );
    assert_eq!(t.for_method(Method::NoTransfer), t.base);
    let e =
        cadent::EnvConfig::load("dungeon_quest", &["transfer.cadent.eta=0".into()]).unwrap_err();
    assert!(e.to_string().contains("transfer.cadent.eta"), "{e}");
}
