//! Reading and checking a run's CSVs (the episode rows and the greedy
//! evaluations; the columns and checks are documented in [`super::results`]).

use crate::error::{Error, Result};
use crate::learn::student::{EpisodeRow, EvalRow};
use std::path::Path;

/// The columns every run CSV must have (the names of [`crate::learn::student::CSV_HEADER`]).
pub const CSV_COLUMNS: [&str; 8] = [
    "episode",
    "return",
    "steps",
    "cumulative_steps",
    "success",
    "final_dfa_state",
    "intrinsic_return",
    "mean_trust",
];

/// Reads a run's greedy-evaluation CSV (see the module doc).
pub fn read_eval_csv(path: &Path) -> Result<Vec<EvalRow>> {
    let file = path.display().to_string();
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| csv_error(&file, e))?;
    let mut rows: Vec<EvalRow> = Vec::new();
    for (i, r) in reader.deserialize::<EvalRow>().enumerate() {
        let r = r.map_err(|e| csv_error(&file, e))?;
        let line = i + 2;
        let bad = |what: &str| Error::Input(format!("{file}:{line}: {what}"));
        if !r.ret.is_finite() || !r.steps.is_finite() || r.steps < 0.0 {
            return Err(bad("return and steps must be finite (steps >= 0)"));
        }
        if !(0.0..=1.0).contains(&r.success_rate) {
            return Err(bad("success_rate must be in [0, 1]"));
        }
        if rows.last().is_some_and(|p| p.episode >= r.episode) {
            return Err(bad("episodes must increase from row to row"));
        }
        rows.push(r);
    }
    Ok(rows)
}

/// Reads and checks the rows of a run CSV from `input`; `file` names it in
/// errors (`file:line: column `name`: …`).
pub fn read_rows(input: impl std::io::Read, file: &str) -> Result<Vec<EpisodeRow>> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(input);
    let headers = reader.headers().map_err(|e| csv_error(file, e))?.clone();
    check_header(&headers, file)?;
    let mut rows: Vec<EpisodeRow> = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| csv_error(file, e))?;
        let line = record.position().map_or(0, csv::Position::line);
        let at = |msg: String| Error::Input(format!("{file}:{line}: {msg}"));
        let row: EpisodeRow = record
            .deserialize(Some(&headers))
            .map_err(|e| at(field_error(&headers, &record, &e)))?;
        check_row(&row, rows.last()).map_err(at)?;
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(Error::Input(format!("{file}: no episodes (only a header)")));
    }
    Ok(rows)
}

/// Every column of [`CSV_COLUMNS`] is in the header.
fn check_header(headers: &csv::StringRecord, file: &str) -> Result<()> {
    if headers.iter().all(str::is_empty) {
        return Err(Error::Input(format!(
            "{file}: empty file (expected a CSV header)"
        )));
    }
    match CSV_COLUMNS
        .iter()
        .find(|c| !headers.iter().any(|h| h == **c))
    {
        Some(name) => Err(Error::Input(format!(
            "{file}:1: missing column `{name}` (expected columns: {})",
            CSV_COLUMNS.join(",")
        ))),
        None => Ok(()),
    }
}

/// A record-level error of the `csv` reader (fields per row, UTF-8, I/O).
fn csv_error(file: &str, e: csv::Error) -> Error {
    let line = e.position().map_or(0, csv::Position::line);
    match e.into_kind() {
        csv::ErrorKind::Io(e) => Error::io(format!("reading {file}"), e),
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => Error::Input(format!(
            "{file}:{line}: {len} fields, the header has {expected_len}"
        )),
        csv::ErrorKind::Utf8 { err, .. } => Error::Input(format!(
            "{file}:{line}: field {}: not valid UTF-8",
            err.field() + 1
        )),
        other => Error::Input(format!("{file}:{line}: {other:?}")),
    }
}

/// The message for a field that does not deserialize into [`EpisodeRow`]:
/// the column, its text and the type it must have.
fn field_error(headers: &csv::StringRecord, record: &csv::StringRecord, e: &csv::Error) -> String {
    let csv::ErrorKind::Deserialize { err, .. } = e.kind() else {
        return e.to_string();
    };
    let Some(i) = err.field().map(|i| i as usize) else {
        return err.kind().to_string();
    };
    let column = headers.get(i).unwrap_or("?");
    let text = record.get(i).unwrap_or("");
    let want = match column {
        "return" | "intrinsic_return" | "mean_trust" => "a number",
        "success" => "0 or 1",
        "final_dfa_state" => "text",
        _ => "a non-negative integer",
    };
    format!("column `{column}`: `{text}` is not {want}")
}

/// The checks of one row against the row before (see the module doc).
fn check_row(row: &EpisodeRow, prev: Option<&EpisodeRow>) -> std::result::Result<(), String> {
    let index = prev.map_or(0, |p| p.episode + 1);
    if row.episode != index {
        return Err(format!(
            "column `episode`: expected episode {index} (episodes are numbered from 0, consecutively), found {}",
            row.episode
        ));
    }
    finite("return", row.ret)?;
    let expected = prev
        .map_or(0, |p| p.cumulative_steps)
        .checked_add(row.steps);
    if expected != Some(row.cumulative_steps) {
        return Err(format!(
            "column `cumulative_steps`: {} is not the running sum of `steps` ({})",
            row.cumulative_steps,
            expected.map_or("overflow".to_string(), |x| x.to_string())
        ));
    }
    if row.success > 1 {
        return Err(format!("column `success`: `{}` is not 0 or 1", row.success));
    }
    if let Some(t) = row.mean_trust {
        finite("mean_trust", t)?;
        if !(0.0..=1.0).contains(&t) {
            return Err(format!(
                "column `mean_trust`: {t} is out of range: must be in [0, 1]"
            ));
        }
    }
    finite("intrinsic_return", row.intrinsic_return)
}

fn finite(column: &str, v: f64) -> std::result::Result<(), String> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(format!("column `{column}`: {v} is not finite"))
    }
}
