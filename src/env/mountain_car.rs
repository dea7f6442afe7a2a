//! # Mountain Car (classic): Gymnasium `MountainCar-v0`, exactly
//!
//! ## Description
//! A car is placed at the bottom of a sinusoidal valley; its engine is too weak
//! to drive straight up the right hill, so it must rock back and forth to build
//! momentum and reach the flag at `position >= 0.5`. This is Gymnasium's
//! `MountainCar-v0` (Moore, 1990) with the same float64 arithmetic, constants,
//! clipping and left-wall rule, so a trajectory from the same start and actions
//! is bit-identical to Gymnasium's internal state (`env.unwrapped.state`;
//! checked against `assets/reference/mountain_car_v0.csv`, produced by
//! Gymnasium itself). It anchors the discretizer and tabular Q-learning on a
//! problem everyone knows, and gives a like-for-like speed comparison.
//!
//! ## Observation
//! | index | name | meaning | min | max | unit |
//! |---|---|---|---|---|---|
//! | 0 | `position` | car position along the x-axis | -1.2 | 0.6 | position units |
//! | 1 | `velocity` | car velocity | -0.07 | 0.07 | position units / step |
//!
//! Gymnasium casts the observation it returns to float32 while keeping its
//! state in float64; cadent returns the float64 state itself.
//!
//! ## Actions
//! | action | name | effect |
//! |---|---|---|
//! | 0 | `push_left` | accelerate left by `force` |
//! | 1 | `none` | no acceleration |
//! | 2 | `push_right` | accelerate right by `force` |
//!
//! ## Transition dynamics
//! ```text
//! velocity += (action - 1) * force + cos(3 * position) * (-gravity)
//! velocity  = clip(velocity, -max_speed, max_speed)
//! position += velocity
//! position  = clip(position, min_position, max_position)
//! if position == min_position and velocity < 0: velocity = 0
//! ```
//! with `force = 0.001`, `gravity = 0.0025`, `max_speed = 0.07`,
//! `min_position = -1.2`, `max_position = 0.6` (the file may change `force`
//! and `gravity` for domain-shift studies; the defaults are Gymnasium's).
//!
//! ## Reward
//! `rewards.step` (Gymnasium: −1) on every step, plus `rewards.completion`
//! (default 0, as Gymnasium) on the step that reaches the goal. With the
//! built-in file the rewards are exactly Gymnasium's.
//!
//! ## Labels and DFA
//! One label, `goal`, emitted on the step that reaches the goal. The built-in
//! DFA is `start -goal-> done` (`done` accepting): the classic task has no
//! subgoals, but a DFA needs a reachable accepting state for the product MDP
//! and for the teacher's automaton transitions.
//!
//! ## Starting state
//! `position` uniform in `[-0.6, -0.4)` (drawn from the reset seed with
//! ChaCha8, so starts are not Gymnasium's numpy stream), `velocity = 0`.
//!
//! ## Episode end
//! - **terminated**: `position >= goal_position (0.5)` and `velocity >= goal_velocity (0)`.
//! - **truncated**: the step that reaches `max_steps` (Gymnasium's `TimeLimit`: 200).
//!
//! ## Arguments (keys of `[source]` / `[target]`)
//! | key | meaning | allowed |
//! |---|---|---|
//! | `max_steps` | step limit | 1..=1000000 |
//! | `force` | engine acceleration per step | > 0 (default 0.001) |
//! | `gravity` | slope acceleration factor | > 0 (default 0.0025) |
//! | `discretizer` | tabular index over `position`, `velocity` | see [`crate::discretize`] |
//!
//! ## Version history
//! - v0 (cadent 0.1): Gymnasium `MountainCar-v0` dynamics, float64.

use crate::discretize::{Discretizer, DiscretizerSpec};
use crate::env::context::EnvContext;
use crate::env::registry::EnvFactory;
use crate::env::{Env, EnvSpec, Labels, Obs, ObsDim, Scene, Step, Variant};
use crate::error::{ConfigError, EnvError, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

/// Gymnasium's `force`: engine acceleration per step.
pub const FORCE: f64 = 0.001;
/// Gymnasium's `gravity`: factor of the slope term `cos(3x)·(−gravity)`.
pub const GRAVITY: f64 = 0.0025;
/// Gymnasium's `min_position` (left wall).
pub const MIN_POSITION: f64 = -1.2;
/// Gymnasium's `max_position`.
pub const MAX_POSITION: f64 = 0.6;
/// Gymnasium's `max_speed`: velocity is clipped to `[-MAX_SPEED, MAX_SPEED]`.
pub const MAX_SPEED: f64 = 0.07;
/// Gymnasium's `goal_position`.
pub const GOAL_POSITION: f64 = 0.5;
/// Gymnasium's `goal_velocity`.
pub const GOAL_VELOCITY: f64 = 0.0;
/// Start position is uniform in `[START_LOW, START_HIGH)`.
pub const START_LOW: f64 = -0.6;
/// See [`START_LOW`].
pub const START_HIGH: f64 = -0.4;
/// Gymnasium's `TimeLimit` for `MountainCar-v0`.
pub const GYMNASIUM_MAX_STEPS: usize = 200;

/// The one label: the goal was reached.
pub const LABELS: [&str; 1] = ["goal"];
/// Action names, in action order.
pub const ACTIONS: [&str; 3] = ["push_left", "none", "push_right"];

fn default_force() -> f64 {
    FORCE
}
fn default_gravity() -> f64 {
    GRAVITY
}

/// One variant table (`[source]` or `[target]`) of `envs/mountain_car.toml`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantConfig {
    /// Step limit (Gymnasium: 200).
    pub max_steps: u64,
    /// Engine acceleration per step (Gymnasium: 0.001).
    #[serde(default = "default_force")]
    pub force: f64,
    /// Slope factor (Gymnasium: 0.0025).
    #[serde(default = "default_gravity")]
    pub gravity: f64,
    /// Tabular index.
    pub discretizer: DiscretizerSpec,
}

/// Observation components (index, name, bounds, unit).
pub fn obs_dims() -> Vec<ObsDim> {
    vec![
        ObsDim::new("position", MIN_POSITION, MAX_POSITION, "position units"),
        ObsDim::new("velocity", -MAX_SPEED, MAX_SPEED, "position units/step"),
    ]
}

/// A validated variant.
#[derive(Clone, Debug)]
pub struct Params {
    pub max_steps: usize,
    pub force: f64,
    pub gravity: f64,
    pub discretizer: Discretizer,
}

fn parse_variant(ctx: &EnvContext, v: Variant) -> Result<Params, ConfigError> {
    let cfg: VariantConfig = ctx.variant(v)?;
    let c = ctx.checker(v);
    c.count("max_steps", cfg.max_steps, 1, 1_000_000)?;
    c.positive("force", cfg.force)?;
    c.positive("gravity", cfg.gravity)?;
    let discretizer = Discretizer::new(
        &cfg.discretizer,
        &obs_dims(),
        &ctx.label,
        &c.key("discretizer"),
    )?;
    Ok(Params {
        max_steps: cfg.max_steps as usize,
        force: cfg.force,
        gravity: cfg.gravity,
        discretizer,
    })
}

/// Parses and validates both variants of a `mountain_car` file.
pub fn parse(ctx: &EnvContext) -> Result<Box<dyn EnvFactory>, ConfigError> {
    let source = parse_variant(ctx, Variant::Source)?;
    let target = parse_variant(ctx, Variant::Target)?;
    Ok(Box::new(Factory {
        name: ctx.name.to_string(),
        rewards: (ctx.rewards.step, ctx.rewards.completion),
        source,
        target,
    }))
}

struct Factory {
    name: String,
    /// `(step, completion)` rewards.
    rewards: (f64, f64),
    source: Params,
    target: Params,
}

impl EnvFactory for Factory {
    fn labels(&self) -> Vec<String> {
        LABELS.iter().map(|s| s.to_string()).collect()
    }

    fn build(&self, variant: Variant) -> Result<Box<dyn Env>> {
        let p = match variant {
            Variant::Source => &self.source,
            Variant::Target => &self.target,
        };
        Ok(Box::new(MountainCar::new(
            &self.name,
            variant,
            p.clone(),
            self.rewards.0,
            self.rewards.1,
        )))
    }
}

/// Gymnasium `MountainCar-v0` with a discretized tabular index.
#[derive(Clone, Debug)]
pub struct MountainCar {
    spec: EnvSpec,
    params: Params,
    step_reward: f64,
    completion_reward: f64,
    position: f64,
    velocity: f64,
    steps: usize,
    /// `None` before the first reset; `Some(true)` after the episode ended.
    done: Option<bool>,
}

impl MountainCar {
    /// A car with the given validated parameters and rewards.
    pub fn new(
        name: &str,
        variant: Variant,
        params: Params,
        step_reward: f64,
        completion_reward: f64,
    ) -> Self {
        let max_steps = params.max_steps;
        let lo = step_reward.min(0.0) * max_steps as f64 + completion_reward.min(0.0);
        let hi = step_reward.max(0.0) * max_steps as f64 + completion_reward.max(0.0);
        let spec = EnvSpec {
            name: name.to_string(),
            variant,
            actions: ACTIONS.iter().map(|s| s.to_string()).collect(),
            labels: LABELS.iter().map(|s| s.to_string()).collect(),
            obs: obs_dims(),
            n_states: params.discretizer.n_states(),
            max_steps,
            random_start: true,
            return_bounds: (lo, hi),
            size: format!("1-D valley, {} states", params.discretizer.n_states()),
        };
        MountainCar {
            spec,
            params,
            step_reward,
            completion_reward,
            position: 0.0,
            velocity: 0.0,
            steps: 0,
            done: None,
        }
    }

    /// Starts an episode from an exact state (for reference tests and demos).
    pub fn reset_to(&mut self, position: f64, velocity: f64) -> Obs {
        self.position = position;
        self.velocity = velocity;
        self.steps = 0;
        self.done = Some(false);
        self.obs()
    }

    /// The float64 state `(position, velocity)`.
    pub fn state(&self) -> (f64, f64) {
        (self.position, self.velocity)
    }

    fn obs(&self) -> Obs {
        Obs::from_slice(&[self.position, self.velocity])
    }
}

/// One Gymnasium `MountainCar-v0` transition on the float64 state, line by
/// line as `gymnasium/envs/classic_control/mountain_car.py`. Returns the new
/// `(position, velocity)` and whether the goal was reached.
#[inline]
pub fn gym_step(
    position: f64,
    velocity: f64,
    action: usize,
    force: f64,
    gravity: f64,
) -> (f64, f64, bool) {
    // Python's `velocity += a + b` adds the whole right-hand side at once:
    // `velocity + (a + b)`, not `(velocity + a) + b`.
    let mut velocity =
        velocity + ((action as f64 - 1.0) * force + (3.0 * position).cos() * (-gravity));
    // np.clip(velocity, -max_speed, max_speed)
    velocity = velocity.clamp(-MAX_SPEED, MAX_SPEED);
    let mut position = position + velocity;
    position = position.clamp(MIN_POSITION, MAX_POSITION);
    if position == MIN_POSITION && velocity < 0.0 {
        velocity = 0.0;
    }
    let terminated = position >= GOAL_POSITION && velocity >= GOAL_VELOCITY;
    (position, velocity, terminated)
}

impl Env for MountainCar {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64) -> Obs {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let position = rng.random_range(START_LOW..START_HIGH);
        self.reset_to(position, 0.0)
    }

    fn step(&mut self, action: usize) -> Result<Step, EnvError> {
        self.spec.check_action(action)?;
        match self.done {
            None => return Err(EnvError::NotReset),
            Some(true) => return Err(EnvError::EpisodeOver),
            Some(false) => {}
        }
        let (p, v, terminated) = gym_step(
            self.position,
            self.velocity,
            action,
            self.params.force,
            self.params.gravity,
        );
        self.position = p;
        self.velocity = v;
        self.steps += 1;
        let truncated = !terminated && self.steps >= self.params.max_steps;
        let mut labels = Labels::new();
        let mut reward = self.step_reward;
        if terminated {
            labels.push(0);
            reward += self.completion_reward;
        }
        if terminated || truncated {
            self.done = Some(true);
        }
        Ok(Step {
            obs: self.obs(),
            reward,
            terminated,
            truncated,
            labels,
        })
    }

    fn state_index(&self, obs: &Obs) -> Result<usize, EnvError> {
        self.params.discretizer.index(obs)
    }

    fn scene(&self) -> Scene {
        // Gymnasium's track: height = sin(3x)·0.45 + 0.55.
        let n = 180;
        let track: Vec<(f64, f64)> = (0..=n)
            .map(|i| {
                let x = MIN_POSITION + (MAX_POSITION - MIN_POSITION) * i as f64 / n as f64;
                (x, (3.0 * x).sin() * 0.45 + 0.55)
            })
            .collect();
        let h = |x: f64| (3.0 * x).sin() * 0.45 + 0.55;
        Scene {
            bounds: (MIN_POSITION, 0.0, MAX_POSITION, 1.1),
            boxes: Vec::new(),
            polylines: vec![track],
            markers: vec![
                (GOAL_POSITION, h(GOAL_POSITION), "goal".to_string()),
                (
                    0.5 * (START_LOW + START_HIGH),
                    h(0.5 * (START_LOW + START_HIGH)),
                    "start".to_string(),
                ),
            ],
            // The observation has no height component (Gymnasium's is 2-D), so a
            // drawn rollout uses (position, velocity): its path lies along the
            // bottom of the picture, not on the track.
            position_dims: (0, 1),
        }
    }
}
