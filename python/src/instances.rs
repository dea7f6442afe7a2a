//! Generated instances from Python: which instance a variant plays (the
//! `instance` / `split` arguments, resolved as `--set <variant>.instance=N`
//! would be), the cycle of instances a vector env plays, and the context
//! features of a world (`context_in_obs`).

use crate::errors::{arg_err, py_err_in};
use cadent::config::{IdRange, Split};
use cadent::env::variants::ContextFeature;
use cadent::{EnvConfig, Error, Variant};
use pyo3::prelude::*;
use std::collections::HashMap;

/// The declared splits of `cfg` as `name (START..END)`, for messages.
fn split_list(cfg: &EnvConfig) -> String {
    cfg.instance_splits()
        .splits()
        .iter()
        .map(|(s, r)| format!("{:?} ({r})", s.name()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The id range of the split called `name`, or a `ValueError` naming
/// `split` and listing this environment's splits.
pub fn split_range(cfg: &EnvConfig, name: &str) -> PyResult<IdRange> {
    Split::from_name(name)
        .and_then(|s| cfg.instance_splits().range(s))
        .ok_or_else(|| {
            arg_err(
                "split",
                format!(
                    "{} has no split {name:?}: its splits are {}",
                    cfg.file.env.kind.name(),
                    split_list(cfg)
                ),
            )
        })
}

/// `cfg` with `variant` playing generated instance `id` (the other variant
/// as `cfg` has it), validated as a file would be.
fn set_instance(cfg: &EnvConfig, variant: Variant, id: u64) -> Result<EnvConfig, Error> {
    let (source, target) = match variant {
        Variant::Source => (Some(id), cfg.instance(Variant::Target)),
        Variant::Target => (cfg.instance(Variant::Source), Some(id)),
    };
    cfg.with_instances(source, target)
}

/// The refusal of an environment without a generator: its file rejects
/// the key `<variant>.instance` itself (the classic mountain car).
fn refusal(e: &Error, variant: Variant) -> Option<&str> {
    match e {
        Error::Config(c) if c.key == format!("{variant}.instance") => Some(&c.message),
        _ => None,
    }
}

fn no_generator(cfg: &EnvConfig, arg: &str, why: &str) -> PyErr {
    arg_err(
        arg,
        format!(
            "{} has no generated instances ({why}): leave `instance` and `split` out (None)",
            cfg.file.env.kind.name()
        ),
    )
}

/// What an error about instance `id` (from argument `arg`) starts with.
fn instance_prefix(arg: &str, id: u64) -> String {
    match arg {
        "instance" => format!("instance {id}: "),
        _ => format!("{arg}: instance {id}: "),
    }
}

/// `cfg` with `variant` playing generated instance `id`; errors are
/// `ValueError`s naming `arg`.
pub fn with_instance(cfg: &EnvConfig, variant: Variant, id: u64, arg: &str) -> PyResult<EnvConfig> {
    set_instance(cfg, variant, id).map_err(|e| match refusal(&e, variant) {
        Some(why) => no_generator(cfg, arg, why),
        None => py_err_in(&instance_prefix(arg, id), e),
    })
}

/// `err` (a bad split, an id outside it), or, on an environment without a
/// generator, that refusal instead: it is the first thing to fix.
fn or_no_generator(cfg: &EnvConfig, variant: Variant, arg: &str, err: PyErr) -> PyErr {
    let first = cfg.instance_splits().splits().first().map(|(_, r)| r.start);
    match first.map(|id| set_instance(cfg, variant, id)) {
        Some(Err(e)) => match refusal(&e, variant) {
            Some(why) => no_generator(cfg, arg, why),
            None => err,
        },
        _ => err,
    }
}

/// Refuses `instance`/`split` when the overrides already select an
/// instance of `variant` (two answers to one question).
fn check_unset(cfg: &EnvConfig, variant: Variant, arg: &str) -> PyResult<()> {
    match cfg.instance(variant) {
        Some(n) => Err(arg_err(
            arg,
            format!("the overrides already set `{variant}.instance = {n}`: give one or the other"),
        )),
        None => Ok(()),
    }
}

/// The configuration a single environment plays: `cfg` itself without
/// `instance` and `split`; else `variant` set to instance `instance`, which
/// must lie in `split` if one is named (`split` alone: its first id).
pub fn select(
    cfg: EnvConfig,
    variant: Variant,
    instance: Option<u64>,
    split: Option<&str>,
) -> PyResult<EnvConfig> {
    let arg = if instance.is_some() {
        "instance"
    } else {
        "split"
    };
    if instance.is_some() || split.is_some() {
        check_unset(&cfg, variant, arg)?;
    }
    let id = match (instance, split) {
        (None, None) => return Ok(cfg),
        (Some(id), None) => id,
        (_, Some(name)) => {
            let r = split_range(&cfg, name).map_err(|e| or_no_generator(&cfg, variant, arg, e))?;
            match instance {
                None => r.start,
                Some(id) if r.contains(id) => id,
                Some(id) => {
                    let e = not_in("instance", id, name, r);
                    return Err(or_no_generator(&cfg, variant, arg, e));
                }
            }
        }
    };
    with_instance(&cfg, variant, id, arg)
}

fn not_in(arg: &str, id: u64, split: &str, r: IdRange) -> PyErr {
    arg_err(
        arg,
        format!(
            "{id} is not in split {split:?}: its ids are {r} ({} to {})",
            r.start,
            r.end - 1
        ),
    )
}

/// The instance ids a vector env cycles through: `instances` (each in
/// `split` if one is named), or every id of `split`, or `[instance]`, with
/// the argument that gave them (for later errors); `None` (the hand-made
/// world) when none is given.
pub fn cycle(
    cfg: &EnvConfig,
    variant: Variant,
    instance: Option<u64>,
    instances: Option<Vec<u64>>,
    split: Option<&str>,
) -> PyResult<Option<(Vec<u64>, &'static str)>> {
    if instance.is_some() && instances.is_some() {
        return Err(arg_err(
            "instances",
            "give `instance` (one id for every sub-environment) or `instances` (a list to cycle through), not both",
        ));
    }
    let arg = match (&instance, &instances) {
        (Some(_), _) => "instance",
        (_, Some(_)) => "instances",
        _ => "split",
    };
    let list = instances.or(instance.map(|i| vec![i]));
    if list.is_none() && split.is_none() {
        return Ok(None);
    }
    check_unset(cfg, variant, arg)?;
    if list.as_ref().is_some_and(|l| l.is_empty()) {
        return Err(arg_err(
            "instances",
            "an empty list: give at least one instance id",
        ));
    }
    let Some(name) = split else {
        return Ok(list.map(|l| (l, arg)));
    };
    let r = split_range(cfg, name).map_err(|e| or_no_generator(cfg, variant, arg, e))?;
    match list {
        None => Ok(Some(((r.start..r.end).collect(), arg))),
        Some(l) => match l.iter().find(|&&id| !r.contains(id)) {
            Some(&id) => Err(or_no_generator(cfg, variant, arg, not_in(arg, id, name, r))),
            None => Ok(Some((l, arg))),
        },
    }
}

/// One world a vector env's sub-environments play: a generated instance
/// (`id`) or the hand-made world (`None`), its configuration, context
/// features, observation bounds and tabular state count.
pub struct World {
    pub id: Option<u64>,
    pub cfg: EnvConfig,
    pub context: Vec<ContextFeature>,
    pub obs: Vec<(f64, f64)>,
    pub n_states: usize,
}

impl World {
    pub fn new(cfg: EnvConfig, variant: Variant) -> Result<World, Error> {
        let env = cfg.build(variant)?;
        let spec = env.spec();
        Ok(World {
            id: cfg.instance(variant),
            context: cfg.context_features(variant),
            obs: spec.obs.iter().map(|o| (o.low, o.high)).collect(),
            n_states: spec.n_states,
            cfg,
        })
    }
}

/// The distinct worlds of `ids` (each generated once, in first-seen
/// order; on `pool`'s threads if there is one, which changes nothing but
/// the time) and, for every position of `ids`, the index of its world.
pub fn worlds(
    base: &EnvConfig,
    variant: Variant,
    ids: &[u64],
    arg: &str,
    pool: Option<&rayon::ThreadPool>,
) -> PyResult<(Vec<World>, Vec<usize>)> {
    let mut index: HashMap<u64, usize> = HashMap::new();
    let mut distinct = Vec::new();
    let order = ids
        .iter()
        .map(|&id| {
            *index.entry(id).or_insert_with(|| {
                distinct.push(id);
                distinct.len() - 1
            })
        })
        .collect();
    let make = |&id: &u64| {
        let cfg = with_instance(base, variant, id, arg)?;
        World::new(cfg, variant).map_err(|e| py_err_in(&instance_prefix(arg, id), e))
    };
    let made: Vec<PyResult<World>> = match pool {
        None => distinct.iter().map(make).collect(),
        Some(pool) => {
            use rayon::prelude::*;
            pool.install(|| distinct.par_iter().map(make).collect())
        }
    };
    // The first failing id's error, whatever the thread count.
    let worlds = made.into_iter().collect::<PyResult<Vec<World>>>()?;
    Ok((worlds, order))
}
