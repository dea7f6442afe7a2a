//! Orchestration used by the command line: reuse or train a teacher, and run
//! (method × seed) students in parallel, writing results atomically and
//! skipping finished runs.
//!
//! Parallelism never changes results: each run owns its environment, its
//! generators (seeded from the run seed) and its output files, so the bytes
//! written are the same for any number of threads.

use crate::config::EnvConfig;
use crate::env::Variant;
use crate::error::{Error, Result};
use crate::learn::knowledge::TeacherKnowledge;
use crate::learn::mapped::MappedTeacher;
use crate::learn::student::{csv_text, eval_csv_text, run_student, RunOutcome, Teaching};
use crate::learn::teacher::{train_teacher, TeacherArtifact, TeacherOptions, TEACHER_FORMAT};
use crate::learn::teacher_instances::SharedStates;
use crate::learn::QTable;
use crate::method::{AutomatonTerm, Method};
use crate::orchestrate::shard::Shard;
use crate::orchestrate::{batch, part};
use crate::store::{
    self, atomic_write, run_hash, sha256_hex, Layout, RunManifest, RunState, TeacherRef,
};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// How to obtain the teacher.
#[derive(Clone, Copy, Debug, Default)]
pub struct TeacherRequest {
    /// Teacher seed (default: the file's `teacher.seed`).
    pub seed: Option<u64>,
    /// Training budget (default: the file's `teacher.episodes`).
    pub episodes: Option<u64>,
    /// Replace an existing teacher even if it matches.
    pub retrain: bool,
}

/// A progress bar for `total` units (hidden when stderr is not a terminal).
pub fn progress_bar(total: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(total);
    pb.set_style(
        ProgressStyle::with_template(
            "{msg:>12} [{elapsed_precise}] {wide_bar} {pos}/{len} episodes (eta {eta})",
        )
        .expect("valid template"),
    );
    pb.set_message(what.to_string());
    pb
}

/// A teacher ready for students: reused from disk, or trained now and not
/// yet saved (see [`ObtainedTeacher::save`]).
#[derive(Clone)]
pub struct ObtainedTeacher {
    pub artifact: TeacherArtifact,
    /// Its Q-table over the source's states (what the mapped methods read
    /// through the inter-task mapping).
    pub q: Arc<QTable>,
    /// Trained by this command, not yet saved.
    new: bool,
    /// A randomized teacher's shared states, once read ([`Self::q_for`]).
    shared: std::sync::OnceLock<Arc<SharedStates>>,
}

impl ObtainedTeacher {
    /// A teacher from its parts (trained now: `new`).
    pub fn from_parts(artifact: TeacherArtifact, q: QTable, new: bool) -> Self {
        ObtainedTeacher {
            artifact,
            q: Arc::new(q),
            new,
            shared: std::sync::OnceLock::new(),
        }
    }

    /// Its Q-table over `cfg`'s source states (what χ maps into): the table
    /// itself, or a teacher's of `teacher.instances` read on `cfg`'s source
    /// ([`SharedStates::project`]; the shared states are made once).
    pub fn q_for(&self, cfg: &EnvConfig) -> Result<Arc<QTable>> {
        let Some(r) = self.artifact.instances else {
            return Ok(self.q.clone());
        };
        if self.shared.get().is_none() {
            let _ = self.shared.set(Arc::new(SharedStates::of(cfg, r)?));
        }
        let shared = self.shared.get().expect("set above");
        shared.project(&self.q, cfg).map(Arc::new)
    }

    /// Trained by this command (rather than reused from disk).
    pub fn is_new(&self) -> bool {
        self.new
    }

    /// Saves a teacher trained now (teacher-q.bin, then teacher.json), and
    /// writes the automaton's `dfa.dot` beside it if it is missing or stale.
    /// Call it after planning, so a command refused by the plan writes nothing.
    pub fn save(&self, cfg: &EnvConfig, layout: &Layout) -> Result<()> {
        if self.new {
            store::write_teacher(layout, &self.artifact, &self.q)?;
        }
        let dot = cfg.dfa.to_dot(cfg.name());
        let path = layout.dfa_dot(cfg.name());
        if std::fs::read(&path).ok().as_deref() != Some(dot.as_bytes()) {
            atomic_write(&path, dot.as_bytes())?;
        }
        Ok(())
    }
}

/// Reuses `DIR/<env>/teacher.json` when it was trained for this
/// configuration with the requested seed and budget (the `--teacher-seed` and
/// `--teacher-episodes` flags, else the file's `teacher.seed` and
/// `teacher.episodes`), else trains one in memory. Nothing is written: see
/// [`ObtainedTeacher::save`].
pub fn obtain_teacher(
    cfg: &EnvConfig,
    layout: &Layout,
    req: TeacherRequest,
    quiet: bool,
) -> Result<ObtainedTeacher> {
    let path = layout.teacher(cfg.name());
    let seed = req.seed.unwrap_or(cfg.file.teacher.seed);
    let budget = req.episodes.unwrap_or(cfg.file.teacher.episodes);
    if !req.retrain {
        // A torn pair (an interrupted save) counts as no teacher.
        if let Some((old, q)) = store::read_teacher_with_q(layout, cfg.name())? {
            let same_cfg = old.teacher_hash == cfg.teacher_hash();
            if same_cfg && old.seed == seed && old.budget == budget {
                if old.format == TEACHER_FORMAT {
                    return Ok(ObtainedTeacher::from_parts(old, q, false));
                }
                // An older artifact format: training is deterministic, so the
                // same seed and budget give the same teacher, distilled anew.
                return train(cfg, seed, budget, quiet);
            }
            let why = if !same_cfg {
                "a different configuration of the source task or teacher".to_string()
            } else if old.seed != seed {
                format!("seed {} (requested {seed})", old.seed)
            } else {
                format!("a budget of {} episodes (requested {budget})", old.budget)
            };
            return Err(Error::Input(format!(
                "{} holds a teacher trained with {why}; pass --retrain-teacher to replace it, or use another --out",
                path.display()
            )));
        }
    }
    train(cfg, seed, budget, quiet)
}

/// Where the teacher of `cfg` lives when one results tree holds the
/// teachers of several sources (a study, a search on instances): the
/// environment's own `teacher.json` for `base`'s source, else
/// `DIR/<env>/teachers/<first 16 hex digits of its teacher hash>/`.
pub fn teacher_layout(layout: &Layout, base: &EnvConfig, cfg: &EnvConfig) -> Layout {
    let h = cfg.teacher_hash();
    if h == base.teacher_hash() {
        layout.clone()
    } else {
        Layout::new(layout.env_dir(base.name()).join("teachers").join(&h[..16]))
    }
}

/// [`obtain_teacher`] and [`ObtainedTeacher::save`] at once, for commands
/// that plan nothing that could refuse them afterwards.
pub fn ensure_teacher(
    cfg: &EnvConfig,
    layout: &Layout,
    req: TeacherRequest,
    quiet: bool,
) -> Result<ObtainedTeacher> {
    let t = obtain_teacher(cfg, layout, req, quiet)?;
    t.save(cfg, layout)?;
    Ok(t)
}

/// Trains a teacher in memory.
fn train(cfg: &EnvConfig, seed: u64, budget: u64, quiet: bool) -> Result<ObtainedTeacher> {
    let pb = if quiet {
        ProgressBar::hidden()
    } else {
        progress_bar(budget, "teacher")
    };
    let trained = train_teacher(
        cfg,
        TeacherOptions {
            seed,
            episodes: Some(budget),
        },
        |_| pb.inc(1),
    )?;
    pb.finish_and_clear();
    Ok(ObtainedTeacher::from_parts(
        trained.artifact,
        trained.q,
        true,
    ))
}

/// What to run.
#[derive(Clone, Debug, Default)]
pub struct RunRequest {
    pub methods: Vec<Method>,
    pub seeds: Vec<u64>,
    /// Recompute and overwrite finished runs, and runs with another configuration.
    pub force: bool,
    /// Worker threads (default: all cores).
    pub threads: Option<usize>,
    /// Write one JSON line per Q update of every run to this file.
    pub trace: Option<PathBuf>,
    pub quiet: bool,
    /// Run only this part of the planned runs (`--shard I/N`).
    pub shard: Option<Shard>,
    /// Runs of one physics environment stepped in lockstep through one
    /// shared world (`None`: the runner's choice, [`batch::BATCH_RUNS`];
    /// 1: a world per run). The results are the same whatever the value.
    pub batch: Option<usize>,
    /// With `shard`: the `--out` directory whose `parts/` records the plan
    /// (see [`crate::orchestrate::part`]).
    pub part_root: Option<PathBuf>,
}

impl Job {
    /// Estimated cost for scheduling: episodes × step limit × the
    /// environment's step cost (0 for a finished run that is only reused).
    pub(crate) fn cost(&self, req: &RunRequest) -> f64 {
        if self.reuse.is_some() && req.trace.is_none() {
            return 0.0;
        }
        let f = &self.cfg.file;
        f.learning.episodes as f64 * self.max_steps as f64 * f.env.kind.environment().step_cost_ns
    }

    /// Where the run's manifest lies.
    pub fn manifest_path(&self) -> PathBuf {
        self.layout
            .run_manifest(self.cfg.name(), self.method, self.seed)
    }
}

/// What happened to one run.
#[derive(Clone, Debug)]
pub struct RunReport {
    pub env: String,
    pub method: Method,
    pub seed: u64,
    /// False when a finished run was reused.
    pub computed: bool,
    pub manifest: RunManifest,
}

/// One planned (environment, method, seed) run, with the results tree it
/// lands in.
pub struct Job {
    pub(crate) cfg: Arc<EnvConfig>,
    layout: Layout,
    /// The target variant's step limit (for the cost estimate).
    max_steps: usize,
    knowledge: Option<Arc<TeacherKnowledge>>,
    /// The teacher's Q-table through the inter-task mapping (mapped methods).
    mapped: Option<Arc<MappedTeacher>>,
    teacher: Option<TeacherRef>,
    pub(crate) method: Method,
    pub(crate) seed: u64,
    hash: String,
    /// A finished run with the same identity, reused unless forced.
    pub(crate) reuse: Option<RunManifest>,
}

/// What every job of one teacher shares: its knowledge, its Q-table read
/// through χ (for mapped methods) and its reference. Prepared once per
/// (teacher, target world), so the many plans of a search share one copy
/// ([`plan_prepared`]).
#[derive(Clone, Default)]
pub struct PreparedTeacher {
    knowledge: Option<Arc<TeacherKnowledge>>,
    mapped: Option<Arc<MappedTeacher>>,
    teacher_ref: Option<TeacherRef>,
}

/// Plans every (method, seed) of one environment: checks the teacher fits,
/// and looks at what is on disk. Errors (a finished run with another
/// configuration, without `force`) happen here, before anything runs.
pub fn plan(
    cfg: &Arc<EnvConfig>,
    layout: &Layout,
    teacher: Option<&ObtainedTeacher>,
    methods: &[Method],
    seeds: &[u64],
    force: bool,
) -> Result<Vec<Job>> {
    let prepared = prepare_teacher(cfg, teacher, methods)?;
    plan_prepared(cfg, layout, &prepared, methods, seeds, force)
}

/// Checks that `teacher` fits `cfg`'s source, target and automaton, and
/// prepares what `methods` need of it (the mapped Q-table only if one of
/// them reads it).
pub fn prepare_teacher(
    cfg: &EnvConfig,
    teacher: Option<&ObtainedTeacher>,
    methods: &[Method],
) -> Result<PreparedTeacher> {
    let env = cfg.name().to_string();
    let spec = cfg.build(Variant::Target)?.spec().clone();
    let mapped = match teacher {
        Some(t) if methods.iter().any(|m| m.info().uses_mapping()) => {
            let chi = cfg.mapping_table()?;
            let tq = t.q_for(cfg)?;
            let source_states = cfg
                .state_space(Variant::Source)
                .map(|s| s.n_states())
                .unwrap_or(0);
            if tq.n_states() != source_states
                || tq.n_q() != cfg.dfa.n_states()
                || tq.n_actions() != spec.n_actions()
            {
                return Err(Error::Input(format!(
                    "the teacher's Q-table is {}×{}×{}, but {env}'s source has {} states, {} automaton states and {} actions; pass --retrain-teacher",
                    tq.n_states(),
                    tq.n_q(),
                    tq.n_actions(),
                    source_states,
                    cfg.dfa.n_states(),
                    spec.n_actions()
                )));
            }
            Some(Arc::new(MappedTeacher::new(&tq, chi, t.artifact.tau)))
        }
        _ => None,
    };
    let teacher = teacher.map(|t| &t.artifact);
    let knowledge = match teacher {
        Some(t) => {
            let k = &t.knowledge;
            if k.n_q != cfg.dfa.n_states() || k.n_actions != spec.n_actions() {
                return Err(Error::Input(format!(
                    "the teacher artifact has {} automaton states and {} actions, but {env} has {} and {}",
                    k.n_q,
                    k.n_actions,
                    cfg.dfa.n_states(),
                    spec.n_actions()
                )));
            }
            if methods
                .iter()
                .any(|m| m.info().automaton == AutomatonTerm::Potential)
                && !k.has_potential()
            {
                return Err(Error::Input(format!(
                    "the teacher artifact of {env} has no automaton potential Φ (it predates it); pass --retrain-teacher"
                )));
            }
            Some(Arc::new(k.clone()))
        }
        None => None,
    };
    Ok(PreparedTeacher {
        knowledge,
        mapped,
        teacher_ref: teacher.map(TeacherRef::of),
    })
}

/// [`plan`] with the teacher's parts already prepared (by
/// [`prepare_teacher`] for a superset of `methods` on the same source and
/// target worlds).
pub fn plan_prepared(
    cfg: &Arc<EnvConfig>,
    layout: &Layout,
    prepared: &PreparedTeacher,
    methods: &[Method],
    seeds: &[u64],
    force: bool,
) -> Result<Vec<Job>> {
    let env = cfg.name().to_string();
    let spec = cfg.build(Variant::Target)?.spec().clone();
    let PreparedTeacher {
        knowledge,
        mapped,
        teacher_ref,
    } = prepared;
    let mut jobs = Vec::new();
    for &method in methods {
        if method.needs_teacher() && knowledge.is_none() {
            return Err(Error::Other(format!("method {method} needs a teacher")));
        }
        let tref = if method.needs_teacher() {
            teacher_ref.clone()
        } else {
            None
        };
        for &seed in seeds {
            let hash = run_hash(cfg, method, seed, tref.as_ref());
            let reuse = match store::run_state(layout, &env, method, seed, &hash) {
                RunState::Finished(m) if !force => Some(*m),
                RunState::Different(m) if !force => {
                    return Err(Error::Input(format!(
                        "{} holds a finished run of {method} seed {seed} with a different configuration (hash {}…); pass --force to overwrite it, or use another --out",
                        layout.run_manifest(&env, method, seed).display(),
                        &m.run_hash[..12]
                    )))
                }
                _ => None,
            };
            jobs.push(Job {
                cfg: cfg.clone(),
                layout: layout.clone(),
                max_steps: spec.max_steps,
                knowledge: if method.needs_teacher() {
                    knowledge.clone()
                } else {
                    None
                },
                mapped: if method.info().uses_mapping() {
                    mapped.clone()
                } else {
                    None
                },
                teacher: tref.clone(),
                method,
                seed,
                hash,
                reuse,
            });
        }
    }
    Ok(jobs)
}

/// Runs every (method, seed) of `req` on the target variant of one
/// environment: plans first (so a refused command writes nothing), then saves
/// a teacher trained now, then runs.
pub fn run_methods(
    cfg: &EnvConfig,
    layout: &Layout,
    teacher: Option<&ObtainedTeacher>,
    req: &RunRequest,
) -> Result<Vec<RunReport>> {
    let cfg = Arc::new(cfg.clone());
    let jobs = plan(&cfg, layout, teacher, &req.methods, &req.seeds, req.force)?;
    if let Some(t) = teacher {
        t.save(&cfg, layout)?;
    }
    execute(&jobs, req)
}

/// Runs planned jobs over a thread pool (`req.threads`), writing each run's
/// CSV and manifest atomically. Finished runs are reused (with `req.trace`,
/// recomputed for the trace only and checked against the files). The first
/// error is returned after the other runs finish.
pub fn execute(jobs: &[Job], req: &RunRequest) -> Result<Vec<RunReport>> {
    if let (Some(shard), Some(root)) = (req.shard, &req.part_root) {
        record_part(jobs, shard, root)?;
    }
    let all: Vec<&Job> = jobs.iter().collect();
    let jobs: Vec<&Job> = match req.shard {
        Some(shard) => shard.select(all),
        None => all,
    };
    let todo: Vec<&&Job> = jobs
        .iter()
        .filter(|j| j.reuse.is_none() || req.trace.is_some())
        .collect();
    let episodes_todo: u64 = todo.iter().map(|j| j.cfg.file.learning.episodes).sum();
    let pb = if req.quiet {
        ProgressBar::hidden()
    } else {
        progress_bar(episodes_todo, "runs")
    };
    let done = std::sync::atomic::AtomicUsize::new(0);
    let n_todo = todo.len();
    pb.set_message(format!("0/{n_todo} runs"));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(req.threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::Other(format!("thread pool: {e}")))?;
    let trace_part = |i: usize| -> Option<PathBuf> {
        req.trace.as_ref().map(|p| {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("trace");
            p.with_file_name(format!(".{name}.part-{i}-{}", std::process::id()))
        })
    };
    // Longest work first (a work queue over the units, a run or a batch of
    // runs sharing one world, sorted by estimated cost), so no thread is
    // left with one long unit at the end; the results keep the plan's
    // order. Threads take whole batches.
    let units = batch::units(&jobs, req);
    let unit_cost = |u: &[usize]| -> f64 { u.iter().map(|&i| jobs[i].cost(req)).sum() };
    let mut order: Vec<usize> = (0..units.len()).collect();
    order.sort_by(|&a, &b| {
        unit_cost(&units[b])
            .total_cmp(&unit_cost(&units[a]))
            .then(a.cmp(&b))
    });
    let next = std::sync::atomic::AtomicUsize::new(0);
    let slots: Vec<std::sync::Mutex<Option<Result<RunReport>>>> =
        jobs.iter().map(|_| std::sync::Mutex::new(None)).collect();
    pool.scope(|scope| {
        for _ in 0..pool.current_num_threads() {
            scope.spawn(|_| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(&u) = order.get(k) else { break };
                let unit = &units[u];
                let results = match unit.as_slice() {
                    &[i] => vec![run_job(jobs[i], trace_part(i), &pb)],
                    batch => {
                        let js: Vec<&Job> = batch.iter().map(|&i| jobs[i]).collect();
                        batch::run(&js, &pb)
                    }
                };
                for (&i, r) in unit.iter().zip(results) {
                    let job = &jobs[i];
                    if job.reuse.is_none() || req.trace.is_some() {
                        let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                        pb.set_message(format!("{d}/{n_todo} runs"));
                    }
                    *slots[i].lock().expect("no poisoned slot") = Some(r);
                }
            });
        }
    });
    let results: Vec<Result<RunReport>> = slots
        .into_iter()
        .map(|s| {
            s.into_inner()
                .expect("no poisoned slot")
                .expect("every job ran")
        })
        .collect();
    pb.finish_and_clear();
    let mut reports = Vec::with_capacity(results.len());
    let mut first_err = None;
    for r in results {
        match r {
            Ok(r) => reports.push(r),
            Err(e) if first_err.is_none() => first_err = Some(e),
            Err(_) => {}
        }
    }
    if let Some(path) = &req.trace {
        let mut all = Vec::new();
        for i in 0..jobs.len() {
            let p = trace_part(i).expect("trace requested");
            if let Ok(b) = std::fs::read(&p) {
                all.extend_from_slice(&b);
            }
            let _ = std::fs::remove_file(&p);
        }
        if first_err.is_none() {
            atomic_write(path, &all)?;
        }
    }
    match first_err {
        Some(e) => Err(e),
        None => Ok(reports),
    }
}

/// Records the whole plan and this shard's runs in `root/parts/`.
fn record_part(jobs: &[Job], shard: Shard, root: &Path) -> Result<()> {
    let runs: Vec<part::PlannedRun<'_>> = jobs
        .iter()
        .enumerate()
        .map(|(k, j)| {
            let tree = j.layout.root.strip_prefix(root).unwrap_or(&j.layout.root);
            let tree = match tree.to_string_lossy().into_owned() {
                t if t.is_empty() => ".".to_string(),
                t => t,
            };
            part::PlannedRun {
                key: format!("{tree}/{}", j.cfg.name()),
                config_hash: j.cfg.hash(),
                config: &j.cfg.file,
                run: format!("{}/seed-{}", j.method, j.seed),
                run_hash: j.hash.clone(),
                manifest: j.manifest_path(),
                owned: shard.owns(k),
            }
        })
        .collect();
    part::record(root, shard, &runs)
}

fn run_job(job: &Job, trace: Option<PathBuf>, pb: &ProgressBar) -> Result<RunReport> {
    let cfg = &job.cfg;
    let env = cfg.name().to_string();
    let report = |computed, manifest| RunReport {
        env: env.clone(),
        method: job.method,
        seed: job.seed,
        computed,
        manifest,
    };
    if let (Some(old), None) = (&job.reuse, &trace) {
        return Ok(report(false, old.clone()));
    }
    let start = std::time::Instant::now();
    let mut trace_file = match &trace {
        Some(p) => Some(std::io::BufWriter::new(
            std::fs::File::create(p)
                .map_err(|e| Error::io(format!("creating {}", p.display()), e))?,
        )),
        None => None,
    };
    let episodes = cfg.file.learning.episodes;
    let out = run_student(
        cfg,
        job.method,
        job.seed,
        episodes,
        job.teaching(),
        trace_file.as_mut().map(|w| w as &mut dyn Write),
        |_| pb.inc(1),
    )?;
    if let Some(mut w) = trace_file {
        w.flush().map_err(|e| Error::io("writing the trace", e))?;
    }
    job.write(out, start.elapsed().as_secs_f64())
}

impl Job {
    /// What the run's method may read of its teacher.
    pub(crate) fn teaching(&self) -> Teaching {
        Teaching {
            knowledge: self.knowledge.clone(),
            mapped: self.mapped.clone(),
        }
    }

    /// Writes a computed run's CSVs and manifest (`wall_time_s`: the
    /// run's share of the time it took); for a finished run traced again,
    /// checks the recomputation against its files instead.
    pub(crate) fn write(&self, out: RunOutcome, wall_time_s: f64) -> Result<RunReport> {
        let job = self;
        let cfg = &job.cfg;
        let env = cfg.name().to_string();
        let report = |computed, manifest| RunReport {
            env: env.clone(),
            method: job.method,
            seed: job.seed,
            computed,
            manifest,
        };
        let episodes = cfg.file.learning.episodes;
        let csv = csv_text(&out.rows);
        let csv_sha256 = sha256_hex(csv.as_bytes());
        let eval_csv = out.eval.as_deref().map(eval_csv_text);
        let eval_csv_sha256 = eval_csv.as_deref().map(|t| sha256_hex(t.as_bytes()));
        if let Some(old) = &job.reuse {
            // Traced again only: the finished files stay as they are, and the
            // recomputation must agree with them.
            if old.csv_sha256 != csv_sha256 || old.eval_csv_sha256 != eval_csv_sha256 {
                return Err(Error::Other(format!(
                "recomputing {} seed {} for the trace gave a different CSV than the finished run: results are not reproducible",
                job.method, job.seed
            )));
            }
            return Ok(report(false, old.clone()));
        }
        let manifest = RunManifest {
            format: "cadent-run/1".into(),
            crate_version: env!("CARGO_PKG_VERSION").into(),
            env: env.clone(),
            method: job.method.name().to_string(),
            seed: job.seed,
            episodes,
            run_hash: job.hash.clone(),
            config_hash: cfg.hash(),
            teacher: job.teacher.clone(),
            csv_sha256,
            eval_csv_sha256,
            wall_time_s,
            diagnostics: out.diagnostics,
            config: cfg.file.clone(),
            external: None,
        };
        let layout = &job.layout;
        atomic_write(&layout.run_csv(&env, job.method, job.seed), csv.as_bytes())?;
        if let Some(e) = &eval_csv {
            atomic_write(
                &layout.run_eval_csv(&env, job.method, job.seed),
                e.as_bytes(),
            )?;
        }
        let json = serde_json::to_string_pretty(&manifest).expect("serializable");
        atomic_write(
            &layout.run_manifest(&env, job.method, job.seed),
            json.as_bytes(),
        )?;
        Ok(report(true, manifest))
    }
}
