//! The task automaton as a figure, drawn with plotters (no Graphviz):
//! `dfa.dot` (Graphviz DOT text, from `DIR/<env>/dfa.dot`) is copied into
//! the figures, and `dfa.svg` and `dfa.png` are drawn from it.
//!
//! The drawing ([`Diagram`]): states in columns by breadth-first depth from
//! the initial state (rows within a column ordered by the mean row of their
//! predecessors, one barycentre pass as in Sugiyama, Tagawa & Toda 1981),
//! circles with the state names, an arrow into the initial state, accepting
//! states as double circles, rejecting states filled grey; transitions as
//! arrows with their labels, several labels between the same two states
//! merged into one list; an arrow whose straight line would cross another
//! state, or that has a reverse twin, is curved (the least bulge that
//! clears every state); explicit self-loops drawn lightly (grey)
//! above their state; a legend below.

use crate::analysis::report::DfaStatus;
use crate::dfa::Dfa;
use crate::error::{Error, Result};
use crate::plot::chart::{svg_text, write_png, write_svg, DrawResult, Drawing};
use crate::plot::render::ImageFormat;
use crate::plot::style::FONT;
use crate::store::atomic_write;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

/// What could be made of the automaton.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DfaFigures {
    /// `dfa.dot`, `dfa.svg` and `dfa.png` written.
    Rendered {
        dot: PathBuf,
        svg: PathBuf,
        png: PathBuf,
    },
    /// Only `dfa.dot`: it is not DOT as cadent writes it (edited by hand?),
    /// so it could not be drawn; the reason.
    DotOnly { dot: PathBuf, reason: String },
}

impl DfaFigures {
    /// The files written.
    pub fn files(&self) -> Vec<PathBuf> {
        match self {
            DfaFigures::Rendered { dot, svg, png } => vec![dot.clone(), svg.clone(), png.clone()],
            DfaFigures::DotOnly { dot, .. } => vec![dot.clone()],
        }
    }

    /// What `summary.md` links ([`crate::analysis::report::markdown`]).
    pub fn status(&self) -> DfaStatus {
        match self {
            DfaFigures::Rendered { .. } => DfaStatus::Rendered,
            DfaFigures::DotOnly { reason, .. } => DfaStatus::DotOnly {
                reason: reason.clone(),
            },
        }
    }
}

/// One state of a drawing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DiagramState {
    pub name: String,
    pub accepting: bool,
    pub rejecting: bool,
    /// Labels of explicit self-loops (drawn lightly).
    pub self_loops: Vec<String>,
}

/// One arrow: all labels from `from` to `to`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DiagramEdge {
    pub from: usize,
    pub to: usize,
    pub labels: Vec<String>,
}

/// Adds the transition `from --label--> to` to a drawing: a self-loop is
/// kept with its state, parallel transitions share one edge.
fn add_transition(
    states: &mut [DiagramState],
    edges: &mut Vec<DiagramEdge>,
    from: usize,
    to: usize,
    label: String,
) {
    if from == to {
        states[from].self_loops.push(label);
    } else if let Some(e) = edges.iter_mut().find(|e| (e.from, e.to) == (from, to)) {
        e.labels.push(label);
    } else {
        edges.push(DiagramEdge {
            from,
            to,
            labels: vec![label],
        });
    }
}

/// What is drawn of an automaton.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagram {
    pub title: String,
    pub states: Vec<DiagramState>,
    pub initial: usize,
    pub edges: Vec<DiagramEdge>,
}

impl Diagram {
    /// The drawing of `dfa` (parallel transitions merged, self-loops kept
    /// apart).
    pub fn from_dfa(dfa: &Dfa, title: &str) -> Diagram {
        let mut states: Vec<DiagramState> = (0..dfa.n_states())
            .map(|q| DiagramState {
                name: dfa.state_name(q).to_string(),
                accepting: dfa.is_accepting(q),
                rejecting: dfa.is_rejecting(q),
                self_loops: Vec::new(),
            })
            .collect();
        let mut edges: Vec<DiagramEdge> = Vec::new();
        for &(f, l, t) in dfa.edges() {
            add_transition(&mut states, &mut edges, f, t, dfa.labels()[l].clone());
        }
        Diagram {
            title: title.to_string(),
            states,
            initial: dfa.initial(),
            edges,
        }
    }

    /// Reads back the DOT that [`Dfa::to_dot`] writes (node statements with
    /// `label` and `shape`, `a -> b [label=...]` edges, `__start -> q` for
    /// the initial state, which defaults to the first node).
    pub fn from_dot(text: &str) -> std::result::Result<Diagram, String> {
        let mut title = String::new();
        let mut ids: Vec<String> = Vec::new();
        let mut states: Vec<DiagramState> = Vec::new();
        let mut initial: Option<String> = None;
        let mut raw_edges: Vec<(String, String, String)> = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line = line.trim();
            let bad = |what: &str| format!("line {}: {what}: `{line}`", i + 1);
            if line.is_empty() || line == "}" || line.starts_with("//") {
                continue;
            }
            if let Some(rest) = line.strip_prefix("digraph") {
                let name = rest.trim().trim_end_matches('{').trim();
                title = unquote(name).ok_or_else(|| bad("bad graph name"))?;
                continue;
            }
            let (head, attrs) = match line.find('[') {
                Some(p) => {
                    let close = line.rfind(']').ok_or_else(|| bad("unclosed `[`"))?;
                    (
                        line[..p].trim(),
                        parse_attrs(&line[p + 1..close]).ok_or_else(|| bad("bad attributes"))?,
                    )
                }
                None => (line.trim_end_matches(';').trim(), Vec::new()),
            };
            let attr = |k: &str| attrs.iter().find(|(a, _)| a == k).map(|(_, v)| v.clone());
            if let Some((a, b)) = head.split_once("->") {
                let a = unquote(a.trim()).ok_or_else(|| bad("bad node name"))?;
                let b = unquote(b.trim()).ok_or_else(|| bad("bad node name"))?;
                if a == "__start" {
                    initial = Some(b);
                } else {
                    raw_edges.push((a, b, attr("label").unwrap_or_default()));
                }
                continue;
            }
            if head.contains('=') && attrs.is_empty() {
                continue; // a graph attribute such as rankdir=LR
            }
            let id = unquote(head).ok_or_else(|| bad("not a DOT statement cadent writes"))?;
            if matches!(id.as_str(), "node" | "edge" | "graph" | "__start") {
                continue;
            }
            let shape = attr("shape").unwrap_or_default();
            ids.push(id.clone());
            states.push(DiagramState {
                name: attr("label").unwrap_or(id),
                accepting: shape == "doublecircle",
                rejecting: shape != "doublecircle"
                    && (attr("style").is_some_and(|s| s.contains("filled")) || shape == "box"),
                self_loops: Vec::new(),
            });
        }
        if states.is_empty() {
            return Err("no states".into());
        }
        let find = |id: &str| {
            ids.iter()
                .position(|x| x == id)
                .ok_or_else(|| format!("the edge names an undeclared node `{id}`"))
        };
        let initial = match initial {
            Some(id) => find(&id)?,
            None => 0,
        };
        let mut edges: Vec<DiagramEdge> = Vec::new();
        for (a, b, label) in raw_edges {
            let (f, t) = (find(&a)?, find(&b)?);
            add_transition(&mut states, &mut edges, f, t, label);
        }
        Ok(Diagram {
            title,
            states,
            initial,
            edges,
        })
    }
}

/// A DOT id: bare, or in double quotes with `\"`, `\\` and `\n` escapes.
fn unquote(s: &str) -> Option<String> {
    let s = s.trim();
    if let Some(inner) = s.strip_prefix('"') {
        let inner = inner.strip_suffix('"')?;
        let mut out = String::new();
        let mut chars = inner.chars();
        while let Some(c) = chars.next() {
            if c == '\\' {
                match chars.next()? {
                    'n' => out.push('\n'),
                    c => out.push(c),
                }
            } else {
                out.push(c);
            }
        }
        Some(out)
    } else if !s.is_empty()
        && s.chars()
            .all(|c| c.is_alphanumeric() || c == '_' || c == '.')
    {
        Some(s.to_string())
    } else {
        None
    }
}

/// `key=value, key="quoted, value"` pairs.
fn parse_attrs(s: &str) -> Option<Vec<(String, String)>> {
    let mut out = Vec::new();
    let mut parts = Vec::new();
    let (mut cur, mut quoted, mut escaped) = (String::new(), false, false);
    for c in s.chars() {
        match c {
            _ if escaped => {
                escaped = false;
                cur.push(c);
            }
            '\\' if quoted => {
                escaped = true;
                cur.push(c);
            }
            '"' => {
                quoted = !quoted;
                cur.push(c);
            }
            ',' | ';' if !quoted => parts.push(std::mem::take(&mut cur)),
            c => cur.push(c),
        }
    }
    parts.push(cur);
    for p in parts {
        let p = p.trim();
        if p.is_empty() {
            continue;
        }
        let (k, v) = p.split_once('=')?;
        out.push((k.trim().to_string(), unquote(v.trim())?));
    }
    Some(out)
}

/// Font sizes of the drawing (pixels).
const NAME_SIZE: f64 = 15.0;
const LABEL_SIZE: f64 = 13.0;
const TITLE_SIZE: u32 = 20;
const EDGE: RGBColor = RGBColor(60, 60, 60);
const LIGHT: RGBColor = RGBColor(165, 165, 165);
const REJECT_FILL: RGBColor = RGBColor(205, 205, 205);

/// Width of `text` at `size`, estimated from its length (the drawing must
/// not depend on which font the machine has).
fn text_width(text: &str, size: f64) -> f64 {
    text.chars().count() as f64 * 0.6 * size
}

/// Where everything goes.
struct Layout {
    width: u32,
    height: u32,
    radius: f64,
    centre: Vec<(f64, f64)>,
    legend_y: f64,
}

fn layout(d: &Diagram) -> Layout {
    let n = d.states.len();
    // Breadth-first depth from the initial state; unreachable states last.
    let mut depth = vec![usize::MAX; n];
    let mut order = vec![d.initial];
    depth[d.initial] = 0;
    let mut i = 0;
    while i < order.len() {
        let q = order[i];
        for e in d.edges.iter().filter(|e| e.from == q) {
            if depth[e.to] == usize::MAX {
                depth[e.to] = depth[q] + 1;
                order.push(e.to);
            }
        }
        i += 1;
    }
    let reached_max = order.iter().map(|&q| depth[q]).max().unwrap_or(0);
    for (q, d) in depth.iter_mut().enumerate() {
        if *d == usize::MAX {
            *d = reached_max + 1;
            order.push(q);
        }
    }
    let n_cols = depth.iter().max().map_or(1, |m| m + 1);
    let mut cols: Vec<Vec<usize>> = vec![Vec::new(); n_cols];
    for &q in &order {
        cols[depth[q]].push(q);
    }
    // One barycentre pass: a state's row follows its predecessors' rows.
    let mut row = vec![0.0f64; n];
    for (c, col) in cols.iter_mut().enumerate() {
        if c > 0 {
            let key = |q: usize| {
                let preds: Vec<f64> = d
                    .edges
                    .iter()
                    .filter(|e| e.to == q && depth[e.from] < c)
                    .map(|e| row[e.from])
                    .collect();
                if preds.is_empty() {
                    f64::MAX
                } else {
                    preds.iter().sum::<f64>() / preds.len() as f64
                }
            };
            let mut keyed: Vec<(f64, usize, usize)> = col
                .iter()
                .enumerate()
                .map(|(i, &q)| (key(q), i, q))
                .collect();
            keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            *col = keyed.into_iter().map(|k| k.2).collect();
        }
        let h = col.len() as f64;
        for (i, &q) in col.iter().enumerate() {
            row[q] = i as f64 - (h - 1.0) / 2.0;
        }
    }
    let radius = d
        .states
        .iter()
        .map(|s| text_width(&s.name, NAME_SIZE) / 2.0 + 10.0)
        .fold(24.0f64, f64::max)
        .min(80.0);
    let longest_label = d
        .edges
        .iter()
        .map(|e| text_width(&e.labels.join(", "), LABEL_SIZE))
        .fold(0.0f64, f64::max);
    let dx = (2.0 * radius + longest_label.max(90.0) + 40.0).min(2.0 * radius + 360.0);
    let dy = 2.0 * radius + 70.0;
    let max_rows = cols.iter().map(Vec::len).max().unwrap_or(1) as f64;
    let left = 70.0 + radius;
    let top = 56.0 + 34.0 + radius + (max_rows - 1.0) / 2.0 * dy;
    let centre: Vec<(f64, f64)> = (0..n)
        .map(|q| (left + depth[q] as f64 * dx, top + row[q] * dy))
        .collect();
    let legend_y = top + (max_rows - 1.0) / 2.0 * dy + radius + 50.0;
    let width = (left + (n_cols - 1) as f64 * dx + radius + 60.0).max(760.0);
    Layout {
        width: width.ceil() as u32,
        height: (legend_y + 40.0).ceil() as u32,
        radius,
        centre,
        legend_y,
    }
}

fn px(p: (f64, f64)) -> (i32, i32) {
    (p.0.round() as i32, p.1.round() as i32)
}

fn unit(v: (f64, f64)) -> (f64, f64) {
    let n = (v.0 * v.0 + v.1 * v.1).sqrt().max(1e-9);
    (v.0 / n, v.1 / n)
}

/// A filled arrowhead with its tip at `tip`, pointing along `dir`.
fn arrowhead<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    tip: (f64, f64),
    dir: (f64, f64),
    color: RGBColor,
) -> DrawResult<DB> {
    let (ux, uy) = unit(dir);
    let base = (tip.0 - 11.0 * ux, tip.1 - 11.0 * uy);
    let pts = vec![
        px(tip),
        px((base.0 - 5.0 * uy, base.1 + 5.0 * ux)),
        px((base.0 + 5.0 * uy, base.1 - 5.0 * ux)),
    ];
    root.draw(&Polygon::new(pts, color.filled()))
}

/// Text centred at `at` on a white box.
fn boxed_text<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    text: &str,
    at: (f64, f64),
    size: f64,
    color: RGBColor,
) -> DrawResult<DB> {
    let (w, h) = (text_width(text, size) / 2.0 + 3.0, size / 2.0 + 2.0);
    root.draw(&Rectangle::new(
        [px((at.0 - w, at.1 - h)), px((at.0 + w, at.1 + h))],
        WHITE.mix(0.9).filled(),
    ))?;
    let style = (FONT, size).into_font().color(&color);
    root.draw(&Text::new(
        text.to_string(),
        px(at),
        style.pos(Pos::new(HPos::Center, VPos::Center)),
    ))
}

fn draw_diagram<DB: DrawingBackend>(
    d: &Diagram,
    l: &Layout,
    root: &DrawingArea<DB, Shift>,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let r = l.radius;
    let title = (FONT, TITLE_SIZE).into_font().style(FontStyle::Bold);
    root.draw(&Text::new(
        format!("Task automaton: {}", d.title),
        (20, 16),
        title.color(&BLACK),
    ))?;
    let names = (FONT, NAME_SIZE).into_font().color(&BLACK);
    let centred = Pos::new(HPos::Center, VPos::Center);
    // Arrows first, so the circles and labels lie on top.
    let mut labels: Vec<(String, (f64, f64))> = Vec::new();
    // Label boxes placed so far: centre and half sizes.
    let mut boxes: Vec<(f64, f64, f64, f64)> = Vec::new();
    for e in &d.edges {
        let (a, b) = (l.centre[e.from], l.centre[e.to]);
        let twin = d.edges.iter().any(|o| o.from == e.to && o.to == e.from);
        let ab = (b.0 - a.0, b.1 - a.1);
        let len = (ab.0 * ab.0 + ab.1 * ab.1).sqrt();
        let normal = unit((ab.1, -ab.0));
        let mid = ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0);
        let end_r = |q: usize| if d.states[q].accepting { r + 5.0 } else { r };
        // A quadratic curve bulging by `bulge` along the normal.
        let shape = |bulge: f64| {
            let ctrl = (mid.0 + normal.0 * bulge, mid.1 + normal.1 * bulge);
            let u0 = unit((ctrl.0 - a.0, ctrl.1 - a.1));
            let u2 = unit((ctrl.0 - b.0, ctrl.1 - b.1));
            let p0 = (a.0 + u0.0 * end_r(e.from), a.1 + u0.1 * end_r(e.from));
            let p2 = (
                b.0 + u2.0 * (end_r(e.to) + 1.0),
                b.1 + u2.1 * (end_r(e.to) + 1.0),
            );
            let pts: Vec<(f64, f64)> = (0..=24)
                .map(|i| {
                    let t = i as f64 / 24.0;
                    let w = [(1.0 - t) * (1.0 - t), 2.0 * t * (1.0 - t), t * t];
                    (
                        w[0] * p0.0 + w[1] * ctrl.0 + w[2] * p2.0,
                        w[0] * p0.1 + w[1] * ctrl.1 + w[2] * p2.1,
                    )
                })
                .collect();
            (p0, ctrl, p2, pts)
        };
        // Straight unless that crosses another state (or the reverse arrow).
        let clear = |pts: &[(f64, f64)]| {
            (0..d.states.len())
                .filter(|&q| q != e.from && q != e.to)
                .all(|q| {
                    let c = l.centre[q];
                    pts.iter()
                        .all(|p| ((p.0 - c.0).powi(2) + (p.1 - c.1).powi(2)).sqrt() > r + 8.0)
                })
        };
        let first = if twin { 28.0 } else { 0.0 };
        let candidates = [
            first,
            0.2 * len,
            -0.2 * len,
            0.35 * len,
            -0.35 * len,
            0.5 * len,
        ];
        let bulge = candidates
            .iter()
            .copied()
            .find(|&b| clear(&shape(b).3))
            .unwrap_or(candidates[1]);
        let (p0, ctrl, p2, pts) = shape(bulge);
        let curve: Vec<(i32, i32)> = pts.into_iter().map(px).collect();
        root.draw(&PathElement::new(curve, EDGE.stroke_width(2)))?;
        arrowhead(root, p2, (p2.0 - ctrl.0, p2.1 - ctrl.1), EDGE)?;
        // The label at the middle of the curve, or nearer an end when that
        // box would cover a label already placed or a state; straight
        // arrows carry it just above the line.
        let text = e.labels.join(", ");
        let (hw, hh) = (
            text_width(&text, LABEL_SIZE) / 2.0 + 3.0,
            LABEL_SIZE / 2.0 + 2.0,
        );
        let lift = if bulge == 0.0 { 12.0 } else { 0.0 };
        let side = if normal.1 <= 0.0 {
            normal
        } else {
            (-normal.0, -normal.1)
        };
        let at = |t: f64| {
            let w = [(1.0 - t) * (1.0 - t), 2.0 * t * (1.0 - t), t * t];
            (
                w[0] * p0.0 + w[1] * ctrl.0 + w[2] * p2.0 + side.0 * lift,
                w[0] * p0.1 + w[1] * ctrl.1 + w[2] * p2.1 + side.1 * lift,
            )
        };
        let free = |c: (f64, f64)| {
            boxes.iter().all(|b: &(f64, f64, f64, f64)| {
                (c.0 - b.0).abs() > hw + b.2 || (c.1 - b.1).abs() > hh + b.3
            }) && l.centre.iter().all(|n| {
                let dx = ((c.0 - n.0).abs() - hw).max(0.0);
                let dy = ((c.1 - n.1).abs() - hh).max(0.0);
                (dx * dx + dy * dy).sqrt() > r + 2.0
            })
        };
        let place = [0.5, 0.38, 0.62, 0.28, 0.72]
            .iter()
            .map(|&t| at(t))
            .find(|&c| free(c))
            .unwrap_or_else(|| at(0.5));
        boxes.push((place.0, place.1, hw, hh));
        labels.push((text, place));
    }
    // The start arrow.
    let s = l.centre[d.initial];
    let start_r = if d.states[d.initial].accepting {
        r + 5.0
    } else {
        r
    };
    let tip = (s.0 - start_r - 1.0, s.1);
    root.draw(&PathElement::new(
        vec![px((tip.0 - 40.0, tip.1)), px(tip)],
        EDGE.stroke_width(2),
    ))?;
    arrowhead(root, tip, (1.0, 0.0), EDGE)?;
    for (q, st) in d.states.iter().enumerate() {
        let c = l.centre[q];
        if !st.self_loops.is_empty() {
            let lc = (c.0, c.1 - r - 9.0);
            root.draw(&Circle::new(px(lc), 11, LIGHT.stroke_width(1)))?;
            arrowhead(root, (c.0 + 4.0, c.1 - r), (0.3, 1.0), LIGHT)?;
            boxed_text(
                root,
                &st.self_loops.join(", "),
                (c.0, c.1 - r - 32.0),
                LABEL_SIZE - 1.0,
                LIGHT,
            )?;
        }
        let fill = if st.rejecting { REJECT_FILL } else { WHITE };
        root.draw(&Circle::new(px(c), r as i32, fill.filled()))?;
        root.draw(&Circle::new(px(c), r as i32, BLACK.stroke_width(2)))?;
        if st.accepting {
            root.draw(&Circle::new(px(c), (r + 5.0) as i32, BLACK.stroke_width(2)))?;
        }
        root.draw(&Text::new(
            st.name.clone(),
            px(c),
            names.clone().pos(centred),
        ))?;
    }
    for (text, at) in &labels {
        boxed_text(root, text, *at, LABEL_SIZE, BLACK)?;
    }
    // Legend.
    let y = l.legend_y;
    let legend = (FONT, 14.0).into_font().color(&BLACK);
    let left = Pos::new(HPos::Left, VPos::Center);
    let mut x = 30.0;
    let mut item = |root: &DrawingArea<DB, Shift>, kind: u8, text: &str| -> DrawResult<DB> {
        let c = (x + 10.0, y);
        match kind {
            0 => root.draw(&Circle::new(px(c), 9, BLACK.stroke_width(2)))?,
            1 => {
                root.draw(&Circle::new(px(c), 7, BLACK.stroke_width(2)))?;
                root.draw(&Circle::new(px(c), 11, BLACK.stroke_width(2)))?;
            }
            2 => {
                root.draw(&Circle::new(px(c), 9, REJECT_FILL.filled()))?;
                root.draw(&Circle::new(px(c), 9, BLACK.stroke_width(2)))?;
            }
            _ => {
                root.draw(&PathElement::new(
                    vec![px((x - 4.0, y)), px((x + 20.0, y))],
                    EDGE.stroke_width(2),
                ))?;
                arrowhead(root, (x + 24.0, y), (1.0, 0.0), EDGE)?;
            }
        }
        root.draw(&Text::new(
            text.to_string(),
            px((x + 32.0, y)),
            legend.clone().pos(left),
        ))?;
        x += 32.0 + text_width(text, 14.0) + 26.0;
        Ok(())
    };
    item(root, 0, "state")?;
    item(root, 1, "accepting (task complete)")?;
    item(root, 2, "rejecting (task failed)")?;
    item(root, 3, "label: transition")?;
    let note = (FONT, 13.0).into_font().color(&RGBColor(90, 90, 90));
    root.draw(&Text::new(
        "A label without an arrow leaves the state unchanged (grey loops: given explicitly).",
        px((30.0, y + 24.0)),
        note.pos(left),
    ))?;
    Ok(())
}

impl Drawing for Diagram {
    fn size(&self) -> (u32, u32) {
        let l = layout(self);
        (l.width, l.height)
    }
    fn title(&self) -> &str {
        &self.title
    }
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        draw_diagram(self, &layout(self), root)
    }
}

impl Diagram {
    /// The drawing as SVG text (the same automaton gives the same bytes).
    pub fn to_svg(&self) -> Result<String> {
        svg_text(self)
    }

    /// Writes the drawing to `path`, SVG or PNG by its extension (atomically).
    pub fn write(&self, path: &Path) -> Result<()> {
        match ImageFormat::from_path(path)? {
            ImageFormat::Svg => write_svg(self, path),
            ImageFormat::Png => write_png(self, path),
        }
    }
}

/// Writes `dir/dfa.dot`, and `dir/dfa.svg` + `dir/dfa.png` drawn from it.
pub fn write_dfa_figures(dir: &Path, dot_text: &str) -> Result<DfaFigures> {
    let dot = dir.join("dfa.dot");
    atomic_write(&dot, dot_text.as_bytes())?;
    match Diagram::from_dot(dot_text) {
        Ok(d) => {
            let svg = dir.join("dfa.svg");
            let png = dir.join("dfa.png");
            d.write(&svg)?;
            d.write(&png)?;
            Ok(DfaFigures::Rendered { dot, svg, png })
        }
        Err(why) => {
            // Do not leave diagrams of an earlier automaton beside the new DOT.
            for stale in ["dfa.svg", "dfa.png"] {
                let p = dir.join(stale);
                if p.exists() {
                    std::fs::remove_file(&p)
                        .map_err(|e| Error::io(format!("removing stale {}", p.display()), e))?;
                }
            }
            Ok(DfaFigures::DotOnly {
                dot,
                reason: format!("Its DOT could not be read back to draw it ({why})"),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dfa::{DfaSpec, TransitionSpec};

    fn dfa() -> Dfa {
        let t = |f: &str, l: &str, to: &str| TransitionSpec {
            from: f.into(),
            label: l.into(),
            to: to.into(),
        };
        let spec = DfaSpec {
            states: vec!["s0".into(), "s \"1\"".into(), "done".into(), "dead".into()],
            initial: "s0".into(),
            accepting: vec!["done".into()],
            rejecting: vec!["dead".into()],
            transitions: vec![
                t("s0", "a", "s \"1\""),
                t("s0", "b", "s \"1\""),
                t("s \"1\"", "a", "s \"1\""),
                t("s \"1\"", "c", "done"),
                t("s0", "c", "dead"),
            ],
        };
        let labels: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
        Dfa::from_spec(&spec, &labels, "t").unwrap()
    }

    #[test]
    fn the_dot_cadent_writes_reads_back_to_the_same_drawing() {
        let d = dfa();
        let mut want = Diagram::from_dfa(&d, "x \"y\"");
        assert_eq!(
            want.edges[0].labels,
            vec!["a", "b"],
            "parallel edges merged"
        );
        assert_eq!(want.states[1].self_loops, vec!["a"]);
        let back = Diagram::from_dot(&d.to_dot("x \"y\"")).unwrap();
        // The DOT leaves out self-loops and writes merged labels as one.
        for s in &mut want.states {
            s.self_loops.clear();
        }
        want.edges[0].labels = vec!["a, b".into()];
        assert_eq!(back, want);
    }

    #[test]
    fn unreadable_dot_is_an_error_naming_the_line() {
        let e =
            Diagram::from_dot("digraph \"x\" {\n  q0 [label=\"a\"];\n  subgraph cluster { }\n}\n")
                .unwrap_err();
        assert!(e.starts_with("line 3"), "{e}");
        let e = Diagram::from_dot("digraph \"x\" {\n  q0 -> q9 [label=\"a\"];\n  q0;\n}\n")
            .unwrap_err();
        assert!(e.contains("q9"), "{e}");
    }

    #[test]
    fn states_are_in_columns_by_depth() {
        // Depths: s0 0, s"1" 1, done 2, dead 1.
        let l = layout(&Diagram::from_dfa(&dfa(), "x"));
        let x: Vec<f64> = l.centre.iter().map(|c| c.0).collect();
        assert!(x[0] < x[1] && x[1] == x[3] && x[1] < x[2], "{x:?}");
        // Two states in column 1 get two rows.
        assert_ne!(l.centre[1].1, l.centre[3].1);
    }
}
