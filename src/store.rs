//! Results on disk: layout, atomic writes, teacher reuse, run manifests.
//!
//! ```text
//! DIR/<env>/teacher.json            the teacher artifact (TeacherArtifact)
//! DIR/<env>/teacher-q.bin           its Q-table (little-endian f64, see QTableFile)
//! DIR/<env>/dfa.dot                 the task automaton
//! DIR/<env>/<method>/seed-<n>.csv   one row per episode
//! DIR/<env>/<method>/seed-<n>.json  the run's manifest (RunManifest)
//! ```
//!
//! Every file is written to a temporary name in the same directory and then
//! renamed, so an interrupted command never leaves a half-written file that
//! later counts as finished. A finished run (CSV and manifest present, the
//! manifest's configuration hash equal to the requested one and its CSV hash
//! equal to the CSV's) is never recomputed or overwritten unless asked.

use crate::config::{hash_json, EnvConfig, EnvFile};
use crate::error::{Error, Result};
use crate::learn::student::RunDiagnostics;
use crate::learn::teacher::TeacherArtifact;
use crate::learn::{Method, QTable};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A temporary sibling of `path` that keeps its extension (plotters picks
/// the image format from it): `dir/.name.tmp-<pid>-<n>.ext`, `n` counting
/// the temporaries of this process, so two threads writing one path never
/// share a temporary.
pub fn temp_path_for(path: &Path) -> PathBuf {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let id = format!("{}-{n}", std::process::id());
    let name = match path.extension() {
        Some(ext) => format!(".{stem}.tmp-{id}.{}", ext.to_string_lossy()),
        None => format!(".{stem}.tmp-{id}"),
    };
    path.with_file_name(name)
}

/// Writes a report: `value` as pretty JSON to `json`, and `markdown`
/// beside it (`json` with the extension `md`), each atomically; returns
/// both paths.
pub fn write_report<T: Serialize>(json: &Path, value: &T, markdown: &str) -> Result<Vec<PathBuf>> {
    atomic_write(
        json,
        serde_json::to_string_pretty(value)
            .expect("serializable")
            .as_bytes(),
    )?;
    let md = json.with_extension("md");
    atomic_write(&md, markdown.as_bytes())?;
    Ok(vec![json.to_path_buf(), md])
}

/// Writes `bytes` to `path` atomically: a temporary sibling, synced, then
/// renamed, and then the directory synced, so the rename itself survives a
/// crash (a file that is there after a restart is whole).
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write;
    if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| Error::io(format!("creating {}", dir.display()), e))?;
    }
    let tmp = temp_path_for(path);
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)?;
        let dir = match path.parent().filter(|p| !p.as_os_str().is_empty()) {
            Some(d) => d,
            None => Path::new("."),
        };
        std::fs::File::open(dir)?.sync_all()
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(format!("writing {}", path.display()), e)
    })
}

pub use crate::config::sha256_hex;

/// Paths of one results directory.
#[derive(Clone, Debug)]
pub struct Layout {
    pub root: PathBuf,
}

impl Layout {
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Layout { root: root.into() }
    }

    pub fn env_dir(&self, env: &str) -> PathBuf {
        self.root.join(env)
    }

    pub fn teacher(&self, env: &str) -> PathBuf {
        self.env_dir(env).join("teacher.json")
    }

    pub fn teacher_q(&self, env: &str) -> PathBuf {
        self.env_dir(env).join("teacher-q.bin")
    }

    pub fn dfa_dot(&self, env: &str) -> PathBuf {
        self.env_dir(env).join("dfa.dot")
    }

    /// `DIR/<env>/<method>`, for a method of any name (an external run's too).
    pub fn method_dir(&self, env: &str, method: &str) -> PathBuf {
        self.env_dir(env).join(method)
    }

    pub fn run_csv(&self, env: &str, method: Method, seed: u64) -> PathBuf {
        self.env_dir(env)
            .join(method.name())
            .join(format!("seed-{seed}.csv"))
    }

    /// The greedy evaluations of a run (`learning.eval_every > 0`).
    pub fn run_eval_csv(&self, env: &str, method: Method, seed: u64) -> PathBuf {
        self.env_dir(env)
            .join(method.name())
            .join(format!("seed-{seed}.eval.csv"))
    }

    pub fn run_manifest(&self, env: &str, method: Method, seed: u64) -> PathBuf {
        self.env_dir(env)
            .join(method.name())
            .join(format!("seed-{seed}.json"))
    }
}

/// The manifest written beside each run's CSV.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunManifest {
    /// `cadent-run/1`.
    pub format: String,
    pub crate_version: String,
    pub env: String,
    /// The method's name: a row of the method table, or, for an
    /// [`ExternalRun`], a method written elsewhere (e.g. in Python).
    pub method: String,
    pub seed: u64,
    pub episodes: u64,
    /// Identity of the run: hash of (resolved configuration, method, seed, teacher).
    pub run_hash: String,
    /// Hash of the resolved environment file.
    pub config_hash: String,
    /// The teacher used (None for `no_transfer`).
    pub teacher: Option<TeacherRef>,
    /// SHA-256 of the CSV file.
    pub csv_sha256: String,
    /// SHA-256 of the greedy-evaluation CSV (`seed-<n>.eval.csv`), when
    /// the run evaluated its greedy policy (`learning.eval_every > 0`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eval_csv_sha256: Option<String>,
    pub wall_time_s: f64,
    pub diagnostics: RunDiagnostics,
    /// The fully resolved environment file.
    pub config: EnvFile,
    /// Present when the run was not made by cadent's own learner but
    /// recorded from outside (`cadent.Recorder` in Python): what made it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub external: Option<ExternalRun>,
}

/// What recorded an external run, and its own configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExternalRun {
    /// The recorder (`cadent.Recorder` and its package version).
    pub recorder: String,
    /// The configuration the method's author gave, verbatim.
    pub config: serde_json::Value,
}

/// Which teacher a run used.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TeacherRef {
    pub teacher_hash: String,
    pub seed: u64,
    pub episodes_trained: u64,
    pub greedy_success: f64,
    pub solved: bool,
}

impl TeacherRef {
    pub fn of(a: &TeacherArtifact) -> Self {
        TeacherRef {
            teacher_hash: a.teacher_hash.clone(),
            seed: a.seed,
            episodes_trained: a.episodes_trained,
            greedy_success: a.greedy_success,
            solved: a.solved,
        }
    }
}

/// Identity of a run (what must match for a finished run to be reused).
pub fn run_hash(
    cfg: &EnvConfig,
    method: Method,
    seed: u64,
    teacher: Option<&TeacherRef>,
) -> String {
    #[derive(Serialize)]
    struct Key<'a> {
        config: String,
        method: Method,
        seed: u64,
        teacher: Option<&'a TeacherRef>,
    }
    hash_json(&Key {
        config: cfg.hash(),
        method,
        seed,
        teacher,
    })
}

/// State of a run on disk.
#[derive(Clone, Debug, PartialEq)]
pub enum RunState {
    /// Nothing (or only a stray CSV without manifest) is there.
    Missing,
    /// Finished with the same identity and an intact CSV.
    Finished(Box<RunManifest>),
    /// Finished, but with a different configuration, method, seed or teacher.
    Different(Box<RunManifest>),
    /// A manifest is there but the CSV is missing or does not match it.
    Corrupt(String),
}

/// Looks at a run's files.
pub fn run_state(layout: &Layout, env: &str, method: Method, seed: u64, hash: &str) -> RunState {
    let mp = layout.run_manifest(env, method, seed);
    let text = match std::fs::read_to_string(&mp) {
        Ok(t) => t,
        Err(_) => return RunState::Missing,
    };
    let m: RunManifest = match serde_json::from_str(&text) {
        Ok(m) => m,
        Err(e) => return RunState::Corrupt(format!("{}: unreadable manifest: {e}", mp.display())),
    };
    let csv = match std::fs::read(layout.run_csv(env, method, seed)) {
        Ok(b) => b,
        Err(_) => return RunState::Corrupt(format!("{}: manifest without CSV", mp.display())),
    };
    if sha256_hex(&csv) != m.csv_sha256 {
        return RunState::Corrupt(format!(
            "{}: the CSV does not match its manifest",
            mp.display()
        ));
    }
    if let Some(want) = &m.eval_csv_sha256 {
        let ok = std::fs::read(layout.run_eval_csv(env, method, seed))
            .is_ok_and(|b| &sha256_hex(&b) == want);
        if !ok {
            return RunState::Corrupt(format!(
                "{}: the evaluation CSV is missing or does not match its manifest",
                mp.display()
            ));
        }
    }
    if m.run_hash == hash {
        RunState::Finished(Box::new(m))
    } else {
        RunState::Different(Box::new(m))
    }
}

pub use crate::learn::qtable::QTableFile;

/// Reads a teacher artifact, if present and readable.
pub fn read_teacher(path: &Path) -> Result<Option<TeacherArtifact>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(Error::io(format!("reading {}", path.display()), e)),
    };
    serde_json::from_str(&text).map(Some).map_err(|e| {
        Error::Input(format!(
            "{} is not a valid teacher artifact: {e}",
            path.display()
        ))
    })
}

/// Saves a teacher artifact and its Q-table atomically, the Q-table first.
/// The two files cannot be renamed at once: an interrupted save can leave the
/// old `teacher.json` beside the new `teacher-q.bin`. The artifact records
/// the SHA-256 of its Q-table, so [`read_teacher_pair`] recognises such a
/// pair and treats it as no teacher (it is then retrained, deterministically),
/// and a failed write leaves the old pair intact.
pub fn write_teacher(layout: &Layout, a: &TeacherArtifact, q: &QTable) -> Result<()> {
    let bytes = QTableFile::encode(q);
    debug_assert_eq!(a.q_sha256, sha256_hex(&bytes));
    atomic_write(&layout.teacher_q(&a.env), &bytes)?;
    let json = serde_json::to_string_pretty(a).expect("serializable");
    atomic_write(&layout.teacher(&a.env), json.as_bytes())
}

/// The teacher of `env` in `layout` if its artifact and Q-table belong
/// together (the table's SHA-256 is the one the artifact records); `None`
/// when there is no artifact, or when the pair is torn (an interrupted save).
pub fn read_teacher_pair(layout: &Layout, env: &str) -> Result<Option<TeacherArtifact>> {
    Ok(read_teacher_with_q(layout, env)?.map(|(a, _)| a))
}

/// [`read_teacher_pair`] with the decoded Q-table.
pub fn read_teacher_with_q(
    layout: &Layout,
    env: &str,
) -> Result<Option<(TeacherArtifact, QTable)>> {
    let Some(a) = read_teacher(&layout.teacher(env))? else {
        return Ok(None);
    };
    match std::fs::read(layout.teacher_q(env)) {
        Ok(q) if sha256_hex(&q) == a.q_sha256 => {
            let table = QTableFile::decode(&q)
                .map_err(|e| Error::Input(format!("{}: {e}", layout.teacher_q(env).display())))?;
            Ok(Some((a, table)))
        }
        _ => Ok(None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn qtable_file_round_trips() {
        let mut q = QTable::new(3, 2, 4, 0.0);
        q.set(2, 1, 3, -1.25);
        q.set(0, 0, 0, 1e-300);
        let back = QTableFile::decode(&QTableFile::encode(&q)).unwrap();
        assert_eq!(back, q);
        assert!(QTableFile::decode(b"CADENTQ1").is_err());
    }

    #[test]
    fn atomic_write_leaves_no_temporary_file() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a/b.txt");
        atomic_write(&p, b"hello").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"hello");
        let names: Vec<_> = std::fs::read_dir(p.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1);
    }
}
