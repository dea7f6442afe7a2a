//! Steps per second of the grid worlds: one random-action `step` plus
//! `state_index` of its observation (what a tabular learner does per
//! transition), on each game's target variant, through `Box<dyn Env>` as the
//! learners use it. Episodes that end are reset inside the measured loop.

use cadent::env::{Env, Variant};
use cadent::EnvConfig;
use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Transitions per measured iteration.
const BATCH: usize = 4096;

fn run_batch(env: &mut dyn Env, actions: &[usize], seed: &mut u64) -> usize {
    let mut acc = 0usize;
    for &a in actions {
        // Borrow the step inside the `Result` instead of moving it out: the
        // move is a 160-byte `memcpy` call whose wide stores stall the next
        // read of the observation (it doubled the cost per transition).
        let r = env.step(a);
        let s = r.as_ref().expect("valid action");
        acc = acc.wrapping_add(env.state_index(&s.obs).expect("valid obs"));
        if s.terminated || s.truncated {
            *seed += 1;
            env.reset(*seed);
        }
    }
    acc
}

fn grid_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("grid_step");
    group.throughput(Throughput::Elements(BATCH as u64));
    for name in ["blind_craftsman", "dungeon_quest"] {
        for slip in ["0.0", "0.1"] {
            let cfg = EnvConfig::load(name, &[format!("target.slip={slip}")]).unwrap();
            let mut env = cfg.build(Variant::Target).unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(42);
            let n = env.spec().n_actions();
            let actions: Vec<usize> = (0..BATCH).map(|_| rng.random_range(0..n)).collect();
            let mut seed = 0;
            env.reset(seed);
            group.bench_with_input(
                BenchmarkId::new(format!("{name}/target"), format!("slip={slip}")),
                &actions,
                |b, actions| b.iter(|| black_box(run_batch(env.as_mut(), actions, &mut seed))),
            );
        }
    }
    group.finish();
}

criterion_group!(benches, grid_step);
criterion_main!(benches);
