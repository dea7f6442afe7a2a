//! Warehouse Robotics throughput: the environment's control step beside the
//! bare rapier2d pipeline doing the same physics on the same world (same
//! template, same seeded action sequence, same force protocol, the same
//! episode starts: the two follow one trajectory bit for bit, checked while
//! it is recorded), so the environment's overhead is a ratio measured in one
//! run; plus resets (template clone vs. rebuilding the world) with the
//! default variants.
//!
//! - `warehouse/env_step_batched/{8,16,32}`: one control step of every run
//!   of a batch sharing one world ([`Robots`], issue 21), each slot with its
//!   own random actions and its own resets (an episode ends at the step
//!   limit or on an empty battery), target variant;
//!   `warehouse/env_step_single` the same random policy on the
//!   single-robot environment. Throughput is per run, so the per-run cost
//!   is single vs batched in one run of this bench.
//! - `warehouse/bare_pipeline_batched/{8,16,32}`: rapier alone stepping the
//!   same batched world (the robots, random pushes with the environment's
//!   force protocol, the same physics steps).
//!
//! `cargo bench --bench warehouse`

#[path = "support/batched.rs"]
mod batched;

use cadent::env::warehouse_robotics::lockstep::Robots;
use cadent::env::warehouse_robotics::{self, Physics, WarehouseRobotics, World};
use cadent::env::Env;
use cadent::{EnvConfig, Variant};
use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier2d::prelude::{PhysicsPipeline, Vector};

/// Push directions of the actions (north, east, south, west, noop).
const DIRECTIONS: [(f32, f32); 5] = [(0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0), (0.0, 0.0)];

/// The default variant, except that episodes end only by delivering (no
/// battery drain, no step limit) and the start is not jittered.
fn env(v: Variant) -> WarehouseRobotics {
    let overrides: Vec<String> = [
        "battery.drain_per_metre=0",
        "max_steps=1000000",
        "start_jitter=0",
    ]
    .iter()
    .map(|o| format!("{v}.{o}"))
    .collect();
    let cfg = EnvConfig::load("warehouse_robotics", &overrides).unwrap();
    WarehouseRobotics::new(warehouse_robotics::parse(&cfg.context()).unwrap().take(v))
}

/// A fixed random action sequence (seeded), shared by the env and the bare pipeline.
fn actions(n: usize) -> Vec<usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    (0..n).map(|_| rng.random_range(0..5)).collect()
}

/// One control step done by rapier alone: force on, `push_steps` pipeline
/// steps, force off, the remaining steps (no environment bookkeeping).
fn bare_step(world: &mut World, pipeline: &mut PhysicsPipeline, p: &Physics, action: usize) {
    let (dx, dy) = DIRECTIONS[action];
    let force = p.push_force as f32;
    let body = world.robot_mut();
    body.reset_forces(false);
    let push = dx != 0.0 || dy != 0.0;
    if push {
        body.add_force(Vector::new(dx * force, dy * force), true);
    }
    for s in 0..p.substeps {
        if push && s == p.push_steps {
            world.robot_mut().reset_forces(false);
        }
        world.physics.step(pipeline);
    }
}

/// One recorded episode: its start world and actions.
struct Episode {
    start: World,
    actions: Vec<usize>,
}

/// Runs `acts` on the environment, episode after episode (an episode ends
/// only by delivering), stepping a bare copy of each episode's start world
/// beside it and checking that both follow the same trajectory bit for bit.
fn record(e: &mut WarehouseRobotics, acts: &[usize]) -> Vec<Episode> {
    let mut pipeline = PhysicsPipeline::new();
    let p = e.params().physics;
    let mut episodes: Vec<Episode> = Vec::new();
    let mut world: Option<World> = None;
    for (t, &a) in acts.iter().enumerate() {
        let w = world.get_or_insert_with(|| {
            e.reset(episodes.len() as u64);
            episodes.push(Episode {
                start: e.world().clone(),
                actions: Vec::new(),
            });
            e.world().clone()
        });
        let s = e.step(a).unwrap();
        bare_step(w, &mut pipeline, &p, a);
        let r = w.robot().translation();
        assert_eq!(
            (s.obs[0], s.obs[1]),
            (r.x as f64, r.y as f64),
            "the trajectories differ at step {t}"
        );
        episodes.last_mut().unwrap().actions.push(a);
        if s.terminated || s.truncated {
            world = None;
        }
    }
    episodes
}

/// Where a replay of recorded episodes is: episode `i`, its step `j`.
#[derive(Default)]
struct Cursor {
    i: usize,
    j: usize,
}

impl Cursor {
    /// The next action, its episode's index, and whether it starts the episode.
    fn next(&mut self, run: &[Episode]) -> (usize, usize, bool) {
        let (i, first) = (self.i, self.j == 0);
        let a = run[i].actions[self.j];
        self.j += 1;
        if self.j == run[i].actions.len() {
            (self.i, self.j) = ((i + 1) % run.len(), 0);
        }
        (a, i, first)
    }
}

fn bench(c: &mut Criterion) {
    let acts = actions(4096);
    let mut g = c.benchmark_group("warehouse");
    for v in Variant::ALL {
        let mut e = env(v);
        let p = e.params().physics;
        let run = record(&mut e, &acts);

        // The environment's control step, replaying the recorded episodes.
        let mut at = Cursor::default();
        g.bench_function(BenchmarkId::new("env_step", v), |b| {
            b.iter(|| {
                let (a, ep, first) = at.next(&run);
                if first {
                    e.reset(ep as u64);
                }
                black_box(e.step(a).unwrap().reward)
            })
        });

        // The same control steps done by rapier alone (see `bare_step`), from
        // the same episode starts.
        let mut world: World = run[0].start.clone();
        let mut pipeline = PhysicsPipeline::new();
        let mut at = Cursor::default();
        g.bench_function(BenchmarkId::new("bare_rapier_control_step", v), |b| {
            b.iter(|| {
                let (a, ep, first) = at.next(&run);
                if first {
                    world.clone_from(&run[ep].start);
                }
                bare_step(&mut world, &mut pipeline, &p, a);
                black_box(world.robot().translation())
            })
        });

        // Resets: clone of the primed template vs. rebuilding the world.
        let mut seed = 0u64;
        g.bench_function(BenchmarkId::new("reset_clone", v), |b| {
            b.iter(|| {
                seed += 1;
                black_box(e.reset(seed))
            })
        });
        g.bench_function(BenchmarkId::new("reset_rebuild", v), |b| {
            b.iter(|| {
                seed += 1;
                black_box(e.reset_rebuilt(seed))
            })
        });
    }
    g.finish();
}

/// Batches of runs in one world against the single-robot environment, with
/// the same random policy (target variant, the default file).
fn batched(c: &mut Criterion) {
    let cfg = EnvConfig::load("warehouse_robotics", &[]).unwrap();
    let params = warehouse_robotics::parse(&cfg.context())
        .unwrap()
        .take(Variant::Target);
    let mut g = c.benchmark_group("warehouse");
    g.throughput(Throughput::Elements(1));
    let mut env = WarehouseRobotics::new(params.clone());
    batched::single_step(&mut g, &mut env, 5);
    for n in [8usize, 16, 32] {
        g.throughput(Throughput::Elements(n as u64));
        batched::batched_step(&mut g, &mut Robots::new(params.clone(), n), n, 5);
        // rapier alone on that world: every slot's robot at its start,
        // random pushes, the same physics steps per control step.
        let mut full = Robots::new(params.clone(), n);
        let robots = batched::started_bodies(&mut full, |w| &w.physics().bodies);
        let mut ph = full.physics().clone();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let p = params.physics;
        let force = p.push_force as f32;
        let mut pipeline = PhysicsPipeline::new();
        g.bench_function(format!("bare_pipeline_batched/{n}"), |b| {
            b.iter(|| {
                let mut pushed = [false; 32];
                for (i, &h) in robots.iter().enumerate() {
                    let (dx, dy) = DIRECTIONS[rng.random_range(0..5)];
                    let body = &mut ph.bodies[h];
                    body.reset_forces(false);
                    pushed[i] = dx != 0.0 || dy != 0.0;
                    if pushed[i] {
                        body.add_force(Vector::new(dx * force, dy * force), true);
                    }
                }
                for s in 0..p.substeps {
                    if s == p.push_steps {
                        for (i, &h) in robots.iter().enumerate() {
                            if pushed[i] {
                                ph.bodies[h].reset_forces(false);
                            }
                        }
                    }
                    ph.step(&mut pipeline);
                }
                black_box(ph.bodies.len())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench, batched);
criterion_main!(benches);
