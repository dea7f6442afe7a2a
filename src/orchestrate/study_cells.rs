//! The cells of a study: a grid, a zip, sampled contexts, or the two
//! teachers of the misleading-teacher study ([`super::study`]).

use super::study::{value_text, StudyCell};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The cells of a grid over `axes` (`(key, values)`), the first key slowest.
pub fn grid_cells(axes: &[(String, Vec<f64>)]) -> Vec<StudyCell> {
    let mut cells = vec![Vec::<f64>::new()];
    for (_, values) in axes {
        cells = cells
            .into_iter()
            .flat_map(|c| {
                values.iter().map(move |&v| {
                    let mut c = c.clone();
                    c.push(v);
                    c
                })
            })
            .collect();
    }
    let keys: Vec<&str> = axes.iter().map(|(k, _)| k.as_str()).collect();
    cells.into_iter().map(|v| cell(&keys, v)).collect()
}

/// The cells of `axes` paired element by element (equal lengths checked by the caller).
pub fn zip_cells(axes: &[(String, Vec<f64>)]) -> Vec<StudyCell> {
    let keys: Vec<&str> = axes.iter().map(|(k, _)| k.as_str()).collect();
    let n = axes.first().map_or(0, |a| a.1.len());
    (0..n)
        .map(|i| cell(&keys, axes.iter().map(|a| a.1[i]).collect()))
        .collect()
}

/// `n` contexts drawn uniformly from each key's `[lo, hi)` (keys in order,
/// one draw each per context) from ChaCha8 seeded with `seed`.
pub fn sample_cells(ranges: &[(String, (f64, f64))], n: usize, seed: u64) -> Vec<StudyCell> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let keys: Vec<&str> = ranges.iter().map(|(k, _)| k.as_str()).collect();
    (0..n)
        .map(|_| {
            let values = ranges
                .iter()
                .map(|(_, (lo, hi))| lo + rng.random::<f64>() * (hi - lo))
                .collect();
            cell(&keys, values)
        })
        .collect()
}

fn cell(keys: &[&str], values: Vec<f64>) -> StudyCell {
    let parts: Vec<String> = keys
        .iter()
        .zip(&values)
        .map(|(k, v)| format!("{k}={}", value_text(*v)))
        .collect();
    StudyCell {
        label: parts.join(","),
        overrides: parts,
        values,
    }
}

/// The two cells of a misleading-teacher study.
pub fn misleading_cells(source_overrides: &[String]) -> Vec<StudyCell> {
    vec![
        StudyCell {
            label: "good".into(),
            overrides: vec![],
            values: vec![],
        },
        StudyCell {
            label: "misleading".into(),
            overrides: source_overrides.to_vec(),
            values: vec![],
        },
    ]
}
