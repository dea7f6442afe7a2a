//! The Blind Craftsman generator: instance `N` of a variant is a map of the
//! hand-made map's size, cut from top to bottom by a meandering river with
//! a few crossings, with fences, and the hand-made map's number of wood
//! tiles (so every instance of a variant has the same observation).
//!
//! 1. **River.** `river_width` cells of water `~` in every row, starting in
//!    the middle third of the map and drifting one column left or right
//!    with probability ¼ each per row (kept two cells from the walls).
//! 2. **Crossings.** `crossings` rows, at least two apart, where the river
//!    is dry (fords).
//! 3. **Fences.** `fences` wall segments of `fence_length` cells, straight,
//!    horizontal or vertical, on dry land.
//! 4. **Tiles.** The start anywhere on land; home and the factory on
//!    opposite banks (so every tool needs a crossing); the wood tiles on
//!    distinct free cells reachable from the start.
//!
//! A candidate is kept when it is solvable within the variant's `max_steps`
//! ([`crate::env::generate::grid`]: the shortest episode that gathers the
//! quota's wood in trips of at most `wood_capacity`, crafts at the factory
//! and goes home, every label taken by the automaton); otherwise the next
//! candidate is drawn from the same stream.
//!
//! | key | default | meaning |
//! |---|---|---|
//! | `seed` | 0 | generator seed (with the variant and the id, the instance's ChaCha8 stream) |
//! | `max_tries` | 1000 | candidates drawn before the instance is refused as impossible (exit 2) |
//! | `river_width` | `[1, 2]` | cells of water per row, integers in `[1, width − 6]` |
//! | `crossings` | `[1, 3]` | dry rows across the river, integers in `[1, 20]` |
//! | `fences` | `[0, 4]` | wall segments, integers in `[0, 50]` |
//! | `fence_length` | `[2, 5]` | cells per wall segment, integers in `[1, 50]` |
//!
//! Every key may be set per variant in `[generator.source]` / `[generator.target]`.

use super::env::{FACTORY, HOME, LEGEND, WOOD};
use crate::env::generate::grid::Canvas;
use crate::env::generate::{self, check_count, uniform_count, Count};
use crate::env::grid::map::{FLOOR, START, WALL, WATER};
use crate::env::Variant;
use crate::error::ConfigError;
use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

/// `[generator]` of a `blind_craftsman` file, for one variant.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneratorFile {
    #[serde(default = "generate::default_seed")]
    pub seed: u64,
    #[serde(default = "generate::default_max_tries")]
    pub max_tries: u64,
    #[serde(default = "default_river_width")]
    pub river_width: Count,
    #[serde(default = "default_crossings")]
    pub crossings: Count,
    #[serde(default = "default_fences")]
    pub fences: Count,
    #[serde(default = "default_fence_length")]
    pub fence_length: Count,
}

fn default_river_width() -> Count {
    [1, 2]
}
fn default_crossings() -> Count {
    [1, 3]
}
fn default_fences() -> Count {
    [0, 4]
}
fn default_fence_length() -> Count {
    [2, 5]
}

/// Parses and checks the generator settings of `v`.
pub fn settings(
    generator: &toml::Table,
    v: Variant,
    file: &str,
) -> Result<GeneratorFile, ConfigError> {
    let g: GeneratorFile = generate::parse_table(generator, v, file)?;
    let c = |k| generate::checker(file, generator, v, k);
    c("max_tries").count("max_tries", g.max_tries, 1, generate::MAX_TRIES)?;
    check_count(&c("river_width"), "river_width", g.river_width, 1, 50)?;
    check_count(&c("crossings"), "crossings", g.crossings, 1, 20)?;
    check_count(&c("fences"), "fences", g.fences, 0, 50)?;
    check_count(&c("fence_length"), "fence_length", g.fence_length, 1, 50)?;
    Ok(g)
}

/// Checks what depends on the map's size: the river fits with land on both banks.
pub fn check_size(
    g: &GeneratorFile,
    generator: &toml::Table,
    v: Variant,
    file: &str,
    (width, height): (usize, usize),
) -> Result<(), ConfigError> {
    let room = width.saturating_sub(6) as u64;
    if width < 7 || height < 5 || g.river_width[1] > room {
        return Err(generate::checker(file, generator, v, "river_width").err(
            "river_width",
            format!(
                "[{}, {}] does not fit the {width}x{height} map: the river needs two land columns on each bank (at most {room} cells wide here; maps at least 7x5)",
                g.river_width[0], g.river_width[1]
            ),
        ));
    }
    Ok(())
}

/// One candidate map text of a `width × height` map with `n_wood` wood
/// tiles, or why the candidate has no room for its tiles.
pub fn draw(
    rng: &mut ChaCha8Rng,
    g: &GeneratorFile,
    (width, height): (usize, usize),
    n_wood: usize,
    title: &str,
) -> Result<String, String> {
    let mut c = Canvas::new(width, height, WALL);
    for y in 1..height - 1 {
        for x in 1..width - 1 {
            c.set(x, y, FLOOR);
        }
    }
    // The river: its left edge per row, drifting.
    let rw = uniform_count(rng, g.river_width) as usize;
    let (lo, hi) = (2, width - 3 - rw); // land columns 1..=2 left, >= width-3 right
    let (a, b) = (lo.max(width / 3), hi.min(2 * width / 3));
    let mut x = if a <= b {
        rng.random_range(a..=b)
    } else {
        rng.random_range(lo..=hi)
    };
    let mut left = vec![0; height];
    for (y, l) in left.iter_mut().enumerate().take(height - 1).skip(1) {
        let u: f64 = rng.random();
        if u < 0.25 && x > lo {
            x -= 1;
        } else if u >= 0.75 && x < hi {
            x += 1;
        }
        *l = x;
        for i in x..x + rw {
            c.set(i, y, WATER);
        }
    }
    // Crossings on rows at least two apart.
    let k = uniform_count(rng, g.crossings) as usize;
    let mut rows: Vec<usize> = (1..height - 1).collect();
    rows.shuffle(rng);
    let mut dry: Vec<usize> = Vec::new();
    for y in rows {
        if dry.len() == k {
            break;
        }
        if dry.iter().all(|&d| d.abs_diff(y) >= 2) {
            dry.push(y);
            for i in left[y]..left[y] + rw {
                c.set(i, y, FLOOR);
            }
        }
    }
    // Fences on dry land.
    for _ in 0..uniform_count(rng, g.fences) {
        let len = uniform_count(rng, g.fence_length) as i64;
        let (fx, fy) = (
            rng.random_range(1..width - 1),
            rng.random_range(1..height - 1),
        );
        let (dx, dy) = if rng.random::<bool>() { (1, 0) } else { (0, 1) };
        for s in 0..len {
            let (px, py) = (fx as i64 + dx * s, fy as i64 + dy * s);
            if c.is_interior(px, py) && c.get(px as usize, py as usize) == FLOOR {
                c.set(px as usize, py as usize, WALL);
            }
        }
    }
    // Tiles: start, then home and factory on opposite banks, then wood.
    let bank = |x: usize, y: usize| x >= left[y] + rw; // false: left bank
    let mut land = c.cells_with(FLOOR);
    let (sx, sy) = land[rng.random_range(0..land.len())];
    let reach = reachable(&c, (sx, sy));
    land.retain(|&(x, y)| reach[y * width + x] && (x, y) != (sx, sy));
    c.set(sx, sy, START);
    let home_right: bool = rng.random();
    let ch_of = |kind| LEGEND.iter().find(|d| d.kind == kind).expect("legend").ch;
    for (kind, right) in [(HOME, home_right), (FACTORY, !home_right)] {
        let side: Vec<(usize, usize)> = land
            .iter()
            .copied()
            .filter(|&(x, y)| bank(x, y) == right)
            .collect();
        if side.is_empty() {
            return Err("the start reaches no land on one bank of the river".into());
        }
        let (x, y) = side[rng.random_range(0..side.len())];
        c.set(x, y, ch_of(kind));
        land.retain(|&p| p != (x, y));
    }
    if land.len() < n_wood {
        return Err(format!(
            "the start reaches {} free cells, fewer than {n_wood} wood tiles",
            land.len()
        ));
    }
    let (wood, _) = land.partial_shuffle(rng, n_wood);
    for &(x, y) in wood.iter() {
        c.set(x, y, ch_of(WOOD));
    }
    Ok(c.to_text(&[title.to_string()]))
}

/// Cells 4-connected to `from` over floor.
fn reachable(c: &Canvas, from: (usize, usize)) -> Vec<bool> {
    let mut seen = vec![false; c.width * c.height];
    let mut stack = vec![from];
    seen[from.1 * c.width + from.0] = true;
    while let Some((x, y)) = stack.pop() {
        for (dx, dy) in [(0i64, 1i64), (1, 0), (0, -1), (-1, 0)] {
            let (a, b) = (x as i64 + dx, y as i64 + dy);
            if c.is_interior(a, b) {
                let (a, b) = (a as usize, b as usize);
                if c.get(a, b) == FLOOR && !seen[b * c.width + a] {
                    seen[b * c.width + a] = true;
                    stack.push((a, b));
                }
            }
        }
    }
    seen
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::generate::instance_rng;

    #[test]
    fn maps_have_the_size_a_river_and_every_tile() {
        let g = settings(&toml::Table::new(), Variant::Target, "f").unwrap();
        let mut rng = instance_rng(0, Variant::Target, 1);
        let text = draw(&mut rng, &g, (25, 25), 5, "t").unwrap();
        let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with(';')).collect();
        assert_eq!(rows.len(), 25);
        assert!(rows.iter().all(|r| r.len() == 25));
        assert_eq!(text.matches('W').count(), 5, "{text}");
        for ch in ['S', 'F', 'H'] {
            assert_eq!(text.matches(ch).count(), 1, "{ch} in\n{text}");
        }
        // Water on every row but the crossings (1 to 3 of the 23 inner rows).
        let wet = rows[1..24].iter().filter(|r| r.contains('~')).count();
        assert!((20..=22).contains(&wet), "{wet} rows with water:\n{text}");
    }

    #[test]
    fn a_river_too_wide_for_the_map_is_refused() {
        let t: toml::Table = "[source]\nriver_width = [1, 9]".parse().unwrap();
        let g = settings(&t, Variant::Source, "f").unwrap();
        let e = check_size(&g, &t, Variant::Source, "f", (13, 13)).unwrap_err();
        assert_eq!(e.key, "generator.source.river_width");
        assert!(e.message.contains("does not fit the 13x13 map"), "{e}");
    }
}
