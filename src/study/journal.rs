//! `runs.csv`, the runners' journal: one line per finished sample, appended whole as each finishes.
//!
//! ```text
//! id,status,peak_force_N,peak_moment_N_m,…,error
//! 17,ok,11.93,3.02,…,
//! 18,failed,,,…,the solver diverged at t = 0.1 s …
//! ```
//!
//! A line is one `write` of the whole record to a file opened for appending, so a sweep killed at any
//! moment leaves whole lines, and at worst (a crash of the machine) a torn last line, which reading
//! drops. Error texts are kept to one line. Lines may come in any order (parallel runners); the first
//! line of an id counts.

use super::{Figure, RunKind};
use crate::error::{Error, Result};
use crate::io::FileError;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

pub const RUNS_FILE: &str = "runs.csv";

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunStatus {
    Ok,
    Failed,
}

/// One sample's run: its figures (in the run kind's order) or its error.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    pub id: usize,
    pub status: RunStatus,
    pub figures: Vec<f64>,
    pub error: String,
}

impl Run {
    /// A finished run; a figure that is not finite makes it a failed one (the journal holds only
    /// finite figures, and statistics over a NaN mean nothing).
    pub fn ok(id: usize, figures: Vec<f64>) -> Self {
        if figures.iter().all(|v| v.is_finite()) {
            Run { id, status: RunStatus::Ok, figures, error: String::new() }
        } else {
            Run::failed(id, &format!("a figure is not finite: {figures:?}"), figures.len())
        }
    }

    pub fn failed(id: usize, error: &str, figure_count: usize) -> Self {
        Run {
            id,
            status: RunStatus::Failed,
            figures: vec![f64::NAN; figure_count],
            error: error.split_whitespace().collect::<Vec<_>>().join(" "),
        }
    }

    fn to_line(&self) -> String {
        let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
        let mut record = vec![self.id.to_string(), status_text(self.status).to_string()];
        record.extend(self.figures.iter().map(|&x| if self.status == RunStatus::Ok { super::number(x) } else { String::new() }));
        record.push(self.error.clone());
        w.write_record(&record).expect("writing to memory");
        String::from_utf8(w.into_inner().expect("writing to memory")).expect("the record is UTF-8")
    }
}

fn status_text(s: RunStatus) -> &'static str {
    match s {
        RunStatus::Ok => "ok",
        RunStatus::Failed => "failed",
    }
}

fn header(run: RunKind) -> String {
    let mut h = vec!["id", "status"];
    h.extend(run.figures().iter().map(|f: &Figure| f.column()));
    h.push("error");
    h.join(",") + "\n"
}

/// The open journal of a sweep.
pub struct Journal {
    path: PathBuf,
    file: File,
}

impl Journal {
    /// Opens `dir/runs.csv` for appending, creating it with its header; a torn last line left by a
    /// crash is cut off first.
    pub fn open(dir: &Path, run: RunKind) -> Result<Journal> {
        let path = dir.join(RUNS_FILE);
        let file_error = |e| FileError::new(&path, e);
        if path.exists() {
            let bytes = std::fs::read(&path).map_err(file_error)?;
            let whole = bytes.iter().rposition(|&b| b == b'\n').map(|i| i + 1).unwrap_or(0);
            if whole < bytes.len() {
                OpenOptions::new().write(true).open(&path).and_then(|f| f.set_len(whole as u64)).map_err(file_error)?;
            }
            if whole == 0 {
                std::fs::write(&path, header(run)).map_err(file_error)?;
            }
        } else {
            std::fs::write(&path, header(run)).map_err(file_error)?;
        }
        let file = OpenOptions::new().append(true).open(&path).map_err(file_error)?;
        Ok(Journal { path, file })
    }

    /// Appends one run as one whole line.
    pub fn append(&mut self, run: &Run) -> Result<()> {
        self.file.write_all(run.to_line().as_bytes()).map_err(|e| FileError::new(&self.path, e))?;
        Ok(())
    }

    /// Flushes the journal to the disk.
    pub fn sync(&self) -> Result<()> {
        self.file.sync_data().map_err(|e| FileError::new(&self.path, e))?;
        Ok(())
    }
}

/// Reads the runs of `dir/runs.csv` (none if it does not exist), first line of each id, checking
/// the header against the run kind and every id against the plan's size.
pub fn read_runs(dir: &Path, run: RunKind, samples: usize) -> Result<Vec<Run>> {
    let path = dir.join(RUNS_FILE);
    if !path.exists() {
        return Ok(Vec::new());
    }
    let bytes = std::fs::read(&path).map_err(|e| FileError::new(&path, e))?;
    let whole = bytes.iter().rposition(|&b| b == b'\n').map(|i| i + 1).unwrap_or(0);
    let bad = |line: u64, what: String| Error::Input(format!("{}:{line}: {what}", path.display()));
    let mut reader = csv::ReaderBuilder::new().has_headers(true).flexible(false).from_reader(&bytes[..whole]);
    let expected = header(run);
    let found = reader.headers().map_err(|e| bad(1, e.to_string()))?.iter().collect::<Vec<_>>().join(",") + "\n";
    if whole > 0 && found != expected {
        return Err(bad(1, format!("header {} does not match run = \"{}\": expected {}", found.trim(), run.name(), expected.trim())));
    }
    let figures = run.figures().len();
    let mut seen = vec![false; samples];
    let mut runs = Vec::new();
    for (i, record) in reader.records().enumerate() {
        let line = i as u64 + 2;
        let record = record.map_err(|e| bad(line, e.to_string()))?;
        if record.len() != figures + 3 {
            return Err(bad(line, format!("{} fields, expected {}", record.len(), figures + 3)));
        }
        let id: usize = record[0].parse().map_err(|_| bad(line, format!("id '{}' is not a sample number", &record[0])))?;
        if id >= samples {
            return Err(bad(line, format!("id {id} is not in the plan (ids 0 to {})", samples.saturating_sub(1))));
        }
        let status = match &record[1] {
            "ok" => RunStatus::Ok,
            "failed" => RunStatus::Failed,
            other => return Err(bad(line, format!("status '{other}': allowed ok or failed"))),
        };
        let mut values = Vec::with_capacity(figures);
        for (k, f) in run.figures().iter().enumerate() {
            let text = &record[2 + k];
            let x = match status {
                RunStatus::Failed => f64::NAN,
                RunStatus::Ok => text
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| bad(line, format!("{} = '{text}' is not a finite number in an ok run", f.column())))?,
            };
            values.push(x);
        }
        if !seen[id] {
            seen[id] = true;
            runs.push(Run { id, status, figures: values, error: record[figures + 2].to_string() });
        }
    }
    Ok(runs)
}
