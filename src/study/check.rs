//! A study states its own numerical error: a seeded subset of a chain study's samples is re-run at
//! the reference coupling step (`[sweep] check_step`, 10 µs by default), and the largest relative
//! deviation of each figure from it is reported, with the sample where it was found.
//!
//! The subset is drawn from the samples that ran coarser than the reference step (the others ran at
//! it, short or hard ramps: [`Study::coupling_step`]): the extremes of every varied parameter among
//! them, where the step rule is most likely to be wrong, then seeded random ones up to
//! `[sweep] check_samples`. The jitter RMS (x, y) and R_EE80 are held to `[sweep] tolerance`; the
//! others are reported only:
//! - the peaks |F| and |M| are read on the coupling grid: a finer grid reads more of an impact's
//!   crest. That is sampling, not an error of the figures the chain integrates;
//! - the ellipticity is a ratio of the difference of the two axes' variances to their sum, so the
//!   jitter's relative error enters it magnified (about twice, measured); it is small (6e-4 against
//!   its 0.15 budget), and its absolute deviation, also given, is what that budget sees.

#![allow(clippy::neg_cmp_op_on_partial_ord)] // NaN-aware comparisons reject NaN too

use super::execute::run_reference;
use super::journal::{Run, RunStatus};
use super::plan::Plan;
use super::spec::{OnExceeded, Study};
use super::{Figure, RunKind};
use crate::error::{Error, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;
use rayon::prelude::*;
use serde::Serialize;

pub const CHECK_FILE: &str = "check.csv";

/// The figures the tolerance holds.
pub const HELD: [Figure; 3] = [Figure::JitterRmsX, Figure::JitterRmsY, Figure::Ree80];

fn reason(figure: Figure) -> Option<&'static str> {
    match figure {
        Figure::PeakForce | Figure::PeakMoment => {
            Some("a peak read on the coupling grid: a finer grid reads more of an impact's crest (sampling, not integration)")
        }
        Figure::Ellipticity => Some(
            "a ratio of the difference of the axes' variances to their sum: the jitter's relative error enters it magnified; \
             its absolute deviation is what its budget sees",
        ),
        _ => None,
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct FigureDeviation {
    pub figure: Figure,
    /// Held to the tolerance.
    pub held: bool,
    /// Largest |value − reference| / |reference| over the checked samples.
    pub largest_relative: f64,
    /// Largest |value − reference| [the figure's unit].
    pub largest_absolute: f64,
    /// The sample of the largest relative deviation.
    pub sample: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub not_held_because: Option<&'static str>,
}

#[derive(Debug, Clone, Serialize)]
pub struct NumericalError {
    pub method: &'static str,
    /// The study's largest coupling step [s] (each sample's own is in results.csv).
    pub step_s: f64,
    pub reference_step_s: f64,
    pub tolerance: f64,
    /// What the study does when a held figure exceeds the tolerance: "warn" or "fail".
    pub on_exceeded: OnExceeded,
    /// The checked samples' ids.
    pub samples: Vec<usize>,
    /// Finished samples that ran at the reference step itself (short or hard ramps): not
    /// re-run, their deviation from the reference is 0 by construction.
    pub at_reference_step: usize,
    /// Checked samples whose reference run failed: (id, error).
    pub failed: Vec<(usize, String)>,
    pub figures: Vec<FigureDeviation>,
    /// A held figure's largest deviation is above the tolerance.
    pub exceeded: bool,
}

/// Whether sample `id` runs at a coupling step coarser than the reference step.
fn coarse(study: &Study, plan: &Plan, id: usize) -> bool {
    plan.parameters(study, id).map(|p| study.coupling_step(&p) > study.check_step_s * (1.0 + 1e-9)).unwrap_or(false)
}

/// The samples to check, among the finished samples that ran coarser than the reference step: the
/// extremes of every varied parameter, then seeded random ones up to `study.check_samples` (all of
/// them if there are fewer).
pub fn check_ids(study: &Study, plan: &Plan, runs: &[Run]) -> Vec<usize> {
    if study.run != RunKind::Chain || study.check_samples == 0 {
        return Vec::new();
    }
    let finished: Vec<usize> = runs.iter().filter(|r| r.status == RunStatus::Ok && coarse(study, plan, r.id)).map(|r| r.id).collect();
    if finished.len() <= study.check_samples {
        return finished;
    }
    let mut ids: Vec<usize> = Vec::new();
    for j in 0..plan.names.len() {
        let value = |id: &usize| plan.rows[*id][j];
        let low = finished.iter().copied().min_by(|a, b| value(a).total_cmp(&value(b)).then(a.cmp(b)));
        let high = finished.iter().copied().max_by(|a, b| value(a).total_cmp(&value(b)).then(b.cmp(a)));
        for id in [low, high].into_iter().flatten() {
            if !ids.contains(&id) {
                ids.push(id);
            }
        }
    }
    let mut rest: Vec<usize> = finished.into_iter().filter(|id| !ids.contains(id)).collect();
    let mut rng = ChaCha20Rng::seed_from_u64(study.seed ^ 0x6e75_6d65_7269_6361); // "numerica"
    while ids.len() < study.check_samples && !rest.is_empty() {
        let k = rng.random_range(0..rest.len());
        ids.push(rest.swap_remove(k));
    }
    ids.sort_unstable();
    ids
}

/// Re-runs the checked samples at the reference step on `jobs` threads, writes `check.csv` into
/// `dir`, and returns the deviations; `None` when the study has nothing to check.
pub fn check(dir: &std::path::Path, study: &Study, plan: &Plan, runs: &[Run], jobs: usize) -> Result<Option<NumericalError>> {
    if study.run != RunKind::Chain || study.check_samples == 0 {
        return Ok(None);
    }
    let ids = check_ids(study, plan, runs);
    let at_reference_step = runs.iter().filter(|r| r.status == RunStatus::Ok && !coarse(study, plan, r.id)).count();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| Error::Input(format!("cannot start {jobs} worker threads: {e}")))?;
    let references: Vec<std::result::Result<Vec<f64>, String>> =
        pool.install(|| ids.par_iter().map(|&id| run_reference(study, plan, id)).collect());
    let figures = study.run.figures();
    let by_id = |id: usize| runs.iter().find(|r| r.id == id).expect("checked samples have runs");
    let mut deviations = vec![(0.0_f64, 0.0_f64, None::<usize>); figures.len()];
    let mut failed = Vec::new();
    let mut csv = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["id".to_string(), super::summary::COUPLING_STEP_COLUMN.to_string()];
    header.extend(figures.iter().map(|f| format!("reference_{}", f.column())));
    header.extend(figures.iter().map(|f| format!("relative_deviation_{}", f.key())));
    header.push("error".into());
    csv.write_record(&header).expect("writing to memory");
    for (&id, reference) in ids.iter().zip(&references) {
        let step = study.coupling_step(&plan.parameters(study, id)?);
        let mut record = vec![id.to_string(), super::number(step)];
        match reference {
            Ok(reference) => {
                let run = by_id(id);
                let mut relative = Vec::new();
                for (k, (&x, &r)) in run.figures.iter().zip(reference).enumerate() {
                    let absolute = (x - r).abs();
                    let rel = if r != 0.0 {
                        absolute / r.abs()
                    } else if absolute == 0.0 {
                        0.0
                    } else {
                        f64::INFINITY
                    };
                    relative.push(rel);
                    let d = &mut deviations[k];
                    if d.2.is_none() || rel > d.0 {
                        d.0 = rel;
                        d.2 = Some(id);
                    }
                    d.1 = d.1.max(absolute);
                }
                record.extend(reference.iter().map(|&v| super::number(v)));
                record.extend(relative.iter().map(|&v| super::number(v)));
                record.push(String::new());
            }
            Err(e) => {
                failed.push((id, e.clone()));
                record.extend(std::iter::repeat(String::new()).take(2 * figures.len()));
                record.push(e.clone());
            }
        }
        csv.write_record(&record).expect("writing to memory");
    }
    crate::io::write_atomically(&dir.join(CHECK_FILE), &csv.into_inner().expect("writing to memory"))?;
    let figures: Vec<FigureDeviation> = figures
        .iter()
        .zip(deviations)
        .map(|(&figure, (largest_relative, largest_absolute, sample))| FigureDeviation {
            figure,
            held: HELD.contains(&figure),
            largest_relative,
            largest_absolute,
            sample,
            not_held_because: reason(figure),
        })
        .collect();
    let exceeded = figures.iter().any(|f| f.held && f.sample.is_some() && !(f.largest_relative <= study.tolerance));
    Ok(Some(NumericalError {
        method: "samples re-run at the reference coupling step: the extremes of every varied parameter, then seeded random ones",
        step_s: study.step_s,
        reference_step_s: study.check_step_s,
        tolerance: study.tolerance,
        on_exceeded: study.on_exceeded,
        samples: ids,
        at_reference_step,
        failed,
        figures,
        exceeded,
    }))
}
