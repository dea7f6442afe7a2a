//! `[instances]`: which instance ids are for training, validation and test.
//!
//! The ids of one environment file are split into disjoint half-open ranges
//! `"START..END"`, as Procgen separates its training and test levels by
//! `num_levels` / `start_level` (Cobbe et al. 2020):
//!
//! | key | default | what |
//! |---|---|---|
//! | `train` | `"0..500"` | ids a learner (or a randomized teacher) may train on |
//! | `validation` | `"500..600"` | ids hyperparameter searches may read |
//! | `test` | `"600..800"` | held-out ids, for evaluation only |
//!
//! The physics worlds, whose instances sample a *context* (gravity, mass,
//! ...; the environment's [`context features`](crate::env::registry::Environment::context)),
//! also declare the context splits of Kirk et al. 2021 as CARL uses them
//! (Benjamins et al. 2023): every context feature `f` has a declared range
//! `[lo_f, hi_f]` in `[generator]`, and `context_train = [a, b]` (default
//! `[0, 0.5]`, Kirk et al.'s "train on `U[lower, mid]`") marks its training
//! part `[lo + a·(hi − lo), lo + b·(hi − lo)]`.
//!
//! | key | default | context of its instances |
//! |---|---|---|
//! | `test_interpolation` | `"800..900"` | every feature inside its training part (ids a learner never trained on) |
//! | `test_extrapolation` | `"900..1000"` | one feature (drawn per instance) outside its training part, the others inside |
//! | `test_extrapolation_all` | `"1000..1100"` | every feature outside its training part |
//!
//! The `train`, `validation` and `test` instances of a physics world draw
//! every feature inside its training part too (`test` is the in-distribution
//! test, like `test_interpolation`, on other ids); an id in no split draws
//! every feature from its whole declared range.
//!
//! `pairing` (default `"same_id"`) declares which source instance teaches the
//! student of target instance `N` ([`Pairing`]).
//!
//! Loading refuses (exit code 2, naming the keys) a range that is not
//! `"START..END"` with `START < END`, two splits that share an id, context
//! splits in an environment without context features, and a
//! `context_train` that is not `0 <= a < b <= 1` (or leaves nothing outside
//! while an extrapolation split is declared).

use crate::error::{check::Checker, ConfigError};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A split of the instance ids.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    Train,
    Validation,
    Test,
    TestInterpolation,
    TestExtrapolation,
    TestExtrapolationAll,
}

impl Split {
    /// Every split, in the order of the table above.
    pub const ALL: [Split; 6] = [
        Split::Train,
        Split::Validation,
        Split::Test,
        Split::TestInterpolation,
        Split::TestExtrapolation,
        Split::TestExtrapolationAll,
    ];

    /// Its key in `[instances]`.
    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Validation => "validation",
            Split::Test => "test",
            Split::TestInterpolation => "test_interpolation",
            Split::TestExtrapolation => "test_extrapolation",
            Split::TestExtrapolationAll => "test_extrapolation_all",
        }
    }

    /// The split called `name`.
    pub fn from_name(name: &str) -> Option<Split> {
        Split::ALL.into_iter().find(|s| s.name() == name)
    }

    /// Whether only environments with context features have it.
    pub fn is_context_split(self) -> bool {
        matches!(
            self,
            Split::TestInterpolation | Split::TestExtrapolation | Split::TestExtrapolationAll
        )
    }

    fn default_range(self) -> IdRange {
        let (start, end) = match self {
            Split::Train => (0, 500),
            Split::Validation => (500, 600),
            Split::Test => (600, 800),
            Split::TestInterpolation => (800, 900),
            Split::TestExtrapolation => (900, 1000),
            Split::TestExtrapolationAll => (1000, 1100),
        };
        IdRange { start, end }
    }
}

impl std::fmt::Display for Split {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A half-open range of instance ids, written `"START..END"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IdRange {
    pub start: u64,
    pub end: u64,
}

impl IdRange {
    pub fn contains(&self, id: u64) -> bool {
        (self.start..self.end).contains(&id)
    }

    pub fn len(&self) -> u64 {
        self.end.saturating_sub(self.start)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn overlaps(&self, o: &IdRange) -> bool {
        self.start < o.end && o.start < self.end
    }

    /// Parses `"START..END"` (`START < END`).
    pub fn parse(s: &str) -> Result<IdRange, String> {
        let bad = || {
            format!("`{s}` is not an id range: write \"START..END\" (ids START to END − 1, START < END), e.g. \"0..500\"")
        };
        let (a, b) = s.split_once("..").ok_or_else(bad)?;
        let (start, end) = (
            a.trim().parse::<u64>().map_err(|_| bad())?,
            b.trim().parse::<u64>().map_err(|_| bad())?,
        );
        if start >= end {
            return Err(format!(
                "`{s}` is empty: START must be less than END (ids START to END − 1)"
            ));
        }
        Ok(IdRange { start, end })
    }
}

impl std::fmt::Display for IdRange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}..{}", self.start, self.end)
    }
}

/// Written as its text, `"START..END"` (`teacher.instances`).
impl Serialize for IdRange {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// Read from `"START..END"`; anything else is an error that says how to write one.
impl<'de> Deserialize<'de> for IdRange {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Text;
        impl serde::de::Visitor<'_> for Text {
            type Value = IdRange;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("an id range written \"START..END\" (ids START to END − 1, START < END), e.g. \"0..50\"")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<IdRange, E> {
                IdRange::parse(v).map_err(E::custom)
            }
        }
        d.deserialize_str(Text)
    }
}

/// Kept as written (a string); checked by [`Instances::new`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RawRange(pub String);

impl Serialize for RawRange {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.0)
    }
}

impl<'de> Deserialize<'de> for RawRange {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        String::deserialize(d).map(RawRange)
    }
}

/// Which source instance teaches the student of target instance `N`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Pairing {
    /// Source instance `N`: each pair its own (generated) teacher world.
    #[default]
    SameId,
    /// The file's hand-made source (one teacher for every target instance).
    FixedSource,
}

/// `[instances]` as written: every key optional (see the module documentation for defaults).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InstancesFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub train: Option<RawRange>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation: Option<RawRange>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test: Option<RawRange>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_interpolation: Option<RawRange>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_extrapolation: Option<RawRange>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_extrapolation_all: Option<RawRange>,
    /// The training part of every context feature's range, as fractions of it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub context_train: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pairing: Option<Pairing>,
}

impl InstancesFile {
    pub fn is_empty(&self) -> bool {
        *self == InstancesFile::default()
    }

    fn raw(&self, s: Split) -> Option<&RawRange> {
        match s {
            Split::Train => self.train.as_ref(),
            Split::Validation => self.validation.as_ref(),
            Split::Test => self.test.as_ref(),
            Split::TestInterpolation => self.test_interpolation.as_ref(),
            Split::TestExtrapolation => self.test_extrapolation.as_ref(),
            Split::TestExtrapolationAll => self.test_extrapolation_all.as_ref(),
        }
    }
}

/// How an instance draws its context features (physics worlds).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Regime {
    /// Every feature from its whole declared range (an id in no split).
    Full,
    /// Every feature inside its training part.
    Inside,
    /// One feature, drawn per instance, outside its training part.
    OneOutside,
    /// Every feature outside its training part.
    AllOutside,
}

/// Validated `[instances]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Instances {
    /// The declared splits, in [`Split::ALL`] order.
    splits: Vec<(Split, IdRange)>,
    /// `context_train`.
    pub context_train: (f64, f64),
    pub pairing: Pairing,
}

impl Default for Instances {
    fn default() -> Self {
        Instances {
            splits: Vec::new(),
            context_train: (0.0, 0.5),
            pairing: Pairing::SameId,
        }
    }
}

impl Instances {
    /// Validates `f` for an environment with (`has_context`) or without
    /// context features; errors name `file` and `instances.<key>`.
    pub fn new(f: &InstancesFile, has_context: bool, file: &str) -> Result<Instances, ConfigError> {
        let c = Checker::new(file, "instances");
        let mut splits = Vec::new();
        for s in Split::ALL {
            let range = match f.raw(s) {
                Some(_) if s.is_context_split() && !has_context => {
                    return Err(c.err(
                        s.name(),
                        "this environment's instances have no context features: its splits are train, validation and test (context splits are for mountain_car_collection and warehouse_robotics)",
                    ))
                }
                Some(r) => IdRange::parse(&r.0).map_err(|m| c.err(s.name(), m))?,
                None if s.is_context_split() && !has_context => continue,
                None => s.default_range(),
            };
            if let Some((o, r)) = splits
                .iter()
                .find(|(_, r): &&(Split, IdRange)| r.overlaps(&range))
            {
                return Err(c.err(
                    s.name(),
                    format!(
                        "{range} overlaps instances.{o} = \"{r}\": splits must not share an id"
                    ),
                ));
            }
            splits.push((s, range));
        }
        let (a, b) = match f.context_train {
            Some([a, b]) => {
                if !has_context {
                    return Err(c.err(
                        "context_train",
                        "this environment's instances have no context features",
                    ));
                }
                c.closed("context_train[0]", a, 0.0, 1.0)?;
                c.closed("context_train[1]", b, 0.0, 1.0)?;
                if a >= b {
                    return Err(c.err(
                        "context_train",
                        format!("[{a}, {b}]: the lower fraction must be less than the upper (0 <= a < b <= 1)"),
                    ));
                }
                if a == 0.0 && b == 1.0 {
                    return Err(c.err(
                        "context_train",
                        "[0, 1] leaves no part of a feature's range outside the training part: the extrapolation splits would be empty (e.g. [0, 0.5], Kirk et al.)",
                    ));
                }
                (a, b)
            }
            None => (0.0, 0.5),
        };
        Ok(Instances {
            splits,
            context_train: (a, b),
            pairing: f.pairing.unwrap_or_default(),
        })
    }

    /// The id range of `split`, if this environment has it.
    pub fn range(&self, split: Split) -> Option<IdRange> {
        self.splits
            .iter()
            .find(|(s, _)| *s == split)
            .map(|(_, r)| *r)
    }

    /// The declared splits and their ranges.
    pub fn splits(&self) -> &[(Split, IdRange)] {
        &self.splits
    }

    /// The split holding `id`, if any.
    pub fn split_of(&self, id: u64) -> Option<Split> {
        self.splits
            .iter()
            .find(|(_, r)| r.contains(id))
            .map(|(s, _)| *s)
    }

    /// How instance `id` draws its context.
    pub fn regime(&self, id: u64) -> Regime {
        match self.split_of(id) {
            None => Regime::Full,
            Some(Split::TestExtrapolation) => Regime::OneOutside,
            Some(Split::TestExtrapolationAll) => Regime::AllOutside,
            Some(_) => Regime::Inside,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(s: &str) -> InstancesFile {
        toml::from_str(s).unwrap()
    }

    #[test]
    fn defaults_are_disjoint_and_grid_worlds_have_three_splits() {
        let g = Instances::new(&InstancesFile::default(), false, "f").unwrap();
        assert_eq!(g.splits().len(), 3);
        assert_eq!(
            g.range(Split::Test),
            Some(IdRange {
                start: 600,
                end: 800
            })
        );
        assert_eq!(g.range(Split::TestExtrapolation), None);
        let p = Instances::new(&InstancesFile::default(), true, "f").unwrap();
        assert_eq!(p.splits().len(), 6);
        assert_eq!(p.split_of(950), Some(Split::TestExtrapolation));
        assert_eq!(p.regime(950), Regime::OneOutside);
        assert_eq!(p.regime(1050), Regime::AllOutside);
        assert_eq!(p.regime(3), Regime::Inside);
        assert_eq!(p.regime(5000), Regime::Full);
    }

    #[test]
    fn overlaps_and_bad_ranges_are_refused_naming_the_keys() {
        let e = Instances::new(&file("validation = \"400..550\""), false, "f").unwrap_err();
        assert_eq!(e.key, "instances.validation");
        assert!(
            e.message.contains("overlaps instances.train = \"0..500\""),
            "{e}"
        );
        let e = Instances::new(&file("test = \"9..9\""), false, "f").unwrap_err();
        assert!(e.message.contains("empty"), "{e}");
        let e = Instances::new(&file("test = \"a-b\""), false, "f").unwrap_err();
        assert!(e.message.contains("START..END"), "{e}");
        let e =
            Instances::new(&file("test_extrapolation = \"5000..5010\""), false, "f").unwrap_err();
        assert_eq!(e.key, "instances.test_extrapolation");
        let e = Instances::new(&file("context_train = [0.6, 0.2]"), true, "f").unwrap_err();
        assert_eq!(e.key, "instances.context_train");
        let e = Instances::new(&file("context_train = [0.0, 1.0]"), true, "f").unwrap_err();
        assert!(e.message.contains("no part"), "{e}");
        let ok = Instances::new(
            &file("train = \"10..20\"\ntest = \"0..10\"\npairing = \"fixed_source\""),
            false,
            "f",
        )
        .unwrap();
        assert_eq!(ok.split_of(0), Some(Split::Test));
        assert_eq!(ok.pairing, Pairing::FixedSource);
    }
}
