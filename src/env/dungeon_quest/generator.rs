//! The Dungeon Quest generator: instance `N` of a variant is a maze of the
//! hand-made map's size with the key, chest, shield, dragon and start on
//! corridor cells.
//!
//! 1. **Maze.** Corridor cells at odd coordinates inside the border, carved
//!    by a recursive backtracker (a depth-first search from a random cell
//!    that knocks down the wall to a random unvisited neighbour): a perfect
//!    maze, one path between any two cells. On a side of even length the
//!    odd grid is one cell short; one random interior wall column (row) is
//!    then doubled, which lengthens the passages crossing it by a cell and
//!    keeps the maze's topology and its one-cell corridors.
//! 2. **Loops.** A fraction `loops` (drawn per instance) of the walls that
//!    still separate two corridor cells is knocked down, chosen uniformly:
//!    0 keeps a perfect maze; the hand-made target (20×20, nine loops) has
//!    about 0.15, the source (11×11, two loops) about 0.12.
//! 3. **Items.** Start, key, chest, shield and dragon on five distinct
//!    corridor cells, uniformly; with `dragon_farthest` (the default) the
//!    dragon then takes whichever of the four item cells is farthest from
//!    the start by corridor distance (the first of equals, in the order key,
//!    chest, shield, dragon) and the item drawn there takes the dragon's, as
//!    in both hand-made maps. A dragon nearer than the items is a trap of
//!    the reward structure, not a harder maze: meeting it unarmed ends the
//!    episode early, which costs less than the step penalty of a timed-out
//!    episode, so a learner without transfer learns to die. Measured with
//!    uniform placement (`dragon_farthest = false`): `no_transfer` on target
//!    instances 500–505, one seed, 1000 episodes, succeeded in 1 of the last
//!    600 episodes, every other one ending in `dead` after 6–40 steps.
//!
//! A candidate is kept when it is solvable within the variant's `max_steps`
//! ([`crate::env::generate::grid`]: the shortest episode that takes key,
//! chest and shield in an order the automaton accepts and then slays the
//! dragon); otherwise the next candidate is drawn from the same stream.
//!
//! | key | default | meaning |
//! |---|---|---|
//! | `seed` | 0 | generator seed (with the variant and the id, the instance's ChaCha8 stream) |
//! | `max_tries` | 1000 | candidates drawn before the instance is refused as impossible (exit 2) |
//! | `loops` | `[0.05, 0.2]` | fraction of the remaining inner walls knocked down, `[lo, hi]` in `[0, 1]` |
//! | `dragon_farthest` | `true` | the dragon guards the item cell farthest from the start (`false`: uniform placement) |
//!
//! Every key may be set per variant in `[generator.source]` / `[generator.target]`.

use super::env::LEGEND;
use crate::env::generate::grid::Canvas;
use crate::env::generate::{self, check_span, Span};
use crate::env::grid::map::{FLOOR, START, WALL};
use crate::env::Variant;
use crate::error::ConfigError;
use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

/// `[generator]` of a `dungeon_quest` file, for one variant.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneratorFile {
    #[serde(default = "generate::default_seed")]
    pub seed: u64,
    #[serde(default = "generate::default_max_tries")]
    pub max_tries: u64,
    #[serde(default = "default_loops")]
    pub loops: Span,
    #[serde(default = "default_dragon_farthest")]
    pub dragon_farthest: bool,
}

fn default_dragon_farthest() -> bool {
    true
}

fn default_loops() -> Span {
    [0.05, 0.2]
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
    check_span(&c("loops"), "loops", g.loops, 0.0, 1.0)?;
    Ok(g)
}

/// One candidate map text of a `width × height` maze.
pub fn draw(
    rng: &mut ChaCha8Rng,
    g: &GeneratorFile,
    width: usize,
    height: usize,
    title: &str,
) -> String {
    let (w, h) = (odd_at_most(width), odd_at_most(height));
    let mut c = maze(rng, w, h);
    let fraction = generate::uniform(rng, g.loops);
    open_loops(rng, &mut c, fraction);
    if w < width {
        c = double_column(&c, wall_line(rng, w));
    }
    if h < height {
        c = transpose(&double_column(&transpose(&c), wall_line(rng, h)));
    }
    let mut floor = c.cells_with(FLOOR);
    let (picked, _) = floor.partial_shuffle(rng, 1 + LEGEND.len());
    let mut picked = picked.to_vec();
    if g.dragon_farthest {
        let d = c.distances_from(picked[0], |ch| ch != WALL);
        let far = |&(x, y): &(usize, usize)| d[y * c.width + x].unwrap_or(u32::MAX);
        let dragon = 1 + LEGEND
            .iter()
            .position(|t| t.name == "dragon")
            .expect("a dragon");
        let mut best = 1;
        for i in 2..picked.len() {
            if far(&picked[i]) > far(&picked[best]) {
                best = i;
            }
        }
        picked.swap(best, dragon);
    }
    let letters = std::iter::once(START).chain(LEGEND.iter().map(|d| d.ch));
    for (&(x, y), ch) in picked.iter().zip(letters) {
        c.set(x, y, ch);
    }
    c.to_text(&[title.to_string()])
}

/// A random interior wall column (even, so doubling it lengthens passages
/// and keeps corridors one cell wide) of an odd side `n`, or 1 when `n = 3`.
fn wall_line(rng: &mut ChaCha8Rng, n: usize) -> usize {
    if n >= 5 {
        2 * rng.random_range(1..(n - 1) / 2)
    } else {
        1
    }
}

/// The largest odd number `<= n` (at least 3).
fn odd_at_most(n: usize) -> usize {
    let n = n.max(3);
    if n % 2 == 1 {
        n
    } else {
        n - 1
    }
}

/// A perfect maze on an odd `w × h` canvas: recursive backtracker from a random cell.
fn maze(rng: &mut ChaCha8Rng, w: usize, h: usize) -> Canvas {
    let mut c = Canvas::new(w, h, WALL);
    let (cw, ch) = ((w - 1) / 2, (h - 1) / 2);
    let mut seen = vec![false; cw * ch];
    let start = (rng.random_range(0..cw), rng.random_range(0..ch));
    seen[start.1 * cw + start.0] = true;
    c.set(2 * start.0 + 1, 2 * start.1 + 1, FLOOR);
    let mut stack = vec![start];
    while let Some(&(x, y)) = stack.last() {
        let mut next: Vec<(usize, usize)> = [(0i64, 1i64), (1, 0), (0, -1), (-1, 0)]
            .iter()
            .map(|(dx, dy)| (x as i64 + dx, y as i64 + dy))
            .filter(|&(a, b)| a >= 0 && b >= 0 && (a as usize) < cw && (b as usize) < ch)
            .map(|(a, b)| (a as usize, b as usize))
            .filter(|&(a, b)| !seen[b * cw + a])
            .collect();
        if next.is_empty() {
            stack.pop();
            continue;
        }
        next.shuffle(rng);
        let (a, b) = next[0];
        seen[b * cw + a] = true;
        c.set(2 * a + 1, 2 * b + 1, FLOOR);
        c.set(x + a + 1, y + b + 1, FLOOR); // the wall between (x, y) and (a, b)
        stack.push((a, b));
    }
    c
}

/// Knocks down `fraction` of the walls that separate two corridor cells.
fn open_loops(rng: &mut ChaCha8Rng, c: &mut Canvas, fraction: f64) {
    let mut walls = Vec::new();
    for y in 1..c.height - 1 {
        for x in 1..c.width - 1 {
            if c.get(x, y) != WALL || (x % 2 == 0) == (y % 2 == 0) {
                continue; // corridor, pillar (both even) or cell (both odd)
            }
            walls.push((x, y));
        }
    }
    let k = (fraction * walls.len() as f64).round() as usize;
    let (open, _) = walls.partial_shuffle(rng, k);
    for &(x, y) in open.iter() {
        c.set(x, y, FLOOR);
    }
}

/// The canvas with column `x` repeated once.
fn double_column(c: &Canvas, x: usize) -> Canvas {
    let mut d = Canvas::new(c.width + 1, c.height, WALL);
    for y in 0..c.height {
        for i in 0..d.width {
            let src = if i <= x { i } else { i - 1 };
            d.set(i, y, c.get(src, y));
        }
    }
    d
}

fn transpose(c: &Canvas) -> Canvas {
    let mut t = Canvas::new(c.height, c.width, WALL);
    for y in 0..c.height {
        for x in 0..c.width {
            t.set(y, x, c.get(x, y));
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::generate::instance_rng;

    fn settings_of(s: &str) -> GeneratorFile {
        settings(&s.parse().unwrap(), Variant::Target, "f").unwrap()
    }

    #[test]
    fn a_perfect_maze_is_a_tree_and_loops_add_cycles() {
        let mut rng = instance_rng(0, Variant::Target, 0);
        let c = maze(&mut rng, 11, 9);
        let floor = c.cells_with(FLOOR).len();
        let edges: usize = c
            .cells_with(FLOOR)
            .iter()
            .map(|&(x, y)| {
                usize::from(c.get(x + 1, y) == FLOOR) + usize::from(c.get(x, y + 1) == FLOOR)
            })
            .sum();
        // A tree over the floor cells: one edge fewer than cells.
        assert_eq!(edges + 1, floor);
        let mut d = c.clone();
        open_loops(&mut rng, &mut d, 1.0);
        assert!(d.cells_with(FLOOR).len() > floor);
    }

    /// With the default, the dragon is never nearer the start (by corridor
    /// distance) than the key, the chest or the shield; uniform placement
    /// (`dragon_farthest = false`) puts it nearer in most draws.
    #[test]
    fn the_dragon_guards_the_farthest_item_cell() {
        let nearer = |g: &GeneratorFile| {
            (0..40)
                .filter(|&id| {
                    let mut rng = instance_rng(0, Variant::Target, id);
                    let text = draw(&mut rng, g, 20, 20, "t");
                    let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with(';')).collect();
                    let mut c = Canvas::new(20, 20, WALL);
                    for (r, line) in rows.iter().enumerate() {
                        for (x, ch) in line.chars().enumerate() {
                            c.set(x, 19 - r, ch);
                        }
                    }
                    let at = |ch| c.cells_with(ch)[0];
                    let d = c.distances_from(at('S'), |ch| ch != WALL);
                    let dist = |ch| d[at(ch).1 * 20 + at(ch).0].unwrap();
                    ['K', 'C', 'P'].iter().any(|&i| dist(i) > dist('D'))
                })
                .count()
        };
        assert_eq!(nearer(&settings_of("")), 0);
        assert!(nearer(&settings_of("dragon_farthest = false")) > 20);
    }

    #[test]
    fn even_sides_keep_their_size_and_every_item_once() {
        let g = settings_of("loops = [0.1, 0.1]");
        let mut rng = instance_rng(0, Variant::Target, 3);
        let text = draw(&mut rng, &g, 20, 20, "t");
        let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with(';')).collect();
        assert_eq!(rows.len(), 20);
        assert!(rows.iter().all(|r| r.len() == 20));
        for ch in ['S', 'K', 'C', 'P', 'D'] {
            assert_eq!(text.matches(ch).count(), 1, "{ch} in\n{text}");
        }
        assert!(rows[0].chars().all(|c| c == '#') && rows[19].chars().all(|c| c == '#'));
    }

    #[test]
    fn bad_ranges_are_refused_naming_the_key() {
        let t: toml::Table = "[target]\nloops = [0.5, 0.2]".parse().unwrap();
        let e = settings(&t, Variant::Target, "f").unwrap_err();
        assert_eq!(e.key, "generator.target.loops");
        let t: toml::Table = "walls = 3".parse().unwrap();
        let e = settings(&t, Variant::Source, "f").unwrap_err();
        assert!(e.message.contains("unknown field `walls`"), "{e}");
        let t: toml::Table = "loops = [0.0, 1.5]".parse().unwrap();
        assert_eq!(
            settings(&t, Variant::Source, "f").unwrap_err().key,
            "generator.loops[1]"
        );
    }
}
