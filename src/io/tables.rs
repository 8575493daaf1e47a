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

/// A speed table: rows of `time_s,speed_rad_s` (an optional header line, `#` comments), linearly
/// interpolated.
pub fn read_speed_table(path: &Path) -> Result<SpeedProfile> {
    let text = std::fs::read_to_string(path).map_err(|e| FileError::new(path, e))?;
    let mut points = Vec::new();
    let mut reader = csv::ReaderBuilder::new().has_headers(false).comment(Some(b'#')).trim(csv::Trim::All).from_reader(text.as_bytes());
    for (i, record) in reader.records().enumerate() {
        let record = record.map_err(|e| csv_error(path, e))?;
        let cell = |k: usize| record.get(k).and_then(|s| s.parse::<f64>().ok());
        match (cell(0), cell(1), record.len()) {
            (Some(t), Some(w), 2) => points.push((t, w)),
            // A header line (time,speed) is allowed as the first row.
            _ if i == 0 && points.is_empty() => {}
            _ => {
                return Err(csv_error(
                    path,
                    format!(
                        "row {}: expected two numbers 'time_s,speed_rad_s', found '{}'",
                        i + 1,
                        record.iter().collect::<Vec<_>>().join(",")
                    ),
                ))
            }
        }
    }
    SpeedProfile::table(points).map_err(|e| csv_error(path, e))
}
