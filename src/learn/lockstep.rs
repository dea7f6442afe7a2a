//! Student runs in lockstep: the runs of one environment variant advance
//! one control step at a time through one shared physics world
//! ([`crate::env::lockstep`]), each with its own learner, generators,
//! episode counter and rows. A run's episodes are those of
//! [`crate::learn::student::run_student`] (the same [`StudentState`], the
//! same per-step update, [`LearnCursor::learn`]), so its CSV does not
//! depend on which runs share its world.

use crate::config::EnvConfig;
use crate::env::lockstep::{Lockstep, SlotStep};
use crate::error::Result;
use crate::learn::episode::{indexed_transition, LearnCursor};
use crate::learn::student::{add_to_gate, NextEpisode, RunOutcome, StudentState, Teaching};
use crate::method::Method;
use std::sync::Arc;

/// One run of a batch: its configuration, method, seed and teacher.
#[derive(Clone, Debug)]
pub struct BatchRun {
    /// The run's own configuration: the batch's, or one that differs from
    /// it only in `[transfer]` / `[selection]` ([`EnvConfig::world_hash`]),
    /// such as another trial of a search.
    pub cfg: Arc<EnvConfig>,
    pub method: Method,
    pub seed: u64,
    pub teaching: Teaching,
}

/// Where one slot's run is.
enum Phase {
    /// Between episodes: ask the run for its next one.
    Between,
    /// Waiting for the shared world to take the episode's start.
    Starting(NextEpisode),
    /// In an episode; `a` and `reused` are the pending step's action.
    Running {
        next: NextEpisode,
        cur: LearnCursor,
        a: usize,
        reused: bool,
    },
    /// Finished or failed.
    Done,
}

/// Runs `runs` (each for `episodes` episodes on `cfg`'s target variant)
/// through `world`, one slot per run (`world.slots()` must equal
/// `runs.len()`). `progress(run, episode)` is called after each episode.
/// Returns each run's outcome, in `runs`' order; a failed run does not stop
/// the others.
pub fn run_students_lockstep(
    cfg: &EnvConfig,
    runs: &[BatchRun],
    episodes: u64,
    world: &mut dyn Lockstep,
    mut progress: impl FnMut(usize, u64),
) -> Vec<Result<RunOutcome>> {
    assert_eq!(world.slots(), runs.len(), "one slot per run");
    let n = runs.len();
    let dfa = &cfg.dfa;
    let mut results: Vec<Option<Result<RunOutcome>>> = (0..n).map(|_| None).collect();
    let mut states: Vec<Option<StudentState<'_>>> = runs
        .iter()
        .enumerate()
        .map(|(k, r)| {
            match StudentState::new(&r.cfg, r.method, r.seed, episodes, r.teaching.clone()) {
                Ok(s) => Some(s),
                Err(e) => {
                    results[k] = Some(Err(e));
                    None
                }
            }
        })
        .collect();
    let mut phases: Vec<Phase> = states
        .iter()
        .map(|s| match s {
            Some(_) => Phase::Between,
            None => Phase::Done,
        })
        .collect();
    let mut out: Vec<Option<SlotStep>> = (0..n).map(|_| None).collect();
    loop {
        let mut live = false;
        for k in 0..n {
            if matches!(phases[k], Phase::Done) {
                continue;
            }
            let run = states[k].as_mut().expect("a live run has its state");
            if matches!(phases[k], Phase::Between) {
                match run.next_episode() {
                    Ok(Some(next)) => phases[k] = Phase::Starting(next),
                    Ok(None) => {
                        let run = states[k].take().expect("a live run has its state");
                        results[k] = Some(run.finish());
                        phases[k] = Phase::Done;
                        world.release(k);
                        continue;
                    }
                    Err(e) => {
                        fail(k, e, &mut results, &mut states, &mut phases, world);
                        continue;
                    }
                }
            }
            live = true;
            if let Phase::Starting(next) = phases[k] {
                match world.reset(k, next.env_seed) {
                    Ok(Some(s)) => {
                        phases[k] = Phase::Running {
                            next,
                            cur: LearnCursor::new(run.method, s, dfa.initial()),
                            a: 0,
                            reused: false,
                        };
                    }
                    Ok(None) => continue,
                    Err(e) => {
                        fail(k, e.into(), &mut results, &mut states, &mut phases, world);
                        continue;
                    }
                }
            }
            if let Phase::Running {
                next,
                cur,
                a,
                reused,
            } = &mut phases[k]
            {
                (*a, *reused) = run.learner.act(cur.s, cur.q, next.epsilon, &mut run.rng);
                if let Err(e) = world.act(k, *a) {
                    fail(k, e.into(), &mut results, &mut states, &mut phases, world);
                }
            }
        }
        if !live {
            break;
        }
        world.step(&mut out);
        for k in 0..n {
            let Some(r) = out[k].take() else { continue };
            let Phase::Running {
                next,
                cur,
                a,
                reused,
            } = &mut phases[k]
            else {
                continue;
            };
            let run = states[k].as_mut().expect("a running run has its state");
            let gate = &mut run.gate;
            let ended = r
                .map_err(Into::into)
                .and_then(|step| indexed_transition(dfa, cur.s, cur.q, *a, step))
                .and_then(|t| {
                    cur.learn(
                        &mut run.learner,
                        dfa,
                        t,
                        *reused,
                        &mut |_, tr, u| add_to_gate(gate, tr, u),
                        &|l, tr| l.update(tr),
                    )
                });
            match ended {
                Ok(false) => {}
                Ok(true) => {
                    let ep = next.episode;
                    let Phase::Running { cur, .. } =
                        std::mem::replace(&mut phases[k], Phase::Between)
                    else {
                        unreachable!()
                    };
                    run.end_episode(&cur.finish(dfa));
                    progress(k, ep);
                }
                Err(e) => fail(k, e, &mut results, &mut states, &mut phases, world),
            }
        }
    }
    results
        .into_iter()
        .map(|r| r.expect("every run finished or failed"))
        .collect()
}

/// Run `k` failed with `e`: it leaves the batch.
fn fail(
    k: usize,
    e: crate::error::Error,
    results: &mut [Option<Result<RunOutcome>>],
    states: &mut [Option<StudentState<'_>>],
    phases: &mut [Phase],
    world: &mut dyn Lockstep,
) {
    results[k] = Some(Err(e));
    states[k] = None;
    phases[k] = Phase::Done;
    world.release(k);
}
