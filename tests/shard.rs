//! `--shard I/N` and `cadent merge`: three shards joined give the bytes one
//! machine writes (CSVs, manifests apart from wall time, summary.md,
//! summary.json, tune.json, sweep JSON), and conflicting shards are refused
//! naming both files.

mod common;

use common::ok;
use std::collections::BTreeMap;
use std::path::Path;

/// Files that must be identical, with their content (manifests and teacher
/// artifacts without wall time; figures and layout pictures left out).
fn compared(dir: &Path) -> BTreeMap<String, String> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeMap<String, String>) {
        for e in std::fs::read_dir(d).unwrap().flatten() {
            let p = e.path();
            let name = p.file_name().unwrap().to_str().unwrap().to_string();
            if p.is_dir() {
                // The merged tree also keeps the parts' records.
                if name != "figures" && name != "parts" {
                    walk(root, &p, out);
                }
                continue;
            }
            let keep = name.ends_with(".csv") || name.ends_with(".json") || name.ends_with(".md");
            if !keep {
                continue;
            }
            let text = std::fs::read_to_string(&p).unwrap();
            let text: Vec<&str> = text
                .lines()
                .filter(|l| !l.contains("\"wall_time_s\""))
                .collect();
            out.insert(
                p.strip_prefix(root).unwrap().display().to_string(),
                text.join("\n"),
            );
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

fn assert_same(a: &Path, b: &Path) {
    let (x, y) = (compared(a), compared(b));
    let kx: Vec<&String> = x.keys().collect();
    let ky: Vec<&String> = y.keys().collect();
    assert_eq!(kx, ky, "the same files");
    for (k, v) in &x {
        assert!(v == &y[k], "{k} differs");
    }
}

fn sharded(dir: &Path, args: &[&str], name: &str) -> Vec<String> {
    (1..=3)
        .map(|i| {
            let out = format!("{name}-{i}");
            let shard = format!("{i}/3");
            let mut a: Vec<&str> = args.to_vec();
            a.extend(["--shard", &shard, "--out", &out]);
            let stdout = ok(dir, &a).stdout;
            assert!(stdout.contains("cadent merge"), "{stdout}");
            out
        })
        .collect()
}

#[test]
fn three_merged_shards_equal_one_experiment() {
    let d = tempfile::tempdir().unwrap();
    let args = [
        "experiment",
        "dungeon_quest",
        "blind_craftsman",
        "--seeds",
        "2",
        "--episodes",
        "20",
    ];
    let mut one = args.to_vec();
    one.extend(["--out", "one"]);
    ok(d.path(), &one);
    let parts = sharded(d.path(), &args, "part");
    // Every part ran a third of the runs, none twice.
    let runs = |dir: &str| {
        compared(&d.path().join(dir))
            .keys()
            .filter(|k| k.ends_with(".csv"))
            .count()
    };
    assert_eq!(
        parts.iter().map(|p| runs(p)).sum::<usize>(),
        runs("one"),
        "the parts partition the runs"
    );
    assert!(
        !d.path().join("part-1/summary.md").exists(),
        "a part writes no report"
    );
    let mut merge = vec!["merge", "--out", "merged"];
    merge.extend(parts.iter().map(String::as_str));
    ok(d.path(), &merge);
    assert_same(&d.path().join("one"), &d.path().join("merged"));
    // Merging again (into the merged tree itself) changes nothing.
    ok(d.path(), &merge);
    assert_same(&d.path().join("one"), &d.path().join("merged"));
}

#[test]
fn merged_shards_of_a_search_and_a_sweep_equal_one_machine() {
    let d = tempfile::tempdir().unwrap();
    let tune = [
        "tune",
        "dungeon_quest",
        "--trials",
        "3",
        "--seeds",
        "2",
        "--episodes",
        "15",
    ];
    let sweep = [
        "sweep",
        "dungeon_quest",
        "--param",
        "target.slip",
        "--values",
        "0,0.1",
        "--method",
        "ad",
        "--seeds",
        "2",
        "--episodes",
        "15",
    ];
    for (args, name) in [(&tune[..], "t"), (&sweep[..], "s")] {
        let one = format!("{name}-one");
        let mut a = args.to_vec();
        a.extend(["--out", &one]);
        ok(d.path(), &a);
        let parts = sharded(d.path(), args, name);
        let merged = format!("{name}-merged");
        let mut m = vec!["merge", "--out", merged.as_str()];
        m.extend(parts.iter().map(String::as_str));
        ok(d.path(), &m);
        assert_same(&d.path().join(&one), &d.path().join(&merged));
    }
}

#[test]
fn conflicting_shards_are_refused_naming_both_files() {
    let d = tempfile::tempdir().unwrap();
    let run = |out: &str, extra: &[&str]| {
        let mut a = vec![
            "run",
            "dungeon_quest",
            "--method",
            "no_transfer",
            "--seeds",
            "1",
            "--episodes",
            "10",
            "--out",
            out,
        ];
        a.extend(extra);
        ok(d.path(), &a);
    };
    run("a", &[]);
    run("b", &["--set", "learning.alpha=0.3"]);
    let e = common::refused(d.path(), &["merge", "--out", "m", "a", "b"], &[]).stderr;
    let f = "dungeon_quest/no_transfer/seed-0.json";
    assert!(
        e.contains(&format!("a/{f}")) && e.contains(&format!("b/{f}")),
        "{e}"
    );
    assert!(!d.path().join("m").exists(), "nothing written");
    // A tampered CSV of the same run is refused too.
    run("c", &[]);
    let csv = d.path().join("c/dungeon_quest/no_transfer/seed-0.csv");
    let text = std::fs::read_to_string(&csv)
        .unwrap()
        .replacen(",0,", ",1,", 1);
    std::fs::write(&csv, text).unwrap();
    common::refused(
        d.path(),
        &["merge", "--out", "m", "a", "c"],
        &["does not match its manifest", "c/dungeon_quest"],
    );
    assert!(!d.path().join("m").exists(), "nothing written");
    // A directory with no part record (and nothing to merge) is bad input
    // naming that directory, not the output's.
    std::fs::create_dir_all(d.path().join("empty/sub")).unwrap();
    let e = common::refused(
        d.path(),
        &["merge", "--out", "m", "empty"],
        &["empty holds no part record"],
    )
    .stderr;
    assert!(!e.contains("listing m"), "{e}");
    assert!(!d.path().join("m").exists(), "nothing written");
    // Bad --shard values are input errors.
    for bad in ["0/3", "4/3", "x"] {
        common::refused(
            d.path(),
            &["run", "dungeon_quest", "--shard", bad, "--out", "z"],
            &["--shard"],
        );
    }
}

/// `run dungeon_quest --method no_transfer,ad --seeds 4 --episodes 20` in
/// two parts, with extra options for the second.
fn two_parts(d: &Path, second: &[&str]) {
    for (i, extra) in [(1, &[][..]), (2, second)] {
        let out = format!("p{i}");
        let shard = format!("{i}/2");
        let mut a = vec![
            "run",
            "dungeon_quest",
            "--method",
            "no_transfer,ad",
            "--seeds",
            "4",
            "--episodes",
            "20",
            "--shard",
            &shard,
            "--out",
            &out,
        ];
        a.extend(extra);
        ok(d, &a);
    }
}

/// A merge into `m` refused naming `what`, with nothing written.
fn refused(d: &Path, args: &[&str], what: &[&str]) {
    common::refused(d, args, what);
    assert!(!d.join("m").exists(), "{args:?}: nothing written");
}

#[test]
fn parts_with_different_plans_are_refused_naming_the_key() {
    let d = tempfile::tempdir().unwrap();
    two_parts(d.path(), &["--set", "transfer.ad.lambda_ad=0.5"]);
    refused(
        d.path(),
        &["merge", "--out", "m", "p1", "p2"],
        &[
            "p1/parts/part-1-of-2.json",
            "p2/parts/part-2-of-2.json",
            "transfer.ad.lambda_ad",
            "different plans",
        ],
    );
}

#[test]
fn a_missing_unfinished_or_doubly_claimed_part_is_refused() {
    let d = tempfile::tempdir().unwrap();
    two_parts(d.path(), &[]);
    refused(
        d.path(),
        &["merge", "--out", "m", "p1"],
        &["part 2 of 2 is missing", "--allow-partial"],
    );
    // With --allow-partial the parts at hand are merged.
    ok(
        d.path(),
        &["merge", "--out", "partial", "p1", "--allow-partial"],
    );
    assert!(d.path().join("partial/summary.md").is_file());
    // Another part 1 (here: the same command with another --out) claims shard 1/2 again.
    ok(
        d.path(),
        &[
            "run",
            "dungeon_quest",
            "--method",
            "no_transfer,ad",
            "--seeds",
            "4",
            "--episodes",
            "20",
            "--shard",
            "1/2",
            "--out",
            "q1",
        ],
    );
    refused(
        d.path(),
        &["merge", "--out", "m", "p1", "p2", "q1"],
        &["both claim shard 1/2", "p1/parts", "q1/parts"],
    );
    // A part whose run lost its manifest is unfinished.
    let gone = d.path().join("p2/dungeon_quest/ad/seed-1.json");
    std::fs::remove_file(&gone).unwrap();
    refused(
        d.path(),
        &["merge", "--out", "m", "p1", "p2"],
        &["part 2/2", "unfinished", "ad/seed-1.json"],
    );
}

#[test]
fn unreadable_parts_are_errors_naming_the_file() {
    let d = tempfile::tempdir().unwrap();
    two_parts(d.path(), &[]);
    let m = d.path().join("p2/dungeon_quest/ad/seed-1.json");
    std::fs::write(&m, "{ not json").unwrap();
    refused(
        d.path(),
        &["merge", "--out", "m", "p1", "p2"],
        &["p2/dungeon_quest/ad/seed-1.json", "not a run manifest"],
    );
    let rec = d.path().join("p2/parts/part-2-of-2.json");
    std::fs::write(&rec, "[]").unwrap();
    refused(
        d.path(),
        &["merge", "--out", "m", "p1", "p2"],
        &["p2/parts/part-2-of-2.json", "not a part record"],
    );
}

#[test]
fn merged_experiment_parts_hold_the_layout_pictures() {
    let d = tempfile::tempdir().unwrap();
    let args = [
        "experiment",
        "dungeon_quest",
        "--seeds",
        "1",
        "--episodes",
        "10",
        "--no-ablation",
    ];
    let parts = sharded(d.path(), &args, "e");
    let mut merge = vec!["merge", "--out", "merged"];
    merge.extend(parts.iter().map(String::as_str));
    ok(d.path(), &merge);
    let figs = d.path().join("merged/dungeon_quest/figures");
    for v in ["source", "target"] {
        for ext in ["svg", "png"] {
            let f = figs.join(format!("layout-{v}.{ext}"));
            assert!(f.is_file(), "{} missing", f.display());
        }
    }
}
