//! `[task]`: the task as an LTLf formula over the environment's labels
//! ([`crate::dfa::ltlf`], docs/AUTOMATA.md).
//!
//! ```toml
//! [task]
//! ltlf = "F (scanner & F (scan & F deliver))"
//! ```
//!
//! With a `[dfa]` in the same file, the formula states the task and is
//! checked on load: its automaton must have the `[dfa]`'s language (the
//! equivalence check of [`crate::dfa::equivalence`]); the runs learn with the
//! `[dfa]`, and the configuration hash leaves the formula out (it changes
//! nothing). Without a `[dfa]` (a file that gives only the formula, or
//! `--ltlf FORMULA`, which replaces the file's task), the compiled automaton
//! is the file's `[dfa]`, named after the file's own `[dfa]` where that has
//! the same language ([`crate::dfa::ltlf::Compiled::to_spec`]), and the
//! formula is part of the hash.

use super::kind_labels;
use crate::dfa::equivalence::compare;
use crate::dfa::{ltlf, show_word, Dfa, DfaSpec};
use crate::env::registry::EnvKind;
use crate::error::{ConfigError, Result};
use serde::{Deserialize, Serialize};

/// `[task]` (absent = the task is the `[dfa]` alone).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// The task as an LTLf formula over the environment's labels.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ltlf: Option<String>,
}

impl Task {
    pub fn is_empty(&self) -> bool {
        self.ltlf.is_none()
    }
}

/// Where errors about a `--ltlf` formula point.
pub const LTLF_SOURCE: &str = "--ltlf";

/// The override that replaces the task with `formula` (what `--ltlf`
/// adds): `ltlf="FORMULA"`.
pub fn ltlf_override(formula: &str) -> String {
    format!("ltlf={}", toml::Value::String(formula.to_string()))
}

/// The formula of an `ltlf=FORMULA` override.
pub(super) fn ltlf_of(o: &str) -> Option<String> {
    let (key, raw) = o.split_once('=')?;
    if key.trim() != "ltlf" {
        return None;
    }
    let raw = raw.trim();
    match format!("v = {raw}").parse::<toml::Table>() {
        Ok(t) => t.get("v").and_then(|v| v.as_str()).map(str::to_string),
        Err(_) => Some(raw.to_string()),
    }
}

/// Applies `ltlf=FORMULA`: the formula becomes the task and the `[dfa]`
/// goes (it is returned, to name the compiled states after it).
pub(super) fn replace_task(table: &mut toml::Table, formula: String) -> Option<toml::Value> {
    let task = table
        .entry("task")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let toml::Value::Table(t) = task {
        t.insert("ltlf".into(), toml::Value::String(formula));
    }
    table.remove("dfa")
}

/// Removes the formula (a `--dfa FILE` replaces the task by its automaton).
pub(super) fn clear_task(table: &mut toml::Table) {
    if let Some(toml::Value::Table(t)) = table.get_mut("task") {
        t.remove("ltlf");
        if t.is_empty() {
            table.remove("task");
        }
    }
}

fn formula_of(table: &toml::Table) -> Option<&str> {
    table.get("task")?.get("ltlf")?.as_str()
}

fn compiled(formula: &str, labels: &[String], source: &str) -> Result<ltlf::Compiled> {
    let c = ltlf::compile(formula, labels)
        .map_err(|e| ConfigError::new(source, "task.ltlf", e.describe(formula)))?;
    if c.is_universal() {
        eprintln!(
            "warning: {source}: `task.ltlf`: the formula accepts every trace, so the task is complete before the first step"
        );
    }
    Ok(c)
}

/// Without a `[dfa]`: compiles the table's formula into one (states named
/// after `reference`, the `[dfa]` an `ltlf=` override removed, where it has
/// the same language). Whether it did; a table it cannot read (no formula,
/// no kind) is left to the typed parse, which names what is wrong.
pub(super) fn compile_into(
    table: &mut toml::Table,
    reference: Option<toml::Value>,
    source: &str,
) -> Result<bool> {
    if table.contains_key("dfa") {
        return Ok(false);
    }
    let Some(formula) = formula_of(table) else {
        return Ok(false);
    };
    let kind: Option<EnvKind> = table
        .get("env")
        .and_then(|e| e.get("kind"))
        .and_then(|k| k.clone().try_into().ok());
    let Some(kind) = kind else {
        return Ok(false);
    };
    let labels = kind_labels(kind)?;
    let c = compiled(formula, &labels, source)?;
    let reference = reference
        .and_then(|d| DfaSpec::deserialize(d).ok())
        .and_then(|s| Dfa::from_spec(&s, &labels, source).ok());
    let spec = c.to_spec(reference.as_ref());
    let value = toml::Value::try_from(&spec).expect("a [dfa] table serializes");
    table.insert("dfa".into(), value);
    Ok(true)
}

/// With a `[dfa]`: the formula's automaton must have its language.
pub(super) fn check_against(task: &Task, dfa: &Dfa, source: &str) -> Result<()> {
    let Some(formula) = &task.ltlf else {
        return Ok(());
    };
    let c = compiled(formula, dfa.labels(), source)?;
    let cmp = compare(&c.dfa(), dfa, 0);
    match cmp.counterexample {
        None => Ok(()),
        Some(x) => Err(ConfigError::new(
            source,
            "task.ltlf",
            format!(
                "the formula's automaton is not equivalent to the file's [dfa]: the labels {} are {} by the formula and {} by the [dfa] (a shortest such word)",
                show_word(dfa.labels(), &x.word),
                x.first.name(),
                x.second.name()
            ),
        )
        .into()),
    }
}
