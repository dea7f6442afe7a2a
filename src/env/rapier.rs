//! The rapier2d state of one physics world, shared by the rapier
//! environments ([`crate::env::mountain_car_collection`],
//! [`crate::env::warehouse_robotics`]); the counterpart of the `PhysicsState`
//! of rapier's testbed.
//!
//! A [`PhysicsState`] holds everything rapier steps (the sets, the
//! integration parameters and gravity) and is `Clone`: an environment builds
//! one template world per variant, [`PhysicsState::prime`]s it, and resets an
//! episode by cloning it. The [`PhysicsPipeline`] is a workspace, not state:
//! it lives beside the world and is passed to [`PhysicsState::step`].
//! `docs/PHYSICS.md` has the facts this relies on (why a primed clone is
//! bit-identical to a fresh world, what changes a trajectory).

use rapier2d::prelude::*;

/// Every piece of rapier state of one world.
#[derive(Clone)]
pub struct PhysicsState {
    /// Gravity of every physics step.
    pub gravity: Vector,
    /// `dt`, solver iterations and the other per-step constants.
    pub integration_parameters: IntegrationParameters,
    pub islands: IslandManager,
    pub broad_phase: DefaultBroadPhase,
    pub narrow_phase: NarrowPhase,
    pub bodies: RigidBodySet,
    pub colliders: ColliderSet,
    pub impulse_joints: ImpulseJointSet,
    pub multibody_joints: MultibodyJointSet,
    pub soft_bodies: SoftBodySet,
    pub ccd_solver: CCDSolver,
}

impl PhysicsState {
    /// A world of these bodies and colliders, with empty joints, soft bodies
    /// and collision-detection state (not primed).
    pub fn new(
        bodies: RigidBodySet,
        colliders: ColliderSet,
        integration_parameters: IntegrationParameters,
        gravity: Vector,
    ) -> Self {
        PhysicsState {
            gravity,
            integration_parameters,
            islands: IslandManager::new(),
            // No incremental BVH optimization: these worlds hold a handful
            // of colliders, where rapier re-optimized the tree at every step
            // (7.6% of the rover's physics step, 8% of the warehouse
            // source's) for no faster query. It changes no trajectory (the
            // pairs are the same; the golden runs and the exactness tests
            // are bit-identical).
            broad_phase: DefaultBroadPhase::with_optimization_strategy(
                BvhOptimizationStrategy::None,
            ),
            narrow_phase: NarrowPhase::new(),
            bodies,
            colliders,
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd_solver: CCDSolver::new(),
        }
    }

    /// One collision-detection pass without motion: the broad and narrow
    /// phases then hold the world's pairs, so the first [`step`](Self::step)
    /// of a clone does what the first step of a freshly built world does
    /// (bit for bit) and costs what any other step costs.
    pub fn prime(&mut self) {
        CollisionPipeline::new().step(
            self.integration_parameters.prediction_distance(),
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &(),
            &(),
        );
    }

    /// One physics step (no hooks, no events).
    #[inline]
    pub fn step(&mut self, pipeline: &mut PhysicsPipeline) {
        pipeline.step(
            self.gravity,
            &self.integration_parameters,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd_solver,
            &(),
            &(),
        );
    }
}
