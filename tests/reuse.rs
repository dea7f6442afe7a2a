//! Teacher reuse and run reuse through the real binary, in a temporary
//! directory: `DIR/<env>/teacher.json` is reused only for the same
//! `teacher_hash`, seed and budget (else refused with exit code 2, or
//! retrained with `--retrain-teacher`), finished runs are reused, and
//! `--force` really recomputes and overwrites.

use cadent::config::EnvConfig;
use cadent::store::{run_hash, sha256_hex, RunManifest, TeacherRef};
use cadent::Method;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

mod common;

use common::{tree, Out};

const ENV: &str = "dungeon_quest";
const TEACHER: &str = "D/dungeon_quest/teacher.json";
const TEACHER_Q: &str = "D/dungeon_quest/teacher-q.bin";
const AD_CSV: &str = "D/dungeon_quest/ad/seed-0.csv";
const AD_JSON: &str = "D/dungeon_quest/ad/seed-0.json";

/// `cadent run dungeon_quest --method M --seeds 1 --episodes 5 --out D`,
/// with a 40-episode teacher so that a teacher trains in milliseconds.
fn run_args(method: &str) -> Vec<String> {
    run_args_budget(method, "40")
}

fn run_args_budget(method: &str, teacher_episodes: &str) -> Vec<String> {
    [
        "run",
        ENV,
        "--method",
        method,
        "--seeds",
        "1",
        "--episodes",
        "5",
        "--teacher-episodes",
        teacher_episodes,
        "--threads",
        "1",
        "--out",
        "D",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

/// `cadent ARGS EXTRA` in `dir`, which must succeed.
fn ok(dir: &Path, args: &[String], extra: &[&str]) -> Out {
    common::ok(dir, &joined(args, extra))
}

/// `cadent ARGS EXTRA` in `dir`, which must be refused (exit 2).
fn refused(dir: &Path, args: &[String], extra: &[&str]) -> Out {
    common::refused(dir, &joined(args, extra), &[])
}

fn joined<'a>(args: &'a [String], extra: &[&'a str]) -> Vec<&'a str> {
    args.iter()
        .map(String::as_str)
        .chain(extra.iter().copied())
        .collect()
}

#[derive(Debug, PartialEq)]
struct Snap {
    bytes: Vec<u8>,
    mtime: (i64, i64),
    ino: u64,
}

fn snap(p: &Path) -> Snap {
    let m = std::fs::metadata(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    Snap {
        bytes: std::fs::read(p).unwrap(),
        mtime: (m.mtime(), m.mtime_nsec()),
        ino: m.ino(),
    }
}

fn teacher_snap(dir: &Path) -> (Snap, Snap) {
    (snap(&dir.join(TEACHER)), snap(&dir.join(TEACHER_Q)))
}

fn teacher_json(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join(TEACHER)).unwrap()).unwrap()
}

fn manifest(p: &Path) -> RunManifest {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

/// Asserts that no path under `dir` was added, removed or rewritten since
/// `before` (a `tree`); `what` names the command.
fn assert_unchanged(before: &[(PathBuf, Vec<u8>)], dir: &Path, what: &str) {
    assert_eq!(changed(before, &tree(dir)), Vec::<String>::new(), "{what}");
}

/// The paths that were added, removed or rewritten between two `tree`s.
fn changed(before: &[(PathBuf, Vec<u8>)], after: &[(PathBuf, Vec<u8>)]) -> Vec<String> {
    let mut out = vec![];
    for (p, b) in before {
        match after.iter().find(|(q, _)| q == p) {
            None => out.push(format!("removed {}", p.display())),
            Some((_, a)) if a != b => out.push(format!("rewrote {}", p.display())),
            _ => {}
        }
    }
    for (p, _) in after {
        if !before.iter().any(|(q, _)| q == p) {
            out.push(format!("added {}", p.display()));
        }
    }
    out
}

fn cfg(sets: &[&str]) -> EnvConfig {
    let mut all = vec!["learning.episodes=5".to_string()];
    all.extend(sets.iter().map(|s| s.to_string()));
    EnvConfig::load(ENV, &all).unwrap()
}

fn method(name: &str) -> Method {
    Method::from_name(name).unwrap()
}

#[test]
fn teacher_hash_ignores_target_and_student_keys_only() {
    let base = cfg(&[]);
    for same in [
        "target.slip=0.1",
        "target.max_steps=500",
        "target.random_start=true",
        "learning.episodes=7",
        "learning.epsilon_start=0.5",
        "learning.epsilon_decay_episodes=3",
        "transfer.lambda_ad=0.5",
        "transfer.cadent.theta=1.0",
        "teacher.episodes=77",
        "teacher.seed=9",
    ] {
        let c = cfg(&[same]);
        assert_eq!(c.teacher_hash(), base.teacher_hash(), "{same}");
        assert_ne!(c.hash(), base.hash(), "{same} must change the run identity");
    }
    for differs in [
        "source.slip=0.1",
        "source.max_steps=200",
        "learning.alpha=0.3",
        "learning.gamma=0.9",
        "rewards.step=-0.2",
        "teacher.tau=3.0",
        "teacher.eval_every=10",
        "teacher.target_success=0.5",
    ] {
        let c = cfg(&[differs]);
        assert_ne!(c.teacher_hash(), base.teacher_hash(), "{differs}");
    }
}

#[test]
fn changing_only_a_target_key_reuses_the_teacher() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let first = ok(dir, &run_args("ad"), &[]);
    assert!(first.stdout.contains("saved D/dungeon_quest/teacher.json"));
    let before = teacher_snap(dir);
    // pd has no finished run yet, so the only question is the teacher.
    let o = ok(dir, &run_args("pd"), &["--set", "target.slip=0.1"]);
    assert!(
        o.stdout.contains(&format!("reusing teacher {TEACHER}")),
        "{}",
        o.stdout
    );
    assert!(!o.stdout.contains("saved"), "{}", o.stdout);
    assert_eq!(teacher_snap(dir), before, "the teacher was rewritten");
    // The pd run really saw the target change, with the reused teacher.
    let pd = manifest(&dir.join("D/dungeon_quest/pd/seed-0.json"));
    assert_eq!(pd.config.target["slip"].as_float(), Some(0.1));
    let ad = manifest(&dir.join(AD_JSON));
    assert_eq!(pd.teacher, ad.teacher);
    let t = teacher_json(dir);
    let tref = pd.teacher.unwrap();
    assert_eq!(t["teacher_hash"].as_str(), Some(tref.teacher_hash.as_str()));
    assert_eq!(tref.teacher_hash, cfg(&["target.slip=0.1"]).teacher_hash());
}

#[test]
fn changing_a_source_or_teacher_key_is_refused_naming_the_teacher_file() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    ok(dir, &run_args("ad"), &[]);
    let before = tree(dir);
    for set in [
        "source.slip=0.1",
        "source.max_steps=200",
        "learning.alpha=0.3",
        "teacher.tau=3.0",
    ] {
        let o = refused(dir, &run_args("pd"), &["--set", set]);
        assert!(o.stderr.contains(TEACHER), "{set}: {}", o.stderr);
        assert!(
            o.stderr
                .contains("a different configuration of the source task or teacher"),
            "{set}: {}",
            o.stderr
        );
        assert!(
            o.stderr.contains("--retrain-teacher"),
            "{set}: {}",
            o.stderr
        );
        assert_unchanged(
            &before,
            dir,
            &format!("{set}: a refused command wrote files"),
        );
    }
}

#[test]
fn a_source_change_retrains_with_retrain_teacher() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    ok(dir, &run_args("ad"), &[]);
    let (old_json, _) = teacher_snap(dir);
    let o = ok(
        dir,
        &run_args("ad"),
        &["--set", "source.slip=0.1", "--retrain-teacher", "--force"],
    );
    assert!(o.stdout.contains("saved D/dungeon_quest/teacher.json"));
    let (new_json, _) = teacher_snap(dir);
    assert_ne!(new_json.bytes, old_json.bytes);
    let c = cfg(&["source.slip=0.1"]);
    let t = teacher_json(dir);
    assert_eq!(t["teacher_hash"].as_str(), Some(c.teacher_hash().as_str()));
    assert_ne!(
        t["teacher_hash"].as_str(),
        Some(cfg(&[]).teacher_hash().as_str())
    );
    assert_eq!(t["env_file_hash"].as_str(), Some(c.hash().as_str()));
    assert_eq!(t["seed"].as_u64(), Some(0));
    assert_eq!(t["budget"].as_u64(), Some(40));
    // The student run now refers to the new teacher.
    let m = manifest(&dir.join(AD_JSON));
    assert_eq!(m.teacher.unwrap().teacher_hash, c.teacher_hash());
    // And it is reused from now on.
    let snap1 = teacher_snap(dir);
    let o = ok(dir, &run_args("ad"), &["--set", "source.slip=0.1"]);
    assert!(o.stdout.contains("reusing teacher"), "{}", o.stdout);
    assert!(o.stdout.contains("1 already finished"), "{}", o.stdout);
    assert_eq!(teacher_snap(dir), snap1);
}

#[test]
fn another_teacher_seed_is_refused_or_retrained() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    ok(dir, &run_args("ad"), &[]);
    let before = tree(dir);
    let (_, old_q) = teacher_snap(dir);
    let o = refused(dir, &run_args("ad"), &["--teacher-seed", "1"]);
    assert!(o.stderr.contains(TEACHER), "{}", o.stderr);
    assert!(o.stderr.contains("seed 0 (requested 1)"), "{}", o.stderr);
    assert!(o.stderr.contains("--retrain-teacher"), "{}", o.stderr);
    assert_unchanged(&before, dir, "a refused command wrote files");
    // Asking for the seed it was trained with is a reuse.
    let o = ok(dir, &run_args("ad"), &["--teacher-seed", "0"]);
    assert!(o.stdout.contains("reusing teacher"), "{}", o.stdout);

    let o = ok(
        dir,
        &run_args("ad"),
        &["--teacher-seed", "1", "--retrain-teacher", "--force"],
    );
    assert!(
        o.stdout.contains("teacher dungeon_quest (seed 1)"),
        "{}",
        o.stdout
    );
    let t = teacher_json(dir);
    assert_eq!(t["seed"].as_u64(), Some(1));
    assert_eq!(t["budget"].as_u64(), Some(40));
    assert_eq!(
        t["teacher_hash"].as_str(),
        Some(cfg(&[]).teacher_hash().as_str())
    );
    let (_, new_q) = teacher_snap(dir);
    assert_ne!(new_q.bytes, old_q.bytes, "another seed, same Q-table");
    assert_eq!(manifest(&dir.join(AD_JSON)).teacher.unwrap().seed, 1);
    // Now seed 1 is reused and seed 0 refused.
    let snap1 = teacher_snap(dir);
    let o = ok(dir, &run_args("ad"), &["--teacher-seed", "1"]);
    assert!(o.stdout.contains("reusing teacher"), "{}", o.stdout);
    assert_eq!(teacher_snap(dir), snap1);
    let o = refused(dir, &run_args("ad"), &["--teacher-seed", "0"]);
    assert!(o.stderr.contains("seed 1 (requested 0)"), "{}", o.stderr);
}

#[test]
fn another_teacher_budget_is_refused_or_retrained() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    ok(dir, &run_args("ad"), &[]);
    let before = tree(dir);
    let o = refused(dir, &run_args_budget("ad", "60"), &[]);
    assert!(o.stderr.contains(TEACHER), "{}", o.stderr);
    assert!(
        o.stderr.contains("a budget of 40 episodes (requested 60)"),
        "{}",
        o.stderr
    );
    assert_unchanged(&before, dir, "a refused command wrote files");

    ok(
        dir,
        &run_args_budget("ad", "60"),
        &["--retrain-teacher", "--force"],
    );
    let t = teacher_json(dir);
    assert_eq!(t["budget"].as_u64(), Some(60));
    assert!(t["episodes_trained"].as_u64().unwrap() <= 60);
    assert_eq!(t["seed"].as_u64(), Some(0));
    assert_eq!(
        t["teacher_hash"].as_str(),
        Some(cfg(&[]).teacher_hash().as_str())
    );
    let m = manifest(&dir.join(AD_JSON));
    assert_eq!(
        m.teacher.unwrap().episodes_trained,
        t["episodes_trained"].as_u64().unwrap()
    );
}

/// `--retrain-teacher` without `--force` over a finished run of the old
/// teacher is refused (the run's teacher differs), and a refused command
/// writes nothing (README: "2 bad input (… nothing is written)"). Today the
/// teacher is retrained and saved first, and only then is the run refused.
#[test]
fn a_retrain_refused_by_a_finished_run_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    ok(dir, &run_args("ad"), &[]);
    let before = tree(dir);
    let o = refused(
        dir,
        &run_args("ad"),
        &["--teacher-seed", "1", "--retrain-teacher"],
    );
    assert!(o.stderr.contains("--force"), "{}", o.stderr);
    assert_unchanged(&before, dir, "a refused command rewrote the teacher");
}

/// The file's own teacher seed/budget (`--set teacher.seed=…`) selects the
/// teacher like `--teacher-seed` does: a teacher trained with another seed
/// is not silently reused.
#[test]
fn the_files_teacher_seed_is_not_silently_ignored() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    ok(dir, &run_args("ad"), &[]);
    let mut args = run_args("pd");
    args.extend(["--set".to_string(), "teacher.seed=5".to_string()]);
    let o = common::cadent(dir, &args);
    if o.code == 0 {
        let m = manifest(&dir.join("D/dungeon_quest/pd/seed-0.json"));
        assert_eq!(
            m.teacher.unwrap().seed,
            m.config.teacher.seed,
            "the run used a teacher with another seed than its configuration"
        );
    } else {
        assert_eq!(o.code, 2, "{}", o.stderr);
        assert!(o.stderr.contains("seed 0 (requested 5)"), "{}", o.stderr);
    }
}

/// Replaces one field of the last CSV row and fixes the manifest's CSV hash,
/// so the run still counts as finished. Returns the tampered CSV.
fn tamper_finished(dir: &Path) -> Vec<u8> {
    let csv = std::fs::read_to_string(dir.join(AD_CSV)).unwrap();
    let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
    let last = lines.last_mut().unwrap();
    let mut fields: Vec<&str> = last.split(',').collect();
    fields[1] = "12345.5";
    *last = fields.join(",");
    let tampered = format!("{}\n", lines.join("\n")).into_bytes();
    assert_ne!(tampered, csv.as_bytes());
    std::fs::write(dir.join(AD_CSV), &tampered).unwrap();
    let mut m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join(AD_JSON)).unwrap()).unwrap();
    m["csv_sha256"] = serde_json::Value::String(sha256_hex(&tampered));
    std::fs::write(dir.join(AD_JSON), serde_json::to_string_pretty(&m).unwrap()).unwrap();
    tampered
}

#[test]
fn force_recomputes_and_overwrites_a_finished_run() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    ok(dir, &run_args("ad"), &[]);
    let original = std::fs::read(dir.join(AD_CSV)).unwrap();
    let tampered = tamper_finished(dir);
    let json_before = snap(&dir.join(AD_JSON));

    // Without --force the (tampered but consistent) finished run is reused.
    let o = ok(dir, &run_args("ad"), &[]);
    assert!(
        o.stdout.contains("0 computed, 1 already finished"),
        "{}",
        o.stdout
    );
    assert_eq!(std::fs::read(dir.join(AD_CSV)).unwrap(), tampered);
    assert_eq!(snap(&dir.join(AD_JSON)), json_before, "manifest rewritten");

    // With --force it is recomputed: the correct bytes, a fresh manifest.
    let teacher_before = teacher_snap(dir);
    let o = ok(dir, &run_args("ad"), &["--force"]);
    assert!(
        o.stdout.contains("1 computed, 0 already finished"),
        "{}",
        o.stdout
    );
    assert_eq!(std::fs::read(dir.join(AD_CSV)).unwrap(), original);
    let after = snap(&dir.join(AD_JSON));
    assert_ne!(after.ino, json_before.ino, "manifest not rewritten");
    let m = manifest(&dir.join(AD_JSON));
    assert_eq!(m.csv_sha256, sha256_hex(&original));
    assert_eq!(
        teacher_snap(dir),
        teacher_before,
        "--force retrained the teacher"
    );
}

#[test]
fn a_corrupt_run_is_recomputed_without_force() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    ok(dir, &run_args("ad"), &[]);
    let original = std::fs::read(dir.join(AD_CSV)).unwrap();
    let mut bad = original.clone();
    bad.truncate(bad.len() / 2);
    std::fs::write(dir.join(AD_CSV), &bad).unwrap();
    let o = ok(dir, &run_args("ad"), &[]);
    assert!(o.stdout.contains("1 computed"), "{}", o.stdout);
    assert_eq!(std::fs::read(dir.join(AD_CSV)).unwrap(), original);
}

#[test]
fn another_configuration_needs_force_and_is_then_overwritten() {
    // no_transfer: learning.alpha is part of the teacher hash, so for a
    // teacher method the teacher would be refused first.
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let csv = "D/dungeon_quest/no_transfer/seed-0.csv";
    let json = "D/dungeon_quest/no_transfer/seed-0.json";
    ok(dir, &run_args("no_transfer"), &[]);
    let before = tree(dir);
    let o = refused(
        dir,
        &run_args("no_transfer"),
        &["--set", "learning.alpha=0.3"],
    );
    assert!(o.stderr.contains(json), "{}", o.stderr);
    assert!(o.stderr.contains("different configuration"), "{}", o.stderr);
    assert!(o.stderr.contains("--force"), "{}", o.stderr);
    assert_unchanged(&before, dir, "a refused command wrote files");

    ok(
        dir,
        &run_args("no_transfer"),
        &["--set", "learning.alpha=0.3", "--force"],
    );
    let c = cfg(&["learning.alpha=0.3"]);
    let m = manifest(&dir.join(json));
    assert_eq!(m.config.learning.alpha, 0.3);
    assert_eq!(m.config_hash, c.hash());
    assert_eq!(m.run_hash, run_hash(&c, method("no_transfer"), 0, None));
    // The bytes are those of a fresh run with that configuration.
    let fresh = tempfile::tempdir().unwrap();
    ok(
        fresh.path(),
        &run_args("no_transfer"),
        &["--set", "learning.alpha=0.3"],
    );
    let got = std::fs::read(dir.join(csv)).unwrap();
    assert_eq!(got, std::fs::read(fresh.path().join(csv)).unwrap());
    assert_eq!(m.csv_sha256, sha256_hex(&got));
}

#[test]
fn another_transfer_configuration_of_a_teacher_method_needs_force() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    ok(dir, &run_args("ad"), &[]);
    let before = tree(dir);
    let set = ["--set", "transfer.ad.lambda_ad=0.3"];
    let o = refused(dir, &run_args("ad"), &set);
    assert!(o.stdout.contains("reusing teacher"), "{}", o.stdout);
    assert!(o.stderr.contains(AD_JSON), "{}", o.stderr);
    assert!(o.stderr.contains("--force"), "{}", o.stderr);
    assert_unchanged(&before, dir, "a refused command wrote files");

    let teacher_before = teacher_snap(dir);
    ok(dir, &run_args("ad"), &[set[0], set[1], "--force"]);
    assert_eq!(teacher_snap(dir), teacher_before);
    let c = cfg(&["transfer.ad.lambda_ad=0.3"]);
    let m = manifest(&dir.join(AD_JSON));
    let tref = m.teacher.clone().unwrap();
    assert_eq!(m.config_hash, c.hash());
    assert_eq!(m.run_hash, run_hash(&c, method("ad"), 0, Some(&tref)));
    let t: serde_json::Value = serde_json::from_slice(&teacher_before.0.bytes).unwrap();
    let expected = TeacherRef {
        teacher_hash: t["teacher_hash"].as_str().unwrap().to_string(),
        seed: t["seed"].as_u64().unwrap(),
        episodes_trained: t["episodes_trained"].as_u64().unwrap(),
        greedy_success: t["greedy_success"].as_f64().unwrap(),
        solved: t["solved"].as_bool().unwrap(),
    };
    assert_eq!(tref, expected);
    // Same bytes as a fresh directory (which trains the same teacher).
    let fresh = tempfile::tempdir().unwrap();
    ok(fresh.path(), &run_args("ad"), &set);
    assert_eq!(
        std::fs::read(dir.join(AD_CSV)).unwrap(),
        std::fs::read(fresh.path().join(AD_CSV)).unwrap()
    );
}
