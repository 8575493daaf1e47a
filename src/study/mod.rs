//! Parameter studies (`shutter-fmu sweep`): a plan of samples drawn from the tolerances of the
//! parameter table (Monte Carlo, Latin hypercube, or a grid), each sample run through the shutter
//! (and the pointing chain), and the statistics a reviewer asks for: percentiles, the probability of
//! exceeding each budget with its confidence interval, and which parameter drives which figure.
//!
//! The files of a study folder, in the order they are written:
//!
//! | file | written | holds |
//! |---|---|---|
//! | `study.json` | first, atomically | the study as understood: settings, fixed parameters, budgets |
//! | `samples.csv` | first, atomically | the plan: `id` and one column per varied parameter |
//! | `runs.csv` | one line per finished sample, appended | the runners' journal: id, status, figures, error |
//! | `results.csv` | at the end, atomically | the plan joined with the runs, and the budget verdicts |
//! | `check.csv` | at the end, atomically | chain runs: the samples re-run at the reference step, their deviations |
//! | `summary.json`, pictures | at the end, atomically | statistics per grid cell, exceedance, sensitivity, numerical error |
//!
//! `runs.csv` is the only file written piece by piece: each line is appended whole, so an interrupted
//! sweep keeps every finished sample and `--resume` runs only the others. Other runners (the Dask
//! script) append to it in the same format and leave the rest to the same code ([`finish`]).

mod check;
mod execute;
mod journal;
mod plan;
mod spec;
mod summary;

pub use check::{check_ids, FigureDeviation, NumericalError, CHECK_FILE, HELD};
pub use execute::{run_plan, run_reference, run_sample, RunOptions};
pub use journal::{read_runs, Journal, Run, RunStatus, RUNS_FILE};
pub use plan::{read_plan, write_plan, Distribution, Plan, SAMPLES_FILE};
pub use spec::{ramp_is_smooth, refined_step, Budget, OnExceeded, RunKind, Sampling, Study, Variation, VariedParameter};
pub use summary::{
    clopper_pearson, percentile, spearman, summarize, BudgetSummary, Cell, CellContent, FigureStatistics, GridValues, Statistics, Summary,
    COUPLING_STEP_COLUMN, SUMMARY_FILE,
};

use std::fmt;

/// A figure read off one run: the peak plate loads, and for the chain the pointing figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Figure {
    PeakForce,
    PeakMoment,
    JitterRmsX,
    JitterRmsY,
    Ree80,
    Ellipticity,
}

impl Figure {
    pub const ALL: [Figure; 6] =
        [Figure::PeakForce, Figure::PeakMoment, Figure::JitterRmsX, Figure::JitterRmsY, Figure::Ree80, Figure::Ellipticity];

    /// The name a spec's `[budgets]` uses.
    pub fn key(self) -> &'static str {
        match self {
            Figure::PeakForce => "peak_force",
            Figure::PeakMoment => "peak_moment",
            Figure::JitterRmsX => "jitter_rms_x",
            Figure::JitterRmsY => "jitter_rms_y",
            Figure::Ree80 => "ree80",
            Figure::Ellipticity => "ellipticity",
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            Figure::PeakForce => "N",
            Figure::PeakMoment => "N·m",
            Figure::JitterRmsX | Figure::JitterRmsY | Figure::Ree80 => "arcsec",
            Figure::Ellipticity => "1",
        }
    }

    /// The CSV column: the key with its unit, as everywhere in the project's tables.
    pub fn column(self) -> &'static str {
        match self {
            Figure::PeakForce => "peak_force_N",
            Figure::PeakMoment => "peak_moment_N_m",
            Figure::JitterRmsX => "jitter_rms_x_arcsec",
            Figure::JitterRmsY => "jitter_rms_y_arcsec",
            Figure::Ree80 => "ree80_arcsec",
            Figure::Ellipticity => "ellipticity",
        }
    }

    pub fn description(self) -> &'static str {
        match self {
            Figure::PeakForce => "peak plate force |F|",
            Figure::PeakMoment => "peak plate moment |M|",
            Figure::JitterRmsX => "LOS jitter RMS, x",
            Figure::JitterRmsY => "LOS jitter RMS, y",
            Figure::Ree80 => "PSF R_EE80",
            Figure::Ellipticity => "PSF ellipticity",
        }
    }

    pub fn from_key(key: &str) -> Option<Figure> {
        Figure::ALL.into_iter().find(|f| f.key() == key)
    }
}

impl serde::Serialize for Figure {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.key())
    }
}

impl fmt::Display for Figure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.key())
    }
}

/// Writes the end of a study from its plan and its journal: `results.csv`, the numerical-error
/// check (`check.csv`, chain runs: its re-runs on `jobs` threads), `summary.json` and the pictures.
/// Every sample of the plan must have a run; the native sweep and the Dask script both end here.
pub fn finish(dir: &std::path::Path, study: &Study, plan: &Plan, runs: &[Run], jobs: usize) -> crate::Result<Summary> {
    let results = summary::Results::join(study, plan, runs)?;
    results.write_csv(&dir.join(summary::RESULTS_FILE))?;
    let numerical_error = check::check(dir, study, plan, &results.runs, jobs)?;
    let summary = summarize(study, &results, numerical_error);
    crate::io::write_atomically(
        &dir.join(SUMMARY_FILE),
        (serde_json::to_string_pretty(&summary).expect("the summary serialises") + "\n").as_bytes(),
    )?;
    summary::draw_pictures(dir, study, &results, &summary)?;
    Ok(summary)
}

/// Shortest text that reads back as the same f64 (`1e-7`, not `0.0000001`); Python's float() and
/// every CSV reader take it.
pub(crate) fn number(v: f64) -> String {
    format!("{v:?}")
}
