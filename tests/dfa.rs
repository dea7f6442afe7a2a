//! `cadent dfa ENV --format dot` parsed back: the edges (from, label, to),
//! the initial, accepting and rejecting states must be the environment's
//! DFA, for every built-in environment.

use assert_cmd::Command;
use cadent::config::EnvConfig;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

// ------------------------------------------------------- a small DOT parser

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    /// An identifier or a number.
    Id(String),
    /// A quoted string, unescaped.
    Str(String),
    Sym(&'static str),
}

fn tokens(s: &str) -> Result<Vec<Tok>, String> {
    let mut out = vec![];
    let mut it = s.chars().peekable();
    while let Some(&c) = it.peek() {
        match c {
            c if c.is_whitespace() => {
                it.next();
            }
            '{' | '}' | '[' | ']' | '=' | ',' | ';' => {
                it.next();
                out.push(Tok::Sym(match c {
                    '{' => "{",
                    '}' => "}",
                    '[' => "[",
                    ']' => "]",
                    '=' => "=",
                    ',' => ",",
                    _ => ";",
                }));
            }
            '-' => {
                it.next();
                if it.next() != Some('>') {
                    return Err("`-` not followed by `>`".into());
                }
                out.push(Tok::Sym("->"));
            }
            '"' => {
                it.next();
                let mut v = String::new();
                loop {
                    match it.next() {
                        None => return Err(format!("unterminated string {v:?}")),
                        Some('"') => break,
                        Some('\\') => match it.next() {
                            Some('"') => v.push('"'),
                            Some('\\') => v.push('\\'),
                            Some(o) => {
                                v.push('\\');
                                v.push(o);
                            }
                            None => return Err("unterminated escape".into()),
                        },
                        Some(o) => v.push(o),
                    }
                }
                out.push(Tok::Str(v));
            }
            c if c.is_alphanumeric() || c == '_' || c == '.' => {
                let mut v = String::new();
                while let Some(&c) = it.peek() {
                    if c.is_alphanumeric() || c == '_' || c == '.' {
                        v.push(c);
                        it.next();
                    } else {
                        break;
                    }
                }
                out.push(Tok::Id(v));
            }
            other => return Err(format!("unexpected character {other:?}")),
        }
    }
    Ok(out)
}

type Attrs = BTreeMap<String, String>;

#[derive(Debug, Default)]
struct Graph {
    name: String,
    nodes: BTreeMap<String, Attrs>,
    edges: Vec<(String, String, Attrs)>,
}

struct Parser {
    toks: Vec<Tok>,
    i: usize,
}

impl Parser {
    fn next(&mut self) -> Result<Tok, String> {
        let t = self.toks.get(self.i).cloned().ok_or("unexpected end")?;
        self.i += 1;
        Ok(t)
    }

    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.i)
    }

    fn sym(&mut self, s: &str) -> Result<(), String> {
        match self.next()? {
            Tok::Sym(x) if x == s => Ok(()),
            t => Err(format!("expected `{s}`, found {t:?}")),
        }
    }

    fn id(&mut self) -> Result<String, String> {
        match self.next()? {
            Tok::Id(v) | Tok::Str(v) => Ok(v),
            t => Err(format!("expected an identifier, found {t:?}")),
        }
    }

    fn attrs(&mut self) -> Result<Attrs, String> {
        self.sym("[")?;
        let mut a = Attrs::new();
        loop {
            if self.peek() == Some(&Tok::Sym("]")) {
                self.next()?;
                return Ok(a);
            }
            let k = self.id()?;
            self.sym("=")?;
            let v = self.id()?;
            if a.insert(k.clone(), v).is_some() {
                return Err(format!("attribute {k} twice"));
            }
            if let Some(Tok::Sym(",") | Tok::Sym(";")) = self.peek() {
                self.next()?;
            }
        }
    }

    fn graph(&mut self) -> Result<Graph, String> {
        let mut g = Graph::default();
        if self.id()? != "digraph" {
            return Err("not a digraph".into());
        }
        g.name = self.id()?;
        self.sym("{")?;
        loop {
            if self.peek() == Some(&Tok::Sym("}")) {
                self.next()?;
                break;
            }
            let a = self.id()?;
            match self.peek() {
                Some(Tok::Sym("=")) => {
                    self.next()?;
                    self.id()?;
                }
                Some(Tok::Sym("->")) => {
                    self.next()?;
                    let b = self.id()?;
                    let attrs = if self.peek() == Some(&Tok::Sym("[")) {
                        self.attrs()?
                    } else {
                        Attrs::new()
                    };
                    g.edges.push((a, b, attrs));
                }
                Some(Tok::Sym("[")) => {
                    let attrs = self.attrs()?;
                    if !["node", "edge", "graph"].contains(&a.as_str())
                        && g.nodes.insert(a.clone(), attrs).is_some()
                    {
                        return Err(format!("node {a} declared twice"));
                    }
                }
                t => return Err(format!("unexpected {t:?} after {a}")),
            }
            self.sym(";")?;
        }
        if self.i != self.toks.len() {
            return Err("text after the graph".into());
        }
        Ok(g)
    }
}

fn parse_dot(s: &str) -> Result<Graph, String> {
    Parser {
        toks: tokens(s)?,
        i: 0,
    }
    .graph()
}

// ------------------------------------------------------------- comparison

/// The automaton as read from the DOT text, by state name.
#[derive(Debug, PartialEq)]
struct Seen {
    name: String,
    states: Vec<String>,
    initial: String,
    accepting: BTreeSet<String>,
    rejecting: BTreeSet<String>,
    edges: BTreeSet<(String, String, String)>,
}

/// Reads the automaton back from `cadent dfa … --format dot` output.
/// `labels` splits merged edge labels (`"a, b"`).
fn read_back(dot: &str, labels: &[String]) -> Seen {
    let g = parse_dot(dot).unwrap_or_else(|e| panic!("invalid DOT ({e}):\n{dot}"));
    let mut states = vec![];
    let mut ids = BTreeMap::new();
    let (mut accepting, mut rejecting) = (BTreeSet::new(), BTreeSet::new());
    for (id, a) in &g.nodes {
        if id == "__start" {
            assert_eq!(a.get("shape").map(String::as_str), Some("point"));
            continue;
        }
        let name = a
            .get("label")
            .unwrap_or_else(|| panic!("{id} has no label"));
        let shape = a.get("shape").map(String::as_str);
        match shape {
            Some("doublecircle") => {
                accepting.insert(name.clone());
            }
            Some("box") => {
                assert_eq!(a.get("style").map(String::as_str), Some("filled"), "{id}");
                rejecting.insert(name.clone());
            }
            Some("circle") => {}
            s => panic!("{id}: unexpected shape {s:?}"),
        }
        let n: usize = id
            .strip_prefix('q')
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("node id {id}"));
        ids.insert(id.clone(), name.clone());
        states.push((n, name.clone()));
    }
    states.sort();
    let mut initial = None;
    let mut edges = BTreeSet::new();
    let mut arrows = BTreeSet::new();
    for (a, b, attrs) in &g.edges {
        let to = ids
            .get(b)
            .unwrap_or_else(|| panic!("edge to undeclared {b}"));
        if a == "__start" {
            assert!(initial.replace(to.clone()).is_none(), "two initial arrows");
            continue;
        }
        let from = ids
            .get(a)
            .unwrap_or_else(|| panic!("edge from undeclared {a}"));
        assert!(arrows.insert((a, b)), "two arrows {a} -> {b}");
        let label = attrs.get("label").expect("edge label");
        for l in label.split(", ") {
            assert!(
                labels.iter().any(|x| x == l),
                "unknown label {l:?} on {a} -> {b}"
            );
            assert!(
                edges.insert((from.clone(), l.to_string(), to.clone())),
                "{from} --{l}--> {to} twice"
            );
        }
    }
    Seen {
        name: g.name,
        states: states.into_iter().map(|(_, s)| s).collect(),
        initial: initial.expect("an initial arrow"),
        accepting,
        rejecting,
        edges,
    }
}

/// What the DOT must show for `cfg`: the transitions that change the state
/// (a label without a transition, or a self-loop, leaves it unchanged).
fn expected(cfg: &EnvConfig) -> Seen {
    expected_of(&cfg.dfa, cfg.name())
}

fn expected_of(d: &cadent::Dfa, name: &str) -> Seen {
    let n = d.n_states();
    let names = |pred: &dyn Fn(usize) -> bool| -> BTreeSet<String> {
        (0..n)
            .filter(|&q| pred(q))
            .map(|q| d.state_name(q).to_string())
            .collect()
    };
    let mut edges = BTreeSet::new();
    for q in 0..n {
        for (l, label) in d.labels().iter().enumerate() {
            let t = d.next(q, l);
            if t != q {
                edges.insert((
                    d.state_name(q).to_string(),
                    label.clone(),
                    d.state_name(t).to_string(),
                ));
            }
        }
    }
    // The listed transitions are the same relation.
    let listed: BTreeSet<_> = d
        .edges()
        .iter()
        .filter(|(f, _, t)| f != t)
        .map(|&(f, l, t)| {
            (
                d.state_name(f).to_string(),
                d.labels()[l].clone(),
                d.state_name(t).to_string(),
            )
        })
        .collect();
    assert_eq!(listed, edges);
    Seen {
        name: name.to_string(),
        states: d.state_names().to_vec(),
        initial: d.state_name(d.initial()).to_string(),
        accepting: names(&|q| d.is_accepting(q)),
        rejecting: names(&|q| d.is_rejecting(q)),
        edges,
    }
}

fn dot_of(dir: &Path, env: &str, extra: &[&str]) -> String {
    let out = Command::cargo_bin("cadent")
        .unwrap()
        .current_dir(dir)
        .args(["dfa", env, "--format", "dot"])
        .args(extra)
        .assert()
        .success();
    String::from_utf8(out.get_output().stdout.clone()).unwrap()
}

#[test]
fn the_parser_reads_merged_labels_and_escapes() {
    let g = parse_dot(
        "digraph \"x\" {\n  q0 [label=\"a \\\"b\\\" \\\\\", shape=circle];\n  q1 [label=\"c\"];\n  q0 -> q1 [label=\"k, l\"];\n}\n",
    )
    .unwrap();
    assert_eq!(g.nodes["q0"]["label"], "a \"b\" \\");
    assert_eq!(g.edges[0].2["label"], "k, l");
    assert!(parse_dot("digraph \"x\" { q0 [label=\"a\"b\"]; }").is_err());
}

#[test]
fn dot_export_is_the_environments_dfa_for_every_builtin() {
    let d = tempfile::tempdir().unwrap();
    let names = cadent::env::registry::env_names();
    assert!(names.len() >= 5, "{names:?}");
    for name in names {
        let cfg = EnvConfig::load(name, &[]).unwrap();
        let want = expected(&cfg);
        assert!(!want.edges.is_empty(), "{name}: no transitions");
        let got = read_back(&dot_of(d.path(), name, &[]), cfg.dfa.labels());
        assert_eq!(got, want, "{name}");
    }
}

/// Parallel transitions share one arrow with a merged label; self-loops
/// (no state change) are not drawn.
#[test]
fn parallel_edges_merge_and_self_loops_are_left_out() {
    use cadent::dfa::{DfaSpec, TransitionSpec};
    let t = |f: &str, l: &str, to: &str| TransitionSpec {
        from: f.into(),
        label: l.into(),
        to: to.into(),
    };
    let spec = DfaSpec {
        states: vec!["a".into(), "b".into(), "end".into(), "sink".into()],
        initial: "a".into(),
        accepting: vec!["end".into()],
        rejecting: vec!["sink".into()],
        transitions: vec![
            t("a", "x", "b"),
            t("a", "y", "a"),
            t("a", "z", "b"),
            t("b", "y", "end"),
            t("b", "x", "sink"),
            t("sink", "x", "sink"),
        ],
    };
    let labels: Vec<String> = ["x", "y", "z"].iter().map(|s| s.to_string()).collect();
    let dfa = cadent::Dfa::from_spec(&spec, &labels, "t.toml").unwrap();
    let dot = dfa.to_dot("t");
    assert_eq!(dot.matches("q0 -> q1").count(), 1, "{dot}");
    assert!(dot.contains("q0 -> q1 [label=\"x, z\"]"), "{dot}");
    assert!(
        !dot.contains("q0 -> q0") && !dot.contains("q3 -> q3"),
        "{dot}"
    );
    assert_eq!(read_back(&dot, &labels), expected_of(&dfa, "t"));
}

#[test]
fn dot_export_follows_set_overrides() {
    let d = tempfile::tempdir().unwrap();
    let env = "mountain_car_collection";
    let set = ["--set", "dfa.accepting=[\"psd\", \"done\"]"];
    let cfg = EnvConfig::load(env, &[set[1].to_string()]).unwrap();
    let got = read_back(&dot_of(d.path(), env, &set), cfg.dfa.labels());
    assert_eq!(
        got.accepting,
        ["psd", "done"].iter().map(|s| s.to_string()).collect()
    );
    assert_eq!(got, expected(&cfg));
}

#[test]
fn the_dfa_dot_a_teacher_writes_is_the_exported_one() {
    let d = tempfile::tempdir().unwrap();
    Command::cargo_bin("cadent")
        .unwrap()
        .current_dir(d.path())
        .args(["teacher", "dungeon_quest", "--episodes", "2", "--out", "D"])
        .assert()
        .success();
    let written = std::fs::read_to_string(d.path().join("D/dungeon_quest/dfa.dot")).unwrap();
    assert_eq!(written, dot_of(d.path(), "dungeon_quest", &[]));
}

/// State names are free text in an environment file; the DOT must stay
/// valid (quotes and backslashes escaped) and name the states as written.
#[test]
fn dot_export_escapes_state_names() {
    let d = tempfile::tempdir().unwrap();
    let text = cadent::env::registry::env_file("dungeon_quest")
        .unwrap()
        .1
        .replace("\"start\"", "\"the \\\"start\\\" \\\\ here\"");
    std::fs::write(d.path().join("quoted.toml"), &text).unwrap();
    let file = d.path().join("quoted.toml");
    let cfg = EnvConfig::load(file.to_str().unwrap(), &[]).unwrap();
    assert_eq!(cfg.dfa.state_name(0), "the \"start\" \\ here");
    let got = read_back(&dot_of(d.path(), "quoted.toml", &[]), cfg.dfa.labels());
    assert_eq!(got, expected(&cfg));
}
