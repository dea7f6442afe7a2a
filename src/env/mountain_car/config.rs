//! The `[source]` / `[target]` tables of a `mountain_car` file: the raw
//! [`VariantFile`], validated into [`Params`].

use super::env::{obs_dims, FORCE, GRAVITY};
use crate::discretize::{Discretizer, DiscretizerSpec};
use crate::env::context::{EnvContext, Rewards};
use crate::env::variants::Variants;
use crate::env::Variant;
use crate::error::ConfigError;
use serde::Deserialize;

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

/// Parses and validates one variant.
pub fn parse_variant(ctx: &EnvContext, v: Variant) -> Result<Params, ConfigError> {
    let f: VariantFile = ctx.variant(v)?;
    let c = ctx.checker(v);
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
