//! The environment interface (Gymnasium-style), the checker, and one module per environment.
//!
//! An [`Env`] is reset with a seed, stepped with a discrete action (the
//! physics worlds also take a continuous one, [`Env::step_continuous`], whose
//! points include the discrete actions), and reports
//! after every step the set of atomic propositions (labels) that hold, which
//! drive the task automaton ([`crate::dfa::Dfa`]). Terminated (task over) and
//! truncated (step limit) are distinct. Every environment also maps its
//! observation to a tabular index ([`Env::state_index`]); the grid worlds do so
//! natively, the physics worlds through a [`crate::discretize::Discretizer`].
//!
//! Every environment is a folder with the same files: `mod.rs` (the
//! specification, in Gymnasium's sections), `config.rs` (the raw
//! `[source]`/`[target]` table `VariantFile`, validated into `Params`),
//! `env.rs` (the [`Env`] implementation) and, for the rapier worlds,
//! `world.rs` (on [`rapier::PhysicsState`]). Its parser receives an
//! [`context::EnvContext`] and returns both variants ([`variants::Variants`]);
//! [`registry`] has one row per environment. `docs/ADDING_AN_ENVIRONMENT.md`
//! walks through adding one.

pub mod checker;
pub mod context;
pub mod dispatch;
pub mod generate;
pub mod grid;
pub mod lockstep;
pub mod observation;
pub mod rapier;
pub mod registry;
pub mod variants;

pub mod blind_craftsman;
pub mod dungeon_quest;
pub mod mountain_car;
pub mod mountain_car_collection;
pub mod warehouse_robotics;

pub use observation::Observation;
pub use registry::EnvKind;
pub use variants::EnvFactory;

pub use crate::spaces::{Labels, Obs, ObsDim, MAX_LABELS, MAX_OBS};

use crate::error::EnvError;
use serde::{Deserialize, Serialize};

/// What one step returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    pub obs: Obs,
    /// The environment's own (extrinsic) reward.
    pub reward: f64,
    /// The task is over (success or failure): do not bootstrap.
    pub terminated: bool,
    /// The step limit was reached: bootstrap.
    pub truncated: bool,
    pub labels: Labels,
}

/// One step as a tabular learner sees it ([`Env::step_indexed`]): the
/// tabular index of the next observation in place of the observation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IndexedStep {
    /// `state_index` of the step's observation.
    pub state: usize,
    /// The environment's own (extrinsic) reward.
    pub reward: f64,
    /// The task is over (success or failure): do not bootstrap.
    pub terminated: bool,
    /// The step limit was reached: bootstrap.
    pub truncated: bool,
    pub labels: Labels,
}

/// Which variant of an environment: the teacher's source or the student's target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Variant {
    Source,
    Target,
}

impl Variant {
    pub const ALL: [Variant; 2] = [Variant::Source, Variant::Target];

    pub fn name(self) -> &'static str {
        match self {
            Variant::Source => "source",
            Variant::Target => "target",
        }
    }
}

impl std::fmt::Display for Variant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Static description of one environment variant.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EnvSpec {
    /// Environment name (from the file's `env.name`).
    pub name: String,
    pub variant: Variant,
    /// Action names; actions are `0..actions.len()`.
    pub actions: Vec<String>,
    /// The label alphabet this environment can emit (the DFA's Σ).
    pub labels: Vec<String>,
    /// Observation components with their bounds.
    pub obs: Vec<ObsDim>,
    /// Number of tabular states `state_index` can return.
    pub n_states: usize,
    /// Step limit: the step that reaches it is truncated.
    pub max_steps: usize,
    /// Whether `reset` draws a random start from its seed (the checker then
    /// expects different seeds to give different starts).
    pub random_start: bool,
    /// Lower and upper bound on any return-to-go (and so on any Q-value a
    /// correct learner can reach): used to flag diverging Q-tables. Computed
    /// by [`Rewards::return_bounds`](crate::env::context::Rewards::return_bounds).
    pub return_bounds: (f64, f64),
    /// A short human-readable size, e.g. `25x25 grid`.
    pub size: String,
}

impl EnvSpec {
    pub fn n_actions(&self) -> usize {
        self.actions.len()
    }

    /// Names of the labels in `labels`, in order.
    pub fn label_names(&self, labels: &Labels) -> Vec<&str> {
        labels.iter().map(|i| self.labels[i].as_str()).collect()
    }

    /// The error for an out-of-range action; environments call this first in `step`.
    #[inline]
    pub fn check_action(&self, action: usize) -> Result<(), EnvError> {
        if action < self.actions.len() {
            Ok(())
        } else {
            Err(self.invalid_action(action))
        }
    }

    #[cold]
    #[inline(never)]
    fn invalid_action(&self, action: usize) -> EnvError {
        EnvError::InvalidAction {
            action,
            n_actions: self.actions.len(),
            names: self.actions.join(", "),
        }
    }
}

/// A drawable description of a variant's world, used by `cadent render`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Scene {
    /// World bounds `(x_min, y_min, x_max, y_max)`.
    pub bounds: (f64, f64, f64, f64),
    /// Axis-aligned filled boxes: `(x0, y0, x1, y1, kind)` (`wall`, `shelf`, `water`, ...).
    pub boxes: Vec<(f64, f64, f64, f64, String)>,
    /// Polylines (terrain): list of points.
    pub polylines: Vec<Vec<(f64, f64)>>,
    /// Named markers (items, stations, start): `(x, y, name)`.
    pub markers: Vec<(f64, f64, String)>,
    /// Which observation components give the agent's `(x, y)` position, for drawing rollouts.
    pub position_dims: (usize, usize),
}

/// A reinforcement-learning environment with discrete actions and labelled steps.
pub trait Env: Send {
    /// Static description of this variant.
    fn spec(&self) -> &EnvSpec;

    /// Starts an episode. The same seed always gives the same start.
    fn reset(&mut self, seed: u64) -> Obs;

    /// Applies `action`. Validates the action before anything else.
    fn step(&mut self, action: usize) -> Result<Step, EnvError>;

    /// The tabular index of an observation, in `0..spec().n_states`.
    /// A non-finite observation is an error, never an index.
    fn state_index(&self, obs: &Obs) -> Result<usize, EnvError>;

    /// A picture of the world for `cadent render`.
    fn scene(&self) -> Scene;

    /// Length of the continuous action [`Env::step_continuous`] takes; 0
    /// (the default) when the environment has discrete actions only.
    fn continuous_dim(&self) -> usize {
        0
    }

    /// The continuous action that discrete `action` stands for: stepping
    /// `action` and stepping this point are the same transition, bit for
    /// bit. `None` without continuous actions (or for an out-of-range action).
    fn action_point(&self, action: usize) -> Option<Vec<f64>> {
        let _ = action;
        None
    }

    /// Applies a continuous action of [`Env::continuous_dim`] components,
    /// each nominally in `[-1, 1]` (see the environment's Action Space for
    /// how values outside are treated). Validates the action before anything
    /// else: a wrong length or a non-finite component is
    /// [`EnvError::InvalidContinuousAction`], as is any call on an
    /// environment without continuous actions (the default).
    fn step_continuous(&mut self, action: &[f64]) -> Result<Step, EnvError> {
        let _ = action;
        Err(EnvError::InvalidContinuousAction(format!(
            "{} has discrete actions only ({})",
            self.spec().name,
            self.spec().actions.join(", ")
        )))
    }

    /// [`Env::step`] followed by [`Env::state_index`] of its observation,
    /// for learners that never read the observation itself. An environment
    /// may override it to skip building and parsing the observation; the
    /// result must be exactly that of the two calls (the checker compares
    /// them).
    #[inline]
    fn step_indexed(&mut self, action: usize) -> Result<IndexedStep, EnvError> {
        let r = self.step(action);
        // Borrowed, not moved out of the `Result` (see `benches/grid_step.rs`).
        let s = match r {
            Ok(ref s) => s,
            Err(e) => return Err(e),
        };
        Ok(IndexedStep {
            state: self.state_index(&s.obs)?,
            reward: s.reward,
            terminated: s.terminated,
            truncated: s.truncated,
            labels: s.labels,
        })
    }

    /// The environment as [`std::any::Any`], for loops compiled for its
    /// concrete type ([`dispatch`]); `None` (the default) keeps it behind
    /// `dyn Env`.
    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        None
    }

    /// [`Env::reset`] followed by [`Env::state_index`] of the start (the
    /// same contract as [`Env::step_indexed`]).
    #[inline]
    fn reset_indexed(&mut self, seed: u64) -> Result<usize, EnvError> {
        let obs = self.reset(seed);
        self.state_index(&obs)
    }
}

/// Checks a continuous action: `dim` components, all finite. Environments
/// call this first in [`Env::step_continuous`].
pub fn check_continuous(action: &[f64], dim: usize) -> Result<(), EnvError> {
    if action.len() != dim {
        return Err(EnvError::InvalidContinuousAction(format!(
            "expected {dim} component{}, got {}",
            if dim == 1 { "" } else { "s" },
            action.len()
        )));
    }
    if let Some((i, v)) = action.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(EnvError::InvalidContinuousAction(format!(
            "component {i} is {v}, not a finite number"
        )));
    }
    Ok(())
}
