//! `n` environments stepped in one call ([`RawVecEnv`], wrapped by
//! `cadent.vector.VectorEnv`): the GIL released, Gymnasium 1.x next-step
//! autoreset, numpy data passed as raw bytes.
//!
//! The sub-environments play one world (the file's, or one generated
//! instance) or cycle through a list of instances: sub-environment `k`'s
//! `j`-th episode since its last seeded reset plays entry `(k + j·n) mod L`
//! of the list (`n` sub-environments, `L` entries), each instance generated
//! once when the vector env is made and its world rebuilt when a
//! sub-environment moves to it.

use crate::core::{context_rows, load, parse_variant, Act, Core, Out, Static};
use crate::env::frame;
use crate::errors::{env_err, guard, lock, py_err, sub_err};
use crate::instances::{cycle, worlds, World};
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
    /// The index of the world `core.env` was built for.
    world: usize,
    /// The episode the next unseeded reset starts, counted from the last
    /// seeded reset (0 before the first reset).
    next_episode: u64,
}

/// `n` environments stepped in one call (see the module documentation).
#[pyclass(module = "cadent._cadent", frozen)]
pub struct RawVecEnv {
    st: Static,
    /// The worlds the sub-environments play (one: the file's world or one
    /// instance), and the cycle as indices into them.
    worlds: Vec<World>,
    order: Vec<usize>,
    /// The number of sub-environments.
    n: usize,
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
    /// The world each sub-environment plays (index into `worlds`).
    world: Vec<u8>,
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
            world: Vec::with_capacity(n * 8),
            labels: Vec::with_capacity(n),
        }
    }

    fn push(&mut self, o: &Out, reset: bool, world: usize) {
        self.world.extend_from_slice(&(world as i64).to_ne_bytes());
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
        let worlds = &self.worlds;
        let g = |(i, s): (usize, &mut Slot)| {
            let r = f(i, s, &worlds[s.world].cfg);
            r.map(|(o, reset)| (o, reset, s.world))
        };
        let results: Vec<Result<(Out, bool, usize), Error>> = match &self.pool {
            None => slots.iter_mut().enumerate().map(g).collect(),
            Some(pool) => {
                use rayon::prelude::*;
                pool.install(|| slots.par_iter_mut().enumerate().map(g).collect())
            }
        };
        let mut b = Batch::new(slots.len(), self.st.obs_len);
        for (i, r) in results.into_iter().enumerate() {
            match r {
                Ok((o, reset, w)) => b.push(&o, reset, w),
                Err(e) => return Ok(Err((i, e))),
            }
        }
        Ok(Ok(b))
    }

    /// Resets sub-environment `i` (`seed`: a seeded reset restarts its
    /// cycle), moving it to the world of its episode first; the world's
    /// configuration is passed to the reset.
    fn reset_slot(&self, i: usize, slot: &mut Slot, seed: Option<u64>) -> Result<Out, Error> {
        let episode = match seed {
            Some(_) => 0,
            None => slot.next_episode,
        };
        slot.next_episode = episode + 1;
        let (n, len) = (self.n as u128, self.order.len() as u128);
        let pos = (i as u128 + episode as u128 * n) % len;
        let w = self.order[pos as usize];
        if w != slot.world {
            slot.core.env = self.worlds[w].cfg.build(self.st.variant)?;
            slot.world = w;
        }
        let o = slot.core.reset(&self.worlds[w].cfg, seed)?;
        slot.ended = false;
        Ok(o)
    }

    /// The description of the worlds in `d`: every world's instance id and
    /// context values (`worlds`, indexed by a batch's world indices), the
    /// cycle (`cycle`: the ids in order), and the spaces every world fits
    /// in: observation bounds and context bounds from the widest world,
    /// `n_states` from the largest.
    fn cycle_spec(&self, d: &Bound<'_, PyDict>) -> PyResult<()> {
        let w0 = &self.worlds[0];
        let mut obs = w0.obs.clone();
        let mut context = w0.context.clone();
        let mut n_states = w0.n_states;
        for w in &self.worlds[1..] {
            for (b, &(lo, hi)) in obs.iter_mut().zip(&w.obs) {
                *b = (b.0.min(lo), b.1.max(hi));
            }
            for (c, f) in context.iter_mut().zip(&w.context) {
                (c.low, c.high) = (c.low.min(f.low), c.high.max(f.high));
            }
            n_states = n_states.max(w.n_states);
        }
        // Names and units as the first sub-environment's table has them.
        let table: Vec<(String, f64, f64, String)> = match d.get_item("obs")? {
            Some(o) => o.extract()?,
            None => Vec::new(),
        };
        let rows: Vec<(String, f64, f64, String)> = table
            .into_iter()
            .zip(obs)
            .map(|((name, _, _, unit), (lo, hi))| (name, lo, hi, unit))
            .collect();
        d.set_item("obs", rows)?;
        d.set_item("n_states", n_states)?;
        d.set_item("context", context_rows(&context))?;
        let worlds: Vec<(Option<u64>, Vec<f64>)> = self
            .worlds
            .iter()
            .map(|w| (w.id, w.context.iter().map(|f| f.value).collect()))
            .collect();
        d.set_item("worlds", worlds)?;
        let cycle: Vec<Option<u64>> = self.order.iter().map(|&w| self.worlds[w].id).collect();
        d.set_item("cycle", cycle)?;
        Ok(())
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
                PyByteArray::new(py, &b.world).into_any(),
            ],
        )
    }
}

#[pymethods]
impl RawVecEnv {
    /// `RawVecEnv(kind, num_envs, variant, overrides, env_file, entropy,
    /// threads, instance, instances, split)`: the file's world, or the
    /// instances of [`cycle`] (see the module documentation).
    #[new]
    #[pyo3(signature = (kind, num_envs, variant="target", overrides=Vec::new(), env_file=None, entropy=0, threads=1, instance=None, instances=None, split=None))]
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
        instance: Option<u64>,
        instances: Option<Vec<u64>>,
        split: Option<&str>,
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
            let (worlds, order) = match cycle(&cfg, variant, instance, instances, split)? {
                None => (
                    vec![World::new(cfg.clone(), variant).map_err(py_err)?],
                    vec![0],
                ),
                Some((ids, arg)) => {
                    py.detach(|| worlds(&cfg, variant, &ids, arg, pool.as_ref()))?
                }
            };
            let mut slots = Vec::with_capacity(num_envs);
            for i in 0..num_envs {
                // Each sub-environment's own unseeded sequence, built for
                // the world of its first episode.
                let w = order[i % order.len()];
                let core = Core::new(
                    &worlds[w].cfg,
                    variant,
                    derive_seed(entropy, streams::ENV, i as u64),
                )?;
                slots.push(Slot {
                    core,
                    ended: false,
                    world: w,
                    next_episode: 0,
                });
            }
            let st = Static::new(py, cfg, variant, &*slots[0].core.env);
            Ok(RawVecEnv {
                st,
                worlds,
                order,
                n: num_envs,
                slots: Mutex::new(slots),
                pool,
            })
        })
    }

    /// The sub-environments' description (a dict).
    fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard("RawVecEnv.spec", || {
            let slots = lock(&self.slots)?;
            let d = self.st.spec(py, &*slots[0].core.env)?;
            self.cycle_spec(&d)?;
            Ok(d)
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
                self.each(|i, slot, _| {
                    let o = self.reset_slot(i, slot, seeds.as_ref().and_then(|s| s[i]))?;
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
                        return Ok((self.reset_slot(i, slot, None)?, true));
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
