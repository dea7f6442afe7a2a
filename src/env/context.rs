//! What an environment's parser is given: its name, rewards, DFA, the two
//! variant tables and where the file came from (for maps and messages).
//! Environments depend on this module only, never on [`crate::config`], which
//! builds an [`EnvContext`] from a parsed file.

use crate::dfa::DfaSpec;
use crate::env::generate::splits::Instances;
use crate::env::Variant;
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

impl Rewards {
    /// Lower and upper bound on the return of one episode (and so on any
    /// return-to-go, hence on any Q-value a correct learner reaches; see
    /// [`EnvSpec::return_bounds`](crate::env::EnvSpec::return_bounds)): at most
    /// `max_steps` step rewards, at most `n_subgoals` subgoal rewards, and the
    /// end-of-episode rewards as `low` and `high` count them. Each reward
    /// contributes its negative part to the lower bound and its positive part
    /// to the upper one.
    ///
    /// The bounds enter run manifests (`q_allowed`) and run identity, so each
    /// environment keeps the counting it has always used; the arithmetic is
    /// done in the same order for all of them, so the values are
    /// bit-identical to the environments' former formulas.
    pub fn return_bounds(
        &self,
        max_steps: usize,
        n_subgoals: usize,
        low: Ending,
        high: Ending,
    ) -> (f64, f64) {
        let steps = max_steps as f64;
        let mut lo = self.step.min(0.0) * steps;
        let mut hi = self.step.max(0.0) * steps;
        if n_subgoals > 0 {
            let n = n_subgoals as f64;
            lo += self.subgoal.min(0.0) * n;
            hi += self.subgoal.max(0.0) * n;
        }
        let (c, f) = (self.completion, self.failure);
        let lo = match low {
            Ending::Completion => lo + c.min(0.0),
            Ending::CompletionOrFailure => lo + c.min(0.0).min(f),
            Ending::CompletionAndFailure => lo + c.min(0.0) + f.min(0.0),
        };
        let hi = match high {
            Ending::Completion => hi + c.max(0.0),
            Ending::CompletionOrFailure => hi + c.max(0.0).max(f),
            Ending::CompletionAndFailure => hi + c.max(0.0) + f.max(0.0),
        };
        (lo, hi)
    }
}

/// How [`Rewards::return_bounds`] counts the end-of-episode rewards
/// (`completion`, `failure`) of one episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ending {
    /// Only `completion` can end an episode (there is no failure state).
    Completion,
    /// An episode ends with at most one of `completion` and `failure` (the
    /// tight count).
    CompletionOrFailure,
    /// `completion` and `failure` are counted independently, as if one
    /// episode could collect both: a looser, still valid, count.
    CompletionAndFailure,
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
    /// The built-in maps a file may name by file name.
    pub maps: BuiltinMaps,
    /// `[generator]`, not yet parsed (each environment's generator reads it).
    pub generator: &'a toml::Table,
    /// `[instances]`, validated (the physics generators read the context
    /// regime of an id from it).
    pub instances: &'a Instances,
}

/// The key of a variant table that selects a generated instance.
pub const INSTANCE_KEY: &str = "instance";

/// The built-in maps, passed in by whoever builds the context (the
/// environment registry holds them), so that this file does not depend on it.
#[derive(Clone, Copy)]
pub struct BuiltinMaps {
    /// The text of a built-in map, by file name (`assets/maps/` optional).
    pub find: fn(&str) -> Option<&'static str>,
    /// Every built-in map's file name, in alphabetical order.
    pub names: fn() -> Vec<&'static str>,
}

impl EnvContext<'_> {
    /// The variant table as written.
    pub fn table(&self, v: Variant) -> &toml::Table {
        match v {
            Variant::Source => self.source,
            Variant::Target => self.target,
        }
    }

    /// The variant table deserialized into `T` (unknown keys rejected), with
    /// errors naming `source.`/`target.` paths. The instance key
    /// ([`EnvContext::instance`]) is not part of it.
    pub fn variant<T: DeserializeOwned>(&self, v: Variant) -> Result<T, ConfigError> {
        self.variant_from(v, self.table(v))
    }

    /// `table` (one variant's table, possibly changed by a generator)
    /// deserialized into `T` as [`EnvContext::variant`] does.
    pub fn variant_from<T: DeserializeOwned>(
        &self,
        v: Variant,
        table: &toml::Table,
    ) -> Result<T, ConfigError> {
        if table.contains_key(INSTANCE_KEY) {
            let mut t = table.clone();
            t.remove(INSTANCE_KEY);
            return deserialize_table(&t, &self.label, v.name());
        }
        deserialize_table(table, &self.label, v.name())
    }

    /// `<variant>.instance`: the generated instance selected for the
    /// variant, if any (a non-negative integer).
    pub fn instance(&self, v: Variant) -> Result<Option<u64>, ConfigError> {
        instance_of(self.table(v), &self.label, v)
    }

    /// A checker for keys under `source.`/`target.`.
    pub fn checker(&self, v: Variant) -> Checker<'_> {
        Checker::new(&self.label, v.name())
    }

    /// Loads a map (ASCII text): a built-in map name (`assets/maps/<name>`),
    /// else a path relative to the environment file. `key` names the setting.
    pub fn load_map(&self, name: &str, key: &str) -> Result<String, ConfigError> {
        if let Some(text) = (self.maps.find)(name) {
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
                (self.maps.names)().join(", "),
                candidates
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(" or ")
            ),
        ))
    }
}

/// `<variant>.instance` of a variant table: `None` when absent, else a
/// non-negative integer (an error naming the key otherwise).
pub fn instance_of(
    table: &toml::Table,
    file: &str,
    v: Variant,
) -> Result<Option<u64>, ConfigError> {
    match table.get(INSTANCE_KEY) {
        None => Ok(None),
        Some(toml::Value::Integer(n)) if *n >= 0 => Ok(Some(*n as u64)),
        Some(x) => Err(ConfigError::new(
            file,
            format!("{v}.{INSTANCE_KEY}"),
            format!(
                "{x} is not an instance id: give a non-negative integer (e.g. {v}.instance = 7), or leave it out for the hand-made {v} world"
            ),
        )),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Values where the sign of zero, min/max ties and rounding could differ.
    const VALUES: [f64; 11] = [
        0.0, -0.0, 1.0, -1.0, -0.1, 0.1, 100.0, -100.0, 3.7, -5.0, 1e300,
    ];

    fn bits((lo, hi): (f64, f64)) -> (u64, u64) {
        (lo.to_bits(), hi.to_bits())
    }

    /// The formulas each environment computed before [`Rewards::return_bounds`]
    /// (copied verbatim): the shared function gives the same bits.
    #[test]
    fn return_bounds_equal_each_environments_former_formula() {
        let grid = |r: &Rewards, max_steps: usize, n_sub: usize, can_fail: bool| {
            let n_sub = n_sub as f64;
            let steps = max_steps as f64;
            let mut end_lo = r.completion.min(0.0);
            let mut end_hi = r.completion.max(0.0);
            if can_fail {
                end_lo = end_lo.min(r.failure);
                end_hi = end_hi.max(r.failure);
            }
            let lo = r.step.min(0.0) * steps + r.subgoal.min(0.0) * n_sub + end_lo;
            let hi = r.step.max(0.0) * steps + r.subgoal.max(0.0) * n_sub + end_hi;
            (lo, hi)
        };
        let classic = |r: &Rewards, max_steps: usize| {
            let lo = r.step.min(0.0) * max_steps as f64 + r.completion.min(0.0);
            let hi = r.step.max(0.0) * max_steps as f64 + r.completion.max(0.0);
            (lo, hi)
        };
        let rover = |r: &Rewards, max_steps: usize| {
            let subgoals = 3.0;
            let lo = r.step.min(0.0) * max_steps as f64
                + subgoals * r.subgoal.min(0.0)
                + r.completion.min(0.0)
                + r.failure.min(0.0);
            let hi = r.step.max(0.0) * max_steps as f64
                + subgoals * r.subgoal.max(0.0)
                + r.completion.max(0.0)
                + r.failure.max(0.0);
            (lo, hi)
        };
        let warehouse = |r: &Rewards, max_steps: usize| {
            let n_sub = 4.0;
            let steps = max_steps as f64;
            let lo = r.step.min(0.0) * steps
                + n_sub * r.subgoal.min(0.0)
                + r.completion.min(0.0)
                + r.failure.min(0.0);
            let hi = r.step.max(0.0) * steps
                + n_sub * r.subgoal.max(0.0)
                + r.completion.max(r.failure).max(0.0);
            (lo, hi)
        };
        use Ending::*;
        let mut checked = 0;
        for step in VALUES {
            for subgoal in VALUES {
                for completion in VALUES {
                    for failure in VALUES {
                        let r = Rewards {
                            step,
                            subgoal,
                            completion,
                            failure,
                        };
                        let at = format!("{r:?}");
                        for max_steps in [1, 200, 1000, 10_000_000] {
                            for (n_sub, can_fail) in [(3, true), (6, false), (2, false)] {
                                let ending = if can_fail {
                                    CompletionOrFailure
                                } else {
                                    Completion
                                };
                                assert_eq!(
                                    bits(r.return_bounds(max_steps, n_sub, ending, ending)),
                                    bits(grid(&r, max_steps, n_sub, can_fail)),
                                    "grid {at}"
                                );
                            }
                            assert_eq!(
                                bits(r.return_bounds(max_steps, 0, Completion, Completion)),
                                bits(classic(&r, max_steps)),
                                "mountain_car {at}"
                            );
                            assert_eq!(
                                bits(r.return_bounds(
                                    max_steps,
                                    3,
                                    CompletionAndFailure,
                                    CompletionAndFailure
                                )),
                                bits(rover(&r, max_steps)),
                                "mountain_car_collection {at}"
                            );
                            assert_eq!(
                                bits(r.return_bounds(
                                    max_steps,
                                    4,
                                    CompletionAndFailure,
                                    CompletionOrFailure
                                )),
                                bits(warehouse(&r, max_steps)),
                                "warehouse_robotics {at}"
                            );
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert_eq!(checked, 4 * VALUES.len().pow(4));
    }
}
