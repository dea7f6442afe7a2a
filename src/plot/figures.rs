//! The figures of one environment, built from its
//! [`EnvSummary`] (and therefore from the CSVs alone), as in the paper's §5:
//!
//! | file (`.svg` and `.png`) | content |
//! |---|---|
//! | `reward_per_episode` | smoothed extrinsic return per episode, every method except the ablations, with the threshold |
//! | `steps_per_episode` | smoothed steps per episode, same methods |
//! | `reward_per_cumulative_steps` | smoothed return against cumulative environment steps, same methods, with the threshold; each line is the mean over the seeds still running, so it goes on past the shortest seed |
//! | `survival`, `profile` | time to threshold (Kaplan–Meier) and performance profiles ([`super::verdicts`]) |
//! | `ablation` | CADENT and its three ablations: the three panels above, stacked |
//! | `trust_per_episode` | smoothed mean trust ω per episode, methods that log it |
//! | `trust_by_td_error` | mean trust ω (± SE over seeds) in half-decade bins of the TD error `\|δ\|`, gated methods: where the gate locks (docs/METHODS.md §8) |
//! | `greedy_return` | greedy return (ε = 0, no updates) against the training steps taken before each evaluation, methods evaluated with `learning.eval_every`: where a jumpstart shows |
//!
//! With two or more environments, [`suite_figures`] also gives the paper's
//! layout (Figures 5–7): `DIR/figures/{reward_per_episode, steps_per_episode,
//! reward_per_cumulative_steps}` with one panel per environment.
//!
//! Lines are the mean over seeds of each seed's trailing moving average, the
//! band ±1 standard error over seeds; the window and the number of seeds are
//! in every subtitle. Methods with a Q-table flagged out of range are drawn
//! dashed, with the count of flagged seeds in the legend. A figure with no
//! data (e.g. no ablation runs) is not written.

use super::chart::{Figure, HLine, Panel, Series};
use super::style::{method_color, THRESHOLD_COLOR};
use crate::analysis::aggregate::MethodSummary;
use crate::analysis::EnvSummary;
use crate::error::Result;
use crate::method::table::is_ablation;
use crate::method::Role;
use std::path::{Path, PathBuf};

/// In the ablation figure: the proposed method and its ablations.
fn in_ablation_figure(name: &str) -> bool {
    crate::method::info(name).is_some_and(|m| m.is_ablation() || m.role == Role::Proposed)
}

/// Which quantity a panel shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Quantity {
    RewardPerEpisode,
    StepsPerEpisode,
    RewardPerCumulativeSteps,
    TrustPerEpisode,
    GreedyReturn,
}

impl Quantity {
    fn title(self) -> &'static str {
        match self {
            Quantity::RewardPerEpisode => "Reward per episode",
            Quantity::StepsPerEpisode => "Steps per episode",
            Quantity::RewardPerCumulativeSteps => "Reward per cumulative steps",
            Quantity::TrustPerEpisode => "Mean trust ω per episode",
            Quantity::GreedyReturn => "Greedy return against training samples",
        }
    }

    fn x_label(self) -> &'static str {
        match self {
            Quantity::RewardPerCumulativeSteps => "Cumulative environment steps",
            Quantity::GreedyReturn => "Training steps before the evaluation (mean over seeds)",
            _ => "Episode",
        }
    }

    fn y_label(self) -> &'static str {
        match self {
            Quantity::RewardPerEpisode | Quantity::RewardPerCumulativeSteps => {
                "Extrinsic return (smoothed)"
            }
            Quantity::StepsPerEpisode => "Steps per episode (smoothed)",
            Quantity::TrustPerEpisode => "Mean trust ω (smoothed)",
            Quantity::GreedyReturn => "Greedy extrinsic return (not smoothed)",
        }
    }
}

fn series(m: &MethodSummary, q: Quantity, grid: &[u64]) -> Option<Series> {
    let c = &m.curves;
    let per_episode = |mean: &[f64], se: &[f64]| -> Vec<(f64, f64, f64)> {
        mean.iter()
            .zip(se)
            .enumerate()
            .map(|(i, (&m, &s))| (i as f64, m, s))
            .collect()
    };
    let points = match q {
        Quantity::RewardPerEpisode => per_episode(&c.return_smoothed_mean, &c.return_smoothed_se),
        Quantity::StepsPerEpisode => per_episode(&c.steps_smoothed_mean, &c.steps_smoothed_se),
        Quantity::TrustPerEpisode => per_episode(
            c.trust_smoothed_mean.as_deref()?,
            c.trust_smoothed_se.as_deref()?,
        ),
        Quantity::RewardPerCumulativeSteps => grid
            .iter()
            .zip(&c.grid_return_smoothed_mean)
            .zip(&c.grid_return_smoothed_se)
            .filter_map(|((&x, m), s)| Some((x as f64, (*m)?, (*s)?)))
            .collect(),
        Quantity::GreedyReturn => {
            let g = m.greedy.as_ref()?;
            g.cumulative_steps
                .iter()
                .zip(&g.return_mean)
                .zip(&g.return_se)
                .map(|((&x, &m), &s)| (x, m, s))
                .collect()
        }
    };
    method_series(m, points)
}

/// A method's series in its colour and legend label, dashed when a seed's
/// Q-table left the allowed range; `None` without points.
fn method_series(m: &MethodSummary, points: Vec<(f64, f64, f64)>) -> Option<Series> {
    (!points.is_empty()).then(|| Series {
        label: m.legend_label(),
        color: method_color(&m.method),
        points,
        dashed: !m.q_out_of_range_seeds.is_empty(),
        markers: false,
    })
}

fn panel(summary: &EnvSummary, methods: &[&MethodSummary], q: Quantity, title: &str) -> Panel {
    let hlines = match (q, summary.protocol.threshold) {
        (
            Quantity::RewardPerEpisode
            | Quantity::RewardPerCumulativeSteps
            | Quantity::GreedyReturn,
            Some(t),
        ) => {
            vec![HLine {
                label: format!("threshold {}", super::style::tick_label(t)),
                y: t,
                color: THRESHOLD_COLOR,
            }]
        }
        _ => Vec::new(),
    };
    Panel {
        title: title.to_string(),
        x_label: q.x_label().to_string(),
        y_label: q.y_label().to_string(),
        series: methods
            .iter()
            .filter_map(|m| series(m, q, &summary.grid))
            .collect(),
        hlines,
        log_x: false,
    }
}

fn subtitle(summary: &EnvSummary, methods: &[&MethodSummary]) -> String {
    let lo = methods.iter().map(|m| m.seeds.len()).min().unwrap_or(0);
    let hi = methods.iter().map(|m| m.seeds.len()).max().unwrap_or(0);
    let seeds = if lo == hi {
        format!("{lo} seeds")
    } else {
        format!("{lo}–{hi} seeds")
    };
    let w = summary.smoothing_window;
    format!(
        "{} · trailing moving average over {w} episode{} · line: mean over {seeds}, band: ±1 standard error",
        summary.env,
        if w == 1 { "" } else { "s" }
    )
}

/// The figures of one environment: `(file stem, figure)`, in the order of the
/// module doc, without the ones that would be empty.
pub fn env_figures(summary: &EnvSummary) -> Vec<(String, Figure)> {
    let all: Vec<&MethodSummary> = summary.methods.iter().collect();
    let main: Vec<&MethodSummary> = all
        .iter()
        .copied()
        .filter(|m| !is_ablation(&m.method))
        .collect();
    let ablation: Vec<&MethodSummary> = all
        .iter()
        .copied()
        .filter(|m| in_ablation_figure(&m.method))
        .collect();
    let gated: Vec<&MethodSummary> = all
        .iter()
        .copied()
        .filter(|m| m.curves.trust_smoothed_mean.is_some())
        .collect();

    let single = |stem: &str, methods: &[&MethodSummary], q: Quantity| {
        let p = panel(summary, methods, q, "");
        (!p.series.is_empty()).then(|| {
            (
                stem.to_string(),
                Figure::stacked(
                    format!("{} — {}", q.title(), summary.env),
                    subtitle(summary, methods),
                    vec![p],
                ),
            )
        })
    };
    let mut out = Vec::new();
    out.extend(single(
        "reward_per_episode",
        &main,
        Quantity::RewardPerEpisode,
    ));
    out.extend(single(
        "steps_per_episode",
        &main,
        Quantity::StepsPerEpisode,
    ));
    out.extend(single(
        "reward_per_cumulative_steps",
        &main,
        Quantity::RewardPerCumulativeSteps,
    ));
    let has_ablation = ablation.iter().any(|m| is_ablation(&m.method));
    if has_ablation {
        let panels: Vec<Panel> = [
            Quantity::RewardPerEpisode,
            Quantity::StepsPerEpisode,
            Quantity::RewardPerCumulativeSteps,
        ]
        .iter()
        .map(|&q| panel(summary, &ablation, q, q.title()))
        .collect();
        out.push((
            "ablation".to_string(),
            Figure::stacked(
                format!("Ablation study — {}", summary.env),
                subtitle(summary, &ablation),
                panels,
            ),
        ));
    }
    out.extend(single(
        "trust_per_episode",
        &gated,
        Quantity::TrustPerEpisode,
    ));
    out.extend(super::verdicts::survival_figure(summary));
    out.extend(super::verdicts::profile_figure(summary));
    out.extend(trust_by_td_error(summary));
    let greedy: Vec<&MethodSummary> = main
        .iter()
        .copied()
        .filter(|m| m.greedy.is_some())
        .collect();
    if let Some((stem, mut fig)) = single("greedy_return", &greedy, Quantity::GreedyReturn) {
        let n = greedy
            .iter()
            .filter_map(|m| m.greedy.as_ref().map(|g| g.seeds))
            .max()
            .unwrap_or(0);
        fig.subtitle = format!(
            "{} · greedy episodes (ε = 0, no updates, not training samples) at every evaluation · line: mean over up to {n} seeds, band: ±1 standard error",
            summary.env
        );
        out.push((stem, fig));
    }
    out
}

/// Mean ω against `|δ|` (log scale), one line per gated method: a locked
/// gate shows as ω falling to 0 at the largest TD errors, the ones that
/// carry the task reward.
fn trust_by_td_error(summary: &EnvSummary) -> Option<(String, Figure)> {
    // Bin centres in log10: geometric means; the open-ended end bins sit a
    // quarter decade beyond their finite edge.
    let centre = |lo: f64, hi: Option<f64>| match (lo > 0.0, hi) {
        (true, Some(h)) => 0.5 * (lo.log10() + h.log10()),
        (false, Some(h)) => h.log10() - 0.25,
        (_, None) => lo.log10() + 0.25,
    };
    let series: Vec<Series> = summary
        .methods
        .iter()
        .filter_map(|m| {
            let g = m.gate.as_ref()?;
            let points: Vec<(f64, f64, f64)> = g
                .trust_by_td_error
                .iter()
                .filter_map(|b| {
                    let t = b.mean_trust?;
                    Some((centre(b.td_error_low, b.td_error_high), t.mean, t.se))
                })
                .collect();
            method_series(m, points)
        })
        .collect();
    if series.is_empty() {
        return None;
    }
    let seeds = summary
        .methods
        .iter()
        .filter_map(|m| m.gate.as_ref().map(|g| g.seeds))
        .max()
        .unwrap_or(0);
    Some((
        "trust_by_td_error".to_string(),
        Figure::stacked(
            format!("Trust against TD error — {}", summary.env),
            format!(
                "{} · mean ω of the updates in each half-decade bin of |δ|, per seed, then mean ± 1 SE over up to {seeds} seeds",
                summary.env
            ),
            vec![Panel {
                title: String::new(),
                x_label: "|TD error δ| (log scale)".into(),
                y_label: "Mean trust ω".into(),
                series,
                hlines: vec![HLine {
                    label: "ω = 0.5".into(),
                    y: 0.5,
                    color: THRESHOLD_COLOR,
                }],
                log_x: true,
            }],
        ),
    ))
}

/// The paper's Figures 5–7 over several environments: one panel per
/// environment (titled with its name and smoothing window), two per row,
/// every method except the ablations. Empty for fewer than two environments.
pub fn suite_figures(summaries: &[EnvSummary]) -> Vec<(String, Figure)> {
    if summaries.len() < 2 {
        return Vec::new();
    }
    let quantities = [
        ("reward_per_episode", Quantity::RewardPerEpisode),
        ("steps_per_episode", Quantity::StepsPerEpisode),
        (
            "reward_per_cumulative_steps",
            Quantity::RewardPerCumulativeSteps,
        ),
    ];
    let seeds: Vec<usize> = summaries
        .iter()
        .flat_map(|s| s.methods.iter().map(|m| m.seeds.len()))
        .collect();
    let (lo, hi) = (
        seeds.iter().min().copied().unwrap_or(0),
        seeds.iter().max().copied().unwrap_or(0),
    );
    let seeds = if lo == hi {
        format!("{lo} seeds")
    } else {
        format!("{lo}–{hi} seeds")
    };
    quantities
        .iter()
        .map(|&(stem, q)| {
            let panels = summaries
                .iter()
                .map(|s| {
                    let main: Vec<&MethodSummary> = s
                        .methods
                        .iter()
                        .filter(|m| !is_ablation(&m.method))
                        .collect();
                    let title = format!("{} (window {} episodes)", s.env, s.smoothing_window);
                    panel(s, &main, q, &title)
                })
                .collect();
            (
                stem.to_string(),
                Figure {
                    title: format!("{} across environments", q.title()),
                    subtitle: format!(
                        "trailing moving average over the window in each panel title · line: mean over {seeds}, band: ±1 standard error"
                    ),
                    panels,
                    columns: 2,
                },
            )
        })
        .collect()
}

/// Writes `figures` into `dir` as SVG and PNG; returns the files written.
pub fn write_figures(dir: &Path, figures: Vec<(String, Figure)>) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for (stem, fig) in figures {
        let svg = dir.join(format!("{stem}.svg"));
        fig.write_svg(&svg)?;
        files.push(svg);
        let png = dir.join(format!("{stem}.png"));
        fig.write_png(&png)?;
        files.push(png);
    }
    Ok(files)
}

/// Writes every figure of `summary` into `dir` as SVG and PNG; returns the
/// files written.
pub fn write_env_figures(dir: &Path, summary: &EnvSummary) -> Result<Vec<PathBuf>> {
    write_figures(dir, env_figures(summary))
}
