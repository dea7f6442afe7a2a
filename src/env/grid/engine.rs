//! The grid engine: movement, slip, interaction, rewards, step limit and the
//! tabular index, generic over a [`Game`] (the tile rules and inventory).
//!
//! One step (validated action first, then):
//!
//! 1. `up, right, down, left` (actions 0–3): with probability `slip` the
//!    direction is replaced by one drawn uniformly from the four (it may be the
//!    same one); the agent then moves one cell, or stays in place if the
//!    target is a wall, water or outside the map. Only movement actions draw
//!    from the environment's random generator.
//! 2. `noop` (action 4): nothing happens.
//! 3. `interact` (action 5): the game acts on the tile the agent stands on
//!    (pick up, craft, open, fight...). Stepping onto a tile never triggers it.
//!
//! The reward of a step is `rewards.step + rewards.subgoal · (subgoals reached
//! in this step) + rewards.completion (if the task was completed) +
//! rewards.failure (if it failed)`; completion and failure terminate. The step
//! that reaches `max_steps` is truncated unless it terminated.
//!
//! The tabular index is `cell · n_inv + inventory code`, where `cell` numbers
//! the reachable passable cells (see [`super::map`]) and the game numbers only
//! the inventory/remaining-item combinations its rules can produce, so every
//! index in `0..n_states` is a reachable state and vice versa.

use super::map::{Map, Tile};
use crate::env::context::{Ending, EnvContext, Rewards};
use crate::env::{Env, EnvSpec, IndexedStep, Labels, Obs, ObsDim, Scene, Step, Variant, MAX_OBS};
// `Obs`'s fields are `pub(crate)` (crate::spaces): the engine writes them in
// place (see `GridEnv::obs`).
use crate::error::{ConfigError, EnvError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// Action names, in action order (shared by both grid games).
pub const ACTIONS: [&str; 6] = ["up", "right", "down", "left", "noop", "interact"];
/// Index of `noop`.
pub const NOOP: usize = 4;
/// Index of `interact`.
pub const INTERACT: usize = 5;
/// Largest tabular state count a grid variant may have: dense Q-tables are
/// `n_states × |Q| × |A|` f64 values, so with the 8-state DFAs and 6 actions
/// this is already ~1.5 GB per table (the built-in targets have ~34 k).
pub const MAX_STATES: usize = 4_000_000;

/// How an interaction ended the episode, if it did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Outcome {
    #[default]
    Continue,
    /// Task complete: `rewards.completion`, terminated.
    Success,
    /// Task failed: `rewards.failure`, terminated.
    Failure,
}

/// What an interaction did: labels (in the order reported to the DFA),
/// subgoals reached, and whether it ended the episode.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Effects {
    pub labels: Labels,
    pub subgoals: u32,
    pub outcome: Outcome,
}

/// The rules of one grid game: what `interact` does on each tile, the
/// inventory, and how the inventory appears in the observation and index.
pub trait Game: Clone + Send + Sync + 'static {
    /// Inventory and remaining-item state (everything Markov besides position).
    type Inv: Copy + PartialEq + std::fmt::Debug + Send + Sync;
    /// The label alphabet, in label-id order.
    fn labels(&self) -> &'static [&'static str];
    /// Inventory at the start of an episode.
    fn start(&self) -> Self::Inv;
    /// `interact` on an item tile (`tile.kind >= 1`).
    fn interact(&self, tile: Tile, inv: &mut Self::Inv, fx: &mut Effects);
    /// Number of inventory codes.
    fn n_inv(&self) -> usize;
    /// The code of an inventory, in `0..n_inv()`.
    fn inv_code(&self, inv: &Self::Inv) -> usize;
    /// Observation components after `x, y`.
    fn obs_dims(&self) -> Vec<ObsDim>;
    /// Writes the inventory components (as many as [`Game::obs_dims`]).
    fn write_obs(&self, inv: &Self::Inv, out: &mut [f64]);
    /// The inventory code of the components after `x, y`; an error if they
    /// are not a state the rules can produce.
    fn code_from_obs(&self, obs: &[f64]) -> Result<usize, EnvError>;
    /// Most subgoal rewards one episode can collect.
    fn max_subgoals(&self) -> usize;
    /// Whether some interaction can fail the task.
    fn can_fail(&self) -> bool;
    /// Marker name of a tile kind (for `scene`).
    fn tile_name(&self, kind: u8) -> &'static str;
    /// Extra words for [`EnvSpec::size`] (after `WxH grid, `), e.g. `5 wood`.
    fn size_note(&self) -> String;
    /// Every label word (ignoring steps without labels) with which an episode
    /// can complete the task; the DFA must accept each and no proper prefix.
    fn completing_words(&self) -> Vec<Vec<&'static str>>;
    /// Every label word with which an episode can fail; the DFA must not
    /// accept them (and must reject them if it has rejecting states).
    fn failing_words(&self) -> Vec<Vec<&'static str>>;
    /// The automaton these rules need instead of the file's `[dfa]`, if any
    /// (Blind Craftsman's task-blind rules, [`crate::env::blind_craftsman`]).
    fn task_dfa(&self) -> Option<crate::dfa::DfaSpec> {
        None
    }
}

/// The validated variant settings every grid game shares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Step limit.
    pub max_steps: usize,
    /// Probability that a movement action is replaced by a random direction, in [0, 1).
    pub slip: f64,
    /// Start on a uniformly random floor cell instead of `S`.
    pub random_start: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    NotReset,
    Running,
    Over,
}

/// A grid-world environment: one map, one game, one variant's settings ([`Params`]).
///
/// Cloning is cheap (the map and spec are shared) and copies the whole
/// dynamic state, including the random generator, so a clone continues
/// exactly as the original would (useful for search and tests).
#[derive(Clone, Debug)]
pub struct GridEnv<G: Game> {
    spec: Arc<EnvSpec>,
    map: Arc<Map>,
    game: G,
    rewards: Rewards,
    params: Params,
    n_inv: usize,
    /// Cell id → `[x, y]` as observation values.
    xy: Arc<[[f64; 2]]>,
    rng: ChaCha8Rng,
    cell: u32,
    inv: G::Inv,
    /// The inventory part of the current observation (`x, y` are filled in
    /// by [`GridEnv::output_obs`]); an interaction rewrites it in place.
    obs: Obs,
    steps: usize,
    phase: Phase,
}

impl<G: Game> GridEnv<G> {
    /// Builds one variant of the file in `ctx`. Errors (the state space is too
    /// large for the tables) name the variant's `map` key.
    pub fn new(
        ctx: &EnvContext,
        variant: Variant,
        map: Map,
        game: G,
        params: Params,
    ) -> Result<Self, ConfigError> {
        let (name, rewards, file) = (&ctx.name, ctx.rewards, &ctx.label);
        let key = format!("{variant}.map");
        let n_inv = game.n_inv();
        let n_states = map.n_cells().saturating_mul(n_inv);
        if n_states > MAX_STATES {
            return Err(ConfigError::new(
                file,
                &key,
                format!(
                    "map `{}` gives {} cells x {n_inv} inventory states = {n_states} tabular states; at most {MAX_STATES} are allowed (use a smaller map or fewer items)",
                    map.name,
                    map.n_cells()
                ),
            ));
        }
        if 2 + game.obs_dims().len() > MAX_OBS {
            return Err(ConfigError::new(
                file,
                &key,
                format!(
                    "the observation would have {} components; at most {MAX_OBS}",
                    2 + game.obs_dims().len()
                ),
            ));
        }
        let mut obs = vec![
            ObsDim::new("x", 0.0, (map.width - 1) as f64, "cell"),
            ObsDim::new("y", 0.0, (map.height - 1) as f64, "cell"),
        ];
        obs.extend(game.obs_dims());
        // One outcome ends an episode: completion, or failure if the game has it.
        let ending = if game.can_fail() {
            Ending::CompletionOrFailure
        } else {
            Ending::Completion
        };
        let return_bounds =
            rewards.return_bounds(params.max_steps, game.max_subgoals(), ending, ending);
        let spec = EnvSpec {
            name: name.to_string(),
            variant,
            actions: ACTIONS.iter().map(|s| s.to_string()).collect(),
            labels: game.labels().iter().map(|s| s.to_string()).collect(),
            obs,
            n_states,
            max_steps: params.max_steps,
            random_start: params.random_start && map.floor_cells.len() > 1,
            return_bounds,
            size: format!("{}x{} grid, {}", map.width, map.height, game.size_note()),
        };
        let inv = game.start();
        let xy = map
            .coords
            .iter()
            .map(|&(x, y)| [x as f64, y as f64])
            .collect();
        let obs = Obs::from_slice(&vec![0.0; spec.obs.len()]);
        Ok(GridEnv {
            spec: Arc::new(spec),
            cell: map.start,
            map: Arc::new(map),
            inv,
            game,
            rewards,
            params,
            n_inv,
            xy,
            obs,
            rng: ChaCha8Rng::seed_from_u64(0),
            steps: 0,
            phase: Phase::NotReset,
        })
    }

    /// The map.
    pub fn map(&self) -> &Map {
        &self.map
    }

    /// The map, shared.
    pub(crate) fn shared_map(&self) -> Arc<Map> {
        self.map.clone()
    }

    /// The game rules.
    pub fn game(&self) -> &G {
        &self.game
    }

    /// The agent's `(x, y)`.
    pub fn position(&self) -> (u16, u16) {
        self.map.coords[self.cell as usize]
    }

    /// The current inventory.
    pub fn inventory(&self) -> G::Inv {
        self.inv
    }

    /// The tabular index of the current state (equal to `state_index` of the
    /// current observation, without reading it back).
    #[inline]
    pub fn current_index(&self) -> usize {
        self.cell as usize * self.n_inv + self.game.inv_code(&self.inv)
    }

    /// The observation to hand out: `x, y` of the current cell and the
    /// stored inventory part. Written element by element on purpose: a
    /// whole-`Obs` copy (136 bytes) becomes a `memcpy` call whose wide stores
    /// stall the learner's next read of the observation (store forwarding),
    /// which cost more than the step itself.
    #[inline(always)]
    fn output_obs(&self) -> Obs {
        let [x, y] = self.xy[self.cell as usize];
        let v = &self.obs.values;
        Obs {
            len: self.obs.len,
            values: [
                x, y, v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10], v[11], v[12], v[13],
                v[14], v[15],
            ],
        }
    }

    /// Writes the inventory components into the observation.
    #[inline(always)]
    fn observe_inventory(&mut self) {
        let n = self.obs.len as usize;
        self.game.write_obs(&self.inv, &mut self.obs.values[2..n]);
    }

    /// One step of the episode (see the module documentation):
    /// `(reward, terminated, truncated, labels)`.
    #[inline(always)]
    fn advance(&mut self, action: usize) -> Result<(f64, bool, bool, Labels), EnvError> {
        self.spec.check_action(action)?;
        match self.phase {
            Phase::Running => {}
            Phase::NotReset => return Err(EnvError::NotReset),
            Phase::Over => return Err(EnvError::EpisodeOver),
        }
        let r = self.rewards;
        let mut reward = r.step;
        let mut labels = Labels::new();
        let mut terminated = false;
        if action < NOOP {
            let mut dir = action;
            if self.params.slip > 0.0 && self.rng.random::<f64>() < self.params.slip {
                dir = self.rng.random_range(0..4);
            }
            self.cell = self.map.next[self.cell as usize][dir];
        } else if action == INTERACT {
            let tile = self.map.tiles[self.cell as usize];
            if tile.kind != 0 {
                // Effects stay local to this (rarer) branch: built byte by
                // byte and read back whole, they would stall every step.
                let mut fx = Effects::default();
                self.game.interact(tile, &mut self.inv, &mut fx);
                self.observe_inventory();
                if fx.subgoals > 0 {
                    reward += r.subgoal * fx.subgoals as f64;
                }
                match fx.outcome {
                    Outcome::Continue => {}
                    Outcome::Success => {
                        reward += r.completion;
                        terminated = true;
                    }
                    Outcome::Failure => {
                        reward += r.failure;
                        terminated = true;
                    }
                }
                labels = fx.labels;
            }
        }
        self.steps += 1;
        let truncated = !terminated && self.steps >= self.params.max_steps;
        if terminated || truncated {
            self.phase = Phase::Over;
        }
        Ok((reward, terminated, truncated, labels))
    }
}

/// The error for an observation that is not a state of this grid.
#[cold]
#[inline(never)]
pub fn invalid_obs(component: &str, value: f64) -> EnvError {
    EnvError::InvalidObservation {
        component: component.to_string(),
        value,
    }
}

/// Reads `obs[i]` as an integer in `0..=hi` (NaN, fractions and values out
/// of range are errors). Goes through `i64`, whose conversions are single
/// instructions.
#[inline(always)]
pub fn int_in(obs: &[f64], i: usize, hi: u64, name: &str) -> Result<u64, EnvError> {
    let v = obs[i];
    let n = v as i64;
    if n as f64 == v && n >= 0 && n as u64 <= hi {
        Ok(n as u64)
    } else {
        Err(invalid_obs(name, v))
    }
}

/// Reads `obs[i]` as a 0/1 flag.
#[inline(always)]
pub fn flag(obs: &[f64], i: usize, name: &str) -> Result<u64, EnvError> {
    let v = obs[i];
    if v == 0.0 {
        Ok(0)
    } else if v == 1.0 {
        Ok(1)
    } else {
        Err(invalid_obs(name, v))
    }
}

impl<G: Game> Env for GridEnv<G> {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64) -> Obs {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.cell = if self.params.random_start {
            let f = &self.map.floor_cells;
            f[self.rng.random_range(0..f.len())]
        } else {
            self.map.start
        };
        self.inv = self.game.start();
        self.steps = 0;
        self.phase = Phase::Running;
        self.observe_inventory();
        self.output_obs()
    }

    #[inline]
    fn step(&mut self, action: usize) -> Result<Step, EnvError> {
        let (reward, terminated, truncated, labels) = self.advance(action)?;
        Ok(Step {
            obs: self.output_obs(),
            reward,
            terminated,
            truncated,
            labels,
        })
    }

    /// As `step`, with the index of the current state ([`GridEnv::current_index`]):
    /// no observation is written or parsed back.
    // Always inlined into loops compiled for this type (`env::dispatch`).
    #[inline(always)]
    fn step_indexed(&mut self, action: usize) -> Result<IndexedStep, EnvError> {
        let (reward, terminated, truncated, labels) = self.advance(action)?;
        Ok(IndexedStep {
            state: self.current_index(),
            reward,
            terminated,
            truncated,
            labels,
        })
    }

    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(self)
    }

    fn reset_indexed(&mut self, seed: u64) -> Result<usize, EnvError> {
        self.reset(seed);
        Ok(self.current_index())
    }

    #[inline]
    fn state_index(&self, obs: &Obs) -> Result<usize, EnvError> {
        let o = obs.as_slice();
        if o.len() != self.obs.len() {
            return Err(invalid_obs("length", o.len() as f64));
        }
        let x = int_in(o, 0, self.map.width as u64 - 1, "x")?;
        let y = int_in(o, 1, self.map.height as u64 - 1, "y")?;
        let cell = self.map.cell_at[y as usize * self.map.width + x as usize];
        if cell == super::map::NO_CELL {
            return Err(invalid_obs(
                "x, y (a wall, water or unreachable cell)",
                o[0],
            ));
        }
        let code = self.game.code_from_obs(&o[2..])?;
        Ok(cell as usize * self.n_inv + code)
    }

    fn scene(&self) -> Scene {
        let m = &self.map;
        let h = 0.5;
        let boxes = m
            .blocked
            .iter()
            .map(|&(x, y, ch)| {
                let kind = if ch == super::map::WATER {
                    "water"
                } else {
                    "wall"
                };
                let (x, y) = (x as f64, y as f64);
                (x - h, y - h, x + h, y + h, kind.to_string())
            })
            .collect();
        let mut markers: Vec<(f64, f64, String)> = m
            .items
            .iter()
            .map(|i| {
                (
                    i.x as f64,
                    i.y as f64,
                    self.game.tile_name(i.kind).to_string(),
                )
            })
            .collect();
        let (sx, sy) = m.coords[m.start as usize];
        markers.push((sx as f64, sy as f64, "start".to_string()));
        Scene {
            bounds: (-h, -h, m.width as f64 - h, m.height as f64 - h),
            boxes,
            polylines: Vec::new(),
            markers,
            position_dims: (0, 1),
        }
    }
}
