//! The teacher the command line uses ([`RawTeacher`], wrapped by
//! `cadent.teacher.Teacher`): read from a results directory exactly as
//! `cadent rollout --policy teacher` reads it (a torn or mismatched pair is
//! refused), or trained and saved as `cadent teacher` does; and the
//! inter-task mapping χ of its environment file.

use crate::core::{load, words};
use crate::errors::{arg_err, guard, lock, py_err};
use cadent::env::Env;
use cadent::learn::qtable::QTableFile;
use cadent::learn::teacher::TeacherArtifact;
use cadent::orchestrate::runner::{ensure_teacher, TeacherRequest};
use cadent::store::{self, Layout, TeacherRef};
use cadent::{EnvConfig, Obs, Variant};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyByteArray;
use std::path::PathBuf;
use std::sync::Mutex;

/// See the module documentation.
#[pyclass(module = "cadent._cadent", frozen)]
pub struct RawTeacher {
    cfg: EnvConfig,
    artifact: TeacherArtifact,
    /// `(n_states, n_q, n_actions)` of the Q-table and its values.
    shape: (usize, usize, usize),
    q: Vec<f64>,
    path: PathBuf,
    /// The target variant, built on the first `state_indices` call.
    target: Mutex<Option<Box<dyn Env>>>,
}

impl RawTeacher {
    /// What a run records of the teacher it used.
    pub fn reference(&self) -> TeacherRef {
        TeacherRef::of(&self.artifact)
    }
}

/// The teacher of `cfg` in `layout`, checked as `cadent rollout` checks it.
fn read(cfg: EnvConfig, layout: &Layout) -> PyResult<RawTeacher> {
    let path = layout.teacher(cfg.name());
    let artifact = store::read_teacher(&path).map_err(py_err)?.ok_or_else(|| {
        PyValueError::new_err(format!(
            "no teacher at {}; train one with `cadent teacher {}` or cadent.Teacher.train(...)",
            path.display(),
            cfg.name()
        ))
    })?;
    if artifact.teacher_hash != cfg.teacher_hash() {
        return Err(PyValueError::new_err(format!(
            "{} was trained for a different configuration of the source task (pass the same overrides or env_file, or train it again)",
            path.display()
        )));
    }
    let qp = layout.teacher_q(cfg.name());
    let bytes = std::fs::read(&qp)
        .map_err(|e| PyValueError::new_err(format!("reading {}: {e}", qp.display())))?;
    if store::sha256_hex(&bytes) != artifact.q_sha256 {
        return Err(PyValueError::new_err(format!(
            "{} does not belong to {} (an interrupted save?); train the teacher again with `cadent teacher`",
            qp.display(),
            path.display()
        )));
    }
    let table = QTableFile::decode(&bytes)
        .map_err(|e| PyValueError::new_err(format!("{}: {e}", qp.display())))?;
    Ok(RawTeacher {
        shape: (table.n_states(), table.n_q(), table.n_actions()),
        q: table.values().to_vec(),
        cfg,
        artifact,
        path,
        target: Mutex::new(None),
    })
}

#[pymethods]
impl RawTeacher {
    /// The teacher saved in `results` for `kind` (with `overrides` / `env_file`).
    #[staticmethod]
    #[pyo3(signature = (results, kind, overrides=Vec::new(), env_file=None))]
    fn load(
        results: PathBuf,
        kind: &str,
        overrides: Vec<String>,
        env_file: Option<PathBuf>,
    ) -> PyResult<RawTeacher> {
        guard("Teacher.load", || {
            let cfg = load(kind, env_file, &overrides)?;
            read(cfg, &Layout::new(results))
        })
    }

    /// Trains the teacher as `cadent teacher --out results` does (replacing
    /// the saved one) and returns it as read back from disk.
    #[staticmethod]
    #[pyo3(signature = (results, kind, overrides=Vec::new(), env_file=None, seed=None, episodes=None))]
    fn train(
        py: Python<'_>,
        results: PathBuf,
        kind: &str,
        overrides: Vec<String>,
        env_file: Option<PathBuf>,
        seed: Option<u64>,
        episodes: Option<u64>,
    ) -> PyResult<RawTeacher> {
        guard("Teacher.train", || {
            if episodes == Some(0) {
                return Err(arg_err("episodes", "must be at least 1"));
            }
            let cfg = load(kind, env_file, &overrides)?;
            let layout = Layout::new(results);
            py.detach(|| {
                ensure_teacher(
                    &cfg,
                    &layout,
                    TeacherRequest {
                        seed,
                        episodes,
                        retrain: true,
                    },
                    true,
                )
                .map_err(py_err)
            })?;
            read(cfg, &layout)
        })
    }

    /// The artifact (`teacher.json`) as JSON text.
    fn artifact_json(&self) -> String {
        serde_json::to_string(&self.artifact).expect("serializable")
    }

    /// Where the artifact lies.
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    /// `(n_states, n_q, n_actions)` of the Q-table.
    fn shape(&self) -> (usize, usize, usize) {
        self.shape
    }

    /// The Q-table's values (float64, table order `(s·|Q| + q)·|A| + a`).
    fn q_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyByteArray> {
        let mut b = Vec::with_capacity(self.q.len() * 8);
        for v in &self.q {
            b.extend_from_slice(&v.to_ne_bytes());
        }
        PyByteArray::new(py, &b)
    }

    /// χ of every target tabular state (int64 source states); a
    /// `ValueError` when the file's variants cannot be mapped.
    fn chi_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyByteArray>> {
        let chi = guard("Teacher.chi", || self.cfg.mapping_table().map_err(py_err))?;
        let mut b = Vec::with_capacity(chi.len() * 8);
        for c in chi {
            b.extend_from_slice(&(c as i64).to_ne_bytes());
        }
        Ok(PyByteArray::new(py, &b))
    }

    /// `(n_target_states, obs_len)` of the target variant.
    fn target_shape(&self) -> PyResult<(usize, usize)> {
        guard("Teacher.target_shape", || {
            let mut t = lock(&self.target)?;
            let env = self.target_env(&mut t)?;
            Ok((env.spec().n_states, env.spec().obs.len()))
        })
    }

    /// The target tabular state of each of the `n` observations in `obs`
    /// (float64 bytes, `n × obs_len`), as int64 bytes.
    fn state_indices<'py>(
        &self,
        py: Python<'py>,
        obs: &[u8],
        n: usize,
    ) -> PyResult<Bound<'py, PyByteArray>> {
        let out = guard("Teacher.mapped_state", || {
            let mut t = lock(&self.target)?;
            let env = self.target_env(&mut t)?;
            let d = env.spec().obs.len();
            let vals: Vec<f64> = words("obs", obs, n * d)?.map(f64::from_ne_bytes).collect();
            let mut out = Vec::with_capacity(n * 8);
            for (i, row) in vals.chunks_exact(d.max(1)).take(n).enumerate() {
                let s = env
                    .state_index(&Obs::from_slice(row))
                    .map_err(|e| arg_err("obs", format!("row {i}: {e}")))?;
                out.extend_from_slice(&(s as i64).to_ne_bytes());
            }
            Ok(out)
        })?;
        Ok(PyByteArray::new(py, &out))
    }
}

impl RawTeacher {
    fn target_env<'a>(&self, slot: &'a mut Option<Box<dyn Env>>) -> PyResult<&'a dyn Env> {
        if slot.is_none() {
            *slot = Some(self.cfg.build(Variant::Target).map_err(py_err)?);
        }
        Ok(&**slot.as_ref().expect("built above"))
    }
}
