//! Experiment results on disk ([`results`]), their statistics ([`stats`],
//! [`prepared`], [`aggregate`], [`compare`]), the paper's claims ([`claims`]), the summary
//! of an environment ([`summary`], the entry point) and the text of
//! `summary.md` ([`report`]). Nothing here draws or writes figures: that is
//! [`crate::plot`], and writing a whole report is
//! [`crate::orchestrate::report`].

pub mod across;
pub mod aggregate;
pub mod claims;
pub mod compare;
pub mod diagnostics;
pub mod options;
pub mod prepared;
pub mod protocol;
pub mod report;
pub mod results;
pub mod run_csv;
pub mod score;
pub mod stats;
pub mod summary;
pub mod survival;
pub mod synthetic;

pub use results::{load_results, EnvResults, ResultsTree, RunData};
pub use summary::{summarize_env, EnvSummary, StatsConfig};
