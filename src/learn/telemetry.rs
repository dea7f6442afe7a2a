//! Gate telemetry of a run (docs/METHODS.md §8): how much of the student's
//! own learning signal the trust gate threw away, the trust at the updates
//! that carry the task reward, and the mean trust in bins of `|δ|`.
//!
//! The per-episode mean trust hides a locked gate: a handful of locked pairs
//! (those with the largest TD errors) barely move an average over thousands
//! of updates. These three views do not.

use serde::{Deserialize, Serialize};

/// Upper edges of the `|δ|` bins: half-decades from 10⁻³ to 10³; a first bin
/// below 10⁻³ and a last one from 10³ up complete the range.
pub const TD_BIN_EDGES: [f64; 13] = [
    1e-3,
    3.162_277_660_168_379_4e-3,
    1e-2,
    3.162_277_660_168_379e-2,
    1e-1,
    3.162_277_660_168_379_5e-1,
    1.0,
    3.162_277_660_168_379_5,
    10.0,
    31.622_776_601_683_793,
    100.0,
    316.227_766_016_837_9,
    1000.0,
];

/// Number of `|δ|` bins.
pub const TD_BINS: usize = TD_BIN_EDGES.len() + 1;

/// Mean trust of the updates whose `|δ|` fell in `[td_error_low, td_error_high)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrustBin {
    pub td_error_low: f64,
    /// `None` for the last, unbounded bin.
    pub td_error_high: Option<f64>,
    pub updates: u64,
    /// `None` when no update fell in the bin.
    pub mean_trust: Option<f64>,
}

/// The bin of `|δ|`: how many edges it reaches. Counted without branches
/// (the edges ascend, so this is the length of the prefix of edges it
/// reaches; a `take_while` mispredicted its exit on about every update).
#[inline]
pub fn td_bin(abs_td: f64) -> usize {
    TD_BIN_EDGES.iter().map(|&e| usize::from(abs_td >= e)).sum()
}

/// The gate's summary over a run (gated methods only).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GateTelemetry {
    /// `Σ(1−ω)|δ| / Σ|δ|` over the run's updates: the share of the student's
    /// own TD signal the gate discarded (0 when every `δ` was 0, and for a
    /// gate that scales only the teacher's term, which discards none).
    pub blocked_td_share: f64,
    /// Mean ω over the updates whose `|r|` is at least the environment's
    /// subgoal reward (`None` when there were none). With the default
    /// rewards (−0.1 per step, +1 per subgoal) a subgoal step earns 0.9, so
    /// these are the completion steps, whose TD errors are the largest.
    pub reward_update_trust: Option<f64>,
    /// How many updates that was.
    pub reward_updates: u64,
    /// Mean ω per bin of `|δ|` ([`TD_BIN_EDGES`]).
    pub trust_by_td_error: Vec<TrustBin>,
}

/// Running sums of [`GateTelemetry`].
#[derive(Clone, Debug)]
pub struct GateSums {
    /// `|r|` from which an update counts as a reward update.
    reward_threshold: f64,
    /// The gate scales `δ` (`MethodInfo::td_gated`); otherwise nothing is blocked.
    td_gated: bool,
    abs_td: f64,
    blocked_td: f64,
    reward_trust: f64,
    reward_updates: u64,
    bin_updates: [u64; TD_BINS],
    bin_trust: [f64; TD_BINS],
}

impl GateSums {
    pub fn new(reward_threshold: f64, td_gated: bool) -> Self {
        GateSums {
            reward_threshold,
            td_gated,
            abs_td: 0.0,
            blocked_td: 0.0,
            reward_trust: 0.0,
            reward_updates: 0,
            bin_updates: [0; TD_BINS],
            bin_trust: [0.0; TD_BINS],
        }
    }

    /// Counts one update with extrinsic reward `r`, TD error `td` and trust `omega`.
    #[inline]
    pub fn add(&mut self, r: f64, td: f64, omega: f64) {
        let a = td.abs();
        self.abs_td += a;
        if self.td_gated {
            self.blocked_td += (1.0 - omega) * a;
        }
        if r.abs() >= self.reward_threshold {
            self.reward_trust += omega;
            self.reward_updates += 1;
        }
        let b = td_bin(a);
        self.bin_updates[b] += 1;
        self.bin_trust[b] += omega;
    }

    pub fn finish(&self) -> GateTelemetry {
        let trust_by_td_error = (0..TD_BINS)
            .map(|b| TrustBin {
                td_error_low: if b == 0 { 0.0 } else { TD_BIN_EDGES[b - 1] },
                td_error_high: TD_BIN_EDGES.get(b).copied(),
                updates: self.bin_updates[b],
                mean_trust: (self.bin_updates[b] > 0)
                    .then(|| self.bin_trust[b] / self.bin_updates[b] as f64),
            })
            .collect();
        GateTelemetry {
            blocked_td_share: if self.abs_td > 0.0 {
                self.blocked_td / self.abs_td
            } else {
                0.0
            },
            reward_update_trust: (self.reward_updates > 0)
                .then(|| self.reward_trust / self.reward_updates as f64),
            reward_updates: self.reward_updates,
            trust_by_td_error,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_are_half_decades() {
        assert_eq!(td_bin(0.0), 0);
        assert_eq!(td_bin(0.0009), 0);
        assert_eq!(td_bin(0.001), 1);
        assert_eq!(td_bin(0.5), 6);
        assert_eq!(td_bin(1.0), 7);
        assert_eq!(td_bin(99.9), 10);
        assert_eq!(td_bin(5000.0), 13);
        for w in TD_BIN_EDGES.windows(2) {
            assert!((w[1] / w[0] - 10f64.sqrt()).abs() < 1e-12);
        }
        // The prefix of reached edges, for every edge, its neighbours and NaN.
        let prefix = |a: f64| TD_BIN_EDGES.iter().take_while(|&&e| a >= e).count();
        for &e in &TD_BIN_EDGES {
            for a in [e, e.next_down(), e.next_up(), -e, 0.5 * e, 2.0 * e] {
                assert_eq!(td_bin(a), prefix(a), "{a}");
            }
        }
        for a in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.0, 0.0] {
            assert_eq!(td_bin(a), prefix(a), "{a}");
        }
    }

    #[test]
    fn blocked_share_and_reward_trust() {
        let updates = [(-0.1, 2.0, 1.0), (99.9, 98.0, 0.0), (0.9, 0.5, 0.5)];
        let mut g = GateSums::new(1.0, true);
        // The same updates through a gate that scales only the teacher's term.
        let mut additive = GateSums::new(1.0, false);
        for (r, td, omega) in updates {
            g.add(r, td, omega);
            additive.add(r, td, omega);
        }
        let t = g.finish();
        assert!((t.blocked_td_share - (98.0 + 0.25) / 100.5).abs() < 1e-12);
        assert_eq!(t.reward_updates, 1);
        assert_eq!(t.reward_update_trust, Some(0.0));
        let total: u64 = t.trust_by_td_error.iter().map(|b| b.updates).sum();
        assert_eq!(total, 3);
        assert_eq!(t.trust_by_td_error[10].mean_trust, Some(0.0));
        let a = additive.finish();
        assert_eq!(a.blocked_td_share, 0.0);
        assert_eq!(
            (a.reward_update_trust, a.trust_by_td_error),
            (t.reward_update_trust, t.trust_by_td_error)
        );
    }
}
