//! Runs of one rapier environment variant stepped in lockstep through one
//! shared world: the [`Lockstep`] interface, the slot bookkeeping ([`Slots`]),
//! and [`build`], which gives an environment's lockstep version when it has
//! one (Mountain Car Collection's
//! [`crate::env::mountain_car_collection::lockstep::Rovers`], Warehouse
//! Robotics'
//! [`crate::env::warehouse_robotics::lockstep::Robots`]).
//!
//! A rapier pipeline step has a fixed cost that one body per world pays
//! alone; a world holding one body per run (each filtered from the others'
//! bodies by collision groups) pays it once for all of them. Every run
//! still owns its episode state, its generators and its results: a slot's
//! trajectory is the bits the same episode gives in a world of its own
//! (the single-body environment, the reference path), whatever the other
//! slots do. `docs/PHYSICS.md` (section 7) gives the facts about rapier
//! this rests on:
//!
//! - **A reset gives the body what the template gives.** An episode's
//!   first step needs the body as the primed template a single-body world
//!   clones holds it: without contact pairs, and (the warehouse) with the
//!   broad-phase leaf and pairs the template's collision pass made. A slot
//!   whose episode ends moves its body far from everything ("parking",
//!   [`Slots::park`]): the next physics step's broad phase drops the body's
//!   pairs (and their solver colours); the parked body is then removed, and
//!   the slot's next episode starts with a freshly built body (the slot
//!   waits one control step).
//! - **Each body keeps its pair orientation.** A pair's colliders are
//!   ordered by arena index, and the order decides which shape is first in
//!   every contact computation; the slots' bodies take indices on the same
//!   side of the static colliders' as the body alone does.
//! - **Where rapier orders one body's work by something global, the slot
//!   falls back to its own world.** Such a state is detected after every
//!   physics step ([`Fallback`]: manifolds in rapier's overflow colour,
//!   whose order comes from the whole world's history; for the warehouse
//!   also pairs that begin touching together, and sweeps that may meet two
//!   walls); the slot's episode is then replayed in a world of its own from
//!   its start (the recorded actions) and finished there, so a slot never
//!   delivers a step its own world would not give.

use crate::env::{Env, EnvSpec, IndexedStep};
use crate::error::EnvError;

/// What one control step of a slot gave.
pub type SlotStep = Result<IndexedStep, EnvError>;

/// Episodes of one environment variant in lockstep: `slots()` independent
/// episode streams over one physics world.
pub trait Lockstep: Send {
    /// The variant's description (that of its single-body environment).
    fn spec(&self) -> &EnvSpec;

    /// Number of slots.
    fn slots(&self) -> usize;

    /// Starts slot `k`'s next episode from `seed` and returns the start's
    /// tabular index, or `None` while the slot's previous body is being
    /// cleared from the world: call again (with the same seed) after the
    /// next [`Lockstep::step`].
    fn reset(&mut self, k: usize, seed: u64) -> Result<Option<usize>, EnvError>;

    /// Sets slot `k`'s discrete action for the next step (validated first,
    /// as [`Env::step`] does).
    fn act(&mut self, k: usize, action: usize) -> Result<(), EnvError>;

    /// One control step of every slot that has an action: `out[k]` gets
    /// slot `k`'s result (`None` for slots without an action). The results
    /// are those of [`Env::step_indexed`] on the slot's own world.
    fn step(&mut self, out: &mut [Option<SlotStep>]);

    /// Slot `k` runs no more episodes: its body leaves the world.
    fn release(&mut self, k: usize);

    /// How many control steps slots spent in their own world (replays and
    /// the remainder of their episodes) and how many fallbacks each cause
    /// triggered, since the start.
    fn fallbacks(&self) -> FallbackCounts;
}

/// Why a slot left the shared world for its own (see the module
/// documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fallback {
    /// The body had two or more manifolds in rapier's overflow colour: their
    /// solve order comes from the order of every body's overflow
    /// manifolds.
    OverflowManifolds,
    /// Two or more of the body's contact pairs began touching in one physics
    /// step: rapier gives them solver colours in the order of their
    /// contact-graph edges, which the other bodies' pairs reorder (a
    /// robot entering a corner).
    NewContacts,
    /// Continuous collision detection swept the body with two or more
    /// static colliders in reach: the time of impact it keeps depends on the
    /// order in which the broad phase's tree, shared by every body, lists
    /// them.
    CcdOrder,
    /// The slot's episode got no action for a control step of the shared
    /// world, whose physics moved its body on regardless (a world of its
    /// own moves only when stepped).
    Skipped,
    /// The step failed (a non-finite state): the body's own world gives the
    /// error exactly as it would have happened there.
    Error,
}

/// Fallback statistics of a lockstep environment.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FallbackCounts {
    pub overflow_manifolds: u64,
    pub new_contacts: u64,
    pub ccd_order: u64,
    pub skipped: u64,
    pub errors: u64,
    /// Control steps computed in slots' own worlds (replayed or continued).
    pub own_world_steps: u64,
    /// Control steps computed in the shared world.
    pub shared_steps: u64,
}

impl FallbackCounts {
    /// Counts one fallback.
    pub fn add(&mut self, why: Fallback) {
        match why {
            Fallback::OverflowManifolds => self.overflow_manifolds += 1,
            Fallback::NewContacts => self.new_contacts += 1,
            Fallback::CcdOrder => self.ccd_order += 1,
            Fallback::Skipped => self.skipped += 1,
            Fallback::Error => self.errors += 1,
        }
    }

    /// All fallbacks.
    pub fn total(&self) -> u64 {
        self.overflow_manifolds + self.new_contacts + self.ccd_order + self.skipped + self.errors
    }
}

/// Where a slot's body is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Body<H> {
    /// No body: a fresh one is built at the next reset.
    None,
    /// A fresh body waiting where its single-body environment's template
    /// world holds it, before the collision-detection pass that template
    /// went through (the warehouse; see its `lockstep` module).
    Waiting(H),
    /// A fresh body where the template holds it, after that pass: the next
    /// reset moves it to its episode's start.
    Ready(H),
    /// In an episode (or just after one), with contact pairs possibly.
    Live(H),
    /// Moved far from everything: the next physics step drops its pairs,
    /// then it is removed ([`Slots::parked`]).
    Parking(H),
}

/// Which world a slot's episode runs in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Between episodes.
    Idle,
    /// In the shared world.
    Shared,
    /// In its own world until the episode ends.
    Own,
}

/// The per-slot bookkeeping of a lockstep environment:
/// bodies, episode seeds, the actions taken so far (for a replay in the
/// slot's own world) and the fallback counts.
pub struct Slots<H> {
    pub body: Vec<Body<H>>,
    pub mode: Vec<Mode>,
    /// The seed of each slot's current episode.
    pub seed: Vec<u64>,
    /// Actions of each slot's current episode so far (the last one is the
    /// pending step's).
    pub actions: Vec<Vec<u8>>,
    /// Whether each slot has an action for the next step.
    pub pending: Vec<bool>,
    /// Each slot's own world, built at its first fallback.
    pub own: Vec<Option<Box<dyn Env>>>,
    pub counts: FallbackCounts,
}

impl<H: Copy> Slots<H> {
    /// `n` slots without bodies.
    pub fn new(n: usize) -> Self {
        Slots {
            body: vec![Body::None; n],
            mode: vec![Mode::Idle; n],
            seed: vec![0; n],
            actions: vec![Vec::new(); n],
            pending: vec![false; n],
            own: (0..n).map(|_| None).collect(),
            counts: FallbackCounts::default(),
        }
    }

    pub fn len(&self) -> usize {
        self.body.len()
    }

    pub fn is_empty(&self) -> bool {
        self.body.is_empty()
    }

    /// Marks slot `k`'s body as parking (the caller moved it away).
    pub fn park(&mut self, k: usize) {
        if let Body::Live(h) | Body::Waiting(h) | Body::Ready(h) = self.body[k] {
            self.body[k] = Body::Parking(h);
        }
    }

    /// After a physics step: the waiting bodies went through its
    /// collision-detection pass.
    pub fn stepped(&mut self) {
        for b in &mut self.body {
            if let Body::Waiting(h) = *b {
                *b = Body::Ready(h);
            }
        }
    }

    /// After a physics step: the bodies that were parking, now without
    /// contact pairs, for the caller to remove (their slots have no body).
    pub fn parked(&mut self) -> impl Iterator<Item = H> + '_ {
        self.body.iter_mut().filter_map(|b| match *b {
            Body::Parking(h) => {
                *b = Body::None;
                Some(h)
            }
            _ => None,
        })
    }

    /// Records slot `k`'s action for the next step.
    pub fn record(&mut self, k: usize, action: usize) {
        self.actions[k].push(action as u8);
        self.pending[k] = true;
    }

    /// Starts slot `k`'s episode from `seed` in the shared world.
    pub fn begin(&mut self, k: usize, seed: u64) {
        self.seed[k] = seed;
        self.actions[k].clear();
        self.pending[k] = false;
        self.mode[k] = Mode::Shared;
    }

    /// Slot `k`'s episode ended (its body stays until the next reset).
    pub fn end(&mut self, k: usize) {
        self.mode[k] = Mode::Idle;
    }

    /// Replays slot `k`'s episode so far in its own world (`make` builds
    /// that world the first time) and returns the result of the pending
    /// step there; the slot then stays in its own world until the episode
    /// ends. The caller parks the slot's shared body.
    pub fn fall_back(
        &mut self,
        k: usize,
        why: Fallback,
        make: impl FnOnce() -> Box<dyn Env>,
    ) -> Result<IndexedStep, EnvError> {
        self.counts.add(why);
        self.mode[k] = Mode::Own;
        let env = self.own[k].get_or_insert_with(make);
        env.reset(self.seed[k]);
        let (last, before) = self.actions[k]
            .split_last()
            .expect("a fallback happens during a step");
        for &a in before {
            let s = env.step_indexed(a as usize)?;
            debug_assert!(
                !(s.terminated || s.truncated),
                "replayed past the episode's end"
            );
        }
        self.counts.own_world_steps += self.actions[k].len() as u64;
        env.step_indexed(*last as usize)
    }

    /// One step of slot `k` in its own world.
    pub fn own_step(&mut self, k: usize) -> Result<IndexedStep, EnvError> {
        let a = *self.actions[k].last().expect("an action was set");
        self.counts.own_world_steps += 1;
        self.own[k]
            .as_mut()
            .expect("the slot fell back")
            .step_indexed(a as usize)
    }
}

/// The lockstep version of `env`'s variant with `slots` slots, when it has
/// one (the rapier worlds); `None` otherwise.
pub fn build(env: &mut dyn Env, slots: usize) -> Option<Box<dyn Lockstep>> {
    use crate::env::mountain_car_collection::{self, MountainCarCollection};
    use crate::env::warehouse_robotics::{self, WarehouseRobotics};
    let any = env.as_any_mut()?;
    if let Some(e) = any.downcast_mut::<MountainCarCollection>() {
        return Some(Box::new(mountain_car_collection::lockstep::Rovers::new(
            e.params().clone(),
            slots,
        )));
    }
    if let Some(e) = any.downcast_mut::<WarehouseRobotics>() {
        return Some(Box::new(warehouse_robotics::lockstep::Robots::new(
            e.params().clone(),
            slots,
        )));
    }
    None
}
