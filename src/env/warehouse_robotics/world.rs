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
        let params = IntegrationParameters {
            dt: p.dt as f32,
            num_solver_iterations: p.solver_iterations,
            ..IntegrationParameters::default()
        };
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let robot = bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(start.0 as f32, start.1 as f32))
                .linear_damping(p.damping as f32)
                .lock_rotations()
                .can_sleep(false)
                .ccd_enabled(true)
                .build(),
        );
        colliders.insert_with_parent(
            ColliderBuilder::ball(p.robot_radius as f32)
                .mass(p.mass as f32)
                .friction(p.friction as f32)
                .restitution(p.restitution as f32),
            robot,
            &mut bodies,
        );
        // Walls and shelves share the robot's material, so rapier's default
        // (average) combine rule yields exactly `friction` and `restitution`.
        for b in map.blocks() {
            let hx = 0.5 * (b.i1 - b.i0) as f64 * cell;
            let hy = 0.5 * (b.j1 - b.j0) as f64 * cell;
            let cx = b.i0 as f64 * cell + hx;
            let cy = b.j0 as f64 * cell + hy;
            colliders.insert(
                ColliderBuilder::cuboid(hx as f32, hy as f32)
                    .translation(Vector::new(cx as f32, cy as f32))
                    .friction(p.friction as f32)
                    .restitution(p.restitution as f32),
            );
        }
        World {
            physics: PhysicsState::new(bodies, colliders, params, GRAVITY),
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

/// World coordinates of the centre of cell `(i, j)`, m.
pub fn cell_centre((i, j): (usize, usize), cell: f64) -> (f64, f64) {
    ((i as f64 + 0.5) * cell, (j as f64 + 0.5) * cell)
}
