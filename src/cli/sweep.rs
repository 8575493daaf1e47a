//! `sweep`: a parameter study from a TOML spec (the `study` module does the work): the plan, the
//! runs in parallel with a journal that survives interruption, and the summary with its pictures.

use crate::error::{Error, Result};
use crate::io::{create_folder, write_atomically, FileError};
use crate::study::{self, read_runs, run_plan, write_plan, Plan, RunOptions, Study, RUNS_FILE, SAMPLES_FILE, SUMMARY_FILE};
use clap::Args;
use std::path::{Path, PathBuf};
use std::time::Instant;

const STUDY_FILE: &str = "study.json";

#[derive(Debug, Args)]
pub(super) struct SweepArgs {
    /// The study: [sweep] settings, [parameters] to vary, optional [fixed] values and [budgets].
    #[arg(long, value_name = "FILE")]
    spec: PathBuf,
    /// Folder of the study's files (created if missing; must not hold another study).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Complete an interrupted sweep in --out: run only the samples runs.csv does not hold.
    #[arg(long, conflicts_with_all = ["plan_only", "merge"])]
    resume: bool,
    /// Write the plan (study.json, samples.csv) and stop: for other runners such as scripts/sweep_dask.py.
    #[arg(long, conflicts_with = "merge")]
    plan_only: bool,
    /// Run nothing: finish the study from the runs other runners appended to runs.csv.
    #[arg(long)]
    merge: bool,
    /// Worker threads; default the number of cores.
    #[arg(long, value_name = "N")]
    jobs: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Whether `dir` holds any file of a study.
fn holds_a_study(dir: &Path) -> Option<&'static str> {
    [STUDY_FILE, SAMPLES_FILE, RUNS_FILE, "results.csv", SUMMARY_FILE].into_iter().find(|f| dir.join(f).exists())
}

/// The study in `dir` must be the one the spec describes, or its runs belong to another plan.
fn check_same_study(dir: &Path, study: &Study, plan: &Plan) -> Result<()> {
    let read = |name: &str| {
        let path = dir.join(name);
        std::fs::read_to_string(&path).map_err(|e| FileError::new(&path, e))
    };
    let differs = |name: &str| {
        Error::Input(format!(
            "{}: the spec describes another study than the one begun in {} (its {name} differs); \
             use the spec it was begun with, or another --out",
            dir.display(),
            dir.display()
        ))
    };
    if read(STUDY_FILE)? != study.to_json() {
        return Err(differs(STUDY_FILE));
    }
    if read(SAMPLES_FILE)? != plan.to_csv() {
        return Err(differs(SAMPLES_FILE));
    }
    Ok(())
}

pub(super) fn run(a: SweepArgs) -> Result<()> {
    let study = Study::from_file(&a.spec)?;
    let plan = Plan::draw(&study)?;
    let jobs = match a.jobs {
        Some(0) => return Err(Error::Input("--jobs = 0 is out of range: allowed ≥ 1".into())),
        Some(n) => n,
        None => std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
    };
    // --plan-only on a folder that holds this very study is a no-op: other runners re-plan to resume.
    let continuing = a.resume || a.merge || (a.plan_only && holds_a_study(&a.out).is_some());
    if continuing {
        if holds_a_study(&a.out).is_none() {
            return Err(Error::Input(format!("{} holds no study to {}", a.out.display(), if a.resume { "resume" } else { "merge" })));
        }
        check_same_study(&a.out, &study, &plan)?;
    } else {
        if let Some(file) = holds_a_study(&a.out) {
            return Err(Error::Input(format!(
                "{} already holds a study ({file}): use --resume to complete it, or another --out",
                a.out.display()
            )));
        }
        create_folder(&a.out)?;
        write_atomically(&a.out.join(STUDY_FILE), study.to_json().as_bytes())?;
        write_plan(&a.out, &plan)?;
    }
    if a.plan_only {
        report!("planned {} samples: wrote {}", plan.len(), a.out.join(SAMPLES_FILE).display());
        return Ok(());
    }
    let mut runs = read_runs(&a.out, study.run, plan.len())?;
    let started = Instant::now();
    let before = runs.len();
    if !a.merge {
        let bar = if a.quiet {
            indicatif::ProgressBar::hidden()
        } else {
            indicatif::ProgressBar::new(plan.len() as u64).with_style(
                indicatif::ProgressStyle::with_template("sweep [{bar:40}] {pos}/{len} samples, {elapsed} elapsed, eta {eta}")
                    .expect("valid progress template")
                    .progress_chars("=> "),
            )
        };
        let progress_bar = bar.clone();
        let options = RunOptions { jobs, progress: Box::new(move |done, _| progress_bar.set_position(done as u64)) };
        runs = run_plan(&a.out, &study, &plan, runs, &options)?;
        bar.finish_and_clear();
    }
    let ran = runs.len() - before;
    let summary = study::finish(&a.out, &study, &plan, &runs, jobs)?;
    let wall = started.elapsed().as_secs_f64();
    let mut report = format!("{} samples ({ran} run now", summary.samples);
    if ran > 0 {
        report += &format!(" in {wall:.1} s on {jobs} threads");
    }
    report += &format!("), {} failed", summary.failed.len());
    report!("{report}");
    let budget_line = |b: &study::BudgetSummary| {
        format!(
            "{} > {}{}: {} of {} samples, P = {:.4} (95 % interval {:.4} – {:.4})",
            b.figure,
            b.limit,
            if b.unit == "1" { String::new() } else { format!(" {}", b.unit) },
            b.exceedances,
            b.of,
            b.probability,
            b.interval95[0],
            b.interval95[1]
        )
    };
    let cells = !summary.grid.is_empty();
    for cell in &summary.cells {
        match &cell.content {
            study::CellContent::Statistics(s) => {
                let indent = if cells {
                    report!("  cell {}: {} samples, {} finished", cell.grid.describe(), s.samples, s.finished);
                    "    "
                } else {
                    "  "
                };
                for b in &s.budgets {
                    report!("{indent}{}", budget_line(b));
                }
            }
            study::CellContent::Point(p) => {
                let verdicts: Vec<String> =
                    p.budgets.iter().map(|v| format!("{} {}", v.figure, if v.ok { "within budget" } else { "OVER budget" })).collect();
                report!(
                    "  {}: {}{}",
                    cell.grid.describe(),
                    p.status,
                    if verdicts.is_empty() { String::new() } else { format!(", {}", verdicts.join(", ")) }
                );
            }
        }
    }
    if let Some(note) = &summary.note {
        report!("  ({note})");
    }
    if let Some(p) = &summary.pooled {
        report!("  POOLED ({}):", p.label);
        for b in &p.statistics.budgets {
            report!("    {}", budget_line(b));
        }
    }
    let mut exceeded = None;
    if let Some(e) = &summary.numerical_error {
        let at_reference = if e.at_reference_step > 0 {
            format!("; {} samples ran at the reference step itself (short or hard ramps)", e.at_reference_step)
        } else {
            String::new()
        };
        report!(
            "numerical error: {} samples at coupling step {:e} s re-run at the reference {:e} s{at_reference}; largest relative deviation:",
            e.samples.len(),
            e.step_s,
            e.reference_step_s,
        );
        for f in &e.figures {
            let sample = f.sample.map(|id| format!(" (sample {id})")).unwrap_or_default();
            let held = if f.held { format!("tolerance {:e}", e.tolerance) } else { "reported, not held".to_string() };
            report!("  {:<13} {:.2e}{sample}, {held}", f.figure.key(), f.largest_relative);
        }
        if !e.failed.is_empty() {
            report!("  {} reference runs failed (check.csv says why)", e.failed.len());
        }
        if e.exceeded {
            let worst = e
                .figures
                .iter()
                .filter(|f| f.held && f.largest_relative > e.tolerance)
                .map(|f| format!("{} {:.2e} at sample {}", f.figure, f.largest_relative, f.sample.unwrap_or_default()))
                .collect::<Vec<_>>()
                .join(", ");
            exceeded = Some(format!(
                "the study's numerical error exceeds its tolerance {:e}: {worst} (relative to the {:e} s reference; check.csv). \
                 Set a smaller [sweep] step, or raise [sweep] tolerance",
                e.tolerance, e.reference_step_s
            ));
        }
    }
    report!("wrote {}/results.csv, summary.json and pictures", a.out.display());
    if let Some(message) = exceeded {
        match study.on_exceeded {
            study::OnExceeded::Warn => eprintln!("WARNING: {message} ([sweep] on_exceeded = \"warn\": the study's files are written)"),
            study::OnExceeded::Fail => {
                return Err(Error::Input(format!("{message} ([sweep] on_exceeded = \"fail\"; the study's files are written, flagged)")))
            }
        }
    }
    Ok(())
}
