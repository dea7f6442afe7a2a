//! What an environment's parser is given: its name, rewards, DFA, the two
//! variant tables and where the file came from (for maps and messages).
//! Environments depend on this module only, never on [`crate::config`], which
//! builds an [`EnvContext`] from a parsed file.

use crate::dfa::DfaSpec;
use crate::env::{registry, Variant};
use crate::error::{check::Checker, ConfigError};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `[rewards]`: the reward convention of the Automaton Distillation
/// environments. A step's reward is `step + subgoal·(subgoals reached) +
/// completion (if the task completed) + failure (if it failed)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rewards {
    /// Every step (default −0.1).
    pub step: f64,
    /// Each in-order subgoal (default +1).
    pub subgoal: f64,
    /// Task completion, which terminates (default +100).
    pub completion: f64,
    /// Entering a failure state, which terminates (default 0).
    pub failure: f64,
}

/// Where an environment file came from: maps are looked up by built-in name
/// first, then relative to the file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Origin {
    Builtin(&'static str),
    Path(PathBuf),
}

impl Origin {
    /// How the file is named in messages.
    pub fn label(&self) -> String {
        match self {
            Origin::Builtin(n) => format!("envs/{n}.toml (built-in)"),
            Origin::Path(p) => p.display().to_string(),
        }
    }

    fn base_dir(&self) -> Option<PathBuf> {
        match self {
            Origin::Builtin(_) => None,
            Origin::Path(p) => Some(p.parent().map(Path::to_path_buf).unwrap_or_default()),
        }
    }
}

/// What a kind-specific parser gets: the file, where it came from, and helpers.
pub struct EnvContext<'a> {
    /// `env.name` of the file.
    pub name: &'a str,
    /// `[rewards]`.
    pub rewards: Rewards,
    /// `[dfa]`, for environments that check it against their own rules.
    pub dfa: &'a DfaSpec,
    /// `[source]` and `[target]`, not yet parsed.
    pub source: &'a toml::Table,
    pub target: &'a toml::Table,
    pub origin: &'a Origin,
    /// `origin.label()`.
    pub label: String,
}

impl EnvContext<'_> {
    /// The variant table deserialized into `T` (unknown keys rejected), with
    /// errors naming `source.`/`target.` paths.
    pub fn variant<T: DeserializeOwned>(&self, v: Variant) -> Result<T, ConfigError> {
        let table = match v {
            Variant::Source => self.source,
            Variant::Target => self.target,
        };
        deserialize_table(table, &self.label, v.name())
    }

    /// A checker for keys under `source.`/`target.`.
    pub fn checker(&self, v: Variant) -> Checker<'_> {
        Checker::new(&self.label, v.name())
    }

    /// Loads a map (ASCII text): a built-in map name (`assets/maps/<name>`),
    /// else a path relative to the environment file. `key` names the setting.
    pub fn load_map(&self, name: &str, key: &str) -> Result<String, ConfigError> {
        if let Some(text) = registry::map(name) {
            return Ok(text.to_string());
        }
        let candidates: Vec<PathBuf> = match self.origin.base_dir() {
            Some(dir) => vec![dir.join(name)],
            None => vec![PathBuf::from(name)],
        };
        for p in &candidates {
            if let Ok(t) = std::fs::read_to_string(p) {
                return Ok(t);
            }
        }
        Err(ConfigError::new(
            &self.label,
            key,
            format!(
                "map `{name}` not found: it is neither a built-in map ({}) nor a readable file at {}",
                registry::map_names().join(", "),
                candidates
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(" or ")
            ),
        ))
    }
}

/// Deserializes a TOML table into `T`; errors name `prefix.<path>`.
pub fn deserialize_table<T: DeserializeOwned>(
    table: &toml::Table,
    file: &str,
    prefix: &str,
) -> Result<T, ConfigError> {
    let value = toml::Value::Table(table.clone());
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let key = match (prefix.is_empty(), path == ".") {
            (true, _) => path,
            (false, true) => prefix.to_string(),
            (false, false) => format!("{prefix}.{path}"),
        };
        ConfigError::new(file, key, e.into_inner().to_string())
    })
}
