//! The figures of the verdict statistics of one environment:
//!
//! | file (`.svg` and `.png`) | content |
//! |---|---|
//! | `survival` | Kaplan–Meier: the share of seeds still below the threshold against cumulative steps, one step line per method (legend: seeds that reached it) |
//! | `profile` | performance profiles: the share of runs whose normalized score is above each level τ |

use super::chart::{Figure, HLine, Panel, Series};
use super::style::{method_color, tick_label, THRESHOLD_COLOR};
use crate::analysis::EnvSummary;
use crate::method::table::is_ablation;

/// The Kaplan–Meier figure (`None` without a threshold).
pub fn survival_figure(summary: &EnvSummary) -> Option<(String, Figure)> {
    let threshold = summary.protocol.threshold?;
    let series: Vec<Series> = summary
        .methods
        .iter()
        .filter(|m| !is_ablation(&m.method))
        .filter_map(|m| {
            let sv = m.survival.as_ref()?;
            let last = m
                .time_to_threshold
                .iter()
                .map(|o| o.time)
                .max()
                .unwrap_or(0);
            let mut points = vec![(0.0, 1.0, 0.0)];
            let mut s = 1.0;
            for k in &sv.km {
                points.push((k.time as f64, s, 0.0));
                points.push((k.time as f64, k.survival, 0.0));
                s = k.survival;
            }
            points.push((last as f64, s, 0.0));
            Some(Series {
                label: format!("{} ({})", m.legend_label(), sv.reached_text()),
                color: method_color(&m.method),
                points,
                dashed: !m.q_out_of_range_seeds.is_empty(),
                markers: false,
            })
        })
        .collect();
    if series.is_empty() {
        return None;
    }
    Some((
        "survival".to_string(),
        Figure::stacked(
            format!("Time to threshold (Kaplan–Meier) — {}", summary.env),
            format!(
                "{} · share of seeds whose smoothed return has not yet reached {} · each curve ends at its last crossing or censoring · horizon H = {} steps",
                summary.env,
                tick_label(threshold),
                summary.protocol.horizon
            ),
            vec![Panel {
                title: String::new(),
                x_label: "Cumulative environment steps".into(),
                y_label: "Share of seeds below the threshold".into(),
                series,
                hlines: vec![HLine {
                    label: "median (0.5)".into(),
                    y: 0.5,
                    color: THRESHOLD_COLOR,
                }],
                log_x: false,
            }],
        ),
    ))
}

/// The performance-profile figure (`None` without scores).
pub fn profile_figure(summary: &EnvSummary) -> Option<(String, Figure)> {
    let levels = crate::analysis::aggregate::profile_levels();
    let series: Vec<Series> = summary
        .methods
        .iter()
        .filter(|m| !is_ablation(&m.method))
        .filter_map(|m| {
            let sc = m.score.as_ref()?;
            Some(Series {
                label: m.legend_label(),
                color: method_color(&m.method),
                points: levels
                    .iter()
                    .zip(&sc.profile)
                    .map(|(&t, &f)| (t, f, 0.0))
                    .collect(),
                dashed: !m.q_out_of_range_seeds.is_empty(),
                markers: false,
            })
        })
        .collect();
    if series.is_empty() {
        return None;
    }
    let (lo, hi) = summary.protocol.return_range?;
    Some((
        "profile".to_string(),
        Figure::stacked(
            format!("Performance profile — {}", summary.env),
            format!(
                "{} · share of runs whose normalized score (area under return against steps to H = {}, returns scaled from [{}, {}]) is above τ",
                summary.env,
                summary.protocol.horizon,
                tick_label(lo),
                tick_label(hi)
            ),
            vec![Panel {
                title: String::new(),
                x_label: "Normalized score τ".into(),
                y_label: "Share of runs with score > τ".into(),
                series,
                hlines: Vec::new(),
                log_x: false,
            }],
        ),
    ))
}
