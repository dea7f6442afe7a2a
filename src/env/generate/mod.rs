//! Task instances: what every environment's generator shares.
//!
//! An environment file's `[generator]` table declares how an integer
//! *instance id* becomes a complete source or target world with the file's
//! automaton and labels (`source.instance = N` / `target.instance = N`
//! select one; `docs/ENVIRONMENTS.md` describes each generator). This module
//! holds the parts common to all of them:
//!
//! - [`instance_rng`]: the one random stream of an instance, ChaCha8 seeded
//!   from `(generator.seed, variant, id)`, so the same id is the same world on
//!   every machine and whatever the thread count;
//! - [`variant_table`]: `[generator]` with `[generator.source]` or
//!   `[generator.target]` laid over it (a key there replaces the shared one
//!   for that variant's instances);
//! - [`Span`]/[`Count`]: the `[lo, hi]` ranges a generator samples, and the
//!   context features of the physics worlds drawn inside or outside their
//!   training part ([`sample_context`], after Kirk et al. 2021);
//! - [`retry`]: deterministic retries until the environment's solvability
//!   criterion holds, bounded by `generator.max_tries` (then an input error:
//!   the ranges make a solvable instance impossible or too rare);
//! - [`grid`]: the solvability check of the grid worlds.

pub mod grid;
pub mod splits;

use crate::env::Variant;
use crate::error::{check::Checker, ConfigError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::de::DeserializeOwned;
use splits::Regime;

/// Default `generator.seed`.
pub fn default_seed() -> u64 {
    0
}

/// Default `generator.max_tries`: candidates drawn before giving up.
pub fn default_max_tries() -> u64 {
    1000
}

/// Largest `generator.max_tries`.
pub const MAX_TRIES: u64 = 1_000_000;

/// The random stream of instance `id` of `variant`: ChaCha8 seeded with the
/// 32 bytes `seed (u64 LE) ‖ variant (0 source, 1 target, u64 LE) ‖ id (u64
/// LE) ‖ "cadent-i"`. Every draw of the instance (layout, physics, retries)
/// comes from it, in a fixed order.
pub fn instance_rng(seed: u64, variant: Variant, id: u64) -> ChaCha8Rng {
    let mut s = [0u8; 32];
    s[..8].copy_from_slice(&seed.to_le_bytes());
    let v: u64 = match variant {
        Variant::Source => 0,
        Variant::Target => 1,
    };
    s[8..16].copy_from_slice(&v.to_le_bytes());
    s[16..24].copy_from_slice(&id.to_le_bytes());
    s[24..].copy_from_slice(b"cadent-i");
    ChaCha8Rng::from_seed(s)
}

/// `[generator]` as one variant's generator reads it: the shared keys with
/// `[generator.<variant>]`'s keys laid over them (the other variant's table
/// dropped).
pub fn variant_table(generator: &toml::Table, v: Variant) -> toml::Table {
    let mut t: toml::Table = generator
        .iter()
        .filter(|(k, _)| *k != "source" && *k != "target")
        .map(|(k, x)| (k.clone(), x.clone()))
        .collect();
    if let Some(toml::Value::Table(o)) = generator.get(v.name()) {
        for (k, x) in o {
            t.insert(k.clone(), x.clone());
        }
    }
    t
}

/// The typed generator settings of variant `v` (unknown keys refused);
/// errors name `generator.<key>`, or `generator.<variant>.<key>` for a key
/// set there.
pub fn parse_table<T: DeserializeOwned>(
    generator: &toml::Table,
    v: Variant,
    file: &str,
) -> Result<T, ConfigError> {
    for other in Variant::ALL {
        if let Some(x) = generator.get(other.name()) {
            if !x.is_table() {
                return Err(ConfigError::new(
                    file,
                    format!("generator.{other}"),
                    "must be a table: [generator.source] / [generator.target] override keys of [generator] for that variant's instances",
                ));
            }
        }
    }
    let t = variant_table(generator, v);
    let sub = generator.get(v.name()).and_then(|x| x.as_table());
    crate::env::context::deserialize_table::<T>(&t, file, "generator").map_err(|mut e| {
        let first = e.key.strip_prefix("generator.").unwrap_or("");
        let first = first.split(['.', '[']).next().unwrap_or("");
        if sub.is_some_and(|s| s.contains_key(first)) {
            e.key = format!("generator.{v}.{}", &e.key["generator.".len()..]);
        }
        e
    })
}

/// A checker for the generator keys of variant `v`.
pub fn checker<'a>(file: &'a str, generator: &toml::Table, v: Variant, key: &str) -> Checker<'a> {
    let set_in_variant = generator
        .get(v.name())
        .and_then(|x| x.as_table())
        .is_some_and(|s| s.contains_key(key));
    Checker::new(
        file,
        if set_in_variant {
            format!("generator.{v}")
        } else {
            "generator".to_string()
        },
    )
}

/// Sets the discretizer dimension called `name` of a raw variant table
/// (`discretizer.dims`, a binned one) to `[low, high]`, keeping its bin
/// width (at least one bin): how a generated world's discretizer follows
/// its extent. A table without such a dimension is left as it is.
pub fn stretch_dim(table: &mut toml::Table, name: &str, low: f64, high: f64) {
    let Some(dims) = table
        .get_mut("discretizer")
        .and_then(|d| d.get_mut("dims"))
        .and_then(|d| d.as_array_mut())
    else {
        return;
    };
    for d in dims.iter_mut().filter_map(|d| d.as_table_mut()) {
        if d.get("name").and_then(|n| n.as_str()) != Some(name) {
            continue;
        }
        let num = |k: &str| {
            d.get(k)
                .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
        };
        let (Some(lo), Some(hi), Some(bins)) = (num("low"), num("high"), num("bins")) else {
            continue;
        };
        let width = (hi - lo) / bins;
        let n = if width > 0.0 {
            ((high - low) / width).round().max(1.0)
        } else {
            bins
        };
        d.insert("low".into(), toml::Value::Float(low));
        d.insert("high".into(), toml::Value::Float(high));
        d.insert("bins".into(), toml::Value::Integer(n as i64));
    }
}

/// A closed range `[lo, hi]` of reals a generator samples uniformly.
pub type Span = [f64; 2];

/// The context features `names`, valued `values`, each bounded by its
/// declared range in `spans`, widened to its value where a hand-made world
/// lies outside it.
pub fn context_features(
    names: &[&'static str],
    values: &[f64],
    spans: &[Span],
) -> Vec<crate::env::variants::ContextFeature> {
    names
        .iter()
        .zip(values)
        .zip(spans)
        .map(
            |((&name, &value), s)| crate::env::variants::ContextFeature {
                name,
                value,
                low: s[0].min(value),
                high: s[1].max(value),
            },
        )
        .collect()
}

/// A closed range `[lo, hi]` of integers a generator samples uniformly.
pub type Count = [u64; 2];

/// Checks a [`Span`]: finite, `lo <= hi`, inside `[min, max]`.
pub fn check_span(c: &Checker, key: &str, s: Span, min: f64, max: f64) -> Result<(), ConfigError> {
    c.closed(&format!("{key}[0]"), s[0], min, max)?;
    c.closed(&format!("{key}[1]"), s[1], min, max)?;
    if s[0] > s[1] {
        return Err(c.err(
            key,
            format!(
                "[{}, {}]: the lower end must be <= the upper end",
                s[0], s[1]
            ),
        ));
    }
    Ok(())
}

/// Checks a [`Count`]: `lo <= hi`, inside `[min, max]`.
pub fn check_count(
    c: &Checker,
    key: &str,
    s: Count,
    min: u64,
    max: u64,
) -> Result<(), ConfigError> {
    c.count(&format!("{key}[0]"), s[0], min, max)?;
    c.count(&format!("{key}[1]"), s[1], min, max)?;
    if s[0] > s[1] {
        return Err(c.err(
            key,
            format!(
                "[{}, {}]: the lower end must be <= the upper end",
                s[0], s[1]
            ),
        ));
    }
    Ok(())
}

/// A uniform draw from `s` (`s[0]` itself when the range is a point).
pub fn uniform(rng: &mut ChaCha8Rng, s: Span) -> f64 {
    let u: f64 = rng.random();
    s[0] + u * (s[1] - s[0])
}

/// A uniform integer draw from `s`.
pub fn uniform_count(rng: &mut ChaCha8Rng, s: Count) -> u64 {
    rng.random_range(s[0]..=s[1])
}

/// One context feature's declared range and training part.
fn inside(s: Span, (a, b): (f64, f64)) -> Span {
    let w = s[1] - s[0];
    [s[0] + a * w, s[0] + b * w]
}

/// A draw from `s` outside its training part `[a, b]` (fractions): uniform
/// over the two outer pieces together.
fn outside(rng: &mut ChaCha8Rng, s: Span, (a, b): (f64, f64)) -> f64 {
    let w = s[1] - s[0];
    let u: f64 = rng.random::<f64>() * (a + 1.0 - b);
    if u < a {
        s[0] + u * w
    } else {
        s[0] + (b + (u - a)) * w
    }
}

/// The context features of one instance, drawn from their declared ranges
/// `spans` by `regime` ([`splits::Regime`]) with training part `train`
/// (`[instances] context_train`): inside it, one feature (drawn first,
/// uniformly) outside, every feature outside, or the whole range.
pub fn sample_context(
    rng: &mut ChaCha8Rng,
    spans: &[Span],
    regime: Regime,
    train: (f64, f64),
) -> Vec<f64> {
    let out_one = match regime {
        Regime::OneOutside => Some(rng.random_range(0..spans.len())),
        _ => None,
    };
    spans
        .iter()
        .enumerate()
        .map(|(i, &s)| match regime {
            Regime::Full => uniform(rng, s),
            Regime::Inside => uniform(rng, inside(s, train)),
            Regime::AllOutside => outside(rng, s, train),
            Regime::OneOutside if out_one == Some(i) => outside(rng, s, train),
            Regime::OneOutside => uniform(rng, inside(s, train)),
        })
        .collect()
}

/// Draws candidates with `attempt` (given the try number, from 0) until one
/// is accepted (`Ok(Ok(_))`), at most `max_tries` times; `Ok(Err(why))`
/// rejects a candidate. After `max_tries` rejections: an input error at
/// `generator` naming the variant, the instance and the last reason.
pub fn retry<T>(
    file: &str,
    v: Variant,
    id: u64,
    max_tries: u64,
    mut attempt: impl FnMut(u64) -> Result<Result<T, String>, ConfigError>,
) -> Result<T, ConfigError> {
    let mut last = String::new();
    for k in 0..max_tries {
        match attempt(k)? {
            Ok(t) => return Ok(t),
            Err(why) => last = why,
        }
    }
    Err(ConfigError::new(
        file,
        "generator",
        format!(
            "{v}.instance = {id}: no solvable instance in {max_tries} tries (generator.max_tries); the last candidate failed: {last}. The [generator] ranges make a solvable {v} world impossible or too rare: widen them, or raise {v}.max_steps"
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_by_seed_variant_and_id_and_are_fixed() {
        let first = |s, v, i| instance_rng(s, v, i).random::<u64>();
        let a = first(0, Variant::Target, 7);
        assert_eq!(a, first(0, Variant::Target, 7));
        assert_ne!(a, first(1, Variant::Target, 7));
        assert_ne!(a, first(0, Variant::Source, 7));
        assert_ne!(a, first(0, Variant::Target, 8));
    }

    #[test]
    fn variant_tables_override_shared_keys() {
        let g: toml::Table = "a = 1\nb = 2\n[target]\nb = 3\n[source]\na = 9\n"
            .parse()
            .unwrap();
        let t = variant_table(&g, Variant::Target);
        assert_eq!(
            (t["a"].as_integer(), t["b"].as_integer()),
            (Some(1), Some(3))
        );
        assert!(!t.contains_key("source") && !t.contains_key("target"));
        let s = variant_table(&g, Variant::Source);
        assert_eq!(
            (s["a"].as_integer(), s["b"].as_integer()),
            (Some(9), Some(2))
        );
    }

    #[test]
    fn context_regimes_stay_inside_or_outside_the_training_part() {
        let spans = [[0.0, 10.0], [100.0, 200.0]];
        let train = (0.0, 0.5);
        let mut rng = instance_rng(0, Variant::Target, 0);
        for _ in 0..200 {
            let v = sample_context(&mut rng, &spans, Regime::Inside, train);
            assert!(v[0] <= 5.0 && v[1] <= 150.0, "{v:?}");
            let v = sample_context(&mut rng, &spans, Regime::AllOutside, train);
            assert!(v[0] >= 5.0 && v[1] >= 150.0, "{v:?}");
            let v = sample_context(&mut rng, &spans, Regime::OneOutside, train);
            let out = usize::from(v[0] > 5.0) + usize::from(v[1] > 150.0);
            assert_eq!(out, 1, "{v:?}");
        }
        // Two-sided training part: the outside is both tails.
        let (mut lo, mut hi) = (false, false);
        for _ in 0..200 {
            let v = sample_context(&mut rng, &spans[..1], Regime::AllOutside, (0.25, 0.75));
            assert!(v[0] <= 2.5 || v[0] >= 7.5, "{v:?}");
            lo |= v[0] <= 2.5;
            hi |= v[0] >= 7.5;
        }
        assert!(lo && hi);
    }
}
