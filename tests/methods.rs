//! Every method's update equals its formula (docs/METHODS.md §4–5) on
//! hand-made transitions, and Algorithm 1's documented behaviour (the gate
//! lock, docs/METHODS.md §8) is reproduced.

use cadent::config::{Learning, Transfer};
use cadent::learn::update::trust_gate;
use cadent::learn::{Hyper, Learner, Method, TeacherKnowledge, Transition};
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
        volatility: Volatility::Abs,
    }
}

fn hyper() -> Hyper {
    Hyper::new(
        &Learning {
            alpha: 0.3,
            gamma: 0.9,
            epsilon_start: 1.0,
            epsilon_end: 0.1,
            epsilon_decay_episodes: 10,
            episodes: 10,
        },
        &transfer(),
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

/// A learner whose table holds distinct, known values.
fn learner(m: Method) -> Learner {
    let mut l = Learner::new(m, hyper(), N_S, N_Q, N_A, Some(teacher()));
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
    match &teacher().policy[t.q] {
        Some(p) => lambda * (p[t.a] - softmax(l.q.row(t.s, t.q), transfer().tau_s)[t.a]),
        None => 0.0,
    }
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
    let mut l = Learner::new(m, h, N_S, N_Q, N_A, Some(teacher()));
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
            let dq = if m == Method::CadentAdditive {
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
                    if (s, q, a) != (t.s, t.q, t.a) {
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
