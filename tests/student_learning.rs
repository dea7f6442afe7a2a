//! Students learn the target tasks of the grid worlds within the files'
//! default budgets, with their tuned hyperparameters (fixed seeds): the
//! reference (`no_transfer`), the unbiased automaton shaping
//! (`ad_potential`) and the repaired gate (`cadent_additive`), and on Blind
//! Craftsman, whose maps share their plan, the mapped methods `q_reuse` and
//! `potential_mapped`. A student that never gets there, or a Q-table outside
//! the allowed range, fails.

use cadent::learn::mapped::MappedTeacher;
use cadent::learn::student::{run_student, Teaching};
use cadent::learn::teacher::{train_teacher, TeacherOptions};
use cadent::method::Method;
use cadent::EnvConfig;
use std::sync::Arc;

/// The success rate over the last 10% of episodes that counts as having learnt the task.
const SOLVED: f64 = 0.9;

fn learns(env: &str, methods: &[Method]) {
    let cfg = EnvConfig::load(env, &[]).unwrap();
    let teacher = train_teacher(
        &cfg,
        TeacherOptions {
            seed: cfg.file.teacher.seed,
            episodes: None,
        },
        |_| {},
    )
    .unwrap();
    assert!(
        teacher.artifact.solved,
        "{env}: the teacher solves its source"
    );
    let knowledge = Arc::new(teacher.artifact.knowledge.clone());
    let mapped = Arc::new(MappedTeacher::new(
        &teacher.q,
        cfg.mapping_table().unwrap(),
        teacher.artifact.tau,
    ));
    let episodes = cfg.file.learning.episodes;
    for &m in methods {
        for seed in [0, 1] {
            let teaching = Teaching {
                knowledge: m.needs_teacher().then(|| knowledge.clone()),
                mapped: m.info().uses_mapping().then(|| mapped.clone()),
            };
            let out = run_student(&cfg, m, seed, episodes, teaching, None, |_| {}).unwrap();
            let d = &out.diagnostics;
            assert!(
                d.final_success_rate >= SOLVED,
                "{env} / {m} / seed {seed}: final success {} < {SOLVED} after {episodes} episodes",
                d.final_success_rate
            );
            assert!(
                !d.q_out_of_range,
                "{env} / {m} / seed {seed}: Q out of range"
            );
            assert!(d.first_success_episode.is_some());
        }
    }
}

const BASE: [Method; 3] = [
    Method::NoTransfer,
    Method::AdPotential,
    Method::CadentAdditive,
];

#[test]
fn blind_craftsman_students_learn_the_target() {
    learns("blind_craftsman", &BASE);
    learns(
        "blind_craftsman",
        &[Method::QReuse, Method::PotentialMapped],
    );
}

#[test]
fn dungeon_quest_students_learn_the_target() {
    learns("dungeon_quest", &BASE);
}
