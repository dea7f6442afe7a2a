//! The real binary in a temporary directory: outputs, determinism, traces,
//! and rejection of bad input (exit code 2, a message naming the problem, no
//! result file written).

use assert_cmd::Command;
use cadent::learn::student::TraceRecord;
use cadent::store::RunManifest;
use std::path::Path;

fn cadent(dir: &Path) -> Command {
    let mut c = Command::cargo_bin("cadent").unwrap();
    c.current_dir(dir);
    c
}

/// Every file under `dir`, relative, sorted.
fn files(dir: &Path) -> Vec<String> {
    let mut out = vec![];
    fn walk(root: &Path, d: &Path, out: &mut Vec<String>) {
        if let Ok(rd) = std::fs::read_dir(d) {
            for e in rd.flatten() {
                let p = e.path();
                if p.is_dir() {
                    walk(root, &p, out);
                } else {
                    out.push(p.strip_prefix(root).unwrap().display().to_string());
                }
            }
        }
    }
    walk(dir, dir, &mut out);
    out.sort();
    out
}

const SMALL: &[&str] = &[
    "--episodes",
    "15",
    "--teacher-episodes",
    "40",
    "--seeds",
    "2",
];

#[test]
fn run_writes_csv_and_manifest_for_every_method() {
    let d = tempfile::tempdir().unwrap();
    let out = cadent(d.path())
        .args(["run", "dungeon_quest"])
        .args(SMALL)
        .assert()
        .success();
    let stdout = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert!(stdout.contains("cadent"), "{stdout}");
    for &m in cadent::learn::Method::ALL {
        for seed in 0..2 {
            let csv = d.path().join(format!(
                "results/dungeon_quest/{}/seed-{seed}.csv",
                m.name()
            ));
            let text = std::fs::read_to_string(&csv).unwrap();
            let mut lines = text.lines();
            assert_eq!(
                lines.next().unwrap(),
                "episode,return,steps,cumulative_steps,success,final_dfa_state,intrinsic_return,mean_trust"
            );
            assert_eq!(lines.count(), 15);
            let man: RunManifest =
                serde_json::from_str(&std::fs::read_to_string(csv.with_extension("json")).unwrap())
                    .unwrap();
            assert_eq!(man.method, m.name());
            assert_eq!(man.seed, seed);
            assert_eq!(man.config.learning.episodes, 15);
            assert_eq!(man.teacher.is_some(), m.needs_teacher());
        }
    }
    assert!(d.path().join("results/dungeon_quest/teacher.json").exists());
    assert!(d.path().join("results/dungeon_quest/dfa.dot").exists());
}

#[test]
fn same_seed_gives_byte_identical_csvs_for_any_thread_count() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let args = [
        "run",
        "blind_craftsman",
        "--method",
        "cadent,pd,no_transfer",
    ];
    cadent(a.path())
        .args(args)
        .args(SMALL)
        .args(["--threads", "1"])
        .assert()
        .success();
    cadent(b.path())
        .args(args)
        .args(SMALL)
        .args(["--threads", "2"])
        .assert()
        .success();
    let fa: Vec<String> = files(a.path())
        .into_iter()
        .filter(|f| f.ends_with(".csv"))
        .collect();
    // Six runs: their CSVs and their greedy evaluations (`seed-<n>.eval.csv`).
    assert_eq!(fa.len(), 12);
    assert_eq!(fa.iter().filter(|f| f.ends_with(".eval.csv")).count(), 6);
    for f in &fa {
        assert_eq!(
            std::fs::read(a.path().join(f)).unwrap(),
            std::fs::read(b.path().join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn finished_runs_are_not_recomputed() {
    let d = tempfile::tempdir().unwrap();
    let args = ["run", "dungeon_quest", "--method", "no_transfer"];
    cadent(d.path()).args(args).args(SMALL).assert().success();
    let csv = d
        .path()
        .join("results/dungeon_quest/no_transfer/seed-0.json");
    let before = std::fs::read(&csv).unwrap();
    let out = cadent(d.path()).args(args).args(SMALL).assert().success();
    assert!(String::from_utf8_lossy(&out.get_output().stdout).contains("2 already finished"));
    assert_eq!(std::fs::read(&csv).unwrap(), before, "manifest rewritten");
    // A different configuration is refused without --force.
    let out = cadent(d.path())
        .args(args)
        .args(SMALL)
        .args(["--set", "learning.alpha=0.3"])
        .assert()
        .code(2);
    assert!(String::from_utf8_lossy(&out.get_output().stderr).contains("--force"));
}

#[test]
fn trace_lines_replay_algorithm_1() {
    let d = tempfile::tempdir().unwrap();
    cadent(d.path())
        .args([
            "run",
            "dungeon_quest",
            "--method",
            "cadent",
            "--seeds",
            "1",
            "--episodes",
            "3",
        ])
        .args(["--teacher-episodes", "40", "--trace", "trace.jsonl"])
        .assert()
        .success();
    let text = std::fs::read_to_string(d.path().join("trace.jsonl")).unwrap();
    let man: RunManifest = serde_json::from_str(
        &std::fs::read_to_string(d.path().join("results/dungeon_quest/cadent/seed-0.json"))
            .unwrap(),
    )
    .unwrap();
    let x = man
        .config
        .transfer
        .for_method(cadent::learn::Method::Cadent);
    let (alpha, gamma) = (man.config.learning.alpha, man.config.learning.gamma);
    let mut table = std::collections::HashMap::new();
    let mut vol = std::collections::HashMap::new();
    let mut n = 0;
    for line in text.lines() {
        let r: TraceRecord = serde_json::from_str(line).unwrap();
        let q = |s, qq, a| *table.get(&(s, qq, a)).unwrap_or(&0.0);
        assert_eq!(r.q_before, q(r.s, r.q, r.a));
        let delta = r.r + gamma * r.max_next_q - r.q_before;
        assert_eq!(r.td_error, delta);
        let v0 = *vol.get(&(r.s, r.q, r.a)).unwrap_or(&x.v_init);
        let v = (1.0 - x.eta) * v0 + x.eta * delta.abs();
        assert_eq!(r.volatility, Some(v));
        vol.insert((r.s, r.q, r.a), v);
        let w = 1.0 / (1.0 + (x.k * (v - x.theta)).exp());
        assert_eq!(r.trust, w);
        assert_eq!(r.delta_q, w * delta + (1.0 - w) * (r.r_ad + r.g_pd));
        assert_eq!(r.q_after, r.q_before + alpha * r.delta_q);
        table.insert((r.s, r.q, r.a), r.q_after);
        n += 1;
    }
    assert_eq!(n as u64, man.diagnostics.updates);
}

/// Runs a command that must fail with exit code 2, mention `needle`, and write no result file.
fn rejects(args: &[&str], needle: &str) {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("bad.toml"), bad_file()).unwrap();
    std::fs::write(d.path().join("bad_dfa.toml"), bad_dfa_file()).unwrap();
    std::fs::write(d.path().join("bad_map.toml"), bad_map_file()).unwrap();
    let out = cadent(d.path()).args(args).assert().code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(
        err.contains(needle),
        "{args:?}: stderr does not mention `{needle}`:\n{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    let written: Vec<String> = files(d.path())
        .into_iter()
        .filter(|f| !f.ends_with(".toml"))
        .collect();
    assert!(written.is_empty(), "{args:?} wrote {written:?}");
}

fn builtin(name: &str) -> String {
    cadent::env::registry::env_file(name).unwrap().1.to_string()
}

fn bad_file() -> String {
    builtin("dungeon_quest").replace("[learning]", "[learning]\nbogus_key = 3")
}

fn bad_dfa_file() -> String {
    let t = builtin("dungeon_quest");
    // Point the first transition at a state that does not exist.
    let i = t.find("to = \"").expect("a transition");
    format!("{}to = \"nowhere{}", &t[..i], &t[i + 6..])
}

fn bad_map_file() -> String {
    let t = builtin("dungeon_quest");
    let i = t.find("[target]").unwrap();
    let (head, tail) = t.split_at(i);
    let re = tail.replacen("map = \"", "map = \"missing_", 1);
    format!("{head}{re}")
}

#[test]
fn bad_input_is_rejected_with_exit_code_2() {
    rejects(&["run", "no_such_env"], "unknown environment `no_such_env`");
    rejects(
        &["run", "dungeon_quest", "--method", "magic"],
        "possible values",
    );
    rejects(&["run", "dungeon_quest", "--seeds", "0"], "--seeds");
    rejects(&["run", "dungeon_quest", "--seeds", "x"], "invalid value");
    rejects(&["run", "dungeon_quest", "--threads", "0"], "--threads");
    rejects(
        &["run", "dungeon_quest", "--set", "learning.alpha=1.5"],
        "learning.alpha",
    );
    rejects(
        &["run", "dungeon_quest", "--set", "learning.alpha=nan"],
        "not a finite number",
    );
    rejects(
        &["run", "dungeon_quest", "--set", "learning.alpha=abc"],
        "learning.alpha",
    );
    rejects(
        &["run", "dungeon_quest", "--set", "lerning.alpha=0.1"],
        "unknown field `lerning`, expected one of `env`",
    );
    rejects(
        &["run", "dungeon_quest", "--set", "transfer.cadnet.k=1"],
        "unknown field `cadnet`",
    );
    rejects(
        &["run", "dungeon_quest", "--set", "learning.alfa=0.1"],
        "unknown field `alfa`",
    );
    rejects(
        &["run", "dungeon_quest", "--set", "learning.alpha"],
        "KEY=VALUE",
    );
    rejects(
        &["run", "dungeon_quest", "--set", "transfer.eta=0"],
        "transfer.eta",
    );
    rejects(
        &["run", "dungeon_quest", "--set", "teacher.tau=-1"],
        "teacher.tau",
    );
    rejects(
        &["run", "dungeon_quest", "--episodes", "0"],
        "learning.episodes",
    );
    rejects(&["run", "bad.toml"], "bogus_key");
    rejects(&["run", "bad_dfa.toml"], "undefined state `nowhere");
    rejects(&["run", "bad_map.toml"], "missing_");
    rejects(
        &["dfa", "dungeon_quest", "--format", "jpeg"],
        "possible values",
    );
    // A picture needs a file to go to.
    rejects(
        &["dfa", "dungeon_quest", "--format", "png"],
        "--out FILE.png",
    );
    rejects(
        &["rollout", "dungeon_quest", "--actions", "0,99"],
        "action 99",
    );
    rejects(
        &["rollout", "dungeon_quest", "--policy", "teacher"],
        "no teacher",
    );
}

#[test]
fn dfa_exports_dot_and_text() {
    let d = tempfile::tempdir().unwrap();
    let out = cadent(d.path())
        .args(["dfa", "dungeon_quest", "--format", "dot"])
        .assert()
        .success();
    let dot = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert!(dot.starts_with("digraph"));
    assert!(dot.contains("doublecircle"));
    let out = cadent(d.path())
        .args(["dfa", "blind_craftsman"])
        .assert()
        .success();
    assert!(String::from_utf8_lossy(&out.get_output().stdout).contains("initial:"));
}

#[test]
fn envs_lists_every_builtin_environment() {
    let d = tempfile::tempdir().unwrap();
    let out = cadent(d.path()).arg("envs").assert().success();
    let s = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    for name in cadent::env::registry::env_names() {
        assert!(s.contains(name), "{s}");
    }
}

/// Splits a row of `cadent envs`' table into its cells (columns are joined by
/// at least two spaces; no cell holds two spaces in a row).
fn table_cells(line: &str) -> Vec<String> {
    line.split("  ")
        .map(str::trim)
        .filter(|c| !c.is_empty())
        .map(str::to_string)
        .collect()
}

/// Every number `cadent envs` prints is what the environment itself reports:
/// size, action count, observation length, tabular states, |Q|, the product
/// and the step limit, for every built-in environment and variant.
#[test]
fn envs_table_matches_what_each_environment_reports() {
    let d = tempfile::tempdir().unwrap();
    let out = cadent(d.path()).arg("envs").assert().success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    let mut lines = text.lines();
    let header = table_cells(lines.next().unwrap());
    assert_eq!(
        header,
        [
            "ENV",
            "VARIANT",
            "SIZE",
            "ACTIONS",
            "OBS",
            "STATES",
            "|Q|",
            "STATES×|Q|",
            "MAX_STEPS"
        ]
    );
    let mut seen = Vec::new();
    for line in lines.by_ref().take_while(|l| !l.is_empty()) {
        let c = table_cells(line);
        assert_eq!(c.len(), header.len(), "{line}");
        let cfg = cadent::EnvConfig::load(&c[0], &[]).unwrap();
        let v = match c[1].as_str() {
            "source" => cadent::Variant::Source,
            "target" => cadent::Variant::Target,
            other => panic!("variant `{other}` in {line}"),
        };
        let env = cfg.build(v).unwrap();
        let s = env.spec();
        let q = cfg.dfa.n_states();
        let want = [
            s.size.clone(),
            s.n_actions().to_string(),
            s.obs.len().to_string(),
            s.n_states.to_string(),
            q.to_string(),
            (s.n_states * q).to_string(),
            s.max_steps.to_string(),
        ];
        assert_eq!(c[2..], want, "{line}");
        seen.push((c[0].clone(), c[1].clone()));
    }
    let mut expected: Vec<(String, String)> = cadent::env::registry::env_names()
        .into_iter()
        .flat_map(|n| ["source", "target"].map(|v| (n.to_string(), v.to_string())))
        .collect();
    expected.sort();
    seen.sort();
    assert_eq!(
        seen, expected,
        "one row per built-in environment and variant"
    );
    let kinds = cadent::env::EnvKind::ALL.map(|k| k.name()).join(", ");
    assert!(text.contains(&format!("kinds: {kinds}\n")), "{text}");
}

#[test]
fn rollout_is_reproducible_and_follows_the_action_list() {
    let d = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let out = cadent(d.path()).args(args).assert().success();
        String::from_utf8_lossy(&out.get_output().stdout).to_string()
    };
    let a = run(&[
        "rollout",
        "dungeon_quest",
        "--policy",
        "random",
        "--seed",
        "4",
        "--steps",
        "50",
    ]);
    let b = run(&[
        "rollout",
        "dungeon_quest",
        "--policy",
        "random",
        "--seed",
        "4",
        "--steps",
        "50",
    ]);
    assert_eq!(a, b);
    assert_eq!(a.lines().count(), 51);
    assert!(a.lines().next().unwrap().starts_with("t,action,"));
    let c = run(&["rollout", "dungeon_quest", "--actions", "1,1,2,4"]);
    let acts: Vec<&str> = c
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    assert_eq!(acts, ["1", "1", "2", "4"]);
}

#[test]
fn a_copied_and_edited_builtin_file_still_runs() {
    let d = tempfile::tempdir().unwrap();
    let sub = d.path().join("mine");
    std::fs::create_dir(&sub).unwrap();
    let text =
        builtin("dungeon_quest").replace("name = \"dungeon_quest\"", "name = \"my_dungeon\"");
    std::fs::write(sub.join("my_dungeon.toml"), text).unwrap();
    cadent(d.path())
        .args([
            "run",
            "mine/my_dungeon.toml",
            "--method",
            "no_transfer",
            "--seeds",
            "1",
            "--episodes",
            "3",
        ])
        .assert()
        .success();
    assert!(d
        .path()
        .join("results/my_dungeon/no_transfer/seed-0.csv")
        .exists());
}

#[test]
fn render_draws_the_layout_and_a_rollout() {
    let d = tempfile::tempdir().unwrap();
    cadent(d.path())
        .args([
            "render",
            "dungeon_quest",
            "--variant",
            "source",
            "--rollout-policy",
            "random",
            "--out",
            "dq.svg",
        ])
        .assert()
        .success();
    let svg = std::fs::read_to_string(d.path().join("dq.svg")).unwrap();
    assert!(svg.starts_with("<svg"));
    for name in ["rollout", "key", "chest", "shield", "dragon"] {
        assert!(svg.contains(name), "legend lacks {name}");
    }
    cadent(d.path())
        .args(["render", "blind_craftsman", "--out", "bc.png"])
        .assert()
        .success();
    assert!(std::fs::read(d.path().join("bc.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
    let out = cadent(d.path())
        .args(["render", "dungeon_quest", "--out", "x.jpg"])
        .assert()
        .code(2);
    assert!(String::from_utf8_lossy(&out.get_output().stderr).contains(".svg or .png"));
    assert!(!d.path().join("x.jpg").exists());
}

/// The points of the longest polyline an SVG draws in `stroke` (`#rrggbb`).
fn polyline_points(svg: &str, stroke: &str) -> Vec<(f64, f64)> {
    svg.split("<polyline")
        .skip(1)
        .map(|p| &p[..p.find("/>").unwrap()])
        .filter(|p| p.contains(&format!("stroke=\"{stroke}\"")))
        .map(|p| {
            let start = p.find("points=\"").unwrap() + "points=\"".len();
            let end = start + p[start..].find('"').unwrap();
            p[start..end]
                .split_whitespace()
                .map(|xy| {
                    let (x, y) = xy.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect::<Vec<(f64, f64)>>()
        })
        .max_by_key(|p| p.len())
        .unwrap_or_default()
}

/// `cadent render ENV --rollout-policy random` draws the path of the very
/// episode `cadent rollout ENV --policy random` plays with the same seed: one
/// point for the start and one per step, each the image of the step's `(x, y)`
/// under one affine map (the chart's axes), to the pixel.
fn render_draws_the_rollout_of(env: &str, seed: &str) {
    let d = tempfile::tempdir().unwrap();
    cadent(d.path())
        .args(["render", env, "--rollout-policy", "random", "--seed", seed])
        .args(["--out", "x.svg"])
        .assert()
        .success();
    let svg = std::fs::read_to_string(d.path().join("x.svg")).unwrap();
    // The rollout is drawn in crimson, RGB(220, 20, 60) (src/plot/render.rs).
    let path = polyline_points(&svg, "#DC143C");
    let out = cadent(d.path())
        .args(["rollout", env, "--policy", "random", "--seed", seed])
        .assert()
        .success();
    let csv = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (ix, iy) = (col("x"), col("y"));
    let steps: Vec<(f64, f64)> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[ix].parse().unwrap(), f[iy].parse().unwrap())
        })
        .collect();
    assert!(steps.len() > 10, "{env}: {} steps", steps.len());
    assert_eq!(
        path.len(),
        steps.len() + 1,
        "{env}: the drawn path has one point per rollout step plus the start"
    );
    // Fit the axis maps on the extreme steps, then check every step.
    let fit = |get: fn(&(f64, f64)) -> f64| {
        let (lo, hi) = (0..steps.len()).fold((0, 0), |(lo, hi), i| {
            let v = get(&steps[i]);
            (
                if v < get(&steps[lo]) { i } else { lo },
                if v > get(&steps[hi]) { i } else { hi },
            )
        });
        let span = get(&steps[hi]) - get(&steps[lo]);
        assert!(span > 0.0, "{env}: the rollout should move along both axes");
        let a = (get(&path[hi + 1]) - get(&path[lo + 1])) / span;
        (a, get(&path[lo + 1]) - a * get(&steps[lo]))
    };
    let (ax, bx) = fit(|p| p.0);
    let (ay, by) = fit(|p| p.1);
    assert!(ax > 0.0 && ay < 0.0, "{env}: x grows right, y grows up");
    for (t, (&(x, y), &(px, py))) in steps.iter().zip(&path[1..]).enumerate() {
        assert!(
            (ax * x + bx - px).abs() <= 1.5 && (ay * y + by - py).abs() <= 1.5,
            "{env}: step {t} at ({x}, {y}) is drawn at ({px}, {py})"
        );
    }
}

#[test]
fn render_draws_the_rollout_path_of_a_grid_world() {
    render_draws_the_rollout_of("dungeon_quest", "3");
}

#[test]
fn render_draws_the_rollout_path_of_a_physics_world() {
    render_draws_the_rollout_of("warehouse_robotics", "5");
}

/// `--out` naming a file, or `--trace` naming a directory, is an input error
/// that names the path and says what is wrong, before anything is written.
#[test]
fn unusable_output_paths_are_input_errors() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("afile"), "x").unwrap();
    std::fs::create_dir(d.path().join("adir")).unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &["run", "dungeon_quest", "--out", "afile"],
            "--out afile: is a file",
        ),
        (&["experiment", "--out", "afile"], "--out afile: is a file"),
        (
            &["tune", "dungeon_quest", "--out", "afile/x"],
            "afile is a file",
        ),
        (
            &["teacher", "dungeon_quest", "--out", "afile"],
            "--out afile: is a file",
        ),
        (
            &["run", "dungeon_quest", "--trace", "adir"],
            "--trace adir: is a directory",
        ),
        (
            &["rollout", "dungeon_quest", "--out", "adir"],
            "--out adir: is a directory",
        ),
        (
            &["merge", "--out", "afile", "adir"],
            "--out afile: is a file",
        ),
    ];
    for (args, needle) in cases {
        let o = cadent(d.path()).args(*args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(needle), "{args:?}: {e}");
    }
    let mut names: Vec<String> = std::fs::read_dir(d.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["adir", "afile"], "nothing else was written");
    assert_eq!(std::fs::read_dir(d.path().join("adir")).unwrap().count(), 0);
}
