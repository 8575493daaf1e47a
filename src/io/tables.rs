//! The CSV tables of the command: time series written by `simulate` (and by FMU runs), read back by
//! `spectrum` and `plot`; speed tables of `--profile table:FILE`; and any table of numbers or labels
//! written in one piece. Numbers are written in Rust's shortest round-trip form, so a table read back
//! gives the same f64 values.

use crate::error::{Error, Result};
use crate::io::{write_atomically, FileError};
use serde::Serialize;
use shutter_model::rotor::drive::SpeedProfile;
use shutter_model::rotor::outputs::{CHANNELS, PLATE_CHANNELS};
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

/// Writes a time series as CSV: `time`, then every channel, and the plate loads' step means
/// `Fx_mean` … `Mz_mean` where the series has them; full f64 precision.
///
/// Rows of numbers need no quoting, so they are formatted straight into the file's buffer by ryu
/// (what the csv crate formats floats with): the same bytes as [`write_table`] gives them, at a
/// third of its cost per row (no per-row vector, no serde, no per-field quoting scan).
pub fn write_time_series(path: &Path, series: &TimeSeries) -> Result<()> {
    let means: &[[f64; PLATE_CHANNELS]] = &series.step_means;
    let mut header: Vec<String> = std::iter::once("time").chain(CHANNELS.iter().map(|c| c.name)).map(String::from).collect();
    if !means.is_empty() {
        header.extend(CHANNELS[..PLATE_CHANNELS].iter().map(|c| format!("{}_mean", c.name)));
    }
    let mut bytes = Vec::with_capacity(64 * header.len() + series.time_s.len() * header.len() * 24);
    bytes.extend_from_slice(header.join(",").as_bytes());
    bytes.push(b'\n');
    let mut number = ryu::Buffer::new();
    for (k, (t, s)) in series.time_s.iter().zip(&series.samples).enumerate() {
        bytes.extend_from_slice(number.format(*t).as_bytes());
        for v in s.to_array().into_iter().chain(means.get(k).into_iter().flatten().copied()) {
            bytes.push(b',');
            bytes.extend_from_slice(number.format(v).as_bytes());
        }
        bytes.push(b'\n');
    }
    write_atomically(path, &bytes)?;
    Ok(())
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

/// A speed table read: its profile, and what looks wrong in it but is not refused (each warning
/// one line, for standard error).
pub struct SpeedTable {
    pub profile: SpeedProfile,
    pub warnings: Vec<String>,
}

/// A table without a header, or with the generic `time`, that ends after this long [s] and whose
/// every step is 1 or more looks like milliseconds: a shutter stroke takes about 2 s (the default
/// 2.12 s), so a table in seconds this long is fifty strokes with not one row closer than a second
/// to the next, while the same stroke in milliseconds (0, 100, 110, 2110, 2120) is exactly that.
const MS_LOOKING_END_S: f64 = 100.0;
/// A table without a header, or with the generic `speed`, whose |speed| peaks above this [rad/s]
/// looks like rpm: the shutter runs at 0.75 rad/s and the paper's speeds span 0.25–2 rad/s, which
/// in rpm are 2.4–19; 5 rad/s is 2.5 times the fastest of them, and an rpm table of the operating
/// speed (7.2 rpm) is above it. Beyond 50 rad/s the table is refused anyway (the speed range).
const RPM_LOOKING_PEAK_RAD_S: f64 = 5.0;

/// Whether a column's header leaves its unit to be guessed: none, or the generic `name`.
fn generic(header: Option<&str>, name: &str) -> bool {
    match header {
        None => true,
        Some(h) => h.eq_ignore_ascii_case(name),
    }
}

/// Warnings for a table whose generic or missing header leaves its units to be guessed and whose
/// numbers look like the other unit: `time` (`None`: no header) that looks like ms, `speed` that
/// looks like rpm. A header that names its unit (`time_s`, `speed_rad_s` …) is taken at its word.
fn unit_warnings(path: &Path, time: Option<&str>, speed: Option<&str>, points: &[(f64, f64)]) -> Vec<String> {
    let column = |header: Option<&str>, name: &str, unit: &str| match header {
        Some(h) => format!("the {name} column '{h}'"),
        None => format!("the {name} column (no header: read as {unit})"),
    };
    let mut warnings = Vec::new();
    let end = points.last().map_or(0.0, |p| p.0);
    if generic(time, "time") && end > MS_LOOKING_END_S && points.windows(2).all(|w| w[1].0 - w[0].0 >= 1.0) {
        warnings.push(format!(
            "warning: {}: {} ends at {end} s and every step is 1 s or more: that looks like milliseconds (a stroke takes \
             about 2 s); if it is, name the column time_ms, and if it is seconds, name it time_s",
            path.display(),
            column(time, "time", "seconds")
        ));
    }
    let peak = points.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    if generic(speed, "speed") && peak > RPM_LOOKING_PEAK_RAD_S {
        warnings.push(format!(
            "warning: {}: {} peaks at {peak} rad/s, above {RPM_LOOKING_PEAK_RAD_S} rad/s (the shutter runs at 0.75 rad/s, \
             7.2 rpm): that looks like rpm; if it is, name the column speed_rpm, and if it is rad/s, name it speed_rad_s",
            path.display(),
            column(speed, "speed", "rad/s")
        ));
    }
    warnings
}

/// A speed table: rows of time and speed, linearly interpolated; `#` starts a comment. A header
/// line names the units, and the values are converted to SI: time in `time_s` (or `time`) or
/// `time_ms`, speed in `speed_rad_s` (or `speed`), `speed_rpm` or `speed_deg_s`. Without a header
/// the columns are seconds and rad/s. Any other header is refused: a table in milliseconds read
/// as seconds would run a thousand times too long. A generic or missing header whose numbers look
/// like milliseconds or rpm is read as asked, with a warning ([`unit_warnings`]).
pub fn read_speed_table(path: &Path) -> Result<SpeedTable> {
    let text = std::fs::read_to_string(path).map_err(|e| FileError::new(path, e))?;
    let mut points = Vec::new();
    let mut reader =
        csv::ReaderBuilder::new().has_headers(false).comment(Some(b'#')).trim(csv::Trim::All).flexible(true).from_reader(text.as_bytes());
    let (mut time_factor, mut speed_factor) = (1.0, 1.0);
    let mut header: Option<(String, String)> = None;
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
                header = Some((time.to_string(), speed.to_string()));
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
    let (time, speed) = (header.as_ref().map(|h| h.0.as_str()), header.as_ref().map(|h| h.1.as_str()));
    let warnings = unit_warnings(path, time, speed, &points);
    let profile = SpeedProfile::table(points).map_err(|e| {
        // A speed out of range under a header that does not name its unit is most likely rpm.
        let hint = if generic(speed, "speed") && e.to_string().contains("out of range") {
            "; if the column is in rpm, name it speed_rpm"
        } else {
            ""
        };
        csv_error(path, format!("{e}{hint}"))
    })?;
    Ok(SpeedTable { profile, warnings })
}

#[cfg(test)]
mod tests {
    use super::*;
    use shutter_model::rotor::outputs::Outputs;

    /// The direct writer gives the bytes the csv crate gives the same rows: numbers in extreme and
    /// awkward forms (tiny, huge, negative zero, integers, round-trip edge cases).
    #[test]
    fn a_time_series_is_written_as_the_csv_writer_writes_it() {
        let values = [0.0, -0.0, 1.0, -2.5, 1e-300, 5e-324, 1.7976931348623157e308, 0.1 + 0.2, 1e21, 123456789.0, -1.2010802635173473e-14];
        let sample = |k: usize| {
            let v = |i: usize| values[(k + i) % values.len()];
            Outputs {
                force_n: [v(0), v(1), v(2)],
                moment_n_m: [v(3), v(4), v(5)],
                displacement: [v(6), v(7), v(8), v(9), v(10)],
                angle_rad: v(11),
                speed_rad_s: v(12),
                min_deflection_m: v(13),
                max_ball_load_n: v(14),
            }
        };
        let series = TimeSeries {
            time_s: (0..values.len()).map(|k| values[k] * 3.0).collect(),
            samples: (0..values.len()).map(sample).collect(),
            step_means: vec![],
        };
        let dir = tempfile::tempdir().unwrap();
        let (direct, by_csv) = (dir.path().join("direct.csv"), dir.path().join("csv.csv"));
        write_time_series(&direct, &series).unwrap();
        let header: Vec<&str> = std::iter::once("time").chain(CHANNELS.iter().map(|c| c.name)).collect();
        let rows = series.time_s.iter().zip(&series.samples).map(|(t, s)| std::iter::once(*t).chain(s.to_array()).collect::<Vec<f64>>());
        write_table(&by_csv, &header, rows).unwrap();
        assert_eq!(std::fs::read_to_string(&direct).unwrap(), std::fs::read_to_string(&by_csv).unwrap());
    }

    fn warnings(time: Option<&str>, speed: Option<&str>, points: &[(f64, f64)]) -> Vec<String> {
        unit_warnings(Path::new("t.csv"), time, speed, points)
    }

    #[test]
    fn milliseconds_are_suspected_past_100_s_with_no_step_under_1() {
        let stroke_ms = [(0.0, 0.0), (100.0, 0.0), (110.0, 0.75), (2110.0, 0.75), (2120.0, 0.0)];
        for header in [None, Some("time"), Some("TIME")] {
            let w = warnings(header, Some("speed"), &stroke_ms);
            assert!(w.len() == 1 && w[0].contains("time_ms") && w[0].contains("ends at 2120 s"), "{w:?}");
        }
        // Named as seconds, or in ms already: taken at its word.
        assert!(warnings(Some("time_s"), None, &stroke_ms).is_empty());
        assert!(warnings(Some("time_ms"), None, &stroke_ms).is_empty());
        // A long table in seconds with a row closer than 1 s, or one that ends by 100 s: no warning.
        assert!(warnings(None, None, &[(0.0, 0.0), (0.5, 0.75), (200.0, 0.75)]).is_empty());
        assert!(warnings(None, None, &[(0.0, 0.0), (100.0, 0.75)]).is_empty());
        assert_eq!(warnings(None, None, &[(0.0, 0.0), (100.5, 0.75)]).len(), 1);
    }

    #[test]
    fn rpm_is_suspected_above_5_rad_s() {
        let rpm = [(0.0, 0.0), (0.1, -7.2), (2.1, 0.0)];
        let w = warnings(Some("time"), Some("speed"), &rpm);
        assert!(w.len() == 1 && w[0].contains("speed_rpm") && w[0].contains("peaks at 7.2 rad/s"), "{w:?}");
        assert_eq!(warnings(None, None, &rpm).len(), 1);
        assert!(warnings(None, Some("speed_rad_s"), &rpm).is_empty());
        assert!(warnings(None, None, &[(0.0, 0.0), (0.1, 5.0), (2.0, 2.0)]).is_empty(), "5 rad/s is a fast stroke, no more");
    }
}
