//! Compile time of the built-in environments' task formulas (`[task] ltlf`):
//! parse, progression to the residual automaton, minimization, and the
//! check that steps without a label do not matter (`cadent::dfa::ltlf::compile`).

use cadent::dfa::ltlf::compile;
use cadent::env::registry;
use cadent::EnvConfig;
use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};

fn ltlf_compile(c: &mut Criterion) {
    let mut group = c.benchmark_group("ltlf_compile");
    for name in registry::env_names() {
        let cfg = EnvConfig::load(name, &[]).unwrap();
        let formula = cfg
            .file
            .task
            .ltlf
            .clone()
            .expect("a built-in states its formula");
        let labels = cfg.dfa.labels().to_vec();
        group.bench_with_input(BenchmarkId::from_parameter(name), &formula, |b, f| {
            b.iter(|| compile(black_box(f), &labels).unwrap().n_states())
        });
    }
    group.finish();
}

criterion_group!(benches, ltlf_compile);
criterion_main!(benches);
