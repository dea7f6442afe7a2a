//! # Dungeon Quest (paper §5, "20×20 gridworld")
//!
//! ## Description
//!
//! A hero explores a maze-like dungeon with a strict quest: take the key,
//! open the chest with it to get the sword, pick up the shield, and only then
//! face the dragon. Facing the dragon without both sword and shield is fatal.
//! Efficient navigation fused with sequential task execution under logical
//! prerequisites. A grid game on the shared engine ([`crate::env::grid`]).
//!
//! Map legend (besides `#` wall, `~` water, `.` floor, `S` start; see
//! [`crate::env::grid::map`]); each item appears exactly once:
//!
//! | char | tile |
//! |---|---|
//! | `K` | key |
//! | `C` | chest (holds the sword) |
//! | `P` | shield ("protection") |
//! | `D` | dragon |
//!
//! ## Action Space
//!
//! `up, right, down, left, noop, interact` (actions 0–5, see
//! [`crate::env::grid::engine`]).
//!
//! ## Observation Space
//!
//! | index | meaning | min | max | unit |
//! |---|---|---|---|---|
//! | 0 | x, column from the left | 0 | width − 1 | cell |
//! | 1 | y, row from the bottom | 0 | height − 1 | cell |
//! | 2 | has the key | 0 | 1 | flag |
//! | 3 | has the sword (chest opened) | 0 | 1 | flag |
//! | 4 | has the shield | 0 | 1 | flag |
//!
//! Each item exists once, so "item still on the map" is the complement of the
//! matching flag. The key is kept after opening the chest; the sword implies
//! the key. The tabular index is `cell · 6 + (key + sword) · 2 + shield`, so
//! `n_states = reachable cells × 6`.
//!
//! ## Transition Dynamics
//!
//! Moving into a wall leaves the hero in place; with probability `slip` a
//! move goes in a uniformly random direction instead (deterministic when
//! `slip = 0`). Tiles act only on `interact` (walking over the dragon's tile
//! is safe; challenging it is not):
//!
//! - key: taken if not yet held;
//! - chest: opened if the hero has the key and the chest is still closed,
//!   giving the sword; without the key nothing happens;
//! - shield: taken if not yet held;
//! - dragon: with sword and shield the dragon is slain (task complete);
//!   otherwise the hero dies (task failed).
//!
//! ## Labels and DFA
//!
//! Labels: `key`, `chest` (only when it opens), `shield`, `dragon` (every
//! challenge, either outcome); at most one label per step. The built-in DFA
//! is a diamond over {key → chest} and {shield} in either order, then
//! `dragon`; `dragon` too early leads to the rejecting sink `dead`. The
//! parser checks the file's DFA against every completing and failing label
//! word.
//!
//! ## Rewards
//!
//! `rewards.step` every step; `rewards.subgoal` for the key, the opened chest
//! and the shield; `rewards.completion` for slaying the dragon;
//! `rewards.failure` for dying.
//!
//! ## Starting State
//!
//! The `S` tile with nothing held; with `random_start = true`, a uniformly
//! random floor cell drawn from the reset seed.
//!
//! ## Episode End
//!
//! Terminated when the dragon is challenged (either outcome); truncated at
//! `max_steps`.
//!
//! ## Arguments (keys of `[source]` / `[target]`)
//!
//! | key | meaning | range | default |
//! |---|---|---|---|
//! | `map` | built-in map name or path relative to the environment file | | required |
//! | `max_steps` | step limit | 1 ..= 10 000 000 | required |
//! | `slip` | probability a move goes in a random direction | [0, 1) | 0 |
//! | `random_start` | start on a random floor cell | bool | false |
//! | `observation` | `"full"` or `"task_blind"` (below) | | `"full"` |
//!
//! ## Task-blind variant (`observation = "task_blind"`)
//!
//! The tabular state is the reachable cell alone (`n_states` = reachable
//! cells; the observation is `x, y`): key, sword and shield are hidden
//! ([`crate::env::Observation`], `docs/ENVIRONMENTS.md` "Task-blind
//! variants"). `key`, `chest` and `shield` are emitted on every `interact`
//! on their tile, whatever the hero holds (the chest without the key too);
//! the effect and its subgoal reward happen only as above (the key and the
//! shield once, the chest with the key, once). The built-in DFA ignores a
//! label that is no progress (self-loops), and its state is a function of
//! the held items and back, so `(cell, q)` is Markov with no other change.
//!
//! ## Version History
//!
//! - v1: first version (cadent 0.1).

pub mod config;
pub mod env;
pub mod generator;

pub use config::{parse, parse_variant};
pub use env::{DungeonQuest, Inventory, CHEST, DRAGON, KEY, LABELS, LEGEND, SHIELD};
