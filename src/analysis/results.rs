//! Reading a results directory written by `cadent run` / `cadent experiment`,
//! with the writer's own types: every CSV row deserializes (serde, the `csv`
//! crate) into the [`EpisodeRow`] the runner writes, every manifest into the
//! [`RunManifest`] of [`crate::store`].
//!
//! # Layout
//!
//! ```text
//! DIR/<env>/<method>/seed-<n>.csv    one row per episode (header below)
//! DIR/<env>/<method>/seed-<n>.json   the run's manifest (store::RunManifest), optional
//! DIR/<env>/<method>/seed-<n>.eval.csv  greedy evaluations (learning.eval_every > 0), optional
//! DIR/<env>/teacher.json             the teacher artifact (opaque; a few fields reported)
//! DIR/<env>/dfa.dot                  the task automaton as Graphviz DOT
//! ```
//!
//! CSV header ([`CSV_HEADER`]; columns are found by name, so their order does
//! not matter and extra columns are ignored; every row has as many fields as
//! the header; fields are trimmed):
//!
//! | column | meaning | type |
//! |---|---|---|
//! | `episode` | episode index, from 0, consecutive | integer |
//! | `return` | extrinsic (environment) return of the episode | finite float |
//! | `steps` | environment steps in the episode | integer ≥ 0 |
//! | `cumulative_steps` | steps of this and all earlier episodes | integer = running sum of `steps` |
//! | `success` | task completed (accepting DFA state) | `0` or `1` |
//! | `final_dfa_state` | DFA state name at episode end | text |
//! | `intrinsic_return` | sum of the method's intrinsic terms | finite float |
//! | `mean_trust` | mean gate value ω over the episode's updates | finite float in [0, 1], or empty |
//!
//! A manifest, when present, must be a whole [`RunManifest`] as `cadent run`
//! writes it; its `env`, `method` and `seed` must match where it lies. The
//! statistics use its diagnostics (`q_max_abs`, `q_min`, `q_max`,
//! `q_allowed`, `q_out_of_range`, `teacher_dominated_share`). Without
//! manifests the report is still built from the CSVs alone; what only a
//! manifest knows (the Q-range) is then reported as unknown.
//!
//! An evaluation CSV (`episode,cumulative_steps,return,success_rate,steps`,
//! one row per greedy evaluation, [`crate::learn::student::EvalRow`]) must
//! have increasing episodes, finite returns and rates in [0, 1]; rows past
//! the episodes the statistics use are dropped.
//!
//! From `teacher.json`: `greedy_success`, `target_success`, `solved`,
//! `episodes_trained` (all optional; the rest is opaque).
//!
//! Files that do not match `seed-<n>.csv` (for example temporary files of an
//! interrupted run, or `figures/`) are ignored. A malformed CSV is an input
//! error naming the file, line and column: a corrupted result must not be
//! averaged into a figure.

pub use super::run_csv::{read_eval_csv, read_rows, CSV_COLUMNS};
use crate::error::{Error, Result};
pub use crate::learn::student::{EpisodeRow, EvalRow, CSV_HEADER};
pub use crate::store::RunManifest;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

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
    /// The greedy evaluations beside it (`seed-<n>.eval.csv`), if any.
    pub eval: Option<Vec<EvalRow>>,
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
            eval: self.eval.as_ref().map(|e| {
                e.iter()
                    .filter(|r| r.episode as usize <= n)
                    .cloned()
                    .collect()
            }),
        }
    }

    /// True when the manifest flags the Q-table as out of range.
    pub fn q_out_of_range(&self) -> bool {
        self.manifest
            .as_ref()
            .is_some_and(|m| m.diagnostics.q_out_of_range)
    }

    /// The run of `rows` (as the runner writes them), without a manifest.
    pub fn from_rows(method: &str, seed: u64, rows: Vec<EpisodeRow>) -> RunData {
        let mut run = RunData {
            method: method.to_string(),
            seed,
            returns: Vec::with_capacity(rows.len()),
            steps: Vec::with_capacity(rows.len()),
            cumulative_steps: Vec::with_capacity(rows.len()),
            success: Vec::with_capacity(rows.len()),
            final_dfa_state: Vec::with_capacity(rows.len()),
            intrinsic_return: Vec::with_capacity(rows.len()),
            mean_trust: Vec::with_capacity(rows.len()),
            manifest: None,
            eval: None,
        };
        for r in rows {
            run.returns.push(r.ret);
            run.steps.push(r.steps);
            run.cumulative_steps.push(r.cumulative_steps);
            run.success.push(r.success == 1);
            run.final_dfa_state.push(r.final_dfa_state);
            run.intrinsic_return.push(r.intrinsic_return);
            run.mean_trust.push(r.mean_trust);
        }
        run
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
            let eval_path = csv.with_extension("eval.csv");
            if eval_path.is_file() {
                run.eval = Some(read_eval_csv(&eval_path)?);
            }
            let manifest_path = csv.with_extension("json");
            if manifest_path.is_file() {
                let m = read_manifest(&manifest_path)?;
                check_manifest(&m, &manifest_path, &env, &method, seed)?;
                run.manifest = Some(m);
            }
            runs.push(run);
        }
        check_external(&runs, &mdir, &method)?;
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

/// An external run (manifest `external`, recorded outside cadent's learner)
/// must never pass for a built-in method's: refused under a built-in
/// method's name, and beside runs of cadent's own in one method directory.
fn check_external(runs: &[RunData], dir: &Path, method: &str) -> Result<()> {
    let external = |r: &&RunData| r.manifest.as_ref().is_some_and(|m| m.external.is_some());
    let Some(x) = runs.iter().find(external) else {
        return Ok(());
    };
    if crate::method::table::info(method).is_some() {
        return Err(Error::Input(format!(
            "{}: the run of seed {} is marked external (recorded outside cadent's learner) but lies under the built-in method `{method}`; move it to a directory of its own name",
            dir.display(),
            x.seed
        )));
    }
    if let Some(own) = runs
        .iter()
        .find(|r| r.manifest.as_ref().is_some_and(|m| m.external.is_none()))
    {
        return Err(Error::Input(format!(
            "{}: seed {} is an external run but seed {} is cadent's own: one method directory holds runs of one kind",
            dir.display(),
            x.seed,
            own.seed
        )));
    }
    Ok(())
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

/// Reads one run CSV (see the module doc for the columns and checks).
pub fn read_run_csv(path: &Path, method: &str, seed: u64) -> Result<RunData> {
    let file =
        fs::File::open(path).map_err(|e| Error::io(format!("reading {}", path.display()), e))?;
    let rows = read_rows(std::io::BufReader::new(file), &path.display().to_string())?;
    Ok(RunData::from_rows(method, seed, rows))
}

/// Reads a run manifest: the whole [`RunManifest`] `cadent run` writes.
/// Errors name the file, the field and the line/column.
pub fn read_manifest(path: &Path) -> Result<RunManifest> {
    let text = read_text(path)?;
    parse_manifest(&text, &path.display().to_string())
}

/// Parses a manifest's JSON text; `file` names it in errors.
pub fn parse_manifest(text: &str, file: &str) -> Result<RunManifest> {
    let bad = |field: String, e: &serde_json::Error| {
        Error::Input(format!(
            "{file}: not a run manifest as `cadent run` writes it: {field}{e}; remove the run's manifests to build the report from the CSVs alone (the Q-range is then unknown)"
        ))
    };
    let mut de = serde_json::Deserializer::from_str(text);
    let manifest = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let field = match e.path().to_string().as_str() {
            "." => String::new(),
            p => format!("field `{p}`: "),
        };
        bad(field, e.inner())
    })?;
    de.end().map_err(|e| bad(String::new(), &e))?;
    Ok(manifest)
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
    if m.seed != seed {
        return mismatch("seed", m.seed.to_string(), format!("seed-{seed}"));
    }
    if m.method != method {
        return mismatch(
            "method",
            format!("`{}`", m.method),
            format!("method `{method}`"),
        );
    }
    if m.env != env {
        return mismatch("env", format!("`{}`", m.env), format!("env `{env}`"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<RunData> {
        read_rows(text.as_bytes(), "f.csv").map(|rows| RunData::from_rows("pd", 0, rows))
    }

    fn err(text: &str) -> String {
        parse(text).unwrap_err().to_string()
    }

    #[test]
    fn columns_are_the_runner_header() {
        assert_eq!(CSV_COLUMNS.join(","), CSV_HEADER);
    }

    #[test]
    fn parses_rows_and_empty_trust() {
        let text =
            format!("{CSV_HEADER}\n0,-1.5,10,10,0,start,0,\n1,99.5,5,15,1,\"done\",0.25,0.75\n");
        let r = parse(&text).unwrap();
        assert_eq!(r.returns, [-1.5, 99.5]);
        assert_eq!(r.cumulative_steps, [10, 15]);
        assert_eq!(r.success, [false, true]);
        assert_eq!(r.final_dfa_state, ["start", "done"]);
        assert_eq!(r.mean_trust, [None, Some(0.75)]);
    }

    #[test]
    fn reads_back_what_csv_text_writes() {
        use crate::learn::student::csv_text;
        let rows: Vec<EpisodeRow> = (0..5u64)
            .map(|e| EpisodeRow {
                episode: e,
                ret: [-0.1, 100.0, 1e-7, -3.25e12, 0.30000000000000004][e as usize],
                steps: e * 3,
                cumulative_steps: 3 * e * (e + 1) / 2,
                success: (e % 2) as u8,
                final_dfa_state: format!("q{e}"),
                intrinsic_return: e as f64 / 3.0,
                mean_trust: (e > 1).then_some(1.0 / (e as f64)),
            })
            .collect();
        let text = csv_text(&rows);
        assert_eq!(read_rows(text.as_bytes(), "f.csv").unwrap(), rows);
    }

    #[test]
    fn columns_found_by_name() {
        let text = "mean_trust,intrinsic_return,final_dfa_state,success,cumulative_steps,steps,return,episode,extra\n,0,q0,1,4,4,2.0,0,x\n";
        let r = parse(text).unwrap();
        assert_eq!(r.returns, [2.0]);
        assert_eq!(r.steps, [4]);
    }

    #[test]
    fn rejects_missing_columns_and_empty_files() {
        let e = err("episode,return,steps,cumulative_steps,success,final_dfa_state,intrinsic_return\n0,1,1,1,0,s,0\n");
        assert!(e.contains("f.csv:1: missing column `mean_trust`"), "{e}");
        assert!(err("").contains("empty file"));
        assert!(err(&format!("{CSV_HEADER}\n")).contains("no episodes"));
    }

    #[test]
    fn rejects_inconsistent_cumulative_steps() {
        let e = err(&format!(
            "{CSV_HEADER}\n0,1,10,10,0,s,0,\n1,1,5,16,0,s,0,\n"
        ));
        assert!(
            e.contains("f.csv:3") && e.contains("cumulative_steps"),
            "{e}"
        );
    }

    #[test]
    fn rejects_non_finite_and_gaps() {
        let e = err(&format!("{CSV_HEADER}\n0,NaN,10,10,0,s,0,\n"));
        assert!(
            e.contains("f.csv:2: column `return`: NaN is not finite"),
            "{e}"
        );
        let e = err(&format!("{CSV_HEADER}\n1,1,10,10,0,s,0,\n"));
        assert!(e.contains("expected episode 0"), "{e}");
    }

    #[test]
    fn errors_name_the_column_and_its_text() {
        let e = err(&format!(
            "{CSV_HEADER}\n0,1,10,10,0,s,0,\n1,x,5,15,0,s,0,\n"
        ));
        assert!(
            e.contains("f.csv:3: column `return`: `x` is not a number"),
            "{e}"
        );
        let e = err(&format!("{CSV_HEADER}\n0,1,-1,10,0,s,0,\n"));
        assert!(
            e.contains("column `steps`: `-1` is not a non-negative integer"),
            "{e}"
        );
        for bad in ["2", "true"] {
            let e = err(&format!("{CSV_HEADER}\n0,1,10,10,{bad},s,0,\n"));
            assert!(
                e.contains(&format!("column `success`: `{bad}` is not 0 or 1")),
                "{e}"
            );
        }
        let e = err(&format!("{CSV_HEADER}\n0,1,10,10,0,s,0,1.5\n"));
        assert!(
            e.contains("column `mean_trust`: 1.5 is out of range"),
            "{e}"
        );
        let e = err(&format!("{CSV_HEADER}\n0,1,10,10,0,s\n"));
        assert!(e.contains("f.csv:2: 6 fields, the header has 8"), "{e}");
    }

    #[test]
    fn seed_file_names() {
        assert_eq!(parse_seed_file_name("seed-12.csv"), Some(12));
        assert_eq!(parse_seed_file_name("seed-.csv"), None);
        assert_eq!(parse_seed_file_name("seed-1.csv.tmp"), None);
        assert_eq!(parse_seed_file_name(".seed-1.tmp-5.csv"), None);
    }

    #[test]
    fn manifest_errors_name_the_field() {
        let e = parse_manifest("{\"format\": \"cadent-run/1\"}", "m.json")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("m.json: not a run manifest"), "{e}");
        assert!(e.contains("missing field"), "{e}");
        let e = parse_manifest("[1]", "m.json").unwrap_err().to_string();
        assert!(e.contains("m.json") && e.contains("line 1"), "{e}");
    }
}
