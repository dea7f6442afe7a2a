//! The state of one warehouse episode besides the robot's body (status,
//! step count, battery, workflow stage) and the rules of a control step on
//! it: one piece of code for [`super::WarehouseRobotics`] and the shared
//! world of [`super::lockstep`], so a robot steps the same whether it is
//! alone in its world or not.

use super::config::{Params, N_OBS};
use super::env::STAGE_DONE;
use super::map::Station;
use super::world::cell_centre;
use crate::env::{Labels, Obs, Step};
use crate::error::EnvError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier2d::prelude::{RigidBody, Vector};

/// Where things are in a variant's map, m.
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    /// Station centres, by `Station as usize`.
    pub station_pos: [(f64, f64); 5],
    /// Centre of the start cell.
    pub start_pos: (f64, f64),
}

impl Layout {
    pub(crate) fn new(p: &Params) -> Self {
        let cell = p.cell_size;
        Layout {
            station_pos: Station::ALL.map(|s| cell_centre(p.map.station(s), cell)),
            start_pos: cell_centre(p.map.start, cell),
        }
    }

    /// The robot's start (m) for the reset seed `seed`: the start cell's
    /// centre offset by the seeded jitter.
    pub(crate) fn start(&self, p: &Params, seed: u64) -> (f32, f32) {
        let j = p.start_jitter;
        let (mut x, mut y) = self.start_pos;
        if j > 0.0 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            x += j * (2.0 * rng.random::<f64>() - 1.0);
            y += j * (2.0 * rng.random::<f64>() - 1.0);
        }
        (x as f32, y as f32)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Status {
    NotReset,
    Running,
    Over,
}

/// One episode's state besides the robot's body.
#[derive(Clone, Debug)]
pub(crate) struct Episode {
    status: Status,
    steps: usize,
    pub battery: f64,
    pub stage: u8,
    /// Distance travelled in the last control step, m.
    pub last_path: f64,
}

/// One control step in progress: the push [`Episode::begin`] decided and
/// the path the physics steps added so far.
pub(crate) struct ControlStep {
    push: bool,
    path: f64,
    prev: Vector,
}

impl Episode {
    /// Before the first reset.
    pub(crate) fn before_reset(p: &Params) -> Self {
        Episode {
            status: Status::NotReset,
            steps: 0,
            battery: p.battery.initial,
            stage: 0,
            last_path: 0.0,
        }
    }

    /// A fresh episode.
    pub(crate) fn start(p: &Params) -> Self {
        Episode {
            status: Status::Running,
            ..Episode::before_reset(p)
        }
    }

    /// The error for a step outside a running episode.
    pub(crate) fn check_running(&self) -> Result<(), EnvError> {
        match self.status {
            Status::NotReset => Err(EnvError::NotReset),
            Status::Over => Err(EnvError::EpisodeOver),
            Status::Running => Ok(()),
        }
    }

    /// Starts a control step pushing `(dx, dy) · push_force` during the
    /// first `push_steps` physics steps (no force at all when both are
    /// zero): sets the robot's force.
    pub(crate) fn begin(
        &self,
        p: &Params,
        (dx, dy): (f32, f32),
        body: &mut RigidBody,
    ) -> ControlStep {
        let force = {
            let f = p.physics.push_force as f32;
            Vector::new(dx * f, dy * f)
        };
        let push = dx != 0.0 || dy != 0.0;
        body.reset_forces(false);
        if push {
            body.add_force(force, true);
        }
        ControlStep {
            push,
            path: 0.0,
            prev: body.translation(),
        }
    }
}

impl ControlStep {
    /// Before physics step `k` of the control step: the push ends after
    /// `push_steps` of them.
    #[inline]
    pub(crate) fn before_physics_step(&self, p: &Params, k: usize, body: &mut RigidBody) {
        if self.push && k == p.physics.push_steps {
            body.reset_forces(false);
        }
    }

    /// After a physics step that left the robot at `now`: adds the distance.
    #[inline]
    pub(crate) fn after_physics_step(&mut self, now: Vector) {
        let prev = self.prev;
        self.path += ((now.x - prev.x) as f64).hypot((now.y - prev.y) as f64);
        self.prev = now;
    }

    /// Where the robot was before the physics step to come.
    #[inline]
    pub(crate) fn prev(&self) -> Vector {
        self.prev
    }
}

impl Episode {
    /// Ends the control step with the robot `body`: battery, stations,
    /// rewards, the step limit and the observation.
    pub(crate) fn end(
        &mut self,
        p: &Params,
        layout: &Layout,
        body: &RigidBody,
        cs: ControlStep,
    ) -> Result<Step, EnvError> {
        let path = cs.path;
        if !path.is_finite() {
            self.status = Status::Over;
            return Err(EnvError::NonFinite {
                what: "distance travelled".into(),
                value: path,
            });
        }
        self.last_path = path;
        self.steps += 1;

        let rw = p.rewards;
        let bat = p.battery;
        let mut reward = rw.step;
        let mut labels = Labels::new();
        self.battery = (self.battery - bat.drain_per_step - bat.drain_per_metre * path).max(0.0);

        let pos = body.translation();
        let (i, j) = cell_of(p, pos.x as f64, pos.y as f64);
        if let Some(st) = p.map.station_at(i, j) {
            labels.push(st as usize);
            if st as u8 == self.stage {
                self.stage += 1;
                reward += if self.stage == STAGE_DONE {
                    rw.completion
                } else {
                    rw.subgoal
                };
            }
            if st == Station::Charger {
                self.battery = (self.battery + bat.charge_per_step).min(1.0);
            }
        }
        let mut terminated = self.stage == STAGE_DONE;
        if !terminated && self.battery <= 0.0 {
            terminated = true;
            reward += rw.failure;
        }
        let truncated = !terminated && self.steps >= p.max_steps;
        let obs = match self.observe(p, layout, body) {
            Ok(o) => o,
            Err(e) => {
                self.status = Status::Over;
                return Err(e);
            }
        };
        if terminated || truncated {
            self.status = Status::Over;
        }
        Ok(Step {
            obs,
            reward,
            terminated,
            truncated,
            labels,
        })
    }

    /// The observation of the episode with the robot `body` (see the table
    /// in [`super`]).
    pub(crate) fn observe(
        &self,
        p: &Params,
        layout: &Layout,
        body: &RigidBody,
    ) -> Result<Obs, EnvError> {
        if !body.is_enabled() {
            return Err(EnvError::NonFinite {
                what: "robot state (rapier quarantined the body)".into(),
                value: f64::NAN,
            });
        }
        let t = body.translation();
        let v = body.linvel();
        let (x, y, vx, vy) = (t.x as f64, t.y as f64, v.x as f64, v.y as f64);
        for (what, value) in [
            ("robot x", x),
            ("robot y", y),
            ("robot vx", vx),
            ("robot vy", vy),
        ] {
            if !value.is_finite() {
                return Err(EnvError::NonFinite {
                    what: what.into(),
                    value,
                });
            }
        }
        let s = self.stage;
        let next = Station::ALL[(s as usize).min(4)];
        let dist = |t: (f64, f64)| (t.0 - x).hypot(t.1 - y);
        let values: [f64; N_OBS] = [
            x,
            y,
            vx,
            vy,
            self.battery,
            f64::from(u8::from(s == 1 || s == 2)),
            f64::from(u8::from(s >= 2)),
            f64::from(u8::from(s >= 3)),
            f64::from(u8::from(s == 4)),
            dist(layout.station_pos[next as usize]),
            dist(layout.station_pos[Station::Charger as usize]),
            clearance(p, x, y),
        ];
        Ok(Obs::from_slice(&values))
    }
}

/// The map cell containing `(x, y)`, clamped to the map.
pub(crate) fn cell_of(p: &Params, x: f64, y: f64) -> (usize, usize) {
    let m = &p.map;
    let c = p.cell_size;
    let i = ((x / c).floor().max(0.0) as usize).min(m.width - 1);
    let j = ((y / c).floor().max(0.0) as usize).min(m.height - 1);
    (i, j)
}

/// Clearance between the robot's rim and the nearest wall or shelf, m,
/// clamped to `[0, cell_size − radius]`. Exact: obstacles are whole cells,
/// and any cell outside the 3×3 neighbourhood is at least one cell away.
fn clearance(p: &Params, x: f64, y: f64) -> f64 {
    let m = &p.map;
    let c = p.cell_size;
    let r = p.physics.robot_radius;
    let (i, j) = cell_of(p, x, y);
    let mut best = c;
    for b in j.saturating_sub(1)..=(j + 1).min(m.height - 1) {
        for a in i.saturating_sub(1)..=(i + 1).min(m.width - 1) {
            if m.is_blocked(a, b) {
                let x0 = a as f64 * c;
                let y0 = b as f64 * c;
                let dx = (x0 - x).max(x - (x0 + c)).max(0.0);
                let dy = (y0 - y).max(y - (y0 + c)).max(0.0);
                best = best.min(dx.hypot(dy));
            }
        }
    }
    (best - r).clamp(0.0, c - r)
}
