//! Stacked time histories: one panel per series over a shared time axis, with event markers.

#![allow(clippy::neg_cmp_op_on_partial_ord)] // NaN-aware comparisons reject NaN too

use super::*;

/// Checks stacked-panel input: a non-empty axis, 1 to MAX_PANELS series, each as long as the axis.
pub(super) fn check_panels(axis: &[f64], axis_name: &str, series: &[Series]) -> Result<(), PlotError> {
    if axis.is_empty() {
        return Err(PlotError::Empty(format!("{axis_name} has no samples")));
    }
    if series.is_empty() {
        return Err(PlotError::Empty("no series given".into()));
    }
    if series.len() > MAX_PANELS {
        return Err(PlotError::InvalidData(format!("{} series given, but one picture holds at most {MAX_PANELS} panels", series.len())));
    }
    for s in series {
        if s.values.len() != axis.len() {
            return Err(PlotError::LengthMismatch { what: format!("series {:?}", s.name), expected: axis.len(), found: s.values.len() });
        }
    }
    Ok(())
}

/// Stacked time histories (one panel per series, shared time axis in s, y axis "name [unit]"), e.g. the six plate channels Fx Fy Fz Mx My Mz; markers drawn as dashed vertical lines (e.g. drive ramp corners).
pub fn plot_time_histories(path: &Path, title: &str, time_s: &[f64], series: &[Series], markers: &[Marker]) -> Result<(), PlotError> {
    let format = format_of(path)?;
    check_panels(time_s, "the time axis", series)?;
    let (t_min, t_max) =
        finite_min_max(time_s.iter().copied()).ok_or_else(|| PlotError::InvalidData("the time axis has no finite values".into()))?;
    let (t0, t1) = if t_max > t_min { (t_min, t_max) } else { padded_range(t_min, t_max, 0.0) };
    let painter = TimePainter { title, time_s, series, markers, t0, t1 };
    render(path, format, &painter)
}

pub(super) struct TimePainter<'a> {
    title: &'a str,
    time_s: &'a [f64],
    series: &'a [Series<'a>],
    markers: &'a [Marker<'a>],
    t0: f64,
    t1: f64,
}

pub(super) const TH_LEFT: i32 = 170;
pub(super) const TH_RIGHT: i32 = 50;
pub(super) const TH_TITLE_H: i32 = 70;
pub(super) const TH_GAP: i32 = 34;
pub(super) const TH_X_AXIS_H: i32 = 72;

impl TimePainter<'_> {
    pub(super) fn plot_h(&self) -> i32 {
        match self.series.len() {
            0..=1 => 420,
            2 => 320,
            3..=4 => 260,
            5..=8 => 200,
            9..=16 => 140,
            _ => 100,
        }
    }
    pub(super) fn visible_markers(&self) -> Vec<&Marker<'_>> {
        self.markers.iter().filter(|m| m.at.is_finite() && m.at >= self.t0 && m.at <= self.t1).collect()
    }
    /// Marker labels, laid out (deterministic, so `size` and `paint` agree), and the rows they use.
    pub(super) fn header_labels(&self) -> (Vec<HeaderLabel>, usize) {
        let mut labels: Vec<HeaderLabel> = self
            .visible_markers()
            .into_iter()
            .filter(|m| !m.label.is_empty())
            .map(|m| {
                let x = x_to_px(m.at, self.t0, self.t1, TH_LEFT, WIDTH as i32 - TH_RIGHT, false);
                HeaderLabel::new(m.at, x, m.label, MARKER_TIME)
            })
            .collect();
        let rows = layout_labels(&mut labels, TH_LEFT - 40, WIDTH as i32 - 8, 4);
        (labels, rows)
    }
    pub(super) fn header_h(&self) -> i32 {
        strip_height(self.header_labels().1)
    }
}

impl Painter for TimePainter<'_> {
    fn size(&self) -> (u32, u32) {
        let n = self.series.len() as i32;
        let h = TH_TITLE_H + self.header_h() + n * (TH_GAP + self.plot_h()) + TH_X_AXIS_H + 10;
        (WIDTH, h.clamp(200, 30_000) as u32)
    }

    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, svg: bool) -> Result<(), PlotError> {
        draw_title(root, self.title, None)?;
        let header_h = self.header_h();
        let (_, mut rest) = root.split_vertically(TH_TITLE_H + header_h);
        let (tt, t_step) = linear_ticks(self.t0, self.t1, 10);
        let (t_dec, _) = linear_label_format(&tt, t_step, false);
        let t_fmt = move |v: &f64| fmt_fixed(*v, t_dec);
        let blank = |_: &f64| String::new();
        let n = self.series.len();
        let mut first_plot_top = None;
        let mut marker_xs: Vec<(f64, i32)> = Vec::new();
        let markers = self.visible_markers();
        for (i, s) in self.series.iter().enumerate() {
            let last = i + 1 == n;
            let h = TH_GAP + self.plot_h() + if last { TH_X_AXIS_H } else { 0 };
            let (panel, r) = rest.split_vertically(h);
            rest = r;
            let range = finite_min_max(self.time_s.iter().zip(s.values).filter(|(t, _)| t.is_finite()).map(|(_, v)| *v));
            let (y0, y1) = match range {
                Some((a, b)) => padded_range(a, b, 0.06),
                None => (-1.0, 1.0),
            };
            let (yt, y_step) = linear_ticks(y0, y1, 5);
            let (y_dec, y_exp) = linear_label_format(&yt, y_step, true);
            let scale = 10f64.powi(y_exp);
            let y_fmt = move |v: &f64| fmt_fixed(*v / scale, y_dec);
            let mut chart = ChartBuilder::on(&panel)
                .margin_top(TH_GAP)
                .margin_right(TH_RIGHT)
                .x_label_area_size(if last { TH_X_AXIS_H } else { 0 })
                .y_label_area_size(TH_LEFT)
                .build_cartesian_2d(Ticked { lo: self.t0, hi: self.t1, ticks: tt.clone() }, Ticked { lo: y0, hi: y1, ticks: yt.clone() })
                .map_err(draw_err)?;
            draw_grid(&mut chart, if last { &t_fmt } else { &blank }, &y_fmt)?;
            let colour = SERIES_COLOURS[i % SERIES_COLOURS.len()];
            let (px, py) = chart.plotting_area().get_pixel_range();
            if first_plot_top.is_none() {
                first_plot_top = Some(py.start);
            }
            // Zero line.
            if y0 < 0.0 && y1 > 0.0 {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(self.t0, 0.0), (self.t1, 0.0)],
                        RGBColor(150, 150, 150).stroke_width(1),
                    )))
                    .map_err(draw_err)?;
            }
            let (t0, t1) = (self.t0, self.t1);
            let width = (px.end - px.start).max(1) as f64;
            let column = move |t: f64| ((t - t0) / (t1 - t0) * width).floor() as i64;
            let segs = segments(
                self.time_s.iter().zip(s.values).map(|(&t, &v)| (t.is_finite() && v.is_finite() && t >= t0 && t <= t1).then_some((t, v))),
            );
            for seg in segs {
                let seg = decimate(seg, column, width as usize);
                let pts = seg.iter().map(|p| chart.backend_coord(p)).collect();
                draw_polyline(root, pts, colour.to_rgba(), 2, svg)?;
            }
            draw_y_desc(root, &axis_label(s.name, s.unit), Y_DESC_X, (py.start + py.end) / 2, py.end - py.start + TH_GAP - 12)?;
            if last {
                draw_x_desc(root, "Time t [s]", (px.start + px.end) / 2, py.end)?;
            }
            if range.is_none() {
                let style = anchored(font(DESC_SIZE).color(&GREY_TEXT), HPos::Center, VPos::Center);
                root.draw(&Text::new("no finite samples", ((px.start + px.end) / 2, (py.start + py.end) / 2), style)).map_err(draw_err)?;
            }
            for m in &markers {
                chart
                    .draw_series(DashedLineSeries::new(vec![(m.at, y0), (m.at, y1)], 10, 7, MARKER_TIME.mix(0.8).stroke_width(2)))
                    .map_err(draw_err)?;
                if i == 0 {
                    marker_xs.push((m.at, chart.backend_coord(&(m.at, y0)).0));
                }
            }
            // Frame.
            root.draw(&Rectangle::new([(px.start, py.start), (px.end - 1, py.end - 1)], INK.stroke_width(1))).map_err(draw_err)?;
            if y_exp != 0 {
                let style = anchored(font(TICK_SIZE), HPos::Left, VPos::Bottom);
                root.draw(&Text::new(format!("×10{}", superscript(y_exp)), (px.start, py.start - 6), style)).map_err(draw_err)?;
            }
        }
        // Marker labels above the first panel.
        if let Some(top) = first_plot_top {
            let (labels, _) = self.header_labels();
            let axis_x = |t: f64| x_to_px(t, self.t0, self.t1, TH_LEFT, WIDTH as i32 - TH_RIGHT, false);
            draw_header_labels(root, &labels, TH_TITLE_H + header_h, top, marker_column(&marker_xs, axis_x))?;
        }
        Ok(())
    }
}

pub(super) fn axis_label(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        format!("{name} [–]")
    } else {
        format!("{name} [{unit}]")
    }
}
