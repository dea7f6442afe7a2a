//! Each built-in teacher solves its source task within the default budget,
//! and its distilled knowledge has the shape docs/METHODS.md §3 defines.

use cadent::config::EnvConfig;
use cadent::learn::{train_teacher, TeacherOptions, TrainedTeacher};

fn teacher(name: &str) -> (EnvConfig, TrainedTeacher) {
    let cfg = EnvConfig::load(name, &[]).unwrap();
    let seed = cfg.file.teacher.seed;
    let t = train_teacher(
        &cfg,
        TeacherOptions {
            seed,
            episodes: None,
        },
        |_| {},
    )
    .unwrap();
    (cfg, t)
}

/// The automaton path the greedy teacher took must carry distilled values:
/// every transition with a count has a finite Q_AD, and the initial state is
/// in π_teacher's domain with a probability vector.
fn check_knowledge(cfg: &EnvConfig, t: &TrainedTeacher) {
    let k = &t.artifact.knowledge;
    let q0 = cfg.dfa.initial();
    let p = k.policy(q0).expect("initial automaton state visited");
    assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    let mut progress = 0;
    for q in 0..k.n_q {
        for q2 in 0..k.n_q {
            if k.q_ad_count[q][q2] > 0 {
                assert!(k.q_ad[q][q2].is_finite());
                assert_ne!(q, q2, "Q_AD only for q ≠ q'");
                progress += 1;
            } else {
                assert_eq!(k.q_ad[q][q2], 0.0, "unseen transitions give 0");
            }
        }
    }
    assert!(
        progress >= 2,
        "the teacher was seen to make automaton progress"
    );
    // An accepting state reached from some state has a value near the completion reward.
    let best = (0..k.n_q)
        .flat_map(|q| (0..k.n_q).map(move |q2| (q, q2)))
        .filter(|&(q, q2)| k.q_ad_count[q][q2] > 0 && cfg.dfa.is_accepting(q2))
        .map(|(q, q2)| k.q_ad[q][q2])
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        best > 0.5 * cfg.file.rewards.completion,
        "Q_AD into the accepting state: {best}"
    );
}

fn solves(name: &str, min_success: f64) {
    let (cfg, t) = teacher(name);
    let a = &t.artifact;
    assert!(
        a.greedy_success >= min_success,
        "{name}: greedy success {} < {min_success} after {} episodes",
        a.greedy_success,
        a.episodes_trained
    );
    assert!(a.solved);
    assert!(a.episodes_trained <= cfg.file.teacher.episodes);
    assert_eq!(a.curve.len() as u64, a.episodes_trained);
    check_knowledge(&cfg, &t);
}

#[test]
fn blind_craftsman_teacher_solves_its_source() {
    solves("blind_craftsman", 0.9);
}

#[test]
fn dungeon_quest_teacher_solves_its_source() {
    solves("dungeon_quest", 0.9);
}

#[test]
fn teacher_training_is_deterministic() {
    let (_, a) = teacher("dungeon_quest");
    let (_, b) = teacher("dungeon_quest");
    assert_eq!(a.q, b.q);
    assert_eq!(a.artifact.knowledge, b.artifact.knowledge);
    assert_eq!(a.artifact.curve, b.artifact.curve);
}

#[test]
fn warehouse_robotics_teacher_solves_its_source() {
    solves("warehouse_robotics", 0.8);
}
