//! Warehouse Robotics throughput: the environment's control step beside the
//! bare rapier2d pipeline doing the same physics on the same world (same
//! template, same seeded action sequence, same force protocol), so the
//! environment's overhead is a ratio measured in one run; plus resets
//! (template clone vs. rebuilding the world) with the default variants.
//!
//! `cargo bench --bench warehouse`

use cadent::env::warehouse_robotics::{self, WarehouseRobotics, World};
use cadent::env::Env;
use cadent::{EnvConfig, Variant};
use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier2d::prelude::{PhysicsPipeline, Vector};

/// Push directions of the actions (north, east, south, west, noop).
const DIRECTIONS: [(f32, f32); 5] = [(0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0), (0.0, 0.0)];

/// The default variant, except that episodes never end (no battery drain,
/// no step limit) and the start is not jittered: the env and the bare
/// pipeline then simulate the same trajectory from the same template, and
/// the difference in time is the environment's own work.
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

fn bench(c: &mut Criterion) {
    let acts = actions(4096);
    let mut g = c.benchmark_group("warehouse");
    for v in Variant::ALL {
        let mut e = env(v);
        let substeps = e.params().physics.substeps;
        let push_steps = e.params().physics.push_steps;
        let force = e.params().physics.push_force as f32;

        // The environment's control step (episodes do not end here, see `env`).
        e.reset(0);
        let mut k = 0usize;
        let mut ep = 0u64;
        g.bench_function(BenchmarkId::new("env_step", v), |b| {
            b.iter(|| {
                let s = e.step(acts[k % acts.len()]).unwrap();
                k += 1;
                if s.terminated || s.truncated {
                    ep += 1;
                    e.reset(ep);
                }
                black_box(s.reward)
            })
        });

        // The same control step done by rapier alone: force on, `push_steps`
        // pipeline steps, force off, the remaining steps — no env bookkeeping.
        let mut world: World = e.template().clone();
        let mut pipeline = PhysicsPipeline::new();
        let mut k = 0usize;
        g.bench_function(BenchmarkId::new("bare_rapier_control_step", v), |b| {
            b.iter(|| {
                let (dx, dy) = DIRECTIONS[acts[k % acts.len()]];
                k += 1;
                let body = world.robot_mut();
                body.reset_forces(false);
                let push = dx != 0.0 || dy != 0.0;
                if push {
                    body.add_force(Vector::new(dx * force, dy * force), true);
                }
                for s in 0..substeps {
                    if push && s == push_steps {
                        world.robot_mut().reset_forces(false);
                    }
                    world.physics.step(&mut pipeline);
                }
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

criterion_group!(benches, bench);
criterion_main!(benches);
