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
