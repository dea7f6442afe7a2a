//! The inter-task state mapping χ: a target observation → a source tabular
//! state (Taylor, Stone & Liu, "Transfer Learning via Inter-Task Mappings
//! for Temporal Difference Learning", JMLR 2007), so that the teacher's
//! Q-table can speak about the student's states (`docs/METHODS.md` §9).
//!
//! Declared per environment file, `[mapping]`, one entry per dimension of
//! the source's tabular state (a discretizer dimension, or a grid's `x`, `y`
//! and inventory components; see [`StateSpace`]):
//!
//! ```toml
//! [mapping]
//! # piecewise-linear through landmarks, clamped outside the knots
//! x = { knots_target = [-8.0, -3.0, 10.0], knots_source = [-7.0, -2.5, 7.5] }
//! # a constant, for a source dimension with no target counterpart
//! wood_3 = { value = 0 }
//! # another target dimension, rescaled (or by value when both are categorical)
//! y = { from = "row" }
//! ```
//!
//! A source dimension without an entry (or with an empty one) reads the
//! target dimension of the same name: rescaled linearly from the target's
//! `[low, high]` to the source's, or, when both are categorical, by value.
//! Every entry reads one dimension of the target's *tabular state*, so χ is a
//! function of the student's state: a target state's representative point
//! (its bins' centres, its cell and inventory) is mapped, and the source
//! state nearest to the mapped point is χ of it ([`StateSpace::nearest`]).
//!
//! Loading checks the table (exit code 2, naming the file and key): unknown
//! source dimensions, unknown `from` dimensions, target knots that are not
//! strictly increasing, knot lists of unequal length or shorter than two, non-finite
//! numbers, a `value` given with other fields or outside the source
//! dimension's range, and a source dimension with neither a counterpart nor
//! a constant.

use crate::error::ConfigError;
use crate::spaces::{StateDim, StateSpace};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// `[mapping]` as written: source dimension → its entry.
pub type MappingFile = BTreeMap<String, MapEntry>;

/// One `[mapping]` entry as written.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapEntry {
    /// The target dimension read (default: the source dimension's name).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<String>,
    /// Piecewise-linear knots on the target dimension, strictly increasing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub knots_target: Option<Vec<f64>>,
    /// The source values at those knots, same length (they may decrease: a
    /// mirrored axis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub knots_source: Option<Vec<f64>>,
    /// A constant source value (alone; within the source dimension's range).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
}

/// How one source dimension is computed from the target's point.
#[derive(Clone, Debug, PartialEq)]
pub enum Rule {
    /// `s_low + (x − t_low)·(s_high − s_low)/(t_high − t_low)` of target
    /// dimension `from` (the source's low end when the target range is a point).
    Rescale {
        from: usize,
        target: (f64, f64),
        source: (f64, f64),
    },
    /// The target dimension's value itself (both categorical).
    ByValue { from: usize },
    /// Piecewise-linear through `(target[i], source[i])`, clamped outside.
    Knots {
        from: usize,
        target: Vec<f64>,
        source: Vec<f64>,
    },
    /// A constant.
    Constant(f64),
}

impl Rule {
    /// The source value for a target point.
    pub fn apply(&self, target_point: &[f64]) -> f64 {
        match self {
            Rule::Rescale {
                from,
                target: (tl, th),
                source: (sl, sh),
            } => {
                let x = target_point[*from];
                if th > tl {
                    sl + (x - tl) * (sh - sl) / (th - tl)
                } else {
                    *sl
                }
            }
            Rule::ByValue { from } => target_point[*from],
            Rule::Knots {
                from,
                target,
                source,
            } => piecewise(target, source, target_point[*from]),
            Rule::Constant(c) => *c,
        }
    }
}

/// Piecewise-linear interpolation through the knots, clamped outside them.
pub fn piecewise(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    debug_assert!(xs.len() >= 2 && xs.len() == ys.len());
    if x <= xs[0] {
        return ys[0];
    }
    let last = xs.len() - 1;
    if x >= xs[last] {
        return ys[last];
    }
    // The segment [xs[i], xs[i+1]] holding x (xs strictly increasing).
    let i = xs.partition_point(|&k| k <= x) - 1;
    let t = (x - xs[i]) / (xs[i + 1] - xs[i]);
    ys[i] + t * (ys[i + 1] - ys[i])
}

/// A landmark of a hand-made world and where the same landmark is in a
/// generated instance: `(dimension, hand-made value, instance value)`.
pub type LandmarkMove = (String, f64, f64);

/// `file` with its knots moved to follow the landmarks of generated
/// instances: a knot of `knots_target` (on the target dimension the entry
/// reads) or of `knots_source` (on the source dimension the entry is for)
/// that lies on a landmark of the hand-made world (an item's position, a
/// wall; `moves` of that variant, the first match within 1e-9 relative) is
/// set to that landmark's position in the instance. Knots on no landmark,
/// and every other entry, stay as written. An instance whose landmarks come
/// in another order leaves knots that are not increasing, which
/// [`Mapping::new`] refuses.
pub fn follow_landmarks(
    file: &MappingFile,
    target: &[LandmarkMove],
    source: &[LandmarkMove],
) -> MappingFile {
    let moved = |knots: &Option<Vec<f64>>, dim: &str, moves: &[LandmarkMove]| {
        knots.as_ref().map(|ks| {
            ks.iter()
                .map(|&k| {
                    moves
                        .iter()
                        .find(|(d, old, _)| d == dim && (old - k).abs() <= 1e-9 * k.abs().max(1.0))
                        .map_or(k, |m| m.2)
                })
                .collect()
        })
    };
    file.iter()
        .map(|(key, e)| {
            let from = e.from.as_deref().unwrap_or(key);
            let e = MapEntry {
                knots_target: moved(&e.knots_target, from, target),
                knots_source: moved(&e.knots_source, key, source),
                ..e.clone()
            };
            (key.clone(), e)
        })
        .collect()
}

/// A validated mapping between one file's target and source tabular states.
#[derive(Clone, Debug, PartialEq)]
pub struct Mapping {
    source: Vec<StateDim>,
    target: Vec<StateDim>,
    /// One rule per source dimension, in the source's order.
    rules: Vec<Rule>,
}

impl Mapping {
    /// Validates `file` against the two variants' state dimensions; errors
    /// name `label` (the environment file) and the key.
    pub fn new(
        file: &MappingFile,
        source: &[StateDim],
        target: &[StateDim],
        label: &str,
    ) -> Result<Mapping, ConfigError> {
        let names = |dims: &[StateDim]| {
            dims.iter()
                .map(|d| d.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        for key in file.keys() {
            if !source.iter().any(|d| &d.name == key) {
                return Err(ConfigError::new(
                    label,
                    format!("mapping.{key}"),
                    format!(
                        "unknown source dimension `{key}`; the source's tabular state has: {}",
                        names(source)
                    ),
                ));
            }
        }
        let mut rules = Vec::with_capacity(source.len());
        for s in source {
            let key = format!("mapping.{}", s.name);
            let err = |sub: &str, msg: String| {
                let k = if sub.is_empty() {
                    key.clone()
                } else {
                    format!("{key}.{sub}")
                };
                ConfigError::new(label, k, msg)
            };
            let e = file.get(&s.name).cloned().unwrap_or_default();
            if let Some(c) = e.value {
                if e.from.is_some() || e.knots_target.is_some() || e.knots_source.is_some() {
                    return Err(err(
                        "value",
                        "give `value` alone (a constant reads no target dimension)".into(),
                    ));
                }
                if !c.is_finite() || c < s.low || c > s.high {
                    return Err(err(
                        "value",
                        format!(
                            "{c} is outside source dimension `{}`'s range [{}, {}]",
                            s.name, s.low, s.high
                        ),
                    ));
                }
                rules.push(Rule::Constant(c));
                continue;
            }
            let from_name = e.from.clone().unwrap_or_else(|| s.name.clone());
            let from = match target.iter().position(|d| d.name == from_name) {
                Some(i) => i,
                None if e.from.is_some() => {
                    return Err(err(
                        "from",
                        format!(
                            "unknown target dimension `{from_name}`; the target's tabular state has: {}",
                            names(target)
                        ),
                    ))
                }
                None => {
                    return Err(err(
                        "",
                        format!(
                            "source dimension `{}` has no target dimension of the same name (the target's tabular state has: {}); give {key} = {{ value = … }} (a constant) or {{ from = \"…\" }}",
                            s.name,
                            names(target)
                        ),
                    ))
                }
            };
            let t = &target[from];
            let rule = match (e.knots_target, e.knots_source) {
                (None, None) => {
                    if s.categories.is_some() && t.categories.is_some() {
                        Rule::ByValue { from }
                    } else {
                        Rule::Rescale {
                            from,
                            target: (t.low, t.high),
                            source: (s.low, s.high),
                        }
                    }
                }
                (Some(_), None) => {
                    return Err(err(
                        "knots_source",
                        "missing: `knots_target` needs `knots_source` of the same length".into(),
                    ))
                }
                (None, Some(_)) => {
                    return Err(err(
                        "knots_target",
                        "missing: `knots_source` needs `knots_target` of the same length".into(),
                    ))
                }
                (Some(kt), Some(ks)) => {
                    if kt.len() != ks.len() {
                        return Err(err(
                            "knots_source",
                            format!(
                                "has {} knots but knots_target has {}: they must be of equal length",
                                ks.len(),
                                kt.len()
                            ),
                        ));
                    }
                    if kt.len() < 2 {
                        return Err(err(
                            "knots_target",
                            format!("{} knot(s): at least 2 are needed", kt.len()),
                        ));
                    }
                    for (sub, k) in [("knots_target", &kt), ("knots_source", &ks)] {
                        if let Some(v) = k.iter().find(|v| !v.is_finite()) {
                            return Err(err(sub, format!("{v} is not a finite number")));
                        }
                    }
                    if let Some(w) = kt.windows(2).find(|w| w[1] <= w[0]) {
                        return Err(err(
                            "knots_target",
                            format!(
                                "knots must be strictly increasing: {} is followed by {}",
                                w[0], w[1]
                            ),
                        ));
                    }
                    Rule::Knots {
                        from,
                        target: kt,
                        source: ks,
                    }
                }
            };
            rules.push(rule);
        }
        Ok(Mapping {
            source: source.to_vec(),
            target: target.to_vec(),
            rules,
        })
    }

    /// The source dimensions, in order.
    pub fn source_dims(&self) -> &[StateDim] {
        &self.source
    }

    /// The target dimensions, in order.
    pub fn target_dims(&self) -> &[StateDim] {
        &self.target
    }

    /// The rule of each source dimension.
    pub fn rules(&self) -> &[Rule] {
        &self.rules
    }

    /// The source point of a target point (one value per dimension).
    pub fn apply(&self, target_point: &[f64], out: &mut [f64]) {
        for (o, r) in out.iter_mut().zip(&self.rules) {
            *o = r.apply(target_point);
        }
    }

    /// χ of every target state: the source state nearest to the mapped
    /// representative point of each target state.
    pub fn table(&self, target: &dyn StateSpace, source: &dyn StateSpace) -> Vec<u32> {
        debug_assert_eq!(target.dims(), &self.target[..]);
        debug_assert_eq!(source.dims(), &self.source[..]);
        let mut tp = vec![0.0; self.target.len()];
        let mut sp = vec![0.0; self.source.len()];
        (0..target.n_states())
            .map(|s| {
                target.point(s, &mut tp);
                self.apply(&tp, &mut sp);
                u32::try_from(source.nearest(&sp)).expect("source states fit in u32")
            })
            .collect()
    }

    /// One line per source dimension: `name ← expression`.
    pub fn describe(&self) -> Vec<(String, String)> {
        let num = |v: f64| format!("{v}");
        let list = |v: &[f64]| v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ");
        self.source
            .iter()
            .zip(&self.rules)
            .map(|(s, r)| {
                let expr = match r {
                    Rule::Rescale {
                        from,
                        target: (tl, th),
                        source: (sl, sh),
                    } => format!(
                        "{} rescaled [{}, {}] → [{}, {}]",
                        self.target[*from].name,
                        num(*tl),
                        num(*th),
                        num(*sl),
                        num(*sh)
                    ),
                    Rule::ByValue { from } => format!("{} (by value)", self.target[*from].name),
                    Rule::Knots {
                        from,
                        target,
                        source,
                    } => format!(
                        "{} through knots [{}] → [{}], clamped outside",
                        self.target[*from].name,
                        list(target),
                        list(source)
                    ),
                    Rule::Constant(c) => format!("{} (constant)", num(*c)),
                };
                (s.name.clone(), expr)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dims() -> (Vec<StateDim>, Vec<StateDim>) {
        let source = vec![
            StateDim::continuous("x", -7.0, 8.0),
            StateDim::categorical("flag", 2),
            StateDim::categorical("extra", 3),
        ];
        let target = vec![
            StateDim::continuous("x", -8.0, 10.5),
            StateDim::categorical("flag", 2),
            StateDim::continuous("z", 0.0, 1.0),
        ];
        (source, target)
    }

    fn file(s: &str) -> MappingFile {
        toml::from_str(s).unwrap()
    }

    #[test]
    fn knots_on_landmarks_follow_them_and_others_stay() {
        let f = file(
            "x = { knots_target = [-8.0, -3.0, 10.0], knots_source = [-7.0, -2.5, 7.5] }\nextra = { from = \"z\", knots_target = [0.0, 1.0], knots_source = [0.0, 1.0] }",
        );
        let target = [
            ("x".to_string(), -3.0, -4.25),
            ("x".to_string(), 10.0, 9.0),
            ("y".to_string(), -8.0, 99.0), // another dimension: not x's
        ];
        let source = [("x".to_string(), 7.5, 6.0)];
        let g = follow_landmarks(&f, &target, &source);
        assert_eq!(g["x"].knots_target, Some(vec![-8.0, -4.25, 9.0]));
        assert_eq!(g["x"].knots_source, Some(vec![-7.0, -2.5, 6.0]));
        assert_eq!(g["extra"], f["extra"]);
    }

    #[test]
    fn rescale_knots_constants_and_categorical() {
        let (s, t) = dims();
        let m = Mapping::new(&file("extra = { value = 2 }"), &s, &t, "f").unwrap();
        let mut out = [0.0; 3];
        m.apply(&[-8.0, 1.0, 0.5], &mut out);
        assert_eq!(out, [-7.0, 1.0, 2.0]);
        m.apply(&[10.5, 0.0, 0.5], &mut out);
        assert_eq!(out, [8.0, 0.0, 2.0]);
        // Midpoint of the target's range maps to the midpoint of the source's.
        m.apply(&[1.25, 0.0, 0.5], &mut out);
        assert!((out[0] - 0.5).abs() < 1e-12);
        let m = Mapping::new(
            &file(
                "x = { knots_target = [-3.0, 6.5, 10.0], knots_source = [-2.5, 3.0, 7.5] }\nextra = { from = \"z\" }",
            ),
            &s,
            &t,
            "f",
        )
        .unwrap();
        for (x, want) in [
            (-9.0, -2.5),
            (-3.0, -2.5),
            (1.75, 0.25),
            (6.5, 3.0),
            (8.25, 5.25),
            (99.0, 7.5),
        ] {
            m.apply(&[x, 0.0, 0.5], &mut out);
            assert!((out[0] - want).abs() < 1e-12, "x = {x}: {}", out[0]);
        }
        // `z` in [0, 1] rescaled onto the categorical `extra` in [0, 2].
        assert_eq!(out[2], 1.0);
    }

    #[test]
    fn load_errors_name_the_key() {
        let (s, t) = dims();
        let bad = |text: &str| Mapping::new(&file(text), &s, &t, "f.toml").unwrap_err();
        let e = bad("");
        assert_eq!(e.key, "mapping.extra");
        assert!(e.message.contains("no target dimension"), "{e}");
        let e = bad("extra = { value = 5 }");
        assert_eq!(e.key, "mapping.extra.value");
        assert!(e.message.contains("range [0, 2]"), "{e}");
        let e = bad("extra = { value = nan }");
        assert_eq!(e.key, "mapping.extra.value");
        let e = bad("extra = { value = 1 }\nspeed = {}");
        assert_eq!(e.key, "mapping.speed");
        assert!(e.message.contains("x, flag, extra"), "{e}");
        let e = bad("extra = { from = \"w\" }");
        assert_eq!(e.key, "mapping.extra.from");
        let e =
            bad("extra = { value = 1 }\nx = { knots_target = [0.0, 1.0], knots_source = [0.0] }");
        assert_eq!(e.key, "mapping.x.knots_source");
        assert!(e.message.contains("equal length"), "{e}");
        let e = bad(
            "extra = { value = 1 }\nx = { knots_target = [0.0, 0.0], knots_source = [0.0, 1.0] }",
        );
        assert_eq!(e.key, "mapping.x.knots_target");
        assert!(e.message.contains("strictly increasing"), "{e}");
        let e = bad("extra = { value = 1 }\nx = { knots_target = [0.0, 1.0] }");
        assert_eq!(e.key, "mapping.x.knots_source");
        let e = bad("extra = { value = 1, from = \"z\" }");
        assert_eq!(e.key, "mapping.extra.value");
        assert!(e.message.contains("alone"), "{e}");
        let e = bad("extra = { value = 1 }\nx = { knots_target = [0.0], knots_source = [1.0] }");
        assert!(e.message.contains("at least 2"), "{e}");
    }

    #[test]
    fn piecewise_clamps_and_interpolates() {
        let xs = [0.0, 1.0, 3.0];
        let ys = [10.0, 20.0, 0.0];
        assert_eq!(piecewise(&xs, &ys, -1.0), 10.0);
        assert_eq!(piecewise(&xs, &ys, 0.5), 15.0);
        assert_eq!(piecewise(&xs, &ys, 1.0), 20.0);
        assert_eq!(piecewise(&xs, &ys, 2.0), 10.0);
        assert_eq!(piecewise(&xs, &ys, 7.0), 0.0);
    }
}
