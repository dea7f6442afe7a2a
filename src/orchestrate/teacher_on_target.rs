//! The teacher acting alone on the student's task: its greedy policy on
//! `Q_T(χ(s), q, ·)` (the mapped values the mapped methods read), evaluated
//! with the greedy-evaluation episodes of the target (`[learning]
//! eval_episodes`), no learning. A "misleading" source is one whose mapped
//! teacher does clearly worse here than the file's own (docs/METHODS.md
//! §12): this is what measures it, rather than the name of the change.
//!
//! Per seed `n`, the episodes are the ones a student's greedy evaluation of
//! seed `n` plays (`derive_seed(n, STUDENT_EVAL, i)`), so a good and a
//! misleading teacher are compared on the same episodes, paired by seed.
//! Unadvised rows (a source state the teacher never updated) are all zero:
//! the greedy action there is a tie broken at random, as for a student.

use crate::config::EnvConfig;
use crate::env::Variant;
use crate::error::Result;
use crate::learn::mapped::MappedTeacher;
use crate::learn::student::evaluate_greedy;
use crate::learn::QTable;
use crate::orchestrate::runner::ObtainedTeacher;
use serde::{Deserialize, Serialize};

/// The mapped teacher's greedy return on the target, per seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TeacherOnTarget {
    /// Greedy episodes per seed.
    pub episodes: u64,
    /// Per seed (the study's seeds, in order): mean greedy return.
    pub per_seed: Vec<f64>,
    /// Per seed: greedy success rate.
    pub success: Vec<f64>,
}

impl TeacherOnTarget {
    pub fn mean(&self) -> f64 {
        crate::analysis::stats::mean(&self.per_seed)
    }

    pub fn mean_success(&self) -> f64 {
        crate::analysis::stats::mean(&self.success)
    }
}

/// The teacher `t` of `cfg`'s source acting through `cfg`'s mapping χ on
/// `cfg`'s target, for each of `seeds`; `None` when `cfg` has no mapping
/// (its variants have no tabular dimensions to map).
pub fn evaluate(
    cfg: &EnvConfig,
    t: &ObtainedTeacher,
    seeds: &[u64],
) -> Result<Option<TeacherOnTarget>> {
    if cfg.mapping().is_err() {
        return Ok(None);
    }
    let chi = cfg.mapping_table()?;
    let mapped = MappedTeacher::new(&*t.q_for(cfg)?, chi, t.artifact.tau);
    let q = QTable::from_values(
        mapped.n_states(),
        mapped.n_q(),
        mapped.n_actions(),
        mapped.values().to_vec(),
    );
    let mut env = cfg.build(Variant::Target)?;
    let episodes = cfg.file.learning.eval_episodes.max(1);
    let (mut per_seed, mut success) = (Vec::new(), Vec::new());
    for &seed in seeds {
        let row = evaluate_greedy(&mut *env, cfg, &q, seed, 0, episodes)?;
        per_seed.push(row.ret);
        success.push(row.success_rate);
    }
    Ok(Some(TeacherOnTarget {
        episodes,
        per_seed,
        success,
    }))
}
