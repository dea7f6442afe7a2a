//! The batched-world benches of the two rapier environments
//! (`benches/mountain_car.rs`, `benches/warehouse.rs`): the single-body
//! environment under a uniform random policy, the same policy on every slot
//! of a lockstep world, and the dynamic bodies of a world whose every slot
//! has started (for the bare-pipeline bench beside them). Shared through
//! `#[path]`.

use cadent::env::lockstep::{Lockstep, SlotStep};
use cadent::env::Env;
use criterion::measurement::WallTime;
use criterion::{black_box, BenchmarkGroup};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier2d::prelude::{RigidBodyHandle, RigidBodySet};

/// `env_step_single`: one control step of `env` with a uniformly random
/// action of `n_actions` (generator seed 1), resetting with the next seed
/// when an episode ends.
pub fn single_step<E: Env>(g: &mut BenchmarkGroup<WallTime>, env: &mut E, n_actions: usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut seed = 0;
    env.reset(seed);
    g.bench_function("env_step_single", |b| {
        b.iter(|| {
            let s = env.step(rng.random_range(0..n_actions)).unwrap();
            if s.terminated || s.truncated {
                seed += 1;
                env.reset(seed);
            }
            black_box(s.reward)
        })
    });
}

/// `env_step_batched/{n}`: one control step of every slot of `world`
/// (`n` slots), each with its own random actions (one generator, seed 2)
/// and its own resets (slot k's episodes take seeds k, k + n, ...).
pub fn batched_step<W: Lockstep>(
    g: &mut BenchmarkGroup<WallTime>,
    world: &mut W,
    n: usize,
    n_actions: usize,
) {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut seeds: Vec<u64> = (0..n as u64).collect();
    let mut running = vec![false; n];
    let mut out: Vec<Option<SlotStep>> = (0..n).map(|_| None).collect();
    g.bench_function(format!("env_step_batched/{n}"), |b| {
        b.iter(|| {
            for k in 0..n {
                if !running[k] {
                    running[k] = world.reset(k, seeds[k]).unwrap().is_some();
                }
                if running[k] {
                    world.act(k, rng.random_range(0..n_actions)).unwrap();
                }
            }
            world.step(&mut out);
            for k in 0..n {
                if let Some(s) = out[k].take() {
                    let s = s.unwrap();
                    if s.terminated || s.truncated {
                        running[k] = false;
                        seeds[k] += n as u64;
                    }
                }
            }
        })
    });
}

/// Starts every slot of `world` (slot k from seed k) and returns the
/// dynamic bodies of its physics (`bodies` of it), one per slot.
pub fn started_bodies<W: Lockstep>(
    world: &mut W,
    bodies: impl Fn(&W) -> &RigidBodySet,
) -> Vec<RigidBodyHandle> {
    let n = world.slots();
    for k in 0..n {
        world
            .reset(k, k as u64)
            .unwrap()
            .expect("a fresh slot starts");
    }
    let handles: Vec<_> = bodies(world)
        .iter()
        .filter(|(_, b)| b.is_dynamic())
        .map(|(h, _)| h)
        .collect();
    assert_eq!(handles.len(), n);
    handles
}
