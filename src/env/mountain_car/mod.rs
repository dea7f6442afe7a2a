//! # Mountain Car (classic): Gymnasium `MountainCar-v0`, exactly
//!
//! ## Description
//!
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
//! ## Action Space
//!
//! | action | name | effect |
//! |---|---|---|
//! | 0 | `push_left` | accelerate left by `force` |
//! | 1 | `none` | no acceleration |
//! | 2 | `push_right` | accelerate right by `force` |
//!
//! ## Observation Space
//!
//! | index | name | meaning | min | max | unit |
//! |---|---|---|---|---|---|
//! | 0 | `position` | car position along the x-axis | -1.2 | 0.6 | position units |
//! | 1 | `velocity` | car velocity | -0.07 | 0.07 | position units / step |
//!
//! Gymnasium casts the observation it returns to float32 while keeping its
//! state in float64; cadent returns the float64 state itself. The tabular
//! index is the file's `discretizer` over both components.
//!
//! ## Transition Dynamics
//!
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
//! ## Labels and DFA
//!
//! One label, `goal`, emitted on the step that reaches the goal. The built-in
//! DFA is `start -goal-> done` (`done` accepting): the classic task has no
//! subgoals, but a DFA needs a reachable accepting state for the product MDP
//! and for the teacher's automaton transitions.
//!
//! ## Rewards
//!
//! `rewards.step` (Gymnasium: −1) on every step, plus `rewards.completion`
//! (default 0, as Gymnasium) on the step that reaches the goal. With the
//! built-in file the rewards are exactly Gymnasium's. `rewards.subgoal` and
//! `rewards.failure` are unused.
//!
//! ## Starting State
//!
//! `position` uniform in `[-0.6, -0.4)` (drawn from the reset seed with
//! ChaCha8, so starts are not Gymnasium's numpy stream), `velocity = 0`.
//!
//! ## Episode End
//!
//! - **terminated**: `position >= goal_position (0.5)` and `velocity >= goal_velocity (0)`.
//! - **truncated**: the step that reaches `max_steps` (Gymnasium's `TimeLimit`: 200).
//!
//! ## Arguments (keys of `[source]` / `[target]`)
//!
//! | key | meaning | allowed |
//! |---|---|---|
//! | `max_steps` | step limit | 1..=1000000 |
//! | `force` | engine acceleration per step | > 0 (default 0.001) |
//! | `gravity` | slope acceleration factor | > 0 (default 0.0025) |
//! | `discretizer` | tabular index over `position`, `velocity` | see [`crate::discretize`] |
//!
//! ## Version History
//!
//! - v0 (cadent 0.1): Gymnasium `MountainCar-v0` dynamics, float64.

pub mod config;
pub mod env;

pub use config::{
    obs_dims, parse, Params, VariantFile, FORCE, GOAL_POSITION, GOAL_VELOCITY, GRAVITY,
    MAX_POSITION, MAX_SPEED, MIN_POSITION, START_HIGH, START_LOW,
};
pub use env::{gym_step, MountainCar, ACTIONS, LABELS};
