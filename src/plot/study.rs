//! Pictures of a parameter study: each figure's distribution (histogram beside its empirical CDF,
//! the budget drawn on both), one row of panels per grid cell on a common x axis, and the
//! sensitivity chart (rank correlation of every figure with every varied parameter), one block per
//! cell.

#![allow(clippy::neg_cmp_op_on_partial_ord)] // NaN-aware comparisons reject NaN too

use super::*;

/// One figure's values over a study: one panel per grid cell (one for a study without grid axes).
pub struct Distribution<'a> {
    pub title: &'a str,
    pub unit: &'a str,
    pub panels: Vec<DistributionPanel>,
}

/// One cell's values of the figure, and its budget: (limit, exceedances, of, 95 % interval).
pub struct DistributionPanel {
    /// "drive.speed = 0.5" ("" for the whole study).
    pub label: String,
    pub values: Vec<f64>,
    pub budget: Option<(f64, usize, usize, [f64; 2])>,
}

/// Height of one cell's row of panels [px].
const PANEL_ROW_H: i32 = 600;
/// Most cells one picture draws (summary.json holds them all).
pub const MAX_CELL_PANELS: usize = 12;

const BUDGET: RGBColor = RGBColor(200, 30, 30);
const BARS: RGBColor = RGBColor(70, 110, 170);

/// Histogram and empirical CDF of one figure, side by side, one row per cell on a common x axis.
pub fn plot_distribution(path: &Path, subtitle: &str, d: &Distribution) -> Result<(), PlotError> {
    let format = format_of(path)?;
    let panels: Vec<(usize, Vec<f64>)> = d
        .panels
        .iter()
        .take(MAX_CELL_PANELS)
        .enumerate()
        .map(|(i, p)| (i, p.values.iter().copied().filter(|v| v.is_finite()).collect::<Vec<f64>>()))
        .filter(|(_, v)| !v.is_empty())
        .collect();
    if panels.is_empty() {
        return Err(PlotError::Empty(format!("{}: no finished sample", d.title)));
    }
    render(path, format, &DistributionPainter { subtitle, d, panels })
}

struct DistributionPainter<'a> {
    subtitle: &'a str,
    d: &'a Distribution<'a>,
    /// (index into d.panels, finite values) of the panels drawn.
    panels: Vec<(usize, Vec<f64>)>,
}

fn percent(p: f64) -> String {
    let x = 100.0 * p;
    if x == 0.0 {
        "0 %".into()
    } else if x < 0.1 {
        format!("{x:.3} %")
    } else {
        format!("{x:.2} %")
    }
}

impl Painter for DistributionPainter<'_> {
    fn size(&self) -> (u32, u32) {
        let rows = self.panels.len() as i32;
        (WIDTH, (100 + rows * if self.labelled() { PANEL_ROW_H + 40 } else { PANEL_ROW_H + 20 }) as u32)
    }

    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, _svg: bool) -> Result<(), PlotError> {
        let d = self.d;
        let mut chars = d.title.chars();
        let capitalised: String = chars.next().map(|c| c.to_uppercase().chain(chars).collect()).unwrap_or_default();
        let title = if self.labelled() {
            format!("{capitalised}: its distribution in each grid cell")
        } else {
            format!("{capitalised}: its distribution over the study")
        };
        root.draw(&Text::new(title, (40, 18), bold(TITLE_SIZE))).map_err(draw_err)?;
        let mut subtitle = self.subtitle.to_string();
        if self.hidden() > 0 {
            subtitle += &format!(" (the first {} of {} cells drawn; summary.json has them all)", self.panels.len(), d.panels.len());
        }
        root.draw(&Text::new(subtitle, (40, 62), font(SUBTITLE_SIZE).color(&GREY_TEXT))).map_err(draw_err)?;
        // One x range for every cell, so the cells read against each other and against the budget.
        let all: Vec<f64> = self.panels.iter().flat_map(|(_, v)| v.iter().copied()).collect();
        let lo = all.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = all.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let span = if hi > lo { hi - lo } else { lo.abs().max(1e-12) * 1e-3 };
        let (mut x0, mut x1) = (lo - 0.05 * span, hi + 0.05 * span);
        let limit = self.panels.iter().find_map(|(i, _)| d.panels[*i].budget.map(|b| b.0));
        let budget_inside = limit.map(|l| l >= lo - span && l <= hi + span).unwrap_or(false);
        if let (true, Some(l)) = (budget_inside, limit) {
            x0 = x0.min(l - 0.05 * span);
            x1 = x1.max(l + 0.05 * span);
        }
        let body = root.margin(100, 0, 0, 0);
        let rows = body.split_evenly((self.panels.len(), 1));
        for ((i, values), area) in self.panels.iter().zip(rows) {
            self.paint_row(&area, &d.panels[*i], values, (x0, x1), span, budget_inside)?;
        }
        Ok(())
    }
}

impl DistributionPainter<'_> {
    fn labelled(&self) -> bool {
        self.panels.iter().any(|(i, _)| !self.d.panels[*i].label.is_empty())
    }

    fn hidden(&self) -> usize {
        self.d.panels.len().saturating_sub(MAX_CELL_PANELS)
    }

    fn paint_row<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        panel: &DistributionPanel,
        values: &[f64],
        (x0, x1): (f64, f64),
        span: f64,
        budget_inside: bool,
    ) -> Result<(), PlotError> {
        let d = self.d;
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let (lo, hi) = (sorted[0], sorted[n - 1]);
        let bins = ((n as f64).sqrt().ceil() as usize).clamp(5, 40);
        // A cell much narrower than the common range still gets its bins (not one bar).
        let own_span = if hi > lo { hi - lo } else { span * 1e-3 };
        let width = own_span / bins as f64;
        let origin = lo;
        let count = bins;
        let mut counts = vec![0usize; count];
        for &v in &sorted {
            let i = (((v - origin) / width).floor() as isize).clamp(0, count as isize - 1) as usize;
            counts[i] += 1;
        }
        let top = *counts.iter().max().unwrap_or(&1) as f64 * 1.12;

        let mut y = 8;
        if !panel.label.is_empty() {
            area.draw(&Text::new(format!("{}   ({n} samples)", panel.label), (40, y), bold(SUBTITLE_SIZE))).map_err(draw_err)?;
            y += 32;
        }
        if let Some((limit, k, of, [a, b])) = panel.budget {
            let mut sub = format!(
                "Budget {limit} {}: {k} of {of} samples above it, P(exceed) = {}, 95 % Clopper–Pearson interval {} – {}",
                d.unit,
                percent(k as f64 / of as f64),
                percent(a),
                percent(b)
            );
            if !budget_inside {
                sub += if limit > hi { " (the budget lies far above every sample)" } else { " (the budget lies far below every sample)" };
            }
            area.draw(&Text::new(sub, (40, y), font(SUBTITLE_SIZE).color(&BUDGET))).map_err(draw_err)?;
        }
        let body = area.margin(if panel.label.is_empty() { 30 } else { 62 }, 10, 10, 20);
        let (ticks, step) = linear_ticks(x0, x1, 6);
        let (decimals, _) = linear_label_format(&ticks, step, false);
        let x_label = |v: &f64| fmt_fixed(*v, decimals);
        let (left, right) = body.split_horizontally(WIDTH as i32 / 2);
        let x_desc = format!("{} [{}]", d.title, d.unit);

        let mut hist = ChartBuilder::on(&left)
            .margin(20)
            .x_label_area_size(70)
            .y_label_area_size(90)
            .build_cartesian_2d(x0..x1, 0.0..top)
            .map_err(draw_err)?;
        hist.configure_mesh()
            .light_line_style(GRID_MINOR)
            .bold_line_style(GRID_MAJOR)
            .x_desc(x_desc.as_str())
            .y_desc("samples per bin")
            .x_labels(6)
            .x_label_formatter(&x_label)
            .y_label_formatter(&|v| format!("{v:.0}"))
            .label_style(font(TICK_SIZE))
            .axis_desc_style(font(DESC_SIZE))
            .draw()
            .map_err(draw_err)?;
        hist.draw_series(counts.iter().enumerate().filter(|(_, c)| **c > 0).map(|(i, &c)| {
            let a = origin + i as f64 * width;
            Rectangle::new([(a, 0.0), (a + width, c as f64)], BARS.mix(0.85).filled())
        }))
        .map_err(draw_err)?;

        let mut cdf = ChartBuilder::on(&right)
            .margin(20)
            .x_label_area_size(70)
            .y_label_area_size(90)
            .build_cartesian_2d(x0..x1, 0.0..1.02)
            .map_err(draw_err)?;
        cdf.configure_mesh()
            .light_line_style(GRID_MINOR)
            .bold_line_style(GRID_MAJOR)
            .x_desc(x_desc.as_str())
            .y_desc("fraction of samples ≤ x (empirical CDF)")
            .x_labels(6)
            .x_label_formatter(&x_label)
            .y_label_formatter(&|v| format!("{v:.1}"))
            .label_style(font(TICK_SIZE))
            .axis_desc_style(font(DESC_SIZE))
            .draw()
            .map_err(draw_err)?;
        // The empirical CDF as a staircase.
        let mut steps = vec![(x0, 0.0)];
        for (i, &v) in sorted.iter().enumerate() {
            steps.push((v, i as f64 / n as f64));
            steps.push((v, (i + 1) as f64 / n as f64));
        }
        steps.push((x1, 1.0));
        cdf.draw_series(LineSeries::new(steps, SPECTRUM_LINE.stroke_width(3))).map_err(draw_err)?;

        if let (true, Some((limit, ..))) = (budget_inside, panel.budget) {
            // The label near the top of the histogram and near the foot of the CDF, away from the data.
            type Chart<'c, B> =
                ChartContext<'c, B, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>;
            let dashed = |chart: &mut Chart<DB>, y1: f64, label_at: f64| {
                let segments = 40;
                let series = (0..segments).step_by(2).map(|i| {
                    let (a, b) = (y1 * i as f64 / segments as f64, y1 * (i + 1) as f64 / segments as f64);
                    PathElement::new(vec![(limit, a), (limit, b)], BUDGET.stroke_width(3))
                });
                chart.draw_series(series).map_err(draw_err)?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!(" budget {limit} {}", d.unit),
                        (limit, y1 * label_at),
                        font(LABEL_SIZE).color(&BUDGET),
                    )))
                    .map_err(draw_err)?;
                Ok::<(), PlotError>(())
            };
            dashed(&mut hist, top, 0.97)?;
            dashed(&mut cdf, 1.02, 0.1)?;
        }
        Ok(())
    }
}

/// One block of the sensitivity chart: a grid cell's (or the pooled study's) ρ of every figure
/// (rows) with every parameter (columns).
pub struct SensitivityBlock {
    /// "drive.speed = 0.5" ("" for the whole study).
    pub label: String,
    pub parameters: Vec<String>,
    pub rho: Vec<Vec<Option<f64>>>,
}

/// Spearman's ρ of every figure (rows) with every varied parameter (columns), as coloured cells,
/// one block per grid cell.
pub fn plot_sensitivity(path: &Path, subtitle: &str, figures: &[&str], blocks: &[SensitivityBlock]) -> Result<(), PlotError> {
    let format = format_of(path)?;
    let blocks: Vec<&SensitivityBlock> = blocks.iter().take(MAX_CELL_PANELS).collect();
    if blocks.is_empty() || blocks.iter().any(|b| b.parameters.is_empty()) || figures.is_empty() {
        return Err(PlotError::Empty("no parameter or no figure to correlate".into()));
    }
    for b in &blocks {
        if b.rho.len() != figures.len() || b.rho.iter().any(|r| r.len() != b.parameters.len()) {
            return Err(PlotError::LengthMismatch {
                what: "the correlation table".into(),
                expected: figures.len() * b.parameters.len(),
                found: b.rho.iter().map(Vec::len).sum(),
            });
        }
    }
    render(path, format, &SensitivityPainter { subtitle, figures, blocks })
}

struct SensitivityPainter<'a> {
    subtitle: &'a str,
    figures: &'a [&'a str],
    blocks: Vec<&'a SensitivityBlock>,
}

const CELL_H: i32 = 64;
const ROW_LABEL_W: i32 = 330;

/// Blue (−1) through white (0) to red (+1).
fn diverging(r: f64) -> RGBColor {
    let t = r.clamp(-1.0, 1.0);
    let (end, w) = if t < 0.0 { ((33.0, 102.0, 172.0), -t) } else { ((178.0, 24.0, 43.0), t) };
    let mix = |e: f64| (255.0 + (e - 255.0) * w).round() as u8;
    RGBColor(mix(end.0), mix(end.1), mix(end.2))
}

/// Height of a block's header (its label and the parameters' names) [px].
const BLOCK_HEADER_H: i32 = 100;

impl SensitivityPainter<'_> {
    fn cell_w(&self, block: &SensitivityBlock) -> i32 {
        ((WIDTH as i32 - ROW_LABEL_W - 60) / block.parameters.len() as i32).min(300)
    }

    fn block_h(&self) -> i32 {
        BLOCK_HEADER_H + CELL_H * self.figures.len() as i32 + 20
    }
}

impl Painter for SensitivityPainter<'_> {
    fn size(&self) -> (u32, u32) {
        (WIDTH, (115 + self.block_h() * self.blocks.len() as i32 + 20) as u32)
    }

    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, _svg: bool) -> Result<(), PlotError> {
        let cells = self.blocks.iter().any(|b| !b.label.is_empty());
        let title = if cells { "Which parameter drives which figure, in each grid cell" } else { "Which parameter drives which figure" };
        root.draw(&Text::new(title, (40, 18), bold(TITLE_SIZE))).map_err(draw_err)?;
        let method = if cells {
            "Spearman rank correlation ρ of each figure with each drawn parameter within the cell (—: a constant column, or under 3 finished samples)"
        } else {
            "Spearman rank correlation ρ of each figure with each varied parameter (—: a constant column, or under 3 finished samples)"
        };
        root.draw(&Text::new(method, (40, 62), font(SUBTITLE_SIZE).color(&GREY_TEXT))).map_err(draw_err)?;
        root.draw(&Text::new(self.subtitle, (40, 92), font(SUBTITLE_SIZE).color(&GREY_TEXT))).map_err(draw_err)?;
        for (b, block) in self.blocks.iter().enumerate() {
            let y0 = 115 + b as i32 * self.block_h();
            if !block.label.is_empty() {
                root.draw(&Text::new(block.label.clone(), (40, y0 + 20), bold(SUBTITLE_SIZE))).map_err(draw_err)?;
            }
            let w = self.cell_w(block);
            let top = y0 + BLOCK_HEADER_H;
            for (j, name) in block.parameters.iter().enumerate() {
                let x = ROW_LABEL_W + j as i32 * w + w / 2;
                root.draw(&Text::new(name.clone(), (x, top - 12), anchored(bold(LABEL_SIZE), HPos::Center, VPos::Bottom)))
                    .map_err(draw_err)?;
            }
            for (i, figure) in self.figures.iter().enumerate() {
                let y = top + i as i32 * CELL_H;
                root.draw(&Text::new(
                    figure.to_string(),
                    (ROW_LABEL_W - 16, y + CELL_H / 2),
                    anchored(font(DESC_SIZE), HPos::Right, VPos::Center),
                ))
                .map_err(draw_err)?;
                for (j, r) in block.rho[i].iter().enumerate() {
                    let x = ROW_LABEL_W + j as i32 * w;
                    let colour = r.map(diverging).unwrap_or(RGBColor(235, 235, 235));
                    root.draw(&Rectangle::new([(x + 2, y + 2), (x + w - 2, y + CELL_H - 2)], colour.filled())).map_err(draw_err)?;
                    let text = r.map(|r| format!("{r:+.2}").replace('-', "−")).unwrap_or("—".into());
                    let ink = if r.map(|r| r.abs() > 0.6).unwrap_or(false) { WHITE } else { INK };
                    root.draw(&Text::new(
                        text,
                        (x + w / 2, y + CELL_H / 2),
                        anchored(font(DESC_SIZE).color(&ink), HPos::Center, VPos::Center),
                    ))
                    .map_err(draw_err)?;
                }
            }
        }
        Ok(())
    }
}
