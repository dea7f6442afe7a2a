//! The rapier2d world of Mountain Car Collection: terrain polyline and rover
//! on a [`PhysicsState`] (the items are discs tested geometrically, not
//! colliders); the environment primes one as the
//! template that resets clone (`docs/PHYSICS.md`).

use super::config::Params;
use crate::env::rapier::PhysicsState;
use rapier2d::prelude::*;

/// Number of items (power cell, sensor array, data crystal, base station).
pub const N_ITEMS: usize = 4;

/// The terrain surface: a polyline sampled from the keypoints.
#[derive(Clone, Debug, PartialEq)]
pub struct Terrain {
    /// Surface vertices, left to right, exactly as given to rapier (f32 values held in f64).
    pub surface: Vec<(f64, f64)>,
    /// Left and right wall positions (first and last keypoint x).
    pub x_min: f64,
    pub x_max: f64,
    /// Lowest and highest surface points.
    pub y_min: f64,
    pub y_max: f64,
    /// Steepest |slope| of the polyline.
    pub max_slope: f64,
}

/// Half-cosine interpolation between two keypoints: zero slope at both ends.
#[inline]
fn cosine_interp(y0: f64, y1: f64, t: f64) -> f64 {
    y0 + (y1 - y0) * 0.5 * (1.0 - (std::f64::consts::PI * t).cos())
}

impl Terrain {
    /// Samples the keypoints with segments no longer than `segment_length`.
    pub fn new(keypoints: &[[f64; 2]], segment_length: f64) -> Terrain {
        let mut surface: Vec<(f64, f64)> = Vec::new();
        let round = |v: f64| v as f32 as f64;
        surface.push((round(keypoints[0][0]), round(keypoints[0][1])));
        for w in keypoints.windows(2) {
            let ([x0, y0], [x1, y1]) = (w[0], w[1]);
            let n = ((x1 - x0) / segment_length).ceil().max(1.0) as usize;
            for k in 1..=n {
                let t = k as f64 / n as f64;
                let x = if k == n { x1 } else { x0 + (x1 - x0) * t };
                surface.push((round(x), round(cosine_interp(y0, y1, t))));
            }
        }
        let y_min = surface.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let y_max = surface
            .iter()
            .map(|p| p.1)
            .fold(f64::NEG_INFINITY, f64::max);
        let max_slope = surface
            .windows(2)
            .map(|w| ((w[1].1 - w[0].1) / (w[1].0 - w[0].0)).abs())
            .fold(0.0, f64::max);
        Terrain {
            x_min: surface[0].0,
            x_max: surface[surface.len() - 1].0,
            surface,
            y_min,
            y_max,
            max_slope,
        }
    }

    /// Index of the segment under `x` (clamped to the terrain).
    fn segment(&self, x: f64) -> usize {
        let i = self.surface.partition_point(|p| p.0 <= x);
        i.clamp(1, self.surface.len() - 1) - 1
    }

    /// Surface height at `x` (piecewise linear, as the collider).
    pub fn height(&self, x: f64) -> f64 {
        let i = self.segment(x);
        let ((x0, y0), (x1, y1)) = (self.surface[i], self.surface[i + 1]);
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    }

    /// Slope dy/dx of the segment under `x`.
    pub fn slope(&self, x: f64) -> f64 {
        let i = self.segment(x);
        let ((x0, y0), (x1, y1)) = (self.surface[i], self.surface[i + 1]);
        (y1 - y0) / (x1 - x0)
    }

    /// Centre height of a disc of radius `r` resting on the surface with its centre above `x`.
    pub fn rest_y(&self, x: f64, r: f64) -> f64 {
        let s = self.slope(x);
        self.height(x) + r * (1.0 + s * s).sqrt()
    }
}

/// A built world: the rapier state of one variant and the handles.
#[derive(Clone)]
pub struct World {
    /// Everything rapier steps (cloned whole by a reset).
    pub physics: PhysicsState,
    pub rover: RigidBodyHandle,
    /// Sensor centres `(x, y)` in collection order (f32 values as f64).
    pub item_centres: [(f64, f64); N_ITEMS],
    /// Squared centre distance at which the rover disc overlaps a sensor disc.
    pub trigger_dist2: f64,
    /// Top of the walls at both ends.
    pub wall_top: f64,
}

/// Highest the rover centre can get: the highest resting centre plus the
/// ballistic height of the speed cap (the engine pushes horizontally), plus
/// one radius of slack for contact softness.
pub fn y_ceiling(p: &Params, t: &Terrain) -> f64 {
    let r = p.physics.rover_radius;
    t.y_max
        + r * (1.0 + t.max_slope * t.max_slope).sqrt()
        + p.physics.max_speed * p.physics.max_speed / (2.0 * p.physics.gravity)
        + r
}

/// The rover's body at rest at `at`: what every episode starts from (the
/// one builder of the single-rover world and of the shared world of
/// [`super::lockstep`]).
pub fn rover_body(p: &Params, at: (f64, f64)) -> RigidBodyBuilder {
    let ph = &p.physics;
    RigidBodyBuilder::dynamic()
        .translation(Vector::new(at.0 as f32, at.1 as f32))
        .linear_damping(ph.linear_damping as f32)
        .angular_damping(ph.angular_damping as f32)
        .can_sleep(false)
}

/// The rover's disc.
pub fn rover_collider(p: &Params) -> ColliderBuilder {
    let ph = &p.physics;
    ColliderBuilder::ball(ph.rover_radius as f32)
        .mass(ph.mass as f32)
        .friction(ph.friction as f32)
        .restitution(ph.restitution as f32)
}

/// `dt`, solver iterations and the speed cap of a variant.
pub fn integration_parameters(p: &Params) -> IntegrationParameters {
    let ph = &p.physics;
    IntegrationParameters {
        dt: ph.dt as f32,
        num_solver_iterations: ph.solver_iterations as usize,
        normalized_max_linear_velocity: ph.max_speed as f32,
        ..IntegrationParameters::default()
    }
}

/// A rover body's `(x, y, vx, vy, angular velocity)` as f64.
#[inline]
pub fn body_state(b: &RigidBody) -> [f64; 5] {
    let t = b.translation();
    let v = b.linvel();
    [
        t.x as f64,
        t.y as f64,
        v.x as f64,
        v.y as f64,
        b.angvel() as f64,
    ]
}

/// Builds the world from scratch with the rover at rest at `rover_at`.
pub fn build_world(p: &Params, t: &Terrain, rover_at: (f64, f64)) -> World {
    let ph = &p.physics;
    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();
    let r = ph.rover_radius;
    let wall_top = y_ceiling(p, t) + r;

    // The ground: one oriented polyline, vertices right to left so that the
    // free side faces up (and inwards on the walls).
    let mut verts: Vec<Vector> = Vec::with_capacity(t.surface.len() + 2);
    verts.push(Vector::new(t.x_max as f32, wall_top as f32));
    for &(x, y) in t.surface.iter().rev() {
        verts.push(Vector::new(x as f32, y as f32));
    }
    verts.push(Vector::new(t.x_min as f32, wall_top as f32));
    let ground = bodies.insert(RigidBodyBuilder::fixed());
    colliders.insert_with_parent(
        ColliderBuilder::oriented_polyline(verts, None)
            .friction(ph.friction as f32)
            .restitution(ph.restitution as f32),
        ground,
        &mut bodies,
    );

    // Items: discs centred where the rover's centre passes. Collection is the
    // exact disc–disc test of `World::overlaps`; the discs are not colliders
    // (rapier sensors would only add broad- and narrow-phase work whose
    // events nothing reads).
    let xs = [
        p.items.power_cell,
        p.items.sensor_array,
        p.items.data_crystal,
        p.items.base_station,
    ];
    let mut item_centres = [(0.0, 0.0); N_ITEMS];
    for (k, &x) in xs.iter().enumerate() {
        let c = Vector::new(x as f32, t.rest_y(x, r) as f32);
        item_centres[k] = (c.x as f64, c.y as f64);
    }

    let rover = bodies.insert(rover_body(p, rover_at));
    colliders.insert_with_parent(rover_collider(p), rover, &mut bodies);

    let params = integration_parameters(p);

    let reach = r as f32 + p.items.radius as f32;
    let gravity = Vector::new(0.0, -(ph.gravity as f32));
    World {
        physics: PhysicsState::new(bodies, colliders, params, gravity),
        rover,
        item_centres,
        trigger_dist2: (reach as f64) * (reach as f64),
        wall_top,
    }
}

impl World {
    /// Rover `(x, y, vx, vy, angular velocity)` as f64.
    #[inline]
    pub fn rover_state(&self) -> [f64; 5] {
        body_state(&self.physics.bodies[self.rover])
    }

    /// Whether the rover disc overlaps item `k`'s sensor disc at the current
    /// poses (the exact disc–disc test the narrow phase would run next step).
    #[inline]
    pub fn overlaps(&self, k: usize, x: f64, y: f64) -> bool {
        let (cx, cy) = self.item_centres[k];
        let (dx, dy) = (x - cx, y - cy);
        dx * dx + dy * dy <= self.trigger_dist2
    }
}
