//! The task automaton inferred from traces (`cadent dfa ENV --infer`).
//!
//! The learner sees what an agent sees: each step's labels and reward
//! ([`traces`]), read with the file's `[rewards]` constants and never its
//! `[dfa]`. The file's automaton is used only afterwards, to check the
//! result ([`equivalence`]); the teacher policy that may have produced the
//! traces acts on it, see [`traces`]. Method (`docs/AUTOMATA.md` has the
//! long form):
//!
//! 1. **Event words** ([`sample`]). Steps become label events; the reward
//!    times them: a label whose step paid a subgoal is a candidate
//!    transition, an unpaid label a self-loop, the completion step's last
//!    label the completion, a terminal label on a failing step the failure.
//!    Completed episodes are positive examples, failed ones negative, and
//!    every proper prefix is "still running" (neither).
//! 2. **Prefix tree** ([`rpni::Pta`]) of the event words, with unpaid
//!    events as loops and each transition's payment as its output.
//! 3. **Resources.** A label paid more than once in one episode (wood
//!    pieces, tools) may be counted by the reward without being counted by
//!    the task. For each such label, in alphabet order, the learner tries
//!    to make its events self-loops everywhere, and keeps that if the
//!    sample still has no contradiction (no word both completed and
//!    running, no `(prefix, label)` both paid and unpaid) and every
//!    prefix where such a paid loop happens is left by some subgoal
//!    event (a subgoal reward is paid on the way to a transition: a
//!    state that pays subgoals but is left only by completion or failure
//!    would pay for nothing).
//! 4. **State merging**: RPNI ([`rpni::rpni`], Oncina & García 1992) on
//!    that prefix tree, with merges restricted to prefixes that achieved
//!    the same subgoals: the same number of advancing events of each label
//!    (their Parikh vectors), and any two ends of the same kind (completed,
//!    failed), which are sinks. Subgoals are progress, so a state is a set
//!    of achieved subgoals; the order in which they were achieved is
//!    forgotten unless the sample shows it matters (then RPNI refuses the
//!    merge). This is the subgoal-automaton view of Toro Icarte et al.'s
//!    reward machines (2018; learnt from traces in LRM, NeurIPS 2019) and of
//!    Furelos-Blanco et al.'s subgoal automata (AAAI 2020), with RPNI's
//!    merge test as the consistency check.
//! 5. **Unobserved events.** A label without a transition leaves the
//!    state unchanged (the `[dfa]` convention), which is how events never
//!    seen in a state are generalised, with one exception: a *terminal*
//!    label (every occurrence ended its episode) that was seen failing
//!    cannot leave the task running, so where it was not seen it leads to
//!    the rejecting sink (Dungeon Quest's `dragon` fails wherever it was
//!    not seen to complete).
//! 6. **Output**: the states in breadth-first order from the initial one,
//!    named `q0, q1, …`; transitions for the advancing events.
//!
//! What this cannot learn: cycles (an automaton that returns to an earlier
//! state), and transitions the traces never show (the policy must reach
//! every subgoal in every order the task allows).

pub mod rpni;
pub mod sample;
pub mod traces;

/// The equivalence check of two automata (it lives with them, [`crate::dfa`]).
pub use crate::dfa::equivalence;

use crate::dfa::{show_word, DfaSpec, TransitionSpec};
use crate::error::{Error, Result};
use rpni::{Class, Contradiction, Learnt, Output, Pta};
use sample::{Sample, Word};

/// Length up to which `cadent dfa --infer` checks equivalence with the
/// file's automaton (on every label word; the product search also tells
/// whether the two agree on every longer word).
pub const CHECK_LENGTH: usize = 10;

/// What [`learn`] found.
#[derive(Clone, Debug)]
pub struct Inference {
    /// The automaton in the `[dfa]` form.
    pub spec: DfaSpec,
    /// Labels some episode paid more than once (resource candidates).
    pub repeated: Vec<usize>,
    /// Of those, the ones made self-loops everywhere.
    pub noop: Vec<usize>,
    /// Terminal labels seen failing: they lead to the rejecting sink from
    /// every state they were not seen in.
    pub failing: Vec<usize>,
    /// Transitions so added.
    pub failures_added: usize,
    /// Prefix-tree nodes the merging started from.
    pub pta_nodes: usize,
    /// RPNI's result (states in the order of `spec.states`).
    pub learnt: Learnt,
}

/// The prefix tree of `sample` with the subgoal events of `noop` labels as
/// loops.
fn prefix_tree(sample: &Sample, noop: &[bool]) -> std::result::Result<Pta, (usize, Contradiction)> {
    let mut pta = Pta::new(sample.n_labels);
    for (i, w) in sample.words.iter().enumerate() {
        pta.add(&w.symbols(noop), Class::Neutral, w.class())
            .map_err(|c| (i, c))?;
    }
    Ok(pta.canonical())
}

/// Every node with a paid loop is left by a subgoal event.
fn paid_loops_lead_on(pta: &Pta) -> bool {
    (0..pta.len()).all(|u| {
        let edges: Vec<_> = (0..pta.n_labels()).filter_map(|l| pta.edge(u, l)).collect();
        let paid_loop = edges
            .iter()
            .any(|e| e.to == u && e.output == Output::Subgoal);
        !paid_loop
            || edges
                .iter()
                .any(|e| e.to != u && e.output == Output::Subgoal)
    })
}

/// Learns the automaton of `sample`, whose label indices name `labels`.
pub fn learn(sample: &Sample, labels: &[String]) -> Result<Inference> {
    let n = labels.len();
    let mut noop = vec![false; n];
    let base = prefix_tree(sample, &noop).map_err(|(i, c)| {
        Error::Input(format!(
            "the traces contradict themselves, so no automaton over the labels explains them: episode {i}, after the labels {}{}: {}",
            show_word(labels, &c.prefix),
            c.label.map(|l| format!(" then `{}`", labels[l])).unwrap_or_default(),
            c.what
        ))
    })?;
    let repeated: Vec<usize> = (0..n)
        .filter(|&l| sample.words.iter().any(|w| paid_count(w, l) > 1))
        .collect();
    for &l in &repeated {
        noop[l] = true;
        let ok = prefix_tree(sample, &noop).is_ok_and(|p| paid_loops_lead_on(&p));
        noop[l] = ok;
    }
    let pta = if noop.iter().any(|&x| x) {
        prefix_tree(sample, &noop).expect("checked")
    } else {
        base
    };
    let ends = |c: Class| matches!(c, Class::Accept | Class::Reject);
    let mut learnt = rpni::rpni(&pta, |r, b| {
        pta.counts(r) == pta.counts(b) || (ends(pta.class(r)) && pta.class(r) == pta.class(b))
    });
    // A terminal label seen failing fails wherever it was not seen.
    let failing: Vec<usize> = (0..n)
        .filter(|&l| {
            sample.terminal[l]
                && sample.words.iter().any(|w| {
                    w.events
                        .iter()
                        .any(|e| e.label == l && e.output == Output::Failure)
                })
        })
        .collect();
    let mut failures_added = 0;
    if let Some(dead) = learnt.states.iter().position(|s| s.class == Class::Reject) {
        for st in learnt.states.iter_mut() {
            if ends(st.class) {
                continue;
            }
            for &l in &failing {
                if st.next[l].is_none() {
                    st.next[l] = Some((dead, Output::Failure));
                    failures_added += 1;
                }
            }
        }
        renumber_breadth_first(&mut learnt);
    }
    let names: Vec<String> = (0..learnt.states.len()).map(|i| format!("q{i}")).collect();
    let pick = |c: Class| -> Vec<String> {
        learnt
            .states
            .iter()
            .zip(&names)
            .filter(|(s, _)| s.class == c)
            .map(|(_, n)| n.clone())
            .collect()
    };
    let accepting = pick(Class::Accept);
    if accepting.is_empty() {
        return Err(Error::Input(format!(
            "no episode completed the task ({} episodes: {} failed, {} still running at the step limit), so there is no accepting state to learn; use more episodes or --policy teacher",
            sample.stats.episodes,
            sample.stats.failed + sample.stats.failed_unattributed,
            sample.stats.running + sample.stats.cut
        )));
    }
    let mut transitions = Vec::new();
    for (i, s) in learnt.states.iter().enumerate() {
        for (l, next) in s.next.iter().enumerate() {
            if let Some((t, _)) = *next {
                if t != i {
                    transitions.push(TransitionSpec {
                        from: names[i].clone(),
                        label: labels[l].clone(),
                        to: names[t].clone(),
                    });
                }
            }
        }
    }
    let spec = DfaSpec {
        states: names.clone(),
        initial: names[0].clone(),
        accepting,
        rejecting: pick(Class::Reject),
        transitions,
    };
    Ok(Inference {
        spec,
        noop: (0..n).filter(|&l| noop[l]).collect(),
        repeated,
        failing,
        failures_added,
        pta_nodes: pta.len(),
        learnt,
    })
}

/// Renumbers the states breadth first from state 0 (labels in order).
fn renumber_breadth_first(learnt: &mut Learnt) {
    let n = learnt.states.len();
    let mut index = vec![usize::MAX; n];
    let mut order = vec![0];
    index[0] = 0;
    let mut i = 0;
    while i < order.len() {
        for (t, _) in learnt.states[order[i]].next.iter().flatten() {
            if index[*t] == usize::MAX {
                index[*t] = order.len();
                order.push(*t);
            }
        }
        i += 1;
    }
    let old = std::mem::take(&mut learnt.states);
    learnt.states = order
        .iter()
        .map(|&o| {
            let mut st = old[o].clone();
            for (t, _) in st.next.iter_mut().flatten() {
                *t = index[*t];
            }
            st
        })
        .collect();
}

fn paid_count(w: &Word, label: usize) -> usize {
    w.events
        .iter()
        .filter(|e| e.label == label && e.output == Output::Subgoal)
        .count()
}

/// A TOML string literal.
fn quote(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// `spec` as an environment file's `[dfa]` table, after `comments` (one
/// `# ` line each).
pub fn to_toml(spec: &DfaSpec, comments: &[String]) -> String {
    let list = |v: &[String]| v.iter().map(|s| quote(s)).collect::<Vec<_>>().join(", ");
    let mut s = String::new();
    for c in comments {
        for line in c.lines() {
            s.push_str(&format!("# {line}\n").replace("# \n", "#\n"));
        }
    }
    s.push_str("[dfa]\n");
    s.push_str(&format!("states = [{}]\n", list(&spec.states)));
    s.push_str(&format!("initial = {}\n", quote(&spec.initial)));
    s.push_str(&format!("accepting = [{}]\n", list(&spec.accepting)));
    s.push_str(&format!("rejecting = [{}]\n", list(&spec.rejecting)));
    s.push_str("transitions = [\n");
    for t in &spec.transitions {
        s.push_str(&format!(
            "  {{ from = {}, label = {}, to = {} }},\n",
            quote(&t.from),
            quote(&t.label),
            quote(&t.to)
        ));
    }
    s.push_str("]\n");
    s
}

#[cfg(test)]
mod tests {
    use super::sample::{Episode, StepRecord};
    use super::*;
    use crate::dfa::Dfa;
    use crate::env::context::Rewards;

    const R: Rewards = Rewards {
        step: -0.1,
        subgoal: 1.0,
        completion: 100.0,
        failure: 0.0,
    };

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    /// Episodes from label words: `+` after a word completes it on its last
    /// label, `!` fails it on its last label; each label of a word is its
    /// own step, paid `paid[label]` subgoals.
    fn episodes(words: &[&str], labels: &[&str], paid: &[bool]) -> Vec<Episode> {
        words
            .iter()
            .map(|w| {
                let (body, end) = match w.chars().last() {
                    Some('+') => (&w[..w.len() - 1], Some(true)),
                    Some('!') => (&w[..w.len() - 1], Some(false)),
                    _ => (*w, None),
                };
                let ls: Vec<usize> = body
                    .split_whitespace()
                    .map(|x| labels.iter().position(|l| *l == x).unwrap())
                    .collect();
                let mut steps: Vec<StepRecord> = ls
                    .iter()
                    .map(|&l| StepRecord {
                        labels: vec![l],
                        reward: R.step + if paid[l] { R.subgoal } else { 0.0 },
                        terminated: false,
                        truncated: false,
                    })
                    .collect();
                if let Some(done) = end {
                    let last = steps.last_mut().unwrap();
                    last.terminated = true;
                    last.reward = R.step + if done { R.completion } else { R.failure };
                } else {
                    steps.push(StepRecord {
                        labels: vec![],
                        reward: R.step,
                        terminated: false,
                        truncated: true,
                    });
                }
                Episode { steps }
            })
            .collect()
    }

    fn infer(words: &[&str], labels: &[&str], paid: &[bool]) -> (Inference, Dfa) {
        let eps = episodes(words, labels, paid);
        let s = sample::decode(&eps, &R, labels.len()).unwrap();
        let inf = learn(&s, &names(labels)).unwrap();
        let dfa = Dfa::from_spec(&inf.spec, &names(labels), "inferred").unwrap();
        (inf, dfa)
    }

    fn verdict(d: &Dfa, w: &str) -> equivalence::Verdict {
        let ws: Vec<&str> = w.split_whitespace().collect();
        equivalence::Verdict::of(d, d.run(&ws).unwrap())
    }

    #[test]
    fn subgoals_in_either_order_share_a_state() {
        // `a` and `b` in either order, then `c`; `c` too early fails.
        let labels = ["a", "b", "c"];
        let (inf, d) = infer(
            &["a b c+", "b a c+", "c!", "a c!", "b c!", "a", "b"],
            &labels,
            &[true, true, false],
        );
        use equivalence::Verdict::*;
        // start, a, b, ab, done, dead.
        assert_eq!(inf.spec.states.len(), 6, "{:?}", inf.spec);
        assert_eq!(verdict(&d, "b a c"), Accepted);
        assert_eq!(verdict(&d, "a a b c"), Accepted);
        assert_eq!(verdict(&d, "a c"), Rejected);
        // A label never seen in a state leaves it unchanged.
        assert_eq!(verdict(&d, "c"), Rejected);
        assert_eq!(verdict(&d, "a b"), Neither);
        assert_eq!(inf.spec.rejecting.len(), 1);
    }

    #[test]
    fn a_terminal_label_seen_failing_fails_wherever_it_was_not_seen() {
        // `c` ends every episode: it completes after `a b` and fails at the
        // start; after `a` alone it was never tried.
        let labels = ["a", "b", "c"];
        let (inf, d) = infer(&["a b c+", "c!", "a"], &labels, &[true, true, false]);
        assert_eq!(inf.failing, vec![2]);
        use equivalence::Verdict::*;
        assert_eq!(verdict(&d, "a c"), Rejected);
        assert_eq!(verdict(&d, "a b c"), Accepted);
        // `b` alone was never seen: it leaves the start unchanged.
        assert_eq!(verdict(&d, "b c"), Rejected);
        // States are still numbered breadth first.
        assert_eq!(inf.spec.transitions[0].from, "q0");
        assert_eq!(inf.spec.transitions[0].to, "q1");
        // Without a failure of `c` in the sample, `c` elsewhere stays a loop.
        let (inf, d) = infer(&["a b c+", "a"], &labels, &[true, true, false]);
        assert!(inf.failing.is_empty() && inf.spec.rejecting.is_empty());
        assert_eq!(verdict(&d, "a c"), Neither);
    }

    #[test]
    fn plain_rpni_would_merge_what_the_subgoal_counts_keep_apart() {
        // With `a` then `b` only ever seen in that order, plain RPNI folds
        // the `a` state into the start (nothing contradicts it) and then
        // accepts `b c`; the subgoal-count restriction keeps `a` a milestone.
        let labels = ["a", "b", "c"];
        let words = ["a b c+", "a b", "a"];
        let (_, d) = infer(&words, &labels, &[true, true, false]);
        assert_eq!(verdict(&d, "b c"), equivalence::Verdict::Neither);
        let eps = episodes(&words, &labels, &[true, true, false]);
        let s = sample::decode(&eps, &R, 3).unwrap();
        let pta = prefix_tree(&s, &[false; 3]).unwrap();
        let plain = rpni::rpni(&pta, |_, _| true);
        let st = plain.run(&[1, 2]);
        assert_eq!(plain.states[st].class, Class::Accept);
    }

    #[test]
    fn a_resource_paid_per_piece_becomes_a_self_loop() {
        // Blind Craftsman in small: wood (w) paid per piece, factory (f)
        // paid per tool, two tools then home (h). Carrying up to two
        // pieces, three schedules.
        let labels = ["w", "f", "h"];
        let words = ["w f w f h+", "w w f f h+", "w f w", "w w f", "w", "w w"];
        let (inf, d) = infer(&words, &labels, &[true, true, false]);
        assert_eq!(inf.repeated, vec![0, 1]);
        assert_eq!(inf.noop, vec![0], "wood is a resource, factory a milestone");
        // Tools are counted, wood is not: f f h is accepted, w w h is not.
        use equivalence::Verdict::*;
        assert_eq!(verdict(&d, "f f h"), Accepted);
        assert_eq!(verdict(&d, "w w h"), Neither);
        assert_eq!(verdict(&d, "f h"), Neither);
        assert_eq!(inf.spec.states.len(), 4, "{:?}", inf.spec);
    }

    #[test]
    fn a_label_paid_once_per_episode_is_a_milestone() {
        // `k` is paid once per episode: it is never made a loop even though
        // nothing in the sample shows `c` without it.
        let labels = ["k", "c", "d"];
        let (inf, d) = infer(
            &["k c d+", "k d!", "d!", "k"],
            &labels,
            &[true, true, false],
        );
        assert!(inf.repeated.is_empty() && inf.noop.is_empty());
        assert_eq!(verdict(&d, "c d"), equivalence::Verdict::Rejected);
        assert_eq!(verdict(&d, "k k c d"), equivalence::Verdict::Accepted);
    }

    #[test]
    fn unpaid_events_are_loops_and_a_missing_completion_is_an_error() {
        // `x` is emitted but never paid: a loop wherever it happens.
        let labels = ["a", "x", "b"];
        let (inf, d) = infer(&["x a x b+", "a x", "x"], &labels, &[true, false, false]);
        assert!(inf.spec.transitions.iter().all(|t| t.label != "x"));
        assert_eq!(verdict(&d, "x x a x b"), equivalence::Verdict::Accepted);
        let eps = episodes(&["a x", "x"], &labels, &[true, false, false]);
        let s = sample::decode(&eps, &R, 3).unwrap();
        let e = learn(&s, &names(&labels)).unwrap_err();
        assert!(
            e.to_string().contains("no episode completed the task"),
            "{e}"
        );
    }

    #[test]
    fn toml_output_parses_back_to_the_same_table() {
        let labels = ["a", "b", "c"];
        let (inf, _) = infer(&["a b c+", "c!"], &labels, &[true, true, false]);
        let text = to_toml(&inf.spec, &["inferred\nby a test".into()]);
        assert!(
            text.starts_with("# inferred\n# by a test\n[dfa]\n"),
            "{text}"
        );
        #[derive(serde::Deserialize)]
        struct File {
            dfa: DfaSpec,
        }
        let back: File = toml::from_str(&text).unwrap();
        assert_eq!(back.dfa, inf.spec);
        // States are named in breadth-first order from the initial state.
        assert_eq!(inf.spec.initial, "q0");
        assert_eq!(inf.spec.transitions[0].from, "q0");
    }
}
