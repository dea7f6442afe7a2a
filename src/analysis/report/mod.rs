//! The text of `summary.md`: the paper's claims beside the measurements,
//! the best transfer method against the strongest baseline (both chosen on
//! the tuning runs), the scores across environments, flagged Q-tables, a
//! section per environment ([`env`]) and the definitions. A pure function of
//! the summaries; writing it, with `summary.json` and the figures, is
//! [`crate::orchestrate::report`].

mod env;
mod fmt;

use self::fmt::{interval, label, pct, prob, ratio, signed};
use super::across::Across;
use super::summary::{seeds_text, ClaimUnit, EnvSummary, StatsConfig};
use crate::method::table as methods;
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

/// What an external run's manifest cannot know (its Q-table).
pub(super) const NOT_RECORDED: &str = "not recorded (external)";

pub(super) const FIGURES: [(&str, &str); 9] = [
    ("reward_per_episode", "Reward per episode"),
    ("steps_per_episode", "Steps per episode"),
    ("reward_per_cumulative_steps", "Reward per cumulative steps"),
    ("survival", "Time to threshold (Kaplan–Meier)"),
    ("profile", "Performance profile"),
    ("ablation", "Ablation"),
    ("trust_per_episode", "Mean trust per episode"),
    ("trust_by_td_error", "Trust against TD error"),
    ("greedy_return", "Greedy return against training samples"),
];

/// The text of `summary.md`; `dfa` has one entry per summary (`None`
/// without a `dfa.dot` or without figures).
pub fn markdown(
    summaries: &[EnvSummary],
    across: Option<&Across>,
    dfa: &[Option<DfaStatus>],
    figures: bool,
) -> String {
    let mut s = String::new();
    let version = env!("CARGO_PKG_VERSION");
    let _ = writeln!(s, "# cadent results summary\n");
    let _ = writeln!(
        s,
        "Computed by cadent {version} from the run CSVs alone; `cadent plot DIR` recomputes this file, every `<env>/summary.json` and every figure. Definitions are at the end.\n"
    );
    headline_section(&mut s, summaries, across);
    across_section(&mut s, across);
    claims_section(&mut s, summaries);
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
        env::env_section(&mut s, e, d.as_ref(), figures);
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

/// The best transfer method against the strongest baseline, per
/// environment, both chosen on the tuning runs.
fn headline_section(s: &mut String, summaries: &[EnvSummary], across: Option<&Across>) {
    if summaries.iter().all(|e| e.strongest_baseline.is_none()) {
        return;
    }
    let _ = writeln!(
        s,
        "## The best transfer method against the strongest baseline\n"
    );
    let _ = writeln!(
        s,
        "Per environment, the transfer method ({}) and the baseline ({}) whose chosen values scored best on their **tuning runs** (the environment file's `[selection]`: other seeds, and other task instances where the file has them), compared on the evaluation seeds. Neither was picked by looking at these seeds. RMST ratio < 1: the transfer method spends fewer steps below the threshold up to the horizon H; median ratio: of the Kaplan–Meier medians, where both are defined; P(transfer > baseline): probability of improvement of the normalized scores. 95% bootstrap intervals over seeds.\n",
        side_names(methods::MethodInfo::is_transfer_candidate),
        side_names(methods::MethodInfo::is_comparison_baseline),
    );
    let _ = writeln!(
        s,
        "| Environment | Best transfer method (tuning score) | Strongest baseline (tuning score) | Reached thr. | RMST ratio | Median ratio | P(transfer > baseline) | Asymptotic gain | Chosen on |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for e in summaries {
        let Some(b) = &e.strongest_baseline else {
            let _ = writeln!(
                s,
                "| {} | — | — | — | — | — | — | — | no `[selection]` |",
                e.env
            );
            continue;
        };
        let c = &b.comparison;
        let _ = writeln!(
            s,
            "| {} | {} ({:.2}) | {} ({:.2}) | {} | {} | {} | {} | {} | {} |",
            e.env,
            label(e, &b.best_transfer),
            b.transfer_score,
            label(e, &b.strongest_baseline),
            b.baseline_score,
            c.reached_text(),
            interval(&c.rmst_ratio, ratio),
            interval(&c.median_ratio, ratio),
            interval(&c.probability_of_improvement, prob),
            interval(&c.asymptotic_gain, signed),
            if b.selection_runs.is_empty() {
                "tuning runs".to_string()
            } else {
                b.selection_runs.clone()
            }
        );
    }
    if let Some(p) = across.and_then(|a| a.headline.as_ref()) {
        let _ = writeln!(
            s,
            "\nAcross the {} environments: P(best transfer method > strongest baseline) = {} (mean over environments of the per-environment probability of improvement; stratified bootstrap over seeds within each environment).",
            p.environments,
            interval(&Some(p.interval), prob)
        );
    }
    let _ = writeln!(s);
}

/// `a`, `b` and `c` of the method table's rows that `keep` selects.
fn side_names(keep: fn(&methods::MethodInfo) -> bool) -> String {
    methods::METHODS
        .iter()
        .filter(|m| keep(m))
        .map(|m| format!("`{}`", m.name))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The normalized scores across environments.
fn across_section(s: &mut String, across: Option<&Across>) {
    let Some(a) = across.filter(|a| !a.methods.is_empty()) else {
        return;
    };
    let _ = writeln!(s, "## Scores across environments\n");
    let _ = writeln!(
        s,
        "Over every (environment, seed) run of the methods run in all of {}: the IQM of the normalized scores (area under return against cumulative steps to each environment's horizon, returns scaled to [0, 1] by the file's `return_min`/`return_max`) and the probability of improvement over `{}` (mean over environments of P(X > Y)); 95% stratified bootstrap intervals (seeds resampled within each environment; Agarwal et al. 2021).\n",
        a.environments.join(", "),
        a.reference
    );
    let _ = writeln!(
        s,
        "| Method | Runs | Score IQM [95% CI] | P(method > {}) [95% CI] |",
        a.reference
    );
    let _ = writeln!(s, "|---|---|---|---|");
    for m in &a.methods {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            methods::display_name(&m.method),
            m.runs,
            interval(&Some(m.iqm), prob),
            interval(&m.vs_reference, prob),
        );
    }
    let _ = writeln!(s);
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
            "**Initial / final performance**: mean raw return over the first / last max(1, ⌊{}·n⌋) episodes of a seed, then mean ± SE over seeds; **IQM**: mean of the values after dropping ⌊n/4⌋ from each end.",
            c.segment_fraction
        ),
        "**Threshold**: a return that means \"solved\", declared in the environment file (`[evaluation] threshold`, justified there from the rewards), so it does not move with the methods that were run.".to_string(),
        "**Steps to threshold** of a run: the first cumulative environment step at which its own smoothed return reaches the threshold; a run that never does is censored at its total steps. **Reached thr.**: k of n seeds did. Per method, the **Kaplan–Meier** estimate of the share of seeds still below the threshold (its figure: `survival`), its **median** (the first step at which that share is at most one half; \"not reached by half\" when fewer than half the seeds are known to have reached it), and the **RMST to H**: the area under that curve up to the horizon H, the smallest total step count of any run of the environment, so every run was watched up to H and a seed that never reached the threshold counts H.".to_string(),
        "**RMST ratio** of M vs B: RMST(M) / RMST(B); below 1 means M spends fewer samples below the threshold; **fewer samples** = 1 − ratio. **Median ratio**: of the Kaplan–Meier medians, where both exist.".to_string(),
        "**Normalized score** of a run: the area under its return against cumulative steps up to H, divided by H, with each episode's return scaled to [0, 1] between the file's `return_min` and `return_max` and clipped (1 = the best return from the first step). Per method its **IQM** over seeds; **P(X > Y)**: the probability of improvement, the Mann–Whitney statistic over the runs of X and Y (ties count one half); **performance profile** (figure `profile`): the share of runs whose score is above each level.".to_string(),
        "**Steps/episode reduction**: 1 − final steps per episode of M / of B. **Jumpstart**: initial(M) − initial(B), of the greedy return before any training when both were evaluated greedily (`learning.eval_every`; the training return cannot show a jumpstart while ε ≈ 1), else of the initial training segment. **Asymptotic gain**: final(M) − final(B).".to_string(),
        format!(
            "**Intervals**: {:.0}% percentile bootstrap over seeds: the seeds of M and of B are resampled with replacement ({} resamples, ChaCha8 seeded with {} XOR FNV-1a(\"env/M/B\")), and every statistic is recomputed per resample, the Kaplan–Meier estimates included (censoring is handled inside each resample). With few seeds (the paper uses 5) a percentile interval is narrower than the true uncertainty: read it as a lower bound on the spread.",
            c.confidence_level * 100.0,
            c.bootstrap_resamples,
            c.bootstrap_seed
        ),
        "**Chosen on the tuning runs**: the headline's two methods are the ones whose chosen values scored best on their own search's runs (the environment file's `[selection]`, written by `cadent tune`), never on the evaluation seeds.".to_string(),
        "**Q out of range**: the run's manifest says its Q-table left the range the rewards allow; such runs are kept (dropping them would flatter the method), listed above, and drawn dashed.".to_string(),
    ];
    for l in lines {
        let _ = writeln!(s, "- {l}");
    }
}
