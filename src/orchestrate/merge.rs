//! `cadent merge --out DIR SHARD_DIR...`: joins the results trees that
//! `--shard I/N` parts wrote into one tree, then writes what one machine
//! would have written after its runs: the report (`summary.md`, every
//! `summary.json` and figure, as `cadent plot` does), and the report of every
//! search (`tune.json`) and sweep (`sweep-<key>.json`) from their plan files.
//!
//! Copied: finished runs (a manifest with its CSV and greedy-evaluation
//! CSV), teachers (teacher.json with its Q-table), `dfa.dot`, the plan
//! files of searches, sweeps and studies, the parts' records
//! (`parts/part-<I>-of-<N>.json`) and the environments' layout pictures.
//! Everything else (summaries, other figures, temporaries of interrupted
//! writes, a CSV without a manifest) is left behind and rebuilt.
//!
//! Refused, naming the files, before anything is written (exit 2):
//! parts whose recorded plans differ (the first configuration key or run
//! that differs), parts of different shard counts, two parts claiming one
//! shard, a missing or unfinished part (unless `allow_partial`), a run whose
//! CSV does not match its manifest, and two files for one path that
//! disagree: runs by their identity (configuration, method, seed, teacher)
//! and their CSVs, teachers by their configuration hash, seed, budget and
//! Q-table, other files byte for byte.

use super::part::{self, PartRecord};
use super::report::{write_report_with, ReportOptions};
use super::{study, study_figures, sweep, tune};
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
    /// A finished run: its manifest, CSV and greedy-evaluation CSV.
    Run {
        manifest: PathBuf,
        csv: PathBuf,
        eval: Option<PathBuf>,
    },
    /// A teacher: teacher.json and teacher-q.bin.
    Teacher { json: PathBuf, q: PathBuf },
    /// Any other kept file, compared byte for byte.
    File(PathBuf),
    /// A picture drawn from the configuration (an environment's layout):
    /// the first copy found is kept.
    Picture(PathBuf),
}

/// Joins `shards` into `out` and writes the reports. `allow_partial` lets
/// a merge go ahead with parts missing or unfinished.
pub fn merge(out: &Path, shards: &[PathBuf], figures: bool, allow_partial: bool) -> Result<Merged> {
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
        let same = |a: &Path| {
            let c = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
            c(a) == c(s)
        };
        if !sources.iter().any(|x| same(x)) {
            sources.push(s.clone());
        }
    }
    let mut parts = Vec::new();
    for root in &sources {
        for (f, r) in PartRecord::read_all(root)? {
            parts.push((f, root.clone(), r));
        }
    }
    part::check(&parts, allow_partial)?;
    let mut plan: BTreeMap<PathBuf, Item> = BTreeMap::new();
    let mut merged = Merged::default();
    for root in &sources {
        let found = items(root)?;
        let holds_runs = found
            .iter()
            .any(|(_, i)| matches!(i, Item::Run { .. } | Item::Teacher { .. }));
        if !holds_runs && shards.contains(root) && !parts.iter().any(|(_, r, _)| r == root) {
            return Err(Error::Input(format!(
                "merge: {} holds no part record (parts/part-I-of-N.json) and no runs: it is not the results directory of a `--shard I/N` part (nor of a run)",
                root.display()
            )));
        }
        for (rel, item) in found {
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
    // Runs of the report itself (`<env>/<method>/seed-<n>.json`), not of a
    // search's trials or a study's cells, which have their own reports.
    let has_runs = plan
        .iter()
        .any(|(rel, i)| matches!(i, Item::Run { .. }) && rel.components().count() == 3);
    merged.written = rebuild(out, figures, has_runs)?;
    Ok(merged)
}

/// The kept files of one tree, by path relative to it.
fn items(root: &Path) -> Result<Vec<(PathBuf, Item)>> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for p in list(&dir)? {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if p.is_dir() {
                if name == "figures" {
                    // Only the layouts: the rest is rebuilt.
                    for f in list(&p)? {
                        let n = f.file_name().and_then(|n| n.to_str()).unwrap_or("");
                        if n.starts_with("layout-") && (n.ends_with(".svg") || n.ends_with(".png"))
                        {
                            let rel = f.strip_prefix(root).expect("under root").to_path_buf();
                            out.push((rel, Item::Picture(f)));
                        }
                    }
                } else {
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
                    let m = manifest(&p)?;
                    if sha256_hex(&read(&csv)?) != m.csv_sha256 {
                        return Err(Error::Input(format!(
                            "merge: {} does not match its manifest {} (a corrupted or rewritten CSV); rerun that part with --force, or remove the run",
                            csv.display(),
                            p.display()
                        )));
                    }
                    let eval = match &m.eval_csv_sha256 {
                        None => None,
                        Some(want) => {
                            let e = p.with_file_name(format!("{stem}.eval.csv"));
                            let ok = std::fs::read(&e).is_ok_and(|b| sha256_hex(&b) == *want);
                            if !ok {
                                return Err(Error::Input(format!(
                                    "merge: {} is missing or does not match its manifest {}; rerun that part with --force, or remove the run",
                                    e.display(),
                                    p.display()
                                )));
                            }
                            Some(e)
                        }
                    };
                    Item::Run {
                        manifest: p.clone(),
                        csv,
                        eval,
                    }
                } else if name == "teacher.json" {
                    Item::Teacher {
                        json: p.clone(),
                        q: p.with_file_name("teacher-q.bin"),
                    }
                } else if is_plan(&rel) || is_teacher_record(&rel) {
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

/// The entries of a directory, sorted.
fn list(dir: &Path) -> Result<Vec<PathBuf>> {
    let rd =
        std::fs::read_dir(dir).map_err(|e| Error::io(format!("listing {}", dir.display()), e))?;
    let mut names = Vec::new();
    for e in rd {
        names.push(
            e.map_err(|e| Error::io(format!("listing {}", dir.display()), e))?
                .path(),
        );
    }
    names.sort();
    Ok(names)
}

/// A study's record of its teachers acting alone on their targets
/// (`<env>/sweep/teacher-on-target-<name>.json`, or `<env>/misleading/…`):
/// every part writes the same one, and the study's report reads it.
fn is_teacher_record(rel: &Path) -> bool {
    let parent = rel
        .parent()
        .and_then(|p| p.file_name())
        .and_then(|n| n.to_str());
    let name = rel.file_name().and_then(|n| n.to_str()).unwrap_or("");
    matches!(parent, Some("sweep") | Some("misleading"))
        && name.starts_with("teacher-on-target-")
        && name.ends_with(".json")
}

/// A search's, sweep's or study's plan file (`<env>/tune/plan.json`,
/// `<env>/sweep/plan-<name>.json`, `<env>/misleading/plan.json`), or a
/// part's record (`parts/part-<I>-of-<N>.json`).
fn is_plan(rel: &Path) -> bool {
    let parent = rel
        .parent()
        .and_then(|p| p.file_name())
        .and_then(|n| n.to_str());
    let name = rel.file_name().and_then(|n| n.to_str()).unwrap_or("");
    matches!(parent, Some("tune") | Some("misleading")) && name == "plan.json"
        || matches!(parent, Some("sweep")) && name.starts_with("plan-")
        || matches!(parent, Some("parts")) && name.starts_with("part-")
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
                ..
            },
            Item::Run {
                manifest: b,
                csv: bc,
                ..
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
        (Item::Picture(_), Item::Picture(_)) => Ok(()),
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
        Item::File(p) | Item::Picture(p) => p,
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
        Item::Run {
            manifest,
            csv,
            eval,
        } => {
            let e = match eval {
                Some(e) => copy(e, &dest.with_file_name(e.file_name().expect("a file")))?,
                None => 0,
            };
            e + copy(csv, &dest.with_extension("csv"))? + copy(manifest, &dest)?
        }
        Item::Teacher { json, q } => {
            copy(q, &dest.with_file_name("teacher-q.bin"))? + copy(json, &dest)?
        }
        Item::File(p) | Item::Picture(p) => copy(p, &dest)?,
    })
}

/// The report, and every search's and sweep's report, from the merged files.
fn rebuild(out: &Path, figures: bool, has_runs: bool) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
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
        let mut plans: Vec<PathBuf> = Vec::new();
        let sweep_dir = env_dir.join("sweep");
        if sweep_dir.is_dir() {
            plans.extend(
                list(&sweep_dir)?
                    .into_iter()
                    .filter(|p| p.is_file() && is_plan(p.strip_prefix(out).unwrap_or(p))),
            );
        }
        let misleading = env_dir.join("misleading").join("plan.json");
        if misleading.is_file() {
            plans.push(misleading);
        }
        for p in plans {
            let bytes = read(&p)?;
            let format = serde_json::from_slice::<serde_json::Value>(&bytes)
                .ok()
                .and_then(|v| v.get("format").and_then(|f| f.as_str()).map(String::from));
            if format.as_deref() == Some(study::STUDY_FORMAT) {
                let plan: study::StudyPlan = serde_json::from_slice(&bytes)
                    .map_err(|e| Error::Input(format!("{}: {e}", p.display())))?;
                let r = study::report_from_disk(&layout, &plan)?;
                written.extend(study_figures::write_outputs(&r, &layout)?);
            } else {
                let plan: sweep::SweepPlanFile = serde_json::from_slice(&bytes)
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
