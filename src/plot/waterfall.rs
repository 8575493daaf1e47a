//! Waterfall colour maps over shaft speed and frequency, with order lines and natural frequencies.

#![allow(clippy::neg_cmp_op_on_partial_ord)] // NaN-aware comparisons reject NaN too

use super::*;

/// A waterfall / Campbell-style colour map of one channel: x = frequency (Hz, log axis), y = shaft speed (rad/s), colour = log10 amplitude (a colour bar with unit and decades at the side), one horizontal band per speed (speeds are few, e.g. the paper's eight 0.25..2 rad/s, not evenly spaced necessarily: each band spans half-way to its neighbours), order lines drawn as labelled lines f = k·ω across the speed range, natural frequencies as labelled vertical dashed lines. amplitude[i][k] is the amplitude at speeds_rad_s[i] and frequency_hz[k] (same frequency grid for every speed). Amplitudes ≤ 0 or below (max·1e-7) are clipped to the colour map floor.
#[allow(clippy::too_many_arguments)]
pub fn plot_waterfall(
    path: &Path,
    title: &str,
    channel: &Series, /* name & unit; values unused may be &[] */
    speeds_rad_s: &[f64],
    frequency_hz: &[f64],
    amplitude: &[Vec<f64>],
    orders: &[OrderLine],
    natural_frequencies: &[Marker],
) -> Result<(), PlotError> {
    let format = format_of(path)?;
    if speeds_rad_s.is_empty() {
        return Err(PlotError::Empty("no shaft speeds given".into()));
    }
    if frequency_hz.is_empty() {
        return Err(PlotError::Empty("the frequency axis has no samples".into()));
    }
    if amplitude.len() != speeds_rad_s.len() {
        return Err(PlotError::LengthMismatch {
            what: "amplitude (rows, one per speed)".into(),
            expected: speeds_rad_s.len(),
            found: amplitude.len(),
        });
    }
    for (i, row) in amplitude.iter().enumerate() {
        if row.len() != frequency_hz.len() {
            return Err(PlotError::LengthMismatch {
                what: format!("amplitude row {i} (speed {} rad/s)", speeds_rad_s[i]),
                expected: frequency_hz.len(),
                found: row.len(),
            });
        }
    }
    // Frequency bins usable on a log axis, sorted.
    let mut bins: Vec<(f64, usize)> =
        frequency_hz.iter().enumerate().filter(|(_, f)| f.is_finite() && **f > 0.0).map(|(k, f)| (*f, k)).collect();
    if bins.is_empty() {
        return Err(PlotError::InvalidData("the frequency axis has no positive finite value (needed on a log axis)".into()));
    }
    bins.sort_by(|a, b| a.0.total_cmp(&b.0));
    bins.dedup_by(|a, b| a.0 == b.0);
    // Speeds: finite, sorted, unique.
    let mut rows: Vec<(f64, usize)> = speeds_rad_s.iter().enumerate().filter(|(_, w)| w.is_finite()).map(|(i, w)| (*w, i)).collect();
    if rows.is_empty() {
        return Err(PlotError::InvalidData("no finite shaft speed".into()));
    }
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    rows.dedup_by(|a, b| a.0 == b.0);
    let a_max = rows
        .iter()
        .flat_map(|&(_, i)| bins.iter().map(move |&(_, k)| amplitude[i][k]))
        .filter(|a| a.is_finite() && *a > 0.0)
        .fold(f64::NEG_INFINITY, f64::max);
    if !(a_max > 0.0) {
        return Err(PlotError::InvalidData("every amplitude is zero, negative or not finite".into()));
    }
    let a_min = rows
        .iter()
        .flat_map(|&(_, i)| bins.iter().map(move |&(_, k)| amplitude[i][k]))
        .filter(|a| a.is_finite() && *a > 0.0)
        .fold(f64::INFINITY, f64::min);
    let hi_dec = a_max.log10();
    let mut lo_dec = (a_max * DYNAMIC_RANGE).max(a_min).max(f64::MIN_POSITIVE).log10();
    if !(hi_dec - lo_dec > 1e-9) {
        lo_dec = hi_dec - 1.0;
    }
    let (f_lo, f_hi) = (bins[0].0, bins[bins.len() - 1].0);
    let (f_lo, f_hi) = if f_hi > f_lo { (f_lo, f_hi) } else { (f_lo / 2.0, f_hi * 2.0) };
    // Band edges half-way between neighbouring speeds.
    let n = rows.len();
    let mut edges = Vec::with_capacity(n + 1);
    if n == 1 {
        let w = rows[0].0;
        let half = (w.abs() * 0.1).max(0.05);
        edges.push(w - half);
        edges.push(w + half);
    } else {
        edges.push(rows[0].0 - (rows[1].0 - rows[0].0) / 2.0);
        for j in 0..n - 1 {
            edges.push((rows[j].0 + rows[j + 1].0) / 2.0);
        }
        edges.push(rows[n - 1].0 + (rows[n - 1].0 - rows[n - 2].0) / 2.0);
    }
    if edges.iter().any(|e| !e.is_finite()) {
        return Err(PlotError::InvalidData("shaft speeds are too large to plot".into()));
    }
    let painter =
        WaterfallPainter { title, channel, amplitude, orders, natural_frequencies, bins, rows, edges, f_lo, f_hi, lo_dec, hi_dec };
    render(path, format, &painter)
}

pub(super) struct WaterfallPainter<'a> {
    title: &'a str,
    channel: &'a Series<'a>,
    amplitude: &'a [Vec<f64>],
    orders: &'a [OrderLine<'a>],
    natural_frequencies: &'a [Marker<'a>],
    /// (frequency, index into frequency_hz), sorted, positive.
    bins: Vec<(f64, usize)>,
    /// (speed, row index into amplitude), sorted.
    rows: Vec<(f64, usize)>,
    /// Band edges, rows.len() + 1 of them.
    edges: Vec<f64>,
    f_lo: f64,
    f_hi: f64,
    lo_dec: f64,
    hi_dec: f64,
}

pub(super) const WF_HEIGHT: i32 = 1050;
pub(super) const WF_LEFT: i32 = 170;
pub(super) const WF_BAR_W: i32 = 250;
pub(super) const WF_RIGHT: i32 = 30;
pub(super) const WF_X_AXIS_H: i32 = 72;
pub(super) const WF_TITLE_H: i32 = 100;

/// The speed intervals over which the order line f = k·|ω| is inside the plot: one for positive
/// speeds, one for negative speeds (a shaft turning the other way has the same frequencies).
pub(super) fn order_branches(k: f64, f_lo: f64, f_hi: f64, w_lo: f64, w_hi: f64) -> Vec<(f64, f64)> {
    if !(k.is_finite() && k > 0.0) {
        return Vec::new();
    }
    let ok = |a: f64, b: f64| a.is_finite() && b.is_finite() && b > a;
    let mut out = Vec::new();
    let (a, b) = (w_lo.max(f_lo / k).max(f64::MIN_POSITIVE), w_hi.min(f_hi / k));
    if ok(a, b) {
        out.push((a, b));
    }
    let (a, b) = (w_lo.max(-f_hi / k), w_hi.min(-f_lo / k).min(-f64::MIN_POSITIVE));
    if ok(a, b) {
        out.push((a, b));
    }
    out
}

/// Where an order line's label goes: above the plot at frequency f when the line leaves through the
/// top edge, else inside the plot at the line's end (f, ω) of highest frequency.
pub(super) enum OrderLabelAt {
    Header(f64),
    Inside(f64, f64),
}

pub(super) fn order_label_at(k: f64, f_lo: f64, f_hi: f64, w_lo: f64, w_hi: f64) -> Option<OrderLabelAt> {
    let branches = order_branches(k, f_lo, f_hi, w_lo, w_hi);
    let &(a, b) = branches.first()?;
    if b > 0.0 {
        Some(if b >= w_hi { OrderLabelAt::Header(k * b) } else { OrderLabelAt::Inside(k * b, b) })
    } else {
        Some(OrderLabelAt::Inside(-k * a, a))
    }
}

impl WaterfallPainter<'_> {
    pub(super) fn plot_x(&self) -> (i32, i32) {
        (WF_LEFT, WIDTH as i32 - WF_BAR_W - WF_RIGHT)
    }
    pub(super) fn w_range(&self) -> (f64, f64) {
        (self.edges[0], self.edges[self.edges.len() - 1])
    }
    pub(super) fn visible_naturals(&self) -> Vec<&Marker<'_>> {
        self.natural_frequencies.iter().filter(|m| m.at.is_finite() && m.at >= self.f_lo && m.at <= self.f_hi).collect()
    }
    /// Labels in the strip above the plot: order lines that leave through the top, natural frequencies.
    /// Labels in the strip above the plot (order lines that leave through the top, natural
    /// frequencies), laid out, and the rows they use.
    pub(super) fn header_labels(&self) -> (Vec<HeaderLabel>, usize) {
        let (w_lo, w_hi) = self.w_range();
        let (x0, x1) = self.plot_x();
        let x_of = |f: f64| x_to_px(f, self.f_lo, self.f_hi, x0, x1, true);
        let mut out = Vec::new();
        for o in self.orders {
            if let Some(OrderLabelAt::Header(f)) = order_label_at(o.hz_per_rad_s, self.f_lo, self.f_hi, w_lo, w_hi) {
                if !o.label.is_empty() {
                    out.push(HeaderLabel::new(f, x_of(f), o.label, INK));
                }
            }
        }
        for m in self.visible_naturals() {
            if !m.label.is_empty() {
                out.push(HeaderLabel::new(m.at, x_of(m.at), m.label, NATURAL_FREQ_TEXT));
            }
        }
        let rows = layout_labels(&mut out, x0 - 40, WIDTH as i32 - WF_BAR_W + 30, 5);
        (out, rows)
    }
    pub(super) fn header_h(&self) -> i32 {
        strip_height(self.header_labels().1)
    }
    pub(super) fn t_of(&self, a: f64) -> f64 {
        if !(a.is_finite() && a > 0.0) {
            return 0.0;
        }
        ((a.log10() - self.lo_dec) / (self.hi_dec - self.lo_dec)).clamp(0.0, 1.0)
    }
}

impl Painter for WaterfallPainter<'_> {
    fn size(&self) -> (u32, u32) {
        (WIDTH, (WF_HEIGHT + self.header_h()) as u32)
    }

    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, svg: bool) -> Result<(), PlotError> {
        let n_speeds = self.rows.len();
        let (w_lo, w_hi) = self.w_range();
        let mut parts = vec![
            format!("{} at {} shaft speed{}", self.channel.name, n_speeds, if n_speeds == 1 { "" } else { "s" }),
            "colour: log₁₀ amplitude".to_string(),
        ];
        if self.orders.iter().any(|o| !order_branches(o.hz_per_rad_s, self.f_lo, self.f_hi, w_lo, w_hi).is_empty()) {
            parts.push("white lines: orders f = k·ω".into());
        }
        if !self.visible_naturals().is_empty() {
            parts.push("red dashed: natural frequencies".into());
        }
        let subtitle = parts.join(" · ");
        draw_title(root, self.title, Some(&subtitle))?;
        let header_h = self.header_h();
        let (_, body) = root.split_vertically(WF_TITLE_H + header_h);
        let (main, bar) = body.split_horizontally(WIDTH as i32 - WF_BAR_W);
        let (f_lo, f_hi) = (self.f_lo, self.f_hi);
        let (w_lo, w_hi) = self.w_range();
        let (fx_major, fx_minor) = log_ticks(f_lo, f_hi, 12);
        let fx_plain = log_plain(&fx_major);
        let f_fmt = move |v: &f64| fmt_log_tick(*v, fx_plain);
        let (w_ticks, w_fmt_dec) = if n_speeds <= 16 {
            let ticks: Vec<f64> = self.rows.iter().map(|r| r.0).collect();
            let dec = ticks.iter().map(|t| decimals_needed(*t)).max().unwrap_or(0);
            (ticks, dec)
        } else {
            let (t, step) = linear_ticks(w_lo, w_hi, 8);
            let (d, _) = linear_label_format(&t, step, false);
            (t, d)
        };
        let w_fmt = move |v: &f64| fmt_fixed(*v, w_fmt_dec);
        let mut chart = ChartBuilder::on(&main)
            .margin_right(WF_RIGHT)
            .margin_top(4)
            .x_label_area_size(WF_X_AXIS_H)
            .y_label_area_size(WF_LEFT)
            .build_cartesian_2d(
                (f_lo..f_hi).log_scale().with_key_points(fx_major.clone()).with_light_points(fx_minor.clone()),
                Ticked { lo: w_lo, hi: w_hi, ticks: w_ticks.clone() },
            )
            .map_err(draw_err)?;
        let (px, py) = chart.plotting_area().get_pixel_range();
        // Colour bands, rasterised per pixel column (peak-preserving: a column shows the largest
        // amplitude of the bins it covers).
        let ncol = (px.end - px.start).max(1) as usize;
        let (ln_lo, ln_hi) = (f_lo.ln(), f_hi.ln());
        let col_f = |c: usize| (ln_lo + (ln_hi - ln_lo) * c as f64 / ncol as f64).exp();
        // Bin edges at geometric means of neighbouring bins.
        let nb = self.bins.len();
        let bin_lo = |j: usize| {
            if j == 0 {
                self.bins[0].0
            } else {
                (self.bins[j - 1].0 * self.bins[j].0).sqrt()
            }
        };
        let bin_hi = |j: usize| {
            if j + 1 == nb {
                self.bins[nb - 1].0
            } else {
                (self.bins[j].0 * self.bins[j + 1].0).sqrt()
            }
        };
        for (r, &(_, row)) in self.rows.iter().enumerate() {
            let (b_lo, b_hi) = (self.edges[r], self.edges[r + 1]);
            let mut cells: Vec<(f64, f64, RGBColor)> = Vec::new();
            let mut j = 0usize;
            let mut prev: Option<(usize, f64)> = None; // (colour index, start frequency)
            let mut run_colour = RGBColor(0, 0, 0);
            for c in 0..ncol {
                let (fa, fb) = (col_f(c), col_f(c + 1));
                while j + 1 < nb && bin_hi(j) <= fa {
                    j += 1;
                }
                let mut best = f64::NEG_INFINITY;
                let mut k = j;
                while k < nb && (bin_lo(k) < fb || k == j) {
                    let a = self.amplitude[row][self.bins[k].1];
                    if a.is_finite() && a > best {
                        best = a;
                    }
                    k += 1;
                }
                let t = self.t_of(best);
                let idx = (t * 255.0).round() as usize;
                match prev {
                    Some((p, _)) if p == idx => {}
                    Some((_, start)) => {
                        cells.push((start, fa, run_colour));
                        prev = Some((idx, fa));
                        run_colour = viridis(idx as f64 / 255.0);
                    }
                    None => {
                        prev = Some((idx, fa));
                        run_colour = viridis(idx as f64 / 255.0);
                    }
                }
            }
            if let Some((_, start)) = prev {
                cells.push((start, f_hi, run_colour));
            }
            chart
                .draw_series(cells.into_iter().map(|(a, b, col)| Rectangle::new([(a, b_lo), (b, b_hi)], col.filled())))
                .map_err(draw_err)?;
        }
        // Thin separators between bands.
        for e in &self.edges[1..self.edges.len() - 1] {
            chart
                .draw_series(std::iter::once(PathElement::new(vec![(f_lo, *e), (f_hi, *e)], WHITE.mix(0.55).stroke_width(1))))
                .map_err(draw_err)?;
        }
        chart
            .configure_mesh()
            .disable_mesh()
            .axis_style(INK.stroke_width(1))
            .label_style(font(TICK_SIZE))
            .axis_desc_style(font(DESC_SIZE))
            .set_all_tick_mark_size(6)
            .x_label_formatter(&f_fmt)
            .y_label_formatter(&w_fmt)
            .draw()
            .map_err(draw_err)?;
        // Order lines f = k·ω.
        let mut inside_labels: Vec<(f64, f64, &str)> = Vec::new();
        for o in self.orders {
            let k = o.hz_per_rad_s;
            for (a, b) in order_branches(k, f_lo, f_hi, w_lo, w_hi) {
                let pts: Vec<(i32, i32)> =
                    (0..=120).map(|i| a + (b - a) * i as f64 / 120.0).map(|w| chart.backend_coord(&(k * w.abs(), w))).collect();
                draw_polyline(root, pts.clone(), BLACK.mix(0.35), 4, svg)?;
                draw_polyline(root, pts, WHITE.to_rgba(), 2, svg)?;
            }
            if let Some(OrderLabelAt::Inside(f, w)) = order_label_at(k, f_lo, f_hi, w_lo, w_hi) {
                if !o.label.is_empty() {
                    inside_labels.push((f, w, o.label));
                }
            }
        }
        // Natural frequencies.
        for m in self.visible_naturals() {
            chart
                .draw_series(DashedLineSeries::new(vec![(m.at, w_lo), (m.at, w_hi)], 12, 8, NATURAL_FREQ.stroke_width(3)))
                .map_err(draw_err)?;
        }
        // Labels of order lines that leave through the right edge: inside the plot, boxed.
        for (f, w, label) in inside_labels {
            let (x, y) = chart.backend_coord(&(f, w));
            let style = anchored(font(LABEL_SIZE), HPos::Right, VPos::Center);
            let tw = text_width(label, LABEL_SIZE);
            let (x1, y0) = (x - 8, y.clamp(py.start + 14, py.end - 14));
            root.draw(&Rectangle::new([(x1 - tw - 6, y0 - 12), (x1 + 4, y0 + 12)], WHITE.mix(0.85).filled())).map_err(draw_err)?;
            root.draw(&Text::new(label.to_string(), (x1, y0), style)).map_err(draw_err)?;
        }
        root.draw(&Rectangle::new([(px.start, py.start), (px.end - 1, py.end - 1)], INK.stroke_width(1))).map_err(draw_err)?;
        draw_y_desc(root, "Shaft speed ω [rad/s]", Y_DESC_X, (py.start + py.end) / 2, py.end - py.start)?;
        draw_x_desc(root, "Frequency f [Hz]", (px.start + px.end) / 2, py.end)?;
        // Header labels.
        let (labels, _) = self.header_labels();
        draw_header_labels(root, &labels, py.start, py.start, |f| chart.backend_coord(&(f, w_hi)).0)?;
        self.paint_colour_bar(root, &bar)
    }
}

impl WaterfallPainter<'_> {
    pub(super) fn paint_colour_bar<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        bar: &DrawingArea<DB, Shift>,
    ) -> Result<(), PlotError> {
        let (lo, hi) = (10f64.powf(self.lo_dec), 10f64.powf(self.hi_dec));
        let (lo, hi) = if hi > lo && lo > 0.0 { (lo, hi) } else { (hi / 10.0, hi) };
        let (major, minor) = log_ticks(lo, hi, 12);
        let plain = log_plain(&major);
        let fmt = move |v: &f64| fmt_log_tick(*v, plain);
        let mut chart = ChartBuilder::on(bar)
            .margin_top(4)
            .margin_left(20)
            .margin_right(10)
            .x_label_area_size(WF_X_AXIS_H)
            .right_y_label_area_size(WF_BAR_W - 20 - 10 - 40)
            .build_cartesian_2d(0.0..1.0, (lo..hi).log_scale().with_key_points(major).with_light_points(minor))
            .map_err(draw_err)?;
        let steps = 256;
        let (l0, l1) = (lo.ln(), hi.ln());
        chart
            .draw_series((0..steps).map(|i| {
                let a = (l0 + (l1 - l0) * i as f64 / steps as f64).exp();
                let b = (l0 + (l1 - l0) * (i + 1) as f64 / steps as f64).exp();
                Rectangle::new([(0.0, a), (1.0, b)], viridis((i as f64 + 0.5) / steps as f64).filled())
            }))
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .axis_style(INK.stroke_width(1))
            .label_style(font(TICK_SIZE))
            .axis_desc_style(font(DESC_SIZE))
            .set_all_tick_mark_size(6)
            .y_label_formatter(&fmt)
            .draw()
            .map_err(draw_err)?;
        let (px, py) = chart.plotting_area().get_pixel_range();
        root.draw(&Rectangle::new([(px.start, py.start), (px.end - 1, py.end - 1)], INK.stroke_width(1))).map_err(draw_err)?;
        let label = axis_label(&format!("{} amplitude", self.channel.name), self.channel.unit);
        draw_y_desc(root, &label, px.end + 125, (py.start + py.end) / 2, py.end - py.start)?;
        Ok(())
    }
}

/// Decimal places needed to print `v` exactly (up to 4).
pub(super) fn decimals_needed(v: f64) -> usize {
    for d in 0..4 {
        let s = 10f64.powi(d as i32);
        if ((v * s).round() - v * s).abs() < 1e-6 * s.max(1.0) {
            return d;
        }
    }
    4
}
