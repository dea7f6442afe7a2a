//! Orchestration: obtaining teachers and running (method × seed) students in
//! parallel with resume ([`runner`]), the domain-shift sweep ([`sweep`]), the
//! equal-budget hyperparameter search ([`tune`]), and writing the report of a
//! results directory ([`report`]: summaries, figures, `summary.md`).

pub mod merge;
pub mod report;
pub mod runner;
pub mod shard;
pub mod sweep;
pub mod tune;
