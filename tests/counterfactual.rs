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
