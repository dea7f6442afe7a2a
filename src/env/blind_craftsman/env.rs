//! The Blind Craftsman rules the grid engine steps: tiles, inventory,
//! interaction, observation and inventory codes (see [`super`]).

use crate::env::grid::engine::{int_in, invalid_obs, Effects, Game, Outcome};
use crate::env::grid::map::{Tile, TileDef};
use crate::env::{ObsDim, MAX_LABELS};
use crate::error::EnvError;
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
/// Default `wood_capacity`: with the default quota, at least two trips.
pub const DEFAULT_CAPACITY: u64 = 2;
/// Default `tool_quota`.
pub const DEFAULT_QUOTA: u64 = 3;
/// Largest `wood_capacity`: one step reports one `factory` label per tool.
pub const MAX_CAPACITY: u64 = MAX_LABELS as u64;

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
    /// `observation = "task_blind"` (see [`super`], "Task-blind variant"):
    /// the tabular state is the cell alone, wood is never used up, one piece
    /// is carried at a time, and every `interact` on wood, the factory or
    /// home emits its label.
    blind: bool,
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
            blind: false,
        }
    }

    /// The task-blind rules for a map with `n_wood` wood tiles: capacity 1
    /// whatever `wood_capacity` says (so the automaton's "carrying wood"
    /// states say exactly what is carried), wood tiles never used up, and
    /// a tabular state that is the cell alone ([`super`], "Task-blind variant").
    pub fn task_blind(n_wood: usize, quota: u8) -> Self {
        let mut g = BlindCraftsman::new(n_wood, 1, quota);
        g.blind = true;
        g.n_inv = 1;
        g
    }

    /// Whether these are the task-blind rules.
    pub fn is_blind(&self) -> bool {
        self.blind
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
        if self.blind {
            return self.blind_interact(tile, inv, fx);
        }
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
        if self.blind {
            return 0;
        }
        self.code(
            inv.remaining as usize,
            inv.tools as usize,
            inv.carried as usize,
        ) as usize
    }

    fn obs_dims(&self) -> Vec<ObsDim> {
        if self.blind {
            return Vec::new();
        }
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
        if self.blind {
            return;
        }
        out[0] = inv.carried as f64;
        out[1] = inv.tools as f64;
        for (i, o) in out[2..].iter_mut().enumerate() {
            *o = ((inv.remaining >> i) & 1) as f64;
        }
    }

    #[inline]
    fn code_from_obs(&self, o: &[f64]) -> Result<usize, EnvError> {
        if self.blind {
            return Ok(0);
        }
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
        if self.blind {
            format!("{} wood, task-blind", self.n_wood)
        } else {
            format!("{} wood", self.n_wood)
        }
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

    fn task_dfa(&self) -> Option<crate::dfa::DfaSpec> {
        self.blind.then(|| task_blind_dfa(self.quota))
    }
}

impl BlindCraftsman {
    /// `interact` of the task-blind rules: the tile's label on every
    /// `interact`, the effect only when the rules allow it: a piece of wood
    /// when nothing is carried and the quota still needs one (the tile stays),
    /// a tool from the carried piece, completion with the quota.
    #[inline]
    fn blind_interact(&self, tile: Tile, inv: &mut Inventory, fx: &mut Effects) {
        match tile.kind {
            WOOD => {
                fx.labels.push(L_WOOD);
                if inv.carried == 0 && inv.tools < self.quota {
                    inv.carried = 1;
                    fx.subgoals = 1;
                }
            }
            FACTORY => {
                fx.labels.push(L_FACTORY);
                if inv.carried == 1 {
                    inv.carried = 0;
                    inv.tools += 1;
                    fx.subgoals = 1;
                }
            }
            HOME => {
                fx.labels.push(L_HOME);
                if inv.tools >= self.quota {
                    fx.outcome = Outcome::Success;
                }
            }
            _ => {}
        }
    }
}

/// The automaton of the task-blind variant with quota `quota`: `tK` = K
/// tools, `tKw` = K tools and one piece carried, `done` (accepting);
/// `tK -wood-> tKw` (K < quota), `tKw -factory-> t(K+1)`, `t<quota>
/// -home-> done`, every other label a self-loop. For quota 3 it has the
/// built-in `[dfa]`'s states in its order, without the moves `tK
/// -factory-> t(K+1)` that only a second carried piece makes. Its state is
/// a function of the hidden inventory and back (carried, tools), so
/// `(cell, q)` is Markov.
pub fn task_blind_dfa(quota: u8) -> crate::dfa::DfaSpec {
    use crate::dfa::TransitionSpec;
    let mut states = Vec::new();
    let mut transitions = Vec::new();
    let t = |from: String, label: &str, to: String| TransitionSpec {
        from,
        label: label.to_string(),
        to,
    };
    for k in 0..quota {
        states.push(format!("t{k}"));
        states.push(format!("t{k}w"));
        transitions.push(t(format!("t{k}"), LABELS[L_WOOD], format!("t{k}w")));
        transitions.push(t(
            format!("t{k}w"),
            LABELS[L_FACTORY],
            format!("t{}", k + 1),
        ));
    }
    states.push(format!("t{quota}"));
    states.push("done".to_string());
    transitions.push(t(format!("t{quota}"), LABELS[L_HOME], "done".to_string()));
    crate::dfa::DfaSpec {
        states,
        initial: "t0".to_string(),
        accepting: vec!["done".to_string()],
        rejecting: Vec::new(),
        transitions,
    }
}
