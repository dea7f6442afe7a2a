//! Step throughput of the two mountain-car environments.
//!
//! - `mcc/env_step`: one control step of Mountain Car Collection (all its
//!   physics steps, readouts, item tests, battery, labels; resets included
//!   when an episode ends), per variant.
//! - `mcc/bare_pipeline`: the same physics done by rapier alone: the
//!   environment's episodes (default variant, the pump policy below) are
//!   recorded first, then both benches replay them, the environment by its
//!   actions and the bare pipeline by the engine force the environment
//!   applied (none once the battery is empty), the same number of
//!   `PhysicsPipeline::step`s and, at each episode start, a clone of that
//!   episode's start world. The two follow the same trajectory bit for bit
//!   (checked while recording), so the ratio env_step / bare_pipeline is the
//!   environment's own overhead. (An earlier bare pipeline pumped from one
//!   start forever, while the environment coasts on an empty battery, ends
//!   episodes and resets: rapier then did 40% more work per physics step in
//!   the environment's source variant than in the bare one, 35.8 k against
//!   25.7 k instructions, for an environment overhead of 0.3%.)
//! - `mcc/reset_clone` vs `mcc/build_from_scratch`: an episode reset (clone of
//!   the primed template) against building the world anew.
//! - `mcc/env_step_batched/{8,16,32}`: one control step of every run of a
//!   batch sharing one world ([`Rovers`], issue 21), each slot with its own
//!   random actions and its own resets (an episode ends at the step limit or
//!   by the world); `mcc/env_step_single` the same random policy on the
//!   single-rover environment. Throughput is per run, so the per-run cost
//!   is single vs batched in one run of this bench.
//! - `mcc/bare_pipeline_batched/{8,16,32}`: rapier alone stepping the same
//!   batched world (the rovers, random forces, the same physics steps).
//! - `mountain_car/step`: the classic Gymnasium car (compare Gymnasium's
//!   MountainCar-v0 at about 9 µs per step in Python; docs/PHYSICS.md).

#[path = "support/batched.rs"]
mod batched;

use cadent::env::mountain_car_collection::lockstep::Rovers;
use cadent::env::mountain_car_collection::{self, MountainCarCollection, World, PUSH};
use cadent::{Env, EnvConfig, Variant};
use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier2d::prelude::{PhysicsPipeline, Vector};

/// Pumps energy while in the valley, coasts outside it: keeps the rover
/// swinging through contacts (and now and then delivers).
fn pump(x: f64, vx: f64) -> usize {
    if x.abs() > 3.0 {
        1
    } else if vx > 0.0 {
        2
    } else {
        0
    }
}

/// One control step of a recorded run, as the bare pipeline replays it.
struct Cmd {
    /// The action the environment was given.
    action: usize,
    /// The engine's push the environment applied: `action − 1`, or 0 on an
    /// empty battery.
    push: f32,
    /// Physics steps the environment ran (fewer on the delivering step).
    substeps: u64,
}

/// One recorded episode: its reset seed, start world and control steps.
struct Episode {
    seed: u64,
    start: World,
    steps: Vec<Cmd>,
}

/// Records `n` control steps of the pump policy on `env`, episode after
/// episode, stepping a bare copy of each episode's world beside it and
/// checking that both follow the same trajectory bit for bit.
fn record(env: &mut MountainCarCollection, n: usize) -> Vec<Episode> {
    let substeps = env.params().physics.substeps;
    let force = env.params().physics.engine_force as f32;
    let mut pipeline = PhysicsPipeline::new();
    let mut episodes = Vec::new();
    let mut total = 0;
    while total < n {
        let seed = episodes.len() as u64;
        let mut o = env.reset(seed);
        let start = env.world().clone();
        let mut world = start.clone();
        let mut steps = Vec::new();
        while total < n {
            let action = pump(o[0], o[2]);
            let push = if env.battery() > 0 {
                action as f32 - 1.0
            } else {
                0.0
            };
            let s = env.step(action).unwrap();
            o = s.obs;
            let body = &mut world.physics.bodies[world.rover];
            body.reset_forces(false);
            if push != 0.0 {
                body.add_force(Vector::new(push * force, 0.0), true);
            }
            // As many physics steps as bring the bare rover where the
            // environment's ended (all of them unless it delivered).
            let mut done = 0;
            let at = |w: &World| {
                let p = w.physics.bodies[w.rover].translation();
                (p.x as f64, p.y as f64)
            };
            while done < substeps && (done == 0 || !s.terminated || at(&world) != (o[0], o[1])) {
                world.physics.step(&mut pipeline);
                done += 1;
            }
            assert_eq!(
                at(&world),
                (o[0], o[1]),
                "the bare pipeline left the trajectory"
            );
            steps.push(Cmd {
                action,
                push,
                substeps: done,
            });
            total += 1;
            if s.terminated || s.truncated {
                break;
            }
        }
        episodes.push(Episode { seed, start, steps });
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
    /// The next command, and whether it starts its episode.
    fn next<'a>(&mut self, run: &'a [Episode]) -> (&'a Episode, &'a Cmd, bool) {
        let ep = &run[self.i];
        let (cmd, first) = (&ep.steps[self.j], self.j == 0);
        self.j += 1;
        if self.j == ep.steps.len() {
            (self.i, self.j) = ((self.i + 1) % run.len(), 0);
        }
        (ep, cmd, first)
    }
}

fn mcc(c: &mut Criterion) {
    let cfg = EnvConfig::load("mountain_car_collection", &[]).unwrap();
    let mut g = c.benchmark_group("mcc");
    for v in Variant::ALL {
        let params = mountain_car_collection::parse(&cfg.context()).unwrap();
        let mut env = MountainCarCollection::new(params.take(v));
        let run = record(&mut env, 4096);

        // The environment replays the recorded actions (and resets).
        let mut at = Cursor::default();
        g.bench_function(format!("env_step/{v}"), |b| {
            b.iter(|| {
                let (ep, cmd, first) = at.next(&run);
                if first {
                    env.reset(ep.seed);
                }
                black_box(env.step(cmd.action).unwrap());
            })
        });

        // rapier alone replays the same forces, physics steps and starts.
        let force = env.params().physics.engine_force as f32;
        let mut world = run[0].start.clone();
        let mut pipeline = PhysicsPipeline::new();
        let mut at = Cursor::default();
        g.bench_function(format!("bare_pipeline/{v}"), |b| {
            b.iter(|| {
                let (ep, cmd, first) = at.next(&run);
                if first {
                    world.clone_from(&ep.start);
                }
                let body = &mut world.physics.bodies[world.rover];
                body.reset_forces(false);
                if cmd.push != 0.0 {
                    body.add_force(Vector::new(cmd.push * force, 0.0), true);
                }
                for _ in 0..cmd.substeps {
                    world.physics.step(&mut pipeline);
                }
                black_box(world.physics.bodies[world.rover].translation());
            })
        });

        let mut k = 0u64;
        g.bench_function(format!("reset_clone/{v}"), |b| {
            b.iter(|| {
                k += 1;
                black_box(env.reset(k));
            })
        });
        g.bench_function(format!("build_from_scratch/{v}"), |b| {
            b.iter(|| black_box(env.fresh_world_at(0.1).rover))
        });
    }
    g.finish();
}

fn classic(c: &mut Criterion) {
    let cfg = EnvConfig::load("mountain_car", &[]).unwrap();
    let mut env = cfg.build(Variant::Source).unwrap();
    let mut seed = 0;
    let mut o = env.reset(seed);
    c.bench_function("mountain_car/step", |b| {
        b.iter(|| {
            let a = if o[1] >= 0.0 { 2 } else { 0 };
            let s = env.step(a).unwrap();
            o = s.obs;
            if s.terminated || s.truncated {
                seed += 1;
                o = env.reset(seed);
            }
            black_box(&o);
        })
    });
    c.bench_function("mountain_car/step_and_index", |b| {
        b.iter(|| {
            let a = if o[1] >= 0.0 { 2 } else { 0 };
            let s = env.step(a).unwrap();
            o = s.obs;
            if s.terminated || s.truncated {
                seed += 1;
                o = env.reset(seed);
            }
            black_box(env.state_index(&o).unwrap());
        })
    });
}

/// Batches of runs in one world against the single-rover environment, with
/// the same random policy (target variant).
fn mcc_batched(c: &mut Criterion) {
    let cfg = EnvConfig::load("mountain_car_collection", &[]).unwrap();
    let params = mountain_car_collection::parse(&cfg.context())
        .unwrap()
        .take(Variant::Target);
    let mut g = c.benchmark_group("mcc");
    g.throughput(Throughput::Elements(1));
    let mut env = MountainCarCollection::new(params.clone());
    batched::single_step(&mut g, &mut env, 3);
    for n in [8usize, 16, 32] {
        g.throughput(Throughput::Elements(n as u64));
        batched::batched_step(&mut g, &mut Rovers::new(params.clone(), n), n, 3);
        // rapier alone on that world: every slot's rover at its start,
        // random pushes, the same physics steps per control step.
        let mut full = Rovers::new(params.clone(), n);
        let rovers = batched::started_bodies(&mut full, |w| &w.physics().bodies);
        let mut ph = full.physics().clone();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let force = params.physics.engine_force as f32;
        let substeps = params.physics.substeps;
        let mut pipeline = PhysicsPipeline::new();
        g.bench_function(format!("bare_pipeline_batched/{n}"), |b| {
            b.iter(|| {
                for &h in &rovers {
                    let body = &mut ph.bodies[h];
                    body.reset_forces(false);
                    let push = PUSH[rng.random_range(0..3)];
                    if push != 0.0 {
                        body.add_force(Vector::new(push * force, 0.0), true);
                    }
                }
                for _ in 0..substeps {
                    ph.step(&mut pipeline);
                }
                black_box(ph.bodies.len())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, mcc, mcc_batched, classic);
criterion_main!(benches);
