//! The teacher pipeline: Q-learning on the source variant (or, with
//! `teacher.instances`, on a distribution of generated source instances,
//! [`crate::learn::teacher_instances`]) until the greedy policy completes the
//! task reliably, then distillation of its table into [`TeacherKnowledge`]
//! (paper eqs. 3–4, see [`crate::learn::knowledge`]).

use crate::config::{EnvConfig, IdRange};
use crate::env::EnvKind;
use crate::error::{Error, Result};
use crate::learn::episode::{derive_seed, greedy_episode, learn_episode, streams, Epsilon};
use crate::learn::knowledge::TeacherKnowledge;
use crate::learn::qtable::{QTable, QTableFile};
use crate::learn::teacher_instances::SourceWorlds;
use crate::learn::update::{Hyper, Learner};
use crate::method::Method;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// The artifact format: `/2` added the potential `Φ(q)` to the knowledge.
/// A teacher is deterministic given its configuration, seed and budget, so
/// an artifact of an older format is retrained to the same table and
/// re-distilled rather than refused.
pub const TEACHER_FORMAT: &str = "cadent-teacher/2";

/// One greedy evaluation during teacher training.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Training episodes completed before this evaluation.
    pub episode: u64,
    pub success_rate: f64,
    pub mean_return: f64,
    pub mean_steps: f64,
}

/// One training episode of the teacher.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    pub episode: u64,
    #[serde(rename = "return")]
    pub ret: f64,
    pub steps: u64,
    pub success: bool,
    /// The source instance the episode ran on (`teacher.instances` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub instance: Option<u64>,
}

/// The saved teacher (`DIR/<env>/teacher.json`), self-describing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TeacherArtifact {
    /// [`TEACHER_FORMAT`].
    pub format: String,
    pub crate_version: String,
    pub env: String,
    pub kind: EnvKind,
    /// [`EnvConfig::teacher_hash`]: what this teacher depends on.
    pub teacher_hash: String,
    /// Hash of the whole resolved environment file it was trained from.
    pub env_file_hash: String,
    pub seed: u64,
    /// The source instances it trained on (`teacher.instances`; absent: the
    /// source variant alone).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub instances: Option<IdRange>,
    /// The training budget (episodes); training stops earlier once solved.
    pub budget: u64,
    pub episodes_trained: u64,
    pub total_steps: u64,
    /// Greedy success rate at the last evaluation.
    pub greedy_success: f64,
    /// Whether `greedy_success >= teacher.target_success`.
    pub solved: bool,
    pub target_success: f64,
    pub tau: f64,
    pub dfa_states: Vec<String>,
    pub actions: Vec<String>,
    pub evaluations: Vec<Evaluation>,
    pub knowledge: TeacherKnowledge,
    /// SHA-256 of `teacher-q.bin` as written ([`QTableFile::encode`]), so a
    /// torn pair from an interrupted save is recognised.
    #[serde(default)]
    pub q_sha256: String,
    pub curve: Vec<CurvePoint>,
    pub wall_time_s: f64,
}

/// Options of one teacher training.
#[derive(Clone, Copy, Debug)]
pub struct TeacherOptions {
    pub seed: u64,
    /// Overrides `teacher.episodes`.
    pub episodes: Option<u64>,
}

/// Greedy evaluation on fixed seeds, rollout `i` in the world
/// [`SourceWorlds::rollout`] gives it; returns (success rate, mean return,
/// mean steps).
fn evaluate(
    worlds: &mut SourceWorlds,
    cfg: &EnvConfig,
    table: &QTable,
    seed: u64,
    n: u64,
    mut on_step: impl FnMut(usize, usize, usize, usize),
) -> Result<Evaluation> {
    let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, streams::EVAL, u64::MAX));
    let (mut succ, mut ret, mut steps) = (0u64, 0.0, 0u64);
    for i in 0..n {
        let st = greedy_episode(
            worlds.rollout(i, n),
            &cfg.dfa,
            table,
            derive_seed(seed, streams::EVAL, i),
            &mut rng,
            &mut on_step,
        )?;
        succ += st.success as u64;
        ret += st.ret;
        steps += st.steps;
    }
    Ok(Evaluation {
        episode: 0,
        success_rate: succ as f64 / n as f64,
        mean_return: ret / n as f64,
        mean_steps: steps as f64 / n as f64,
    })
}

/// A trained teacher: the artifact and its Q-table.
#[derive(Clone, Debug)]
pub struct TrainedTeacher {
    pub artifact: TeacherArtifact,
    pub q: QTable,
}

/// Trains a teacher on the source variant (or its `teacher.instances`) and
/// distils it. `progress(episode)` is called after each training episode.
pub fn train_teacher(
    cfg: &EnvConfig,
    opts: TeacherOptions,
    mut progress: impl FnMut(u64),
) -> Result<TrainedTeacher> {
    let start = std::time::Instant::now();
    let f = &cfg.file;
    let tc = f.teacher;
    let mut worlds = SourceWorlds::new(cfg, opts.seed)?;
    let spec = worlds.spec().clone();
    let n_q = cfg.dfa.n_states();
    let hp = Hyper::new(&f.learning, &f.transfer.base);
    let mut learner = Learner::new(
        Method::NoTransfer,
        hp,
        spec.n_states,
        n_q,
        spec.n_actions(),
        None,
    );
    let budget = opts.episodes.unwrap_or(tc.episodes);
    if budget == 0 {
        return Err(Error::Input("teacher episodes must be at least 1".into()));
    }
    let mut run = Training::default();
    run.train(
        cfg,
        &mut worlds,
        &mut learner,
        opts.seed,
        budget,
        &mut progress,
    )?;
    let Training {
        mut transitions,
        curve,
        evaluations,
        total_steps,
        episodes_trained,
    } = run;
    // Final greedy rollouts: the states π_teacher is averaged over, and more
    // observed automaton transitions for Q_AD.
    let mut visited = BTreeSet::new();
    let last = evaluate(
        &mut worlds,
        cfg,
        &learner.q,
        opts.seed,
        tc.eval_episodes,
        |s, q, a, q2| {
            visited.insert((s, q));
            if q != q2 {
                transitions.insert((s, q, a, q2));
            }
        },
    )?;
    let knowledge = TeacherKnowledge::distil(&learner.q, &transitions, &visited, tc.tau);
    let artifact = TeacherArtifact {
        format: TEACHER_FORMAT.into(),
        crate_version: env!("CARGO_PKG_VERSION").into(),
        env: cfg.name().to_string(),
        kind: f.env.kind,
        teacher_hash: cfg.teacher_hash(),
        env_file_hash: cfg.hash(),
        seed: opts.seed,
        instances: worlds.range(),
        budget,
        episodes_trained,
        total_steps,
        greedy_success: last.success_rate,
        solved: last.success_rate >= tc.target_success,
        target_success: tc.target_success,
        tau: tc.tau,
        dfa_states: cfg.dfa.state_names().to_vec(),
        actions: spec.actions.clone(),
        evaluations,
        knowledge,
        q_sha256: crate::config::sha256_hex(&QTableFile::encode(&learner.q)),
        curve,
        wall_time_s: start.elapsed().as_secs_f64(),
    };
    Ok(TrainedTeacher {
        artifact,
        q: learner.q,
    })
}

/// What the training loop of a teacher collects.
#[derive(Default)]
struct Training {
    /// Observed automaton transitions `(s, q, a, q')` with `q ≠ q'` (for `Q_AD`).
    transitions: BTreeSet<(usize, usize, usize, usize)>,
    curve: Vec<CurvePoint>,
    evaluations: Vec<Evaluation>,
    total_steps: u64,
    episodes_trained: u64,
}

impl Training {
    /// Q-learning on the source worlds (episode `e` on the world
    /// [`SourceWorlds::next_training`] draws for it), with a greedy
    /// evaluation every `eval_every` episodes; stops once an evaluation
    /// reaches `target_success`.
    fn train(
        &mut self,
        cfg: &EnvConfig,
        worlds: &mut SourceWorlds,
        learner: &mut Learner,
        seed: u64,
        budget: u64,
        progress: &mut impl FnMut(u64),
    ) -> Result<()> {
        let tc = cfg.file.teacher;
        let eps = Epsilon {
            start: tc.epsilon_start,
            end: tc.epsilon_end,
            decay: tc.epsilon_decay_episodes,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, streams::AGENT, 0));
        for ep in 0..budget {
            let transitions = &mut self.transitions;
            let (env, instance) = worlds.next_training();
            let st = learn_episode(
                env,
                &cfg.dfa,
                learner,
                eps.at(ep),
                derive_seed(seed, streams::ENV, ep),
                &mut rng,
                |_, tr, _| {
                    if tr.q != tr.q_next {
                        transitions.insert((tr.s, tr.q, tr.a, tr.q_next));
                    }
                },
            )?;
            self.total_steps += st.steps;
            self.episodes_trained = ep + 1;
            self.curve.push(CurvePoint {
                episode: ep,
                ret: st.ret,
                steps: st.steps,
                success: st.success,
                instance,
            });
            progress(ep);
            if self.episodes_trained.is_multiple_of(tc.eval_every)
                || self.episodes_trained == budget
            {
                let mut e = evaluate(
                    worlds,
                    cfg,
                    &learner.q,
                    seed,
                    tc.eval_episodes,
                    |_, _, _, _| {},
                )?;
                e.episode = self.episodes_trained;
                let done = e.success_rate >= tc.target_success;
                self.evaluations.push(e);
                if done {
                    break;
                }
            }
        }
        Ok(())
    }
}

/// A readable summary of `Q_AD` for the CLI.
pub fn describe_knowledge(a: &TeacherArtifact) -> String {
    let k = &a.knowledge;
    let mut out = String::new();
    let mut rows: BTreeMap<(usize, usize), (f64, u64)> = BTreeMap::new();
    for q in 0..k.n_q {
        for q2 in 0..k.n_q {
            if k.q_ad_count[q][q2] > 0 {
                rows.insert((q, q2), (k.q_ad[q][q2], k.q_ad_count[q][q2]));
            }
        }
    }
    out.push_str("Q_AD(q, q') (mean teacher Q over distinct triggering (s,a); count):\n");
    for ((q, q2), (v, n)) in rows {
        out.push_str(&format!(
            "  {:>12} -> {:<12} {:>10.3}  ({n})\n",
            a.dfa_states[q], a.dfa_states[q2], v
        ));
    }
    out.push_str("Φ(q) (mean greedy teacher value over its states in q):\n");
    for q in 0..k.n_q {
        match k.potential.get(q).copied().flatten() {
            Some(v) => out.push_str(&format!("  {:>12}: {v:.3}\n", a.dfa_states[q])),
            None => out.push_str(&format!(
                "  {:>12}: (not visited by the greedy teacher; 0)\n",
                a.dfa_states[q]
            )),
        }
    }
    out.push_str("π_teacher(a | q):\n");
    for q in 0..k.n_q {
        match &k.policy[q] {
            Some(p) => {
                let cells: Vec<String> = a
                    .actions
                    .iter()
                    .zip(p)
                    .map(|(n, v)| format!("{n}={v:.3}"))
                    .collect();
                out.push_str(&format!(
                    "  {:>12}: {}  ({} states)\n",
                    a.dfa_states[q],
                    cells.join(" "),
                    k.policy_count[q]
                ));
            }
            None => out.push_str(&format!(
                "  {:>12}: (not visited by the greedy teacher)\n",
                a.dfa_states[q]
            )),
        }
    }
    out
}
