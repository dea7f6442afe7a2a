//! Teachers trained on a distribution of source instances
//! (`teacher.instances = "a..b"`, docs/METHODS.md §14): the drawn instance
//! sequence is deterministic and stays in the range, a one-instance range
//! is the `source.instance` teacher value for value, bad ranges are exit 2,
//! and `cadent benchmark --randomized-teacher` writes its comparison
//! section, the same bytes for any thread count and after a sharded merge.

mod common;

use cadent::config::{EnvConfig, IdRange};
use cadent::env::Variant;
use cadent::learn::teacher_instances::{drawn_instances, SharedStates};
use cadent::learn::{train_teacher, TeacherOptions, TrainedTeacher};
use cadent::orchestrate::benchmark::BenchmarkReport;
use common::{ok, refused, tree};
use std::path::Path;

fn load(overrides: &[&str]) -> EnvConfig {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    EnvConfig::load("dungeon_quest", &o).unwrap()
}

fn train(cfg: &EnvConfig, episodes: u64) -> TrainedTeacher {
    let opts = TeacherOptions {
        seed: 5,
        episodes: Some(episodes),
    };
    train_teacher(cfg, opts, |_| {}).unwrap()
}

#[test]
fn the_drawn_instances_are_deterministic_inside_the_range_and_are_the_episodes() {
    let r = IdRange { start: 20, end: 30 };
    let a = drawn_instances(5, r, 2000);
    assert_eq!(a, drawn_instances(5, r, 2000), "same seed, same draws");
    assert_ne!(a, drawn_instances(6, r, 2000), "another seed, other draws");
    assert!(a.iter().all(|id| r.contains(*id)), "inside 20..30");
    for id in 20..30 {
        let n = a.iter().filter(|&&x| x == id).count();
        assert!((140..=260).contains(&n), "instance {id} drawn {n} of 2000");
    }
    // A shorter prefix is the start of the same sequence.
    assert_eq!(drawn_instances(5, r, 50), a[..50]);
    // The teacher's episodes ran on exactly these instances, in this order.
    let cfg = load(&["teacher.instances=20..30", "teacher.eval_every=1000"]);
    let t = train(&cfg, 60);
    let ran: Vec<u64> = t
        .artifact
        .curve
        .iter()
        .map(|c| c.instance.unwrap())
        .collect();
    assert_eq!(ran, a[..60]);
    assert_eq!(t.artifact.instances, Some(r));
    // Its table is over the union of the ten mazes' states: more than one
    // maze's, and instance 20's states read back as their own rows.
    let shared = SharedStates::of(&cfg, r).unwrap();
    let first = cfg.source_instance(20).unwrap();
    let n20 = first.state_space(Variant::Source).unwrap().n_states();
    assert_eq!(t.q.n_states(), shared.n_states());
    assert!(shared.n_states() > n20, "{} states", shared.n_states());
    let on20 = shared.project(&t.q, &first).unwrap();
    assert_eq!(on20.values(), &t.q.values()[..on20.values().len()]);
}

#[test]
fn a_one_instance_range_is_the_teacher_of_that_source_instance() {
    let single = train(&load(&["source.instance=3"]), 400);
    let ranged = train(&load(&["teacher.instances=3..4"]), 400);
    let (a, b) = (&single.artifact, &ranged.artifact);
    assert_eq!(single.q.values(), ranged.q.values(), "the same Q-table");
    assert_eq!(a.knowledge, b.knowledge);
    assert_eq!(a.evaluations, b.evaluations);
    assert_eq!(a.q_sha256, b.q_sha256);
    assert!(b.curve.iter().all(|c| c.instance == Some(3)));
    let strip = |c: &[cadent::learn::teacher::CurvePoint]| {
        c.iter()
            .map(|p| (p.episode, p.ret.to_bits(), p.steps, p.success))
            .collect::<Vec<_>>()
    };
    assert_eq!(strip(&a.curve), strip(&b.curve));
    assert_ne!(a.teacher_hash, b.teacher_hash, "the key is in the hash");
    // Without the key, nothing about the file's serialization changes.
    let teacher = serde_json::to_value(load(&[]).file.teacher).unwrap();
    assert!(teacher.get("instances").is_none(), "{teacher}");
    let artifact = serde_json::to_value(a).unwrap();
    assert!(artifact.get("instances").is_none());
    assert!(artifact["curve"][0].get("instance").is_none());
}

#[test]
fn bad_ranges_and_worlds_without_one_table_are_refused_and_write_nothing() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("o");
    let o = out.to_str().unwrap();
    let run = |env: &str, range: &str| {
        vec![
            "run".to_string(),
            env.to_string(),
            "--set".into(),
            format!("teacher.instances={range}"),
            "--method".into(),
            "cadent".into(),
            "--episodes".into(),
            "5".into(),
            "--out".into(),
            o.to_string(),
        ]
    };
    refused(
        d.path(),
        &run("dungeon_quest", "490..510"),
        &[
            "teacher.instances",
            "490..510",
            "instances.train = \"0..500\"",
        ],
    );
    refused(
        d.path(),
        &run("dungeon_quest", "5-9"),
        &[
            "teacher.instances",
            "`5-9` is not an id range",
            "START..END",
        ],
    );
    refused(
        d.path(),
        &run("dungeon_quest", "9..9"),
        &["teacher.instances", "empty"],
    );
    refused(
        d.path(),
        &run("mountain_car", "0..5"),
        &["teacher.instances", "mountain_car has no generator"],
    );
    refused(
        d.path(),
        &run("mountain_car_collection", "0..3"),
        &[
            "teacher.instances",
            "source instance 1's tabular state",
            "x in [",
        ],
    );
    let bench = |extra: &[&str]| {
        let mut a = vec!["benchmark", "dungeon_quest", "--out", o];
        a.extend(extra);
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    refused(
        d.path(),
        &bench(&["--randomized-teacher", "600..610"]),
        &["teacher.instances", "600..610", "training split"],
    );
    refused(
        d.path(),
        &bench(&["--randomized-teacher", "7"]),
        &["--randomized-teacher", "not an id range"],
    );
    refused(
        d.path(),
        &bench(&["--randomized-teacher", "0..5", "--method", "crm"]),
        &["reads a teacher"],
    );
    refused(
        d.path(),
        &bench(&[
            "--randomized-teacher",
            "0..5",
            "--set",
            "teacher.instances=0..9",
        ]),
        &["single-source teachers"],
    );
    assert!(tree(&out).is_empty(), "a refused command writes nothing");
}

const ARGS: &[&str] = &[
    "benchmark",
    "dungeon_quest",
    "--instances",
    "2",
    "--seeds",
    "2",
    "--episodes",
    "30",
    "--teacher-episodes",
    "300",
    "--method",
    "ad,q_reuse,crm",
    "--randomized-teacher",
    "0..6",
    "--out",
    "B",
];

fn bench(dir: &Path, extra: &[&str]) -> (BenchmarkReport, Vec<u8>) {
    common::dungeon_quest_benchmark(dir, ARGS, extra)
}

#[test]
fn the_benchmark_arm_compares_both_teachers_whatever_the_thread_count() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let (r, bytes) = bench(a.path(), &["--threads", "1"]);
    let (_, bytes2) = bench(b.path(), &["--threads", "2"]);
    assert_eq!(
        bytes, bytes2,
        "the report does not depend on the thread count"
    );
    let c = r
        .randomized_teacher
        .as_ref()
        .expect("the comparison section");
    assert_eq!(c.instances, IdRange { start: 0, end: 6 });
    assert_eq!(c.study, "benchmark-test-randomized");
    let names: Vec<&str> = c.methods.iter().map(|m| m.method.name()).collect();
    assert_eq!(names, ["ad", "q_reuse"], "crm reads no teacher");
    for m in &c.methods {
        assert_eq!(m.per_instance.len(), 2);
        assert!(m.iqm_single.is_some() && m.iqm_randomized.is_some());
        let d = m.iqm_difference.as_ref().unwrap();
        assert!(d.low <= d.estimate && d.estimate <= d.high, "{d:?}");
        let p = m.poi.as_ref().unwrap();
        assert!((0.0..=1.0).contains(&p.estimate), "{p:?}");
        for g in &m.per_instance {
            assert_eq!(g.difference.per_seed.len(), 2);
        }
    }
    // q_reuse reads the mapping: both teachers alone on both instances.
    assert_eq!(c.teacher_alone.len(), 2);
    assert!(c
        .teacher_alone
        .iter()
        .all(|t| t.single.is_some() && t.randomized.is_some()));
    let md = std::fs::read_to_string(a.path().join("B/dungeon_quest/benchmark-test.md")).unwrap();
    assert!(
        md.contains("Randomized teacher: `teacher.instances = \"0..6\"`"),
        "{md}"
    );
    assert!(md.contains("P(randomized > single)"));
    // The arm's runs: its methods and no_transfer on the same (instance,
    // seed) pairs, with teacher.instances set; one teacher for all of them.
    let root = a
        .path()
        .join("B/dungeon_quest/sweep/benchmark-test-randomized");
    let mut teachers = std::collections::BTreeSet::new();
    let mut runs = 0;
    for (path, bytes) in tree(&root) {
        let path = path.display().to_string();
        if !path.ends_with(".json") || !path.contains("/seed-") {
            continue;
        }
        let m: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
        assert_eq!(m["config"]["teacher"]["instances"], "0..6", "{path}");
        if let Some(h) = m["teacher"]["teacher_hash"].as_str() {
            teachers.insert(h.to_string());
        }
        runs += 1;
    }
    assert_eq!(
        runs,
        2 * 3 * 2,
        "instances × (ad, q_reuse, no_transfer) × seeds"
    );
    assert_eq!(teachers.len(), 1, "one randomized teacher");
    // no_transfer reads no teacher: the same runs in both arms.
    for id in [600, 601] {
        for s in [0, 1] {
            let csv = |study: &str| {
                std::fs::read(a.path().join(format!(
                    "B/dungeon_quest/sweep/{study}/instance-{id}/dungeon_quest/no_transfer/seed-{s}.csv"
                )))
                .unwrap()
            };
            assert_eq!(csv("benchmark-test"), csv("benchmark-test-randomized"));
        }
    }
    // A rerun reuses everything and writes the same report.
    let (_, again) = bench(a.path(), &[]);
    assert_eq!(again, bytes);
    // Shards merged give the report of one machine.
    let d = b.path();
    for (i, part) in [(1, "p1"), (2, "p2")] {
        let shard = format!("{i}/2");
        let args: Vec<&str> = ARGS
            .iter()
            .copied()
            .map(|a| if a == "B" { part } else { a })
            .chain(["--shard", shard.as_str()])
            .collect();
        ok(d, &args);
        assert!(!d
            .join(part)
            .join("dungeon_quest/benchmark-test.json")
            .exists());
    }
    ok(d, &["merge", "--out", "M", "p1", "p2"]);
    let merged = std::fs::read(d.join("M/dungeon_quest/benchmark-test.json")).unwrap();
    assert_eq!(merged, bytes);
}
