//! Mountain Car classic: Gymnasium-exact dynamics, the env contract, file
//! validation and tabular learnability.

use cadent::discretize::Discretizer;
use cadent::env::checker::{check_env, CheckOptions};
use cadent::env::context::Rewards;
use cadent::env::mountain_car::{gym_step, obs_dims, MountainCar, Params, FORCE, GRAVITY};
use cadent::{EnvConfig, Variant};

fn config(overrides: &[&str]) -> cadent::Result<EnvConfig> {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    EnvConfig::load("mountain_car", &o)
}

/// A Gymnasium-default car (force, gravity, 200 steps, 20×20 bins) as the concrete type.
fn car() -> MountainCar {
    let spec = toml::from_str(
        r#"dims = [{ name = "position", bins = 20, low = -1.2, high = 0.6 },
                   { name = "velocity", bins = 20, low = -0.07, high = 0.07 }]"#,
    )
    .unwrap();
    let discretizer = Discretizer::new(&spec, &obs_dims(), "test", "source.discretizer").unwrap();
    let params = Params {
        name: "mountain_car".to_string(),
        variant: Variant::Source,
        rewards: Rewards {
            step: -1.0,
            subgoal: 0.0,
            completion: 0.0,
            failure: 0.0,
        },
        max_steps: 200,
        force: FORCE,
        gravity: GRAVITY,
        discretizer,
    };
    MountainCar::new(params)
}

#[test]
fn checker_passes_on_both_variants() {
    let cfg = config(&[]).unwrap();
    for v in Variant::ALL {
        let mut env = cfg.build(v).unwrap();
        let report = check_env(env.as_mut(), CheckOptions::default()).unwrap();
        assert!(
            report.truncated > 0,
            "random actions should hit the 200-step limit"
        );
        assert!(report.distinct_starts > 8);
    }
}

/// The first steps from position -0.5, written out as Gymnasium's Python
/// arithmetic (`velocity += (action - 1) * force + math.cos(3 * position) * (-gravity)`,
/// `np.clip`, `position += velocity`, `np.clip`), must match bit for bit.
#[test]
fn hand_computed_trajectory_matches_gymnasium_formulas() {
    let mut env = car();
    let mut p = -0.5_f64;
    let mut v = 0.0_f64;
    env.reset_to(p, v);
    for &a in &[2usize, 2, 0, 1, 2, 0, 0, 1] {
        // Python: velocity += (action - 1) * self.force + math.cos(3 * position) * (-self.gravity)
        let rhs = (a as f64 - 1.0) * 0.001 + (3.0 * p).cos() * (-0.0025);
        v += rhs;
        v = v.clamp(-0.07, 0.07);
        p += v;
        p = p.clamp(-1.2, 0.6);
        if p == -1.2 && v < 0.0 {
            v = 0.0;
        }
        let s = cadent::Env::step(&mut env, a).unwrap();
        assert_eq!(s.obs[0].to_bits(), p.to_bits(), "position after action {a}");
        assert_eq!(s.obs[1].to_bits(), v.to_bits(), "velocity after action {a}");
        assert_eq!(s.reward, -1.0);
        assert!(!s.terminated && !s.truncated);
    }
    // A known value: one push right from -0.5 at rest, computed by Gymnasium 1.4.0.
    let (p1, v1, _) = gym_step(-0.5, 0.0, 2, FORCE, GRAVITY);
    assert_eq!(v1, 0.001 + (-1.5f64).cos() * -0.0025);
    assert_eq!(p1, -0.5 + v1);
}

/// Replays every episode of `assets/reference/mountain_car_v0.csv` (Gymnasium
/// 1.4.0's own float64 state after each step, see tools/mountain_car_reference.py)
/// and compares the state, reward, terminated and truncated bit for bit.
#[test]
fn matches_gymnasium_reference_csv() {
    let csv = include_str!("../assets/reference/mountain_car_v0.csv");
    let mut env = car();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("episode,policy,seed,step,action,position,velocity"));
    let (mut episodes, mut steps, mut wall_hits, mut goals, mut truncations) = (0, 0, 0, 0, 0);
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let step: usize = f[3].parse().unwrap();
        let action: i64 = f[4].parse().unwrap();
        let p: f64 = f[5].parse().unwrap();
        let v: f64 = f[6].parse().unwrap();
        if step == 0 {
            env.reset_to(p, v);
            episodes += 1;
            continue;
        }
        let s = cadent::Env::step(&mut env, action as usize).unwrap();
        let (ep, pol) = (f[0], f[1]);
        assert_eq!(
            s.obs[0].to_bits(),
            p.to_bits(),
            "episode {ep} ({pol}) step {step}: position {} vs gymnasium {p}",
            s.obs[0]
        );
        assert_eq!(
            s.obs[1].to_bits(),
            v.to_bits(),
            "episode {ep} ({pol}) step {step}: velocity {} vs gymnasium {v}",
            s.obs[1]
        );
        assert_eq!(s.reward, f[7].parse::<f64>().unwrap());
        assert_eq!(s.terminated, f[8] == "1", "episode {ep} step {step}");
        assert_eq!(s.truncated, f[9] == "1", "episode {ep} step {step}");
        assert_eq!(
            s.labels.contains(0),
            s.terminated,
            "goal label iff terminated"
        );
        steps += 1;
        wall_hits += (p == -1.2) as usize;
        goals += s.terminated as usize;
        truncations += s.truncated as usize;
    }
    assert_eq!(episodes, 6);
    assert!(steps > 900);
    assert!(
        wall_hits >= 1,
        "the reference must exercise the left-wall rule"
    );
    assert!(goals >= 1 && truncations >= 1);
}

#[test]
fn left_wall_stops_the_car() {
    let mut env = car();
    env.reset_to(-1.19, -0.05);
    let s = cadent::Env::step(&mut env, 0).unwrap();
    assert_eq!(s.obs[0], -1.2);
    assert_eq!(s.obs[1], 0.0);
}

#[test]
fn goal_terminates_with_label_and_truncation_at_200() {
    let mut env = car();
    env.reset_to(0.49, 0.02);
    let s = cadent::Env::step(&mut env, 1).unwrap();
    assert!(s.terminated && !s.truncated);
    assert_eq!(s.labels.as_slice(), &[0]);
    assert!(cadent::Env::step(&mut env, 1).is_err());

    let mut env = car();
    assert!(matches!(
        cadent::Env::step(&mut env, 1),
        Err(cadent::EnvError::NotReset)
    ));
    cadent::Env::reset(&mut env, 7);
    for t in 1..=200 {
        let s = cadent::Env::step(&mut env, 1).unwrap();
        assert_eq!(s.truncated, t == 200);
        assert!(!s.terminated, "doing nothing never reaches the goal");
    }
    assert!(matches!(
        cadent::Env::step(&mut env, 1),
        Err(cadent::EnvError::EpisodeOver)
    ));
}

#[test]
fn starts_are_gymnasium_range_and_seeded() {
    let mut env = car();
    for seed in 0..200 {
        let o = cadent::Env::reset(&mut env, seed);
        assert!((-0.6..-0.4).contains(&o[0]), "start {}", o[0]);
        assert_eq!(o[1], 0.0);
        assert_eq!(o, cadent::Env::reset(&mut env, seed));
    }
}

#[test]
fn rejects_bad_values_naming_the_key() {
    for (o, key) in [
        ("target.force=0", "target.force"),
        ("target.gravity=-1", "target.gravity"),
        ("source.gravity=nan", "source.gravity"),
        ("target.max_steps=0", "target.max_steps"),
        (
            "target.discretizer.dims=[{ name = \"position\", bins = 0, low = -1.2, high = 0.6 }]",
            "target.discretizer.dims[0].bins",
        ),
        ("target.speed=3", "target"),
    ] {
        let e = config(&[o]).unwrap_err();
        match e {
            cadent::Error::Config(c) => {
                assert!(c.key.starts_with(key), "{o}: key {} in {c}", c.key);
                assert!(c.file.contains("mountain_car"), "{c}");
            }
            other => panic!("{o}: expected a config error, got {other}"),
        }
    }
    let e = config(&["target.gravity=-1"]).unwrap_err().to_string();
    assert!(e.contains("must be > 0"), "{e}");
}

/// Plain tabular Q-learning (ε-greedy, random tie-breaking) on the built-in
/// discretizer solves the task within the file's teacher budget.
#[test]
fn tabular_q_learning_solves_it() {
    use rand::{Rng, SeedableRng};
    let cfg = config(&[]).unwrap();
    let t = cfg.file.teacher;
    let l = cfg.file.learning;
    let mut env = cfg.build(Variant::Source).unwrap();
    let spec = env.spec().clone();
    let na = spec.n_actions();
    let mut q = vec![0.0f64; spec.n_states * na];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let greedy = |q: &[f64], s: usize, rng: &mut rand_chacha::ChaCha8Rng| {
        let row = &q[s * na..(s + 1) * na];
        let m = row.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let best: Vec<usize> = (0..na).filter(|&a| row[a] == m).collect();
        best[rng.random_range(0..best.len())]
    };
    let mut solved_at = None;
    for ep in 0..t.episodes {
        let frac = (ep as f64 / t.epsilon_decay_episodes.max(1) as f64).min(1.0);
        let eps = t.epsilon_start + (t.epsilon_end - t.epsilon_start) * frac;
        let o = env.reset(ep);
        let mut s = env.state_index(&o).unwrap();
        loop {
            let a = if rng.random::<f64>() < eps {
                rng.random_range(0..na)
            } else {
                greedy(&q, s, &mut rng)
            };
            let st = env.step(a).unwrap();
            let s2 = env.state_index(&st.obs).unwrap();
            let next = if st.terminated {
                0.0
            } else {
                q[s2 * na..(s2 + 1) * na]
                    .iter()
                    .cloned()
                    .fold(f64::NEG_INFINITY, f64::max)
            };
            q[s * na + a] += l.alpha * (st.reward + l.gamma * next - q[s * na + a]);
            s = s2;
            if st.terminated || st.truncated {
                break;
            }
        }
        if (ep + 1) % t.eval_every == 0 {
            let mut wins = 0;
            for k in 0..t.eval_episodes {
                let o = env.reset(1_000_000 + k);
                let mut s = env.state_index(&o).unwrap();
                loop {
                    let st = env.step(greedy(&q, s, &mut rng)).unwrap();
                    s = env.state_index(&st.obs).unwrap();
                    if st.terminated {
                        wins += 1;
                    }
                    if st.terminated || st.truncated {
                        break;
                    }
                }
            }
            if wins as f64 / t.eval_episodes as f64 >= 0.8 {
                solved_at = Some(ep + 1);
                break;
            }
        }
    }
    eprintln!("classic mountain car solved after {solved_at:?} episodes");
    assert!(
        solved_at.is_some(),
        "tabular Q-learning did not reach 80% greedy success in {} episodes",
        t.episodes
    );
}
