//! The teacher's Q-table seen through the inter-task mapping χ
//! ([`crate::mapping`]): tactical knowledge indexed by the student's own
//! state, `Q_T(χ(s), q, a)`, and what the mapped methods read of it
//! (`docs/METHODS.md` §9):
//!
//! - the value prior of `q_reuse`, `β·Q_T(χ(s), q, a)`;
//! - the greedy teacher action of `policy_reuse`, `argmax_a Q_T(χ(s), q, a)`;
//! - the state potential `Φ(s, q) = max_a Q_T(χ(s), q, a)` of
//!   `potential_mapped` and `potential_gated`;
//! - the state-mapped policy `π_T(a | χ(s), q) = softmax(Q_T(χ(s), q, ·)/τ)`
//!   of `pd_mapped`, `cadent_mapped` and `cadent_additive_mapped`.
//!
//! A teacher row that is all zeros (a source state and automaton state whose
//! values the teacher never updated) carries no advice: its potential is 0,
//! it has no policy (no policy term, no reused action), and its prior is 0.

use crate::learn::qtable::{softmax, QTable, MAX_ACTIONS};

/// `Q_T(χ(s), q, ·)` for every student state `s` and automaton state `q`,
/// with its maximum and its softmax, in the student's table layout.
#[derive(Clone, Debug, PartialEq)]
pub struct MappedTeacher {
    n_states: usize,
    n_q: usize,
    n_actions: usize,
    /// χ(s) of every student state.
    chi: Vec<u32>,
    /// `Q_T(χ(s), q, a)` at `(s·|Q| + q)·|A| + a`.
    q: Vec<f64>,
    /// `Φ(s, q) = max_a Q_T(χ(s), q, a)` at `s·|Q| + q` (0 without advice).
    phi: Vec<f64>,
    /// `π_T(a | χ(s), q)`, same layout as `q`.
    policy: Vec<f64>,
    /// Whether the teacher row of `(χ(s), q)` carries advice.
    known: Vec<bool>,
    /// The temperature τ of the policy.
    tau: f64,
}

impl MappedTeacher {
    /// The teacher's table `teacher` (source states) seen through `chi`
    /// (one source state per student state), with temperature `tau`.
    pub fn new(teacher: &QTable, chi: Vec<u32>, tau: f64) -> Self {
        let (n_q, n_a) = (teacher.n_q(), teacher.n_actions());
        let n = chi.len();
        let mut q = Vec::with_capacity(n * n_q * n_a);
        let mut phi = Vec::with_capacity(n * n_q);
        let mut policy = Vec::with_capacity(n * n_q * n_a);
        let mut known = Vec::with_capacity(n * n_q);
        let mut buf = [0.0; MAX_ACTIONS];
        for &c in &chi {
            for qq in 0..n_q {
                let row = teacher.row(c as usize, qq);
                let k = row.iter().any(|&v| v != 0.0);
                q.extend_from_slice(row);
                known.push(k);
                if k {
                    phi.push(teacher.max(c as usize, qq));
                    softmax(row, tau, &mut buf[..n_a]);
                    policy.extend_from_slice(&buf[..n_a]);
                } else {
                    phi.push(0.0);
                    policy.extend(std::iter::repeat_n(0.0, n_a));
                }
            }
        }
        MappedTeacher {
            n_states: n,
            n_q,
            n_actions: n_a,
            chi,
            q,
            phi,
            policy,
            known,
            tau,
        }
    }

    /// Made-up mapped knowledge for tests and benchmarks: a teacher whose
    /// value is `10·q + a` wherever `s` is even (and no advice at odd `s`),
    /// mapped with χ(s) = s.
    pub fn synthetic(n_states: usize, n_q: usize, n_actions: usize) -> Self {
        let mut t = QTable::new(n_states, n_q, n_actions, 0.0);
        for s in (0..n_states).step_by(2) {
            for q in 0..n_q {
                for a in 0..n_actions {
                    t.set(s, q, a, 10.0 * q as f64 + a as f64 + 1.0);
                }
            }
        }
        MappedTeacher::new(&t, (0..n_states as u32).collect(), 2.0)
    }

    pub fn n_states(&self) -> usize {
        self.n_states
    }

    pub fn n_q(&self) -> usize {
        self.n_q
    }

    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// The temperature τ of [`MappedTeacher::policy`].
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// χ(s).
    #[inline(always)]
    pub fn chi(&self, s: usize) -> u32 {
        self.chi[s]
    }

    /// χ of every student state.
    pub fn chi_table(&self) -> &[u32] {
        &self.chi
    }

    /// `Q_T(χ(s), q, ·)`.
    #[inline(always)]
    pub fn row(&self, s: usize, q: usize) -> &[f64] {
        let o = (s * self.n_q + q) * self.n_actions;
        &self.q[o..o + self.n_actions]
    }

    /// Every `Q_T(χ(s), q, a)`, in the student's table layout.
    pub fn values(&self) -> &[f64] {
        &self.q
    }

    /// `Φ(s, q) = max_a Q_T(χ(s), q, a)` (0 without advice).
    #[inline(always)]
    pub fn potential(&self, s: usize, q: usize) -> f64 {
        self.phi[s * self.n_q + q]
    }

    /// Whether the teacher has advice at `(χ(s), q)`.
    #[inline(always)]
    pub fn known(&self, s: usize, q: usize) -> bool {
        self.known[s * self.n_q + q]
    }

    /// `π_T(a | χ(s), q)`, `None` without advice.
    #[inline(always)]
    pub fn policy(&self, s: usize, q: usize, a: usize) -> Option<f64> {
        let i = s * self.n_q + q;
        self.known[i].then(|| self.policy[i * self.n_actions + a])
    }

    /// The largest `|Φ(s, q)|` (for the Q range a shaped learner may reach).
    pub fn max_abs_potential(&self) -> f64 {
        self.phi.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }

    /// The largest `|Q_T(χ(s), q, a)|`.
    pub fn max_abs_value(&self) -> f64 {
        self.q.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_follow_chi_and_unknown_rows_give_no_advice() {
        let mut t = QTable::new(3, 2, 2, 0.0);
        t.set(0, 0, 0, 1.0);
        t.set(0, 0, 1, 3.0);
        t.set(2, 1, 1, -2.0);
        // Student states 0..4 map to source 2, 0, 0, 1.
        let m = MappedTeacher::new(&t, vec![2, 0, 0, 1], 2.0);
        assert_eq!(m.row(1, 0), &[1.0, 3.0]);
        assert_eq!(m.row(2, 0), &[1.0, 3.0]);
        assert_eq!(m.potential(1, 0), 3.0);
        assert_eq!(m.potential(0, 1), 0.0, "max of [0, -2] is 0");
        assert!(m.known(0, 1));
        assert!(!m.known(3, 0), "source state 1 was never updated");
        assert_eq!(m.potential(3, 0), 0.0);
        assert_eq!(m.policy(3, 0, 0), None);
        let p1 = m.policy(1, 0, 1).unwrap();
        let want = 1.0 / (1.0 + (-(3.0f64 - 1.0) / 2.0).exp());
        assert!((p1 - want).abs() < 1e-15);
        assert_eq!(m.chi(0), 2);
        assert_eq!(m.max_abs_value(), 3.0);
    }
}
