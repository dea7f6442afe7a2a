//! The report of a results directory, rebuilt from the run CSVs alone (this
//! is what `cadent plot DIR` does, and what `cadent experiment` ends with):
//!
//! ```text
//! DIR/summary.md                      claims beside measurements, tables per environment, definitions
//! DIR/<env>/summary.json              every statistic and curve (serde of EnvSummary)
//! DIR/<env>/figures/*.svg, *.png      the figures of crate::plot::figures
//! DIR/<env>/figures/dfa.dot, dfa.svg, dfa.png   the task automaton (drawn by crate::plot::dfa)
//! DIR/figures/*.svg, *.png            with two or more environments: one panel per environment
//! DIR/across.json                     with two or more environments: scores across them (analysis::across)
//! ```
//!
//! The statistics and the text of `summary.md` are [`crate::analysis`], the
//! figures [`crate::plot`]; this module reads, computes and writes. Every
//! file is written atomically, and the same inputs give byte-identical
//! `summary.json`, `summary.md` and SVG files (no timestamps or absolute
//! paths; fixed orders; seeded bootstrap).

use crate::analysis::report::{markdown, DfaStatus};
use crate::analysis::{load_results, summarize_env, EnvResults, EnvSummary, StatsConfig};
use crate::error::{Error, Result};
use crate::plot::dfa::{write_dfa_figures, DfaFigures};
use crate::plot::figures::{suite_figures, write_env_figures, write_figures};
use crate::store::atomic_write;
use std::path::{Path, PathBuf};

/// What [`write_report_with`] computes and writes.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportOptions {
    /// How the statistics are computed.
    pub stats: StatsConfig,
    /// Write figures (SVG and PNG); `false` writes only the summaries.
    pub figures: bool,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            stats: StatsConfig::default(),
            figures: true,
        }
    }
}

/// What was written.
#[derive(Debug, Clone)]
pub struct Report {
    pub summaries: Vec<EnvSummary>,
    /// Every file written, in writing order.
    pub files: Vec<PathBuf>,
    /// The automaton figures per environment (same order as `summaries`);
    /// `None` without an automaton (no run manifest and no `dfa.dot`) or
    /// when figures are off.
    pub dfa: Vec<Option<DfaFigures>>,
}

/// [`write_report_with`] with the default options.
pub fn write_report(dir: &Path) -> Result<Report> {
    write_report_with(dir, &ReportOptions::default())
}

/// Reads every run under `dir`, computes each environment's summary, and
/// writes `summary.json` per environment, the figures, and `dir/summary.md`.
pub fn write_report_with(dir: &Path, opts: &ReportOptions) -> Result<Report> {
    opts.stats.validate()?;
    let tree = load_results(dir)?;
    let mut report = Report {
        summaries: Vec::new(),
        files: Vec::new(),
        dfa: Vec::new(),
    };
    for env in &tree.envs {
        write_env(dir, env, opts, &mut report)?;
    }
    if opts.figures {
        let suite = suite_figures(&report.summaries);
        report
            .files
            .extend(write_figures(&dir.join("figures"), suite)?);
    }
    let md_path = dir.join("summary.md");
    let dfa: Vec<Option<DfaStatus>> = report
        .dfa
        .iter()
        .map(|d| d.as_ref().map(DfaFigures::status))
        .collect();
    let across = crate::analysis::across::across(&report.summaries, &opts.stats);
    if let Some(a) = &across {
        let path = dir.join("across.json");
        let mut json = serde_json::to_string_pretty(a).map_err(|e| {
            Error::Other(format!("serializing the scores across environments: {e}"))
        })?;
        json.push('\n');
        atomic_write(&path, json.as_bytes())?;
        report.files.push(path);
    }
    let md = markdown(&report.summaries, across.as_ref(), &dfa, opts.figures);
    atomic_write(&md_path, md.as_bytes())?;
    report.files.push(md_path);
    Ok(report)
}

/// One environment: its `summary.json`, figures and automaton diagram.
fn write_env(
    dir: &Path,
    env: &EnvResults,
    opts: &ReportOptions,
    report: &mut Report,
) -> Result<()> {
    let summary = summarize_env(env, &opts.stats)?;
    let env_dir = dir.join(&env.env);
    let json_path = env_dir.join("summary.json");
    let mut json = serde_json::to_string_pretty(&summary)
        .map_err(|e| Error::Other(format!("serializing the summary of {}: {e}", env.env)))?;
    json.push('\n');
    atomic_write(&json_path, json.as_bytes())?;
    report.files.push(json_path);
    let mut dfa = None;
    if opts.figures {
        let fig_dir = env_dir.join("figures");
        report.files.extend(write_env_figures(&fig_dir, &summary)?);
        if let Some(d) = write_dfa_figures(&fig_dir, env)? {
            report.files.extend(d.files());
            dfa = Some(d);
        }
    }
    report.summaries.push(summary);
    report.dfa.push(dfa);
    Ok(())
}
