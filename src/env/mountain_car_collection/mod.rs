//! # Mountain Car Collection (rapier2d)
//!
//! ## Description
//!
//! An underpowered rover — a rolling disc, a dynamic rapier2d body — sits in
//! a valley of a static terrain polyline of valleys and hills. Its engine
//! gives a weak horizontal push: pushing straight uphill stalls on the steep
//! slopes, so the rover must rock back and forth to build momentum (the
//! classic mountain-car problem, with real contacts, rolling and friction).
//! Sensor colliders at increasing altitudes hold a `power_cell`, a
//! `sensor_array` and a `data_crystal`; the `base_station` sits on the
//! summit. Items are collected in that order only: touching an item out of
//! order does nothing (the DFA mirrors this). Delivering all three to the base
//! station completes the task. The engine drains a battery; collecting the
//! power cell refills it.
//!
//! ## Action Space
//!
//! | action | name | effect |
//! |---|---|---|
//! | 0 | `push_left` | horizontal force −`engine_force` for the control step (uses 1 battery unit) |
//! | 1 | `none` | no force |
//! | 2 | `push_right` | horizontal force +`engine_force` (uses 1 battery unit) |
//!
//! With an empty battery a push has no effect.
//!
//! **Continuous actions** ([`Env::step_continuous`](crate::env::Env::step_continuous),
//! one component): the push `u` as a fraction of `engine_force`, a
//! horizontal force `u · engine_force` held for the control step. `u` is
//! clamped to `[-1, 1]` (as Gymnasium's `MountainCarContinuous` clips its
//! force); a wrong length or a non-finite `u` is
//! [`EnvError::InvalidContinuousAction`](crate::error::EnvError::InvalidContinuousAction).
//! The push is applied in f32, as the physics runs: `u` is rounded to f32
//! first. Any `u ≠ 0` uses one battery unit, as a discrete push does. The
//! discrete actions are exactly the points `u = −1, 0, +1` ([`PUSH`]): both
//! modes step one world, and a discrete action and its point give
//! bit-identical transitions.
//!
//! ## Observation Space
//!
//! 9 components (paper §5):
//!
//! | index | name | meaning | min | max | unit |
//! |---|---|---|---|---|---|
//! | 0 | `x` | rover centre, horizontal | left wall | right wall | m |
//! | 1 | `y` | rover centre, vertical | lowest surface point | highest surface + ballistic height of `max_speed` + 2 radii | m |
//! | 2 | `vx` | horizontal velocity | −`max_speed` | `max_speed` | m/s |
//! | 3 | `vy` | vertical velocity | −`max_speed` | `max_speed` | m/s |
//! | 4 | `omega` | angular velocity (counter-clockwise positive) | −π/(4·dt) | π/(4·dt) | rad/s |
//! | 5 | `battery` | battery level: 0 empty, 1..4 = charge in (0,¼], (¼,½], (½,¾], (¾,1] of capacity | 0 | 4 | level |
//! | 6 | `has_power_cell` | power cell collected | 0 | 1 | flag |
//! | 7 | `has_sensor_array` | sensor array collected | 0 | 1 | flag |
//! | 8 | `has_data_crystal` | data crystal collected | 0 | 1 | flag |
//!
//! The speed bounds are rapier's per-substep caps (`normalized_max_linear_velocity`
//! set to `max_speed`; rapier limits rotation to π/4 per step), declared with
//! 0.1 % slack for f32 rounding. Physics runs in f32; readouts are widened to f64.
//!
//! ## Transition Dynamics
//!
//! One control step = `substeps` rapier steps of `dt` seconds (with
//! `solver_iterations` solver iterations), with the engine force held
//! constant. The terrain is an oriented (one-sided) polyline through the
//! keypoints `[x, y]`, joined by half-cosines (so every keypoint is a flat hill
//! top or valley floor) and sampled with segments of at most
//! `segment_length`; vertical walls close both ends above the highest point
//! the rover can reach. The rover is a disc of `rover_radius` and `mass`,
//! rolling with `friction`/`restitution` (shared with the terrain), damped by
//! `linear_damping`/`angular_damping`, speed-capped at `max_speed`, in gravity
//! `gravity` pointing down. Each item is a disc of `items.radius` (a
//! geometric test, not a collider: the physics world holds only the terrain
//! and the rover) centred where the rover's centre passes above the item's
//! `x`; after every
//! physics step the rover disc is tested against the next item in order (exact
//! disc–disc overlap at the current poses), so several items can be taken in
//! one control step, in order. Collecting the power cell refills the battery.
//! Delivery ends the control step at the physics step it happens (the
//! observation is the state at delivery).
//! A non-finite readout is [`EnvError::NonFinite`](crate::error::EnvError::NonFinite).
//!
//! A reset clones the variant's primed template world and places the rover:
//! the episode is bit-identical to one in a world built from scratch. `dt`,
//! `substeps` and `solver_iterations` change trajectories and are fixed per
//! environment version (`docs/PHYSICS.md`, sections 2 and 4). The runner
//! steps the runs of one variant through one shared world
//! ([`lockstep::Rovers`], one rover per run), with the bits this
//! environment gives (section 7).
//!
//! ## Labels and DFA
//!
//! `power_cell`, `sensor_array`, `data_crystal`, `base_station` (each on the
//! step its item is collected or delivered, in that order when several happen
//! in one step), then `battery_empty` (on the step the battery reaches zero).
//! Built-in DFA: `start -power_cell-> p -sensor_array-> ps -data_crystal-> psd
//! -base_station-> done` (accepting); `battery_empty` has no transition.
//!
//! ## Rewards
//!
//! `rewards.step` every control step; `rewards.subgoal` for each of the power
//! cell, sensor array and data crystal (in order, once each);
//! `rewards.completion` on delivery at the base station (terminates; the
//! delivery itself is not also a subgoal); `rewards.failure` when the battery
//! runs flat with `on_empty = "fail"`. Summed within a step.
//!
//! ## Starting State
//!
//! At rest (zero velocity and rotation) on the surface, centre above
//! `x ~ U[start_x[0], start_x[1])` drawn from the reset seed (ChaCha8);
//! battery at `initial · capacity` (rounded up); nothing collected.
//!
//! ## Episode End
//!
//! - **terminated**: delivery at the base station (success), or the battery
//!   ran flat with `on_empty = "fail"` (failure).
//! - **truncated**: the control step that reaches `max_steps`.
//!
//! ## Arguments (keys of `[source]` / `[target]`)
//!
//! | key | meaning | allowed |
//! |---|---|---|
//! | `max_steps` | control steps per episode | 1..=1000000 |
//! | `start_x` | `[lo, hi]` start interval (m) | inside the walls by one radius, lo ≤ hi |
//! | `physics.gravity` | gravity magnitude (m/s²) | (0, 1000] |
//! | `physics.engine_force` | push force (N) | (0, 1e6] |
//! | `physics.mass` | rover mass (kg) | (0, 1e6] |
//! | `physics.rover_radius` | wheel radius (m) | (0, 100] |
//! | `physics.friction` | friction coefficient | [0, 100] |
//! | `physics.restitution` | restitution | [0, 1] |
//! | `physics.linear_damping`, `physics.angular_damping` | damping (1/s) | [0, 1000] |
//! | `physics.max_speed` | speed cap (m/s) | (0, 1000] |
//! | `physics.dt` | physics step (s) | (0, 1] |
//! | `physics.substeps` | physics steps per control step | 1..=1000 |
//! | `physics.solver_iterations` | rapier solver iterations | 1..=100 |
//! | `battery.capacity` | engine-on control steps of a full battery | 1..=10000000 |
//! | `battery.initial` | charge at reset (fraction) | (0, 1] |
//! | `battery.on_empty` | `"coast"` (engine stops) or `"fail"` (terminate) | |
//! | `terrain.keypoints` | `[[x, y], ...]` (m), x strictly increasing | ≥ 2 points, span > 4 radii |
//! | `terrain.segment_length` | largest segment (m) | > 0, ≤ 100000 segments |
//! | `items.power_cell`, `.sensor_array`, `.data_crystal`, `.base_station` | item x (m) | inside the walls by one radius |
//! | `items.radius` | item disc radius (m) | (0, 100] |
//! | `discretizer` | tabular index, see [`crate::discretize`] | |
//! | `observation` | `"full"` (default) or `"task_blind"` (below) | |
//!
//! ## Task-blind variant (`observation = "task_blind"`)
//!
//! The discretizer leaves out `has_power_cell`, `has_sensor_array` and
//! `has_data_crystal` ([`config::TASK_BLIND_HIDDEN`]; the observation vector
//! is unchanged), and the automaton is the agent's memory
//! ([`crate::env::Observation`], `docs/ENVIRONMENTS.md` "Task-blind
//! variants"). Labels no longer depend on the stage: every item the rover
//! touches at a physics step of the control step is a label, reported once
//! per control step in item order, in or out of order (the DFA self-loops on
//! an item that is not the next). The next item in order is collected once
//! it has been touched at any physics step of the control step (the full
//! variant tests it at the current physics step only), so the DFA's
//! progression over the reported labels is exactly the environment's
//! collection and its rewards. The discretized position is not Markov in
//! either variant; what the test checks is the automaton's part: the reward
//! and the next automaton state are functions of the product transition.
//!
//! ## Version History
//!
//! - v0 (cadent 0.1): rapier2d 0.36 (f32, `enhanced-determinism`: the same
//!   bits on every platform, `docs/PHYSICS.md` section 5).

pub mod config;
pub mod env;
pub mod generator;
pub mod lockstep;
pub mod world;

pub use config::{parse, OnEmpty, Params, VariantFile, OBS_NAMES};
pub use env::{obs_dims, MountainCarCollection, ACTIONS, BATTERY_EMPTY, LABELS, PUSH};
pub use world::{Terrain, World};
