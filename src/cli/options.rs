//! Option groups shared by several commands (flattened into each), so a flag
//! means the same thing, with the same check, everywhere.

use crate::config::{dfa_file_override, ltlf_override, EnvConfig};
use crate::method::{table, Method};
use crate::orchestrate::runner::{RunRequest, TeacherRequest};
use crate::orchestrate::shard::Shard;
use crate::orchestrate::tune::TUNE_SEED_BASE;
use anyhow::Result;
use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::Args;
use std::path::{Path, PathBuf};

use super::input_error;

/// The environment a command loads, and its overrides.
#[derive(Args, Debug, Clone)]
pub struct EnvArgs {
    /// Built-in environment name or path to an environment file.
    #[arg(value_name = "ENV")]
    pub env: String,
    /// Override a key of the environment file: dotted path = TOML value
    /// (e.g. `learning.alpha=0.2`, `target.slip=0.1`). Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Replace the environment file's [dfa] table with the one in FILE (as
    /// `cadent dfa ENV --infer` writes it): the automaton is FILE's, the
    /// rewards still the environment's. Same as `--set dfa=FILE`.
    #[arg(long, value_name = "FILE")]
    pub dfa: Option<PathBuf>,
    /// Replace the task with an LTLf formula over the environment's labels
    /// (docs/AUTOMATA.md), e.g. `"F (key & F door)"`: the automaton is
    /// compiled from FORMULA (its states named after the file's [dfa] when
    /// the language is the same), the rewards still the environment's. Same
    /// as `--set ltlf=FORMULA`.
    #[arg(long, value_name = "FORMULA", conflicts_with = "dfa")]
    pub ltlf: Option<String>,
}

impl EnvArgs {
    /// Loads the environment with `--set` and then `extra` overrides.
    pub fn load(&self, extra: &[String]) -> Result<EnvConfig> {
        Ok(EnvConfig::load(&self.env, &self.overrides(extra))?)
    }

    /// `--dfa` or `--ltlf`, then `--set`, then `extra`.
    pub fn overrides(&self, extra: &[String]) -> Vec<String> {
        let mut all: Vec<String> = self.dfa.iter().map(|f| dfa_file_override(f)).collect();
        all.extend(self.ltlf.iter().map(|f| ltlf_override(f)));
        all.extend_from_slice(&self.set);
        all.extend_from_slice(extra);
        all
    }
}

/// What every command that runs students takes: seeds, episode budget,
/// threads, results directory, and whether to recompute finished work.
/// Commands change a default with `mut_arg` (e.g. `sweep` runs 3 seeds).
#[derive(Args, Debug, Clone)]
pub struct RunOpts {
    /// Number of seeds per method: seeds 0..N.
    #[arg(long, default_value_t = 5, value_parser = seed_count)]
    pub seeds: u64,
    /// Student episodes per run [default: the file's learning.episodes].
    #[arg(long, value_parser = episodes)]
    pub episodes: Option<u64>,
    /// Worker threads [default: all cores]. Results do not depend on it.
    #[arg(long, value_parser = positive::<usize>)]
    pub threads: Option<usize>,
    /// Results directory.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Recompute and overwrite finished runs (also runs with another configuration).
    #[arg(long)]
    pub force: bool,
    /// Run only part I of N of the planned runs (e.g. a Slurm array task:
    /// `--shard $((SLURM_ARRAY_TASK_ID+1))/$SLURM_ARRAY_TASK_COUNT`); join
    /// the parts' directories with `cadent merge`.
    #[arg(long, value_name = "I/N", value_parser = shard)]
    pub shard: Option<Shard>,
    /// Runs of one physics environment configuration (Mountain Car
    /// Collection, Warehouse Robotics) stepped in lockstep through one
    /// shared world (default: the runner's choice, 16; 1: a world per run;
    /// at most 124). Every run's results are the same whatever N.
    #[arg(long, value_name = "N", value_parser = positive::<usize>)]
    pub batch: Option<usize>,
}

impl RunOpts {
    /// `--episodes N` as the override `learning.episodes=N`, so manifests
    /// record the resolved budget.
    pub fn episodes_override(&self) -> Vec<String> {
        self.episodes
            .map(|e| vec![format!("learning.episodes={e}")])
            .unwrap_or_default()
    }

    /// Seeds `0..N`.
    pub fn seed_list(&self) -> Vec<u64> {
        (0..self.seeds).collect()
    }

    /// `--out` must be (or become) a writable directory.
    pub fn check_out(&self) -> Result<()> {
        check_out_dir("--out", &self.out)
    }

    /// The run request of these options.
    pub fn request(&self) -> RunRequest {
        RunRequest {
            seeds: self.seed_list(),
            force: self.force,
            threads: self.threads,
            shard: self.shard,
            batch: self.batch,
            part_root: self.shard.map(|_| self.out.clone()),
            ..Default::default()
        }
    }

    /// With `--shard`: the line that tells what was run and how to join it.
    pub fn shard_note(&self) -> Option<String> {
        self.shard.map(|s| {
            format!(
                "shard {s}: this part's runs are in {}; once every part has finished, join their directories with `cadent merge --out DIR PART_DIR...` (parts that share one --out need only `cadent plot DIR`)",
                self.out.display()
            )
        })
    }

    /// A thread pool of `--threads` workers (all cores by default).
    pub fn pool(&self) -> Result<rayon::ThreadPool> {
        Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(self.threads.unwrap_or(0))
            .build()?)
    }
}

/// How a command obtains its teacher when it has to train one.
#[derive(Args, Debug, Clone, Default)]
pub struct TeacherOpts {
    /// Train a new teacher even if DIR/<env>/teacher.json exists.
    #[arg(long)]
    pub retrain_teacher: bool,
    /// Teacher seed when a teacher is trained [default: the file's teacher.seed].
    #[arg(long)]
    pub teacher_seed: Option<u64>,
    /// Teacher budget when a teacher is trained [default: the file's teacher.episodes].
    #[arg(long, value_parser = positive::<u64>)]
    pub teacher_episodes: Option<u64>,
}

impl TeacherOpts {
    pub fn request(&self) -> TeacherRequest {
        TeacherRequest {
            seed: self.teacher_seed,
            episodes: self.teacher_episodes,
            retrain: self.retrain_teacher,
        }
    }
}

/// Checks that `dir` (named by `flag` in messages) is, or can become, a
/// writable directory, without creating anything: a path that is a file, or
/// a directory nobody can write into, is an input error naming the path.
pub fn check_out_dir(flag: &str, dir: &Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(input_error(format!(
            "{flag} {}: is a file, not a directory",
            dir.display()
        )));
    }
    check_writable(flag, dir, dir)
}

/// Checks that the file `path` (named by `flag`) can be written: not a
/// directory, and its directory is or can become writable.
pub fn check_out_file(flag: &str, path: &Path) -> Result<()> {
    if path.is_dir() {
        return Err(input_error(format!(
            "{flag} {}: is a directory, not a file",
            path.display()
        )));
    }
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    check_writable(flag, path, parent)
}

/// The nearest existing ancestor of `dir` must be a directory we can create
/// a file in (probed with a temporary file that is removed again).
fn check_writable(flag: &str, named: &Path, dir: &Path) -> Result<()> {
    let mut d = dir.to_path_buf();
    while !d.exists() {
        match d.parent() {
            Some(p) if !p.as_os_str().is_empty() => d = p.to_path_buf(),
            _ => {
                d = PathBuf::from(".");
                break;
            }
        }
    }
    if !d.is_dir() {
        return Err(input_error(format!(
            "{flag} {}: {} is a file, so the directory cannot be created",
            named.display(),
            d.display()
        )));
    }
    let probe = d.join(format!(".cadent-write-probe-{}", std::process::id()));
    match std::fs::File::create(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(input_error(format!(
            "{flag} {}: cannot write into {}: {e}",
            named.display(),
            d.display()
        ))),
    }
}

/// A count of at least 1 (seeds, episodes, threads, trials).
pub fn positive<T>(s: &str) -> std::result::Result<T, String>
where
    T: std::str::FromStr + PartialEq + From<u8>,
    T::Err: std::fmt::Display,
{
    match s.parse::<T>() {
        Ok(n) if n == T::from(0) => Err("must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(e.to_string()),
    }
}

/// A finite number (NaN and ±∞ are refused).
pub fn finite_f64(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!("{v} is not a finite number")),
        Err(e) => Err(e.to_string()),
    }
}

/// `--seeds`: 1 to 10000, so the evaluation seeds `0..N` never reach the
/// tuning seeds `10000..` of `cadent tune`.
fn seed_count(s: &str) -> std::result::Result<u64, String> {
    let n = positive::<u64>(s)?;
    if n > TUNE_SEED_BASE {
        return Err(format!(
            "at most {TUNE_SEED_BASE}: evaluation seeds 0..N must stay below the tuning seeds {TUNE_SEED_BASE}.."
        ));
    }
    Ok(n)
}

fn shard(s: &str) -> std::result::Result<Shard, String> {
    Shard::parse(s).map_err(|e| e.to_string())
}

/// `--episodes`: a count that sets `learning.episodes`.
fn episodes(s: &str) -> std::result::Result<u64, String> {
    positive::<u64>(s).map_err(|e| format!("{e} (it sets learning.episodes)"))
}

/// Parses one method name (the choices are the method table's names);
/// with `value_delimiter = ','` a flag takes `--method ad,pd` as well as repeats.
pub fn method_parser() -> impl TypedValueParser<Value = Method> {
    PossibleValuesParser::new(table::names()).map(|s| Method::from_name(&s).expect("listed"))
}

/// A method name or `all` (every method of the table).
pub fn method_or_all_parser() -> impl TypedValueParser<Value = String> {
    let mut names = table::names();
    names.push("all");
    PossibleValuesParser::new(names)
}

/// Removes repeats, keeping the first occurrence's order.
pub fn dedup(v: Vec<Method>) -> Vec<Method> {
    let mut out: Vec<Method> = Vec::new();
    for m in v {
        if !out.contains(&m) {
            out.push(m);
        }
    }
    out
}
