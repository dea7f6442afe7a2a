//! [`WarehouseRobotics`]: the [`Env`] implementation (see the module
//! documentation of [`super`] for the specification).

use super::config::{obs_dims, Params};
use super::episode::{Episode, Layout};
use super::map::Station;
use super::world::World;
use crate::env::context::Ending;
use crate::env::variants::BuildEnv;
use crate::env::{check_continuous, Env, EnvSpec, Obs, Scene, Step};
use crate::error::EnvError;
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
    layout: Layout,
    /// Everything of the episode besides the robot's body.
    episode: Episode,
}

impl WarehouseRobotics {
    /// Builds the world of a validated variant (and its primed template).
    pub fn new(params: Params) -> Self {
        let template = World::build(&params.map, params.cell_size, &params.physics);
        let spec = make_spec(&params);
        WarehouseRobotics {
            world: template.clone(),
            template,
            spec,
            pipeline: PhysicsPipeline::new(),
            layout: Layout::new(&params),
            episode: Episode::before_reset(&params),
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
        self.episode.stage
    }

    /// Battery charge in `[0, 1]`.
    pub fn battery(&self) -> f64 {
        self.episode.battery
    }

    /// Distance the robot travelled during the last control step, m.
    pub fn last_path(&self) -> f64 {
        self.episode.last_path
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
}

impl Env for WarehouseRobotics {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64) -> Obs {
        self.world.clone_from(&self.template);
        let (x, y) = self.layout.start(&self.params, seed);
        self.world
            .robot_mut()
            .set_translation(Vector::new(x, y), true);
        self.episode = Episode::start(&self.params);
        self.episode
            .observe(&self.params, &self.layout, self.world.robot())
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
                let (x, y) = self.layout.station_pos[s as usize];
                (x, y, LABELS[s as usize].to_string())
            })
            .collect();
        let start = self.layout.start_pos;
        markers.push((start.0, start.1, "start".to_string()));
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
        self.episode.check_running()
    }

    /// One control step pushing `(dx, dy) · push_force` during the first
    /// `push_steps` physics steps (no force at all when both are zero).
    fn advance(&mut self, dir: (f32, f32)) -> Result<Step, EnvError> {
        let p = &self.params;
        let mut cs = self.episode.begin(p, dir, self.world.robot_mut());
        for k in 0..p.physics.substeps {
            cs.before_physics_step(p, k, self.world.robot_mut());
            self.world.physics.step(&mut self.pipeline);
            cs.after_physics_step(self.world.robot().translation());
        }
        self.episode.end(p, &self.layout, self.world.robot(), cs)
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
