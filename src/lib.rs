//! # cadent
//!
//! A physics-backed transfer-learning benchmark and the reference
//! implementation of CADENT (Context-Aware Distillation with
//! Experience-gated Transfer).

pub mod builtin;
pub mod config;
pub mod dfa;
pub mod discretize;
pub mod env;
pub mod error;
pub mod experiment;
pub mod learn;
pub mod plot;
pub mod render;
pub mod runner;
pub mod store;
pub mod sweep;
pub mod tune;

pub use config::EnvConfig;
pub use dfa::Dfa;
pub use env::{Env, Labels, Obs, Step, Variant};
pub use error::{ConfigError, EnvError, Error, Result};
