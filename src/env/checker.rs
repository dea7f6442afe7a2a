//! A Gymnasium-style environment checker usable on any [`Env`].
//!
//! [`check_env`] verifies the API contract: the spec is well formed;
//! observations have the declared length, are finite and inside the declared
//! bounds; rewards are finite; tabular indices and label ids are in range; the
//! same seed gives the same rollout (bit for bit); different seeds give
//! different starts when the spec says the start is random; an invalid action
//! is rejected; truncation happens exactly at the step limit; stepping after
//! the end of an episode is an error; [`Env::reset_indexed`] and
//! [`Env::step_indexed`] agree with `reset`/`step` and `state_index`.

use crate::env::{Env, Obs, Step, MAX_OBS};
use crate::error::EnvError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// How much the checker exercises the environment.
#[derive(Clone, Copy, Debug)]
pub struct CheckOptions {
    /// Random-action episodes to run.
    pub episodes: usize,
    /// Cap on steps per episode (the env's own limit applies too).
    pub max_steps: usize,
    /// Seeds tried for "different seeds ⇒ different starts".
    pub start_seeds: u64,
    /// Slack allowed on declared observation bounds.
    pub bound_tolerance: f64,
}

impl Default for CheckOptions {
    fn default() -> Self {
        CheckOptions {
            episodes: 5,
            max_steps: 100_000,
            start_seeds: 16,
            bound_tolerance: 1e-9,
        }
    }
}

/// What the checker saw.
#[derive(Clone, Debug, Default)]
pub struct CheckReport {
    pub steps: usize,
    pub episodes: usize,
    pub terminated: usize,
    pub truncated: usize,
    pub distinct_starts: usize,
}

/// Runs every check; the error names the first violated rule.
pub fn check_env(env: &mut dyn Env, opts: CheckOptions) -> Result<CheckReport, String> {
    let spec = env.spec().clone();
    let name = format!("{} ({})", spec.name, spec.variant);
    if spec.actions.is_empty() {
        return Err(format!("{name}: no actions"));
    }
    if spec.obs.is_empty() || spec.obs.len() > MAX_OBS {
        return Err(format!(
            "{name}: observation has {} components (1..={MAX_OBS} allowed)",
            spec.obs.len()
        ));
    }
    for d in &spec.obs {
        if !(d.low.is_finite() && d.high.is_finite() && d.low <= d.high) {
            return Err(format!(
                "{name}: observation bounds of `{}` are invalid: [{}, {}]",
                d.name, d.low, d.high
            ));
        }
    }
    for (i, l) in spec.labels.iter().enumerate() {
        if spec.labels[..i].contains(l) {
            return Err(format!("{name}: label `{l}` listed twice"));
        }
    }
    if spec.n_states == 0 || spec.max_steps == 0 {
        return Err(format!("{name}: n_states and max_steps must be positive"));
    }
    let (lo, hi) = spec.return_bounds;
    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
        return Err(format!("{name}: return_bounds [{lo}, {hi}] are invalid"));
    }

    let check_obs = |obs: &Obs, at: &str| -> Result<(), String> {
        if obs.len() != spec.obs.len() {
            return Err(format!(
                "{name}: {at}: observation has {} components, spec declares {}",
                obs.len(),
                spec.obs.len()
            ));
        }
        for (v, d) in obs.as_slice().iter().zip(&spec.obs) {
            if !v.is_finite() {
                return Err(format!("{name}: {at}: `{}` is not finite ({v})", d.name));
            }
            if *v < d.low - opts.bound_tolerance || *v > d.high + opts.bound_tolerance {
                return Err(format!(
                    "{name}: {at}: `{}` = {v} outside declared bounds [{}, {}]",
                    d.name, d.low, d.high
                ));
            }
        }
        Ok(())
    };

    // Invalid action is rejected, before and after reset.
    env.reset(0);
    let n = spec.n_actions();
    match env.step(n) {
        Err(EnvError::InvalidAction { .. }) => {}
        other => {
            return Err(format!(
                "{name}: step({n}) with {n} actions should be InvalidAction, got {other:?}"
            ))
        }
    }

    let mut report = CheckReport::default();
    let mut rng = ChaCha8Rng::seed_from_u64(0xC4EC);
    for ep in 0..opts.episodes {
        let seed = 1000 + ep as u64;
        let actions: Vec<usize> = (0..opts.max_steps.min(spec.max_steps))
            .map(|_| rng.random_range(0..n))
            .collect();
        let first = rollout(env, seed, &actions, &check_obs, &spec, &mut report)?;
        let second = rollout(
            env,
            seed,
            &actions,
            &check_obs,
            &spec,
            &mut CheckReport::default(),
        )?;
        if first.len() != second.len() || first.iter().zip(&second).any(|(a, b)| !same_step(a, b)) {
            return Err(format!(
                "{name}: the same seed ({seed}) and actions gave different rollouts"
            ));
        }
        indexed_rollout_agrees(env, seed, &actions, &first, &name)?;
        report.episodes += 1;
        let last = first.last().expect("at least one step");
        if last.terminated || last.truncated {
            match env.step(0) {
                Err(EnvError::EpisodeOver) => {}
                other => {
                    return Err(format!(
                        "{name}: step after the episode ended should be EpisodeOver, got {other:?}"
                    ))
                }
            }
        }
    }

    let mut starts: Vec<Vec<u64>> = Vec::new();
    for s in 0..opts.start_seeds {
        let o = env.reset(s);
        check_obs(&o, "reset")?;
        let bits: Vec<u64> = o.as_slice().iter().map(|v| v.to_bits()).collect();
        if !starts.contains(&bits) {
            starts.push(bits);
        }
    }
    report.distinct_starts = starts.len();
    if spec.random_start && starts.len() < 2 {
        return Err(format!(
            "{name}: the spec says the start is random, but {} seeds gave one start",
            opts.start_seeds
        ));
    }
    Ok(report)
}

/// The same episode through [`Env::reset_indexed`] and
/// [`Env::step_indexed`] gives `state_index` of each observation of `steps`
/// and the same rewards, ends and labels.
fn indexed_rollout_agrees(
    env: &mut dyn Env,
    seed: u64,
    actions: &[usize],
    steps: &[Step],
    name: &str,
) -> Result<(), String> {
    let start = env.reset(seed);
    let want = env
        .state_index(&start)
        .map_err(|e| format!("{name}: state_index at reset: {e}"))?;
    match env.reset_indexed(seed) {
        Ok(got) if got == want => {}
        other => {
            return Err(format!(
                "{name}: reset_indexed({seed}) gave {other:?}, reset and state_index {want}"
            ))
        }
    }
    for (t, (s, &a)) in steps.iter().zip(actions).enumerate() {
        let want = env
            .state_index(&s.obs)
            .map_err(|e| format!("{name}: state_index at step {t}: {e}"))?;
        let got = env
            .step_indexed(a)
            .map_err(|e| format!("{name}: step_indexed {t}: {e}"))?;
        if got.state != want
            || got.reward.to_bits() != s.reward.to_bits()
            || got.terminated != s.terminated
            || got.truncated != s.truncated
            || got.labels != s.labels
        {
            return Err(format!(
                "{name}: step_indexed at step {t} of seed {seed} gave {got:?}, step and state_index gave state {want}, {s:?}"
            ));
        }
    }
    Ok(())
}

fn same_step(a: &Step, b: &Step) -> bool {
    a.obs
        .as_slice()
        .iter()
        .map(|v| v.to_bits())
        .eq(b.obs.as_slice().iter().map(|v| v.to_bits()))
        && a.reward.to_bits() == b.reward.to_bits()
        && a.terminated == b.terminated
        && a.truncated == b.truncated
        && a.labels == b.labels
}

fn rollout(
    env: &mut dyn Env,
    seed: u64,
    actions: &[usize],
    check_obs: &dyn Fn(&Obs, &str) -> Result<(), String>,
    spec: &crate::env::EnvSpec,
    report: &mut CheckReport,
) -> Result<Vec<Step>, String> {
    let name = format!("{} ({})", spec.name, spec.variant);
    let o = env.reset(seed);
    check_obs(&o, "reset")?;
    let idx = env
        .state_index(&o)
        .map_err(|e| format!("{name}: state_index at reset: {e}"))?;
    if idx >= spec.n_states {
        return Err(format!(
            "{name}: state_index {idx} >= n_states {}",
            spec.n_states
        ));
    }
    let mut out = Vec::new();
    for (t, &a) in actions.iter().enumerate() {
        let s = env.step(a).map_err(|e| format!("{name}: step {t}: {e}"))?;
        check_obs(&s.obs, &format!("step {t}"))?;
        if !s.reward.is_finite() {
            return Err(format!(
                "{name}: step {t}: reward {} is not finite",
                s.reward
            ));
        }
        for l in s.labels.iter() {
            if l >= spec.labels.len() {
                return Err(format!("{name}: step {t}: label id {l} out of range"));
            }
        }
        let idx = env
            .state_index(&s.obs)
            .map_err(|e| format!("{name}: state_index at step {t}: {e}"))?;
        if idx >= spec.n_states {
            return Err(format!(
                "{name}: step {t}: state_index {idx} >= n_states {}",
                spec.n_states
            ));
        }
        let steps_done = t + 1;
        if steps_done == spec.max_steps && !s.terminated && !s.truncated {
            return Err(format!(
                "{name}: step {steps_done} reached max_steps but was not truncated"
            ));
        }
        if s.truncated && steps_done != spec.max_steps {
            return Err(format!(
                "{name}: truncated at step {steps_done}, but max_steps is {}",
                spec.max_steps
            ));
        }
        report.steps += 1;
        let done = s.terminated || s.truncated;
        if s.terminated {
            report.terminated += 1;
        }
        if s.truncated {
            report.truncated += 1;
        }
        out.push(s);
        if done {
            break;
        }
    }
    if out.is_empty() {
        return Err(format!("{name}: no step was taken"));
    }
    Ok(out)
}
