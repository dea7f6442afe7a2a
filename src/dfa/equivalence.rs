//! Language equivalence of two automata over one label alphabet, where a
//! word's *verdict* is accepted, rejected (in a rejecting state) or
//! neither. Two automata are equivalent up to length `L` when every label
//! word of length at most `L` gets the same verdict from both.
//!
//! A word's verdict pair depends only on the pair of states it reaches, so
//! a breadth-first search over the product automaton (labels in alphabet
//! order) visits, by depth `L`, exactly the state pairs of all words up to
//! length `L`, and finds a shortest disagreeing word, the least in shortlex
//! order among the shortest. Run to exhaustion (at most `n₁·n₂` pairs) it
//! also decides equivalence on all words (Hopcroft & Karp's product
//! argument, 1971).

use crate::dfa::Dfa;
use std::collections::VecDeque;

/// What an automaton says of a word.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    Accepted,
    Rejected,
    Neither,
}

impl Verdict {
    pub fn of(dfa: &Dfa, q: usize) -> Verdict {
        if dfa.is_accepting(q) {
            Verdict::Accepted
        } else if dfa.is_rejecting(q) {
            Verdict::Rejected
        } else {
            Verdict::Neither
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Verdict::Accepted => "accepted",
            Verdict::Rejected => "rejected",
            Verdict::Neither => "neither accepted nor rejected",
        }
    }
}

/// A word on which two automata disagree.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Counterexample {
    /// Label indices.
    pub word: Vec<usize>,
    pub first: Verdict,
    pub second: Verdict,
}

/// The outcome of [`compare`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Comparison {
    /// The length `L` checked.
    pub max_len: usize,
    /// A shortest disagreeing word (of any length), if there is one.
    pub counterexample: Option<Counterexample>,
    /// State pairs reachable from the initial pair.
    pub pairs: usize,
}

impl Comparison {
    /// Same verdict on every word of length at most `max_len`.
    pub fn equivalent_up_to_len(&self) -> bool {
        self.counterexample
            .as_ref()
            .is_none_or(|c| c.word.len() > self.max_len)
    }

    /// Same verdict on every word.
    pub fn equivalent(&self) -> bool {
        self.counterexample.is_none()
    }
}

/// Compares `a` and `b`, which must share their label alphabet.
pub fn compare(a: &Dfa, b: &Dfa, max_len: usize) -> Comparison {
    assert_eq!(a.labels(), b.labels(), "automata over different alphabets");
    let nl = a.labels().len();
    let nb = b.n_states();
    let mut parent: Vec<Option<(usize, usize)>> = vec![None; a.n_states() * nb];
    let mut seen = vec![false; a.n_states() * nb];
    let start = a.initial() * nb + b.initial();
    seen[start] = true;
    let mut queue = VecDeque::from([start]);
    let mut pairs = 0;
    let mut counterexample = None;
    while let Some(p) = queue.pop_front() {
        pairs += 1;
        let (qa, qb) = (p / nb, p % nb);
        let (va, vb) = (Verdict::of(a, qa), Verdict::of(b, qb));
        if va != vb && counterexample.is_none() {
            let mut word = Vec::new();
            let mut x = p;
            while let Some((prev, l)) = parent[x] {
                word.push(l);
                x = prev;
            }
            word.reverse();
            counterexample = Some(Counterexample {
                word,
                first: va,
                second: vb,
            });
        }
        for l in 0..nl {
            let n = a.next(qa, l) * nb + b.next(qb, l);
            if !seen[n] {
                seen[n] = true;
                parent[n] = Some((p, l));
                queue.push_back(n);
            }
        }
    }
    Comparison {
        max_len,
        counterexample,
        pairs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dfa::{DfaSpec, TransitionSpec};

    fn dfa(states: &[&str], acc: &[&str], rej: &[&str], tr: &[(&str, &str, &str)]) -> Dfa {
        let spec = DfaSpec {
            states: states.iter().map(|s| s.to_string()).collect(),
            initial: states[0].to_string(),
            accepting: acc.iter().map(|s| s.to_string()).collect(),
            rejecting: rej.iter().map(|s| s.to_string()).collect(),
            transitions: tr
                .iter()
                .map(|&(f, l, t)| TransitionSpec {
                    from: f.into(),
                    label: l.into(),
                    to: t.into(),
                })
                .collect(),
        };
        let labels: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
        Dfa::from_spec(&spec, &labels, "t").unwrap()
    }

    /// The shortlex-least shortest word up to length `n` on which `a` and
    /// `b` disagree, by brute force.
    fn brute(a: &Dfa, b: &Dfa, n: usize) -> Option<Vec<usize>> {
        crate::dfa::words(a.labels().len(), n)
            .into_iter()
            .find(|w| {
                let names: Vec<&str> = w.iter().map(|&l| a.labels()[l].as_str()).collect();
                let (qa, qb) = (a.run(&names).unwrap(), b.run(&names).unwrap());
                Verdict::of(a, qa) != Verdict::of(b, qb)
            })
    }

    #[test]
    fn a_non_minimal_automaton_is_equivalent_to_its_minimal_one() {
        // `a` then `b` accepts; a second copy of the middle state changes nothing.
        let min = dfa(
            &["s", "m", "d"],
            &["d"],
            &[],
            &[("s", "a", "m"), ("m", "b", "d")],
        );
        let big = dfa(
            &["s", "m1", "m2", "d"],
            &["d"],
            &[],
            &[
                ("s", "a", "m1"),
                ("m1", "a", "m2"),
                ("m2", "a", "m1"),
                ("m1", "b", "d"),
                ("m2", "b", "d"),
            ],
        );
        let c = compare(&min, &big, 10);
        assert!(c.equivalent() && c.equivalent_up_to_len(), "{c:?}");
        assert_eq!(brute(&min, &big, 6), None);
    }

    #[test]
    fn the_counterexample_is_the_shortlex_least_shortest_one() {
        let x = dfa(
            &["s", "m", "d"],
            &["d"],
            &[],
            &[("s", "a", "m"), ("m", "b", "d")],
        );
        // Also accepts `c b` and rejects after `b` first.
        let y = dfa(
            &["s", "m", "d", "x"],
            &["d"],
            &["x"],
            &[
                ("s", "a", "m"),
                ("s", "c", "m"),
                ("m", "b", "d"),
                ("s", "b", "x"),
            ],
        );
        let c = compare(&x, &y, 10);
        let cx = c.counterexample.clone().unwrap();
        assert_eq!(Some(cx.word.clone()), brute(&x, &y, 4));
        assert_eq!(cx.word, vec![1]);
        assert_eq!((cx.first, cx.second), (Verdict::Neither, Verdict::Rejected));
        assert!(!c.equivalent_up_to_len());
        // Up to length 0 they agree.
        assert!(compare(&x, &y, 0).equivalent_up_to_len());
    }
}
