//! Steps to threshold as survival data: each run either *reaches* the
//! environment's threshold at a cumulative step (an event) or is *censored*
//! at its total steps (it never reached it while it ran). Per method, the
//! Kaplan–Meier estimate of the distribution of that time, its median, and
//! the restricted mean up to a horizon (RMST; Royston & Parmar 2013).
//!
//! # Definitions
//!
//! - **Kaplan–Meier estimate** of `S(t) = P(T > t)`, the share of runs still
//!   below the threshold after step `t`: at each distinct event time `t_j`
//!   with `d_j` events and `n_j` runs at risk (time ≥ `t_j`),
//!   `S(t) = Π_{t_j ≤ t} (1 − d_j / n_j)`. A run censored at `c` is at risk up
//!   to and including `c`; events at the same step as a censoring come first
//!   (the usual convention).
//! - **Median**: the smallest event time `t` with `S(t) ≤ 0.5`; `None` when
//!   the estimate never falls to 0.5 (fewer than half the runs are known to
//!   have reached the threshold).
//! - **RMST to `H`**: `∫₀ᴴ S(t) dt`, the mean number of steps a run spends
//!   below the threshold within the first `H` steps. When every run ran at
//!   least `H` steps (the horizon of a comparison is the smallest total step
//!   count of its runs), no run is censored before `H` and the RMST is
//!   exactly the mean of `min(T_i, H)` over runs: defined for every method,
//!   whether or not its runs reached the threshold.
//!
//! Everything is a pure function of its inputs (sums in a fixed order).

use serde::{Deserialize, Serialize};

/// One run's time to threshold: reached at `time`, or censored at `time`
/// (its total steps) when `reached` is false.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Observation {
    pub time: u64,
    pub reached: bool,
}

impl Observation {
    pub fn reached(time: u64) -> Self {
        Observation {
            time,
            reached: true,
        }
    }

    pub fn censored(time: u64) -> Self {
        Observation {
            time,
            reached: false,
        }
    }
}

/// One step of a Kaplan–Meier curve: at `time`, `events` of `at_risk` runs
/// reached the threshold, and `survival` is `S` just after it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KmStep {
    pub time: u64,
    pub at_risk: usize,
    pub events: usize,
    pub survival: f64,
}

/// A Kaplan–Meier estimate: its steps at the distinct event times, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KaplanMeier {
    /// Runs in the sample.
    pub n: usize,
    pub steps: Vec<KmStep>,
}

impl KaplanMeier {
    /// The estimate from a sample of observations (any order).
    pub fn fit(obs: &[Observation]) -> KaplanMeier {
        let mut sorted: Vec<Observation> = obs.to_vec();
        // Events before censorings at the same time.
        sorted.sort_by_key(|o| (o.time, !o.reached));
        let mut steps = Vec::new();
        let mut s = 1.0;
        let mut i = 0;
        while i < sorted.len() {
            let t = sorted[i].time;
            let at_risk = sorted.len() - i;
            let mut events = 0;
            let mut j = i;
            while j < sorted.len() && sorted[j].time == t {
                events += sorted[j].reached as usize;
                j += 1;
            }
            if events > 0 {
                s *= 1.0 - events as f64 / at_risk as f64;
                steps.push(KmStep {
                    time: t,
                    at_risk,
                    events,
                    survival: s,
                });
            }
            i = j;
        }
        KaplanMeier {
            n: obs.len(),
            steps,
        }
    }

    /// `S(t)`: the estimated share of runs still below the threshold after step `t`.
    pub fn survival_at(&self, t: u64) -> f64 {
        let k = self.steps.partition_point(|s| s.time <= t);
        if k == 0 {
            1.0
        } else {
            self.steps[k - 1].survival
        }
    }

    /// The smallest event time at which `S` falls to 0.5 or below.
    pub fn median(&self) -> Option<u64> {
        self.quantile(0.5)
    }

    /// The smallest event time at which `S` falls to `1 − p` or below (the
    /// `p`-quantile of the time to threshold); `None` if it never does.
    pub fn quantile(&self, p: f64) -> Option<u64> {
        // A tolerance so that 1 − 5/10 compares equal to 0.5.
        let level = 1.0 - p + 1e-12;
        self.steps
            .iter()
            .find(|s| s.survival <= level)
            .map(|s| s.time)
    }

    /// `∫₀ᴴ S(t) dt` (restricted mean time below the threshold up to `horizon`).
    pub fn rmst(&self, horizon: u64) -> f64 {
        let mut area = 0.0;
        let (mut last_t, mut s) = (0u64, 1.0);
        for step in &self.steps {
            if step.time >= horizon {
                break;
            }
            area += s * (step.time - last_t) as f64;
            last_t = step.time;
            s = step.survival;
        }
        area + s * horizon.saturating_sub(last_t) as f64
    }

    /// Runs known to have reached the threshold.
    pub fn reached(&self) -> usize {
        self.steps.iter().map(|s| s.events).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A textbook table: times 3, 5+, 6, 6, 8+, 10 (`+` censored).
    fn sample() -> Vec<Observation> {
        vec![
            Observation::reached(3),
            Observation::censored(5),
            Observation::reached(6),
            Observation::reached(6),
            Observation::censored(8),
            Observation::reached(10),
        ]
    }

    #[test]
    fn kaplan_meier_matches_the_hand_computed_table() {
        let km = KaplanMeier::fit(&sample());
        // t=3: 6 at risk, 1 event: S = 5/6. t=6: 4 at risk, 2 events:
        // S = 5/6 · 2/4 = 5/12. t=10: 1 at risk, 1 event: S = 0.
        let want = [(3, 6, 1, 5.0 / 6.0), (6, 4, 2, 5.0 / 12.0), (10, 1, 1, 0.0)];
        assert_eq!(km.steps.len(), 3);
        for (s, (t, n, d, sv)) in km.steps.iter().zip(want) {
            assert_eq!((s.time, s.at_risk, s.events), (t, n, d));
            assert!((s.survival - sv).abs() < 1e-15, "{s:?}");
        }
        assert_eq!(km.survival_at(2), 1.0);
        assert!((km.survival_at(5) - 5.0 / 6.0).abs() < 1e-15);
        assert_eq!(km.median(), Some(6));
        assert_eq!(km.reached(), 4);
        // RMST to 9: 1·3 + 5/6·3 + 5/12·3 = 3 + 2.5 + 1.25.
        assert!((km.rmst(9) - 6.75).abs() < 1e-12);
        // Past the last event S = 0: RMST to 20 = RMST to 10.
        assert!((km.rmst(20) - km.rmst(10)).abs() < 1e-12);
        assert!((km.rmst(10) - (3.0 + 2.5 + 5.0 / 12.0 * 4.0)).abs() < 1e-12);
    }

    #[test]
    fn all_censored_never_leaves_one() {
        let km = KaplanMeier::fit(&[Observation::censored(4), Observation::censored(9)]);
        assert!(km.steps.is_empty());
        assert_eq!(km.median(), None);
        assert_eq!(km.rmst(7), 7.0);
        assert_eq!(km.reached(), 0);
    }

    #[test]
    fn an_event_and_a_censoring_at_the_same_step_count_the_event_first() {
        let km = KaplanMeier::fit(&[Observation::censored(5), Observation::reached(5)]);
        // Both at risk at 5: S = 1 − 1/2.
        assert_eq!(km.steps.len(), 1);
        assert_eq!(km.steps[0].at_risk, 2);
        assert_eq!(km.median(), Some(5));
    }

    #[test]
    fn without_censoring_before_the_horizon_rmst_is_the_mean_of_min_t_h() {
        let times = [120u64, 40, 300, 75, 75, 500];
        let obs: Vec<Observation> = times
            .iter()
            .enumerate()
            // Censored runs end after the horizon.
            .map(|(i, &t)| {
                if i == 5 {
                    Observation::censored(t)
                } else {
                    Observation::reached(t)
                }
            })
            .collect();
        let h = 200;
        let km = KaplanMeier::fit(&obs);
        let direct = times.iter().map(|&t| t.min(h) as f64).sum::<f64>() / times.len() as f64;
        assert!((km.rmst(h) - direct).abs() < 1e-9);
        // Half of 6 runs reached by 75 (40, 75, 75).
        assert_eq!(km.median(), Some(75));
    }

    #[test]
    fn ten_runs_have_their_median_at_the_fifth_crossing() {
        let obs: Vec<Observation> = (1..=10).map(|k| Observation::reached(k * 100)).collect();
        assert_eq!(KaplanMeier::fit(&obs).median(), Some(500));
        assert_eq!(KaplanMeier::fit(&obs).quantile(0.25), Some(300));
    }
}
