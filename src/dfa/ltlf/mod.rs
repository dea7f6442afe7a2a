//! Task specifications in LTLf (linear temporal logic on finite traces, De
//! Giacomo & Vardi 2013), compiled to the minimal task automaton; the
//! grammar, the semantics and the construction are in docs/AUTOMATA.md.
//!
//! A trace is an episode's steps, each with one label of the environment or
//! none (a step reporting several labels is as many steps, in the reported
//! order, as the automaton consumes them). [`compile`] parses the formula
//! ([`parse`]), explores its residuals under progression ([`progress`]) over
//! the labels and the step without a label, minimizes ([`minimize`]), and
//! checks that the language ignores steps without a label (cadent's automaton
//! reads labels only, [`crate::dfa`]). A state from which no trace is accepted
//! is the rejecting sink; [`Compiled::to_spec`] writes the automaton as a
//! `[dfa]` table, which is then validated like a written one.

pub mod minimize;
pub mod parse;
pub mod progress;

use super::equivalence::compare;
use super::{show_word, Dfa, DfaSpec, TransitionSpec};
use minimize::{minimize, Complete};

/// Residuals explored before the compiler gives up.
pub const STATE_LIMIT: usize = 100_000;

/// A formula that does not compile.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LtlfError {
    /// 1-based column (in characters) of a syntax error or unknown label.
    pub column: Option<usize>,
    pub message: String,
}

impl LtlfError {
    pub fn at(column: usize, message: String) -> LtlfError {
        LtlfError {
            column: Some(column),
            message,
        }
    }

    fn whole(message: String) -> LtlfError {
        LtlfError {
            column: None,
            message,
        }
    }

    /// The message for `formula`, with the column and a caret under it.
    pub fn describe(&self, formula: &str) -> String {
        match self.column {
            Some(c) => format!(
                "column {c}: {}\n    {formula}\n    {}^",
                self.message,
                " ".repeat(c - 1)
            ),
            None => self.message.clone(),
        }
    }
}

/// The minimal automaton of a formula over an environment's labels.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Compiled {
    labels: Vec<String>,
    /// `delta[q][l]`, state 0 initial, states numbered breadth-first.
    delta: Vec<Vec<usize>>,
    accepting: Vec<bool>,
    rejecting: Vec<bool>,
    /// Residuals explored before minimization.
    pub residuals: usize,
}

/// The minimal automaton of `formula` over every step of a trace: letters
/// `0..labels.len()` are the labels, letter `labels.len()` the step without
/// a label; state 0 is initial. Also the number of residuals explored.
pub fn trace_automaton(formula: &str, labels: &[String]) -> Result<(Complete, usize), LtlfError> {
    let f = parse::parse(formula, labels)?;
    let r = progress::explore(&f, labels.len(), STATE_LIMIT).map_err(|n| {
        LtlfError::whole(format!(
            "the formula has more than {n} residuals under progression; write it more simply"
        ))
    })?;
    let residuals = r.delta.len();
    let m = minimize(&Complete {
        delta: r.delta,
        accepting: r.accepting,
    });
    Ok((m, residuals))
}

/// Compiles `formula` over `labels` (see the module documentation).
pub fn compile(formula: &str, labels: &[String]) -> Result<Compiled, LtlfError> {
    let (m, residuals) = trace_automaton(formula, labels)?;
    let none = labels.len();
    if let Some(err) = counts_unlabelled_steps(&m, labels) {
        return Err(err);
    }
    let delta: Vec<Vec<usize>> = m.delta.iter().map(|r| r[..none].to_vec()).collect();
    let n = delta.len();
    let can_accept = co_reachable(&delta, &m.accepting);
    if !can_accept[0] {
        return Err(LtlfError::whole(
            "the formula accepts no trace: its automaton has no reachable accepting state, so the task could never be completed".into(),
        ));
    }
    Ok(Compiled {
        labels: labels.to_vec(),
        delta,
        accepting: m.accepting,
        rejecting: (0..n).map(|q| !can_accept[q]).collect(),
        residuals,
    })
}

/// The error when a step without a label changes the formula's verdict on
/// some trace: a shortest label word `u` reaching a state `x` that such a
/// step leaves, and a shortest word `v` (steps without a label allowed) on
/// which `x` and its successor differ. Such an `x` is reached on labels
/// alone (the first step without a label that changes the state comes after
/// labels only).
fn counts_unlabelled_steps(m: &Complete, labels: &[String]) -> Option<LtlfError> {
    let none = labels.len();
    let n = m.delta.len();
    let u = shortest(n, 0, none, |x, l| m.delta[x][l], |x| m.delta[x][none] != x)?;
    let x = u.iter().fold(0, |q, &l| m.delta[q][l]);
    let y = m.delta[x][none];
    let v = shortest(
        n * n,
        y * n + x,
        none + 1,
        |p, l| m.delta[p / n][l] * n + m.delta[p % n][l],
        |p| m.accepting[p / n] != m.accepting[p % n],
    )
    .expect("distinct states of a minimal automaton are distinguished");
    let with = m.accepting[v.iter().fold(y, |q, &l| m.delta[q][l])];
    let mut names = labels.to_vec();
    names.push("(no label)".into());
    Some(LtlfError::whole(format!(
        "the formula counts steps without a label: after the labels {}, the steps {} make the trace {} with one step without a label in between and {} without it. cadent's automaton reads labels only; write the task so that steps without a label do not matter (F, G, U, R, and X only right after a label, as in `a & X F b`)",
        show_word(labels, &u),
        show_word(&names, &v),
        if with { "accepted" } else { "not accepted" },
        if with { "not accepted" } else { "accepted" },
    )))
}

/// A shortest word (letters `0..k`, least in letter order among the
/// shortest) leading from `start` to a node where `goal` holds.
fn shortest(
    size: usize,
    start: usize,
    k: usize,
    step: impl Fn(usize, usize) -> usize,
    goal: impl Fn(usize) -> bool,
) -> Option<Vec<usize>> {
    let mut parent: Vec<Option<(usize, usize)>> = vec![None; size];
    let mut seen = vec![false; size];
    seen[start] = true;
    let mut queue = std::collections::VecDeque::from([start]);
    while let Some(x) = queue.pop_front() {
        if goal(x) {
            let mut w = Vec::new();
            let mut y = x;
            while let Some((p, l)) = parent[y] {
                w.push(l);
                y = p;
            }
            w.reverse();
            return Some(w);
        }
        for l in 0..k {
            let y = step(x, l);
            if !seen[y] {
                seen[y] = true;
                parent[y] = Some((x, l));
                queue.push_back(y);
            }
        }
    }
    None
}

/// The same states (in the same order), verdicts and state changes, the
/// transitions perhaps listed in another order or with explicit self-loops.
fn same_automaton(a: &DfaSpec, b: &DfaSpec) -> bool {
    let moves = |d: &DfaSpec| -> std::collections::BTreeSet<(String, String, String)> {
        d.transitions
            .iter()
            .filter(|t| t.from != t.to)
            .map(|t| (t.from.clone(), t.label.clone(), t.to.clone()))
            .collect()
    };
    let sorted = |v: &[String]| -> Vec<String> {
        let mut v = v.to_vec();
        v.sort();
        v
    };
    a.states == b.states
        && a.initial == b.initial
        && sorted(&a.accepting) == sorted(&b.accepting)
        && sorted(&a.rejecting) == sorted(&b.rejecting)
        && moves(a) == moves(b)
}

/// States from which an accepting state is reachable.
fn co_reachable(delta: &[Vec<usize>], accepting: &[bool]) -> Vec<bool> {
    let mut live = accepting.to_vec();
    loop {
        let mut changed = false;
        for q in 0..delta.len() {
            if !live[q] && delta[q].iter().any(|&t| live[t]) {
                live[q] = true;
                changed = true;
            }
        }
        if !changed {
            return live;
        }
    }
}

impl Compiled {
    pub fn n_states(&self) -> usize {
        self.delta.len()
    }

    /// Every trace is accepted (the initial state is an accepting sink).
    pub fn is_universal(&self) -> bool {
        self.accepting[0] && self.delta[0].iter().all(|&t| t == 0)
    }

    /// The automaton as a `[dfa]` table. State names: when `reference` (the
    /// environment file's own `[dfa]`) has the same language, every state
    /// takes the name of the reference state its shortest access word (least
    /// in label order) reaches, and the states are listed in the reference's
    /// order, so that an automaton equal to the reference is written as the
    /// reference (its transitions in state, then label, order); otherwise
    /// `q0`, `q1`, … breadth-first from the initial state. Transitions that
    /// stay in their state are not listed (a label without a transition
    /// leaves the state unchanged).
    pub fn to_spec(&self, reference: Option<&Dfa>) -> DfaSpec {
        let n = self.n_states();
        let plain: Vec<String> = (0..n).map(|q| format!("q{q}")).collect();
        let reference = reference.filter(|r| {
            r.labels() == self.labels.as_slice()
                && compare(&self.dfa_named(&plain), r, 0).equivalent()
        });
        let (names, order): (Vec<String>, Vec<usize>) = match reference {
            Some(r) => {
                let access = self.access_words();
                let at: Vec<usize> = access
                    .iter()
                    .map(|w| w.iter().fold(r.initial(), |q, &l| r.next(q, l)))
                    .collect();
                let mut order: Vec<usize> = (0..n).collect();
                order.sort_by_key(|&q| at[q]);
                (
                    at.iter().map(|&x| r.state_name(x).to_string()).collect(),
                    order,
                )
            }
            None => (plain, (0..n).collect()),
        };
        let spec = self.spec_named(&names, &order);
        match reference {
            Some(r) if same_automaton(&spec, &r.to_spec()) => r.to_spec(),
            _ => spec,
        }
    }

    fn spec_named(&self, names: &[String], order: &[usize]) -> DfaSpec {
        let pick = |flags: &[bool]| -> Vec<String> {
            order
                .iter()
                .filter(|&&q| flags[q])
                .map(|&q| names[q].clone())
                .collect()
        };
        let mut transitions = Vec::new();
        for &q in order {
            for (l, &t) in self.delta[q].iter().enumerate() {
                if t != q {
                    transitions.push(TransitionSpec {
                        from: names[q].clone(),
                        label: self.labels[l].clone(),
                        to: names[t].clone(),
                    });
                }
            }
        }
        DfaSpec {
            states: order.iter().map(|&q| names[q].clone()).collect(),
            initial: names[0].clone(),
            accepting: pick(&self.accepting),
            rejecting: pick(&self.rejecting),
            transitions,
        }
    }

    fn dfa_named(&self, names: &[String]) -> Dfa {
        let order: Vec<usize> = (0..self.n_states()).collect();
        Dfa::from_spec(&self.spec_named(names, &order), &self.labels, "ltlf")
            .expect("a compiled automaton is a valid DFA")
    }

    /// The compiled automaton as a [`Dfa`] named `q0`, `q1`, ….
    pub fn dfa(&self) -> Dfa {
        Dfa::from_spec(&self.to_spec(None), &self.labels, "ltlf")
            .expect("a compiled automaton is a valid DFA")
    }

    /// The shortest word reaching each state, least in label order.
    fn access_words(&self) -> Vec<Vec<usize>> {
        let mut words: Vec<Option<Vec<usize>>> = vec![None; self.n_states()];
        words[0] = Some(Vec::new());
        let mut queue = std::collections::VecDeque::from([0]);
        while let Some(q) = queue.pop_front() {
            for (l, &t) in self.delta[q].iter().enumerate() {
                if words[t].is_none() {
                    let mut w = words[q].clone().expect("visited");
                    w.push(l);
                    words[t] = Some(w);
                    queue.push_back(t);
                }
            }
        }
        words
            .into_iter()
            .map(|w| w.expect("every state is reachable"))
            .collect()
    }
}
