//! Pictures of an environment variant's world ([`Scene`]) with an optional
//! rollout path, as SVG or PNG (by the output's extension), for `cadent render`;
//! and the same world with the agent as RGB pixels in memory
//! ([`render_rgb`], the Python package's `rgb_array` frames).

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

/// The colour of a scene box of `kind`.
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

/// An error unless the scene's bounds are a finite, non-empty rectangle.
fn check_bounds(scene: &Scene) -> Result<()> {
    let (x0, y0, x1, y1) = scene.bounds;
    if !(x0.is_finite() && y0.is_finite() && x1.is_finite() && y1.is_finite() && x1 > x0 && y1 > y0)
    {
        return Err(Error::Other(format!(
            "scene bounds {:?} are not a valid rectangle",
            scene.bounds
        )));
    }
    Ok(())
}

/// The colour of the agent's disc in [`render_rgb`].
pub const AGENT_COLOR: RGBColor = RGBColor(255, 200, 0);

/// The world of `scene` and the agent at `agent` (world coordinates; not
/// drawn when `None` or not finite) as RGB pixels, row by row from the top:
/// `(pixels, height, width)`, `width` clamped to 16–4096 and the height
/// following the world's aspect ratio. The same boxes, terrain and markers
/// as [`render_scene`], filling the whole frame (no title, axes or legend,
/// so no fonts are needed); the agent is a gold disc with a black rim.
pub fn render_rgb(
    scene: &Scene,
    agent: Option<(f64, f64)>,
    width: u32,
) -> Result<(Vec<u8>, u32, u32)> {
    check_bounds(scene)?;
    let (x0, y0, x1, y1) = scene.bounds;
    let w = width.clamp(16, 4096);
    let h = ((w as f64 * (y1 - y0) / (x1 - x0)).round() as u32).clamp(16, 4096);
    let mut buf = vec![255u8; (w as usize) * (h as usize) * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let e = |x: DrawingAreaErrorKind<_>| Error::Other(format!("drawing a frame: {x}"));
        let mut chart = ChartBuilder::on(&root)
            .margin(0)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        draw_world(&mut chart, scene, &[]).map_err(e)?;
        draw_markers(&mut chart, scene).map_err(e)?;
        if let Some(p) = agent.filter(|(x, y)| x.is_finite() && y.is_finite()) {
            let r = (w / 60).max(4);
            chart
                .draw_series([
                    Circle::new(p, r, AGENT_COLOR.filled()),
                    Circle::new(p, r, BLACK.stroke_width(1)),
                ])
                .map_err(e)?;
        }
        root.present().map_err(e)?;
    }
    Ok((buf, h, w))
}

/// Draws `scene` (and `path`, the agent's positions) to `out` (.svg or .png), atomically.
pub fn render_scene(scene: &Scene, path: &[(f64, f64)], title: &str, out: &Path) -> Result<()> {
    check_bounds(scene)?;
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

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Scene {
        Scene {
            bounds: (0.0, 0.0, 4.0, 2.0),
            boxes: vec![(0.0, 0.0, 1.0, 2.0, "wall".into())],
            polylines: Vec::new(),
            markers: vec![(3.0, 1.0, "goal".into())],
            position_dims: (0, 1),
        }
    }

    fn pixel(buf: &[u8], w: u32, x: u32, y: u32) -> (u8, u8, u8) {
        let i = ((y * w + x) * 3) as usize;
        (buf[i], buf[i + 1], buf[i + 2])
    }

    #[test]
    fn rgb_frames_draw_the_scene_and_the_agent() {
        let (buf, h, w) = render_rgb(&scene(), Some((2.0, 1.0)), 200).unwrap();
        assert_eq!((h, w), (100, 200), "the world's aspect ratio");
        assert_eq!(buf.len(), 200 * 100 * 3);
        let c = color_of("wall");
        assert_eq!(pixel(&buf, w, 10, 50), (c.0, c.1, c.2), "the wall box");
        assert_eq!(pixel(&buf, w, 100, 50), (255, 200, 0), "the agent");
        let m = marker_color(0);
        assert_eq!(pixel(&buf, w, 150, 50), (m.0, m.1, m.2), "the marker");
        assert_eq!(pixel(&buf, w, 120, 10), (255, 255, 255), "background");
        let (without, _, _) = render_rgb(&scene(), None, 200).unwrap();
        assert_eq!(pixel(&without, w, 100, 50), (255, 255, 255));
        let (nan, _, _) = render_rgb(&scene(), Some((f64::NAN, 1.0)), 200).unwrap();
        assert_eq!(nan, without, "a non-finite position draws no agent");
    }

    #[test]
    fn rgb_frames_refuse_a_degenerate_world() {
        let mut s = scene();
        s.bounds = (0.0, 0.0, 0.0, 1.0);
        assert!(render_rgb(&s, None, 100).is_err());
        assert_eq!(render_rgb(&scene(), None, 1).unwrap().2, 16);
    }
}
