//! The CSV tables of the command: time series written by `simulate` (and by FMU runs), read back by
//! `spectrum` and `plot`; speed tables of `--profile table:FILE`; and any table of numbers or labels
//! written in one piece. Numbers are written in Rust's shortest round-trip form, so a table read back
//! gives the same f64 values.

use crate::error::{Error, Result};
use crate::io::{write_atomically, FileError};
use serde::Serialize;
use shutter_model::rotor::drive::SpeedProfile;
use shutter_model::rotor::outputs::CHANNELS;
use shutter_model::TimeSeries;
use std::path::Path;

fn csv_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Input(format!("{}: {e}", path.display()))
}

/// Writes a header and rows (each a sequence of numbers or strings) as one CSV file, atomically.
pub fn write_table<R: Serialize>(path: &Path, header: &[&str], rows: impl IntoIterator<Item = R>) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header).map_err(|e| csv_error(path, e))?;
    for row in rows {
        w.serialize(row).map_err(|e| csv_error(path, e))?;
    }
    let bytes = w.into_inner().map_err(|e| csv_error(path, e))?;
    write_atomically(path, &bytes)?;
    Ok(())
}

/// Writes a time series as CSV: `time`, then every channel, full f64 precision.
pub fn write_time_series(path: &Path, series: &TimeSeries) -> Result<()> {
    let header: Vec<&str> = std::iter::once("time").chain(CHANNELS.iter().map(|c| c.name)).collect();
    let rows = series.time_s.iter().zip(&series.samples).map(|(t, s)| std::iter::once(*t).chain(s.to_array()).collect::<Vec<f64>>());
    write_table(path, &header, rows)
}

/// A CSV whose first column is `time` [s], read back: its column names and columns of numbers.
pub struct TimeTable {
    pub headers: Vec<String>,
    pub columns: Vec<Vec<f64>>,
}

impl TimeTable {
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| FileError::new(path, e))?;
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let headers: Vec<String> = reader.headers().map_err(|e| csv_error(path, e))?.iter().map(|h| h.trim().to_string()).collect();
        if headers.first().map(String::as_str) != Some("time") {
            return Err(csv_error(path, "the first column must be 'time' (a CSV written by simulate)"));
        }
        let mut columns = vec![Vec::new(); headers.len()];
        for (row, record) in reader.records().enumerate() {
            let record = record.map_err(|e| csv_error(path, e))?;
            for (k, cell) in record.iter().enumerate() {
                let v: f64 = cell
                    .trim()
                    .parse()
                    .map_err(|_| csv_error(path, format!("row {}, column '{}': '{cell}' is not a number", row + 2, headers[k])))?;
                columns[k].push(v);
            }
        }
        Ok(Self { headers, columns })
    }

    pub fn time_s(&self) -> &[f64] {
        &self.columns[0]
    }

    /// The column named `name`; the error lists the columns there are (`what` names the option).
    pub fn column(&self, name: &str, path: &Path, what: &str) -> Result<&[f64]> {
        self.find(name).ok_or_else(|| {
            Error::Input(format!("{what}: no column '{name}' in {}; it has {}", path.display(), self.headers[1..].join(", ")))
        })
    }

    /// The column named `name`, if there is one.
    pub fn find(&self, name: &str) -> Option<&[f64]> {
        self.headers.iter().position(|h| h == name).map(|k| self.columns[k].as_slice())
    }
}

/// A time column a speed table may have, and its factor to seconds.
const TIME_COLUMNS: &[(&str, f64)] = &[("time_s", 1.0), ("time", 1.0), ("time_ms", 1e-3)];
/// A speed column a speed table may have, and its factor to rad/s.
const SPEED_COLUMNS: &[(&str, f64)] =
    &[("speed_rad_s", 1.0), ("speed", 1.0), ("speed_rpm", std::f64::consts::PI / 30.0), ("speed_deg_s", std::f64::consts::PI / 180.0)];

fn column_factor(columns: &[(&str, f64)], name: &str) -> Option<f64> {
    columns.iter().find(|(n, _)| n.eq_ignore_ascii_case(name)).map(|(_, f)| *f)
}

fn column_names(columns: &[(&str, f64)]) -> String {
    columns.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}

/// A speed table: rows of time and speed, linearly interpolated; `#` starts a comment. A header
/// line names the units, and the values are converted to SI: time in `time_s` (or `time`) or
/// `time_ms`, speed in `speed_rad_s` (or `speed`), `speed_rpm` or `speed_deg_s`. Without a header
/// the columns are seconds and rad/s. Any other header is refused: a table in milliseconds read
/// as seconds would run a thousand times too long.
pub fn read_speed_table(path: &Path) -> Result<SpeedProfile> {
    let text = std::fs::read_to_string(path).map_err(|e| FileError::new(path, e))?;
    let mut points = Vec::new();
    let mut reader =
        csv::ReaderBuilder::new().has_headers(false).comment(Some(b'#')).trim(csv::Trim::All).flexible(true).from_reader(text.as_bytes());
    let (mut time_factor, mut speed_factor) = (1.0, 1.0);
    for (i, record) in reader.records().enumerate() {
        let record = record.map_err(|e| csv_error(path, e))?;
        let row = record.iter().collect::<Vec<_>>().join(",");
        let line = record.position().map_or(i as u64 + 1, |p| p.line());
        let cell = |k: usize| record.get(k).and_then(|s| s.parse::<f64>().ok());
        match (cell(0), cell(1), record.len()) {
            (Some(t), Some(w), 2) => points.push((t * time_factor, w * speed_factor)),
            (None, None, 2) if i == 0 => {
                let (time, speed) = (&record[0], &record[1]);
                time_factor = column_factor(TIME_COLUMNS, time).ok_or_else(|| {
                    csv_error(path, format!("line {line}: unknown time column '{time}': allowed {}", column_names(TIME_COLUMNS)))
                })?;
                speed_factor = column_factor(SPEED_COLUMNS, speed).ok_or_else(|| {
                    csv_error(path, format!("line {line}: unknown speed column '{speed}': allowed {}", column_names(SPEED_COLUMNS)))
                })?;
            }
            _ => {
                return Err(csv_error(path, format!("line {line}: expected two numbers, time and speed (e.g. 0.1,0.75), found '{row}'")));
            }
        }
    }
    if points.len() == 1 {
        return Err(csv_error(
            path,
            "one row: a speed table needs two rows or more to interpolate between (for one speed throughout, use \
             --profile constant --speed W)",
        ));
    }
    SpeedProfile::table(points).map_err(|e| csv_error(path, e))
}
