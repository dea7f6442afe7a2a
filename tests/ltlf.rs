//! LTLf task specifications (`[task] ltlf`, `--ltlf`, docs/AUTOMATA.md): the
//! compiled automaton agrees with a brute-force evaluator of the finite-trace
//! semantics on every trace up to length 6; every built-in environment's
//! formula compiles to its hand-written automaton; a run with `--ltlf` is the
//! run with the file's `[dfa]`, byte for byte; bad formulas are exit 2 with
//! the column.

use cadent::config::{ltlf_override, EnvConfig};
use cadent::dfa::equivalence::compare;
use cadent::dfa::ltlf::parse::{parse, Formula};
use cadent::dfa::ltlf::{compile, trace_automaton};
use cadent::dfa::words;
use cadent::env::registry;

mod common;

use common::{ok, refused, tree};

/// The LTLf semantics, written out (De Giacomo & Vardi 2013, extended to
/// the empty suffix): whether `f` holds of the trace `w` from step `i`
/// (`i == w.len()` is the empty rest). `None` is a step without a label.
fn holds(f: &Formula, w: &[Option<usize>], i: usize) -> bool {
    use Formula::*;
    let n = w.len();
    match f {
        True => true,
        False => false,
        Atom(a) => i < n && w[i] == Some(*a),
        Not(g) => !holds(g, w, i),
        And(a, b) => holds(a, w, i) && holds(b, w, i),
        Or(a, b) => holds(a, w, i) || holds(b, w, i),
        Implies(a, b) => !holds(a, w, i) || holds(b, w, i),
        Iff(a, b) => holds(a, w, i) == holds(b, w, i),
        Next(g) => i + 1 < n && holds(g, w, i + 1),
        WeakNext(g) => i + 1 >= n || holds(g, w, i + 1),
        Finally(g) => (i..n).any(|j| holds(g, w, j)),
        Globally(g) => (i..n).all(|j| holds(g, w, j)),
        Until(a, b) => (i..n).any(|j| holds(b, w, j) && (i..j).all(|k| holds(a, w, k))),
        Release(a, b) => (i..n).all(|j| holds(b, w, j) || (i..j).any(|k| holds(a, w, k))),
    }
}

fn abc() -> Vec<String> {
    ["a", "b", "c"].iter().map(|s| s.to_string()).collect()
}

/// Formulas over {a, b, c}, the states of their minimal automaton over the
/// steps of a trace (the labels and the step without one), and whether they
/// compile to a task automaton (they do not when a step without a label
/// changes the verdict).
const TABLE: &[(&str, usize, bool)] = &[
    // "some step is a": not yet, and then for good.
    ("F a", 2, true),
    // "no step is a": a rejecting sink after an a (accepts the empty trace).
    ("G !a", 2, true),
    ("a", 3, false),
    ("!a", 3, false),
    ("X a", 4, false),
    ("WX a", 4, false),
    // "a at a step other than the first": a leading step without a label counts.
    ("X F a", 3, false),
    ("a U b", 3, false),
    ("!b U a", 3, true),
    ("(a | b) U c", 3, false),
    ("!c R a", 3, false),
    ("F a & F b", 4, true),
    ("F (a & F b)", 3, true),
    ("F (a & X F b)", 3, true),
    ("F a -> F b", 3, true),
    ("F a <-> F b", 4, true),
    ("G (a -> F b)", 2, true),
    ("G (a -> X b)", 3, false),
    ("F (a & WX false)", 2, false),
    ("G F a", 2, false),
    ("F G !a", 2, false),
    ("(!c U a) & (!c U b) & F c", 6, true),
    ("true", 1, true),
];

#[test]
fn compiled_automata_agree_with_the_semantics_on_every_trace_up_to_length_6() {
    let labels = abc();
    for &(text, states, task) in TABLE {
        let f = parse(text, &labels).unwrap();
        let (m, _) = trace_automaton(text, &labels).unwrap();
        assert_eq!(m.delta.len(), states, "{text}: states");
        for w in words(labels.len() + 1, 6) {
            let trace: Vec<Option<usize>> = w.iter().map(|&l| (l < 3).then_some(l)).collect();
            let q = w.iter().fold(0, |q, &l| m.delta[q][l]);
            assert_eq!(m.accepting[q], holds(&f, &trace, 0), "{text} on {trace:?}");
        }
        let c = compile(text, &labels);
        assert_eq!(c.is_ok(), task, "{text}: {c:?}");
        if let Ok(c) = c {
            // The task automaton is the trace automaton without the steps
            // without a label: the same verdict on every label word.
            let d = c.dfa();
            assert_eq!(d.n_states(), states, "{text}");
            for w in words(labels.len(), 6) {
                let trace: Vec<Option<usize>> = w.iter().map(|&l| Some(l)).collect();
                let q = w.iter().fold(d.initial(), |q, &l| d.next(q, l));
                assert_eq!(d.is_accepting(q), holds(&f, &trace, 0), "{text} on {w:?}");
                // Rejecting: no continuation is accepted.
                let dead = !words(labels.len(), 3).iter().any(|v| {
                    let mut t = trace.clone();
                    t.extend(v.iter().map(|&l| Some(l)));
                    holds(&f, &t, 0)
                });
                if d.is_rejecting(q) {
                    assert!(dead, "{text}: {w:?} is rejecting but can be accepted");
                }
            }
        }
    }
}

#[test]
fn bad_formulas_are_errors_with_the_column_and_what_is_wrong() {
    let labels = abc();
    let cases: &[(&str, Option<usize>, &str)] = &[
        ("F (a & )", Some(8), "expected a formula"),
        ("F (a & b", Some(9), "close the `(` at column 3"),
        (
            "F d",
            Some(3),
            "unknown label `d`; the labels of this environment are: a, b, c",
        ),
        ("a b", Some(3), "expected an operator"),
        ("false", None, "accepts no trace"),
        ("F a & G !a", None, "accepts no trace"),
        ("X a", None, "counts steps without a label"),
    ];
    for &(text, column, says) in cases {
        let e = compile(text, &labels).unwrap_err();
        assert_eq!(e.column, column, "{text}: {e:?}");
        assert!(e.message.contains(says), "{text}: {e:?}");
    }
    let e = compile("F (a & )", &labels).unwrap_err();
    assert_eq!(
        e.describe("F (a & )"),
        format!("column 8: {}\n    F (a & )\n           ^", e.message)
    );
}

#[test]
fn every_builtin_formula_compiles_to_the_hand_written_automaton() {
    for name in registry::env_names() {
        let file = EnvConfig::load(name, &[]).unwrap();
        let formula = file
            .file
            .task
            .ltlf
            .clone()
            .expect("every built-in states its formula");
        let labels = file.dfa.labels().to_vec();
        let c = compile(&formula, &labels).unwrap();
        let cmp = compare(&c.dfa(), &file.dfa, 0);
        assert!(cmp.equivalent(), "{name}: {cmp:?}");
        // Compiled from the formula alone (--ltlf), named after the file's.
        let with = EnvConfig::load(name, &[ltlf_override(&formula)]).unwrap();
        assert!(with.dfa_from_task());
        if name == "blind_craftsman" {
            // The `w` states (carrying wood) merge with their tool count.
            assert_eq!(with.dfa.state_names(), ["t0", "t1", "t2", "t3", "done"]);
            assert!(compare(&with.dfa, &file.dfa, 0).equivalent());
        } else {
            assert_eq!(
                with.file.dfa, file.file.dfa,
                "{name}: the file's [dfa] itself"
            );
            assert_eq!(with.dfa, file.dfa, "{name}");
        }
        // The formula is part of the configuration only when it is the task.
        assert_ne!(with.hash(), file.hash(), "{name}");
        let mut plain = file.file.clone();
        plain.task = Default::default();
        // `[misleading]` is a study's plan, never hashed.
        plain.misleading = Default::default();
        assert_eq!(file.hash(), cadent::config::hash_json(&plain), "{name}");
    }
}

#[test]
fn a_formula_that_disagrees_with_the_written_dfa_is_refused_on_load() {
    let e = EnvConfig::load("dungeon_quest", &["task.ltlf=\"F dragon\"".into()]).unwrap_err();
    let e = e.to_string();
    assert!(
        e.contains("task.ltlf") && e.contains("not equivalent to the file's [dfa]"),
        "{e}"
    );
    assert!(
        e.contains("[dragon] are accepted by the formula and rejected by the [dfa]"),
        "{e}"
    );
    // A changed automaton is the task: the formula goes, the hash is as
    // without one.
    let c = EnvConfig::load(
        "mountain_car_collection",
        &["dfa.accepting=[\"psd\", \"done\"]".into()],
    )
    .unwrap();
    assert!(c.file.task.is_empty() && !c.dfa_from_task());
}

#[test]
fn a_file_with_only_a_formula_learns_with_its_compiled_automaton() {
    let dir = tempfile::tempdir().unwrap();
    let builtin = EnvConfig::load("dungeon_quest", &[]).unwrap();
    let text = registry::env_file("dungeon_quest").unwrap().1;
    let mut table: toml::Table = text.parse().unwrap();
    table.remove("dfa");
    let f = dir.path().join("formula_only.toml");
    std::fs::write(&f, toml::to_string(&table).unwrap()).unwrap();
    let c = EnvConfig::load(f.to_str().unwrap(), &[]).unwrap();
    assert!(c.dfa_from_task());
    // No [dfa] to name the states after: q0, q1, … breadth-first.
    assert_eq!(c.dfa.state_names()[..3], ["q0", "q1", "q2"]);
    assert_eq!(c.dfa.n_states(), 8);
    assert!(compare(&c.dfa, &builtin.dfa, 0).equivalent());
    let dead = c.dfa.run(&["dragon"]).unwrap();
    assert!(c.dfa.is_rejecting(dead), "{}", c.dfa.state_name(dead));
}

#[test]
fn the_dfa_command_compiles_prints_and_checks_the_formula() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let formula = EnvConfig::load("dungeon_quest", &[])
        .unwrap()
        .file
        .task
        .ltlf
        .unwrap();
    let o = ok(d, &["dfa", "dungeon_quest", "--ltlf", &formula]);
    assert!(
        o.stdout.starts_with("states (8): start, key, shield"),
        "{}",
        o.stdout
    );
    assert!(
        o.stderr
            .contains("check against the file's [dfa]: EQUIVALENT"),
        "{}",
        o.stderr
    );
    assert!(
        o.stderr.contains("state names and order are the file's"),
        "{}",
        o.stderr
    );
    // Without the key: the game accepts it (the chest opens only with the
    // key), but it is another language ([chest, shield, dragon]).
    let other = "(!dragon U chest) & (!dragon U shield) & F dragon";
    let o = ok(
        d,
        &["dfa", "dungeon_quest", "--ltlf", other, "--format", "dot"],
    );
    assert!(o.stdout.starts_with("digraph"), "{}", o.stdout);
    assert!(o.stderr.contains("NOT EQUIVALENT"), "{}", o.stderr);
    assert!(o.stderr.contains("q0, q1"), "{}", o.stderr);
    // A universal formula is a warning (mountain_car's game does not refuse
    // an automaton that accepts before the first step).
    let o = ok(d, &["dfa", "mountain_car", "--ltlf", "F goal | true"]);
    assert!(
        o.stderr.contains("warning") && o.stderr.contains("accepts every trace"),
        "{}",
        o.stderr
    );
    let before = tree(d);
    for (f, says) in [
        ("F (key & F dargon)", "column 12"),
        ("F (key & F dargon)", "key, chest, shield, dragon"),
        ("F (key & )", "column 10"),
        ("F key & G !key", "accepts no trace"),
        ("X key", "counts steps without a label"),
    ] {
        for cmd in [
            vec!["dfa", "dungeon_quest"],
            vec![
                "run",
                "dungeon_quest",
                "--seeds",
                "1",
                "--episodes",
                "3",
                "--out",
                "D",
            ],
            vec![
                "sweep",
                "dungeon_quest",
                "--param",
                "target.slip",
                "--values",
                "0,0.1",
                "--episodes",
                "3",
                "--out",
                "D",
            ],
            vec![
                "experiment",
                "dungeon_quest",
                "--seeds",
                "1",
                "--episodes",
                "3",
                "--out",
                "D",
            ],
        ] {
            let mut args = cmd.clone();
            args.extend(["--ltlf", f]);
            let o = refused(d, &args, &["--ltlf", says]);
            assert!(o.stdout.is_empty(), "{args:?}: {}", o.stdout);
        }
    }
    // experiment with several environments: the formula names its own.
    let two = [
        "experiment",
        "dungeon_quest",
        "warehouse_robotics",
        "--episodes",
        "3",
        "--out",
        "D",
    ];
    let mut args = two.to_vec();
    args.extend(["--ltlf", "F key"]);
    refused(
        d,
        &args,
        &["--ltlf ENV=FORMULA", "dungeon_quest, warehouse_robotics"],
    );
    let mut args = two.to_vec();
    args.extend(["--ltlf", "dungeon_quest=F (key & F dargon)"]);
    refused(d, &args, &["column 12", "dargon"]);
    assert_eq!(tree(d), before, "a refused formula wrote something");
}

#[test]
fn a_run_with_the_formula_is_the_run_with_the_written_dfa() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let formula = EnvConfig::load("dungeon_quest", &[])
        .unwrap()
        .file
        .task
        .ltlf
        .unwrap();
    let base = |out: &str| {
        vec![
            "run".to_string(),
            "dungeon_quest".into(),
            "--method".into(),
            "ad".into(),
            "--seeds".into(),
            "2".into(),
            "--episodes".into(),
            "30".into(),
            "--set".into(),
            "teacher.episodes=200".into(),
            "--out".into(),
            out.into(),
        ]
    };
    ok(d, &base("A"));
    // The CSV and the greedy evaluations (episode 0) of both seeds.
    let mut args = base("B");
    args.extend(["--ltlf".into(), formula]);
    ok(d, &args);
    for seed in 0..2 {
        for ext in ["csv", "eval.csv"] {
            let f = format!("dungeon_quest/ad/seed-{seed}.{ext}");
            let (a, b) = (d.join("A").join(&f), d.join("B").join(&f));
            assert_eq!(
                std::fs::read(&a).unwrap(),
                std::fs::read(&b).unwrap(),
                "{f}"
            );
        }
    }
    // The formula is in the configuration hash: the runs are not reused.
    let m = |x: &str| {
        let p = d.join(x).join("dungeon_quest/ad/seed-0.json");
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        v["config_hash"].as_str().unwrap().to_string()
    };
    assert_ne!(m("A"), m("B"));
}
