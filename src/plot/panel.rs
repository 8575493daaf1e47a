//! What every panel shares: labels above the plot area that avoid each other, the title, axis
//! descriptions, polylines and the mapping of values to pixels.

#![allow(clippy::neg_cmp_op_on_partial_ord)] // NaN-aware comparisons reject NaN too

use super::*;

/// A label placed in a strip above a plot, pointing down at the column of the data value `key`.
pub(super) struct HeaderLabel {
    /// Data value (time or frequency) the label belongs to.
    key: f64,
    /// Estimated pixel column of `key`, used for the layout.
    x: i32,
    text: String,
    colour: RGBColor,
    width: i32,
    row: usize,
    left: i32,
}

impl HeaderLabel {
    pub(super) fn new(key: f64, x: i32, text: &str, colour: RGBColor) -> Self {
        Self { key, x, text: text.to_string(), colour, width: text_width(text, LABEL_SIZE), row: 0, left: 0 }
    }
}

/// Width in pixels of `text` in the plot font (the embedded font must be registered).
pub(super) fn text_width(text: &str, size: f64) -> i32 {
    (FONT, size).into_font().box_size(text).map(|(w, _)| w as i32).unwrap_or((text.chars().count() as f64 * size * 0.62) as i32)
}

/// Places labels in rows above a plot (row 0 lowest) so that no two labels overlap and no leader line
/// (from a label down to the plot) crosses another label. Each label is centred on its column, or ends
/// at it, or starts at it, whichever fits in the lowest row; a label with a close neighbour to its
/// right prefers to end at its column. Returns the number of rows used.
pub(super) fn layout_labels(labels: &mut [HeaderLabel], min_x: i32, max_x: i32, max_rows: usize) -> usize {
    const PAD: i32 = 10;
    labels.sort_by(|a, b| a.x.cmp(&b.x).then(a.key.total_cmp(&b.key)));
    let n = labels.len();
    let max_rows = max_rows.max(1);
    // Candidate placements (left edge, preference penalty) of label i: centred on its column, ending
    // at it, or starting at it. A label with a close right neighbour prefers to end at its column.
    let candidates = |labels: &[HeaderLabel], i: usize| -> [(i32, f64); 3] {
        let (x, w) = (labels[i].x, labels[i].width);
        let close_right = i + 1 < n && labels[i + 1].x - x < (w + labels[i + 1].width) / 2 + PAD;
        let close_left = i > 0 && x - labels[i - 1].x < (w + labels[i - 1].width) / 2 + PAD;
        let clamp = |left: i32| left.clamp(min_x, (max_x - w).max(min_x));
        [
            (clamp(x - w / 2), if close_right { 2.0 } else { 0.0 }),
            (clamp(x - w + 2), if close_right { 0.5 } else { 1.0 }),
            (clamp(x - 2), if close_left { 0.7 } else { 1.2 }),
        ]
    };
    // Cost of label i at (row, left) against the others in `placed` (row, left, right, leader column):
    // overlapping labels are much worse than a leader line crossing a label.
    let cost = |placed: &[Option<(usize, i32, i32, i32)>], i: usize, row: usize, left: i32, w: i32, x: i32| {
        let right = left + w;
        let mut c = row as f64 * 10.0;
        for (j, p) in placed.iter().enumerate() {
            let Some((r, l, rt, lx)) = *p else { continue };
            if j == i {
                continue;
            }
            if r == row && l < right + PAD && left < rt + PAD {
                c += 100.0;
            }
            if r > row && lx > left - 4 && lx < right + 4 {
                c += 30.0;
            }
            if r < row && x > l - 4 && x < rt + 4 {
                c += 30.0;
            }
        }
        c
    };
    let penalty_of = |labels: &[HeaderLabel], i: usize, left: i32| candidates(labels, i).iter().find(|c| c.0 == left).map_or(0.0, |c| c.1);
    let mut placed: Vec<Option<(usize, i32, i32, i32)>> = vec![None; n];
    let best_for = |placed: &[Option<(usize, i32, i32, i32)>], labels: &[HeaderLabel], i: usize| {
        let (x, w) = (labels[i].x, labels[i].width);
        let mut best = (f64::INFINITY, 0usize, x);
        for row in 0..max_rows {
            for (left, penalty) in candidates(labels, i) {
                let score = cost(placed, i, row, left, w, x) + penalty;
                if score < best.0 {
                    best = (score, row, left);
                }
            }
        }
        best
    };
    // Greedy placement from left to right, then a few passes of improving one label at a time.
    for i in 0..n {
        let (_, row, left) = best_for(&placed, labels, i);
        placed[i] = Some((row, left, left + labels[i].width, labels[i].x));
    }
    let current_cost = |placed: &[Option<(usize, i32, i32, i32)>], labels: &[HeaderLabel], i: usize| match placed[i] {
        Some((r, l, _, _)) => cost(placed, i, r, l, labels[i].width, labels[i].x) + penalty_of(labels, i, l),
        None => f64::INFINITY,
    };
    for _ in 0..8 {
        let mut changed = false;
        for i in 0..n {
            let (best, row, left) = best_for(&placed, labels, i);
            if best + 1e-9 < current_cost(&placed, labels, i) {
                placed[i] = Some((row, left, left + labels[i].width, labels[i].x));
                changed = true;
            }
            // Move a label together with its left neighbour (e.g. shift one aside to make room).
            if i > 0 && n <= 60 {
                let j = i - 1;
                let before = current_cost(&placed, labels, i) + current_cost(&placed, labels, j);
                let mut best_pair = (before, placed[j], placed[i]);
                for rj in 0..max_rows {
                    for (lj, _) in candidates(labels, j) {
                        for ri in 0..max_rows {
                            for (li, _) in candidates(labels, i) {
                                let mut trial = placed.clone();
                                trial[j] = Some((rj, lj, lj + labels[j].width, labels[j].x));
                                trial[i] = Some((ri, li, li + labels[i].width, labels[i].x));
                                let c = current_cost(&trial, labels, i) + current_cost(&trial, labels, j);
                                if c + 1e-9 < best_pair.0 {
                                    best_pair = (c, trial[j], trial[i]);
                                }
                            }
                        }
                    }
                }
                if best_pair.0 + 1e-9 < before {
                    placed[j] = best_pair.1;
                    placed[i] = best_pair.2;
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
    for (l, p) in labels.iter_mut().zip(&placed) {
        if let Some((row, left, _, _)) = *p {
            l.row = row;
            l.left = left;
        }
    }
    placed.iter().flatten().map(|p| p.0 + 1).max().unwrap_or(0)
}

/// Height of a label strip with `rows` rows.
pub(super) fn strip_height(rows: usize) -> i32 {
    if rows == 0 {
        0
    } else {
        rows as i32 * LABEL_ROW_H + 8
    }
}

/// Draws laid-out labels; row 0 sits just above `strip_bottom`, higher rows above it. A thin leader
/// joins each label to `plot_top` at its exact column `exact_x(key)`.
pub(super) fn draw_header_labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    labels: &[HeaderLabel],
    strip_bottom: i32,
    plot_top: i32,
    exact_x: impl Fn(f64) -> i32,
) -> Result<(), PlotError> {
    for l in labels {
        let base = strip_bottom - 6 - l.row as i32 * LABEL_ROW_H;
        let style = anchored(font(LABEL_SIZE).color(&l.colour), HPos::Left, VPos::Bottom);
        root.draw(&Text::new(l.text.clone(), (l.left, base - 4), style)).map_err(draw_err)?;
        let x = exact_x(l.key);
        root.draw(&PathElement::new(vec![(x, base - 2), (x, plot_top)], l.colour.mix(0.6).stroke_width(1))).map_err(draw_err)?;
    }
    Ok(())
}

/// The column a header label points at: where its marker line was drawn (`drawn`: key and pixel
/// column), else where the axis puts its key.
pub(super) fn marker_column<'a>(drawn: &'a [(f64, i32)], axis_x: impl Fn(f64) -> i32 + 'a) -> impl Fn(f64) -> i32 + 'a {
    move |key| drawn.iter().find(|(k, _)| *k == key).map_or_else(|| axis_x(key), |(_, x)| *x)
}

pub(super) fn draw_title<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, title: &str, subtitle: Option<&str>) -> Result<(), PlotError> {
    let (w, _) = root.dim_in_pixel();
    let cx = (w / 2) as i32;
    root.draw(&Text::new(title.to_string(), (cx, 16), anchored(bold(TITLE_SIZE), HPos::Center, VPos::Top))).map_err(draw_err)?;
    if let Some(s) = subtitle {
        if !s.is_empty() {
            let style = anchored(font(SUBTITLE_SIZE).color(&GREY_TEXT), HPos::Center, VPos::Top);
            root.draw(&Text::new(s.to_string(), (cx, 62), style)).map_err(draw_err)?;
        }
    }
    Ok(())
}

/// Horizontal position (centre) of rotated y-axis titles.
pub(super) const Y_DESC_X: i32 = 52;

/// Draws a y-axis title rotated by 90° (reading upwards), centred on (x, y), in a smaller font if it
/// would otherwise be longer than `max_len` pixels.
pub(super) fn draw_y_desc<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    x: i32,
    y: i32,
    max_len: i32,
) -> Result<(), PlotError> {
    let len = text_width(text, DESC_SIZE).max(1);
    let size = if len > max_len { (DESC_SIZE * max_len.max(1) as f64 / len as f64).max(11.0) } else { DESC_SIZE };
    let style =
        TextStyle::from((FONT, size).into_font().transform(FontTransform::Rotate270)).color(&INK).pos(Pos::new(HPos::Center, VPos::Center));
    area.draw(&Text::new(text.to_string(), (x, y), style)).map_err(draw_err)
}

/// Draws an x-axis title centred below the tick labels of a plot whose bottom edge is at `plot_bottom`.
pub(super) fn draw_x_desc<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    x: i32,
    plot_bottom: i32,
) -> Result<(), PlotError> {
    let style = anchored(font(DESC_SIZE), HPos::Center, VPos::Center);
    area.draw(&Text::new(text.to_string(), (x, plot_bottom + 48), style)).map_err(draw_err)
}

/// Draws a polyline given in backend pixels, `width` px wide. plotters' bitmap backend builds thick
/// lines from polygons with unlimited mitred joins, which spike far out at the sharp turns of a
/// densely sampled oscillation; there the line is instead made of 1 px lines shifted by whole pixels.
pub(super) fn draw_polyline<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    mut pts: Vec<(i32, i32)>,
    colour: RGBAColor,
    width: u32,
    svg: bool,
) -> Result<(), PlotError> {
    pts.dedup();
    if pts.is_empty() {
        return Ok(());
    }
    if pts.len() == 1 {
        pts.push(pts[0]);
    }
    if svg || width <= 1 {
        return root.draw(&PathElement::new(pts, colour.stroke_width(width.max(1)))).map_err(draw_err);
    }
    let w = width.min(8) as i32;
    let (from, to) = (-(w - 1) / 2, w / 2);
    for dx in from..=to {
        for dy in from..=to {
            let shifted: Vec<(i32, i32)> = pts.iter().map(|&(x, y)| (x + dx, y + dy)).collect();
            root.draw(&PathElement::new(shifted, colour.stroke_width(1))).map_err(draw_err)?;
        }
    }
    Ok(())
}

pub(super) fn x_to_px(v: f64, lo: f64, hi: f64, x0: i32, x1: i32, log: bool) -> i32 {
    let t = if log { (v.ln() - lo.ln()) / (hi.ln() - lo.ln()) } else { (v - lo) / (hi - lo) };
    let t = if t.is_finite() { t.clamp(-1.0, 2.0) } else { 0.0 };
    x0 + (t * (x1 - x0) as f64).round() as i32
}

/// A panel's grid, axes and tick labels in the pictures' one style: major and minor grid lines,
/// ticks of 6 px, the tick labels the formatters write (a blank x formatter for a panel above the
/// last one, which shares its time or frequency axis).
pub(super) fn draw_grid<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    x_labels: &dyn Fn(&X::ValueType) -> String,
    y_labels: &dyn Fn(&Y::ValueType) -> String,
) -> Result<(), PlotError>
where
    DB: DrawingBackend,
    X: Ranged<FormatOption = plotters::coord::ranged1d::DefaultFormatting> + plotters::coord::ranged1d::ValueFormatter<X::ValueType>,
    Y: Ranged<FormatOption = plotters::coord::ranged1d::DefaultFormatting> + plotters::coord::ranged1d::ValueFormatter<Y::ValueType>,
{
    chart
        .configure_mesh()
        .bold_line_style(GRID_MAJOR.stroke_width(1))
        .light_line_style(GRID_MINOR.stroke_width(1))
        .axis_style(INK.stroke_width(1))
        .label_style(font(TICK_SIZE))
        .axis_desc_style(font(DESC_SIZE))
        .set_all_tick_mark_size(6)
        .x_label_formatter(x_labels)
        .y_label_formatter(y_labels)
        .draw()
        .map_err(draw_err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_ticks_decades() {
        let (major, minor) = log_ticks(0.04, 1500.0, 12);
        assert_eq!(major, vec![0.1, 1.0, 10.0, 100.0, 1000.0]);
        assert!(minor.contains(&0.05) && minor.contains(&200.0));
    }

    #[test]
    fn log_ticks_narrow() {
        let (major, _) = log_ticks(3.0, 30.0, 12);
        assert!(major.len() >= 2);
        let (major, _) = log_ticks(1.1, 1.3, 12);
        assert!(major.len() >= 2, "{major:?}");
    }

    #[test]
    fn labels() {
        assert_eq!(fmt_log_tick(1e-6, false), "10⁻⁶");
        assert_eq!(fmt_log_tick(0.05, true), "0.05");
        assert_eq!(fmt_log_tick(1000.0, true), "1000");
        let (t, s) = linear_ticks(-0.0031, 0.0042, 5);
        let (d, e) = linear_label_format(&t, s, true);
        assert_eq!(e, -3);
        assert_eq!(fmt_fixed(t[0] / 1e-3, d), "−3");
    }

    #[test]
    fn crowded_labels_do_not_overlap() {
        ensure_fonts().unwrap();
        let ms = [
            (0.0255, "cage"),
            (0.0637, "1×"),
            (0.127, "2×"),
            (0.191, "3×"),
            (0.30, "BPFO"),
            (0.33, "BPFI"),
            (0.36, "2·BPFO"),
            (98.0, "rocking 98 Hz"),
            (103.0, "rocking' 103 Hz"),
            (130.0, "axial 130 Hz"),
        ];
        let mut l: Vec<HeaderLabel> = ms
            .iter()
            .map(|(f, t)| {
                let x = x_to_px(*f, 0.01, 1500.0, SP_LEFT, WIDTH as i32 - SP_RIGHT, true);
                HeaderLabel::new(*f, x, t, INK)
            })
            .collect();
        let rows = layout_labels(&mut l, SP_LEFT - 40, WIDTH as i32 - 8, 5);
        assert!((1..=3).contains(&rows), "{rows} rows");
        for (i, a) in l.iter().enumerate() {
            assert!(a.width > 10);
            for b in &l[i + 1..] {
                let overlap = a.left < b.left + b.width && b.left < a.left + a.width;
                assert!(a.row != b.row || !overlap, "{} and {} overlap", a.text, b.text);
                // No leader crosses a label below it.
                let (hi, lo) = if a.row > b.row { (a, b) } else { (b, a) };
                if hi.row != lo.row {
                    assert!(!(hi.x > lo.left && hi.x < lo.left + lo.width), "{} crosses {}", hi.text, lo.text);
                }
            }
        }
    }

    #[test]
    fn viridis_ends() {
        assert_eq!(viridis(0.0), RGBColor(0x44, 0x01, 0x54));
        assert_eq!(viridis(1.0), RGBColor(0xfd, 0xe7, 0x25));
        assert_eq!(viridis(f64::NAN), RGBColor(0x44, 0x01, 0x54));
    }
}
