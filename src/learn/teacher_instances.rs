//! The worlds a teacher trains on: the source variant, or, with
//! `teacher.instances = "a..b"` (domain randomization, Tobin et al. 2017;
//! docs/METHODS.md §14), the generated source instances `a..b` (n = b − a),
//! a new one drawn for every training episode.
//!
//! - **Training episode `e`** runs on the `e`-th draw, uniform over `a..b`,
//!   of one ChaCha8 stream seeded with `derive_seed(teacher seed,
//!   streams::TEACHER_INSTANCE, 0)` ([`drawn_instances`]). The episode's
//!   reset seed (`streams::ENV`, `e`) and the exploration stream
//!   (`streams::AGENT`) are the single-source teacher's: the draws change
//!   nothing else.
//! - **Greedy rollout `i` of `m`** (every evaluation of the success rate,
//!   and the final rollouts that `π_T`, `Φ` and more `Q_AD` transitions are
//!   distilled from, eqs. 3–4) runs on instance `a + ⌊i·n/m⌋`
//!   ([`rollout_instance`]): `m` instances spread evenly over the range when
//!   `m ≤ n`, otherwise every instance `⌊m/n⌋` or `⌈m/n⌉` times. Its reset
//!   seed is the single-source teacher's (`streams::EVAL`, `i`).
//! - One table over all instances: every instance's tabular state (its
//!   dimensions and their ranges, the number of states) and actions must be
//!   instance `a`'s. The grid worlds' instances have the hand-made map's
//!   size, so they agree; the physics generators size the discretizer's `x`
//!   (and `y`) to each instance's world, so a range of them is refused,
//!   naming the first instance that differs.
//! - With one instance (`"k..k+1"`) every episode and rollout is on
//!   instance `k` with the same seeds in the same order: the teacher is,
//!   value for value, the one `source.instance = k` trains.
//!
//! Every instance's world is built before the first episode, so a refusal
//! comes before any training.

use crate::config::{EnvConfig, IdRange};
use crate::env::{Env, EnvSpec, Variant};
use crate::error::{Error, Result};
use crate::learn::episode::{derive_seed, streams};
use crate::spaces::StateDim;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The source worlds of one teacher training, with its instance draws.
pub struct SourceWorlds {
    /// The randomized range (`None`: the source variant alone).
    range: Option<IdRange>,
    /// One world per instance of the range, in id order (one world, the
    /// source variant, without a range).
    worlds: Vec<Box<dyn Env>>,
    /// The stream of training-episode instances.
    draws: ChaCha8Rng,
}

/// The stream the training episodes' instances are drawn from.
fn draw_stream(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(derive_seed(seed, streams::TEACHER_INSTANCE, 0))
}

/// The instance of each of the first `episodes` training episodes of a
/// teacher with seed `seed` on `range` (what [`SourceWorlds`] draws).
pub fn drawn_instances(seed: u64, range: IdRange, episodes: u64) -> Vec<u64> {
    let mut rng = draw_stream(seed);
    (0..episodes)
        .map(|_| rng.random_range(range.start..range.end))
        .collect()
}

/// The instance greedy rollout `i` of `m` runs on: `a + ⌊i·n/m⌋`.
pub fn rollout_instance(range: IdRange, i: u64, m: u64) -> u64 {
    let offset = (i as u128 * range.len() as u128) / m.max(1) as u128;
    range.start + offset as u64
}

/// A tabular state, as a refusal describes it.
fn describe(n_states: usize, dims: &[StateDim]) -> String {
    let dims: Vec<String> = dims
        .iter()
        .map(|d| format!("{} in [{}, {}]", d.name, d.low, d.high))
        .collect();
    format!("{n_states} states: {}", dims.join(", "))
}

impl SourceWorlds {
    /// The worlds of `cfg`'s teacher with seed `seed`: its source variant,
    /// or every instance of `teacher.instances` (refused, as an input
    /// error naming the key, when their tabular states or actions differ).
    pub fn new(cfg: &EnvConfig, seed: u64) -> Result<SourceWorlds> {
        let draws = draw_stream(seed);
        let Some(range) = cfg.teacher_instances() else {
            return Ok(SourceWorlds {
                range: None,
                worlds: vec![cfg.build(Variant::Source)?],
                draws,
            });
        };
        let mut worlds: Vec<Box<dyn Env>> = Vec::with_capacity(range.len() as usize);
        let mut first: Option<(Vec<StateDim>, EnvSpec)> = None;
        for id in range.start..range.end {
            let c = cfg.source_instance(id)?;
            let env = c.build(Variant::Source)?;
            let dims = c
                .state_space(Variant::Source)
                .map(|s| s.dims().to_vec())
                .unwrap_or_default();
            match &first {
                None => first = Some((dims, env.spec().clone())),
                Some((d0, s0)) => {
                    let spec = env.spec();
                    if dims != *d0 || spec.n_states != s0.n_states || spec.actions != s0.actions {
                        return Err(Error::Input(format!(
                            "{}: `teacher.instances` = \"{range}\": source instance {id}'s tabular state ({}; actions {}) differs from instance {}'s ({}; actions {}): one teacher's Q-table needs one state space. The grid worlds' instances share the hand-made map's size; the physics generators size the discretizer to each instance's world, so their instances cannot share a table",
                            cfg.origin.label(),
                            describe(spec.n_states, &dims),
                            spec.actions.join(" "),
                            range.start,
                            describe(s0.n_states, d0),
                            s0.actions.join(" "),
                        )));
                    }
                }
            }
            worlds.push(env);
        }
        Ok(SourceWorlds {
            range: Some(range),
            worlds,
            draws,
        })
    }

    /// The randomized range, if any.
    pub fn range(&self) -> Option<IdRange> {
        self.range
    }

    /// What every world shares (instance `a`'s spec sizes the table).
    pub fn spec(&self) -> &EnvSpec {
        self.worlds[0].spec()
    }

    /// The world of the next training episode (call once per episode, in
    /// order) and its instance id (`None`: the source variant).
    pub fn next_training(&mut self) -> (&mut dyn Env, Option<u64>) {
        match self.range {
            None => (&mut *self.worlds[0], None),
            Some(r) => {
                let id = self.draws.random_range(r.start..r.end);
                (&mut *self.worlds[(id - r.start) as usize], Some(id))
            }
        }
    }

    /// The world of greedy rollout `i` of `m` ([`rollout_instance`]).
    pub fn rollout(&mut self, i: u64, m: u64) -> &mut dyn Env {
        match self.range {
            None => &mut *self.worlds[0],
            Some(r) => &mut *self.worlds[(rollout_instance(r, i, m) - r.start) as usize],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rollouts_spread_over_the_range_and_cover_it_evenly() {
        let r = IdRange { start: 10, end: 60 };
        let ids: Vec<u64> = (0..20).map(|i| rollout_instance(r, i, 20)).collect();
        assert_eq!(ids[..4], [10, 12, 15, 17]);
        assert!(ids.windows(2).all(|w| w[0] < w[1]), "{ids:?}");
        // More rollouts than instances: each instance 2 or 3 times.
        let small = IdRange { start: 0, end: 8 };
        let mut count = [0; 8];
        for i in 0..20 {
            count[rollout_instance(small, i, 20) as usize] += 1;
        }
        assert!(count.iter().all(|&c| c == 2 || c == 3), "{count:?}");
        let one = IdRange { start: 7, end: 8 };
        assert!((0..20).all(|i| rollout_instance(one, i, 20) == 7));
    }
}
