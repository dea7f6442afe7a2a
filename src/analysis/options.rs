//! The options of the statistics (`[stats]` of `cadent plot` and
//! `experiment`): smoothing, segments, bootstrap, and the overrides of the
//! environment file's declared threshold and return range.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// How statistics are computed (documented in this module and in
/// [`super::compare`]). Written into every `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StatsConfig {
    /// Smoothing window as a fraction of the episodes, in (0, 1]; at least one episode.
    pub smoothing_fraction: f64,
    /// Length of the initial and final segments as a fraction of the episodes, in (0, 1].
    pub segment_fraction: f64,
    /// Bootstrap resamples per comparison, in [1, 1000000].
    pub bootstrap_resamples: usize,
    /// Seed of the bootstrap generators (ChaCha8).
    pub bootstrap_seed: u64,
    /// Confidence level of the intervals, in (0, 1).
    pub confidence_level: f64,
    /// Points of the common cumulative-steps grid of the curves, in [2, 100000].
    pub grid_points: usize,
    /// Replaces the environment file's `[evaluation] threshold` (finite).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f64>,
    /// Replaces the file's `[evaluation] return_min, return_max` (finite, min < max).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub return_range: Option<(f64, f64)>,
}

impl Default for StatsConfig {
    fn default() -> Self {
        StatsConfig {
            smoothing_fraction: 0.1,
            segment_fraction: 0.1,
            bootstrap_resamples: 2000,
            bootstrap_seed: 0,
            confidence_level: 0.95,
            grid_points: 200,
            threshold: None,
            return_range: None,
        }
    }
}

impl StatsConfig {
    /// Checks every value; errors name the option and its allowed range.
    pub fn validate(&self) -> Result<()> {
        let frac = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 && v <= 1.0 {
                Ok(())
            } else {
                Err(Error::Input(format!(
                    "statistics option `{name}`: {v} is out of range: must be in (0, 1]"
                )))
            }
        };
        frac("smoothing_fraction", self.smoothing_fraction)?;
        frac("segment_fraction", self.segment_fraction)?;
        if !(self.confidence_level.is_finite()
            && self.confidence_level > 0.0
            && self.confidence_level < 1.0)
        {
            return Err(Error::Input(format!(
                "statistics option `confidence_level`: {} is out of range: must be in (0, 1)",
                self.confidence_level
            )));
        }
        if !(1..=1_000_000).contains(&self.bootstrap_resamples) {
            return Err(Error::Input(format!(
                "statistics option `bootstrap_resamples`: {} is out of range: must be an integer in [1, 1000000]",
                self.bootstrap_resamples
            )));
        }
        if !(2..=100_000).contains(&self.grid_points) {
            return Err(Error::Input(format!(
                "statistics option `grid_points`: {} is out of range: must be an integer in [2, 100000]",
                self.grid_points
            )));
        }
        if let Some(t) = self.threshold.filter(|t| !t.is_finite()) {
            return Err(Error::Input(format!(
                "statistics option `threshold`: {t} is not a finite number"
            )));
        }
        if let Some((lo, hi)) = self.return_range {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(Error::Input(format!(
                    "statistics option `return_range`: [{lo}, {hi}] must be two finite numbers, the first below the second"
                )));
            }
        }
        Ok(())
    }
}
