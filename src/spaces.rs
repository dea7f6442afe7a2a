//! The values an environment step produces, shared by the environments, the
//! automaton ([`crate::dfa`]) and the discretizer ([`crate::discretize`]):
//! observations, their declared components, and the labels of a step.

use serde::Serialize;

/// Largest observation dimension any environment uses.
pub const MAX_OBS: usize = 16;
/// Largest number of labels one step can report.
pub const MAX_LABELS: usize = 8;

/// An observation: a small fixed-capacity vector of `f64` (no allocation per step).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obs {
    pub(crate) len: u8,
    pub(crate) values: [f64; MAX_OBS],
}

impl Obs {
    /// Copies `values` (at most [`MAX_OBS`] of them).
    #[inline]
    pub fn from_slice(values: &[f64]) -> Self {
        assert!(values.len() <= MAX_OBS, "observation longer than MAX_OBS");
        let mut v = [0.0; MAX_OBS];
        v[..values.len()].copy_from_slice(values);
        Obs {
            len: values.len() as u8,
            values: v,
        }
    }

    #[inline]
    pub fn as_slice(&self) -> &[f64] {
        &self.values[..self.len as usize]
    }

    #[inline]
    pub fn len(&self) -> usize {
        self.len as usize
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

impl std::ops::Index<usize> for Obs {
    type Output = f64;
    #[inline]
    fn index(&self, i: usize) -> &f64 {
        &self.as_slice()[i]
    }
}

/// The labels (atomic propositions) that hold after a step, as indices into
/// [`EnvSpec::labels`](crate::env::EnvSpec::labels), in the order the environment reports them. The DFA
/// consumes them in this order; a label may repeat (e.g. one `factory` per tool).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Labels {
    len: u8,
    ids: [u8; MAX_LABELS],
}

impl Labels {
    #[inline]
    pub const fn new() -> Self {
        Labels {
            len: 0,
            ids: [0; MAX_LABELS],
        }
    }

    /// Appends a label id. Panics if more than [`MAX_LABELS`] are pushed (a bug in an env).
    #[inline]
    pub fn push(&mut self, id: usize) {
        assert!(
            (self.len as usize) < MAX_LABELS,
            "too many labels in one step"
        );
        self.ids[self.len as usize] = id as u8;
        self.len += 1;
    }

    #[inline]
    pub fn as_slice(&self) -> &[u8] {
        &self.ids[..self.len as usize]
    }

    #[inline]
    pub fn iter(&self) -> impl Iterator<Item = usize> + '_ {
        self.as_slice().iter().map(|&i| i as usize)
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    #[inline]
    pub fn len(&self) -> usize {
        self.len as usize
    }

    #[inline]
    pub fn contains(&self, id: usize) -> bool {
        self.as_slice().iter().any(|&i| i as usize == id)
    }
}

/// One observation component: name, declared bounds and unit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ObsDim {
    pub name: String,
    pub low: f64,
    pub high: f64,
    pub unit: String,
}

impl ObsDim {
    pub fn new(name: &str, low: f64, high: f64, unit: &str) -> Self {
        ObsDim {
            name: name.to_string(),
            low,
            high,
            unit: unit.to_string(),
        }
    }
}

/// One dimension of a variant's tabular state, as an inter-task mapping
/// ([`crate::mapping`]) reads it on the target and writes it on the source.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StateDim {
    /// The observation component it is made of.
    pub name: String,
    /// Its range: a discretizer dimension's `[low, high]`, a grid
    /// coordinate's `[0, width − 1]`, a categorical dimension's `[0, n − 1]`.
    pub low: f64,
    pub high: f64,
    /// `Some(n)`: the values are the integers `0..n` (flags, counts,
    /// discrete levels), mapped by value; `None`: continuous (rescaled).
    pub categories: Option<usize>,
}

impl StateDim {
    pub fn continuous(name: &str, low: f64, high: f64) -> Self {
        StateDim {
            name: name.to_string(),
            low,
            high,
            categories: None,
        }
    }

    pub fn categorical(name: &str, n: usize) -> Self {
        StateDim {
            name: name.to_string(),
            low: 0.0,
            high: n.saturating_sub(1) as f64,
            categories: Some(n),
        }
    }
}

/// A variant's tabular state space seen as named dimensions: what an
/// inter-task mapping needs of the two variants. Every tabular state has a
/// representative point (one value per dimension: a bin's centre, a
/// category, a grid cell and its inventory), and every point has a nearest
/// tabular state, so a mapping is a total function of the student's state.
pub trait StateSpace: Send + Sync {
    /// The dimensions, in the order of [`StateSpace::point`].
    fn dims(&self) -> &[StateDim];
    /// Number of tabular states.
    fn n_states(&self) -> usize;
    /// The representative point of tabular state `s` (`out.len() == dims().len()`).
    fn point(&self, s: usize, out: &mut [f64]);
    /// The tabular state whose representative point is nearest to `point`
    /// (values outside a dimension's range clamp to it; categorical values
    /// round). Never fails: every point has a state.
    fn nearest(&self, point: &[f64]) -> usize;
}
