//! One environment ([`RawEnv`], wrapped by `cadent.env.CadentEnv`), and
//! its `rgb_array` frames: `cadent render`'s drawing code
//! ([`cadent::plot::render::render_rgb`]), not a copy of it.

use crate::core::{load, parse_variant, Act, Core, Out, Static};
use crate::errors::{guard, lock, py_err};
use crate::instances::select;
use cadent::env::Scene;
use cadent::{EnvConfig, Error};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use std::path::PathBuf;
use std::sync::Mutex;

/// One environment (see the module documentation).
#[pyclass(module = "cadent._cadent", frozen)]
pub struct RawEnv {
    st: Static,
    core: Mutex<Core>,
}

/// What `RawEnv` returns: `(obs, reward, terminated, truncated, labels, s, q)`.
type OutTuple<'py> = (
    Bound<'py, PyList>,
    f64,
    bool,
    bool,
    Bound<'py, PyList>,
    usize,
    usize,
);

impl RawEnv {
    fn out<'py>(&self, py: Python<'py>, o: &Out) -> PyResult<OutTuple<'py>> {
        Ok((
            PyList::new(py, o.obs.as_slice())?,
            o.reward,
            o.terminated,
            o.truncated,
            self.st.label_list(py, &o.labels)?,
            o.s,
            o.q,
        ))
    }

    fn run<'py>(
        &self,
        py: Python<'py>,
        what: &str,
        f: impl FnOnce(&mut Core, &EnvConfig) -> Result<Out, Error> + Send,
    ) -> PyResult<OutTuple<'py>> {
        let o = guard(what, || {
            py.detach(|| {
                let mut core = lock(&self.core)?;
                f(&mut core, &self.st.cfg).map_err(py_err)
            })
        })?;
        self.out(py, &o)
    }
}

#[pymethods]
impl RawEnv {
    /// `RawEnv(kind, variant, overrides, env_file, entropy, instance, split)`:
    /// `variant` plays generated instance `instance` (in `split` if given;
    /// `split` alone: its first id), or the file's world without either.
    #[new]
    #[pyo3(signature = (kind, variant="target", overrides=Vec::new(), env_file=None, entropy=0, instance=None, split=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        kind: &str,
        variant: &str,
        overrides: Vec<String>,
        env_file: Option<PathBuf>,
        entropy: u64,
        instance: Option<u64>,
        split: Option<&str>,
    ) -> PyResult<RawEnv> {
        guard("RawEnv()", || {
            let variant = parse_variant(variant)?;
            let cfg = load(kind, env_file, &overrides)?;
            let cfg = select(cfg, variant, instance, split)?;
            let core = Core::new(&cfg, variant, entropy)?;
            let st = Static::new(py, cfg, variant, &*core.env);
            Ok(RawEnv {
                st,
                core: Mutex::new(core),
            })
        })
    }

    /// The environment's description (a dict).
    fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard("RawEnv.spec", || {
            let core = lock(&self.core)?;
            self.st.spec(py, &*core.env)
        })
    }

    /// Starts an episode: `(obs, 0.0, False, False, [], s, q)`.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&self, py: Python<'py>, seed: Option<u64>) -> PyResult<OutTuple<'py>> {
        self.run(py, "RawEnv.reset", |c, cfg| c.reset(cfg, seed))
    }

    /// One discrete step: `(obs, reward, terminated, truncated, labels, s, q)`.
    fn step<'py>(&self, py: Python<'py>, action: i64) -> PyResult<OutTuple<'py>> {
        let a = self
            .st
            .check_action(action)
            .map_err(PyValueError::new_err)?;
        self.run(py, "RawEnv.step", move |c, cfg| {
            c.step(cfg, Act::Discrete(a))
        })
    }

    /// One continuous step (see the environment's Action Space).
    fn step_continuous<'py>(&self, py: Python<'py>, action: Vec<f64>) -> PyResult<OutTuple<'py>> {
        self.run(py, "RawEnv.step_continuous", move |c, cfg| {
            c.step(cfg, Act::Continuous(&action))
        })
    }

    /// The scene with the agent at `position` (from the last observation),
    /// as `(rgb bytes, height, width)`.
    fn render_rgb<'py>(
        &self,
        py: Python<'py>,
        obs: Vec<f64>,
        width: u32,
    ) -> PyResult<(Bound<'py, PyBytes>, u32, u32)> {
        let (buf, h, w) = guard("RawEnv.render_rgb", || {
            let core = lock(&self.core)?;
            let scene = core.env.scene();
            frame(self.st.kind, &scene, &obs, width)
        })?;
        Ok((PyBytes::new(py, &buf), h, w))
    }
}

/// Where to draw the agent: the scene's position components of `obs`
/// (classic mountain car: on its track, `sin(3x)·0.45 + 0.55`).
pub fn agent_position(kind: &str, scene: &Scene, obs: &[f64]) -> Option<(f64, f64)> {
    let (ix, iy) = scene.position_dims;
    let x = *obs.get(ix)?;
    let y = if kind == "mountain_car" {
        (3.0 * x).sin() * 0.45 + 0.55
    } else {
        *obs.get(iy)?
    };
    Some((x, y))
}

/// The frame of `scene` with the agent at the position of `obs`, as
/// `(rgb bytes, height, width)`.
pub fn frame(kind: &str, scene: &Scene, obs: &[f64], width: u32) -> PyResult<(Vec<u8>, u32, u32)> {
    cadent::plot::render::render_rgb(scene, agent_position(kind, scene, obs), width).map_err(py_err)
}
