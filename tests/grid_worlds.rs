//! Blind Craftsman and Dungeon Quest: API contract, task logic against the
//! DFA, scripted solutions with exact rewards, the tabular index, slip, and
//! rejection of bad files and maps.

use cadent::config::{EnvConfig, EnvContext, Origin};
use cadent::env::blind_craftsman::{self, BlindCraftsman};
use cadent::env::checker::{check_env, CheckOptions};
use cadent::env::dungeon_quest::{self, DungeonQuest};
use cadent::env::grid::{map::Map, Game, GridEnv, INTERACT, NOOP};
use cadent::env::{Env, Obs, Step, Variant};
use cadent::error::Error;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::{HashMap, HashSet, VecDeque};

const BC: &str = "blind_craftsman";
const DQ: &str = "dungeon_quest";

fn load(name: &str, sets: &[&str]) -> EnvConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    EnvConfig::load(name, &sets).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn ctx(cfg: &EnvConfig) -> EnvContext<'_> {
    cfg.context()
}

fn bc_env(cfg: &EnvConfig, v: Variant) -> GridEnv<BlindCraftsman> {
    blind_craftsman::parse_variant(&ctx(cfg), v).unwrap()
}

fn dq_env(cfg: &EnvConfig, v: Variant) -> GridEnv<DungeonQuest> {
    dungeon_quest::parse_variant(&ctx(cfg), v).unwrap()
}

/// The error of loading `name` with `sets`, which must be a config error.
fn config_err(name: &str, sets: &[&str]) -> cadent::ConfigError {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    match EnvConfig::load(name, &sets) {
        Err(Error::Config(e)) => e,
        Err(e) => panic!("expected a ConfigError, got {e}"),
        Ok(_) => panic!("{name} with {sets:?} was accepted"),
    }
}

/// Shortest action sequence from `from` to `to` over the neighbour table.
fn path(map: &Map, from: u32, to: u32) -> Vec<usize> {
    let mut prev: Vec<Option<(u32, usize)>> = vec![None; map.n_cells()];
    let mut seen = vec![false; map.n_cells()];
    let mut q = VecDeque::from([from]);
    seen[from as usize] = true;
    while let Some(c) = q.pop_front() {
        if c == to {
            break;
        }
        for (dir, &n) in map.next[c as usize].iter().enumerate() {
            if !seen[n as usize] {
                seen[n as usize] = true;
                prev[n as usize] = Some((c, dir));
                q.push_back(n);
            }
        }
    }
    assert!(seen[to as usize], "no path");
    let mut out = Vec::new();
    let mut c = to;
    while let Some((p, dir)) = prev[c as usize] {
        out.push(dir);
        c = p;
    }
    out.reverse();
    out
}

fn cell_of(map: &Map, kind: u8, index: usize) -> u32 {
    map.items_of(kind).nth(index).expect("item on map").cell
}

fn current_cell<G: Game>(env: &GridEnv<G>) -> u32 {
    let (x, y) = env.position();
    env.map().cell(x as i64, y as i64).unwrap()
}

/// Action plan: walk to each target cell, then `interact`.
fn plan<G: Game>(env: &GridEnv<G>, targets: &[u32]) -> Vec<usize> {
    let mut at = current_cell(env);
    let mut out = Vec::new();
    for &t in targets {
        out.extend(path(env.map(), at, t));
        out.push(INTERACT);
        at = t;
    }
    out
}

/// Runs `actions` (stopping at the end of the episode), feeding the labels to
/// the DFA; returns the steps, the total reward and the final DFA state.
fn run(env: &mut dyn Env, cfg: &EnvConfig, actions: &[usize]) -> (Vec<Step>, f64, usize) {
    let mut q = cfg.dfa.initial();
    let mut total = 0.0;
    let mut steps = Vec::new();
    for &a in actions {
        let s = env.step(a).unwrap();
        q = cfg.dfa.advance(q, &s.labels);
        total += s.reward;
        steps.push(s);
        if s.terminated || s.truncated {
            break;
        }
    }
    (steps, total, q)
}

// ---------------------------------------------------------------- checker

#[test]
fn checker_passes_on_both_games_and_variants() {
    for name in [BC, DQ] {
        for slip in ["0.0", "0.2"] {
            let cfg = load(
                name,
                &[
                    &format!("source.slip={slip}"),
                    &format!("target.slip={slip}"),
                ],
            );
            for v in Variant::ALL {
                let mut env = cfg.build(v).unwrap();
                let r = check_env(env.as_mut(), CheckOptions::default())
                    .unwrap_or_else(|e| panic!("{name} {v} slip {slip}: {e}"));
                assert!(r.steps > 0);
            }
        }
        // Random starts: the checker demands different starts for different seeds.
        let cfg = load(name, &["target.random_start=true"]);
        let mut env = cfg.build(Variant::Target).unwrap();
        assert!(env.spec().random_start);
        let r = check_env(env.as_mut(), CheckOptions::default()).unwrap();
        assert!(r.distinct_starts > 1);
    }
}

#[test]
fn specs_describe_the_paper_sizes() {
    let bc = load(BC, &[]);
    let t = bc.build(Variant::Target).unwrap();
    let s = bc.build(Variant::Source).unwrap();
    assert!(t.spec().size.starts_with("25x25"), "{}", t.spec().size);
    assert!(s.spec().size.starts_with("13x13"), "{}", s.spec().size);
    assert_eq!(
        t.spec().actions,
        ["up", "right", "down", "left", "noop", "interact"]
    );
    assert_eq!(t.spec().labels, ["wood", "factory", "home"]);
    // Tables stay small: n_states x |Q| well under the 2-3 M budget.
    assert!(t.spec().n_states * bc.dfa.n_states() < 1_000_000);
    // Return bounds: 1000 steps of -0.1 below; 6 subgoals + completion above.
    let (lo, hi) = t.spec().return_bounds;
    assert!((lo + 100.0).abs() < 1e-9, "{lo}");
    assert!((hi - 106.0).abs() < 1e-9, "{hi}");

    let dq = load(DQ, &[]);
    let t = dq.build(Variant::Target).unwrap();
    assert!(t.spec().size.starts_with("20x20"), "{}", t.spec().size);
    assert_eq!(t.spec().labels, ["key", "chest", "shield", "dragon"]);
    assert_eq!(t.spec().obs.len(), 5);
    let (lo, hi) = t.spec().return_bounds;
    assert!((lo + 60.0).abs() < 1e-9, "{lo}");
    assert!((hi - 103.0).abs() < 1e-9, "{hi}");
}

#[test]
fn stepping_before_reset_and_after_the_end_is_an_error() {
    let cfg = load(DQ, &[]);
    let mut env = cfg.build(Variant::Source).unwrap();
    assert_eq!(env.step(0), Err(cadent::EnvError::NotReset));
    assert!(matches!(
        env.step(6),
        Err(cadent::EnvError::InvalidAction { .. })
    ));
    env.reset(0);
    let max = env.spec().max_steps;
    for t in 0..max {
        let s = env.step(NOOP).unwrap();
        assert_eq!(s.truncated, t + 1 == max);
        assert!(!s.terminated);
    }
    assert_eq!(env.step(0), Err(cadent::EnvError::EpisodeOver));
}

// ---------------------------------------------------------------- DFA words

#[test]
fn craftsman_dfa_accepts_trips_and_needs_the_quota() {
    let d = load(BC, &[]).dfa;
    let ok: &[&[&str]] = &[
        &[
            "wood", "factory", "wood", "factory", "wood", "factory", "home",
        ],
        &[
            "wood", "wood", "factory", "factory", "wood", "factory", "home",
        ],
        &[
            "wood", "factory", "wood", "wood", "factory", "factory", "home",
        ],
        // Unmatched labels leave the state unchanged.
        &[
            "home", "wood", "home", "factory", "wood", "wood", "factory", "factory", "home",
        ],
    ];
    for w in ok {
        assert!(d.accepts(w).unwrap(), "{w:?}");
    }
    let bad: &[&[&str]] = &[
        &["home"],
        &["wood", "factory", "home"],
        &["wood", "wood", "factory", "factory", "home"],
        &["wood", "factory", "wood", "factory", "wood", "home"],
        &["wood", "factory", "wood", "factory", "wood", "factory"],
    ];
    for w in bad {
        assert!(!d.accepts(w).unwrap(), "{w:?}");
    }
}

#[test]
fn dungeon_dfa_has_strict_prerequisites_and_a_dead_sink() {
    let d = load(DQ, &[]).dfa;
    for w in [
        ["key", "chest", "shield", "dragon"],
        ["key", "shield", "chest", "dragon"],
        ["shield", "key", "chest", "dragon"],
    ] {
        assert!(d.accepts(&w).unwrap(), "{w:?}");
    }
    let dead = d.state_id("dead").unwrap();
    for w in [
        &["dragon"][..],
        &["key", "dragon"],
        &["shield", "dragon"],
        &["key", "chest", "dragon"],
        &["key", "shield", "dragon"],
        &["shield", "key", "dragon"],
        // Dead is a sink.
        &["dragon", "key", "chest", "shield", "dragon"],
    ] {
        let q = d.run(w).unwrap();
        assert_eq!(q, dead, "{w:?}");
        assert!(d.is_rejecting(q));
    }
    // A chest label without the key does not advance (the env never emits it).
    assert_eq!(d.state_name(d.run(&["chest"]).unwrap()), "start");
    assert!(!d.accepts(&["chest", "shield", "dragon"]).unwrap());
}

// ---------------------------------------------------------------- scripted episodes

/// Craftsman plan: fill up to the capacity from the wood tiles in `order`,
/// craft, repeat until the quota, then go home.
fn craftsman_targets(env: &GridEnv<BlindCraftsman>, order: &[usize]) -> (Vec<u32>, Vec<u32>) {
    let m = env.map();
    let g = env.game();
    let (cap, quota) = (g.capacity() as usize, g.quota() as usize);
    let mut targets = Vec::new();
    let mut subgoals_per_target = Vec::new();
    let mut picked = 0;
    let mut carried = 0;
    for &w in order {
        if picked == quota {
            break;
        }
        targets.push(cell_of(m, blind_craftsman::WOOD, w));
        subgoals_per_target.push(1);
        picked += 1;
        carried += 1;
        if carried == cap || picked == quota {
            targets.push(cell_of(m, blind_craftsman::FACTORY, 0));
            subgoals_per_target.push(carried as u32);
            carried = 0;
        }
    }
    targets.push(cell_of(m, blind_craftsman::HOME, 0));
    subgoals_per_target.push(0);
    (targets, subgoals_per_target)
}

#[test]
fn scripted_craftsman_episodes_complete_with_the_exact_reward() {
    let cfg = load(BC, &[]);
    let r = cfg.file.rewards;
    for v in Variant::ALL {
        for order in [[0, 1, 2, 3], [3, 2, 1, 0], [1, 3, 0, 2]] {
            let mut env = bc_env(&cfg, v);
            env.reset(7);
            let (targets, subgoals) = craftsman_targets(&env, &order);
            let actions = plan(&env, &targets);
            // Expected reward, step by step, summed in the same order.
            let mut expected = 0.0;
            let mut k = 0;
            for &a in &actions {
                let mut rew = r.step;
                if a == INTERACT {
                    if subgoals[k] > 0 {
                        rew += r.subgoal * subgoals[k] as f64;
                    }
                    if k + 1 == targets.len() {
                        rew += r.completion;
                    }
                    k += 1;
                }
                expected += rew;
            }
            let (steps, total, q) = run(&mut env, &cfg, &actions);
            let last = steps.last().unwrap();
            assert_eq!(steps.len(), actions.len(), "{v} {order:?}");
            assert!(last.terminated && !last.truncated, "{v} {order:?}");
            assert_eq!(total, expected, "{v} {order:?}");
            assert!(
                cfg.dfa.is_accepting(q),
                "{v}: DFA in {}",
                cfg.dfa.state_name(q)
            );
            // 6 subgoals of +1 and the completion, minus the step costs.
            let n = actions.len() as f64;
            assert!(
                (total - (106.0 - 0.1 * n)).abs() < 1e-9,
                "{total} after {n} steps"
            );
        }
    }
}

#[test]
fn craftsman_home_without_the_quota_does_nothing() {
    let cfg = load(BC, &[]);
    let mut env = bc_env(&cfg, Variant::Target);
    env.reset(0);
    let m = env.map().clone();
    let home = cell_of(&m, blind_craftsman::HOME, 0);
    let factory = cell_of(&m, blind_craftsman::FACTORY, 0);
    // Home with nothing, factory with nothing: only the step cost.
    let mut actions = plan(&env, &[home]);
    let at_home = actions.len();
    actions.extend(path(&m, home, factory));
    actions.push(INTERACT);
    let (steps, total, q) = run(&mut env, &cfg, &actions);
    assert!(steps.iter().all(|s| s.labels.is_empty() && !s.terminated));
    assert!((total + 0.1 * actions.len() as f64).abs() < 1e-9);
    assert_eq!(cfg.dfa.state_name(q), "t0");
    assert_eq!(steps[at_home - 1].obs[2], 0.0);
    // Wood beyond what the quota needs stays on the map: pick 2, craft 2,
    // pick 1 (tools + carried = quota), then a 4th pickup is refused.
    let mut env = bc_env(&cfg, Variant::Target);
    env.reset(0);
    let w: Vec<u32> = (0..4)
        .map(|i| cell_of(&m, blind_craftsman::WOOD, i))
        .collect();
    let actions = plan(&env, &[w[0], w[1], factory, w[2], w[3]]);
    let (steps, _, q) = run(&mut env, &cfg, &actions);
    let last = steps.last().unwrap();
    assert!(last.labels.is_empty(), "4th wood must be refused");
    assert_eq!(last.obs[2], 1.0); // carried
    assert_eq!(last.obs[3], 2.0); // tools
    assert_eq!(last.obs[4 + 3], 1.0); // wood 3 still on the map
    assert_eq!(cfg.dfa.state_name(q), "t2w");
}

#[test]
fn craftsman_factory_reports_one_label_per_tool() {
    let cfg = load(BC, &[]);
    let mut env = bc_env(&cfg, Variant::Source);
    env.reset(0);
    let m = env.map().clone();
    let f = cell_of(&m, blind_craftsman::FACTORY, 0);
    let actions = plan(
        &env,
        &[
            cell_of(&m, blind_craftsman::WOOD, 0),
            cell_of(&m, blind_craftsman::WOOD, 1),
            f,
        ],
    );
    let (steps, total, q) = run(&mut env, &cfg, &actions);
    let last = steps.last().unwrap();
    let names = env.spec().label_names(&last.labels);
    assert_eq!(names, ["factory", "factory"]);
    assert_eq!(last.reward, -0.1 + 2.0);
    assert_eq!(cfg.dfa.state_name(q), "t2");
    assert!((total - (4.0 - 0.1 * actions.len() as f64)).abs() < 1e-9);
}

#[test]
fn scripted_dungeon_episodes_complete_or_die_with_the_exact_reward() {
    let cfg = load(DQ, &["rewards.failure=-5.0"]);
    let r = cfg.file.rewards;
    use dungeon_quest::{CHEST, DRAGON, KEY, SHIELD};
    for v in Variant::ALL {
        let env0 = dq_env(&cfg, v);
        let m = env0.map().clone();
        let c = |k| cell_of(&m, k, 0);
        for order in [
            [KEY, CHEST, SHIELD],
            [KEY, SHIELD, CHEST],
            [SHIELD, KEY, CHEST],
        ] {
            let mut env = env0.clone();
            env.reset(3);
            let targets = [c(order[0]), c(order[1]), c(order[2]), c(DRAGON)];
            let actions = plan(&env, &targets);
            let mut expected = 0.0;
            let mut k = 0;
            for &a in &actions {
                let mut rew = r.step;
                if a == INTERACT {
                    rew += if k < 3 { r.subgoal } else { r.completion };
                    k += 1;
                }
                expected += rew;
            }
            let (steps, total, q) = run(&mut env, &cfg, &actions);
            let last = steps.last().unwrap();
            assert_eq!(steps.len(), actions.len());
            assert!(last.terminated && !last.truncated);
            assert_eq!(total, expected);
            assert_eq!(cfg.dfa.state_name(q), "done", "{v} {order:?}");
        }
        // Failing: straight to the dragon; with the key only; with key and sword.
        for before in [&[][..], &[KEY], &[KEY, CHEST], &[SHIELD, KEY]] {
            let mut env = env0.clone();
            env.reset(3);
            let mut targets: Vec<u32> = before.iter().map(|&k| c(k)).collect();
            targets.push(c(DRAGON));
            let actions = plan(&env, &targets);
            let (steps, total, q) = run(&mut env, &cfg, &actions);
            let last = steps.last().unwrap();
            assert!(last.terminated, "{v} {before:?}");
            assert_eq!(env.spec().label_names(&last.labels), ["dragon"]);
            assert_eq!(last.reward, r.step + r.failure);
            let expected = -0.1 * actions.len() as f64 + before.len() as f64 - 5.0;
            assert!((total - expected).abs() < 1e-9, "{total} vs {expected}");
            assert_eq!(cfg.dfa.state_name(q), "dead", "{v} {before:?}");
            assert!(cfg.dfa.is_rejecting(q));
        }
        // The chest without the key does nothing; walking over the dragon is safe.
        let mut env = env0.clone();
        env.reset(0);
        let mut actions = plan(&env, &[c(CHEST)]);
        actions.extend(path(&m, c(CHEST), c(DRAGON)));
        actions.extend([NOOP, 0, 1, 2, 3]);
        let (steps, total, q) = run(&mut env, &cfg, &actions);
        assert!(steps.iter().all(|s| s.labels.is_empty() && !s.terminated));
        assert!((total + 0.1 * steps.len() as f64).abs() < 1e-9);
        assert_eq!(cfg.dfa.state_name(q), "start");
    }
}

// ---------------------------------------------------------------- env vs DFA

/// Random task-level policy: repeatedly walk to a random item tile (any,
/// useful or not, often with random detours) and interact there. Checks at
/// every step that the DFA state agrees with the game's own progress.
fn random_quests<G: Game>(
    cfg: &EnvConfig,
    env0: &GridEnv<G>,
    episodes: u64,
    mut expect: impl FnMut(&Obs, usize, &Step),
) -> (usize, usize) {
    let (mut wins, mut losses) = (0, 0);
    let items: Vec<u32> = env0.map().items.iter().map(|i| i.cell).collect();
    for ep in 0..episodes {
        let mut rng = ChaCha8Rng::seed_from_u64(ep);
        let mut env = env0.clone();
        env.reset(ep);
        let mut q = cfg.dfa.initial();
        'episode: loop {
            let target = items[rng.random_range(0..items.len())];
            let mut actions = path(env.map(), current_cell(&env), target);
            if rng.random::<f64>() < 0.2 {
                actions.insert(0, rng.random_range(0..6));
            }
            actions.push(INTERACT);
            for a in actions {
                let s = env.step(a).unwrap();
                q = cfg.dfa.advance(q, &s.labels);
                expect(&s.obs, q, &s);
                if s.terminated {
                    if cfg.dfa.is_accepting(q) {
                        wins += 1;
                    } else {
                        assert!(
                            cfg.dfa.is_rejecting(q),
                            "terminated in `{}`",
                            cfg.dfa.state_name(q)
                        );
                        losses += 1;
                    }
                    break 'episode;
                }
                assert!(!cfg.dfa.is_accepting(q) && !cfg.dfa.is_rejecting(q));
                if s.truncated {
                    break 'episode;
                }
            }
        }
    }
    (wins, losses)
}

#[test]
fn env_labels_drive_the_dfa_to_the_env_outcome() {
    let cfg = load(BC, &["source.max_steps=5000", "target.max_steps=5000"]);
    for v in Variant::ALL {
        let env0 = bc_env(&cfg, v);
        let (wins, _) = random_quests(&cfg, &env0, 150, |obs, q, s| {
            // DFA state tN / tNw mirrors the tools and carried counts.
            let name = cfg.dfa.state_name(q);
            let expected = if s.terminated {
                "done".to_string()
            } else {
                format!(
                    "t{}{}",
                    obs[3] as usize,
                    if obs[2] > 0.0 { "w" } else { "" }
                )
            };
            assert_eq!(name, expected);
            // Completion is exactly the step with the `home` label.
            assert_eq!(s.terminated, s.reward > 50.0);
        });
        assert!(wins > 20, "{v}: only {wins} random quests completed");
    }
    let cfg = load(DQ, &["source.max_steps=5000", "target.max_steps=5000"]);
    for v in Variant::ALL {
        let env0 = dq_env(&cfg, v);
        let (wins, losses) = random_quests(&cfg, &env0, 300, |obs, q, s| {
            let (key, sword, shield) = (obs[2] > 0.0, obs[3] > 0.0, obs[4] > 0.0);
            let expected = match (s.terminated, key, sword, shield) {
                (true, _, true, true) => "done",
                (true, ..) => "dead",
                (false, false, _, false) => "start",
                (false, false, _, true) => "shield",
                (false, true, false, false) => "key",
                (false, true, false, true) => "key_shield",
                (false, true, true, false) => "sword",
                (false, true, true, true) => "armed",
            };
            assert_eq!(cfg.dfa.state_name(q), expected);
        });
        assert!(
            wins > 10 && losses > 10,
            "{v}: {wins} wins, {losses} losses"
        );
    }
}

#[test]
fn a_dfa_that_disagrees_with_the_game_is_rejected() {
    // Quota 2 with the 3-tool DFA: home completes the task in t2.
    let e = config_err(BC, &["target.tool_quota=2"]);
    assert_eq!(e.key, "dfa");
    assert!(e.message.contains("complete the task"), "{e}");
    assert!(e.message.contains("target"), "{e}");
}

// ---------------------------------------------------------------- tabular index

/// Explores every reachable state by breadth-first search over env clones and
/// checks the index is a bijection onto `0..n_states`.
fn index_is_a_bijection<G: Game>(env0: &GridEnv<G>)
where
    G::Inv: std::hash::Hash + Eq,
{
    let n = env0.spec().n_states;
    let mut env = env0.clone();
    env.reset(0);
    let mut seen: HashMap<((u16, u16), G::Inv), usize> = HashMap::new();
    let mut used: HashSet<usize> = HashSet::new();
    let mut queue = VecDeque::new();
    let mut visit = |e: &GridEnv<G>, obs: &Obs, queue: &mut VecDeque<GridEnv<G>>, done: bool| {
        let key = (e.position(), e.inventory());
        let idx = e.state_index(obs).unwrap();
        assert_eq!(idx, e.current_index());
        assert!(idx < n, "{idx} >= {n}");
        match seen.get(&key) {
            Some(&i) => assert_eq!(i, idx, "one state, two indices"),
            None => {
                assert!(used.insert(idx), "index {idx} of {key:?} is taken");
                seen.insert(key, idx);
                if !done {
                    queue.push_back(e.clone());
                }
            }
        }
    };
    let o = env.reset(0);
    visit(&env, &o, &mut queue, false);
    while let Some(e) = queue.pop_front() {
        for a in 0..6 {
            let mut c = e.clone();
            let s = c.step(a).unwrap();
            assert!(!s.truncated, "raise max_steps for the search");
            visit(&c, &s.obs, &mut queue, s.terminated);
        }
    }
    assert_eq!(seen.len(), n, "every index is a reachable state");
}

#[test]
fn state_index_is_a_bijection_on_reachable_states() {
    let cfg = load(BC, &["source.max_steps=100000", "target.max_steps=100000"]);
    for v in Variant::ALL {
        index_is_a_bijection(&bc_env(&cfg, v));
    }
    let cfg = load(DQ, &["source.max_steps=100000", "target.max_steps=100000"]);
    for v in Variant::ALL {
        index_is_a_bijection(&dq_env(&cfg, v));
    }
}

#[test]
fn state_index_rejects_observations_that_are_not_states() {
    let cfg = load(BC, &[]);
    let env = cfg.build(Variant::Target).unwrap();
    let mut env = env;
    let o = env.reset(0);
    let good = o.as_slice().to_vec();
    let idx = env.state_index(&o).unwrap();
    let mut bad = Vec::new();
    for (i, v) in [
        (0, f64::NAN),
        (0, 0.5),
        (1, -1.0),
        (0, 25.0),
        (2, 3.0),
        (4, 2.0),
    ] {
        let mut b = good.clone();
        b[i] = v;
        bad.push(b);
    }
    // A wall cell.
    let mut b = good.clone();
    b[0] = 0.0;
    b[1] = 0.0;
    bad.push(b);
    // Carried wood that was never picked up.
    let mut b = good.clone();
    b[2] = 1.0;
    bad.push(b);
    // Wrong length.
    bad.push(good[..4].to_vec());
    for b in bad {
        assert!(env.state_index(&Obs::from_slice(&b)).is_err(), "{b:?}");
    }
    assert_eq!(env.state_index(&Obs::from_slice(&good)).unwrap(), idx);

    let cfg = load(DQ, &[]);
    let mut env = cfg.build(Variant::Target).unwrap();
    let o = env.reset(0);
    let mut b = o.as_slice().to_vec();
    b[3] = 1.0; // sword without the key
    assert!(env.state_index(&Obs::from_slice(&b)).is_err());
}

// ---------------------------------------------------------------- slip

fn rollout(env: &mut dyn Env, seed: u64, actions: &[usize]) -> Vec<Vec<u64>> {
    env.reset(seed);
    let mut out = Vec::new();
    for &a in actions {
        let s = env.step(a).unwrap();
        out.push(s.obs.as_slice().iter().map(|v| v.to_bits()).collect());
        if s.terminated || s.truncated {
            break;
        }
    }
    out
}

#[test]
fn slip_zero_is_deterministic_and_slip_depends_on_the_seed() {
    for name in [BC, DQ] {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let actions: Vec<usize> = (0..400).map(|_| rng.random_range(0..4)).collect();
        let cfg = load(name, &[]);
        let mut env = cfg.build(Variant::Target).unwrap();
        let a = rollout(env.as_mut(), 1, &actions);
        let b = rollout(env.as_mut(), 2, &actions);
        assert_eq!(a, b, "{name}: slip = 0 must not depend on the seed");

        let cfg = load(name, &["target.slip=0.3"]);
        let mut env = cfg.build(Variant::Target).unwrap();
        let a1 = rollout(env.as_mut(), 1, &actions);
        let a2 = rollout(env.as_mut(), 1, &actions);
        let b = rollout(env.as_mut(), 2, &actions);
        assert_eq!(a1, a2, "{name}: same seed, same rollout");
        assert_ne!(a1, b, "{name}: slip must depend on the seed");
        assert_ne!(a1, a, "{name}: slip 0.3 must change the rollout");
    }
}

#[test]
fn slip_replaces_a_share_of_moves_by_a_random_direction() {
    let dir = tempfile::tempdir().unwrap();
    let mut map = String::from("; open room\n");
    for r in 0..41 {
        for c in 0..41 {
            let ch = if r == 0 || c == 0 || r == 40 || c == 40 {
                '#'
            } else if r == 20 && c == 20 {
                'S'
            } else if r == 1 && c < 6 {
                ['K', 'C', 'P', 'D', '.'][c - 1]
            } else {
                '.'
            };
            map.push(ch);
        }
        map.push('\n');
    }
    std::fs::write(dir.path().join("room.txt"), map).unwrap();
    let text = cadent::env::registry::env_file(DQ).unwrap().1;
    let path = dir.path().join("dq.toml");
    std::fs::write(&path, text).unwrap();
    let sets = vec![
        "target.map=room.txt".to_string(),
        "target.slip=0.5".to_string(),
    ];
    let cfg = EnvConfig::from_text(text, Origin::Path(path), &sets).unwrap();
    let mut env = dq_env(&cfg, Variant::Target);
    let (mut moves, mut off) = (0u32, 0u32);
    for ep in 0..40 {
        env.reset(ep);
        for t in 0..100 {
            let a = if t % 2 == 0 { 1 } else { 3 }; // right, left
            let (x0, y0) = env.position();
            env.step(a).unwrap();
            let (x1, y1) = env.position();
            let dx = if a == 1 { 1 } else { -1 };
            moves += 1;
            if (x1 as i32 - x0 as i32, y1 as i32 - y0 as i32) != (dx, 0) {
                off += 1;
            }
        }
    }
    // A slip picks one of 4 directions, 3 of them wrong: 0.5 * 3/4.
    let rate = off as f64 / moves as f64;
    assert!((rate - 0.375).abs() < 0.03, "off-course rate {rate}");
}

// ---------------------------------------------------------------- rejection

fn write_map(dir: &tempfile::TempDir, name: &str, text: &str) -> String {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn bad_maps_are_config_errors_naming_the_key_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "bad_char.txt",
            "; legend\n#######\n#S.W.F#\n#H.X.W#\n#W....#\n#######\n",
            "line 4, column 4: unknown character `X`",
        ),
        (
            "ragged.txt",
            "#######\n#S.W.F#\n#H.W.#\n#W....#\n#######\n",
            "line 3: ragged row",
        ),
        (
            "no_start.txt",
            "#######\n#..W.F#\n#H.W..#\n#W....#\n#######\n",
            "no start tile",
        ),
        (
            "two_starts.txt",
            "#######\n#S.W.F#\n#H.WS.#\n#W....#\n#######\n",
            "line 3, column 5: a second start",
        ),
        (
            "walled_wood.txt",
            "#######\n#S.W.F#\n#H.W.##\n#W...#W\n#######\n",
            "line 4, column 7: the wood `W` cannot be reached",
        ),
        (
            "river_wood.txt",
            "#########\n#S.W.F~W#\n#H.W..~.#\n#######~#\n#########\n",
            "line 2, column 8: the wood `W` cannot be reached",
        ),
        (
            "no_factory.txt",
            "#######\n#S.W..#\n#H.W.W#\n#######\n",
            "no factory `F`",
        ),
        (
            "two_homes.txt",
            "#######\n#S.W.F#\n#H.W.W#\n#....H#\n#######\n",
            "line 4, column 6: a second home",
        ),
    ];
    for (file, text, needle) in cases {
        let p = write_map(&dir, file, text);
        let e = config_err(BC, &[&format!("target.map={p}")]);
        assert_eq!(e.key, "target.map", "{file}: {e}");
        assert!(e.message.contains(needle), "{file}: {e}");
    }
    // Too few wood for the quota names the quota.
    let p = write_map(&dir, "two_wood.txt", "#######\n#S.W.F#\n#H.W..#\n#######\n");
    let e = config_err(BC, &[&format!("source.map={p}")]);
    assert_eq!(e.key, "source.tool_quota", "{e}");
    assert!(e.message.contains("2 wood tiles"), "{e}");
    // Dungeon: each item exactly once.
    let p = write_map(&dir, "dq2.txt", "########\n#S.K.C.#\n#P.D.K.#\n########\n");
    let e = config_err(DQ, &[&format!("target.map={p}")]);
    assert!(e.message.contains("a second key"), "{e}");
    let p = write_map(&dir, "dq3.txt", "########\n#S.K.C.#\n#P.....#\n########\n");
    let e = config_err(DQ, &[&format!("target.map={p}")]);
    assert!(e.message.contains("no dragon"), "{e}");
    // A missing map file names the key and the built-in maps.
    let e = config_err(DQ, &["source.map=/no/such/map.txt"]);
    assert_eq!(e.key, "source.map");
    assert!(e.message.contains("dungeon_quest_source.txt"), "{e}");
}

#[test]
fn bad_values_are_config_errors_naming_the_key_and_range() {
    let cases: &[(&str, &[&str], &str, &str)] = &[
        (BC, &["target.slip=1.5"], "target.slip", "[0, 1)"),
        (BC, &["target.slip=nan"], "target.slip", "not a finite"),
        (DQ, &["source.slip=-0.1"], "source.slip", "[0, 1)"),
        (DQ, &["target.slip=1.0"], "target.slip", "[0, 1)"),
        (BC, &["target.tool_quota=0"], "target.tool_quota", "[1, 12]"),
        (
            BC,
            &["source.tool_quota=9"],
            "source.tool_quota",
            "4 wood tiles",
        ),
        (
            BC,
            &["target.wood_capacity=0"],
            "target.wood_capacity",
            "[1, 8]",
        ),
        (
            BC,
            &["target.wood_capacity=9"],
            "target.wood_capacity",
            "[1, 8]",
        ),
        (
            DQ,
            &["target.max_steps=0"],
            "target.max_steps",
            "[1, 10000000]",
        ),
        (BC, &["target.foo=1"], "target.foo", "unknown field `foo`"),
        (
            DQ,
            &["source.wood_capacity=2"],
            "source.wood_capacity",
            "unknown field",
        ),
        (DQ, &["target.slip=\"high\""], "target.slip", "invalid type"),
    ];
    for (name, sets, key, needle) in cases {
        let e = config_err(name, sets);
        assert_eq!(e.key, *key, "{sets:?}: {e}");
        assert!(e.message.contains(needle), "{sets:?}: {e}");
        assert!(e.file.contains(name), "{e}");
    }
}

#[test]
fn scene_draws_walls_water_items_and_start() {
    let cfg = load(BC, &[]);
    let env = cfg.build(Variant::Target).unwrap();
    let s = env.scene();
    assert_eq!(s.bounds, (-0.5, -0.5, 24.5, 24.5));
    assert_eq!(s.position_dims, (0, 1));
    assert!(s.boxes.iter().any(|b| b.4 == "water"));
    assert!(s.boxes.iter().any(|b| b.4 == "wall"));
    let count = |n: &str| s.markers.iter().filter(|m| m.2 == n).count();
    assert_eq!(count("wood"), 5);
    assert_eq!(count("factory"), 1);
    assert_eq!(count("home"), 1);
    assert_eq!(count("start"), 1);
    // The start marker is where reset puts the agent.
    let mut env = env;
    let o = env.reset(0);
    let st = s.markers.iter().find(|m| m.2 == "start").unwrap();
    assert_eq!((o[0], o[1]), (st.0, st.1));
}
