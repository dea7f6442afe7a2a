//! The `[source]` / `[target]` tables of a `dungeon_quest` file: the raw
//! [`VariantFile`], validated (with its map) into a grid variant: the shared
//! grid [`Params`](crate::env::grid::Params) and the game's rules.

use super::env::{DungeonQuest, LEGEND};
use crate::env::context::EnvContext;
use crate::env::grid::{self, map, GridEnv};
use crate::env::variants::Variants;
use crate::env::Variant;
use crate::error::ConfigError;
use serde::Deserialize;

/// `[source]` / `[target]` as written in the file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantFile {
    /// Built-in map name or path relative to the environment file.
    pub map: String,
    /// Step limit.
    pub max_steps: u64,
    /// Probability that a move goes in a uniformly random direction.
    #[serde(default)]
    pub slip: f64,
    /// Start on a uniformly random floor cell instead of `S`.
    #[serde(default)]
    pub random_start: bool,
}

/// Parses and validates one variant of a Dungeon Quest file (map included).
pub fn parse_variant(ctx: &EnvContext, v: Variant) -> Result<GridEnv<DungeonQuest>, ConfigError> {
    let f: VariantFile = ctx.variant(v)?;
    let c = ctx.checker(v);
    let params = grid::params(&c, f.max_steps, f.slip, f.random_start)?;
    let key = c.key("map");
    let text = ctx.load_map(&f.map, &key)?;
    let m = map::parse(&text, &f.map, LEGEND, &ctx.label, &key)?;
    for d in LEGEND {
        let items: Vec<_> = m.items_of(d.kind).collect();
        match items.len() {
            1 => {}
            0 => {
                return Err(c.err(
                    "map",
                    format!(
                        "map `{}`: no {} `{}`; the map needs exactly one",
                        f.map, d.name, d.ch
                    ),
                ))
            }
            _ => {
                return Err(c.err(
                    "map",
                    format!(
                        "{}: a second {} `{}` (the first is at line {}, column {}); the map needs exactly one",
                        m.at(items[1].line, items[1].column),
                        d.name,
                        d.ch,
                        items[0].line,
                        items[0].column
                    ),
                ))
            }
        }
    }
    GridEnv::new(ctx, v, m, DungeonQuest, params)
}

/// Parses and validates both variants of a `dungeon_quest` file, and checks
/// its DFA against the rules.
pub fn parse(ctx: &EnvContext) -> Result<Variants<GridEnv<DungeonQuest>>, ConfigError> {
    grid::parse(ctx, parse_variant)
}
