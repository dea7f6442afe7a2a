//! Dense tabular Q-function over product states `(s, q)` and actions.

use rand::Rng;

/// Largest action count (rows are copied to the stack in hot paths).
pub const MAX_ACTIONS: usize = 16;

/// `Q(s, q, a)` stored densely, row-major as `[(s·|Q| + q)·|A| + a]`.
#[derive(Clone, Debug, PartialEq)]
pub struct QTable {
    n_states: usize,
    n_q: usize,
    n_actions: usize,
    data: Vec<f64>,
}

impl QTable {
    /// A table filled with `init` (0 for every method, per Algorithm 1).
    pub fn new(n_states: usize, n_q: usize, n_actions: usize, init: f64) -> Self {
        assert!(
            (1..=MAX_ACTIONS).contains(&n_actions),
            "1..={MAX_ACTIONS} actions supported"
        );
        let n = n_states
            .checked_mul(n_q)
            .and_then(|x| x.checked_mul(n_actions))
            .expect("table size overflows");
        QTable {
            n_states,
            n_q,
            n_actions,
            data: vec![init; n],
        }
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

    /// Flat offset of `(s, q, 0)`.
    #[inline]
    pub fn offset(&self, s: usize, q: usize) -> usize {
        debug_assert!(s < self.n_states && q < self.n_q);
        (s * self.n_q + q) * self.n_actions
    }

    #[inline]
    pub fn row(&self, s: usize, q: usize) -> &[f64] {
        let o = self.offset(s, q);
        &self.data[o..o + self.n_actions]
    }

    #[inline]
    pub fn get(&self, s: usize, q: usize, a: usize) -> f64 {
        self.data[self.offset(s, q) + a]
    }

    #[inline]
    pub fn set(&mut self, s: usize, q: usize, a: usize, v: f64) {
        let o = self.offset(s, q) + a;
        self.data[o] = v;
    }

    /// `max_a Q(s, q, a)`.
    #[inline]
    pub fn max(&self, s: usize, q: usize) -> f64 {
        self.row(s, q)
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// `argmax_a Q(s, q, a)` with ties broken uniformly at random.
    #[inline]
    pub fn greedy<R: Rng>(&self, s: usize, q: usize, rng: &mut R) -> usize {
        argmax_random_tie(self.row(s, q), rng)
    }

    /// ε-greedy action over `Q(s, q, ·)`.
    #[inline]
    pub fn epsilon_greedy<R: Rng>(&self, s: usize, q: usize, epsilon: f64, rng: &mut R) -> usize {
        if epsilon > 0.0 && rng.random::<f64>() < epsilon {
            rng.random_range(0..self.n_actions)
        } else {
            self.greedy(s, q, rng)
        }
    }

    /// All values.
    pub fn values(&self) -> &[f64] {
        &self.data
    }

    /// Largest `|Q|`.
    pub fn max_abs(&self) -> f64 {
        self.data.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }

    /// `(min, max)` over all entries.
    pub fn min_max(&self) -> (f64, f64) {
        self.data
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            })
    }

    /// True when every entry is finite.
    pub fn all_finite(&self) -> bool {
        self.data.iter().all(|v| v.is_finite())
    }
}

/// Index of the largest value, ties broken uniformly at random.
#[inline]
pub fn argmax_random_tie<R: Rng>(row: &[f64], rng: &mut R) -> usize {
    let mut best = f64::NEG_INFINITY;
    let mut count = 0usize;
    let mut first = 0usize;
    for (i, &v) in row.iter().enumerate() {
        if v > best {
            best = v;
            count = 1;
            first = i;
        } else if v == best {
            count += 1;
        }
    }
    if count <= 1 {
        return first;
    }
    let mut k = rng.random_range(0..count);
    for (i, &v) in row.iter().enumerate() {
        if v == best {
            if k == 0 {
                return i;
            }
            k -= 1;
        }
    }
    first
}

/// `softmax(row / tau)` into `out` (numerically stable).
#[inline]
pub fn softmax(row: &[f64], tau: f64, out: &mut [f64]) {
    let m = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut sum = 0.0;
    for (o, &v) in out.iter_mut().zip(row) {
        *o = ((v - m) / tau).exp();
        sum += *o;
    }
    for o in out.iter_mut().take(row.len()) {
        *o /= sum;
    }
}

/// Binary Q-table file: magic `CADENTQ1`, then `n_states, n_q, n_actions` as
/// u64 LE, then the values as f64 LE in table order.
pub struct QTableFile;

impl QTableFile {
    pub fn encode(q: &QTable) -> Vec<u8> {
        let mut out = Vec::with_capacity(32 + q.values().len() * 8);
        out.extend_from_slice(b"CADENTQ1");
        for n in [q.n_states(), q.n_q(), q.n_actions()] {
            out.extend_from_slice(&(n as u64).to_le_bytes());
        }
        for v in q.values() {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    pub fn decode(bytes: &[u8]) -> std::result::Result<QTable, String> {
        if bytes.len() < 32 || &bytes[..8] != b"CADENTQ1" {
            return Err("not a cadent Q-table file".into());
        }
        let rd = |i: usize| {
            u64::from_le_bytes(bytes[8 + 8 * i..16 + 8 * i].try_into().unwrap()) as usize
        };
        let (ns, nq, na) = (rd(0), rd(1), rd(2));
        let n = ns
            .checked_mul(nq)
            .and_then(|x| x.checked_mul(na))
            .ok_or("bad dimensions")?;
        if na == 0 || na > MAX_ACTIONS || bytes.len() != 32 + 8 * n {
            return Err("truncated or inconsistent Q-table file".into());
        }
        let mut q = QTable::new(ns, nq, na, 0.0);
        for s in 0..ns {
            for qq in 0..nq {
                for a in 0..na {
                    let i = (s * nq + qq) * na + a;
                    let o = 32 + 8 * i;
                    q.set(
                        s,
                        qq,
                        a,
                        f64::from_le_bytes(bytes[o..o + 8].try_into().unwrap()),
                    );
                }
            }
        }
        Ok(q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn ties_are_broken_uniformly() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let row = [1.0, 3.0, 3.0, 0.0, 3.0];
        let mut counts = [0usize; 5];
        for _ in 0..30_000 {
            counts[argmax_random_tie(&row, &mut rng)] += 1;
        }
        assert_eq!(counts[0] + counts[3], 0);
        for &c in &[counts[1], counts[2], counts[4]] {
            assert!((9_000..11_000).contains(&c), "{counts:?}");
        }
    }

    #[test]
    fn unique_max_is_chosen() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        assert_eq!(argmax_random_tie(&[0.0, -1.0, 2.0], &mut rng), 2);
    }

    #[test]
    fn softmax_sums_to_one_and_respects_temperature() {
        let mut out = [0.0; 3];
        softmax(&[1.0, 2.0, 3.0], 1.0, &mut out);
        assert!((out.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let e = [1f64.exp(), 2f64.exp(), 3f64.exp()];
        let z: f64 = e.iter().sum();
        for i in 0..3 {
            assert!((out[i] - e[i] / z).abs() < 1e-12);
        }
        let mut hot = [0.0; 3];
        softmax(&[1.0, 2.0, 3.0], 100.0, &mut hot);
        assert!(hot[2] - hot[0] < out[2] - out[0]);
    }
}
