//! Generated task instances of a configuration: its splits (`[instances]`),
//! the instance each variant uses, and the configurations of other
//! instances and of (source, target) pairs — what a run over (instance,
//! seed) pairs builds its configurations with.
//!
//! ```no_run
//! use cadent::config::{EnvConfig, Split};
//! let base = EnvConfig::load("dungeon_quest", &[]).unwrap();
//! for id in base.instances(Split::Validation).unwrap().into_iter().take(3) {
//!     let pair = base.pair(id).unwrap(); // source and target instance `id` (pairing = "same_id")
//!     assert_eq!(pair.instance(cadent::Variant::Target), Some(id));
//! }
//! ```

use super::{context, EnvConfig, EnvFile, Origin};
use crate::config::{IdRange, Instances, Pairing, Split};
use crate::env::context::INSTANCE_KEY;
use crate::env::registry;
use crate::env::variants::ContextFeature;
use crate::env::{EnvFactory, Variant};
use crate::error::{ConfigError, Error, Result};
use crate::mapping::{follow_landmarks, LandmarkMove, MappingFile};

/// The `[mapping]` of `file` for the worlds `factory` built: as written
/// when no variant is a generated instance; otherwise with the knots that
/// lie on a landmark of the hand-made world (an item, a wall, the valley;
/// [`crate::env::variants::WorldInfo::landmarks`]) moved to the same
/// landmark of the instance ([`follow_landmarks`]), so that χ is defined
/// for every instance and its knots follow the instance's items.
pub(super) fn followed_mapping(
    file: &EnvFile,
    origin: &Origin,
    instances: &Instances,
    factory: &dyn EnvFactory,
) -> Result<MappingFile> {
    if !file.uses_instances() || file.mapping.is_empty() {
        return Ok(file.mapping.clone());
    }
    let mut handmade = file.clone();
    handmade.source.remove(INSTANCE_KEY);
    handmade.target.remove(INSTANCE_KEY);
    let hm = registry::parse(file.env.kind, &context(&handmade, origin, instances))?;
    let moves = |v: Variant| -> Vec<LandmarkMove> {
        if file.instance(v).is_none() {
            return Vec::new();
        }
        let now = factory.landmarks(v);
        hm.landmarks(v)
            .into_iter()
            .filter_map(|l| {
                now.iter()
                    .find(|n| n.dim == l.dim && n.name == l.name)
                    .map(|n| (l.dim.clone(), l.value, n.value))
            })
            .collect()
    };
    Ok(follow_landmarks(
        &file.mapping,
        &moves(Variant::Target),
        &moves(Variant::Source),
    ))
}

/// `teacher.instances` (domain randomization), if set: the environment must
/// have a generator, and the range must lie inside `[instances] train` (a
/// randomized teacher never sees a validation or held-out instance).
pub(super) fn check_teacher_instances(
    file: &EnvFile,
    instances: &Instances,
    label: &str,
) -> std::result::Result<(), ConfigError> {
    let Some(r) = file.teacher.instances else {
        return Ok(());
    };
    let key = "teacher.instances";
    let kind = file.env.kind;
    if !kind.environment().generator {
        return Err(ConfigError::new(
            label,
            key,
            format!(
                "\"{r}\": {} has no generator (its source is one world), so there is no distribution of source instances to train a teacher on: leave teacher.instances out",
                kind.name()
            ),
        ));
    }
    let train = instances
        .range(Split::Train)
        .expect("every environment has a train split");
    if r.start < train.start || r.end > train.end {
        return Err(ConfigError::new(
            label,
            key,
            format!(
                "\"{r}\" is not inside the training split instances.train = \"{train}\": a randomized teacher trains on training instances only (validation and test instances stay unseen); give a range inside it, e.g. \"{}..{}\"",
                train.start,
                train.start + train.len().min(50)
            ),
        ));
    }
    Ok(())
}

impl EnvConfig {
    /// The source instances the teacher trains on (`teacher.instances`),
    /// one drawn per episode; `None`: the source variant alone.
    pub fn teacher_instances(&self) -> Option<IdRange> {
        self.file.teacher.instances
    }

    /// The configuration whose source is generated instance `id` and whose
    /// target is the hand-made one: the world a randomized teacher trains on
    /// for an episode drawn on `id` (built as `source.instance = id` builds it).
    pub fn source_instance(&self, id: u64) -> Result<EnvConfig> {
        self.with_instances(Some(id), None)
    }

    /// The validated `[instances]` (splits, context training part, pairing).
    pub fn instance_splits(&self) -> &Instances {
        &self.instances
    }

    /// The ids of `split`, in increasing order; an input error when this
    /// environment has no such split (context splits are the physics
    /// worlds').
    pub fn instances(&self, split: Split) -> Result<Vec<u64>> {
        match self.instances.range(split) {
            Some(r) => Ok((r.start..r.end).collect()),
            None => Err(Error::Input(format!(
                "{}: no `{split}` split: this environment's splits are {}",
                self.origin.label(),
                self.instances
                    .splits()
                    .iter()
                    .map(|(s, _)| s.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))),
        }
    }

    /// The split holding instance `id`, if any.
    pub fn split_of(&self, id: u64) -> Option<Split> {
        self.instances.split_of(id)
    }

    /// The generated instance `variant` uses (`None`: the hand-made world).
    pub fn instance(&self, variant: Variant) -> Option<u64> {
        self.file.instance(variant)
    }

    /// The context features of `variant`'s world, in the order of its
    /// environment's `context` row ([`ContextFeature`]: the physics worlds'
    /// gravity, mass, ...; empty for the other environments): the sampled
    /// values of a generated instance, or the hand-made world's own, each
    /// with the generator's declared range as its bounds.
    pub fn context_features(&self, variant: Variant) -> Vec<ContextFeature> {
        self.factory.context(variant)
    }

    /// This configuration with the source and the target set to the given
    /// instances (`None`: the hand-made world), validated as a file would
    /// be (so a generator that cannot make the instance is an input error).
    pub fn with_instances(&self, source: Option<u64>, target: Option<u64>) -> Result<EnvConfig> {
        let mut file: EnvFile = self.file.clone();
        for (v, id) in [(Variant::Source, source), (Variant::Target, target)] {
            let t = match v {
                Variant::Source => &mut file.source,
                Variant::Target => &mut file.target,
            };
            match id {
                Some(id) => {
                    let n = i64::try_from(id).map_err(|_| {
                        Error::Input(format!(
                            "instance id {id} is too large (at most {})",
                            i64::MAX
                        ))
                    })?;
                    t.insert(INSTANCE_KEY.into(), toml::Value::Integer(n));
                }
                None => {
                    t.remove(INSTANCE_KEY);
                }
            }
        }
        Self::validated(
            file,
            self.origin.clone(),
            &self.origin.label(),
            self.dfa_from_task,
        )
    }

    /// The configuration of target instance `id` and the source instance
    /// the file's pairing rule (`[instances] pairing`) gives it: source
    /// instance `id` (`"same_id"`, the default) or the hand-made source
    /// (`"fixed_source"`).
    pub fn pair(&self, id: u64) -> Result<EnvConfig> {
        let source = match self.instances.pairing {
            Pairing::SameId => Some(id),
            Pairing::FixedSource => None,
        };
        self.with_instances(source, Some(id))
    }

    /// The `--set` overrides that select these instances (what a command
    /// line or a study adds to reach the same configuration).
    pub fn instance_overrides(source: Option<u64>, target: Option<u64>) -> Vec<String> {
        [(Variant::Source, source), (Variant::Target, target)]
            .into_iter()
            .filter_map(|(v, id)| id.map(|id| format!("{v}.{INSTANCE_KEY}={id}")))
            .collect()
    }
}
