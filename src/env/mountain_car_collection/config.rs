//! The `[source]` / `[target]` tables of a `mountain_car_collection` file:
//! the raw [`VariantFile`] (unknown keys rejected) validated into [`Params`].
//! Every value of both variants is checked here, before any world is built.

use super::generator;
use crate::discretize::{Discretizer, DiscretizerSpec};
use crate::env::context::{EnvContext, Rewards};
use crate::env::generate::Span;
use crate::env::variants::Variants;
use crate::env::{ObsDim, Observation, Variant};
use crate::error::{check::Checker, ConfigError};
use serde::Deserialize;

/// Observation component names, in index order.
pub const OBS_NAMES: [&str; 9] = [
    "x",
    "y",
    "vx",
    "vy",
    "omega",
    "battery",
    "has_power_cell",
    "has_sensor_array",
    "has_data_crystal",
];

/// Names only (the discretizer is validated before the bounds are known).
pub(crate) fn obs_names() -> Vec<ObsDim> {
    OBS_NAMES
        .iter()
        .map(|n| ObsDim::new(n, 0.0, 0.0, ""))
        .collect()
}

/// One variant as written in the file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantFile {
    /// Control steps per episode; the step that reaches it is truncated.
    pub max_steps: u64,
    /// `[lo, hi]` (m): the rover starts at rest on the surface at `x` uniform in `[lo, hi)`.
    pub start_x: [f64; 2],
    pub physics: Physics,
    pub battery: Battery,
    pub terrain: TerrainSpec,
    pub items: Items,
    pub discretizer: DiscretizerSpec,
    /// `"full"` or `"task_blind"` ([`crate::env::Observation`]).
    #[serde(default)]
    pub observation: Observation,
}

/// The observation components a task-blind variant leaves out of its
/// tabular state: what the automaton tracks.
pub const TASK_BLIND_HIDDEN: [&str; 3] = ["has_power_cell", "has_sensor_array", "has_data_crystal"];

/// `[<variant>.physics]`: every number that changes a trajectory.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Physics {
    /// Magnitude of gravity (m/s², pointing down).
    pub gravity: f64,
    /// Horizontal engine force of a push (N).
    pub engine_force: f64,
    /// Rover mass (kg).
    pub mass: f64,
    /// Rover wheel radius (m): the rover is a rolling disc.
    pub rover_radius: f64,
    /// Coulomb friction coefficient of rover and terrain.
    pub friction: f64,
    /// Restitution (bounciness) of rover and terrain, in [0, 1].
    pub restitution: f64,
    /// Linear damping of the rover (1/s): air drag.
    pub linear_damping: f64,
    /// Angular damping of the rover (1/s): rolling resistance.
    pub angular_damping: f64,
    /// Speed cap of the rover (m/s), enforced by rapier each solver substep.
    pub max_speed: f64,
    /// Physics time step (s).
    pub dt: f64,
    /// Physics steps per control step.
    pub substeps: u64,
    /// Rapier solver iterations per physics step.
    pub solver_iterations: u64,
}

/// What happens when the battery runs flat.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OnEmpty {
    /// The engine stops; the rover can only coast (until the power cell refills it).
    Coast,
    /// The episode terminates as a failure with `rewards.failure`.
    Fail,
}

/// `[<variant>.battery]`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Battery {
    /// Engine-on control steps a full battery holds.
    pub capacity: u64,
    /// Charge at reset as a fraction of capacity, in (0, 1].
    pub initial: f64,
    /// `coast` or `fail`.
    pub on_empty: OnEmpty,
}

/// `[<variant>.terrain]`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainSpec {
    /// Valley floors and hill tops `[x, y]` (m), x strictly increasing; a
    /// half-cosine joins consecutive keypoints, so each is a flat extremum.
    pub keypoints: Vec<[f64; 2]>,
    /// Largest polyline segment length (m).
    pub segment_length: f64,
}

/// `[<variant>.items]`: x positions (m) on the surface; collected in this order.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Items {
    pub power_cell: f64,
    pub sensor_array: f64,
    pub data_crystal: f64,
    pub base_station: f64,
    /// Radius of each item's disc (m).
    pub radius: f64,
}

/// One validated variant: everything [`super::MountainCarCollection::new`]
/// needs to build its worlds. The sub-tables are kept as written, range-checked.
#[derive(Clone, Debug)]
pub struct Params {
    /// `env.name`.
    pub name: String,
    pub variant: Variant,
    /// `[rewards]`.
    pub rewards: Rewards,
    pub max_steps: usize,
    pub start_x: (f64, f64),
    pub physics: Physics,
    pub battery: Battery,
    pub terrain: TerrainSpec,
    pub items: Items,
    pub discretizer: Discretizer,
    /// `observation = "task_blind"`: the discretizer leaves out
    /// [`TASK_BLIND_HIDDEN`] and every item touched counts as a label, in
    /// or out of order (see [`super`], "Task-blind variant").
    pub blind: bool,
    /// The declared ranges of the context features (`[generator]`), for
    /// [`crate::env::variants::BuildEnv::context`].
    pub context_spans: [Span; 4],
}

/// Largest number of terrain segments a variant may produce.
pub const MAX_SEGMENTS: f64 = 100_000.0;

/// Parses and range-checks one variant: the hand-made world, or the
/// generated instance `<variant>.instance` selects ([`super::generator`]).
pub fn parse_variant(ctx: &EnvContext, v: Variant) -> Result<Params, ConfigError> {
    let g = generator::settings(ctx.generator, v, &ctx.label)?;
    let handmade = parse_table(ctx, v, ctx.table(v))?;
    match ctx.instance(v)? {
        None => Ok(handmade),
        Some(id) => generator::generate(ctx, v, id, &g),
    }
}

/// Parses and range-checks one variant table (as written, or drawn by the generator).
pub fn parse_table(
    ctx: &EnvContext,
    v: Variant,
    table: &toml::Table,
) -> Result<Params, ConfigError> {
    let g = generator::settings(ctx.generator, v, &ctx.label)?;
    let cfg: VariantFile = ctx.variant_from(v, table)?;
    let c = ctx.checker(v);
    c.count("max_steps", cfg.max_steps, 1, 1_000_000)?;

    let p = &cfg.physics;
    let pc = c.sub("physics");
    pc.left_open("gravity", p.gravity, 0.0, 1000.0)?;
    pc.left_open("engine_force", p.engine_force, 0.0, 1e6)?;
    pc.left_open("mass", p.mass, 0.0, 1e6)?;
    pc.left_open("rover_radius", p.rover_radius, 0.0, 100.0)?;
    pc.closed("friction", p.friction, 0.0, 100.0)?;
    pc.closed("restitution", p.restitution, 0.0, 1.0)?;
    pc.closed("linear_damping", p.linear_damping, 0.0, 1000.0)?;
    pc.closed("angular_damping", p.angular_damping, 0.0, 1000.0)?;
    pc.left_open("max_speed", p.max_speed, 0.0, 1000.0)?;
    pc.left_open("dt", p.dt, 0.0, 1.0)?;
    pc.count("substeps", p.substeps, 1, 1000)?;
    pc.count("solver_iterations", p.solver_iterations, 1, 100)?;

    let b = &cfg.battery;
    let bc = c.sub("battery");
    bc.count("capacity", b.capacity, 1, 10_000_000)?;
    bc.left_open("initial", b.initial, 0.0, 1.0)?;

    let t = &cfg.terrain;
    let tc = c.sub("terrain");
    check_terrain(&tc, t)?;
    let (x_lo, x_hi) = (t.keypoints[0][0], t.keypoints[t.keypoints.len() - 1][0]);
    let r = p.rover_radius;
    if x_hi - x_lo <= 4.0 * r {
        return Err(tc.err(
            "keypoints",
            format!(
                "the terrain spans {} m; it must be wider than 4 rover radii ({} m)",
                x_hi - x_lo,
                4.0 * r
            ),
        ));
    }
    // Inside the walls, with room for the rover's radius.
    let (in_lo, in_hi) = (x_lo + r, x_hi - r);
    let within = |ch: &Checker, key: &str, x: f64| -> Result<(), ConfigError> {
        ch.closed(key, x, in_lo, in_hi)
    };
    within(&c, "start_x", cfg.start_x[0])?;
    within(&c, "start_x", cfg.start_x[1])?;
    if cfg.start_x[1] < cfg.start_x[0] {
        return Err(c.err(
            "start_x",
            format!(
                "[{}, {}]: the upper end must be >= the lower end",
                cfg.start_x[0], cfg.start_x[1]
            ),
        ));
    }
    let i = &cfg.items;
    let ic = c.sub("items");
    within(&ic, "power_cell", i.power_cell)?;
    within(&ic, "sensor_array", i.sensor_array)?;
    within(&ic, "data_crystal", i.data_crystal)?;
    within(&ic, "base_station", i.base_station)?;
    ic.left_open("radius", i.radius, 0.0, 100.0)?;

    // The bounds depend on the validated values: the discretizer only needs the names.
    let blind = cfg.observation.is_blind();
    let spec = if blind {
        cfg.discretizer.without(&TASK_BLIND_HIDDEN)
    } else {
        cfg.discretizer.clone()
    };
    let discretizer = Discretizer::new(&spec, &obs_names(), &ctx.label, &c.key("discretizer"))?;
    Ok(Params {
        name: ctx.name.to_string(),
        variant: v,
        rewards: ctx.rewards,
        max_steps: cfg.max_steps as usize,
        start_x: (cfg.start_x[0], cfg.start_x[1]),
        physics: cfg.physics,
        battery: cfg.battery,
        terrain: cfg.terrain,
        items: cfg.items,
        discretizer,
        blind,
        context_spans: g.context_spans(),
    })
}

/// Parses and validates both variants of a `mountain_car_collection` file
/// (no world is built).
pub fn parse(ctx: &EnvContext) -> Result<Variants<Params>, ConfigError> {
    Variants::BOTH.try_map(|v| parse_variant(ctx, v))
}

fn check_terrain(tc: &Checker, t: &TerrainSpec) -> Result<(), ConfigError> {
    if t.keypoints.len() < 2 {
        return Err(tc.err(
            "keypoints",
            format!(
                "{} keypoint(s) given: at least 2 `[x, y]` pairs are needed",
                t.keypoints.len()
            ),
        ));
    }
    for (k, [x, y]) in t.keypoints.iter().enumerate() {
        tc.closed(&format!("keypoints[{k}][0]"), *x, -1e5, 1e5)?;
        tc.closed(&format!("keypoints[{k}][1]"), *y, -1e5, 1e5)?;
        if k > 0 && *x <= t.keypoints[k - 1][0] {
            return Err(tc.err(
                &format!("keypoints[{k}][0]"),
                format!(
                    "{x} must be greater than the previous keypoint's x ({}): x strictly increases",
                    t.keypoints[k - 1][0]
                ),
            ));
        }
    }
    tc.left_open("segment_length", t.segment_length, 0.0, 1e5)?;
    let span = t.keypoints[t.keypoints.len() - 1][0] - t.keypoints[0][0];
    let segments = span / t.segment_length;
    if segments > MAX_SEGMENTS {
        return Err(tc.err(
            "segment_length",
            format!(
                "{} gives about {segments:.0} segments over {span} m; at most {MAX_SEGMENTS} allowed",
                t.segment_length
            ),
        ));
    }
    Ok(())
}
