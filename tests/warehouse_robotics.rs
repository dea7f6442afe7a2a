//! Warehouse Robotics: API contract, physics sanity, workflow, battery,
//! reset exactness and configuration rejection.

use cadent::env::checker::{check_env, CheckOptions};
use cadent::env::variants::Variants;
use cadent::env::warehouse_robotics::{
    self, Params, Station, WarehouseRobotics, LABELS, STAGE_DONE,
};
use cadent::env::{Env, Step};
use cadent::error::EnvError;
use cadent::{EnvConfig, Variant};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;

const NORTH: usize = 0;
const EAST: usize = 1;
const SOUTH: usize = 2;
const WEST: usize = 3;
const NOOP: usize = 4;

fn load(overrides: &[&str]) -> EnvConfig {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    EnvConfig::load("warehouse_robotics", &o).expect("built-in file loads")
}

/// Both validated variants of a loaded file.
fn params_of(cfg: &EnvConfig) -> Variants<Params> {
    warehouse_robotics::parse(&cfg.context()).expect("validated")
}

fn env_with(overrides: &[&str], v: Variant) -> (EnvConfig, WarehouseRobotics) {
    let cfg = load(overrides);
    let env = WarehouseRobotics::new(params_of(&cfg).take(v));
    (cfg, env)
}

fn load_err(overrides: &[&str]) -> cadent::ConfigError {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    match EnvConfig::load("warehouse_robotics", &o) {
        Err(cadent::Error::Config(e)) => e,
        Err(e) => panic!("expected a ConfigError for {overrides:?}, got {e}"),
        Ok(_) => panic!("expected {overrides:?} to be rejected"),
    }
}

/// The cell containing the robot's centre.
fn cell_of(env: &WarehouseRobotics) -> (usize, usize) {
    let p = env.world().robot().translation();
    let c = env.params().cell_size;
    (
        (p.x as f64 / c).floor() as usize,
        (p.y as f64 / c).floor() as usize,
    )
}

/// First move of a shortest 4-connected path from `from` to `to` (BFS on the map).
fn first_move(env: &WarehouseRobotics, from: (usize, usize), to: (usize, usize)) -> usize {
    let m = &env.params().map;
    let idx = |(i, j): (usize, usize)| j * m.width + i;
    let mut prev = vec![usize::MAX; m.width * m.height];
    let mut queue = VecDeque::from([to]);
    prev[idx(to)] = idx(to);
    // Search backwards from the goal so that `prev` points towards it.
    while let Some((i, j)) = queue.pop_front() {
        for (a, b) in [(i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)] {
            if !m.is_blocked(a, b) && prev[idx((a, b))] == usize::MAX {
                prev[idx((a, b))] = idx((i, j));
                queue.push_back((a, b));
            }
        }
    }
    let next = prev[idx(from)];
    assert_ne!(next, usize::MAX, "{to:?} unreachable from {from:?}");
    let (ni, nj) = (next % m.width, next / m.width);
    match (ni as i64 - from.0 as i64, nj as i64 - from.1 as i64) {
        (0, 1) => NORTH,
        (1, 0) => EAST,
        (0, -1) => SOUTH,
        (-1, 0) => WEST,
        d => panic!("not a neighbour: {d:?}"),
    }
}

/// A closed-loop scripted controller: push along a shortest path towards the
/// next station of the workflow. A robot whose push did not move it is caught
/// on a shelf corner (friction holds it when it touches the corner close to
/// its equator): it is first pushed sideways, towards its cell's centre line.
/// Returns every step.
fn run_workflow(env: &mut WarehouseRobotics, seed: u64, limit: usize) -> Vec<Step> {
    env.reset(seed);
    let mut steps = Vec::new();
    let mut last = NOOP;
    while steps.len() < limit {
        let next = Station::ALL[env.stage() as usize];
        let goal = env.params().map.station(next);
        let mut a = first_move(env, cell_of(env), goal);
        if a == last && !steps.is_empty() && env.last_path() < 0.05 {
            let p = env.world().robot().translation();
            let c = env.params().cell_size;
            let (i, j) = cell_of(env);
            a = match a {
                EAST | WEST if (p.y as f64) < (j as f64 + 0.5) * c => NORTH,
                EAST | WEST => SOUTH,
                _ if (p.x as f64) < (i as f64 + 0.5) * c => EAST,
                _ => WEST,
            };
        }
        last = a;
        let s = env.step(a).expect("step");
        let done = s.terminated || s.truncated;
        steps.push(s);
        if done {
            break;
        }
    }
    steps
}

#[test]
fn checker_passes_on_both_variants() {
    let cfg = load(&[]);
    for v in Variant::ALL {
        let mut env = cfg.build(v).unwrap();
        let report =
            check_env(env.as_mut(), CheckOptions::default()).unwrap_or_else(|e| panic!("{v}: {e}"));
        assert!(report.distinct_starts > 1, "{v}: jittered starts");
        assert!(report.steps > 0);
    }
}

#[test]
fn spec_matches_the_documented_layout() {
    let cfg = load(&[]);
    let p = params_of(&cfg);
    let src = WarehouseRobotics::new(p.source);
    let tgt = WarehouseRobotics::new(p.target);
    for env in [&src, &tgt] {
        let s = env.spec();
        assert_eq!(s.actions, ["north", "east", "south", "west", "noop"]);
        assert_eq!(s.labels, LABELS);
        assert_eq!(s.obs.len(), 12);
        assert_eq!(s.obs[4].name, "battery");
        assert_eq!(s.obs[11].name, "clearance");
        // hi = 4 subgoals + completion; lo = step reward over max_steps.
        assert_eq!(s.return_bounds.1, 104.0);
        assert!((s.return_bounds.0 + 0.1 * s.max_steps as f64).abs() < 1e-9);
    }
    let (ms, mt) = (&src.params().map, &tgt.params().map);
    assert_eq!((ms.height - 2, ms.width - 2), (6, 8), "source floor 6x8");
    assert_eq!(
        (mt.height - 2, mt.width - 2),
        (10, 12),
        "target floor 10x12"
    );
    assert_ne!(ms.stations, mt.stations);
    // x, y at cell resolution × battery (2 levels) × 4 flags.
    assert_eq!(src.spec().n_states, 10 * 8 * 2 * 16);
    assert_eq!(tgt.spec().n_states, 14 * 12 * 2 * 16);
    assert_eq!(ms.shortest_route(), 25);
    assert_eq!(mt.shortest_route(), 49);
    // The DFA of the file is the 6-state workflow.
    assert_eq!(cfg.dfa.n_states(), 6);
    let word = ["scanner", "scan", "charging_station", "item", "deliver"];
    assert!(cfg.dfa.accepts(&word).unwrap());
    assert!(!cfg
        .dfa
        .accepts(&["scan", "scanner", "charging_station", "item", "deliver"])
        .unwrap());
}

#[test]
fn scripted_workflow_completes_the_source_task() {
    let (cfg, mut env) = env_with(&[], Variant::Source);
    for seed in [0, 7, 123] {
        let steps = run_workflow(&mut env, seed, 200);
        let last = steps.last().unwrap();
        assert!(last.terminated && !last.truncated, "seed {seed}");
        assert_eq!(env.stage(), STAGE_DONE);
        // One push moves one cell: the shortest route, exactly.
        assert_eq!(steps.len(), 25, "seed {seed}");
        let total: f64 = steps.iter().map(|s| s.reward).sum();
        let expected = 25.0 * -0.1 + 4.0 * 1.0 + 100.0;
        assert!((total - expected).abs() < 1e-9, "{total} vs {expected}");
        // The DFA, fed the labels in order, accepts exactly at the last step.
        let mut q = cfg.dfa.initial();
        let mut progress = Vec::new();
        for (t, s) in steps.iter().enumerate() {
            let q2 = cfg.dfa.advance(q, &s.labels);
            if q2 != q {
                progress.push(env.spec().label_names(&s.labels)[0].to_string());
            }
            q = q2;
            assert_eq!(cfg.dfa.is_accepting(q), t + 1 == steps.len());
        }
        assert_eq!(progress, LABELS);
        assert_eq!(env.step(NOOP), Err(EnvError::EpisodeOver));
    }
}

#[test]
fn scripted_workflow_completes_the_target_task() {
    let (cfg, mut env) = env_with(&[], Variant::Target);
    let steps = run_workflow(&mut env, 3, 400);
    let last = steps.last().unwrap();
    assert!(last.terminated, "delivered");
    assert_eq!(env.stage(), STAGE_DONE);
    // The heavier target robot moves less than a cell per push.
    assert!(
        steps.len() > 49 && steps.len() < 150,
        "{} steps",
        steps.len()
    );
    let mut q = cfg.dfa.initial();
    for s in &steps {
        q = cfg.dfa.advance(q, &s.labels);
    }
    assert!(cfg.dfa.is_accepting(q));
    // It passed the charger on the way: the battery was recharged.
    assert!(env.battery() > 0.5, "battery {}", env.battery());
}

#[test]
fn observation_flags_and_rewards_follow_the_stage() {
    let (_, mut env) = env_with(&[], Variant::Source);
    env.reset(0);
    let mut seen = vec![];
    while env.stage() < STAGE_DONE {
        let stage = env.stage();
        let goal = env.params().map.station(Station::ALL[stage as usize]);
        let a = first_move(&env, cell_of(&env), goal);
        let s = env.step(a).unwrap();
        let o = s.obs.as_slice();
        let flags = [o[5], o[6], o[7], o[8]];
        let want = match env.stage() {
            0 => [0.0, 0.0, 0.0, 0.0],
            1 => [1.0, 0.0, 0.0, 0.0],
            2 => [1.0, 1.0, 0.0, 0.0],
            3 => [0.0, 1.0, 1.0, 0.0],
            4 => [0.0, 1.0, 1.0, 1.0],
            _ => [0.0, 1.0, 1.0, 0.0],
        };
        assert_eq!(flags, want, "stage {}", env.stage());
        if env.stage() != stage {
            seen.push((env.stage(), s.reward));
            // Arriving on a station: its distance is the offset from the cell centre.
            assert!(o[9] >= 0.0);
        }
        let next = Station::ALL[(env.stage() as usize).min(4)];
        let (cx, cy) = (
            (env.params().map.station(next).0 as f64 + 0.5) * env.params().cell_size,
            (env.params().map.station(next).1 as f64 + 0.5) * env.params().cell_size,
        );
        assert!(((cx - o[0]).hypot(cy - o[1]) - o[9]).abs() < 1e-9);
    }
    let stages: Vec<u8> = seen.iter().map(|&(st, _)| st).collect();
    assert_eq!(stages, [1, 2, 3, 4, 5]);
    for (&(_, r), want) in seen.iter().zip([0.9, 0.9, 0.9, 0.9, 99.9]) {
        assert!((r - want).abs() < 1e-12, "{r} vs {want}");
    }
}

#[test]
fn station_out_of_order_gives_nothing_on_target() {
    // On the target map the scan point is not on the way to the scanner:
    // reach it first, check that nothing happens, then run the workflow.
    let (cfg, mut env) = env_with(&[], Variant::Target);
    env.reset(1);
    let goal = env.params().map.station(Station::Item);
    let mut last = None;
    for _ in 0..100 {
        if cell_of(&env) == goal {
            break;
        }
        let a = first_move(&env, cell_of(&env), goal);
        last = Some(env.step(a).unwrap());
    }
    let s = last.unwrap();
    assert_eq!(cell_of(&env), goal);
    assert!(s.labels.contains(Station::Item as usize));
    assert_eq!(env.stage(), 0, "item before scanner does nothing");
    assert!((s.reward - cfg.file.rewards.step).abs() < 1e-12);
    assert_eq!(
        cfg.dfa.advance(cfg.dfa.initial(), &s.labels),
        cfg.dfa.initial()
    );
}

#[test]
fn battery_empty_is_a_failure() {
    let (cfg, mut env) = env_with(
        &["source.battery.initial=0.03", "rewards.failure=-5"],
        Variant::Source,
    );
    env.reset(0);
    // Shuttle between the start and the cell south of it (no station there).
    let mut steps = Vec::new();
    for k in 0..50 {
        let a = if k % 2 == 0 { SOUTH } else { NORTH };
        let s = env.step(a).unwrap();
        steps.push(s);
        if s.terminated || s.truncated {
            break;
        }
    }
    let last = steps.last().unwrap();
    assert!(last.terminated && !last.truncated);
    assert_eq!(env.battery(), 0.0);
    assert_eq!(last.obs[4], 0.0);
    // ≈ 3 m of travel at 0.01 per metre.
    assert!((3..=5).contains(&steps.len()), "{} steps", steps.len());
    assert!((last.reward - (cfg.file.rewards.step - 5.0)).abs() < 1e-12);
    assert!(!cfg.dfa.is_accepting(cfg.dfa.advance(0, &last.labels)));
    assert_eq!(env.step(NOOP), Err(EnvError::EpisodeOver));
    // Motion drains the battery, standing still does not (drain_per_step = 0).
    env.reset(0);
    let b0 = env.battery();
    env.step(NOOP).unwrap();
    assert_eq!(env.battery(), b0);
    env.step(SOUTH).unwrap();
    let used = b0 - env.battery();
    assert!((used - 0.01 * env.last_path()).abs() < 1e-12);
    assert!(env.last_path() > 0.9 && env.last_path() < 1.1);
}

#[test]
fn the_charging_station_recharges() {
    let (_, mut env) = env_with(&["source.battery.initial=0.5"], Variant::Source);
    env.reset(0);
    let charger = env.params().map.station(Station::Charger);
    let mut on_charger = Vec::new();
    for _ in 0..30 {
        let a = if cell_of(&env) == charger {
            NOOP
        } else {
            first_move(&env, cell_of(&env), charger)
        };
        let before = env.battery();
        let s = env.step(a).unwrap();
        if cell_of(&env) == charger {
            assert!(s.labels.contains(Station::Charger as usize));
            on_charger.push((before, env.battery()));
        }
    }
    assert!(on_charger.len() >= 3);
    let (b0, b1) = on_charger[0];
    assert!(b1 > b0 + 0.2, "{b0} -> {b1}");
    assert_eq!(on_charger.last().unwrap().1, 1.0, "capped at full");
}

#[test]
fn labels_and_dfa_agree_with_the_env_stage_on_random_play() {
    let (cfg, mut env) = env_with(&[], Variant::Source);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut completions = 0;
    for ep in 0..40 {
        env.reset(ep);
        let mut q = cfg.dfa.initial();
        loop {
            // Biased random play: mostly follow the workflow, sometimes explore.
            let a = if rng.random::<f64>() < 0.6 {
                let goal = env.params().map.station(Station::ALL[env.stage() as usize]);
                first_move(&env, cell_of(&env), goal)
            } else {
                rng.random_range(0..5)
            };
            let s = env.step(a).unwrap();
            assert!(s.labels.len() <= 1);
            q = cfg.dfa.advance(q, &s.labels);
            // DFA states are listed in workflow order: the index is the stage.
            assert_eq!(q, env.stage() as usize);
            if s.terminated || s.truncated {
                completions += usize::from(cfg.dfa.is_accepting(q));
                assert_eq!(cfg.dfa.is_accepting(q), env.stage() == STAGE_DONE);
                break;
            }
        }
    }
    assert!(completions > 10, "{completions}");
}

#[test]
fn not_reset_and_invalid_action() {
    let (_, mut env) = env_with(&[], Variant::Target);
    assert_eq!(env.step(0), Err(EnvError::NotReset));
    env.reset(0);
    assert!(matches!(
        env.step(5),
        Err(EnvError::InvalidAction { n_actions: 5, .. })
    ));
}

type Trace = Vec<(Vec<u64>, u64, bool, bool, Vec<u8>)>;

fn trace(env: &mut WarehouseRobotics, seed: u64, actions: &[usize], rebuilt: bool) -> Trace {
    let o = if rebuilt {
        env.reset_rebuilt(seed)
    } else {
        env.reset(seed)
    };
    let mut out = vec![(
        o.as_slice().iter().map(|v| v.to_bits()).collect(),
        0,
        false,
        false,
        vec![],
    )];
    for &a in actions {
        let s = env.step(a).unwrap();
        out.push((
            s.obs.as_slice().iter().map(|v| v.to_bits()).collect(),
            s.reward.to_bits(),
            s.terminated,
            s.truncated,
            s.labels.as_slice().to_vec(),
        ));
        if s.terminated || s.truncated {
            break;
        }
    }
    out
}

#[test]
fn reset_is_exact() {
    for v in Variant::ALL {
        let cfg = load(&[]);
        let p = params_of(&cfg).take(v);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let actions: Vec<usize> = (0..150).map(|_| rng.random_range(0..5)).collect();

        // The reference: the first episode of a fresh environment.
        let reference = trace(&mut WarehouseRobotics::new(p.clone()), 42, &actions, false);
        assert!(reference.len() > 100);

        // The same episode after many others (and an abandoned one) in one env.
        let mut env = WarehouseRobotics::new(p);
        for ep in 0..5 {
            let other: Vec<usize> = (0..120).map(|_| rng.random_range(0..5)).collect();
            trace(&mut env, ep, &other, false);
        }
        env.reset(9);
        env.step(EAST).unwrap();
        assert_eq!(
            trace(&mut env, 42, &actions, false),
            reference,
            "{v}: reset after other episodes"
        );
        // A world rebuilt from scratch (and a new pipeline) gives the same episode.
        assert_eq!(
            trace(&mut env, 42, &actions, true),
            reference,
            "{v}: rebuilt world"
        );
        // And the template clone after that rebuild, again.
        assert_eq!(trace(&mut env, 42, &actions, false), reference);
        // Another seed gives another start.
        assert_ne!(trace(&mut env, 43, &actions, false)[0], reference[0]);
    }
}

/// A template-clone reset steps bit-identically to a world built really from
/// scratch: a brand-new environment from the configuration (its own template
/// and pipeline) is used for other episodes first; then, from the start its
/// seeded reset draws, a world built anew (no template, never primed) with the
/// robot placed there by construction is stepped beside it with a new pipeline
/// and the environment's force protocol, for hundreds of control steps of a
/// fixed random action sequence (contacts with walls and shelves included).
#[test]
fn reset_matches_a_world_built_from_scratch() {
    // Episodes that do not end (no battery drain, no step limit), so the
    // comparison runs over the whole action sequence.
    let long: Vec<String> = Variant::ALL
        .iter()
        .flat_map(|v| {
            [
                format!("{v}.battery.drain_per_metre=0"),
                format!("{v}.max_steps=100000"),
            ]
        })
        .collect();
    let long: Vec<&str> = long.iter().map(String::as_str).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let actions: Vec<usize> = (0..400).map(|_| rng.random_range(0..5)).collect();
    for v in Variant::ALL {
        let (_, mut env) = env_with(&long, v);
        for ep in 0..3 {
            env.reset(ep);
            for &a in &actions[..100] {
                env.step(a).unwrap();
            }
        }
        let o = env.reset(42);
        assert!(
            o[0] != (env.params().map.start.0 as f64 + 0.5) * env.params().cell_size,
            "{v}: a jittered start"
        );
        let mut world = env.fresh_world_at(o[0], o[1]);
        let mut pipeline = rapier2d::prelude::PhysicsPipeline::new();
        let p = env.params().physics;
        let directions = [(0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0), (0.0, 0.0)];
        let mut touched = false;
        for (t, &a) in actions.iter().enumerate() {
            let s = env.step(a).unwrap();
            assert!(!s.terminated && !s.truncated);
            let (dx, dy): (f32, f32) = directions[a];
            let f = p.push_force as f32;
            let push = a != NOOP;
            let body = world.robot_mut();
            body.reset_forces(false);
            if push {
                body.add_force(rapier2d::prelude::Vector::new(dx * f, dy * f), true);
            }
            for k in 0..p.substeps {
                if push && k == p.push_steps {
                    world.robot_mut().reset_forces(false);
                }
                world.physics.step(&mut pipeline);
            }
            let (pos, vel) = (world.robot().translation(), world.robot().linvel());
            let fresh = [pos.x as f64, pos.y as f64, vel.x as f64, vel.y as f64];
            for (i, w) in fresh.iter().enumerate() {
                assert_eq!(
                    s.obs[i].to_bits(),
                    w.to_bits(),
                    "{v}: step {t}, {}: template clone {} vs world built from scratch {w}",
                    env.spec().obs[i].name,
                    s.obs[i]
                );
            }
            touched |= s.obs[11] < 0.01;
        }
        assert!(
            touched,
            "{v}: the sequence should push the robot against a wall"
        );
    }
}

/// Runs `steps` random control steps, checking every value and that the
/// robot never leaves the floor. Returns the largest speed component seen
/// relative to the declared bound.
fn soak(env: &mut WarehouseRobotics, steps: usize, seed: u64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let spec = env.spec().clone();
    let (w, h) = (env.params().map.width, env.params().map.height);
    let c = env.params().cell_size;
    let r = env.params().physics.robot_radius;
    let mut worst = 0.0f64;
    let mut ep = 0;
    env.reset(ep);
    for t in 0..steps {
        let s = env.step(rng.random_range(0..5)).unwrap();
        let o = s.obs.as_slice();
        assert!(s.reward.is_finite());
        for (v, d) in o.iter().zip(&spec.obs) {
            assert!(v.is_finite(), "step {t}: {} = {v}", d.name);
            assert!(
                *v >= d.low - 1e-9 && *v <= d.high + 1e-9,
                "step {t}: {} = {v} outside [{}, {}]",
                d.name,
                d.low,
                d.high
            );
        }
        worst = worst.max(o[2].abs().max(o[3].abs()) / spec.obs[2].high);
        // Inside the outer walls, with a small tolerance for contact softness.
        let tol = 0.05 * r;
        assert!(
            o[0] > c + r - tol && o[0] < (w - 1) as f64 * c - r + tol,
            "step {t}: x = {}",
            o[0]
        );
        assert!(
            o[1] > c + r - tol && o[1] < (h - 1) as f64 * c - r + tol,
            "step {t}: y = {}",
            o[1]
        );
        let (i, j) = ((o[0] / c) as usize, (o[1] / c) as usize);
        assert!(
            !env.params().map.is_blocked(i, j),
            "step {t}: centre inside an obstacle"
        );
        let idx = env.state_index(&s.obs).unwrap();
        assert!(idx < spec.n_states);
        if s.terminated || s.truncated {
            ep += 1;
            env.reset(ep);
        }
    }
    worst
}

#[test]
fn soak_100k_steps_stays_finite_and_inside() {
    // No battery limit, so episodes run to the step limit and visit everywhere.
    let (_, mut env) = env_with(
        &["target.battery.drain_per_metre=0", "target.max_steps=5000"],
        Variant::Target,
    );
    let worst = soak(&mut env, 100_000, 1);
    assert!(worst <= 1.0, "speed reached {worst} of the declared bound");
    // Observed at the end of a control step, after the coast: a few per cent.
    assert!(worst > 0.01 && worst < 0.1, "residual speed ratio {worst}");
}

#[test]
fn soak_under_extreme_valid_physics() {
    // Near the tunnelling guard, perfectly elastic, frictionless, 1 solver iteration.
    let (_, mut env) = env_with(
        &[
            "source.physics.push_force=170",
            "source.physics.damping=9",
            "source.physics.mass=1",
            "source.physics.restitution=1",
            "source.physics.friction=0",
            "source.physics.solver_iterations=1",
            "source.physics.push_steps=12",
            "source.battery.drain_per_metre=0",
        ],
        Variant::Source,
    );
    let worst = soak(&mut env, 20_000, 2);
    // Pushed for the whole control step, the robot nears the declared bound
    // (the terminal speed) but never exceeds it, even bouncing elastically.
    assert!(worst > 0.8 && worst <= 1.0, "speed ratio {worst}");
}

#[test]
fn rejects_bad_physics_values_with_key_and_range() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "target.physics.damping=0",
            "target.physics.damping",
            "[0.001, 1000]",
        ),
        (
            "target.physics.damping=-2",
            "target.physics.damping",
            "out of range",
        ),
        ("target.physics.dt=0", "target.physics.dt", "[0.0001, 0.5]"),
        (
            "source.physics.dt=-0.01",
            "source.physics.dt",
            "out of range",
        ),
        (
            "target.physics.dt=nan",
            "target.physics.dt",
            "not a finite number",
        ),
        (
            "target.physics.mass=0",
            "target.physics.mass",
            "out of range",
        ),
        (
            "target.physics.push_force=inf",
            "target.physics.push_force",
            "finite",
        ),
        (
            "target.physics.push_force=1e5",
            "target.physics.push_force",
            "too strong",
        ),
        (
            "target.physics.restitution=1.5",
            "target.physics.restitution",
            "[0, 1]",
        ),
        (
            "target.physics.friction=-0.1",
            "target.physics.friction",
            "[0, 10]",
        ),
        (
            "target.physics.robot_radius=0.5",
            "target.physics.robot_radius",
            "half of cell_size",
        ),
        (
            "target.physics.robot_radius=0",
            "target.physics.robot_radius",
            "(0, 0.5)",
        ),
        (
            "target.physics.substeps=0",
            "target.physics.substeps",
            "[1, 1000]",
        ),
        (
            "target.physics.push_steps=13",
            "target.physics.push_steps",
            "[1, 12]",
        ),
        (
            "target.physics.solver_iterations=0",
            "target.physics.solver_iterations",
            "[1, 64]",
        ),
        ("target.cell_size=0", "target.cell_size", "out of range"),
        ("target.start_jitter=0.3", "target.start_jitter", "[0, 0.2]"),
        ("target.max_steps=0", "target.max_steps", "[1, 1000000]"),
        (
            "target.battery.initial=0",
            "target.battery.initial",
            "(0, 1]",
        ),
        (
            "target.battery.drain_per_metre=-1",
            "target.battery.drain_per_metre",
            "[0, 1]",
        ),
        (
            "target.battery.charge_per_step=0",
            "target.battery.charge_per_step",
            "(0, 1]",
        ),
        ("source.map=no_such_map.txt", "source.map", "not found"),
    ];
    for (set, key, msg) in cases {
        let e = load_err(&[set]);
        assert_eq!(e.key, *key, "{set}: {e}");
        assert!(
            e.message.contains(msg),
            "{set}: `{}` lacks `{msg}`",
            e.message
        );
        assert!(e.file.contains("warehouse_robotics"), "{e}");
    }
    // Unknown keys are rejected by name (e.g. there is no gravity: it is top-down).
    let e = load_err(&["target.physics.gravity=9.81"]);
    assert!(e.key.starts_with("target.physics"), "{e}");
    assert!(e.message.contains("gravity"), "{e}");
}

/// Writes the built-in env file into a temporary directory with `edit`
/// applied, plus the given maps, and loads it.
fn load_edited(
    edit: impl Fn(String) -> String,
    maps: &[(&str, &str)],
) -> Result<EnvConfig, cadent::Error> {
    let dir = tempfile::tempdir().unwrap();
    let text = cadent::env::registry::env_file("warehouse_robotics")
        .unwrap()
        .1;
    let path = dir.path().join("wh.toml");
    std::fs::write(&path, edit(text.to_string())).unwrap();
    for (name, body) in maps {
        std::fs::write(dir.path().join(name), body).unwrap();
    }
    EnvConfig::load(path.to_str().unwrap(), &[])
}

fn config_err(r: Result<EnvConfig, cadent::Error>) -> cadent::ConfigError {
    match r {
        Err(cadent::Error::Config(e)) => e,
        Err(e) => panic!("expected ConfigError, got {e}"),
        Ok(_) => panic!("expected an error"),
    }
}

#[test]
fn rejects_zero_bins() {
    let e = config_err(load_edited(
        |t| {
            t.replacen(
                r#"{ name = "x", bins = 14, low = 0.0, high = 14.0 }"#,
                r#"{ name = "x", bins = 0, low = 0.0, high = 14.0 }"#,
                1,
            )
        },
        &[],
    ));
    assert_eq!(e.key, "target.discretizer.dims[0].bins", "{e}");
}

#[test]
fn rejects_bad_maps_naming_the_problem() {
    let ok = "##########\n#R.S....D#\n#.HHH.HH.#\n#.....I..#\n#C......P#\n##########\n";
    assert!(load_edited(
        |t| t.replace(r#"map = "warehouse_source.txt""#, r#"map = "ok.txt""#),
        &[("ok.txt", ok)],
    )
    .is_ok());
    let cases: &[(&str, &str)] = &[
        (
            "##########\n#R.S....D#\n#.HHH.HH.#\n#.....I..\n#C......P#\n##########\n",
            "rectangle",
        ),
        (
            "##########\n#R.S....D#\n#.HHX.HH.#\n#.....I..#\n#C......P#\n##########\n",
            "unknown character `X`",
        ),
        (
            "##########\n#R.S....D.\n#.HHH.HH.#\n#.....I..#\n#C......P#\n##########\n",
            "enclosed by walls",
        ),
        (
            "##########\n#..S....D#\n#.HHH.HH.#\n#.....I..#\n#C......P#\n##########\n",
            "no robot start",
        ),
        (
            "##########\n#R.S....D#\n#.HHH.HH.#\n#.....I..#\n#.......P#\n##########\n",
            "no `C`",
        ),
        (
            "##########\n#R.S....D#\n#.HHH.HH.#\n#.....I..#\n#C.....CP#\n##########\n",
            "second `C`",
        ),
        (
            "##########\n#R.S.#..D#\n#.HHH#HH.#\n#....#I..#\n#C...#..P#\n##########\n",
            "cannot be reached",
        ),
        ("", "rows"),
    ];
    for (map, msg) in cases {
        let e = config_err(load_edited(
            |t| t.replace(r#"map = "warehouse_source.txt""#, r#"map = "bad.txt""#),
            &[("bad.txt", map)],
        ));
        assert_eq!(e.key, "source.map", "{msg}: {e}");
        assert!(e.message.contains(msg), "`{}` lacks `{msg}`", e.message);
    }
}

#[test]
fn scene_draws_obstacles_and_stations() {
    let (_, env) = env_with(&[], Variant::Target);
    let sc = env.scene();
    let m = &env.params().map;
    let blocked = (0..m.height)
        .flat_map(|j| (0..m.width).map(move |i| (i, j)))
        .filter(|&(i, j)| m.is_blocked(i, j))
        .count();
    assert_eq!(sc.boxes.len(), blocked);
    assert!(sc.boxes.iter().any(|b| b.4 == "shelf"));
    assert_eq!(sc.bounds, (0.0, 0.0, 14.0, 12.0));
    for l in LABELS.iter().chain(&["start"]) {
        assert!(sc.markers.iter().any(|m| m.2 == *l), "marker {l}");
    }
    assert_eq!(sc.position_dims, (0, 1));
}

#[test]
fn one_push_moves_about_one_cell_and_the_robot_stops() {
    for (v, lo, hi) in [(Variant::Source, 0.97, 1.03), (Variant::Target, 0.85, 0.97)] {
        let (_, mut env) = env_with(&["source.start_jitter=0", "target.start_jitter=0"], v);
        let o0 = env.reset(0);
        let s = env.step(EAST).unwrap();
        let dx = s.obs[0] - o0[0];
        assert!(dx > lo && dx < hi, "{v}: one push moved {dx} m");
        // The residual speed is small next to the push (damping), and a noop
        // after it coasts only a few centimetres.
        let peak = env.params().physics.terminal_speed();
        assert!(s.obs[2].abs() < 0.1 * peak, "{v}: residual {}", s.obs[2]);
        let n = env.step(NOOP).unwrap();
        assert!(
            (n.obs[0] - s.obs[0]).abs() < 0.05,
            "{v}: coast {}",
            n.obs[0] - s.obs[0]
        );
        // Pushing into a wall does not cross it.
        env.reset(0);
        let mut last = None;
        for _ in 0..4 {
            last = Some(env.step(WEST).unwrap());
        }
        let x = last.unwrap().obs[0];
        let c = env.params().cell_size;
        let r = env.params().physics.robot_radius;
        assert!(
            x > c + r - 0.02 && x < c + r + 0.1,
            "{v}: against the west wall at {x}"
        );
        assert!(last.unwrap().obs[11] < 0.1, "clearance near zero");
    }
}
