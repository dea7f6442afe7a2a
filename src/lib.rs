//! # cadent
//!
//! A physics-backed transfer-learning benchmark and the reference
//! implementation of CADENT (Context-Aware Distillation with
//! Experience-gated Transfer).

pub mod analysis;
pub mod cli;
pub mod config;
pub mod dfa;
pub mod discretize;
pub mod env;
pub mod error;
pub mod evaluation;
pub mod external;
pub mod infer;
pub mod learn;
pub mod mapping;
pub mod method;
pub mod orchestrate;
pub mod plot;
pub mod spaces;
pub mod store;

pub use config::EnvConfig;
pub use dfa::Dfa;
pub use env::{Env, Labels, Obs, Step, Variant};
pub use error::{ConfigError, EnvError, Error, Result};
pub use method::Method;
