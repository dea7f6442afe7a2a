//! Atomic writes (`store::atomic_write`): a write that fails or is killed
//! mid-way leaves the previous file complete, a finished write replaces it
//! whole, and a killed `cadent run` resumes to the same bytes as an
//! uninterrupted one.
//!
//! Interruptions are real: a child process (this test binary re-executed
//! with `--exact child_process_entry`, or the `cadent` binary) either hits a
//! file-size limit (`RLIMIT_FSIZE`, so `write` fails with `EFBIG` part-way)
//! or is killed with SIGKILL at random points.

#![cfg(unix)]

use cadent::store::{atomic_write, sha256_hex, temp_path_for, RunManifest};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::io::BufRead;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

const CHILD_MODE: &str = "CADENT_STORE_TEST_CHILD";
const CHILD_PATH: &str = "CADENT_STORE_TEST_PATH";
/// Size of the versions the kill test writes.
const LEN: usize = 256 * 1024;

/// Version `g` of the file: `g` as u64 LE, a body derived from `g`, `g` again.
fn version(g: u64, len: usize) -> Vec<u8> {
    let mut v = Vec::with_capacity(len);
    v.extend_from_slice(&g.to_le_bytes());
    v.extend((0..len - 16).map(|i| (g as u8).wrapping_mul(31) ^ (i % 251) as u8));
    v.extend_from_slice(&g.to_le_bytes());
    v
}

/// Which complete version `bytes` is, if it is one.
fn which_version(bytes: &[u8], len: usize) -> Option<u64> {
    if bytes.len() != len {
        return None;
    }
    let g = u64::from_le_bytes(bytes[..8].try_into().unwrap());
    (bytes == version(g, len).as_slice()).then_some(g)
}

/// Names of the entries of `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Not a test of its own: the entry point of the child processes started
/// below (this binary re-executed with `CADENT_STORE_TEST_CHILD` set).
/// Without that variable it returns at once.
#[test]
fn child_process_entry() {
    let Ok(mode) = std::env::var(CHILD_MODE) else {
        return;
    };
    let path = PathBuf::from(std::env::var(CHILD_PATH).unwrap());
    match mode.as_str() {
        // Write 1 MiB under a 64 KiB file-size limit: `write` fails part-way.
        "fsize" => {
            unsafe {
                libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
                let lim = libc::rlimit {
                    rlim_cur: 64 * 1024,
                    rlim_max: 64 * 1024,
                };
                assert_eq!(libc::setrlimit(libc::RLIMIT_FSIZE, &lim), 0);
            }
            match atomic_write(&path, &version(7, 1024 * 1024)) {
                Ok(()) => println!("\nRESULT ok"),
                Err(e) => println!("\nRESULT err: {e}"),
            }
        }
        // Write versions 1, 2, 3, … until killed (or, should the parent be
        // gone, for 60 s); "READY" after the first.
        "loop" => {
            let start = std::time::Instant::now();
            for g in 1u64.. {
                if start.elapsed() > Duration::from_secs(60) {
                    return;
                }
                atomic_write(&path, &version(g, LEN)).unwrap();
                if g == 1 {
                    println!("\nREADY");
                }
            }
        }
        other => panic!("unknown child mode {other}"),
    }
}

fn child(mode: &str, path: &Path) -> Command {
    let mut c = Command::new(std::env::current_exe().unwrap());
    c.args([
        "--exact",
        "child_process_entry",
        "--nocapture",
        "--test-threads=1",
    ])
    .env(CHILD_MODE, mode)
    .env(CHILD_PATH, path);
    c
}

#[test]
fn a_finished_write_replaces_the_whole_file() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("new/dir/f.csv");
    atomic_write(&p, &vec![b'x'; 100_000]).unwrap();
    atomic_write(&p, b"abc").unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), b"abc", "old bytes left behind");
    atomic_write(&p, b"").unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), b"");
    assert_eq!(names(p.parent().unwrap()), ["f.csv"]);
}

#[test]
fn temporary_names_are_hidden_siblings_that_keep_the_extension() {
    let pid = std::process::id();
    let cases = [
        ("r/dq/ad/seed-0.csv", ".seed-0.tmp-", ".csv"),
        ("r/dq/ad/seed-0.json", ".seed-0.tmp-", ".json"),
        ("r/fig.svg", ".fig.tmp-", ".svg"),
        ("r/a.tar.gz", ".a.tar.tmp-", ".gz"),
        ("r/README", ".README.tmp-", ""),
    ];
    let mut seen = vec![];
    for (p, prefix, ext) in &cases {
        let p = Path::new(p);
        let t = temp_path_for(p);
        assert_eq!(t.parent(), p.parent(), "{}", t.display());
        let name = t.file_name().unwrap().to_str().unwrap();
        // `.name.tmp-<pid>-<n>.ext`: this process, then a per-temporary counter.
        let rest = name
            .strip_prefix(prefix)
            .and_then(|r| r.strip_suffix(ext))
            .unwrap_or_else(|| panic!("{name}"));
        let (id, n) = rest.split_once('-').unwrap_or_else(|| panic!("{name}"));
        assert_eq!(id, pid.to_string(), "{name}");
        assert!(n.parse::<u64>().is_ok(), "{name}");
        if p.extension().is_some() {
            assert_eq!(t.extension(), p.extension(), "{}", t.display());
        }
        assert_ne!(t, p);
        seen.push(t);
    }
    // Two temporaries of one path are distinct (threads writing one file).
    seen.push(temp_path_for(Path::new("r/fig.svg")));
    seen.sort();
    seen.dedup();
    assert_eq!(
        seen.len(),
        cases.len() + 1,
        "two writes share a temporary name"
    );
}

#[test]
fn a_write_failing_mid_way_keeps_the_old_file_and_no_temporary() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("q.bin");
    let old = version(3, 4096);
    atomic_write(&p, &old).unwrap();
    let out = child("fsize", &p).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("RESULT "))
        .unwrap_or_else(|| panic!("no result from the child: {stdout}"));
    assert!(
        line.starts_with(&format!("RESULT err: writing {}", p.display())),
        "{line}"
    );
    assert_eq!(std::fs::read(&p).unwrap(), old, "the old file was damaged");
    assert_eq!(names(d.path()), ["q.bin"], "a temporary file was left");
}

/// The real binary under the same limit: `cadent teacher` fails writing
/// teacher-q.bin (117 KiB) and leaves the previous teacher as it was.
#[test]
fn a_teacher_write_failing_mid_way_keeps_the_old_teacher() {
    let d = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_cadent");
    let teacher = |seed: &str| {
        let mut c = Command::new(bin);
        c.current_dir(d.path()).args([
            "teacher",
            "dungeon_quest",
            "--episodes",
            "40",
            "--seed",
            seed,
            "--out",
            "D",
        ]);
        c
    };
    assert!(teacher("0").output().unwrap().status.success());
    let env_dir = d.path().join("D/dungeon_quest");
    let before: Vec<(String, Vec<u8>)> = names(&env_dir)
        .into_iter()
        .map(|n| (n.clone(), std::fs::read(env_dir.join(&n)).unwrap()))
        .collect();
    let mut c = teacher("1");
    unsafe {
        c.pre_exec(|| {
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            let lim = libc::rlimit {
                rlim_cur: 64 * 1024,
                rlim_max: 64 * 1024,
            };
            if libc::setrlimit(libc::RLIMIT_FSIZE, &lim) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let out = c.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("writing D/dungeon_quest/teacher-q.bin"),
        "{stderr}"
    );
    let after: Vec<(String, Vec<u8>)> = names(&env_dir)
        .into_iter()
        .map(|n| (n.clone(), std::fs::read(env_dir.join(&n)).unwrap()))
        .collect();
    assert!(after == before, "files changed: {:?}", names(&env_dir));
}

#[test]
fn sigkill_during_atomic_writes_leaves_a_complete_old_or_new_file() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("state.bin");
    atomic_write(&p, &version(0, LEN)).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed);
    let (mut kills, mut inside, mut last_g) = (0, 0, 0);
    while kills < 200 && (kills < 20 || inside < 5) {
        let mut c = child("loop", &p).stdout(Stdio::piped()).spawn().unwrap();
        let stdout = c.stdout.take().unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let ready = std::io::BufReader::new(stdout)
                .lines()
                .any(|l| l.is_ok_and(|l| l == "READY"));
            let _ = tx.send(ready);
        });
        if rx.recv_timeout(Duration::from_secs(30)) != Ok(true) {
            let _ = c.kill();
            let _ = c.wait();
            panic!("the child did not start writing");
        }
        // Concurrent readers always see a complete version.
        for _ in 0..rng.random_range(0..4) {
            let g = which_version(&std::fs::read(&p).unwrap(), LEN);
            assert!(g.is_some(), "a reader saw a partial file");
        }
        std::thread::sleep(Duration::from_micros(rng.random_range(0..8000)));
        let pid = c.id();
        c.kill().unwrap();
        c.wait().unwrap();
        kills += 1;
        let g = which_version(&std::fs::read(&p).unwrap(), LEN)
            .unwrap_or_else(|| panic!("kill {kills}: {} is not a complete version", p.display()));
        assert!(g >= 1, "kill {kills}: the child's first write is lost");
        last_g = last_g.max(g);
        // Besides the file, at most the killed child's own temporary.
        let tmp = format!(".state.tmp-{pid}-");
        let mut others = names(d.path());
        others.retain(|n| n != "state.bin");
        match others.as_slice() {
            [] => {}
            [t] if t.starts_with(&tmp) && t.ends_with(".bin") => {
                inside += 1;
                std::fs::remove_file(d.path().join(t)).unwrap();
            }
            _ => panic!("kill {kills}: unexpected files {others:?}"),
        }
    }
    eprintln!("{kills} kills, {inside} inside a write, last version {last_g}");
    assert!(
        inside >= 1,
        "no kill landed inside a write ({kills} kills); the test proved nothing"
    );
    assert!(last_g >= 2, "the children never replaced the file");
    // The directory is still writable the normal way.
    atomic_write(&p, b"done").unwrap();
    assert_eq!(names(d.path()), ["state.bin"]);
}

/// Two threads of one process writing the same path: each call succeeds
/// and the file ends as one complete version.
#[test]
fn concurrent_writers_of_one_path_leave_one_complete_version() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("shared.bin");
    let a = version(1, 64 * 1024);
    let b = version(2, 96 * 1024);
    std::thread::scope(|s| {
        for v in [&a, &b] {
            let p = &p;
            s.spawn(move || {
                for _ in 0..50 {
                    atomic_write(p, v).unwrap();
                }
            });
        }
    });
    let got = std::fs::read(&p).unwrap();
    assert!(
        got == a || got == b,
        "a mix of two writes ({} bytes)",
        got.len()
    );
    assert_eq!(names(d.path()), ["shared.bin"]);
}

/// Every file under `dir` that is not a hidden temporary, relative, sorted.
fn results(dir: &Path) -> Vec<(String, Vec<u8>)> {
    fn walk(root: &Path, d: &Path, out: &mut Vec<(String, Vec<u8>)>) {
        for e in std::fs::read_dir(d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else if !e.file_name().to_string_lossy().starts_with('.') {
                let rel = p.strip_prefix(root).unwrap().display().to_string();
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    let mut out = vec![];
    if dir.exists() {
        walk(dir, dir, &mut out);
    }
    out.sort();
    out
}

/// A JSON file with its wall-clock fields removed (they differ between runs).
fn without_wall_time(bytes: &[u8]) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_slice(bytes).unwrap();
    v.as_object_mut().unwrap().remove("wall_time_s");
    v
}

fn cadent_bin(dir: &Path, args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_cadent"));
    c.current_dir(dir)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    c
}

/// Wall-clock microseconds of one uninterrupted command (the kill window).
fn timed(dir: &Path, args: &[&str]) -> u64 {
    let t0 = std::time::Instant::now();
    assert!(
        cadent_bin(dir, args).status().unwrap().success(),
        "{args:?}"
    );
    t0.elapsed().as_micros() as u64
}

/// Kills `cadent run` at random points until a results directory is left
/// half-written, checking after every kill that what is there is
/// consistent; then resumes it and compares with an uninterrupted run.
#[test]
fn a_killed_run_resumes_to_the_bytes_of_an_uninterrupted_one() {
    let args = [
        "run",
        "dungeon_quest",
        "--method",
        "no_transfer,ad",
        "--seeds",
        "3",
        "--episodes",
        "30",
        "--teacher-episodes",
        "40",
        "--threads",
        "1",
        "--out",
        "D",
    ];
    // dfa.dot is left out here: a kill between teacher.json and dfa.dot
    // loses it for good (a_run_killed_after_saving_the_teacher_still_writes_dfa_dot).
    let results = |dir: &Path| {
        let mut v = results(dir);
        v.retain(|(rel, _)| rel != "D/dungeon_quest/dfa.dot");
        v
    };
    let reference = tempfile::tempdir().unwrap();
    let full = timed(reference.path(), &args);
    let want = results(reference.path());
    let names_of = |v: &[(String, Vec<u8>)]| v.iter().map(|w| w.0.clone()).collect::<Vec<_>>();
    // The teacher's two files, and per run its CSV, manifest and greedy evaluations.
    assert_eq!(want.len(), 2 + 18, "{:?}", names_of(&want));

    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut partial = 0;
    for round in 0..5 {
        let d = tempfile::tempdir().unwrap();
        for k in 0..12 {
            let mut c = cadent_bin(d.path(), &args).spawn().unwrap();
            std::thread::sleep(Duration::from_micros(rng.random_range(0..full + 1)));
            let _ = c.kill();
            c.wait().unwrap();
            let now = results(d.path());
            if now.len() == want.len() {
                break;
            }
            if !now.is_empty() {
                partial += 1;
            }
            // What is there is complete: every JSON parses, every manifest
            // has the CSV it describes.
            for (rel, bytes) in now {
                let at = format!("round {round}, kill {k}: {rel}");
                if rel.ends_with(".json") {
                    let v: serde_json::Value = serde_json::from_slice(&bytes)
                        .unwrap_or_else(|e| panic!("{at} is not JSON: {e}"));
                    if rel.contains("/seed-") {
                        let m: RunManifest = serde_json::from_value(v).unwrap();
                        let csv = std::fs::read(d.path().join(rel.replace(".json", ".csv")))
                            .unwrap_or_else(|e| panic!("{at} without its CSV: {e}"));
                        assert_eq!(sha256_hex(&csv), m.csv_sha256, "{at}");
                    }
                }
            }
        }
        let out = Command::new(env!("CARGO_BIN_EXE_cadent"))
            .current_dir(d.path())
            .args(args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "round {round}: {stderr}");
        let got = results(d.path());
        assert_eq!(names_of(&got), names_of(&want), "round {round}");
        for ((rel, g), (_, w)) in got.iter().zip(&want) {
            if rel.ends_with(".json") {
                assert_eq!(
                    without_wall_time(g),
                    without_wall_time(w),
                    "round {round}: {rel}"
                );
            } else {
                assert!(
                    g == w,
                    "round {round}: {rel} differs from the uninterrupted run"
                );
            }
        }
        if partial >= 2 {
            return;
        }
    }
    assert!(
        partial >= 1,
        "no kill interrupted a run; the test proved nothing"
    );
}

/// teacher.json and teacher-q.bin are one artifact (`cadent rollout
/// --policy teacher --variant source` plays the Q-table of the teacher the
/// JSON describes). A killed `cadent teacher` must not leave the JSON of
/// one teacher beside the Q-table of another.
#[test]
fn a_killed_teacher_write_never_pairs_two_teachers() {
    let teacher = |seed: &str| -> Vec<&str> {
        let s: &'static str = if seed == "0" { "0" } else { "1" };
        vec![
            "teacher",
            "dungeon_quest",
            "--episodes",
            "40",
            "--seed",
            s,
            "--out",
            "D",
        ]
    };
    let refs: Vec<(u64, Vec<u8>)> = ["0", "1"]
        .iter()
        .map(|seed| {
            let d = tempfile::tempdir().unwrap();
            timed(d.path(), &teacher(seed));
            let q = std::fs::read(d.path().join("D/dungeon_quest/teacher-q.bin")).unwrap();
            (seed.parse().unwrap(), q)
        })
        .collect();
    assert_ne!(refs[0].1, refs[1].1, "both seeds give the same Q-table");
    let d = tempfile::tempdir().unwrap();
    let full = timed(d.path(), &teacher("0"));
    let env_dir = d.path().join("D/dungeon_quest");
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    // A kill between the two renames can leave the old teacher.json beside
    // the new teacher-q.bin; the artifact's Q-table hash makes that pair
    // recognisable: read_teacher_pair must never return a mismatched pair.
    let layout = cadent::store::Layout::new(d.path().join("D"));
    let seed_of = |_: &Path| -> Option<u64> {
        cadent::store::read_teacher_pair(&layout, "dungeon_quest")
            .unwrap()
            .map(|a| a.seed)
    };
    let mut missing = 0;
    for k in 0..60 {
        let other = if seed_of(&env_dir) == Some(0) {
            "1"
        } else {
            "0"
        };
        let mut c = cadent_bin(d.path(), &teacher(other)).spawn().unwrap();
        std::thread::sleep(Duration::from_micros(rng.random_range(0..full + 1)));
        let _ = c.kill();
        c.wait().unwrap();
        let Some(seed) = seed_of(&env_dir) else {
            missing += 1;
            continue;
        };
        let q = std::fs::read(env_dir.join("teacher-q.bin")).unwrap();
        let q_of = refs.iter().find(|(_, r)| *r == q).map(|(s, _)| *s);
        assert_eq!(
            q_of,
            Some(seed),
            "kill {k}: teacher.json of seed {seed} beside the Q-table of seed {q_of:?}"
        );
    }
    assert!(missing < 60, "no kill left a complete teacher");
    // A torn pair is retrained to a complete one.
    timed(d.path(), &teacher("0"));
    assert_eq!(seed_of(&env_dir), Some(0));
}

/// The state a kill between saving the teacher and writing dfa.dot leaves
/// (`ensure_teacher` writes teacher-q.bin, teacher.json, then dfa.dot): the
/// next run reuses the teacher and must still write the automaton.
#[test]
fn a_run_killed_after_saving_the_teacher_still_writes_dfa_dot() {
    let d = tempfile::tempdir().unwrap();
    let args = [
        "run",
        "dungeon_quest",
        "--method",
        "ad",
        "--seeds",
        "1",
        "--episodes",
        "5",
        "--teacher-episodes",
        "40",
        "--out",
        "D",
    ];
    timed(d.path(), &args);
    let dot = d.path().join("D/dungeon_quest/dfa.dot");
    let want = std::fs::read(&dot).unwrap();
    std::fs::remove_file(&dot).unwrap();
    std::fs::remove_dir_all(d.path().join("D/dungeon_quest/ad")).unwrap();
    timed(d.path(), &args);
    assert_eq!(
        std::fs::read(&dot).ok(),
        Some(want),
        "the resumed run did not write dfa.dot"
    );
}

/// Run CSVs are written by the csv crate: a DFA state named with a comma, a
/// quote or a line break is quoted and reads back unchanged, and a plain row
/// is written exactly as before (`1,-0.5,3,3,0,q0,0,` with no quoting).
#[test]
fn run_csv_fields_with_commas_and_quotes_round_trip() {
    use cadent::analysis::results::read_rows;
    use cadent::learn::student::{csv_text, EpisodeRow};
    let row = |i: u64, state: &str| EpisodeRow {
        episode: i,
        ret: -0.5,
        steps: 3,
        cumulative_steps: 3 * (i + 1),
        success: 0,
        final_dfa_state: state.to_string(),
        intrinsic_return: 0.0,
        mean_trust: if i == 1 { Some(0.25) } else { None },
    };
    let plain = csv_text(&[row(0, "q0")]);
    assert_eq!(
        plain,
        "episode,return,steps,cumulative_steps,success,final_dfa_state,intrinsic_return,mean_trust\n0,-0.5,3,3,0,q0,0,\n"
    );
    let rows = vec![
        row(0, "has,comma"),
        row(1, "say \"hi\""),
        row(2, "two\nlines"),
    ];
    let text = csv_text(&rows);
    assert!(
        text.contains("\"has,comma\"") && text.contains("\"say \"\"hi\"\"\""),
        "{text}"
    );
    let back = read_rows(text.as_bytes(), "mem.csv").unwrap();
    assert_eq!(back, rows);
}
