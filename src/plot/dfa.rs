//! The task automaton as a figure, drawn with plotters (no Graphviz), from
//! the [`Dfa`] value itself: `cadent dfa --format svg|png` draws the loaded
//! configuration's automaton, and a report (`DIR/<env>/figures/dfa.dot`,
//! `dfa.svg`, `dfa.png`) the automaton its runs learnt with, as their
//! manifests record it (the resolved `[dfa]`). Both go through
//! [`Diagram::from_dfa`]; [`super::dfa_draw`] lays it out and draws it.
//!
//! What is drawn ([`Diagram`]): every state with its verdict, an arrow into
//! the initial state, one arrow per pair of states carrying every label
//! between them ([`Dfa::arrows`], the merge the DOT export uses too), and
//! the self-loops the automaton lists explicitly, lightly, above their state.

use crate::analysis::report::DfaStatus;
use crate::analysis::EnvResults;
use crate::dfa::Dfa;
use crate::error::{Error, Result};
use crate::store::atomic_write;
use std::path::{Path, PathBuf};

/// What could be made of the automaton.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DfaFigures {
    /// `dfa.dot`, `dfa.svg` and `dfa.png` written.
    Rendered {
        dot: PathBuf,
        svg: PathBuf,
        png: PathBuf,
    },
    /// Only `dfa.dot`, copied from the results: no run's manifest gives the
    /// automaton to draw; the reason.
    DotOnly { dot: PathBuf, reason: String },
}

impl DfaFigures {
    /// The files written.
    pub fn files(&self) -> Vec<PathBuf> {
        match self {
            DfaFigures::Rendered { dot, svg, png } => vec![dot.clone(), svg.clone(), png.clone()],
            DfaFigures::DotOnly { dot, .. } => vec![dot.clone()],
        }
    }

    /// What `summary.md` links ([`crate::analysis::report::markdown`]).
    pub fn status(&self) -> DfaStatus {
        match self {
            DfaFigures::Rendered { .. } => DfaStatus::Rendered,
            DfaFigures::DotOnly { reason, .. } => DfaStatus::DotOnly {
                reason: reason.clone(),
            },
        }
    }
}

/// One state of a drawing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DiagramState {
    pub name: String,
    pub accepting: bool,
    pub rejecting: bool,
    /// Labels of explicit self-loops (drawn lightly).
    pub self_loops: Vec<String>,
}

/// One arrow: all labels from `from` to `to`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DiagramEdge {
    pub from: usize,
    pub to: usize,
    pub labels: Vec<String>,
}

/// What is drawn of an automaton.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagram {
    pub title: String,
    pub states: Vec<DiagramState>,
    pub initial: usize,
    pub edges: Vec<DiagramEdge>,
}

impl Diagram {
    /// The drawing of `dfa` (parallel transitions merged, self-loops kept
    /// with their state).
    pub fn from_dfa(dfa: &Dfa, title: &str) -> Diagram {
        let mut states: Vec<DiagramState> = (0..dfa.n_states())
            .map(|q| DiagramState {
                name: dfa.state_name(q).to_string(),
                accepting: dfa.is_accepting(q),
                rejecting: dfa.is_rejecting(q),
                self_loops: Vec::new(),
            })
            .collect();
        let mut edges: Vec<DiagramEdge> = Vec::new();
        for a in dfa.arrows() {
            let labels = a.labels.iter().map(|&l| dfa.labels()[l].clone());
            if a.from == a.to {
                states[a.from].self_loops.extend(labels);
            } else {
                edges.push(DiagramEdge {
                    from: a.from,
                    to: a.to,
                    labels: labels.collect(),
                });
            }
        }
        Diagram {
            title: title.to_string(),
            states,
            initial: dfa.initial(),
            edges,
        }
    }
}

/// The automaton the runs of `env` learnt with: the resolved `[dfa]` of the
/// first run manifest (methods in table order, then seeds), validated over
/// the labels of its environment kind; why there is none otherwise.
pub fn recorded_dfa(env: &EnvResults) -> std::result::Result<Dfa, String> {
    let manifest = env
        .method_names()
        .iter()
        .flat_map(|m| &env.methods[m])
        .find_map(|r| r.manifest.as_ref())
        .ok_or("no run of it has a manifest, which records the automaton it learnt with")?;
    let file = &manifest.config;
    let labels = crate::config::kind_labels(file.env.kind).map_err(|e| e.to_string())?;
    Dfa::from_spec(&file.dfa, &labels, "the runs' manifest")
        .map_err(|e| format!("the automaton of its runs' manifest does not validate ({e})"))
}

/// Writes the automaton figures of `env` into `dir`: `dfa.dot`, `dfa.svg`
/// and `dfa.png` drawn from [`recorded_dfa`]; without it, a copy of the
/// results' `dfa.dot` only (and any earlier drawing removed), or nothing
/// when there is no `dfa.dot` either.
pub fn write_dfa_figures(dir: &Path, env: &EnvResults) -> Result<Option<DfaFigures>> {
    let dot = dir.join("dfa.dot");
    match recorded_dfa(env) {
        Ok(dfa) => {
            atomic_write(&dot, dfa.to_dot(&env.env).as_bytes())?;
            let d = Diagram::from_dfa(&dfa, &env.env);
            let svg = dir.join("dfa.svg");
            let png = dir.join("dfa.png");
            d.write(&svg)?;
            d.write(&png)?;
            Ok(Some(DfaFigures::Rendered { dot, svg, png }))
        }
        Err(why) => {
            let Some(text) = &env.dfa_dot else {
                return Ok(None);
            };
            atomic_write(&dot, text.as_bytes())?;
            // Do not leave diagrams of an earlier automaton beside the new DOT.
            for stale in ["dfa.svg", "dfa.png"] {
                let p = dir.join(stale);
                if p.exists() {
                    std::fs::remove_file(&p)
                        .map_err(|e| Error::io(format!("removing stale {}", p.display()), e))?;
                }
            }
            Ok(Some(DfaFigures::DotOnly {
                dot,
                reason: format!("It is not drawn: {why}"),
            }))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dfa::{DfaSpec, TransitionSpec};

    #[test]
    fn parallel_transitions_share_an_arrow_and_self_loops_stay_with_their_state() {
        let t = |f: &str, l: &str, to: &str| TransitionSpec {
            from: f.into(),
            label: l.into(),
            to: to.into(),
        };
        let spec = DfaSpec {
            states: vec!["s0".into(), "s1".into(), "done".into(), "dead".into()],
            initial: "s0".into(),
            accepting: vec!["done".into()],
            rejecting: vec!["dead".into()],
            transitions: vec![
                t("s0", "a", "s1"),
                t("s1", "b", "s1"),
                t("s0", "b", "s1"),
                t("s1", "c", "done"),
                t("s1", "a", "s1"),
                t("s0", "c", "dead"),
            ],
        };
        let labels: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
        let d = Diagram::from_dfa(&Dfa::from_spec(&spec, &labels, "t").unwrap(), "x");
        let arrows: Vec<(usize, usize, Vec<String>)> = d
            .edges
            .iter()
            .map(|e| (e.from, e.to, e.labels.clone()))
            .collect();
        let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        assert_eq!(
            arrows,
            [(0, 1, s(&["a", "b"])), (1, 2, s(&["c"])), (0, 3, s(&["c"]))]
        );
        assert_eq!(d.states[1].self_loops, s(&["b", "a"]));
        assert!(d.states[2].accepting && d.states[3].rejecting);
    }
}
