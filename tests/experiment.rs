//! `cadent experiment`: identical files for any thread count, and resuming
//! an interrupted experiment recomputes only what is missing.

use assert_cmd::Command;
use std::path::Path;

fn cadent(dir: &Path) -> Command {
    let mut c = Command::cargo_bin("cadent").unwrap();
    c.current_dir(dir);
    c
}

const ARGS: &[&str] = &[
    "experiment",
    "dungeon_quest",
    "blind_craftsman",
    "--seeds",
    "2",
    "--episodes",
    "12",
];

fn files(dir: &Path) -> Vec<String> {
    fn walk(root: &Path, d: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.push(p.strip_prefix(root).unwrap().display().to_string());
            }
        }
    }
    let mut out = vec![];
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// File contents with wall-clock fields removed (manifests and teachers record wall time).
fn content(path: &Path) -> Vec<u8> {
    let bytes = std::fs::read(path).unwrap();
    if path.extension().is_some_and(|e| e == "json") {
        if let Ok(mut v) = serde_json::from_slice::<serde_json::Value>(&bytes) {
            if let Some(o) = v.as_object_mut() {
                o.remove("wall_time_s");
            }
            return serde_json::to_vec(&v).unwrap();
        }
    }
    bytes
}

fn stdout(c: &mut Command) -> String {
    String::from_utf8_lossy(&c.assert().success().get_output().stdout).to_string()
}

#[test]
fn one_thread_and_two_threads_write_identical_files() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    stdout(cadent(a.path()).args(ARGS).args(["--threads", "1"]));
    stdout(cadent(b.path()).args(ARGS).args(["--threads", "2"]));
    let fa = files(a.path());
    assert_eq!(fa, files(b.path()));
    for must in [
        "results/summary.md",
        "results/dungeon_quest/summary.json",
        "results/blind_craftsman/summary.json",
        "results/blind_craftsman/cadent_pd_only/seed-1.csv",
        "results/dungeon_quest/figures/layout-target.svg",
        "results/dungeon_quest/dfa.dot",
    ] {
        assert!(fa.iter().any(|f| f == must), "missing {must}: {fa:?}");
    }
    assert!(fa
        .iter()
        .any(|f| f.starts_with("results/blind_craftsman/figures/") && f.ends_with(".png")));
    assert!(
        !fa.iter()
            .any(|f| f.starts_with("results/dungeon_quest/cadent_fixed_trust")),
        "the ablation runs on blind_craftsman only"
    );
    for f in &fa {
        assert_eq!(
            content(&a.path().join(f)),
            content(&b.path().join(f)),
            "{f} differs"
        );
    }
}

#[test]
fn an_interrupted_experiment_resumes_without_recomputing() {
    let d = tempfile::tempdir().unwrap();
    let out = stdout(cadent(d.path()).args(ARGS));
    // The default methods on both environments, the ablations on one, 2 seeds.
    let ablations = cadent::Method::ablation_set()
        .into_iter()
        .filter(|m| !m.info().experiment)
        .count();
    let n = 2 * (2 * cadent::Method::experiment_set().len() + ablations);
    assert!(
        out.contains(&format!("{n} runs ({n} computed, 0 already finished)")),
        "{out}"
    );
    let summary = std::fs::read(d.path().join("results/summary.md")).unwrap();
    let kept = d.path().join("results/dungeon_quest/cadent/seed-0.json");
    let kept_bytes = std::fs::read(&kept).unwrap();
    // Simulate a kill: two runs lost entirely, one left as a CSV without its
    // manifest, and a stray temporary file from an interrupted write.
    let env = d.path().join("results/blind_craftsman");
    std::fs::remove_file(env.join("pd/seed-1.csv")).unwrap();
    std::fs::remove_file(env.join("pd/seed-1.json")).unwrap();
    std::fs::remove_file(env.join("ad/seed-0.json")).unwrap();
    std::fs::write(env.join("ad/.seed-0.tmp-999.csv"), b"episode,ret").unwrap();
    std::fs::remove_file(d.path().join("results/summary.md")).unwrap();
    let out = stdout(cadent(d.path()).args(ARGS));
    assert!(
        out.contains(&format!(
            "{n} runs (2 computed, {} already finished)",
            n - 2
        )),
        "{out}"
    );
    assert_eq!(
        std::fs::read(&kept).unwrap(),
        kept_bytes,
        "a finished run was rewritten"
    );
    assert_eq!(
        std::fs::read(d.path().join("results/summary.md")).unwrap(),
        summary
    );
    // A third run recomputes nothing.
    let out = stdout(cadent(d.path()).args(ARGS));
    assert!(
        out.contains(&format!("(0 computed, {n} already finished)")),
        "{out}"
    );
}

#[test]
fn plot_rebuilds_the_report_from_csvs_alone() {
    let d = tempfile::tempdir().unwrap();
    stdout(cadent(d.path()).args([
        "run",
        "dungeon_quest",
        "--method",
        "cadent,no_transfer",
        "--seeds",
        "2",
        "--episodes",
        "10",
    ]));
    stdout(cadent(d.path()).args(["plot", "results"]));
    let md = std::fs::read_to_string(d.path().join("results/summary.md")).unwrap();
    assert!(md.contains("dungeon_quest"), "{md}");
    let svg = std::fs::read_to_string(
        d.path()
            .join("results/dungeon_quest/figures/reward_per_episode.svg"),
    )
    .unwrap();
    assert!(
        svg.contains("<svg") && svg.contains("CADENT"),
        "legend names the method"
    );
}

/// `cadent plot` needs only the CSVs: without manifests and teacher the
/// report is still written, and what only a manifest knows (the Q-range) is
/// reported as unknown.
#[test]
fn plot_works_without_manifests_and_teacher() {
    let d = tempfile::tempdir().unwrap();
    stdout(cadent(d.path()).args([
        "run",
        "dungeon_quest",
        "--method",
        "cadent,no_transfer",
        "--seeds",
        "2",
        "--episodes",
        "5",
    ]));
    let env = d.path().join("results/dungeon_quest");
    std::fs::remove_file(env.join("teacher.json")).unwrap();
    std::fs::remove_file(env.join("teacher-q.bin")).unwrap();
    for m in ["cadent", "no_transfer"] {
        for s in 0..2 {
            std::fs::remove_file(env.join(format!("{m}/seed-{s}.json"))).unwrap();
        }
    }
    let out = stdout(cadent(d.path()).args(["plot", "results"]));
    assert!(out.contains("summary in"), "{out}");
    let md = std::fs::read_to_string(d.path().join("results/summary.md")).unwrap();
    assert_eq!(
        md.matches("unknown (no manifests)").count(),
        2,
        "one row per method: {md}"
    );
    assert!(
        md.contains("Teacher: no `teacher.json` in the results"),
        "{md}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(env.join("summary.json")).unwrap()).unwrap();
    for m in json["methods"].as_array().unwrap() {
        assert_eq!(m["seeds_without_manifest"], serde_json::json!([0, 1]));
        assert!(m["q_max_abs"].is_null() && m["q_allowed"].is_null());
    }
    assert!(env.join("figures/reward_per_episode.svg").exists());
}

#[test]
fn experiment_rejects_bad_arguments() {
    let d = tempfile::tempdir().unwrap();
    for (args, needle) in [
        (vec!["experiment", "--seeds", "0"], "--seeds"),
        (vec!["experiment", "nope"], "unknown environment `nope`"),
        (
            vec!["experiment", "dungeon_quest", "dungeon_quest"],
            "listed twice",
        ),
        (vec!["plot", "no_such_dir"], "not a results directory"),
    ] {
        let out = cadent(d.path()).args(&args).assert().code(2);
        let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    assert!(files(d.path()).is_empty());
}

#[test]
fn sweep_measures_paired_gain_against_a_target_parameter() {
    let d = tempfile::tempdir().unwrap();
    let args = [
        "sweep",
        "dungeon_quest",
        "--param",
        "target.slip",
        "--values",
        "0,0.2",
        "--seeds",
        "2",
        "--episodes",
        "8",
    ];
    let out = stdout(cadent(d.path()).args(args).args(["--method", "cadent"]));
    assert!(out.contains("cadent"), "{out}");
    let r: cadent::orchestrate::sweep::SweepReport = serde_json::from_str(
        &std::fs::read_to_string(
            d.path()
                .join("results/dungeon_quest/sweep-target.slip.json"),
        )
        .unwrap(),
    )
    .unwrap();
    assert_eq!(r.values, vec![0.0, 0.2]);
    assert_eq!(r.points.len(), 2, "one point per value for cadent");
    // The gain is cadent's mean return minus no_transfer's, paired by seed.
    let mean_return = |dir: &str, m: &str, s: u64| {
        let p = d.path().join(format!(
            "results/dungeon_quest/sweep/target.slip={dir}/dungeon_quest/{m}/seed-{s}.csv"
        ));
        let t = std::fs::read_to_string(p).unwrap();
        let v: Vec<f64> = t
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    for (p, dir) in r.points.iter().zip(["0", "0.2"]) {
        for s in 0..2 {
            let g = mean_return(dir, "cadent", s) - mean_return(dir, "no_transfer", s);
            assert!((p.per_seed[s as usize] - g).abs() < 1e-12);
        }
    }
    assert!(d
        .path()
        .join("results/dungeon_quest/figures/sweep-target.slip.svg")
        .exists());
    // Only target keys, and only valid values.
    for (bad, needle) in [
        (vec!["--param", "source.slip", "--values", "0.1"], "target"),
        (
            vec!["--param", "target.slip", "--values", "1.5"],
            "target.slip",
        ),
        (vec!["--param", "target.bogus", "--values", "1"], "bogus"),
    ] {
        let e = cadent(d.path())
            .args(["sweep", "dungeon_quest", "--episodes", "8"])
            .args(&bad)
            .assert()
            .code(2);
        let err = String::from_utf8_lossy(&e.get_output().stderr).to_string();
        assert!(err.contains(needle), "{bad:?}: {err}");
    }
}

/// `experiment --set` applies to every named environment; a key one of the
/// files lacks is exit 2 naming that environment, with nothing written.
#[test]
fn experiment_set_applies_to_every_environment_and_names_a_bad_one() {
    let d = tempfile::tempdir().unwrap();
    let o = cadent(d.path())
        .args([
            "experiment",
            "dungeon_quest",
            "blind_craftsman",
            "--set",
            "target.no_such_key=1",
            "--seeds",
            "1",
            "--episodes",
            "5",
            "--out",
            "bad",
        ])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("dungeon_quest") && e.contains("no_such_key"),
        "{e}"
    );
    assert!(!d.path().join("bad").exists());
    cadent(d.path())
        .args([
            "experiment",
            "dungeon_quest",
            "blind_craftsman",
            "--set",
            "learning.alpha=0.2",
            "--method",
            "no_transfer",
            "--no-ablation",
            "--no-figures",
            "--seeds",
            "1",
            "--episodes",
            "5",
            "--out",
            "good",
        ])
        .assert()
        .success();
    for env in ["dungeon_quest", "blind_craftsman"] {
        let m: serde_json::Value = serde_json::from_slice(
            &std::fs::read(d.path().join(format!("good/{env}/no_transfer/seed-0.json"))).unwrap(),
        )
        .unwrap();
        assert_eq!(m["config"]["learning"]["alpha"], 0.2, "{env}");
    }
}
