//! [`MountainCar`]: Gymnasium's transition and the [`Env`] implementation
//! (Gymnasium's constants are in [`super::config`]) (see [`super`] for the specification).

use super::config::{
    obs_dims, Params, GOAL_POSITION, GOAL_VELOCITY, MAX_POSITION, MAX_SPEED, MIN_POSITION,
    START_HIGH, START_LOW,
};
use crate::env::context::Ending;
use crate::env::variants::BuildEnv;
use crate::env::{Env, EnvSpec, IndexedStep, Labels, Obs, Scene, Step};
use crate::error::EnvError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The one label: the goal was reached.
pub const LABELS: [&str; 1] = ["goal"];
/// Action names, in action order.
pub const ACTIONS: [&str; 3] = ["push_left", "none", "push_right"];

/// Gymnasium `MountainCar-v0` with a discretized tabular index.
#[derive(Clone, Debug)]
pub struct MountainCar {
    spec: EnvSpec,
    params: Params,
    position: f64,
    velocity: f64,
    steps: usize,
    /// `None` before the first reset; `Some(true)` after the episode ended.
    done: Option<bool>,
}

impl MountainCar {
    /// A car of one validated variant.
    pub fn new(params: Params) -> Self {
        let max_steps = params.max_steps;
        // No subgoals and no failure: only the goal ends an episode with a reward.
        let return_bounds =
            params
                .rewards
                .return_bounds(max_steps, 0, Ending::Completion, Ending::Completion);
        let spec = EnvSpec {
            name: params.name.clone(),
            variant: params.variant,
            actions: ACTIONS.iter().map(|s| s.to_string()).collect(),
            labels: LABELS.iter().map(|s| s.to_string()).collect(),
            obs: obs_dims(),
            n_states: params.discretizer.n_states(),
            max_steps,
            random_start: true,
            return_bounds,
            size: format!("1-D valley, {} states", params.discretizer.n_states()),
        };
        MountainCar {
            spec,
            params,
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

    fn obs(&self) -> Obs {
        Obs::from_slice(&[self.position, self.velocity])
    }

    /// One transition of the episode: `(reward, terminated, truncated, labels)`.
    #[inline(always)]
    fn advance(&mut self, action: usize) -> Result<(f64, bool, bool, Labels), EnvError> {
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
        let mut reward = self.params.rewards.step;
        if terminated {
            labels.push(0);
            reward += self.params.rewards.completion;
        }
        if terminated || truncated {
            self.done = Some(true);
        }
        Ok((reward, terminated, truncated, labels))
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

    #[inline]
    fn step(&mut self, action: usize) -> Result<Step, EnvError> {
        let (reward, terminated, truncated, labels) = self.advance(action)?;
        Ok(Step {
            obs: self.obs(),
            reward,
            terminated,
            truncated,
            labels,
        })
    }

    /// As `step`, indexing the state directly (no observation is built).
    // Always inlined into loops compiled for this type (`env::dispatch`).
    #[inline(always)]
    fn step_indexed(&mut self, action: usize) -> Result<IndexedStep, EnvError> {
        let (reward, terminated, truncated, labels) = self.advance(action)?;
        Ok(IndexedStep {
            state: self
                .params
                .discretizer
                .index_of(&[self.position, self.velocity])?,
            reward,
            terminated,
            truncated,
            labels,
        })
    }

    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(self)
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

impl BuildEnv for Params {
    fn labels(&self) -> Vec<String> {
        LABELS.iter().map(|s| s.to_string()).collect()
    }

    fn state_space(&self) -> Option<Box<dyn crate::spaces::StateSpace>> {
        Some(Box::new(self.discretizer.clone()))
    }

    fn build(&self) -> Box<dyn Env> {
        Box::new(MountainCar::new(self.clone()))
    }
}
