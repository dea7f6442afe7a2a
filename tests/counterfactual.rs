//! Counterfactual experience (CRM, docs/METHODS.md §10) on a tiny
//! automaton: how many counterfactual updates one step makes, their
//! automaton states, rewards and endings, and that `crm` learns them.

use cadent::config::Rewards;
use cadent::dfa::{Dfa, DfaSpec};
use cadent::env::Labels;
use cadent::learn::counterfactual::{automaton_reward, transitions};
use cadent::learn::Transition;

/// `a -x-> b -y-> c -w-> done`, `z` into the rejecting `dead` from a, b, c.
fn dfa() -> Dfa {
    let spec: DfaSpec = toml::from_str(
        r#"
        states = ["a", "b", "c", "done", "dead"]
        initial = "a"
        accepting = ["done"]
        rejecting = ["dead"]
        transitions = [
          { from = "a", label = "x", to = "b" },
          { from = "b", label = "y", to = "c" },
          { from = "c", label = "w", to = "done" },
          { from = "a", label = "z", to = "dead" },
          { from = "b", label = "z", to = "dead" },
          { from = "c", label = "z", to = "dead" },
        ]"#,
    )
    .unwrap();
    let labels: Vec<String> = ["x", "y", "w", "z"].iter().map(|s| s.to_string()).collect();
    Dfa::from_spec(&spec, &labels, "test").unwrap()
}

const REWARDS: Rewards = Rewards {
    step: -0.1,
    subgoal: 1.0,
    completion: 100.0,
    failure: -5.0,
};

fn labels(ids: &[usize]) -> Labels {
    let mut l = Labels::new();
    for &i in ids {
        l.push(i);
    }
    l
}

fn real(q: usize, q_next: usize, r: f64, terminated: bool) -> Transition {
    Transition {
        s: 4,
        q,
        a: 1,
        r,
        s_next: 7,
        q_next,
        terminated,
    }
}

const A: usize = 0;
const B: usize = 1;
const C: usize = 2;
const DONE: usize = 3;
const DEAD: usize = 4;
const X: usize = 0;
const Y: usize = 1;
const W: usize = 2;
const Z: usize = 3;

#[test]
fn automaton_reward_counts_each_move() {
    let d = dfa();
    assert_eq!(automaton_reward(&d, &REWARDS, A, &labels(&[X])), (B, 1.0));
    assert_eq!(automaton_reward(&d, &REWARDS, A, &labels(&[Y])), (A, 0.0));
    assert_eq!(
        automaton_reward(&d, &REWARDS, A, &labels(&[X, Y, W])),
        (DONE, 102.0)
    );
    assert_eq!(
        automaton_reward(&d, &REWARDS, B, &labels(&[Z])),
        (DEAD, -5.0)
    );
}

#[test]
fn one_counterfactual_per_other_non_terminal_state_with_its_reward_and_ending() {
    let d = dfa();
    // Real: a -x-> b, r = step + subgoal. Counterfactuals for b and c (not a,
    // not the terminal done and dead), in increasing order.
    let t = real(A, B, -0.1 + 1.0, false);
    let l = labels(&[X]);
    let cf: Vec<Transition> = transitions(&d, &REWARDS, &t, &l).collect();
    assert_eq!(cf.len(), 2);
    assert_eq!((cf[0].q, cf[0].q_next), (B, B), "x is a self-loop in b");
    assert!(
        (cf[0].r - -0.1).abs() < 1e-12,
        "no automaton reward: {}",
        cf[0].r
    );
    assert_eq!((cf[1].q, cf[1].q_next), (C, C));
    for c in &cf {
        assert!(!c.terminated);
        assert_eq!((c.s, c.a, c.s_next), (t.s, t.a, t.s_next));
    }

    // Real completion c -w-> done (terminated by the automaton): in a and b
    // the step would not have ended, and pays only the step cost.
    let t = real(C, DONE, -0.1 + 100.0, true);
    let l = labels(&[W]);
    let cf: Vec<Transition> = transitions(&d, &REWARDS, &t, &l).collect();
    assert_eq!(cf.iter().map(|c| c.q).collect::<Vec<_>>(), [A, B]);
    for c in &cf {
        assert_eq!(c.q_next, c.q);
        assert!(!c.terminated, "the automaton ended the real episode only");
        assert!((c.r - -0.1).abs() < 1e-12, "{}", c.r);
    }

    // Real z in b (failure, terminated): a and c fail too, with the failure reward.
    let t = real(B, DEAD, -0.1 - 5.0, true);
    let cf: Vec<Transition> = transitions(&d, &REWARDS, &t, &labels(&[Z])).collect();
    assert_eq!(
        cf.iter().map(|c| (c.q, c.q_next)).collect::<Vec<_>>(),
        [(A, DEAD), (C, DEAD)]
    );
    for c in &cf {
        assert!(c.terminated);
        assert!((c.r - (-0.1 - 5.0)).abs() < 1e-12);
    }

    // An ending that is not the automaton's (an empty battery, no label):
    // it applies to every counterfactual as it happened.
    let t = real(B, B, -0.1, true);
    let cf: Vec<Transition> = transitions(&d, &REWARDS, &t, &labels(&[])).collect();
    assert_eq!(cf.iter().map(|c| c.q).collect::<Vec<_>>(), [A, C]);
    assert!(cf.iter().all(|c| c.terminated && c.r == -0.1));

    // Two moves in one step from a (x then y): from b only y moves.
    let t = real(A, C, -0.1 + 2.0, false);
    let cf: Vec<Transition> = transitions(&d, &REWARDS, &t, &labels(&[X, Y])).collect();
    assert_eq!(
        cf.iter().map(|c| (c.q, c.q_next)).collect::<Vec<_>>(),
        [(B, C), (C, C)]
    );
    assert!((cf[0].r - 0.9).abs() < 1e-12, "{}", cf[0].r);
    assert!((cf[1].r - -0.1).abs() < 1e-12, "{}", cf[1].r);
}

/// A corridor 0..6 (left, right, stay) whose labels depend on the position
/// only: `a` on cell 2, `b` on cell 5, every time. The reward follows the
/// task: +1 the first time `a` is seen, +10 (terminates) at `b` after `a`.
/// The tabular state is the position alone; whether `a` was seen lives in
/// the automaton (`start -a-> got_a -b-> done`), so counterfactual
/// experience is exact here and shares every step between the two
/// automaton states.
mod corridor {
    use cadent::env::{Env, EnvSpec, Labels, Obs, ObsDim, Scene, Step, Variant};
    use cadent::EnvError;

    pub const LEN: usize = 6;
    pub const MAX_STEPS: usize = 30;

    pub struct Corridor {
        spec: EnvSpec,
        pos: usize,
        seen_a: bool,
        t: usize,
    }

    /// (pos, seen_a, action) → (pos', seen_a', reward, terminated, labels).
    pub fn model(pos: usize, seen_a: bool, a: usize) -> (usize, bool, f64, bool, Vec<usize>) {
        let p = match a {
            0 => pos.saturating_sub(1),
            1 => (pos + 1).min(LEN - 1),
            _ => pos,
        };
        let (mut r, mut labels, mut seen, mut term) = (-0.1, vec![], seen_a, false);
        if p == 2 {
            labels.push(0);
            if !seen {
                seen = true;
                r += 1.0;
            }
        }
        if p == 5 {
            labels.push(1);
            if seen {
                r += 10.0;
                term = true;
            }
        }
        (p, seen, r, term, labels)
    }

    impl Corridor {
        pub fn new() -> Self {
            Corridor {
                spec: EnvSpec {
                    name: "corridor".into(),
                    variant: Variant::Target,
                    actions: vec!["left".into(), "right".into(), "stay".into()],
                    labels: vec!["a".into(), "b".into()],
                    obs: vec![ObsDim::new("x", 0.0, (LEN - 1) as f64, "cell")],
                    n_states: LEN,
                    max_steps: MAX_STEPS,
                    random_start: false,
                    return_bounds: (-0.1 * MAX_STEPS as f64, 11.0),
                    size: "6x1".into(),
                },
                pos: 0,
                seen_a: false,
                t: 0,
            }
        }
    }

    impl Env for Corridor {
        fn spec(&self) -> &EnvSpec {
            &self.spec
        }
        fn reset(&mut self, _seed: u64) -> Obs {
            (self.pos, self.seen_a, self.t) = (0, false, 0);
            Obs::from_slice(&[0.0])
        }
        fn step(&mut self, a: usize) -> Result<Step, EnvError> {
            self.spec.check_action(a)?;
            let (p, seen, r, term, ls) = model(self.pos, self.seen_a, a);
            (self.pos, self.seen_a) = (p, seen);
            self.t += 1;
            let mut labels = Labels::new();
            for l in ls {
                labels.push(l);
            }
            Ok(Step {
                obs: Obs::from_slice(&[p as f64]),
                reward: r,
                terminated: term,
                truncated: !term && self.t >= MAX_STEPS,
                labels,
            })
        }
        fn state_index(&self, obs: &Obs) -> Result<usize, EnvError> {
            Ok(obs[0] as usize)
        }
        fn scene(&self) -> Scene {
            Scene::default()
        }
    }
}

fn corridor_dfa() -> Dfa {
    let spec: DfaSpec = toml::from_str(
        r#"
        states = ["start", "got_a", "done"]
        initial = "start"
        accepting = ["done"]
        rejecting = []
        transitions = [
          { from = "start", label = "a", to = "got_a" },
          { from = "got_a", label = "b", to = "done" },
        ]"#,
    )
    .unwrap();
    Dfa::from_spec(&spec, &["a".to_string(), "b".to_string()], "test").unwrap()
}

/// Value iteration on (position, automaton state): `a` seen iff q = got_a.
fn corridor_values(d: &Dfa) -> cadent::learn::QTable {
    use corridor::{model, LEN};
    let mut q = cadent::learn::QTable::new(LEN, d.n_states(), 3, 0.0);
    for _ in 0..500 {
        let prev = q.clone();
        for pos in 0..LEN {
            for dq in 0..2 {
                for a in 0..3 {
                    let (p, _, r, term, ls) = model(pos, dq == 1, a);
                    let q2 = d.advance(dq, &labels(&ls));
                    let v = if term { 0.0 } else { prev.max(p, q2) };
                    q.set(pos, dq, a, r + 0.9 * v);
                }
            }
        }
    }
    q
}

/// Mean and largest |Q − Q*| over the product states the task can reach:
/// cells 0–1 before `a` (cell 2 emits it), cells 0–4 after (cell 5 ends the
/// episode). Counterfactual updates also reach (3–4, start), whose
/// successor (5, start) no agent ever acts in, so those never converge.
fn error_to(l: &cadent::learn::Learner, vi: &cadent::learn::QTable) -> (f64, f64) {
    let (mut sum, mut max, mut n) = (0.0, 0.0f64, 0.0);
    let reachable = (0..2).map(|p| (p, 0)).chain((0..5).map(|p| (p, 1)));
    for (pos, q) in reachable {
        for a in 0..3 {
            let e = (l.q.get(pos, q, a) - vi.get(pos, q, a)).abs();
            sum += e;
            max = max.max(e);
            n += 1.0;
        }
    }
    (sum / n, max)
}

#[test]
fn crm_learns_both_automaton_states_from_one_stream_of_experience() {
    use cadent::config::{Learning, Transfer};
    use cadent::learn::episode::learn_episode;
    use cadent::learn::{Hyper, Learner, Method};
    use rand::SeedableRng;
    let d = corridor_dfa();
    let vi = corridor_values(&d);
    let file = cadent::EnvConfig::load("dungeon_quest", &[]).unwrap().file;
    let h = Hyper::new(
        &Learning {
            alpha: 0.5,
            gamma: 0.9,
            ..file.learning
        },
        &Transfer {
            ..file.transfer.base
        },
    );
    let rewards = Rewards {
        step: -0.1,
        subgoal: 1.0,
        completion: 10.0,
        failure: 0.0,
    };
    let mut errors = Vec::new();
    for m in [Method::NoTransfer, Method::Crm] {
        let mut l = Learner::new(m, h, corridor::LEN, d.n_states(), 3, None);
        if m == Method::Crm {
            l.set_counterfactual(Some(rewards));
        }
        let mut env = corridor::Corridor::new();
        // ε = 1: both methods take exactly the same actions, so the only
        // difference is what they learn from them.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let mut at = Vec::new();
        for ep in 0..3000 {
            learn_episode(&mut env, &d, &mut l, 1.0, ep, &mut rng, |_, _, _| {}).unwrap();
            if ep == 19 {
                at.push(error_to(&l, &vi));
            }
        }
        at.push(error_to(&l, &vi));
        errors.push(at);
    }
    let (plain, crm) = (&errors[0], &errors[1]);
    assert!(
        crm[0].0 < 0.5 * plain[0].0,
        "after 20 episodes CRM is much closer to Q*: mean error {} vs {}",
        crm[0].0,
        plain[0].0
    );
    assert!(
        crm[1].1 < 1e-6,
        "CRM converges to value iteration: {:?}",
        crm[1]
    );
}
