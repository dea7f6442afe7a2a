//! The inter-task state mapping χ on the built-in environments (what it
//! sends where), its command-line inspection and errors, and the mapped
//! methods' traces replayed update by update from the teacher artifact.

use assert_cmd::Command;
use cadent::env::Variant;
use cadent::learn::mapped::MappedTeacher;
use cadent::learn::student::TraceRecord;
use cadent::learn::QTable;
use cadent::store::{QTableFile, RunManifest};
use cadent::EnvConfig;
use std::path::Path;

fn cadent(dir: &Path) -> Command {
    let mut c = Command::cargo_bin("cadent").unwrap();
    c.current_dir(dir);
    c
}

/// The tabular state of `point` in a variant's state space.
fn state_of(cfg: &EnvConfig, v: Variant, point: &[f64]) -> usize {
    cfg.state_space(v).unwrap().nearest(point)
}

/// The representative point of state `s`.
fn point_of(cfg: &EnvConfig, v: Variant, s: usize) -> Vec<f64> {
    let space = cfg.state_space(v).unwrap();
    let mut p = vec![0.0; space.dims().len()];
    space.point(s, &mut p);
    p
}

#[test]
fn the_rover_maps_through_its_landmarks() {
    let cfg = EnvConfig::load("mountain_car_collection", &[]).unwrap();
    let chi = cfg.mapping_table().unwrap();
    // x, vx, battery, has_power_cell, has_sensor_array, has_data_crystal.
    for (target_x, source_x) in [(-3.0, -2.5), (6.5, 3.0), (-6.0, -5.0), (10.0, 7.5)] {
        let t = state_of(&cfg, Variant::Target, &[target_x, 1.0, 4.0, 1.0, 0.0, 0.0]);
        let p = point_of(&cfg, Variant::Source, chi[t] as usize);
        // Within one source bin (0.5 m) of the landmark, the rest unchanged.
        assert!(
            (p[0] - source_x).abs() <= 0.5,
            "target x {target_x} → source x {}",
            p[0]
        );
        assert!((p[1] - 1.0).abs() <= 0.4, "vx kept: {}", p[1]);
        assert_eq!(&p[3..], &[1.0, 0.0, 0.0], "flags by value");
    }
}

#[test]
fn the_warehouse_maps_floor_to_floor_and_grids_rescale() {
    let cfg = EnvConfig::load("warehouse_robotics", &[]).unwrap();
    let chi = cfg.mapping_table().unwrap();
    for ((tx, ty), (sx, sy)) in [((1.5, 1.5), (1.5, 1.5)), ((12.5, 10.5), (8.5, 6.5))] {
        let t = state_of(&cfg, Variant::Target, &[tx, ty, 0.4, 1.0, 1.0, 0.0, 0.0]);
        let p = point_of(&cfg, Variant::Source, chi[t] as usize);
        assert_eq!((p[0], p[1]), (sx, sy), "target cell ({tx}, {ty})");
        assert_eq!(&p[3..], &[1.0, 1.0, 0.0, 0.0]);
    }
    let cfg = EnvConfig::load("dungeon_quest", &[]).unwrap();
    let chi = cfg.mapping_table().unwrap();
    // Every target state maps to a source state with the same inventory.
    for (t, &c) in chi.iter().enumerate() {
        let (tp, sp) = (
            point_of(&cfg, Variant::Target, t),
            point_of(&cfg, Variant::Source, c as usize),
        );
        assert_eq!(tp[2..], sp[2..], "key, sword, shield by value");
        // 20x20 → 11x11: the source cell is the reachable cell nearest the
        // rescaled coordinates, never more than a few cells away.
        let (x, y) = (tp[0] * 10.0 / 19.0, tp[1] * 10.0 / 19.0);
        assert!(
            ((sp[0] - x).powi(2) + (sp[1] - y).powi(2)).sqrt() < 3.0,
            "target ({}, {}) → source ({}, {})",
            tp[0],
            tp[1],
            sp[0],
            sp[1]
        );
    }
}

#[test]
fn an_inventory_the_source_cannot_hold_maps_to_the_nearest_it_can() {
    // Blind Craftsman: the target has 5 wood tiles, the source 4. Carrying
    // the target's fifth piece (wood_4 gone, wood_0..3 still there) is a
    // combination the source's rules cannot produce (one piece carried but
    // none missing): it maps to a source state at L1 distance 1.
    let cfg = EnvConfig::load("blind_craftsman", &[]).unwrap();
    let chi = cfg.mapping_table().unwrap();
    let t = state_of(
        &cfg,
        Variant::Target,
        &[4.0, 14.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0],
    );
    let tp = point_of(&cfg, Variant::Target, t);
    assert_eq!(
        &tp[2..],
        &[1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0],
        "a real target state"
    );
    let sp = point_of(&cfg, Variant::Source, chi[t] as usize);
    let want = [1.0, 0.0, 1.0, 1.0, 1.0, 1.0];
    let dist: f64 = sp[2..].iter().zip(&want).map(|(a, b)| (a - b).abs()).sum();
    assert_eq!(dist, 1.0, "the nearest valid inventory: {:?}", &sp[2..]);
}

#[test]
fn envs_prints_the_mapping_and_bad_entries_exit_2_naming_them() {
    let d = tempfile::tempdir().unwrap();
    let out = cadent(d.path())
        .args(["envs", "warehouse_robotics", "--mapping"])
        .assert()
        .success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    for dim in [
        "x",
        "y",
        "battery",
        "has_scanner",
        "scanned",
        "scanner_returned",
        "has_item",
    ] {
        assert!(
            text.lines().any(|l| l.starts_with(dim) && l.contains('←')),
            "no row for {dim}:\n{text}"
        );
    }
    assert!(text.contains("through knots [1, 13] → [1, 9]"), "{text}");
    let bad = [
        ("mapping.bogus.value=1", "mapping.bogus"),
        (
            "mapping.x.knots_target=[3.0, 1.0]",
            "mapping.x.knots_target",
        ),
        ("mapping.x.knots_source=[1.0]", "mapping.x.knots_source"),
        ("mapping.has_item.value=7", "mapping.has_item.value"),
        ("mapping.battery.from=\"speed\"", "mapping.battery.from"),
        ("mapping.battery.bins=3", "bins"),
    ];
    for (set, key) in bad {
        for args in [
            vec!["envs", "warehouse_robotics", "--mapping", "--set", set],
            vec![
                "run",
                "warehouse_robotics",
                "--method",
                "q_reuse",
                "--seeds",
                "1",
                "--episodes",
                "2",
                "--set",
                set,
            ],
        ] {
            let out = cadent(d.path()).args(&args).assert().code(2);
            let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
            assert!(
                err.contains(key),
                "{set}: stderr does not name {key}:\n{err}"
            );
            assert!(!err.contains("panicked"), "{err}");
        }
    }
    assert!(
        !d.path().join("results").exists(),
        "a refused command wrote results"
    );
}

/// Every mapped method's trace replays from the JSON lines, the teacher's
/// Q-table (teacher-q.bin) and χ: the prior of `q_reuse`, the potentials of
/// the shaping methods, the mapped policy of the policy-term methods, and
/// the counterfactual updates of `crm`.
#[test]
fn mapped_traces_replay_from_the_teacher_and_the_mapping() {
    let d = tempfile::tempdir().unwrap();
    let methods = "q_reuse,policy_reuse,potential_mapped,potential_gated,shaping_gated,pd_mapped,cadent_mapped,cadent_additive_mapped,crm";
    cadent(d.path())
        .args(["run", "dungeon_quest", "--method", methods])
        .args([
            "--seeds",
            "1",
            "--episodes",
            "4",
            "--teacher-episodes",
            "300",
        ])
        .args(["--trace", "trace.jsonl"])
        .assert()
        .success();
    let cfg = EnvConfig::load("dungeon_quest", &["learning.episodes=4".into()]).unwrap();
    let tq = QTableFile::decode(
        &std::fs::read(d.path().join("results/dungeon_quest/teacher-q.bin")).unwrap(),
    )
    .unwrap();
    let tau = cfg.file.teacher.tau;
    let mapped = MappedTeacher::new(&tq, cfg.mapping_table().unwrap(), tau);
    let (gamma, alpha) = (cfg.file.learning.gamma, cfg.file.learning.alpha);
    let (n_s, n_q, n_a) = (mapped.n_states(), mapped.n_q(), mapped.n_actions());
    let text = std::fs::read_to_string(d.path().join("trace.jsonl")).unwrap();
    let mut by_method: std::collections::BTreeMap<String, Vec<TraceRecord>> = Default::default();
    for line in text.lines() {
        let r: TraceRecord = serde_json::from_str(line).unwrap();
        by_method
            .entry(r.method.name().to_string())
            .or_default()
            .push(r);
    }
    assert_eq!(by_method.len(), 9, "{:?}", by_method.keys());
    for (name, records) in &by_method {
        let m = cadent::learn::Method::from_name(name).unwrap();
        let x = cfg.file.transfer.for_method(m);
        let mut q = if m == cadent::learn::Method::QReuse {
            QTable::from_values(
                n_s,
                n_q,
                n_a,
                mapped.values().iter().map(|v| x.beta * v).collect(),
            )
        } else {
            QTable::new(n_s, n_q, n_a, 0.0)
        };
        let mut u = vec![x.v_init; n_s * n_q];
        let mut cf = 0;
        for r in records {
            assert_eq!(r.q_before, q.get(r.s, r.q, r.a), "{name}: q_before");
            let max_next = if r.terminated {
                0.0
            } else {
                q.max(r.s_next, r.q_next)
            };
            assert_eq!(r.max_next_q, max_next, "{name}: max_next_q");
            let delta = r.r + gamma * max_next - r.q_before;
            if m.info().uses_mapping() {
                assert_eq!(r.chi, Some(mapped.chi(r.s)), "{name}: chi");
            }
            match name.as_str() {
                "q_reuse" => {
                    assert_eq!(r.prior, Some(x.beta * mapped.row(r.s, r.q)[r.a]));
                    assert_eq!(r.delta_q, delta);
                }
                "policy_reuse" => {
                    assert!(r.reused.is_some(), "{name}: logs whether it reused");
                    assert_eq!(r.delta_q, delta);
                }
                "crm" => {
                    cf += r.counterfactual as usize;
                    assert_eq!(r.delta_q, delta);
                }
                "potential_mapped" | "potential_gated" | "shaping_gated" => {
                    let phi = mapped.potential(r.s, r.q);
                    let next = if r.terminated {
                        0.0
                    } else {
                        mapped.potential(r.s_next, r.q_next)
                    };
                    assert_eq!((r.phi, r.phi_next), (Some(phi), Some(next)));
                    let step = gamma * next - phi;
                    let gate = |v: f64| 1.0 / (1.0 + (x.k * (v - x.theta)).exp());
                    let i = r.s * n_q + r.q;
                    let before = u[i];
                    if name != "potential_mapped" {
                        u[i] = (1.0 - x.eta) * u[i] + x.eta * (r.r + step).abs();
                        assert_eq!(r.teacher_residual, Some(u[i]));
                    }
                    if name == "potential_gated" {
                        // The gated potential Φ̃ = ω_T·Φ: ω_T(s,q) before
                        // U's update, ω_T(s',q') after it, Φ̃' = 0 at the end.
                        let (w, w_next) = (
                            gate(before),
                            if r.terminated {
                                0.0
                            } else {
                                gate(u[r.s_next * n_q + r.q_next])
                            },
                        );
                        assert_eq!((r.trust, r.trust_next), (w, Some(w_next)), "{name}: ω_T");
                        assert_eq!(
                            r.r_ad,
                            x.lambda_phi * (gamma * w_next * next - w * phi),
                            "{name}: shaping"
                        );
                    } else {
                        let w = if name == "shaping_gated" {
                            gate(u[i])
                        } else {
                            1.0
                        };
                        assert_eq!(r.trust, w, "{name}: ω_T");
                        assert_eq!(r.r_ad, w * (x.lambda_phi * step), "{name}: shaping");
                    }
                    let shaped = r.r + r.r_ad + gamma * max_next - r.q_before;
                    assert_eq!(r.delta_q, shaped, "{name}: delta_q");
                }
                _ => {
                    // The policy-term methods: π_T(a | χ(s), q) as logged.
                    let row = mapped.row(r.s, r.q);
                    if row.iter().any(|&v| v != 0.0) {
                        let m = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                        let z: f64 = row.iter().map(|v| ((v - m) / tau).exp()).sum();
                        let want = ((row[r.a] - m) / tau).exp() / z;
                        assert!((r.pi_t.unwrap() - want).abs() < 1e-12, "{name}: pi_t");
                    } else {
                        assert_eq!(r.pi_t, None, "{name}: no advice");
                        assert_eq!(r.g_pd, 0.0);
                    }
                }
            }
            assert_eq!(r.q_after, r.q_before + alpha * r.delta_q, "{name}: q_after");
            q.set(r.s, r.q, r.a, r.q_after);
        }
        let man: RunManifest = serde_json::from_str(
            &std::fs::read_to_string(
                d.path()
                    .join(format!("results/dungeon_quest/{name}/seed-0.json")),
            )
            .unwrap(),
        )
        .unwrap();
        assert_eq!(
            (records.len() - cf) as u64,
            man.diagnostics.updates,
            "{name}: one real update per step"
        );
        assert_eq!(cf as u64, man.diagnostics.counterfactual_updates, "{name}");
        if name == "crm" {
            // Dungeon Quest's automaton has 6 non-terminal states: 5
            // counterfactual updates per real one.
            assert_eq!(cf as u64, 5 * man.diagnostics.updates);
        }
    }
}
