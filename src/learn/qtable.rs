//! Dense tabular Q-function over product states `(s, q)` and actions.

use rand::Rng;

/// Largest action count (rows are copied to the stack in hot paths).
pub const MAX_ACTIONS: usize = 16;

/// `Q(s, q, a)` stored densely, row-major as `[(s·|Q| + q)·|A| + a]`.
/// A table made by [`QTable::ignoring_q`] has one row per `s` and reads
/// every `q` as 0 (`no_automaton`: Q on the environment state alone).
#[derive(Clone, Debug, PartialEq)]
pub struct QTable {
    n_states: usize,
    n_q: usize,
    n_actions: usize,
    /// `q & q_mask` is the automaton index used: `usize::MAX` (every `q`
    /// its own row), or 0 for a table that ignores `q`.
    q_mask: usize,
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
            q_mask: usize::MAX,
            data: vec![init; n],
        }
    }

    /// A table over the environment state alone, filled with 0: `|Q| = 1`,
    /// and every access with any automaton state `q` reads row `s`
    /// (`no_automaton`).
    pub fn ignoring_q(n_states: usize, n_actions: usize) -> Self {
        QTable {
            q_mask: 0,
            ..QTable::new(n_states, 1, n_actions, 0.0)
        }
    }

    /// Whether every automaton state reads the same row ([`QTable::ignoring_q`]).
    pub fn ignores_q(&self) -> bool {
        self.q_mask == 0
    }

    /// A table holding `data` (in table order: `(s·|Q| + q)·|A| + a`).
    pub fn from_values(n_states: usize, n_q: usize, n_actions: usize, data: Vec<f64>) -> Self {
        let t = QTable::new(0, n_q, n_actions, 0.0);
        assert_eq!(
            data.len(),
            n_states * n_q * n_actions,
            "table data does not match its shape"
        );
        QTable {
            n_states,
            data,
            ..t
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
        debug_assert!(s < self.n_states && (q & self.q_mask) < self.n_q);
        (s * self.n_q + (q & self.q_mask)) * self.n_actions
    }

    #[inline]
    pub fn row(&self, s: usize, q: usize) -> &[f64] {
        let o = self.offset(s, q);
        &self.data[o..o + self.n_actions]
    }

    /// [`QTable::offset`] with the action count `N` as a constant (0: the
    /// table's own; the caller checked that `N` is it).
    #[inline(always)]
    pub(crate) fn offset_w<const N: usize>(&self, s: usize, q: usize) -> usize {
        if N == 0 {
            self.offset(s, q)
        } else {
            debug_assert!(N == self.n_actions && s < self.n_states && (q & self.q_mask) < self.n_q);
            (s * self.n_q + (q & self.q_mask)) * N
        }
    }

    /// [`QTable::row`] with the action count `N` as a constant (see
    /// [`QTable::offset_w`]): scans over it are unrolled.
    #[inline(always)]
    pub(crate) fn row_w<const N: usize>(&self, s: usize, q: usize) -> &[f64] {
        if N == 0 {
            self.row(s, q)
        } else {
            let o = self.offset_w::<N>(s, q);
            &self.data[o..o + N]
        }
    }

    /// [`QTable::max`] over [`QTable::row_w`].
    #[inline(always)]
    pub(crate) fn max_w<const N: usize>(&self, s: usize, q: usize) -> f64 {
        with_width(self.row_w::<N>(s, q), row_max)
    }

    /// [`QTable::epsilon_greedy`] over [`QTable::row_w`].
    #[inline(always)]
    pub(crate) fn epsilon_greedy_w<const N: usize, R: Rng>(
        &self,
        s: usize,
        q: usize,
        epsilon: f64,
        rng: &mut R,
    ) -> usize {
        if epsilon > 0.0 && rng.random::<f64>() < epsilon {
            rng.random_range(0..self.n_actions)
        } else {
            argmax_random_tie(self.row_w::<N>(s, q), rng)
        }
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
        with_width(self.row(s, q), row_max)
    }

    /// `argmax_a Q(s, q, a)` with ties broken uniformly at random.
    #[inline(always)]
    pub fn greedy<R: Rng>(&self, s: usize, q: usize, rng: &mut R) -> usize {
        argmax_random_tie(self.row(s, q), rng)
    }

    /// ε-greedy action over `Q(s, q, ·)`.
    #[inline]
    pub fn epsilon_greedy<R: Rng>(&self, s: usize, q: usize, epsilon: f64, rng: &mut R) -> usize {
        self.epsilon_greedy_w::<0, R>(s, q, epsilon, rng)
    }

    /// Sets the value at flat offset `off` ([`QTable::offset`] + action).
    #[inline(always)]
    pub(crate) fn set_at(&mut self, off: usize, v: f64) {
        self.data[off] = v;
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

/// `f(row)` with the row's length a compile-time constant when it is an
/// action count of the built-in environments (3, 5 or 6), so that the scans
/// over a row are unrolled; other lengths are scanned as they are. The same
/// operations in the same order either way.
#[inline(always)]
fn with_width<T>(row: &[f64], f: impl Fn(&[f64]) -> T) -> T {
    match row.len() {
        3 => f(<&[f64; 3]>::try_from(row).expect("length 3")),
        5 => f(<&[f64; 5]>::try_from(row).expect("length 5")),
        6 => f(<&[f64; 6]>::try_from(row).expect("length 6")),
        _ => f(row),
    }
}

/// The largest value (`-∞` for an empty row).
#[inline(always)]
fn row_max(row: &[f64]) -> f64 {
    row.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// `(largest value, how many entries equal it, index of the first)`.
#[inline(always)]
fn scan_max(row: &[f64]) -> (f64, usize, usize) {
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
    (best, count, first)
}

/// Index of the largest value, ties broken uniformly at random.
#[inline(always)]
pub fn argmax_random_tie<R: Rng>(row: &[f64], rng: &mut R) -> usize {
    let (best, count, first) = with_width(row, scan_max);
    if count <= 1 {
        return first;
    }
    pick_tie(row, best, count, first, rng)
}

/// The `k`-th (uniformly drawn) of the `count` entries equal to `best`.
#[inline(never)]
fn pick_tie<R: Rng>(row: &[f64], best: f64, count: usize, first: usize, rng: &mut R) -> usize {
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

/// `softmax(row / tau)[a]` alone: the same operations as [`softmax`] for
/// that entry (so the same bits), without dividing the others.
#[inline]
pub fn softmax_at(row: &[f64], tau: f64, a: usize) -> f64 {
    with_width(row, |row| {
        let m = row_max(row);
        let mut sum = 0.0;
        let mut at = 0.0;
        for (i, &v) in row.iter().enumerate() {
            let e = ((v - m) / tau).exp();
            if i == a {
                at = e;
            }
            sum += e;
        }
        at / sum
    })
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

    /// `softmax_at` is `softmax` at one entry, bit for bit, for the widths
    /// with an unrolled scan and the others.
    #[test]
    fn softmax_at_is_softmax_at_each_entry() {
        let values = [0.3, -1.25, 7.5, 0.3, 2.0, -0.0, 11.0, 4.5];
        for n in 1..=values.len() {
            let row = &values[..n];
            for tau in [1.0, 0.37, 5.0] {
                let mut out = [0.0; 8];
                softmax(row, tau, &mut out[..n]);
                for (a, p) in out[..n].iter().enumerate() {
                    assert_eq!(
                        softmax_at(row, tau, a).to_bits(),
                        p.to_bits(),
                        "{n} {tau} {a}"
                    );
                }
            }
        }
    }

    /// The row scans give the same maximum and ties for every width.
    #[test]
    fn scans_agree_across_widths() {
        let values = [0.5, 2.0, -3.0, 2.0, 1.0, 2.0, -0.0, 0.0];
        for n in 1..=values.len() {
            let row = &values[..n];
            let (best, count, first) = with_width(row, scan_max);
            let want = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(best, want);
            assert_eq!(with_width(row, row_max), want);
            assert_eq!(count, row.iter().filter(|&&v| v == want).count());
            assert_eq!(first, row.iter().position(|&v| v == want).unwrap());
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
