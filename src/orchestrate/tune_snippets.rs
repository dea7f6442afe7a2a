//! What `cadent tune` prints for the environment file: the chosen values
//! as `[transfer.<method>]` tables and the `[selection]` table, rounded as
//! they are pasted ([`super::tune`] runs and scores the search).

use super::tune::{Trial, TuneReport};

/// The best values as TOML tables to paste into the environment file.
pub fn toml_snippet(r: &TuneReport) -> String {
    let mut s = String::new();
    for (m, i) in &r.best {
        let t = &r.trials[*i];
        let off = if t.is_off() {
            "; trial 0: off, the transfer strength at 0 wins"
        } else {
            ""
        };
        s.push_str(&format!(
            "# chosen by `cadent tune {}` on {}: mean return {:.3} ± {:.3} (no_transfer {:.3}){off}\n[transfer.{}]\n",
            r.env,
            r.where_label(),
            t.mean,
            t.standard_error,
            r.no_transfer.mean,
            m.name()
        ));
        for (k, v) in &t.values {
            s.push_str(&format!("{k} = {}\n", round_value(*v)));
        }
        s.push('\n');
    }
    s
}

/// The `[selection]` table to paste into the environment file: the tuning
/// score of every reference and of every method's chosen trial (what the
/// report picks "strongest baseline" and "best transfer method" by, on
/// these seeds and not on the evaluation's), the steps each method's search
/// used, and the methods whose search chose trial 0 (off).
pub fn selection_snippet(r: &TuneReport) -> String {
    let mut s = format!(
        "# chosen by `cadent tune {}` ({} trial{} per method, trial 0 off)\n[selection]\nruns = \"tuning {}, {} episodes\"\n",
        r.env,
        r.trials_per_method,
        if r.trials_per_method == 1 { "" } else { "s" },
        r.where_label(),
        r.episodes
    );
    let chosen: Vec<&Trial> = r.best.iter().map(|(_, i)| &r.trials[*i]).collect();
    let off: Vec<String> = chosen
        .iter()
        .filter(|t| t.is_off())
        .map(|t| format!("\"{}\"", t.method.name()))
        .collect();
    if !off.is_empty() {
        s.push_str(&format!("off = [{}]\n", off.join(", ")));
    }
    let refs = std::iter::once(&r.no_transfer).chain(&r.references);
    s.push_str("\n[selection.score]\n");
    for t in refs.clone().chain(chosen.iter().copied()) {
        s.push_str(&format!("{} = {}\n", t.method.name(), round_score(t.mean)));
    }
    s.push_str("\n[selection.samples]\n");
    for t in refs {
        s.push_str(&format!("{} = {}\n", t.method.name(), t.samples));
    }
    for (m, _) in &r.best {
        let total: u64 = r
            .trials
            .iter()
            .filter(|t| t.method == *m)
            .map(|t| t.samples)
            .sum();
        s.push_str(&format!("{} = {total}\n", m.name()));
    }
    s
}

/// A tuning score as pasted: 3 decimals.
fn round_score(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// A tuned value as pasted: 3 significant digits, and for a decay in
/// (0.9, 1) 3 significant digits of `1 − v` (so 0.99964 stays 0.99964, not 1).
pub fn round_value(v: f64) -> f64 {
    if v > 0.9 && v < 1.0 {
        let c = round_sig(1.0 - v);
        // Printed through the shortest decimal of the complement's digits.
        format!("{}", 1.0 - c)
            .parse::<f64>()
            .map(|x| (x * 1e12).round() / 1e12)
            .unwrap_or(v)
    } else {
        round_sig(v)
    }
}

/// Rounds to 3 significant digits (tuned values are not meaningful beyond that).
pub fn round_sig(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let d = 3 - 1 - v.abs().log10().floor() as i32;
    let f = 10f64.powi(d);
    (v * f).round() / f
}
