//! `cadent sweep` over several keys and `cadent misleading`: refusals of bad
//! input (exit 2, naming the key and what is allowed, nothing written), one
//! teacher per source value trained once and reused, the grid report and
//! its heatmaps.

mod common;

use common::{ok, refused};

const SMALL: [&str; 6] = ["--method", "ad", "--seeds", "2", "--episodes", "10"];

#[test]
fn bad_sweep_input_is_refused_naming_the_key_and_writing_nothing() {
    let d = tempfile::tempdir().unwrap();
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["--param", "target.nonsense=1,2"],
            &["target.nonsense", "not a number in"],
        ),
        (
            &["--param", "learning.alpha=0.1,0.2"],
            &["learning.alpha", "source.", "target."],
        ),
        (&["--param", "target.slip=0,1.5"], &["slip", "[0, 1)"]),
        (
            &["--sample", "3", "--param", "target.slip=0.5:0.1"],
            &["target.slip", "lo < hi"],
        ),
        (
            &["--sample", "3", "--param", "target.slip=0:1.5"],
            &["target.slip=0:1.5", "slip"],
        ),
        (
            &[
                "--param",
                "target.slip=0,0.1",
                "--param",
                "source.slip=0",
                "--zip",
            ],
            &["--zip", "2 values", "1"],
        ),
        (
            &[
                "--param",
                "target.slip=0,0.1",
                "--param",
                "source.slip=0,0.1",
                "--param",
                "target.max_steps=100,200",
                "--param",
                "source.max_steps=100,200",
            ],
            &["at most 3 keys", "--zip"],
        ),
        (
            &["--param", "target.slip=0,x"],
            &["target.slip", "`x` is not a number"],
        ),
        (
            &["--param", "target.slip=0,0.1", "--param", "target.slip=0.2"],
            &["given twice"],
        ),
    ];
    for (extra, what) in cases {
        let mut a = vec!["sweep", "dungeon_quest"];
        a.extend_from_slice(extra);
        a.extend_from_slice(&SMALL);
        a.extend(["--out", "out"]);
        refused(d.path(), &a, what);
        assert!(!d.path().join("out").exists(), "{extra:?}: nothing written");
    }
}

#[test]
fn a_source_key_trains_one_teacher_per_value_and_reuses_them() {
    let d = tempfile::tempdir().unwrap();
    let mut a = vec![
        "sweep",
        "dungeon_quest",
        "--param",
        "source.slip=0,0.05,0.1",
        "--out",
        "out",
    ];
    a.extend_from_slice(&SMALL);
    ok(d.path(), &a);
    let env = d.path().join("out/dungeon_quest");
    // The file's own value (0) uses the base teacher; the others get their own.
    let mut teachers: Vec<_> = std::fs::read_dir(env.join("teachers"))
        .unwrap()
        .flatten()
        .map(|e| e.path().join("dungeon_quest/teacher.json"))
        .collect();
    teachers.sort();
    teachers.push(env.join("teacher.json"));
    assert_eq!(teachers.len(), 3, "{teachers:?}");
    let hashes: std::collections::BTreeSet<String> = teachers
        .iter()
        .map(|t| {
            let v: serde_json::Value = serde_json::from_slice(&std::fs::read(t).unwrap()).unwrap();
            v["teacher_hash"].as_str().unwrap().to_string()
        })
        .collect();
    assert_eq!(hashes.len(), 3, "three different source tasks");
    let before: Vec<_> = teachers
        .iter()
        .map(|t| std::fs::metadata(t).unwrap().modified().unwrap())
        .collect();
    let report = std::fs::read(env.join("sweep-source.slip.json")).unwrap();
    ok(d.path(), &a);
    let after: Vec<_> = teachers
        .iter()
        .map(|t| std::fs::metadata(t).unwrap().modified().unwrap())
        .collect();
    assert_eq!(before, after, "the rerun reuses every teacher");
    assert_eq!(
        report,
        std::fs::read(env.join("sweep-source.slip.json")).unwrap()
    );
}

#[test]
fn a_two_key_grid_reports_every_cell_and_draws_a_heatmap_per_method() {
    let d = tempfile::tempdir().unwrap();
    let a = vec![
        "sweep",
        "dungeon_quest",
        "--param",
        "target.slip=0,0.1",
        "--param",
        "target.max_steps=300,500",
        "--out",
        "out",
        "--method",
        "ad,pd",
        "--seeds",
        "2",
        "--episodes",
        "10",
    ];
    ok(d.path(), &a);
    let env = d.path().join("out/dungeon_quest");
    let r: serde_json::Value = serde_json::from_slice(
        &std::fs::read(env.join("sweep-target.slip+target.max_steps.json")).unwrap(),
    )
    .unwrap();
    let cells = r["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 4);
    for c in cells {
        let pts = c["points"].as_array().unwrap();
        let names: Vec<&str> = pts.iter().map(|p| p["method"].as_str().unwrap()).collect();
        assert_eq!(names, ["ad", "pd"], "every method but the reference");
        for p in pts {
            assert_eq!(p["gain"]["per_seed"].as_array().unwrap().len(), 2);
        }
    }
    for m in ["ad", "pd"] {
        let svg = std::fs::read_to_string(env.join(format!(
            "figures/sweep-target.slip+target.max_steps-{m}.svg"
        )))
        .unwrap();
        assert!(svg.contains("<svg"), "{m}");
    }
    assert!(env.join("sweep-target.slip+target.max_steps.md").is_file());
}

/// `cadent misleading` end to end on a small budget: both teachers act
/// alone on the target through χ (the greedy return a misleading source must
/// lower), every method's gain is measured with each, and good − misleading
/// is reported per seed with its interval. The teacher-alone figures are
/// replayed here from the saved teachers.
#[test]
fn misleading_measures_the_mapped_teachers_on_the_target_and_their_difference() {
    use cadent::learn::mapped::MappedTeacher;
    use cadent::learn::student::evaluate_greedy;
    use cadent::store::{read_teacher_with_q, Layout};
    let d = tempfile::tempdir().unwrap();
    let out = ok(
        d.path(),
        &[
            "misleading",
            "dungeon_quest",
            "--source-set",
            "source.map=dungeon_quest_source_moved.txt",
            "--method",
            "q_reuse",
            "--seeds",
            "3",
            "--episodes",
            "10",
            "--out",
            "out",
        ],
    )
    .stdout;
    let env = d.path().join("out/dungeon_quest");
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(env.join("misleading.json")).unwrap()).unwrap();
    let cells = r["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 2);
    let alone = |c: &serde_json::Value| -> Vec<f64> {
        c["teacher_on_target"]["per_seed"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    // Replay: the saved teacher of each cell, greedy through χ on the target.
    let replay = |layout: Layout, overrides: &[String]| -> Vec<f64> {
        let cfg = cadent::EnvConfig::load("dungeon_quest", overrides).unwrap();
        let (artifact, q) = read_teacher_with_q(&layout, "dungeon_quest")
            .unwrap()
            .unwrap();
        let m = MappedTeacher::new(&q, cfg.mapping_table().unwrap(), artifact.tau);
        let table = cadent::learn::QTable::from_values(
            m.n_states(),
            m.n_q(),
            m.n_actions(),
            m.values().to_vec(),
        );
        let mut e = cfg.build(cadent::env::Variant::Target).unwrap();
        let n = cfg.file.learning.eval_episodes;
        (0..3)
            .map(|seed| {
                evaluate_greedy(&mut *e, &cfg, &table, seed, 0, n)
                    .unwrap()
                    .ret
            })
            .collect()
    };
    let good = alone(&cells[0]);
    assert_eq!(good, replay(Layout::new(d.path().join("out")), &[]));
    let teachers: Vec<_> = std::fs::read_dir(env.join("teachers"))
        .unwrap()
        .flatten()
        .collect();
    assert_eq!(teachers.len(), 1, "one teacher for the changed source");
    let bad = alone(&cells[1]);
    assert_eq!(
        bad,
        replay(
            Layout::new(teachers[0].path()),
            &["source.map=dungeon_quest_source_moved.txt".to_string()]
        )
    );
    // good − misleading, paired by seed.
    let diff = &r["difference"];
    let per_seed: Vec<f64> = diff["teacher_on_target"]["per_seed"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let want: Vec<f64> = good.iter().zip(&bad).map(|(g, b)| g - b).collect();
    assert_eq!(per_seed, want);
    let gains = diff["gains"].as_array().unwrap();
    assert_eq!(gains.len(), 1);
    assert_eq!(gains[0][0], "q_reuse");
    for needle in [
        "teacher alone on the target",
        "good − misleading, teacher alone:",
        "good − misleading, q_reuse:",
    ] {
        assert!(out.contains(needle), "{needle}:\n{out}");
    }
    let md = std::fs::read_to_string(env.join("misleading.md")).unwrap();
    assert!(
        md.contains("| teacher alone (greedy return through χ) |"),
        "{md}"
    );
    assert!(md.contains("good − misleading |"), "{md}");
}

/// Greedy evaluation, hand-computed: on a one-row corridor with no slip, a
/// table whose greedy action is `noop` everywhere stands still until the
/// step limit, so each of its episodes returns 12 step costs and fails; one
/// whose greedy action is `interact` does the same on the start tile, which
/// holds nothing.
#[test]
fn greedy_evaluation_on_a_hand_computed_case() {
    use cadent::learn::student::evaluate_greedy;
    let d = tempfile::tempdir().unwrap();
    let map = d.path().join("tiny.txt");
    std::fs::write(&map, "#######\n#SKCPD#\n#######\n").unwrap();
    let cfg = cadent::EnvConfig::load(
        "dungeon_quest",
        &[
            format!("target.map={}", map.display()),
            "target.slip=0".into(),
            "target.max_steps=12".into(),
        ],
    )
    .unwrap();
    let mut e = cfg.build(cadent::env::Variant::Target).unwrap();
    let n_s = cfg
        .state_space(cadent::env::Variant::Target)
        .unwrap()
        .n_states();
    let (n_q, n_a) = (cfg.dfa.n_states(), 6);
    let prefer = |a: usize| {
        let mut t = cadent::learn::QTable::new(n_s, n_q, n_a, 0.0);
        for s in 0..n_s {
            for q in 0..n_q {
                t.set(s, q, a, 1.0);
            }
        }
        t
    };
    let step = cfg.file.rewards.step;
    let twelve = (0..12).fold(0.0, |r, _| r + step);
    for a in [4, 5] {
        let row = evaluate_greedy(&mut *e, &cfg, &prefer(a), 3, 0, 4).unwrap();
        assert_eq!(
            (row.ret, row.success_rate, row.steps),
            (twelve, 0.0, 12.0),
            "action {a}"
        );
    }
}

/// The environment files' built-in misleading studies (`[misleading]`,
/// `cadent misleading ENV` without `--source-set`): on the grids the study's
/// target is the source map with slip, where the file's teacher acting alone
/// through χ completes the task and the misleading source's teacher does
/// clearly worse, seed by seed. Both cells' runs sit under
/// `<env>/misleading/<label>/`, the experiment's own runs untouched.
#[test]
fn the_built_in_grid_studies_have_teachers_that_measurably_mislead() {
    for env_name in ["blind_craftsman", "dungeon_quest"] {
        let d = tempfile::tempdir().unwrap();
        let args = [
            "misleading",
            env_name,
            "--method",
            "q_reuse",
            "--seeds",
            "3",
            "--episodes",
            "5",
            "--out",
            "out",
        ];
        ok(d.path(), &args);
        let env = d.path().join("out").join(env_name);
        let r: serde_json::Value =
            serde_json::from_slice(&std::fs::read(env.join("misleading.json")).unwrap()).unwrap();
        let cfg = cadent::EnvConfig::load(env_name, &[]).unwrap();
        let target: Vec<String> = r["plan"]["target"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap().to_string())
            .collect();
        assert_eq!(target, cfg.file.misleading.set, "{env_name}");
        let cells = r["cells"].as_array().unwrap();
        assert_eq!(
            cells[1]["overrides"].as_array().unwrap().len(),
            cfg.file.misleading.source.len()
        );
        let seeds = |c: &serde_json::Value, k: &str| -> Vec<f64> {
            c["teacher_on_target"][k]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        };
        let (good, bad) = (seeds(&cells[0], "per_seed"), seeds(&cells[1], "per_seed"));
        assert_eq!(seeds(&cells[0], "success"), vec![1.0; 3], "{env_name}");
        for (g, b) in good.iter().zip(&bad) {
            assert!(g - b > 50.0, "{env_name}: good {good:?} misleading {bad:?}");
        }
        let low = r["difference"]["teacher_on_target"]["interval"]["low"]
            .as_f64()
            .unwrap();
        assert!(low > 0.0, "{env_name}: the interval excludes 0");
        for label in ["good", "misleading"] {
            let csv = env
                .join("misleading")
                .join(label)
                .join(env_name)
                .join("q_reuse/seed-0.csv");
            assert!(csv.exists(), "{}", csv.display());
        }
        assert!(
            !env.join("q_reuse").exists(),
            "the ordinary tree is not used"
        );
        let md = std::fs::read_to_string(env.join("misleading.md")).unwrap();
        assert!(md.contains("The study's target"), "{md}");
    }
}

/// Every built-in environment but the classic car has a built-in study
/// whose cells load: its source change changes the teacher's source, its
/// target (where it has one) changes the student's world and leaves the
/// teacher's alone, and the table is never part of the configuration hash.
#[test]
fn every_built_in_misleading_table_loads_and_changes_the_right_side() {
    for env_name in common::TASK_WORLDS {
        let base = cadent::EnvConfig::load(env_name, &[]).unwrap();
        let m = base.file.misleading.clone();
        assert!(!m.source.is_empty(), "{env_name}");
        let study = cadent::EnvConfig::load(env_name, &m.set).unwrap();
        assert_eq!(study.teacher_hash(), base.teacher_hash(), "{env_name}");
        assert_eq!(study.hash() == base.hash(), m.set.is_empty(), "{env_name}");
        let mut o = m.set.clone();
        o.extend(m.source.iter().cloned());
        let bad = cadent::EnvConfig::load(env_name, &o).unwrap();
        assert_ne!(bad.teacher_hash(), base.teacher_hash(), "{env_name}");
        study.mapping_table().unwrap();
        let other = cadent::EnvConfig::load(
            env_name,
            &["misleading.source=[\"source.max_steps=7\"]".to_string()],
        )
        .unwrap();
        assert_eq!(other.hash(), base.hash(), "{env_name}: not hashed");
    }
}

#[test]
fn a_bad_misleading_table_is_refused_naming_the_key() {
    let d = tempfile::tempdir().unwrap();
    let cases: &[(&str, &[&str])] = &[
        (
            "misleading.source=[\"target.slip=0.1\"]",
            &["misleading.source", "source.KEY=VALUE"],
        ),
        (
            "misleading.set=[\"source.slip=0.1\"]",
            &["misleading.set", "target.KEY=VALUE or mapping.KEY=VALUE"],
        ),
        ("misleading.source=[]", &["misleading.source", "is empty"]),
        (
            "misleading.set=[\"target.slip=7\"]",
            &["[misleading] set", "slip"],
        ),
        ("misleading.nonsense=1", &["nonsense"]),
    ];
    for (set, what) in cases {
        let a = [
            "misleading",
            "dungeon_quest",
            "--set",
            set,
            "--method",
            "q_reuse",
            "--seeds",
            "2",
            "--episodes",
            "5",
            "--out",
            "out",
        ];
        refused(d.path(), &a, what);
        assert!(!d.path().join("out").exists(), "{set}: nothing written");
    }
    refused(
        d.path(),
        &["misleading", "mountain_car", "--out", "out"],
        &["no built-in misleading study", "--source-set"],
    );
}
