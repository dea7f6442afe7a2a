//! [`Rovers`]: episodes of one Mountain Car Collection variant in lockstep,
//! one rover per slot in one shared world (see [`crate::env::lockstep`]).
//!
//! The shared world is the variant's world without its rover: the ground
//! polyline, in collision group 1, and one rover per slot, in group 2,
//! touching only group 1. A rover's only contact pair is the one with the
//! ground; its first touching manifold takes the pair's solver colour, the
//! others rapier's overflow colour, whose solve order is shared by every
//! body of the world. With two or more overflow manifolds (three touching
//! manifolds, a rover across two polyline vertices) the slot falls back to
//! a world of its own ([`Fallback::OverflowManifolds`]).

use super::config::Params;
use super::env::{park_position, start_position, start_x, ControlStep, Episode};
use super::world::{body_state, build_world, rover_body, rover_collider, Terrain, World};
use super::{MountainCarCollection, PUSH};
use crate::env::lockstep::{Body, Fallback, FallbackCounts, Lockstep, Mode, SlotStep, Slots};
use crate::env::rapier::PhysicsState;
use crate::env::{Env, EnvSpec, IndexedStep};
use crate::error::EnvError;
use rapier2d::prelude::*;

/// The ground's collision group (it touches everything).
const GROUND: InteractionGroups =
    InteractionGroups::new(Group::GROUP_1, Group::ALL, InteractionTestMode::And);
/// The rovers' collision group: they touch the ground, not each other.
const ROVER: InteractionGroups =
    InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);

/// Touching manifolds of one pair from which the order of a body's
/// constraints depends on other bodies (see the module documentation).
const SHARED_ORDER_MANIFOLDS: usize = 3;

/// `slots` rovers of one variant stepping through one shared world.
pub struct Rovers {
    spec: EnvSpec,
    params: Params,
    terrain: Terrain,
    /// The ground and the slots' rovers (the handle `world.rover` is
    /// stale: the variant's own rover was removed).
    world: World,
    pipeline: PhysicsPipeline,
    slots: Slots<(RigidBodyHandle, ColliderHandle)>,
    episodes: Vec<Episode>,
    /// Each slot's control step in progress.
    steps: Vec<Option<ControlStep>>,
    /// Slots whose control step must be computed in their own world.
    fallen: Vec<Option<Fallback>>,
    park: (f32, f32),
    /// Touching manifolds of a rover from which its slot falls back.
    fallback_manifolds: usize,
}

impl Rovers {
    /// The shared world of `params`' variant with `slots` slots, no rover in it yet.
    pub fn new(params: Params, slots: usize) -> Self {
        Self::with_fallback_at(params, slots, SHARED_ORDER_MANIFOLDS)
    }

    /// [`Rovers::new`] with slots falling back to their own world from
    /// `manifolds` touching manifolds on (`1`: at a rover's first contact;
    /// for tests of the fallback path).
    pub fn with_fallback_at(params: Params, slots: usize, manifolds: usize) -> Self {
        let single = MountainCarCollection::new(params.clone());
        let spec = single.spec().clone();
        let terrain = single.terrain().clone();
        let park = park_position(&params, &terrain);
        let mut world = build_world(&params, &terrain, park);
        let ph = &mut world.physics;
        ph.bodies.remove(
            world.rover,
            &mut ph.islands,
            &mut ph.colliders,
            &mut ph.impulse_joints,
            &mut ph.multibody_joints,
            &mut ph.soft_bodies,
            true,
        );
        for (_, c) in ph.colliders.iter_mut() {
            c.set_collision_groups(GROUND);
        }
        Rovers {
            spec,
            params,
            terrain,
            world,
            pipeline: PhysicsPipeline::new(),
            slots: Slots::new(slots),
            episodes: vec![Episode::before_reset(); slots],
            steps: (0..slots).map(|_| None).collect(),
            fallen: vec![None; slots],
            park: (park.0 as f32, park.1 as f32),
            fallback_manifolds: manifolds,
        }
    }

    /// The rapier world all slots share (for benches and tests).
    pub fn physics(&self) -> &PhysicsState {
        &self.world.physics
    }

    /// Moves slot `k`'s body far from everything, at rest, for the next
    /// physics step to drop its pairs.
    fn park(&mut self, k: usize) {
        if let Body::Live((b, _)) = self.slots.body[k] {
            let body = &mut self.world.physics.bodies[b];
            body.set_translation(Vector::new(self.park.0, self.park.1), true);
            body.set_linvel(Vector::ZERO, true);
            body.set_angvel(0.0, true);
            body.reset_forces(true);
            self.slots.park(k);
        }
    }

    fn own_world(&self) -> impl FnOnce() -> Box<dyn Env> {
        let p = self.params.clone();
        move || Box::new(MountainCarCollection::new(p))
    }

    fn indexed(&self, s: crate::env::Step) -> SlotStep {
        Ok(IndexedStep {
            state: self.params.discretizer.index(&s.obs)?,
            reward: s.reward,
            terminated: s.terminated,
            truncated: s.truncated,
            labels: s.labels,
        })
    }
}

/// Removes the bodies parked during the last physics step.
fn remove_parked(ph: &mut PhysicsState, slots: &mut Slots<(RigidBodyHandle, ColliderHandle)>) {
    for (b, _) in slots.parked() {
        ph.bodies.remove(
            b,
            &mut ph.islands,
            &mut ph.colliders,
            &mut ph.impulse_joints,
            &mut ph.multibody_joints,
            &mut ph.soft_bodies,
            true,
        );
    }
}

/// Collider `c`'s touching manifolds (those the solver sees).
fn touching_manifolds(ph: &PhysicsState, c: ColliderHandle) -> usize {
    ph.narrow_phase
        .contact_pairs_with(c)
        .map(|pair| {
            pair.manifolds()
                .iter()
                .filter(|m| {
                    m.data
                        .solver_flags
                        .contains(SolverFlags::COMPUTE_RIGID_IMPULSES)
                        && !m.data.solver_contacts.is_empty()
                })
                .count()
        })
        .sum()
}

impl Lockstep for Rovers {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn slots(&self) -> usize {
        self.slots.len()
    }

    fn reset(&mut self, k: usize, seed: u64) -> Result<Option<usize>, EnvError> {
        match self.slots.body[k] {
            Body::Parking(_) => return Ok(None),
            Body::Live(_) => {
                self.park(k);
                return Ok(None);
            }
            Body::None => {}
            Body::Waiting(_) | Body::Ready(_) => unreachable!("rovers start from a fresh body"),
        }
        let p = &self.params;
        let (x, y) = start_position(p, &self.terrain, start_x(p, seed));
        let ph = &mut self.world.physics;
        let b = ph.bodies.insert(rover_body(p, (x as f64, y as f64)));
        let c = ph.colliders.insert_with_parent(
            rover_collider(p).collision_groups(ROVER),
            b,
            &mut ph.bodies,
        );
        self.slots.body[k] = Body::Live((b, c));
        self.episodes[k] = Episode::start(p, body_state(&ph.bodies[b]));
        self.slots.begin(k, seed);
        self.params
            .discretizer
            .index(&self.episodes[k].obs(p))
            .map(Some)
    }

    fn act(&mut self, k: usize, action: usize) -> Result<(), EnvError> {
        self.spec.check_action(action)?;
        if self.slots.mode[k] == Mode::Idle {
            self.episodes[k].check_running()?;
            return Err(EnvError::NotReset);
        }
        self.slots.record(k, action);
        Ok(())
    }

    fn step(&mut self, out: &mut [Option<SlotStep>]) {
        let n = self.slots.len();
        let Rovers {
            params: p,
            world,
            pipeline,
            slots,
            episodes,
            steps,
            fallen,
            fallback_manifolds,
            ..
        } = self;
        for k in 0..n {
            out[k] = None;
            if !slots.pending[k] || slots.mode[k] != Mode::Shared {
                continue;
            }
            let a = *slots.actions[k].last().expect("an action was set");
            let cs = episodes[k].begin(p, PUSH[a as usize]);
            let Body::Live((b, _)) = slots.body[k] else {
                unreachable!("a shared slot has a live body")
            };
            let body = &mut world.physics.bodies[b];
            body.reset_forces(false);
            if let Some(f) = cs.force {
                body.add_force(Vector::new(f, 0.0), true);
            }
            steps[k] = Some(cs);
        }
        for sub in 0..p.physics.substeps {
            world.physics.step(pipeline);
            if sub == 0 {
                remove_parked(&mut world.physics, slots);
            }
            for k in 0..n {
                let Some(cs) = &mut steps[k] else {
                    continue;
                };
                if cs.terminated || fallen[k].is_some() {
                    continue;
                }
                let Body::Live((b, c)) = slots.body[k] else {
                    unreachable!("a shared slot has a live body")
                };
                if touching_manifolds(&world.physics, c) >= *fallback_manifolds {
                    fallen[k] = Some(Fallback::OverflowManifolds);
                    continue;
                }
                let s = body_state(&world.physics.bodies[b]);
                if episodes[k].physics_step(p, world, s, cs).is_err() {
                    fallen[k] = Some(Fallback::Error);
                }
            }
        }
        for (k, out) in out.iter_mut().enumerate().take(n) {
            if !self.slots.pending[k] {
                continue;
            }
            self.slots.pending[k] = false;
            if self.slots.mode[k] == Mode::Own {
                *out = Some(self.slots.own_step(k));
                continue;
            }
            let cs = self.steps[k].take().expect("a shared slot began a step");
            if let Some(why) = self.fallen[k].take() {
                let make = self.own_world();
                *out = Some(self.slots.fall_back(k, why, make));
                self.park(k);
                continue;
            }
            self.slots.counts.shared_steps += 1;
            let step = self.episodes[k].end(&self.params, cs);
            if step.terminated || step.truncated {
                self.slots.end(k);
                self.park(k);
            }
            *out = Some(self.indexed(step));
        }
    }

    fn release(&mut self, k: usize) {
        self.park(k);
        self.slots.end(k);
    }

    fn fallbacks(&self) -> FallbackCounts {
        self.slots.counts
    }
}
