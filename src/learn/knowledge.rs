//! The distilled, transferable part of a teacher (paper §3.1):
//!
//! - `Q_AD(q, q')` (eq. 4): the mean of `Q_teacher(s, a)` over the distinct
//!   `(s, a)` pairs, with `s` in automaton state `q`, that the teacher was seen
//!   to take (during training and the final greedy rollouts) and that moved
//!   the DFA from `q` to `q' ≠ q`. The count is recorded; unseen transitions give 0.
//! - `π_teacher(a | q)` (eq. 3): the average, over the distinct states visited
//!   in automaton state `q` during the final greedy rollouts, of
//!   `softmax(Q_teacher(s, ·)/τ)`. It is indexed by `q` only, which makes it
//!   transferable between different state spaces. Automaton states the greedy
//!   teacher never visits are outside its domain (no policy term there).

use crate::learn::qtable::{softmax, QTable, MAX_ACTIONS};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// The distilled, transferable part of a teacher.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TeacherKnowledge {
    pub n_q: usize,
    pub n_actions: usize,
    /// `Q_AD[q][q']` (eq. 4), 0 where unseen.
    pub q_ad: Vec<Vec<f64>>,
    /// Number of distinct `(s, a)` pairs averaged into each `Q_AD[q][q']`.
    pub q_ad_count: Vec<Vec<u64>>,
    /// `π_teacher(· | q)`, `None` outside the teacher's domain.
    pub policy: Vec<Option<Vec<f64>>>,
    /// Number of distinct states averaged into each `π_teacher(· | q)`.
    pub policy_count: Vec<u64>,
    /// The automaton potential `Φ(q)`: the mean over the same states of the
    /// teacher's greedy value `max_a Q_T(s, a)`; `None` outside the teacher's
    /// domain (the shaping then uses 0). Empty in artifacts written before
    /// it existed (retrain the teacher to use `ad_potential`).
    #[serde(default)]
    pub potential: Vec<Option<f64>>,
}

impl TeacherKnowledge {
    #[inline]
    pub fn q_ad(&self, q: usize, q_next: usize) -> f64 {
        self.q_ad[q][q_next]
    }

    #[inline]
    pub fn policy(&self, q: usize) -> Option<&[f64]> {
        self.policy[q].as_deref()
    }

    /// `Φ(q)`, 0 outside the teacher's domain.
    #[inline]
    pub fn potential(&self, q: usize) -> f64 {
        self.potential.get(q).copied().flatten().unwrap_or(0.0)
    }

    /// Whether the artifact carries the potential (written by this version).
    pub fn has_potential(&self) -> bool {
        self.potential.len() == self.n_q
    }

    /// Made-up knowledge for benchmarks and tests: `Q_AD(q, q+1) = 10`, a
    /// policy preferring action 0 in every automaton state, and `Φ(q) = 10q`.
    pub fn synthetic(n_q: usize, n_actions: usize) -> Self {
        let mut q_ad = vec![vec![0.0; n_q]; n_q];
        for (q, row) in q_ad.iter_mut().enumerate().take(n_q.saturating_sub(1)) {
            row[q + 1] = 10.0;
        }
        let mut p = vec![0.5 / n_actions as f64; n_actions];
        p[0] += 0.5;
        TeacherKnowledge {
            n_q,
            n_actions,
            q_ad,
            q_ad_count: vec![vec![1; n_q]; n_q],
            policy: vec![Some(p); n_q],
            policy_count: vec![1; n_q],
            potential: (0..n_q).map(|q| Some(10.0 * q as f64)).collect(),
        }
    }

    /// Distils knowledge from a teacher table (eqs. 3–4, and the potential
    /// `Φ`). `transitions` are the observed `(s, q, a, q')` with `q ≠ q'`;
    /// `visited` the `(s, q)` of greedy rollouts.
    pub fn distil(
        table: &QTable,
        transitions: &BTreeSet<(usize, usize, usize, usize)>,
        visited: &BTreeSet<(usize, usize)>,
        tau: f64,
    ) -> Self {
        let n_q = table.n_q();
        let n_a = table.n_actions();
        let mut sum = vec![vec![0.0; n_q]; n_q];
        let mut count = vec![vec![0u64; n_q]; n_q];
        for &(s, q, a, q2) in transitions {
            debug_assert_ne!(q, q2);
            sum[q][q2] += table.get(s, q, a);
            count[q][q2] += 1;
        }
        let q_ad = sum
            .iter()
            .zip(&count)
            .map(|(row, c)| {
                row.iter()
                    .zip(c)
                    .map(|(&v, &n)| if n > 0 { v / n as f64 } else { 0.0 })
                    .collect()
            })
            .collect();
        let mut pol = vec![vec![0.0; n_a]; n_q];
        let mut value = vec![0.0; n_q];
        let mut pcount = vec![0u64; n_q];
        let mut buf = [0.0; MAX_ACTIONS];
        for &(s, q) in visited {
            softmax(table.row(s, q), tau, &mut buf[..n_a]);
            for (p, b) in pol[q].iter_mut().zip(&buf[..n_a]) {
                *p += b;
            }
            value[q] += table.max(s, q);
            pcount[q] += 1;
        }
        let policy = pol
            .into_iter()
            .zip(&pcount)
            .map(|(p, &n)| (n > 0).then(|| p.into_iter().map(|v| v / n as f64).collect()))
            .collect();
        let potential = value
            .into_iter()
            .zip(&pcount)
            .map(|(v, &n)| (n > 0).then(|| v / n as f64))
            .collect();
        TeacherKnowledge {
            n_q,
            n_actions: n_a,
            q_ad,
            q_ad_count: count,
            policy,
            policy_count: pcount,
            potential,
        }
    }
}
