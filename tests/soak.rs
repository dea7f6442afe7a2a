//! Reliability past the 10⁵-step soaks of the environment tests: 10⁶ control
//! steps per physics environment (the two rapier worlds and the classic car),
//! a quarter each on the source and the target variant under a random policy
//! and under a teacher's policy, episode after episode. Every observation
//! component is finite and inside its declared bounds, every reward finite,
//! every label and tabular index in range, and the bodies stay inside the
//! world. The teacher is a short training of the environment's own teacher
//! (its greedy Q-table, with ε = 0.05, on the source; its distilled policy
//! `π_T(a | q)` over the automaton state on the target, whose state space
//! differs).
//!
//! About 15 s (rover) and 30 s (warehouse) in the test profile on a loaded
//! 2-core machine, so they run with every `cargo test`;
//! `cargo test --release --test soak` runs them alone.

use cadent::dfa::Dfa;
use cadent::env::mountain_car_collection::{self, MountainCarCollection};
use cadent::env::warehouse_robotics::{self, WarehouseRobotics};
use cadent::learn::{train_teacher, QTable, TeacherKnowledge, TeacherOptions};
use cadent::{Env, EnvConfig, Obs, Variant};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Control steps per environment.
const STEPS: usize = 1_000_000;
/// Training episodes of the soak's teacher.
const TEACHER_EPISODES: u64 = 150;

/// Who chooses the actions.
enum Policy<'a> {
    Random,
    /// The teacher, ε-greedy in its table (the source variant).
    Greedy(&'a QTable),
    /// The teacher's distilled policy `π_T(· | q)`, uniform outside its domain.
    Distilled(&'a TeacherKnowledge),
}

impl Policy<'_> {
    fn act(&self, s: usize, q: usize, n: usize, rng: &mut ChaCha8Rng) -> usize {
        match self {
            Policy::Random => rng.random_range(0..n),
            Policy::Greedy(t) => {
                if rng.random::<f64>() < 0.05 {
                    rng.random_range(0..n)
                } else {
                    t.greedy(s, q, rng)
                }
            }
            Policy::Distilled(k) => match k.policy(q) {
                None => rng.random_range(0..n),
                Some(p) => {
                    let mut u = rng.random::<f64>();
                    for (a, &pa) in p.iter().enumerate() {
                        if u < pa {
                            return a;
                        }
                        u -= pa;
                    }
                    n - 1
                }
            },
        }
    }

    fn name(&self) -> &'static str {
        match self {
            Policy::Random => "random",
            Policy::Greedy(_) => "teacher (greedy)",
            Policy::Distilled(_) => "teacher (pi_T)",
        }
    }
}

/// Runs `steps` control steps of `policy` on `env`, resetting at every
/// episode end, checking every step's values and `inside(env, obs)`.
/// Returns the number of episodes that ended.
fn soak<E: Env + ?Sized>(
    env: &mut E,
    dfa: &Dfa,
    policy: &Policy,
    steps: usize,
    seed: u64,
    inside: impl Fn(&E, &Obs) -> Result<(), String>,
) -> u64 {
    let spec = env.spec().clone();
    let what = format!("{} ({}, {})", spec.name, spec.variant, policy.name());
    let n = spec.n_actions();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut episodes = 0u64;
    let mut o = env.reset(seed);
    let mut s = env.state_index(&o).unwrap();
    let mut q = dfa.initial();
    for t in 0..steps {
        let a = policy.act(s, q, n, &mut rng);
        let st = env
            .step(a)
            .unwrap_or_else(|e| panic!("{what} step {t}: {e}"));
        o = st.obs;
        assert!(
            st.reward.is_finite(),
            "{what} step {t}: reward {}",
            st.reward
        );
        for (v, d) in o.as_slice().iter().zip(&spec.obs) {
            assert!(v.is_finite(), "{what} step {t}: {} = {v}", d.name);
            assert!(
                *v >= d.low - 1e-9 && *v <= d.high + 1e-9,
                "{what} step {t}: {} = {v} outside [{}, {}]",
                d.name,
                d.low,
                d.high
            );
        }
        for l in st.labels.iter() {
            assert!(l < spec.labels.len(), "{what} step {t}: label {l}");
        }
        if let Err(e) = inside(env, &o) {
            panic!("{what} step {t}: {e}");
        }
        s = env.state_index(&o).unwrap();
        assert!(s < spec.n_states, "{what} step {t}: index {s}");
        q = dfa.advance(q, &st.labels);
        if st.terminated || st.truncated {
            episodes += 1;
            o = env.reset(seed + episodes);
            s = env.state_index(&o).unwrap();
            q = dfa.initial();
        }
    }
    episodes
}

/// A short training of the environment's teacher.
fn teacher(cfg: &EnvConfig) -> cadent::learn::TrainedTeacher {
    let opts = TeacherOptions {
        seed: 0,
        episodes: Some(TEACHER_EPISODES),
    };
    train_teacher(cfg, opts, |_| {}).unwrap()
}

/// The four legs of one environment: (variant, policy) → the soak of
/// `STEPS / 4` steps on a fresh environment of that variant.
fn legs<'a>(t: &'a cadent::learn::TrainedTeacher) -> [(Variant, Policy<'a>); 4] {
    [
        (Variant::Source, Policy::Random),
        (Variant::Source, Policy::Greedy(&t.q)),
        (Variant::Target, Policy::Random),
        (Variant::Target, Policy::Distilled(&t.artifact.knowledge)),
    ]
}

#[test]
fn mountain_car_collection_soak_1m_steps() {
    let cfg = EnvConfig::load("mountain_car_collection", &[]).unwrap();
    let t = teacher(&cfg);
    for (k, (v, policy)) in legs(&t).iter().enumerate() {
        let mut env = MountainCarCollection::new(
            mountain_car_collection::parse(&cfg.context())
                .unwrap()
                .take(*v),
        );
        let r = env.params().physics.rover_radius;
        let ended = soak(&mut env, &cfg.dfa, policy, STEPS / 4, k as u64, |e, o| {
            let (x, y) = (o[0], o[1]);
            let t = e.terrain();
            if !(x > t.x_min && x < t.x_max) {
                return Err(format!("x = {x} left the walls [{}, {}]", t.x_min, t.x_max));
            }
            if y <= t.height(x) - r {
                return Err(format!(
                    "rover centre {y} below the surface {} at x = {x}",
                    t.height(x)
                ));
            }
            Ok(())
        });
        assert!(ended > 0, "{v} {}: no episode ended", policy.name());
    }
}

#[test]
fn warehouse_robotics_soak_1m_steps() {
    let cfg = EnvConfig::load("warehouse_robotics", &[]).unwrap();
    let t = teacher(&cfg);
    for (k, (v, policy)) in legs(&t).iter().enumerate() {
        let mut env =
            WarehouseRobotics::new(warehouse_robotics::parse(&cfg.context()).unwrap().take(*v));
        let p = env.params();
        let (w, h, c) = (p.map.width, p.map.height, p.cell_size);
        let r = p.physics.robot_radius;
        // Inside the outer walls, with a small tolerance for contact softness.
        let tol = 0.05 * r;
        let ended = soak(&mut env, &cfg.dfa, policy, STEPS / 4, k as u64, |e, o| {
            let (x, y) = (o[0], o[1]);
            if !(x > c + r - tol && x < (w - 1) as f64 * c - r + tol) {
                return Err(format!("x = {x} outside the walls"));
            }
            if !(y > c + r - tol && y < (h - 1) as f64 * c - r + tol) {
                return Err(format!("y = {y} outside the walls"));
            }
            let (i, j) = ((x / c) as usize, (y / c) as usize);
            if e.params().map.is_blocked(i, j) {
                return Err(format!("centre ({x}, {y}) inside an obstacle"));
            }
            Ok(())
        });
        assert!(ended > 0, "{v} {}: no episode ended", policy.name());
    }
}

/// The classic car: its bounds are its whole world (position and velocity
/// clipped as Gymnasium clips them), checked with every observation.
#[test]
fn mountain_car_soak_1m_steps() {
    let cfg = EnvConfig::load("mountain_car", &[]).unwrap();
    let t = teacher(&cfg);
    for (k, (v, policy)) in legs(&t).iter().enumerate() {
        let mut env = cfg.build(*v).unwrap();
        let ended = soak(&mut *env, &cfg.dfa, policy, STEPS / 4, k as u64, |_, _| {
            Ok(())
        });
        assert!(ended > 0, "{v} {}: no episode ended", policy.name());
    }
}
