//! Dungeon Quest (paper §5, "20×20 gridworld").
//!
//! # Description
//!
//! A hero explores a maze-like dungeon with a strict quest: take the key,
//! open the chest with it to get the sword, pick up the shield, and only then
//! face the dragon. Facing the dragon without both sword and shield is fatal.
//! Efficient navigation fused with sequential task execution under logical
//! prerequisites.
//!
//! Map legend (besides `#` wall, `~` water, `.` floor, `S` start; see
//! [`super::map`]); each item appears exactly once:
//!
//! | char | tile |
//! |---|---|
//! | `K` | key |
//! | `C` | chest (holds the sword) |
//! | `P` | shield ("protection") |
//! | `D` | dragon |
//!
//! # Observation
//!
//! | index | meaning | min | max | unit |
//! |---|---|---|---|---|
//! | 0 | x, column from the left | 0 | width − 1 | cell |
//! | 1 | y, row from the bottom | 0 | height − 1 | cell |
//! | 2 | has the key | 0 | 1 | flag |
//! | 3 | has the sword (chest opened) | 0 | 1 | flag |
//! | 4 | has the shield | 0 | 1 | flag |
//!
//! Each item exists once, so "item still on the map" is the complement of the
//! matching flag. The key is kept after opening the chest; the sword implies
//! the key. The tabular index is `cell · 6 + (key + sword) · 2 + shield`, so
//! `n_states = reachable cells × 6`.
//!
//! # Actions
//!
//! `up, right, down, left, noop, interact` (see [`super::engine`]). Moving into
//! a wall leaves the hero in place; with probability `slip` a move goes in a
//! uniformly random direction instead. Tiles act only on `interact` (walking
//! over the dragon's tile is safe; challenging it is not):
//!
//! - key: taken if not yet held;
//! - chest: opened if the hero has the key and the chest is still closed,
//!   giving the sword; without the key nothing happens;
//! - shield: taken if not yet held;
//! - dragon: with sword and shield the dragon is slain (task complete);
//!   otherwise the hero dies (task failed).
//!
//! # Transition dynamics
//!
//! Deterministic when `slip = 0`. Labels: `key`, `chest` (only when it opens),
//! `shield`, `dragon` (every challenge, either outcome). At most one label
//! per step.
//!
//! # Reward
//!
//! `rewards.step` every step; `rewards.subgoal` for the key, the opened chest
//! and the shield; `rewards.completion` for slaying the dragon;
//! `rewards.failure` for dying.
//!
//! # Starting state
//!
//! The `S` tile with nothing held; with `random_start = true`, a uniformly
//! random floor cell drawn from the reset seed.
//!
//! # Episode end
//!
//! Terminated when the dragon is challenged (either outcome); truncated at
//! `max_steps`.
//!
//! # Arguments (keys of `[source]` / `[target]`)
//!
//! | key | meaning | range | default |
//! |---|---|---|---|
//! | `map` | built-in map name or path relative to the environment file | | required |
//! | `max_steps` | step limit | 1 ..= 10 000 000 | required |
//! | `slip` | probability a move goes in a random direction | [0, 1) | 0 |
//! | `random_start` | start on a random floor cell | bool | false |
//!
//! # Version history
//!
//! - v1: first version (cadent 0.1).

use super::engine::{flag, invalid_obs, Effects, Game, GridEnv, Outcome};
use super::map::{self, Tile, TileDef};
use crate::env::context::EnvContext;
use crate::env::{ObsDim, Variant};
use crate::error::{ConfigError, EnvError};
use serde::Deserialize;

/// Tile kind of the key.
pub const KEY: u8 = 1;
/// Tile kind of the chest.
pub const CHEST: u8 = 2;
/// Tile kind of the shield.
pub const SHIELD: u8 = 3;
/// Tile kind of the dragon.
pub const DRAGON: u8 = 4;

/// Map letters.
pub const LEGEND: &[TileDef] = &[
    TileDef {
        ch: 'K',
        kind: KEY,
        name: "key",
    },
    TileDef {
        ch: 'C',
        kind: CHEST,
        name: "chest",
    },
    TileDef {
        ch: 'P',
        kind: SHIELD,
        name: "shield",
    },
    TileDef {
        ch: 'D',
        kind: DRAGON,
        name: "dragon",
    },
];

/// The label alphabet, in id order.
pub const LABELS: &[&str] = &["key", "chest", "shield", "dragon"];
const L_KEY: usize = 0;
const L_CHEST: usize = 1;
const L_SHIELD: usize = 2;
const L_DRAGON: usize = 3;

/// `[source]` / `[target]` as written in the file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct VariantFile {
    map: String,
    max_steps: u64,
    #[serde(default)]
    slip: f64,
    #[serde(default)]
    random_start: bool,
}

/// What the hero holds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Inventory {
    pub key: bool,
    pub sword: bool,
    pub shield: bool,
}

/// The Dungeon Quest rules (they have no parameters).
#[derive(Clone, Copy, Debug, Default)]
pub struct DungeonQuest;

impl Game for DungeonQuest {
    type Inv = Inventory;

    fn labels(&self) -> &'static [&'static str] {
        LABELS
    }

    fn start(&self) -> Inventory {
        Inventory::default()
    }

    #[inline]
    fn interact(&self, tile: Tile, inv: &mut Inventory, fx: &mut Effects) {
        match tile.kind {
            KEY if !inv.key => {
                inv.key = true;
                fx.labels.push(L_KEY);
                fx.subgoals = 1;
            }
            CHEST if inv.key && !inv.sword => {
                inv.sword = true;
                fx.labels.push(L_CHEST);
                fx.subgoals = 1;
            }
            SHIELD if !inv.shield => {
                inv.shield = true;
                fx.labels.push(L_SHIELD);
                fx.subgoals = 1;
            }
            DRAGON => {
                fx.labels.push(L_DRAGON);
                fx.outcome = if inv.sword && inv.shield {
                    Outcome::Success
                } else {
                    Outcome::Failure
                };
            }
            _ => {}
        }
    }

    fn n_inv(&self) -> usize {
        6
    }

    #[inline]
    fn inv_code(&self, inv: &Inventory) -> usize {
        (inv.key as usize + inv.sword as usize) * 2 + inv.shield as usize
    }

    fn obs_dims(&self) -> Vec<ObsDim> {
        vec![
            ObsDim::new("key", 0.0, 1.0, "flag"),
            ObsDim::new("sword", 0.0, 1.0, "flag"),
            ObsDim::new("shield", 0.0, 1.0, "flag"),
        ]
    }

    #[inline]
    fn write_obs(&self, inv: &Inventory, out: &mut [f64]) {
        out[0] = inv.key as u8 as f64;
        out[1] = inv.sword as u8 as f64;
        out[2] = inv.shield as u8 as f64;
    }

    #[inline]
    fn code_from_obs(&self, o: &[f64]) -> Result<usize, EnvError> {
        let key = flag(o, 0, "key")?;
        let sword = flag(o, 1, "sword")?;
        let shield = flag(o, 2, "shield")?;
        if sword > key {
            return Err(invalid_obs("sword (held without the key)", o[1]));
        }
        Ok(((key + sword) * 2 + shield) as usize)
    }

    fn max_subgoals(&self) -> usize {
        3
    }

    fn can_fail(&self) -> bool {
        true
    }

    fn tile_name(&self, kind: u8) -> &'static str {
        LEGEND
            .iter()
            .find(|d| d.kind == kind)
            .map_or("item", |d| d.name)
    }

    fn size_note(&self) -> String {
        "4 items".to_string()
    }

    /// The three orders of {key → chest} and {shield}, then `dragon`.
    fn completing_words(&self) -> Vec<Vec<&'static str>> {
        let [k, c, s, d] = [L_KEY, L_CHEST, L_SHIELD, L_DRAGON].map(|i| LABELS[i]);
        vec![vec![k, c, s, d], vec![k, s, c, d], vec![s, k, c, d]]
    }

    /// `dragon` after every label word that lacks the sword or the shield.
    fn failing_words(&self) -> Vec<Vec<&'static str>> {
        let [k, c, s, d] = [L_KEY, L_CHEST, L_SHIELD, L_DRAGON].map(|i| LABELS[i]);
        vec![
            vec![d],
            vec![k, d],
            vec![s, d],
            vec![k, c, d],
            vec![k, s, d],
            vec![s, k, d],
        ]
    }
}

/// Parses and validates one variant of a Dungeon Quest file.
pub fn parse_variant(ctx: &EnvContext, v: Variant) -> Result<GridEnv<DungeonQuest>, ConfigError> {
    let f: VariantFile = ctx.variant(v)?;
    let c = ctx.checker(v);
    let settings = super::settings(&c, f.max_steps, f.slip, f.random_start)?;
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
    GridEnv::new(ctx, v, m, DungeonQuest, settings)
}
