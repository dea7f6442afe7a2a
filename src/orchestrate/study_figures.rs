//! The figures of a domain-shift study ([`super::study`]), SVG and PNG in
//! `DIR/<env>/figures/`:
//!
//! | study | file | content |
//! |---|---|---|
//! | one key, or zipped keys | `sweep-<name>` | transfer gain (mean ± 1 SE over the paired seeds) against the (first) key, one line per method |
//! | two keys | `sweep-<name>-<method>` | one heatmap per method: the gain per cell, struck through where its 95% interval includes 0 |
//! | three keys | `sweep-<name>-<method>` | the same heatmaps as small multiples, one per value of the third key |
//! | sampled contexts | `sweep-<name>` | gain against the normalized distance from the origin, one panel per method, with the least-squares line |
//! | misleading teacher | `misleading` | gain with the good and with the misleading teacher, every method, with its 95% interval |

use super::study::{CellResult, StudyKind, StudyReport};
use crate::error::Result;
use crate::method::Method;
use crate::plot::chart::{self, DrawResult, Drawing};
use crate::plot::heatmap::{HeatCell, HeatPanel, Heatmap};
use crate::plot::style::{method_color, tick_label, THRESHOLD_COLOR};
use crate::plot::{Figure, HLine, Panel, Series};
use crate::store::{write_report, Layout};
use plotters::coord::Shift;
use plotters::prelude::{DrawingArea, DrawingBackend};
use std::path::PathBuf;

/// A figure of either kind.
pub enum StudyFigure {
    Lines(Figure),
    Heat(Heatmap),
}

impl Drawing for StudyFigure {
    fn size(&self) -> (u32, u32) {
        match self {
            StudyFigure::Lines(f) => f.size(),
            StudyFigure::Heat(h) => h.size(),
        }
    }
    fn title(&self) -> &str {
        match self {
            StudyFigure::Lines(f) => &f.title,
            StudyFigure::Heat(h) => &h.title,
        }
    }
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        match self {
            StudyFigure::Lines(f) => f.draw_on(root),
            StudyFigure::Heat(h) => h.draw_on(root),
        }
    }
}

const GAIN: &str = "transfer gain (return)";

fn gain_line() -> HLine {
    HLine {
        label: "no gain".into(),
        y: 0.0,
        color: THRESHOLD_COLOR,
    }
}

/// The methods of the study other than the reference, in table order.
fn methods(r: &StudyReport) -> Vec<Method> {
    r.plan
        .methods
        .iter()
        .copied()
        .filter(|&m| m != r.plan.reference)
        .collect()
}

fn point(c: &CellResult, m: Method) -> Option<&super::study::CellPoint> {
    c.points.iter().find(|p| p.method == m)
}

fn subtitle(r: &StudyReport) -> String {
    format!(
        "gain = mean return over all episodes minus {}'s, paired by seed · {} seeds · 95% percentile-bootstrap intervals in {}",
        r.plan.reference,
        r.plan.seeds.len(),
        match r.plan.kind {
            StudyKind::Misleading => "misleading.json",
            _ => "the sweep's JSON",
        }
    )
}

/// The figures of `r`: `(file stem, figure)`.
pub fn figures(r: &StudyReport) -> Vec<(String, StudyFigure)> {
    let p = &r.plan;
    match (p.kind, p.keys.len()) {
        (StudyKind::Misleading, _) => vec![("misleading".into(), misleading(r))],
        // Drawn by the benchmark's own figures (gains per instance, sorted).
        (StudyKind::Instances, _) => vec![],
        (StudyKind::Sample, _) => vec![(format!("sweep-{}", p.name), sampled(r))],
        (StudyKind::Zip, _) | (StudyKind::Grid, 1) => {
            vec![(format!("sweep-{}", p.name), lines(r))]
        }
        _ => methods(r)
            .into_iter()
            .map(|m| (format!("sweep-{}-{}", p.name, m.name()), heatmap(r, m)))
            .collect(),
    }
}

/// Gain against the first key, one line per method.
fn lines(r: &StudyReport) -> StudyFigure {
    let series = methods(r)
        .into_iter()
        .map(|m| Series {
            label: m.info().display.to_string(),
            color: method_color(m.name()),
            points: r
                .cells
                .iter()
                .filter_map(|c| {
                    let p = point(c, m)?;
                    Some((c.values[0], p.gain.mean, p.gain.standard_error))
                })
                .collect(),
            dashed: false,
            markers: false,
        })
        .collect();
    let keys = r.plan.keys.join(" with ");
    StudyFigure::Lines(Figure::stacked(
        format!("{}: transfer gain against {keys}", r.plan.env),
        subtitle(r),
        vec![Panel {
            title: String::new(),
            x_label: r.plan.keys[0].clone(),
            y_label: GAIN.into(),
            series,
            hlines: vec![gain_line()],
            log_x: false,
        }],
    ))
}

/// The distinct values of key `k` over the cells, in first-seen order.
fn axis(r: &StudyReport, k: usize) -> Vec<f64> {
    let mut v: Vec<f64> = Vec::new();
    for c in &r.cells {
        if !v.contains(&c.values[k]) {
            v.push(c.values[k]);
        }
    }
    v
}

/// Decimals of the cell labels: one, or more when every |gain| is below 1,
/// so that small gains whose interval excludes 0 do not read "+0.0".
fn label_digits(gains: impl Iterator<Item = f64>) -> usize {
    let max = gains
        .filter(|g| g.is_finite())
        .fold(0.0f64, |a, g| a.max(g.abs()));
    if max >= 1.0 {
        1
    } else if max >= 0.1 {
        2
    } else {
        3
    }
}

/// One heatmap panel of method `m` over keys 0 (x) and 1 (y), for the
/// cells `keep` selects.
fn heat_panel(
    r: &StudyReport,
    m: Method,
    title: String,
    keep: impl Fn(&CellResult) -> bool,
) -> HeatPanel {
    let (xs, ys) = (axis(r, 0), axis(r, 1));
    let digits = label_digits(
        r.cells
            .iter()
            .filter_map(|c| point(c, m))
            .map(|p| p.gain.mean),
    );
    let cells = ys
        .iter()
        .map(|&y| {
            xs.iter()
                .map(|&x| {
                    let c = r
                        .cells
                        .iter()
                        .find(|c| keep(c) && c.values[0] == x && c.values[1] == y)?;
                    let p = point(c, m)?;
                    Some(HeatCell {
                        value: p.gain.mean,
                        label: format!("{:+.*}", digits, p.gain.mean),
                        uncertain: p.gain.includes_zero(),
                    })
                })
                .collect()
        })
        .collect();
    HeatPanel {
        title,
        x_label: r.plan.keys[0].clone(),
        y_label: r.plan.keys[1].clone(),
        x_ticks: xs.iter().map(|v| tick_label(*v)).collect(),
        y_ticks: ys.iter().map(|v| tick_label(*v)).collect(),
        cells,
    }
}

/// Two keys: one heatmap; three: small multiples over the third.
fn heatmap(r: &StudyReport, m: Method) -> StudyFigure {
    let keys = &r.plan.keys;
    let panels = if keys.len() == 2 {
        vec![heat_panel(r, m, String::new(), |_| true)]
    } else {
        axis(r, 2)
            .into_iter()
            .map(|z| {
                heat_panel(
                    r,
                    m,
                    format!("{} = {}", keys[2], tick_label(z)),
                    move |c: &CellResult| c.values[2] == z,
                )
            })
            .collect()
    };
    let n = panels.len();
    StudyFigure::Heat(Heatmap {
        title: format!(
            "{}: {} — transfer gain over {}",
            r.plan.env,
            m.info().display,
            keys.join(" × ")
        ),
        subtitle: subtitle(r),
        scale_label: GAIN.into(),
        panels,
        columns: n.min(3),
    })
}

/// Sampled contexts: gain against the normalized distance, one panel per
/// method, with its least-squares line.
fn sampled(r: &StudyReport) -> StudyFigure {
    let panels: Vec<Panel> = methods(r)
        .into_iter()
        .map(|m| {
            let pts: Vec<(f64, f64, f64)> = r
                .cells
                .iter()
                .filter_map(|c| {
                    let p = point(c, m)?;
                    Some((c.distance?, p.gain.mean, p.gain.standard_error))
                })
                .collect();
            let mut series = vec![Series {
                label: "contexts".into(),
                color: method_color(m.name()),
                points: pts.clone(),
                dashed: false,
                markers: true,
            }];
            if let Some((a, b)) = least_squares(&pts) {
                let (x0, x1) = pts
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                        (lo.min(p.0), hi.max(p.0))
                    });
                series.push(Series {
                    label: format!("trend {:+.2} per unit distance", b),
                    color: method_color(m.name()),
                    points: vec![(x0, a + b * x0, 0.0), (x1, a + b * x1, 0.0)],
                    dashed: true,
                    markers: false,
                });
            }
            Panel {
                title: m.info().display.to_string(),
                x_label: "normalized distance from the origin".into(),
                y_label: GAIN.into(),
                series,
                hlines: vec![gain_line()],
                log_x: false,
            }
        })
        .collect();
    StudyFigure::Lines(Figure {
        title: format!(
            "{}: transfer gain against the distance of {} sampled contexts",
            r.plan.env,
            r.cells.len()
        ),
        subtitle: format!(
            "{} · distance = RMS over {} of (value − origin)/(hi − lo), origin = the other side's value",
            subtitle(r),
            r.plan.keys.join(", ")
        ),
        columns: 2.min(panels.len().max(1)),
        panels,
    })
}

/// The least-squares line `y = a + b·x` through the points (`None` for
/// fewer than two distinct x).
pub fn least_squares(pts: &[(f64, f64, f64)]) -> Option<(f64, f64)> {
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    if pts.len() < 2 || sxx <= 0.0 {
        return None;
    }
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let b = sxy / sxx;
    Some((my - b * mx, b))
}

/// Every method's gain with the good and with the misleading teacher.
fn misleading(r: &StudyReport) -> StudyFigure {
    let ms = methods(r);
    let cells = ms
        .iter()
        .rev()
        .map(|&m| {
            r.cells
                .iter()
                .map(|c| {
                    let p = point(c, m)?;
                    let ci = p.gain.interval.as_ref().map_or(String::new(), |i| {
                        format!(" [{:+.1}, {:+.1}]", i.low, i.high)
                    });
                    Some(HeatCell {
                        value: p.gain.mean,
                        label: format!("{:+.1}{ci}", p.gain.mean),
                        uncertain: p.gain.includes_zero(),
                    })
                })
                .collect()
        })
        .collect();
    let misleading = r
        .cells
        .iter()
        .find(|c| !c.overrides.is_empty())
        .map_or(String::new(), |c| c.overrides.join(", "));
    StudyFigure::Heat(Heatmap {
        title: format!(
            "{}: transfer gain with a good and a misleading teacher",
            r.plan.env
        ),
        subtitle: if r.plan.target.is_empty() {
            format!("{} · misleading: {misleading}", subtitle(r))
        } else {
            format!(
                "{} · misleading: {misleading} · target: {}",
                subtitle(r),
                r.plan.target.join(", ")
            )
        },
        scale_label: GAIN.into(),
        panels: vec![HeatPanel {
            title: String::new(),
            x_label: "teacher".into(),
            y_label: String::new(),
            x_ticks: r
                .cells
                .iter()
                .map(|c| {
                    if c.overrides.is_empty() {
                        "good (the file's source)".to_string()
                    } else {
                        "misleading".to_string()
                    }
                })
                .collect(),
            y_ticks: ms
                .iter()
                .rev()
                .map(|m| m.info().display.to_string())
                .collect(),
            cells,
        }],
        columns: 1,
    })
}

/// Writes the report's JSON and its figures; returns the files.
pub fn write_outputs(r: &StudyReport, layout: &Layout) -> Result<Vec<PathBuf>> {
    let mut files = write_report(&r.plan.report_path(layout), r, &markdown(r))?;
    let dir = layout.env_dir(&r.plan.env).join("figures");
    for (stem, fig) in figures(r) {
        let svg = dir.join(format!("{stem}.svg"));
        chart::write_svg(&fig, &svg)?;
        let png = dir.join(format!("{stem}.png"));
        chart::write_png(&fig, &png)?;
        files.push(svg);
        files.push(png);
    }
    if r.plan.kind == StudyKind::Instances {
        let b = crate::orchestrate::benchmark::report(r, layout)?;
        files.extend(crate::orchestrate::benchmark::write_outputs(&b, layout)?);
    }
    Ok(files)
}

/// A gain as `mean [low, high]`, bold when its interval excludes 0.
fn gain_cell(g: &crate::orchestrate::study::Gain) -> String {
    match &g.interval {
        Some(i) if !g.includes_zero() => {
            format!("**{:+.2}** [{:+.2}, {:+.2}]", g.mean, i.low, i.high)
        }
        Some(i) => format!("{:+.2} [{:+.2}, {:+.2}]", g.mean, i.low, i.high),
        None => format!("{:+.2}", g.mean),
    }
}

/// The study as a Markdown table: for the misleading-teacher study one row
/// per method with its gain under each teacher, otherwise one row per cell
/// and method.
pub fn markdown(r: &StudyReport) -> String {
    let plan = &r.plan;
    let reference = Method::reference();
    let mut s = String::new();
    let seeds = plan.seeds.len();
    if plan.kind == StudyKind::Misleading {
        s.push_str(&format!(
            "Transfer gain on `{}`: mean return over all episodes minus `{reference}`'s, paired by seed ({seeds} seeds), 95% bootstrap CI; bold where the CI excludes 0. The first row is the mapped teacher acting alone on the target (its greedy policy through χ, no learning): a misleading source must lower it. The last column is good − misleading, paired by seed.\n\n",
            plan.env
        ));
        if !plan.target.is_empty() {
            s.push_str(&format!(
                "The study's target (the file's `[misleading] set`, for both teachers): `{}`.\n\n",
                plan.target.join("`, `")
            ));
        }
        let diff = r.difference.as_ref();
        s.push_str("| method |");
        for c in &r.cells {
            s.push_str(&format!(" {} |", c.label));
        }
        if diff.is_some() {
            s.push_str(" good − misleading |");
        }
        s.push_str("\n|---|");
        for _ in &r.cells {
            s.push_str("---|");
        }
        if diff.is_some() {
            s.push_str("---|");
        }
        s.push('\n');
        if r.cells.iter().any(|c| c.teacher_on_target.is_some()) {
            s.push_str("| teacher alone (greedy return through χ) |");
            for c in &r.cells {
                s.push_str(&c.teacher_on_target.as_ref().map_or(" — |".into(), |t| {
                    format!(" {:.2} (success {:.2}) |", t.mean(), t.mean_success())
                }));
            }
            if let Some(d) = diff {
                s.push_str(&format!(
                    " {} |",
                    d.teacher_on_target.as_ref().map_or("—".into(), gain_cell)
                ));
            }
            s.push('\n');
        }
        for m in plan.methods.iter().filter(|&&m| m != reference) {
            s.push_str(&format!("| `{m}` |"));
            for c in &r.cells {
                let g = c.points.iter().find(|p| p.method == *m);
                s.push_str(&format!(
                    " {} |",
                    g.map_or("—".into(), |p| gain_cell(&p.gain))
                ));
            }
            if let Some(d) = diff {
                let g = d.gains.iter().find(|(x, _)| x == m);
                s.push_str(&format!(
                    " {} |",
                    g.map_or("—".into(), |(_, g)| gain_cell(g))
                ));
            }
            s.push('\n');
        }
        s.push_str(&format!("| `{reference}` return |"));
        for c in &r.cells {
            s.push_str(&format!(
                " {:.2} ± {:.2} |",
                c.reference_return.mean, c.reference_return.se
            ));
        }
        if diff.is_some() {
            s.push_str(" |");
        }
        s.push('\n');
        for c in &r.cells {
            if let Some(t) = &c.teacher {
                s.push_str(&format!(
                    "\n{}: teacher greedy success {:.2}{}.",
                    c.label,
                    t.greedy_success,
                    if t.solved {
                        ""
                    } else {
                        " (below its target: not solved)"
                    }
                ));
            }
        }
        s.push('\n');
        return s;
    }
    s.push_str(&format!(
        "Study `{}` on `{}` ({seeds} seeds): transfer gain against `{reference}` (paired by seed, 95% bootstrap CI; bold where it excludes 0), steps-to-threshold ratio, final success rate.\n\n| cell | method | gain | steps ratio [95% CI] | final success |\n|---|---|---|---|---|\n",
        plan.name, plan.env
    ));
    for c in &r.cells {
        for p in &c.points {
            let ratio = p.ratio_text();
            s.push_str(&format!(
                "| {} | `{}` | {} | {} | {:.2} |\n",
                c.label,
                p.method,
                gain_cell(&p.gain),
                ratio,
                p.final_success.mean
            ));
        }
    }
    s
}

/// A plain table of the study.
pub fn table(r: &StudyReport) -> String {
    let mut s = format!(
        "{:<40} {:<24} {:>9} {:>20} {:>22} {:>9}\n",
        "CELL", "METHOD", "GAIN", "95% CI", "STEPS RATIO [95% CI]", "FINAL_SR"
    );
    for c in &r.cells {
        for p in &c.points {
            let ci = p
                .gain
                .interval
                .as_ref()
                .map_or("—".into(), |i| format!("[{:.2}, {:.2}]", i.low, i.high));
            let ratio = p.ratio_text();
            s.push_str(&format!(
                "{:<40} {:<24} {:>9.2} {:>20} {:>22} {:>9.2}\n",
                c.label,
                p.method.name(),
                p.gain.mean,
                ci,
                ratio,
                p.final_success.mean
            ));
        }
    }
    for c in &r.cells {
        if let Some(t) = &c.teacher_on_target {
            s.push_str(&format!(
                "{}: teacher alone on the target (greedy through χ, {} episodes per seed): return {:.2}, success {:.2}\n",
                c.label,
                t.episodes,
                t.mean(),
                t.mean_success()
            ));
        }
    }
    if let Some(d) = &r.difference {
        let text = |g: &super::study::Gain| match &g.interval {
            Some(i) => format!("{:+.2} [{:+.2}, {:+.2}]", g.mean, i.low, i.high),
            None => format!("{:+.2}", g.mean),
        };
        if let Some(g) = &d.teacher_on_target {
            s.push_str(&format!(
                "good − misleading, teacher alone: {}{}\n",
                text(g),
                if g.includes_zero() {
                    " (the interval includes 0: this source does not measurably mislead)"
                } else {
                    ""
                }
            ));
        }
        for (m, g) in &d.gains {
            s.push_str(&format!("good − misleading, {m}: {}\n", text(g)));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn least_squares_recovers_a_line() {
        let pts = [(0.0, 1.0, 0.0), (1.0, 3.0, 0.0), (2.0, 5.0, 0.0)];
        let (a, b) = least_squares(&pts).unwrap();
        assert!((a - 1.0).abs() < 1e-12 && (b - 2.0).abs() < 1e-12);
        assert!(least_squares(&[(1.0, 2.0, 0.0)]).is_none());
        assert!(least_squares(&[(1.0, 2.0, 0.0), (1.0, 3.0, 0.0)]).is_none());
    }

    #[test]
    fn small_gains_get_more_decimals() {
        assert_eq!(label_digits([1.97, -0.3].into_iter()), 1);
        assert_eq!(label_digits([-1.0].into_iter()), 1);
        assert_eq!(label_digits([0.52, -0.02].into_iter()), 2);
        assert_eq!(label_digits([0.04, f64::NAN].into_iter()), 3);
        assert_eq!(label_digits(std::iter::empty()), 3);
    }
}
