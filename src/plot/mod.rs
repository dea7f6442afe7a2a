//! Figures with plotters, as SVG and PNG: learning curves with a shaded
//! standard-error band, the ablation figure, trust curves, and the task
//! automaton (DOT, and SVG/PNG drawn here, no Graphviz needed).
//!
//! [`chart`] draws any [`Figure`] (titled panels of mean-and-band series with
//! a legend beside each panel) to either backend; [`figures`] decides which
//! figures an environment's [`crate::analysis::EnvSummary`] gets; [`dfa`]
//! and [`dfa_draw`] draw the automaton. Text is laid out with the system's sans-serif font
//! (plotters' `ttf` feature through font-kit/fontconfig), so a machine needs
//! one installed font (DejaVu here); without one, drawing fails with an error
//! that says so rather than producing an unreadable picture.

pub mod chart;
pub mod dfa;
pub mod dfa_draw;
pub mod figures;
pub mod heatmap;
pub mod render;
pub mod style;
pub mod verdicts;

pub use chart::{Figure, HLine, Panel, Series};
pub use figures::{env_figures, suite_figures, write_env_figures, write_figures};
