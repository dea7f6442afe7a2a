//! The `[source]` / `[target]` tables of a `blind_craftsman` file: the raw
//! [`VariantFile`], validated (with its map) into a grid variant: the shared
//! grid [`Params`](crate::env::grid::Params) and the game's rules.

use super::env::{
    BlindCraftsman, DEFAULT_CAPACITY, DEFAULT_QUOTA, FACTORY, HOME, LEGEND, MAX_CAPACITY, MAX_WOOD,
    WOOD,
};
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
    /// Wood pieces carried at once.
    #[serde(default = "default_capacity")]
    pub wood_capacity: u64,
    /// Tools needed before going home.
    #[serde(default = "default_quota")]
    pub tool_quota: u64,
    /// `"full"` or `"task_blind"` ([`crate::env::Observation`]).
    #[serde(default)]
    pub observation: Observation,
}

fn default_capacity() -> u64 {
    DEFAULT_CAPACITY
}

fn default_quota() -> u64 {
    DEFAULT_QUOTA
}

/// Parses and validates one variant of a Blind Craftsman file (map
/// included): the hand-made map, or the generated instance
/// `<variant>.instance` selects ([`super::generator`]), of the hand-made
/// map's size and wood count.
pub fn parse_variant(ctx: &EnvContext, v: Variant) -> Result<GridEnv<BlindCraftsman>, ConfigError> {
    let f: VariantFile = ctx.variant(v)?;
    let c = ctx.checker(v);
    let params = grid::params(&c, f.max_steps, f.slip, f.random_start)?;
    c.count("wood_capacity", f.wood_capacity, 1, MAX_CAPACITY)?;
    c.count("tool_quota", f.tool_quota, 1, MAX_WOOD as u64)?;
    check_blind_pair(ctx, v, &f)?;
    let key = c.key("map");
    let text = ctx.load_map(&f.map, &key)?;
    let g = generator::settings(ctx.generator, v, &ctx.label)?;
    let handmade = build(ctx, v, &f, &f.map, &text, params)?;
    let size = (handmade.map().width, handmade.map().height);
    generator::check_size(&g, ctx.generator, v, &ctx.label, size)?;
    let Some(id) = ctx.instance(v)? else {
        return Ok(handmade);
    };
    let n_wood = handmade.game().n_wood();
    let name = format!("{v} instance {id}");
    let title = format!(
        "Blind Craftsman, {name} (generated: {}x{}, a river, {n_wood} wood)",
        size.0, size.1
    );
    generate::generate(
        ctx,
        v,
        id,
        (g.seed, g.max_tries),
        |rng| generator::draw(rng, &g, size, n_wood, &title),
        |text| build(ctx, v, &f, &name, text, params),
    )
}

/// A task-blind variant replaces the file's automaton by the one of its
/// rules ([`super::env::task_blind_dfa`]), for both variants (one automaton
/// serves teacher and student): the other variant must then follow it too,
/// which a full variant does only with one piece carried at a time, and the
/// quota must be the same.
fn check_blind_pair(ctx: &EnvContext, v: Variant, f: &VariantFile) -> Result<(), ConfigError> {
    let w = match v {
        Variant::Source => Variant::Target,
        Variant::Target => Variant::Source,
    };
    let Ok(other) = ctx.variant::<VariantFile>(w) else {
        // The other variant's own parse reports its error.
        return Ok(());
    };
    if !f.observation.is_blind() && !other.observation.is_blind() {
        return Ok(());
    }
    let c = ctx.checker(v);
    if !f.observation.is_blind() && f.wood_capacity > 1 {
        return Err(c.err(
            "observation",
            format!(
                "is \"full\" with wood_capacity = {} while {w}.observation = \"task_blind\": a task-blind Blind Craftsman variant replaces the automaton by the task-blind one (one piece carried at a time), which both variants share and which this variant does not follow; set {v}.observation = \"task_blind\" too (or {v}.wood_capacity = 1)",
                f.wood_capacity
            ),
        ));
    }
    if f.tool_quota != other.tool_quota {
        return Err(c.err(
            "tool_quota",
            format!(
                "{} differs from {w}.tool_quota = {}: with a task-blind variant the automaton counts the tools, so both variants need the same quota",
                f.tool_quota, other.tool_quota
            ),
        ));
    }
    Ok(())
}

/// One variant from its map text (`name` in messages).
fn build(
    ctx: &EnvContext,
    v: Variant,
    f: &VariantFile,
    name: &str,
    text: &str,
    params: grid::Params,
) -> Result<GridEnv<BlindCraftsman>, ConfigError> {
    let c = ctx.checker(v);
    let key = c.key("map");
    let m = map::parse(text, name, LEGEND, &ctx.label, &key)?;
    let one = |kind: u8, what: &str, ch: char| -> Result<(), ConfigError> {
        let items: Vec<_> = m.items_of(kind).collect();
        match items.len() {
            1 => Ok(()),
            0 => Err(c.err(
                "map",
                format!("map `{name}`: no {what} `{ch}`; the map needs exactly one"),
            )),
            _ => Err(c.err(
                "map",
                format!(
                    "map `{name}`: line {}, column {}: a second {what} `{ch}` (the first is at line {}, column {}); the map needs exactly one",
                    items[1].line, items[1].column, items[0].line, items[0].column
                ),
            )),
        }
    };
    one(FACTORY, "factory", 'F')?;
    one(HOME, "home", 'H')?;
    let n_wood = m.count(WOOD);
    if n_wood > MAX_WOOD {
        let w = m.items_of(WOOD).nth(MAX_WOOD).expect("counted");
        return Err(c.err(
            "map",
            format!(
                "{}: wood tile number {} `W`; a map holds at most {MAX_WOOD} wood tiles (each is an observation flag and doubles the inventory states)",
                m.at(w.line, w.column),
                MAX_WOOD + 1
            ),
        ));
    }
    if (n_wood as u64) < f.tool_quota {
        return Err(c.err(
            "tool_quota",
            format!(
                "{} is more than the {n_wood} wood tiles on map `{name}`: the quota could never be met (allowed: 1 ..= {n_wood})",
                f.tool_quota
            ),
        ));
    }
    let game = if f.observation.is_blind() {
        BlindCraftsman::task_blind(n_wood, f.tool_quota as u8)
    } else {
        BlindCraftsman::new(n_wood, f.wood_capacity as u8, f.tool_quota as u8)
    };
    GridEnv::new(ctx, v, m, game, params)
}

/// Parses and validates both variants of a `blind_craftsman` file, and checks
/// its DFA against the rules.
pub fn parse(ctx: &EnvContext) -> Result<Variants<GridEnv<BlindCraftsman>>, ConfigError> {
    grid::parse(ctx, parse_variant)
}
