//! Orchestration: obtaining teachers and running (method × seed) students in
//! parallel with resume ([`runner`]), the domain-shift sweep over one target
//! key ([`sweep`]) and the studies over several keys, either side of the
//! transfer, sampled contexts and the misleading teacher ([`study`],
//! figures in [`study_figures`], the teacher acting alone on the target in
//! [`teacher_on_target`]), the evaluation on held-out instances
//! ([`benchmark`], its randomized-teacher arm in [`randomized`]), the
//! equal-budget hyperparameter search ([`tune`], what it prints for the file in [`tune_snippets`]), and writing the report of a
//! results directory ([`report`]: summaries, figures, `summary.md`).

pub mod batch;
pub mod benchmark;
pub mod merge;
pub mod part;
pub mod randomized;
pub mod report;
pub mod runner;
pub mod shard;
pub mod study;
pub mod study_cells;
pub mod study_figures;
pub mod sweep;
pub mod teacher_on_target;
pub mod tune;
pub mod tune_snippets;
