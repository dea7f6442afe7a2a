//! `cadent._cadent`: the Rust side of the `cadent` Python package.
//!
//! Two classes, wrapped by the pure-Python `cadent.env.CadentEnv` (a
//! `gymnasium.Env`) and `cadent.vector.VectorEnv` (a
//! `gymnasium.vector.VectorEnv`):
//!
//! * [`RawEnv`]: one environment of one variant, its DFA, and the product
//!   state `(s, q)`, stepped exactly as `cadent rollout` steps it
//!   (`product_reset` / `product_step`, the same order for continuous
//!   actions);
//! * [`RawVecEnv`]: `n` of them stepped in one call with the GIL released,
//!   with Gymnasium 1.x next-step autoreset, numpy data passed as raw bytes.
//!
//! No panic reaches Python: every call runs under `catch_unwind`, and every
//! cadent error becomes a Python exception carrying the CLI's message
//! (`ValueError` for bad input, `RuntimeError` for the rest). An environment
//! whose call panicked is unusable afterwards (its lock is poisoned) and says so.

use cadent::config::Origin;
use cadent::env::{Env, Scene};
use cadent::learn::episode::{derive_seed, product_reset, product_step, streams};
use cadent::{EnvConfig, EnvError, Error, Labels, Obs, Variant};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyBytes, PyDict, PyList, PyString, PyTuple};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard};

// ---------------------------------------------------------------- errors

/// A cadent error as a Python exception with the CLI's message, after
/// `prefix`: `ValueError` for what the caller supplied (configuration,
/// overrides, actions), `RuntimeError` for the rest.
fn py_err_in(prefix: &str, e: Error) -> PyErr {
    let bad_input = e.is_input()
        || matches!(
            e,
            Error::Env(EnvError::InvalidAction { .. } | EnvError::InvalidContinuousAction(_))
        );
    let msg = format!("{prefix}{e}");
    if bad_input {
        PyValueError::new_err(msg)
    } else {
        PyRuntimeError::new_err(msg)
    }
}

fn py_err(e: Error) -> PyErr {
    py_err_in("", e)
}

fn env_err(e: EnvError) -> PyErr {
    py_err(Error::Env(e))
}

/// The error of sub-environment `i` of a vector env.
fn sub_err((i, e): (usize, Error)) -> PyErr {
    py_err_in(&format!("sub-environment {i}: "), e)
}

/// Runs `f`, turning a panic into a `RuntimeError` with the panic's message.
fn guard<T>(what: &str, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "internal error in {what} (a bug in cadent; please report it): {msg}"
            )))
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> PyResult<MutexGuard<'_, T>> {
    m.lock().map_err(|_| {
        PyRuntimeError::new_err(
            "this environment is unusable after an internal error; create a new one",
        )
    })
}

// ---------------------------------------------------------------- loading

fn parse_variant(v: &str) -> PyResult<Variant> {
    match v {
        "target" => Ok(Variant::Target),
        "source" => Ok(Variant::Source),
        _ => Err(PyValueError::new_err(format!(
            "variant must be \"target\" or \"source\", not {v:?}"
        ))),
    }
}

/// Loads the built-in file of `kind`, or `env_file` (which must configure
/// `kind`), with `overrides` (`KEY=VALUE`, as `--set`).
fn load(kind: &str, env_file: Option<PathBuf>, overrides: &[String]) -> PyResult<EnvConfig> {
    let cfg = match env_file {
        None => EnvConfig::load(kind, overrides).map_err(py_err)?,
        Some(p) => {
            let text = std::fs::read_to_string(&p).map_err(|e| {
                PyValueError::new_err(format!("cannot read environment file {}: {e}", p.display()))
            })?;
            EnvConfig::from_text(&text, Origin::Path(p), overrides).map_err(py_err)?
        }
    };
    let got = cfg.file.env.kind.name();
    if got != kind {
        return Err(PyValueError::new_err(format!(
            "{}: `env.kind` is `{got}`, but this environment id is `{kind}`",
            cfg.origin.label()
        )));
    }
    Ok(cfg)
}

// ---------------------------------------------------------------- one episode's state

/// How the next unseeded reset is seeded: `reset(seed)` starts a sequence at
/// `seed`; the `n`-th reset after it without a seed uses
/// `derive_seed(seed, ENV, n)`. The same rule in [`RawEnv`] and
/// [`RawVecEnv`], so a vector env equals single envs stepped alike.
#[derive(Clone, Copy, Debug)]
struct Seeds {
    base: u64,
    n: u64,
}

impl Seeds {
    fn next(&mut self, seed: Option<u64>) -> u64 {
        match seed {
            Some(s) => {
                self.base = s;
                self.n = 1;
                s
            }
            None => {
                let s = derive_seed(self.base, streams::ENV, self.n);
                self.n += 1;
                s
            }
        }
    }
}

/// One action.
#[derive(Clone, Copy)]
enum Act<'a> {
    Discrete(usize),
    Continuous(&'a [f64]),
}

/// What a reset or a step returns.
#[derive(Clone, Copy)]
struct Out {
    obs: Obs,
    reward: f64,
    terminated: bool,
    truncated: bool,
    labels: Labels,
    s: usize,
    q: usize,
}

/// An environment and its product state.
struct Core {
    env: Box<dyn Env>,
    s: usize,
    q: usize,
    seeds: Seeds,
}

impl Core {
    fn new(cfg: &EnvConfig, variant: Variant, entropy: u64) -> PyResult<Core> {
        Ok(Core {
            env: cfg.build(variant).map_err(py_err)?,
            s: 0,
            q: 0,
            seeds: Seeds {
                base: entropy,
                n: 0,
            },
        })
    }

    fn reset(&mut self, cfg: &EnvConfig, seed: Option<u64>) -> Result<Out, Error> {
        let seed = self.seeds.next(seed);
        let (obs, s, q) = product_reset(&mut *self.env, &cfg.dfa, seed)?;
        (self.s, self.q) = (s, q);
        Ok(Out {
            obs,
            reward: 0.0,
            terminated: false,
            truncated: false,
            labels: Labels::new(),
            s,
            q,
        })
    }

    /// `product_step` for a discrete action (what `cadent rollout` runs);
    /// the same order for a continuous one.
    fn step(&mut self, cfg: &EnvConfig, a: Act<'_>) -> Result<Out, Error> {
        let (step, s, q) = match a {
            Act::Discrete(a) => {
                let (step, tr) = product_step(&mut *self.env, &cfg.dfa, self.s, self.q, a)?;
                (step, tr.s_next, tr.q_next)
            }
            Act::Continuous(u) => {
                let step = self.env.step_continuous(u)?;
                if !step.reward.is_finite() {
                    return Err(Error::Env(EnvError::NonFinite {
                        what: "reward".into(),
                        value: step.reward,
                    }));
                }
                let s = self.env.state_index(&step.obs)?;
                (step, s, cfg.dfa.advance(self.q, &step.labels))
            }
        };
        (self.s, self.q) = (s, q);
        Ok(Out {
            obs: step.obs,
            reward: step.reward,
            terminated: step.terminated,
            truncated: step.truncated,
            labels: step.labels,
            s,
            q,
        })
    }
}

/// The static description both classes hand to Python.
struct Static {
    cfg: EnvConfig,
    variant: Variant,
    kind: &'static str,
    n_actions: usize,
    actions: Vec<String>,
    obs_len: usize,
    continuous_dim: usize,
    /// Label names as Python strings, by label id.
    labels: Vec<Py<PyString>>,
}

impl Static {
    fn new(py: Python<'_>, cfg: EnvConfig, variant: Variant, env: &dyn Env) -> Static {
        let spec = env.spec();
        Static {
            kind: cfg.file.env.kind.name(),
            labels: spec
                .labels
                .iter()
                .map(|l| PyString::new(py, l).unbind())
                .collect(),
            n_actions: spec.n_actions(),
            actions: spec.actions.clone(),
            obs_len: spec.obs.len(),
            continuous_dim: env.continuous_dim(),
            cfg,
            variant,
        }
    }

    fn label_list<'py>(&self, py: Python<'py>, labels: &Labels) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, labels.iter().map(|l| self.labels[l].bind(py)))
    }

    /// Action `a` if it exists, else the environment's message.
    fn check_action(&self, a: i64) -> Result<usize, String> {
        if a >= 0 && (a as u64) < self.n_actions as u64 {
            return Ok(a as usize);
        }
        // `EnvSpec::check_action`'s message, negative actions included.
        Err(format!(
            "invalid action {a}: this environment has actions 0..{} ({})",
            self.n_actions,
            self.actions.join(", ")
        ))
    }

    /// The description Python builds its spaces from.
    fn spec<'py>(&self, py: Python<'py>, env: &dyn Env) -> PyResult<Bound<'py, PyDict>> {
        let spec = env.spec();
        let d = PyDict::new(py);
        d.set_item("name", &spec.name)?;
        d.set_item("kind", self.kind)?;
        d.set_item("variant", self.variant.name())?;
        d.set_item("origin", self.cfg.origin.label())?;
        d.set_item("actions", &spec.actions)?;
        d.set_item("labels", &spec.labels)?;
        let obs: Vec<(String, f64, f64, String)> = spec
            .obs
            .iter()
            .map(|o| (o.name.clone(), o.low, o.high, o.unit.clone()))
            .collect();
        d.set_item("obs", obs)?;
        d.set_item("n_states", spec.n_states)?;
        d.set_item("max_steps", spec.max_steps)?;
        d.set_item("random_start", spec.random_start)?;
        d.set_item("return_bounds", spec.return_bounds)?;
        d.set_item("size", &spec.size)?;
        d.set_item("continuous_dim", self.continuous_dim)?;
        let points: Option<Vec<Vec<f64>>> =
            (0..spec.n_actions()).map(|a| env.action_point(a)).collect();
        d.set_item("action_points", points)?;
        let dfa = &self.cfg.dfa;
        d.set_item("dfa_states", dfa.state_names())?;
        d.set_item("dfa_initial", dfa.initial())?;
        let acc: Vec<bool> = (0..dfa.n_states()).map(|q| dfa.is_accepting(q)).collect();
        d.set_item("dfa_accepting", acc)?;
        d.set_item("config_hash", self.cfg.hash())?;
        Ok(d)
    }
}

// ---------------------------------------------------------------- one environment

/// One environment (see the module documentation).
#[pyclass(module = "cadent._cadent", frozen)]
struct RawEnv {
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
    /// `RawEnv(kind, variant, overrides, env_file, entropy)`.
    #[new]
    #[pyo3(signature = (kind, variant="target", overrides=Vec::new(), env_file=None, entropy=0))]
    fn new(
        py: Python<'_>,
        kind: &str,
        variant: &str,
        overrides: Vec<String>,
        env_file: Option<PathBuf>,
        entropy: u64,
    ) -> PyResult<RawEnv> {
        guard("RawEnv()", || {
            let variant = parse_variant(variant)?;
            let cfg = load(kind, env_file, &overrides)?;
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
            draw::rgb(&scene, agent_position(self.st.kind, &scene, &obs), width)
        })?;
        Ok((PyBytes::new(py, &buf), h, w))
    }
}

/// Where to draw the agent: the scene's position components of `obs`
/// (classic mountain car: on its track, `sin(3x)·0.45 + 0.55`).
fn agent_position(kind: &str, scene: &Scene, obs: &[f64]) -> Option<(f64, f64)> {
    let (ix, iy) = scene.position_dims;
    let x = *obs.get(ix)?;
    let y = if kind == "mountain_car" {
        (3.0 * x).sin() * 0.45 + 0.55
    } else {
        *obs.get(iy)?
    };
    Some((x, y))
}

// ---------------------------------------------------------------- vector

/// One sub-environment of a [`RawVecEnv`].
struct Slot {
    core: Core,
    /// The last step ended the episode: the next step resets instead
    /// (Gymnasium's next-step autoreset).
    ended: bool,
}

/// `n` environments stepped in one call (see the module documentation).
#[pyclass(module = "cadent._cadent", frozen)]
struct RawVecEnv {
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
            draw::rgb(&scene, agent_position(self.st.kind, &scene, &obs), width)
        })?;
        Ok((PyBytes::new(py, &buf), h, w))
    }
}

// ---------------------------------------------------------------- rendering

/// The scene as RGB pixels (plotters' bitmap backend into a buffer: no
/// fonts, no files): boxes, terrain lines, markers (the colours of `cadent
/// render`), and the agent as a gold disc.
mod draw {
    use cadent::env::Scene;
    use cadent::plot::render::{color_of, marker_color};
    use plotters::prelude::*;
    use pyo3::exceptions::PyRuntimeError;
    use pyo3::prelude::*;

    pub fn rgb(
        scene: &Scene,
        agent: Option<(f64, f64)>,
        width: u32,
    ) -> PyResult<(Vec<u8>, u32, u32)> {
        let (x0, y0, x1, y1) = scene.bounds;
        if !(x0.is_finite() && y0.is_finite() && x1.is_finite() && y1.is_finite())
            || x1 <= x0
            || y1 <= y0
        {
            return Err(PyRuntimeError::new_err(format!(
                "scene bounds {:?} are not a valid rectangle",
                scene.bounds
            )));
        }
        let w = width.clamp(16, 4096);
        let h = ((w as f64 * (y1 - y0) / (x1 - x0)).round() as u32).clamp(16, 4096);
        let sx = w as f64 / (x1 - x0);
        let sy = h as f64 / (y1 - y0);
        let px = |x: f64, y: f64| -> (i32, i32) {
            (
                ((x - x0) * sx).round() as i32,
                ((y1 - y) * sy).round() as i32,
            )
        };
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            let e = |x: DrawingAreaErrorKind<_>| PyRuntimeError::new_err(x.to_string());
            for (a, b, c, d, k) in &scene.boxes {
                root.draw(&Rectangle::new(
                    [px(*a, *d), px(*c, *b)],
                    color_of(k).filled(),
                ))
                .map_err(e)?;
            }
            for line in &scene.polylines {
                let pts: Vec<(i32, i32)> = line.iter().map(|&(x, y)| px(x, y)).collect();
                root.draw(&PathElement::new(
                    pts,
                    RGBColor(120, 100, 70).stroke_width(3),
                ))
                .map_err(e)?;
            }
            let mut names: Vec<&str> = Vec::new();
            for (x, y, n) in &scene.markers {
                let i = match names.iter().position(|m| m == n) {
                    Some(i) => i,
                    None => {
                        names.push(n);
                        names.len() - 1
                    }
                };
                let r = (w / 90).max(3) as i32;
                root.draw(&Circle::new(px(*x, *y), r, marker_color(i).filled()))
                    .map_err(e)?;
            }
            if let Some((x, y)) = agent.filter(|(x, y)| x.is_finite() && y.is_finite()) {
                let r = (w / 60).max(4) as i32;
                root.draw(&Circle::new(px(x, y), r, RGBColor(255, 200, 0).filled()))
                    .map_err(e)?;
                root.draw(&Circle::new(px(x, y), r, BLACK.stroke_width(1)))
                    .map_err(e)?;
            }
            root.present().map_err(e)?;
        }
        Ok((buf, h, w))
    }
}

// ---------------------------------------------------------------- module

#[pymodule]
fn _cadent(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<RawEnv>()?;
    m.add_class::<RawVecEnv>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // The built-in environment kinds, in registry order.
    let kinds: Vec<&str> = cadent::env::EnvKind::ALL.iter().map(|k| k.name()).collect();
    m.add("KINDS", kinds)?;
    Ok(())
}
