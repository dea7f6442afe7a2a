//! Discretizers: continuous observation → tabular state index.
//!
//! Declared in an environment file per variant:
//!
//! ```toml
//! [target.discretizer]
//! dims = [
//!   { name = "x", bins = 16, low = -1.2, high = 0.6 },
//!   { name = "battery", categorical = 5 },
//! ]
//! ```
//!
//! A `bins` dimension splits `[low, high]` into equal-width bins; values
//! outside clamp to the first or last bin. A `categorical` dimension rounds the
//! value to the nearest integer and clamps it to `0..categorical`. The index is
//! mixed-radix over the dimensions in the order listed (the first dimension
//! varies slowest). Observation components not listed are ignored. A
//! non-finite observation is an error, never an index.

use crate::error::{ConfigError, EnvError};
use crate::spaces::{Obs, ObsDim, StateDim, StateSpace};
use serde::{Deserialize, Serialize};

/// One dimension as written in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DimSpec {
    /// Observation component name (see `cadent envs`).
    pub name: String,
    /// Number of equal-width bins over `[low, high]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bins: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub low: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub high: Option<f64>,
    /// Number of categories `0..categorical` (values are rounded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub categorical: Option<u64>,
}

/// The `discretizer` table of a variant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscretizerSpec {
    pub dims: Vec<DimSpec>,
}

impl DiscretizerSpec {
    /// The spec without the dimensions named in `hidden` (a task-blind
    /// variant's automaton features, [`crate::env::Observation`]); the
    /// order of the others is kept.
    pub fn without(&self, hidden: &[&str]) -> DiscretizerSpec {
        DiscretizerSpec {
            dims: self
                .dims
                .iter()
                .filter(|d| !hidden.contains(&d.name.as_str()))
                .cloned()
                .collect(),
        }
    }
}

/// One validated dimension: the observation component it reads, its size
/// (bins or categories) and how a value maps to `0..size`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Dim {
    obs: usize,
    size: usize,
    /// `(size − 1) as f64`: values at or above it clamp to the last bin.
    top: f64,
    kind: Kind,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Bins {
        low: f64,
        /// `bins / (high - low)`.
        scale: f64,
    },
    Categorical,
}

impl Dim {
    fn new(obs: usize, size: usize, kind: Kind) -> Self {
        Dim {
            obs,
            size,
            top: (size - 1) as f64,
            kind,
        }
    }

    /// The bin (or category) of a finite value, in `0..size`.
    #[inline(always)]
    fn bin(&self, v: f64) -> usize {
        match self.kind {
            Kind::Bins { low, scale } => {
                // The bin `floor(x)` clamped to `0..bins`, without
                // calling `floor` (a libm call on baseline x86-64):
                // `floor(x) <= 0` iff `x < 1`, `floor(x) >= bins − 1`
                // iff `x >= bins − 1` (an integer), and in between `x`
                // is positive, so truncation is `floor`. The same bin
                // for every `x` (±∞ and NaN included).
                let x = (v - low) * scale;
                if x < 1.0 {
                    0
                } else if x >= self.top {
                    self.size - 1
                } else {
                    x as usize
                }
            }
            Kind::Categorical => {
                let r = v.round();
                if r <= 0.0 {
                    0
                } else if r >= self.top {
                    self.size - 1
                } else {
                    r as usize
                }
            }
        }
    }

    /// The representative value of bin `b`: a bin's centre, a category itself.
    fn centre(&self, b: usize) -> f64 {
        match self.kind {
            Kind::Bins { low, scale } => low + (b as f64 + 0.5) / scale,
            Kind::Categorical => b as f64,
        }
    }
}

/// A validated discretizer.
#[derive(Clone, Debug, PartialEq)]
pub struct Discretizer {
    dims: Vec<Dim>,
    names: Vec<String>,
    /// The dimensions as a [`StateSpace`] sees them.
    state_dims: Vec<StateDim>,
    n_states: usize,
}

/// Largest tabular state count a discretizer may produce.
pub const MAX_STATES: u64 = 50_000_000;

impl Discretizer {
    /// Validates `spec` against the environment's observation components.
    /// `key` is the dotted path of the table (`target.discretizer`).
    pub fn new(
        spec: &DiscretizerSpec,
        obs: &[ObsDim],
        file: &str,
        key: &str,
    ) -> Result<Self, ConfigError> {
        let names: Vec<&str> = obs.iter().map(|d| d.name.as_str()).collect();
        if spec.dims.is_empty() {
            return Err(ConfigError::new(
                file,
                format!("{key}.dims"),
                format!(
                    "a discretizer needs at least one dimension; observation components are: {}",
                    names.join(", ")
                ),
            ));
        }
        let mut dims = Vec::new();
        let mut state_dims = Vec::new();
        let mut n_states: u64 = 1;
        for (i, d) in spec.dims.iter().enumerate() {
            let k = format!("{key}.dims[{i}]");
            let e = |sub: &str, msg: String| {
                let key = if sub.is_empty() {
                    k.clone()
                } else {
                    format!("{k}.{sub}")
                };
                ConfigError::new(file, key, msg)
            };
            let o = names.iter().position(|n| *n == d.name).ok_or_else(|| {
                e(
                    "name",
                    format!(
                        "unknown observation component `{}`; allowed: {}",
                        d.name,
                        names.join(", ")
                    ),
                )
            })?;
            if spec.dims[..i].iter().any(|p| p.name == d.name) {
                return Err(e("name", format!("component `{}` is listed twice", d.name)));
            }
            let dim = match (d.bins, d.categorical) {
                (Some(_), Some(_)) => {
                    return Err(e(
                        "",
                        "give either `bins` (with `low` and `high`) or `categorical`, not both"
                            .into(),
                    ))
                }
                (None, None) => {
                    return Err(e(
                        "",
                        "missing `bins` (with `low` and `high`) or `categorical`".into(),
                    ))
                }
                (Some(b), None) => {
                    if b == 0 || b > 100_000 {
                        return Err(e(
                            "bins",
                            format!("{b} is out of range: must be an integer in [1, 100000]"),
                        ));
                    }
                    let low = d
                        .low
                        .ok_or_else(|| e("low", "missing (required with `bins`)".into()))?;
                    let high = d
                        .high
                        .ok_or_else(|| e("high", "missing (required with `bins`)".into()))?;
                    if !low.is_finite() {
                        return Err(e("low", format!("{low} is not a finite number")));
                    }
                    if !high.is_finite() {
                        return Err(e("high", format!("{high} is not a finite number")));
                    }
                    if high <= low {
                        return Err(e(
                            "high",
                            format!("{high} must be greater than low = {low}"),
                        ));
                    }
                    Dim::new(
                        o,
                        b as usize,
                        Kind::Bins {
                            low,
                            scale: b as f64 / (high - low),
                        },
                    )
                }
                (None, Some(c)) => {
                    if c == 0 || c > 100_000 {
                        return Err(e(
                            "categorical",
                            format!("{c} is out of range: must be an integer in [1, 100000]"),
                        ));
                    }
                    if d.low.is_some() || d.high.is_some() {
                        return Err(e("", "`low`/`high` apply only to `bins` dimensions".into()));
                    }
                    Dim::new(o, c as usize, Kind::Categorical)
                }
            };
            n_states = n_states.saturating_mul(dim.size as u64);
            state_dims.push(match dim.kind {
                Kind::Bins { .. } => {
                    StateDim::continuous(&d.name, d.low.expect("checked"), d.high.expect("checked"))
                }
                Kind::Categorical => StateDim::categorical(&d.name, dim.size),
            });
            dims.push(dim);
        }
        if n_states > MAX_STATES {
            return Err(ConfigError::new(
                file,
                format!("{key}.dims"),
                format!("the product of bins is {n_states} states; at most {MAX_STATES} allowed"),
            ));
        }
        Ok(Discretizer {
            dims,
            names: spec.dims.iter().map(|d| d.name.clone()).collect(),
            state_dims,
            n_states: n_states as usize,
        })
    }

    /// Number of tabular states.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Names of the discretized components, in index order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The mixed-radix index of `obs` (first dimension slowest).
    #[inline]
    pub fn index(&self, obs: &Obs) -> Result<usize, EnvError> {
        self.index_of(obs.as_slice())
    }

    /// [`Discretizer::index`] of the observation with these components.
    #[inline]
    pub fn index_of(&self, obs: &[f64]) -> Result<usize, EnvError> {
        let mut idx = 0usize;
        for d in &self.dims {
            let v = obs_value(obs, d.obs)?;
            idx = idx * d.size + d.bin(v);
        }
        Ok(idx)
    }

    /// Per-dimension bin of `obs` (for display and tests).
    pub fn bins_of(&self, obs: &Obs) -> Result<Vec<usize>, EnvError> {
        let mut idx = self.index(obs)?;
        let mut out = vec![0; self.dims.len()];
        for (i, d) in self.dims.iter().enumerate().rev() {
            out[i] = idx % d.size;
            idx /= d.size;
        }
        Ok(out)
    }
}

/// The discretized dimensions as a state space: a state's point is its
/// bins' centres (categories as themselves), and a point's state is the
/// index of those values, clamped as [`Discretizer::index`] clamps.
impl StateSpace for Discretizer {
    fn dims(&self) -> &[StateDim] {
        &self.state_dims
    }

    fn n_states(&self) -> usize {
        self.n_states
    }

    fn point(&self, s: usize, out: &mut [f64]) {
        let mut idx = s;
        for (i, d) in self.dims.iter().enumerate().rev() {
            out[i] = d.centre(idx % d.size);
            idx /= d.size;
        }
    }

    fn nearest(&self, point: &[f64]) -> usize {
        self.dims
            .iter()
            .zip(point)
            .fold(0, |idx, (d, &v)| idx * d.size + d.bin(v))
    }
}

#[inline(always)]
fn obs_value(obs: &[f64], o: usize) -> Result<f64, EnvError> {
    let v = obs[o];
    if v.is_finite() {
        Ok(v)
    } else {
        Err(non_finite(o, v))
    }
}

#[cold]
#[inline(never)]
fn non_finite(o: usize, v: f64) -> EnvError {
    EnvError::NonFinite {
        what: format!("observation component {o}"),
        value: v,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs_dims() -> Vec<ObsDim> {
        vec![
            ObsDim::new("x", -1.0, 1.0, "m"),
            ObsDim::new("v", -2.0, 2.0, "m/s"),
            ObsDim::new("flag", 0.0, 1.0, ""),
        ]
    }

    fn spec() -> DiscretizerSpec {
        toml::from_str(
            r#"dims = [
                { name = "x", bins = 4, low = -1.0, high = 1.0 },
                { name = "flag", categorical = 2 },
            ]"#,
        )
        .unwrap()
    }

    #[test]
    fn mixed_radix_and_clamping() {
        let d = Discretizer::new(&spec(), &obs_dims(), "f", "k").unwrap();
        assert_eq!(d.n_states(), 8);
        let ix = |x: f64, f: f64| d.index(&Obs::from_slice(&[x, 0.0, f])).unwrap();
        assert_eq!(ix(-1.0, 0.0), 0);
        assert_eq!(ix(-0.49, 0.0), 2);
        assert_eq!(ix(-0.51, 1.0), 1);
        assert_eq!(ix(0.99, 1.0), 7);
        assert_eq!(ix(1.0, 1.0), 7);
        assert_eq!(ix(55.0, 9.0), 7, "out of range clamps");
        assert_eq!(ix(-55.0, -3.0), 0, "out of range clamps");
    }

    /// The bin without `floor` is the bin of the floor-based formula: bin
    /// edges, their neighbours, half-bins and values far outside.
    #[test]
    fn bins_equal_the_floor_formula() {
        let floor_bin = |x: f64, bins: usize| {
            let f = x.floor();
            if f <= 0.0 {
                0
            } else if f >= (bins - 1) as f64 {
                bins - 1
            } else {
                f as usize
            }
        };
        let mut xs = vec![0.0, -0.0, 1e300, -1e300, f64::MIN_POSITIVE, f64::MAX];
        for k in -3..25 {
            let e = k as f64;
            xs.extend([e, e.next_down(), e.next_up(), e + 0.5]);
        }
        for bins in [1usize, 2, 7, 20] {
            let spec = DiscretizerSpec {
                dims: vec![DimSpec {
                    name: "x".into(),
                    bins: Some(bins as u64),
                    low: Some(0.0),
                    high: Some(bins as f64),
                    categorical: None,
                }],
            };
            let d = Discretizer::new(&spec, &obs_dims(), "f", "k").unwrap();
            for &x in &xs {
                let got = d.index(&Obs::from_slice(&[x, 0.0, 0.0])).unwrap();
                assert_eq!(got, floor_bin(x, bins), "{x}, {bins} bins");
            }
        }
    }

    #[test]
    fn non_finite_is_an_error() {
        let d = Discretizer::new(&spec(), &obs_dims(), "f", "k").unwrap();
        assert!(d.index(&Obs::from_slice(&[f64::NAN, 0.0, 0.0])).is_err());
        assert!(d
            .index(&Obs::from_slice(&[0.0, 0.0, f64::INFINITY]))
            .is_err());
    }

    #[test]
    fn rejects_zero_bins_bad_bounds_and_unknown_names() {
        let bad = |t: &str| {
            let s: DiscretizerSpec = toml::from_str(t).unwrap();
            Discretizer::new(&s, &obs_dims(), "f", "target.discretizer").unwrap_err()
        };
        let e = bad(r#"dims = [{ name = "x", bins = 0, low = 0.0, high = 1.0 }]"#);
        assert_eq!(e.key, "target.discretizer.dims[0].bins");
        let e = bad(r#"dims = [{ name = "x", bins = 3, low = 1.0, high = 1.0 }]"#);
        assert_eq!(e.key, "target.discretizer.dims[0].high");
        let e = bad(r#"dims = [{ name = "x", bins = 3, low = nan, high = 1.0 }]"#);
        assert!(e.message.contains("finite"));
        let e = bad(r#"dims = [{ name = "speed", bins = 3, low = 0.0, high = 1.0 }]"#);
        assert!(e.message.contains("allowed: x, v, flag"), "{e}");
        let e = bad(r#"dims = [{ name = "flag", categorical = 0 }]"#);
        assert_eq!(e.key, "target.discretizer.dims[0].categorical");
    }
}
