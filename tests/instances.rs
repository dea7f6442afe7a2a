//! Generated task instances (`[generator]`, `<variant>.instance`): the same id
//! is the same world (golden digests), every instance is solvable by its
//! environment's declared criterion (500 per environment), the hand-made
//! world is what a file without `instance` gets, χ follows the instance's
//! landmarks, impossible ranges and overlapping splits are exit 2, and
//! `cadent render --instance` draws them.

mod common;

use cadent::config::{hash_json, EnvConfig, Split};
use cadent::env::generate::grid::check_solvable;
use cadent::env::Variant;
use cadent::env::{blind_craftsman, dungeon_quest, mountain_car_collection, warehouse_robotics};
use common::{ok, refused};

const ENVS: [&str; 4] = [
    "blind_craftsman",
    "dungeon_quest",
    "mountain_car_collection",
    "warehouse_robotics",
];

fn with_instance(env: &str, v: Variant, id: u64) -> EnvConfig {
    EnvConfig::load(env, &[format!("{v}.instance={id}")])
        .unwrap_or_else(|e| panic!("{env} {v}.instance = {id}: {e}"))
}

/// A digest of what a variant's world is: its spec and its drawable scene
/// (walls, shelves, terrain, items, start).
fn digest(cfg: &EnvConfig, v: Variant) -> String {
    let env = cfg.build(v).unwrap();
    hash_json(&(env.spec(), env.scene()))[..16].to_string()
}

#[test]
fn the_same_id_is_the_same_world_golden_digests() {
    // Digests of target instances 0, 7 and 8 of each built-in file. A change
    // here changes every generated world: it needs a new generator version.
    let golden: [(&str, [&str; 3]); 4] = [
        (
            "blind_craftsman",
            ["f75813ffe3084fc1", "ca87a21896b1c93b", "c8b72371b008b0ee"],
        ),
        (
            "dungeon_quest",
            ["c70f1a3c231c1f7b", "62378580400528a7", "a4f1f7cb23960c75"],
        ),
        (
            "mountain_car_collection",
            ["1cd9335bde686688", "695e0dfebdde31ba", "0d9cfa5d986fe5ef"],
        ),
        (
            "warehouse_robotics",
            ["40291abfd7b49b41", "125944f8b41b5a96", "a71c75ac856c09d1"],
        ),
    ];
    let mut got = Vec::new();
    for (env, want) in golden {
        let d: Vec<String> = [0, 7, 8]
            .iter()
            .map(|&id| digest(&with_instance(env, Variant::Target, id), Variant::Target))
            .collect();
        got.push(format!("(\"{env}\", {d:?}),"));
        if want[0] != "?" {
            assert_eq!(d, want, "{env}");
        }
    }
    println!("{}", got.join("\n"));
    assert!(
        golden.iter().all(|(_, w)| w[0] != "?"),
        "{}",
        got.join("\n")
    );
}

#[test]
fn the_commented_tables_of_the_built_in_files_are_the_defaults() {
    // Each built-in file documents [generator] and [instances] as commented
    // tables; uncommented, they must make the same worlds and splits.
    for env in ENVS {
        let (name, text) = cadent::env::registry::env_file(env).unwrap();
        let start = text
            .find("\n# [generator]\n")
            .expect("a commented [generator]");
        let tables: String = text[start..]
            .lines()
            .map(|l| l.strip_prefix("# ").unwrap_or(l))
            .filter(|l| !l.starts_with('#'))
            .collect::<Vec<_>>()
            .join("\n");
        let full = format!("{text}\n{tables}\n");
        let set = ["target.instance=7".to_string()];
        let written =
            EnvConfig::from_text(&full, cadent::config::Origin::Builtin(name), &set).unwrap();
        assert!(!written.file.generator.is_empty() && !written.file.instances.is_empty());
        let default = with_instance(env, Variant::Target, 7);
        assert_eq!(
            digest(&written, Variant::Target),
            digest(&default, Variant::Target),
            "{env}"
        );
        assert_eq!(
            written.instance_splits(),
            default.instance_splits(),
            "{env}"
        );
    }
}

#[test]
fn ids_variants_and_seeds_give_different_worlds_and_no_id_the_hand_made_one() {
    for env in ENVS {
        let hand = EnvConfig::load(env, &[]).unwrap();
        let a = with_instance(env, Variant::Target, 7);
        let b = with_instance(env, Variant::Target, 8);
        let s = with_instance(env, Variant::Source, 7);
        let seeded = EnvConfig::load(
            env,
            &[
                "target.instance=7".to_string(),
                "generator.seed=1".to_string(),
            ],
        )
        .unwrap();
        let t = |c: &EnvConfig| digest(c, Variant::Target);
        assert_ne!(t(&a), t(&b), "{env}: instances 7 and 8");
        assert_ne!(
            t(&a),
            t(&hand),
            "{env}: instance 7 and the hand-made target"
        );
        assert_ne!(t(&a), t(&seeded), "{env}: generator.seed");
        assert_ne!(
            digest(&s, Variant::Source),
            digest(&hand, Variant::Source),
            "{env}: source instance 7"
        );
        // The other variant stays hand-made, and so does the hash of a file
        // that selects no instance.
        assert_eq!(digest(&a, Variant::Source), digest(&hand, Variant::Source));
        assert_ne!(a.hash(), hand.hash());
        assert_eq!(a.teacher_hash(), hand.teacher_hash(), "{env}");
        assert_ne!(s.teacher_hash(), hand.teacher_hash(), "{env}");
        // The same automaton and labels.
        assert_eq!(
            a.build(Variant::Target).unwrap().spec().labels,
            hand.build(Variant::Target).unwrap().spec().labels
        );
    }
}

/// Generates instance `id` of variant `v` of `base` (a configuration
/// without instances) once and checks it by the environment's declared
/// solvability criterion, independently of the generator's own retries;
/// returns the criterion's step count.
fn solvable(env: &str, base: &EnvConfig, v: Variant, id: u64) -> usize {
    let mut table = base.context().table(v).clone();
    table.insert("instance".into(), toml::Value::Integer(id as i64));
    let mut ctx = base.context();
    match v {
        Variant::Source => ctx.source = &table,
        Variant::Target => ctx.target = &table,
    }
    let r = match env {
        "blind_craftsman" => {
            check_solvable(&blind_craftsman::parse_variant(&ctx, v).unwrap(), &base.dfa)
        }
        "dungeon_quest" => {
            check_solvable(&dungeon_quest::parse_variant(&ctx, v).unwrap(), &base.dfa)
        }
        "mountain_car_collection" => mountain_car_collection::generator::solves(
            &mountain_car_collection::config::parse_variant(&ctx, v).unwrap(),
        ),
        "warehouse_robotics" => warehouse_robotics::generator::solves(
            &warehouse_robotics::config::parse_variant(&ctx, v).unwrap(),
        ),
        _ => unreachable!(),
    };
    r.unwrap_or_else(|e| panic!("{env} {v} instance {id} is not solvable: {e}"))
}

#[test]
fn five_hundred_instances_per_environment_are_solvable() {
    std::thread::scope(|s| {
        for env in ENVS {
            s.spawn(move || {
                let base = EnvConfig::load(env, &[]).unwrap();
                let limit = base.build(Variant::Target).unwrap().spec().max_steps;
                let mut longest = 0;
                for id in 0..500 {
                    let steps = solvable(env, &base, Variant::Target, id);
                    assert!(steps <= limit, "{env} {id}: {steps} > {limit}");
                    longest = longest.max(steps);
                }
                println!("{env}: 500 target instances solvable, longest criterion episode {longest} of {limit} steps");
                // Some source instances too (their step limit is the source's).
                for id in 0..20 {
                    solvable(env, &base, Variant::Source, id);
                }
            });
        }
    });
}

#[test]
fn dungeon_quest_instances_are_mazes() {
    // Corridors, not open floor: no 2x2 block of walkable cells anywhere
    // but where a loop was knocked through (a few), and most walkable cells
    // have at most two walkable neighbours.
    let cfg = with_instance("dungeon_quest", Variant::Target, 7);
    let scene = cfg.build(Variant::Target).unwrap().scene();
    let (w, h) = (
        scene.bounds.2.round() as usize,
        scene.bounds.3.round() as usize,
    );
    let mut wall = vec![vec![false; w]; h];
    for (x0, y0, x1, y1, kind) in &scene.boxes {
        if kind != "wall" {
            continue;
        }
        for y in y0.round() as usize..y1.round() as usize {
            for x in x0.round() as usize..x1.round() as usize {
                wall[y.min(h - 1)][x.min(w - 1)] = true;
            }
        }
    }
    let open: Vec<(usize, usize)> = (1..h - 1)
        .flat_map(|y| (1..w - 1).map(move |x| (x, y)))
        .filter(|&(x, y)| !wall[y][x])
        .collect();
    let corridor = open
        .iter()
        .filter(|&&(x, y)| {
            [(x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)]
                .iter()
                .filter(|&&(a, b)| !wall[b][a])
                .count()
                <= 2
        })
        .count();
    assert!(
        corridor * 10 >= open.len() * 7,
        "{corridor} of {} open cells are corridor cells",
        open.len()
    );
}

#[test]
fn knots_follow_the_instances_landmarks() {
    // mountain_car_collection's [mapping] x knots sit on the hand-made
    // target's walls, valley, summit and items; an instance moves them.
    let hand = EnvConfig::load("mountain_car_collection", &[]).unwrap();
    let inst = with_instance("mountain_car_collection", Variant::Target, 7);
    let both = EnvConfig::load(
        "mountain_car_collection",
        &[
            "target.instance=7".to_string(),
            "source.instance=7".to_string(),
        ],
    )
    .unwrap();
    let x = |c: &EnvConfig| format!("{:?}", c.mapping().unwrap());
    assert_ne!(x(&hand), x(&inst));
    assert_ne!(x(&inst), x(&both));
    let p =
        mountain_car_collection::config::parse_variant(&inst.context(), Variant::Target).unwrap();
    let m = x(&inst);
    for item in [
        p.items.power_cell,
        p.items.sensor_array,
        p.items.data_crystal,
    ] {
        assert!(m.contains(&format!("{item:?}")), "{item} not a knot of {m}");
    }
    // χ is defined for every instance of every environment.
    for env in ENVS {
        for id in [0, 7, 123] {
            let c = EnvConfig::load(
                env,
                &[
                    format!("target.instance={id}"),
                    format!("source.instance={id}"),
                ],
            )
            .unwrap();
            let table = c.mapping_table().unwrap();
            assert_eq!(
                table.len(),
                c.build(Variant::Target).unwrap().spec().n_states
            );
        }
    }
}

#[test]
fn splits_are_disjoint_and_listed() {
    let c = EnvConfig::load("dungeon_quest", &[]).unwrap();
    assert_eq!(c.instances(Split::Validation).unwrap().len(), 100);
    assert!(c.instances(Split::TestExtrapolation).is_err());
    let p = EnvConfig::load("warehouse_robotics", &[]).unwrap();
    assert_eq!(p.split_of(950), Some(Split::TestExtrapolation));
    let pair = p.pair(610).unwrap();
    assert_eq!(pair.instance(Variant::Source), Some(610));
    assert_eq!(pair.instance(Variant::Target), Some(610));
}

#[test]
fn cli_render_draws_instances_and_refuses_bad_ones() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let render = |id: &str, out: &str| {
        ok(
            d,
            &["render", "dungeon_quest", "--instance", id, "--out", out],
        );
        std::fs::read(d.join(out)).unwrap()
    };
    let a = render("7", "a.svg");
    assert_eq!(a, render("7", "b.svg"), "the same id, the same bytes");
    assert_ne!(a, render("8", "c.svg"));
    assert!(String::from_utf8_lossy(&a).contains("target instance 7"));
    // A run on an instance: the same CSVs with one thread and with two.
    let run = |threads: &str, out: &str| {
        ok(
            d,
            &[
                "run",
                "dungeon_quest",
                "--set",
                "target.instance=7",
                "--method",
                "no_transfer",
                "--seeds",
                "2",
                "--episodes",
                "5",
                "--teacher-episodes",
                "5",
                "--threads",
                threads,
                "--out",
                out,
            ],
        );
        (0..2)
            .map(|s| {
                std::fs::read(d.join(format!("{out}/dungeon_quest/no_transfer/seed-{s}.csv")))
                    .unwrap()
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(run("1", "t1"), run("2", "t2"));
    // A range that leaves no solvable world: exit 2 naming [generator].
    refused(
        d,
        &[
            "render",
            "dungeon_quest",
            "--instance",
            "3",
            "--set",
            "target.max_steps=5",
            "--set",
            "generator.max_tries=20",
            "--out",
            "x.svg",
        ],
        &[
            "generator",
            "target.instance = 3",
            "no solvable instance in 20 tries",
        ],
    );
    refused(
        d,
        &[
            "render",
            "dungeon_quest",
            "--set",
            "target.instance=-1",
            "--out",
            "x.svg",
        ],
        &["target.instance", "non-negative integer"],
    );
    refused(
        d,
        &[
            "render",
            "dungeon_quest",
            "--set",
            "generator.loops=[0.5, 0.1]",
            "--out",
            "x.svg",
        ],
        &["generator.loops", "lower end"],
    );
    refused(
        d,
        &[
            "render",
            "warehouse_robotics",
            "--set",
            "instances.validation=\"450..550\"",
            "--out",
            "x.svg",
        ],
        &["instances.validation", "overlaps instances.train"],
    );
    refused(
        d,
        &[
            "render",
            "mountain_car",
            "--set",
            "target.instance=1",
            "--out",
            "x.svg",
        ],
        &["target.instance", "no generated instances"],
    );
    assert!(!d.join("x.svg").exists());
}
