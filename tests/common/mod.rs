//! Helpers shared by the integration tests that drive the `cadent` binary:
//! run it in a directory, expect success or a refusal (exit 2), and read a
//! directory tree to check that a refused command wrote nothing.
//!
//! Each test file includes this module with `mod common;` and uses a subset.
#![allow(dead_code)]

use assert_cmd::Command;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};

/// The four task worlds of the paper (every built-in but the classic car).
pub const TASK_WORLDS: [&str; 4] = [
    "blind_craftsman",
    "dungeon_quest",
    "mountain_car_collection",
    "warehouse_robotics",
];

/// Exit code and captured output of one `cadent` command.
pub struct Out {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

/// `cadent ARGS` run in `dir`. A panic is never an acceptable outcome of
/// any command, so it fails the test whatever the exit code.
pub fn cadent<S: AsRef<OsStr>>(dir: &Path, args: &[S]) -> Out {
    let out = Command::cargo_bin("cadent")
        .unwrap()
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap();
    let o = Out {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    };
    assert!(!o.stderr.contains("panicked"), "{}", o.stderr);
    o
}

/// `cadent ARGS` in `dir`, which must succeed.
pub fn ok<S: AsRef<OsStr>>(dir: &Path, args: &[S]) -> Out {
    let o = cadent(dir, args);
    assert_eq!(
        o.code,
        0,
        "{:?} failed:\n{}\n{}",
        shown(args),
        o.stdout,
        o.stderr
    );
    o
}

/// `cadent ARGS` in `dir`, which must be refused as bad input (exit 2) with
/// an error that contains every string of `what`.
pub fn refused<S: AsRef<OsStr>>(dir: &Path, args: &[S], what: &[&str]) -> Out {
    let o = cadent(dir, args);
    let shown = shown(args);
    assert_eq!(
        o.code, 2,
        "{shown:?} was not refused:\n{}\n{}",
        o.stdout, o.stderr
    );
    for w in what {
        assert!(
            o.stderr.contains(w),
            "{shown:?}: `{w}` not in: {}",
            o.stderr
        );
    }
    o
}

fn shown<S: AsRef<OsStr>>(args: &[S]) -> Vec<String> {
    args.iter()
        .map(|a| a.as_ref().to_string_lossy().into_owned())
        .collect()
}

/// Every file under `dir` (path relative to `dir`, and bytes), sorted; empty
/// when `dir` does not exist.
pub fn tree(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    fn walk(root: &Path, d: &Path, out: &mut Vec<(PathBuf, Vec<u8>)>) {
        let Ok(rd) = std::fs::read_dir(d) else { return };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_path_buf();
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// `cadent ARGS EXTRA` in `dir` (a `cadent benchmark` of `dungeon_quest`
/// writing to `B`): the test split's report, parsed and as bytes.
pub fn dungeon_quest_benchmark(
    dir: &Path,
    args: &[&str],
    extra: &[&str],
) -> (cadent::orchestrate::benchmark::BenchmarkReport, Vec<u8>) {
    let all: Vec<&str> = args.iter().chain(extra).copied().collect();
    ok(dir, &all);
    let bytes = std::fs::read(dir.join("B/dungeon_quest/benchmark-test.json")).unwrap();
    (serde_json::from_slice(&bytes).unwrap(), bytes)
}
