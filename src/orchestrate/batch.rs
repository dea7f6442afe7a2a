//! Batches: the runs of one physics environment that the runner steps in
//! lockstep through one shared world ([`crate::learn::lockstep`]).
//!
//! A batch holds runs whose resolved configurations agree outside
//! `[transfer]` and `[selection]` ([`crate::config::EnvConfig::world_hash`]:
//! the same worlds, automaton, rewards and episode budget; a search's trials
//! differ only in their transfer hyperparameters), in plan order, up to
//! [`RunRequest::batch`] of them; each run learns with its own configuration. A run's files do not depend on its batch:
//! every run's CSV is the bytes a world of its own gives (the tests compare
//! both), so batching is only a question of speed. Finished runs that are
//! reused, traced runs and the environments without a lockstep version
//! (the grid worlds, whose step is not a physics step) run alone. The
//! physics worlds with one are Mountain Car Collection and Warehouse
//! Robotics.

use crate::env::{lockstep, Variant};
use crate::error::{Error, Result};
use crate::learn::lockstep::{run_students_lockstep, BatchRun};
use crate::orchestrate::runner::{Job, RunReport, RunRequest};
use indicatif::ProgressBar;
use std::collections::BTreeMap;

/// Runs per shared world when the request leaves it to the runner. The
/// per-run cost of a rover's control step falls with the batch up to about
/// 16 bodies and flattens after (README, Benchmarks); larger batches leave
/// fewer units to spread over the threads.
pub const BATCH_RUNS: usize = 16;

/// The largest batch, whatever the request: a shared warehouse world holds
/// at most [`crate::env::warehouse_robotics::lockstep::MAX_SLOTS`] robots
/// (rapier reorders a solver colour of more constraints).
pub const MAX_BATCH_RUNS: usize = crate::env::warehouse_robotics::lockstep::MAX_SLOTS;

/// The units of work of `jobs`: each a list of indices into `jobs`, a run
/// alone or a batch (in plan order).
pub fn units(jobs: &[&Job], req: &RunRequest) -> Vec<Vec<usize>> {
    let size = req.batch.unwrap_or(BATCH_RUNS).clamp(1, MAX_BATCH_RUNS);
    let mut units = Vec::new();
    let mut groups: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    let mut capable: BTreeMap<String, bool> = BTreeMap::new();
    for (i, j) in jobs.iter().enumerate() {
        let batchable = size > 1 && req.trace.is_none() && j.reuse.is_none() && {
            let hash = j.cfg.world_hash();
            *capable.entry(hash).or_insert_with(|| has_lockstep(j))
        };
        if batchable {
            groups.entry(j.cfg.world_hash()).or_default().push(i);
        } else {
            units.push(vec![i]);
        }
    }
    for (_, g) in groups {
        units.extend(g.chunks(size).map(|c| c.to_vec()));
    }
    units
}

/// Whether the job's environment has a lockstep version.
fn has_lockstep(job: &Job) -> bool {
    match job.cfg.build(Variant::Target) {
        Ok(mut env) => lockstep::build(&mut *env, 1).is_some(),
        Err(_) => false,
    }
}

/// Runs a batch (jobs of one world, [`units`]) through one shared world and
/// writes each run's files; each run's `wall_time_s` is its share of the
/// batch's time. Returns each run's report, in `jobs`' order.
pub fn run(jobs: &[&Job], pb: &ProgressBar) -> Vec<Result<RunReport>> {
    let cfg = &jobs[0].cfg;
    let mut world = match cfg.build(Variant::Target).and_then(|mut env| {
        lockstep::build(&mut *env, jobs.len())
            .ok_or_else(|| Error::Other(format!("{} has no lockstep version", cfg.name())))
    }) {
        Ok(w) => w,
        Err(e) => {
            let msg = format!("{e:#}");
            return jobs
                .iter()
                .map(|_| Err(Error::Other(msg.clone())))
                .collect();
        }
    };
    let runs: Vec<BatchRun> = jobs
        .iter()
        .map(|j| BatchRun {
            cfg: j.cfg.clone(),
            method: j.method,
            seed: j.seed,
            teaching: j.teaching(),
        })
        .collect();
    let start = std::time::Instant::now();
    let outs = run_students_lockstep(
        cfg,
        &runs,
        cfg.file.learning.episodes,
        &mut *world,
        |_, _| pb.inc(1),
    );
    let share = start.elapsed().as_secs_f64() / jobs.len() as f64;
    outs.into_iter()
        .zip(jobs)
        .map(|(o, j)| o.and_then(|o| j.write(o, share)))
        .collect()
}
