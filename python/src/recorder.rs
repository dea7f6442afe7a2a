//! A run of a method written in Python ([`RawRecorder`], wrapped by
//! `cadent.recorder.Recorder`), written by [`cadent::external::write_run`]
//! in the layout and schema of `cadent run`, marked external.

use crate::core::load;
use crate::errors::{arg_err, guard, lock, py_err};
use crate::teacher::RawTeacher;
use cadent::external::{self, ExternalEpisode, ExternalMeta};
use cadent::store::{ExternalRun, Layout};
use cadent::EnvConfig;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

/// See the module documentation.
#[pyclass(module = "cadent._cadent", frozen)]
pub struct RawRecorder {
    cfg: EnvConfig,
    layout: Layout,
    meta: Mutex<ExternalMeta>,
    overwrite: bool,
    started: Instant,
    /// The episodes so far; `None` once closed.
    episodes: Mutex<Option<Vec<ExternalEpisode>>>,
}

#[pymethods]
impl RawRecorder {
    /// `RawRecorder(results, kind, method, seed, config_json, recorder,
    /// overrides, env_file, teacher, overwrite)`.
    #[new]
    #[pyo3(signature = (results, kind, method, seed, config_json, recorder, overrides=Vec::new(), env_file=None, teacher=None, overwrite=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        results: PathBuf,
        kind: &str,
        method: &str,
        seed: u64,
        config_json: &str,
        recorder: String,
        overrides: Vec<String>,
        env_file: Option<PathBuf>,
        teacher: Option<PyRef<'_, RawTeacher>>,
        overwrite: bool,
    ) -> PyResult<RawRecorder> {
        guard("Recorder()", || {
            external::check_method_name(method).map_err(|e| arg_err("method", e))?;
            let config: serde_json::Value =
                serde_json::from_str(config_json).map_err(|e| arg_err("config", e))?;
            let cfg = load(kind, env_file, &overrides)?;
            Ok(RawRecorder {
                cfg,
                layout: Layout::new(results),
                meta: Mutex::new(ExternalMeta {
                    method: method.to_string(),
                    seed,
                    external: ExternalRun { recorder, config },
                    teacher: teacher.map(|t| t.reference()),
                    wall_time_s: 0.0,
                }),
                overwrite,
                started: Instant::now(),
                episodes: Mutex::new(Some(Vec::new())),
            })
        })
    }

    /// Records one episode; `final_dfa_state` is an index or a state name.
    /// Checked at once (a bad episode raises `ValueError` naming it).
    #[pyo3(signature = (ret, steps, success, final_dfa_state, intrinsic_return=0.0))]
    fn episode(
        &self,
        ret: f64,
        steps: u64,
        success: bool,
        final_dfa_state: &Bound<'_, PyAny>,
        intrinsic_return: f64,
    ) -> PyResult<()> {
        let dfa = &self.cfg.dfa;
        let q = if let Ok(name) = final_dfa_state.extract::<String>() {
            dfa.state_names()
                .iter()
                .position(|n| *n == name)
                .ok_or_else(|| {
                    arg_err(
                        "final_dfa_state",
                        format!(
                            "{name:?} is not a state of the automaton ({})",
                            dfa.state_names().join(", ")
                        ),
                    )
                })?
        } else {
            final_dfa_state.extract::<usize>().map_err(|_| {
                arg_err(
                    "final_dfa_state",
                    "expected a DFA state index (int >= 0) or a state name (str)",
                )
            })?
        };
        guard("Recorder.episode", || {
            let mut eps = lock(&self.episodes)?;
            let eps = eps
                .as_mut()
                .ok_or_else(|| PyValueError::new_err("this recorder is closed"))?;
            let e = ExternalEpisode {
                ret,
                steps,
                success,
                final_dfa_state: q,
                intrinsic_return,
            };
            // The episode's checks, with its number in the message.
            external::rows(&self.cfg, std::slice::from_ref(&e)).map_err(|err| {
                PyValueError::new_err(err.to_string().replacen(
                    "episode 0",
                    &format!("episode {}", eps.len()),
                    1,
                ))
            })?;
            eps.push(e);
            Ok(())
        })
    }

    /// Episodes recorded so far.
    fn __len__(&self) -> PyResult<usize> {
        Ok(lock(&self.episodes)?.as_ref().map_or(0, Vec::len))
    }

    /// Whether the run has been written (or discarded).
    fn closed(&self) -> PyResult<bool> {
        Ok(lock(&self.episodes)?.is_none())
    }

    /// Writes the run (CSV, then manifest; atomically) and returns the
    /// CSV's path. A second call does nothing and returns `None`.
    fn close(&self, py: Python<'_>) -> PyResult<Option<PathBuf>> {
        guard("Recorder.close", || {
            let Some(eps) = lock(&self.episodes)?.take() else {
                return Ok(None);
            };
            let mut meta = lock(&self.meta)?.clone();
            meta.wall_time_s = self.started.elapsed().as_secs_f64();
            py.detach(|| {
                external::write_run(&self.layout, &self.cfg, &meta, &eps, self.overwrite)
                    .map_err(py_err)
            })?;
            let (csv, _) =
                external::run_paths(&self.layout, self.cfg.name(), &meta.method, meta.seed);
            Ok(Some(csv))
        })
    }

    /// Closes without writing anything (a `with` block left by an exception).
    fn discard(&self) -> PyResult<()> {
        lock(&self.episodes)?.take();
        Ok(())
    }

    /// Where the run's files go: `(csv, manifest)`.
    fn paths(&self) -> PyResult<(PathBuf, PathBuf)> {
        let m = lock(&self.meta)?;
        Ok(external::run_paths(
            &self.layout,
            self.cfg.name(),
            &m.method,
            m.seed,
        ))
    }
}
