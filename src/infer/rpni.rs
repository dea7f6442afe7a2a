//! RPNI, passive state merging over a prefix-tree acceptor (Oncina &
//! García 1992, "Inferring regular languages in polynomial update time";
//! the red–blue formulation of Lang, Pearlmutter & Price 1998).
//!
//! The prefix-tree acceptor ([`Pta`]) has one node per distinct prefix of
//! the sample's words. Each node carries a [`Class`] (what the sample says
//! the word is: accepted, rejected, neither, or not said), and each
//! `(node, label)` pair at most one observed transition with an [`Output`]
//! (what the step that carried the label paid: the Mealy output, in the
//! spirit of reward machines, Toro Icarte et al. 2018/2019). A transition
//! either advances to a child node or is a self-loop: events that the
//! sample says leave the state unchanged are loops already in the tree.
//!
//! [`rpni`] runs the red–blue loop: the red states are the learnt states,
//! the blue ones their successors. The smallest blue node (in the
//! shortlex order of its access word, labels in alphabet order) is merged
//! into the first red state the caller allows and the sample does not
//! contradict; otherwise it turns red. A merge folds the two subtrees
//! together so the result stays deterministic, and is refused when it
//! joins two different known classes or two different outputs of one
//! `(state, label)`. With every merge allowed this is RPNI exactly; the
//! caller's predicate restricts the candidates (see [`crate::infer`]).

use std::collections::VecDeque;

/// What the sample says about the word that leads to a node.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Class {
    /// Nothing: compatible with every class (RPNI's unlabelled prefixes).
    Unknown,
    /// Not accepted and not rejected (the task was still running).
    Neutral,
    /// Accepted (the task was completed).
    Accept,
    /// Rejected (the task was failed).
    Reject,
}

impl Class {
    /// The class of a merged state, `None` if `a` and `b` contradict.
    fn join(a: Class, b: Class) -> Option<Class> {
        match (a, b) {
            (Class::Unknown, c) | (c, Class::Unknown) => Some(c),
            (a, b) if a == b => Some(a),
            _ => None,
        }
    }
}

/// What the step carrying an event paid (the transition's Mealy output).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Output {
    /// No subgoal, completion or failure reward.
    Unrewarded,
    /// A subgoal reward.
    Subgoal,
    /// The completion reward.
    Completion,
    /// A failure (rewarded or not) that ended the episode.
    Failure,
    /// Not distinguished (classic RPNI samples).
    None,
}

/// One event of a word as the prefix tree takes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Symbol {
    pub label: usize,
    pub output: Output,
    /// `false`: the event leaves the prefix unchanged (a self-loop).
    pub advance: bool,
}

impl Symbol {
    /// An advancing event without an output (classic RPNI).
    pub fn plain(label: usize) -> Symbol {
        Symbol {
            label,
            output: Output::None,
            advance: true,
        }
    }
}

/// An observed transition: target node (itself for a loop) and output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edge {
    pub to: usize,
    pub output: Output,
}

/// A prefix-tree acceptor; node 0 is the empty word, nodes are numbered in
/// shortlex order of their access words once [`Pta::canonical`] ran.
#[derive(Clone, Debug)]
pub struct Pta {
    n_labels: usize,
    class: Vec<Class>,
    /// `next[node * n_labels + label]`.
    next: Vec<Option<Edge>>,
    /// `(parent, label)` of each node but the root.
    parent: Vec<Option<(usize, usize)>>,
    /// Advancing events per label on the access word.
    counts: Vec<Vec<u32>>,
}

/// A word the prefix tree cannot take: it contradicts an earlier word.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Contradiction {
    /// Access word (labels) of the node where it happened.
    pub prefix: Vec<usize>,
    /// The label of the contradicting event, if any.
    pub label: Option<usize>,
    /// What contradicts what.
    pub what: String,
}

impl Pta {
    /// An empty tree (just the empty word, of unknown class).
    pub fn new(n_labels: usize) -> Pta {
        Pta {
            n_labels,
            class: vec![Class::Unknown],
            next: vec![None; n_labels],
            parent: vec![None],
            counts: vec![vec![0; n_labels]],
        }
    }

    pub fn n_labels(&self) -> usize {
        self.n_labels
    }

    pub fn len(&self) -> usize {
        self.class.len()
    }

    pub fn is_empty(&self) -> bool {
        false
    }

    pub fn class(&self, node: usize) -> Class {
        self.class[node]
    }

    pub fn edge(&self, node: usize, label: usize) -> Option<Edge> {
        self.next[node * self.n_labels + label]
    }

    /// Advancing events per label on the node's access word.
    pub fn counts(&self, node: usize) -> &[u32] {
        &self.counts[node]
    }

    /// The node's access word.
    pub fn access(&self, mut node: usize) -> Vec<usize> {
        let mut w = Vec::new();
        while let Some((p, l)) = self.parent[node] {
            w.push(l);
            node = p;
        }
        w.reverse();
        w
    }

    fn set_class(&mut self, node: usize, c: Class, what: &str) -> Result<(), Contradiction> {
        match Class::join(self.class[node], c) {
            Some(j) => {
                self.class[node] = j;
                Ok(())
            }
            None => Err(Contradiction {
                prefix: self.access(node),
                label: None,
                what: format!(
                    "{what} {}, but an earlier word made it {}",
                    class_name(c),
                    class_name(self.class[node])
                ),
            }),
        }
    }

    /// Adds a word: every prefix before an event gets class `prefix`, the
    /// whole word class `end`.
    pub fn add(&mut self, word: &[Symbol], prefix: Class, end: Class) -> Result<(), Contradiction> {
        let mut u = 0;
        for s in word {
            self.set_class(
                u,
                prefix,
                "the word goes on after this prefix, which makes it",
            )?;
            let slot = u * self.n_labels + s.label;
            let contradiction = |pta: &Pta, what: String| Contradiction {
                prefix: pta.access(u),
                label: Some(s.label),
                what,
            };
            match self.next[slot] {
                None => {
                    let to = if s.advance {
                        let c = self.class.len();
                        self.class.push(Class::Unknown);
                        self.next.extend(std::iter::repeat_n(None, self.n_labels));
                        self.parent.push(Some((u, s.label)));
                        let mut counts = self.counts[u].clone();
                        counts[s.label] += 1;
                        self.counts.push(counts);
                        c
                    } else {
                        u
                    };
                    self.next[slot] = Some(Edge {
                        to,
                        output: s.output,
                    });
                    u = to;
                }
                Some(e) => {
                    if (e.to == u) == s.advance {
                        return Err(contradiction(
                            self,
                            if s.advance {
                                "it moves on here, but an earlier word left the state unchanged"
                                    .into()
                            } else {
                                "it leaves the state unchanged here, but an earlier word moved on"
                                    .into()
                            },
                        ));
                    }
                    if e.output != s.output {
                        return Err(contradiction(
                            self,
                            format!(
                                "its step paid {}, but in an earlier word it paid {}",
                                output_name(s.output),
                                output_name(e.output)
                            ),
                        ));
                    }
                    u = e.to;
                }
            }
        }
        self.set_class(u, end, "the word ends here as")
    }

    /// The same tree with nodes renumbered in shortlex order of their access
    /// words (breadth first, labels in alphabet order).
    pub fn canonical(&self) -> Pta {
        let n = self.len();
        let mut order = Vec::with_capacity(n);
        let mut new_id = vec![usize::MAX; n];
        let mut queue = VecDeque::from([0usize]);
        new_id[0] = 0;
        while let Some(u) = queue.pop_front() {
            order.push(u);
            for l in 0..self.n_labels {
                if let Some(e) = self.edge(u, l) {
                    if e.to != u && new_id[e.to] == usize::MAX {
                        new_id[e.to] = order.len() + queue.len();
                        queue.push_back(e.to);
                    }
                }
            }
        }
        let mut out = Pta {
            n_labels: self.n_labels,
            class: Vec::with_capacity(n),
            next: Vec::with_capacity(n * self.n_labels),
            parent: Vec::with_capacity(n),
            counts: Vec::with_capacity(n),
        };
        for &u in &order {
            out.class.push(self.class[u]);
            out.parent.push(self.parent[u].map(|(p, l)| (new_id[p], l)));
            out.counts.push(self.counts[u].clone());
            for l in 0..self.n_labels {
                out.next.push(self.edge(u, l).map(|e| Edge {
                    to: new_id[e.to],
                    output: e.output,
                }));
            }
        }
        out
    }
}

pub fn class_name(c: Class) -> &'static str {
    match c {
        Class::Unknown => "unknown",
        Class::Neutral => "still running",
        Class::Accept => "accepted (task completed)",
        Class::Reject => "rejected (task failed)",
    }
}

pub fn output_name(o: Output) -> &'static str {
    match o {
        Output::Unrewarded => "no subgoal reward",
        Output::Subgoal => "a subgoal reward",
        Output::Completion => "the completion reward",
        Output::Failure => "a failure",
        Output::None => "nothing",
    }
}

/// The quotient of a prefix tree under the merges made so far (union–find
/// over its nodes; each class is represented by its smallest node).
#[derive(Clone, Debug)]
struct Quotient {
    n_labels: usize,
    rep: Vec<usize>,
    class: Vec<Class>,
    next: Vec<Option<Edge>>,
}

impl Quotient {
    fn new(pta: &Pta) -> Quotient {
        Quotient {
            n_labels: pta.n_labels,
            rep: (0..pta.len()).collect(),
            class: pta.class.clone(),
            next: pta.next.clone(),
        }
    }

    fn find(&mut self, mut x: usize) -> usize {
        let mut root = x;
        while self.rep[root] != root {
            root = self.rep[root];
        }
        while self.rep[x] != root {
            let up = self.rep[x];
            self.rep[x] = root;
            x = up;
        }
        root
    }

    /// Merges the states of `a` and `b` and folds their successors so the
    /// quotient stays deterministic; `false` (leaving `self` half-merged,
    /// so work on a copy) when the sample contradicts it.
    fn merge(&mut self, a: usize, b: usize) -> bool {
        let n = self.n_labels;
        let mut stack = vec![(a, b)];
        while let Some((x, y)) = stack.pop() {
            let (x, y) = (self.find(x), self.find(y));
            if x == y {
                continue;
            }
            let Some(class) = Class::join(self.class[x], self.class[y]) else {
                return false;
            };
            let (keep, gone) = (x.min(y), x.max(y));
            self.rep[gone] = keep;
            self.class[keep] = class;
            for l in 0..n {
                let g = self.next[gone * n + l];
                match (self.next[keep * n + l], g) {
                    (Some(k), Some(g)) => {
                        if k.output != g.output {
                            return false;
                        }
                        stack.push((k.to, g.to));
                    }
                    (None, Some(g)) => self.next[keep * n + l] = Some(g),
                    _ => {}
                }
            }
        }
        true
    }
}

/// A learnt state: its class and, per label, the observed transition
/// (target state index and output); `None` where nothing was observed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LearntState {
    pub class: Class,
    pub next: Vec<Option<(usize, Output)>>,
    /// The smallest prefix-tree node of the state (its access word is the
    /// state's shortlex-least known word).
    pub node: usize,
}

/// The automaton RPNI learnt: states in breadth-first order from the
/// initial state 0 (labels in alphabet order).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Learnt {
    pub states: Vec<LearntState>,
    /// Merges tried and made.
    pub merges_tried: usize,
    pub merges_made: usize,
}

/// RPNI over `pta` (which must be [`Pta::canonical`]). `allowed(red, blue)`
/// gets the smallest prefix-tree nodes of a red state and a blue state and
/// says whether merging them may be tried at all; `|_, _| true` is RPNI.
pub fn rpni(pta: &Pta, allowed: impl Fn(usize, usize) -> bool) -> Learnt {
    let n = pta.n_labels;
    let mut q = Quotient::new(pta);
    let mut red: Vec<usize> = vec![0];
    let mut is_red = vec![false; pta.len()];
    is_red[0] = true;
    let (mut tried, mut made) = (0, 0);
    loop {
        // The smallest blue node: a successor of a red state that is not red.
        let mut blue = usize::MAX;
        for &r in &red {
            for l in 0..n {
                if let Some(e) = q.next[r * n + l] {
                    let t = q.find(e.to);
                    if !is_red[t] && t < blue {
                        blue = t;
                    }
                }
            }
        }
        if blue == usize::MAX {
            break;
        }
        let mut merged = false;
        for &r in &red {
            if !allowed(r, blue) {
                continue;
            }
            tried += 1;
            let mut attempt = q.clone();
            if attempt.merge(r, blue) {
                q = attempt;
                merged = true;
                made += 1;
                break;
            }
        }
        if !merged {
            red.push(blue);
            is_red[blue] = true;
        }
    }
    // Number the red states breadth first from the initial state.
    let mut index = vec![usize::MAX; pta.len()];
    let mut order = vec![q.find(0)];
    index[order[0]] = 0;
    let mut i = 0;
    while i < order.len() {
        let r = order[i];
        for l in 0..n {
            if let Some(e) = q.next[r * n + l] {
                let t = q.find(e.to);
                if index[t] == usize::MAX {
                    index[t] = order.len();
                    order.push(t);
                }
            }
        }
        i += 1;
    }
    let states = order
        .iter()
        .map(|&r| LearntState {
            class: q.class[r],
            next: (0..n)
                .map(|l| {
                    q.next[r * n + l].map(|e| {
                        let t = q.find(e.to);
                        (index[t], e.output)
                    })
                })
                .collect(),
            node: r,
        })
        .collect();
    Learnt {
        states,
        merges_tried: tried,
        merges_made: made,
    }
}

impl Learnt {
    /// The state after `word` from the initial state; a label with no
    /// observed transition leaves the state unchanged (the `[dfa]`
    /// convention).
    pub fn run(&self, word: &[usize]) -> usize {
        let mut s = 0;
        for &l in word {
            if let Some((t, _)) = self.states[s].next[l] {
                s = t;
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dfa::words;

    /// Classic RPNI on a complete sample: every word is labelled, so every
    /// prefix is.
    fn learn_classic(member: impl Fn(&[usize]) -> bool, k: usize, n: usize) -> Learnt {
        let mut pta = Pta::new(k);
        for w in words(k, n) {
            let sym: Vec<Symbol> = w.iter().map(|&l| Symbol::plain(l)).collect();
            let c = if member(&w) {
                Class::Accept
            } else {
                Class::Neutral
            };
            pta.add(&sym, Class::Unknown, c).unwrap();
        }
        rpni(&pta.canonical(), |_, _| true)
    }

    /// (#a − #b) mod 3 = 0 over {a, b}: a 3-state language.
    fn mod3(w: &[usize]) -> bool {
        let a = w.iter().filter(|&&l| l == 0).count() as i64;
        let b = w.len() as i64 - a;
        (a - b).rem_euclid(3) == 0
    }

    #[test]
    fn learns_a_three_state_language_from_a_characteristic_sample() {
        // All words up to length 2n − 1 = 5 are a characteristic sample for
        // a 3-state DFA.
        let learnt = learn_classic(mod3, 2, 5);
        assert_eq!(learnt.states.len(), 3, "{learnt:?}");
        for w in words(2, 9) {
            let s = learnt.run(&w);
            assert_eq!(learnt.states[s].class == Class::Accept, mod3(&w), "{w:?}");
        }
        // Every transition is defined and the initial state accepts ε.
        assert!(learnt
            .states
            .iter()
            .all(|s| s.next.iter().all(Option::is_some)));
        assert_eq!(learnt.states[0].class, Class::Accept);
    }

    #[test]
    fn a_sample_too_small_generalises_wrongly() {
        // Words up to length 1 say only: ε in, a and b out. Nothing tells
        // `a` from `b`, so RPNI merges them, and with no observed transition
        // out of that state "ab" stays there: rejected, though the language
        // accepts it.
        let learnt = learn_classic(mod3, 2, 1);
        assert_eq!(learnt.states.len(), 2);
        let s = learnt.run(&[0, 1]);
        assert_ne!(learnt.states[s].class == Class::Accept, mod3(&[0, 1]));
    }

    #[test]
    fn loops_and_outputs_are_evidence() {
        // Label 0 moves on and pays; at the next node it is an unpaid loop.
        let mut pta = Pta::new(2);
        let pay = |l| Symbol {
            label: l,
            output: Output::Subgoal,
            advance: true,
        };
        let stay = |l| Symbol {
            label: l,
            output: Output::Unrewarded,
            advance: false,
        };
        let done = Symbol {
            label: 1,
            output: Output::Completion,
            advance: true,
        };
        pta.add(&[pay(0), stay(0), done], Class::Neutral, Class::Accept)
            .unwrap();
        pta.add(&[stay(1)], Class::Neutral, Class::Neutral).unwrap();
        // The paid `0` cannot fold into the root: the child's `0` is unpaid.
        let learnt = rpni(&pta.canonical(), |_, _| true);
        assert_eq!(learnt.states.len(), 3, "{learnt:?}");
        assert_eq!(learnt.states[0].next[0], Some((1, Output::Subgoal)));
        assert_eq!(learnt.states[1].next[0], Some((1, Output::Unrewarded)));
        // The root's loop on `1` and the child's completion on `1` differ.
        assert_eq!(learnt.states[0].next[1], Some((0, Output::Unrewarded)));
        assert_eq!(learnt.states[1].next[1], Some((2, Output::Completion)));
        assert_eq!(learnt.states[2].class, Class::Accept);
    }

    #[test]
    fn contradictions_name_the_prefix() {
        let mut pta = Pta::new(2);
        let a = Symbol::plain(0);
        pta.add(&[a], Class::Neutral, Class::Accept).unwrap();
        let e = pta.add(&[a, a], Class::Neutral, Class::Accept).unwrap_err();
        assert_eq!(e.prefix, vec![0]);
        assert!(e.what.contains("still running"), "{e:?}");
        let stay = Symbol {
            label: 0,
            output: Output::None,
            advance: false,
        };
        let e = pta
            .add(&[stay], Class::Neutral, Class::Neutral)
            .unwrap_err();
        assert_eq!((e.prefix, e.label), (vec![], Some(0)));
    }

    #[test]
    fn canonical_numbering_is_shortlex() {
        let mut pta = Pta::new(2);
        for w in [vec![1, 1], vec![0], vec![1, 0]] {
            let sym: Vec<Symbol> = w.iter().map(|&l| Symbol::plain(l)).collect();
            pta.add(&sym, Class::Unknown, Class::Accept).unwrap();
        }
        let c = pta.canonical();
        let access: Vec<Vec<usize>> = (0..c.len()).map(|i| c.access(i)).collect();
        assert_eq!(
            access,
            vec![vec![], vec![0], vec![1], vec![1, 0], vec![1, 1]]
        );
    }
}
