//! [`WarehouseRobotics`]: the [`Env`] implementation (see the module
//! documentation of [`super`] for the specification).

use super::config::{obs_dims, Params, N_OBS};
use super::map::Station;
use super::world::{cell_centre, World};
use crate::env::context::Ending;
use crate::env::variants::BuildEnv;
use crate::env::{check_continuous, Env, EnvSpec, Labels, Obs, Scene, Step};
use crate::error::EnvError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier2d::prelude::{PhysicsPipeline, Vector};

/// Action names, in action-id order.
pub const ACTIONS: [&str; 5] = ["north", "east", "south", "west", "noop"];
/// Label names, in label-id order (= workflow order, = [`Station`] order).
pub const LABELS: [&str; 5] = ["scanner", "scan", "charging_station", "item", "deliver"];

/// Workflow stage: how many stations of `R → S → I → C → P → D` are done.
/// Mirrors the default DFA (`start`, `has_scanner`, `scanned`, `returned`,
/// `has_item`, `done`).
pub const STAGE_DONE: u8 = 5;

/// The push `(east, north)` (fraction of `push_force`, the continuous
/// action) each discrete action stands for: the unit directions of `north`,
/// `east`, `south`, `west`, and zero for `noop`.
pub const DIRECTIONS: [(f32, f32); 5] =
    [(0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0), (0.0, 0.0)];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Status {
    NotReset,
    Running,
    Over,
}

/// The warehouse robot environment of one variant.
pub struct WarehouseRobotics {
    params: Params,
    spec: EnvSpec,
    /// The primed world every episode starts from.
    template: World,
    /// The world of the current episode.
    world: World,
    /// rapier's workspace, reused across steps and episodes.
    pipeline: PhysicsPipeline,
    /// Station centres, m, by `Station as usize`.
    station_pos: [(f64, f64); 5],
    /// Centre of the start cell, m.
    start_pos: (f64, f64),
    status: Status,
    steps: usize,
    battery: f64,
    stage: u8,
    /// Distance travelled in the last control step, m.
    last_path: f64,
}

impl WarehouseRobotics {
    /// Builds the world of a validated variant (and its primed template).
    pub fn new(params: Params) -> Self {
        let template = World::build(&params.map, params.cell_size, &params.physics);
        let spec = make_spec(&params);
        let cell = params.cell_size;
        let station_pos = Station::ALL.map(|s| cell_centre(params.map.station(s), cell));
        let start_pos = cell_centre(params.map.start, cell);
        WarehouseRobotics {
            world: template.clone(),
            template,
            spec,
            pipeline: PhysicsPipeline::new(),
            station_pos,
            start_pos,
            status: Status::NotReset,
            steps: 0,
            battery: params.battery.initial,
            stage: 0,
            last_path: 0.0,
            params,
        }
    }

    /// The validated parameters of this variant.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The primed template world (benches step a clone of it with a bare
    /// `PhysicsPipeline` to measure the environment's overhead).
    pub fn template(&self) -> &World {
        &self.template
    }

    /// The current world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Workflow stage `0..=5` (see [`STAGE_DONE`]).
    pub fn stage(&self) -> u8 {
        self.stage
    }

    /// Battery charge in `[0, 1]`.
    pub fn battery(&self) -> f64 {
        self.battery
    }

    /// Distance the robot travelled during the last control step, m.
    pub fn last_path(&self) -> f64 {
        self.last_path
    }

    /// Rebuilds the template (and the pipeline) from the parameters, then
    /// resets from it: the cost a template clone saves (benches), and the
    /// same episode (tests). Slower than [`Env::reset`].
    #[doc(hidden)]
    pub fn reset_rebuilt(&mut self, seed: u64) -> Obs {
        self.template = World::build(
            &self.params.map,
            self.params.cell_size,
            &self.params.physics,
        );
        self.pipeline = PhysicsPipeline::new();
        self.reset(seed)
    }

    /// A world built from scratch (no template, not primed) with the robot at
    /// rest at `(x, y)`, as a reset that starts there would place it (for
    /// exactness tests: step it beside the environment).
    pub fn fresh_world_at(&self, x: f64, y: f64) -> World {
        let p = &self.params;
        World::build_at(&p.map, p.cell_size, &p.physics, (x, y))
    }

    /// The map cell containing `(x, y)`, clamped to the map.
    fn cell_of(&self, x: f64, y: f64) -> (usize, usize) {
        let m = &self.params.map;
        let c = self.params.cell_size;
        let i = ((x / c).floor().max(0.0) as usize).min(m.width - 1);
        let j = ((y / c).floor().max(0.0) as usize).min(m.height - 1);
        (i, j)
    }

    /// Clearance between the robot's rim and the nearest wall or shelf, m,
    /// clamped to `[0, cell_size − radius]`. Exact: obstacles are whole cells,
    /// and any cell outside the 3×3 neighbourhood is at least one cell away.
    fn clearance(&self, x: f64, y: f64) -> f64 {
        let m = &self.params.map;
        let c = self.params.cell_size;
        let r = self.params.physics.robot_radius;
        let (i, j) = self.cell_of(x, y);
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

    /// The observation of the current state (see the table in [`super`]).
    fn observe(&self) -> Result<Obs, EnvError> {
        let body = self.world.robot();
        if !body.is_enabled() {
            return Err(EnvError::NonFinite {
                what: "robot state (rapier quarantined the body)".into(),
                value: f64::NAN,
            });
        }
        let p = body.translation();
        let v = body.linvel();
        let (x, y, vx, vy) = (p.x as f64, p.y as f64, v.x as f64, v.y as f64);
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
            dist(self.station_pos[next as usize]),
            dist(self.station_pos[Station::Charger as usize]),
            self.clearance(x, y),
        ];
        Ok(Obs::from_slice(&values))
    }
}

impl Env for WarehouseRobotics {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64) -> Obs {
        self.world.clone_from(&self.template);
        let j = self.params.start_jitter;
        let (mut x, mut y) = self.start_pos;
        if j > 0.0 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            x += j * (2.0 * rng.random::<f64>() - 1.0);
            y += j * (2.0 * rng.random::<f64>() - 1.0);
        }
        self.world
            .robot_mut()
            .set_translation(Vector::new(x as f32, y as f32), true);
        self.status = Status::Running;
        self.steps = 0;
        self.battery = self.params.battery.initial;
        self.stage = 0;
        self.last_path = 0.0;
        self.observe()
            .expect("a freshly reset world is finite (validated configuration)")
    }

    fn step(&mut self, action: usize) -> Result<Step, EnvError> {
        self.spec.check_action(action)?;
        self.check_running()?;
        self.advance(DIRECTIONS[action])
    }

    fn continuous_dim(&self) -> usize {
        2
    }

    fn action_point(&self, action: usize) -> Option<Vec<f64>> {
        DIRECTIONS
            .get(action)
            .map(|&(dx, dy)| vec![dx as f64, dy as f64])
    }

    /// `action` is the push `(east, north)` as a fraction of `push_force`,
    /// scaled onto the unit circle when longer than 1 (see the Action Space
    /// of [`super`]).
    fn step_continuous(&mut self, action: &[f64]) -> Result<Step, EnvError> {
        check_continuous(action, 2)?;
        self.check_running()?;
        let (mut ux, mut uy) = (action[0], action[1]);
        let n2 = ux * ux + uy * uy;
        if n2 > 1.0 {
            let n = n2.sqrt();
            (ux, uy) = (ux / n, uy / n);
        }
        // `+ 0.0` turns −0 into +0 (no push along that axis).
        self.advance((ux as f32 + 0.0, uy as f32 + 0.0))
    }

    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(self)
    }

    fn state_index(&self, obs: &Obs) -> Result<usize, EnvError> {
        self.params.discretizer.index(obs)
    }

    fn scene(&self) -> Scene {
        let m = &self.params.map;
        let c = self.params.cell_size;
        let mut boxes = Vec::new();
        for j in 0..m.height {
            for i in 0..m.width {
                let kind = match m.cell(i, j) {
                    super::map::Cell::Wall => "wall",
                    super::map::Cell::Shelf => "shelf",
                    _ => continue,
                };
                let (x0, y0) = (i as f64 * c, j as f64 * c);
                boxes.push((x0, y0, x0 + c, y0 + c, kind.to_string()));
            }
        }
        let mut markers: Vec<(f64, f64, String)> = Station::ALL
            .iter()
            .map(|&s| {
                let (x, y) = self.station_pos[s as usize];
                (x, y, LABELS[s as usize].to_string())
            })
            .collect();
        markers.push((self.start_pos.0, self.start_pos.1, "start".to_string()));
        Scene {
            bounds: (0.0, 0.0, m.width as f64 * c, m.height as f64 * c),
            boxes,
            polylines: Vec::new(),
            markers,
            position_dims: (0, 1),
        }
    }
}

impl WarehouseRobotics {
    /// The error for a step outside a running episode.
    fn check_running(&self) -> Result<(), EnvError> {
        match self.status {
            Status::NotReset => Err(EnvError::NotReset),
            Status::Over => Err(EnvError::EpisodeOver),
            Status::Running => Ok(()),
        }
    }

    /// One control step pushing `(dx, dy) · push_force` during the first
    /// `push_steps` physics steps (no force at all when both are zero).
    fn advance(&mut self, (dx, dy): (f32, f32)) -> Result<Step, EnvError> {
        let p = &self.params.physics;
        let force = {
            let f = p.push_force as f32;
            Vector::new(dx * f, dy * f)
        };
        let push = dx != 0.0 || dy != 0.0;
        {
            let body = self.world.robot_mut();
            body.reset_forces(false);
            if push {
                body.add_force(force, true);
            }
        }
        let mut prev = self.world.robot().translation();
        let mut path = 0.0f64;
        for k in 0..p.substeps {
            if push && k == p.push_steps {
                self.world.robot_mut().reset_forces(false);
            }
            self.world.physics.step(&mut self.pipeline);
            let now = self.world.robot().translation();
            path += ((now.x - prev.x) as f64).hypot((now.y - prev.y) as f64);
            prev = now;
        }
        if !path.is_finite() {
            self.status = Status::Over;
            return Err(EnvError::NonFinite {
                what: "distance travelled".into(),
                value: path,
            });
        }
        self.last_path = path;
        self.steps += 1;

        let rw = self.params.rewards;
        let bat = self.params.battery;
        let mut reward = rw.step;
        let mut labels = Labels::new();
        self.battery = (self.battery - bat.drain_per_step - bat.drain_per_metre * path).max(0.0);

        let pos = self.world.robot().translation();
        let (i, j) = self.cell_of(pos.x as f64, pos.y as f64);
        if let Some(st) = self.params.map.station_at(i, j) {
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
        let truncated = !terminated && self.steps >= self.params.max_steps;
        let obs = match self.observe() {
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
}

/// The static description of a variant.
fn make_spec(params: &Params) -> EnvSpec {
    // Four subgoal stages (the fifth is the delivery). Delivery and battery
    // failure exclude each other; the lower bound has always counted them
    // independently (looser), the upper one as one outcome.
    let return_bounds = params.rewards.return_bounds(
        params.max_steps,
        Station::ALL.len() - 1,
        Ending::CompletionAndFailure,
        Ending::CompletionOrFailure,
    );
    let m = &params.map;
    EnvSpec {
        name: params.name.clone(),
        variant: params.variant,
        actions: ACTIONS.iter().map(|s| s.to_string()).collect(),
        labels: LABELS.iter().map(|s| s.to_string()).collect(),
        obs: obs_dims(m, params.cell_size, &params.physics),
        n_states: params.discretizer.n_states(),
        max_steps: params.max_steps,
        random_start: params.start_jitter > 0.0,
        return_bounds,
        size: format!(
            "{}x{} floor ({}x{} cells of {} m), rapier2d",
            m.height - 2,
            m.width - 2,
            m.height,
            m.width,
            params.cell_size
        ),
    }
}

impl BuildEnv for Params {
    fn labels(&self) -> Vec<String> {
        LABELS.iter().map(|s| s.to_string()).collect()
    }

    fn state_space(&self) -> Option<Box<dyn crate::spaces::StateSpace>> {
        Some(Box::new(self.discretizer.clone()))
    }

    fn build(&self) -> Box<dyn Env> {
        Box::new(WarehouseRobotics::new(self.clone()))
    }
}
