//! The Warehouse Robotics generator: instance `N` of a variant is a floor
//! plan and a physics context drawn from `[generator]`; every other key
//! (cell size, robot radius, time step, push duration, restitution,
//! battery charge and idle drain, step limit, the discretizer's bins) is
//! the variant's own.
//!
//! **Floor plan.** A floor of `floor_width × floor_height` cells inside the
//! walls. Shelf rows are the even rows strictly inside (one aisle row above
//! and below each, and both side columns kept free as aisles); a fraction
//! `shelf_rows` of them, drawn per instance, hold shelf blocks of
//! `shelf_length` cells separated by one-cell cross aisles. The start and
//! the five stations go on distinct free cells, each with at least two free
//! neighbours (no station in a pocket) and at least `station_spacing` cells
//! (Manhattan) from one another. The discretizer's `x` and `y` dimensions
//! follow the floor: they span the instance's map with the variant's bin
//! width (one bin per cell by default).
//!
//! **Physics context** ([`CONTEXT`]): robot mass, floor damping, push
//! force, contact friction and battery drain per metre, each drawn from its
//! declared range: inside its training part, outside it, or anywhere in it,
//! by the split the id belongs to ([`crate::env::generate::splits`]). A draw
//! whose top speed would tunnel through a wall (`push_force/(mass·damping)·dt
//! ≥ cell_size`) is redrawn.
//!
//! **Solvability criterion** ([`solves`]): a path-following controller
//! completes the workflow within the variant's `max_steps` and before the
//! battery runs out, in the real rapier world of the instance. It follows
//! the breadth-first shortest cell route `R → S → I → C → P → D` (the path
//! through the station cells in workflow order, one cell wide; with a robot
//! narrower than a cell every such path has clearance), from the start of
//! reset seed 0: each control step it pushes toward the next cell of the
//! route from the cell its centre is in. A candidate it fails on is redrawn
//! from the same stream. The criterion is sufficient, not necessary.
//!
//! | key | default | meaning |
//! |---|---|---|
//! | `seed` | 0 | generator seed (with the variant and the id, the instance's ChaCha8 stream) |
//! | `max_tries` | 1000 | candidates drawn before the instance is refused as impossible (exit 2) |
//! | `floor_width` | `[6, 12]` | floor cells east–west, integers in `[3, 62]` |
//! | `floor_height` | `[5, 10]` | floor cells north–south, integers in `[3, 62]` |
//! | `shelf_rows` | `[0.5, 1.0]` | fraction of the shelf rows that hold shelves, in `[0, 1]` |
//! | `shelf_length` | `[2, 4]` | cells per shelf block, integers in `[1, 60]` |
//! | `station_spacing` | 2 | least Manhattan distance between the start and the stations, integer in `[1, 20]` |
//! | `mass` | `[1.0, 1.5]` | kg, context feature |
//! | `damping` | `[6.5, 9.5]` | 1/s, context feature |
//! | `push_force` | `[40.0, 48.0]` | N, context feature |
//! | `friction` | `[0.2, 0.6]` | context feature |
//! | `drain_per_metre` | `[0.008, 0.014]` | battery fraction per metre, context feature |
//!
//! Every key may be set per variant in `[generator.source]` / `[generator.target]`.

use super::config::{parse_table, Params};
use super::map::{Map, Station};
use crate::env::context::EnvContext;
use crate::env::generate::grid::Canvas;
use crate::env::generate::{self, check_count, check_span, sample_context, uniform, Count, Span};
use crate::env::variants::{BuildEnv, ContextFeature, Landmark, WorldInfo};
use crate::env::Variant;
use crate::error::ConfigError;
use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

/// The context features an instance samples, in order (`drain_per_metre`
/// is a key of `[<variant>.battery]`, the others of `[<variant>.physics]`).
pub const CONTEXT: &[&str] = &[
    "mass",
    "damping",
    "push_force",
    "friction",
    "drain_per_metre",
];

/// `[generator]` of a `warehouse_robotics` file, for one variant.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneratorFile {
    #[serde(default = "generate::default_seed")]
    pub seed: u64,
    #[serde(default = "generate::default_max_tries")]
    pub max_tries: u64,
    #[serde(default = "d_floor_width")]
    pub floor_width: Count,
    #[serde(default = "d_floor_height")]
    pub floor_height: Count,
    #[serde(default = "d_shelf_rows")]
    pub shelf_rows: Span,
    #[serde(default = "d_shelf_length")]
    pub shelf_length: Count,
    #[serde(default = "d_station_spacing")]
    pub station_spacing: u64,
    #[serde(default = "d_mass")]
    pub mass: Span,
    #[serde(default = "d_damping")]
    pub damping: Span,
    #[serde(default = "d_push_force")]
    pub push_force: Span,
    #[serde(default = "d_friction")]
    pub friction: Span,
    #[serde(default = "d_drain")]
    pub drain_per_metre: Span,
}

fn d_floor_width() -> Count {
    [6, 12]
}
fn d_floor_height() -> Count {
    [5, 10]
}
fn d_shelf_rows() -> Span {
    [0.5, 1.0]
}
fn d_shelf_length() -> Count {
    [2, 4]
}
fn d_station_spacing() -> u64 {
    2
}
fn d_mass() -> Span {
    [1.0, 1.5]
}
fn d_damping() -> Span {
    [6.5, 9.5]
}
fn d_push_force() -> Span {
    [40.0, 48.0]
}
fn d_friction() -> Span {
    [0.2, 0.6]
}
fn d_drain() -> Span {
    [0.008, 0.014]
}

impl GeneratorFile {
    /// The declared ranges of the [`CONTEXT`] features, in order.
    pub fn context_spans(&self) -> [Span; 5] {
        [
            self.mass,
            self.damping,
            self.push_force,
            self.friction,
            self.drain_per_metre,
        ]
    }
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
    check_count(&c("floor_width"), "floor_width", g.floor_width, 3, 62)?;
    check_count(&c("floor_height"), "floor_height", g.floor_height, 3, 62)?;
    check_span(&c("shelf_rows"), "shelf_rows", g.shelf_rows, 0.0, 1.0)?;
    check_count(&c("shelf_length"), "shelf_length", g.shelf_length, 1, 60)?;
    c("station_spacing").count("station_spacing", g.station_spacing, 1, 20)?;
    for (k, s, lo, hi) in [
        ("mass", g.mass, 1e-3, 1e6),
        ("damping", g.damping, 1e-3, 1e3),
        ("push_force", g.push_force, 1e-3, 1e6),
        ("friction", g.friction, 0.0, 10.0),
        ("drain_per_metre", g.drain_per_metre, 0.0, 1.0),
    ] {
        check_span(&c(k), k, s, lo, hi)?;
    }
    Ok(g)
}

impl WorldInfo for Params {
    /// [`CONTEXT`], valued from the variant's physics and battery, bounded
    /// by the declared ranges (widened to a hand-made value outside them).
    fn context(&self) -> Vec<ContextFeature> {
        let p = &self.physics;
        let values = [
            p.mass,
            p.damping,
            p.push_force,
            p.friction,
            self.battery.drain_per_metre,
        ];
        crate::env::generate::context_features(CONTEXT, &values, &self.context_spans)
    }

    /// On `x` and on `y`: the floor's edges inside the walls (`floor_min`
    /// = one cell, `floor_max` = the far wall's inner face) and the centre
    /// of the start (`start`) and of each station (by its label).
    fn landmarks(&self) -> Vec<Landmark> {
        let (m, c) = (&self.map, self.cell_size);
        let mut out = Vec::new();
        for (dim, n, axis) in [("x", m.width, 0usize), ("y", m.height, 1usize)] {
            let centre = |cell: (usize, usize)| {
                let i = if axis == 0 { cell.0 } else { cell.1 };
                (i as f64 + 0.5) * c
            };
            let mut add = |name: &str, value: f64| {
                out.push(Landmark {
                    dim: dim.into(),
                    name: name.into(),
                    value,
                })
            };
            add("floor_min", c);
            add("floor_max", (n - 1) as f64 * c);
            add("start", centre(m.start));
            for s in Station::ALL {
                add(s.label(), centre(m.station(s)));
            }
        }
        out
    }
}

/// The generated instance `id` of variant `v`.
pub fn generate(
    ctx: &EnvContext,
    v: Variant,
    id: u64,
    g: &GeneratorFile,
) -> Result<Params, ConfigError> {
    let mut rng = generate::instance_rng(g.seed, v, id);
    let regime = ctx.instances.regime(id);
    let train = ctx.instances.context_train;
    let name = format!("{v} instance {id}");
    generate::retry(&ctx.label, v, id, g.max_tries, |_| {
        let (t, text) = match draw(&mut rng, g, ctx.table(v), regime, train, &name) {
            Ok(x) => x,
            Err(why) => return Ok(Err(why)),
        };
        let p = parse_table(ctx, v, &t, Some((&name, &text)))?;
        Ok(solves(&p).map(|_| p))
    })
}

/// One candidate: the variant's table with the drawn physics and
/// discretizer, and the map text; or why the draw is not a valid world.
fn draw(
    rng: &mut ChaCha8Rng,
    g: &GeneratorFile,
    base: &toml::Table,
    regime: generate::splits::Regime,
    train: (f64, f64),
    name: &str,
) -> Result<(toml::Table, String), String> {
    let (fw, fh) = (
        generate::uniform_count(rng, g.floor_width) as usize,
        generate::uniform_count(rng, g.floor_height) as usize,
    );
    let (w, h) = (fw + 2, fh + 2);
    let mut c = Canvas::new(w, h, '#');
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            c.set(x, y, '.');
        }
    }
    let fill = uniform(rng, g.shelf_rows);
    for y in (2..h - 2).step_by(2) {
        if rng.random::<f64>() >= fill {
            continue;
        }
        let mut x = 2;
        while x < w - 2 {
            let len = generate::uniform_count(rng, g.shelf_length) as usize;
            for i in x..(x + len).min(w - 2) {
                c.set(i, y, 'H');
            }
            x += len + 1;
        }
    }
    let free_neighbours = |x: usize, y: usize| {
        [(x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)]
            .iter()
            .filter(|&&(a, b)| c.get(a, b) == '.')
            .count()
    };
    let mut cells: Vec<(usize, usize)> = c
        .cells_with('.')
        .into_iter()
        .filter(|&(x, y)| free_neighbours(x, y) >= 2)
        .collect();
    cells.shuffle(rng);
    let spacing = g.station_spacing as usize;
    let mut placed: Vec<(usize, usize)> = Vec::new();
    for p in cells {
        if placed.len() == 6 {
            break;
        }
        if placed
            .iter()
            .all(|q| p.0.abs_diff(q.0) + p.1.abs_diff(q.1) >= spacing)
        {
            placed.push(p);
        }
    }
    if placed.len() < 6 {
        return Err(format!(
            "a {fw}x{fh} floor has no room for the start and five stations {spacing} cells apart"
        ));
    }
    c.set(placed[0].0, placed[0].1, 'R');
    for (s, &(x, y)) in Station::ALL.iter().zip(&placed[1..]) {
        c.set(x, y, s.letter());
    }
    let text = c.to_text(&[]);
    Map::parse(&text).map_err(|e| format!("layout {name}: {e}"))?;

    let context = sample_context(rng, &g.context_spans(), regime, train);
    let mut t = base.clone();
    let physics = t
        .entry("physics")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let ph = physics.as_table_mut().ok_or("`physics` is not a table")?;
    for (k, x) in CONTEXT[..4].iter().zip(&context) {
        ph.insert(k.to_string(), toml::Value::Float(*x));
    }
    let dt = ph.get("dt").and_then(|v| v.as_float()).unwrap_or(f64::NAN);
    let battery = t
        .entry("battery")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    battery
        .as_table_mut()
        .ok_or("`battery` is not a table")?
        .insert("drain_per_metre".into(), toml::Value::Float(context[4]));
    let cell = t
        .get("cell_size")
        .and_then(|v| v.as_float())
        .unwrap_or(f64::NAN);
    let top_speed = context[2] / (context[0] * context[1]);
    if top_speed * dt >= cell {
        return Err(format!(
            "the drawn push force {:.3} N, mass {:.3} kg and damping {:.3} /s give a top speed that crosses a cell in one physics step",
            context[2], context[0], context[1]
        ));
    }
    generate::stretch_dim(&mut t, "x", 0.0, w as f64 * cell);
    generate::stretch_dim(&mut t, "y", 0.0, h as f64 * cell);
    Ok((t, text))
}

/// The breadth-first cell route `R → S → I → C → P → D` (every cell, start included).
fn route(m: &Map) -> Vec<(usize, usize)> {
    let mut path = vec![m.start];
    for s in Station::ALL {
        let from = *path.last().expect("starts with R");
        path.extend(cell_path(m, from, m.station(s)).into_iter().skip(1));
    }
    path
}

/// A shortest 4-connected cell path `from → to` (both included); empty if none.
fn cell_path(m: &Map, from: (usize, usize), to: (usize, usize)) -> Vec<(usize, usize)> {
    let n = m.width * m.height;
    let mut prev = vec![usize::MAX; n];
    let idx = |(i, j): (usize, usize)| j * m.width + i;
    let mut queue = std::collections::VecDeque::from([from]);
    prev[idx(from)] = idx(from);
    while let Some((i, j)) = queue.pop_front() {
        if (i, j) == to {
            let mut out = vec![to];
            let mut k = idx(to);
            while k != idx(from) {
                k = prev[k];
                out.push((k % m.width, k / m.width));
            }
            out.reverse();
            return out;
        }
        for (a, b) in [
            (i + 1, j),
            (i.wrapping_sub(1), j),
            (i, j + 1),
            (i, j.wrapping_sub(1)),
        ] {
            if a < m.width && b < m.height && !m.is_blocked(a, b) && prev[idx((a, b))] == usize::MAX
            {
                prev[idx((a, b))] = idx((i, j));
                queue.push_back((a, b));
            }
        }
    }
    Vec::new()
}

/// The solvability criterion (module documentation): the control steps the
/// path-following controller needs to deliver, or why it fails.
pub fn solves(p: &Params) -> Result<usize, String> {
    let path = route(&p.map);
    let mut env = p.build();
    let mut obs = env.reset(0);
    let cell = p.cell_size;
    let mut k = 0; // index of the route cell the robot is on
    for t in 1..=p.max_steps {
        let o = obs.as_slice();
        let here = ((o[0] / cell) as usize, (o[1] / cell) as usize);
        // The furthest route cell ahead (a few cells) that the robot is on.
        if let Some(d) = (k..path.len().min(k + 4)).rev().find(|&i| path[i] == here) {
            k = d;
        }
        let target = path[(k + 1).min(path.len() - 1)];
        let (dx, dy) = (
            target.0 as i64 - here.0 as i64,
            target.1 as i64 - here.1 as i64,
        );
        let action = if path[k] != here {
            // Off the route: back to the cell it left.
            toward(here, path[k])
        } else if dx == 0 && dy == 0 {
            4
        } else {
            toward(here, target)
        };
        let s = env
            .step(action)
            .map_err(|e| format!("the physics failed: {e}"))?;
        if s.terminated {
            return if s.labels.contains(4) {
                Ok(t)
            } else {
                Err("the path-following controller ran the battery empty".into())
            };
        }
        obs = s.obs;
    }
    Err(format!(
        "the path-following controller does not deliver within max_steps = {}",
        p.max_steps
    ))
}

/// The action (north, east, south, west) from cell `a` toward cell `b`,
/// along the axis with the larger difference.
fn toward(a: (usize, usize), b: (usize, usize)) -> usize {
    let (dx, dy) = (b.0 as i64 - a.0 as i64, b.1 as i64 - a.1 as i64);
    if dx.abs() >= dy.abs() {
        if dx > 0 {
            1
        } else {
            3
        }
    } else if dy > 0 {
        0
    } else {
        2
    }
}
