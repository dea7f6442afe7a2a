//! `n` environments stepped in one call ([`RawVecEnv`], wrapped by
//! `cadent.vector.VectorEnv`): the GIL released, Gymnasium 1.x next-step
//! autoreset, numpy data passed as raw bytes.

use crate::core::{load, parse_variant, Act, Core, Out, Static};
use crate::env::frame;
use crate::errors::{env_err, guard, lock, sub_err};
use cadent::learn::episode::{derive_seed, streams};
use cadent::{EnvConfig, EnvError, Error, Labels};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyBytes, PyDict, PyList, PyTuple};
use std::path::PathBuf;
use std::sync::Mutex;

/// One sub-environment of a [`RawVecEnv`].
struct Slot {
    core: Core,
    /// The last step ended the episode: the next step resets instead
    /// (Gymnasium's next-step autoreset).
    ended: bool,
}

/// `n` environments stepped in one call (see the module documentation).
#[pyclass(module = "cadent._cadent", frozen)]
pub struct RawVecEnv {
    st: Static,
    slots: Mutex<Vec<Slot>>,
    /// Worker threads (1: the calling thread steps every sub-environment).
    pool: Option<rayon::ThreadPool>,
}

/// The batched result of a reset or step, ready to become numpy arrays.
struct Batch {
    obs: Vec<u8>,
    reward: Vec<u8>,
    terminated: Vec<u8>,
    truncated: Vec<u8>,
    s: Vec<u8>,
    q: Vec<u8>,
    /// 1 where this call reset the sub-environment (autoreset).
    reset: Vec<u8>,
    labels: Vec<Labels>,
}

impl Batch {
    fn new(n: usize, d: usize) -> Batch {
        Batch {
            obs: Vec::with_capacity(n * d * 8),
            reward: Vec::with_capacity(n * 8),
            terminated: Vec::with_capacity(n),
            truncated: Vec::with_capacity(n),
            s: Vec::with_capacity(n * 8),
            q: Vec::with_capacity(n * 8),
            reset: Vec::with_capacity(n),
            labels: Vec::with_capacity(n),
        }
    }

    fn push(&mut self, o: &Out, reset: bool) {
        for v in o.obs.as_slice() {
            self.obs.extend_from_slice(&v.to_ne_bytes());
        }
        self.reward.extend_from_slice(&o.reward.to_ne_bytes());
        self.terminated.push(o.terminated as u8);
        self.truncated.push(o.truncated as u8);
        self.s.extend_from_slice(&(o.s as i64).to_ne_bytes());
        self.q.extend_from_slice(&(o.q as i64).to_ne_bytes());
        self.reset.push(reset as u8);
        self.labels.push(o.labels);
    }
}

impl RawVecEnv {
    /// Runs `f` on every slot (on the pool if there is one), results in
    /// slot order; the first error (lowest index) is returned with its index.
    #[allow(clippy::type_complexity)]
    fn each(
        &self,
        f: impl Fn(usize, &mut Slot, &EnvConfig) -> Result<(Out, bool), Error> + Sync,
    ) -> PyResult<Result<Batch, (usize, Error)>> {
        let mut guard = lock(&self.slots)?;
        let slots: &mut Vec<Slot> = &mut guard;
        let cfg = &self.st.cfg;
        let results: Vec<Result<(Out, bool), Error>> = match &self.pool {
            None => slots
                .iter_mut()
                .enumerate()
                .map(|(i, s)| f(i, s, cfg))
                .collect(),
            Some(pool) => {
                use rayon::prelude::*;
                pool.install(|| {
                    slots
                        .par_iter_mut()
                        .enumerate()
                        .map(|(i, s)| f(i, s, cfg))
                        .collect()
                })
            }
        };
        let mut b = Batch::new(slots.len(), self.st.obs_len);
        for (i, r) in results.into_iter().enumerate() {
            match r {
                Ok((o, reset)) => b.push(&o, reset),
                Err(e) => return Ok(Err((i, e))),
            }
        }
        Ok(Ok(b))
    }

    fn batch<'py>(&self, py: Python<'py>, b: Batch) -> PyResult<Bound<'py, PyTuple>> {
        let labels = PyList::empty(py);
        for l in &b.labels {
            labels.append(self.st.label_list(py, l)?)?;
        }
        PyTuple::new(
            py,
            [
                PyByteArray::new(py, &b.obs).into_any(),
                PyByteArray::new(py, &b.reward).into_any(),
                PyByteArray::new(py, &b.terminated).into_any(),
                PyByteArray::new(py, &b.truncated).into_any(),
                PyByteArray::new(py, &b.s).into_any(),
                PyByteArray::new(py, &b.q).into_any(),
                PyByteArray::new(py, &b.reset).into_any(),
                labels.into_any(),
            ],
        )
    }
}

#[pymethods]
impl RawVecEnv {
    /// `RawVecEnv(kind, num_envs, variant, overrides, env_file, entropy, threads)`.
    #[new]
    #[pyo3(signature = (kind, num_envs, variant="target", overrides=Vec::new(), env_file=None, entropy=0, threads=1))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        kind: &str,
        num_envs: usize,
        variant: &str,
        overrides: Vec<String>,
        env_file: Option<PathBuf>,
        entropy: u64,
        threads: usize,
    ) -> PyResult<RawVecEnv> {
        guard("RawVecEnv()", || {
            if num_envs == 0 {
                return Err(PyValueError::new_err("num_envs must be at least 1"));
            }
            if threads == 0 {
                return Err(PyValueError::new_err("threads must be at least 1"));
            }
            let variant = parse_variant(variant)?;
            let cfg = load(kind, env_file, &overrides)?;
            let mut slots = Vec::with_capacity(num_envs);
            for i in 0..num_envs {
                // Each sub-environment's own unseeded sequence.
                let core = Core::new(&cfg, variant, derive_seed(entropy, streams::ENV, i as u64))?;
                slots.push(Slot { core, ended: false });
            }
            let st = Static::new(py, cfg, variant, &*slots[0].core.env);
            let pool = if threads > 1 {
                Some(
                    rayon::ThreadPoolBuilder::new()
                        .num_threads(threads)
                        .build()
                        .map_err(|e| PyRuntimeError::new_err(format!("thread pool: {e}")))?,
                )
            } else {
                None
            };
            Ok(RawVecEnv {
                st,
                slots: Mutex::new(slots),
                pool,
            })
        })
    }

    /// The sub-environments' description (a dict).
    fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard("RawVecEnv.spec", || {
            let slots = lock(&self.slots)?;
            self.st.spec(py, &*slots[0].core.env)
        })
    }

    /// Resets every sub-environment (`seeds`: one per sub-environment, or
    /// `None` for each one's unseeded sequence). Returns the batch tuple.
    #[pyo3(signature = (seeds=None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seeds: Option<Vec<Option<u64>>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = lock(&self.slots)?.len();
        if let Some(s) = &seeds {
            if s.len() != n {
                return Err(PyValueError::new_err(format!(
                    "reset: {} seeds for {n} sub-environments",
                    s.len()
                )));
            }
        }
        let b = guard("RawVecEnv.reset", || {
            py.detach(|| {
                self.each(|i, slot, cfg| {
                    let o = slot.core.reset(cfg, seeds.as_ref().and_then(|s| s[i]))?;
                    slot.ended = false;
                    Ok((o, true))
                })
            })
        })?
        .map_err(sub_err)?;
        self.batch(py, b)
    }

    /// Steps every sub-environment: `actions` is the raw bytes of an int64
    /// array of `num_envs` discrete actions, or (`continuous`) of a float64
    /// array of `num_envs × continuous_dim` components. A sub-environment
    /// whose last step ended its episode is reset instead (its action is
    /// ignored; reward 0, not terminated or truncated). Every action is
    /// checked before any sub-environment moves.
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: &[u8],
        continuous: bool,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = lock(&self.slots)?.len();
        let width = if continuous {
            if self.st.continuous_dim == 0 {
                return Err(env_err(EnvError::InvalidContinuousAction(format!(
                    "{} has discrete actions only",
                    self.st.cfg.name()
                ))));
            }
            self.st.continuous_dim
        } else {
            1
        };
        if actions.len() != n * width * 8 {
            return Err(PyValueError::new_err(format!(
                "step: expected {} action value{} ({n} sub-environments × {width}), got {}",
                n * width,
                if n * width == 1 { "" } else { "s" },
                actions.len() / 8
            )));
        }
        let words = actions.chunks_exact(8).map(|c| {
            let mut w = [0u8; 8];
            w.copy_from_slice(c);
            w
        });
        let (discrete, cont): (Vec<usize>, Vec<f64>) = if continuous {
            let u: Vec<f64> = words.map(f64::from_ne_bytes).collect();
            for (i, c) in u.chunks_exact(width).enumerate() {
                cadent::env::check_continuous(c, width)
                    .map_err(|e| PyValueError::new_err(format!("sub-environment {i}: {e}")))?;
            }
            (Vec::new(), u)
        } else {
            let mut a = Vec::with_capacity(n);
            for (i, w) in words.enumerate() {
                a.push(
                    self.st
                        .check_action(i64::from_ne_bytes(w))
                        .map_err(|e| PyValueError::new_err(format!("sub-environment {i}: {e}")))?,
                );
            }
            (a, Vec::new())
        };
        let b = guard("RawVecEnv.step", || {
            py.detach(|| {
                self.each(|i, slot, cfg| {
                    if slot.ended {
                        let o = slot.core.reset(cfg, None)?;
                        slot.ended = false;
                        return Ok((o, true));
                    }
                    let a = if continuous {
                        Act::Continuous(&cont[i * width..(i + 1) * width])
                    } else {
                        Act::Discrete(discrete[i])
                    };
                    let o = slot.core.step(cfg, a)?;
                    slot.ended = o.terminated || o.truncated;
                    Ok((o, false))
                })
            })
        })?
        .map_err(sub_err)?;
        self.batch(py, b)
    }

    /// The scene of sub-environment `index` with its agent at the position
    /// of `obs`, as `(rgb bytes, height, width)`.
    fn render_rgb<'py>(
        &self,
        py: Python<'py>,
        index: usize,
        obs: Vec<f64>,
        width: u32,
    ) -> PyResult<(Bound<'py, PyBytes>, u32, u32)> {
        let (buf, h, w) = guard("RawVecEnv.render_rgb", || {
            let slots = lock(&self.slots)?;
            let slot = slots
                .get(index)
                .ok_or_else(|| PyValueError::new_err(format!("no sub-environment {index}")))?;
            let scene = slot.core.env.scene();
            frame(self.st.kind, &scene, &obs, width)
        })?;
        Ok((PyBytes::new(py, &buf), h, w))
    }
}
