//! Learning throughput: the update rule of each method alone, and a grid
//! environment step plus the update of each method (whole episodes), in
//! steps per second (criterion `Throughput::Elements`).

use cadent::config::EnvConfig;
use cadent::env::Variant;
use cadent::learn::episode::learn_episode;
use cadent::learn::{Hyper, Learner, Method, TeacherKnowledge, Transition};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

fn update_only(c: &mut Criterion) {
    let cfg = EnvConfig::load("dungeon_quest", &[]).unwrap();
    let (n_s, n_q, n_a) = (4096, cfg.dfa.n_states(), 6);
    let teacher = Arc::new(TeacherKnowledge::synthetic(n_q, n_a));
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let transitions: Vec<Transition> = (0..4096)
        .map(|_| {
            let q = rng.random_range(0..n_q);
            Transition {
                s: rng.random_range(0..n_s),
                q,
                a: rng.random_range(0..n_a),
                r: -0.1,
                s_next: rng.random_range(0..n_s),
                q_next: if rng.random::<f64>() < 0.05 {
                    (q + 1) % n_q
                } else {
                    q
                },
                terminated: rng.random::<f64>() < 0.01,
            }
        })
        .collect();
    let mut g = c.benchmark_group("update");
    g.throughput(Throughput::Elements(transitions.len() as u64));
    for &m in Method::ALL {
        let hp = Hyper::new(&cfg.file.learning, &cfg.file.transfer.for_method(m));
        let mut l = Learner::new(m, hp, n_s, n_q, n_a, Some(teacher.clone()));
        g.bench_with_input(BenchmarkId::from_parameter(m.name()), &m, |b, _| {
            b.iter(|| {
                for t in &transitions {
                    std::hint::black_box(l.update(t));
                }
            })
        });
    }
    g.finish();
}

fn step_plus_update(c: &mut Criterion) {
    for env_name in ["dungeon_quest", "blind_craftsman"] {
        let cfg = EnvConfig::load(env_name, &[]).unwrap();
        let mut env = cfg.build(Variant::Target).unwrap();
        let spec = env.spec().clone();
        let n_q = cfg.dfa.n_states();
        let teacher = Arc::new(TeacherKnowledge::synthetic(n_q, spec.n_actions()));
        let mut g = c.benchmark_group(format!("step_update/{env_name}"));
        // Throughput per 1000 steps; episodes run whole, time is scaled to the steps taken.
        const UNIT: u64 = 1000;
        g.throughput(Throughput::Elements(UNIT));
        for &m in Method::ALL {
            let hp = Hyper::new(&cfg.file.learning, &cfg.file.transfer.for_method(m));
            let mut l = Learner::new(
                m,
                hp,
                spec.n_states,
                n_q,
                spec.n_actions(),
                Some(teacher.clone()),
            );
            let mut rng = ChaCha8Rng::seed_from_u64(2);
            let mut ep = 0;
            g.bench_with_input(BenchmarkId::from_parameter(m.name()), &m, |b, _| {
                b.iter_custom(|iters| {
                    let want = iters * UNIT;
                    let mut steps = 0;
                    let start = std::time::Instant::now();
                    while steps < want {
                        let st = learn_episode(
                            &mut *env,
                            &cfg.dfa,
                            &mut l,
                            0.2,
                            ep,
                            &mut rng,
                            |_, _, _| {},
                        )
                        .unwrap();
                        steps += st.steps;
                        ep += 1;
                    }
                    start.elapsed().mul_f64(want as f64 / steps as f64)
                })
            });
        }
        g.finish();
    }
}

criterion_group!(benches, update_only, step_plus_update);
criterion_main!(benches);
