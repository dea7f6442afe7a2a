//! The text of `summary.md`: the paper's claims beside the measurements,
//! flagged Q-tables, a section per environment (threshold, teacher,
//! warnings, the method and comparison tables, links to the figures) and the
//! definitions. A pure function of the summaries; writing it, with
//! `summary.json` and the figures, is [`crate::orchestrate::report`].

use super::stats::{Crossing, Interval, MeanSe};
use super::summary::{seeds_text, ClaimUnit, Comparison, EnvSummary, StatsConfig};
use crate::method::table::{self as methods, is_ablation};
use std::fmt::Write as _;

/// What became of an environment's automaton diagram, as `summary.md` links
/// it (the figure itself is drawn by [`crate::plot::dfa`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DfaStatus {
    /// `dfa.dot`, `dfa.svg` and `dfa.png` are in the figures.
    Rendered,
    /// Only `dfa.dot`, for this reason (its DOT could not be read back to draw it).
    DotOnly { reason: String },
}

fn num(x: f64) -> String {
    if x.abs() >= 1000.0 {
        group(x.round() as i64)
    } else {
        format!("{x:.2}")
    }
}

fn signed(x: f64) -> String {
    if x >= 0.0 {
        format!("+{}", num(x))
    } else {
        num(x)
    }
}

fn group(v: i64) -> String {
    let digits = v.unsigned_abs().to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    if v < 0 {
        format!("-{out}")
    } else {
        out
    }
}

fn pct(x: f64) -> String {
    format!("{:.0}%", x * 100.0)
}

fn mean_se(m: &MeanSe) -> String {
    format!("{} ± {}", num(m.mean), num(m.se))
}

fn interval(iv: &Option<Interval>, f: fn(f64) -> String) -> String {
    match iv {
        Some(iv) => format!("{} [{}, {}]", f(iv.estimate), f(iv.low), f(iv.high)),
        None => "—".to_string(),
    }
}

fn crossing(c: &Option<Crossing>) -> String {
    match c {
        Some(Crossing::Reached(x)) => group(*x as i64),
        Some(Crossing::Censored(x)) => format!("not reached (> {})", group(*x as i64)),
        None => "—".to_string(),
    }
}

/// A method's label in `e`: its legend label (which marks an external
/// method), else the method table's display name.
fn label(e: &EnvSummary, name: &str) -> String {
    e.method(name).map_or_else(
        || methods::display_name(name).to_string(),
        |m| m.display.clone(),
    )
}

/// What an external run's manifest cannot know (its Q-table).
const NOT_RECORDED: &str = "not recorded (external)";

const FIGURES: [(&str, &str); 7] = [
    ("reward_per_episode", "Reward per episode"),
    ("steps_per_episode", "Steps per episode"),
    ("reward_per_cumulative_steps", "Reward per cumulative steps"),
    ("ablation", "Ablation"),
    ("trust_per_episode", "Mean trust per episode"),
    ("trust_by_td_error", "Trust against TD error"),
    ("greedy_return", "Greedy return against training samples"),
];

/// The text of `summary.md`; `dfa` has one entry per summary (`None`
/// without a `dfa.dot` or without figures).
pub fn markdown(summaries: &[EnvSummary], dfa: &[Option<DfaStatus>], figures: bool) -> String {
    let mut s = String::new();
    let version = env!("CARGO_PKG_VERSION");
    let _ = writeln!(s, "# cadent results summary\n");
    let _ = writeln!(
        s,
        "Computed by cadent {version} from the run CSVs alone; `cadent plot DIR` recomputes this file, every `<env>/summary.json` and every figure. Definitions are at the end.\n"
    );
    claims_section(&mut s, summaries);
    strongest_section(&mut s, summaries);
    flagged_section(&mut s, summaries);
    if figures && summaries.len() >= 2 {
        let _ = writeln!(
            s,
            "## Figures across environments\n\nOne panel per environment, as in the paper's Figures 5–7 (ablations are in each environment's own figures):\n"
        );
        for (stem, title) in &FIGURES[..3] {
            let _ = writeln!(
                s,
                "[{title}](figures/{stem}.svg) ([PNG](figures/{stem}.png))\n"
            );
        }
    }
    let _ = writeln!(s, "## Environments\n");
    for (e, d) in summaries.iter().zip(dfa) {
        env_section(&mut s, e, d.as_ref(), figures);
    }
    definitions(&mut s, summaries.first().map(|e| &e.config));
    s
}

/// The claims of every environment in one table.
fn claims_section(s: &mut String, summaries: &[EnvSummary]) {
    let _ = writeln!(s, "## The paper's claims beside the measurements\n");
    let any_claims = summaries.iter().any(|e| !e.claims.is_empty());
    if !any_claims {
        let _ = writeln!(
            s,
            "No environment has `cadent` runs together with a baseline: no claim can be checked.\n"
        );
        return;
    }
    let _ = writeln!(
        s,
        "Measured value: the estimate on all seeds, then its 95% bootstrap interval over seeds. Verdict rule: *supported* when the interval excludes no effect and overlaps the claimed range (*larger than claimed* when it lies above it); *partly* when it excludes no effect but lies below the range; *inconclusive* when it includes no effect but reaches the range; *not supported* when it includes no effect and stays below the range; *contradicted* when it lies entirely on the wrong side of zero. Claims without a range need the interval above zero.\n"
    );
    let _ = writeln!(
        s,
        "| Environment | Claim | Method | vs | Claimed | Measured [95% CI] | Verdict | Notes |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for e in summaries {
        for c in &e.claims {
            let f: fn(f64) -> String = match c.unit {
                ClaimUnit::Share => pct,
                ClaimUnit::Return => signed,
            };
            let claimed = match c.claimed {
                Some((lo, hi)) => format!("{}–{}", pct(lo), pct(hi)),
                None => "> 0".to_string(),
            };
            let _ = writeln!(
                s,
                "| {} | \"{}\" ({}) | {} | {} | {} | {} | **{}** | {} |",
                e.env,
                c.claim,
                c.source,
                label(e, &c.method),
                label(e, &c.baseline),
                claimed,
                interval(&c.measured, f),
                c.verdict.text(),
                c.notes.join("; ")
            );
        }
    }
    let _ = writeln!(s);
}

/// The best transfer method against the strongest baseline, per environment.
fn strongest_section(s: &mut String, summaries: &[EnvSummary]) {
    if summaries.iter().all(|e| e.strongest_baseline.is_none()) {
        return;
    }
    let _ = writeln!(
        s,
        "## The best transfer method against the strongest baseline
"
    );
    let _ = writeln!(
        s,
        "Per environment, the baseline (`no_transfer`, `crm`, `ad`, `ad_blend`, `ad_potential`, `pd`) with the fewest steps to threshold against the transfer method (`cadent`, its extensions and the mapped methods) with the fewest: the comparison behind \"40–60% fewer samples than the strongest baseline\". Ratio < 1: fewer samples; ≤ / ≥ mark a bound (the baseline / the method never reached the threshold on the full data); 95% bootstrap intervals over seeds.\n"
    );
    let _ = writeln!(
        s,
        "| Environment | Best transfer method | Strongest baseline | Steps to thr. (method / baseline) | Sample-efficiency ratio | Fewer samples | Jumpstart | Asymptotic gain |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for e in summaries {
        let Some(b) = &e.strongest_baseline else {
            let _ = writeln!(s, "| {} | — | — | — | — | — | — | — |", e.env);
            continue;
        };
        let c = &b.comparison;
        let steps = |name: &str| crossing(&e.method(name).and_then(|m| m.steps_to_threshold));
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} / {} | {} | {} | {} | {} |",
            e.env,
            methods::display_name(&b.best_transfer),
            methods::display_name(&b.strongest_baseline),
            steps(&b.best_transfer),
            steps(&b.strongest_baseline),
            ratio_text(c),
            interval(&c.fewer_samples, pct),
            interval(&c.jumpstart, signed),
            interval(&c.asymptotic_gain, signed),
        );
    }
    let _ = writeln!(s);
}

/// A sample-efficiency ratio with its bound marker.
fn ratio_text(c: &Comparison) -> String {
    match (
        &c.sample_efficiency_ratio,
        c.method_censored,
        c.baseline_censored,
    ) {
        (Some(_), true, false) => format!("≥ {}", interval(&c.sample_efficiency_ratio, num)),
        (Some(_), false, true) => format!("≤ {}", interval(&c.sample_efficiency_ratio, num)),
        _ => interval(&c.sample_efficiency_ratio, num),
    }
}

/// Q-tables out of range, up front: they must not go unnoticed.
fn flagged_section(s: &mut String, summaries: &[EnvSummary]) {
    let flagged: Vec<(&str, &str, &[u64], usize)> = summaries
        .iter()
        .flat_map(|e| {
            e.methods
                .iter()
                .filter(|m| !m.q_out_of_range_seeds.is_empty())
                .map(move |m| {
                    (
                        e.env.as_str(),
                        m.method.as_str(),
                        m.q_out_of_range_seeds.as_slice(),
                        m.seeds.len(),
                    )
                })
        })
        .collect();
    if flagged.is_empty() {
        return;
    }
    let _ = writeln!(s, "## ⚠ Q-tables out of range\n");
    let _ = writeln!(
        s,
        "These runs' Q-tables left the range the rewards allow (manifest `q_out_of_range`). They are kept in every statistic, drawn dashed, and marked in the legends.\n"
    );
    for (env, method, seeds, n) in flagged {
        let _ = writeln!(
            s,
            "- {env} / {method}: {}/{n} seeds (seed {})",
            seeds.len(),
            seeds_text(seeds)
        );
    }
    let _ = writeln!(s);
}

/// One environment: its header line, warnings, tables and figure links.
fn env_section(s: &mut String, e: &EnvSummary, dfa: Option<&DfaStatus>, figures: bool) {
    let _ = writeln!(s, "### {}\n", e.env);
    let t = &e.threshold;
    let _ = writeln!(
        s,
        "Smoothing window: {} episodes. Threshold ({}%): {}. Teacher: {}.\n",
        e.smoothing_window,
        (t.fraction * 100.0).round(),
        threshold_text(e),
        teacher_text(e)
    );
    for w in &e.warnings {
        let _ = writeln!(s, "- **Warning:** {w}");
    }
    if !e.warnings.is_empty() {
        let _ = writeln!(s);
    }
    methods_table(s, e);
    gate_table(s, e);
    greedy_table(s, e);
    comparisons_table(s, e);
    if figures {
        figure_links(s, e, dfa);
    }
}

/// How the threshold was set, or why it is undefined.
fn threshold_text(e: &EnvSummary) -> String {
    let t = &e.threshold;
    match t.value {
        Some(v) => format!(
            "{} = L + {}·(H − L) with L = {}, the worst initial return ({}), and H = {}, the best final return ({})",
            num(v),
            t.fraction,
            num(t.low),
            label(e, &t.low_method),
            num(t.high),
            label(e, &t.high_method)
        ),
        None => format!(
            "undefined: no method's final return ({}, {}) is above the worst initial return ({}, {})",
            num(t.high),
            label(e, &t.high_method),
            num(t.low),
            label(e, &t.low_method)
        ),
    }
}

/// What `teacher.json` says, in words.
fn teacher_text(e: &EnvSummary) -> String {
    let Some(t) = &e.teacher else {
        return "no `teacher.json` in the results".to_string();
    };
    let mut parts = Vec::new();
    if let Some(g) = t.greedy_success {
        parts.push(format!("greedy success {}", pct(g)));
    }
    if let Some(x) = t.target_success {
        parts.push(format!("target {}", pct(x)));
    }
    match t.solved {
        Some(true) => parts.push("solved".into()),
        Some(false) => parts.push("**not solved**".into()),
        None => {}
    }
    if let Some(n) = t.episodes_trained {
        parts.push(format!("{} training episodes", group(n as i64)));
    }
    if parts.is_empty() {
        "present".to_string()
    } else {
        parts.join(", ")
    }
}

/// The table of methods: one row each.
fn methods_table(s: &mut String, e: &EnvSummary) {
    let _ = writeln!(
        s,
        "| Method | Seeds | Episodes | Initial return | Final return | IQM final | Final steps/episode | Final success | Episodes to thr. | Steps to thr. | Seeds reaching thr. | Q out of range |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for m in &e.methods {
        let reached = m
            .seed_steps_to_threshold
            .iter()
            .filter(|c| !c.is_censored())
            .count();
        let external = e.external.contains_key(&m.method);
        let oor = if external {
            NOT_RECORDED.to_string()
        } else if m.q_out_of_range_seeds.is_empty() {
            if m.seeds_without_manifest.len() == m.seeds.len() {
                "unknown (no manifests)".to_string()
            } else {
                "none".to_string()
            }
        } else {
            format!(
                "**{}/{} (seed {})**",
                m.q_out_of_range_seeds.len(),
                m.seeds.len(),
                seeds_text(&m.q_out_of_range_seeds)
            )
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            m.display,
            m.seeds.len(),
            m.episodes,
            mean_se(&m.initial_return),
            mean_se(&m.final_return),
            num(m.final_return_iqm),
            mean_se(&m.final_steps),
            pct(m.final_success.mean),
            m.episodes_to_threshold
                .map_or("not reached".to_string(), |x| x.to_string()),
            crossing(&m.steps_to_threshold),
            if e.threshold.value.is_some() {
                format!("{reached}/{}", m.seeds.len())
            } else {
                "—".to_string()
            },
            oor
        );
    }
    let _ = writeln!(s);
    for (name, recorder) in &e.external {
        let _ = writeln!(
            s,
            "*{}*: an **external** method, recorded with {recorder} (its manifests are marked `external`): not run by cadent's learner, so its Q-table diagnostics are not known.\n",
            label(e, name)
        );
    }
}

/// The Q-table and trust-gate diagnostics per method (docs/METHODS.md §8).
fn gate_table(s: &mut String, e: &EnvSummary) {
    let _ = writeln!(
        s,
        "| Method | Mean return, all episodes | Largest \\|Q\\| | Q range the rewards allow | Updates with ω < 0.5 | Blocked TD share | ω at reward updates (updates per seed) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    let opt = |x: Option<&MeanSe>| {
        x.map_or("—".to_string(), |m| {
            format!("{:.3} ± {:.3}", m.mean, m.se)
        })
    };
    for m in &e.methods {
        let gate = m.gate.as_ref();
        let reward_trust = match gate {
            Some(g) => match &g.reward_update_trust {
                Some(t) => format!(
                    "{} ({})",
                    if t.mean < 1e-3 {
                        format!("{:.1e} ± {:.1e}", t.mean, t.se)
                    } else {
                        format!("{:.3} ± {:.3}", t.mean, t.se)
                    },
                    num(g.reward_updates.mean)
                ),
                None => "no reward updates".to_string(),
            },
            None => "—".to_string(),
        };
        let external = e.external.contains_key(&m.method);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} |",
            m.display,
            mean_se(&m.mean_return),
            if external {
                NOT_RECORDED.to_string()
            } else {
                m.q_max_abs.map_or("unknown".to_string(), num)
            },
            if external {
                NOT_RECORDED.to_string()
            } else {
                m.q_allowed.map_or("unknown".to_string(), |(lo, hi)| {
                    format!("[{}, {}]", num(lo), num(hi))
                })
            },
            opt(m.teacher_dominated_share.as_ref()),
            opt(gate.map(|g| &g.blocked_td_share)),
            reward_trust,
        );
    }
    let _ = writeln!(s);
}

/// The greedy evaluations per method (runs with `learning.eval_every`).
fn greedy_table(s: &mut String, e: &EnvSummary) {
    if e.methods.iter().all(|m| m.greedy.is_none()) {
        return;
    }
    let reference = methods::role_name(methods::Role::Reference);
    let _ = writeln!(
        s,
        "Greedy evaluations (ε = 0, no updates, their own episode starts; not training samples). Jumpstart: greedy return before any training minus `{reference}`'s, 95% interval.\n"
    );
    let _ = writeln!(
        s,
        "| Method | Greedy return before training | Jumpstart vs {} | Greedy return, last evaluation | Greedy success, last evaluation | Evaluations |",
        methods::display_name(reference)
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for m in &e.methods {
        let Some(g) = &m.greedy else { continue };
        let last = g.return_mean.len() - 1;
        let js = if m.method == reference {
            "—".to_string()
        } else {
            e.comparison(&m.method, reference)
                .filter(|c| c.jumpstart_greedy)
                .map_or("—".to_string(), |c| interval(&c.jumpstart, signed))
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} ± {} | {} | {} × {} seeds |",
            m.display,
            g.initial_return.as_ref().map_or("—".to_string(), mean_se),
            js,
            num(g.return_mean[last]),
            num(g.return_se[last]),
            pct(g.success_mean[last]),
            g.episodes.len(),
            g.seeds
        );
    }
    let _ = writeln!(s);
}

/// The table of comparisons (none without a reference or proposed method).
fn comparisons_table(s: &mut String, e: &EnvSummary) {
    if e.comparisons.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "| Method vs baseline | Sample-efficiency ratio | Fewer samples | Censored resamples (method / baseline / both) | Steps/episode reduction | Jumpstart | Asymptotic gain |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for c in &e.comparisons {
        let ratio = match (c.method_censored, c.baseline_censored) {
            _ if c.sample_efficiency_ratio.is_none() => ratio_text(c),
            (true, false) => format!("{} (method never reached)", ratio_text(c)),
            (false, true) => format!("{} (baseline never reached)", ratio_text(c)),
            _ => ratio_text(c),
        };
        let _ = writeln!(
            s,
            "| {} vs {} | {} | {} | {} / {} / {} of {} | {} | {} | {} |",
            label(e, &c.method),
            label(e, &c.baseline),
            ratio,
            interval(&c.fewer_samples, pct),
            c.resamples_method_censored,
            c.resamples_baseline_censored,
            c.resamples_both_censored,
            c.resamples,
            interval(&c.steps_per_episode_reduction, pct),
            interval(&c.jumpstart, signed),
            interval(&c.asymptotic_gain, signed),
        );
    }
    let _ = writeln!(s);
}

/// Links to the environment's figures that exist, and to its automaton.
fn figure_links(s: &mut String, e: &EnvSummary, dfa: Option<&DfaStatus>) {
    let _ = writeln!(s, "Figures (SVG and PNG in `{}/figures/`):", e.env);
    for (stem, title) in FIGURES {
        let exists = match stem {
            "ablation" => e.methods.iter().any(|m| is_ablation(&m.method)),
            "trust_per_episode" => e
                .methods
                .iter()
                .any(|m| m.curves.trust_smoothed_mean.is_some()),
            "trust_by_td_error" => e.methods.iter().any(|m| m.gate.is_some()),
            _ => true,
        };
        if exists {
            let _ = writeln!(
                s,
                "[{title}]({env}/figures/{stem}.svg) ([PNG]({env}/figures/{stem}.png))",
                env = e.env
            );
            let _ = writeln!(s);
        }
    }
    match dfa {
        Some(DfaStatus::Rendered) => {
            let _ = writeln!(
                s,
                "DFA: [SVG]({env}/figures/dfa.svg), [PNG]({env}/figures/dfa.png), [DOT]({env}/figures/dfa.dot)\n",
                env = e.env
            );
        }
        Some(DfaStatus::DotOnly { reason }) => {
            let _ = writeln!(
                s,
                "DFA: [DOT]({env}/figures/dfa.dot) only. {reason}.\n",
                env = e.env
            );
        }
        None => {
            let _ = writeln!(s, "DFA: no `dfa.dot` in the results.\n");
        }
    }
}

fn definitions(s: &mut String, cfg: Option<&StatsConfig>) {
    let d = StatsConfig::default();
    let c = cfg.unwrap_or(&d);
    let _ = writeln!(s, "## Definitions\n");
    let lines = [
        "**Return**: the environment's own (extrinsic) return of an episode; intrinsic terms are never included.".to_string(),
        "**Mean ± SE**: mean over seeds, and sample standard deviation (n − 1) over √n; 0 for a single seed.".to_string(),
        format!(
            "**Smoothing**: trailing moving average of each seed's curve over max(1, ⌊{}·n⌋) episodes (n = most episodes of any method in the environment); the window is in every figure subtitle.",
            c.smoothing_fraction
        ),
        format!(
            "**Initial / final performance**: mean raw return over the first / last max(1, ⌊{}·n⌋) episodes of a seed, then mean ± SE over seeds; **IQM**: mean of the seeds' final returns after dropping ⌊n/4⌋ from each end.",
            c.segment_fraction
        ),
        format!(
            "**Threshold**: T = L + {}·(H − L), where L is the worst initial and H the best final performance over all methods of the environment; a normalized scale, so returns may be negative.",
            c.threshold_fraction
        ),
        "**Steps to threshold**: first cumulative environment step at which the mean over seeds of the smoothed return (value of the last finished episode) reaches T, on the steps every seed has run; a curve that never does is censored at its end. **Episodes to threshold**: first episode at which the mean smoothed return reaches T (Taylor & Stone's time to threshold).".to_string(),
        "**Sample-efficiency ratio** of M vs B: steps_to_threshold(M) / steps_to_threshold(B); below 1 means M needs fewer samples; **fewer samples** = 1 − ratio. A censored curve counts at its total steps (the ratio is then a bound); resamples where both are censored have no ratio.".to_string(),
        "**Steps/episode reduction**: 1 − final steps per episode of M / of B. **Jumpstart**: initial(M) − initial(B), of the greedy return before any training when both were evaluated greedily (`learning.eval_every`; the training return cannot show a jumpstart while ε ≈ 1), else of the initial training segment. **Asymptotic gain**: final(M) − final(B).".to_string(),
        format!(
            "**Intervals**: {:.0}% percentile bootstrap over seeds: the seeds of M and of B are resampled with replacement ({} resamples, ChaCha8 seeded with {} XOR FNV-1a(\"env/M/B\")), all curves and statistics recomputed per resample. With few seeds (the paper uses 5) a percentile interval is narrower than the true uncertainty: read it as a lower bound on the spread.",
            c.confidence_level * 100.0,
            c.bootstrap_resamples,
            c.bootstrap_seed
        ),
        "**Q out of range**: the run's manifest says its Q-table left the range the rewards allow; such runs are kept (dropping them would flatter the method), listed above, and drawn dashed.".to_string(),
    ];
    for l in lines {
        let _ = writeln!(s, "- {l}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_formats() {
        assert_eq!(group(1234567), "1,234,567");
        assert_eq!(group(-1000), "-1,000");
        assert_eq!(group(999), "999");
        assert_eq!(num(12.345), "12.35");
        assert_eq!(num(123456.4), "123,456");
        assert_eq!(pct(0.456), "46%");
        assert_eq!(signed(1.5), "+1.50");
    }
}
