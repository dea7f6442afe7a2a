//! The Mountain Car Collection generator: instance `N` of a variant is a
//! terrain, item positions and a physics context drawn from `[generator]`;
//! every other key (battery, rover radius, damping, time step, step limit,
//! start interval, the discretizer's bins) is the variant's own.
//!
//! **Terrain.** Keypoints joined by half-cosines, as a hand-made terrain:
//! the left wall's hill top `(−left_width, left_height)`, the valley floor
//! `(0, 0)`, `bumps` hills of `bump_height` between the valley and the
//! summit (each a top and a dip to 60 % of its height), the summit's foot
//! `(right_width, summit_height)` and a flat plateau of `plateau` metres to
//! the right wall. The discretizer's `x` dimension follows the terrain: it
//! spans the instance's walls with the variant's bin width.
//!
//! **Items**, at increasing altitude in the automaton's order: three
//! altitudes `a1 < a2 < a3` drawn uniformly from `item_altitude` (fractions
//! of the lower of the left hill and the summit) and sorted; the power cell
//! where the surface first reaches `a1` left of the valley, the sensor
//! array where it first reaches `a2` right of it, the data crystal where it
//! first reaches `a3` on the left; the base station in the middle of the
//! plateau.
//!
//! **Physics context** ([`CONTEXT`]): gravity, rover mass, friction and
//! engine force, each drawn from its declared range: inside its training
//! part, outside it, or anywhere in it, by the split the id belongs to
//! ([`crate::env::generate::splits`], Kirk et al. 2021).
//!
//! **Solvability criterion** ([`solves`]): an energy-pumping controller
//! delivers every part within the variant's `max_steps`, in the real rapier
//! world of the instance (its battery and `on_empty` rule included). From
//! the start of reset seed 0, it pushes in the direction of the rover's
//! velocity (`|vx| > 0.05` m/s; this adds energy on every swing, the
//! classic way to climb out of a mountain-car valley), and from (near) rest
//! it pushes toward the next item. A candidate it fails on is redrawn from
//! the same stream. The criterion is sufficient, not necessary: a learner
//! may find faster or cheaper ways.
//!
//! | key | default | meaning |
//! |---|---|---|
//! | `seed` | 0 | generator seed (with the variant and the id, the instance's ChaCha8 stream) |
//! | `max_tries` | 1000 | candidates drawn before the instance is refused as impossible (exit 2) |
//! | `left_width` | `[6.0, 8.0]` | m, valley floor to the left wall |
//! | `left_height` | `[2.5, 4.0]` | m, the left hill's top |
//! | `right_width` | `[6.5, 9.5]` | m, valley floor to the summit's foot |
//! | `summit_height` | `[4.0, 5.0]` | m |
//! | `plateau` | `[1.0, 1.5]` | m, summit plateau, at least two rover radii |
//! | `bumps` | `[0, 1]` | hills between the valley and the summit, integers in `[0, 3]` |
//! | `bump_height` | `[0.4, 1.2]` | m, below the summit |
//! | `item_altitude` | `[0.15, 0.85]` | fractions in `[0.05, 0.95]` |
//! | `gravity` | `[8.5, 12.0]` | m/s², context feature |
//! | `mass` | `[0.8, 1.4]` | kg, context feature |
//! | `friction` | `[0.5, 1.0]` | context feature |
//! | `engine_force` | `[4.5, 7.0]` | N, context feature |
//!
//! Every key may be set per variant in `[generator.source]` / `[generator.target]`.

use super::config::{parse_table, Params};
use super::world::Terrain;
use crate::env::context::EnvContext;
use crate::env::generate::{self, check_count, check_span, sample_context, uniform, Count, Span};
use crate::env::variants::{BuildEnv, ContextFeature, Landmark, WorldInfo};
use crate::env::Variant;
use crate::error::ConfigError;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

/// The context features an instance samples, in order (the keys of
/// `[<variant>.physics]` they set).
pub const CONTEXT: &[&str] = &["gravity", "mass", "friction", "engine_force"];

/// `[generator]` of a `mountain_car_collection` file, for one variant.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneratorFile {
    #[serde(default = "generate::default_seed")]
    pub seed: u64,
    #[serde(default = "generate::default_max_tries")]
    pub max_tries: u64,
    #[serde(default = "d_left_width")]
    pub left_width: Span,
    #[serde(default = "d_left_height")]
    pub left_height: Span,
    #[serde(default = "d_right_width")]
    pub right_width: Span,
    #[serde(default = "d_summit_height")]
    pub summit_height: Span,
    #[serde(default = "d_plateau")]
    pub plateau: Span,
    #[serde(default = "d_bumps")]
    pub bumps: Count,
    #[serde(default = "d_bump_height")]
    pub bump_height: Span,
    #[serde(default = "d_item_altitude")]
    pub item_altitude: Span,
    #[serde(default = "d_gravity")]
    pub gravity: Span,
    #[serde(default = "d_mass")]
    pub mass: Span,
    #[serde(default = "d_friction")]
    pub friction: Span,
    #[serde(default = "d_engine_force")]
    pub engine_force: Span,
}

fn d_left_width() -> Span {
    [6.0, 8.0]
}
fn d_left_height() -> Span {
    [2.5, 4.0]
}
fn d_right_width() -> Span {
    [6.5, 9.5]
}
fn d_summit_height() -> Span {
    [4.0, 5.0]
}
fn d_plateau() -> Span {
    [1.0, 1.5]
}
fn d_bumps() -> Count {
    [0, 1]
}
fn d_bump_height() -> Span {
    [0.4, 1.2]
}
fn d_item_altitude() -> Span {
    [0.15, 0.85]
}
fn d_gravity() -> Span {
    [8.5, 12.0]
}
fn d_mass() -> Span {
    [0.8, 1.4]
}
fn d_friction() -> Span {
    [0.5, 1.0]
}
fn d_engine_force() -> Span {
    [4.5, 7.0]
}

impl GeneratorFile {
    /// The declared ranges of the [`CONTEXT`] features, in order.
    pub fn context_spans(&self) -> [Span; 4] {
        [self.gravity, self.mass, self.friction, self.engine_force]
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
    for (k, s, lo, hi) in [
        ("left_width", g.left_width, 0.5, 1e4),
        ("left_height", g.left_height, 0.1, 1e4),
        ("right_width", g.right_width, 0.5, 1e4),
        ("summit_height", g.summit_height, 0.1, 1e4),
        ("plateau", g.plateau, 0.01, 1e4),
        ("bump_height", g.bump_height, 0.01, 1e4),
        ("item_altitude", g.item_altitude, 0.05, 0.95),
        ("gravity", g.gravity, 0.01, 1000.0),
        ("mass", g.mass, 1e-3, 1e6),
        ("friction", g.friction, 0.0, 100.0),
        ("engine_force", g.engine_force, 1e-3, 1e6),
    ] {
        check_span(&c(k), k, s, lo, hi)?;
    }
    check_count(&c("bumps"), "bumps", g.bumps, 0, 3)?;
    Ok(g)
}

impl WorldInfo for Params {
    /// [`CONTEXT`], valued from the variant's physics, bounded by the
    /// declared ranges (widened to the value of a hand-made world outside them).
    fn context(&self) -> Vec<ContextFeature> {
        let ph = &self.physics;
        let values = [ph.gravity, ph.mass, ph.friction, ph.engine_force];
        crate::env::generate::context_features(CONTEXT, &values, &self.context_spans)
    }

    /// On `x`: the walls (`left_end`, `right_end`), the valley floor (the
    /// lowest keypoint, `valley`), the summit's foot (the first keypoint of
    /// the highest, `summit`) and the four items by name.
    fn landmarks(&self) -> Vec<Landmark> {
        let kp = &self.terrain.keypoints;
        let lowest = kp
            .iter()
            .min_by(|a, b| a[1].total_cmp(&b[1]))
            .expect(">= 2 keypoints");
        let top = kp.iter().map(|k| k[1]).fold(f64::NEG_INFINITY, f64::max);
        let summit = kp.iter().find(|k| k[1] == top).expect(">= 2 keypoints");
        let i = &self.items;
        [
            ("left_end", kp[0][0]),
            ("valley", lowest[0]),
            ("summit", summit[0]),
            ("right_end", kp[kp.len() - 1][0]),
            ("power_cell", i.power_cell),
            ("sensor_array", i.sensor_array),
            ("data_crystal", i.data_crystal),
            ("base_station", i.base_station),
        ]
        .into_iter()
        .map(|(name, value)| Landmark {
            dim: "x".into(),
            name: name.into(),
            value,
        })
        .collect()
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
    generate::retry(&ctx.label, v, id, g.max_tries, |_| {
        let t = match draw(&mut rng, g, ctx.table(v), regime, train) {
            Ok(t) => t,
            Err(why) => return Ok(Err(why)),
        };
        let p = parse_table(ctx, v, &t)?;
        Ok(solves(&p).map(|_| p))
    })
}

/// One candidate: the variant's table with the drawn terrain, items and
/// physics, or why the draw has no valid item positions.
fn draw(
    rng: &mut ChaCha8Rng,
    g: &GeneratorFile,
    base: &toml::Table,
    regime: generate::splits::Regime,
    train: (f64, f64),
) -> Result<toml::Table, String> {
    let lw = uniform(rng, g.left_width);
    let lh = uniform(rng, g.left_height);
    let rw = uniform(rng, g.right_width);
    let sh = uniform(rng, g.summit_height);
    let pl = uniform(rng, g.plateau);
    let nb = generate::uniform_count(rng, g.bumps) as usize;
    let mut kp = vec![[-lw, lh], [0.0, 0.0]];
    let seg = 0.55 * rw / nb.max(1) as f64;
    for k in 0..nb {
        let start = 0.2 * rw + k as f64 * seg;
        let h = uniform(rng, g.bump_height).min(0.9 * sh);
        kp.push([start + 0.4 * seg, h]);
        kp.push([start + 0.8 * seg, 0.6 * h]);
    }
    kp.push([rw, sh]);
    kp.push([rw + pl, sh]);
    let mut alt = [0.0; 3];
    for a in &mut alt {
        *a = uniform(rng, g.item_altitude) * lh.min(sh);
    }
    alt.sort_by(f64::total_cmp);
    let context = sample_context(rng, &g.context_spans(), regime, train);

    let surface = Terrain::new(&kp, 0.01);
    let first = |alt: f64, dir: f64| -> Option<f64> {
        let n = ((if dir < 0.0 { lw } else { rw }) / 0.01) as usize;
        (1..=n)
            .map(|i| dir * i as f64 * 0.01)
            .find(|&x| surface.height(x) >= alt)
    };
    let missing = || "an item altitude is not reached on its side of the valley".to_string();
    let pc = first(alt[0], -1.0).ok_or_else(missing)?;
    let sa = first(alt[1], 1.0).ok_or_else(missing)?;
    let dc = first(alt[2], -1.0).ok_or_else(missing)?;

    let mut t = base.clone();
    let set = |t: &mut toml::Table, path: &[&str], v: toml::Value| {
        let mut cur = t;
        for p in &path[..path.len() - 1] {
            cur = cur
                .entry(p.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .expect("a table");
        }
        cur.insert(path[path.len() - 1].to_string(), v);
    };
    let f = toml::Value::Float;
    let points = kp
        .iter()
        .map(|[x, y]| toml::Value::Array(vec![f(*x), f(*y)]))
        .collect();
    set(
        &mut t,
        &["terrain", "keypoints"],
        toml::Value::Array(points),
    );
    for (k, x) in [
        ("power_cell", pc),
        ("sensor_array", sa),
        ("data_crystal", dc),
        ("base_station", rw + 0.5 * pl),
    ] {
        set(&mut t, &["items", k], f(x));
    }
    for (k, x) in CONTEXT.iter().zip(&context) {
        set(&mut t, &["physics", k], f(*x));
    }
    generate::stretch_dim(&mut t, "x", -lw, rw + pl);
    Ok(t)
}

/// `|vx|` below which the controller counts the rover as at rest (m/s).
const AT_REST: f64 = 0.05;

/// The solvability criterion (module documentation): the control steps the
/// energy-pumping controller needs to deliver every part, or why it fails.
pub fn solves(p: &Params) -> Result<usize, String> {
    let mut env = p.build();
    let mut obs = env.reset(0);
    let items = [
        p.items.power_cell,
        p.items.sensor_array,
        p.items.data_crystal,
        p.items.base_station,
    ];
    for t in 1..=p.max_steps {
        let o = obs.as_slice();
        let (x, vx) = (o[0], o[2]);
        let collected = o[6..9].iter().filter(|&&f| f > 0.5).count();
        let push_right = if vx.abs() > AT_REST {
            vx > 0.0
        } else {
            items[collected] > x
        };
        let s = env
            .step(if push_right { 2 } else { 0 })
            .map_err(|e| format!("the physics failed: {e}"))?;
        if s.terminated {
            return if s.labels.contains(3) {
                Ok(t)
            } else {
                Err("the controller's episode ended without the delivery (battery)".into())
            };
        }
        obs = s.obs;
    }
    Err(format!(
        "the energy-pumping controller does not deliver within max_steps = {}",
        p.max_steps
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn context_spans_follow_the_declared_order() {
        let g = settings(&toml::Table::new(), Variant::Target, "f").unwrap();
        assert_eq!(g.context_spans()[0], d_gravity());
        assert_eq!(g.context_spans()[3], d_engine_force());
    }

    #[test]
    fn bad_ranges_are_refused_naming_the_key() {
        let t: toml::Table = "gravity = [12.0, 8.0]".parse().unwrap();
        let e = settings(&t, Variant::Target, "f").unwrap_err();
        assert_eq!(e.key, "generator.gravity");
        let t: toml::Table = "[source]\nbumps = [0, 9]".parse().unwrap();
        let e = settings(&t, Variant::Source, "f").unwrap_err();
        assert_eq!(e.key, "generator.source.bumps[1]");
    }
}
