//! `cadent._cadent`: the Rust side of the `cadent` Python package, one
//! module per concern, each class wrapped by a pure-Python one:
//!
//! * [`env::RawEnv`] → `cadent.env.CadentEnv` (a `gymnasium.Env`);
//! * [`vector::RawVecEnv`] → `cadent.vector.VectorEnv` (a
//!   `gymnasium.vector.VectorEnv`, next-step autoreset);
//! * [`tabular::RawTabularVecEnv`] → `cadent.tabular.TabularVectorEnv`
//!   (tabular indices and automaton states only, same-step autoreset);
//! * [`teacher::RawTeacher`] → `cadent.teacher.Teacher`;
//! * [`recorder::RawRecorder`] → `cadent.recorder.Recorder`;
//! * [`cli::cli_main`] → the `cadent` script and `python -m cadent`.
//!
//! No panic reaches Python: every call runs under `catch_unwind`
//! ([`errors::guard`]), and every cadent error becomes a Python exception
//! carrying the CLI's message (`ValueError` for bad input, `RuntimeError`
//! for the rest). An object whose call panicked is unusable afterwards (its
//! lock is poisoned) and says so. numpy data crosses as raw native-endian
//! bytes (`numpy.frombuffer`), so the package needs no numpy headers.

mod cli;
mod core;
mod env;
mod errors;
mod instances;
mod recorder;
mod tabular;
mod teacher;
mod vector;

use crate::core::load;
use crate::errors::{arg_err, guard};
use pyo3::prelude::*;
use std::path::PathBuf;

/// The resolved environment file of `kind` with `overrides` / `env_file`
/// (what a run's manifest records as `config`), as JSON.
#[pyfunction]
#[pyo3(signature = (kind, overrides=Vec::new(), env_file=None))]
fn resolved_config(
    kind: &str,
    overrides: Vec<String>,
    env_file: Option<PathBuf>,
) -> PyResult<String> {
    guard("resolved_config", || {
        let cfg = load(kind, env_file, &overrides)?;
        Ok(serde_json::to_string(&cfg.file).expect("serializable"))
    })
}

/// What built-in `method` uses in `kind` (with `overrides` / `env_file`):
/// `{"learning": ..., "transfer": ...}` as JSON, the transfer values being
/// the shared `[transfer]` ones with the method's own table applied.
#[pyfunction]
#[pyo3(signature = (kind, method, overrides=Vec::new(), env_file=None))]
fn hyperparameters(
    kind: &str,
    method: &str,
    overrides: Vec<String>,
    env_file: Option<PathBuf>,
) -> PyResult<String> {
    guard("hyperparameters", || {
        let m = cadent::Method::from_name(method).ok_or_else(|| {
            arg_err(
                "method",
                format!(
                    "{method:?} is not a built-in method; built-in methods: {}",
                    cadent::method::table::names().join(", ")
                ),
            )
        })?;
        let cfg = load(kind, env_file, &overrides)?;
        let v = serde_json::json!({
            "learning": cfg.file.learning,
            "transfer": cfg.file.transfer.for_method(m),
        });
        Ok(v.to_string())
    })
}

#[pymodule]
fn _cadent(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<env::RawEnv>()?;
    m.add_class::<vector::RawVecEnv>()?;
    m.add_class::<tabular::RawTabularVecEnv>()?;
    m.add_class::<teacher::RawTeacher>()?;
    m.add_class::<recorder::RawRecorder>()?;
    m.add_function(wrap_pyfunction!(cli::cli_main, m)?)?;
    m.add_function(wrap_pyfunction!(resolved_config, m)?)?;
    m.add_function(wrap_pyfunction!(hyperparameters, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // The built-in environments in registry order: kinds, and (Gymnasium
    // id, kind) pairs from the registry's rows.
    let rows = cadent::env::registry::ENVIRONMENTS;
    let kinds: Vec<&str> = rows.iter().map(|e| e.name).collect();
    m.add("KINDS", kinds)?;
    let ids: Vec<(&str, &str)> = rows.iter().map(|e| (e.gym_id, e.name)).collect();
    m.add("GYM_IDS", ids)?;
    // Each kind's context features (`context_in_obs`), in order.
    let context: Vec<(&str, Vec<&str>)> =
        rows.iter().map(|e| (e.name, e.context.to_vec())).collect();
    m.add("CONTEXT_FEATURES", context)?;
    m.add("METHODS", cadent::method::table::names())?;
    Ok(())
}
