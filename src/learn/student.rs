//! One student run: (environment, method, seed) on the target variant.

use crate::config::EnvConfig;
use crate::env::Variant;
use crate::error::{Error, Result};
use crate::learn::episode::{
    derive_seed, greedy_episode, learn_episode, streams, EpisodeStats, Epsilon,
};
use crate::learn::knowledge::TeacherKnowledge;
use crate::learn::mapped::MappedTeacher;
use crate::learn::telemetry::{GateSums, GateTelemetry};
use crate::learn::update::{Hyper, Learner, Transition, UpdateInfo};
use crate::method::{AutomatonTerm, Method, Tactics};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::sync::Arc;

/// One row of a run's CSV.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRow {
    pub episode: u64,
    /// Extrinsic return.
    #[serde(rename = "return")]
    pub ret: f64,
    pub steps: u64,
    pub cumulative_steps: u64,
    /// 1 if the final DFA state is accepting.
    pub success: u8,
    pub final_dfa_state: String,
    /// Sum of the teacher-guidance terms received (before gating).
    pub intrinsic_return: f64,
    /// Mean trust ω over the episode's updates (gated methods only).
    pub mean_trust: Option<f64>,
}

/// CSV header of a run file.
pub const CSV_HEADER: &str =
    "episode,return,steps,cumulative_steps,success,final_dfa_state,intrinsic_return,mean_trust";

impl EpisodeRow {
    /// The CSV fields, in [`CSV_HEADER`]'s order. Floats use the shortest
    /// exact representation.
    pub fn fields(&self) -> [String; 8] {
        [
            self.episode.to_string(),
            self.ret.to_string(),
            self.steps.to_string(),
            self.cumulative_steps.to_string(),
            self.success.to_string(),
            self.final_dfa_state.clone(),
            self.intrinsic_return.to_string(),
            self.mean_trust.map(|t| t.to_string()).unwrap_or_default(),
        ]
    }
}

/// Diagnostics of a whole run (written to its manifest).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunDiagnostics {
    pub updates: u64,
    /// Largest |Q| in the final table.
    pub q_max_abs: f64,
    pub q_min: f64,
    pub q_max: f64,
    /// The range a correct learner's Q-values can reach given the rewards
    /// (and, for shaped methods, the intrinsic terms), see [`q_allowed_range`].
    pub q_allowed: (f64, f64),
    /// The final table left `q_allowed`: its curves must not be trusted.
    pub q_out_of_range: bool,
    /// Share of updates with ω < 0.5 (gated methods; 0 otherwise).
    pub teacher_dominated_share: f64,
    /// Mean ω over all updates (gated methods).
    pub mean_trust: Option<f64>,
    /// First episode whose final DFA state was accepting.
    pub first_success_episode: Option<u64>,
    /// Cumulative environment steps at the end of that episode.
    pub first_success_steps: Option<u64>,
    /// Success rate over the last 10% of episodes.
    pub final_success_rate: f64,
    /// Mean extrinsic return over the last 10% of episodes.
    pub final_mean_return: f64,
    /// The trust gate's telemetry (gated methods; absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gate: Option<GateTelemetry>,
    /// Counterfactual updates made besides the real ones (CRM; absent when none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub counterfactual_updates: u64,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// One greedy evaluation of a student (`learning.eval_every`): a row of
/// the run's `seed-<n>.eval.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalRow {
    /// Training episodes completed before this evaluation.
    pub episode: u64,
    /// Training steps taken before it (the samples the student had).
    pub cumulative_steps: u64,
    /// Mean extrinsic return of the greedy episodes.
    #[serde(rename = "return")]
    pub ret: f64,
    /// Share of greedy episodes whose final automaton state is accepting.
    pub success_rate: f64,
    /// Mean steps of the greedy episodes.
    pub steps: f64,
}

/// CSV header of a run's evaluation file.
pub const EVAL_CSV_HEADER: &str = "episode,cumulative_steps,return,success_rate,steps";

/// The whole evaluation CSV text of a run.
pub fn eval_csv_text(rows: &[EvalRow]) -> String {
    let mut s = String::with_capacity(rows.len() * 40 + 60);
    s.push_str(EVAL_CSV_HEADER);
    s.push('\n');
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{}\n",
            r.episode, r.cumulative_steps, r.ret, r.success_rate, r.steps
        ));
    }
    s
}

/// What a student may read of its teacher: the distilled knowledge
/// (`Q_AD`, `π_T(a|q)`, `Φ(q)`) and the Q-table through the mapping.
#[derive(Clone, Debug, Default)]
pub struct Teaching {
    pub knowledge: Option<Arc<TeacherKnowledge>>,
    pub mapped: Option<Arc<MappedTeacher>>,
}

/// Result of one run.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    pub rows: Vec<EpisodeRow>,
    pub diagnostics: RunDiagnostics,
    /// The greedy evaluations (`learning.eval_every > 0`).
    pub eval: Option<Vec<EvalRow>>,
}

/// One line of `--trace` (one per Q update), enough to check Algorithm 1 line by line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TraceRecord {
    pub method: Method,
    pub seed: u64,
    pub episode: u64,
    pub t: u64,
    pub s: usize,
    pub q: usize,
    pub a: usize,
    pub r: f64,
    pub s_next: usize,
    pub q_next: usize,
    pub terminated: bool,
    pub td_error: f64,
    pub max_next_q: f64,
    /// After this update's tracker step (`null` for methods without a gate).
    pub volatility: Option<f64>,
    /// The ω this update used (1 for methods without a gate).
    pub trust: f64,
    pub r_ad: f64,
    pub g_pd: f64,
    /// `ad_blend` weight `w0·ρ^n` (`null` otherwise).
    pub blend_w: Option<f64>,
    pub delta_q: f64,
    pub q_before: f64,
    pub q_after: f64,
    /// χ(s) (mapped methods).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chi: Option<u32>,
    /// `q_reuse`: `β·Q_T(χ(s), q, a)`, the value the entry started at.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior: Option<f64>,
    /// `policy_reuse`: the action was the teacher's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reused: Option<bool>,
    /// Potential methods: `Φ(s, q)` and `Φ(s', q')` as the shaping used them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phi: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phi_next: Option<f64>,
    /// `potential_gated`, `shaping_gated`: `U(s, q)` after this update's step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teacher_residual: Option<f64>,
    /// `potential_gated`: `ω_T(s', q')` after this update (0 after a terminating step).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trust_next: Option<f64>,
    /// Mapped policy methods: `π_T(a | χ(s), q)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pi_t: Option<f64>,
    /// A counterfactual update (CRM).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub counterfactual: bool,
}

impl TraceRecord {
    pub fn new(
        method: Method,
        seed: u64,
        episode: u64,
        t: u64,
        tr: &Transition,
        u: &UpdateInfo,
    ) -> Self {
        TraceRecord {
            method,
            seed,
            episode,
            t,
            s: tr.s,
            q: tr.q,
            a: tr.a,
            r: tr.r,
            s_next: tr.s_next,
            q_next: tr.q_next,
            terminated: tr.terminated,
            td_error: u.td_error,
            max_next_q: u.max_next_q,
            volatility: u.volatility,
            trust: u.trust,
            r_ad: u.r_ad,
            g_pd: u.g_pd,
            blend_w: u.blend_w,
            delta_q: u.delta_q,
            q_before: u.q_before,
            q_after: u.q_after,
            chi: u.chi,
            prior: u.prior,
            reused: u.reused,
            phi: u.phi,
            phi_next: u.phi_next,
            teacher_residual: u.teacher_residual,
            trust_next: u.trust_next,
            pi_t: u.pi_t,
            counterfactual: u.counterfactual,
        }
    }
}

/// The Q range the rewards allow: extrinsic bounds of the environment
/// (extended to `min(step,0)/(1−γ)` since truncation bootstraps), widened by
/// the largest total intrinsic term the method can add (λ_AD·Σ|Q_AD| over
/// automaton transitions, |λ_PD|/(1−γ) for the policy term; the bounded-update
/// proposition of the paper).
pub fn q_allowed_range(
    cfg: &EnvConfig,
    method: Method,
    teacher: Option<&TeacherKnowledge>,
    mapped: Option<&MappedTeacher>,
    lo: f64,
    hi: f64,
) -> (f64, f64) {
    let f = &cfg.file;
    let g = f.learning.gamma;
    let step_min = f.rewards.step.min(0.0) + f.rewards.failure.min(0.0);
    let mut lo = lo.min(step_min / (1.0 - g));
    let mut hi = hi;
    let sum_ad: f64 = teacher
        .map(|t| t.q_ad.iter().flatten().map(|v| v.abs()).sum())
        .unwrap_or(0.0);
    let max_ad: f64 = teacher
        .map(|t| t.q_ad.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs())))
        .unwrap_or(0.0);
    let x = f.transfer.for_method(method);
    let info = method.info();
    let widen = match info.automaton {
        AutomatonTerm::None => 0.0,
        AutomatonTerm::Reward => x.lambda_ad.abs() * sum_ad,
        AutomatonTerm::Blend => max_ad,
        // Shaping moves the fixed point by −λ_AD·Φ(q) (Ng et al. 1999).
        AutomatonTerm::Potential => {
            x.lambda_ad.abs()
                * teacher
                    .map(|t| {
                        t.potential
                            .iter()
                            .flatten()
                            .fold(0.0f64, |m, v| m.max(v.abs()))
                    })
                    .unwrap_or(0.0)
        }
    } + if info.policy {
        x.lambda_pd.abs() / (1.0 - g)
    } else {
        0.0
    } + match (info.tactics, mapped) {
        // The reused values start the table at β·Q_T(χ(s),q,a).
        (Tactics::ValuePrior, Some(m)) => x.beta.abs() * m.max_abs_value(),
        // Shaping moves the fixed point by −λ_Φ·Φ(s,q).
        (Tactics::Potential, Some(m)) => x.lambda_phi.abs() * m.max_abs_potential(),
        _ => 0.0,
    };
    lo -= widen;
    hi += widen;
    let tol = 1e-6 * (1.0 + lo.abs().max(hi.abs()));
    (lo - tol, hi + tol)
}

/// Runs `method` with `seed` for `episodes` episodes on the target variant.
/// `trace` receives one JSON line per update; `progress(episode)` is called
/// after each episode. With `learning.eval_every = k > 0`, the greedy
/// student is evaluated before episode 0 and after every `k` episodes
/// ([`evaluate_greedy`]): on its own environment and generators, so the
/// training episodes and their CSV are the same with or without it.
pub fn run_student(
    cfg: &EnvConfig,
    method: Method,
    seed: u64,
    episodes: u64,
    teaching: Teaching,
    trace: Option<&mut dyn Write>,
    mut progress: impl FnMut(u64),
) -> Result<RunOutcome> {
    let Teaching {
        knowledge: teacher,
        mapped,
    } = teaching;
    let info = method.info();
    if (info.automaton != AutomatonTerm::None || info.policy && info.tactics == Tactics::None)
        && teacher.is_none()
    {
        return Err(Error::Other(format!("method {method} needs a teacher")));
    }
    if info.uses_mapping() && mapped.is_none() {
        return Err(Error::Other(format!(
            "method {method} needs the teacher's Q-table through the inter-task mapping"
        )));
    }
    let f = &cfg.file;
    let mut env = cfg.build(Variant::Target)?;
    let spec = env.spec().clone();
    let hp = Hyper::new(&f.learning, &f.transfer.for_method(method));
    let (lo, hi) = spec.return_bounds;
    let q_allowed = q_allowed_range(cfg, method, teacher.as_deref(), mapped.as_deref(), lo, hi);
    let mut learner = Learner::with_mapped(
        method,
        hp,
        spec.n_states,
        cfg.dfa.n_states(),
        spec.n_actions(),
        teacher,
        mapped,
    );
    if info.counterfactual || f.learning.counterfactual {
        learner.set_counterfactual(Some(f.rewards));
    }
    let eps = Epsilon {
        start: f.learning.epsilon_start,
        end: f.learning.epsilon_end,
        decay: f.learning.epsilon_decay_episodes,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, streams::AGENT, 0));
    let mut tracer = Tracer {
        out: trace,
        error: None,
    };
    let mut log = RunLog::new(method, episodes);
    let mut gate = method
        .is_gated()
        .then(|| GateSums::new(f.rewards.subgoal.abs(), method.info().td_gated));
    let every = f.learning.eval_every;
    let mut eval = (every > 0).then(|| Evaluator::new(cfg, seed));
    for ep in 0..episodes {
        if let Some(e) = &mut eval {
            if ep.is_multiple_of(every) {
                e.evaluate(cfg, &learner.q, ep, log.cumulative)?;
            }
        }
        learner.begin_episode(ep);
        let st = learn_episode(
            &mut *env,
            &cfg.dfa,
            &mut learner,
            eps.at(ep),
            derive_seed(seed, streams::ENV, ep),
            &mut rng,
            |t, tr, u| {
                tracer.record(|| TraceRecord::new(method, seed, ep, t, tr, u));
                if let (Some(g), false) = (&mut gate, u.counterfactual) {
                    g.add(tr.r, u.td_error, u.trust);
                }
            },
        )?;
        if let Some(e) = tracer.error.take() {
            return Err(Error::io("writing the trace", e));
        }
        log.episode(ep, &st, cfg.dfa.state_name(st.final_q));
        progress(ep);
    }
    if let Some(e) = &mut eval {
        if episodes.is_multiple_of(every) {
            e.evaluate(cfg, &learner.q, episodes, log.cumulative)?;
        }
    }
    let mut out = log.finish(&learner, q_allowed, gate.map(|g| g.finish()));
    out.eval = eval.map(|e| e.rows);
    Ok(out)
}

/// Greedy evaluations of one run: its own environment, its own episode
/// starts (`derive_seed(seed, streams::STUDENT_EVAL, i)`, the same set at
/// every evaluation) and its own tie-breaking generator, so evaluating
/// never changes what the training episodes see.
struct Evaluator {
    env: Box<dyn crate::env::Env>,
    seed: u64,
    rows: Vec<EvalRow>,
}

impl Evaluator {
    fn new(cfg: &EnvConfig, seed: u64) -> Self {
        Evaluator {
            env: cfg
                .build(Variant::Target)
                .expect("the target variant was built for the run"),
            seed,
            rows: Vec::new(),
        }
    }

    fn evaluate(
        &mut self,
        cfg: &EnvConfig,
        q: &crate::learn::QTable,
        episode: u64,
        steps: u64,
    ) -> Result<()> {
        let n = cfg.file.learning.eval_episodes;
        let k = self.rows.len() as u64;
        let st = evaluate_greedy(&mut *self.env, cfg, q, self.seed, k, n)?;
        self.rows.push(EvalRow {
            episode,
            cumulative_steps: steps,
            ..st
        });
        Ok(())
    }
}

/// `n` greedy episodes (ε = 0, no updates) of `q` on `env`: the mean
/// return, success rate and steps. Episode `i` starts from
/// `derive_seed(seed, STUDENT_EVAL, i)`; ties are broken by a generator of
/// its own per evaluation `k`.
pub fn evaluate_greedy(
    env: &mut dyn crate::env::Env,
    cfg: &EnvConfig,
    q: &crate::learn::QTable,
    seed: u64,
    k: u64,
    n: u64,
) -> Result<EvalRow> {
    let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, streams::STUDENT_EVAL_TIES, k));
    let (mut ret, mut succ, mut steps) = (0.0, 0u64, 0u64);
    for i in 0..n {
        let st = greedy_episode(
            env,
            &cfg.dfa,
            q,
            derive_seed(seed, streams::STUDENT_EVAL, i),
            &mut rng,
            |_, _, _, _| {},
        )?;
        ret += st.ret;
        succ += st.success as u64;
        steps += st.steps;
    }
    let n = n.max(1) as f64;
    Ok(EvalRow {
        episode: 0,
        cumulative_steps: 0,
        ret: ret / n,
        success_rate: succ as f64 / n,
        steps: steps as f64 / n,
    })
}

/// Writes trace records as JSON lines, keeping the first write error.
struct Tracer<'a> {
    out: Option<&'a mut dyn Write>,
    error: Option<std::io::Error>,
}

impl Tracer<'_> {
    /// Writes the record `rec()` builds (built only when tracing).
    #[inline]
    fn record(&mut self, rec: impl FnOnce() -> TraceRecord) {
        let (Some(w), None) = (self.out.as_deref_mut(), &self.error) else {
            return;
        };
        let r = serde_json::to_writer(&mut *w, &rec())
            .map_err(std::io::Error::other)
            .and_then(|_| w.write_all(b"\n"));
        if let Err(e) = r {
            self.error = Some(e);
        }
    }
}

/// The rows and running totals of one run.
struct RunLog {
    method: Method,
    rows: Vec<EpisodeRow>,
    cumulative: u64,
    updates: u64,
    /// Updates with ω < 0.5.
    low_trust: u64,
    trust_sum: f64,
    /// (episode, cumulative steps) of the first success.
    first_success: Option<(u64, u64)>,
    counterfactual_updates: u64,
}

impl RunLog {
    fn new(method: Method, episodes: u64) -> Self {
        RunLog {
            method,
            rows: Vec::with_capacity(episodes as usize),
            cumulative: 0,
            updates: 0,
            low_trust: 0,
            trust_sum: 0.0,
            first_success: None,
            counterfactual_updates: 0,
        }
    }

    fn episode(&mut self, ep: u64, st: &EpisodeStats, final_state: &str) {
        self.cumulative += st.steps;
        self.updates += st.steps;
        self.low_trust += st.low_trust;
        self.trust_sum += st.trust_sum;
        self.counterfactual_updates += st.counterfactual_updates;
        if st.success && self.first_success.is_none() {
            self.first_success = Some((ep, self.cumulative));
        }
        self.rows.push(EpisodeRow {
            episode: ep,
            ret: st.ret,
            steps: st.steps,
            cumulative_steps: self.cumulative,
            success: st.success as u8,
            final_dfa_state: final_state.to_string(),
            intrinsic_return: st.intrinsic,
            mean_trust: self.method.is_gated().then(|| st.mean_trust()),
        });
    }

    fn finish(
        self,
        learner: &Learner,
        q_allowed: (f64, f64),
        gate: Option<GateTelemetry>,
    ) -> RunOutcome {
        let rows = self.rows;
        let (q_min, q_max) = learner.q.min_max();
        let tail = (rows.len() / 10).max(1);
        let last = &rows[rows.len() - tail..];
        let final_success_rate = last.iter().map(|r| r.success as f64).sum::<f64>() / tail as f64;
        let final_mean_return = last.iter().map(|r| r.ret).sum::<f64>() / tail as f64;
        let gated = self.method.is_gated() && self.updates > 0;
        let diagnostics = RunDiagnostics {
            updates: self.updates,
            q_max_abs: learner.q.max_abs(),
            q_min,
            q_max,
            q_allowed,
            q_out_of_range: q_min < q_allowed.0 || q_max > q_allowed.1,
            teacher_dominated_share: if gated {
                self.low_trust as f64 / self.updates as f64
            } else {
                0.0
            },
            mean_trust: gated.then(|| self.trust_sum / self.updates as f64),
            first_success_episode: self.first_success.map(|x| x.0),
            first_success_steps: self.first_success.map(|x| x.1),
            final_success_rate,
            final_mean_return,
            gate,
            counterfactual_updates: self.counterfactual_updates,
        };
        RunOutcome {
            rows,
            diagnostics,
            eval: None,
        }
    }
}

/// The whole CSV text of a run.
///
/// Written by the `csv` crate, so a field holding a comma, a quote or a line
/// break (a DFA state's name) is quoted and reads back as it was; every
/// other field is written as is.
pub fn csv_text(rows: &[EpisodeRow]) -> String {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::with_capacity(rows.len() * 48 + 100));
    let io = "writing CSV text to memory cannot fail";
    w.write_record(CSV_HEADER.split(',')).expect(io);
    for r in rows {
        w.write_record(r.fields()).expect(io);
    }
    String::from_utf8(w.into_inner().expect(io)).expect("UTF-8 fields")
}
