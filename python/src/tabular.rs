//! `n` environments for tabular learners ([`RawTabularVecEnv`], wrapped by
//! `cadent.tabular.TabularVectorEnv`): each call steps every
//! sub-environment and returns only the product states `(s, q)`, rewards
//! and episode ends, packed in one buffer. Same-step autoreset: a
//! sub-environment whose episode ended is reset within the same call.

use crate::core::{load, parse_variant, words, Act, Core};
use crate::errors::{arg_err, guard, lock, sub_err};
use crate::instances::select;
use cadent::learn::episode::{derive_seed, streams};
use cadent::Error;
use pyo3::prelude::*;
use pyo3::types::PyByteArray;
use std::path::PathBuf;
use std::sync::Mutex;

/// See the module documentation.
#[pyclass(module = "cadent._cadent", frozen)]
pub struct RawTabularVecEnv {
    cfg: cadent::EnvConfig,
    n_actions: usize,
    n_states: usize,
    /// The generated instance every copy plays (None: the file's world).
    instance: Option<u64>,
    cores: Mutex<Vec<Core>>,
}

/// The packed result of [`RawTabularVecEnv::step`]: int64 `s`, `q`,
/// `s_next`, `q_next` (n each), float64 `reward` (n), then one byte each of
/// `terminated` and `truncated` (n each).
struct Packed {
    buf: Vec<u8>,
}

#[pymethods]
impl RawTabularVecEnv {
    /// `RawTabularVecEnv(kind, num_envs, variant, overrides, env_file,
    /// entropy, instance, split)`: every copy plays `variant`, or generated
    /// instance `instance` of it (in `split` if given; `split` alone: its
    /// first id), as `RawEnv` selects it.
    #[new]
    #[pyo3(signature = (kind, num_envs, variant="target", overrides=Vec::new(), env_file=None, entropy=0, instance=None, split=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        kind: &str,
        num_envs: usize,
        variant: &str,
        overrides: Vec<String>,
        env_file: Option<PathBuf>,
        entropy: u64,
        instance: Option<u64>,
        split: Option<&str>,
    ) -> PyResult<RawTabularVecEnv> {
        guard("RawTabularVecEnv()", || {
            if num_envs == 0 {
                return Err(arg_err("num_envs", "must be at least 1"));
            }
            let variant = parse_variant(variant)?;
            let cfg = select(load(kind, env_file, &overrides)?, variant, instance, split)?;
            let mut cores = Vec::with_capacity(num_envs);
            for i in 0..num_envs {
                let e = derive_seed(entropy, streams::ENV, i as u64);
                cores.push(Core::new(&cfg, variant, e)?);
            }
            let spec = cores[0].env.spec();
            Ok(RawTabularVecEnv {
                n_actions: spec.n_actions(),
                n_states: spec.n_states,
                instance: cfg.file.instance(variant),
                cfg,
                cores: Mutex::new(cores),
            })
        })
    }

    /// The generated instance every copy plays (None: the file's world).
    fn instance(&self) -> Option<u64> {
        self.instance
    }

    /// `(n_states, n_dfa_states, n_actions)`.
    fn shape(&self) -> (usize, usize, usize) {
        (self.n_states, self.cfg.dfa.n_states(), self.n_actions)
    }

    /// Whether each DFA state is accepting.
    fn accepting(&self) -> Vec<bool> {
        let d = &self.cfg.dfa;
        (0..d.n_states()).map(|q| d.is_accepting(q)).collect()
    }

    /// Resets every sub-environment (`seeds`: one per sub-environment, or
    /// `None` for each one's unseeded sequence): int64 `s` then `q`, packed.
    #[pyo3(signature = (seeds=None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seeds: Option<Vec<Option<u64>>>,
    ) -> PyResult<Bound<'py, PyByteArray>> {
        let buf = guard("RawTabularVecEnv.reset", || {
            py.detach(|| {
                let mut cores = lock(&self.cores)?;
                let n = cores.len();
                if let Some(s) = &seeds {
                    if s.len() != n {
                        return Err(arg_err(
                            "seed",
                            format!("{} seeds for {n} sub-environments", s.len()),
                        ));
                    }
                }
                let mut s_out = Vec::with_capacity(n * 16);
                let mut q_out = Vec::with_capacity(n * 8);
                for (i, c) in cores.iter_mut().enumerate() {
                    let o = c
                        .reset(&self.cfg, seeds.as_ref().and_then(|s| s[i]))
                        .map_err(|e| sub_err((i, e)))?;
                    s_out.extend_from_slice(&(o.s as i64).to_ne_bytes());
                    q_out.extend_from_slice(&(o.q as i64).to_ne_bytes());
                }
                s_out.extend_from_slice(&q_out);
                Ok(s_out)
            })
        })?;
        Ok(PyByteArray::new(py, &buf))
    }

    /// Steps every sub-environment with `actions` (the bytes of an int64
    /// array of `num_envs` actions, all checked before any sub-environment
    /// moves); a sub-environment whose episode ends is reset in the same
    /// call. Returns the packed buffer (see [`Packed`]).
    fn step<'py>(&self, py: Python<'py>, actions: &[u8]) -> PyResult<Bound<'py, PyByteArray>> {
        let packed = guard("RawTabularVecEnv.step", || {
            py.detach(|| {
                let mut cores = lock(&self.cores)?;
                let n = cores.len();
                let mut acts = Vec::with_capacity(n);
                for (i, w) in words("actions", actions, n)?.enumerate() {
                    let a = i64::from_ne_bytes(w);
                    if a < 0 || a as u64 >= self.n_actions as u64 {
                        return Err(arg_err(
                            "actions",
                            format!(
                                "sub-environment {i}: invalid action {a}: this environment has actions 0..{}",
                                self.n_actions
                            ),
                        ));
                    }
                    acts.push(a as usize);
                }
                self.step_all(&mut cores, &acts).map_err(sub_err)
            })
        })?;
        Ok(PyByteArray::new(py, &packed.buf))
    }
}

impl RawTabularVecEnv {
    fn step_all(&self, cores: &mut [Core], acts: &[usize]) -> Result<Packed, (usize, Error)> {
        let n = cores.len();
        let mut buf = vec![0u8; n * 42];
        let (ints, rest) = buf.split_at_mut(n * 32);
        let (rewards, ends) = rest.split_at_mut(n * 8);
        let put = |b: &mut [u8], k: usize, v: [u8; 8]| b[k * 8..k * 8 + 8].copy_from_slice(&v);
        for (i, (c, &a)) in cores.iter_mut().zip(acts).enumerate() {
            let o = c.step(&self.cfg, Act::Discrete(a)).map_err(|e| (i, e))?;
            put(ints, 2 * n + i, (o.s as i64).to_ne_bytes());
            put(ints, 3 * n + i, (o.q as i64).to_ne_bytes());
            put(rewards, i, o.reward.to_ne_bytes());
            ends[i] = o.terminated as u8;
            ends[n + i] = o.truncated as u8;
            let (s, q) = if o.terminated || o.truncated {
                let r = c.reset(&self.cfg, None).map_err(|e| (i, e))?;
                (r.s, r.q)
            } else {
                (o.s, o.q)
            };
            put(ints, i, (s as i64).to_ne_bytes());
            put(ints, n + i, (q as i64).to_ne_bytes());
        }
        Ok(Packed { buf })
    }
}
