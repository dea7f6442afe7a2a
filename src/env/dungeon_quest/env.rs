//! The Dungeon Quest rules the grid engine steps: tiles, inventory,
//! interaction, observation and inventory codes (see [`super`]).

use crate::env::grid::engine::{flag, invalid_obs, Effects, Game, Outcome};
use crate::env::grid::map::{Tile, TileDef};
use crate::env::ObsDim;
use crate::error::EnvError;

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

/// What the hero holds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Inventory {
    pub key: bool,
    pub sword: bool,
    pub shield: bool,
}

/// The Dungeon Quest rules: their one parameter is the observation
/// ([`crate::env::Observation`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct DungeonQuest {
    /// `observation = "task_blind"`: the tabular state is the cell alone
    /// (key, sword and shield are hidden), and every `interact` on an item
    /// tile emits the item's label, whatever the hero holds (see [`super`],
    /// "Task-blind variant").
    pub blind: bool,
}

impl Game for DungeonQuest {
    type Inv = Inventory;

    fn labels(&self) -> &'static [&'static str] {
        LABELS
    }

    fn start(&self) -> Inventory {
        Inventory::default()
    }

    /// An item acts once (the key, the shield; the chest with the key), and
    /// its label comes with the effect, or, task-blind, on every `interact`
    /// on its tile: the DFA's self-loops ignore a label that is no progress
    /// (a second `key`, `chest` without the key), so the automaton state, a
    /// function of the held items, is exactly the memory the hidden
    /// inventory needs.
    #[inline]
    fn interact(&self, tile: Tile, inv: &mut Inventory, fx: &mut Effects) {
        let (label, allowed, held) = match tile.kind {
            KEY => (L_KEY, true, &mut inv.key),
            CHEST => (L_CHEST, inv.key, &mut inv.sword),
            SHIELD => (L_SHIELD, true, &mut inv.shield),
            DRAGON => {
                fx.labels.push(L_DRAGON);
                fx.outcome = if inv.sword && inv.shield {
                    Outcome::Success
                } else {
                    Outcome::Failure
                };
                return;
            }
            _ => return,
        };
        let acts = allowed && !*held;
        if acts || self.blind {
            fx.labels.push(label);
        }
        if acts {
            *held = true;
            fx.subgoals = 1;
        }
    }

    fn n_inv(&self) -> usize {
        if self.blind {
            1
        } else {
            6
        }
    }

    #[inline]
    fn inv_code(&self, inv: &Inventory) -> usize {
        if self.blind {
            return 0;
        }
        (inv.key as usize + inv.sword as usize) * 2 + inv.shield as usize
    }

    fn obs_dims(&self) -> Vec<ObsDim> {
        if self.blind {
            return Vec::new();
        }
        vec![
            ObsDim::new("key", 0.0, 1.0, "flag"),
            ObsDim::new("sword", 0.0, 1.0, "flag"),
            ObsDim::new("shield", 0.0, 1.0, "flag"),
        ]
    }

    #[inline]
    fn write_obs(&self, inv: &Inventory, out: &mut [f64]) {
        if self.blind {
            return;
        }
        out[0] = inv.key as u8 as f64;
        out[1] = inv.sword as u8 as f64;
        out[2] = inv.shield as u8 as f64;
    }

    #[inline]
    fn code_from_obs(&self, o: &[f64]) -> Result<usize, EnvError> {
        if self.blind {
            return Ok(0);
        }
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
        if self.blind {
            "4 items, task-blind".to_string()
        } else {
            "4 items".to_string()
        }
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
