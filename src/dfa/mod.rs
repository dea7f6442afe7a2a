//! The task automaton `D = (Q, Σ, δ, q0, F)` plus optional rejecting sinks.
//!
//! A DFA is data: it is read from the `[dfa]` table of an environment file
//! and validated against the label alphabet the environment emits. A label
//! with no outgoing transition from `q` leaves `q` unchanged; when several
//! labels hold in one step they are consumed in the order the environment
//! reports them.
//!
//! ```toml
//! [dfa]
//! states = ["start", "has_key", "done"]
//! initial = "start"
//! accepting = ["done"]
//! rejecting = []
//! transitions = [
//!   { from = "start", label = "key", to = "has_key" },
//!   { from = "has_key", label = "door", to = "done" },
//! ]
//! ```

pub mod equivalence;
pub mod ltlf;

use crate::error::ConfigError;
use crate::spaces::Labels;
use serde::{Deserialize, Serialize};

/// One transition as written in the file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransitionSpec {
    pub from: String,
    pub label: String,
    pub to: String,
}

/// The `[dfa]` table of an environment file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DfaSpec {
    /// State names; the order fixes the state indices.
    pub states: Vec<String>,
    /// Start state `q0`.
    pub initial: String,
    /// Accepting states `F` (task complete).
    pub accepting: Vec<String>,
    /// Rejecting sink states (task failed); they may have no outgoing transition.
    #[serde(default)]
    pub rejecting: Vec<String>,
    pub transitions: Vec<TransitionSpec>,
}

/// A validated DFA over an environment's label alphabet.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Dfa {
    states: Vec<String>,
    labels: Vec<String>,
    initial: usize,
    accepting: Vec<bool>,
    rejecting: Vec<bool>,
    /// `delta[q * n_labels + l]`, the state after reading label `l` in `q`.
    delta: Vec<u16>,
    /// Transitions as given (for export), as indices `(from, label, to)`.
    edges: Vec<(usize, usize, usize)>,
}

impl Dfa {
    /// Validates `spec` against `labels`, the alphabet the environment emits.
    /// `file` names the environment file in error messages.
    pub fn from_spec(spec: &DfaSpec, labels: &[String], file: &str) -> Result<Dfa, ConfigError> {
        let err = |key: &str, msg: String| ConfigError::new(file, format!("dfa.{key}"), msg);
        if spec.states.is_empty() {
            return Err(err("states", "a DFA needs at least one state".into()));
        }
        if spec.states.len() > u16::MAX as usize {
            return Err(err("states", format!("at most {} states", u16::MAX)));
        }
        for (i, s) in spec.states.iter().enumerate() {
            if s.is_empty() {
                return Err(err("states", "state names must not be empty".into()));
            }
            if spec.states[..i].contains(s) {
                return Err(err("states", format!("state `{s}` is listed twice")));
            }
        }
        let state_list = spec.states.join(", ");
        let find = |key: &str, name: &str| -> Result<usize, ConfigError> {
            spec.states.iter().position(|s| s == name).ok_or_else(|| {
                err(
                    key,
                    format!("undefined state `{name}`; the states are: {state_list}"),
                )
            })
        };
        let initial = find("initial", &spec.initial)?;
        let n = spec.states.len();
        let mut accepting = vec![false; n];
        for a in &spec.accepting {
            accepting[find("accepting", a)?] = true;
        }
        let mut rejecting = vec![false; n];
        for r in &spec.rejecting {
            let i = find("rejecting", r)?;
            if accepting[i] {
                return Err(err(
                    "rejecting",
                    format!("state `{r}` is both accepting and rejecting"),
                ));
            }
            rejecting[i] = true;
        }
        if spec.accepting.is_empty() {
            return Err(err(
                "accepting",
                "a DFA needs at least one accepting state".into(),
            ));
        }
        let nl = labels.len();
        let mut delta: Vec<u16> = (0..n * nl.max(1)).map(|i| (i / nl.max(1)) as u16).collect();
        let mut defined = vec![false; n * nl.max(1)];
        let mut edges = Vec::with_capacity(spec.transitions.len());
        for (i, t) in spec.transitions.iter().enumerate() {
            let key = format!("transitions[{i}]");
            let from = find(&format!("{key}.from"), &t.from)?;
            let to = find(&format!("{key}.to"), &t.to)?;
            let label = labels.iter().position(|l| *l == t.label).ok_or_else(|| {
                err(
                    &format!("{key}.label"),
                    format!(
                        "label `{}` is never emitted by this environment; its labels are: {}",
                        t.label,
                        labels.join(", ")
                    ),
                )
            })?;
            if rejecting[from] && to != from {
                return Err(err(
                    &key,
                    format!(
                        "rejecting state `{}` must be a sink, but has a transition to `{}`",
                        t.from, t.to
                    ),
                ));
            }
            let slot = from * nl + label;
            if defined[slot] {
                return Err(err(
                    &key,
                    format!(
                        "nondeterministic: state `{}` already has a transition on label `{}` (to `{}`)",
                        t.from, t.label, spec.states[delta[slot] as usize]
                    ),
                ));
            }
            defined[slot] = true;
            delta[slot] = to as u16;
            edges.push((from, label, to));
        }
        let dfa = Dfa {
            states: spec.states.clone(),
            labels: labels.to_vec(),
            initial,
            accepting,
            rejecting,
            delta,
            edges,
        };
        let reach = dfa.reachable();
        for a in &spec.accepting {
            let i = dfa.state_id(a).unwrap();
            if !reach[i] {
                return Err(err(
                    "accepting",
                    format!(
                        "accepting state `{a}` is unreachable from the initial state `{}`",
                        spec.initial
                    ),
                ));
            }
        }
        Ok(dfa)
    }

    /// Transitions as `(from, label, to)` indices, in file order.
    pub fn edges(&self) -> &[(usize, usize, usize)] {
        &self.edges
    }

    /// States reachable from the initial state.
    pub fn reachable(&self) -> Vec<bool> {
        let n = self.states.len();
        let mut seen = vec![false; n];
        let mut stack = vec![self.initial];
        seen[self.initial] = true;
        while let Some(q) = stack.pop() {
            for &(f, _, t) in &self.edges {
                if f == q && !seen[t] {
                    seen[t] = true;
                    stack.push(t);
                }
            }
        }
        seen
    }

    pub fn n_states(&self) -> usize {
        self.states.len()
    }

    pub fn initial(&self) -> usize {
        self.initial
    }

    pub fn state_names(&self) -> &[String] {
        &self.states
    }

    pub fn state_name(&self, q: usize) -> &str {
        &self.states[q]
    }

    pub fn state_id(&self, name: &str) -> Option<usize> {
        self.states.iter().position(|s| s == name)
    }

    pub fn labels(&self) -> &[String] {
        &self.labels
    }

    pub fn is_accepting(&self, q: usize) -> bool {
        self.accepting[q]
    }

    pub fn is_rejecting(&self, q: usize) -> bool {
        self.rejecting[q]
    }

    /// `δ(q, l)`; a label with no transition leaves `q` unchanged.
    #[inline]
    pub fn next(&self, q: usize, label: usize) -> usize {
        self.delta[q * self.labels.len() + label] as usize
    }

    /// Consumes one step's labels in the reported order.
    #[inline]
    pub fn advance(&self, mut q: usize, labels: &Labels) -> usize {
        for l in labels.iter() {
            q = self.next(q, l);
        }
        q
    }

    /// Runs a sequence of label names from the initial state; unknown names are an error.
    pub fn run(&self, word: &[&str]) -> Result<usize, String> {
        let mut q = self.initial;
        for w in word {
            let l = self
                .labels
                .iter()
                .position(|x| x == w)
                .ok_or_else(|| format!("unknown label `{w}`"))?;
            q = self.next(q, l);
        }
        Ok(q)
    }

    /// Whether the word (label names) ends in an accepting state.
    pub fn accepts(&self, word: &[&str]) -> Result<bool, String> {
        Ok(self.is_accepting(self.run(word)?))
    }

    /// Graphviz DOT: accepting states double circles, rejecting states grey boxes.
    pub fn to_dot(&self, name: &str) -> String {
        let name = dot_escape(name);
        let mut s = format!("digraph \"{name}\" {{\n  rankdir=LR;\n  node [shape=circle, fontname=\"Helvetica\"];\n  __start [shape=point, label=\"\"];\n");
        for (i, st) in self.states.iter().enumerate() {
            let attrs = if self.accepting[i] {
                "shape=doublecircle"
            } else if self.rejecting[i] {
                "shape=box, style=filled, fillcolor=lightgrey"
            } else {
                "shape=circle"
            };
            let st = dot_escape(st);
            s.push_str(&format!("  q{i} [label=\"{st}\", {attrs}];\n"));
        }
        s.push_str(&format!("  __start -> q{};\n", self.initial));
        // One arrow per pair of states, self-loops left out (no change).
        for a in self.arrows().iter().filter(|a| a.from != a.to) {
            let label = dot_escape(&self.label_list(&a.labels));
            s.push_str(&format!(
                "  q{} -> q{} [label=\"{label}\"];\n",
                a.from, a.to
            ));
        }
        s.push_str("}\n");
        s
    }

    /// The listed transitions as arrows: one per pair of states (parallel
    /// transitions merged, their labels in file order), self-loops
    /// included, in the order each pair first appears in the file.
    pub fn arrows(&self) -> Vec<Arrow> {
        let mut out: Vec<Arrow> = Vec::new();
        for &(from, l, to) in &self.edges {
            match out.iter_mut().find(|a| (a.from, a.to) == (from, to)) {
                Some(a) => a.labels.push(l),
                None => out.push(Arrow {
                    from,
                    to,
                    labels: vec![l],
                }),
            }
        }
        out
    }

    /// The automaton as a `[dfa]` table (transitions as listed).
    pub fn to_spec(&self) -> DfaSpec {
        let pick = |flags: &[bool]| -> Vec<String> {
            (0..self.states.len())
                .filter(|&q| flags[q])
                .map(|q| self.states[q].clone())
                .collect()
        };
        DfaSpec {
            states: self.states.clone(),
            initial: self.states[self.initial].clone(),
            accepting: pick(&self.accepting),
            rejecting: pick(&self.rejecting),
            transitions: self
                .edges
                .iter()
                .map(|&(f, l, t)| TransitionSpec {
                    from: self.states[f].clone(),
                    label: self.labels[l].clone(),
                    to: self.states[t].clone(),
                })
                .collect(),
        }
    }

    /// Label indices as `a, b, c`.
    pub fn label_list(&self, labels: &[usize]) -> String {
        let names: Vec<&str> = labels.iter().map(|&l| self.labels[l].as_str()).collect();
        names.join(", ")
    }

    /// A plain-text table of states and transitions.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        s.push_str(&format!(
            "states ({}): {}\n",
            self.states.len(),
            self.states.join(", ")
        ));
        s.push_str(&format!("initial: {}\n", self.states[self.initial]));
        let names = |flags: &[bool]| {
            let v: Vec<&str> = self
                .states
                .iter()
                .zip(flags)
                .filter(|(_, &f)| f)
                .map(|(s, _)| s.as_str())
                .collect();
            if v.is_empty() {
                "(none)".to_string()
            } else {
                v.join(", ")
            }
        };
        s.push_str(&format!("accepting: {}\n", names(&self.accepting)));
        s.push_str(&format!("rejecting: {}\n", names(&self.rejecting)));
        s.push_str(&format!("labels: {}\n", self.labels.join(", ")));
        s.push_str("transitions:\n");
        for &(f, l, t) in &self.edges {
            s.push_str(&format!(
                "  {} --{}--> {}\n",
                self.states[f], self.labels[l], self.states[t]
            ));
        }
        s
    }
}

/// The transitions between two states, as one arrow of a drawing.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Arrow {
    pub from: usize,
    pub to: usize,
    /// Label indices, in file order.
    pub labels: Vec<usize>,
}

/// A word of label indices as `[a, b]`, each index naming `names[index]`.
pub fn show_word(names: &[String], word: &[usize]) -> String {
    let w: Vec<&str> = word.iter().map(|&l| names[l].as_str()).collect();
    format!("[{}]", w.join(", "))
}

/// Every word over `k` symbols of length at most `n`, in shortlex order
/// (the exhaustive checks of automata and of their inference).
pub fn words(k: usize, n: usize) -> Vec<Vec<usize>> {
    let mut out = vec![vec![]];
    let mut level: Vec<Vec<usize>> = vec![vec![]];
    for _ in 0..n {
        level = level
            .iter()
            .flat_map(|w| {
                (0..k).map(move |l| {
                    let mut v = w.clone();
                    v.push(l);
                    v
                })
            })
            .collect();
        out.extend(level.iter().cloned());
    }
    out
}

/// A string inside DOT double quotes: `\` and `"` escaped, line breaks as `\n`.
fn dot_escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels() -> Vec<String> {
        ["a", "b", "c"].iter().map(|s| s.to_string()).collect()
    }

    fn spec() -> DfaSpec {
        DfaSpec {
            states: vec!["s0".into(), "s1".into(), "done".into(), "dead".into()],
            initial: "s0".into(),
            accepting: vec!["done".into()],
            rejecting: vec!["dead".into()],
            transitions: vec![
                TransitionSpec {
                    from: "s0".into(),
                    label: "a".into(),
                    to: "s1".into(),
                },
                TransitionSpec {
                    from: "s1".into(),
                    label: "b".into(),
                    to: "done".into(),
                },
                TransitionSpec {
                    from: "s0".into(),
                    label: "c".into(),
                    to: "dead".into(),
                },
            ],
        }
    }

    #[test]
    fn accepts_in_order_and_ignores_unmatched_labels() {
        let d = Dfa::from_spec(&spec(), &labels(), "t").unwrap();
        assert!(d.accepts(&["a", "b"]).unwrap());
        assert!(d.accepts(&["b", "a", "c", "b"]).unwrap());
        assert!(!d.accepts(&["b", "a"]).unwrap());
        assert_eq!(d.state_name(d.run(&["c", "a", "b"]).unwrap()), "dead");
    }

    #[test]
    fn advance_consumes_labels_in_reported_order() {
        let d = Dfa::from_spec(&spec(), &labels(), "t").unwrap();
        let mut l = Labels::new();
        l.push(0);
        l.push(1);
        assert_eq!(d.state_name(d.advance(0, &l)), "done");
        let mut l = Labels::new();
        l.push(1);
        l.push(0);
        assert_eq!(d.state_name(d.advance(0, &l)), "s1");
    }

    #[test]
    fn rejects_undefined_state() {
        let mut s = spec();
        s.transitions[0].to = "nowhere".into();
        let e = Dfa::from_spec(&s, &labels(), "f.toml").unwrap_err();
        assert!(e.to_string().contains("undefined state `nowhere`"), "{e}");
        assert_eq!(e.key, "dfa.transitions[0].to");
    }

    #[test]
    fn rejects_unknown_label() {
        let mut s = spec();
        s.transitions[1].label = "zzz".into();
        let e = Dfa::from_spec(&s, &labels(), "f").unwrap_err();
        assert!(e.message.contains("label `zzz` is never emitted"), "{e}");
        assert!(e.message.contains("a, b, c"), "{e}");
    }

    #[test]
    fn rejects_nondeterminism() {
        let mut s = spec();
        s.transitions.push(TransitionSpec {
            from: "s0".into(),
            label: "a".into(),
            to: "done".into(),
        });
        let e = Dfa::from_spec(&s, &labels(), "f").unwrap_err();
        assert!(e.message.contains("nondeterministic"), "{e}");
    }

    #[test]
    fn rejects_unreachable_accepting_state() {
        let mut s = spec();
        s.transitions.remove(1);
        let e = Dfa::from_spec(&s, &labels(), "f").unwrap_err();
        assert!(e.message.contains("unreachable"), "{e}");
    }

    #[test]
    fn rejects_non_sink_rejecting_state() {
        let mut s = spec();
        s.transitions.push(TransitionSpec {
            from: "dead".into(),
            label: "a".into(),
            to: "s0".into(),
        });
        let e = Dfa::from_spec(&s, &labels(), "f").unwrap_err();
        assert!(e.message.contains("must be a sink"), "{e}");
    }

    #[test]
    fn dot_export_names_every_state() {
        let d = Dfa::from_spec(&spec(), &labels(), "t").unwrap();
        let dot = d.to_dot("x");
        for s in ["s0", "s1", "done", "dead"] {
            assert!(dot.contains(&format!("label=\"{s}\"")));
        }
        assert!(dot.contains("doublecircle"));
    }
}
