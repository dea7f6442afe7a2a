//! Number and interval formats of `summary.md`.

use crate::analysis::stats::{Interval, MeanSe};
use crate::analysis::summary::EnvSummary;
use crate::method::table as methods;

pub(super) fn num(x: f64) -> String {
    if x.abs() >= 1000.0 {
        group(x.round() as i64)
    } else {
        format!("{x:.2}")
    }
}

pub(super) fn signed(x: f64) -> String {
    if x >= 0.0 {
        format!("+{}", num(x))
    } else {
        num(x)
    }
}

pub(super) fn group(v: i64) -> String {
    let digits = v.unsigned_abs().to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    if v < 0 {
        format!("-{out}")
    } else {
        out
    }
}

pub(super) fn pct(x: f64) -> String {
    format!("{:.0}%", x * 100.0)
}

pub(super) fn mean_se(m: &MeanSe) -> String {
    format!("{} ± {}", num(m.mean), num(m.se))
}

pub(super) fn interval(iv: &Option<Interval>, f: fn(f64) -> String) -> String {
    match iv {
        Some(iv) => format!("{} [{}, {}]", f(iv.estimate), f(iv.low), f(iv.high)),
        None => "—".to_string(),
    }
}

/// A method's label in `e`: its legend label (which marks an external
/// method), else the method table's display name.
pub(super) fn label(e: &EnvSummary, name: &str) -> String {
    e.method(name).map_or_else(
        || methods::display_name(name).to_string(),
        |m| m.display.clone(),
    )
}

/// Steps as a grouped integer.
pub(super) fn steps(x: f64) -> String {
    group(x.round() as i64)
}

/// A ratio with two decimals.
pub(super) fn ratio(x: f64) -> String {
    format!("{x:.2}")
}

/// A probability with two decimals.
pub(super) fn prob(x: f64) -> String {
    format!("{x:.2}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_formats() {
        assert_eq!(group(1234567), "1,234,567");
        assert_eq!(group(-1000), "-1,000");
        assert_eq!(group(999), "999");
        assert_eq!(num(12.345), "12.35");
        assert_eq!(num(123456.4), "123,456");
        assert_eq!(pct(0.456), "46%");
        assert_eq!(signed(1.5), "+1.50");
    }
}
