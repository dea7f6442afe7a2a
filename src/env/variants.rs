//! Source and target: the two variants of every environment file, held in
//! one container, and the one [`EnvFactory`] that builds either of them.
//!
//! An environment's parser turns both `[source]` and `[target]` tables into
//! validated parameters ([`Variants::BOTH`]`.try_map(...)`, source first, so
//! errors are reported in file order); when those parameters know how to build
//! their environment ([`BuildEnv`]), the [`Variants`] themselves are the
//! environment's factory.

use crate::env::{Env, Variant};
use crate::error::{ConfigError, Result};
use crate::spaces::StateSpace;

/// One value per variant: the teacher's source and the student's target.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Variants<T> {
    pub source: T,
    pub target: T,
}

impl Variants<Variant> {
    /// The two variants themselves, to map over (`Variants::BOTH.try_map(|v| parse(ctx, v))`).
    pub const BOTH: Variants<Variant> = Variants {
        source: Variant::Source,
        target: Variant::Target,
    };
}

impl<T> Variants<T> {
    /// The value of one variant.
    pub fn get(&self, v: Variant) -> &T {
        match v {
            Variant::Source => &self.source,
            Variant::Target => &self.target,
        }
    }

    /// The value of one variant, by value.
    pub fn take(self, v: Variant) -> T {
        match v {
            Variant::Source => self.source,
            Variant::Target => self.target,
        }
    }

    /// `f` applied to both values, source first.
    pub fn map<U>(self, mut f: impl FnMut(T) -> U) -> Variants<U> {
        let source = f(self.source);
        let target = f(self.target);
        Variants { source, target }
    }

    /// `f` applied to both values, source first; the first error stops it.
    pub fn try_map<U, E>(
        self,
        mut f: impl FnMut(T) -> std::result::Result<U, E>,
    ) -> std::result::Result<Variants<U>, E> {
        let source = f(self.source)?;
        let target = f(self.target)?;
        Ok(Variants { source, target })
    }

    /// `(variant, value)` pairs, source first.
    pub fn iter(&self) -> impl Iterator<Item = (Variant, &T)> {
        [
            (Variant::Source, &self.source),
            (Variant::Target, &self.target),
        ]
        .into_iter()
    }
}

/// One validated variant that can build its environment. `Variants<P>` of
/// such parameters (with [`WorldInfo`]) is an [`EnvFactory`].
pub trait BuildEnv: Send + Sync + 'static {
    /// The label alphabet the environment emits (the DFA's Σ), in label-id order.
    fn labels(&self) -> Vec<String>;
    /// A fresh environment of this variant. Parsing validated every value,
    /// so building cannot fail.
    fn build(&self) -> Box<dyn Env>;
    /// The variant's tabular state as named dimensions (for inter-task
    /// mappings); `None` when it has none.
    fn state_space(&self) -> Option<Box<dyn StateSpace>> {
        None
    }
    /// The automaton this variant's rules need instead of the file's
    /// `[dfa]` (Blind Craftsman's task-blind rules); `None` by default.
    fn task_dfa(&self) -> Option<crate::dfa::DfaSpec> {
        None
    }
}

/// What a validated variant tells about its world besides building it:
/// the context features of a generated instance and the landmarks a
/// `[mapping]` knot can follow. Both default to none.
pub trait WorldInfo {
    /// The variant's context features ([`ContextFeature`]: the physics
    /// worlds' sampled physics), empty when it has none.
    fn context(&self) -> Vec<ContextFeature> {
        Vec::new()
    }
    /// Named points of the variant's world on its tabular state dimensions
    /// (an item's `x`, a floor edge; [`Landmark`]): what a `[mapping]` knot
    /// can follow from one instance to another.
    fn landmarks(&self) -> Vec<Landmark> {
        Vec::new()
    }
}

impl<P: BuildEnv + WorldInfo> EnvFactory for Variants<P> {
    fn labels(&self) -> Vec<String> {
        self.source.labels()
    }

    fn build(&self, variant: Variant) -> Result<Box<dyn Env>> {
        Ok(self.get(variant).build())
    }

    fn state_space(&self, variant: Variant) -> Option<Box<dyn StateSpace>> {
        self.get(variant).state_space()
    }

    fn context(&self, variant: Variant) -> Vec<ContextFeature> {
        self.get(variant).context()
    }

    fn landmarks(&self, variant: Variant) -> Vec<Landmark> {
        self.get(variant).landmarks()
    }

    fn task_dfa(&self) -> Option<crate::dfa::DfaSpec> {
        self.source.task_dfa().or_else(|| self.target.task_dfa())
    }
}

/// Boxes parsed variants as the factory of their environment.
pub fn factory<P: BuildEnv + WorldInfo>(
    variants: Result<Variants<P>, ConfigError>,
) -> Result<Box<dyn EnvFactory>, ConfigError> {
    Ok(Box::new(variants?))
}

/// Builds environments of one validated file. Parsing (the row's
/// [`Environment::parse`]) checks every value of both variants, so `build`
/// only fails on I/O-free construction problems.
pub trait EnvFactory: Send + Sync {
    /// The label alphabet the environment emits (the DFA's Σ).
    fn labels(&self) -> Vec<String>;
    /// A fresh environment of one variant.
    fn build(&self, variant: Variant) -> Result<Box<dyn Env>>;
    /// One variant's tabular state as named dimensions ([`StateSpace`]).
    fn state_space(&self, variant: Variant) -> Option<Box<dyn StateSpace>>;
    /// One variant's context features ([`BuildEnv::context`]).
    fn context(&self, variant: Variant) -> Vec<ContextFeature>;
    /// One variant's landmarks ([`BuildEnv::landmarks`]).
    fn landmarks(&self, variant: Variant) -> Vec<Landmark>;
    /// The automaton that replaces the file's `[dfa]` for both variants
    /// ([`BuildEnv::task_dfa`]), if one variant's rules need it.
    fn task_dfa(&self) -> Option<crate::dfa::DfaSpec> {
        None
    }
}

/// A context feature of a variant: its value, and the range the generator
/// declares for it (the bounds of a context observation).
#[derive(Clone, Debug, PartialEq)]
pub struct ContextFeature {
    pub name: &'static str,
    pub value: f64,
    pub low: f64,
    pub high: f64,
}

/// A named point of a variant's world on one tabular state dimension
/// (`dim`), e.g. the `x` of the power cell.
#[derive(Clone, Debug, PartialEq)]
pub struct Landmark {
    /// The state dimension it lies on.
    pub dim: String,
    /// Its name (`power_cell`, `floor_min`, ...).
    pub name: String,
    pub value: f64,
}
