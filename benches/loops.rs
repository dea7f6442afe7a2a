//! The learning loops against their limits, each pair measured back to back
//! in one run so that their ratio is the cost of the library's abstractions:
//!
//! - `loop/mountain_car/no_transfer`: the whole learning loop of `cadent run
//!   mountain_car --method no_transfer` (ε-greedy, step, discretize, DFA,
//!   update, bookkeeping), per step; `loop/mountain_car/limit`: the same
//!   arithmetic hand-inlined on a flat array (`support/limits.rs`).
//! - `loop/dungeon_quest/{no_transfer, cadent}` and their limits
//!   `loop/dungeon_quest/{limit, cadent_limit}` (the grid step, the index,
//!   the DFA, ε-greedy and the update of the method; for `cadent` also the
//!   gate telemetry of a run).
//!
//! Each loop keeps learning across iterations (ε = 0.1, episode seeds
//! 0, 1, 2, ...); a loop and its limit give the same Q-table bit for bit from
//! the same start (`tests/loop_limits.rs`).
//!
//! Instruction counts (repeatable under load): `--count <bench id> <steps>`
//! runs that loop for at least `steps` steps from a fresh start, without
//! criterion, e.g.
//! `valgrind --tool=callgrind --toggle-collect='*::episode' target/release/deps/loops-<hash> --count loop/mountain_car/limit 1000000`
//! (the collected instructions divided by the steps it prints).

#[path = "support/limits.rs"]
mod limits;

use cadent::learn::Method;
use cadent::EnvConfig;
use criterion::{BenchmarkId, Criterion, Throughput};
use limits::{DqLimit, LibLoop, McLimit};

/// A learning loop that runs whole episodes.
trait Loop {
    /// One episode with this environment seed; returns its steps.
    fn run(&mut self, env_seed: u64) -> u64;
}

impl Loop for LibLoop {
    fn run(&mut self, env_seed: u64) -> u64 {
        self.episode(env_seed).steps
    }
}

impl Loop for McLimit {
    fn run(&mut self, env_seed: u64) -> u64 {
        self.episode(env_seed).1
    }
}

impl Loop for DqLimit {
    fn run(&mut self, env_seed: u64) -> u64 {
        self.episode(env_seed).1
    }
}

fn mc() -> EnvConfig {
    EnvConfig::load("mountain_car", &[]).unwrap()
}

fn dq() -> EnvConfig {
    EnvConfig::load("dungeon_quest", &[]).unwrap()
}

/// Builds one loop from a fresh start.
type Make = fn() -> Box<dyn Loop>;

/// Every loop bench: id → a fresh loop.
const LOOPS: [(&str, Make); 6] = [
    ("loop/mountain_car/no_transfer", || {
        Box::new(LibLoop::new(mc(), Method::NoTransfer))
    }),
    ("loop/mountain_car/limit", || Box::new(McLimit::new(&mc()))),
    ("loop/dungeon_quest/no_transfer", || {
        Box::new(LibLoop::new(dq(), Method::NoTransfer))
    }),
    ("loop/dungeon_quest/limit", || {
        Box::new(DqLimit::new(&dq(), Method::NoTransfer))
    }),
    ("loop/dungeon_quest/cadent", || {
        Box::new(LibLoop::new(dq(), Method::Cadent))
    }),
    ("loop/dungeon_quest/cadent_limit", || {
        Box::new(DqLimit::new(&dq(), Method::Cadent))
    }),
];

/// Steps per throughput unit (episodes run whole; the time is scaled to the
/// steps taken).
const UNIT: u64 = 1000;

fn bench_loops(c: &mut Criterion) {
    for group in ["loop/mountain_car", "loop/dungeon_quest"] {
        let mut g = c.benchmark_group(group);
        g.throughput(Throughput::Elements(UNIT));
        for (id, make) in LOOPS.iter().filter(|(id, _)| id.starts_with(group)) {
            let mut l = make();
            let mut ep = 0u64;
            let name = &id[group.len() + 1..];
            g.bench_function(BenchmarkId::from_parameter(name), |b| {
                b.iter_custom(|iters| {
                    let want = iters * UNIT;
                    let mut steps = 0;
                    let start = std::time::Instant::now();
                    while steps < want {
                        steps += l.run(ep);
                        ep += 1;
                    }
                    start.elapsed().mul_f64(want as f64 / steps as f64)
                })
            });
        }
        g.finish();
    }
}

/// `--count <id> <steps>`: runs one loop for at least `steps` steps.
fn count(id: &str, want: u64) {
    let Some((_, make)) = LOOPS.iter().find(|(i, _)| *i == id) else {
        let ids: Vec<_> = LOOPS.iter().map(|(i, _)| *i).collect();
        panic!("unknown loop `{id}`; one of {ids:?}");
    };
    let mut l = make();
    let (mut steps, mut ep) = (0, 0);
    while steps < want {
        steps += l.run(ep);
        ep += 1;
    }
    println!("{id}: {steps} steps in {ep} episodes");
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--count") {
        let id = args.get(i + 1).expect("--count <bench id> <steps>");
        let steps = args
            .get(i + 2)
            .and_then(|s| s.parse().ok())
            .expect("--count <bench id> <steps>");
        count(id, steps);
        return;
    }
    let mut c = Criterion::default().configure_from_args();
    bench_loops(&mut c);
    c.final_summary();
}
