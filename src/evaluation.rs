//! What an environment file declares about how its results are judged:
//! `[evaluation]` (the threshold that means "solved", and the episode-return
//! range of the normalized score) and `[selection]` (how each method scored
//! on its tuning runs, which picks the headline comparison's two methods
//! before the evaluation seeds are looked at).
//!
//! Both are declared, not derived from the methods that were run: a
//! threshold placed between the methods' worst start and best finish moves
//! whenever a method is added or removed, so one method's figure would depend
//! on which others were run (docs/METHODS.md §7).
//!
//! Files written before these tables existed keep loading: every key is
//! optional, and [`Evaluation::resolve`] gives the documented defaults.

use crate::error::{check::Checker, ConfigError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// `[evaluation]`: the threshold and the normalized score's range.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Evaluation {
    /// A run has reached the task ("solved") at the first cumulative step at
    /// which its trailing-smoothed extrinsic return is at least this. Default:
    /// half the completion reward.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f64>,
    /// The lowest episode return the rewards allow (the normalized score's
    /// 0). Default: `min(step, 0) · target.max_steps + min(failure, 0)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub return_min: Option<f64>,
    /// The highest episode return the rewards allow (the normalized score's
    /// 1). Default: `completion + subgoal · (longest path of the automaton)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub return_max: Option<f64>,
}

impl Evaluation {
    pub fn is_empty(&self) -> bool {
        *self == Evaluation::default()
    }

    /// Finite values, `return_min < return_max`.
    pub fn validate(&self, label: &str) -> Result<(), ConfigError> {
        let c = Checker::new(label, "evaluation");
        for (k, v) in [
            ("threshold", self.threshold),
            ("return_min", self.return_min),
            ("return_max", self.return_max),
        ] {
            if let Some(v) = v {
                c.finite(k, v)?;
            }
        }
        if let (Some(lo), Some(hi)) = (self.return_min, self.return_max) {
            if lo >= hi {
                return Err(ConfigError::new(
                    label,
                    "evaluation.return_max",
                    format!("{hi} must be greater than evaluation.return_min ({lo})"),
                ));
            }
        }
        Ok(())
    }

    /// The values with the defaults filled in from the rewards, the step
    /// limit of the target and the automaton's longest path.
    pub fn resolve(&self, d: &Defaults) -> ResolvedEvaluation {
        let return_min = self
            .return_min
            .unwrap_or(d.step.min(0.0) * d.max_steps as f64 + d.failure.min(0.0));
        let return_max = self
            .return_max
            .unwrap_or(d.completion + d.subgoal.max(0.0) * d.longest_path as f64);
        ResolvedEvaluation {
            threshold: self.threshold.unwrap_or(d.completion / 2.0),
            return_min,
            return_max: if return_max > return_min {
                return_max
            } else {
                return_min + 1.0
            },
            declared: (
                self.threshold.is_some(),
                self.return_min.is_some() && self.return_max.is_some(),
            ),
        }
    }
}

/// What the defaults of [`Evaluation`] are computed from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Defaults {
    pub step: f64,
    pub subgoal: f64,
    pub completion: f64,
    pub failure: f64,
    pub max_steps: u64,
    /// Transitions on the longest simple path of the automaton to acceptance.
    pub longest_path: usize,
}

/// [`Evaluation`] with every value known.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ResolvedEvaluation {
    pub threshold: f64,
    pub return_min: f64,
    pub return_max: f64,
    /// Whether the file declared (the threshold, the return range).
    pub declared: (bool, bool),
}

/// `[selection]`: each method's score on its tuning runs (the chosen
/// trial's), as `cadent tune` prints it, and what the search cost.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Selection {
    /// Which runs the scores are from (e.g. "validation instances 0-2, seed
    /// 10000"): they must not be the evaluation's.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub runs: String,
    /// Method name → the tuning score of its chosen values (mean extrinsic
    /// return over all episodes).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub score: BTreeMap<String, f64>,
    /// Method name → environment steps its whole search used.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub samples: BTreeMap<String, u64>,
    /// Method name → the trial its search chose was the one with the
    /// transfer strength at exactly 0 ("off").
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub off: Vec<String>,
}

impl Selection {
    pub fn is_empty(&self) -> bool {
        self.score.is_empty() && self.samples.is_empty() && self.off.is_empty()
    }

    /// Known method names, finite scores.
    pub fn validate(&self, label: &str) -> Result<(), ConfigError> {
        let names = crate::method::table::METHODS
            .iter()
            .map(|m| m.name)
            .collect::<Vec<_>>();
        let keys = self
            .score
            .keys()
            .chain(self.samples.keys())
            .chain(self.off.iter());
        for k in keys {
            if !names.contains(&k.as_str()) {
                return Err(ConfigError::new(
                    label,
                    "selection",
                    format!(
                        "unknown method `{k}`; the methods are: {}",
                        names.join(", ")
                    ),
                ));
            }
        }
        let c = Checker::new(label, "selection.score");
        for (k, v) in &self.score {
            c.finite(k, *v)?;
        }
        Ok(())
    }

    /// Of `candidates`, the one with the highest tuning score (ties to the
    /// earlier candidate); `None` if none has a score.
    pub fn best<'a>(&self, candidates: &[&'a str]) -> Option<&'a str> {
        let mut best: Option<(&str, f64)> = None;
        for &c in candidates {
            if let Some(&s) = self.score.get(c) {
                if best.is_none_or(|(_, b)| s > b) {
                    best = Some((c, s));
                }
            }
        }
        best.map(|(c, _)| c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn defaults() -> Defaults {
        Defaults {
            step: -0.1,
            subgoal: 1.0,
            completion: 100.0,
            failure: 0.0,
            max_steps: 400,
            longest_path: 4,
        }
    }

    #[test]
    fn defaults_follow_the_rewards() {
        let r = Evaluation::default().resolve(&defaults());
        assert_eq!(r.threshold, 50.0);
        assert!((r.return_min - -40.0).abs() < 1e-9);
        assert_eq!(r.return_max, 104.0);
        assert_eq!(r.declared, (false, false));
        let e = Evaluation {
            threshold: Some(60.0),
            return_min: Some(-1.0),
            return_max: Some(2.0),
        };
        let r = e.resolve(&defaults());
        assert_eq!((r.threshold, r.return_min, r.return_max), (60.0, -1.0, 2.0));
        assert_eq!(r.declared, (true, true));
    }

    #[test]
    fn bad_values_are_named() {
        let e = Evaluation {
            threshold: Some(f64::NAN),
            ..Default::default()
        };
        let msg = e.validate("f.toml").unwrap_err().to_string();
        assert!(msg.contains("evaluation.threshold"), "{msg}");
        let e = Evaluation {
            return_min: Some(5.0),
            return_max: Some(5.0),
            ..Default::default()
        };
        let msg = e.validate("f.toml").unwrap_err().to_string();
        assert!(msg.contains("return_max"), "{msg}");
    }

    #[test]
    fn selection_picks_the_best_scored_candidate() {
        let mut s = Selection::default();
        s.score.insert("ad".into(), 40.0);
        s.score.insert("pd".into(), 45.0);
        s.score.insert("cadent".into(), 45.0);
        assert_eq!(s.best(&["ad", "pd", "no_transfer"]), Some("pd"));
        assert_eq!(s.best(&["pd", "cadent"]), Some("pd"));
        assert_eq!(s.best(&["crm"]), None);
        s.score.insert("nope".into(), 1.0);
        assert!(s.validate("f").unwrap_err().to_string().contains("nope"));
    }
}
