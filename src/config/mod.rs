//! Environment files: loading (built-in or from a path), `--set` overrides,
//! validation into an [`EnvConfig`], and content hashes.
//!
//! Every environment file has the same top-level tables:
//!
//! | table | what |
//! |---|---|
//! | `[env]` | `name`, `kind` (which simulator), `description` |
//! | `[rewards]` | `step`, `subgoal`, `completion`, `failure` (summed within a step) |
//! | `[dfa]` | the task automaton, see [`crate::dfa`] |
//! | `[task]` | optional: `ltlf`, the task as an LTLf formula ([`task`]) |
//! | `[learning]` | α, γ, ε schedule and episode budget shared by every student method |
//! | `[teacher]` | the teacher's budget, evaluation and distillation temperature τ |
//! | `[transfer]` | method hyperparameters: λ_AD, λ_PD, η, k, θ, V_init, τ_S, w0, ρ; optional per-method tables `[transfer.ad]`, `[transfer.ad_blend]`, `[transfer.pd]`, `[transfer.cadent]` |
//! | `[source]`, `[target]` | the two variants; their keys depend on `env.kind`; `instance = N` selects generated instance `N` instead of the hand-made world |
//! | `[generator]` | how an instance id becomes a world ([`crate::env::generate`]; keys depend on `env.kind`, all with defaults) |
//! | `[instances]` | the train / validation / test id ranges and context splits ([`crate::env::generate::splits`], all with defaults) |
//! | `[misleading]` | optional: the built-in misleading-teacher study, its source change and the study's target ([`misleading`]) |
//!
//! Parsing goes text → TOML table → overrides → typed structs (unknown keys
//! rejected, naming the valid keys at that level) → range checks. Only a
//! validated [`EnvConfig`] can build environments.

mod misleading;
mod overrides;
mod task;

mod blind;
pub use overrides::{apply_override, dfa_file_override};
use overrides::{dfa_file_of, name_dfa_source};

pub use misleading::MisleadingFile;
pub use task::{ltlf_override, Task, LTLF_SOURCE};

use crate::dfa::{Dfa, DfaSpec};
use crate::env::context::{deserialize_table, instance_of, INSTANCE_KEY};
pub use crate::env::context::{EnvContext, Origin, Rewards};
pub use crate::env::generate::splits::{IdRange, Instances, InstancesFile, Pairing, Split};
use crate::env::registry::{self, EnvKind};
use crate::env::EnvFactory;
use crate::env::{Env, Variant};
use crate::error::{check::Checker, ConfigError, Error, Result};
use crate::evaluation::{Defaults, Evaluation, ResolvedEvaluation, Selection};
use crate::mapping::Mapping;
pub use crate::mapping::MappingFile;
pub use crate::method::{Transfer, TransferFile, TransferOverride};
use crate::spaces::StateSpace;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

mod instances;
use std::path::Path;
use std::sync::Arc;

/// `[env]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    /// Name used for result directories.
    pub name: String,
    /// Which simulator the variants configure.
    pub kind: EnvKind,
    /// One-line description.
    #[serde(default)]
    pub description: String,
}

/// `[learning]`: shared by every student method, so comparisons are fair.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Learning {
    /// Learning rate α, in (0, 1].
    pub alpha: f64,
    /// Discount γ, in [0, 1).
    pub gamma: f64,
    /// ε at episode 0, in [0, 1].
    pub epsilon_start: f64,
    /// ε after the decay, in [0, 1].
    pub epsilon_end: f64,
    /// Episodes over which ε decays linearly from start to end (0: constant at end).
    pub epsilon_decay_episodes: u64,
    /// Student episodes per run.
    pub episodes: u64,
    /// Evaluate the greedy student (ε = 0, no updates) before episode 0 and
    /// after every this many episodes (0: never); written to
    /// `seed-<n>.eval.csv`, never counted as training samples.
    #[serde(default)]
    pub eval_every: u64,
    /// Greedy episodes per evaluation (from a fixed set of starts).
    #[serde(default = "default_eval_episodes")]
    pub eval_episodes: u64,
    /// Learn every transition also for the other non-terminal automaton
    /// states (counterfactual experience, as `crm` does) with any method.
    #[serde(default)]
    pub counterfactual: bool,
}

fn default_eval_episodes() -> u64 {
    10
}

/// `[teacher]`: Q-learning on the source variant, then distillation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TeacherCfg {
    /// Largest number of training episodes.
    pub episodes: u64,
    /// ε at episode 0.
    pub epsilon_start: f64,
    /// ε after the decay.
    pub epsilon_end: f64,
    /// Episodes over which ε decays linearly.
    pub epsilon_decay_episodes: u64,
    /// Evaluate the greedy policy every this many episodes.
    pub eval_every: u64,
    /// Greedy rollouts per evaluation (also used to distil π_teacher).
    pub eval_episodes: u64,
    /// Stop training once the greedy success rate reaches this, in (0, 1].
    pub target_success: f64,
    /// Distillation temperature τ of `softmax(Q_teacher/τ)` (paper: τ > 1).
    pub tau: f64,
    /// Default teacher seed.
    pub seed: u64,
    /// Domain randomization: train on a distribution of generated source
    /// instances, `"START..END"` inside `[instances] train`, one drawn per
    /// training episode ([`crate::learn::teacher_instances`]); absent = the
    /// source variant alone (and the file serializes and hashes as before).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub instances: Option<IdRange>,
}

/// The whole file, after overrides, before kind-specific parsing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvFile {
    pub env: Meta,
    pub rewards: Rewards,
    pub dfa: DfaSpec,
    /// `[task]`: the task as an LTLf formula (absent: the `[dfa]` alone).
    #[serde(default, skip_serializing_if = "Task::is_empty")]
    pub task: Task,
    pub learning: Learning,
    pub teacher: TeacherCfg,
    pub transfer: TransferFile,
    /// `[mapping]`: the inter-task state mapping χ ([`crate::mapping`]);
    /// absent = every source dimension reads its namesake.
    #[serde(default, skip_serializing_if = "MappingFile::is_empty")]
    pub mapping: MappingFile,
    /// `[evaluation]`: the threshold that means "solved" and the normalized
    /// score's return range ([`crate::evaluation`]); absent = the defaults.
    #[serde(default, skip_serializing_if = "Evaluation::is_empty")]
    pub evaluation: Evaluation,
    /// `[selection]`: each method's tuning score and search cost, written by
    /// `cadent tune` ([`crate::evaluation::Selection`]).
    #[serde(default, skip_serializing_if = "Selection::is_empty")]
    pub selection: Selection,
    pub source: toml::Table,
    pub target: toml::Table,
    /// `[generator]`: how an instance id becomes a world (kind-specific keys,
    /// parsed by the environment; absent = every default).
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub generator: toml::Table,
    /// `[instances]`: the id splits (absent = every default).
    #[serde(default, skip_serializing_if = "InstancesFile::is_empty")]
    pub instances: InstancesFile,
    /// `[misleading]`: the built-in misleading-teacher study ([`misleading`];
    /// absent = none). Changes no world: never hashed.
    #[serde(default, skip_serializing_if = "MisleadingFile::is_empty")]
    pub misleading: MisleadingFile,
}

impl EnvFile {
    /// The instance `<variant>.instance` selects, if any (validated on load).
    pub fn instance(&self, v: Variant) -> Option<u64> {
        let t = match v {
            Variant::Source => &self.source,
            Variant::Target => &self.target,
        };
        t.get(INSTANCE_KEY)
            .and_then(|x| x.as_integer())
            .map(|n| n as u64)
    }

    /// Whether either variant is a generated instance.
    pub fn uses_instances(&self) -> bool {
        Variant::ALL.iter().any(|&v| self.instance(v).is_some())
    }

    /// The file without `[generator]` and `[instances]`: what the hash of
    /// a configuration that selects no instance covers (those tables change
    /// no hand-made world, so files that gained them keep their hashes).
    fn without_generator(&self) -> EnvFile {
        EnvFile {
            generator: toml::Table::new(),
            instances: InstancesFile::default(),
            ..self.clone()
        }
    }
}

/// A validated environment configuration: the file, its DFA, and a factory
/// for both variants.
#[derive(Clone)]
pub struct EnvConfig {
    pub file: EnvFile,
    pub origin: Origin,
    pub dfa: Dfa,
    /// The `[dfa]` was compiled from `[task] ltlf` (then the formula is part
    /// of the configuration hash; with a written `[dfa]` it is only checked).
    dfa_from_task: bool,
    factory: Arc<dyn EnvFactory>,
    /// The validated `[mapping]`, or why it is not valid (a file without a
    /// `[mapping]` table whose default does not fit loads, and the error
    /// comes when a method needs the mapping).
    mapping: std::result::Result<Arc<Mapping>, ConfigError>,
    /// The validated `[instances]`.
    instances: Instances,
}

impl std::fmt::Debug for EnvConfig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EnvConfig")
            .field("name", &self.file.env.name)
            .field("origin", &self.origin)
            .finish()
    }
}

impl EnvConfig {
    /// Loads `env` (a built-in name or a path) and applies `overrides`
    /// (`key.path=value`).
    pub fn load(env: &str, overrides: &[String]) -> Result<EnvConfig> {
        let (text, origin) = read_source(env)?;
        Self::from_text(&text, origin, overrides)
    }

    /// Parses, overrides and validates an environment file's text.
    pub fn from_text(text: &str, origin: Origin, overrides: &[String]) -> Result<EnvConfig> {
        let label = origin.label();
        let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            ConfigError::new(&label, "", format!("invalid TOML: {e}"))
        })?;
        let mut dfa_file = None;
        // The [dfa] an `ltlf=` override removed, and where the formula is from.
        let mut reference = None;
        let mut ltlf_source = None;
        for o in overrides {
            if let Some(f) = task::ltlf_of(o) {
                reference = task::replace_task(&mut table, f).or(reference);
                ltlf_source = Some(LTLF_SOURCE);
                dfa_file = None;
                continue;
            }
            apply_override(&mut table, o, &label)?;
            if let Some(f) = dfa_file_of(o) {
                dfa_file = Some(f);
                ltlf_source = None;
            }
        }
        let from_task = task::compile_into(&mut table, reference, ltlf_source.unwrap_or(&label))?;
        deserialize_table(&table, &label, "")
            .map_err(Error::from)
            .and_then(|file: EnvFile| Self::validated(file, origin, &label, from_task))
            .map_err(|e| match (dfa_file, ltlf_source) {
                (Some(f), _) => name_dfa_source(e, &f),
                (None, Some(s)) => name_dfa_source(e, s),
                _ => e,
            })
    }

    /// Range checks, both variants and the DFA (including the game's own
    /// check of it, for the grid worlds); a formula beside a written `[dfa]`
    /// must have its language.
    fn validated(
        file: EnvFile,
        origin: Origin,
        label: &str,
        dfa_from_task: bool,
    ) -> Result<EnvConfig> {
        validate_common(&file, label)?;
        let has_context = !file.env.kind.environment().context.is_empty();
        let instances = Instances::new(&file.instances, has_context, label)?;
        instances::check_teacher_instances(&file, &instances, label)?;
        for v in Variant::ALL {
            instance_of(file_table(&file, v), label, v)?;
        }
        let factory = registry::parse(file.env.kind, &context(&file, &origin, &instances))?;
        // A task-blind Blind Craftsman variant needs the automaton of its
        // rules (docs/ENVIRONMENTS.md, "Task-blind variants"): it replaces
        // the file's [dfa] for both variants, so manifests and hashes name
        // the automaton the runs learn with; the file's [task] formula is
        // about the full variant's labels and is not checked against it.
        let blind = blind::any_blind(&file);
        let full_source = match blind {
            true => blind::full_source_dims(&file, &origin, &instances)?,
            false => Vec::new(),
        };
        let mut file = file;
        let replaced = match factory.task_dfa() {
            Some(spec) => {
                file.dfa = spec;
                true
            }
            None => false,
        };
        let dfa = Dfa::from_spec(&file.dfa, &factory.labels(), label)?;
        if !dfa_from_task && !replaced {
            task::check_against(&file.task, &dfa, label)?;
        }
        let mut followed = instances::followed_mapping(&file, &origin, &instances, &*factory)?;
        if blind {
            followed = blind::drop_hidden(followed, &full_source, &*factory);
        }
        let mapping = validate_mapping(&followed, &*factory, label).map_err(|e| {
            if blind {
                blind::explain(e, &file)
            } else {
                e
            }
        });
        // A task-blind variant defers the check to the methods that read χ
        // (`blind`).
        if !file.mapping.is_empty() && !blind {
            // A table that is written is checked on load.
            mapping.clone()?;
        }
        Ok(EnvConfig {
            file,
            origin,
            dfa,
            dfa_from_task,
            factory: Arc::from(factory),
            mapping,
            instances,
        })
    }

    /// The inter-task state mapping χ of this file ([`crate::mapping`]); an
    /// input error when the file's `[mapping]` (or, without one, the default
    /// of reading every source dimension's namesake) does not fit the variants.
    pub fn mapping(&self) -> Result<Arc<Mapping>> {
        self.mapping.clone().map_err(Error::from)
    }

    /// One variant's tabular state as named dimensions.
    pub fn state_space(&self, variant: Variant) -> Option<Box<dyn StateSpace>> {
        self.factory.state_space(variant)
    }

    /// χ of every target tabular state: the source state it maps to.
    pub fn mapping_table(&self) -> Result<Vec<u32>> {
        let m = self.mapping()?;
        let (Some(t), Some(s)) = (
            self.state_space(Variant::Target),
            self.state_space(Variant::Source),
        ) else {
            return Err(Error::Input(format!(
                "{}: this environment's variants have no tabular state dimensions to map",
                self.origin.label()
            )));
        };
        Ok(m.table(&*t, &*s))
    }

    /// The same file (re-read from where it came from) with `overrides`
    /// applied instead of this configuration's: a cell of a study, a value
    /// of a sweep.
    pub fn reload(base: &EnvConfig, overrides: &[String]) -> Result<EnvConfig> {
        let text = match &base.origin {
            Origin::Builtin(n) => registry::env_file(n).map(|x| x.1.to_string()),
            Origin::Path(p) => std::fs::read_to_string(p).ok(),
        }
        .ok_or_else(|| {
            Error::Input(format!(
                "cannot re-read the environment file {}",
                base.origin.label()
            ))
        })?;
        EnvConfig::from_text(&text, base.origin.clone(), overrides)
    }

    /// This configuration with the automaton `dfa` in place of its own (and
    /// of its formula), validated as a file's `[dfa]` would be; errors about
    /// it name `source`.
    pub fn with_dfa(&self, dfa: &DfaSpec, source: &str) -> Result<EnvConfig> {
        let mut file = self.file.clone();
        file.dfa = dfa.clone();
        file.task = Task::default();
        Self::validated(file, self.origin.clone(), &self.origin.label(), false)
            .map_err(|e| name_dfa_source(e, source))
    }

    pub fn name(&self) -> &str {
        &self.file.env.name
    }

    /// The file's `[evaluation]` with its defaults filled in.
    pub fn evaluation(&self) -> ResolvedEvaluation {
        self.file
            .evaluation
            .resolve(&evaluation_defaults(&self.file))
    }

    /// What the environment's parser sees of this configuration.
    pub fn context(&self) -> EnvContext<'_> {
        context(&self.file, &self.origin, &self.instances)
    }

    /// Builds a fresh environment of one variant.
    pub fn build(&self, variant: Variant) -> Result<Box<dyn Env>> {
        self.factory.build(variant)
    }

    /// SHA-256 of the whole resolved configuration (canonical JSON). The
    /// `[generator]` and `[instances]` tables count only when an instance
    /// is selected (so a file that gained them keeps its hash, and so do
    /// its results and teachers); a formula beside a written `[dfa]` is left
    /// out (the runs learn with the `[dfa]`, which the formula was checked to
    /// agree with), and so is `[misleading]` (a study's plan, not a world).
    pub fn hash(&self) -> String {
        hash_json(&self.hashed_file())
    }

    /// What [`hash`](Self::hash) covers.
    fn hashed_file(&self) -> EnvFile {
        let mut f = if self.file.uses_instances() {
            self.file.clone()
        } else {
            self.file.without_generator()
        };
        if !(self.dfa_from_task || self.file.task.is_empty()) {
            f.task = Task::default();
        }
        f.misleading = MisleadingFile::default();
        f
    }

    /// The [`hash`](Self::hash) of this configuration with `[transfer]` and
    /// `[selection]` left out: runs whose keys agree have the same worlds,
    /// automaton, rewards and learning schedule and differ at most in their
    /// methods' transfer hyperparameters, so they can share one physics
    /// world ([`crate::orchestrate::batch`]: a search's trials batch
    /// together).
    pub fn world_hash(&self) -> String {
        let mut v = serde_json::to_value(self.hashed_file()).expect("serializable");
        if let Some(m) = v.as_object_mut() {
            m.remove("transfer");
            m.remove("selection");
        }
        hash_json(&v)
    }

    /// Whether the automaton was compiled from the file's `[task] ltlf`.
    pub fn dfa_from_task(&self) -> bool {
        self.dfa_from_task
    }

    /// SHA-256 of everything a teacher's knowledge depends on: kind, rewards,
    /// DFA, learning rate and discount, teacher settings (except its episode
    /// budget and default seed, which the artifact records) and the source
    /// variant. A `--set target.…` override does not change it. With
    /// `teacher.instances` (part of the teacher settings only when set, so
    /// other hashes are unchanged) the source's `instance` is left out: one
    /// randomized teacher serves every pair, whatever its source instance.
    pub fn teacher_hash(&self) -> String {
        #[derive(Serialize)]
        struct TeacherKey<'a> {
            kind: EnvKind,
            rewards: &'a Rewards,
            dfa: &'a DfaSpec,
            alpha: f64,
            gamma: f64,
            teacher: &'a TeacherCfg,
            source: &'a toml::Table,
            /// Only for a generated source instance (whose world they make).
            #[serde(skip_serializing_if = "Option::is_none")]
            generator: Option<&'a toml::Table>,
            #[serde(skip_serializing_if = "Option::is_none")]
            instances: Option<&'a InstancesFile>,
        }
        let f = &self.file;
        let teacher = TeacherCfg {
            episodes: 0,
            seed: 0,
            ..f.teacher
        };
        let randomized = f.teacher.instances.is_some();
        let generated = randomized || f.instance(Variant::Source).is_some();
        let mut source = std::borrow::Cow::Borrowed(&f.source);
        if randomized {
            source.to_mut().remove(INSTANCE_KEY);
        }
        hash_json(&TeacherKey {
            kind: f.env.kind,
            rewards: &f.rewards,
            dfa: &f.dfa,
            alpha: f.learning.alpha,
            gamma: f.learning.gamma,
            teacher: &teacher,
            source: &source,
            generator: generated.then_some(&f.generator),
            instances: generated.then_some(&f.instances),
        })
    }
}

/// The mapping of `file` between the factory's two variants.
fn validate_mapping(
    file: &MappingFile,
    factory: &dyn EnvFactory,
    label: &str,
) -> std::result::Result<Arc<Mapping>, ConfigError> {
    match (
        factory.state_space(Variant::Source),
        factory.state_space(Variant::Target),
    ) {
        (Some(s), Some(t)) => Mapping::new(file, s.dims(), t.dims(), label).map(Arc::new),
        _ => Err(ConfigError::new(
            label,
            "mapping",
            "this environment's variants have no tabular state dimensions to map",
        )),
    }
}

fn context<'a>(file: &'a EnvFile, origin: &'a Origin, instances: &'a Instances) -> EnvContext<'a> {
    EnvContext {
        name: &file.env.name,
        rewards: file.rewards,
        dfa: &file.dfa,
        source: &file.source,
        target: &file.target,
        origin,
        label: origin.label(),
        maps: registry::BUILTIN_MAPS,
        generator: &file.generator,
        instances,
    }
}

fn file_table(file: &EnvFile, v: Variant) -> &toml::Table {
    match v {
        Variant::Source => &file.source,
        Variant::Target => &file.target,
    }
}

/// SHA-256 hex digest of a value's JSON form.
pub fn hash_json<T: Serialize>(v: &T) -> String {
    sha256_hex(&serde_json::to_vec(v).expect("serializable"))
}

/// What the defaults of `[evaluation]` are computed from: the rewards, the
/// target's step limit (`target.max_steps`, 1 if absent) and, for the
/// automaton's longest path to acceptance, its non-rejecting states − 1.
pub fn evaluation_defaults(f: &EnvFile) -> Defaults {
    let max_steps = f
        .target
        .get("max_steps")
        .and_then(toml::Value::as_integer)
        .map_or(1, |v| v.max(1) as u64);
    let rejecting = f.dfa.rejecting.len();
    Defaults {
        step: f.rewards.step,
        subgoal: f.rewards.subgoal,
        completion: f.rewards.completion,
        failure: f.rewards.failure,
        max_steps,
        longest_path: f.dfa.states.len().saturating_sub(rejecting + 1),
    }
}

/// SHA-256 hex digest of bytes.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The labels every environment of `kind` emits, in its order: those of the
/// kind's built-in file (the label alphabet is fixed by the kind's rules).
pub fn kind_labels(kind: EnvKind) -> Result<Vec<String>> {
    let cfg = EnvConfig::from_text(kind.environment().file, Origin::Builtin(kind.name()), &[])?;
    Ok(cfg.factory.labels())
}

/// Reads a built-in file by name, or a file from a path.
fn read_source(env: &str) -> Result<(String, Origin)> {
    if let Some((name, text)) = registry::env_file(env) {
        return Ok((text.to_string(), Origin::Builtin(name)));
    }
    let p = Path::new(env);
    if p.exists() {
        let text = std::fs::read_to_string(p).map_err(|e| {
            Error::Input(format!("cannot read environment file {}: {e}", p.display()))
        })?;
        return Ok((text, Origin::Path(p.to_path_buf())));
    }
    Err(Error::Input(format!(
        "unknown environment `{env}`: not a built-in name ({}) and no such file",
        registry::env_names().join(", ")
    )))
}

/// Range checks of the common tables.
fn validate_common(f: &EnvFile, file: &str) -> Result<(), ConfigError> {
    let env = Checker::new(file, "env");
    if f.env.name.is_empty()
        || !f
            .env
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        return Err(env.err(
            "name",
            format!(
                "`{}` is not a valid name: use letters, digits, `_` and `-`",
                f.env.name
            ),
        ));
    }
    let r = Checker::new(file, "rewards");
    r.finite("step", f.rewards.step)?;
    r.finite("subgoal", f.rewards.subgoal)?;
    r.finite("completion", f.rewards.completion)?;
    r.finite("failure", f.rewards.failure)?;

    f.evaluation.validate(file)?;
    f.selection.validate(file)?;
    f.misleading.validate(file)?;

    let l = Checker::new(file, "learning");
    l.left_open("alpha", f.learning.alpha, 0.0, 1.0)?;
    l.right_open("gamma", f.learning.gamma, 0.0, 1.0)?;
    l.closed("epsilon_start", f.learning.epsilon_start, 0.0, 1.0)?;
    l.closed("epsilon_end", f.learning.epsilon_end, 0.0, 1.0)?;
    l.count("episodes", f.learning.episodes, 1, 10_000_000)?;
    l.count(
        "epsilon_decay_episodes",
        f.learning.epsilon_decay_episodes,
        0,
        10_000_000,
    )?;
    l.count("eval_every", f.learning.eval_every, 0, 10_000_000)?;
    l.count("eval_episodes", f.learning.eval_episodes, 1, 100_000)?;

    let t = Checker::new(file, "teacher");
    t.count("episodes", f.teacher.episodes, 1, 10_000_000)?;
    t.closed("epsilon_start", f.teacher.epsilon_start, 0.0, 1.0)?;
    t.closed("epsilon_end", f.teacher.epsilon_end, 0.0, 1.0)?;
    t.count(
        "epsilon_decay_episodes",
        f.teacher.epsilon_decay_episodes,
        0,
        10_000_000,
    )?;
    t.count("eval_every", f.teacher.eval_every, 1, 10_000_000)?;
    t.count("eval_episodes", f.teacher.eval_episodes, 1, 100_000)?;
    t.left_open("target_success", f.teacher.target_success, 0.0, 1.0)?;
    t.positive("tau", f.teacher.tau)?;

    f.transfer.validate(file)
}
