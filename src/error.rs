//! Error types. Every error caused by what the user supplied (an environment
//! file, a map, a DFA, a `--set` override, a CLI argument) is an
//! [`Error::Input`]-class error, which the binary reports with exit code 2.

use std::fmt;

/// A problem with user-supplied configuration: names the file, the key and
/// what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    /// The environment file (a path, or `builtin:<name>`).
    pub file: String,
    /// Dotted key path inside the file (`learning.alpha`), empty when the
    /// problem is the file as a whole.
    pub key: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl ConfigError {
    pub fn new(
        file: impl Into<String>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        ConfigError {
            file: file.into(),
            key: key.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}: {}", self.file, self.message)
        } else {
            write!(f, "{}: `{}`: {}", self.file, self.key, self.message)
        }
    }
}

impl std::error::Error for ConfigError {}

/// Errors raised while stepping an environment.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnvError {
    #[error("invalid action {action}: this environment has actions 0..{n_actions} ({names})")]
    InvalidAction {
        action: usize,
        n_actions: usize,
        names: String,
    },
    #[error("step() called after the episode ended (terminated or truncated); call reset() first")]
    EpisodeOver,
    #[error("step() called before reset()")]
    NotReset,
    #[error("non-finite value in {what}: {value} (physics diverged; this is a bug or an unstable configuration)")]
    NonFinite { what: String, value: f64 },
    #[error("observation component `{component}` = {value} is not a state of this environment")]
    InvalidObservation { component: String, value: f64 },
    /// A continuous action of the wrong length or with a non-finite
    /// component, or given to an environment without continuous actions
    /// ([`crate::env::Env::step_continuous`]).
    #[error("invalid continuous action: {0}")]
    InvalidContinuousAction(String),
}

/// The crate's error type.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad user input (configuration, map, DFA, CLI argument): exit code 2.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Bad user input that is not tied to one file key.
    #[error("{0}")]
    Input(String),
    /// A runtime failure inside an environment.
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error("{context}: {source}")]
    Io {
        context: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Other(String),
}

impl Error {
    /// True when the error was caused by what the user supplied (exit code 2).
    pub fn is_input(&self) -> bool {
        matches!(self, Error::Config(_) | Error::Input(_))
    }

    pub fn io(context: impl Into<String>, source: std::io::Error) -> Self {
        Error::Io {
            context: context.into(),
            source,
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Range checks used by every configuration validator. Each returns a
/// [`ConfigError`] that names the key and the allowed range; NaN and
/// infinities are always rejected.
pub mod check {
    use super::ConfigError;

    /// Builds errors for one file.
    #[derive(Debug, Clone)]
    pub struct Checker<'a> {
        pub file: &'a str,
        pub prefix: String,
    }

    impl<'a> Checker<'a> {
        pub fn new(file: &'a str, prefix: impl Into<String>) -> Self {
            Checker {
                file,
                prefix: prefix.into(),
            }
        }

        /// A checker for a nested table (`prefix.name`).
        pub fn sub(&self, name: &str) -> Checker<'a> {
            Checker {
                file: self.file,
                prefix: self.key(name),
            }
        }

        pub fn key(&self, name: &str) -> String {
            if self.prefix.is_empty() {
                name.to_string()
            } else {
                format!("{}.{}", self.prefix, name)
            }
        }

        pub fn err(&self, name: &str, message: impl Into<String>) -> ConfigError {
            ConfigError::new(self.file, self.key(name), message)
        }

        pub fn finite(&self, name: &str, v: f64) -> Result<(), ConfigError> {
            if v.is_finite() {
                Ok(())
            } else {
                Err(self.err(name, format!("{v} is not a finite number")))
            }
        }

        /// `v > 0`, finite.
        pub fn positive(&self, name: &str, v: f64) -> Result<(), ConfigError> {
            self.finite(name, v)?;
            if v > 0.0 {
                Ok(())
            } else {
                Err(self.err(name, format!("{v} is out of range: must be > 0")))
            }
        }

        /// `v >= 0`, finite.
        pub fn non_negative(&self, name: &str, v: f64) -> Result<(), ConfigError> {
            self.finite(name, v)?;
            if v >= 0.0 {
                Ok(())
            } else {
                Err(self.err(name, format!("{v} is out of range: must be >= 0")))
            }
        }

        /// `lo <= v <= hi`, finite.
        pub fn closed(&self, name: &str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
            self.finite(name, v)?;
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(self.err(
                    name,
                    format!("{v} is out of range: must be in [{lo}, {hi}]"),
                ))
            }
        }

        /// `lo < v <= hi`, finite.
        pub fn left_open(&self, name: &str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
            self.finite(name, v)?;
            if v > lo && v <= hi {
                Ok(())
            } else {
                Err(self.err(
                    name,
                    format!("{v} is out of range: must be in ({lo}, {hi}]"),
                ))
            }
        }

        /// `lo <= v < hi`, finite.
        pub fn right_open(&self, name: &str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
            self.finite(name, v)?;
            if v >= lo && v < hi {
                Ok(())
            } else {
                Err(self.err(
                    name,
                    format!("{v} is out of range: must be in [{lo}, {hi})"),
                ))
            }
        }

        /// Integer `lo <= v <= hi`.
        pub fn count(&self, name: &str, v: u64, lo: u64, hi: u64) -> Result<(), ConfigError> {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(self.err(
                    name,
                    format!("{v} is out of range: must be an integer in [{lo}, {hi}]"),
                ))
            }
        }
    }
}
