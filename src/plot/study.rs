//! Pictures of a parameter study: each figure's distribution (histogram beside its empirical CDF,
//! the budget drawn on both) and the sensitivity chart (rank correlation of every figure with every
//! varied parameter).

#![allow(clippy::neg_cmp_op_on_partial_ord)] // NaN-aware comparisons reject NaN too

use super::*;

/// One figure's values over a study, and its budget: (limit, exceedances, of, 95 % interval).
pub struct Distribution<'a> {
    pub title: &'a str,
    pub unit: &'a str,
    pub values: &'a [f64],
    pub budget: Option<(f64, usize, usize, [f64; 2])>,
}

const BUDGET: RGBColor = RGBColor(200, 30, 30);
const BARS: RGBColor = RGBColor(70, 110, 170);

/// Histogram and empirical CDF of one figure, side by side.
pub fn plot_distribution(path: &Path, subtitle: &str, d: &Distribution) -> Result<(), PlotError> {
    let format = format_of(path)?;
    let values: Vec<f64> = d.values.iter().copied().filter(|v| v.is_finite()).collect();
    if values.is_empty() {
        return Err(PlotError::Empty(format!("{}: no finished sample", d.title)));
    }
    render(path, format, &DistributionPainter { subtitle, d, values })
}

struct DistributionPainter<'a> {
    subtitle: &'a str,
    d: &'a Distribution<'a>,
    values: Vec<f64>,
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
        (WIDTH, 720)
    }

    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, _svg: bool) -> Result<(), PlotError> {
        let d = self.d;
        let mut sorted = self.values.clone();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let (lo, hi) = (sorted[0], sorted[n - 1]);
        // The x range: the data, and the budget when it is near enough to be read against them.
        let span = if hi > lo { hi - lo } else { lo.abs().max(1e-12) * 1e-3 };
        let (mut x0, mut x1) = (lo - 0.05 * span, hi + 0.05 * span);
        let budget_inside = d.budget.map(|(limit, ..)| limit >= lo - span && limit <= hi + span).unwrap_or(false);
        if let (true, Some((limit, ..))) = (budget_inside, d.budget) {
            x0 = x0.min(limit - 0.05 * span);
            x1 = x1.max(limit + 0.05 * span);
        }
        let bins = ((n as f64).sqrt().ceil() as usize).clamp(5, 40);
        let width = (hi - lo).max(span) / bins as f64;
        let mut counts = vec![0usize; bins];
        for &v in &sorted {
            let i = (((v - lo) / width).floor() as isize).clamp(0, bins as isize - 1) as usize;
            counts[i] += 1;
        }
        let top = *counts.iter().max().unwrap_or(&1) as f64 * 1.12;

        let mut chars = d.title.chars();
        let capitalised: String = chars.next().map(|c| c.to_uppercase().chain(chars).collect()).unwrap_or_default();
        let title = format!("{capitalised}: its distribution over the study");
        root.draw(&Text::new(title, (40, 18), bold(TITLE_SIZE))).map_err(draw_err)?;
        root.draw(&Text::new(self.subtitle, (40, 62), font(SUBTITLE_SIZE).color(&GREY_TEXT))).map_err(draw_err)?;
        if let Some((limit, k, of, [a, b])) = d.budget {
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
            root.draw(&Text::new(sub, (40, 92), font(SUBTITLE_SIZE).color(&BUDGET))).map_err(draw_err)?;
        }
        let body = root.margin(130, 10, 10, 20);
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
            let a = lo + i as f64 * width;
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

        if let (true, Some((limit, ..))) = (budget_inside, d.budget) {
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

/// Spearman's ρ of every figure (rows) with every varied parameter (columns), as coloured cells.
pub fn plot_sensitivity(
    path: &Path,
    subtitle: &str,
    parameters: &[String],
    figures: &[&str],
    rho: &[Vec<Option<f64>>],
) -> Result<(), PlotError> {
    let format = format_of(path)?;
    if parameters.is_empty() || figures.is_empty() {
        return Err(PlotError::Empty("no parameter or no figure to correlate".into()));
    }
    if rho.len() != figures.len() || rho.iter().any(|r| r.len() != parameters.len()) {
        return Err(PlotError::LengthMismatch {
            what: "the correlation table".into(),
            expected: figures.len() * parameters.len(),
            found: rho.iter().map(Vec::len).sum(),
        });
    }
    render(path, format, &SensitivityPainter { subtitle, parameters, figures, rho })
}

struct SensitivityPainter<'a> {
    subtitle: &'a str,
    parameters: &'a [String],
    figures: &'a [&'a str],
    rho: &'a [Vec<Option<f64>>],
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

impl SensitivityPainter<'_> {
    fn cell_w(&self) -> i32 {
        ((WIDTH as i32 - ROW_LABEL_W - 60) / self.parameters.len() as i32).min(300)
    }
}

impl Painter for SensitivityPainter<'_> {
    fn size(&self) -> (u32, u32) {
        (WIDTH, (255 + CELL_H * self.figures.len() as i32 + 40) as u32)
    }

    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, _svg: bool) -> Result<(), PlotError> {
        root.draw(&Text::new("Which parameter drives which figure", (40, 18), bold(TITLE_SIZE))).map_err(draw_err)?;
        let method =
            "Spearman rank correlation ρ of each figure with each varied parameter (—: a constant column, or under 3 finished samples)";
        root.draw(&Text::new(method, (40, 62), font(SUBTITLE_SIZE).color(&GREY_TEXT))).map_err(draw_err)?;
        root.draw(&Text::new(self.subtitle, (40, 92), font(SUBTITLE_SIZE).color(&GREY_TEXT))).map_err(draw_err)?;
        let w = self.cell_w();
        let top = 215;
        for (j, name) in self.parameters.iter().enumerate() {
            let x = ROW_LABEL_W + j as i32 * w + w / 2;
            root.draw(&Text::new(name.clone(), (x, top - 12), anchored(bold(LABEL_SIZE), HPos::Center, VPos::Bottom))).map_err(draw_err)?;
        }
        for (i, figure) in self.figures.iter().enumerate() {
            let y = top + i as i32 * CELL_H;
            root.draw(&Text::new(
                figure.to_string(),
                (ROW_LABEL_W - 16, y + CELL_H / 2),
                anchored(font(DESC_SIZE), HPos::Right, VPos::Center),
            ))
            .map_err(draw_err)?;
            for (j, r) in self.rho[i].iter().enumerate() {
                let x = ROW_LABEL_W + j as i32 * w;
                let colour = r.map(diverging).unwrap_or(RGBColor(235, 235, 235));
                root.draw(&Rectangle::new([(x + 2, y + 2), (x + w - 2, y + CELL_H - 2)], colour.filled())).map_err(draw_err)?;
                let text = r.map(|r| format!("{r:+.2}").replace('-', "−")).unwrap_or("—".into());
                let ink = if r.map(|r| r.abs() > 0.6).unwrap_or(false) { WHITE } else { INK };
                root.draw(&Text::new(text, (x + w / 2, y + CELL_H / 2), anchored(font(DESC_SIZE).color(&ink), HPos::Center, VPos::Center)))
                    .map_err(draw_err)?;
            }
        }
        Ok(())
    }
}
