//! What every environment class shares: loading a configuration, the
//! product state `(s, q)` of one environment ([`Core`], stepped exactly as
//! `cadent rollout` steps it), its reset seeds, and the static description
//! Python builds its spaces from ([`Static`]).

use crate::errors::{arg_err, py_err};
use cadent::config::Origin;
use cadent::env::variants::ContextFeature;
use cadent::env::Env;
use cadent::learn::episode::{derive_seed, product_reset, product_step, streams};
use cadent::{EnvConfig, EnvError, Error, Labels, Obs, Variant};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use std::path::PathBuf;

pub fn parse_variant(v: &str) -> PyResult<Variant> {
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
pub fn load(kind: &str, env_file: Option<PathBuf>, overrides: &[String]) -> PyResult<EnvConfig> {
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

/// The native-endian 8-byte words of `bytes` (a numpy array's `tobytes()`),
/// exactly `n` of them, else a `ValueError` naming `arg`.
pub fn words<'a>(
    arg: &str,
    bytes: &'a [u8],
    n: usize,
) -> PyResult<impl Iterator<Item = [u8; 8]> + 'a> {
    if bytes.len() != n * 8 {
        return Err(arg_err(
            arg,
            format!(
                "expected {n} value{}, got {}",
                if n == 1 { "" } else { "s" },
                bytes.len() / 8
            ),
        ));
    }
    Ok(bytes.chunks_exact(8).map(|c| {
        let mut w = [0u8; 8];
        w.copy_from_slice(c);
        w
    }))
}

/// How the next unseeded reset is seeded: `reset(seed)` starts a sequence at
/// `seed`; the `n`-th reset after it without a seed uses
/// `derive_seed(seed, ENV, n)`. The same rule in [`RawEnv`] and
/// [`RawVecEnv`], so a vector env equals single envs stepped alike.
#[derive(Clone, Copy, Debug)]
pub struct Seeds {
    base: u64,
    n: u64,
}

impl Seeds {
    pub fn next(&mut self, seed: Option<u64>) -> u64 {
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
pub enum Act<'a> {
    Discrete(usize),
    Continuous(&'a [f64]),
}

/// What a reset or a step returns.
#[derive(Clone, Copy)]
pub struct Out {
    pub obs: Obs,
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
    pub labels: Labels,
    pub s: usize,
    pub q: usize,
}

/// An environment and its product state.
pub struct Core {
    pub env: Box<dyn Env>,
    pub s: usize,
    pub q: usize,
    pub seeds: Seeds,
}

impl Core {
    pub fn new(cfg: &EnvConfig, variant: Variant, entropy: u64) -> PyResult<Core> {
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

    pub fn reset(&mut self, cfg: &EnvConfig, seed: Option<u64>) -> Result<Out, Error> {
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
    pub fn step(&mut self, cfg: &EnvConfig, a: Act<'_>) -> Result<Out, Error> {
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
pub struct Static {
    pub cfg: EnvConfig,
    pub variant: Variant,
    pub kind: &'static str,
    pub n_actions: usize,
    pub actions: Vec<String>,
    pub obs_len: usize,
    pub continuous_dim: usize,
    /// Label names as Python strings, by label id.
    pub labels: Vec<Py<PyString>>,
}

impl Static {
    pub fn new(py: Python<'_>, cfg: EnvConfig, variant: Variant, env: &dyn Env) -> Static {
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

    pub fn label_list<'py>(
        &self,
        py: Python<'py>,
        labels: &Labels,
    ) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, labels.iter().map(|l| self.labels[l].bind(py)))
    }

    /// Action `a` if it exists, else the environment's message.
    pub fn check_action(&self, a: i64) -> Result<usize, String> {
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
    pub fn spec<'py>(&self, py: Python<'py>, env: &dyn Env) -> PyResult<Bound<'py, PyDict>> {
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
        d.set_item("instance", self.cfg.instance(self.variant))?;
        let splits: Vec<(&str, u64, u64)> = self
            .cfg
            .instance_splits()
            .splits()
            .iter()
            .map(|(s, r)| (s.name(), r.start, r.end))
            .collect();
        d.set_item("splits", splits)?;
        d.set_item(
            "context",
            context_rows(&self.cfg.context_features(self.variant)),
        )?;
        Ok(d)
    }
}

/// Context features as `(name, value, low, high)` rows.
pub fn context_rows(c: &[ContextFeature]) -> Vec<(&'static str, f64, f64, f64)> {
    c.iter().map(|f| (f.name, f.value, f.low, f.high)).collect()
}
