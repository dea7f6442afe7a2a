//! Reading a results directory written by `cadent run` / `cadent experiment`.
//!
//! # Layout
//!
//! ```text
//! DIR/<env>/<method>/seed-<n>.csv    one row per episode (header below)
//! DIR/<env>/<method>/seed-<n>.json   the run's manifest (opaque JSON, a few fields read)
//! DIR/<env>/teacher.json             the teacher artifact (opaque; presence reported)
//! DIR/<env>/dfa.dot                  the task automaton as Graphviz DOT
//! ```
//!
//! CSV header (columns are found by name; their order does not matter, extra
//! columns are ignored):
//!
//! | column | meaning | type |
//! |---|---|---|
//! | `episode` | episode index, from 0, consecutive | integer |
//! | `return` | extrinsic (environment) return of the episode | finite float |
//! | `steps` | environment steps in the episode | integer ≥ 0 |
//! | `cumulative_steps` | steps of this and all earlier episodes | integer = running sum of `steps` |
//! | `success` | task completed (accepting DFA state) | `0`/`1` or `false`/`true` |
//! | `final_dfa_state` | DFA state name at episode end | text |
//! | `intrinsic_return` | sum of the method's intrinsic terms | finite float |
//! | `mean_trust` | mean gate value ω over the episode's updates | finite float in [0, 1], or empty |
//!
//! Manifest fields read (all optional, others ignored): `method`, `seed`,
//! `env` (checked against the path when present), and the diagnostics
//! `q_max_abs`, `q_min`, `q_max`, `q_allowed` (`[lo, hi]`), `q_out_of_range`
//! (bool), `teacher_dominated_share`, each either at the top level or inside
//! a `diagnostics` object (as `cadent run` writes them, see `store::RunManifest`).
//!
//! From `teacher.json`: `greedy_success`, `target_success`, `solved`,
//! `episodes_trained` (all optional; the rest is opaque).
//!
//! Files that do not match `seed-<n>.csv` (for example temporary files of an
//! interrupted run, or `figures/`) are ignored. A malformed CSV is an input
//! error naming the file, line and column: a corrupted result must not be
//! averaged into a figure.

use crate::error::{Error, Result};
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// The columns every run CSV must have.
pub const CSV_COLUMNS: [&str; 8] = [
    "episode",
    "return",
    "steps",
    "cumulative_steps",
    "success",
    "final_dfa_state",
    "intrinsic_return",
    "mean_trust",
];

/// The manifest fields statistics use (the rest of the manifest is opaque).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunManifest {
    pub method: Option<String>,
    pub seed: Option<u64>,
    pub env: Option<String>,
    /// Largest |Q| over the run's Q-table.
    pub q_max_abs: Option<f64>,
    /// Smallest and largest Q-value of the final table.
    pub q_min: Option<f64>,
    pub q_max: Option<f64>,
    /// The range the rewards allow.
    pub q_allowed: Option<(f64, f64)>,
    /// The Q-table left the range the rewards allow (SPEC §2): the run is
    /// flagged in the summary and in figure legends.
    pub q_out_of_range: Option<bool>,
    /// Share of updates with ω < 0.5 (gated methods).
    pub teacher_dominated_share: Option<f64>,
}

/// One run: (environment, method, seed), column-wise.
#[derive(Debug, Clone, PartialEq)]
pub struct RunData {
    pub method: String,
    pub seed: u64,
    /// Extrinsic return per episode.
    pub returns: Vec<f64>,
    /// Steps per episode.
    pub steps: Vec<u64>,
    /// Cumulative steps at the end of each episode.
    pub cumulative_steps: Vec<u64>,
    /// Episode ended in an accepting DFA state.
    pub success: Vec<bool>,
    pub final_dfa_state: Vec<String>,
    pub intrinsic_return: Vec<f64>,
    /// Mean gate value per episode (`None` for ungated methods or episodes
    /// without updates).
    pub mean_trust: Vec<Option<f64>>,
    /// The manifest beside the CSV, if there is one.
    pub manifest: Option<RunManifest>,
}

impl RunData {
    /// Number of episodes.
    pub fn len(&self) -> usize {
        self.returns.len()
    }

    pub fn is_empty(&self) -> bool {
        self.returns.is_empty()
    }

    /// Total environment steps of the run.
    pub fn total_steps(&self) -> u64 {
        self.cumulative_steps.last().copied().unwrap_or(0)
    }

    /// The first `n` episodes only (used when seeds of one method have
    /// different lengths).
    pub fn truncated(&self, n: usize) -> RunData {
        let n = n.min(self.len());
        RunData {
            method: self.method.clone(),
            seed: self.seed,
            returns: self.returns[..n].to_vec(),
            steps: self.steps[..n].to_vec(),
            cumulative_steps: self.cumulative_steps[..n].to_vec(),
            success: self.success[..n].to_vec(),
            final_dfa_state: self.final_dfa_state[..n].to_vec(),
            intrinsic_return: self.intrinsic_return[..n].to_vec(),
            mean_trust: self.mean_trust[..n].to_vec(),
            manifest: self.manifest.clone(),
        }
    }

    /// True when the manifest flags the Q-table as out of range.
    pub fn q_out_of_range(&self) -> bool {
        self.manifest
            .as_ref()
            .and_then(|m| m.q_out_of_range)
            .unwrap_or(false)
    }
}

/// All runs of one environment.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvResults {
    /// Environment (directory) name.
    pub env: String,
    /// Runs per method, each list sorted by seed.
    pub methods: BTreeMap<String, Vec<RunData>>,
    /// `teacher.json`, if present (opaque).
    pub teacher: Option<serde_json::Value>,
    /// `dfa.dot`, if present.
    pub dfa_dot: Option<String>,
}

impl EnvResults {
    /// Method names in method-table order ([`crate::method::table::sort_names`]).
    pub fn method_names(&self) -> Vec<String> {
        let mut v: Vec<String> = self.methods.keys().cloned().collect();
        crate::method::table::sort_names(&mut v);
        v
    }
}

/// A whole results directory.
#[derive(Debug, Clone, PartialEq)]
pub struct ResultsTree {
    pub root: PathBuf,
    /// Environments in alphabetical order.
    pub envs: Vec<EnvResults>,
}

/// Loads every environment under `root` (each `root/<env>/` that holds at
/// least one `<method>/seed-<n>.csv`). An empty or missing directory is an
/// input error.
pub fn load_results(root: &Path) -> Result<ResultsTree> {
    if !root.is_dir() {
        return Err(Error::Input(format!(
            "results directory {} does not exist or is not a directory",
            root.display()
        )));
    }
    let mut envs = Vec::new();
    for dir in sorted_subdirs(root)? {
        if has_runs(&dir)? {
            envs.push(load_env(&dir)?);
        }
    }
    if envs.is_empty() {
        return Err(Error::Input(format!(
            "no results found in {} (expected {}/<env>/<method>/seed-<n>.csv)",
            root.display(),
            root.display()
        )));
    }
    Ok(ResultsTree {
        root: root.to_path_buf(),
        envs,
    })
}

/// Loads one environment directory `DIR/<env>`.
pub fn load_env(dir: &Path) -> Result<EnvResults> {
    let env = dir
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .ok_or_else(|| Error::Input(format!("{} has no directory name", dir.display())))?;
    let mut methods = BTreeMap::new();
    for mdir in sorted_subdirs(dir)? {
        let method = mdir.file_name().unwrap().to_string_lossy().into_owned();
        let mut runs = Vec::new();
        for (seed, csv) in seed_files(&mdir)? {
            let mut run = read_run_csv(&csv, &method, seed)?;
            let manifest_path = csv.with_extension("json");
            if manifest_path.is_file() {
                let m = read_manifest(&manifest_path)?;
                check_manifest(&m, &manifest_path, &env, &method, seed)?;
                run.manifest = Some(m);
            }
            runs.push(run);
        }
        if !runs.is_empty() {
            methods.insert(method, runs);
        }
    }
    let teacher_path = dir.join("teacher.json");
    let teacher = if teacher_path.is_file() {
        let text = read_text(&teacher_path)?;
        Some(serde_json::from_str(&text).map_err(|e| {
            Error::Input(format!("{}: not valid JSON: {e}", teacher_path.display()))
        })?)
    } else {
        None
    };
    let dot_path = dir.join("dfa.dot");
    let dfa_dot = if dot_path.is_file() {
        Some(read_text(&dot_path)?)
    } else {
        None
    };
    Ok(EnvResults {
        env,
        methods,
        teacher,
        dfa_dot,
    })
}

fn read_text(path: &Path) -> Result<String> {
    fs::read_to_string(path).map_err(|e| Error::io(format!("reading {}", path.display()), e))
}

fn sorted_subdirs(dir: &Path) -> Result<Vec<PathBuf>> {
    let rd = fs::read_dir(dir).map_err(|e| Error::io(format!("listing {}", dir.display()), e))?;
    let mut v = Vec::new();
    for entry in rd {
        let entry = entry.map_err(|e| Error::io(format!("listing {}", dir.display()), e))?;
        let p = entry.path();
        if p.is_dir() {
            v.push(p);
        }
    }
    v.sort();
    Ok(v)
}

/// `(seed, path)` of every `seed-<n>.csv` in `dir`, by seed.
fn seed_files(dir: &Path) -> Result<Vec<(u64, PathBuf)>> {
    let rd = fs::read_dir(dir).map_err(|e| Error::io(format!("listing {}", dir.display()), e))?;
    let mut v = Vec::new();
    for entry in rd {
        let entry = entry.map_err(|e| Error::io(format!("listing {}", dir.display()), e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if let Some(seed) = parse_seed_file_name(&name) {
            if entry.path().is_file() {
                v.push((seed, entry.path()));
            }
        }
    }
    v.sort();
    Ok(v)
}

/// `seed-<n>.csv` → `n`.
pub fn parse_seed_file_name(name: &str) -> Option<u64> {
    let digits = name.strip_prefix("seed-")?.strip_suffix(".csv")?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

fn has_runs(env_dir: &Path) -> Result<bool> {
    for m in sorted_subdirs(env_dir)? {
        if !seed_files(&m)?.is_empty() {
            return Ok(true);
        }
    }
    Ok(false)
}

/// Splits one CSV line into fields (RFC 4180 quoting: `"a,b"` and `""`).
fn split_csv_line(line: &str) -> std::result::Result<Vec<String>, String> {
    let mut fields = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    let mut at_field_start = true;
    while let Some(c) = chars.next() {
        if quoted {
            if c == '"' {
                if chars.peek() == Some(&'"') {
                    cur.push('"');
                    chars.next();
                } else {
                    quoted = false;
                }
            } else {
                cur.push(c);
            }
        } else if c == ',' {
            fields.push(std::mem::take(&mut cur));
            at_field_start = true;
            continue;
        } else if c == '"' && at_field_start {
            quoted = true;
        } else {
            cur.push(c);
        }
        at_field_start = false;
    }
    if quoted {
        return Err("unterminated quoted field".into());
    }
    fields.push(cur);
    Ok(fields)
}

/// Reads one run CSV (see the module doc for the columns and checks).
pub fn read_run_csv(path: &Path, method: &str, seed: u64) -> Result<RunData> {
    let text = read_text(path)?;
    parse_run_csv(&text, &path.display().to_string(), method, seed)
}

/// Parses the text of a run CSV; `file` names it in errors.
pub fn parse_run_csv(text: &str, file: &str, method: &str, seed: u64) -> Result<RunData> {
    let bad = |line: usize, msg: String| Error::Input(format!("{file}:{line}: {msg}"));
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines
        .next()
        .ok_or_else(|| Error::Input(format!("{file}: empty file (expected a CSV header)")))?;
    let header = split_csv_line(header.trim_start_matches('\u{feff}')).map_err(|e| bad(1, e))?;
    let mut col = [0usize; 8];
    for (k, name) in CSV_COLUMNS.iter().enumerate() {
        col[k] = header
            .iter()
            .position(|h| h.trim() == *name)
            .ok_or_else(|| {
                bad(
                    1,
                    format!(
                        "missing column `{name}` (expected columns: {})",
                        CSV_COLUMNS.join(",")
                    ),
                )
            })?;
    }
    let mut run = RunData {
        method: method.to_string(),
        seed,
        returns: Vec::new(),
        steps: Vec::new(),
        cumulative_steps: Vec::new(),
        success: Vec::new(),
        final_dfa_state: Vec::new(),
        intrinsic_return: Vec::new(),
        mean_trust: Vec::new(),
        manifest: None,
    };
    for (i, line) in lines {
        let ln = i + 1;
        let fields = split_csv_line(line.trim_end_matches('\r')).map_err(|e| bad(ln, e))?;
        if fields.len() < header.len() {
            return Err(bad(
                ln,
                format!("{} fields, the header has {}", fields.len(), header.len()),
            ));
        }
        let field = |k: usize| fields[col[k]].trim();
        let int = |k: usize| -> Result<u64> {
            field(k).parse::<u64>().map_err(|_| {
                bad(
                    ln,
                    format!(
                        "column `{}`: `{}` is not a non-negative integer",
                        CSV_COLUMNS[k],
                        field(k)
                    ),
                )
            })
        };
        let float = |k: usize| -> Result<f64> {
            let v = field(k).parse::<f64>().map_err(|_| {
                bad(
                    ln,
                    format!(
                        "column `{}`: `{}` is not a number",
                        CSV_COLUMNS[k],
                        field(k)
                    ),
                )
            })?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(
                    ln,
                    format!("column `{}`: {v} is not finite", CSV_COLUMNS[k]),
                ))
            }
        };
        let episode = int(0)?;
        if episode != run.returns.len() as u64 {
            return Err(bad(
                ln,
                format!(
                    "column `episode`: expected episode {} (episodes are numbered from 0, consecutively), found {episode}",
                    run.returns.len()
                ),
            ));
        }
        let ret = float(1)?;
        let steps = int(2)?;
        let cum = int(3)?;
        let expected = run.cumulative_steps.last().copied().unwrap_or(0) + steps;
        if cum != expected {
            return Err(bad(
                ln,
                format!(
                    "column `cumulative_steps`: {cum} is not the running sum of `steps` ({expected})"
                ),
            ));
        }
        let success = match field(4) {
            "1" | "true" => true,
            "0" | "false" => false,
            other => {
                return Err(bad(
                    ln,
                    format!("column `success`: `{other}` is not 0/1 or false/true"),
                ))
            }
        };
        let trust = if field(7).is_empty() {
            None
        } else {
            let t = float(7)?;
            if !(0.0..=1.0).contains(&t) {
                return Err(bad(
                    ln,
                    format!("column `mean_trust`: {t} is out of range: must be in [0, 1]"),
                ));
            }
            Some(t)
        };
        run.returns.push(ret);
        run.steps.push(steps);
        run.cumulative_steps.push(cum);
        run.success.push(success);
        run.final_dfa_state.push(field(5).to_string());
        run.intrinsic_return.push(float(6)?);
        run.mean_trust.push(trust);
    }
    if run.is_empty() {
        return Err(Error::Input(format!("{file}: no episodes (only a header)")));
    }
    Ok(run)
}

/// Reads the fields of a manifest that statistics use.
pub fn read_manifest(path: &Path) -> Result<RunManifest> {
    let text = read_text(path)?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Error::Input(format!("{}: not valid JSON: {e}", path.display())))?;
    manifest_from_json(&v, &path.display().to_string())
}

/// Extracts the [`RunManifest`] fields from a manifest's JSON.
pub fn manifest_from_json(v: &serde_json::Value, file: &str) -> Result<RunManifest> {
    let obj = v
        .as_object()
        .ok_or_else(|| Error::Input(format!("{file}: a manifest must be a JSON object")))?;
    let diagnostics = obj.get("diagnostics").and_then(|d| d.as_object());
    // A field at the top level, else inside `diagnostics`.
    let get = |key: &str| -> Option<(String, &serde_json::Value)> {
        if let Some(x) = obj.get(key).filter(|x| !x.is_null()) {
            return Some((key.to_string(), x));
        }
        diagnostics
            .and_then(|d| d.get(key))
            .filter(|x| !x.is_null())
            .map(|x| (format!("diagnostics.{key}"), x))
    };
    let wrong = |key: &str, want: &str, found: &serde_json::Value| {
        Error::Input(format!(
            "{file}: field `{key}` must be {want}, found {found}"
        ))
    };
    let string = |key: &str| -> Result<Option<String>> {
        get(key)
            .map(|(k, x)| {
                x.as_str()
                    .map(str::to_string)
                    .ok_or_else(|| wrong(&k, "a string", x))
            })
            .transpose()
    };
    let finite = |k: &str, x: &serde_json::Value| {
        x.as_f64()
            .filter(|f| f.is_finite())
            .ok_or_else(|| wrong(k, "a finite number", x))
    };
    let float =
        |key: &str| -> Result<Option<f64>> { get(key).map(|(k, x)| finite(&k, x)).transpose() };
    let q_allowed = get("q_allowed")
        .map(|(k, x)| match x.as_array().map(Vec::as_slice) {
            Some([lo, hi]) => Ok((finite(&k, lo)?, finite(&k, hi)?)),
            _ => Err(wrong(&k, "a pair [lo, hi]", x)),
        })
        .transpose()?;
    Ok(RunManifest {
        method: string("method")?,
        seed: get("seed")
            .map(|(k, x)| {
                x.as_u64()
                    .ok_or_else(|| wrong(&k, "a non-negative integer", x))
            })
            .transpose()?,
        env: string("env")?,
        q_max_abs: float("q_max_abs")?,
        q_min: float("q_min")?,
        q_max: float("q_max")?,
        q_allowed,
        q_out_of_range: get("q_out_of_range")
            .map(|(k, x)| x.as_bool().ok_or_else(|| wrong(&k, "true or false", x)))
            .transpose()?,
        teacher_dominated_share: float("teacher_dominated_share")?,
    })
}

/// What the report shows about the teacher (from `teacher.json`).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TeacherInfo {
    /// Greedy success rate at its last evaluation.
    pub greedy_success: Option<f64>,
    /// The success rate it had to reach.
    pub target_success: Option<f64>,
    pub solved: Option<bool>,
    pub episodes_trained: Option<u64>,
}

impl TeacherInfo {
    /// Reads the fields from a teacher artifact's JSON (missing or mistyped
    /// fields are `None`: the artifact is otherwise opaque here).
    pub fn from_json(v: &serde_json::Value) -> TeacherInfo {
        TeacherInfo {
            greedy_success: v.get("greedy_success").and_then(|x| x.as_f64()),
            target_success: v.get("target_success").and_then(|x| x.as_f64()),
            solved: v.get("solved").and_then(|x| x.as_bool()),
            episodes_trained: v.get("episodes_trained").and_then(|x| x.as_u64()),
        }
    }
}

fn check_manifest(m: &RunManifest, path: &Path, env: &str, method: &str, seed: u64) -> Result<()> {
    let mismatch = |key: &str, found: String, want: String| {
        Err(Error::Input(format!(
            "{}: field `{key}` is {found} but the file lies at {want}",
            path.display()
        )))
    };
    if let Some(s) = m.seed {
        if s != seed {
            return mismatch("seed", s.to_string(), format!("seed-{seed}"));
        }
    }
    if let Some(x) = &m.method {
        if x != method {
            return mismatch("method", format!("`{x}`"), format!("method `{method}`"));
        }
    }
    if let Some(x) = &m.env {
        if x != env {
            return mismatch("env", format!("`{x}`"), format!("env `{env}`"));
        }
    }
    Ok(())
}

pub use crate::store::{atomic_write as write_atomic, temp_path_for};

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str =
        "episode,return,steps,cumulative_steps,success,final_dfa_state,intrinsic_return,mean_trust";

    #[test]
    fn parses_rows_and_empty_trust() {
        let text = format!("{HEADER}\n0,-1.5,10,10,0,start,0,\n1,99.5,5,15,1,\"done\",0.25,0.75\n");
        let r = parse_run_csv(&text, "f.csv", "cadent", 3).unwrap();
        assert_eq!(r.returns, [-1.5, 99.5]);
        assert_eq!(r.cumulative_steps, [10, 15]);
        assert_eq!(r.success, [false, true]);
        assert_eq!(r.final_dfa_state, ["start", "done"]);
        assert_eq!(r.mean_trust, [None, Some(0.75)]);
    }

    #[test]
    fn columns_found_by_name() {
        let text = "mean_trust,intrinsic_return,final_dfa_state,success,cumulative_steps,steps,return,episode,extra\n,0,q0,1,4,4,2.0,0,x\n";
        let r = parse_run_csv(text, "f.csv", "pd", 0).unwrap();
        assert_eq!(r.returns, [2.0]);
        assert_eq!(r.steps, [4]);
    }

    #[test]
    fn rejects_inconsistent_cumulative_steps() {
        let text = format!("{HEADER}\n0,1,10,10,0,s,0,\n1,1,5,16,0,s,0,\n");
        let e = parse_run_csv(&text, "f.csv", "pd", 0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("f.csv:3") && e.contains("cumulative_steps"),
            "{e}"
        );
    }

    #[test]
    fn rejects_non_finite_and_gaps() {
        let text = format!("{HEADER}\n0,NaN,10,10,0,s,0,\n");
        let e = parse_run_csv(&text, "f.csv", "pd", 0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("not finite"), "{e}");
        let text = format!("{HEADER}\n1,1,10,10,0,s,0,\n");
        let e = parse_run_csv(&text, "f.csv", "pd", 0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("expected episode 0"), "{e}");
    }

    #[test]
    fn seed_file_names() {
        assert_eq!(parse_seed_file_name("seed-12.csv"), Some(12));
        assert_eq!(parse_seed_file_name("seed-.csv"), None);
        assert_eq!(parse_seed_file_name("seed-1.csv.tmp"), None);
        assert_eq!(parse_seed_file_name(".seed-1.tmp-5.csv"), None);
    }

    #[test]
    fn manifest_fields() {
        let v: serde_json::Value = serde_json::json!({
            "method": "cadent", "seed": 2, "q_out_of_range": true, "q_max_abs": 2000.5,
            "config": {"anything": 1}
        });
        let m = manifest_from_json(&v, "m.json").unwrap();
        assert_eq!(m.q_out_of_range, Some(true));
        assert_eq!(m.q_max_abs, Some(2000.5));
        assert_eq!(m.teacher_dominated_share, None);
        let bad = serde_json::json!({"q_out_of_range": "yes"});
        assert!(manifest_from_json(&bad, "m.json").is_err());
        // As `cadent run` writes it: diagnostics nested.
        let v = serde_json::json!({
            "method": "pd", "seed": 0,
            "diagnostics": {"q_max_abs": 3.5, "q_min": -3.5, "q_max": 1.0,
                            "q_allowed": [-20.0, 110.0], "q_out_of_range": false,
                            "teacher_dominated_share": 0.0}
        });
        let m = manifest_from_json(&v, "m.json").unwrap();
        assert_eq!(m.q_out_of_range, Some(false));
        assert_eq!(m.q_allowed, Some((-20.0, 110.0)));
        let bad = serde_json::json!({"diagnostics": {"q_allowed": [1.0]}});
        let e = manifest_from_json(&bad, "m.json").unwrap_err().to_string();
        assert!(e.contains("diagnostics.q_allowed"), "{e}");
    }
}
