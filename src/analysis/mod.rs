//! Experiment results on disk, their statistics, and the report (summary
//! tables and figures) built from them.

pub mod report;
pub mod results;
pub mod stats;
pub mod summary;
pub mod synthetic;

pub use report::{write_report, write_report_with, ReportOptions};
pub use results::{load_results, EnvResults, ResultsTree, RunData};
pub use summary::{summarize_env, EnvSummary, StatsConfig};
