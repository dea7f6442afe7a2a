//! What a task-blind variant (`observation = "task_blind"`,
//! [`crate::env::Observation`]) changes in a file's inter-task mapping χ
//! (`docs/METHODS.md` §9, `docs/ENVIRONMENTS.md`, "Task-blind variants").
//!
//! χ reads the source's tabular dimensions by name. A task-blind variant
//! hides the automaton's features, so a `[mapping]` entry for one of them
//! (`mapping.has_scanner = {}`) may name a dimension that is gone:
//!
//! - gone from both variants: the entry is dropped (there is nothing to map);
//! - gone from the target only (a task-blind student, a full teacher): χ
//!   cannot give the source dimension a value, so the mapping is an error,
//!   reported when a method needs it (`q_reuse`, `policy_reuse`, the
//!   mapped potentials and policy terms), never on load: the methods that
//!   do not read χ (`no_transfer`, `crm`, `ad`, `cadent`, ...) run.

use super::{context, EnvFile, Origin};
use crate::env::generate::splits::Instances;
use crate::env::observation::{Observation, KEY};
use crate::env::registry;
use crate::env::{EnvFactory, Variant};
use crate::error::{ConfigError, Result};
use crate::mapping::MappingFile;

/// The observation a variant table asks for (an invalid value was already
/// reported by the variant's parser).
pub fn observation(table: &toml::Table) -> Observation {
    match table.get(KEY).and_then(|v| v.as_str()) {
        Some("task_blind") => Observation::TaskBlind,
        _ => Observation::Full,
    }
}

/// Whether a variant of `file` is task-blind.
pub fn any_blind(file: &EnvFile) -> bool {
    observation(&file.source).is_blind() || observation(&file.target).is_blind()
}

/// The source's tabular dimensions with every variant full (the file
/// without its `observation` keys, as written: call it before the DFA of a
/// task-blind variant replaces the file's).
pub fn full_source_dims(
    file: &EnvFile,
    origin: &Origin,
    instances: &Instances,
) -> Result<Vec<String>> {
    let mut full = file.clone();
    full.source.remove(KEY);
    full.target.remove(KEY);
    let full = registry::parse(file.env.kind, &context(&full, origin, instances))?;
    Ok(names(&*full, Variant::Source))
}

fn names(f: &dyn EnvFactory, v: Variant) -> Vec<String> {
    f.state_space(v)
        .map(|s| s.dims().iter().map(|d| d.name.clone()).collect())
        .unwrap_or_default()
}

/// `mapping` without the entries for dimensions that the full source has
/// (`full_source`) but that neither variant of `factory` has.
pub fn drop_hidden(
    mapping: MappingFile,
    full_source: &[String],
    factory: &dyn EnvFactory,
) -> MappingFile {
    let (source, target) = (
        names(factory, Variant::Source),
        names(factory, Variant::Target),
    );
    mapping
        .into_iter()
        .filter(|(k, _)| !(full_source.contains(k) && !source.contains(k) && !target.contains(k)))
        .collect()
}

/// The mapping's error with what a task-blind variant has to do with it.
pub fn explain(e: ConfigError, file: &EnvFile) -> ConfigError {
    let (s, t) = (observation(&file.source), observation(&file.target));
    if s == t {
        return e;
    }
    let (blind, full) = if t.is_blind() {
        (Variant::Target, Variant::Source)
    } else {
        (Variant::Source, Variant::Target)
    };
    let mut e = e;
    e.message = format!(
        "{} (the {blind} is task-blind and the {full} is not: χ cannot read a dimension the task-blind {blind} hides; set {full}.{KEY} = \"task_blind\" too, or give the entry a constant `value`)",
        e.message
    );
    e
}
