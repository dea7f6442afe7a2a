//! The record a `--shard I/N` part keeps of its plan, so `cadent merge` can
//! refuse parts that cannot be joined: parts of different commands or
//! configurations, a part that is missing or unfinished, two parts that claim
//! one shard.
//!
//! ```text
//! DIR/parts/part-<I>-of-<N>.json    PartRecord
//! ```
//!
//! Every part plans the whole command (all environments, methods, seeds,
//! cells and trials) before it selects its share, so the plans of the parts
//! of one command are equal; the record holds that plan (per results tree and
//! environment: the resolved configuration, flattened to dotted keys, and
//! the identity of every planned run), the command line, and the runs this
//! part owns.

use super::shard::Shard;
use crate::error::{Error, Result};
use crate::store::atomic_write;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The record's format.
pub const PART_FORMAT: &str = "cadent-part/1";

static COMMAND: OnceLock<Vec<String>> = OnceLock::new();

/// Remembers the command line (for the records of this process's parts).
pub fn set_command(args: Vec<String>) {
    let _ = COMMAND.set(args);
}

/// What one part of a sharded command planned and owns.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PartRecord {
    /// [`PART_FORMAT`].
    pub format: String,
    /// The command line that made this part.
    pub command: Vec<String>,
    pub shard: Shard,
    /// Per results tree and environment (`<tree>/<env>`, the tree relative
    /// to the part's `--out`): what was planned there.
    pub plans: BTreeMap<String, EnvPlan>,
    /// The runs this part computes or reuses: manifests relative to `--out`.
    pub runs: BTreeSet<String>,
}

/// The plan of one environment in one results tree.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnvPlan {
    /// Hash of the resolved configuration.
    pub config_hash: String,
    /// The resolved configuration, flattened to dotted keys.
    pub config: BTreeMap<String, serde_json::Value>,
    /// `<method>/seed-<n>` → run identity (configuration, method, seed, teacher).
    pub runs: BTreeMap<String, String>,
}

/// One planned run, as the runner sees it.
pub struct PlannedRun<'a> {
    pub key: String,
    pub config_hash: String,
    pub config: &'a crate::config::EnvFile,
    pub run: String,
    pub run_hash: String,
    pub manifest: PathBuf,
    pub owned: bool,
}

/// Where part `shard`'s record of `root` lies.
pub fn record_path(root: &Path, shard: Shard) -> PathBuf {
    root.join("parts")
        .join(format!("part-{}-of-{}.json", shard.index, shard.count))
}

/// Flattens a JSON value to dotted keys (arrays stay values).
pub fn flatten(prefix: &str, v: &serde_json::Value, out: &mut BTreeMap<String, serde_json::Value>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, x, out);
            }
        }
        _ => {
            out.insert(prefix.to_string(), v.clone());
        }
    }
}

/// Adds `runs` to the record of `shard` in `root` (created on first use;
/// one command may plan several times, e.g. once per environment).
pub fn record(root: &Path, shard: Shard, runs: &[PlannedRun<'_>]) -> Result<()> {
    let path = record_path(root, shard);
    let command = COMMAND.get().cloned().unwrap_or_default();
    let mut rec = match std::fs::read(&path) {
        Ok(b) => match serde_json::from_slice::<PartRecord>(&b) {
            // A rerun of another command in the same directory starts over.
            Ok(r) if r.command == command => r,
            _ => PartRecord::new(shard, command),
        },
        Err(_) => PartRecord::new(shard, command),
    };
    for r in runs {
        let plan = rec.plans.entry(r.key.clone()).or_insert_with(|| {
            let mut config = BTreeMap::new();
            flatten(
                "",
                &serde_json::to_value(r.config).expect("serializable"),
                &mut config,
            );
            EnvPlan {
                config_hash: r.config_hash.clone(),
                config,
                runs: BTreeMap::new(),
            }
        });
        plan.runs.insert(r.run.clone(), r.run_hash.clone());
        if r.owned {
            let rel = r.manifest.strip_prefix(root).unwrap_or(&r.manifest);
            rec.runs.insert(rel.to_string_lossy().into_owned());
        }
    }
    let json = serde_json::to_string_pretty(&rec).expect("serializable");
    atomic_write(&path, json.as_bytes())
}

impl PartRecord {
    fn new(shard: Shard, command: Vec<String>) -> Self {
        PartRecord {
            format: PART_FORMAT.into(),
            command,
            shard,
            plans: BTreeMap::new(),
            runs: BTreeSet::new(),
        }
    }

    /// Reads the records in `dir/parts/` (none if there is no such folder).
    pub fn read_all(dir: &Path) -> Result<Vec<(PathBuf, PartRecord)>> {
        let parts = dir.join("parts");
        if !parts.is_dir() {
            return Ok(Vec::new());
        }
        let rd = std::fs::read_dir(&parts)
            .map_err(|e| Error::io(format!("listing {}", parts.display()), e))?;
        let mut paths = Vec::new();
        for e in rd {
            let e = e.map_err(|e| Error::io(format!("listing {}", parts.display()), e))?;
            let p = e.path();
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if name.starts_with("part-") && name.ends_with(".json") {
                paths.push(p);
            }
        }
        paths.sort();
        let mut out = Vec::new();
        for p in paths {
            let bytes =
                std::fs::read(&p).map_err(|e| Error::io(format!("reading {}", p.display()), e))?;
            let rec: PartRecord = serde_json::from_slice(&bytes)
                .map_err(|e| Error::Input(format!("{} is not a part record: {e}", p.display())))?;
            if rec.format != PART_FORMAT {
                return Err(Error::Input(format!(
                    "{}: format `{}`, expected `{PART_FORMAT}`",
                    p.display(),
                    rec.format
                )));
            }
            out.push((p, rec));
        }
        Ok(out)
    }
}

fn show(v: Option<&serde_json::Value>) -> String {
    match v {
        Some(v) => v.to_string(),
        None => "absent".into(),
    }
}

/// The first difference between two parts' plans, in words.
pub fn first_difference(a: &PartRecord, b: &PartRecord) -> Option<String> {
    let keys: BTreeSet<&String> = a.plans.keys().chain(b.plans.keys()).collect();
    for k in keys {
        let (pa, pb) = match (a.plans.get(k), b.plans.get(k)) {
            (Some(pa), Some(pb)) => (pa, pb),
            (Some(_), None) => return Some(format!("`{k}` is planned only in the first")),
            (None, Some(_)) => return Some(format!("`{k}` is planned only in the second")),
            (None, None) => unreachable!("a key of one of them"),
        };
        let ckeys: BTreeSet<&String> = pa.config.keys().chain(pb.config.keys()).collect();
        for c in ckeys {
            let (x, y) = (pa.config.get(c), pb.config.get(c));
            if x != y {
                return Some(format!(
                    "`{k}`: configuration key `{c}` is {} in the first and {} in the second",
                    show(x),
                    show(y)
                ));
            }
        }
        let rkeys: BTreeSet<&String> = pa.runs.keys().chain(pb.runs.keys()).collect();
        for r in rkeys {
            match (pa.runs.get(r), pb.runs.get(r)) {
                (Some(x), Some(y)) if x == y => {}
                (Some(_), Some(_)) => {
                    return Some(format!(
                        "`{k}`: run {r} has another identity (its teacher differs)"
                    ))
                }
                (Some(_), None) => {
                    return Some(format!("`{k}`: run {r} is planned only in the first"))
                }
                (None, Some(_)) => {
                    return Some(format!("`{k}`: run {r} is planned only in the second"))
                }
                (None, None) => {}
            }
        }
    }
    None
}

/// Checks that the parts found in the merged directories (`(record file,
/// directory it lies in, record)`) can be joined: one command, one shard
/// count, no shard claimed twice, every part present and finished (the last
/// two unless `allow_partial`).
pub fn check(parts: &[(PathBuf, PathBuf, PartRecord)], allow_partial: bool) -> Result<()> {
    let Some((f0, _, r0)) = parts.first() else {
        return Ok(());
    };
    let n = r0.shard.count;
    let mut by_index: BTreeMap<usize, (&PathBuf, &PartRecord)> = BTreeMap::new();
    for (f, dir, r) in parts {
        if r.shard.count != n {
            return Err(Error::Input(format!(
                "merge: {} is part {} but {} is part {}; merge the parts of one command only",
                f0.display(),
                r0.shard,
                f.display(),
                r.shard
            )));
        }
        if let Some(d) = first_difference(r0, r) {
            return Err(Error::Input(format!(
                "merge: the parts {} and {} have different plans: {d} (commands: `{}` and `{}`); merge the parts of one command only",
                f0.display(),
                f.display(),
                r0.command.join(" "),
                r.command.join(" ")
            )));
        }
        match by_index.get(&r.shard.index) {
            Some((g, other)) if *other != r => {
                return Err(Error::Input(format!(
                    "merge: {} and {} both claim shard {}",
                    g.display(),
                    f.display(),
                    r.shard
                )))
            }
            Some(_) => {}
            None => {
                by_index.insert(r.shard.index, (f, r));
            }
        }
        if !allow_partial {
            let missing: Vec<&String> = r.runs.iter().filter(|m| !dir.join(m).is_file()).collect();
            if let Some(first) = missing.first() {
                return Err(Error::Input(format!(
                    "merge: part {} ({}) is unfinished: {} of its {} runs have no manifest, e.g. {}; rerun that part (it resumes), or pass --allow-partial",
                    r.shard,
                    dir.display(),
                    missing.len(),
                    r.runs.len(),
                    dir.join(first).display()
                )));
            }
        }
    }
    if !allow_partial {
        let missing: Vec<String> = (1..=n)
            .filter(|i| !by_index.contains_key(i))
            .map(|i| i.to_string())
            .collect();
        if !missing.is_empty() {
            return Err(Error::Input(format!(
                "merge: part {} of {n} is missing (no parts/part-{}-of-{n}.json in the merged directories); add its directory, or pass --allow-partial to merge the parts you have",
                missing.join(", "),
                missing[0]
            )));
        }
    }
    Ok(())
}
