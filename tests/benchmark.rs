//! `cadent benchmark` (docs/METHODS.md §13): every method on held-out
//! instances of a split, each taught by its paired source instance's
//! teacher; per-instance gains, IQM, probability of improvement and the
//! negative-transfer rate, the same bytes for any thread count.

mod common;

use cadent::env::generate::splits::Split;
use cadent::orchestrate::benchmark::{wilson, BenchmarkReport};
use common::{ok, refused};
use std::path::Path;

const ARGS: &[&str] = &[
    "benchmark",
    "dungeon_quest",
    "--instances",
    "3",
    "--seeds",
    "2",
    "--episodes",
    "30",
    "--method",
    "ad,q_reuse",
    "--out",
    "B",
];

fn bench(dir: &Path, extra: &[&str]) -> (BenchmarkReport, Vec<u8>) {
    common::dungeon_quest_benchmark(dir, ARGS, extra)
}

#[test]
fn every_method_runs_on_held_out_instances_with_their_paired_teachers() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let (r, bytes) = bench(a.path(), &["--threads", "1"]);
    let (_, bytes2) = bench(b.path(), &["--threads", "2"]);
    assert_eq!(
        bytes, bytes2,
        "the report does not depend on the thread count"
    );
    let cfg = cadent::EnvConfig::load("dungeon_quest", &[]).unwrap();
    let test = cfg.instances(Split::Test).unwrap();
    assert_eq!(r.instances, test[..3]);
    assert_eq!(r.split, "test");
    assert_eq!(r.seeds, [0, 1]);
    let names: Vec<&str> = r.methods.iter().map(|m| m.method.name()).collect();
    assert_eq!(names, ["ad", "q_reuse"], "no_transfer is the reference");
    for m in &r.methods {
        assert_eq!(m.per_instance.len(), 3);
        let negative = m
            .per_instance
            .iter()
            .filter(|g| g.gain.interval.as_ref().is_some_and(|i| i.high < 0.0))
            .count();
        assert_eq!(m.negative, negative, "{}", m.method);
        assert_eq!(m.negative_rate, wilson(negative, 3));
        for g in &m.per_instance {
            assert_eq!(g.gain.per_seed.len(), 2);
        }
        let poi = m.poi_reference.as_ref().unwrap();
        assert!((0.0..=1.0).contains(&poi.estimate), "{poi:?}");
        assert!(m.iqm_gain.is_some());
    }
    // q_reuse reads the mapping: the teacher alone is measured per instance.
    let q = r
        .methods
        .iter()
        .find(|m| m.method.name() == "q_reuse")
        .unwrap();
    assert!(q.per_instance.iter().all(|g| g.teacher_alone.is_some()));
    // Every run is on a test instance, with the source instance of the same id.
    let root = a.path().join("B/dungeon_quest/sweep/benchmark-test");
    let mut runs = 0;
    for (path, bytes) in common::tree(&root) {
        let path = path.display().to_string();
        if !path.ends_with(".json") || !path.contains("/seed-") {
            continue;
        }
        let m: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
        let id = m["config"]["target"]["instance"].as_u64().unwrap();
        assert!(test[..3].contains(&id), "{path}");
        assert_eq!(
            m["config"]["source"]["instance"].as_u64(),
            Some(id),
            "{path}"
        );
        assert!(path.starts_with(&format!("instance-{id}/")), "{path}");
        runs += 1;
    }
    assert_eq!(
        runs,
        3 * 3 * 2,
        "instances × methods (with no_transfer) × seeds"
    );
    for f in ["benchmark-test.md", "figures/benchmark-test-gains.svg"] {
        assert!(a.path().join("B/dungeon_quest").join(f).is_file(), "{f}");
    }
}

#[test]
fn bad_splits_and_sizes_are_refused_and_write_nothing() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("o");
    let o = out.to_str().unwrap();
    refused(
        d.path(),
        &[
            "benchmark",
            "dungeon_quest",
            "--split",
            "validation",
            "--out",
            o,
        ],
        &["not held out", "test"],
    );
    refused(
        d.path(),
        &[
            "benchmark",
            "dungeon_quest",
            "--split",
            "test_interpolation",
            "--out",
            o,
        ],
        &["test_interpolation"],
    );
    refused(
        d.path(),
        &[
            "benchmark",
            "dungeon_quest",
            "--instances",
            "100000",
            "--out",
            o,
        ],
        &["--instances 100000", "test"],
    );
    refused(
        d.path(),
        &["benchmark", "--all", "--shard", "1/2", "--out", o],
        &["--shard with --all"],
    );
    refused(
        d.path(),
        &["benchmark", "mountain_car", "--out", o],
        &["no generated instances"],
    );
    assert!(!out.join("dungeon_quest").exists());
}

#[test]
fn merged_shards_give_the_report_of_one_machine() {
    let d = tempfile::tempdir().unwrap();
    let (_, one) = bench(d.path(), &[]);
    for (i, part) in [(1, "p1"), (2, "p2")] {
        let shard = format!("{i}/2");
        let args: Vec<&str> = ARGS
            .iter()
            .copied()
            .map(|a| if a == "B" { part } else { a })
            .chain(["--shard", shard.as_str()])
            .collect();
        ok(d.path(), &args);
        assert!(!d
            .path()
            .join(part)
            .join("dungeon_quest/benchmark-test.json")
            .exists());
    }
    ok(d.path(), &["merge", "--out", "M", "p1", "p2"]);
    let merged = std::fs::read(d.path().join("M/dungeon_quest/benchmark-test.json")).unwrap();
    assert_eq!(merged, one);
}
