//! Runs that share one rapier world (issue 21): every run's files are the
//! bytes a world of its own gives, whatever the batch, its neighbours, the
//! thread count; one world per run (`batch = 1`) is the reference path.
//! Both physics worlds: Mountain Car Collection (rovers) and Warehouse
//! Robotics (robots).

use cadent::env::lockstep::{FallbackCounts, Lockstep, SlotStep};
use cadent::env::mountain_car_collection::lockstep::Rovers;
use cadent::env::mountain_car_collection::{self, MountainCarCollection};
use cadent::env::warehouse_robotics::lockstep::Robots;
use cadent::env::warehouse_robotics::{self, WarehouseRobotics};
use cadent::orchestrate::runner::{self, RunRequest, TeacherRequest};
use cadent::store::Layout;
use cadent::{Env, EnvConfig, Method, Variant};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::path::Path;

fn config(overrides: &[&str]) -> EnvConfig {
    load("mountain_car_collection", overrides)
}

fn load(env: &str, overrides: &[&str]) -> EnvConfig {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    EnvConfig::load(env, &o).unwrap()
}

fn warehouse_params(cfg: &EnvConfig, v: Variant) -> warehouse_robotics::Params {
    warehouse_robotics::parse(&cfg.context()).unwrap().take(v)
}

fn target_params(cfg: &EnvConfig) -> mountain_car_collection::Params {
    mountain_car_collection::parse(&cfg.context())
        .unwrap()
        .take(Variant::Target)
}

/// Every file under `dir` (path → bytes), manifests without their wall time.
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
                continue;
            }
            let mut bytes = std::fs::read(&p).unwrap();
            let name = p.strip_prefix(root).unwrap().display().to_string();
            if name.ends_with(".json") && !name.ends_with("teacher.json") {
                let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                if let Some(o) = v.as_object_mut() {
                    o.remove("wall_time_s");
                }
                bytes = serde_json::to_vec(&v).unwrap();
            }
            out.insert(name, bytes);
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// Runs every method × 2 seeds of `cfg` (a teacher of `teacher_episodes`)
/// with one world per run, then with each `(batch, threads)`: the same
/// files, byte for byte. Returns the reference run's episode lengths.
fn batched_runs_match(
    cfg: &EnvConfig,
    methods: &[Method],
    teacher_episodes: u64,
    batches: &[(usize, usize)],
) -> std::collections::BTreeSet<String> {
    let teacher_dir = tempfile::tempdir().unwrap();
    let teacher = runner::obtain_teacher(
        cfg,
        &Layout::new(teacher_dir.path()),
        TeacherRequest {
            episodes: Some(teacher_episodes),
            ..Default::default()
        },
        true,
    )
    .unwrap();
    let run = |batch: usize, threads: usize| {
        let dir = tempfile::tempdir().unwrap();
        let req = RunRequest {
            methods: methods.to_vec(),
            seeds: vec![0, 1],
            threads: Some(threads),
            quiet: true,
            batch: Some(batch),
            ..Default::default()
        };
        let reports =
            runner::run_methods(cfg, &Layout::new(dir.path()), Some(&teacher), &req).unwrap();
        assert_eq!(reports.len(), 2 * methods.len());
        tree(dir.path())
    };
    let reference = run(1, 1);
    let csvs = reference.keys().filter(|k| k.ends_with(".csv")).count();
    let per_run = if cfg.file.learning.eval_every > 0 {
        2
    } else {
        1
    };
    assert_eq!(csvs, per_run * 2 * methods.len(), "run and eval CSVs");
    for &(batch, threads) in batches {
        let got = run(batch, threads);
        assert_eq!(
            got.keys().collect::<Vec<_>>(),
            reference.keys().collect::<Vec<_>>()
        );
        for (k, v) in &reference {
            assert!(
                got[k] == *v,
                "{}: batch {batch}, {threads} threads: {k} differs from a world per run",
                cfg.name()
            );
        }
    }
    reference
        .iter()
        .filter(|(k, _)| k.ends_with(".csv") && !k.ends_with(".eval.csv"))
        .flat_map(|(_, v)| std::str::from_utf8(v).unwrap().lines().skip(1))
        .map(|row| row.split(',').nth(2).unwrap().to_string())
        .collect()
}

/// Every method × 2 seeds × 30 episodes on Mountain Car Collection, one
/// world per run, then batched by 4 (the last batch short), by all 36 runs
/// at once and on two threads: the same files, byte for byte. The runs'
/// episodes end at different steps (random starts, 18 learners, a battery
/// that fails the episode when it runs out).
#[test]
fn batched_runs_write_the_files_of_a_world_per_run() {
    // A small battery that fails the episode when empty: episodes end at
    // every length, and at different steps in neighbouring runs.
    let cfg = config(&[
        "learning.episodes=30",
        "target.battery.capacity=60",
        "target.battery.on_empty=\"fail\"",
    ]);
    let steps = batched_runs_match(&cfg, Method::ALL, 20, &[(4, 1), (36, 1), (5, 2)]);
    // The runs' episodes do not end together.
    assert!(steps.len() > 20, "episode lengths {steps:?}");
}

/// Runs whose configurations differ only in their transfer tables (two
/// trials of a search) share a world, and each learns with its own table:
/// the files are those of a world per run.
#[test]
fn trials_with_other_transfer_tables_share_a_world_and_keep_their_bytes() {
    use std::sync::Arc;
    let a = config(&["learning.episodes=25"]);
    let b = config(&[
        "learning.episodes=25",
        "transfer.cadent.lambda_ad=0.9",
        "transfer.q_reuse.beta=0.5",
    ]);
    assert_ne!(a.hash(), b.hash());
    assert_eq!(a.world_hash(), b.world_hash());
    let teacher_dir = tempfile::tempdir().unwrap();
    let teacher = runner::obtain_teacher(
        &a,
        &Layout::new(teacher_dir.path()),
        TeacherRequest {
            episodes: Some(20),
            ..Default::default()
        },
        true,
    )
    .unwrap();
    let methods = [Method::NoTransfer, Method::Cadent, Method::QReuse];
    let run = |batch: usize| {
        let dir = tempfile::tempdir().unwrap();
        let mut jobs = Vec::new();
        for (cfg, sub) in [(&a, "a"), (&b, "b")] {
            let layout = Layout::new(dir.path().join(sub));
            jobs.extend(
                runner::plan(
                    &Arc::new(cfg.clone()),
                    &layout,
                    Some(&teacher),
                    &methods,
                    &[0, 1],
                    false,
                )
                .unwrap(),
            );
        }
        let req = RunRequest {
            threads: Some(1),
            quiet: true,
            batch: Some(batch),
            ..Default::default()
        };
        let refs: Vec<&runner::Job> = jobs.iter().collect();
        let units = cadent::orchestrate::batch::units(&refs, &req);
        runner::execute(&jobs, &req).unwrap();
        (tree(dir.path()), units.iter().map(Vec::len).max().unwrap())
    };
    let (reference, one) = run(1);
    assert_eq!(one, 1);
    let (got, largest) = run(16);
    assert_eq!(largest, 12, "both trials' runs in one world");
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        reference.keys().collect::<Vec<_>>()
    );
    for (k, v) in &reference {
        assert!(got[k] == *v, "{k} differs from a world per run");
    }
    // The tables did reach the learners: the trials' cadent runs differ.
    let csv = |t: &BTreeMap<String, Vec<u8>>, sub: &str| {
        t.iter()
            .find(|(k, _)| k.starts_with(sub) && k.ends_with("cadent/seed-0.csv"))
            .map(|(_, v)| v.clone())
            .unwrap()
    };
    assert_ne!(csv(&got, "a/"), csv(&got, "b/"));
}

/// Drives `slots` rovers with random actions for `steps` control steps,
/// each slot's episodes cut at random lengths (or ended by the world), and
/// checks every step against the same episode in a single-rover
/// environment. Returns the world's fallback counts.
/// Every method × 2 seeds × 100 episodes on the built-in warehouse, one
/// world per run, then batched by 3 (the last batch short), by 16 and by 5
/// on two threads: the same files, byte for byte. A small battery ends
/// episodes at many lengths (the robot fails when it runs flat), so
/// neighbouring runs reset at different steps.
#[test]
fn batched_warehouse_runs_write_the_files_of_a_world_per_run() {
    let cfg = load(
        "warehouse_robotics",
        &[
            "learning.episodes=100",
            "learning.eval_every=50",
            "target.battery.initial=0.2",
        ],
    );
    let steps = batched_runs_match(&cfg, Method::ALL, 20, &[(3, 1), (16, 1), (5, 2)]);
    assert!(steps.len() > 20, "episode lengths {steps:?}");
}

/// A generated warehouse (`target.instance`): other map, other physics;
/// a few methods, batched by 4 against a world per run.
#[test]
fn batched_runs_on_a_generated_warehouse_match() {
    let cfg = load(
        "warehouse_robotics",
        &[
            "learning.episodes=60",
            "learning.eval_every=0",
            "target.battery.initial=0.3",
        ],
    )
    .with_instances(None, Some(3))
    .unwrap();
    let methods = [
        Method::ALL[0],
        Method::ALL[1],
        Method::ALL[Method::ALL.len() - 1],
    ];
    let steps = batched_runs_match(&cfg, &methods, 10, &[(4, 1)]);
    assert!(steps.len() > 5, "episode lengths {steps:?}");
}

/// Drives every slot of `world` with random actions for `steps` control
/// steps, each slot's episodes cut at random lengths (or ended by the
/// world), and checks every step against the same episode in `refs[k]`, a
/// single-body environment. Returns the world's fallback counts.
fn lockstep_matches_single(
    world: &mut dyn Lockstep,
    mut refs: Vec<Box<dyn Env>>,
    steps: usize,
    seed: u64,
) -> FallbackCounts {
    let slots = refs.len();
    assert_eq!(world.slots(), slots);
    let n_actions = world.spec().actions.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut episode_seed: Vec<Option<u64>> = (0..slots).map(|k| Some(k as u64 * 1000)).collect();
    let mut running = vec![false; slots];
    let mut out: Vec<Option<SlotStep>> = (0..slots).map(|_| None).collect();
    let mut episodes = 0;
    for _ in 0..steps {
        let mut actions = vec![None; slots];
        for k in 0..slots {
            if let Some(s) = episode_seed[k] {
                if let Some(i) = world.reset(k, s).unwrap() {
                    assert_eq!(i, refs[k].reset_indexed(s).unwrap(), "slot {k}: start");
                    running[k] = true;
                    episode_seed[k] = None;
                }
            }
            if running[k] {
                let a = rng.random_range(0..n_actions);
                world.act(k, a).unwrap();
                actions[k] = Some(a);
            }
        }
        world.step(&mut out);
        for k in 0..slots {
            let Some(a) = actions[k] else {
                assert!(out[k].is_none());
                continue;
            };
            let got = out[k].take().expect("a slot with an action steps").unwrap();
            let want = refs[k].step_indexed(a).unwrap();
            assert_eq!(
                (
                    got.state,
                    got.reward.to_bits(),
                    got.terminated,
                    got.truncated
                ),
                (
                    want.state,
                    want.reward.to_bits(),
                    want.terminated,
                    want.truncated
                ),
                "slot {k}"
            );
            assert_eq!(got.labels.as_slice(), want.labels.as_slice(), "slot {k}");
            // Episodes also end early, at random: the other slots go on.
            if got.terminated || got.truncated || rng.random_range(0..150) == 0 {
                running[k] = false;
                episodes += 1;
                episode_seed[k] = Some(rng.random());
                if !(got.terminated || got.truncated) {
                    world.release(k);
                }
            }
        }
    }
    assert!(episodes > slots, "{episodes} episodes");
    world.fallbacks()
}

fn rover_refs(p: &mountain_car_collection::Params, n: usize) -> Vec<Box<dyn Env>> {
    (0..n)
        .map(|_| Box::new(MountainCarCollection::new(p.clone())) as Box<dyn Env>)
        .collect()
}

fn robot_refs(p: &warehouse_robotics::Params, n: usize) -> Vec<Box<dyn Env>> {
    (0..n)
        .map(|_| Box::new(WarehouseRobotics::new(p.clone())) as Box<dyn Env>)
        .collect()
}

/// 12 rovers in one world, episodes of random lengths: every step is the
/// single-rover environment's, and all of them came from the shared world.
#[test]
fn shared_rovers_step_as_single_rovers() {
    let p = target_params(&config(&[]));
    let mut world = Rovers::new(p.clone(), 12);
    let counts = lockstep_matches_single(&mut world, rover_refs(&p, 12), 2500, 3);
    assert_eq!(counts.total(), 0, "{counts:?}");
    assert_eq!(counts.own_world_steps, 0);
    assert!(counts.shared_steps > 12 * 2000, "{counts:?}");
}

/// With the fallback forced at a rover's first contact, every episode is
/// replayed in the slot's own world and finished there, with the same
/// steps.
#[test]
fn fallback_to_an_own_world_gives_the_same_steps() {
    let p = target_params(&config(&[]));
    let mut world = Rovers::with_fallback_at(p.clone(), 5, 1);
    let counts = lockstep_matches_single(&mut world, rover_refs(&p, 5), 800, 4);
    assert!(counts.overflow_manifolds > 5, "{counts:?}");
    assert!(counts.own_world_steps > 5 * 600, "{counts:?}");
}

/// Runs that finish at different times leave the batch one by one; a
/// released slot's body leaves the world and the others are unaffected
/// (the reference run above covers whole runs; this covers `release`).
#[test]
fn a_released_slot_frees_its_body() {
    let p = target_params(&config(&[]));
    let mut world = Rovers::new(p, 3);
    for k in 0..3 {
        assert!(world.reset(k, k as u64).unwrap().is_some());
    }
    let bodies = |w: &Rovers| w.physics().bodies.len();
    let before = bodies(&world);
    world.release(1);
    for k in [0, 2] {
        world.act(k, 2).unwrap();
    }
    let mut out: Vec<Option<SlotStep>> = (0..3).map(|_| None).collect();
    world.step(&mut out);
    assert!(out[1].is_none());
    assert_eq!(bodies(&world), before - 1);
    assert!(matches!(
        world.act(1, 0),
        Err(cadent::EnvError::NotReset | cadent::EnvError::EpisodeOver)
    ));
}

/// 12 robots in one world on the target warehouse, episodes of random
/// lengths under random actions: every step is the single-robot
/// environment's; nearly all of them come from the shared world.
#[test]
fn shared_robots_step_as_single_robots() {
    let p = warehouse_params(&load("warehouse_robotics", &[]), Variant::Target);
    let mut world = Robots::new(p.clone(), 12);
    let counts = lockstep_matches_single(&mut world, robot_refs(&p, 12), 2500, 5);
    eprintln!("target: {counts:?}");
    assert!(counts.shared_steps > 12 * 2000, "{counts:?}");
}

/// The same on the source warehouse, whose robot is fast enough for
/// continuous collision detection to act (and on a generated instance):
/// the CCD fallback keeps every step exact.
#[test]
fn shared_robots_step_as_single_robots_with_ccd() {
    let cfg = load("warehouse_robotics", &[]);
    for p in [
        warehouse_params(&cfg, Variant::Source),
        warehouse_params(&cfg.with_instances(None, Some(3)).unwrap(), Variant::Target),
    ] {
        let mut world = Robots::new(p.clone(), 8);
        let counts = lockstep_matches_single(&mut world, robot_refs(&p, 8), 1500, 6);
        eprintln!("{} {:?}: {counts:?}", p.map_name, p.variant);
        assert!(counts.shared_steps > 8 * 1000, "{counts:?}");
    }
}

/// With the fallback forced at a robot's first contact, episodes are
/// replayed in the slot's own world and finished there, with the same
/// steps.
#[test]
fn robot_fallback_to_an_own_world_gives_the_same_steps() {
    let p = warehouse_params(&load("warehouse_robotics", &[]), Variant::Target);
    let mut world = Robots::with_fallback_at(p.clone(), 5, 1);
    let counts = lockstep_matches_single(&mut world, robot_refs(&p, 5), 800, 7);
    assert!(counts.new_contacts > 5, "{counts:?}");
    assert!(counts.own_world_steps > 5 * 300, "{counts:?}");
}

/// A slot whose episode misses a control step of the shared world goes on
/// in its own world, from the same actions.
#[test]
fn a_skipped_step_falls_back() {
    let p = warehouse_params(&load("warehouse_robotics", &[]), Variant::Target);
    let mut world = Robots::new(p.clone(), 2);
    let mut refs = robot_refs(&p, 2);
    let mut out: Vec<Option<SlotStep>> = (0..2).map(|_| None).collect();
    for (k, r) in refs.iter_mut().enumerate() {
        let s = world
            .reset(k, k as u64)
            .unwrap()
            .expect("a ready slot starts");
        assert_eq!(s, r.reset_indexed(k as u64).unwrap());
    }
    for t in 0..40 {
        let a = [t % 5, (t * 3 + 1) % 5];
        // Slot 1 sits out steps 10 to 14.
        let acting: Vec<usize> = (0..2)
            .filter(|&k| k == 0 || !(10..15).contains(&t))
            .collect();
        for &k in &acting {
            world.act(k, a[k]).unwrap();
        }
        world.step(&mut out);
        for &k in &acting {
            let got = out[k].take().unwrap().unwrap();
            let want = refs[k].step_indexed(a[k]).unwrap();
            assert_eq!(
                (got.state, got.reward.to_bits()),
                (want.state, want.reward.to_bits())
            );
        }
    }
    assert_eq!(world.fallbacks().skipped, 1);
}
