//! Where an environment's summary takes its threshold, its score's return
//! range and its `[selection]` from: the environment file the runs were made
//! with (every run manifest carries the resolved file), or, for results
//! without manifests, the built-in file of the same name; the statistics
//! options `threshold` and `return_range` replace the file's values.
//!
//! The values are declared, never derived from the runs: a threshold placed
//! between the methods' worst start and best finish moved whenever a method
//! was added or removed ([`crate::evaluation`]).

use super::options::StatsConfig;
use super::results::EnvResults;
use crate::config::{evaluation_defaults, EnvConfig, EnvFile};
use crate::evaluation::{ResolvedEvaluation, Selection};

/// What the summary of one environment is judged by.
#[derive(Debug, Clone, PartialEq)]
pub struct Declared {
    pub threshold: Option<f64>,
    pub threshold_source: String,
    pub return_range: Option<(f64, f64)>,
    pub return_range_source: String,
    pub selection: Option<Selection>,
}

/// The environment file behind the runs (the first manifest's, in method
/// and seed order; a warning when manifests disagree on `[evaluation]` or
/// `[selection]`), else the built-in file of the same name.
fn env_file(env: &EnvResults, warnings: &mut Vec<String>) -> Option<(EnvFile, String)> {
    let files: Vec<&EnvFile> = env
        .methods
        .values()
        .flatten()
        .filter_map(|r| r.manifest.as_ref().map(|m| &m.config))
        .collect();
    if let Some(first) = files.first() {
        let differs = files
            .iter()
            .any(|f| f.evaluation != first.evaluation || f.selection != first.selection);
        if differs {
            warnings.push(format!(
                "the runs of `{}` were made with environment files whose `[evaluation]` or `[selection]` differ; the summary uses the first run's",
                env.env
            ));
        }
        return Some((
            (*first).clone(),
            "the environment file of the runs".to_string(),
        ));
    }
    EnvConfig::load(&env.env, &[])
        .ok()
        .filter(|c| matches!(c.origin, crate::config::Origin::Builtin(_)))
        .map(|c| {
            (
                c.file,
                format!(
                    "the built-in `{}` file (the runs have no manifests)",
                    env.env
                ),
            )
        })
}

/// The protocol of `env` (see the module doc).
pub fn declared(env: &EnvResults, cfg: &StatsConfig, warnings: &mut Vec<String>) -> Declared {
    let file = env_file(env, warnings);
    let resolved: Option<ResolvedEvaluation> = file
        .as_ref()
        .map(|(f, _)| f.evaluation.resolve(&evaluation_defaults(f)));
    let from = |declared: bool, what: &str| -> String {
        match &file {
            Some((_, src)) if declared => format!("declared in {src}"),
            Some((_, src)) => format!("the default of `[evaluation]` ({what}; {src})"),
            None => String::new(),
        }
    };
    let (threshold, threshold_source) = match (cfg.threshold, resolved) {
        (Some(t), _) => (Some(t), "the statistics option `threshold`".to_string()),
        (None, Some(r)) => (
            Some(r.threshold),
            from(r.declared.0, "half the completion reward"),
        ),
        (None, None) => {
            warnings.push(format!(
                "no threshold for `{}`: its runs have no manifests and it is not a built-in environment; steps to threshold is not measured (set the statistics option `threshold`)",
                env.env
            ));
            (None, "none".to_string())
        }
    };
    let (return_range, return_range_source) = match (cfg.return_range, resolved) {
        (Some(r), _) => (Some(r), "the statistics option `return_range`".to_string()),
        (None, Some(r)) => (
            Some((r.return_min, r.return_max)),
            from(r.declared.1, "the worst and best returns the rewards allow"),
        ),
        (None, None) => (None, "none".to_string()),
    };
    Declared {
        threshold,
        threshold_source,
        return_range,
        return_range_source,
        selection: file.map(|(f, _)| f.selection),
    }
}
