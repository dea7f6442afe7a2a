//! [`Robots`]: episodes of one Warehouse Robotics variant in lockstep, one
//! robot per slot in one shared world (see [`crate::env::lockstep`]).
//!
//! The shared world is the variant's world with one robot per slot: the
//! robots' colliders first (arena indices below every wall's, as the
//! robot's is alone, so each robot stays the first shape of its pairs), in
//! collision group 2, which touches only group 1; then the walls and
//! shelves, in group 1. Robots therefore never touch each other, each is
//! its own island against fixed colliders, and `docs/PHYSICS.md` (section
//! 7) gives the rapier facts the rest rests on:
//!
//! - **A robot starts from what the template gives.** The single-robot
//!   environment clones a template whose robot waits at the centre of the
//!   start cell after one collision-detection pass (its broad-phase leaf
//!   and its pairs were made there), then moves it to the jittered start. A
//!   slot's robot does the same: after an episode the robot is parked far
//!   from everything for one physics step (which drops its pairs and
//!   solver colours) and removed; a fresh robot is inserted at the start
//!   cell's centre ([`Body::Waiting`]), goes through the next physics step
//!   at rest there ([`Body::Ready`]: it made its leaf and pairs as the
//!   template's did), and the next reset moves it to its start.
//! - **Where rapier orders one robot's work by something global, the slot
//!   falls back to its own world** (its episode is replayed there from the
//!   start and finished there), detected after every physics step:
//!   two or more pairs that began touching in that step
//!   ([`Fallback::NewContacts`]: their solver colours follow the contact
//!   graph's edge order); two or more manifolds in rapier's overflow
//!   colour ([`Fallback::OverflowManifolds`]); continuous collision
//!   detection active with two or more walls in reach of the sweep
//!   ([`Fallback::CcdOrder`]: rapier keeps the first time of impact below
//!   the best so far, in the order of the shared broad-phase tree, and a
//!   root finder bracketed by that best gives other bits); a step without
//!   an action ([`Fallback::Skipped`]); a non-finite state
//!   ([`Fallback::Error`]).
//! - **At most [`MAX_SLOTS`] slots.** rapier lays a colour of 125 or more
//!   constraints out before the smaller colours; a robot touching several
//!   walls has its constraints in several colours, whose relative order
//!   must stay ascending as alone.

use super::config::Params;
use super::episode::{ControlStep, Episode, Layout};
use super::world::{integration_parameters, robot_body, robot_collider, walls, GRAVITY};
use super::{WarehouseRobotics, DIRECTIONS};
use crate::env::lockstep::{Body, Fallback, FallbackCounts, Lockstep, Mode, SlotStep, Slots};
use crate::env::rapier::PhysicsState;
use crate::env::{Env, EnvSpec, IndexedStep};
use crate::error::EnvError;
use rapier2d::prelude::*;

/// The walls' and shelves' collision group (they touch everything).
const WALL: InteractionGroups =
    InteractionGroups::new(Group::GROUP_1, Group::ALL, InteractionTestMode::And);
/// The robots' collision group: they touch the walls, not each other.
const ROBOT: InteractionGroups =
    InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);

/// Most slots of one shared world: rapier moves a solver colour of 125 or
/// more constraints (`CHUNK_BATCH · LAYOUT_REF_WORKERS / 2` chunks of 4) ahead
/// of the smaller ones, and each robot has at most one constraint per
/// colour.
pub const MAX_SLOTS: usize = 124;

/// Pairs beginning to touch in one physics step from which a robot's
/// solver colours depend on other robots (see the module documentation).
const SHARED_ORDER_NEW_CONTACTS: usize = 2;

/// Slack (m) beyond the robot's radius within which a wall on a CCD sweep's
/// path counts as one it may hit ([`walls_in_reach`]): rapier's target
/// separation is `r` less its linear slop; the slack covers f32 rounding
/// and the velocity estimate of the integrated pose.
const CCD_HIT_SLACK: f64 = 0.005;

type Handles = (RigidBodyHandle, ColliderHandle);

/// `slots` robots of one variant stepping through one shared world.
pub struct Robots {
    spec: EnvSpec,
    params: Params,
    layout: Layout,
    physics: PhysicsState,
    pipeline: PhysicsPipeline,
    slots: Slots<Handles>,
    episodes: Vec<Episode>,
    /// Each slot's control step in progress.
    steps: Vec<Option<ControlStep>>,
    /// Slots whose control step must be computed in their own world.
    fallen: Vec<Option<Fallback>>,
    /// The walls each slot's robot touched (active contacts) after the last
    /// physics step.
    touching: Vec<Vec<ColliderHandle>>,
    /// Slots that run no more episodes (their parked body is not replaced).
    released: Vec<bool>,
    /// The walls' and shelves' boxes `[x0, y0, x1, y1]`, m.
    walls: Vec<[f64; 4]>,
    park: Vector,
    /// New touching pairs in one physics step from which a slot falls back.
    fallback_new_contacts: usize,
    /// Scratch list of touching walls.
    scratch: Vec<ColliderHandle>,
}

impl Robots {
    /// The shared world of `params`' variant with `slots` slots, each robot
    /// ready at the start cell's centre.
    ///
    /// # Panics
    ///
    /// If `slots` exceeds [`MAX_SLOTS`].
    pub fn new(params: Params, slots: usize) -> Self {
        Self::with_fallback_at(params, slots, SHARED_ORDER_NEW_CONTACTS)
    }

    /// [`Robots::new`] with slots falling back to their own world from
    /// `new_contacts` pairs beginning to touch in one physics step on (`1`:
    /// at a robot's first contact; for tests of the fallback path).
    pub fn with_fallback_at(params: Params, slots: usize, new_contacts: usize) -> Self {
        assert!(
            slots <= MAX_SLOTS,
            "{slots} slots: a shared warehouse world holds at most {MAX_SLOTS}"
        );
        let spec = WarehouseRobotics::new(params.clone()).spec().clone();
        let layout = Layout::new(&params);
        let p = &params.physics;
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let mut state = Slots::new(slots);
        for k in 0..slots {
            let b = bodies.insert(robot_body(p, layout.start_pos));
            let c = colliders.insert_with_parent(
                robot_collider(p).collision_groups(ROBOT),
                b,
                &mut bodies,
            );
            state.body[k] = Body::Waiting((b, c));
        }
        for w in walls(&params.map, params.cell_size, p) {
            colliders.insert(w.collision_groups(WALL));
        }
        let mut physics = PhysicsState::new(bodies, colliders, integration_parameters(p), GRAVITY);
        // The template's collision pass, for every robot at once.
        physics.prime();
        state.stepped();
        let cell = params.cell_size;
        let boxes = params
            .map
            .blocks()
            .iter()
            .map(|b| {
                [
                    b.i0 as f64 * cell,
                    b.j0 as f64 * cell,
                    b.i1 as f64 * cell,
                    b.j1 as f64 * cell,
                ]
            })
            .collect();
        let (w, h) = (
            params.map.width as f64 * cell,
            params.map.height as f64 * cell,
        );
        Robots {
            spec,
            layout,
            physics,
            pipeline: PhysicsPipeline::new(),
            slots: state,
            episodes: vec![Episode::before_reset(&params); slots],
            steps: (0..slots).map(|_| None).collect(),
            fallen: vec![None; slots],
            touching: vec![Vec::new(); slots],
            released: vec![false; slots],
            walls: boxes,
            // Ten map sizes south-west of the map: nothing is in reach.
            park: Vector::new((-10.0 * w) as f32, (-10.0 * h) as f32),
            fallback_new_contacts: new_contacts,
            scratch: Vec::new(),
            params,
        }
    }

    /// The rapier world all slots share (for benches and tests).
    pub fn physics(&self) -> &PhysicsState {
        &self.physics
    }

    /// Moves slot `k`'s body far from everything, at rest, for the next
    /// physics step to drop its pairs.
    fn park(&mut self, k: usize) {
        if let Body::Live((b, _)) | Body::Waiting((b, _)) | Body::Ready((b, _)) = self.slots.body[k]
        {
            let body = &mut self.physics.bodies[b];
            body.set_translation(self.park, true);
            body.set_linvel(Vector::ZERO, true);
            body.reset_forces(true);
            self.slots.park(k);
        }
    }

    fn own_world(&self) -> impl FnOnce() -> Box<dyn Env> {
        let p = self.params.clone();
        move || Box::new(WarehouseRobotics::new(p))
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

    /// After a physics step: the bodies inserted before it are ready; the
    /// parked ones, once without pairs, are removed and (unless their slot
    /// was released) replaced by a fresh robot waiting at the start cell's
    /// centre.
    fn replace_parked(&mut self) {
        self.slots.stepped();
        let ph = &mut self.physics;
        let p = &self.params.physics;
        for k in 0..self.slots.len() {
            let Body::Parking((b, c)) = self.slots.body[k] else {
                continue;
            };
            if ph.narrow_phase.contact_pairs_with(c).next().is_some() {
                continue;
            }
            ph.bodies.remove(
                b,
                &mut ph.islands,
                &mut ph.colliders,
                &mut ph.impulse_joints,
                &mut ph.multibody_joints,
                &mut ph.soft_bodies,
                true,
            );
            self.slots.body[k] = if self.released[k] {
                Body::None
            } else {
                let b = ph.bodies.insert(robot_body(p, self.layout.start_pos));
                let c = ph.colliders.insert_with_parent(
                    robot_collider(p).collision_groups(ROBOT),
                    b,
                    &mut ph.bodies,
                );
                // A removed robot's arena slot: below every wall's.
                debug_assert!(c.into_raw_parts().0 < self.slots.len() as u32);
                Body::Waiting((b, c))
            };
        }
    }
}

/// Updates `touching` to the walls collider `c` touches (active contacts)
/// and returns how many of them are new, and the touching manifolds beyond
/// the first of each pair (rapier's overflow colour).
fn contact_changes(
    ph: &PhysicsState,
    c: ColliderHandle,
    touching: &mut Vec<ColliderHandle>,
    scratch: &mut Vec<ColliderHandle>,
) -> (usize, usize) {
    scratch.clear();
    let mut overflow = 0;
    for pair in ph.narrow_phase.contact_pairs_with(c) {
        if !pair.has_any_active_contact() {
            continue;
        }
        scratch.push(if pair.collider1 == c {
            pair.collider2
        } else {
            pair.collider1
        });
        let solved = pair
            .solver_manifolds()
            .iter()
            .filter(|m| {
                m.data
                    .solver_flags
                    .contains(SolverFlags::COMPUTE_RIGID_IMPULSES)
                    && !m.data.solver_contacts.is_empty()
            })
            .count();
        overflow += solved.saturating_sub(1);
    }
    let new = scratch.iter().filter(|h| !touching.contains(h)).count();
    std::mem::swap(touching, scratch);
    (new, overflow)
}

/// How many walls the CCD sweep of a robot of radius `r` (linear damping
/// `damping`) that started the physics step at `from` and ended it as
/// `body` may hit: those it approaches and that its path comes within
/// `r +` [`CCD_HIT_SLACK`] of. rapier sweeps from `from` to the pose the
/// solver integrated, `from + v·dt` with `v` the velocity before damping
/// (`body.linvel()·(1 + damping·dt)`), and clamps the pose at the first
/// impact found, on that path; only a wall the path reaches within the
/// target separation (just under `r`) gives an impact after the start, and
/// a wall the robot does not approach gives none (its separation along the
/// first separating axis never decreases). The pushing-out of contacts can
/// move the integrated pose away from a touched wall, never into it.
fn walls_in_reach(
    walls: &[[f64; 4]],
    r: f64,
    damping: f64,
    dt: f64,
    from: Vector,
    body: &RigidBody,
) -> usize {
    let (v, now) = (body.linvel(), body.translation());
    let a = (from.x as f64, from.y as f64);
    let grow = (1.0 + damping * dt) * dt;
    let end = (a.0 + v.x as f64 * grow, a.1 + v.y as f64 * grow);
    let now = (now.x as f64, now.y as f64);
    // The box around the path grown by the reach: walls outside it are out
    // of reach (a cheap test before the distances).
    let reach = r + CCD_HIT_SLACK;
    let x0 = a.0.min(end.0).min(now.0) - reach;
    let x1 = a.0.max(end.0).max(now.0) + reach;
    let y0 = a.1.min(end.1).min(now.1) - reach;
    let y1 = a.1.max(end.1).max(now.1) + reach;
    walls
        .iter()
        .filter(|w| w[0] <= x1 && x0 <= w[2] && w[1] <= y1 && y0 <= w[3])
        .filter(|w| {
            let d0 = point_box(a, w);
            let d = segment_box(a, end, w).min(segment_box(a, now, w));
            d < d0 && d <= r + CCD_HIT_SLACK
        })
        .count()
}

/// Distance from `p` to the box `[x0, y0, x1, y1]`.
fn point_box(p: (f64, f64), w: &[f64; 4]) -> f64 {
    let dx = (w[0] - p.0).max(p.0 - w[2]).max(0.0);
    let dy = (w[1] - p.1).max(p.1 - w[3]).max(0.0);
    dx.hypot(dy)
}

/// Distance from `p` to the segment `a`–`b`.
fn point_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (ux, uy) = (b.0 - a.0, b.1 - a.1);
    let l2 = ux * ux + uy * uy;
    let t = if l2 > 0.0 {
        (((p.0 - a.0) * ux + (p.1 - a.1) * uy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a.0 + t * ux - p.0).hypot(a.1 + t * uy - p.1)
}

/// Distance from the segment `a`–`b` to the box `w`: zero when they meet,
/// else attained at an end of the segment or at a corner of the box.
fn segment_box(a: (f64, f64), b: (f64, f64), w: &[f64; 4]) -> f64 {
    // Liang–Barsky clipping of the segment against the box.
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    let meets = [
        (-dx, a.0 - w[0]),
        (dx, w[2] - a.0),
        (-dy, a.1 - w[1]),
        (dy, w[3] - a.1),
    ]
    .iter()
    .all(|&(p, q)| {
        if p == 0.0 {
            q >= 0.0
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            t0 <= t1
        }
    });
    if meets {
        return 0.0;
    }
    let corners = [(w[0], w[1]), (w[2], w[1]), (w[0], w[3]), (w[2], w[3])];
    corners
        .iter()
        .map(|&c| point_segment(c, a, b))
        .fold(point_box(a, w).min(point_box(b, w)), f64::min)
}

impl Lockstep for Robots {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn slots(&self) -> usize {
        self.slots.len()
    }

    fn reset(&mut self, k: usize, seed: u64) -> Result<Option<usize>, EnvError> {
        let (b, c) = match self.slots.body[k] {
            Body::Parking(_) | Body::Waiting(_) => return Ok(None),
            Body::Live(_) => {
                // An episode abandoned midway: its body leaves.
                self.park(k);
                self.slots.end(k);
                return Ok(None);
            }
            Body::None => {
                // Released before: a fresh robot comes after the next step.
                let ph = &mut self.physics;
                let p = &self.params.physics;
                let b = ph.bodies.insert(robot_body(p, self.layout.start_pos));
                let c = ph.colliders.insert_with_parent(
                    robot_collider(p).collision_groups(ROBOT),
                    b,
                    &mut ph.bodies,
                );
                self.slots.body[k] = Body::Waiting((b, c));
                self.released[k] = false;
                return Ok(None);
            }
            Body::Ready(h) => h,
        };
        let p = &self.params;
        let (x, y) = self.layout.start(p, seed);
        let body = &mut self.physics.bodies[b];
        body.set_translation(Vector::new(x, y), true);
        self.slots.body[k] = Body::Live((b, c));
        self.episodes[k] = Episode::start(p);
        self.touching[k].clear();
        self.fallen[k] = None;
        self.steps[k] = None;
        self.slots.begin(k, seed);
        let obs = self.episodes[k].observe(p, &self.layout, &self.physics.bodies[b])?;
        p.discretizer.index(&obs).map(Some)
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
        out.iter_mut().for_each(|o| *o = None);
        for k in 0..n {
            if self.slots.mode[k] != Mode::Shared || self.fallen[k].is_some() {
                continue;
            }
            if !self.slots.pending[k] {
                // The world moves the body on without the episode.
                self.fallen[k] = Some(Fallback::Skipped);
                self.park(k);
                continue;
            }
            let a = *self.slots.actions[k].last().expect("an action was set");
            let Body::Live((b, _)) = self.slots.body[k] else {
                unreachable!("a shared slot has a live body")
            };
            let body = &mut self.physics.bodies[b];
            self.steps[k] =
                Some(self.episodes[k].begin(&self.params, DIRECTIONS[a as usize], body));
        }
        let p = self.params.physics;
        let (r, dt) = (
            p.robot_radius,
            self.physics.integration_parameters.dt as f64,
        );
        for sub in 0..p.substeps {
            for k in 0..n {
                if let (Some(cs), None) = (&self.steps[k], self.fallen[k]) {
                    let Body::Live((b, _)) = self.slots.body[k] else {
                        unreachable!("a shared slot has a live body")
                    };
                    cs.before_physics_step(&self.params, sub, &mut self.physics.bodies[b]);
                }
            }
            self.physics.step(&mut self.pipeline);
            self.replace_parked();
            for k in 0..n {
                let (Some(cs), None) = (&mut self.steps[k], self.fallen[k]) else {
                    continue;
                };
                let Body::Live((b, c)) = self.slots.body[k] else {
                    unreachable!("a shared slot has a live body")
                };
                let (new, overflow) =
                    contact_changes(&self.physics, c, &mut self.touching[k], &mut self.scratch);
                let body = &self.physics.bodies[b];
                if new >= self.fallback_new_contacts {
                    self.fallen[k] = Some(Fallback::NewContacts);
                } else if overflow >= 2 {
                    self.fallen[k] = Some(Fallback::OverflowManifolds);
                } else if body.is_ccd_active()
                    && walls_in_reach(&self.walls, r, p.damping, dt, cs.prev(), body) >= 2
                {
                    self.fallen[k] = Some(Fallback::CcdOrder);
                }
                cs.after_physics_step(body.translation());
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
            let cs = self.steps[k].take();
            if let Some(why) = self.fallen[k].take() {
                let make = self.own_world();
                *out = Some(self.slots.fall_back(k, why, make));
                self.park(k);
                continue;
            }
            let cs = cs.expect("a shared slot began a step");
            let Body::Live((b, _)) = self.slots.body[k] else {
                unreachable!("a shared slot has a live body")
            };
            let body = &self.physics.bodies[b];
            match self.episodes[k].end(&self.params, &self.layout, body, cs) {
                Ok(step) => {
                    self.slots.counts.shared_steps += 1;
                    if step.terminated || step.truncated {
                        self.slots.end(k);
                        self.park(k);
                    }
                    *out = Some(self.indexed(step));
                }
                Err(_) => {
                    let make = self.own_world();
                    *out = Some(self.slots.fall_back(k, Fallback::Error, make));
                    self.park(k);
                }
            }
        }
    }

    fn release(&mut self, k: usize) {
        self.released[k] = true;
        self.park(k);
        self.slots.end(k);
        self.fallen[k] = None;
        self.steps[k] = None;
    }

    fn fallbacks(&self) -> FallbackCounts {
        self.slots.counts
    }
}
