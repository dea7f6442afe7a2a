//! The task automaton inferred from traces (`cadent dfa ENV --infer`),
//! checked against the given one, used with `--dfa FILE`, and drawn by
//! cadent (RPNI itself is tested on characteristic samples in
//! `src/infer/rpni.rs`): the same seed gives the same automaton; the equivalence check
//! finds a disagreement; the automaton inferred on Dungeon Quest is the
//! given one up to the stated length; a bad `--dfa` file is exit 2 with
//! nothing written; a different automaton is a different configuration;
//! the SVG drawing has one node per state; the report draws the runs'
//! automaton, self-loops included, exactly as `cadent dfa --format svg`.

use cadent::config::{dfa_file_override, EnvConfig};
use cadent::dfa::{Dfa, DfaSpec, TransitionSpec};
use cadent::infer::equivalence::{compare, Verdict};
use cadent::infer::traces::{collect, teacher_table, Policy};
use cadent::infer::{self, sample, CHECK_LENGTH};
use cadent::store::Layout;
use std::path::Path;

mod common;

use common::{cadent, tree};

fn spec(states: &[&str], acc: &[&str], rej: &[&str], tr: &[(&str, &str, &str)]) -> DfaSpec {
    DfaSpec {
        states: states.iter().map(|s| s.to_string()).collect(),
        initial: states[0].to_string(),
        accepting: acc.iter().map(|s| s.to_string()).collect(),
        rejecting: rej.iter().map(|s| s.to_string()).collect(),
        transitions: tr
            .iter()
            .map(|&(f, l, t)| TransitionSpec {
                from: f.into(),
                label: l.into(),
                to: t.into(),
            })
            .collect(),
    }
}

#[test]
fn the_equivalence_check_finds_a_disagreement() {
    let cfg = EnvConfig::load("dungeon_quest", &[]).unwrap();
    let labels = cfg.dfa.labels().to_vec();
    // The given automaton against itself: equivalent on every word.
    let same = compare(&cfg.dfa, &cfg.dfa, CHECK_LENGTH);
    assert!(same.equivalent() && same.equivalent_up_to_len());
    // With `sword -shield-> key_shield` instead of `-> armed`, the chest
    // opened before the shield was taken is forgotten.
    let mut broken = cfg.file.dfa.clone();
    for t in &mut broken.transitions {
        if t.from == "sword" && t.label == "shield" {
            t.to = "key_shield".into();
        }
    }
    let broken = Dfa::from_spec(&broken, &labels, "broken").unwrap();
    let c = compare(&cfg.dfa, &broken, CHECK_LENGTH);
    assert!(!c.equivalent_up_to_len(), "{c:?}");
    let cx = c.counterexample.unwrap();
    let names: Vec<&str> = cx.word.iter().map(|&l| labels[l].as_str()).collect();
    assert_eq!(names, ["key", "chest", "shield", "dragon"], "the shortest");
    assert_eq!(
        (cx.first, cx.second),
        (Verdict::Accepted, Verdict::Rejected)
    );
    // A disagreement beyond the checked length is told apart from one within.
    let long = spec(
        &["a", "b", "c", "d"],
        &["d"],
        &[],
        &[("a", "key", "b"), ("b", "key", "c"), ("c", "key", "d")],
    );
    let short = spec(
        &["a", "b", "c", "e", "d"],
        &["d"],
        &[],
        &[
            ("a", "key", "b"),
            ("b", "key", "c"),
            ("c", "key", "e"),
            ("e", "key", "d"),
        ],
    );
    let (long, short) = (
        Dfa::from_spec(&long, &labels, "long").unwrap(),
        Dfa::from_spec(&short, &labels, "short").unwrap(),
    );
    let c = compare(&long, &short, 2);
    assert!(c.equivalent_up_to_len() && !c.equivalent(), "{c:?}");
}

/// The automaton inferred on `env` from `episodes` teacher-and-explore
/// episodes of seed `seed` (teacher trained in `results`).
fn inferred(env: &str, results: &Path, episodes: u64, seed: u64) -> (EnvConfig, DfaSpec) {
    let cfg = EnvConfig::load(env, &[]).unwrap();
    let q = teacher_table(&cfg, &Layout::new(results), true).unwrap();
    let eps = collect(&cfg, &Policy::Teacher(q), episodes, seed, |_| {}).unwrap();
    let labels = cfg.dfa.labels().to_vec();
    let s = sample::decode(&eps, &cfg.file.rewards, labels.len()).unwrap();
    let spec = infer::learn(&s, &labels).unwrap().spec;
    (cfg, spec)
}

#[test]
fn dungeon_quest_inferred_is_the_given_automaton_and_the_same_seed_gives_the_same_one() {
    let dir = tempfile::tempdir().unwrap();
    let (cfg, a) = inferred("dungeon_quest", dir.path(), 3000, 0);
    let dfa = Dfa::from_spec(&a, cfg.dfa.labels(), "inferred").unwrap();
    let c = compare(&cfg.dfa, &dfa, CHECK_LENGTH);
    assert!(c.equivalent_up_to_len(), "{c:?}\n{a:?}");
    assert!(c.equivalent(), "{c:?}");
    assert_eq!(a.states.len(), cfg.dfa.n_states());
    // The game accepts it as the task's automaton.
    cfg.with_dfa(&a, "inferred").unwrap();
    // Same seed, same automaton.
    let (_, b) = inferred("dungeon_quest", dir.path(), 3000, 0);
    assert_eq!(a, b);
}

#[test]
fn the_command_writes_the_same_dfa_file_for_the_same_seed_and_reports_the_check() {
    let dir = tempfile::tempdir().unwrap();
    let args = |out: &'static str| {
        [
            "dfa",
            "dungeon_quest",
            "--infer",
            "--episodes",
            "3000",
            "--seed",
            "0",
            "--results",
            "R",
            "--out",
            out,
        ]
    };
    let one = cadent(dir.path(), &args("one.toml"));
    assert_eq!(one.code, 0, "{}{}", one.stdout, one.stderr);
    let two = cadent(dir.path(), &args("two.toml"));
    assert_eq!(two.code, 0, "{}{}", two.stdout, two.stderr);
    let a = std::fs::read_to_string(dir.path().join("one.toml")).unwrap();
    let b = std::fs::read_to_string(dir.path().join("two.toml")).unwrap();
    assert_eq!(a, b);
    assert!(a.contains("\n[dfa]\n"), "{a}");
    assert!(
        one.stdout.contains(&format!("up to length {CHECK_LENGTH}")),
        "{}",
        one.stdout
    );
    assert!(one.stdout.contains("EQUIVALENT"), "{}", one.stdout);
    // `run --dfa` learns with it.
    let run = cadent(
        dir.path(),
        &[
            "run",
            "dungeon_quest",
            "--method",
            "no_transfer",
            "--seeds",
            "1",
            "--episodes",
            "3",
            "--dfa",
            "one.toml",
            "--out",
            "D",
        ],
    );
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    // The episodes end in the inferred automaton's states.
    let csv =
        std::fs::read_to_string(dir.path().join("D/dungeon_quest/no_transfer/seed-0.csv")).unwrap();
    for row in csv.lines().skip(1) {
        let state = row.split(',').nth(5).unwrap();
        assert!(state.starts_with('q'), "{row}");
    }
}

#[test]
fn an_inferred_automaton_that_disagrees_is_reported_and_refused_by_run() {
    // 1500 episodes of seed 3 never take the shield after opening the
    // chest, so the learnt automaton lacks `sword -shield-> armed`: the
    // command says so (and writes it, with the verdict in its header), the
    // game refuses it, and so does `run --dfa`.
    let dir = tempfile::tempdir().unwrap();
    let o = cadent(
        dir.path(),
        &[
            "dfa",
            "dungeon_quest",
            "--infer",
            "--episodes",
            "1500",
            "--seed",
            "3",
            "--results",
            "R",
            "--out",
            "few.toml",
        ],
    );
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    let says = "NOT EQUIVALENT: [key, chest, shield, dragon] is accepted by the file's automaton and rejected by the inferred one";
    assert!(o.stdout.contains(says), "{}", o.stdout);
    assert!(
        o.stdout.contains("REFUSED by the environment"),
        "{}",
        o.stdout
    );
    let text = std::fs::read_to_string(dir.path().join("few.toml")).unwrap();
    assert!(text.contains(says), "the file's header says it too: {text}");
    let before = tree(dir.path());
    let r = cadent(
        dir.path(),
        &[
            "run",
            "dungeon_quest",
            "--seeds",
            "1",
            "--episodes",
            "3",
            "--dfa",
            "few.toml",
            "--out",
            "D",
        ],
    );
    assert_eq!(r.code, 2, "{}{}", r.stdout, r.stderr);
    assert!(
        r.stderr.contains("few.toml") && r.stderr.contains("[key, chest, shield, dragon]"),
        "{}",
        r.stderr
    );
    assert_eq!(tree(dir.path()), before);
}

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

#[test]
fn a_bad_dfa_file_is_exit_2_naming_it_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "not_toml.toml", "[dfa\nstates = ");
    write(d, "no_table.toml", "states = [\"a\"]\n");
    write(
        d,
        "bad_label.toml",
        "[dfa]\nstates = [\"a\", \"b\"]\ninitial = \"a\"\naccepting = [\"b\"]\ntransitions = [{ from = \"a\", label = \"sword\", to = \"b\" }]\n",
    );
    // Valid labels, but `dragon` at the start completes instead of failing:
    // the game refuses it.
    write(
        d,
        "wrong_task.toml",
        "[dfa]\nstates = [\"a\", \"b\"]\ninitial = \"a\"\naccepting = [\"b\"]\ntransitions = [{ from = \"a\", label = \"dragon\", to = \"b\" }]\n",
    );
    let cases = [
        ("missing.toml", "cannot read"),
        ("not_toml.toml", "invalid TOML"),
        ("no_table.toml", "[dfa]"),
        ("bad_label.toml", "sword"),
        ("wrong_task.toml", "dragon"),
    ];
    let before = tree(d);
    for (file, says) in cases {
        for cmd in [
            vec!["run", "dungeon_quest", "--seeds", "1", "--episodes", "3"],
            vec![
                "sweep",
                "dungeon_quest",
                "--param",
                "target.slip",
                "--values",
                "0,0.1",
                "--episodes",
                "3",
            ],
            vec![
                "experiment",
                "dungeon_quest",
                "--seeds",
                "1",
                "--episodes",
                "3",
            ],
        ] {
            let mut args = cmd.clone();
            args.extend(["--dfa", file, "--out", "D"]);
            let o = cadent(d, &args);
            assert_eq!(o.code, 2, "{args:?}: {}{}", o.stdout, o.stderr);
            assert!(
                o.stderr.contains(file),
                "{args:?} names the file: {}",
                o.stderr
            );
            assert!(o.stderr.contains(says), "{args:?}: {}", o.stderr);
            assert_eq!(tree(d), before, "{args:?} wrote something");
        }
    }
}

/// The given automaton of `env` with its states renamed `q0, q1, …` (the
/// same language, another table).
fn renamed(env: &str) -> DfaSpec {
    let cfg = EnvConfig::load(env, &[]).unwrap();
    let s = &cfg.file.dfa;
    let name = |x: &str| format!("q{}", s.states.iter().position(|y| y == x).unwrap());
    DfaSpec {
        states: s.states.iter().map(|x| name(x)).collect(),
        initial: name(&s.initial),
        accepting: s.accepting.iter().map(|x| name(x)).collect(),
        rejecting: s.rejecting.iter().map(|x| name(x)).collect(),
        transitions: s
            .transitions
            .iter()
            .map(|t| TransitionSpec {
                from: name(&t.from),
                label: t.label.clone(),
                to: name(&t.to),
            })
            .collect(),
    }
}

#[test]
fn another_automaton_is_another_configuration() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("renamed.toml");
    std::fs::write(&f, infer::to_toml(&renamed("dungeon_quest"), &[])).unwrap();
    let given = EnvConfig::load("dungeon_quest", &[]).unwrap();
    let with = EnvConfig::load("dungeon_quest", &[dfa_file_override(&f)]).unwrap();
    assert_ne!(given.hash(), with.hash());
    assert_ne!(given.teacher_hash(), with.teacher_hash());
    assert_eq!(with.dfa.state_names()[0], "q0");
    // A run of the given automaton is not reused for the other one.
    let base = [
        "run",
        "dungeon_quest",
        "--method",
        "no_transfer",
        "--seeds",
        "1",
        "--episodes",
        "3",
        "--out",
        "D",
    ];
    let o = cadent(dir.path(), &base);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    let before = tree(dir.path());
    let mut args = base.to_vec();
    args.extend(["--dfa", "renamed.toml"]);
    let o = cadent(dir.path(), &args);
    assert_eq!(o.code, 2, "{}{}", o.stdout, o.stderr);
    assert_eq!(tree(dir.path()), before);
}

/// The `<circle>` elements of an SVG: radius, filled, fill colour.
fn circles(svg: &str) -> Vec<(u32, bool, String)> {
    let attr = |el: &str, k: &str| -> String {
        let key = format!(" {k}=\"");
        let i = el.find(&key).unwrap() + key.len();
        el[i..].split('"').next().unwrap().to_string()
    };
    svg.split("<circle")
        .skip(1)
        .map(|el| {
            let el = &el[..el.find("/>").unwrap()];
            let fill = attr(el, "fill");
            (attr(el, "r").parse().unwrap(), fill != "none", fill)
        })
        .collect()
}

#[test]
fn the_drawing_is_valid_svg_with_one_node_per_state() {
    let dir = tempfile::tempdir().unwrap();
    for env in ["dungeon_quest", "blind_craftsman", "warehouse_robotics"] {
        let out = format!("{env}.svg");
        let o = cadent(dir.path(), &["dfa", env, "--format", "svg", "--out", &out]);
        assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
        let svg = std::fs::read_to_string(dir.path().join(&out)).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("<svg").count(), 1);
        let cfg = EnvConfig::load(env, &[]).unwrap();
        let circles = circles(&svg);
        // A state is a filled disc of the largest radius; the legend's are small.
        let r = circles.iter().filter(|c| c.1).map(|c| c.0).max().unwrap();
        let discs = |fill: &str| {
            circles
                .iter()
                .filter(|c| c.0 == r && c.1 && (fill.is_empty() || c.2 == fill))
                .count()
        };
        let n = cfg.dfa.n_states();
        assert_eq!(discs(""), n, "{env}: one node per state");
        let rejecting = (0..n).filter(|&q| cfg.dfa.is_rejecting(q)).count();
        let accepting = (0..n).filter(|&q| cfg.dfa.is_accepting(q)).count();
        assert_eq!(discs("#CDCDCD"), rejecting, "{env}: rejecting states grey");
        let rings = circles.iter().filter(|c| !c.1 && c.0 == r + 5).count();
        assert_eq!(rings, accepting, "{env}: accepting states double");
        for q in cfg.dfa.state_names() {
            assert!(
                svg.contains(&format!(">\n{q}\n</text>")),
                "{env}: {q} named"
            );
        }
    }
    // PNG too, and a wrong extension is refused.
    let o = cadent(
        dir.path(),
        &["dfa", "dungeon_quest", "--format", "png", "--out", "d.png"],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(std::fs::read(dir.path().join("d.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
    let o = cadent(
        dir.path(),
        &["dfa", "dungeon_quest", "--format", "png", "--out", "d.svg"],
    );
    assert_eq!(o.code, 2, "{}", o.stderr);
}

#[test]
fn the_report_draws_the_runs_automaton_with_its_self_loops_as_the_dfa_command_does() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Dungeon Quest's automaton with one explicit self-loop (as inferred
    // automata list their unpaid events).
    let mut spec = EnvConfig::load("dungeon_quest", &[]).unwrap().file.dfa;
    spec.transitions.push(TransitionSpec {
        from: "start".into(),
        label: "chest".into(),
        to: "start".into(),
    });
    write(d, "loops.toml", &infer::to_toml(&spec, &[]));
    let run = [
        "run",
        "dungeon_quest",
        "--method",
        "no_transfer",
        "--seeds",
        "1",
        "--episodes",
        "3",
        "--dfa",
        "loops.toml",
        "--out",
        "D",
    ];
    let o = cadent(d, &run);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    let o = cadent(d, &["plot", "D"]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    let report = std::fs::read_to_string(d.join("D/dungeon_quest/figures/dfa.svg")).unwrap();
    let drawn = cadent(
        d,
        &[
            "dfa",
            "dungeon_quest",
            "--dfa",
            "loops.toml",
            "--format",
            "svg",
        ],
    );
    assert_eq!(report, drawn.stdout, "one drawing path");
    let plain = cadent(d, &["dfa", "dungeon_quest", "--format", "svg"]).stdout;
    // The self-loop: a small light circle above its state (the legend has
    // one more), and its label.
    let loops = |svg: &str| circles(svg).iter().filter(|c| c.0 == 11).count();
    assert_eq!(loops(&report), loops(&plain) + 1);
    assert_eq!(
        report.matches(">\nchest\n</text>").count(),
        plain.matches(">\nchest\n</text>").count() + 1
    );
}
