//! The `[source]` / `[target]` tables of a `dungeon_quest` file: the raw
//! [`VariantFile`], validated (with its map) into a grid variant: the shared
//! grid [`Params`](crate::env::grid::Params) and the game's rules.

use super::env::{DungeonQuest, LEGEND};
use super::generator;
use crate::env::context::EnvContext;
use crate::env::generate::grid as generate;
use crate::env::grid::{self, map, GridEnv};
use crate::env::variants::Variants;
use crate::env::{Observation, Variant};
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
    /// `"full"` or `"task_blind"` ([`crate::env::Observation`]).
    #[serde(default)]
    pub observation: Observation,
}

/// Parses and validates one variant of a Dungeon Quest file (map included):
/// the hand-made map, or the generated instance `<variant>.instance` selects
/// ([`super::generator`]), a maze of the hand-made map's size.
pub fn parse_variant(ctx: &EnvContext, v: Variant) -> Result<GridEnv<DungeonQuest>, ConfigError> {
    let f: VariantFile = ctx.variant(v)?;
    let c = ctx.checker(v);
    let params = grid::params(&c, f.max_steps, f.slip, f.random_start)?;
    let key = c.key("map");
    let text = ctx.load_map(&f.map, &key)?;
    let g = generator::settings(ctx.generator, v, &ctx.label)?;
    let game = DungeonQuest {
        blind: f.observation.is_blind(),
    };
    let handmade = build(ctx, v, &f.map, &text, params, game)?;
    let Some(id) = ctx.instance(v)? else {
        return Ok(handmade);
    };
    let (w, h) = (handmade.map().width, handmade.map().height);
    let name = format!("{v} instance {id}");
    let title = format!("Dungeon Quest, {name} (generated: {w}x{h} maze)");
    generate::generate(
        ctx,
        v,
        id,
        (g.seed, g.max_tries),
        |rng| Ok(generator::draw(rng, &g, w, h, &title)),
        |text| build(ctx, v, &name, text, params, game),
    )
}

/// One variant from its map text (`name` in messages).
fn build(
    ctx: &EnvContext,
    v: Variant,
    name: &str,
    text: &str,
    params: grid::Params,
    game: DungeonQuest,
) -> Result<GridEnv<DungeonQuest>, ConfigError> {
    let c = ctx.checker(v);
    let key = c.key("map");
    let m = map::parse(text, name, LEGEND, &ctx.label, &key)?;
    for d in LEGEND {
        let items: Vec<_> = m.items_of(d.kind).collect();
        match items.len() {
            1 => {}
            0 => {
                return Err(c.err(
                    "map",
                    format!(
                        "map `{name}`: no {} `{}`; the map needs exactly one",
                        d.name, d.ch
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
    GridEnv::new(ctx, v, m, game, params)
}

/// Parses and validates both variants of a `dungeon_quest` file, and checks
/// its DFA against the rules.
pub fn parse(ctx: &EnvContext) -> Result<Variants<GridEnv<DungeonQuest>>, ConfigError> {
    grid::parse(ctx, parse_variant)
}
