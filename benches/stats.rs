//! Cost of the report: the summary of one environment (8 methods × 5 seeds
//! × 500 episodes, 2000 bootstrap resamples per comparison) and drawing one
//! learning-curve figure as SVG.

use cadent::analysis::results::load_env;
use cadent::analysis::summary::{summarize_env, StatsConfig};
use cadent::analysis::synthetic::{write_env, SyntheticEnv, SyntheticMethod};
use cadent::method::METHODS;
use cadent::plot::env_figures;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let spec = SyntheticEnv {
        env: "bench_env".into(),
        episodes: 500,
        seeds: (0..5).collect(),
        seed_jitter: 0.05,
        methods: METHODS
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let mut s = SyntheticMethod::new(m.name, 0.2 + 0.04 * i as f64);
                s.noise = 10.0;
                s
            })
            .collect(),
        seed: 0,
    };
    write_env(dir.path(), &spec).unwrap();
    let env = load_env(&dir.path().join("bench_env")).unwrap();

    let mut g = c.benchmark_group("summary");
    g.sample_size(10);
    for resamples in [200usize, 2000] {
        let cfg = StatsConfig {
            bootstrap_resamples: resamples,
            ..StatsConfig::default()
        };
        g.bench_with_input(
            BenchmarkId::new("summarize_env_8x5x500", resamples),
            &cfg,
            |b, cfg| b.iter(|| summarize_env(&env, cfg).unwrap()),
        );
    }
    g.finish();

    let summary = summarize_env(&env, &StatsConfig::default()).unwrap();
    let (_, fig) = env_figures(&summary).into_iter().next().unwrap();
    let mut g = c.benchmark_group("figure");
    g.sample_size(10);
    g.bench_function("reward_per_episode_svg", |b| {
        b.iter(|| fig.to_svg().unwrap())
    });
    g.bench_function("load_env_8x5x500", |b| {
        b.iter(|| load_env(&dir.path().join("bench_env")).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
