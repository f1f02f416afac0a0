//! The measured record: a CSV with a `t_s` column and signal columns, checked row by row.
//!
//! Rules (each refusal names the row, counted as the file's line with the header on line 1,
//! and the column):
//! - the header names `t_s` and every requested column, each once;
//! - every cell is a finite number (no NaN, no ±inf, no empty cell), every row has as many
//!   cells as the header;
//! - times strictly increase, with uniform steps: every step within [`STEP_TOLERANCE`] of the
//!   mean step;
//! - at least [`MIN_ROWS`] rows in the retained window, at most [`MAX_ROWS`] in the file, and the
//!   file at most [`MAX_RECORD_BYTES`] (checked before reading: exports of long runs reach tens
//!   of MB).

use crate::error::InputError;

/// Largest record file (bytes): 256 MiB.
pub const MAX_RECORD_BYTES: u64 = 256 * 1024 * 1024;
/// Most data rows of a record.
pub const MAX_ROWS: usize = 4_000_000;
/// Fewest rows in the retained window.
pub const MIN_ROWS: usize = 40;
/// Largest relative deviation of a time step from the mean step.
pub const STEP_TOLERANCE: f64 = 1e-3;
/// The time column.
pub const TIME_COLUMN: &str = "t_s";

/// A parsed, checked record.
#[derive(Debug, Clone)]
pub struct Record {
    /// Column names as in the header.
    pub names: Vec<String>,
    /// Sample times (s), strictly increasing, uniform.
    pub t: Vec<f64>,
    /// One vector per column of `names` (the time column included).
    pub columns: Vec<Vec<f64>>,
    /// The file line of each row (header: line 1).
    pub lines: Vec<usize>,
}

impl Record {
    /// The samples of column `name`, or the missing-column error.
    pub fn column(&self, name: &str) -> Result<&[f64], InputError> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
            .ok_or_else(|| missing(name, &self.names))
    }

    /// The mean sample step (s).
    pub fn dt(&self) -> f64 {
        (self.t[self.t.len() - 1] - self.t[0]) / (self.t.len() - 1) as f64
    }

    /// Rows with from ≤ t ≤ to, at least [`MIN_ROWS`] of them.
    pub fn window(&self, from: Option<f64>, to: Option<f64>) -> Result<(usize, usize), InputError> {
        let lo = from.unwrap_or(f64::NEG_INFINITY);
        let hi = to.unwrap_or(f64::INFINITY);
        if lo >= hi {
            return Err(InputError::new(
                "--from/--to",
                format!("{lo}..{hi}"),
                "--from must be below --to",
            ));
        }
        let start = self.t.partition_point(|&t| t < lo);
        let end = self.t.partition_point(|&t| t <= hi);
        if end.saturating_sub(start) < MIN_ROWS {
            return Err(InputError::new(
                "--from/--to",
                format!("{lo}..{hi}"),
                format!(
                    "keeps {} rows of the record (t_s {}..{}); at least {MIN_ROWS} needed",
                    end.saturating_sub(start),
                    self.t[0],
                    self.t[self.t.len() - 1]
                ),
            ));
        }
        Ok((start, end))
    }
}

fn missing(name: &str, names: &[String]) -> InputError {
    InputError::new(
        format!("column {name}"),
        "",
        format!("is missing (the header has {})", names.join(",")),
    )
}

fn at(line: usize, column: &str) -> String {
    format!("row {line}, column {column}")
}

/// Parses and checks a record; `required` are the columns that must be present.
///
/// ```
/// let r = psc::internals::identify::record::parse_record("t_s,y\n0,1\n0.5,2\n", &["y"], 2).unwrap();
/// assert_eq!(r.t, vec![0.0, 0.5]);
/// let e = psc::internals::identify::record::parse_record("t_s,y\n0,1\n0.5,NaN\n", &["y"], 2).unwrap_err();
/// assert_eq!(e.path, "row 3, column y");
/// ```
pub fn parse_record(text: &str, required: &[&str], min_rows: usize) -> Result<Record, InputError> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let (_, header) = lines
        .next()
        .ok_or_else(|| InputError::new("row 1", "", "the record is empty (no header)"))?;
    let names: Vec<String> = header
        .trim_start_matches('\u{feff}')
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            return Err(InputError::new(
                at(1, n),
                n.as_str(),
                "names a column twice",
            ));
        }
    }
    let time = names
        .iter()
        .position(|n| n == TIME_COLUMN)
        .ok_or_else(|| missing(TIME_COLUMN, &names))?;
    for r in required {
        if !names.iter().any(|n| n == r) {
            return Err(missing(r, &names));
        }
    }
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut rows = Vec::new();
    for (line, text) in lines {
        if text.trim().is_empty() {
            continue;
        }
        if rows.len() == MAX_ROWS {
            return Err(InputError::new(
                format!("row {line}"),
                "",
                format!("the record has more than {MAX_ROWS} rows"),
            ));
        }
        let cells: Vec<&str> = text.split(',').collect();
        if cells.len() != names.len() {
            return Err(InputError::new(
                format!("row {line}"),
                text.chars().take(80).collect::<String>(),
                format!("has {} cells, the header {}", cells.len(), names.len()),
            ));
        }
        for (k, cell) in cells.iter().enumerate() {
            let v: f64 = cell
                .trim()
                .parse()
                .map_err(|_| InputError::new(at(line, &names[k]), *cell, "must be a number"))?;
            if !v.is_finite() {
                return Err(InputError::new(
                    at(line, &names[k]),
                    *cell,
                    "must be finite (no NaN or infinity)",
                ));
            }
            columns[k].push(v);
        }
        rows.push(line);
    }
    if rows.len() < min_rows {
        return Err(InputError::new(
            format!("row {}", rows.last().map_or(2, |l| l + 1)),
            "",
            format!(
                "the record has {} rows; at least {min_rows} needed",
                rows.len()
            ),
        ));
    }
    let t = columns[time].clone();
    for i in 1..t.len() {
        if t[i] <= t[i - 1] {
            let what = if t[i] == t[i - 1] {
                "repeats the time before it"
            } else {
                "is before the time before it"
            };
            return Err(InputError::new(
                at(rows[i], TIME_COLUMN),
                t[i].to_string(),
                format!("{what} ({}): times must strictly increase", t[i - 1]),
            ));
        }
    }
    if t.len() >= 2 {
        let mean = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
        for i in 1..t.len() {
            let step = t[i] - t[i - 1];
            if (step - mean).abs() > STEP_TOLERANCE * mean {
                return Err(InputError::new(
                    at(rows[i], TIME_COLUMN),
                    t[i].to_string(),
                    format!(
                        "the step {step} s from the row before is not the record's mean step {mean} s within {STEP_TOLERANCE} of it: the sampling must be uniform"
                    ),
                ));
            }
        }
    }
    Ok(Record {
        names,
        t,
        columns,
        lines: rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uniform(n: usize, bad: Option<(usize, &str)>) -> String {
        let mut s = String::from("t_s,y\n");
        for i in 0..n {
            match bad {
                Some((k, text)) if k == i => s.push_str(text),
                _ => s.push_str(&format!("{},{}", i as f64 * 0.01, (i as f64).sin())),
            }
            s.push('\n');
        }
        s
    }

    #[test]
    fn each_bad_row_is_named_with_its_column() {
        let cases = [
            (
                uniform(50, Some((10, "0.09,1"))),
                "row 12, column t_s",
                "repeats",
            ),
            (
                uniform(50, Some((10, "0.05,1"))),
                "row 12, column t_s",
                "before",
            ),
            (
                uniform(50, Some((10, "0.1015,1"))),
                "row 12, column t_s",
                "uniform",
            ),
            (
                uniform(50, Some((7, "0.07,NaN"))),
                "row 9, column y",
                "finite",
            ),
            (
                uniform(50, Some((7, "0.07,abc"))),
                "row 9, column y",
                "number",
            ),
            (uniform(50, Some((7, "0.07,"))), "row 9, column y", "number"),
            (uniform(50, Some((7, "0.07"))), "row 9", "cells"),
        ];
        for (text, path, word) in cases {
            let e = parse_record(&text, &["y"], 2).unwrap_err();
            assert_eq!(e.path, path, "{e}");
            assert!(e.allowed.contains(word), "{e}");
        }
        let e = parse_record(&uniform(50, None), &["theta_rad"], 2).unwrap_err();
        assert_eq!(e.path, "column theta_rad");
        assert!(e.allowed.contains("missing"), "{e}");
        let e = parse_record("y\n1\n2\n", &[], 2).unwrap_err();
        assert_eq!(e.path, "column t_s");
        // jitter inside the tolerance is accepted
        assert!(parse_record(&uniform(50, Some((10, "0.10000005,1"))), &["y"], 2).is_ok());
    }

    #[test]
    fn window_keeps_enough_rows() {
        let r = parse_record(&uniform(100, None), &["y"], 2).unwrap();
        assert_eq!(r.window(Some(0.2), None).unwrap(), (20, 100));
        assert!(r.window(Some(0.8), None).is_err());
        assert!(r.window(Some(0.5), Some(0.4)).is_err());
    }
}
