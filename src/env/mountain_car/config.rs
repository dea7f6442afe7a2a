//! The `[source]` / `[target]` tables of a `mountain_car` file: the raw
//! [`VariantFile`], validated into [`Params`].

use crate::discretize::{Discretizer, DiscretizerSpec};
use crate::env::context::{EnvContext, Rewards};
use crate::env::variants::Variants;
use crate::env::{ObsDim, Variant};
use crate::error::ConfigError;
use serde::Deserialize;

/// Gymnasium's `force`: engine acceleration per step.
pub const FORCE: f64 = 0.001;
/// Gymnasium's `gravity`: factor of the slope term `cos(3x)·(−gravity)`.
pub const GRAVITY: f64 = 0.0025;
/// Gymnasium's `min_position` (left wall).
pub const MIN_POSITION: f64 = -1.2;
/// Gymnasium's `max_position`.
pub const MAX_POSITION: f64 = 0.6;
/// Gymnasium's `max_speed`: velocity is clipped to `[-MAX_SPEED, MAX_SPEED]`.
pub const MAX_SPEED: f64 = 0.07;
/// Gymnasium's `goal_position`.
pub const GOAL_POSITION: f64 = 0.5;
/// Gymnasium's `goal_velocity`.
pub const GOAL_VELOCITY: f64 = 0.0;
/// Start position is uniform in `[START_LOW, START_HIGH)`.
pub const START_LOW: f64 = -0.6;
/// See [`START_LOW`].
pub const START_HIGH: f64 = -0.4;

/// Observation components (index, name, bounds, unit).
pub fn obs_dims() -> Vec<ObsDim> {
    vec![
        ObsDim::new("position", MIN_POSITION, MAX_POSITION, "position units"),
        ObsDim::new("velocity", -MAX_SPEED, MAX_SPEED, "position units/step"),
    ]
}

fn default_force() -> f64 {
    FORCE
}
fn default_gravity() -> f64 {
    GRAVITY
}

/// One variant table (`[source]` or `[target]`) as written in the file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantFile {
    /// Step limit (Gymnasium: 200).
    pub max_steps: u64,
    /// Engine acceleration per step (Gymnasium: 0.001).
    #[serde(default = "default_force")]
    pub force: f64,
    /// Slope factor (Gymnasium: 0.0025).
    #[serde(default = "default_gravity")]
    pub gravity: f64,
    /// Tabular index.
    pub discretizer: DiscretizerSpec,
}

/// One validated variant: everything [`super::MountainCar::new`] needs.
#[derive(Clone, Debug)]
pub struct Params {
    /// `env.name`.
    pub name: String,
    pub variant: Variant,
    /// `[rewards]` (only `step` and `completion` occur).
    pub rewards: Rewards,
    pub max_steps: usize,
    pub force: f64,
    pub gravity: f64,
    pub discretizer: Discretizer,
}

/// Parses and validates one variant. The classic car is Gymnasium's one
/// world: it has no generator, so `[generator]` keys and `<variant>.instance`
/// are refused.
pub fn parse_variant(ctx: &EnvContext, v: Variant) -> Result<Params, ConfigError> {
    let f: VariantFile = ctx.variant(v)?;
    let c = ctx.checker(v);
    if let Some(k) = ctx.generator.keys().next() {
        return Err(ConfigError::new(
            &ctx.label,
            format!("generator.{k}"),
            "mountain_car (Gymnasium's MountainCar-v0, exactly) has no generator: it has one world",
        ));
    }
    if ctx.instance(v)?.is_some() {
        return Err(c.err(
            crate::env::context::INSTANCE_KEY,
            "mountain_car (Gymnasium's MountainCar-v0, exactly) has no generated instances: leave it out",
        ));
    }
    c.count("max_steps", f.max_steps, 1, 1_000_000)?;
    c.positive("force", f.force)?;
    c.positive("gravity", f.gravity)?;
    let discretizer = Discretizer::new(
        &f.discretizer,
        &obs_dims(),
        &ctx.label,
        &c.key("discretizer"),
    )?;
    Ok(Params {
        name: ctx.name.to_string(),
        variant: v,
        rewards: ctx.rewards,
        max_steps: f.max_steps as usize,
        force: f.force,
        gravity: f.gravity,
        discretizer,
    })
}

/// Parses and validates both variants of a `mountain_car` file.
pub fn parse(ctx: &EnvContext) -> Result<Variants<Params>, ConfigError> {
    Variants::BOTH.try_map(|v| parse_variant(ctx, v))
}

/// Neither context features nor landmarks: the classic car has one world.
impl crate::env::variants::WorldInfo for Params {}
