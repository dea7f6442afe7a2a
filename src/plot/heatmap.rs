//! Heatmap figures: a grid of cells per panel, coloured on one diverging
//! scale shared by every panel of the figure (0 white; positive blue,
//! negative red), each cell labelled with its value; a cell whose 95%
//! interval includes 0 is struck through with a diagonal line. Used by the
//! domain-shift sweeps over two or three keys ([`crate::orchestrate::study`]).

use super::chart::{DrawResult, Drawing};
use super::style::*;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One cell of a heatmap panel.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatCell {
    /// The value the colour shows.
    pub value: f64,
    /// The text written in the cell.
    pub label: String,
    /// The value's 95% interval includes 0 (struck through).
    pub uncertain: bool,
}

/// One panel: `cells[row][column]`, rows bottom to top.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatPanel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// One per column, left to right.
    pub x_ticks: Vec<String>,
    /// One per row, bottom to top.
    pub y_ticks: Vec<String>,
    pub cells: Vec<Vec<Option<HeatCell>>>,
}

/// A titled figure of heatmap panels in a grid, filled row by row, with
/// one colour bar for all of them.
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap {
    pub title: String,
    pub subtitle: String,
    /// What the colour shows (the colour bar's caption).
    pub scale_label: String,
    pub panels: Vec<HeatPanel>,
    pub columns: usize,
}

/// Pixel size of one panel.
const PANEL_W: u32 = 620;
const PANEL_H: u32 = 520;
/// Narrowest figure (room for the title lines and the colour bar).
const MIN_WIDTH: u32 = 1200;
/// Height of the title and one subtitle line, of each further subtitle
/// line, and of the colour bar strip.
const HEAD: u32 = 70;
const LINE: u32 = SUBTITLE_SIZE + 6;
const BAR: u32 = 70;
/// Width of a subtitle character, generously (pixels), for wrapping.
const CHAR_W: u32 = SUBTITLE_SIZE * 5 / 9;

/// Colours of the scale's ends.
const NEGATIVE: (f64, f64, f64) = (202.0, 0.0, 32.0);
const POSITIVE: (f64, f64, f64) = (5.0, 113.0, 176.0);

impl Heatmap {
    fn grid(&self) -> (usize, usize) {
        let cols = self.columns.clamp(1, self.panels.len().max(1));
        (self.panels.len().max(1).div_ceil(cols), cols)
    }

    fn width(&self) -> u32 {
        (self.grid().1 as u32 * PANEL_W).max(MIN_WIDTH)
    }

    /// The subtitle broken at spaces into lines that fit the figure's width.
    fn subtitle_lines(&self) -> Vec<String> {
        let max = ((self.width() - 40) / CHAR_W) as usize;
        let mut lines: Vec<String> = Vec::new();
        for word in self.subtitle.split(' ') {
            match lines.last_mut() {
                Some(l) if l.chars().count() + 1 + word.chars().count() <= max => {
                    l.push(' ');
                    l.push_str(word);
                }
                _ => lines.push(word.to_string()),
            }
        }
        lines
    }

    fn head(&self) -> u32 {
        HEAD + LINE * (self.subtitle_lines().len().max(1) as u32 - 1)
    }

    /// The largest |value| of any cell (the scale runs from −it to +it).
    pub fn scale(&self) -> f64 {
        let m = self
            .panels
            .iter()
            .flat_map(|p| p.cells.iter().flatten().flatten())
            .map(|c| c.value.abs())
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max);
        if m > 0.0 {
            m
        } else {
            1.0
        }
    }
}

/// The colour of `v` on the scale `[−max, max]`.
pub fn color_of(v: f64, max: f64) -> RGBColor {
    let t = if v.is_finite() {
        (v / max).clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let end = if t < 0.0 { NEGATIVE } else { POSITIVE };
    let a = t.abs();
    let mix = |e: f64| (255.0 + a * (e - 255.0)).round() as u8;
    RGBColor(mix(end.0), mix(end.1), mix(end.2))
}

impl Drawing for Heatmap {
    fn size(&self) -> (u32, u32) {
        let rows = self.grid().0 as u32;
        (self.width(), self.head() + rows * PANEL_H + BAR)
    }

    fn title(&self) -> &str {
        &self.title
    }

    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let (w, h) = root.dim_in_pixel();
        let title = (FONT, TITLE_SIZE)
            .into_font()
            .style(FontStyle::Bold)
            .color(&BLACK);
        let centre = Pos::new(HPos::Center, VPos::Top);
        root.draw(&Text::new(
            self.title.clone(),
            (w as i32 / 2, 8),
            title.pos(centre),
        ))?;
        let sub = (FONT, SUBTITLE_SIZE).into_font().color(&SUBTLE);
        for (i, line) in self.subtitle_lines().into_iter().enumerate() {
            root.draw(&Text::new(
                line,
                (w as i32 / 2, 40 + (LINE * i as u32) as i32),
                sub.clone().pos(centre),
            ))?;
        }
        let body = root.margin(self.head(), BAR, 0, 0);
        let max = self.scale();
        let areas = body.split_evenly(self.grid());
        for (area, p) in areas.iter().zip(&self.panels) {
            draw_panel(area, p, max)?;
        }
        draw_bar(root, (w, h), max, &self.scale_label)
    }
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &HeatPanel,
    max: f64,
) -> DrawResult<DB> {
    let (w, h) = area.dim_in_pixel();
    // Wide enough for the longest row label (about 7 px a character).
    let longest = p
        .y_ticks
        .iter()
        .map(|t| t.chars().count())
        .max()
        .unwrap_or(0);
    let left = (7 * longest as i32 + 16).max(110);
    let (right, top, bottom) = (20i32, 36i32, 70i32);
    let nx = p.x_ticks.len().max(1) as i32;
    let ny = p.y_ticks.len().max(1) as i32;
    let cw = ((w as i32 - left - right) / nx).max(1);
    let ch = ((h as i32 - top - bottom) / ny).max(1);
    let font = |size: u32| (FONT, size).into_font().color(&BLACK);
    area.draw(&Text::new(
        p.title.clone(),
        (left + cw * nx / 2, 6),
        font(PANEL_TITLE_SIZE).pos(Pos::new(HPos::Center, VPos::Top)),
    ))?;
    for (row, cells) in p.cells.iter().enumerate() {
        // Row 0 at the bottom.
        let y0 = top + (ny - 1 - row as i32) * ch;
        for (col, cell) in cells.iter().enumerate() {
            let x0 = left + col as i32 * cw;
            let rect = [(x0, y0), (x0 + cw, y0 + ch)];
            match cell {
                Some(c) => {
                    area.draw(&Rectangle::new(rect, color_of(c.value, max).filled()))?;
                    let dark = (c.value / max).abs() > 0.6;
                    let text_color = if dark { WHITE } else { BLACK };
                    area.draw(&Text::new(
                        c.label.clone(),
                        (x0 + cw / 2, y0 + ch / 2),
                        font(LEGEND_SIZE + 1)
                            .color(&text_color)
                            .pos(Pos::new(HPos::Center, VPos::Center)),
                    ))?;
                    if c.uncertain {
                        area.draw(&PathElement::new(
                            vec![(x0 + 4, y0 + ch - 4), (x0 + cw - 4, y0 + 4)],
                            SUBTLE.stroke_width(1),
                        ))?;
                    }
                }
                None => {
                    area.draw(&Rectangle::new(rect, RGBColor(235, 235, 235).filled()))?;
                    area.draw(&Text::new(
                        "no data",
                        (x0 + cw / 2, y0 + ch / 2),
                        font(TICK_SIZE)
                            .color(&SUBTLE)
                            .pos(Pos::new(HPos::Center, VPos::Center)),
                    ))?;
                }
            }
            area.draw(&Rectangle::new(rect, WHITE.stroke_width(1)))?;
        }
    }
    let tick = font(TICK_SIZE);
    for (i, t) in p.x_ticks.iter().enumerate() {
        area.draw(&Text::new(
            t.clone(),
            (left + i as i32 * cw + cw / 2, top + ny * ch + 6),
            tick.clone().pos(Pos::new(HPos::Center, VPos::Top)),
        ))?;
    }
    for (i, t) in p.y_ticks.iter().enumerate() {
        area.draw(&Text::new(
            t.clone(),
            (left - 8, top + (ny - 1 - i as i32) * ch + ch / 2),
            tick.clone().pos(Pos::new(HPos::Right, VPos::Center)),
        ))?;
    }
    area.draw(&Text::new(
        p.x_label.clone(),
        (left + cw * nx / 2, top + ny * ch + 32),
        font(AXIS_DESC_SIZE).pos(Pos::new(HPos::Center, VPos::Top)),
    ))?;
    area.draw(&Text::new(
        p.y_label.clone(),
        (14, top + ch * ny / 2),
        (FONT, AXIS_DESC_SIZE)
            .into_font()
            .transform(FontTransform::Rotate270)
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top)),
    ))?;
    Ok(())
}

/// The colour bar along the bottom: −max … 0 … +max, and the strike-through key.
fn draw_bar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (w, h): (u32, u32),
    max: f64,
    label: &str,
) -> DrawResult<DB> {
    let (x0, x1) = (w as i32 / 2 - 240, w as i32 / 2 + 240);
    let y0 = h as i32 - BAR as i32 + 18;
    let steps = 60;
    for k in 0..steps {
        let a = x0 + (x1 - x0) * k / steps;
        let b = x0 + (x1 - x0) * (k + 1) / steps;
        let v = -max + 2.0 * max * (k as f64 + 0.5) / steps as f64;
        root.draw(&Rectangle::new(
            [(a, y0), (b, y0 + 14)],
            color_of(v, max).filled(),
        ))?;
    }
    let font = (FONT, TICK_SIZE).into_font().color(&BLACK);
    for (x, v) in [(x0, -max), ((x0 + x1) / 2, 0.0), (x1, max)] {
        root.draw(&Text::new(
            tick_label(v),
            (x, y0 + 18),
            font.clone().pos(Pos::new(HPos::Center, VPos::Top)),
        ))?;
    }
    root.draw(&Text::new(
        label.to_string(),
        (x0 - 12, y0 + 7),
        font.clone().pos(Pos::new(HPos::Right, VPos::Center)),
    ))?;
    root.draw(&PathElement::new(
        vec![(x1 + 24, y0 + 14), (x1 + 38, y0)],
        SUBTLE.stroke_width(1),
    ))?;
    root.draw(&Text::new(
        "95% interval includes 0",
        (x1 + 46, y0 + 7),
        font.pos(Pos::new(HPos::Left, VPos::Center)),
    ))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scale_is_diverging_and_white_at_zero() {
        assert_eq!(color_of(0.0, 2.0), RGBColor(255, 255, 255));
        assert_eq!(color_of(2.0, 2.0), RGBColor(5, 113, 176));
        assert_eq!(color_of(-5.0, 2.0), RGBColor(202, 0, 32), "clamped");
        assert_eq!(color_of(f64::NAN, 2.0), RGBColor(255, 255, 255));
    }

    #[test]
    fn a_long_subtitle_is_wrapped_to_the_width_and_the_head_grows() {
        let mut h = Heatmap {
            title: "t".into(),
            subtitle: "short".into(),
            scale_label: "gain".into(),
            panels: vec![],
            columns: 1,
        };
        assert_eq!(h.subtitle_lines(), ["short"]);
        let one_line = h.size().1;
        h.subtitle = "gain = mean return over all episodes minus no_transfer's · ".repeat(6);
        let lines = h.subtitle_lines();
        let max = ((h.width() - 40) / CHAR_W) as usize;
        assert!(lines.len() > 1);
        assert!(lines.iter().all(|l| l.chars().count() <= max), "{lines:?}");
        assert_eq!(lines.join(" "), h.subtitle, "no word lost");
        assert_eq!(h.size().1, one_line + LINE * (lines.len() as u32 - 1));
    }
}
