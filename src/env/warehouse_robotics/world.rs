//! The rapier2d world of one variant: the robot, the static walls and shelves,
//! and the "primed" template that every episode starts from.
//!
//! Built once per environment ([`Sim::build`]); a reset clones the template
//! (all sets are `Clone`), which is exact and far cheaper than rebuilding
//! (RAPIER-NOTES: the template has had one collision-detection pass, so the
//! first step after a clone is as cheap as any other and bit-identical to the
//! same step in a freshly built world).

use super::config::Physics;
use super::map::Map;
use rapier2d::prelude::*;

/// No gravity: the world is seen from above.
pub const GRAVITY: Vector = Vector::ZERO;

/// Every piece of rapier state of one world (the `PhysicsPipeline` is a
/// workspace and lives beside it, see [`Sim::step`]).
#[derive(Clone)]
pub struct Sim {
    pub params: IntegrationParameters,
    pub islands: IslandManager,
    pub broad_phase: DefaultBroadPhase,
    pub narrow_phase: NarrowPhase,
    pub bodies: RigidBodySet,
    pub colliders: ColliderSet,
    pub impulse_joints: ImpulseJointSet,
    pub multibody_joints: MultibodyJointSet,
    pub soft_bodies: SoftBodySet,
    pub ccd: CCDSolver,
    /// The robot's body.
    pub robot: RigidBodyHandle,
}

impl Sim {
    /// Builds the world of `map` with the robot at rest at the centre of the
    /// start cell, and primes it (one collision-detection pass, no motion).
    pub fn build(map: &Map, cell: f64, p: &Physics) -> Sim {
        let params = IntegrationParameters {
            dt: p.dt as f32,
            num_solver_iterations: p.solver_iterations,
            ..IntegrationParameters::default()
        };
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let start = cell_centre(map.start, cell);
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
        let mut sim = Sim {
            params,
            islands: IslandManager::new(),
            broad_phase: DefaultBroadPhase::default(),
            narrow_phase: NarrowPhase::new(),
            bodies,
            colliders,
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
            robot,
        };
        sim.prime();
        sim
    }

    /// One collision-detection pass without motion, so that broad and narrow
    /// phase already hold the static pairs.
    fn prime(&mut self) {
        CollisionPipeline::new().step(
            self.params.prediction_distance(),
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &(),
            &(),
        );
    }

    /// One bare physics step (what the benches compare the env step against).
    #[inline]
    pub fn step(&mut self, pipeline: &mut PhysicsPipeline) {
        pipeline.step(
            GRAVITY,
            &self.params,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd,
            &(),
            &(),
        );
    }

    /// The robot body.
    #[inline]
    pub fn robot(&self) -> &RigidBody {
        &self.bodies[self.robot]
    }

    /// The robot body, mutably.
    #[inline]
    pub fn robot_mut(&mut self) -> &mut RigidBody {
        &mut self.bodies[self.robot]
    }
}

/// World coordinates of the centre of cell `(i, j)`, m.
pub fn cell_centre((i, j): (usize, usize), cell: f64) -> (f64, f64) {
    ((i as f64 + 0.5) * cell, (j as f64 + 0.5) * cell)
}
