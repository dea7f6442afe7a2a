//! The `[source]` / `[target]` tables of `envs/warehouse_robotics.toml`:
//! the raw [`VariantFile`], validated once into [`Params`].
//!
//! Every value is range-checked here, for both variants, before any rapier
//! world exists; errors name the file, the dotted key and the allowed range.

use super::generator;
use super::map::Map;
use crate::discretize::{Discretizer, DiscretizerSpec};
use crate::env::context::{EnvContext, Rewards};
use crate::env::generate::Span;
use crate::env::variants::Variants;
use crate::env::{ObsDim, Observation, Variant};
use crate::error::ConfigError;
use serde::{Deserialize, Serialize};

/// Observation length.
pub const N_OBS: usize = 12;

/// The observation components of a variant, with their bounds.
pub fn obs_dims(map: &Map, cell: f64, p: &Physics) -> Vec<ObsDim> {
    let w = map.width as f64 * cell;
    let h = map.height as f64 * cell;
    let diag = w.hypot(h);
    let v = p.terminal_speed();
    vec![
        ObsDim::new("x", 0.0, w, "m"),
        ObsDim::new("y", 0.0, h, "m"),
        ObsDim::new("vx", -v, v, "m/s"),
        ObsDim::new("vy", -v, v, "m/s"),
        ObsDim::new("battery", 0.0, 1.0, "fraction"),
        ObsDim::new("has_scanner", 0.0, 1.0, "flag"),
        ObsDim::new("scanned", 0.0, 1.0, "flag"),
        ObsDim::new("scanner_returned", 0.0, 1.0, "flag"),
        ObsDim::new("has_item", 0.0, 1.0, "flag"),
        ObsDim::new("next_station_distance", 0.0, diag, "m"),
        ObsDim::new("charger_distance", 0.0, diag, "m"),
        ObsDim::new("clearance", 0.0, cell - p.robot_radius, "m"),
    ]
}

/// A variant table as written in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantFile {
    /// Layout: a built-in map name (`assets/maps/…`) or a path relative to the file.
    pub map: String,
    /// Step limit in control steps; the step that reaches it is truncated.
    pub max_steps: u64,
    /// Side of one map cell, m.
    pub cell_size: f64,
    /// Half-width of the uniform random offset of the start position from the
    /// centre of the `R` cell, m, per axis (0: fixed start).
    pub start_jitter: f64,
    pub physics: PhysicsFile,
    pub battery: BatteryFile,
    pub discretizer: DiscretizerSpec,
    /// `"full"` or `"task_blind"` ([`crate::env::Observation`]).
    #[serde(default, skip_serializing_if = "is_full")]
    pub observation: Observation,
}

fn is_full(o: &Observation) -> bool {
    *o == Observation::Full
}

/// The observation components a task-blind variant leaves out of its
/// tabular state: the four workflow flags the automaton tracks, and
/// `next_station_distance`, whose station is the next one of the workflow
/// (so it reads the stage as well).
pub const TASK_BLIND_HIDDEN: [&str; 5] = [
    "has_scanner",
    "scanned",
    "scanner_returned",
    "has_item",
    "next_station_distance",
];

/// `[<variant>.physics]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsFile {
    /// Physics time step, s.
    pub dt: f64,
    /// Physics steps per control step.
    pub substeps: u64,
    /// Solver iterations per physics step (rapier `num_solver_iterations`).
    pub solver_iterations: u64,
    /// Motor force of a push, N.
    pub push_force: f64,
    /// Physics steps (from the start of the control step) during which the push force acts.
    pub push_steps: u64,
    /// Robot mass, kg.
    pub mass: f64,
    /// Linear damping (floor drag), 1/s.
    pub damping: f64,
    /// Robot radius (a disc), m.
    pub robot_radius: f64,
    /// Coulomb friction coefficient of robot–wall/shelf contacts.
    pub friction: f64,
    /// Restitution (bounciness) of robot–wall/shelf contacts.
    pub restitution: f64,
}

/// `[<variant>.battery]`: charge as a fraction of capacity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatteryFile {
    /// Charge at the start of an episode.
    pub initial: f64,
    /// Charge used per metre travelled.
    pub drain_per_metre: f64,
    /// Charge used per control step regardless of motion (electronics).
    pub drain_per_step: f64,
    /// Charge gained per control step that ends on the charging station.
    pub charge_per_step: f64,
}

/// Ranges of the physics keys (also quoted in the module documentation).
pub mod limits {
    /// `physics.dt`, s.
    pub const DT: (f64, f64) = (1e-4, 0.5);
    /// `physics.substeps`.
    pub const SUBSTEPS: (u64, u64) = (1, 1000);
    /// `physics.solver_iterations`.
    pub const SOLVER_ITERATIONS: (u64, u64) = (1, 64);
    /// `physics.push_force`, N.
    pub const PUSH_FORCE: (f64, f64) = (1e-3, 1e6);
    /// `physics.mass`, kg.
    pub const MASS: (f64, f64) = (1e-3, 1e6);
    /// `physics.damping`, 1/s.
    pub const DAMPING: (f64, f64) = (1e-3, 1e3);
    /// `physics.friction`.
    pub const FRICTION: (f64, f64) = (0.0, 10.0);
    /// `cell_size`, m.
    pub const CELL_SIZE: (f64, f64) = (1e-2, 100.0);
    /// `max_steps`.
    pub const MAX_STEPS: (u64, u64) = (1, 1_000_000);
}

/// Both variants' physics and battery, validated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Physics {
    pub dt: f64,
    pub substeps: usize,
    pub solver_iterations: usize,
    pub push_force: f64,
    pub push_steps: usize,
    pub mass: f64,
    pub damping: f64,
    pub robot_radius: f64,
    pub friction: f64,
    pub restitution: f64,
}

impl Physics {
    /// Terminal speed `F/(m·c)` of a body pushed continuously: with rapier's
    /// implicit damping `v ← (v + a·dt)/(1 + c·dt)` per physics step no
    /// velocity component can exceed it in free motion.
    pub fn terminal_speed(&self) -> f64 {
        self.push_force / (self.mass * self.damping)
    }
}

/// A validated battery.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Battery {
    pub initial: f64,
    pub drain_per_metre: f64,
    pub drain_per_step: f64,
    pub charge_per_step: f64,
}

/// One validated variant: everything [`super::WarehouseRobotics::new`]
/// needs to build its world.
#[derive(Clone, Debug)]
pub struct Params {
    /// `env.name`.
    pub name: String,
    pub variant: Variant,
    pub map_name: String,
    pub map: Map,
    pub max_steps: usize,
    pub cell_size: f64,
    pub start_jitter: f64,
    pub physics: Physics,
    pub battery: Battery,
    pub discretizer: Discretizer,
    pub rewards: Rewards,
    /// The declared ranges of the context features (`[generator]`), for
    /// [`crate::env::variants::WorldInfo::context`].
    pub context_spans: [Span; 5],
}

/// Parses and validates one variant of the file: the hand-made world, or
/// the generated instance `<variant>.instance` selects ([`super::generator`]).
pub fn parse_variant(ctx: &EnvContext, v: Variant) -> Result<Params, ConfigError> {
    let g = generator::settings(ctx.generator, v, &ctx.label)?;
    let handmade = parse_table(ctx, v, ctx.table(v), None)?;
    match ctx.instance(v)? {
        None => Ok(handmade),
        Some(id) => generator::generate(ctx, v, id, &g),
    }
}

/// Parses and validates one variant table (as written, or drawn by the
/// generator); `map` is `(name, text)` of a generated layout, used instead
/// of the table's `map`.
pub fn parse_table(
    ctx: &EnvContext,
    v: Variant,
    table: &toml::Table,
    map: Option<(&str, &str)>,
) -> Result<Params, ConfigError> {
    let g = generator::settings(ctx.generator, v, &ctx.label)?;
    let raw: VariantFile = ctx.variant_from(v, table)?;
    let c = ctx.checker(v);
    let (map_name, map_text) = match map {
        Some((n, t)) => (n.to_string(), t.to_string()),
        None => (raw.map.clone(), ctx.load_map(&raw.map, &c.key("map"))?),
    };
    let map = Map::parse(&map_text).map_err(|m| c.err("map", format!("map `{map_name}`: {m}")))?;
    c.count(
        "max_steps",
        raw.max_steps,
        limits::MAX_STEPS.0,
        limits::MAX_STEPS.1,
    )?;
    c.closed(
        "cell_size",
        raw.cell_size,
        limits::CELL_SIZE.0,
        limits::CELL_SIZE.1,
    )?;
    let cell = raw.cell_size;

    let p = raw.physics;
    let pc = c.sub("physics");
    pc.closed("dt", p.dt, limits::DT.0, limits::DT.1)?;
    pc.count(
        "substeps",
        p.substeps,
        limits::SUBSTEPS.0,
        limits::SUBSTEPS.1,
    )?;
    pc.count(
        "solver_iterations",
        p.solver_iterations,
        limits::SOLVER_ITERATIONS.0,
        limits::SOLVER_ITERATIONS.1,
    )?;
    pc.count("push_steps", p.push_steps, 1, p.substeps)
        .map_err(|e| with_note(e, "(1 to `substeps`)"))?;
    pc.closed(
        "push_force",
        p.push_force,
        limits::PUSH_FORCE.0,
        limits::PUSH_FORCE.1,
    )?;
    pc.closed("mass", p.mass, limits::MASS.0, limits::MASS.1)?;
    pc.closed("damping", p.damping, limits::DAMPING.0, limits::DAMPING.1)?;
    pc.finite("robot_radius", p.robot_radius)?;
    if !(p.robot_radius > 0.0 && p.robot_radius < 0.5 * cell) {
        return Err(pc.err(
            "robot_radius",
            format!(
                "{} is out of range: must be in (0, {}) m, i.e. less than half of cell_size = {cell} \
                 so the robot fits through one-cell aisles",
                p.robot_radius,
                0.5 * cell
            ),
        ));
    }
    pc.closed(
        "friction",
        p.friction,
        limits::FRICTION.0,
        limits::FRICTION.1,
    )?;
    pc.closed("restitution", p.restitution, 0.0, 1.0)?;
    let physics = Physics {
        dt: p.dt,
        substeps: p.substeps as usize,
        solver_iterations: p.solver_iterations as usize,
        push_force: p.push_force,
        push_steps: p.push_steps as usize,
        mass: p.mass,
        damping: p.damping,
        robot_radius: p.robot_radius,
        friction: p.friction,
        restitution: p.restitution,
    };
    // Tunnelling guard: no physics step may carry the robot a whole cell
    // (walls are one cell thick); CCD covers the rest.
    let per_step = physics.terminal_speed() * p.dt;
    if per_step >= cell {
        return Err(pc.err(
            "push_force",
            format!(
                "{} N is too strong for this robot: its top speed push_force/(mass·damping) = {:.4} m/s \
                 covers {per_step:.4} m per physics step (dt = {} s); it must be less than \
                 cell_size = {cell} m (lower push_force or dt, or raise mass or damping)",
                p.push_force,
                physics.terminal_speed(),
                p.dt
            ),
        ));
    }

    c.finite("start_jitter", raw.start_jitter)?;
    let max_jitter = 0.5 * cell - p.robot_radius;
    if !(raw.start_jitter >= 0.0 && raw.start_jitter <= max_jitter) {
        return Err(c.err(
            "start_jitter",
            format!(
                "{} is out of range: must be in [0, {max_jitter}] m (cell_size/2 − robot_radius, so the \
                 robot starts clear of the walls)",
                raw.start_jitter
            ),
        ));
    }

    let b = raw.battery;
    let bc = c.sub("battery");
    bc.left_open("initial", b.initial, 0.0, 1.0)?;
    bc.closed("drain_per_metre", b.drain_per_metre, 0.0, 1.0)?;
    bc.closed("drain_per_step", b.drain_per_step, 0.0, 1.0)?;
    bc.left_open("charge_per_step", b.charge_per_step, 0.0, 1.0)?;
    let battery = Battery {
        initial: b.initial,
        drain_per_metre: b.drain_per_metre,
        drain_per_step: b.drain_per_step,
        charge_per_step: b.charge_per_step,
    };

    let dims = obs_dims(&map, cell, &physics);
    let spec = if raw.observation.is_blind() {
        raw.discretizer.without(&TASK_BLIND_HIDDEN)
    } else {
        raw.discretizer.clone()
    };
    let discretizer = Discretizer::new(&spec, &dims, &ctx.label, &c.key("discretizer"))?;
    Ok(Params {
        name: ctx.name.to_string(),
        variant: v,
        map_name,
        map,
        max_steps: raw.max_steps as usize,
        cell_size: cell,
        start_jitter: raw.start_jitter,
        physics,
        battery,
        discretizer,
        rewards: ctx.rewards,
        context_spans: g.context_spans(),
    })
}

/// Validates both variants of a `warehouse_robotics` file (no world is built).
pub fn parse(ctx: &EnvContext) -> Result<Variants<Params>, ConfigError> {
    Variants::BOTH.try_map(|v| parse_variant(ctx, v))
}

fn with_note(mut e: ConfigError, note: &str) -> ConfigError {
    e.message = format!("{} {note}", e.message);
    e
}
