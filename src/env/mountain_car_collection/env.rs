//! [`MountainCarCollection`]: the [`Env`] implementation (see [`super`] for
//! the specification).

use super::config::{OnEmpty, Params, OBS_NAMES};
use super::world::{self, build_world, Terrain, World, N_ITEMS};
use crate::env::context::Ending;
use crate::env::variants::BuildEnv;
use crate::env::{check_continuous, Env, EnvSpec, Labels, Obs, ObsDim, Scene, Step};
use crate::error::EnvError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier2d::prelude::{PhysicsPipeline, Vector};

/// Labels, in id order.
pub const LABELS: [&str; 5] = [
    "power_cell",
    "sensor_array",
    "data_crystal",
    "base_station",
    "battery_empty",
];
/// Label id of `battery_empty`.
pub const BATTERY_EMPTY: usize = 4;
/// Action names, in action order.
pub const ACTIONS: [&str; 3] = ["push_left", "none", "push_right"];
/// The push (fraction of `engine_force`, the continuous action) each
/// discrete action stands for: `push_left` −1, `none` 0, `push_right` +1.
pub const PUSH: [f32; 3] = [-1.0, 0.0, 1.0];
/// Number of battery levels observed (0 = empty .. 4 = full).
pub const BATTERY_LEVELS: u64 = 5;
/// Relative slack on the declared speed bounds (f32 rounding of rapier's caps).
const CAP_SLACK: f64 = 1.001;
/// Rapier's rotation cap per physics step (rad).
const MAX_ROTATION_PER_STEP: f64 = std::f64::consts::FRAC_PI_4;

/// Observation components of a validated variant (bounds depend on it).
pub fn obs_dims(p: &Params, t: &Terrain) -> Vec<ObsDim> {
    let v = p.physics.max_speed * CAP_SLACK;
    let w = MAX_ROTATION_PER_STEP / (p.physics.dt as f32 as f64) * CAP_SLACK;
    vec![
        ObsDim::new("x", t.x_min, t.x_max, "m"),
        ObsDim::new("y", t.y_min, world::y_ceiling(p, t), "m"),
        ObsDim::new("vx", -v, v, "m/s"),
        ObsDim::new("vy", -v, v, "m/s"),
        ObsDim::new("omega", -w, w, "rad/s"),
        ObsDim::new("battery", 0.0, (BATTERY_LEVELS - 1) as f64, "level"),
        ObsDim::new("has_power_cell", 0.0, 1.0, "flag"),
        ObsDim::new("has_sensor_array", 0.0, 1.0, "flag"),
        ObsDim::new("has_data_crystal", 0.0, 1.0, "flag"),
    ]
}

/// The environment: a primed template world, the live episode world, and the episode state.
pub struct MountainCarCollection {
    spec: EnvSpec,
    params: Params,
    terrain: Terrain,
    /// Built once, rover parked above the walls, one collision pass run.
    template: World,
    /// The episode's world: a clone of the template's physics state.
    world: World,
    /// The pipeline is a workspace (not `Clone`): one per env, reused.
    pipeline: PhysicsPipeline,
    /// Everything of the episode besides the rover's body.
    episode: Episode,
}

/// The state of one episode besides the rover's body (battery, items,
/// step count), and the rules of a control step on it: one piece of code
/// for [`MountainCarCollection`] and the shared world of
/// [`super::lockstep`], so a rover steps the same whether it is alone in
/// its world or not.
#[derive(Clone, Debug)]
pub(crate) struct Episode {
    /// Remaining engine-on control steps.
    battery: u64,
    /// Items collected so far (0..=4); the next one to collect is `collected`.
    collected: usize,
    steps: usize,
    /// `None` before the first reset; `Some(true)` after the episode ended.
    done: Option<bool>,
    /// The rover's last readout `(x, y, vx, vy, ω)`.
    last: [f64; 5],
}

/// One control step in progress: what [`Episode::begin`] decided and what
/// the physics steps added so far.
pub(crate) struct ControlStep {
    had_charge: bool,
    /// The horizontal engine force of the step (N), when the engine pushes.
    pub force: Option<f32>,
    labels: Labels,
    /// Task-blind variant: bit `k` set when the rover touched item `k` at
    /// one of the step's physics steps.
    touched: u8,
    reward: f64,
    /// The episode terminated during the step (its remaining physics steps
    /// are not run).
    pub terminated: bool,
}

impl Episode {
    /// Before the first reset.
    pub(crate) fn before_reset() -> Self {
        Episode {
            battery: 0,
            collected: 0,
            steps: 0,
            done: None,
            last: [0.0; 5],
        }
    }

    /// An episode starting with the rover at rest, read as `start`.
    pub(crate) fn start(p: &Params, start: [f64; 5]) -> Self {
        Episode {
            battery: initial_charge(p),
            collected: 0,
            steps: 0,
            done: Some(false),
            last: start,
        }
    }

    /// The error for a step outside a running episode.
    pub(crate) fn check_running(&self) -> Result<(), EnvError> {
        match self.done {
            None => Err(EnvError::NotReset),
            Some(true) => Err(EnvError::EpisodeOver),
            Some(false) => Ok(()),
        }
    }

    /// Starts a control step with the engine pushing `push · engine_force`
    /// (`push` in `[-1, 1]`; any non-zero push uses one battery unit).
    pub(crate) fn begin(&mut self, p: &Params, push: f32) -> ControlStep {
        let had_charge = self.battery > 0;
        let force = if push != 0.0 && had_charge {
            self.battery -= 1;
            Some(push * p.physics.engine_force as f32)
        } else {
            None
        };
        ControlStep {
            had_charge,
            force,
            labels: Labels::new(),
            touched: 0,
            reward: p.rewards.step,
            terminated: false,
        }
    }

    /// After one physics step that left the rover at `s`: checks it is
    /// finite and collects the items it reached. `Ok(true)` when the
    /// episode terminated (the control step's remaining physics steps are
    /// not run).
    pub(crate) fn physics_step(
        &mut self,
        p: &Params,
        world: &World,
        s: [f64; 5],
        cs: &mut ControlStep,
    ) -> Result<bool, EnvError> {
        if let Some(i) = s.iter().position(|v| !v.is_finite()) {
            self.done = Some(true);
            return Err(EnvError::NonFinite {
                what: format!("rover {}", OBS_NAMES[i]),
                value: s[i],
            });
        }
        self.last = s;
        if p.blind {
            // Task-blind: every item the rover touches is a label; the next
            // item in order is collected once touched during the step.
            for k in 0..N_ITEMS {
                if world.overlaps(k, s[0], s[1]) {
                    cs.touched |= 1 << k;
                }
            }
        }
        while self.collected < N_ITEMS && self.reached(p, world, s, cs) {
            if !p.blind {
                cs.labels.push(self.collected);
            }
            if self.collected == N_ITEMS - 1 {
                cs.reward += p.rewards.completion;
                cs.terminated = true;
            } else {
                cs.reward += p.rewards.subgoal;
                if self.collected == 0 {
                    self.battery = p.battery.capacity;
                }
            }
            self.collected += 1;
        }
        Ok(cs.terminated)
    }

    /// Whether the next item in order is collected at this physics step:
    /// the rover overlaps it now, or (task-blind) touched it earlier in the
    /// control step.
    #[inline(always)]
    fn reached(&self, p: &Params, world: &World, s: [f64; 5], cs: &ControlStep) -> bool {
        if p.blind {
            cs.touched & (1 << self.collected) != 0
        } else {
            world.overlaps(self.collected, s[0], s[1])
        }
    }

    /// Ends the control step: battery labels and failure, the step limit.
    pub(crate) fn end(&mut self, p: &Params, cs: ControlStep) -> Step {
        let ControlStep {
            had_charge,
            mut labels,
            mut reward,
            mut terminated,
            touched,
            ..
        } = cs;
        // Task-blind: the items touched, in item order, whatever the stage
        // (the order the DFA reads them in; see [`super`], "Task-blind variant").
        for k in 0..N_ITEMS {
            if touched & (1 << k) != 0 {
                labels.push(k);
            }
        }
        if had_charge && self.battery == 0 {
            labels.push(BATTERY_EMPTY);
            if p.battery.on_empty == OnEmpty::Fail && !terminated {
                reward += p.rewards.failure;
                terminated = true;
            }
        }
        self.steps += 1;
        let truncated = !terminated && self.steps >= p.max_steps;
        if terminated || truncated {
            self.done = Some(true);
        }
        Step {
            obs: self.obs(p),
            reward,
            terminated,
            truncated,
            labels,
        }
    }

    /// The observation of the episode's state.
    pub(crate) fn obs(&self, p: &Params) -> Obs {
        let s = &self.last;
        // ceil(4 · battery / capacity): 0 only when empty.
        let level = ((4 * self.battery).div_ceil(p.battery.capacity)) as f64;
        Obs::from_slice(&[
            s[0],
            s[1],
            s[2],
            s[3],
            s[4],
            level,
            (self.collected > 0) as u8 as f64,
            (self.collected > 1) as u8 as f64,
            (self.collected > 2) as u8 as f64,
        ])
    }
}

impl MountainCarCollection {
    /// Builds the template world of a validated variant.
    pub fn new(params: Params) -> Self {
        let terrain = Terrain::new(&params.terrain.keypoints, params.terrain.segment_length);
        let park = park_position(&params, &terrain);
        let mut template = build_world(&params, &terrain, park);
        template.physics.prime();
        let world = template.clone();
        let obs = obs_dims(&params, &terrain);
        let max_steps = params.max_steps;
        // Three subgoal items (the fourth is the delivery); completion and
        // failure are counted independently (the bound has always been this
        // loose: a failure never follows a delivery).
        let return_bounds = params.rewards.return_bounds(
            max_steps,
            N_ITEMS - 1,
            Ending::CompletionAndFailure,
            Ending::CompletionAndFailure,
        );
        let size = format!(
            "{:.1} m terrain, {} segments, {} states",
            terrain.x_max - terrain.x_min,
            terrain.surface.len() - 1,
            params.discretizer.n_states()
        );
        let spec = EnvSpec {
            name: params.name.clone(),
            variant: params.variant,
            actions: ACTIONS.iter().map(|s| s.to_string()).collect(),
            labels: LABELS.iter().map(|s| s.to_string()).collect(),
            obs,
            n_states: params.discretizer.n_states(),
            max_steps,
            random_start: params.start_x.1 > params.start_x.0,
            return_bounds,
            size,
        };
        MountainCarCollection {
            spec,
            params,
            terrain,
            template,
            world,
            pipeline: PhysicsPipeline::new(),
            episode: Episode::before_reset(),
        }
    }

    /// The terrain surface.
    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    /// The episode's rapier world (for benches and tests).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The validated parameters of this variant.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Remaining engine-on control steps.
    pub fn battery(&self) -> u64 {
        self.episode.battery
    }

    /// Starts an episode with the rover at rest above `x` (the seeded reset draws `x`).
    pub fn reset_at(&mut self, x: f64) -> Obs {
        let (x, y) = start_position(&self.params, &self.terrain, x);
        self.world.physics.clone_from(&self.template.physics);
        let b = &mut self.world.physics.bodies[self.world.rover];
        b.set_translation(Vector::new(x, y), true);
        self.episode = Episode::start(&self.params, self.world.rover_state());
        self.episode.obs(&self.params)
    }

    /// A world built from scratch with the rover at rest above `x`, as
    /// [`Self::reset_at`] would start it (for exactness tests).
    pub fn fresh_world_at(&self, x: f64) -> World {
        let r = self.params.physics.rover_radius;
        build_world(&self.params, &self.terrain, (x, self.terrain.rest_y(x, r)))
    }
}

/// The rover's start above `x`, in f32 as it is given to rapier.
pub(crate) fn start_position(p: &Params, t: &Terrain, x: f64) -> (f32, f32) {
    (x as f32, t.rest_y(x, p.physics.rover_radius) as f32)
}

/// The episode start `x` that the reset seed draws.
pub(crate) fn start_x(p: &Params, seed: u64) -> f64 {
    let (lo, hi) = p.start_x;
    if hi > lo {
        ChaCha8Rng::seed_from_u64(seed).random_range(lo..hi)
    } else {
        lo
    }
}

/// Where the template's rover waits: above the walls, touching nothing.
pub(crate) fn park_position(p: &Params, t: &Terrain) -> (f64, f64) {
    let r = p.physics.rover_radius;
    (
        0.5 * (t.x_min + t.x_max),
        world::y_ceiling(p, t) + 4.0 * r + p.items.radius + 10.0,
    )
}

fn initial_charge(p: &Params) -> u64 {
    ((p.battery.initial * p.battery.capacity as f64).ceil() as u64).clamp(1, p.battery.capacity)
}

impl Env for MountainCarCollection {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64) -> Obs {
        self.reset_at(start_x(&self.params, seed))
    }

    fn step(&mut self, action: usize) -> Result<Step, EnvError> {
        self.spec.check_action(action)?;
        self.episode.check_running()?;
        self.advance(PUSH[action])
    }

    fn continuous_dim(&self) -> usize {
        1
    }

    fn action_point(&self, action: usize) -> Option<Vec<f64>> {
        PUSH.get(action).map(|&p| vec![p as f64])
    }

    /// `action[0]` is the push as a fraction of `engine_force`, clamped to
    /// `[-1, 1]` (see the Action Space of [`super`]).
    fn step_continuous(&mut self, action: &[f64]) -> Result<Step, EnvError> {
        check_continuous(action, 1)?;
        self.episode.check_running()?;
        // `+ 0.0` turns −0 into +0 (no push, like `none`).
        self.advance(action[0].clamp(-1.0, 1.0) as f32 + 0.0)
    }

    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(self)
    }

    fn state_index(&self, obs: &Obs) -> Result<usize, EnvError> {
        self.params.discretizer.index(obs)
    }

    fn scene(&self) -> Scene {
        let t = &self.terrain;
        let top = self.world.wall_top;
        let mut line = vec![(t.x_min, top)];
        line.extend(t.surface.iter().copied());
        line.push((t.x_max, top));
        let mut markers: Vec<(f64, f64, String)> = self
            .world
            .item_centres
            .iter()
            .zip(LABELS)
            .map(|(&(x, y), n)| (x, y, n.to_string()))
            .collect();
        let r = self.params.physics.rover_radius;
        let (lo, hi) = self.params.start_x;
        let sx = 0.5 * (lo + hi);
        markers.push((sx, t.rest_y(sx, r), "start".to_string()));
        Scene {
            bounds: (t.x_min, t.y_min - r, t.x_max, top),
            boxes: Vec::new(),
            polylines: vec![line],
            markers,
            position_dims: (0, 1),
        }
    }
}

impl MountainCarCollection {
    /// One control step with the engine pushing `push · engine_force`
    /// (`push` in `[-1, 1]`; any non-zero push uses one battery unit).
    fn advance(&mut self, push: f32) -> Result<Step, EnvError> {
        let p = &self.params;
        let mut cs = self.episode.begin(p, push);
        {
            let b = &mut self.world.physics.bodies[self.world.rover];
            b.reset_forces(false);
            if let Some(f) = cs.force {
                b.add_force(Vector::new(f, 0.0), true);
            }
        }
        for _ in 0..p.physics.substeps {
            self.world.physics.step(&mut self.pipeline);
            let s = self.world.rover_state();
            if self.episode.physics_step(p, &self.world, s, &mut cs)? {
                break;
            }
        }
        Ok(self.episode.end(p, cs))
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
        Box::new(MountainCarCollection::new(self.clone()))
    }
}
