//! One environment's section of `summary.md`: its protocol line, warnings,
//! the method table (reached, Kaplan–Meier median, RMST, score), the gate
//! and greedy tables, the comparisons, the probability-of-improvement
//! matrix, the tuning cost, and links to the figures.

use super::fmt::{group, interval, label, mean_se, num, pct, prob, ratio, signed, steps};
use super::{DfaStatus, FIGURES, NOT_RECORDED};
use crate::analysis::stats::MeanSe;
use crate::analysis::summary::{seeds_text, EnvSummary};
use crate::method::table::{self as methods, is_ablation};
use std::fmt::Write as _;

/// One environment: its header line, warnings, tables and figure links.
pub(super) fn env_section(s: &mut String, e: &EnvSummary, dfa: Option<&DfaStatus>, figures: bool) {
    let _ = writeln!(s, "### {}\n", e.env);
    let _ = writeln!(
        s,
        "Smoothing window: {} episodes. {} Teacher: {}.\n",
        e.smoothing_window,
        protocol_text(e),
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
    poi_table(s, e);
    tuning_table(s, e);
    if figures {
        figure_links(s, e, dfa);
    }
}

/// The threshold, the score's range and the horizon, with their sources.
fn protocol_text(e: &EnvSummary) -> String {
    let p = &e.protocol;
    let t = match p.threshold {
        Some(t) => format!("Threshold: {} ({}).", num(t), p.threshold_source),
        None => "Threshold: none (steps to threshold not measured).".to_string(),
    };
    let r = match p.return_range {
        Some((lo, hi)) => format!(
            " Score range: returns [{}, {}] ({}).",
            num(lo),
            num(hi),
            p.return_range_source
        ),
        None => " Score: no return range.".to_string(),
    };
    format!(
        "{t}{r} Horizon H = {} steps (the shortest run: {}).",
        group(p.horizon as i64),
        p.horizon_run
    )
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
        "| Method | Seeds | Episodes | Initial return | Final return | IQM final | Final success | Reached thr. | Median steps to thr. [95% CI] | RMST to H [95% CI] | Score IQM [95% CI] | Q out of range |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for m in &e.methods {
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
        let (reached, median, rmst) = match &m.survival {
            Some(sv) => (
                sv.reached_text(),
                match sv.median {
                    Some(_) => interval(&sv.median_interval, steps),
                    None => format!("not reached by half ({})", sv.reached_text()),
                },
                interval(&Some(sv.rmst), steps),
            ),
            None => ("—".into(), "—".into(), "—".into()),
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
            pct(m.final_success.mean),
            reached,
            median,
            rmst,
            m.score
                .as_ref()
                .map_or("—".to_string(), |sc| interval(&Some(sc.iqm), prob)),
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
pub(super) fn gate_table(s: &mut String, e: &EnvSummary) {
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
pub(super) fn greedy_table(s: &mut String, e: &EnvSummary) {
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
        "| Method vs baseline | Reached thr. | RMST ratio | Median ratio | P(method > baseline) | Steps/episode reduction | Jumpstart | Asymptotic gain |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for c in &e.comparisons {
        let _ = writeln!(
            s,
            "| {} vs {} | {} | {} | {} | {} | {} | {} | {} |",
            label(e, &c.method),
            label(e, &c.baseline),
            c.reached_text(),
            interval(&c.rmst_ratio, ratio),
            interval(&c.median_ratio, ratio),
            interval(&c.probability_of_improvement, prob),
            interval(&c.steps_per_episode_reduction, pct),
            interval(&c.jumpstart, signed),
            interval(&c.asymptotic_gain, signed),
        );
    }
    let _ = writeln!(s);
}

/// `P(row > column)` of the normalized scores for every pair of methods.
fn poi_table(s: &mut String, e: &EnvSummary) {
    let n = e.methods.len();
    if n < 2 || e.probability_of_improvement.len() != n {
        return;
    }
    let _ = writeln!(
        s,
        "Probability of improvement P(row > column) of the normalized scores (Mann–Whitney over seeds; intervals for the compared pairs are in the table above):\n"
    );
    let mut head = String::from("| P(row > column) |");
    let mut rule = String::from("|---|");
    for m in &e.methods {
        let _ = write!(head, " `{}` |", m.method);
        rule.push_str("---|");
    }
    let _ = writeln!(s, "{head}\n{rule}");
    for (i, m) in e.methods.iter().enumerate() {
        let _ = write!(s, "| `{}` |", m.method);
        for v in &e.probability_of_improvement[i] {
            let _ = write!(s, " {} |", v.map_or("—".to_string(), prob));
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s);
}

/// What each method's search cost, from the file's `[selection]`.
fn tuning_table(s: &mut String, e: &EnvSummary) {
    let Some(t) = e.tuning.as_ref().filter(|t| !t.score.is_empty()) else {
        return;
    };
    let _ = writeln!(
        s,
        "Tuning (the environment file's `[selection]`{}): each method's score on its tuning runs (mean return over all episodes of its chosen values) and the environment steps its whole search used, against one evaluation run's mean total steps.\n",
        if t.runs.is_empty() {
            String::new()
        } else {
            format!(", {}", t.runs)
        }
    );
    let _ = writeln!(
        s,
        "| Method | Tuning score | Chosen | Search samples | Search / one evaluation run |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for m in &e.methods {
        let Some(score) = t.score.get(&m.method) else {
            if !crate::method::table::is_ablation(&m.method) {
                let _ = writeln!(
                    s,
                    "| {} | — | not scored: not in `[selection]`, so never chosen as a winner | — | — |",
                    m.display
                );
            }
            continue;
        };
        let samples = t.samples.get(&m.method).copied();
        let per_run = m.total_steps.mean;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            m.display,
            num(*score),
            if t.off.contains(&m.method) {
                "**off** (strength 0)"
            } else if crate::method::info(&m.method).is_none_or(|i| i.search.is_empty()) {
                "not tuned (reference)"
            } else {
                "tuned"
            },
            samples.map_or("—".to_string(), |x| group(x as i64)),
            samples
                .filter(|_| per_run > 0.0)
                .map_or("—".to_string(), |x| format!("{:.0}×", x as f64 / per_run)),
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
            "survival" => e.methods.iter().any(|m| m.survival.is_some()),
            "profile" => e.methods.iter().any(|m| m.score.is_some()),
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
