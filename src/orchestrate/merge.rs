//! `cadent merge --out DIR SHARD_DIR...`: joins the results trees that
//! `--shard I/N` parts wrote into one tree, then writes what one machine
//! would have written after its runs: the report (`summary.md`, every
//! `summary.json` and figure, as `cadent plot` does), and the report of every
//! search (`tune.json`) and sweep (`sweep-<key>.json`) from their plan files.
//!
//! Copied: finished runs (a manifest with its CSV), teachers (teacher.json
//! with its Q-table), `dfa.dot`, and the plan files of searches and sweeps.
//! Everything else (summaries, figures, temporaries of interrupted writes,
//! a CSV without a manifest) is left behind and rebuilt. Two files for one
//! path must agree: runs by their identity (configuration, method, seed,
//! teacher) and their CSV, teachers by their configuration hash, seed, budget
//! and Q-table, other files byte for byte; a disagreement is refused naming
//! both files, before anything is written.

use super::report::{write_report_with, ReportOptions};
use super::{sweep, tune};
use crate::analysis::results::parse_seed_file_name;
use crate::error::{Error, Result};
use crate::store::{self, atomic_write, sha256_hex, Layout, RunManifest};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What a merge wrote.
#[derive(Debug, Default)]
pub struct Merged {
    /// Files copied from the shards.
    pub copied: usize,
    /// Files found in more than one shard (identical, copied once).
    pub duplicates: usize,
    /// Report, search and sweep files written afterwards.
    pub written: Vec<PathBuf>,
}

/// One file to place at `rel` in the merged tree.
#[derive(Clone, Debug)]
enum Item {
    /// A finished run: its manifest and CSV.
    Run { manifest: PathBuf, csv: PathBuf },
    /// A teacher: teacher.json and teacher-q.bin.
    Teacher { json: PathBuf, q: PathBuf },
    /// Any other kept file, compared byte for byte.
    File(PathBuf),
}

/// Joins `shards` into `out` and writes the reports.
pub fn merge(out: &Path, shards: &[PathBuf], figures: bool) -> Result<Merged> {
    if shards.is_empty() {
        return Err(Error::Input(
            "merge: name at least one shard directory".into(),
        ));
    }
    // What `out` already holds counts as the first part.
    let mut sources: Vec<PathBuf> = Vec::new();
    if out.is_dir() {
        sources.push(out.to_path_buf());
    }
    for s in shards {
        if !s.is_dir() {
            return Err(Error::Input(format!(
                "merge: {} is not a results directory",
                s.display()
            )));
        }
        sources.push(s.clone());
    }
    let mut plan: BTreeMap<PathBuf, Item> = BTreeMap::new();
    let mut merged = Merged::default();
    for root in &sources {
        for (rel, item) in items(root)? {
            match plan.get(&rel) {
                None => {
                    plan.insert(rel, item);
                }
                Some(kept) => {
                    agree(kept, &item)?;
                    merged.duplicates += 1;
                }
            }
        }
    }
    for (rel, item) in &plan {
        merged.copied += place(out, rel, item)?;
    }
    merged.written = rebuild(out, figures)?;
    Ok(merged)
}

/// The kept files of one tree, by path relative to it.
fn items(root: &Path) -> Result<Vec<(PathBuf, Item)>> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let rd = std::fs::read_dir(&dir)
            .map_err(|e| Error::io(format!("listing {}", dir.display()), e))?;
        let mut names: Vec<PathBuf> = rd.flatten().map(|e| e.path()).collect();
        names.sort();
        for p in names {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if p.is_dir() {
                if name != "figures" {
                    stack.push(p);
                }
                continue;
            }
            let rel = p.strip_prefix(root).expect("under root").to_path_buf();
            let item = if let Some(stem) = name.strip_suffix(".json") {
                if parse_seed_file_name(&format!("{stem}.csv")).is_some() {
                    let csv = p.with_extension("csv");
                    if !csv.is_file() {
                        continue;
                    }
                    Item::Run {
                        manifest: p.clone(),
                        csv,
                    }
                } else if name == "teacher.json" {
                    Item::Teacher {
                        json: p.clone(),
                        q: p.with_file_name("teacher-q.bin"),
                    }
                } else if is_plan(&rel) {
                    Item::File(p.clone())
                } else {
                    continue;
                }
            } else if name == "dfa.dot" {
                Item::File(p.clone())
            } else {
                continue;
            };
            out.push((rel, item));
        }
    }
    Ok(out)
}

/// A search's or sweep's plan file (`<env>/tune/plan.json`, `<env>/sweep/plan-<key>.json`).
fn is_plan(rel: &Path) -> bool {
    let parent = rel
        .parent()
        .and_then(|p| p.file_name())
        .and_then(|n| n.to_str());
    let name = rel.file_name().and_then(|n| n.to_str()).unwrap_or("");
    matches!(parent, Some("tune")) && name == "plan.json"
        || matches!(parent, Some("sweep")) && name.starts_with("plan-")
}

fn read(p: &Path) -> Result<Vec<u8>> {
    std::fs::read(p).map_err(|e| Error::io(format!("reading {}", p.display()), e))
}

fn manifest(p: &Path) -> Result<RunManifest> {
    serde_json::from_slice(&read(p)?)
        .map_err(|e| Error::Input(format!("{} is not a run manifest: {e}", p.display())))
}

fn conflict(a: &Path, b: &Path, what: &str) -> Error {
    Error::Input(format!(
        "merge: {} and {} {what}; merge shards of one experiment only (same files, same options)",
        a.display(),
        b.display()
    ))
}

/// Two versions of one path must agree.
fn agree(kept: &Item, other: &Item) -> Result<()> {
    match (kept, other) {
        (
            Item::Run {
                manifest: a,
                csv: ac,
            },
            Item::Run {
                manifest: b,
                csv: bc,
            },
        ) => {
            let (ma, mb) = (manifest(a)?, manifest(b)?);
            if ma.run_hash != mb.run_hash {
                return Err(conflict(a, b, "hold runs with different configurations"));
            }
            if sha256_hex(&read(ac)?) != sha256_hex(&read(bc)?) {
                return Err(conflict(ac, bc, "hold different results of the same run"));
            }
            Ok(())
        }
        (Item::Teacher { json: a, .. }, Item::Teacher { json: b, .. }) => {
            let t = |p: &Path| -> Result<_> {
                let t = store::read_teacher(p)?.expect("listed");
                Ok((t.teacher_hash, t.seed, t.budget, t.q_sha256))
            };
            if t(a)? != t(b)? {
                return Err(conflict(a, b, "hold different teachers"));
            }
            Ok(())
        }
        (Item::File(a), Item::File(b)) => {
            if read(a)? != read(b)? {
                return Err(conflict(a, b, "differ"));
            }
            Ok(())
        }
        (a, b) => Err(conflict(
            path_of(a),
            path_of(b),
            "are different kinds of file",
        )),
    }
}

fn path_of(i: &Item) -> &Path {
    match i {
        Item::Run { manifest, .. } => manifest,
        Item::Teacher { json, .. } => json,
        Item::File(p) => p,
    }
}

/// Copies one item to `out/rel` (skipping a copy onto itself); returns the
/// files written.
fn place(out: &Path, rel: &Path, item: &Item) -> Result<usize> {
    let dest = out.join(rel);
    let copy = |from: &Path, to: &Path| -> Result<usize> {
        if from == to {
            return Ok(0);
        }
        atomic_write(to, &read(from)?)?;
        Ok(1)
    };
    Ok(match item {
        // The CSV first: a run counts as finished once its manifest exists.
        Item::Run { manifest, csv } => {
            copy(csv, &dest.with_extension("csv"))? + copy(manifest, &dest)?
        }
        Item::Teacher { json, q } => {
            copy(q, &dest.with_file_name("teacher-q.bin"))? + copy(json, &dest)?
        }
        Item::File(p) => copy(p, &dest)?,
    })
}

/// The report, and every search's and sweep's report, from the merged files.
fn rebuild(out: &Path, figures: bool) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let has_runs = crate::analysis::results::load_results(out).is_ok();
    if has_runs {
        let opts = ReportOptions {
            figures,
            ..Default::default()
        };
        written.extend(write_report_with(out, &opts)?.files);
    }
    let layout = Layout::new(out);
    for env_dir in subdirs(out)? {
        let tune_plan = env_dir.join("tune").join("plan.json");
        if tune_plan.is_file() {
            let plan: tune::TunePlanFile = serde_json::from_slice(&read(&tune_plan)?)
                .map_err(|e| Error::Input(format!("{}: {e}", tune_plan.display())))?;
            let r = tune::report_from_disk(&layout, &plan)?;
            written.extend(tune::write_outputs(&r, &layout)?);
        }
        let sweep_dir = env_dir.join("sweep");
        if sweep_dir.is_dir() {
            let mut plans: Vec<PathBuf> = std::fs::read_dir(&sweep_dir)
                .map_err(|e| Error::io(format!("listing {}", sweep_dir.display()), e))?
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.is_file() && is_plan(p.strip_prefix(out).unwrap_or(p)))
                .collect();
            plans.sort();
            for p in plans {
                let plan: sweep::SweepPlanFile = serde_json::from_slice(&read(&p)?)
                    .map_err(|e| Error::Input(format!("{}: {e}", p.display())))?;
                let r = sweep::report_from_disk(&layout, &plan)?;
                written.extend(sweep::write_outputs(&r, &layout)?);
            }
        }
    }
    Ok(written)
}

fn subdirs(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(format!("listing {}", dir.display()), e))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .collect();
    v.sort();
    Ok(v)
}
