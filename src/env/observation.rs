//! `observation = "full" | "task_blind"`: which features a variant's tabular
//! state holds (a key of `[source]` / `[target]`, default `"full"`).
//!
//! The built-in tabular states record what the task automaton tracks
//! (inventory, workflow flags), faithful to the paper's 9-D and 12-D states:
//! the automaton state `q` is then a function of the tabular state `s`, and
//! counterfactual experience (`crm`, `docs/METHODS.md` §10) can only land on
//! product states `(s, q̃)` that never occur. The reward-machine setting
//! (Toro Icarte et al., JAIR 2022) is the other one: the environment does not
//! show progress, the automaton is the agent's memory, and the product
//! `(s, q)` is what makes the task Markov. `task_blind` gives that variant:
//!
//! - the automaton-tracked features leave the tabular state (Blind
//!   Craftsman: carried wood, tools and the remaining-wood flags; Dungeon
//!   Quest: key, sword, shield; Mountain Car Collection: the `has_*` flags;
//!   Warehouse Robotics: the four workflow flags and the stage-dependent
//!   `next_station_distance`);
//! - labels are emitted whenever their event happens, whatever the hidden
//!   stage, and the automaton decides whether they matter (self-loops), so
//!   a label never depends on memory the state does not show;
//! - where that alone would leave `(s, q)` non-Markov, the variant changes
//!   the least it must (each environment's module documentation and
//!   `docs/ENVIRONMENTS.md`, "Task-blind variants").

use serde::{Deserialize, Serialize};

/// The `observation` key of a variant table.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Observation {
    /// The tabular state holds everything, the automaton's features included
    /// (every result before this key existed).
    #[default]
    Full,
    /// The automaton-tracked features are hidden: only `(s, q)` is Markov.
    TaskBlind,
}

impl Observation {
    /// The value as written in a file.
    pub fn name(self) -> &'static str {
        match self {
            Observation::Full => "full",
            Observation::TaskBlind => "task_blind",
        }
    }

    pub fn is_blind(self) -> bool {
        self == Observation::TaskBlind
    }
}

/// The key in a variant table.
pub const KEY: &str = "observation";
