//! Learning on a small hand-made product MDP: Q-learning's table and greedy
//! policy match value iteration; a recorded trace replays to the same table;
//! teacher distillation follows eqs. 3–4.

use cadent::config::{Learning, Transfer};
use cadent::dfa::{Dfa, DfaSpec, TransitionSpec};
use cadent::env::{Env, EnvSpec, Labels, Obs, ObsDim, Scene, Step, Variant};
use cadent::learn::episode::{greedy_episode, learn_episode};
use cadent::learn::mapped::MappedTeacher;
use cadent::learn::student::TraceRecord;
use cadent::learn::{Hyper, Learner, Method, QTable, TeacherKnowledge};
use cadent::EnvError;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeSet;
use std::sync::Arc;

const LEN: usize = 6;
const KEY: usize = 3;
const DOOR: usize = 5;
const MAX_STEPS: usize = 40;

/// A corridor 0..LEN: actions left/right/stay; the key at KEY (+1, label
/// `key`), the door at DOOR opens with the key (+10, label `door`, terminates).
struct KeyDoor {
    spec: EnvSpec,
    pos: usize,
    key: bool,
    t: usize,
    done: bool,
}

/// The model: (pos, key, action) → (pos', key', reward, terminated, labels).
fn model(pos: usize, key: bool, a: usize) -> (usize, bool, f64, bool, Vec<usize>) {
    let p = match a {
        0 => pos.saturating_sub(1),
        1 => (pos + 1).min(LEN - 1),
        _ => pos,
    };
    let mut r = -0.1;
    let mut labels = vec![];
    let mut k = key;
    let mut term = false;
    if p == KEY && !key {
        k = true;
        r += 1.0;
        labels.push(0);
    }
    if p == DOOR && k {
        r += 10.0;
        term = true;
        labels.push(1);
    }
    (p, k, r, term, labels)
}

impl KeyDoor {
    fn new() -> Self {
        KeyDoor {
            spec: EnvSpec {
                name: "keydoor".into(),
                variant: Variant::Target,
                actions: vec!["left".into(), "right".into(), "stay".into()],
                labels: vec!["key".into(), "door".into()],
                obs: vec![
                    ObsDim::new("x", 0.0, (LEN - 1) as f64, "cell"),
                    ObsDim::new("key", 0.0, 1.0, ""),
                ],
                n_states: LEN * 2,
                max_steps: MAX_STEPS,
                random_start: false,
                return_bounds: (-0.1 * MAX_STEPS as f64, 11.0),
                size: "6x1".into(),
            },
            pos: 0,
            key: false,
            t: 0,
            done: true,
        }
    }
    fn obs(&self) -> Obs {
        Obs::from_slice(&[self.pos as f64, self.key as u8 as f64])
    }
}

impl Env for KeyDoor {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset(&mut self, _seed: u64) -> Obs {
        self.pos = 0;
        self.key = false;
        self.t = 0;
        self.done = false;
        self.obs()
    }
    fn step(&mut self, a: usize) -> Result<Step, EnvError> {
        self.spec.check_action(a)?;
        if self.done {
            return Err(EnvError::EpisodeOver);
        }
        let (p, k, r, term, ls) = model(self.pos, self.key, a);
        self.pos = p;
        self.key = k;
        self.t += 1;
        let mut labels = Labels::new();
        for l in ls {
            labels.push(l);
        }
        let truncated = !term && self.t >= MAX_STEPS;
        self.done = term || truncated;
        Ok(Step {
            obs: self.obs(),
            reward: r,
            terminated: term,
            truncated,
            labels,
        })
    }
    fn state_index(&self, obs: &Obs) -> Result<usize, EnvError> {
        Ok(obs[0] as usize * 2 + obs[1] as usize)
    }
    fn scene(&self) -> Scene {
        Scene::default()
    }
}

fn dfa() -> Dfa {
    let t = |f: &str, l: &str, to: &str| TransitionSpec {
        from: f.into(),
        label: l.into(),
        to: to.into(),
    };
    Dfa::from_spec(
        &DfaSpec {
            states: vec!["start".into(), "has_key".into(), "done".into()],
            initial: "start".into(),
            accepting: vec!["done".into()],
            rejecting: vec![],
            transitions: vec![t("start", "key", "has_key"), t("has_key", "door", "done")],
        },
        &["key".to_string(), "door".to_string()],
        "test",
    )
    .unwrap()
}

const GAMMA: f64 = 0.9;

fn hyper(alpha: f64) -> Hyper {
    Hyper::new(
        &Learning {
            alpha,
            gamma: GAMMA,
            epsilon_start: 1.0,
            epsilon_end: 1.0,
            epsilon_decay_episodes: 0,
            episodes: 1,
            eval_every: 0,
            eval_episodes: 1,
            counterfactual: false,
        },
        &Transfer {
            lambda_ad: 0.1,
            lambda_pd: 0.5,
            eta: 0.1,
            k: 2.0,
            theta: 1.0,
            v_init: 0.0,
            tau_s: 1.0,
            w0: 0.5,
            rho: 0.99,
            fixed_trust: 0.5,
            beta: 0.8,
            psi: 0.6,
            upsilon: 0.9,
            lambda_phi: 0.7,
            volatility: cadent::method::Volatility::Abs,
        },
    )
}

/// Value iteration on the product MDP (s, q) with the env model and the DFA.
fn value_iteration(d: &Dfa) -> QTable {
    let mut q = QTable::new(LEN * 2, d.n_states(), 3, 0.0);
    for _ in 0..2000 {
        let prev = q.clone();
        for pos in 0..LEN {
            for key in [false, true] {
                let s = pos * 2 + key as usize;
                for dq in 0..d.n_states() {
                    for a in 0..3 {
                        let (p, k, r, term, ls) = model(pos, key, a);
                        let mut labels = Labels::new();
                        for l in ls {
                            labels.push(l);
                        }
                        let q2 = d.advance(dq, &labels);
                        let v = if term {
                            0.0
                        } else {
                            prev.max(p * 2 + k as usize, q2)
                        };
                        q.set(s, dq, a, r + GAMMA * v);
                    }
                }
            }
        }
    }
    q
}

/// Product states reachable from the start with their consistent DFA state.
fn reachable() -> Vec<(usize, usize)> {
    let mut out = vec![];
    for pos in 0..KEY {
        out.push((pos * 2, 0));
    }
    for pos in 0..DOOR {
        out.push((pos * 2 + 1, 1));
    }
    out
}

#[test]
fn q_learning_matches_value_iteration() {
    let d = dfa();
    let vi = value_iteration(&d);
    let mut env = KeyDoor::new();
    let mut l = Learner::new(
        Method::NoTransfer,
        hyper(0.5),
        LEN * 2,
        d.n_states(),
        3,
        None,
    );
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for ep in 0..4000 {
        learn_episode(&mut env, &d, &mut l, 1.0, ep, &mut rng, |_, _, _| {}).unwrap();
    }
    for (s, q) in reachable() {
        for a in 0..3 {
            let (got, want) = (l.q.get(s, q, a), vi.get(s, q, a));
            assert!(
                (got - want).abs() < 1e-6,
                "Q({s},{q},{a}) = {got}, VI {want}"
            );
        }
        let best = |t: &QTable| {
            (0..3)
                .max_by(|&x, &y| t.get(s, q, x).total_cmp(&t.get(s, q, y)))
                .unwrap()
        };
        assert_eq!(best(&l.q), best(&vi), "greedy action differs at ({s},{q})");
    }
    // The greedy policy completes the task in the optimal number of steps.
    let st = greedy_episode(&mut env, &d, &l.q, 0, &mut rng, |_, _, _, _| {}).unwrap();
    assert!(st.success);
    assert_eq!(st.steps, DOOR as u64);
}

fn knowledge() -> Arc<TeacherKnowledge> {
    let d = dfa();
    let vi = value_iteration(&d);
    let mut trans = BTreeSet::new();
    trans.insert((4, 0, 1, 1)); // pos 2 → key
    trans.insert((8, 1, 1, 2)); // pos 4 with key → door
    let visited: BTreeSet<(usize, usize)> = reachable().into_iter().collect();
    Arc::new(TeacherKnowledge::distil(&vi, &trans, &visited, 2.0))
}

#[test]
fn distillation_follows_equations_3_and_4() {
    let d = dfa();
    let vi = value_iteration(&d);
    let k = knowledge();
    assert_eq!(k.q_ad(0, 1), vi.get(4, 0, 1));
    assert_eq!(k.q_ad_count[0][1], 1);
    assert_eq!(k.q_ad(1, 2), vi.get(8, 1, 1));
    assert_eq!(k.q_ad(0, 2), 0.0, "unseen transition gives 0");
    // π_T(·|q=0) is the mean of softmax(Q/τ) over the states visited in q = 0.
    let states: Vec<usize> = reachable()
        .into_iter()
        .filter(|&(_, q)| q == 0)
        .map(|(s, _)| s)
        .collect();
    let mut mean = [0.0; 3];
    for &s in &states {
        let row = vi.row(s, 0);
        let z: f64 = row.iter().map(|v| (v / 2.0).exp()).sum();
        for a in 0..3 {
            mean[a] += (row[a] / 2.0).exp() / z / states.len() as f64;
        }
    }
    let p = k.policy(0).unwrap();
    for a in 0..3 {
        assert!((p[a] - mean[a]).abs() < 1e-12);
    }
    assert!(
        k.policy(2).is_none(),
        "the accepting state is never visited before acting"
    );
    // Φ(q) is the mean greedy value max_a Q_T(s, a) over the same states.
    let phi = states.iter().map(|&s| vi.max(s, 0)).sum::<f64>() / states.len() as f64;
    assert!((k.potential(0) - phi).abs() < 1e-12);
    assert_eq!(k.potential[2], None, "outside the domain");
    assert_eq!(k.potential(2), 0.0);
}

#[test]
fn trace_replays_to_the_same_q_table() {
    let d = dfa();
    for &m in Method::ALL {
        let mut env = KeyDoor::new();
        let h = hyper(0.2);
        let mapped = Arc::new(MappedTeacher::synthetic(LEN * 2, d.n_states(), 3));
        let mut l = Learner::with_mapped(
            m,
            h,
            LEN * 2,
            d.n_states(),
            3,
            Some(knowledge()),
            Some(mapped.clone()),
        );
        if m.info().counterfactual {
            l.set_counterfactual(Some(cadent::config::Rewards {
                step: -0.1,
                subgoal: 1.0,
                completion: 10.0,
                failure: 0.0,
            }));
        }
        let start = l.q.clone();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut trace = vec![];
        for ep in 0..30 {
            learn_episode(&mut env, &d, &mut l, 0.5, ep, &mut rng, |t, tr, u| {
                let line = serde_json::to_string(&TraceRecord::new(m, 0, ep, t, tr, u)).unwrap();
                trace.push(line);
            })
            .unwrap();
        }
        // Replay from the JSON lines alone (q_reuse from its documented
        // start, β·Q_T(χ(s), q, a)).
        let mut q = if m == Method::QReuse {
            let v = mapped
                .values()
                .iter()
                .map(|x| h.transfer.beta * x)
                .collect();
            QTable::from_values(LEN * 2, d.n_states(), 3, v)
        } else if !m.info().product {
            // no_automaton: one row per s, read with any q.
            QTable::ignoring_q(LEN * 2, 3)
        } else {
            QTable::new(LEN * 2, d.n_states(), 3, 0.0)
        };
        assert_eq!(q, start, "{m}: the documented start");
        let mut vol = vec![h.transfer.v_init; LEN * 2 * d.n_states() * 3];
        let mut residual = vec![h.transfer.v_init; LEN * 2 * d.n_states()];
        let mut counterfactual = 0;
        for line in &trace {
            let r: TraceRecord = serde_json::from_str(line).unwrap();
            counterfactual += r.counterfactual as usize;
            assert_eq!(r.q_before, q.get(r.s, r.q, r.a), "{m}: q_before");
            let max_next = if r.terminated {
                0.0
            } else {
                q.max(r.s_next, r.q_next)
            };
            assert_eq!(r.max_next_q, max_next, "{m}: max_next_q");
            let delta = r.r + h.gamma * max_next - r.q_before;
            if matches!(
                m.info().gate,
                cadent::method::Gate::Volatility | cadent::method::Gate::Fixed
            ) {
                assert_eq!(r.td_error, delta, "{m}: td_error");
                let i = (r.s * d.n_states() + r.q) * 3 + r.a;
                vol[i] = (1.0 - h.transfer.eta) * vol[i] + h.transfer.eta * delta.abs();
                assert_eq!(r.volatility, Some(vol[i]), "{m}: volatility");
                let w = if m == Method::CadentFixedTrust {
                    0.5
                } else {
                    1.0 / (1.0 + (h.transfer.k * (vol[i] - h.transfer.theta)).exp())
                };
                assert_eq!(r.trust, w, "{m}: trust");
                let own = if !m.info().td_gated { delta } else { w * delta };
                assert_eq!(
                    r.delta_q,
                    own + (1.0 - w) * (r.r_ad + r.g_pd),
                    "{m}: delta_q"
                );
            } else if m == Method::AdPotential {
                // The shaping term is logged as r_ad, the TD error on the shaped reward.
                let shaped = r.r + r.r_ad + h.gamma * max_next - r.q_before;
                assert_eq!(r.td_error, shaped, "{m}: shaped td_error");
                assert_eq!(r.delta_q, r.td_error, "{m}: delta_q");
            } else if matches!(
                m,
                Method::PotentialMapped | Method::PotentialGated | Method::ShapingGated
            ) {
                // Φ(s,q) = max_a Q_T(χ(s),q,a), logged; the shaping λ_Φ(γΦ' − Φ),
                // its difference scaled by ω_T = σ(−k(U − θ)) for
                // shaping_gated; with the gated potential Φ̃ = ω_T·Φ for
                // potential_gated (ω_T(s,q) before U's update, ω_T(s',q') after).
                assert_eq!(r.phi, Some(mapped.potential(r.s, r.q)), "{m}: phi");
                let next = if r.terminated {
                    0.0
                } else {
                    mapped.potential(r.s_next, r.q_next)
                };
                assert_eq!(r.phi_next, Some(next), "{m}: phi_next");
                let p = mapped.potential(r.s, r.q);
                let step = h.gamma * next - p;
                let gate = |u: f64| 1.0 / (1.0 + (h.transfer.k * (u - h.transfer.theta)).exp());
                let i = r.s * d.n_states() + r.q;
                let before = residual[i];
                if m != Method::PotentialMapped {
                    residual[i] =
                        (1.0 - h.transfer.eta) * residual[i] + h.transfer.eta * (r.r + step).abs();
                    assert_eq!(r.teacher_residual, Some(residual[i]), "{m}: U");
                }
                if m == Method::PotentialGated {
                    let w = gate(before);
                    let w_next = if r.terminated {
                        0.0
                    } else {
                        gate(residual[r.s_next * d.n_states() + r.q_next])
                    };
                    assert_eq!(r.trust, w, "{m}: trust");
                    assert_eq!(r.trust_next, Some(w_next), "{m}: trust at s'");
                    assert_eq!(
                        r.r_ad,
                        h.transfer.lambda_phi * (h.gamma * w_next * next - w * p),
                        "{m}: shaping"
                    );
                } else {
                    let w = if m == Method::ShapingGated {
                        gate(residual[i])
                    } else {
                        1.0
                    };
                    assert_eq!(r.trust, w, "{m}: trust");
                    assert_eq!(r.r_ad, w * (h.transfer.lambda_phi * step), "{m}: shaping");
                }
                let shaped = r.r + r.r_ad + h.gamma * max_next - r.q_before;
                assert_eq!(r.td_error, shaped, "{m}: shaped td_error");
            } else if matches!(
                m,
                Method::NoTransfer | Method::Crm | Method::QReuse | Method::PolicyReuse
            ) {
                assert_eq!(r.td_error, r.r + h.gamma * max_next - r.q_before, "{m}");
                assert_eq!(r.delta_q, r.td_error, "{m}: delta_q");
            }
            if m.info().uses_mapping() {
                assert_eq!(r.chi, Some(mapped.chi(r.s)), "{m}: chi");
            }
            assert_eq!(r.q_after, r.q_before + h.alpha * r.delta_q, "{m}: q_after");
            q.set(r.s, r.q, r.a, r.q_after);
        }
        assert_eq!(q, l.q, "{m}: replayed table differs");
        if m == Method::Crm {
            // Every real step of the corridor has one other non-terminal
            // automaton state (start or has_key) to learn counterfactually.
            assert_eq!(counterfactual * 2, trace.len(), "{m}: one per step");
        } else {
            assert_eq!(counterfactual, 0, "{m}");
        }
    }
}
