//! Orchestration: obtaining teachers and running (method × seed) students in
//! parallel with resume ([`runner`]), the domain-shift sweep ([`sweep`]) and
//! the equal-budget hyperparameter search ([`tune`]).

pub mod runner;
pub mod sweep;
pub mod tune;
