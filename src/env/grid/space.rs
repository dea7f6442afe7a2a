//! A grid variant's tabular state as named dimensions ([`StateSpace`]): the
//! agent's `x` and `y` (continuous, so a mapping may rescale them) and the
//! game's inventory components (integers, mapped by value).
//!
//! A state's point is its cell's coordinates and its inventory. A point's
//! nearest state is the reachable cell nearest to the rounded `(x, y)`
//! (squared Euclidean distance; ties to the lower cell number), combined
//! with the inventory code nearest to the rounded, clamped inventory values
//! (an exact match if the rules can produce it, else the code at the least
//! L1 distance; ties to the lower code). So a mapped point on a wall, or an
//! inventory the source's rules cannot produce (e.g. Blind Craftsman wood
//! flags that disagree with the pieces carried), still names one state.

use super::engine::{Game, GridEnv};
use super::map::Map;
use crate::env::Env;
use crate::spaces::{StateDim, StateSpace};
use std::collections::HashMap;
use std::sync::Arc;

/// Most inventory value combinations enumerated to number the codes.
const MAX_COMBINATIONS: u64 = 1 << 22;

/// The state space of one grid variant.
pub struct GridStateSpace {
    dims: Vec<StateDim>,
    map: Arc<Map>,
    n_inv: usize,
    /// Inventory code → its observation components (after `x, y`).
    codes: Vec<Vec<f64>>,
    /// Inventory components → code.
    by_value: HashMap<Vec<i64>, usize>,
}

impl GridStateSpace {
    /// The state space of `env`, or `None` when its inventory has too many
    /// value combinations to enumerate.
    pub fn new<G: Game>(env: &GridEnv<G>) -> Option<Self> {
        let spec = env.spec();
        let inv_dims = &spec.obs[2..];
        let ranges: Vec<(i64, i64)> = inv_dims
            .iter()
            .map(|d| (d.low.round() as i64, d.high.round() as i64))
            .collect();
        let combos = ranges.iter().try_fold(1u64, |n, &(lo, hi)| {
            n.checked_mul((hi - lo + 1).max(1) as u64)
        })?;
        if combos > MAX_COMBINATIONS {
            return None;
        }
        let n_inv = env.game().n_inv();
        let mut codes = vec![Vec::new(); n_inv];
        let mut by_value = HashMap::new();
        let mut cur: Vec<i64> = ranges.iter().map(|r| r.0).collect();
        loop {
            let values: Vec<f64> = cur.iter().map(|&v| v as f64).collect();
            if let Ok(code) = env.game().code_from_obs(&values) {
                if codes[code].is_empty() {
                    codes[code] = values.clone();
                }
                by_value.insert(cur.clone(), code);
            }
            if !next_combination(&mut cur, &ranges) {
                break;
            }
        }
        if codes.iter().any(Vec::is_empty) && !inv_dims.is_empty() {
            return None;
        }
        let map = env.shared_map();
        let mut dims = vec![
            StateDim::continuous("x", 0.0, (map.width - 1) as f64),
            StateDim::continuous("y", 0.0, (map.height - 1) as f64),
        ];
        for (d, &(lo, hi)) in inv_dims.iter().zip(&ranges) {
            debug_assert_eq!(lo, 0, "inventory components start at 0");
            dims.push(StateDim::categorical(&d.name, (hi - lo + 1) as usize));
        }
        Some(GridStateSpace {
            dims,
            map,
            n_inv,
            codes,
            by_value,
        })
    }

    /// The reachable cell nearest to `(x, y)`.
    fn nearest_cell(&self, x: f64, y: f64) -> usize {
        let m = &self.map;
        let clamp = |v: f64, hi: usize| {
            if v.is_nan() {
                0.0
            } else {
                v.round().clamp(0.0, (hi - 1) as f64)
            }
        };
        let (x, y) = (clamp(x, m.width), clamp(y, m.height));
        let exact = m.cell_at[y as usize * m.width + x as usize];
        if exact != super::map::NO_CELL {
            return exact as usize;
        }
        let mut best = (f64::INFINITY, 0usize);
        for (c, &(cx, cy)) in m.coords.iter().enumerate() {
            let d = (cx as f64 - x).powi(2) + (cy as f64 - y).powi(2);
            if d < best.0 {
                best = (d, c);
            }
        }
        best.1
    }

    /// The inventory code nearest to `values` (after `x, y`).
    fn nearest_code(&self, values: &[f64]) -> usize {
        let rounded: Vec<i64> = values
            .iter()
            .zip(&self.dims[2..])
            .map(|(&v, d)| {
                if v.is_nan() {
                    0
                } else {
                    v.round().clamp(d.low, d.high) as i64
                }
            })
            .collect();
        if let Some(&c) = self.by_value.get(&rounded) {
            return c;
        }
        let mut best = (f64::INFINITY, 0usize);
        for (c, p) in self.codes.iter().enumerate() {
            let d: f64 = p
                .iter()
                .zip(&rounded)
                .map(|(&a, &b)| (a - b as f64).abs())
                .sum();
            if d < best.0 {
                best = (d, c);
            }
        }
        best.1
    }
}

/// Advances `cur` to the next combination within `ranges` (the last
/// component fastest); false after the last one.
fn next_combination(cur: &mut [i64], ranges: &[(i64, i64)]) -> bool {
    for i in (0..cur.len()).rev() {
        if cur[i] < ranges[i].1 {
            cur[i] += 1;
            return true;
        }
        cur[i] = ranges[i].0;
    }
    false
}

impl StateSpace for GridStateSpace {
    fn dims(&self) -> &[StateDim] {
        &self.dims
    }

    fn n_states(&self) -> usize {
        self.map.n_cells() * self.n_inv
    }

    fn point(&self, s: usize, out: &mut [f64]) {
        let (cell, code) = (s / self.n_inv, s % self.n_inv);
        let (x, y) = self.map.coords[cell];
        out[0] = x as f64;
        out[1] = y as f64;
        out[2..].copy_from_slice(&self.codes[code]);
    }

    fn nearest(&self, point: &[f64]) -> usize {
        let cell = self.nearest_cell(point[0], point[1]);
        let code = if self.n_inv == 1 {
            0
        } else {
            self.nearest_code(&point[2..])
        };
        cell * self.n_inv + code
    }
}
