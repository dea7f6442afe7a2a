//! The drawing of a [`Diagram`] with plotters: where every state goes
//! ([`layout`]) and how states, arrows, labels and the legend are drawn.
//!
//! States in columns by breadth-first depth from the initial state (rows
//! within a column ordered by the mean row of their predecessors, one
//! barycentre pass as in Sugiyama, Tagawa & Toda 1981), circles with the
//! state names, an arrow into the initial state, accepting states as double
//! circles, rejecting states filled grey; an arrow whose straight line would
//! cross another state, or that has a reverse twin, is curved (the least
//! bulge that clears every state); self-loops drawn lightly (grey) above
//! their state; a legend below.

use super::dfa::Diagram;
use crate::error::Result;
use crate::plot::chart::{svg_text, write_png, write_svg, DrawResult, Drawing};
use crate::plot::render::ImageFormat;
use crate::plot::style::FONT;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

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
pub(super) struct Layout {
    width: u32,
    height: u32,
    radius: f64,
    pub(super) centre: Vec<(f64, f64)>,
    legend_y: f64,
}

pub(super) fn layout(d: &Diagram) -> Layout {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::dfa::{DiagramEdge, DiagramState};

    #[test]
    fn states_are_in_columns_by_depth() {
        let state = |name: &str| DiagramState {
            name: name.into(),
            accepting: false,
            rejecting: false,
            self_loops: vec![],
        };
        let edge = |from, to| DiagramEdge {
            from,
            to,
            labels: vec!["a".into()],
        };
        let d = Diagram {
            title: "x".into(),
            states: ["s0", "s1", "done", "dead"].map(state).to_vec(),
            initial: 0,
            edges: vec![edge(0, 1), edge(1, 2), edge(0, 3)],
        };
        // Depths: s0 0, s1 1, done 2, dead 1.
        let l = layout(&d);
        let x: Vec<f64> = l.centre.iter().map(|c| c.0).collect();
        assert!(x[0] < x[1] && x[1] == x[3] && x[1] < x[2], "{x:?}");
        // Two states in column 1 get two rows.
        assert_ne!(l.centre[1].1, l.centre[3].1);
    }
}
