//! Mountain Car Collection: env contract, long soak, file validation, exact
//! resets, collection order, battery, and the underpowered engine.

use cadent::env::checker::{check_env, CheckOptions};
use cadent::env::mountain_car_collection::{self, MountainCarCollection, LABELS};
use cadent::{Env, EnvConfig, Obs, Step, Variant};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const LEFT: usize = 0;
const NONE: usize = 1;
const RIGHT: usize = 2;

fn config(overrides: &[&str]) -> cadent::Result<EnvConfig> {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    EnvConfig::load("mountain_car_collection", &o)
}

fn env(v: Variant, overrides: &[&str]) -> MountainCarCollection {
    let cfg = config(overrides).unwrap();
    MountainCarCollection::new(
        mountain_car_collection::parse(&cfg.context())
            .unwrap()
            .take(v),
    )
}

/// Pushes along the velocity (left when at rest): the textbook momentum policy.
fn momentum(o: &Obs) -> usize {
    if o[2] > 0.0 {
        RIGHT
    } else {
        LEFT
    }
}

/// Runs one episode; returns every step.
fn episode(
    env: &mut dyn Env,
    seed: u64,
    mut policy: impl FnMut(&Obs, usize) -> usize,
) -> Vec<Step> {
    let mut o = env.reset(seed);
    let mut out = Vec::new();
    for t in 0.. {
        let s = env.step(policy(&o, t)).unwrap();
        o = s.obs;
        out.push(s);
        if s.terminated || s.truncated {
            break;
        }
    }
    out
}

fn label_names(env: &dyn Env, steps: &[Step]) -> Vec<String> {
    steps
        .iter()
        .flat_map(|s| s.labels.iter().map(|l| env.spec().labels[l].clone()))
        .collect()
}

fn bits(s: &Step) -> Vec<u64> {
    let mut b: Vec<u64> = s.obs.as_slice().iter().map(|v| v.to_bits()).collect();
    b.push(s.reward.to_bits());
    b.push(s.terminated as u64 | (s.truncated as u64) << 1);
    b.extend(s.labels.iter().map(|l| 100 + l as u64));
    b
}

#[test]
fn checker_passes_on_both_variants() {
    let cfg = config(&[]).unwrap();
    for v in Variant::ALL {
        let mut e = cfg.build(v).unwrap();
        let r = check_env(e.as_mut(), CheckOptions::default()).unwrap();
        assert!(r.distinct_starts > 8, "{v}: random starts");
        assert_eq!(e.spec().obs.len(), 9, "9-D observation (paper §5)");
        assert_eq!(e.spec().labels, LABELS);
    }
}

/// 10⁵ random-action control steps per variant: every readout finite and
/// inside its declared bounds, and the rover inside the world (between the
/// walls, never below the surface by more than its radius).
#[test]
fn soak_100k_steps_stays_finite_and_inside_the_world() {
    for v in Variant::ALL {
        let mut e = env(v, &[]);
        let spec = e.spec().clone();
        let r = e.params().physics.rover_radius;
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        let (mut steps, mut seed) = (0usize, 0u64);
        let mut max_speed: f64 = 0.0;
        e.reset(seed);
        while steps < 100_000 {
            // Sticky random actions explore big swings, not just jitter.
            let a = rng.random_range(0..3);
            for _ in 0..rng.random_range(1..20) {
                let s = e.step(a).unwrap();
                steps += 1;
                for (i, (x, d)) in s.obs.as_slice().iter().zip(&spec.obs).enumerate() {
                    assert!(x.is_finite(), "{v} step {steps}: obs[{i}] = {x}");
                    assert!(
                        *x >= d.low && *x <= d.high,
                        "{v} step {steps}: {} = {x} outside [{}, {}]",
                        d.name,
                        d.low,
                        d.high
                    );
                }
                assert!(s.reward.is_finite());
                let (x, y) = (s.obs[0], s.obs[1]);
                let t = e.terrain();
                assert!(x > t.x_min && x < t.x_max, "{v}: x = {x} left the walls");
                assert!(
                    y > t.height(x) - r,
                    "{v} step {steps}: rover centre {y} below the surface {} at x = {x}",
                    t.height(x)
                );
                max_speed = max_speed.max(s.obs[2].hypot(s.obs[3]));
                if s.terminated || s.truncated {
                    seed += 1;
                    e.reset(seed);
                    break;
                }
            }
        }
        assert!(max_speed > 2.0, "{v}: the soak should include real motion");
    }
}

/// An episode after reset (after other episodes) is bit-identical to the
/// same episode in a freshly built environment, and the rover follows the
/// same trajectory as in a world built from scratch with the rover there.
#[test]
fn reset_is_exact() {
    for v in Variant::ALL {
        let mut used = env(v, &[]);
        for seed in 0..3 {
            episode(&mut used, seed, |o, _| momentum(o));
        }
        let a = episode(&mut used, 7, |o, _| momentum(o));
        let mut fresh = env(v, &[]);
        let b = episode(&mut fresh, 7, |o, _| momentum(o));
        assert_eq!(a.len(), b.len());
        for (t, (x, y)) in a.iter().zip(&b).enumerate() {
            assert_eq!(bits(x), bits(y), "{v}: step {t} differs after reset");
        }

        // Against a world built from scratch at the start position.
        let x0 = used.reset(11)[0];
        let mut world = used.fresh_world_at(x0);
        let mut pipeline = rapier2d::prelude::PhysicsPipeline::new();
        let f = used.params().physics.engine_force as f32;
        let substeps = used.params().physics.substeps;
        let mut o = used.reset(11);
        for t in 0..150 {
            let act = momentum(&o);
            let s = used.step(act).unwrap();
            if s.terminated {
                // Delivery ends the control step at the substep it happens.
                break;
            }
            let b = &mut world.physics.bodies[world.rover];
            b.reset_forces(false);
            if act != NONE {
                b.add_force(
                    rapier2d::prelude::Vector::new((act as f32 - 1.0) * f, 0.0),
                    true,
                );
            }
            for _ in 0..substeps {
                world.physics.step(&mut pipeline);
            }
            let w = world.rover_state();
            for (i, wi) in w.iter().enumerate() {
                assert_eq!(
                    s.obs[i].to_bits(),
                    wi.to_bits(),
                    "{v}: step {t}, component {i}: template clone {} vs fresh world {wi}",
                    s.obs[i],
                );
            }
            o = s.obs;
            if s.truncated {
                break;
            }
        }
    }
}

/// Pushing right from any start never reaches the summit; the momentum
/// policy collects everything in order and delivers.
#[test]
fn engine_is_underpowered_but_momentum_wins() {
    for v in Variant::ALL {
        let mut e = env(v, &[]);
        let base_x = e.params().items.base_station;
        for seed in 0..5 {
            let steps = episode(&mut e, seed, |_, _| RIGHT);
            let far = steps.iter().map(|s| s.obs[0]).fold(f64::MIN, f64::max);
            assert!(
                far < base_x - 2.0,
                "{v} seed {seed}: pushing right reached x = {far} (base at {base_x})"
            );
            assert!(!label_names(&e, &steps).contains(&"base_station".to_string()));
            assert!(steps.last().unwrap().truncated);
        }
        for seed in 0..5 {
            let steps = episode(&mut e, seed, |o, _| momentum(o));
            let last = steps.last().unwrap();
            assert!(
                last.terminated,
                "{v} seed {seed}: momentum policy did not finish"
            );
            assert_eq!(
                label_names(&e, &steps)
                    .into_iter()
                    .filter(|l| l != "battery_empty")
                    .collect::<Vec<_>>(),
                ["power_cell", "sensor_array", "data_crystal", "base_station"]
            );
            let ret: f64 = steps.iter().map(|s| s.reward).sum();
            let expected = -0.1 * steps.len() as f64 + 3.0 + 100.0;
            assert!(
                (ret - expected).abs() < 1e-9,
                "{v}: return {ret} vs {expected}"
            );
            assert!(last.obs[6] == 1.0 && last.obs[7] == 1.0 && last.obs[8] == 1.0);
        }
    }
}

/// Items are taken in order only: pushing left, the rover passes the data
/// crystal right after the power cell, before it has the sensor array, and
/// nothing happens there.
#[test]
fn collection_order_is_enforced() {
    let mut e = env(Variant::Source, &[]);
    let crystal = e.params().items.data_crystal;
    let steps = episode(&mut e, 0, |_, _| LEFT);
    let at = steps
        .iter()
        .position(|s| s.obs[0] < crystal)
        .expect("pushing left passes the data crystal");
    let before = label_names(&e, &steps[..=at + 5]);
    assert_eq!(
        before,
        ["power_cell"],
        "only the power cell before the sensor array"
    );
    for s in &steps[at..=at + 5] {
        assert_eq!((s.obs[6], s.obs[7], s.obs[8]), (1.0, 0.0, 0.0));
    }
    let labels = label_names(&e, &steps);
    assert_eq!(
        labels.iter().filter(|l| *l == "power_cell").count(),
        1,
        "once"
    );
    if let Some(d) = labels.iter().position(|l| l == "data_crystal") {
        let s = labels.iter().position(|l| l == "sensor_array").unwrap();
        assert!(s < d, "crystal only after the sensor array: {labels:?}");
    }
}

#[test]
fn battery_drains_refills_and_coasts_or_fails() {
    // Coast: after `capacity` pushes the engine stops and pushes are no-ops.
    let mut e = env(
        Variant::Source,
        &["source.battery.capacity=8", "source.start_x=[0.0, 0.0]"],
    );
    let o = e.reset(0);
    assert_eq!(o[5], 4.0, "full battery is level 4");
    let mut levels = vec![];
    for t in 1..=8 {
        let s = e.step(RIGHT).unwrap();
        levels.push(s.obs[5]);
        assert_eq!(
            s.labels.contains(4),
            t == 8,
            "battery_empty exactly when it runs flat"
        );
        assert!(!s.terminated);
    }
    assert_eq!(levels, [4.0, 3.0, 3.0, 2.0, 2.0, 1.0, 1.0, 0.0]);
    let mut a = env(
        Variant::Source,
        &["source.battery.capacity=8", "source.start_x=[0.0, 0.0]"],
    );
    a.reset(0);
    for _ in 0..8 {
        a.step(RIGHT).unwrap();
    }
    for _ in 0..30 {
        let x = e.step(RIGHT).unwrap();
        let y = a.step(NONE).unwrap();
        assert_eq!(
            bits(&x),
            bits(&y),
            "with an empty battery a push is a no-op"
        );
    }

    // Fail: running flat terminates with rewards.failure.
    let mut f = env(
        Variant::Source,
        &[
            "source.battery.capacity=3",
            "source.battery.on_empty=fail",
            "rewards.failure=-5",
        ],
    );
    f.reset(0);
    f.step(NONE).unwrap();
    f.step(LEFT).unwrap();
    f.step(LEFT).unwrap();
    let s = f.step(LEFT).unwrap();
    assert!(s.terminated && !s.truncated);
    assert_eq!(s.reward, -0.1 - 5.0);
    assert!(s.labels.contains(4));

    // The power cell refills: a momentum run with a small battery still delivers
    // only because the cell tops it up.
    let mut e = env(Variant::Source, &["source.battery.initial=0.1"]);
    let steps = episode(&mut e, 0, |o, _| momentum(o));
    let cell = steps.iter().position(|s| s.labels.contains(0)).unwrap();
    assert_eq!(
        steps[cell].obs[5], 4.0,
        "collecting the power cell refills the battery"
    );
    assert!(steps[..cell].iter().any(|s| s.obs[5] < 4.0));
}

#[test]
fn physics_overrides_change_the_world() {
    let base = episode(&mut env(Variant::Target, &[]), 3, |o, _| momentum(o));
    let heavy = episode(
        &mut env(Variant::Target, &["target.physics.gravity=12"]),
        3,
        |o, _| momentum(o),
    );
    assert_ne!(bits(&base[20]), bits(&heavy[20]));
    // Source untouched by a target override.
    let a = episode(&mut env(Variant::Source, &[]), 3, |o, _| momentum(o));
    let b = episode(
        &mut env(Variant::Source, &["target.physics.gravity=12"]),
        3,
        |o, _| momentum(o),
    );
    assert_eq!(bits(&a[20]), bits(&b[20]));
}

#[test]
fn rejects_bad_physics_values_with_key_and_range() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "target.physics.gravity=-1",
            "target.physics.gravity",
            "(0, 1000]",
        ),
        (
            "target.physics.gravity=0",
            "target.physics.gravity",
            "(0, 1000]",
        ),
        (
            "source.physics.gravity=nan",
            "source.physics.gravity",
            "finite",
        ),
        ("target.physics.dt=0", "target.physics.dt", "(0, 1]"),
        ("target.physics.dt=-0.01", "target.physics.dt", "(0, 1]"),
        (
            "target.physics.mass=0",
            "target.physics.mass",
            "(0, 1000000]",
        ),
        (
            "target.physics.engine_force=-3",
            "target.physics.engine_force",
            "(0, 1000000]",
        ),
        (
            "target.physics.rover_radius=inf",
            "target.physics.rover_radius",
            "finite",
        ),
        (
            "target.physics.friction=-0.1",
            "target.physics.friction",
            "[0, 100]",
        ),
        (
            "target.physics.restitution=1.5",
            "target.physics.restitution",
            "[0, 1]",
        ),
        (
            "target.physics.max_speed=0",
            "target.physics.max_speed",
            "(0, 1000]",
        ),
        (
            "target.physics.substeps=0",
            "target.physics.substeps",
            "[1, 1000]",
        ),
        (
            "target.physics.solver_iterations=0",
            "target.physics.solver_iterations",
            "[1, 100]",
        ),
        (
            "target.physics.linear_damping=-1",
            "target.physics.linear_damping",
            "[0, 1000]",
        ),
        (
            "target.battery.capacity=0",
            "target.battery.capacity",
            "[1, 10000000]",
        ),
        (
            "target.battery.initial=0",
            "target.battery.initial",
            "(0, 1]",
        ),
        (
            "target.battery.on_empty=explode",
            "target.battery.on_empty",
            "coast",
        ),
        (
            "target.terrain.segment_length=0",
            "target.terrain.segment_length",
            "(0, 100000]",
        ),
        (
            "target.terrain.keypoints=[[0.0, 0.0], [0.0, 1.0]]",
            "target.terrain.keypoints[1][0]",
            "strictly increases",
        ),
        (
            "target.terrain.keypoints=[[0.0, 0.0]]",
            "target.terrain.keypoints",
            "at least 2",
        ),
        (
            "target.items.power_cell=50",
            "target.items.power_cell",
            "must be in",
        ),
        ("target.items.radius=0", "target.items.radius", "(0, 100]"),
        ("target.start_x=[0.5, -0.5]", "target.start_x", "upper end"),
        ("target.max_steps=0", "target.max_steps", "[1, 1000000]"),
        ("target.physics.gravty=3", "target.physics", "gravty"),
        (
            "target.discretizer.dims=[{ name = \"x\", bins = 0, low = -7.0, high = 8.0 }]",
            "target.discretizer.dims[0].bins",
            "[1, 100000]",
        ),
    ];
    for (o, key, msg) in cases {
        match config(&[o]) {
            Err(cadent::Error::Config(c)) => {
                assert!(
                    c.key.starts_with(key),
                    "{o}: key `{}` (expected {key}): {c}",
                    c.key
                );
                assert!(
                    c.to_string().contains(msg),
                    "{o}: `{c}` should mention {msg}"
                );
                assert!(c.file.contains("mountain_car_collection"), "{c}");
            }
            Err(other) => panic!("{o}: expected a config error, got {other}"),
            Ok(_) => panic!("{o}: accepted"),
        }
    }
}

#[test]
fn step_contract_errors() {
    let mut e = env(Variant::Source, &[]);
    assert!(matches!(e.step(NONE), Err(cadent::EnvError::NotReset)));
    e.reset(0);
    assert!(matches!(
        e.step(3),
        Err(cadent::EnvError::InvalidAction { .. })
    ));
    let steps = episode(&mut e, 0, |_, _| NONE);
    assert_eq!(steps.len(), e.spec().max_steps);
    assert!(steps.last().unwrap().truncated);
    assert!(matches!(e.step(NONE), Err(cadent::EnvError::EpisodeOver)));
}

#[test]
fn items_rise_in_altitude_and_scene_draws_them() {
    for v in Variant::ALL {
        let e = env(v, &[]);
        let c = e.world().item_centres;
        assert!(
            c[0].1 < c[1].1 && c[1].1 < c[2].1 && c[2].1 < c[3].1,
            "{v}: items at increasing altitude: {c:?}"
        );
        assert!(
            (c[3].1 - e.terrain().y_max - e.params().physics.rover_radius).abs() < 1e-3,
            "{v}: base station on the summit"
        );
        let scene = e.scene();
        assert_eq!(scene.position_dims, (0, 1));
        assert_eq!(scene.polylines.len(), 1);
        for name in LABELS.iter().take(4) {
            assert!(scene.markers.iter().any(|m| m.2 == *name));
        }
    }
}

/// With the built-in budget the teacher (the crate's Q-learning on the
/// product MDP) solves the source task: greedy success >= 0.8.
#[test]
fn teacher_solves_the_source_task_within_budget() {
    use cadent::learn::teacher::{train_teacher, TeacherOptions};
    let cfg = config(&[]).unwrap();
    let t = train_teacher(
        &cfg,
        TeacherOptions {
            seed: cfg.file.teacher.seed,
            episodes: None,
        },
        |_| {},
    )
    .unwrap();
    assert!(
        t.artifact.greedy_success >= 0.8,
        "greedy success {} after {} episodes",
        t.artifact.greedy_success,
        t.artifact.episodes_trained
    );
}
