//! The rapier2d world of one variant: the robot and the static walls and
//! shelves on a [`PhysicsState`], built once per environment
//! ([`World::build`]) and primed; a reset clones it, which is exact and far
//! cheaper than rebuilding (`docs/PHYSICS.md`: a primed clone steps
//! bit-identically to a freshly built world).

use super::config::Physics;
use super::map::Map;
use crate::env::rapier::PhysicsState;
use rapier2d::prelude::*;

/// No gravity: the world is seen from above.
pub const GRAVITY: Vector = Vector::ZERO;

/// One world: the rapier state (the `PhysicsPipeline` is a workspace and
/// lives beside it, see [`PhysicsState::step`]) and the robot's handle.
#[derive(Clone)]
pub struct World {
    /// Everything rapier steps (cloned whole by a reset).
    pub physics: PhysicsState,
    /// The robot's body.
    pub robot: RigidBodyHandle,
}

impl World {
    /// Builds the world of `map` with the robot at rest at the centre of the
    /// start cell, and primes it (one collision-detection pass, no motion):
    /// the template of every episode.
    pub fn build(map: &Map, cell: f64, p: &Physics) -> World {
        let mut world = World::build_at(map, cell, p, cell_centre(map.start, cell));
        world.physics.prime();
        world
    }

    /// Builds the world of `map` from scratch with the robot at rest at
    /// `start` (m), not primed: what a reset's template clone must equal.
    pub fn build_at(map: &Map, cell: f64, p: &Physics, start: (f64, f64)) -> World {
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let robot = bodies.insert(robot_body(p, start));
        colliders.insert_with_parent(robot_collider(p), robot, &mut bodies);
        for wall in walls(map, cell, p) {
            colliders.insert(wall);
        }
        World {
            physics: PhysicsState::new(bodies, colliders, integration_parameters(p), GRAVITY),
            robot,
        }
    }

    /// The robot body.
    #[inline]
    pub fn robot(&self) -> &RigidBody {
        &self.physics.bodies[self.robot]
    }

    /// The robot body, mutably.
    #[inline]
    pub fn robot_mut(&mut self) -> &mut RigidBody {
        &mut self.physics.bodies[self.robot]
    }
}

/// `dt` and solver iterations of a variant.
pub fn integration_parameters(p: &Physics) -> IntegrationParameters {
    IntegrationParameters {
        dt: p.dt as f32,
        num_solver_iterations: p.solver_iterations,
        ..IntegrationParameters::default()
    }
}

/// The robot's body at rest at `at` (m): what every episode starts from
/// (the one builder of the single-robot world and of the shared world of
/// [`super::lockstep`]).
pub fn robot_body(p: &Physics, at: (f64, f64)) -> RigidBody {
    RigidBodyBuilder::dynamic()
        .translation(Vector::new(at.0 as f32, at.1 as f32))
        .linear_damping(p.damping as f32)
        .lock_rotations()
        .can_sleep(false)
        .ccd_enabled(true)
        .build()
}

/// The robot's disc.
pub fn robot_collider(p: &Physics) -> ColliderBuilder {
    ColliderBuilder::ball(p.robot_radius as f32)
        .mass(p.mass as f32)
        .friction(p.friction as f32)
        .restitution(p.restitution as f32)
}

/// The walls and shelves of `map`, one fixed (parentless) cuboid per block
/// of [`Map::blocks`], in that order.
pub fn walls(map: &Map, cell: f64, p: &Physics) -> Vec<ColliderBuilder> {
    // Walls and shelves share the robot's material, so rapier's default
    // (average) combine rule yields exactly `friction` and `restitution`.
    map.blocks()
        .iter()
        .map(|b| {
            let hx = 0.5 * (b.i1 - b.i0) as f64 * cell;
            let hy = 0.5 * (b.j1 - b.j0) as f64 * cell;
            let cx = b.i0 as f64 * cell + hx;
            let cy = b.j0 as f64 * cell + hy;
            ColliderBuilder::cuboid(hx as f32, hy as f32)
                .translation(Vector::new(cx as f32, cy as f32))
                .friction(p.friction as f32)
                .restitution(p.restitution as f32)
        })
        .collect()
}

/// World coordinates of the centre of cell `(i, j)`, m.
pub fn cell_centre((i, j): (usize, usize), cell: f64) -> (f64, f64) {
    ((i as f64 + 0.5) * cell, (j as f64 + 0.5) * cell)
}
