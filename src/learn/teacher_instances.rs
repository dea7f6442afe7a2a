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
//! - **One table over all instances** ([`SharedStates`]). Instances number
//!   their tabular states their own way (a grid world numbers its reachable
//!   cells, and two mazes have different ones), so the teacher's table is
//!   over the *union* of the instances' states, a state being its point in
//!   the named dimensions ([`StateSpace::point`]: cell and inventory for the
//!   grids): instance `a`'s states in its order, then each further
//!   instance's new points in its order. Every instance must have instance
//!   `a`'s dimensions (names and ranges) and actions: the grid worlds'
//!   instances have the hand-made map's size, so they do; the physics
//!   generators size the discretizer's `x` (and `y`) to each instance's
//!   world, so a range of them is refused, naming the first that differs.
//! - **Read on another source** (a benchmark pair's source instance, the
//!   hand-made source): the teacher's row of the same point, or an
//!   unadvised (all-zero) row for a point no training instance has
//!   ([`SharedStates::project`]); this is the table the mapped methods read
//!   through χ and the teacher alone plays.
//! - With one instance (`"k..k+1"`) the union is instance `k`'s own states
//!   and every episode and rollout is on instance `k` with the same seeds in
//!   the same order: the teacher is, value for value, the one
//!   `source.instance = k` trains.
//!
//! Every instance's world is built before the first episode, so a refusal
//! comes before any training.

use crate::config::{EnvConfig, IdRange};
use crate::env::{Env, EnvSpec, IndexedStep, Obs, Scene, Step, Variant};
use crate::error::{EnvError, Error, Result};
use crate::learn::episode::{derive_seed, streams};
use crate::learn::QTable;
use crate::spaces::{StateDim, StateSpace};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;
use std::sync::Arc;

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

/// A state's point as a key (bits, with −0 folded into 0).
fn key(p: &[f64]) -> Vec<u64> {
    p.iter()
        .map(|&v| if v == 0.0 { 0.0f64 } else { v }.to_bits())
        .collect()
}

/// Dimensions as a refusal names them.
fn describe(dims: &[StateDim]) -> String {
    dims.iter()
        .map(|d| format!("{} in [{}, {}]", d.name, d.low, d.high))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The source state space of `c`, or an input error naming `what`.
fn space_of(c: &EnvConfig, what: &str) -> Result<Box<dyn StateSpace>> {
    c.state_space(Variant::Source).ok_or_else(|| {
        Error::Input(format!(
            "{}: `teacher.instances`: {what} has no tabular state dimensions, so instances cannot share a table",
            c.origin.label()
        ))
    })
}

/// One training instance: its configuration, and the shared index of each
/// of its tabular states.
type Instance = (EnvConfig, Vec<u32>);

/// The tabular states of a randomized teacher: the union of its instances'
/// states by point (see the module documentation).
pub struct SharedStates {
    dims: Vec<StateDim>,
    index: HashMap<Vec<u64>, u32>,
}

impl SharedStates {
    /// The shared states of `cfg`'s `teacher.instances` = `range`, with each
    /// instance's configuration and its states' shared indices; refused when
    /// an instance's dimensions differ from the first's.
    fn build(cfg: &EnvConfig, range: IdRange) -> Result<(SharedStates, Vec<Instance>)> {
        let mut shared = SharedStates {
            dims: Vec::new(),
            index: HashMap::new(),
        };
        let mut out = Vec::with_capacity(range.len() as usize);
        let mut point = Vec::new();
        for id in range.start..range.end {
            let c = cfg.source_instance(id)?;
            let space = space_of(&c, &format!("source instance {id}"))?;
            if id == range.start {
                shared.dims = space.dims().to_vec();
            } else if space.dims() != shared.dims.as_slice() {
                return Err(Error::Input(format!(
                    "{}: `teacher.instances` = \"{range}\": source instance {id}'s tabular state ({}) differs from instance {}'s ({}): one teacher's table needs the same dimensions on every instance. The grid worlds' instances share the hand-made map's size; the physics generators size the discretizer to each instance's world, so their instances cannot share a table",
                    cfg.origin.label(),
                    describe(space.dims()),
                    range.start,
                    describe(&shared.dims),
                )));
            }
            point.resize(space.dims().len(), 0.0);
            let local: Vec<u32> = (0..space.n_states())
                .map(|s| {
                    space.point(s, &mut point);
                    let next = shared.index.len() as u32;
                    *shared.index.entry(key(&point)).or_insert(next)
                })
                .collect();
            out.push((c, local));
        }
        Ok((shared, out))
    }

    /// The shared states of the teacher `cfg` configures (`teacher.instances`
    /// must be `range`), without its worlds: what reading its table needs.
    pub fn of(cfg: &EnvConfig, range: IdRange) -> Result<SharedStates> {
        if cfg.teacher_instances() != Some(range) {
            return Err(Error::Input(format!(
                "{}: the teacher was trained on source instances {range}, but this configuration's teacher.instances is {}",
                cfg.origin.label(),
                cfg.teacher_instances()
                    .map_or("not set".into(), |r| format!("\"{r}\""))
            )));
        }
        Self::build(cfg, range).map(|(s, _)| s)
    }

    /// Number of shared states (the teacher table's).
    pub fn n_states(&self) -> usize {
        self.index.len()
    }

    /// The table `q` (over these states) read on `cfg`'s source: per source
    /// state, the row of the shared state with its point, or an all-zero
    /// (unadvised) row when no training instance has that point.
    pub fn project(&self, q: &QTable, cfg: &EnvConfig) -> Result<QTable> {
        let space = space_of(cfg, "the source")?;
        if space.dims() != self.dims.as_slice() {
            return Err(Error::Input(format!(
                "{}: the randomized teacher's states ({}) are not this source's ({}): its table cannot be read here",
                cfg.origin.label(),
                describe(&self.dims),
                describe(space.dims())
            )));
        }
        if q.n_states() != self.n_states() {
            return Err(Error::Input(format!(
                "{}: the randomized teacher's Q-table has {} states, but its instances have {} together; pass --retrain-teacher",
                cfg.origin.label(),
                q.n_states(),
                self.n_states()
            )));
        }
        let (n_q, n_a) = (q.n_q(), q.n_actions());
        let mut values = vec![0.0; space.n_states() * n_q * n_a];
        let mut point = vec![0.0; self.dims.len()];
        for (s, out) in values.chunks_mut(n_q * n_a).enumerate() {
            space.point(s, &mut point);
            if let Some(&t) = self.index.get(&key(&point)) {
                let t = t as usize;
                out.copy_from_slice(&q.values()[t * n_q * n_a..(t + 1) * n_q * n_a]);
            }
        }
        Ok(QTable::from_values(space.n_states(), n_q, n_a, values))
    }
}

/// The teacher's table `q` over `cfg`'s source states: `q` itself for a
/// single-source teacher, [`SharedStates::project`]ed for one trained on
/// `instances`.
pub fn on_source(cfg: &EnvConfig, instances: Option<IdRange>, q: &QTable) -> Result<QTable> {
    match instances {
        None => Ok(q.clone()),
        Some(r) => SharedStates::of(cfg, r)?.project(q, cfg),
    }
}

/// An instance's world with its states renumbered into the shared states.
struct Renumbered {
    env: Box<dyn Env>,
    spec: EnvSpec,
    shared: Arc<[u32]>,
}

impl Renumbered {
    fn map(&self, s: usize) -> usize {
        self.shared[s] as usize
    }
}

impl Env for Renumbered {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset(&mut self, seed: u64) -> Obs {
        self.env.reset(seed)
    }
    fn step(&mut self, action: usize) -> std::result::Result<Step, EnvError> {
        self.env.step(action)
    }
    fn state_index(&self, obs: &Obs) -> std::result::Result<usize, EnvError> {
        self.env.state_index(obs).map(|s| self.map(s))
    }
    fn scene(&self) -> Scene {
        self.env.scene()
    }
    fn continuous_dim(&self) -> usize {
        self.env.continuous_dim()
    }
    fn action_point(&self, action: usize) -> Option<Vec<f64>> {
        self.env.action_point(action)
    }
    fn step_continuous(&mut self, action: &[f64]) -> std::result::Result<Step, EnvError> {
        self.env.step_continuous(action)
    }
    fn step_indexed(&mut self, action: usize) -> std::result::Result<IndexedStep, EnvError> {
        let mut st = self.env.step_indexed(action)?;
        st.state = self.map(st.state);
        Ok(st)
    }
    fn reset_indexed(&mut self, seed: u64) -> std::result::Result<usize, EnvError> {
        self.env.reset_indexed(seed).map(|s| self.map(s))
    }
}

/// The source worlds of one teacher training, with its instance draws.
pub struct SourceWorlds {
    /// The randomized range (`None`: the source variant alone).
    range: Option<IdRange>,
    /// One world per instance of the range, in id order, numbering its
    /// states into the shared states (one world without a range).
    worlds: Vec<Box<dyn Env>>,
    /// The stream of training-episode instances.
    draws: ChaCha8Rng,
}

impl SourceWorlds {
    /// The worlds of `cfg`'s teacher with seed `seed`: its source variant,
    /// or every instance of `teacher.instances` (refused, as an input error
    /// naming the key, when their dimensions or actions differ).
    pub fn new(cfg: &EnvConfig, seed: u64) -> Result<SourceWorlds> {
        let draws = draw_stream(seed);
        let Some(range) = cfg.teacher_instances() else {
            return Ok(SourceWorlds {
                range: None,
                worlds: vec![cfg.build(Variant::Source)?],
                draws,
            });
        };
        let (shared, instances) = SharedStates::build(cfg, range)?;
        let n = shared.n_states();
        let mut worlds: Vec<Box<dyn Env>> = Vec::with_capacity(instances.len());
        for (id, (c, local)) in (range.start..).zip(instances) {
            let env = c.build(Variant::Source)?;
            if let Some(first) = worlds.first() {
                let (a, b) = (&first.spec().actions, &env.spec().actions);
                if a != b {
                    return Err(Error::Input(format!(
                        "{}: `teacher.instances` = \"{range}\": source instance {id}'s actions ({}) differ from instance {}'s ({})",
                        cfg.origin.label(),
                        b.join(" "),
                        range.start,
                        a.join(" ")
                    )));
                }
            }
            let identity =
                local.len() == n && local.iter().enumerate().all(|(i, &s)| s as usize == i);
            if identity {
                // The instance's own numbering (always so with one instance).
                worlds.push(env);
                continue;
            }
            let spec = EnvSpec {
                n_states: n,
                ..env.spec().clone()
            };
            worlds.push(Box::new(Renumbered {
                env,
                spec,
                shared: local.into(),
            }));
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

    /// What sizes the teacher's table (its states: the shared states).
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

    /// Every state a training world reports is the shared state of the
    /// point it observes (cell and inventory), on every instance.
    #[test]
    fn training_worlds_report_the_shared_state_of_what_they_observe() {
        let cfg = EnvConfig::load("dungeon_quest", &["teacher.instances=0..3".into()]).unwrap();
        let range = cfg.teacher_instances().unwrap();
        let (shared, _) = SharedStates::build(&cfg, range).unwrap();
        let mut worlds = SourceWorlds::new(&cfg, 0).unwrap();
        assert_eq!(worlds.spec().n_states, shared.n_states());
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut seen = std::collections::BTreeSet::new();
        for k in 0..3 {
            let env = &mut worlds.worlds[k];
            let obs = env.reset(k as u64);
            let mut s = env.state_index(&obs).unwrap();
            assert_eq!(shared.index[&key(obs.as_slice())] as usize, s);
            for _ in 0..400 {
                let a = rng.random_range(0..6);
                let obs = match env.step(a).unwrap() {
                    st if st.terminated || st.truncated => env.reset(k as u64),
                    st => st.obs,
                };
                let want = shared.index[&key(obs.as_slice())] as usize;
                s = env.state_index(&obs).unwrap();
                assert_eq!(s, want, "instance {k} at {:?}", obs.as_slice());
                seen.insert(s);
            }
        }
        assert!(seen.len() > 50, "{} states visited", seen.len());
    }
}
