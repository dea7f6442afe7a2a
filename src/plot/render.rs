//! Pictures of an environment variant's world ([`Scene`]) with an optional
//! rollout path, as SVG or PNG (by the output's extension), for `cadent render`.

use crate::env::Scene;
use crate::error::{Error, Result};
use crate::store::atomic_write;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Image formats `render` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    Svg,
    Png,
}

impl ImageFormat {
    /// From a file extension; anything else is an input error naming the allowed ones.
    pub fn from_path(p: &Path) -> Result<Self> {
        match p
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("svg") => Ok(ImageFormat::Svg),
            Some("png") => Ok(ImageFormat::Png),
            _ => Err(Error::Input(format!(
                "{}: unsupported image type; use a file name ending in .svg or .png",
                p.display()
            ))),
        }
    }
}

/// The colour of a scene box of `kind` (`cadent render` and the Python
/// package's `rgb_array` frames).
pub fn color_of(kind: &str) -> RGBColor {
    match kind {
        "wall" => RGBColor(60, 60, 60),
        "water" | "river" => RGBColor(110, 160, 230),
        "shelf" => RGBColor(170, 120, 70),
        "ground" | "terrain" => RGBColor(120, 100, 70),
        _ => RGBColor(150, 150, 150),
    }
}

/// The colour of a scene's `i`-th marker.
pub fn marker_color(i: usize) -> RGBColor {
    const P: [RGBColor; 8] = [
        RGBColor(228, 26, 28),
        RGBColor(55, 126, 184),
        RGBColor(77, 175, 74),
        RGBColor(152, 78, 163),
        RGBColor(255, 127, 0),
        RGBColor(166, 86, 40),
        RGBColor(247, 129, 191),
        RGBColor(0, 150, 150),
    ];
    P[i % P.len()]
}

/// The chart of a scene: its bounds as axes, with `title` above.
type SceneChart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    scene: &Scene,
    path: &[(f64, f64)],
    title: &str,
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (x0, y0, x1, y1) = scene.bounds;
    // Long titles (with a rollout summary) get a smaller font so they fit the width.
    let width = root.dim_in_pixel().0 as f64;
    let font = (1.8 * width / title.chars().count().max(1) as f64).clamp(11.0, 18.0);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", font))
        .margin(12)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x")
        .y_desc("y")
        .draw()
        .map_err(e)?;
    draw_world(&mut chart, scene, path).map_err(e)?;
    draw_markers(&mut chart, scene).map_err(e)?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// The boxes and terrain lines of the scene, then the rollout path.
fn draw_world<DB: DrawingBackend>(
    chart: &mut SceneChart<'_, DB>,
    scene: &Scene,
    path: &[(f64, f64)],
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart.draw_series(
        scene
            .boxes
            .iter()
            .map(|(a, b, c, d, k)| Rectangle::new([(*a, *b), (*c, *d)], color_of(k).filled())),
    )?;
    for line in &scene.polylines {
        chart.draw_series(LineSeries::new(
            line.iter().copied(),
            color_of("terrain").stroke_width(3),
        ))?;
    }
    if path.len() > 1 {
        chart
            .draw_series(LineSeries::new(
                path.iter().copied(),
                RGBColor(220, 20, 60).stroke_width(2),
            ))?
            .label("rollout")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(220, 20, 60)));
    }
    Ok(())
}

/// The markers, one colour and legend entry per marker name (in order of
/// first appearance).
fn draw_markers<DB: DrawingBackend>(
    chart: &mut SceneChart<'_, DB>,
    scene: &Scene,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let mut names: Vec<&str> = Vec::new();
    for (_, _, n) in &scene.markers {
        if !names.contains(&n.as_str()) {
            names.push(n);
        }
    }
    for (i, name) in names.iter().enumerate() {
        let c = marker_color(i);
        let pts: Vec<(f64, f64)> = scene
            .markers
            .iter()
            .filter(|m| m.2 == *name)
            .map(|m| (m.0, m.1))
            .collect();
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 6, c.filled())))?
            .label(name.to_string())
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
    }
    Ok(())
}

/// Pixel size keeping the world's aspect ratio.
fn size_for(scene: &Scene) -> (u32, u32) {
    let (x0, y0, x1, y1) = scene.bounds;
    let (w, h) = ((x1 - x0).abs().max(1e-9), (y1 - y0).abs().max(1e-9));
    let width = 900.0;
    let height = (width * h / w).clamp(320.0, 1100.0);
    (width as u32, height as u32 + 60)
}

/// Draws `scene` (and `path`, the agent's positions) to `out` (.svg or .png), atomically.
pub fn render_scene(scene: &Scene, path: &[(f64, f64)], title: &str, out: &Path) -> Result<()> {
    let (x0, y0, x1, y1) = scene.bounds;
    if !(x0.is_finite() && y0.is_finite() && x1.is_finite() && y1.is_finite() && x1 > x0 && y1 > y0)
    {
        return Err(Error::Other(format!(
            "scene bounds {:?} are not a valid rectangle",
            scene.bounds
        )));
    }
    let size = size_for(scene);
    match ImageFormat::from_path(out)? {
        ImageFormat::Svg => {
            let mut svg = String::new();
            draw(
                SVGBackend::with_string(&mut svg, size).into_drawing_area(),
                scene,
                path,
                title,
            )
            .map_err(Error::Other)?;
            atomic_write(out, svg.as_bytes())
        }
        ImageFormat::Png => {
            let dir = out
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            std::fs::create_dir_all(dir)
                .map_err(|e| Error::io(format!("creating {}", dir.display()), e))?;
            let tmp = dir.join(format!(".render-{}.png", std::process::id()));
            draw(
                BitMapBackend::new(&tmp, size).into_drawing_area(),
                scene,
                path,
                title,
            )
            .map_err(Error::Other)?;
            std::fs::rename(&tmp, out)
                .map_err(|e| Error::io(format!("renaming to {}", out.display()), e))
        }
    }
}
