//! A figure of stacked panels, each a set of mean lines with shaded ±1
//! standard-error bands and a legend strip on its right, drawn with plotters
//! to SVG (a string, written atomically) or PNG (a file, written through a
//! temporary sibling and renamed).
//!
//! Drawing is a pure function of the [`Figure`]: the same figure gives a
//! byte-identical SVG.

use super::style::*;
use crate::error::{Error, Result};
use crate::store::{atomic_write, temp_path_for};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// One line with its band.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    pub color: RGBColor,
    /// `(x, mean, standard error)`, in increasing `x`.
    pub points: Vec<(f64, f64, f64)>,
    /// Drawn dashed (used for methods whose Q-table is flagged out of range).
    pub dashed: bool,
    /// Drawn as separate points with ±1 SE error bars (no line, no band),
    /// e.g. one point per tuning trial.
    pub markers: bool,
}

/// A horizontal reference line (e.g. the threshold).
#[derive(Debug, Clone, PartialEq)]
pub struct HLine {
    pub label: String,
    pub y: f64,
    pub color: RGBColor,
}

/// One chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Panel caption (may be empty).
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub hlines: Vec<HLine>,
    /// The x values are base-10 logarithms; ticks show the values themselves.
    pub log_x: bool,
}

/// A titled figure of panels in a grid, filled row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub title: String,
    /// Second title line: smoothing window, what the band is, seeds.
    pub subtitle: String,
    pub panels: Vec<Panel>,
    /// Panels per row (1 stacks them vertically).
    pub columns: usize,
}

impl Figure {
    /// A figure with its panels stacked vertically.
    pub fn stacked(title: String, subtitle: String, panels: Vec<Panel>) -> Figure {
        Figure {
            title,
            subtitle,
            panels,
            columns: 1,
        }
    }

    fn grid(&self) -> (usize, usize) {
        let cols = self.columns.clamp(1, self.panels.len().max(1));
        (self.panels.len().max(1).div_ceil(cols), cols)
    }

    /// Pixel size: columns × [`WIDTH`] by title + rows × [`PANEL_HEIGHT`].
    pub fn size(&self) -> (u32, u32) {
        let (rows, cols) = self.grid();
        (cols as u32 * WIDTH, 70 + rows as u32 * PANEL_HEIGHT)
    }

    /// The figure as SVG text.
    pub fn to_svg(&self) -> Result<String> {
        svg_text(self)
    }

    /// Writes the figure as SVG to `path` (atomically).
    pub fn write_svg(&self, path: &Path) -> Result<()> {
        write_svg(self, path)
    }

    /// Writes the figure as PNG to `path` (through a temporary file).
    pub fn write_png(&self, path: &Path) -> Result<()> {
        write_png(self, path)
    }
}

/// A picture that can be drawn on either plotters backend: a [`Figure`] of
/// line panels, a heatmap figure ([`super::heatmap`]), ...
pub trait Drawing {
    /// Pixel size.
    fn size(&self) -> (u32, u32);
    /// Its title (named in drawing errors).
    fn title(&self) -> &str;
    /// Draws it on `root`.
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

impl Drawing for Figure {
    fn size(&self) -> (u32, u32) {
        Figure::size(self)
    }
    fn title(&self) -> &str {
        &self.title
    }
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        draw(self, root)
    }
}

/// `d` as SVG text (the same drawing gives the same bytes).
pub fn svg_text<D: Drawing>(d: &D) -> Result<String> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, d.size()).into_drawing_area();
        d.draw_on(&root)
            .map_err(|e| draw_error(d.title(), "SVG", e))?;
        root.present()
            .map_err(|e| draw_error(d.title(), "SVG", e))?;
    }
    Ok(out)
}

/// Writes `d` as SVG to `path` (atomically).
pub fn write_svg<D: Drawing>(d: &D, path: &Path) -> Result<()> {
    atomic_write(path, svg_text(d)?.as_bytes())
}

/// Writes `d` as PNG to `path` (through a temporary sibling, then renamed).
pub fn write_png<D: Drawing>(d: &D, path: &Path) -> Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent)
            .map_err(|e| Error::io(format!("creating {}", parent.display()), e))?;
    }
    let tmp = temp_path_for(path);
    let drawn = (|| {
        let root = BitMapBackend::new(&tmp, d.size()).into_drawing_area();
        d.draw_on(&root)
            .map_err(|e| draw_error(d.title(), "PNG", e))?;
        root.present().map_err(|e| draw_error(d.title(), "PNG", e))
    })();
    if let Err(e) = drawn {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(format!("writing {}", path.display()), e)
    })
}

fn draw_error(title: &str, what: &str, e: impl std::fmt::Display) -> Error {
    let msg = e.to_string();
    let hint = if msg.to_lowercase().contains("font") {
        " (figures need a system sans-serif font, e.g. DejaVu: install fonts-dejavu-core)"
    } else {
        ""
    };
    Error::Other(format!("drawing {what} figure `{title}`: {msg}{hint}"))
}

/// What drawing on a backend returns.
pub type DrawResult<DB> =
    std::result::Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw<DB: DrawingBackend>(fig: &Figure, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let body = root.titled(
        &fig.title,
        (FONT, TITLE_SIZE).into_font().style(FontStyle::Bold),
    )?;
    let body = if fig.subtitle.is_empty() {
        body
    } else {
        body.titled(
            &fig.subtitle,
            (FONT, SUBTITLE_SIZE).into_font().color(&SUBTLE),
        )?
    };
    let areas = body.split_evenly(fig.grid());
    for (area, panel) in areas.iter().zip(&fig.panels) {
        draw_panel(area, panel)?;
    }
    Ok(())
}

/// The data range of a panel: x exactly, y padded by 5%; a flat or empty
/// range is widened by ±1.
fn ranges(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &panel.series {
        for &(x, m, se) in &s.points {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(m - se);
            y1 = y1.max(m + se);
        }
    }
    for h in &panel.hlines {
        y0 = y0.min(h.y);
        y1 = y1.max(h.y);
    }
    let pad = |lo: f64, hi: f64, frac: f64| {
        if !lo.is_finite() || !hi.is_finite() {
            (0.0, 1.0)
        } else if hi - lo <= f64::EPSILON * hi.abs().max(1.0) {
            (lo - 1.0, hi + 1.0)
        } else {
            let p = frac * (hi - lo);
            (lo - p, hi + p)
        }
    };
    // Separate points get a margin so the outermost stay visible.
    let x_pad = if panel.series.iter().any(|s| s.markers) {
        0.03
    } else {
        0.0
    };
    (pad(x0, x1, x_pad), pad(y0, y1, 0.05))
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &Panel) -> DrawResult<DB> {
    let (w, _) = area.dim_in_pixel();
    let (plot_area, legend_area) = area.split_horizontally(w.saturating_sub(LEGEND_WIDTH) as i32);
    let ((x0, x1), (y0, y1)) = ranges(panel);

    let mut builder = ChartBuilder::on(&plot_area);
    builder
        .margin(14)
        .x_label_area_size(55)
        .y_label_area_size(80);
    if !panel.title.is_empty() {
        builder.caption(&panel.title, (FONT, PANEL_TITLE_SIZE));
    }
    let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1)?;
    let fmt = |v: &f64| tick_label(*v);
    let fmt_x = |v: &f64| {
        if panel.log_x {
            let x = 10f64.powf(*v);
            if x < 0.01 {
                format!("{x:.0e}")
            } else {
                tick_label(x)
            }
        } else {
            tick_label(*v)
        }
    };
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_label_formatter(&fmt_x)
        .y_label_formatter(&fmt)
        .x_labels(8)
        .y_labels(8)
        .max_light_lines(2)
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .label_style((FONT, TICK_SIZE))
        .axis_desc_style((FONT, AXIS_DESC_SIZE))
        .draw()?;

    // Bands first, so that every line stays visible above every band.
    for s in &panel.series {
        if s.markers || s.points.len() < 2 || s.points.iter().all(|p| p.2 == 0.0) {
            continue;
        }
        let mut poly: Vec<(f64, f64)> = s.points.iter().map(|&(x, m, se)| (x, m + se)).collect();
        poly.extend(s.points.iter().rev().map(|&(x, m, se)| (x, m - se)));
        chart.draw_series(std::iter::once(Polygon::new(
            poly,
            s.color.mix(BAND_ALPHA).filled(),
        )))?;
    }
    for h in &panel.hlines {
        chart.draw_series(DashedLineSeries::new(
            vec![(x0, h.y), (x1, h.y)],
            8,
            6,
            h.color.stroke_width(1),
        ))?;
    }
    for s in &panel.series {
        let pts: Vec<(f64, f64)> = s.points.iter().map(|&(x, m, _)| (x, m)).collect();
        if s.markers {
            for &(x, m, se) in &s.points {
                if se > 0.0 {
                    chart.draw_series(std::iter::once(PathElement::new(
                        vec![(x, m - se), (x, m + se)],
                        s.color.mix(0.6).stroke_width(1),
                    )))?;
                }
            }
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, s.color.filled())))?;
        } else if pts.len() == 1 {
            chart.draw_series(std::iter::once(Circle::new(pts[0], 3, s.color.filled())))?;
        } else if s.dashed {
            chart.draw_series(DashedLineSeries::new(pts, 10, 5, s.color.stroke_width(2)))?;
        } else {
            chart.draw_series(LineSeries::new(pts, s.color.stroke_width(2)))?;
        }
    }

    draw_legend(&legend_area, panel)
}

/// Legend entries: a line sample on a band swatch, then the label (split
/// before ` [` onto a second line, so flags stay readable).
fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &Panel) -> DrawResult<DB> {
    let text = (FONT, LEGEND_SIZE).into_font().color(&BLACK);
    let small = (FONT, LEGEND_SIZE - 2).into_font().color(&SUBTLE);
    let left = Pos::new(HPos::Left, VPos::Center);
    let mut y = 60;
    for s in &panel.series {
        area.draw(&Rectangle::new(
            [(6, y - 7), (38, y + 7)],
            s.color.mix(BAND_ALPHA).filled(),
        ))?;
        if s.dashed {
            area.draw(&DashedPathElement::new(
                vec![(6, y), (38, y)],
                6,
                3,
                s.color.stroke_width(3),
            ))?;
        } else {
            area.draw(&PathElement::new(
                vec![(6, y), (38, y)],
                s.color.stroke_width(3),
            ))?;
        }
        let (main, flag) = match s.label.find(" [") {
            Some(i) => (&s.label[..i], Some(&s.label[i + 1..])),
            None => (s.label.as_str(), None),
        };
        area.draw(&Text::new(main.to_string(), (46, y), text.pos(left)))?;
        if let Some(flag) = flag {
            y += 20;
            area.draw(&Text::new(flag.to_string(), (46, y), small.pos(left)))?;
        }
        y += 30;
    }
    for h in &panel.hlines {
        area.draw(&DashedPathElement::new(
            vec![(6, y), (38, y)],
            6,
            4,
            h.color.stroke_width(1),
        ))?;
        area.draw(&Text::new(h.label.clone(), (46, y), small.pos(left)))?;
        y += 30;
    }
    Ok(())
}
