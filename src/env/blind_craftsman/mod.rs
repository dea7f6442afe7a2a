//! # Blind Craftsman (paper §5, "25×25 gridworld")
//!
//! ## Description
//!
//! The agent gathers wood scattered over a map cut by a river, carries it to
//! the factory to craft tools, and repeats until it holds the tool quota; it
//! then returns home. Wood capacity is small, so the quota takes several
//! trips: a long-horizon exploration and planning problem with loops in the
//! subgoal structure. A grid game on the shared engine ([`crate::env::grid`]).
//!
//! Map legend (besides `#` wall, `~` water, `.` floor, `S` start; see
//! [`crate::env::grid::map`]):
//!
//! | char | tile |
//! |---|---|
//! | `W` | wood (several; consumed when picked up) |
//! | `F` | factory (exactly one) |
//! | `H` | home (exactly one) |
//!
//! ## Action Space
//!
//! `up, right, down, left, noop, interact` (actions 0–5, see
//! [`crate::env::grid::engine`]).
//!
//! ## Observation Space
//!
//! `4 + n_wood` numbers (`n_wood` = wood tiles on the map, at most 12):
//!
//! | index | meaning | min | max | unit |
//! |---|---|---|---|---|
//! | 0 | x, column from the left | 0 | width − 1 | cell |
//! | 1 | y, row from the bottom | 0 | height − 1 | cell |
//! | 2 | wood carried | 0 | min(wood_capacity, tool_quota) | pieces |
//! | 3 | tools crafted | 0 | tool_quota | tools |
//! | 4 + i | wood tile `i` still on the map (tiles numbered in reading order of the map file) | 0 | 1 | flag |
//!
//! The tabular index is `cell · n_inv + code(remaining wood, tools)`: carried
//! wood is implied (`carried = wood picked − tools`), and only combinations the
//! rules can produce are numbered (wood picked ≤ tool_quota, carried ≤
//! wood_capacity), so `n_states = reachable cells × n_inv` with, e.g.,
//! n_inv = 71 for 5 wood, quota 3, capacity 2.
//!
//! ## Transition Dynamics
//!
//! Moving into a wall or water leaves the agent in place; with probability
//! `slip` a move goes in a uniformly random direction instead (deterministic
//! when `slip = 0`). Tiles act only on `interact`:
//!
//! - on wood still on the map: picks it up if the agent carries fewer than
//!   `wood_capacity` pieces **and** `carried + tools < tool_quota` (wood beyond
//!   what the quota needs is left where it is, so every pickup is progress);
//! - on the factory: crafts one tool from each piece carried (never more than
//!   the quota needs, which the pickup rule already guarantees);
//! - on home with `tool_quota` tools: the task is complete. Without the quota
//!   nothing happens.
//!
//! At most one tile acts per step.
//!
//! ## Labels and DFA
//!
//! Labels, in the order reported: `wood` (one piece picked up), `factory`
//! **once per tool crafted** (carrying 2 wood gives `[factory, factory]`),
//! `home` (only when the quota is met). The built-in DFA counts tools and
//! whether wood is carried (`t0 -wood-> t0w -factory-> t1 …  t3 -home->
//! done`); the parser checks that the file's DFA accepts every trip schedule
//! that completes the task and none of its prefixes.
//!
//! ## Rewards
//!
//! `rewards.step` every step; `rewards.subgoal` per wood piece picked up and
//! per tool crafted (so `2 · tool_quota` subgoals per episode);
//! `rewards.completion` at home with the quota. No failure state.
//!
//! ## Starting State
//!
//! The `S` tile with nothing carried, no tools and all wood on the map; with
//! `random_start = true`, a uniformly random floor cell drawn from the reset
//! seed.
//!
//! ## Episode End
//!
//! Terminated at home with the quota; truncated at `max_steps`.
//!
//! ## Arguments (keys of `[source]` / `[target]`)
//!
//! | key | meaning | range | default |
//! |---|---|---|---|
//! | `map` | built-in map name or path relative to the environment file | | required |
//! | `max_steps` | step limit | 1 ..= 10 000 000 | required |
//! | `slip` | probability a move goes in a random direction | [0, 1) | 0 |
//! | `random_start` | start on a random floor cell | bool | false |
//! | `wood_capacity` | wood pieces carried at once | 1 ..= 8 | 2 |
//! | `tool_quota` | tools needed before going home | 1 ..= wood on the map | 3 |
//! | `observation` | `"full"` or `"task_blind"` (below) | | `"full"` |
//!
//! ## Task-blind variant (`observation = "task_blind"`)
//!
//! The tabular state is the reachable cell alone (`n_states` = reachable
//! cells; the observation is `x, y`): carried wood, tools and the
//! remaining-wood flags are hidden, and the automaton is the agent's memory
//! ([`crate::env::Observation`], `docs/ENVIRONMENTS.md` "Task-blind variants").
//! Hiding them alone would not leave `(cell, q)` Markov: a used-up wood tile
//! is memory the automaton does not track, and the built-in automaton's
//! `t0w` does not say whether one or two pieces are carried. So the
//! task-blind rules change the least that restores it:
//!
//! - wood tiles are never used up;
//! - one piece is carried at a time, whatever `wood_capacity` says;
//! - `wood`, `factory` and `home` are emitted on every `interact` on their
//!   tile; the effect (and its subgoal reward) happens only when the rules
//!   allow it: a piece when nothing is carried and the quota still needs one,
//!   a tool from the carried piece, completion with the quota;
//! - the automaton is the one of these rules
//!   ([`env::task_blind_dfa`]: `tK -wood-> tKw -factory-> t(K+1)`, `t<quota>
//!   -home-> done`, every other label a self-loop): the built-in `[dfa]`'s
//!   states without its empty-handed `tK -factory-> t(K+1)` moves. It
//!   replaces the file's `[dfa]` for both variants, so the other variant must
//!   follow it too (task-blind, or full with `wood_capacity = 1`; the same
//!   `tool_quota`), else the file is refused.
//!
//! Its state is then a function of the hidden (carried, tools) and back,
//! and every subgoal reward is one automaton move.
//!
//! ## Version History
//!
//! - v1: first version (cadent 0.1).

pub mod config;
pub mod env;
pub mod generator;

pub use config::{parse, parse_variant};
pub use env::{BlindCraftsman, Inventory, FACTORY, HOME, LABELS, LEGEND, WOOD};
