//! Step throughput of the two mountain-car environments.
//!
//! - `mcc/env_step`: one control step of Mountain Car Collection (all its
//!   physics steps, readouts, item tests, battery, labels; resets included
//!   when an episode ends), per variant.
//! - `mcc/bare_pipeline`: the same world (same bodies and colliders, a clone
//!   of the episode world) advanced by `PhysicsPipeline::step` alone, the same
//!   number of physics steps per iteration with the same engine policy: the
//!   ratio env_step / bare_pipeline is the environment's overhead.
//! - `mcc/reset_clone` vs `mcc/build_from_scratch`: an episode reset (clone of
//!   the primed template) against building the world anew.
//! - `mountain_car/step`: the classic Gymnasium car (compare Gymnasium's
//!   MountainCar-v0 at about 9 µs per step in Python; docs/PHYSICS.md).

use cadent::env::mountain_car_collection::{self, MountainCarCollection};
use cadent::{Env, EnvConfig, Variant};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use rapier2d::prelude::{PhysicsPipeline, Vector};

/// Pumps energy while in the valley, coasts outside it: keeps the rover
/// swinging through contacts indefinitely (no episode-ending delivery needed).
fn pump(x: f64, vx: f64) -> usize {
    if x.abs() > 3.0 {
        1
    } else if vx > 0.0 {
        2
    } else {
        0
    }
}

fn mcc(c: &mut Criterion) {
    let cfg = EnvConfig::load("mountain_car_collection", &[]).unwrap();
    let mut g = c.benchmark_group("mcc");
    for v in Variant::ALL {
        let params = mountain_car_collection::parse(&cfg.context()).unwrap();
        let mut env = MountainCarCollection::new(params.take(v));
        let mut seed = 0;
        let mut o = env.reset(seed);
        g.bench_function(format!("env_step/{v}"), |b| {
            b.iter(|| {
                let s = env.step(pump(o[0], o[2])).unwrap();
                o = s.obs;
                if s.terminated || s.truncated {
                    seed += 1;
                    o = env.reset(seed);
                }
                black_box(&o);
            })
        });

        env.reset(0);
        let mut world = env.world().clone();
        let substeps = env.params().physics.substeps;
        let force = env.params().physics.engine_force as f32;
        let mut pipeline = PhysicsPipeline::new();
        g.bench_function(format!("bare_pipeline/{v}"), |b| {
            b.iter(|| {
                let body = &mut world.physics.bodies[world.rover];
                let (x, vx) = (body.translation().x as f64, body.linvel().x as f64);
                body.reset_forces(false);
                let a = pump(x, vx);
                if a != 1 {
                    body.add_force(Vector::new((a as f32 - 1.0) * force, 0.0), true);
                }
                for _ in 0..substeps {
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

criterion_group!(benches, mcc, classic);
criterion_main!(benches);
