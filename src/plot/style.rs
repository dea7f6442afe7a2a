//! Colours, fonts, sizes and number formats shared by every figure.

use crate::analysis::stats::fnv1a;
use plotters::style::RGBColor;

/// Font family of all text.
pub const FONT: &str = "sans-serif";
/// Font sizes (pixels): figure title, subtitle, panel title, axis
/// descriptions, tick labels, legend.
pub const TITLE_SIZE: u32 = 24;
pub const SUBTITLE_SIZE: u32 = 16;
pub const PANEL_TITLE_SIZE: u32 = 19;
pub const AXIS_DESC_SIZE: u32 = 17;
pub const TICK_SIZE: u32 = 14;
pub const LEGEND_SIZE: u32 = 15;
/// Figure width and height of one panel (pixels).
pub const WIDTH: u32 = 1200;
pub const PANEL_HEIGHT: u32 = 600;
/// Width of the legend strip right of each panel (pixels).
pub const LEGEND_WIDTH: u32 = 270;
/// Opacity of the standard-error band.
pub const BAND_ALPHA: f64 = 0.18;
/// Text colour of subtitles.
pub const SUBTLE: RGBColor = RGBColor(70, 70, 70);

/// Colours for methods outside the method table (e.g. a method written in
/// Python and recorded with `cadent.Recorder`), picked by a stable hash of
/// the name; none of them is a table method's colour.
const EXTRA_COLORS: [RGBColor; 3] = [
    RGBColor(199, 199, 199),
    RGBColor(158, 218, 229),
    RGBColor(247, 182, 210),
];

/// The colour of a method: its method-table row's (the same method has the
/// same colour in every figure), else one of [`EXTRA_COLORS`].
pub fn method_color(name: &str) -> RGBColor {
    match crate::method::info(name) {
        Some(m) => {
            let (r, g, b) = m.color;
            RGBColor(r, g, b)
        }
        None => EXTRA_COLORS[(fnv1a(name) % EXTRA_COLORS.len() as u64) as usize],
    }
}

/// Colour of threshold lines.
pub const THRESHOLD_COLOR: RGBColor = RGBColor(90, 90, 90);

/// Tick label: `12k`, `1.5M` for large magnitudes, otherwise at most two
/// decimals with trailing zeros removed.
pub fn tick_label(v: f64) -> String {
    let a = v.abs();
    let (x, suffix) = if a >= 1e9 {
        (v / 1e9, "G")
    } else if a >= 1e6 {
        (v / 1e6, "M")
    } else if a >= 1e4 {
        (v / 1e3, "k")
    } else {
        (v, "")
    };
    let mut s = format!("{x:.2}");
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" {
        s = "0".into();
    }
    s + suffix
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::METHODS;

    #[test]
    fn tick_labels() {
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(tick_label(-0.0001), "0");
        assert_eq!(tick_label(12.5), "12.5");
        assert_eq!(tick_label(-20.0), "-20");
        assert_eq!(tick_label(25_000.0), "25k");
        assert_eq!(tick_label(1_500_000.0), "1.5M");
    }

    #[test]
    fn colours_are_distinct_and_stable() {
        let seen: Vec<RGBColor> = METHODS.iter().map(|m| method_color(m.name)).collect();
        for (i, c) in seen.iter().enumerate() {
            assert!(
                !seen[..i].contains(c),
                "{} shares a colour",
                METHODS[i].name
            );
            assert!(!EXTRA_COLORS.contains(c));
        }
        assert_eq!(method_color("my_method"), method_color("my_method"));
    }
}
