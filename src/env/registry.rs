//! Which simulator an environment file configures, and the dispatch from a
//! parsed file to a factory that builds both variants.

use crate::env::context::EnvContext;
use crate::env::{Env, Variant};
use crate::error::{ConfigError, Result};
use serde::{Deserialize, Serialize};

/// The simulators cadent ships (`env.kind` in an environment file).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EnvKind {
    /// Grid world: wood, factory, tools, home (paper §5).
    BlindCraftsman,
    /// Grid maze: key, chest/sword, shield, dragon (paper §5).
    DungeonQuest,
    /// rapier2d rover on hilly terrain collecting parts (paper §5).
    MountainCarCollection,
    /// rapier2d top-down robot in a warehouse (paper §5).
    WarehouseRobotics,
    /// Gymnasium MountainCar-v0, exactly.
    MountainCar,
}

impl EnvKind {
    pub const ALL: [EnvKind; 5] = [
        EnvKind::BlindCraftsman,
        EnvKind::DungeonQuest,
        EnvKind::MountainCarCollection,
        EnvKind::WarehouseRobotics,
        EnvKind::MountainCar,
    ];

    pub fn name(self) -> &'static str {
        match self {
            EnvKind::BlindCraftsman => "blind_craftsman",
            EnvKind::DungeonQuest => "dungeon_quest",
            EnvKind::MountainCarCollection => "mountain_car_collection",
            EnvKind::WarehouseRobotics => "warehouse_robotics",
            EnvKind::MountainCar => "mountain_car",
        }
    }
}

/// Builds environments of one validated file. Parsing (in [`parse`]) checks
/// every value of both variants, so `build` only fails on I/O-free
/// construction problems.
pub trait EnvFactory: Send + Sync {
    /// The label alphabet the environment emits (the DFA's Σ).
    fn labels(&self) -> Vec<String>;
    /// A fresh environment of one variant.
    fn build(&self, variant: Variant) -> Result<Box<dyn Env>>;
}

/// Parses and validates both variants of `ctx.file` for `kind`.
pub fn parse(kind: EnvKind, ctx: &EnvContext) -> Result<Box<dyn EnvFactory>, ConfigError> {
    use crate::env::*;
    Ok(match kind {
        EnvKind::BlindCraftsman => Box::new(blind_craftsman::parse(ctx)?),
        EnvKind::DungeonQuest => Box::new(dungeon_quest::parse(ctx)?),
        EnvKind::MountainCar => Box::new(mountain_car::parse(ctx)?),
        EnvKind::MountainCarCollection => Box::new(mountain_car_collection::parse(ctx)?),
        EnvKind::WarehouseRobotics => Box::new(warehouse_robotics::parse(ctx)?),
    })
}
