//! What the grid worlds' generators share: a character canvas that becomes
//! a map text ([`Canvas`]), and the solvability check of an instance
//! ([`shortest_solution`]).
//!
//! **Solvability criterion.** An instance is solvable when some sequence of
//! walks and `interact`s completes the task, every label it emits is taken
//! by the file's automaton without entering a rejecting state, and the
//! automaton ends accepting, within `max_steps` steps. The check is exact:
//! a Dijkstra search over `(tile the agent stands on, inventory, automaton
//! state)`, where going from one item tile (or the start) to another costs
//! the breadth-first-search distance between them on the map and an
//! `interact` costs one step, with the game's own rules
//! ([`Game::interact`]) deciding what each interaction does. Walking never
//! triggers a tile, so these are all the ways an episode can progress, and
//! the cheapest completing sequence is the shortest episode that succeeds
//! (with `slip = 0`).

use crate::dfa::Dfa;
use crate::env::grid::engine::{Effects, Game, Outcome};
use crate::env::grid::map::{distances, Map};
use crate::env::grid::GridEnv;
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

/// A width × height grid of map characters, `(0, 0)` at the bottom left
/// (the map format's coordinates, [`crate::env::grid::map`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Canvas {
    pub width: usize,
    pub height: usize,
    cells: Vec<char>,
}

impl Canvas {
    /// A canvas filled with `ch`.
    pub fn new(width: usize, height: usize, ch: char) -> Canvas {
        Canvas {
            width,
            height,
            cells: vec![ch; width * height],
        }
    }

    pub fn get(&self, x: usize, y: usize) -> char {
        self.cells[y * self.width + x]
    }

    pub fn set(&mut self, x: usize, y: usize, ch: char) {
        self.cells[y * self.width + x] = ch;
    }

    /// Whether `(x, y)` is inside and not on the border.
    pub fn is_interior(&self, x: i64, y: i64) -> bool {
        x > 0 && y > 0 && x < self.width as i64 - 1 && y < self.height as i64 - 1
    }

    /// Breadth-first distances (4-neighbour moves) from `from` over the
    /// cells whose character `passable` accepts; `None` where unreachable.
    pub fn distances_from(
        &self,
        from: (usize, usize),
        passable: impl Fn(char) -> bool,
    ) -> Vec<Option<u32>> {
        let mut d = vec![None; self.cells.len()];
        let mut queue = std::collections::VecDeque::new();
        d[from.1 * self.width + from.0] = Some(0);
        queue.push_back(from);
        while let Some((x, y)) = queue.pop_front() {
            let here = d[y * self.width + x].expect("queued cells have a distance");
            for (dx, dy) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)] {
                let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                if nx < 0 || ny < 0 || nx >= self.width as i64 || ny >= self.height as i64 {
                    continue;
                }
                let (nx, ny) = (nx as usize, ny as usize);
                let i = ny * self.width + nx;
                if d[i].is_none() && passable(self.cells[i]) {
                    d[i] = Some(here + 1);
                    queue.push_back((nx, ny));
                }
            }
        }
        d
    }

    /// The cells holding `ch`, in reading order of the bottom-up grid
    /// (`y` then `x`, increasing).
    pub fn cells_with(&self, ch: char) -> Vec<(usize, usize)> {
        let mut v = Vec::new();
        for y in 0..self.height {
            for x in 0..self.width {
                if self.get(x, y) == ch {
                    v.push((x, y));
                }
            }
        }
        v
    }

    /// The map text: `header` lines as `;` comments, then the rows, top row first.
    pub fn to_text(&self, header: &[String]) -> String {
        let mut s = String::new();
        for h in header {
            s.push_str("; ");
            s.push_str(h);
            s.push('\n');
        }
        for y in (0..self.height).rev() {
            s.extend(&self.cells[y * self.width..(y + 1) * self.width]);
            s.push('\n');
        }
        s
    }
}

/// A node of the search: standing on point `at` with `inv` in automaton state `q`.
struct Node<I> {
    at: usize,
    inv: I,
    q: usize,
}

/// The fewest steps of an episode that completes the task of `env` with
/// the automaton `dfa` accepting (see the module documentation), or `None`
/// when no sequence of interactions does.
pub fn shortest_solution<G: Game>(env: &GridEnv<G>, dfa: &Dfa) -> Option<usize> {
    let map: &Map = env.map();
    let game = env.game();
    // Points: the start, then every item tile.
    let mut cells = vec![map.start];
    cells.extend(map.items.iter().map(|i| i.cell));
    let dist: Vec<Vec<u32>> = cells.iter().map(|&c| distances(map, c)).collect();
    let mut nodes: Vec<Node<G::Inv>> = vec![Node {
        at: 0,
        inv: game.start(),
        q: dfa.initial(),
    }];
    let key = |n: &Node<G::Inv>| (n.at, game.inv_code(&n.inv), n.q);
    let mut best: HashMap<(usize, usize, usize), usize> = HashMap::new();
    best.insert(key(&nodes[0]), 0);
    let mut heap = BinaryHeap::from([Reverse((0usize, 0usize))]);
    while let Some(Reverse((cost, i))) = heap.pop() {
        if best.get(&key(&nodes[i])).is_some_and(|&b| b < cost) {
            continue;
        }
        let (from, inv, q) = (nodes[i].at, nodes[i].inv, nodes[i].q);
        for (p, &cell) in cells.iter().enumerate().skip(1) {
            let d = dist[from][cell as usize];
            if d == u32::MAX {
                continue;
            }
            let mut next = inv;
            let mut fx = Effects::default();
            game.interact(map.tiles[cell as usize], &mut next, &mut fx);
            if fx.labels.is_empty() && next == inv && fx.outcome == Outcome::Continue {
                continue; // nothing happens there
            }
            let q2 = dfa.advance(q, &fx.labels);
            let c2 = cost + d as usize + 1;
            match fx.outcome {
                Outcome::Failure => continue,
                Outcome::Success if dfa.is_accepting(q2) => return Some(c2),
                Outcome::Success => continue,
                Outcome::Continue if dfa.is_rejecting(q2) || dfa.is_accepting(q2) => continue,
                Outcome::Continue => {}
            }
            let n = Node {
                at: p,
                inv: next,
                q: q2,
            };
            let k = key(&n);
            if best.get(&k).is_none_or(|&b| c2 < b) {
                best.insert(k, c2);
                nodes.push(n);
                heap.push(Reverse((c2, nodes.len() - 1)));
            }
        }
    }
    None
}

/// `Ok(())` when `env` is solvable within its step limit, else why not.
pub fn check_solvable<G: Game>(env: &GridEnv<G>, dfa: &Dfa) -> Result<usize, String> {
    use crate::env::Env;
    let limit = env.spec().max_steps;
    match shortest_solution(env, dfa) {
        Some(n) if n <= limit => Ok(n),
        Some(n) => Err(format!(
            "its shortest solution takes {n} steps, more than max_steps = {limit}"
        )),
        None => Err("no order of subgoals the automaton accepts completes the task".into()),
    }
}

/// The generated grid instance `id` of variant `v`: candidate map texts
/// drawn by `draw` from the instance's stream ([`super::instance_rng`]; an
/// `Err` rejects the candidate with its reason), built into environments
/// by `build`, until one is solvable within its
/// step limit ([`check_solvable`]), at most `max_tries` candidates.
pub fn generate<G: Game>(
    ctx: &crate::env::context::EnvContext,
    v: crate::env::Variant,
    id: u64,
    (seed, max_tries): (u64, u64),
    mut draw: impl FnMut(&mut rand_chacha::ChaCha8Rng) -> Result<String, String>,
    build: impl Fn(&str) -> Result<GridEnv<G>, crate::error::ConfigError>,
) -> Result<GridEnv<G>, crate::error::ConfigError> {
    use crate::env::Env;
    let mut dfa: Option<Dfa> = None;
    let mut rng = super::instance_rng(seed, v, id);
    super::retry(&ctx.label, v, id, max_tries, |_| {
        let text = match draw(&mut rng) {
            Ok(t) => t,
            Err(why) => return Ok(Err(why)),
        };
        let env = build(&text)?;
        if dfa.is_none() {
            dfa = Some(Dfa::from_spec(ctx.dfa, &env.spec().labels, &ctx.label)?);
        }
        let dfa = dfa.as_ref().expect("built above");
        Ok(check_solvable(&env, dfa).map(|_| env))
    })
}

/// The grid worlds have no context features; their mapping knots need no
/// landmarks (χ rescales coordinates over the map, whose size every
/// instance of a variant keeps).
impl<G: Game> crate::env::variants::WorldInfo for GridEnv<G> {}
