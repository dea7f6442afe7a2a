//! # Warehouse Robotics (paper §5): a top-down rapier2d robot running a logistics workflow
//!
//! ## Description
//!
//! A mobile robot — a dynamic disc with locked rotation and linear damping
//! (floor drag), no gravity — drives through a walled facility whose walls and
//! shelves are static box colliders. It must run a five-stage workflow, in
//! order: take the **scanner** at the scanner rack, **scan** the inventory at
//! the scan point, return the scanner to the **charging station**, collect the
//! **item**, and **deliver** it to the shipping dock. Its battery drains with
//! motion and recharges at the charging station; an empty battery ends the
//! episode as a failure. The teacher's source layout is a 6×8 floor, the
//! student's target a 10×12 floor with a different arrangement; the two also
//! differ in physics (mass, damping, push force, friction, restitution,
//! battery drain), all of it set in `envs/warehouse_robotics.toml`.
//!
//! Layouts are ASCII maps (`assets/maps/warehouse_*.txt`, legend in
//! [`map`]): `#` wall, `H` shelf, `.` floor, `R` start, `S` scanner rack,
//! `I` scan point, `C` charging station, `P` item, `D` shipping dock. Cell
//! `(i, j)` covers `[i·cell, (i+1)·cell) × [j·cell, (j+1)·cell)`, `x` east,
//! `y` north (the top text row is the northernmost).
//!
//! ## Action Space
//!
//! Discrete, 5: `0` north, `1` east, `2` south, `3` west, `4` noop. A push
//! applies the force `push_force` (N) in that direction during the first
//! `push_steps` physics steps of the control step; the robot then coasts and
//! the damping slows it down. `noop` applies no force.
//!
//! **Continuous actions** ([`Env::step_continuous`](crate::env::Env::step_continuous),
//! two components): the push `(u_east, u_north)` as a fraction of
//! `push_force`, applied as the force `u · push_force` during the same first
//! `push_steps` physics steps. A `u` longer than 1 is scaled onto the unit
//! circle (the motor pushes with at most `push_force` in any direction, so
//! the velocity bound `v_max` below holds in both modes); a wrong length or a
//! non-finite component is
//! [`EnvError::InvalidContinuousAction`](crate::error::EnvError::InvalidContinuousAction).
//! The force is computed in f32, as the physics runs. `u = (0, 0)` applies no
//! force. The discrete actions are exactly the points `(0, 1)`, `(1, 0)`,
//! `(0, −1)`, `(−1, 0)` and `(0, 0)` ([`DIRECTIONS`]): both modes step one
//! world, and a discrete action and its point give bit-identical
//! transitions.
//!
//! ## Observation Space
//!
//! 12 components (`f64`):
//!
//! | index | name | meaning | min | max | unit |
//! |---|---|---|---|---|---|
//! | 0 | `x` | robot centre, east | 0 | width·cell | m |
//! | 1 | `y` | robot centre, north | 0 | height·cell | m |
//! | 2 | `vx` | velocity, east | −v_max | v_max | m/s |
//! | 3 | `vy` | velocity, north | −v_max | v_max | m/s |
//! | 4 | `battery` | charge | 0 | 1 | fraction of capacity |
//! | 5 | `has_scanner` | carrying the scanner (taken, not yet returned) | 0 | 1 | flag |
//! | 6 | `scanned` | inventory scanned | 0 | 1 | flag |
//! | 7 | `scanner_returned` | scanner returned to the charging station | 0 | 1 | flag |
//! | 8 | `has_item` | carrying the item (collected, not yet delivered) | 0 | 1 | flag |
//! | 9 | `next_station_distance` | distance from the robot centre to the centre of the next workflow station (the dock once done) | 0 | diagonal | m |
//! | 10 | `charger_distance` | distance to the centre of the charging station | 0 | diagonal | m |
//! | 11 | `clearance` | gap between the robot's rim and the nearest wall or shelf, capped at cell − radius | 0 | cell − radius | m |
//!
//! `v_max = push_force / (mass · damping)`, the terminal speed: with rapier's
//! implicit damping no velocity component exceeds it (contacts only take
//! energy away, `restitution ≤ 1`; a soak test pushing for the whole control
//! step at restitution 1 checks it). The velocity is read at the end of the
//! control step, after the coast, so it is normally a few per cent of
//! `v_max`. `diagonal = cell·√(width² + height²)`.
//!
//! **Tabular index.** The file's `discretizer` maps the observation to a
//! state (see [`crate::discretize`]). The default uses one bin per map cell
//! for `x` and `y`, a few battery levels, and the four flags: that is the
//! position at cell resolution, the battery level and the workflow stage.
//! Velocity and the proximity components are left out: the damping brings the
//! robot almost to rest within each control step (residual speed a few per
//! cent of the peak), so the cell plus the stage is close to Markov, and the
//! proximity components are functions of the position. The sub-cell offset is
//! hidden, which makes the tabular process mildly stochastic where one push
//! does not move exactly one cell (e.g. the heavier target robot).
//!
//! ## Transition Dynamics
//!
//! A control step is `substeps` rapier steps of `dt` seconds
//! (`solver_iterations` each), with zero gravity. The robot is a ball of
//! radius `robot_radius` and mass `mass`, rotation locked, linear damping
//! `damping` (rapier: `v ← v/(1 + c·dt)` once per physics step), CCD enabled,
//! never sleeping; contacts with walls and shelves use `friction` and
//! `restitution`. With the default constants one push moves the robot about
//! one cell. A robot that meets a shelf corner close to its equator can be
//! held there by friction (it slides off only if `friction` is below the
//! tangent of the contact angle): pushing sideways frees it. After the
//! physics steps:
//!
//! 1. battery ← max(0, battery − `drain_per_step` − `drain_per_metre`·(path
//!    length travelled during the step));
//! 2. the station whose cell contains the robot's centre (if any) emits its
//!    label; if it is the next station of the workflow, the stage advances;
//! 3. on the charging station, battery ← min(1, battery + `charge_per_step`).
//!
//! Stations are exact geometric tests on the robot's centre at the end of the
//! control step (no sensor colliders). Wrong-order visits do nothing.
//!
//! A reset clones the variant's primed template world and places the robot:
//! the episode is bit-identical to one in a world built from scratch. `dt`,
//! `substeps` and `solver_iterations` change trajectories and are fixed per
//! environment version (`docs/PHYSICS.md`, sections 2 and 4; section 8
//! measures what the 12 physics steps protect). The runner steps the runs
//! of one variant through one shared world ([`lockstep::Robots`], one
//! robot per run), with the bits this environment gives (section 7).
//!
//! ## Labels and DFA
//!
//! **Labels** (ids in this order): `scanner`, `scan`, `charging_station`,
//! `item`, `deliver`. A label is emitted every control step that ends with
//! the robot's centre in that station's cell, whatever the stage (the DFA
//! ignores labels without a transition). At most one label holds per step,
//! so the order within a step never matters.
//!
//! **DFA** (`[dfa]` in the file, 6 states): `start -scanner-> has_scanner
//! -scan-> scanned -charging_station-> returned -item-> has_item -deliver->
//! done` (accepting). The environment's own stage (and so its rewards and
//! termination) follows the same workflow; battery failure is not a DFA state.
//!
//! ## Rewards
//!
//! From `[rewards]`, summed within a step: `step` every step; `subgoal` when
//! the stage advances to 1–4 (scanner taken, scanned, scanner returned, item
//! collected); `completion` on delivery; `failure` when the battery runs
//! empty.
//!
//! ## Starting State
//!
//! The robot at rest at the centre of the `R` cell, offset by a uniform
//! random amount in `[−start_jitter, start_jitter]` per axis drawn from the
//! reset seed (ChaCha8); battery `battery.initial`; stage 0 (no flags).
//! `random_start` is true when `start_jitter > 0`.
//!
//! ## Episode End
//!
//! * **terminated**: the item is delivered (success; even if the battery ran
//!   empty in the same step), or the battery is empty (failure: `failure`
//!   reward);
//! * **truncated**: `max_steps` control steps without termination.
//!
//! ## Arguments (keys of `[source]` / `[target]`)
//!
//! | key | meaning | allowed |
//! |---|---|---|
//! | `map` | built-in map name or path relative to the env file | a valid map (see [`map`]) |
//! | `max_steps` | step limit, control steps | 1 – 1 000 000 |
//! | `cell_size` | side of a map cell, m | 0.01 – 100 |
//! | `start_jitter` | start offset half-width, m | 0 – (cell/2 − robot_radius) |
//! | `physics.dt` | physics time step, s | 0.0001 – 0.5 |
//! | `physics.substeps` | physics steps per control step | 1 – 1000 |
//! | `physics.solver_iterations` | rapier solver iterations | 1 – 64 |
//! | `physics.push_force` | motor force, N | 0.001 – 1e6, and `push_force/(mass·damping)·dt < cell_size` (no tunnelling) |
//! | `physics.push_steps` | physics steps the force acts | 1 – `substeps` |
//! | `physics.mass` | robot mass, kg | 0.001 – 1e6 |
//! | `physics.damping` | linear damping, 1/s | 0.001 – 1000 |
//! | `physics.robot_radius` | robot radius, m | (0, cell/2) |
//! | `physics.friction` | contact friction coefficient | 0 – 10 |
//! | `physics.restitution` | contact restitution | 0 – 1 |
//! | `battery.initial` | start charge, fraction | (0, 1] |
//! | `battery.drain_per_metre` | charge per metre travelled | 0 – 1 |
//! | `battery.drain_per_step` | charge per control step | 0 – 1 |
//! | `battery.charge_per_step` | charge gained per step on the charger | (0, 1] |
//! | `discretizer` | tabular index over the observation names above | see [`crate::discretize`] |
//! | `observation` | `"full"` or `"task_blind"` (below) | default `"full"` |
//!
//! ### Default variants (`envs/warehouse_robotics.toml`)
//!
//! | | source | target |
//! |---|---|---|
//! | floor (map with walls) | 6×8 (8×10) | 10×12 (12×14) |
//! | shortest workflow route | 25 cells | 49 cells |
//! | `max_steps` | 200 | 400 |
//! | mass, damping, push force | 1 kg, 9 /s, 41.4 N | 1.4 kg, 7 /s, 45.2 N |
//! | one push from rest moves | 0.98 m (then 1.00 m per push) | 0.90 m (then 0.93 m) |
//! | residual speed after a push | 0.11 m/s (2 % of v_max) | 0.19 m/s (4 %) |
//! | friction, restitution | 0.2, 0.2 | 0.5, 0.4 |
//! | battery drain | 0.010 per m | 0.012 per m |
//! | tabular states (`n_states`) | 10·8·2·16 = 2 560 | 14·12·2·16 = 5 376 |
//!
//! Both use `dt = 0.05 s`, 12 physics steps per control step (0.6 s), the
//! push acting for the first 3, 1 solver iteration, a 0.3 m robot in 1 m
//! cells, start jitter ±0.1 m, charging +0.25 per step, no idle drain.
//! The product tables are `n_states × 6 × 5` = 76 800 and 161 280 entries.
//!
//! The battery enters the index as two levels, low (< 0.25) or not (the
//! discretizer's `bins = 2` over `[0, 0.5]`, higher values clamping to the
//! upper bin): finer levels multiply the states the route is learnt in and
//! slowed tabular Q-learning on the target several-fold in tuning runs,
//! while the default route never drops below 0.25. The idle drain is 0
//! because with an idle drain a robot stalled against a wall dies slowly,
//! and a failure worth 0 then looks better to an ε-greedy learner than the
//! −0.1-per-step wandering it has seen so far (tuning runs got stuck there).
//!
//! ## Task-blind variant (`observation = "task_blind"`)
//!
//! The discretizer leaves out the four workflow flags and
//! `next_station_distance` (the distance to the next station *of the
//! workflow*, so a stage readout too; [`config::TASK_BLIND_HIDDEN`]); the
//! observation vector is unchanged, and the automaton is the agent's memory
//! ([`crate::env::Observation`], `docs/ENVIRONMENTS.md` "Task-blind
//! variants"). Labels are already emitted whatever the stage, so nothing
//! else changes.
//!
//! ## Version History
//!
//! * v1: first version (rapier2d 0.36, `enhanced-determinism`).

pub mod config;
pub mod env;
pub(crate) mod episode;
pub mod generator;
pub mod lockstep;
pub mod map;
pub mod world;

pub use config::{obs_dims, parse, Battery, Params, Physics, VariantFile, N_OBS};
pub use env::{WarehouseRobotics, ACTIONS, DIRECTIONS, LABELS, STAGE_DONE};
pub use map::{Map, Station};
pub use world::World;
