//! The environment interface (Gymnasium-style), the checker, and one module per environment.
//!
//! An [`Env`] is reset with a seed, stepped with a discrete action, and reports
//! after every step the set of atomic propositions (labels) that hold, which
//! drive the task automaton ([`crate::dfa::Dfa`]). Terminated (task over) and
//! truncated (step limit) are distinct. Every environment also maps its
//! observation to a tabular index ([`Env::state_index`]); the grid worlds do so
//! natively, the physics worlds through a [`crate::discretize::Discretizer`].

pub mod checker;
pub mod grid;
pub mod mountain_car;
pub mod mountain_car_collection;
pub mod registry;
pub mod warehouse_robotics;

pub use registry::{EnvFactory, EnvKind};

use crate::error::EnvError;
use serde::{Deserialize, Serialize};

/// Largest observation dimension any environment uses.
pub const MAX_OBS: usize = 16;
/// Largest number of labels one step can report.
pub const MAX_LABELS: usize = 8;

/// An observation: a small fixed-capacity vector of `f64` (no allocation per step).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obs {
    len: u8,
    values: [f64; MAX_OBS],
}

impl Obs {
    /// Copies `values` (at most [`MAX_OBS`] of them).
    pub fn from_slice(values: &[f64]) -> Self {
        assert!(values.len() <= MAX_OBS, "observation longer than MAX_OBS");
        let mut v = [0.0; MAX_OBS];
        v[..values.len()].copy_from_slice(values);
        Obs {
            len: values.len() as u8,
            values: v,
        }
    }

    pub fn as_slice(&self) -> &[f64] {
        &self.values[..self.len as usize]
    }

    pub fn len(&self) -> usize {
        self.len as usize
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The first non-finite component, if any.
    pub fn first_non_finite(&self) -> Option<(usize, f64)> {
        self.as_slice()
            .iter()
            .copied()
            .enumerate()
            .find(|(_, v)| !v.is_finite())
    }
}

impl std::ops::Index<usize> for Obs {
    type Output = f64;
    fn index(&self, i: usize) -> &f64 {
        &self.as_slice()[i]
    }
}

/// The labels (atomic propositions) that hold after a step, as indices into
/// [`EnvSpec::labels`], in the order the environment reports them. The DFA
/// consumes them in this order; a label may repeat (e.g. one `factory` per tool).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Labels {
    len: u8,
    ids: [u8; MAX_LABELS],
}

impl Labels {
    pub const fn new() -> Self {
        Labels {
            len: 0,
            ids: [0; MAX_LABELS],
        }
    }

    /// Appends a label id. Panics if more than [`MAX_LABELS`] are pushed (a bug in an env).
    pub fn push(&mut self, id: usize) {
        assert!(
            (self.len as usize) < MAX_LABELS,
            "too many labels in one step"
        );
        self.ids[self.len as usize] = id as u8;
        self.len += 1;
    }

    pub fn as_slice(&self) -> &[u8] {
        &self.ids[..self.len as usize]
    }

    pub fn iter(&self) -> impl Iterator<Item = usize> + '_ {
        self.as_slice().iter().map(|&i| i as usize)
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn len(&self) -> usize {
        self.len as usize
    }

    pub fn contains(&self, id: usize) -> bool {
        self.as_slice().iter().any(|&i| i as usize == id)
    }
}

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

/// One observation component: name, declared bounds and unit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ObsDim {
    pub name: String,
    pub low: f64,
    pub high: f64,
    pub unit: String,
}

impl ObsDim {
    pub fn new(name: &str, low: f64, high: f64, unit: &str) -> Self {
        ObsDim {
            name: name.to_string(),
            low,
            high,
            unit: unit.to_string(),
        }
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
    /// correct learner can reach): used to flag diverging Q-tables.
    pub return_bounds: (f64, f64),
    /// A short human-readable size, e.g. `25x25 grid`.
    pub size: String,
}

impl EnvSpec {
    pub fn n_actions(&self) -> usize {
        self.actions.len()
    }

    /// The id of a label name.
    pub fn label_id(&self, name: &str) -> Option<usize> {
        self.labels.iter().position(|l| l == name)
    }

    /// Names of the labels in `labels`, in order.
    pub fn label_names(&self, labels: &Labels) -> Vec<&str> {
        labels.iter().map(|i| self.labels[i].as_str()).collect()
    }

    /// The error for an out-of-range action; environments call this first in `step`.
    pub fn check_action(&self, action: usize) -> Result<(), EnvError> {
        if action < self.actions.len() {
            Ok(())
        } else {
            Err(EnvError::InvalidAction {
                action,
                n_actions: self.actions.len(),
                names: self.actions.join(", "),
            })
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
}
