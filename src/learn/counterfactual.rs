//! Counterfactual experience on the product MDP (CRM: Toro Icarte,
//! Klassen, Valenzano & McIlraith, "Reward Machines: Exploiting Reward
//! Function Structure in Reinforcement Learning", JAIR 2022;
//! `docs/METHODS.md` §10).
//!
//! The automaton is known, so one real transition `(s, a, s', labels)` says
//! what would have happened in every other automaton state `q̃`: the DFA
//! would have gone to `q̃' = δ*(q̃, labels)`, and the reward would have been
//! the real one with the automaton's part replaced. The automaton's part
//! of a step's reward ([`automaton_reward`]) is what the environment file's
//! `[rewards]` gives for the DFA's moves in that step: `completion` for a
//! move into an accepting state, `failure` into a rejecting one, `subgoal`
//! for any other move to a new state. The rest of the real reward (the step
//! cost, and any reward the automaton does not define, e.g. Blind
//! Craftsman's second piece of wood carried) is kept as it happened:
//!
//! `r̃ = r − R(q → q') + R(q̃ → q̃')`, so `r̃ = r` for `q̃ = q`.
//!
//! A counterfactual step terminates when `q̃'` is accepting or rejecting;
//! an ending that is not the automaton's (the step limit, an empty battery)
//! applies as it happened. Counterfactual updates are made for every
//! non-terminal `q̃ ≠ q`, in increasing order, after the real update, each
//! with the same update rule as the real one.

use crate::dfa::Dfa;
use crate::env::context::Rewards;
use crate::learn::update::Transition;
use crate::spaces::Labels;

/// The state the DFA reaches from `q` on `labels` (in order), and the
/// automaton's part of the step's reward under `rewards`.
#[inline]
pub fn automaton_reward(
    dfa: &Dfa,
    rewards: &Rewards,
    mut q: usize,
    labels: &Labels,
) -> (usize, f64) {
    let mut r = 0.0;
    for l in labels.iter() {
        let next = dfa.next(q, l);
        if next != q {
            r += if dfa.is_accepting(next) {
                rewards.completion
            } else if dfa.is_rejecting(next) {
                rewards.failure
            } else {
                rewards.subgoal
            };
        }
        q = next;
    }
    (q, r)
}

/// Whether `q` ends an episode (accepting or rejecting).
#[inline(always)]
pub fn is_terminal(dfa: &Dfa, q: usize) -> bool {
    dfa.is_accepting(q) || dfa.is_rejecting(q)
}

/// The counterfactual transitions of the real transition `real` made with
/// `labels`: one for every non-terminal automaton state other than `real.q`,
/// in increasing order.
pub fn transitions<'a>(
    dfa: &'a Dfa,
    rewards: &'a Rewards,
    real: &'a Transition,
    labels: &'a Labels,
) -> impl Iterator<Item = Transition> + 'a {
    let (_, r_real) = automaton_reward(dfa, rewards, real.q, labels);
    let base = real.r - r_real;
    // Did the automaton end the real episode?
    let automaton_ended = real.terminated && is_terminal(dfa, real.q_next);
    (0..dfa.n_states())
        .filter(move |&q| q != real.q && !is_terminal(dfa, q))
        .map(move |q| {
            let (q_next, r) = automaton_reward(dfa, rewards, q, labels);
            let ends = is_terminal(dfa, q_next);
            Transition {
                q,
                r: base + r,
                q_next,
                terminated: ends || (real.terminated && !automaton_ended),
                ..*real
            }
        })
}
