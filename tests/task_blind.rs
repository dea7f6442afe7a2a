//! The task-blind variants (`observation = "task_blind"`,
//! docs/ENVIRONMENTS.md "Task-blind variants"): the product state `(s, q)`
//! is Markov where the tabular state alone is not, labels come whatever
//! the hidden stage, `crm`'s counterfactual updates land on product states
//! that occur, `no_automaton` (Q on `s` alone) is a different learner, and
//! χ's entries for hidden dimensions do not break loading.

mod common;

use cadent::dfa::Dfa;
use cadent::env::{Env, Variant};
use cadent::learn::student::{run_student, Teaching};
use cadent::method::Method;
use cadent::EnvConfig;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::{HashMap, HashSet, VecDeque};

const BOTH: [&str; 2] = [
    "source.observation=task_blind",
    "target.observation=task_blind",
];

fn blind(env: &str) -> EnvConfig {
    let set: Vec<String> = BOTH.iter().map(|s| s.to_string()).collect();
    EnvConfig::load(env, &set).unwrap()
}

fn full(env: &str) -> EnvConfig {
    EnvConfig::load(env, &[]).unwrap()
}

/// The id of label `name`.
fn label(cfg: &EnvConfig, name: &str) -> usize {
    let env = cfg.build(Variant::Target).unwrap();
    env.spec().labels.iter().position(|l| l == name).unwrap()
}

/// One step of the product: `(s', r, q', terminated, labels as bits)`.
type Outcome = (usize, u64, usize, bool, u32);

/// A physics product transition `(s, q, a, s', labels as bits, terminated)`.
type PhysicsKey = (usize, usize, usize, usize, u32, bool);

/// Steps `env` with `a` from product state `q`.
fn product_step(env: &mut dyn Env, dfa: &Dfa, q: usize, a: usize) -> (Outcome, bool) {
    let st = env.step_indexed(a).unwrap();
    let mut q2 = q;
    let mut bits = 0u32;
    for l in st.labels.iter() {
        q2 = dfa.next(q2, l);
        bits |= 1 << l;
    }
    (
        (st.state, st.reward.to_bits(), q2, st.terminated, bits),
        st.terminated || st.truncated,
    )
}

/// Random episodes (slip 0: deterministic grids): every `(s, q, a)` seen
/// and what followed it, and every `(s, a)` and what followed it.
#[allow(clippy::type_complexity)]
fn grid_records(
    cfg: &EnvConfig,
    episodes: u64,
) -> (
    HashMap<(usize, usize, usize), HashSet<Outcome>>,
    HashMap<(usize, usize), HashSet<(usize, u64)>>,
) {
    let dfa = &cfg.dfa;
    let mut env = cfg.build(Variant::Target).unwrap();
    let n_a = env.spec().n_actions();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut product, mut alone) = (HashMap::new(), HashMap::new());
    for e in 0..episodes {
        let mut s = env.reset_indexed(e).unwrap();
        let mut q = dfa.initial();
        loop {
            // Interact often, so the items are used in every stage.
            let a = if rng.random::<f64>() < 0.3 {
                n_a - 1
            } else {
                rng.random_range(0..n_a - 1)
            };
            let (o, over) = product_step(&mut *env, dfa, q, a);
            product
                .entry((s, q, a))
                .or_insert_with(HashSet::new)
                .insert(o);
            alone
                .entry((s, a))
                .or_insert_with(HashSet::new)
                .insert((o.0, o.1));
            if over {
                break;
            }
            (s, q) = (o.0, o.2);
        }
    }
    (product, alone)
}

#[test]
fn grid_product_states_of_the_blind_variants_are_markov_and_the_tabular_states_are_not() {
    for env in ["dungeon_quest", "blind_craftsman"] {
        let cfg = blind(env);
        let (product, alone) = grid_records(&cfg, 150);
        let conflicts: Vec<_> = product.iter().filter(|(_, v)| v.len() > 1).collect();
        assert!(
            conflicts.is_empty(),
            "{env}: (s, q, a) with more than one (s', r, q'): {:?}",
            &conflicts[..conflicts.len().min(3)]
        );
        assert!(product.len() > 1000, "{env}: {} records", product.len());
        // Without q the same (s, a) leads to different rewards: the
        // hidden inventory matters, and only the automaton restores it.
        let non_markov = alone.values().filter(|v| v.len() > 1).count();
        assert!(
            non_markov > 0,
            "{env}: the blind tabular state alone looks Markov"
        );
        // The full variants' tabular state is Markov by itself.
        let (_, alone_full) = grid_records(&full(env), 30);
        assert!(alone_full.values().all(|v| v.len() == 1), "{env} (full)");
    }
}

#[test]
fn blind_labels_do_not_depend_on_the_hidden_inventory() {
    // Dungeon Quest: the chest's label comes without the key too (the DFA
    // self-loops on it); the full variant emits it only when it opens.
    for (cfg, expect_no_key_chest) in [
        (blind("dungeon_quest"), true),
        (full("dungeon_quest"), false),
    ] {
        let chest = label(&cfg, "chest");
        let (product, _) = grid_records(&cfg, 150);
        let start = cfg.dfa.initial();
        let seen = product
            .iter()
            .any(|(&(_, q, _), outs)| q == start && outs.iter().any(|o| o.4 & (1 << chest) != 0));
        assert_eq!(seen, expect_no_key_chest);
    }
}

#[test]
fn blind_craftsman_uses_the_task_blind_automaton() {
    let cfg = blind("blind_craftsman");
    let names = |d: &Dfa| {
        (0..d.n_states())
            .map(|q| d.state_name(q).to_string())
            .collect::<Vec<_>>()
    };
    assert_eq!(names(&cfg.dfa), names(&full("blind_craftsman").dfa));
    // `factory` with nothing carried is no progress.
    let f = label(&cfg, "factory");
    assert_eq!(cfg.dfa.next(cfg.dfa.initial(), f), cfg.dfa.initial());
    // A full variant carrying two pieces cannot share it.
    common::refused(
        std::env::temp_dir().as_path(),
        &[
            "envs",
            "blind_craftsman",
            "--set",
            "target.observation=task_blind",
        ],
        &["source.observation", "task_blind", "wood_capacity"],
    );
    // With one piece carried at a time it can.
    EnvConfig::load(
        "blind_craftsman",
        &[
            "target.observation=task_blind".to_string(),
            "source.wood_capacity=1".to_string(),
        ],
    )
    .unwrap();
}

/// The automaton-related part of the physics worlds, whose discretized
/// position is not Markov by itself: over random episodes the reward and
/// the next automaton state are functions of `(s, q, a, s', labels,
/// terminated)`, and some label arrives in a stage where it is no progress.
#[test]
fn physics_rewards_and_automaton_steps_are_functions_of_the_product_transition() {
    for (env, episodes) in [("warehouse_robotics", 12), ("mountain_car_collection", 6)] {
        let cfg = blind(env);
        let dfa = &cfg.dfa;
        let mut e = cfg.build(Variant::Target).unwrap();
        let n_a = e.spec().n_actions();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut seen: HashMap<PhysicsKey, HashSet<(u64, usize)>> = HashMap::new();
        let mut idle_labels = 0;
        for ep in 0..episodes {
            let mut s = e.reset_indexed(ep).unwrap();
            let mut q = dfa.initial();
            loop {
                let a = rng.random_range(0..n_a);
                let (o, over) = product_step(&mut *e, dfa, q, a);
                if o.4 != 0 && o.2 == q {
                    idle_labels += 1;
                }
                seen.entry((s, q, a, o.0, o.4, o.3))
                    .or_default()
                    .insert((o.1, o.2));
                if over {
                    break;
                }
                (s, q) = (o.0, o.2);
            }
        }
        assert!(seen.values().all(|v| v.len() == 1), "{env}");
        assert!(idle_labels > 0, "{env}: no label outside its stage");
    }
}

/// Every product state `(s, q)` reachable from the start of the target
/// (breadth-first over the deterministic grid, slip 0).
fn reachable(cfg: &EnvConfig) -> HashSet<(usize, usize)> {
    use cadent::env::blind_craftsman::BlindCraftsman;
    use cadent::env::dungeon_quest::DungeonQuest;
    use cadent::env::grid::GridEnv;
    fn bfs<G: cadent::env::grid::Game>(start: GridEnv<G>, dfa: &Dfa) -> HashSet<(usize, usize)> {
        let mut seen = HashSet::new();
        let mut queue = VecDeque::new();
        let s0 = start.current_index();
        seen.insert((s0, dfa.initial()));
        queue.push_back((start, dfa.initial()));
        while let Some((env, q)) = queue.pop_front() {
            for a in 0..env.spec().n_actions() {
                let mut next = env.clone();
                let st = next.step_indexed(a).unwrap();
                let q2 = st.labels.iter().fold(q, |q, l| dfa.next(q, l));
                if !st.terminated && !st.truncated && seen.insert((st.state, q2)) {
                    queue.push_back((next, q2));
                }
            }
        }
        seen
    }
    let mut env = cfg.build(Variant::Target).unwrap();
    env.reset(0);
    let any = env.as_any_mut().unwrap();
    if let Some(e) = any.downcast_mut::<GridEnv<DungeonQuest>>() {
        return bfs(e.clone(), &cfg.dfa);
    }
    let e = any.downcast_mut::<GridEnv<BlindCraftsman>>().unwrap();
    bfs(e.clone(), &cfg.dfa)
}

/// `crm` on `cfg` with `--trace`: `(s, q)` of its counterfactual updates.
fn counterfactual_states(cfg: &EnvConfig, episodes: u64) -> Vec<(usize, usize)> {
    let mut trace = Vec::new();
    run_student(
        cfg,
        Method::Crm,
        0,
        episodes,
        Teaching::default(),
        Some(&mut trace),
        |_| {},
    )
    .unwrap();
    String::from_utf8(trace)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|v| v["counterfactual"].as_bool() == Some(true))
        .map(|v| {
            (
                v["s"].as_u64().unwrap() as usize,
                v["q"].as_u64().unwrap() as usize,
            )
        })
        .collect()
}

#[test]
fn crm_counterfactual_updates_land_on_reachable_product_states_only_when_blind() {
    for env in ["dungeon_quest", "blind_craftsman"] {
        let (b, f) = (blind(env), full(env));
        let (rb, rf) = (reachable(&b), reachable(&f));
        let cb = counterfactual_states(&b, 3);
        let cf = counterfactual_states(&f, 3);
        assert!(!cb.is_empty() && !cf.is_empty());
        let share = |c: &[(usize, usize)], r: &HashSet<(usize, usize)>| {
            c.iter().filter(|x| r.contains(x)).count() as f64 / c.len() as f64
        };
        // Blind: the automaton is the agent's memory, and every other
        // stage can occur in the same cell.
        assert_eq!(share(&cb, &rb), 1.0, "{env} (task-blind)");
        // Full: q is a function of s, so (s, q~ != q) never occurs.
        assert_eq!(share(&cf, &rf), 0.0, "{env} (full)");
    }
}

fn returns(cfg: &EnvConfig, m: Method, seed: u64, episodes: u64) -> (Vec<f64>, f64) {
    let out = run_student(cfg, m, seed, episodes, Teaching::default(), None, |_| {}).unwrap();
    (
        out.rows.iter().map(|r| r.ret).collect(),
        out.diagnostics.final_success_rate,
    )
}

#[test]
fn crm_and_no_automaton_differ_from_no_transfer_on_a_blind_variant() {
    let cfg = blind("dungeon_quest");
    let (nt, _) = returns(&cfg, Method::NoTransfer, 0, 200);
    let (crm, _) = returns(&cfg, Method::Crm, 0, 200);
    let (na, _) = returns(&cfg, Method::NoAutomaton, 0, 200);
    assert_ne!(crm, nt, "crm is a copy of no_transfer");
    assert_ne!(na, nt, "no_automaton is a copy of no_transfer");
}

#[test]
fn no_automaton_learns_the_full_dungeon_quest_but_not_the_blind_one() {
    // Full: the tabular state holds the inventory, so Q on s alone suffices.
    let cfg = full("dungeon_quest");
    let episodes = cfg.file.learning.episodes;
    let (_, success) = returns(&cfg, Method::NoAutomaton, 0, episodes);
    assert!(
        success >= 0.9,
        "full dungeon_quest: final success {success}"
    );
    // Blind: without q the cell cannot tell the stages apart.
    let cfg = blind("dungeon_quest");
    let (_, blind_success) = returns(&cfg, Method::NoAutomaton, 0, episodes);
    let (_, product_success) = returns(&cfg, Method::NoTransfer, 0, episodes);
    assert!(product_success >= 0.9, "blind, with q: {product_success}");
    assert!(blind_success <= 0.5, "blind, without q: {blind_success}");
}

#[test]
fn mappings_drop_dimensions_both_blind_variants_hide() {
    for env in common::TASK_WORLDS {
        let cfg = blind(env);
        let m = cfg.mapping().unwrap_or_else(|e| panic!("{env}: {e}"));
        let rows: Vec<String> = m.describe().into_iter().map(|(n, _)| n).collect();
        assert!(rows.contains(&"x".to_string()), "{env}: {rows:?}");
        cfg.mapping_table().unwrap();
    }
    // Only the target blind: loading works (no_transfer, crm, ... run),
    // the methods that read χ get a clear error.
    let cfg = EnvConfig::load(
        "warehouse_robotics",
        &["target.observation=task_blind".to_string()],
    )
    .unwrap();
    let e = cfg.mapping().unwrap_err().to_string();
    assert!(e.contains("has_scanner") && e.contains("task-blind"), "{e}");
}

#[test]
fn a_bad_observation_is_refused_naming_the_key_and_the_values() {
    let dir = tempfile::tempdir().unwrap();
    for env in common::TASK_WORLDS {
        common::refused(
            dir.path(),
            &["envs", env, "--set", "target.observation=blind"],
            &["target.observation", "full", "task_blind"],
        );
    }
}

#[test]
fn full_is_the_default_and_writing_it_changes_nothing() {
    for env in ["dungeon_quest", "warehouse_robotics"] {
        let a = full(env);
        let b = EnvConfig::load(env, &["target.observation=full".to_string()]).unwrap();
        assert_eq!(
            a.build(Variant::Target).unwrap().spec().n_states,
            b.build(Variant::Target).unwrap().spec().n_states
        );
        assert_eq!(a.dfa, b.dfa);
    }
}

#[test]
fn the_checker_shows_the_blind_state_counts() {
    let dir = tempfile::tempdir().unwrap();
    let o = common::ok(dir.path(), &["envs", "dungeon_quest"]);
    assert!(o.stdout.contains("task-blind"), "{}", o.stdout);
    assert!(o.stdout.contains("180 tabular states"), "{}", o.stdout);
}

#[test]
fn the_environment_checker_passes_on_every_blind_variant() {
    use cadent::env::checker::{check_env, CheckOptions};
    for env in common::TASK_WORLDS {
        let cfg = blind(env);
        for v in Variant::ALL {
            let mut e = cfg.build(v).unwrap();
            let opts = CheckOptions {
                episodes: 3,
                ..CheckOptions::default()
            };
            check_env(e.as_mut(), opts).unwrap_or_else(|err| panic!("{env} {v}: {err}"));
        }
    }
}
