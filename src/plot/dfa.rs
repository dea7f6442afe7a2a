//! The task automaton as a figure: `dfa.dot` is always written (Graphviz
//! DOT text, from `DIR/<env>/dfa.dot`); `dfa.svg` and `dfa.png` are rendered
//! with Graphviz `dot` when it is installed. When it is not, the outcome says
//! so, and the report repeats it, rather than failing.

use crate::analysis::report::DfaStatus;
use crate::error::{Error, Result};
use crate::store::atomic_write;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// What could be made of the automaton.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DfaFigures {
    /// `dfa.dot`, `dfa.svg` and `dfa.png` written.
    Rendered {
        dot: PathBuf,
        svg: PathBuf,
        png: PathBuf,
    },
    /// Only `dfa.dot`: Graphviz is not installed (or failed); the reason.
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

/// Runs `graphviz -T<format>` on `dot`; `Err(reason)` if it cannot.
fn run_graphviz(graphviz: &Path, format: &str, dot: &str) -> std::result::Result<Vec<u8>, String> {
    let mut child = Command::new(graphviz)
        .arg(format!("-T{format}"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                format!(
                    "Graphviz `{}` is not installed (not found on PATH); the DFA is given as DOT only (render it with `dot -Tsvg dfa.dot`)",
                    graphviz.display()
                )
            } else {
                format!("could not run Graphviz `{}`: {e}", graphviz.display())
            }
        })?;
    // Write stdin from a thread so a large output cannot deadlock the pipe.
    let mut stdin = child.stdin.take().expect("piped stdin");
    let input = dot.to_string();
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()));
    let out = child
        .wait_with_output()
        .map_err(|e| format!("Graphviz `{}` failed: {e}", graphviz.display()))?;
    let _ = writer.join();
    if !out.status.success() || out.stdout.is_empty() {
        return Err(format!(
            "Graphviz `{}` failed ({}): {}",
            graphviz.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    Ok(out.stdout)
}

/// Writes `dir/dfa.dot`, and `dir/dfa.svg` + `dir/dfa.png` when `graphviz`
/// (normally `dot`) runs.
pub fn write_dfa_figures(dir: &Path, dot_text: &str, graphviz: &Path) -> Result<DfaFigures> {
    let dot = dir.join("dfa.dot");
    atomic_write(&dot, dot_text.as_bytes())?;
    let rendered = run_graphviz(graphviz, "svg", dot_text)
        .and_then(|svg| Ok((svg, run_graphviz(graphviz, "png", dot_text)?)));
    match rendered {
        Ok((svg_bytes, png_bytes)) => {
            let svg = dir.join("dfa.svg");
            let png = dir.join("dfa.png");
            atomic_write(&svg, &svg_bytes)?;
            atomic_write(&png, &png_bytes)?;
            Ok(DfaFigures::Rendered { dot, svg, png })
        }
        Err(reason) => {
            // Do not leave diagrams of an earlier automaton beside the new DOT.
            for stale in ["dfa.svg", "dfa.png"] {
                let p = dir.join(stale);
                if p.exists() {
                    std::fs::remove_file(&p)
                        .map_err(|e| Error::io(format!("removing stale {}", p.display()), e))?;
                }
            }
            Ok(DfaFigures::DotOnly { dot, reason })
        }
    }
}
