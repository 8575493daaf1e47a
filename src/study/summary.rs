//! The end of a study: the plan joined with its runs (`results.csv`), the statistics of each figure,
//! the probability of exceeding each budget with an exact confidence interval, and the rank
//! correlation of each figure with each varied parameter (`summary.json`).
//!
//! - Percentiles interpolate linearly between order statistics (Hyndman and Fan's type 7, numpy's
//!   default), so a reader checks them with `numpy.percentile`.
//! - The exceedance interval is Clopper and Pearson's exact binomial interval: it holds its 95 %
//!   whatever the sample size and stays honest when no sample exceeds (0 of 1000 gives [0, 0.37 %],
//!   not the normal approximation's [0, 0]).
//! - Sensitivity is Spearman's rank correlation: monotone effects of any shape, insensitive to the
//!   units and the tails of the figures; with Latin-hypercube plans its noise is about 1/√n.
//!
//! Failed samples are counted and listed, not silently dropped; the statistics are over the runs
//! that finished.

use super::journal::{Run, RunStatus};
use super::plan::Plan;
use super::spec::{Budget, Study};
use super::Figure;
use crate::error::{Error, Result};
use serde::Serialize;
use statrs::distribution::{Beta, ContinuousCDF};
use std::path::Path;

pub const RESULTS_FILE: &str = "results.csv";
pub const SUMMARY_FILE: &str = "summary.json";
/// results.csv's column of each chain sample's own coupling step.
pub const COUPLING_STEP_COLUMN: &str = "coupling_step_s";
/// Percentiles reported for every figure [%].
pub const PERCENTILES: [f64; 5] = [1.0, 5.0, 50.0, 95.0, 99.0];

/// The plan and its runs, one row per sample.
pub struct Results<'a> {
    pub study: &'a Study,
    pub plan: &'a Plan,
    /// runs[id].
    pub runs: Vec<Run>,
}

impl<'a> Results<'a> {
    /// Joins the plan with the runs; every sample must have exactly one.
    pub fn join(study: &'a Study, plan: &'a Plan, runs: &[Run]) -> Result<Self> {
        let mut by_id: Vec<Option<Run>> = vec![None; plan.len()];
        for r in runs {
            if r.id < plan.len() && by_id[r.id].is_none() {
                by_id[r.id] = Some(r.clone());
            }
        }
        let missing: Vec<usize> = by_id.iter().enumerate().filter(|(_, r)| r.is_none()).map(|(i, _)| i).collect();
        if !missing.is_empty() {
            let shown: Vec<String> = missing.iter().take(10).map(|i| i.to_string()).collect();
            return Err(Error::Input(format!(
                "{} of {} samples have no run in runs.csv (ids {}{}): let their runner finish, or run them here with --resume",
                missing.len(),
                plan.len(),
                shown.join(", "),
                if missing.len() > 10 { ", …" } else { "" }
            )));
        }
        Ok(Results { study, plan, runs: by_id.into_iter().map(|r| r.expect("every id checked")).collect() })
    }

    /// The finished values of one figure, in id order (with their ids).
    pub fn values(&self, figure: Figure) -> Vec<(usize, f64)> {
        let k = self.study.run.figures().iter().position(|f| *f == figure).expect("a figure of this run kind");
        self.runs.iter().filter(|r| r.status == RunStatus::Ok).map(|r| (r.id, r.figures[k])).collect()
    }

    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let figures = self.study.run.figures();
        let mut header: Vec<String> = vec!["id".into()];
        header.extend(self.plan.names.iter().cloned());
        let chain = self.study.run == super::RunKind::Chain;
        if chain {
            header.push(COUPLING_STEP_COLUMN.to_string());
        }
        header.extend(figures.iter().map(|f| f.column().to_string()));
        header.extend(self.study.budgets.iter().map(|b| format!("{}_ok", b.figure.key())));
        header.extend(["status".to_string(), "error".to_string()]);
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(&header).expect("writing to memory");
        for r in &self.runs {
            let ok = r.status == RunStatus::Ok;
            let mut record = vec![r.id.to_string()];
            record.extend(self.plan.rows[r.id].iter().map(|&x| super::number(x)));
            if chain {
                let step = self.plan.parameters(self.study, r.id).map(|p| self.study.coupling_step(&p));
                record.push(step.map(super::number).unwrap_or_default());
            }
            record.extend(r.figures.iter().map(|&x| if ok { super::number(x) } else { String::new() }));
            for b in &self.study.budgets {
                let k = figures.iter().position(|f| *f == b.figure).expect("budgets are on the run's figures");
                record.push(if ok { ((r.figures[k] <= b.limit) as u8).to_string() } else { String::new() });
            }
            record.push(if ok { "ok" } else { "failed" }.to_string());
            record.push(r.error.clone());
            w.write_record(&record).expect("writing to memory");
        }
        crate::io::write_atomically(path, &w.into_inner().expect("writing to memory"))?;
        Ok(())
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Percentile {
    pub percent: f64,
    pub value: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct FigureStatistics {
    pub figure: Figure,
    pub column: &'static str,
    pub unit: &'static str,
    pub count: usize,
    pub mean: f64,
    /// Sample standard deviation (n − 1).
    pub std: f64,
    pub min: f64,
    pub max: f64,
    pub percentiles: Vec<Percentile>,
}

#[derive(Debug, Clone, Serialize)]
pub struct BudgetSummary {
    pub figure: Figure,
    pub limit: f64,
    pub unit: &'static str,
    /// Finished runs with the figure above the limit.
    pub exceedances: usize,
    pub of: usize,
    pub probability: f64,
    /// Clopper–Pearson 95 % interval of the exceedance probability.
    pub interval95: [f64; 2],
}

#[derive(Debug, Clone, Serialize)]
pub struct FigureSensitivity {
    pub figure: Figure,
    /// Spearman's ρ with each parameter of `parameters` (null where a column is constant).
    pub rho: Vec<Option<f64>>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Sensitivity {
    pub method: &'static str,
    pub parameters: Vec<String>,
    pub figures: Vec<FigureSensitivity>,
}

#[derive(Debug, Clone, Serialize)]
pub struct FailedSample {
    pub id: usize,
    pub error: String,
}

/// A grid cell's values of the grid axes, as a JSON object in the spec's order.
#[derive(Debug, Clone, PartialEq)]
pub struct GridValues(pub Vec<(String, f64)>);

impl Serialize for GridValues {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            map.serialize_entry(k, v)?;
        }
        map.end()
    }
}

impl GridValues {
    /// "drive.speed = 0.5, bearing.arrangement = 1" ("" without grid axes).
    pub fn describe(&self) -> String {
        self.0.iter().map(|(k, v)| format!("{k} = {v}")).collect::<Vec<_>>().join(", ")
    }
}

/// The statistics of a set of samples: a grid cell, or the whole study pooled.
#[derive(Debug, Clone, Serialize)]
pub struct Statistics {
    pub samples: usize,
    pub finished: usize,
    pub figures: Vec<FigureStatistics>,
    pub budgets: Vec<BudgetSummary>,
    pub sensitivity: Sensitivity,
}

/// One grid cell (the whole study when the spec has no grid axes): its grid values and the
/// statistics over its draws. A pure grid's cell holds one sample: its values, not statistics.
#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    pub grid: GridValues,
    /// Sample ids of the cell: first..first + samples.
    pub first_id: usize,
    #[serde(flatten)]
    pub content: CellContent,
}

#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum CellContent {
    Statistics(Statistics),
    /// A pure grid's point: one sample.
    Point(Point),
}

#[derive(Debug, Clone, Serialize)]
pub struct Point {
    pub status: &'static str,
    /// Figure key → value (absent for a failed sample).
    pub values: GridValues,
    /// Per budget: figure, limit, within it.
    pub budgets: Vec<Verdict>,
    #[serde(skip_serializing_if = "String::is_empty")]
    pub error: String,
}

#[derive(Debug, Clone, Serialize)]
pub struct Verdict {
    pub figure: Figure,
    pub limit: f64,
    pub ok: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct Pooled {
    /// Says what it is: statistics over every grid cell together.
    pub label: String,
    #[serde(flatten)]
    pub statistics: Statistics,
}

#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub run: &'static str,
    pub samples: usize,
    pub finished: usize,
    pub failed: Vec<FailedSample>,
    /// The grid axes (empty: one cell, the whole study).
    pub grid: Vec<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    pub cells: Vec<Cell>,
    /// Only where the spec asks for it (`[sweep] pooled = true`) and the study has grid axes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pooled: Option<Pooled>,
    /// Chain runs: the numerical-error check (`[sweep] check_samples`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub numerical_error: Option<super::check::NumericalError>,
}

impl Summary {
    /// The cells that hold statistics (not a pure grid's points), with their grid values.
    pub fn statistics(&self) -> impl Iterator<Item = (&GridValues, &Statistics)> {
        self.cells.iter().filter_map(|c| match &c.content {
            CellContent::Statistics(s) => Some((&c.grid, s)),
            CellContent::Point(_) => None,
        })
    }
}

/// Percentile `percent` ∈ [0, 100] of sorted values, linear between order statistics (type 7).
pub fn percentile(sorted: &[f64], percent: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * percent / 100.0;
            let i = (h.floor() as usize).min(n - 2);
            sorted[i] + (h - i as f64) * (sorted[i + 1] - sorted[i])
        }
    }
}

/// Clopper–Pearson interval of a binomial proportion: k successes in n trials, confidence level
/// `confidence` (0.95 for 95 %). [lower, upper] are the β quantiles (α/2) of Beta(k, n − k + 1) and
/// (1 − α/2) of Beta(k + 1, n − k), with 0 for k = 0 and 1 for k = n.
pub fn clopper_pearson(k: usize, n: usize, confidence: f64) -> Option<[f64; 2]> {
    if n == 0 || k > n {
        return None;
    }
    let alpha = 1.0 - confidence;
    let (k, n) = (k as f64, n as f64);
    let lower = if k == 0.0 { 0.0 } else { Beta::new(k, n - k + 1.0).ok()?.inverse_cdf(alpha / 2.0) };
    let upper = if k == n { 1.0 } else { Beta::new(k + 1.0, n - k).ok()?.inverse_cdf(1.0 - alpha / 2.0) };
    Some([lower, upper])
}

/// Ranks 1..n, ties sharing their mean rank.
fn ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut ranks = vec![0.0; values.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && values[order[j + 1]] == values[order[i]] {
            j += 1;
        }
        let mean_rank = (i + j) as f64 / 2.0 + 1.0;
        for &o in &order[i..=j] {
            ranks[o] = mean_rank;
        }
        i = j + 1;
    }
    ranks
}

/// Spearman's rank correlation of x and y (Pearson's on the tie-averaged ranks); `None` for fewer
/// than three pairs or a constant column.
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() || x.len() < 3 {
        return None;
    }
    let (rx, ry) = (ranks(x), ranks(y));
    let n = x.len() as f64;
    let (mx, my) = (rx.iter().sum::<f64>() / n, ry.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    (sxx > 0.0 && syy > 0.0).then(|| (sxy / (sxx * syy).sqrt()).clamp(-1.0, 1.0))
}

fn statistics(figure: Figure, values: &[f64]) -> FigureStatistics {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = values.len();
    let mean = values.iter().sum::<f64>() / n as f64;
    let std = if n > 1 { (values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1) as f64).sqrt() } else { f64::NAN };
    FigureStatistics {
        figure,
        column: figure.column(),
        unit: figure.unit(),
        count: n,
        mean,
        std,
        min: sorted.first().copied().unwrap_or(f64::NAN),
        max: sorted.last().copied().unwrap_or(f64::NAN),
        percentiles: PERCENTILES.iter().map(|&p| Percentile { percent: p, value: percentile(&sorted, p) }).collect(),
    }
}

fn budget_summary(b: &Budget, values: &[f64]) -> BudgetSummary {
    let exceedances = values.iter().filter(|v| **v > b.limit).count();
    let of = values.len();
    BudgetSummary {
        figure: b.figure,
        limit: b.limit,
        unit: b.figure.unit(),
        exceedances,
        of,
        probability: if of > 0 { exceedances as f64 / of as f64 } else { f64::NAN },
        interval95: clopper_pearson(exceedances, of, 0.95).unwrap_or([f64::NAN; 2]),
    }
}

/// The statistics of the finished runs among `ids`, with Spearman's ρ over the parameter columns
/// `columns`.
fn statistics_of(study: &Study, results: &Results, ids: &[usize], columns: &[usize]) -> Statistics {
    let figures = study.run.figures();
    let finished: Vec<&Run> = ids.iter().map(|&id| &results.runs[id]).filter(|r| r.status == RunStatus::Ok).collect();
    let column = |k: usize| -> Vec<f64> { finished.iter().map(|r| r.figures[k]).collect() };
    let parameter_columns: Vec<Vec<f64>> = columns.iter().map(|&j| finished.iter().map(|r| results.plan.rows[r.id][j]).collect()).collect();
    Statistics {
        samples: ids.len(),
        finished: finished.len(),
        figures: figures.iter().enumerate().map(|(k, &f)| statistics(f, &column(k))).collect(),
        budgets: study
            .budgets
            .iter()
            .map(|b| budget_summary(b, &column(figures.iter().position(|f| *f == b.figure).expect("a figure of the run"))))
            .collect(),
        sensitivity: Sensitivity {
            method: "Spearman rank correlation",
            parameters: columns.iter().map(|&j| results.plan.names[j].clone()).collect(),
            figures: figures
                .iter()
                .enumerate()
                .map(|(k, &f)| {
                    let y = column(k);
                    FigureSensitivity { figure: f, rho: parameter_columns.iter().map(|x| spearman(x, &y)).collect() }
                })
                .collect(),
        },
    }
}

/// Samples per grid cell: the draws, or one for a pure grid. Cell c holds ids c·n .. (c + 1)·n.
fn per_cell(study: &Study) -> usize {
    study.draws.max(1)
}

/// The statistics of a joined study: per grid cell, pooled where the spec asks.
pub fn summarize(study: &Study, results: &Results, numerical_error: Option<super::check::NumericalError>) -> Summary {
    let figures = study.run.figures();
    let n = per_cell(study);
    let grid_columns = study.grid_columns();
    let drawn = study.drawn_columns();
    let cells: Vec<Cell> = (0..results.runs.len() / n)
        .map(|c| {
            let ids: Vec<usize> = (c * n..(c + 1) * n).collect();
            let grid = GridValues(grid_columns.iter().map(|&j| (results.plan.names[j].clone(), results.plan.rows[c * n][j])).collect());
            let content = if study.draws == 0 {
                let r = &results.runs[c * n];
                let ok = r.status == RunStatus::Ok;
                CellContent::Point(Point {
                    status: if ok { "ok" } else { "failed" },
                    values: GridValues(if ok {
                        figures.iter().zip(&r.figures).map(|(f, &v)| (f.key().to_string(), v)).collect()
                    } else {
                        vec![]
                    }),
                    budgets: if ok {
                        study
                            .budgets
                            .iter()
                            .map(|b| {
                                let v = r.figures[figures.iter().position(|f| *f == b.figure).expect("a figure of the run")];
                                Verdict { figure: b.figure, limit: b.limit, ok: v <= b.limit }
                            })
                            .collect()
                    } else {
                        vec![]
                    },
                    error: r.error.clone(),
                })
            } else {
                CellContent::Statistics(statistics_of(study, results, &ids, &drawn))
            };
            Cell { grid, first_id: c * n, content }
        })
        .collect();
    let finished = results.runs.iter().filter(|r| r.status == RunStatus::Ok).count();
    let all: Vec<usize> = (0..results.runs.len()).collect();
    let every: Vec<usize> = (0..results.plan.names.len()).collect();
    let pooled = (study.pooled && !grid_columns.is_empty()).then(|| Pooled {
        label: format!("pooled over all {} grid cells: a mixture of the cells, not a distribution of any one of them", cells.len()),
        statistics: statistics_of(study, results, &all, &every),
    });
    let note = (study.draws == 0).then(|| {
        "a pure grid has one sample per cell: each cell gives that sample's values; statistics need draws \
         (a distribution in [parameters] and [sweep] samples)"
            .to_string()
    });
    Summary {
        run: study.run.name(),
        samples: results.runs.len(),
        finished,
        failed: results
            .runs
            .iter()
            .filter(|r| r.status == RunStatus::Failed)
            .map(|r| FailedSample { id: r.id, error: r.error.clone() })
            .collect(),
        grid: grid_columns.iter().map(|&j| results.plan.names[j].clone()).collect(),
        note,
        cells,
        pooled,
        numerical_error,
    }
}

/// One histogram-and-CDF picture per figure (a row per grid cell, and the pooled row where the spec
/// asks for it), and the sensitivity chart (a block per cell). A pure grid draws only what is
/// pooled: one sample per cell has no distribution.
pub(super) fn draw_pictures(dir: &Path, study: &Study, results: &Results, summary: &Summary) -> Result<()> {
    use crate::plot::{plot_distribution, plot_sensitivity, Distribution as Shown, DistributionPanel, SensitivityBlock};
    let subtitle = format!(
        "{} samples ({} {}{}), {} finished; run = {}",
        summary.samples,
        match study.sampling {
            super::Sampling::Random => "Monte Carlo",
            super::Sampling::Lhs => "Latin hypercube",
            super::Sampling::Grid => "grid",
        },
        if study.draws > 0 { format!("{} draws", study.draws) } else { "points".to_string() },
        if summary.cells.len() > 1 { format!(" in each of {} grid cells", summary.cells.len()) } else { String::new() },
        summary.finished,
        study.run.name()
    );
    // (label, ids, statistics) of every block drawn.
    let n = per_cell(study);
    let mut blocks: Vec<(String, Vec<usize>, &Statistics)> = summary
        .cells
        .iter()
        .filter_map(|c| match &c.content {
            CellContent::Statistics(s) => Some((c.grid.describe(), (c.first_id..c.first_id + n).collect(), s)),
            CellContent::Point(_) => None,
        })
        .collect();
    if let Some(p) = &summary.pooled {
        blocks.push((format!("POOLED: {}", p.label), (0..results.runs.len()).collect(), &p.statistics));
    }
    if blocks.is_empty() {
        return Ok(());
    }
    let figures = study.run.figures();
    for (k, &figure) in figures.iter().enumerate() {
        let panels: Vec<DistributionPanel> = blocks
            .iter()
            .map(|(label, ids, stats)| {
                let budget = stats.budgets.iter().find(|b| b.figure == figure);
                DistributionPanel {
                    label: label.clone(),
                    values: ids.iter().map(|&id| &results.runs[id]).filter(|r| r.status == RunStatus::Ok).map(|r| r.figures[k]).collect(),
                    budget: budget.map(|b| (b.limit, b.exceedances, b.of, b.interval95)),
                }
            })
            .collect();
        if panels.iter().all(|p| p.values.is_empty()) {
            // Every sample failed: summary.json lists why; there is no distribution to draw.
            continue;
        }
        let shown = Shown { title: figure.description(), unit: figure.unit(), panels };
        plot_distribution(&dir.join(format!("distribution_{}.png", figure.key())), &subtitle, &shown)?;
    }
    let figure_names: Vec<&str> = figures.iter().map(|f| f.description()).collect();
    let sensitivity: Vec<SensitivityBlock> = blocks
        .iter()
        .map(|(label, _, stats)| SensitivityBlock {
            label: label.clone(),
            parameters: stats.sensitivity.parameters.clone(),
            rho: stats.sensitivity.figures.iter().map(|f| f.rho.clone()).collect(),
        })
        .collect();
    plot_sensitivity(&dir.join("sensitivity.png"), &subtitle, &figure_names, &sensitivity)?;
    Ok(())
}
