//! Log-log amplitude spectra (or PSDs): one panel per series, characteristic and natural
//! frequencies marked above.

#![allow(clippy::neg_cmp_op_on_partial_ord)] // NaN-aware comparisons reject NaN too

use super::*;

/// Amplitude spectra, one panel per series, log-log (frequency Hz from lo to hi, amplitude in unit), subtitle naming the window and scaling (caller passes e.g. "Hann window, single-sided amplitude (peak) spectrum, Δf = 0.05 Hz"); markers drawn as labelled vertical lines (shaft 1×, cage, BPFO, natural frequencies).
pub fn plot_spectra(
    path: &Path,
    title: &str,
    subtitle: &str,
    frequency_hz: &[f64],
    series: &[Series],
    markers: &[Marker],
) -> Result<(), PlotError> {
    draw_panels(path, title, subtitle, frequency_hz, series, markers, "amplitude")
}

/// Power spectral densities, on the axes of [`plot_spectra`] ("PSD" on each panel's axis).
pub fn plot_psd(
    path: &Path,
    title: &str,
    subtitle: &str,
    frequency_hz: &[f64],
    series: &[Series],
    markers: &[Marker],
) -> Result<(), PlotError> {
    draw_panels(path, title, subtitle, frequency_hz, series, markers, "PSD")
}

/// Cumulative RMS over frequency (√ Σ PSD·Δf up to each bin), one panel per series, on the axes of
/// [`plot_spectra`].
pub fn plot_cumulative_rms(path: &Path, title: &str, subtitle: &str, frequency_hz: &[f64], series: &[Series]) -> Result<(), PlotError> {
    draw_panels(path, title, subtitle, frequency_hz, series, &[], "cumulative RMS")
}

fn draw_panels(
    path: &Path,
    title: &str,
    subtitle: &str,
    frequency_hz: &[f64],
    series: &[Series],
    markers: &[Marker],
    quantity: &str,
) -> Result<(), PlotError> {
    let format = format_of(path)?;
    check_panels(frequency_hz, "the frequency axis", series)?;
    let (f_lo, f_hi) = positive_min_max(frequency_hz.iter().copied())
        .ok_or_else(|| PlotError::InvalidData("the frequency axis has no positive finite value (needed on a log axis)".into()))?;
    let (f_lo, f_hi) = if f_hi > f_lo { (f_lo, f_hi) } else { (f_lo / 2.0, f_hi * 2.0) };
    let painter = SpectraPainter { title, subtitle, frequency_hz, series, markers, f_lo, f_hi, quantity };
    render(path, format, &painter)
}

pub(super) struct SpectraPainter<'a> {
    title: &'a str,
    subtitle: &'a str,
    frequency_hz: &'a [f64],
    series: &'a [Series<'a>],
    markers: &'a [Marker<'a>],
    f_lo: f64,
    f_hi: f64,
    /// What the panels show, for the axis labels ("amplitude", "cumulative RMS").
    quantity: &'a str,
}

pub(super) const SP_LEFT: i32 = 175;
pub(super) const SP_RIGHT: i32 = 50;
pub(super) const SP_GAP: i32 = 14;
pub(super) const SP_X_AXIS_H: i32 = 72;
/// Dynamic range shown on log amplitude axes (and the waterfall colour map): max·1e-7 … max.
pub(super) const DYNAMIC_RANGE: f64 = 1e-7;

impl SpectraPainter<'_> {
    pub(super) fn title_h(&self) -> i32 {
        if self.subtitle.is_empty() {
            70
        } else {
            100
        }
    }
    pub(super) fn plot_h(&self) -> i32 {
        match self.series.len() {
            0..=1 => 460,
            2 => 360,
            3 => 300,
            4..=8 => 230,
            9..=16 => 160,
            _ => 110,
        }
    }
    pub(super) fn visible_markers(&self) -> Vec<(usize, &Marker<'_>)> {
        self.markers.iter().enumerate().filter(|(_, m)| m.at.is_finite() && m.at >= self.f_lo && m.at <= self.f_hi).collect()
    }
    /// Marker labels, laid out, and the rows they use.
    pub(super) fn header_labels(&self) -> (Vec<HeaderLabel>, usize) {
        let mut labels: Vec<HeaderLabel> = self
            .visible_markers()
            .into_iter()
            .filter(|(_, m)| !m.label.is_empty())
            .map(|(i, m)| {
                let x = x_to_px(m.at, self.f_lo, self.f_hi, SP_LEFT, WIDTH as i32 - SP_RIGHT, true);
                HeaderLabel::new(m.at, x, m.label, MARKER_COLOURS[i % MARKER_COLOURS.len()])
            })
            .collect();
        let rows = layout_labels(&mut labels, SP_LEFT - 40, WIDTH as i32 - 8, 5);
        (labels, rows)
    }
    pub(super) fn header_h(&self) -> i32 {
        strip_height(self.header_labels().1)
    }
}

impl Painter for SpectraPainter<'_> {
    fn size(&self) -> (u32, u32) {
        let n = self.series.len() as i32;
        let h = self.title_h() + self.header_h() + n * (SP_GAP + self.plot_h()) + SP_X_AXIS_H + 10;
        (WIDTH, h.clamp(200, 30_000) as u32)
    }

    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, svg: bool) -> Result<(), PlotError> {
        draw_title(root, self.title, Some(self.subtitle))?;
        let header_h = self.header_h();
        let (_, mut rest) = root.split_vertically(self.title_h() + header_h);
        let (f_lo, f_hi) = (self.f_lo, self.f_hi);
        let (fx_major, fx_minor) = log_ticks(f_lo, f_hi, 12);
        let fx_plain = log_plain(&fx_major);
        let f_fmt = move |v: &f64| fmt_log_tick(*v, fx_plain);
        let blank = |_: &f64| String::new();
        let n = self.series.len();
        let markers = self.visible_markers();
        let mut first_plot_top = None;
        let mut marker_xs: Vec<(f64, i32)> = Vec::new();
        for (i, s) in self.series.iter().enumerate() {
            let last = i + 1 == n;
            let h = SP_GAP + self.plot_h() + if last { SP_X_AXIS_H } else { 0 };
            let (panel, r) = rest.split_vertically(h);
            rest = r;
            let drawable = |f: f64, a: f64| f.is_finite() && a.is_finite() && f > 0.0 && a > 0.0;
            let range = positive_min_max(self.frequency_hz.iter().zip(s.values).filter(|(f, a)| drawable(**f, **a)).map(|(_, a)| *a));
            let (a_lo, a_hi) = match range {
                Some((lo, hi)) if hi > lo => {
                    let lo = lo.max(hi * DYNAMIC_RANGE);
                    ((lo / 2.0).max(f64::MIN_POSITIVE), (hi * 3.0).min(f64::MAX))
                }
                Some((v, _)) => ((v / 10.0).max(f64::MIN_POSITIVE), (v * 10.0).min(f64::MAX)),
                None => (1e-6, 1.0),
            };
            let max_labels = (self.plot_h() / 30).max(3) as usize;
            let (ay_major, ay_minor) = log_ticks(a_lo, a_hi, max_labels);
            let ay_plain = log_plain(&ay_major);
            let a_fmt = move |v: &f64| fmt_log_tick(*v, ay_plain);
            let mut chart = ChartBuilder::on(&panel)
                .margin_top(SP_GAP)
                .margin_right(SP_RIGHT)
                .x_label_area_size(if last { SP_X_AXIS_H } else { 0 })
                .y_label_area_size(SP_LEFT)
                .build_cartesian_2d(
                    (f_lo..f_hi).log_scale().with_key_points(fx_major.clone()).with_light_points(fx_minor.clone()),
                    (a_lo..a_hi).log_scale().with_key_points(ay_major.clone()).with_light_points(ay_minor.clone()),
                )
                .map_err(draw_err)?;
            draw_grid(&mut chart, if last { &f_fmt } else { &blank }, &a_fmt)?;
            let (px, py) = chart.plotting_area().get_pixel_range();
            if first_plot_top.is_none() {
                first_plot_top = Some(py.start);
            }
            for (k, m) in &markers {
                let colour = MARKER_COLOURS[k % MARKER_COLOURS.len()];
                chart
                    .draw_series(DashedLineSeries::new(vec![(m.at, a_lo), (m.at, a_hi)], 9, 6, colour.mix(0.85).stroke_width(2)))
                    .map_err(draw_err)?;
                if i == 0 {
                    marker_xs.push((m.at, chart.backend_coord(&(m.at, a_lo)).0));
                }
            }
            let width = (px.end - px.start).max(1) as f64;
            let (ln_lo, ln_span) = (f_lo.ln(), (f_hi.ln() - f_lo.ln()).max(f64::MIN_POSITIVE));
            let column = move |f: f64| ((f.ln() - ln_lo) / ln_span * width).floor() as i64;
            let segs = segments(
                self.frequency_hz
                    .iter()
                    .zip(s.values)
                    .map(|(&f, &a)| (drawable(f, a) && f >= f_lo && f <= f_hi).then_some((f, a.clamp(a_lo, a_hi)))),
            );
            for seg in segs {
                let seg = decimate(seg, column, width as usize);
                let pts = seg.iter().map(|p| chart.backend_coord(p)).collect();
                draw_polyline(root, pts, SPECTRUM_LINE.to_rgba(), 2, svg)?;
            }
            draw_y_desc(
                root,
                &axis_label(&format!("{} {}", s.name, self.quantity), s.unit),
                Y_DESC_X,
                (py.start + py.end) / 2,
                py.end - py.start + SP_GAP - 12,
            )?;
            if last {
                draw_x_desc(root, "Frequency f [Hz]", (px.start + px.end) / 2, py.end)?;
            }
            if range.is_none() {
                let style = anchored(font(DESC_SIZE).color(&GREY_TEXT), HPos::Center, VPos::Center);
                root.draw(&Text::new("no positive finite amplitudes", ((px.start + px.end) / 2, (py.start + py.end) / 2), style))
                    .map_err(draw_err)?;
            }
            root.draw(&Rectangle::new([(px.start, py.start), (px.end - 1, py.end - 1)], INK.stroke_width(1))).map_err(draw_err)?;
        }
        if let Some(top) = first_plot_top {
            let (labels, _) = self.header_labels();
            let axis_x = |f: f64| x_to_px(f, self.f_lo, self.f_hi, SP_LEFT, WIDTH as i32 - SP_RIGHT, true);
            draw_header_labels(root, &labels, self.title_h() + header_h, top, marker_column(&marker_xs, axis_x))?;
        }
        Ok(())
    }
}
