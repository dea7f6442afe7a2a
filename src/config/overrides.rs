//! `--set KEY=VALUE` overrides of the raw TOML table, and `dfa=FILE`
//! (what `--dfa FILE` adds), which replaces the `[dfa]` table.

use super::task;
use crate::error::{ConfigError, Error, Result};
use std::path::Path;

/// The override that replaces the `[dfa]` table with the one in `file`
/// (what `--dfa FILE` adds): `dfa="FILE"`.
pub fn dfa_file_override(file: &Path) -> String {
    format!(
        "dfa={}",
        toml::Value::String(file.to_string_lossy().into_owned())
    )
}

/// The file of a `dfa=FILE` override.
pub(super) fn dfa_file_of(o: &str) -> Option<String> {
    let (key, raw) = o.split_once('=')?;
    if key.trim() != "dfa" {
        return None;
    }
    let raw = raw.trim();
    match format!("v = {raw}").parse::<toml::Table>() {
        Ok(t) => t.get("v").and_then(|v| v.as_str()).map(str::to_string),
        Err(_) => Some(raw.to_string()),
    }
}

/// An error about the `[dfa]` table names `source`, where that table came from.
pub(super) fn name_dfa_source(e: Error, source: &str) -> Error {
    match e {
        Error::Config(mut c) if c.key == "dfa" || c.key.starts_with("dfa.") => {
            c.file = source.to_string();
            Error::Config(c)
        }
        e => e,
    }
}

/// The `[dfa]` table of a `--dfa FILE` (a file holding only that table).
fn read_dfa_file(path: &str) -> Result<toml::Table, ConfigError> {
    let err = |key: &str, msg: String| ConfigError::new(path, key, msg);
    let text = std::fs::read_to_string(path)
        .map_err(|e| err("", format!("cannot read the --dfa file: {e}")))?;
    let mut t: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| err("", format!("invalid TOML: {e}")))?;
    if let Some(k) = t.keys().find(|k| *k != "dfa") {
        return Err(err(
            k,
            "unexpected: a --dfa file holds only a [dfa] table (as `cadent dfa ENV --infer` writes it)".into(),
        ));
    }
    match t.remove("dfa") {
        Some(toml::Value::Table(d)) => Ok(d),
        Some(_) => Err(err("dfa", "must be a table: [dfa]".into())),
        None => Err(err(
            "",
            "has no [dfa] table; a --dfa file holds an environment file's [dfa] table (states, initial, accepting, rejecting, transitions), as `cadent dfa ENV --infer` writes it".into(),
        )),
    }
}

/// Applies one `key.path=value` override to the raw table. The value is read
/// as TOML (`0.2`, `true`, `"text"`, `[1, 2]`); anything that is not valid
/// TOML is taken as a string. An integer given for a float key becomes a
/// float. Missing tables are created (e.g. `transfer.cadent.theta=5` adds a
/// `[transfer.cadent]` table); unknown keys at any level are then rejected by
/// the typed parse that follows, which lists the valid keys at that level.
/// `dfa=FILE` replaces the whole `[dfa]` table with the one in FILE. Either,
/// or a `dfa.…` key, drops the file's `[task] ltlf`: the changed automaton
/// is then the task.
pub fn apply_override(table: &mut toml::Table, o: &str, file: &str) -> Result<(), ConfigError> {
    if let Some(path) = dfa_file_of(o) {
        table.insert("dfa".into(), toml::Value::Table(read_dfa_file(&path)?));
        task::clear_task(table);
        return Ok(());
    }
    if o.split_once('=')
        .is_some_and(|(k, _)| k.trim().starts_with("dfa."))
    {
        // The automaton is changed: it is the task now, not the formula.
        task::clear_task(table);
    }
    let (path, raw) = o.split_once('=').ok_or_else(|| {
        ConfigError::new(
            file,
            "",
            format!("--set `{o}`: expected KEY=VALUE, e.g. learning.alpha=0.2"),
        )
    })?;
    let path = path.trim();
    let raw = raw.trim();
    if path.is_empty() || path.split('.').any(str::is_empty) {
        return Err(ConfigError::new(
            file,
            path,
            format!("--set `{o}`: empty key"),
        ));
    }
    let mut value: toml::Value = match format!("v = {raw}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").expect("parsed key"),
        Err(_) => toml::Value::String(raw.to_string()),
    };
    let parts: Vec<&str> = path.split('.').collect();
    let mut cur = table;
    for (i, part) in parts.iter().enumerate() {
        let so_far = parts[..=i].join(".");
        if i + 1 == parts.len() {
            match cur.get(*part) {
                Some(toml::Value::Float(_)) => {
                    if let toml::Value::Integer(n) = value {
                        value = toml::Value::Float(n as f64);
                    }
                }
                Some(toml::Value::Table(_)) => {
                    return Err(ConfigError::new(
                        file,
                        &so_far,
                        format!(
                            "is a table, not a value; its keys are: {}",
                            keys_of(cur.get(*part))
                        ),
                    ))
                }
                Some(toml::Value::String(_)) if !value.is_str() => {
                    value = toml::Value::String(raw.to_string());
                }
                _ => {}
            }
            cur.insert(part.to_string(), value);
            return Ok(());
        }
        match cur
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        {
            toml::Value::Table(t) => cur = t,
            _ => {
                return Err(ConfigError::new(
                    file,
                    &so_far,
                    "is a value, not a table: cannot set a key inside it",
                ))
            }
        }
    }
    Ok(())
}

fn keys_of(v: Option<&toml::Value>) -> String {
    match v {
        Some(toml::Value::Table(t)) => keys_of_table(t),
        _ => String::new(),
    }
}

fn keys_of_table(t: &toml::Table) -> String {
    t.keys().cloned().collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::EnvConfig;

    fn table(s: &str) -> toml::Table {
        s.parse().unwrap()
    }

    #[test]
    fn override_sets_floats_from_integers() {
        let mut t = table("[learning]\nalpha = 0.1\n");
        apply_override(&mut t, "learning.alpha=1", "f").unwrap();
        assert_eq!(t["learning"]["alpha"].as_float(), Some(1.0));
    }

    #[test]
    fn override_creates_missing_tables() {
        let mut t = table("[transfer]\nk = 1.0\n");
        apply_override(&mut t, "transfer.cadent.theta=5", "f").unwrap();
        assert_eq!(t["transfer"]["cadent"]["theta"].as_integer(), Some(5));
        let e = apply_override(&mut t, "transfer.k.x=1", "f").unwrap_err();
        assert!(e.message.contains("is a value, not a table"), "{e}");
    }

    #[test]
    fn override_needs_equals() {
        let mut t = table("");
        let e = apply_override(&mut t, "learning.alpha", "f").unwrap_err();
        assert!(e.message.contains("KEY=VALUE"));
    }

    #[test]
    fn a_dfa_file_replaces_the_dfa_table_and_errors_name_it() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a.toml");
        std::fs::write(
            &f,
            "[dfa]\nstates = [\"a\", \"b\"]\ninitial = \"a\"\naccepting = [\"b\"]\ntransitions = [{ from = \"a\", label = \"goal\", to = \"b\" }]\n",
        )
        .unwrap();
        let o = dfa_file_override(&f);
        let cfg = EnvConfig::load("mountain_car", std::slice::from_ref(&o)).unwrap();
        assert_eq!(cfg.dfa.state_names(), ["a", "b"]);
        assert!(cfg.dfa.accepts(&["goal"]).unwrap());
        // A bad automaton in the file: the error names the file, not the environment.
        std::fs::write(
            &f,
            "[dfa]\nstates = [\"a\"]\ninitial = \"a\"\naccepting = [\"a\"]\ntransitions = [{ from = \"a\", label = \"wood\", to = \"a\" }]\n",
        )
        .unwrap();
        let e = EnvConfig::load("mountain_car", std::slice::from_ref(&o)).unwrap_err();
        let Error::Config(c) = e else { panic!("{e}") };
        assert_eq!(c.file, f.display().to_string());
        assert_eq!(c.key, "dfa.transitions[0].label");
        assert!(c.message.contains("goal"), "{c}");
        // Other tables are refused; so is a missing file.
        std::fs::write(&f, "[learning]\nalpha = 0.1\n").unwrap();
        let e = EnvConfig::load("mountain_car", std::slice::from_ref(&o)).unwrap_err();
        assert!(e.to_string().contains("holds only a [dfa] table"), "{e}");
        let gone = dfa_file_override(&dir.path().join("none.toml"));
        let e = EnvConfig::load("mountain_car", &[gone]).unwrap_err();
        assert!(
            e.to_string().contains("none.toml") && e.to_string().contains("cannot read"),
            "{e}"
        );
    }

    #[test]
    fn override_on_table_is_error() {
        let mut t = table("[learning]\nalpha = 0.1\n");
        let e = apply_override(&mut t, "learning=3", "f").unwrap_err();
        assert!(e.message.contains("is a table"), "{e}");
    }
}
