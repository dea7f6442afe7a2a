//! Blind Craftsman (paper §5, "25×25 gridworld").
//!
//! # Description
//!
//! The agent gathers wood scattered over a map cut by a river, carries it to
//! the factory to craft tools, and repeats until it holds the tool quota; it
//! then returns home. Wood capacity is small, so the quota takes several
//! trips: a long-horizon exploration and planning problem with loops in the
//! subgoal structure.
//!
//! Map legend (besides `#` wall, `~` water, `.` floor, `S` start; see
//! [`super::map`]):
//!
//! | char | tile |
//! |---|---|
//! | `W` | wood (several; consumed when picked up) |
//! | `F` | factory (exactly one) |
//! | `H` | home (exactly one) |
//!
//! # Observation
//!
//! `4 + n_wood` numbers (`n_wood` = wood tiles on the map, at most 12):
//!
//! | index | meaning | min | max | unit |
//! |---|---|---|---|---|
//! | 0 | x, column from the left | 0 | width − 1 | cell |
//! | 1 | y, row from the bottom | 0 | height − 1 | cell |
//! | 2 | wood carried | 0 | min(wood_capacity, tool_quota) | pieces |
//! | 3 | tools crafted | 0 | tool_quota | tools |
//! | 4 + i | wood tile `i` still on the map (tiles numbered in reading order of the map file) | 0 | 1 | flag |
//!
//! The tabular index is `cell · n_inv + code(remaining wood, tools)`: carried
//! wood is implied (`carried = wood picked − tools`), and only combinations the
//! rules can produce are numbered (wood picked ≤ tool_quota, carried ≤
//! wood_capacity), so `n_states = reachable cells × n_inv` with, e.g.,
//! n_inv = 71 for 5 wood, quota 3, capacity 2.
//!
//! # Actions
//!
//! `up, right, down, left, noop, interact` (see [`super::engine`]). Moving into
//! a wall or water leaves the agent in place; with probability `slip` a move
//! goes in a uniformly random direction instead. Tiles act only on
//! `interact`:
//!
//! - on wood still on the map: picks it up if the agent carries fewer than
//!   `wood_capacity` pieces **and** `carried + tools < tool_quota` (wood beyond
//!   what the quota needs is left where it is, so every pickup is progress);
//! - on the factory: crafts one tool from each piece carried (never more than
//!   the quota needs, which the pickup rule already guarantees);
//! - on home with `tool_quota` tools: the task is complete. Without the quota
//!   nothing happens.
//!
//! # Transition dynamics
//!
//! Deterministic when `slip = 0`. Labels, in the order reported: `wood` (one
//! piece picked up), `factory` **once per tool crafted** (carrying 2 wood
//! gives `[factory, factory]`), `home` (only when the quota is met). At most
//! one tile acts per step.
//!
//! # Reward
//!
//! `rewards.step` every step; `rewards.subgoal` per wood piece picked up and
//! per tool crafted (so `2 · tool_quota` subgoals per episode);
//! `rewards.completion` at home with the quota. No failure state.
//!
//! # Starting state
//!
//! The `S` tile with nothing carried, no tools and all wood on the map; with
//! `random_start = true`, a uniformly random floor cell drawn from the reset
//! seed.
//!
//! # Episode end
//!
//! Terminated at home with the quota; truncated at `max_steps`.
//!
//! # Arguments (keys of `[source]` / `[target]`)
//!
//! | key | meaning | range | default |
//! |---|---|---|---|
//! | `map` | built-in map name or path relative to the environment file | | required |
//! | `max_steps` | step limit | 1 ..= 10 000 000 | required |
//! | `slip` | probability a move goes in a random direction | [0, 1) | 0 |
//! | `random_start` | start on a random floor cell | bool | false |
//! | `wood_capacity` | wood pieces carried at once | 1 ..= 8 | 2 |
//! | `tool_quota` | tools needed before going home | 1 ..= wood on the map | 3 |
//!
//! # Version history
//!
//! - v1: first version (cadent 0.1).

use super::engine::{int_in, invalid_obs, Effects, Game, GridEnv, Outcome};
use super::map::{self, Tile, TileDef};
use crate::env::context::EnvContext;
use crate::env::{ObsDim, Variant, MAX_LABELS};
use crate::error::{ConfigError, EnvError};
use serde::Deserialize;
use std::sync::Arc;

/// Tile kind of wood.
pub const WOOD: u8 = 1;
/// Tile kind of the factory.
pub const FACTORY: u8 = 2;
/// Tile kind of home.
pub const HOME: u8 = 3;

/// Map letters.
pub const LEGEND: &[TileDef] = &[
    TileDef {
        ch: 'W',
        kind: WOOD,
        name: "wood",
    },
    TileDef {
        ch: 'F',
        kind: FACTORY,
        name: "factory",
    },
    TileDef {
        ch: 'H',
        kind: HOME,
        name: "home",
    },
];

/// The label alphabet, in id order.
pub const LABELS: &[&str] = &["wood", "factory", "home"];
const L_WOOD: usize = 0;
const L_FACTORY: usize = 1;
const L_HOME: usize = 2;

/// Most wood tiles a map may hold (observation capacity: 4 + 12 = 16).
pub const MAX_WOOD: usize = 12;
/// Default `wood_capacity` (SPEC §3).
pub const DEFAULT_CAPACITY: u64 = 2;
/// Default `tool_quota` (SPEC §3).
pub const DEFAULT_QUOTA: u64 = 3;
/// Largest `wood_capacity`: one step reports one `factory` label per tool.
pub const MAX_CAPACITY: u64 = MAX_LABELS as u64;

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
    #[serde(default = "default_capacity")]
    wood_capacity: u64,
    #[serde(default = "default_quota")]
    tool_quota: u64,
}

fn default_capacity() -> u64 {
    DEFAULT_CAPACITY
}

fn default_quota() -> u64 {
    DEFAULT_QUOTA
}

/// Carried wood, tools and which wood remains.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Inventory {
    /// Wood pieces carried.
    pub carried: u8,
    /// Tools crafted.
    pub tools: u8,
    /// Bit `i` set: wood tile `i` is still on the map.
    pub remaining: u16,
}

/// The Blind Craftsman rules for one map.
#[derive(Clone, Debug)]
pub struct BlindCraftsman {
    n_wood: usize,
    capacity: u8,
    quota: u8,
    /// `codes[(remaining · (quota + 1) + tools) · (carry_max + 1) + carried]`:
    /// the inventory code, or `u32::MAX` for combinations the rules cannot
    /// produce (one lookup both numbers and validates an observation).
    codes: Arc<[u32]>,
    /// `min(capacity, quota)`, the most wood ever carried.
    carry_max: u8,
    n_inv: usize,
}

impl BlindCraftsman {
    /// Rules for a map with `n_wood` wood tiles (`1 <= quota <= n_wood <= 12`,
    /// `1 <= capacity <= 8`; checked by the parser).
    pub fn new(n_wood: usize, capacity: u8, quota: u8) -> Self {
        assert!(n_wood <= MAX_WOOD && quota as usize <= n_wood && capacity >= 1 && quota >= 1);
        let carry_max = capacity.min(quota);
        let (q, c) = (quota as usize + 1, carry_max as usize + 1);
        let mut codes = vec![u32::MAX; (1 << n_wood) * q * c];
        let mut n = 0u32;
        for remaining in 0..(1usize << n_wood) {
            let picked = n_wood - remaining.count_ones() as usize;
            for tools in 0..=quota as usize {
                if picked <= quota as usize
                    && tools <= picked
                    && picked - tools <= carry_max as usize
                {
                    codes[(remaining * q + tools) * c + picked - tools] = n;
                    n += 1;
                }
            }
        }
        BlindCraftsman {
            n_wood,
            capacity,
            quota,
            codes: codes.into(),
            carry_max,
            n_inv: n as usize,
        }
    }

    pub fn n_wood(&self) -> usize {
        self.n_wood
    }

    pub fn capacity(&self) -> u8 {
        self.capacity
    }

    pub fn quota(&self) -> u8 {
        self.quota
    }

    /// The table entry of a combination (`u32::MAX`: impossible).
    #[inline(always)]
    fn code(&self, remaining: usize, tools: usize, carried: usize) -> u32 {
        let (q, c) = (self.quota as usize + 1, self.carry_max as usize + 1);
        self.codes[(remaining * q + tools) * c + carried]
    }

    fn all_wood(&self) -> u16 {
        ((1u32 << self.n_wood) - 1) as u16
    }
}

impl Game for BlindCraftsman {
    type Inv = Inventory;

    fn labels(&self) -> &'static [&'static str] {
        LABELS
    }

    fn start(&self) -> Inventory {
        Inventory {
            carried: 0,
            tools: 0,
            remaining: self.all_wood(),
        }
    }

    #[inline]
    fn interact(&self, tile: Tile, inv: &mut Inventory, fx: &mut Effects) {
        match tile.kind {
            WOOD => {
                let bit = 1u16 << tile.index;
                if inv.remaining & bit != 0
                    && inv.carried < self.capacity
                    && inv.carried + inv.tools < self.quota
                {
                    inv.remaining &= !bit;
                    inv.carried += 1;
                    fx.labels.push(L_WOOD);
                    fx.subgoals = 1;
                }
            }
            FACTORY => {
                let made = inv.carried.min(self.quota - inv.tools);
                for _ in 0..made {
                    fx.labels.push(L_FACTORY);
                }
                inv.carried -= made;
                inv.tools += made;
                fx.subgoals = made as u32;
            }
            HOME if inv.tools >= self.quota => {
                fx.labels.push(L_HOME);
                fx.outcome = Outcome::Success;
            }
            _ => {}
        }
    }

    fn n_inv(&self) -> usize {
        self.n_inv
    }

    #[inline]
    fn inv_code(&self, inv: &Inventory) -> usize {
        self.code(
            inv.remaining as usize,
            inv.tools as usize,
            inv.carried as usize,
        ) as usize
    }

    fn obs_dims(&self) -> Vec<ObsDim> {
        let mut d = vec![
            ObsDim::new("carried", 0.0, self.carry_max as f64, "pieces"),
            ObsDim::new("tools", 0.0, self.quota as f64, "tools"),
        ];
        for i in 0..self.n_wood {
            d.push(ObsDim::new(&format!("wood_{i}"), 0.0, 1.0, "flag"));
        }
        d
    }

    #[inline]
    fn write_obs(&self, inv: &Inventory, out: &mut [f64]) {
        out[0] = inv.carried as f64;
        out[1] = inv.tools as f64;
        for (i, o) in out[2..].iter_mut().enumerate() {
            *o = ((inv.remaining >> i) & 1) as f64;
        }
    }

    #[inline]
    fn code_from_obs(&self, o: &[f64]) -> Result<usize, EnvError> {
        let carried = int_in(o, 0, self.carry_max as u64, "carried")?;
        let tools = int_in(o, 1, self.quota as u64, "tools")?;
        // Branch-free over the flags; one test at the end.
        let mut remaining = 0usize;
        let mut bad = false;
        for (i, &v) in o[2..2 + self.n_wood].iter().enumerate() {
            remaining |= ((v == 1.0) as usize) << i;
            bad |= (v != 0.0) & (v != 1.0);
        }
        if bad {
            let v = o[2..2 + self.n_wood]
                .iter()
                .copied()
                .find(|&v| v != 0.0 && v != 1.0)
                .unwrap_or(f64::NAN);
            return Err(invalid_obs("wood flag", v));
        }
        let code = self.code(remaining, tools as usize, carried as usize);
        if code == u32::MAX {
            return Err(invalid_obs(
                "carried, tools, wood flags (inconsistent)",
                carried as f64,
            ));
        }
        Ok(code as usize)
    }

    fn max_subgoals(&self) -> usize {
        2 * self.quota as usize
    }

    fn can_fail(&self) -> bool {
        false
    }

    fn tile_name(&self, kind: u8) -> &'static str {
        LEGEND
            .iter()
            .find(|d| d.kind == kind)
            .map_or("item", |d| d.name)
    }

    fn size_note(&self) -> String {
        format!("{} wood", self.n_wood)
    }

    /// Every schedule of trips: wood×k then factory×k for trip sizes
    /// `1 <= k <= capacity` summing to the quota, then `home`.
    fn completing_words(&self) -> Vec<Vec<&'static str>> {
        fn rec(
            left: usize,
            cap: usize,
            cur: &mut Vec<&'static str>,
            out: &mut Vec<Vec<&'static str>>,
        ) {
            if left == 0 {
                let mut w = cur.clone();
                w.push(LABELS[L_HOME]);
                out.push(w);
                return;
            }
            for k in 1..=cap.min(left) {
                let n = cur.len();
                cur.extend(std::iter::repeat_n(LABELS[L_WOOD], k));
                cur.extend(std::iter::repeat_n(LABELS[L_FACTORY], k));
                rec(left - k, cap, cur, out);
                cur.truncate(n);
            }
        }
        let mut out = Vec::new();
        rec(
            self.quota as usize,
            self.capacity as usize,
            &mut Vec::new(),
            &mut out,
        );
        out
    }

    fn failing_words(&self) -> Vec<Vec<&'static str>> {
        Vec::new()
    }
}

/// Parses and validates one variant of a Blind Craftsman file.
pub fn parse_variant(ctx: &EnvContext, v: Variant) -> Result<GridEnv<BlindCraftsman>, ConfigError> {
    let f: VariantFile = ctx.variant(v)?;
    let c = ctx.checker(v);
    let settings = super::settings(&c, f.max_steps, f.slip, f.random_start)?;
    c.count("wood_capacity", f.wood_capacity, 1, MAX_CAPACITY)?;
    c.count("tool_quota", f.tool_quota, 1, MAX_WOOD as u64)?;
    let key = c.key("map");
    let text = ctx.load_map(&f.map, &key)?;
    let m = map::parse(&text, &f.map, LEGEND, &ctx.label, &key)?;
    let one = |kind: u8, what: &str, ch: char| -> Result<(), ConfigError> {
        let items: Vec<_> = m.items_of(kind).collect();
        match items.len() {
            1 => Ok(()),
            0 => Err(c.err(
                "map",
                format!("map `{}`: no {what} `{ch}`; the map needs exactly one", f.map),
            )),
            _ => Err(c.err(
                "map",
                format!(
                    "map `{}`: line {}, column {}: a second {what} `{ch}` (the first is at line {}, column {}); the map needs exactly one",
                    f.map, items[1].line, items[1].column, items[0].line, items[0].column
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
                "{} is more than the {n_wood} wood tiles on map `{}`: the quota could never be met (allowed: 1 ..= {n_wood})",
                f.tool_quota, f.map
            ),
        ));
    }
    let game = BlindCraftsman::new(n_wood, f.wood_capacity as u8, f.tool_quota as u8);
    GridEnv::new(ctx, v, m, game, settings)
}
