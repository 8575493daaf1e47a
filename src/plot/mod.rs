//! Pictures of the results (docs/model.md §9): stacked time histories, log-log amplitude spectra and
//! waterfall (Campbell-style) colour maps, written as PNG or SVG depending on the file extension.
//!
//! Text is rendered with the DejaVu Sans font embedded in the binary (registered with plotters' ab_glyph
//! font path under the family name "sans-serif"), so the pictures render identically on a headless
//! machine without any system fonts. Files are written atomically via [`crate::io::write_via_temp_path`]:
//! a failed plot never leaves a partial picture behind and never replaces an existing file.
//!
//! Nothing here panics on bad input: empty or mismatched data is reported as a [`PlotError`], NaN and
//! infinite samples are skipped (lines are broken there), and non-positive values are skipped on
//! logarithmic axes.

// NaN-aware comparisons like `!(x > 0.0)` are deliberate here: they reject NaN too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::io::FileError;

/// Error of a plot.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The target's extension does not select a supported picture format.
    #[error(
        "cannot plot to {path}: unsupported file extension {extension:?}; use one of .png, .svg"
    )]
    UnsupportedExtension { path: PathBuf, extension: String },
    /// Something required is empty (no samples, no series, no speeds...).
    #[error("nothing to plot: {0}")]
    Empty(String),
    /// Two pieces of data that must have the same length do not.
    #[error("length mismatch: {what} has {found} values but {expected} were expected")]
    LengthMismatch {
        what: String,
        expected: usize,
        found: usize,
    },
    /// The data cannot be drawn (e.g. no finite or no positive values where a log axis needs them).
    #[error("invalid plot data: {0}")]
    InvalidData(String),
    /// The embedded font could not be registered.
    #[error("font setup failed: {0}")]
    Font(String),
    /// plotters reported an error while drawing or encoding the picture.
    #[error("drawing failed: {0}")]
    Drawing(String),
    /// Creating, writing or renaming the file failed.
    #[error(transparent)]
    File(#[from] FileError),
}

/// One plotted signal: a channel name like "Fx", its SI unit like "N" or "N·m", the samples.
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    pub name: &'a str,
    pub unit: &'a str,
    pub values: &'a [f64],
}

/// A labelled vertical marker (time in s, or frequency in Hz).
#[derive(Debug, Clone, Copy)]
pub struct Marker<'a> {
    pub at: f64,
    pub label: &'a str,
}

/// An order line for a waterfall: frequency = order_hz_per_rad_s × shaft speed (rad/s). E.g. 1× shaft: 1/(2π).
#[derive(Debug, Clone, Copy)]
pub struct OrderLine<'a> {
    pub label: &'a str,
    pub hz_per_rad_s: f64,
}

// ---------------------------------------------------------------------------------------------------
// Style
// ---------------------------------------------------------------------------------------------------

const FONT: &str = "sans-serif";
/// Most panels (series) in one stacked picture.
pub const MAX_PANELS: usize = 64;
const WIDTH: u32 = 1600;
const TITLE_SIZE: f64 = 34.0;
const SUBTITLE_SIZE: f64 = 21.0;
const DESC_SIZE: f64 = 22.0;
const TICK_SIZE: f64 = 19.0;
const LABEL_SIZE: f64 = 18.0;
const LABEL_ROW_H: i32 = 26;

const INK: RGBColor = RGBColor(25, 25, 25);
const GREY_TEXT: RGBColor = RGBColor(80, 80, 80);
const GRID_MAJOR: RGBColor = RGBColor(205, 205, 205);
const GRID_MINOR: RGBColor = RGBColor(236, 236, 236);
const SPECTRUM_LINE: RGBColor = RGBColor(22, 60, 125);
const MARKER_TIME: RGBColor = RGBColor(70, 70, 70);
const NATURAL_FREQ: RGBColor = RGBColor(255, 70, 70);
const NATURAL_FREQ_TEXT: RGBColor = RGBColor(200, 30, 30);

/// Line colours of the stacked time histories (a muted "tab10").
const SERIES_COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 95, 14),
    RGBColor(44, 150, 44),
    RGBColor(200, 39, 40),
    RGBColor(128, 90, 180),
    RGBColor(140, 86, 75),
    RGBColor(190, 90, 160),
    RGBColor(20, 150, 165),
];

/// Colours of labelled frequency markers in spectra (chosen to stand out against the dark blue line).
const MARKER_COLOURS: [RGBColor; 8] = [
    RGBColor(214, 39, 40),
    RGBColor(230, 120, 0),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(210, 80, 170),
    RGBColor(120, 120, 20),
    RGBColor(20, 150, 170),
];

/// Viridis colour map, 11 samples at 0, 0.1, …, 1 (matplotlib's definition).
const VIRIDIS: [(u8, u8, u8); 11] = [
    (0x44, 0x01, 0x54),
    (0x48, 0x24, 0x75),
    (0x41, 0x44, 0x87),
    (0x35, 0x5f, 0x8d),
    (0x2a, 0x78, 0x8e),
    (0x21, 0x91, 0x8c),
    (0x22, 0xa8, 0x84),
    (0x44, 0xbf, 0x70),
    (0x7a, 0xd1, 0x51),
    (0xbd, 0xdf, 0x26),
    (0xfd, 0xe7, 0x25),
];

/// Viridis colour for `t` in [0, 1] (clamped; NaN maps to the floor colour).
pub fn viridis(t: f64) -> RGBColor {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let lerp = |p: u8, q: u8| {
        (p as f64 + (q as f64 - p as f64) * f)
            .round()
            .clamp(0.0, 255.0) as u8
    };
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font()).color(&INK)
}

fn bold(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, size, FontStyle::Bold).into_font()).color(&INK)
}

fn anchored<'a>(style: TextStyle<'a>, h: HPos, v: VPos) -> TextStyle<'a> {
    style.pos(Pos::new(h, v))
}

static FONTS: OnceLock<Result<(), String>> = OnceLock::new();

/// Registers the embedded DejaVu Sans (regular and bold) as "sans-serif", once per process.
fn ensure_fonts() -> Result<(), PlotError> {
    FONTS
        .get_or_init(|| {
            plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
                .map_err(|_| "embedded DejaVu Sans is not a valid font".to_string())?;
            plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold())
                .map_err(|_| "embedded DejaVu Sans Bold is not a valid font".to_string())?;
            Ok(())
        })
        .clone()
        .map_err(PlotError::Font)
}

fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Drawing(e.to_string())
}

// ---------------------------------------------------------------------------------------------------
// Output
// ---------------------------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Png,
    Svg,
}

fn format_of(path: &Path) -> Result<Format, PlotError> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_string())
        .unwrap_or_default();
    match ext.to_ascii_lowercase().as_str() {
        "png" => Ok(Format::Png),
        "svg" => Ok(Format::Svg),
        _ => Err(PlotError::UnsupportedExtension {
            path: path.to_path_buf(),
            extension: ext,
        }),
    }
}

/// Something that paints a whole picture onto a (white) root area of any backend.
trait Painter {
    fn size(&self) -> (u32, u32);
    /// `svg`: the backend draws thick lines natively (SVG); otherwise they are built from 1 px lines.
    fn paint<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        svg: bool,
    ) -> Result<(), PlotError>;
}

fn render<P: Painter>(path: &Path, format: Format, painter: &P) -> Result<(), PlotError> {
    ensure_fonts()?;
    let size = painter.size();
    crate::io::write_via_temp_path(path, |temp: &Path| -> Result<(), PlotError> {
        match format {
            Format::Png => {
                let root = BitMapBackend::new(temp, size).into_drawing_area();
                root.fill(&WHITE).map_err(draw_err)?;
                painter.paint(&root, false)?;
                root.present().map_err(draw_err)
            }
            Format::Svg => {
                let root = SVGBackend::new(temp, size).into_drawing_area();
                root.fill(&WHITE).map_err(draw_err)?;
                painter.paint(&root, true)?;
                root.present().map_err(draw_err)
            }
        }
    })
}

// ---------------------------------------------------------------------------------------------------
// Numbers, ticks and labels
// ---------------------------------------------------------------------------------------------------

/// A linear axis over [lo, hi] with explicitly chosen tick positions (plotters' own `WithKeyPoints`
/// over `RangedCoordf64` has no default label formatting, so mesh labels could not be customised).
struct Ticked {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl Ranged for Ticked {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = (value - self.lo) / (self.hi - self.lo);
        let px = limit.0 as f64 + t * (limit.1 - limit.0) as f64;
        if px.is_finite() {
            px.round().clamp(-1e7, 1e7) as i32
        } else {
            limit.0
        }
    }

    fn key_points<Hint: plotters::coord::ranged1d::KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}

fn finite_min_max(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let mut out: Option<(f64, f64)> = None;
    for v in values.into_iter().filter(|v| v.is_finite()) {
        out = Some(match out {
            None => (v, v),
            Some((a, b)) => (a.min(v), b.max(v)),
        });
    }
    out
}

fn positive_min_max(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    finite_min_max(values.into_iter().filter(|v| *v > 0.0))
}

/// A non-degenerate, finite linear range around [lo, hi], padded by `pad` of its span.
fn padded_range(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() && lo <= hi {
        (lo, hi)
    } else {
        (-1.0, 1.0)
    };
    let span = hi - lo;
    if !(span > 0.0) || !span.is_finite() {
        let half = if lo == 0.0 {
            1.0
        } else {
            (lo.abs() * 0.1).min(f64::MAX / 4.0)
        };
        return (lo - half, hi + half);
    }
    let p = span * pad;
    let (a, b) = (lo - p, hi + p);
    if a.is_finite() && b.is_finite() {
        (a, b)
    } else {
        (lo, hi)
    }
}

/// "Nice" linear ticks (steps 1, 2, 5 × 10^k) inside [lo, hi], about `target` of them.
fn linear_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, f64) {
    let span = hi - lo;
    if !(span > 0.0) || !span.is_finite() {
        return (vec![lo, hi], span.abs());
    }
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    let step = mag
        * if norm < 1.5 {
            1.0
        } else if norm < 3.0 {
            2.0
        } else if norm < 7.0 {
            5.0
        } else {
            10.0
        };
    if !(step > 0.0) || !step.is_finite() {
        return (vec![lo, hi], span);
    }
    let first = (lo / step - 1e-9).ceil();
    let last = (hi / step + 1e-9).floor();
    if !(last - first < 1000.0) {
        return (vec![lo, hi], span);
    }
    let ticks: Vec<f64> = (0..=((last - first) as i64))
        .map(|i| {
            let v = (first + i as f64) * step;
            if v.abs() < step * 1e-9 {
                0.0
            } else {
                v
            }
        })
        .collect();
    (ticks, step)
}

/// Labels of linear ticks, with an engineering multiplier exponent (×10^e, e a multiple of 3) when the
/// numbers are very small or very large. Returns (decimals, exponent).
fn linear_label_format(ticks: &[f64], step: f64, allow_exponent: bool) -> (usize, i32) {
    let max_abs = ticks.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut e3 = 0;
    if allow_exponent && max_abs > 0.0 && max_abs.is_finite() && !(1e-2..1e4).contains(&max_abs) {
        e3 = ((max_abs.log10() / 3.0).floor() as i32 * 3).clamp(-300, 300);
    }
    let scaled_step = step / 10f64.powi(e3);
    let decimals = if scaled_step > 0.0 && scaled_step.is_finite() {
        (-(scaled_step.log10() + 1e-9).floor()).clamp(0.0, 10.0) as usize
    } else {
        3
    };
    (decimals, e3)
}

/// Fixed-point label with a typographic minus sign ("−0.2"), never "−0".
fn fmt_fixed(v: f64, decimals: usize) -> String {
    let s = format!("{:.*}", decimals, v);
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        Some(rest) => format!("−{rest}"),
        None => s,
    }
}

fn superscript(n: i32) -> String {
    n.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            '9' => '⁹',
            other => other,
        })
        .collect()
}

/// Short decimal without trailing zeros: 0.05, 2, 1500.
fn fmt_trim(v: f64) -> String {
    let s = format!("{:.6}", v);
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Label of a tick on a log axis: plain decimals when every tick is between 1e-3 and 1e5, else 10ⁿ.
fn fmt_log_tick(v: f64, plain: bool) -> String {
    if !(v > 0.0) || !v.is_finite() {
        return String::new();
    }
    if plain {
        return fmt_trim(v);
    }
    let e = (v.log10() + 1e-9).floor() as i32;
    let m = v / 10f64.powi(e);
    if (m - 1.0).abs() < 1e-6 {
        format!("10{}", superscript(e))
    } else {
        format!("{}×10{}", fmt_trim((m * 1e3).round() / 1e3), superscript(e))
    }
}

fn log_plain(ticks: &[f64]) -> bool {
    ticks
        .iter()
        .all(|&t| (1e-3 * (1.0 - 1e-9)..1e5).contains(&t))
}

/// Major (labelled) and minor ticks of a log axis over [lo, hi] (0 < lo < hi), at most `max_major`
/// labels.
fn log_ticks(lo: f64, hi: f64, max_major: usize) -> (Vec<f64>, Vec<f64>) {
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return (vec![], vec![]);
    }
    let inside = |v: f64| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9);
    let (a, b) = (lo.log10(), hi.log10());
    let k0 = (a - 1e-9).ceil() as i32;
    let k1 = (b + 1e-9).floor() as i32;
    let n_dec = (k1 - k0 + 1).max(0) as usize;
    let max_major = max_major.max(2);
    if n_dec >= 2 {
        let stride = n_dec.div_ceil(max_major).max(1) as i32;
        let majors: Vec<f64> = (k0..=k1)
            .filter(|k| k.rem_euclid(stride) == 0)
            .map(|k| 10f64.powi(k))
            .collect();
        let majors = if majors.len() >= 2 {
            majors
        } else {
            (k0..=k1).map(|k| 10f64.powi(k)).collect()
        };
        let mut minors = Vec::new();
        if stride == 1 {
            for k in (a.floor() as i32)..=k1 {
                for m in 2..=9 {
                    let v = m as f64 * 10f64.powi(k);
                    if inside(v) {
                        minors.push(v);
                    }
                }
            }
        } else {
            minors = (k0..=k1)
                .map(|k| 10f64.powi(k))
                .filter(|v| !majors.contains(v))
                .collect();
        }
        return (majors, minors);
    }
    let kf = a.floor() as i32 - 1;
    let kc = b.ceil() as i32 + 1;
    let candidates = |ms: &[f64]| -> Vec<f64> {
        let mut out = Vec::new();
        for k in kf..=kc {
            for &m in ms {
                let v = m * 10f64.powi(k);
                if inside(v) {
                    out.push(v);
                }
            }
        }
        out
    };
    let all: Vec<f64> = candidates(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
    let majors = candidates(&[1.0, 2.0, 5.0]);
    if majors.len() >= 2 && majors.len() <= max_major {
        let minors = all.into_iter().filter(|v| !majors.contains(v)).collect();
        return (majors, minors);
    }
    if all.len() >= 2 {
        return (all, vec![]);
    }
    // Less than a factor ~2: linear ticks.
    let (t, _) = linear_ticks(lo, hi, 4);
    (
        t.into_iter().filter(|v| *v > 0.0 && inside(*v)).collect(),
        vec![],
    )
}

/// Contiguous runs of drawable points; a point that is not drawable breaks the line.
fn segments(points: impl Iterator<Item = Option<(f64, f64)>>) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for p in points {
        match p {
            Some(p) => cur.push(p),
            None => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Thins a polyline to at most ~4 points per pixel column (first, min, max, last of each column), which
/// keeps the drawn envelope identical while keeping SVG files small.
fn decimate(
    points: Vec<(f64, f64)>,
    column: impl Fn(f64) -> i64,
    columns: usize,
) -> Vec<(f64, f64)> {
    if points.len() <= 4 * columns.max(1) {
        return points;
    }
    let mut out = Vec::with_capacity(4 * columns + 8);
    let mut i = 0;
    while i < points.len() {
        let c = column(points[i].0);
        let mut j = i;
        let (mut imin, mut imax) = (i, i);
        while j < points.len() && column(points[j].0) == c {
            if points[j].1 < points[imin].1 {
                imin = j;
            }
            if points[j].1 > points[imax].1 {
                imax = j;
            }
            j += 1;
        }
        let mut idx = [i, imin, imax, j - 1];
        idx.sort_unstable();
        let mut last = usize::MAX;
        for k in idx {
            if k != last {
                out.push(points[k]);
                last = k;
            }
        }
        i = j;
    }
    out
}

/// A label placed in a strip above a plot, pointing down at the column of the data value `key`.
struct HeaderLabel {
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
    fn new(key: f64, x: i32, text: &str, colour: RGBColor) -> Self {
        Self {
            key,
            x,
            text: text.to_string(),
            colour,
            width: text_width(text, LABEL_SIZE),
            row: 0,
            left: 0,
        }
    }
}

/// Width in pixels of `text` in the plot font (the embedded font must be registered).
fn text_width(text: &str, size: f64) -> i32 {
    (FONT, size)
        .into_font()
        .box_size(text)
        .map(|(w, _)| w as i32)
        .unwrap_or((text.chars().count() as f64 * size * 0.62) as i32)
}

/// Places labels in rows above a plot (row 0 lowest) so that no two labels overlap and no leader line
/// (from a label down to the plot) crosses another label. Each label is centred on its column, or ends
/// at it, or starts at it, whichever fits in the lowest row; a label with a close neighbour to its
/// right prefers to end at its column. Returns the number of rows used.
fn layout_labels(labels: &mut [HeaderLabel], min_x: i32, max_x: i32, max_rows: usize) -> usize {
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
    let cost = |placed: &[Option<(usize, i32, i32, i32)>],
                i: usize,
                row: usize,
                left: i32,
                w: i32,
                x: i32| {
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
    let penalty_of = |labels: &[HeaderLabel], i: usize, left: i32| {
        candidates(labels, i)
            .iter()
            .find(|c| c.0 == left)
            .map_or(0.0, |c| c.1)
    };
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
    let current_cost = |placed: &[Option<(usize, i32, i32, i32)>],
                        labels: &[HeaderLabel],
                        i: usize| match placed[i] {
        Some((r, l, _, _)) => {
            cost(placed, i, r, l, labels[i].width, labels[i].x) + penalty_of(labels, i, l)
        }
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
                                let c = current_cost(&trial, labels, i)
                                    + current_cost(&trial, labels, j);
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
fn strip_height(rows: usize) -> i32 {
    if rows == 0 {
        0
    } else {
        rows as i32 * LABEL_ROW_H + 8
    }
}

/// Draws laid-out labels; row 0 sits just above `strip_bottom`, higher rows above it. A thin leader
/// joins each label to `plot_top` at its exact column `exact_x(key)`.
fn draw_header_labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    labels: &[HeaderLabel],
    strip_bottom: i32,
    plot_top: i32,
    exact_x: impl Fn(f64) -> i32,
) -> Result<(), PlotError> {
    for l in labels {
        let base = strip_bottom - 6 - l.row as i32 * LABEL_ROW_H;
        let style = anchored(font(LABEL_SIZE).color(&l.colour), HPos::Left, VPos::Bottom);
        root.draw(&Text::new(l.text.clone(), (l.left, base - 4), style))
            .map_err(draw_err)?;
        let x = exact_x(l.key);
        root.draw(&PathElement::new(
            vec![(x, base - 2), (x, plot_top)],
            l.colour.mix(0.6).stroke_width(1),
        ))
        .map_err(draw_err)?;
    }
    Ok(())
}

/// The column a header label points at: where its marker line was drawn (`drawn`: key and pixel
/// column), else where the axis puts its key.
fn marker_column<'a>(
    drawn: &'a [(f64, i32)],
    axis_x: impl Fn(f64) -> i32 + 'a,
) -> impl Fn(f64) -> i32 + 'a {
    move |key| {
        drawn
            .iter()
            .find(|(k, _)| *k == key)
            .map_or_else(|| axis_x(key), |(_, x)| *x)
    }
}

fn draw_title<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    subtitle: Option<&str>,
) -> Result<(), PlotError> {
    let (w, _) = root.dim_in_pixel();
    let cx = (w / 2) as i32;
    root.draw(&Text::new(
        title.to_string(),
        (cx, 16),
        anchored(bold(TITLE_SIZE), HPos::Center, VPos::Top),
    ))
    .map_err(draw_err)?;
    if let Some(s) = subtitle {
        if !s.is_empty() {
            let style = anchored(
                font(SUBTITLE_SIZE).color(&GREY_TEXT),
                HPos::Center,
                VPos::Top,
            );
            root.draw(&Text::new(s.to_string(), (cx, 62), style))
                .map_err(draw_err)?;
        }
    }
    Ok(())
}

/// Horizontal position (centre) of rotated y-axis titles.
const Y_DESC_X: i32 = 52;

/// Draws a y-axis title rotated by 90° (reading upwards), centred on (x, y), in a smaller font if it
/// would otherwise be longer than `max_len` pixels.
fn draw_y_desc<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    x: i32,
    y: i32,
    max_len: i32,
) -> Result<(), PlotError> {
    let len = text_width(text, DESC_SIZE).max(1);
    let size = if len > max_len {
        (DESC_SIZE * max_len.max(1) as f64 / len as f64).max(11.0)
    } else {
        DESC_SIZE
    };
    let style = TextStyle::from((FONT, size).into_font().transform(FontTransform::Rotate270))
        .color(&INK)
        .pos(Pos::new(HPos::Center, VPos::Center));
    area.draw(&Text::new(text.to_string(), (x, y), style))
        .map_err(draw_err)
}

/// Draws an x-axis title centred below the tick labels of a plot whose bottom edge is at `plot_bottom`.
fn draw_x_desc<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    x: i32,
    plot_bottom: i32,
) -> Result<(), PlotError> {
    let style = anchored(font(DESC_SIZE), HPos::Center, VPos::Center);
    area.draw(&Text::new(text.to_string(), (x, plot_bottom + 48), style))
        .map_err(draw_err)
}

/// Draws a polyline given in backend pixels, `width` px wide. plotters' bitmap backend builds thick
/// lines from polygons with unlimited mitred joins, which spike far out at the sharp turns of a
/// densely sampled oscillation; there the line is instead made of 1 px lines shifted by whole pixels.
fn draw_polyline<DB: DrawingBackend>(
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
        return root
            .draw(&PathElement::new(pts, colour.stroke_width(width.max(1))))
            .map_err(draw_err);
    }
    let w = width.min(8) as i32;
    let (from, to) = (-(w - 1) / 2, w / 2);
    for dx in from..=to {
        for dy in from..=to {
            let shifted: Vec<(i32, i32)> = pts.iter().map(|&(x, y)| (x + dx, y + dy)).collect();
            root.draw(&PathElement::new(shifted, colour.stroke_width(1)))
                .map_err(draw_err)?;
        }
    }
    Ok(())
}

fn x_to_px(v: f64, lo: f64, hi: f64, x0: i32, x1: i32, log: bool) -> i32 {
    let t = if log {
        (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
    } else {
        (v - lo) / (hi - lo)
    };
    let t = if t.is_finite() {
        t.clamp(-1.0, 2.0)
    } else {
        0.0
    };
    x0 + (t * (x1 - x0) as f64).round() as i32
}

// ---------------------------------------------------------------------------------------------------
// Time histories
// ---------------------------------------------------------------------------------------------------

/// Checks stacked-panel input: a non-empty axis, 1 to MAX_PANELS series, each as long as the axis.
fn check_panels(axis: &[f64], axis_name: &str, series: &[Series]) -> Result<(), PlotError> {
    if axis.is_empty() {
        return Err(PlotError::Empty(format!("{axis_name} has no samples")));
    }
    if series.is_empty() {
        return Err(PlotError::Empty("no series given".into()));
    }
    if series.len() > MAX_PANELS {
        return Err(PlotError::InvalidData(format!(
            "{} series given, but one picture holds at most {MAX_PANELS} panels",
            series.len()
        )));
    }
    for s in series {
        if s.values.len() != axis.len() {
            return Err(PlotError::LengthMismatch {
                what: format!("series {:?}", s.name),
                expected: axis.len(),
                found: s.values.len(),
            });
        }
    }
    Ok(())
}

/// Stacked time histories (one panel per series, shared time axis in s, y axis "name [unit]"), e.g. the six plate channels Fx Fy Fz Mx My Mz; markers drawn as dashed vertical lines (e.g. drive ramp corners).
pub fn plot_time_histories(
    path: &Path,
    title: &str,
    time_s: &[f64],
    series: &[Series],
    markers: &[Marker],
) -> Result<(), PlotError> {
    let format = format_of(path)?;
    check_panels(time_s, "the time axis", series)?;
    let (t_min, t_max) = finite_min_max(time_s.iter().copied())
        .ok_or_else(|| PlotError::InvalidData("the time axis has no finite values".into()))?;
    let (t0, t1) = if t_max > t_min {
        (t_min, t_max)
    } else {
        padded_range(t_min, t_max, 0.0)
    };
    let painter = TimePainter {
        title,
        time_s,
        series,
        markers,
        t0,
        t1,
    };
    render(path, format, &painter)
}

struct TimePainter<'a> {
    title: &'a str,
    time_s: &'a [f64],
    series: &'a [Series<'a>],
    markers: &'a [Marker<'a>],
    t0: f64,
    t1: f64,
}

const TH_LEFT: i32 = 170;
const TH_RIGHT: i32 = 50;
const TH_TITLE_H: i32 = 70;
const TH_GAP: i32 = 34;
const TH_X_AXIS_H: i32 = 72;

impl TimePainter<'_> {
    fn plot_h(&self) -> i32 {
        match self.series.len() {
            0..=1 => 420,
            2 => 320,
            3..=4 => 260,
            5..=8 => 200,
            9..=16 => 140,
            _ => 100,
        }
    }
    fn visible_markers(&self) -> Vec<&Marker<'_>> {
        self.markers
            .iter()
            .filter(|m| m.at.is_finite() && m.at >= self.t0 && m.at <= self.t1)
            .collect()
    }
    /// Marker labels, laid out (deterministic, so `size` and `paint` agree), and the rows they use.
    fn header_labels(&self) -> (Vec<HeaderLabel>, usize) {
        let mut labels: Vec<HeaderLabel> = self
            .visible_markers()
            .into_iter()
            .filter(|m| !m.label.is_empty())
            .map(|m| {
                let x = x_to_px(
                    m.at,
                    self.t0,
                    self.t1,
                    TH_LEFT,
                    WIDTH as i32 - TH_RIGHT,
                    false,
                );
                HeaderLabel::new(m.at, x, m.label, MARKER_TIME)
            })
            .collect();
        let rows = layout_labels(&mut labels, TH_LEFT - 40, WIDTH as i32 - 8, 4);
        (labels, rows)
    }
    fn header_h(&self) -> i32 {
        strip_height(self.header_labels().1)
    }
}

impl Painter for TimePainter<'_> {
    fn size(&self) -> (u32, u32) {
        let n = self.series.len() as i32;
        let h = TH_TITLE_H + self.header_h() + n * (TH_GAP + self.plot_h()) + TH_X_AXIS_H + 10;
        (WIDTH, h.clamp(200, 30_000) as u32)
    }

    fn paint<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        svg: bool,
    ) -> Result<(), PlotError> {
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
            let range = finite_min_max(
                self.time_s
                    .iter()
                    .zip(s.values)
                    .filter(|(t, _)| t.is_finite())
                    .map(|(_, v)| *v),
            );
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
                .build_cartesian_2d(
                    Ticked {
                        lo: self.t0,
                        hi: self.t1,
                        ticks: tt.clone(),
                    },
                    Ticked {
                        lo: y0,
                        hi: y1,
                        ticks: yt.clone(),
                    },
                )
                .map_err(draw_err)?;
            {
                let mut mesh = chart.configure_mesh();
                mesh.bold_line_style(GRID_MAJOR.stroke_width(1))
                    .light_line_style(GRID_MINOR.stroke_width(1))
                    .axis_style(INK.stroke_width(1))
                    .label_style(font(TICK_SIZE))
                    .axis_desc_style(font(DESC_SIZE))
                    .set_all_tick_mark_size(6)
                    .y_label_formatter(&y_fmt);
                if last {
                    mesh.x_label_formatter(&t_fmt);
                } else {
                    mesh.x_label_formatter(&blank);
                }
                mesh.draw().map_err(draw_err)?;
            }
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
            let segs = segments(self.time_s.iter().zip(s.values).map(|(&t, &v)| {
                (t.is_finite() && v.is_finite() && t >= t0 && t <= t1).then_some((t, v))
            }));
            for seg in segs {
                let seg = decimate(seg, column, width as usize);
                let pts = seg.iter().map(|p| chart.backend_coord(p)).collect();
                draw_polyline(root, pts, colour.to_rgba(), 2, svg)?;
            }
            draw_y_desc(
                root,
                &axis_label(s.name, s.unit),
                Y_DESC_X,
                (py.start + py.end) / 2,
                py.end - py.start + TH_GAP - 12,
            )?;
            if last {
                draw_x_desc(root, "Time t [s]", (px.start + px.end) / 2, py.end)?;
            }
            if range.is_none() {
                let style = anchored(
                    font(DESC_SIZE).color(&GREY_TEXT),
                    HPos::Center,
                    VPos::Center,
                );
                root.draw(&Text::new(
                    "no finite samples",
                    ((px.start + px.end) / 2, (py.start + py.end) / 2),
                    style,
                ))
                .map_err(draw_err)?;
            }
            for m in &markers {
                chart
                    .draw_series(DashedLineSeries::new(
                        vec![(m.at, y0), (m.at, y1)],
                        10,
                        7,
                        MARKER_TIME.mix(0.8).stroke_width(2),
                    ))
                    .map_err(draw_err)?;
                if i == 0 {
                    marker_xs.push((m.at, chart.backend_coord(&(m.at, y0)).0));
                }
            }
            // Frame.
            root.draw(&Rectangle::new(
                [(px.start, py.start), (px.end - 1, py.end - 1)],
                INK.stroke_width(1),
            ))
            .map_err(draw_err)?;
            if y_exp != 0 {
                let style = anchored(font(TICK_SIZE), HPos::Left, VPos::Bottom);
                root.draw(&Text::new(
                    format!("×10{}", superscript(y_exp)),
                    (px.start, py.start - 6),
                    style,
                ))
                .map_err(draw_err)?;
            }
        }
        // Marker labels above the first panel.
        if let Some(top) = first_plot_top {
            let (labels, _) = self.header_labels();
            let axis_x =
                |t: f64| x_to_px(t, self.t0, self.t1, TH_LEFT, WIDTH as i32 - TH_RIGHT, false);
            draw_header_labels(
                root,
                &labels,
                TH_TITLE_H + header_h,
                top,
                marker_column(&marker_xs, axis_x),
            )?;
        }
        Ok(())
    }
}

fn axis_label(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        format!("{name} [–]")
    } else {
        format!("{name} [{unit}]")
    }
}

// ---------------------------------------------------------------------------------------------------
// Spectra
// ---------------------------------------------------------------------------------------------------

/// Amplitude spectra, one panel per series, log-log (frequency Hz from lo to hi, amplitude in unit), subtitle naming the window and scaling (caller passes e.g. "Hann window, single-sided amplitude (peak) spectrum, Δf = 0.05 Hz"); markers drawn as labelled vertical lines (shaft 1×, cage, BPFO, natural frequencies).
pub fn plot_spectra(
    path: &Path,
    title: &str,
    subtitle: &str,
    frequency_hz: &[f64],
    series: &[Series],
    markers: &[Marker],
) -> Result<(), PlotError> {
    let format = format_of(path)?;
    check_panels(frequency_hz, "the frequency axis", series)?;
    let (f_lo, f_hi) = positive_min_max(frequency_hz.iter().copied()).ok_or_else(|| {
        PlotError::InvalidData(
            "the frequency axis has no positive finite value (needed on a log axis)".into(),
        )
    })?;
    let (f_lo, f_hi) = if f_hi > f_lo {
        (f_lo, f_hi)
    } else {
        (f_lo / 2.0, f_hi * 2.0)
    };
    let painter = SpectraPainter {
        title,
        subtitle,
        frequency_hz,
        series,
        markers,
        f_lo,
        f_hi,
    };
    render(path, format, &painter)
}

struct SpectraPainter<'a> {
    title: &'a str,
    subtitle: &'a str,
    frequency_hz: &'a [f64],
    series: &'a [Series<'a>],
    markers: &'a [Marker<'a>],
    f_lo: f64,
    f_hi: f64,
}

const SP_LEFT: i32 = 175;
const SP_RIGHT: i32 = 50;
const SP_GAP: i32 = 14;
const SP_X_AXIS_H: i32 = 72;
/// Dynamic range shown on log amplitude axes (and the waterfall colour map): max·1e-7 … max.
const DYNAMIC_RANGE: f64 = 1e-7;

impl SpectraPainter<'_> {
    fn title_h(&self) -> i32 {
        if self.subtitle.is_empty() {
            70
        } else {
            100
        }
    }
    fn plot_h(&self) -> i32 {
        match self.series.len() {
            0..=1 => 460,
            2 => 360,
            3 => 300,
            4..=8 => 230,
            9..=16 => 160,
            _ => 110,
        }
    }
    fn visible_markers(&self) -> Vec<(usize, &Marker<'_>)> {
        self.markers
            .iter()
            .enumerate()
            .filter(|(_, m)| m.at.is_finite() && m.at >= self.f_lo && m.at <= self.f_hi)
            .collect()
    }
    /// Marker labels, laid out, and the rows they use.
    fn header_labels(&self) -> (Vec<HeaderLabel>, usize) {
        let mut labels: Vec<HeaderLabel> = self
            .visible_markers()
            .into_iter()
            .filter(|(_, m)| !m.label.is_empty())
            .map(|(i, m)| {
                let x = x_to_px(
                    m.at,
                    self.f_lo,
                    self.f_hi,
                    SP_LEFT,
                    WIDTH as i32 - SP_RIGHT,
                    true,
                );
                HeaderLabel::new(m.at, x, m.label, MARKER_COLOURS[i % MARKER_COLOURS.len()])
            })
            .collect();
        let rows = layout_labels(&mut labels, SP_LEFT - 40, WIDTH as i32 - 8, 5);
        (labels, rows)
    }
    fn header_h(&self) -> i32 {
        strip_height(self.header_labels().1)
    }
}

impl Painter for SpectraPainter<'_> {
    fn size(&self) -> (u32, u32) {
        let n = self.series.len() as i32;
        let h = self.title_h() + self.header_h() + n * (SP_GAP + self.plot_h()) + SP_X_AXIS_H + 10;
        (WIDTH, h.clamp(200, 30_000) as u32)
    }

    fn paint<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        svg: bool,
    ) -> Result<(), PlotError> {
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
            let range = positive_min_max(
                self.frequency_hz
                    .iter()
                    .zip(s.values)
                    .filter(|(f, a)| drawable(**f, **a))
                    .map(|(_, a)| *a),
            );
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
                    (f_lo..f_hi)
                        .log_scale()
                        .with_key_points(fx_major.clone())
                        .with_light_points(fx_minor.clone()),
                    (a_lo..a_hi)
                        .log_scale()
                        .with_key_points(ay_major.clone())
                        .with_light_points(ay_minor.clone()),
                )
                .map_err(draw_err)?;
            {
                let mut mesh = chart.configure_mesh();
                mesh.bold_line_style(GRID_MAJOR.stroke_width(1))
                    .light_line_style(GRID_MINOR.stroke_width(1))
                    .axis_style(INK.stroke_width(1))
                    .label_style(font(TICK_SIZE))
                    .axis_desc_style(font(DESC_SIZE))
                    .set_all_tick_mark_size(6)
                    .y_label_formatter(&a_fmt);
                if last {
                    mesh.x_label_formatter(&f_fmt);
                } else {
                    mesh.x_label_formatter(&blank);
                }
                mesh.draw().map_err(draw_err)?;
            }
            let (px, py) = chart.plotting_area().get_pixel_range();
            if first_plot_top.is_none() {
                first_plot_top = Some(py.start);
            }
            for (k, m) in &markers {
                let colour = MARKER_COLOURS[k % MARKER_COLOURS.len()];
                chart
                    .draw_series(DashedLineSeries::new(
                        vec![(m.at, a_lo), (m.at, a_hi)],
                        9,
                        6,
                        colour.mix(0.85).stroke_width(2),
                    ))
                    .map_err(draw_err)?;
                if i == 0 {
                    marker_xs.push((m.at, chart.backend_coord(&(m.at, a_lo)).0));
                }
            }
            let width = (px.end - px.start).max(1) as f64;
            let (ln_lo, ln_span) = (f_lo.ln(), (f_hi.ln() - f_lo.ln()).max(f64::MIN_POSITIVE));
            let column = move |f: f64| ((f.ln() - ln_lo) / ln_span * width).floor() as i64;
            let segs = segments(self.frequency_hz.iter().zip(s.values).map(|(&f, &a)| {
                (drawable(f, a) && f >= f_lo && f <= f_hi).then_some((f, a.clamp(a_lo, a_hi)))
            }));
            for seg in segs {
                let seg = decimate(seg, column, width as usize);
                let pts = seg.iter().map(|p| chart.backend_coord(p)).collect();
                draw_polyline(root, pts, SPECTRUM_LINE.to_rgba(), 2, svg)?;
            }
            draw_y_desc(
                root,
                &axis_label(&format!("{} amplitude", s.name), s.unit),
                Y_DESC_X,
                (py.start + py.end) / 2,
                py.end - py.start + SP_GAP - 12,
            )?;
            if last {
                draw_x_desc(root, "Frequency f [Hz]", (px.start + px.end) / 2, py.end)?;
            }
            if range.is_none() {
                let style = anchored(
                    font(DESC_SIZE).color(&GREY_TEXT),
                    HPos::Center,
                    VPos::Center,
                );
                root.draw(&Text::new(
                    "no positive finite amplitudes",
                    ((px.start + px.end) / 2, (py.start + py.end) / 2),
                    style,
                ))
                .map_err(draw_err)?;
            }
            root.draw(&Rectangle::new(
                [(px.start, py.start), (px.end - 1, py.end - 1)],
                INK.stroke_width(1),
            ))
            .map_err(draw_err)?;
        }
        if let Some(top) = first_plot_top {
            let (labels, _) = self.header_labels();
            let axis_x = |f: f64| {
                x_to_px(
                    f,
                    self.f_lo,
                    self.f_hi,
                    SP_LEFT,
                    WIDTH as i32 - SP_RIGHT,
                    true,
                )
            };
            draw_header_labels(
                root,
                &labels,
                self.title_h() + header_h,
                top,
                marker_column(&marker_xs, axis_x),
            )?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------------
// Waterfall
// ---------------------------------------------------------------------------------------------------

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
    let mut bins: Vec<(f64, usize)> = frequency_hz
        .iter()
        .enumerate()
        .filter(|(_, f)| f.is_finite() && **f > 0.0)
        .map(|(k, f)| (*f, k))
        .collect();
    if bins.is_empty() {
        return Err(PlotError::InvalidData(
            "the frequency axis has no positive finite value (needed on a log axis)".into(),
        ));
    }
    bins.sort_by(|a, b| a.0.total_cmp(&b.0));
    bins.dedup_by(|a, b| a.0 == b.0);
    // Speeds: finite, sorted, unique.
    let mut rows: Vec<(f64, usize)> = speeds_rad_s
        .iter()
        .enumerate()
        .filter(|(_, w)| w.is_finite())
        .map(|(i, w)| (*w, i))
        .collect();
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
        return Err(PlotError::InvalidData(
            "every amplitude is zero, negative or not finite".into(),
        ));
    }
    let a_min = rows
        .iter()
        .flat_map(|&(_, i)| bins.iter().map(move |&(_, k)| amplitude[i][k]))
        .filter(|a| a.is_finite() && *a > 0.0)
        .fold(f64::INFINITY, f64::min);
    let hi_dec = a_max.log10();
    let mut lo_dec = (a_max * DYNAMIC_RANGE)
        .max(a_min)
        .max(f64::MIN_POSITIVE)
        .log10();
    if !(hi_dec - lo_dec > 1e-9) {
        lo_dec = hi_dec - 1.0;
    }
    let (f_lo, f_hi) = (bins[0].0, bins[bins.len() - 1].0);
    let (f_lo, f_hi) = if f_hi > f_lo {
        (f_lo, f_hi)
    } else {
        (f_lo / 2.0, f_hi * 2.0)
    };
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
        return Err(PlotError::InvalidData(
            "shaft speeds are too large to plot".into(),
        ));
    }
    let painter = WaterfallPainter {
        title,
        channel,
        amplitude,
        orders,
        natural_frequencies,
        bins,
        rows,
        edges,
        f_lo,
        f_hi,
        lo_dec,
        hi_dec,
    };
    render(path, format, &painter)
}

struct WaterfallPainter<'a> {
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

const WF_HEIGHT: i32 = 1050;
const WF_LEFT: i32 = 170;
const WF_BAR_W: i32 = 250;
const WF_RIGHT: i32 = 30;
const WF_X_AXIS_H: i32 = 72;
const WF_TITLE_H: i32 = 100;

/// The speed intervals over which the order line f = k·|ω| is inside the plot: one for positive
/// speeds, one for negative speeds (a shaft turning the other way has the same frequencies).
fn order_branches(k: f64, f_lo: f64, f_hi: f64, w_lo: f64, w_hi: f64) -> Vec<(f64, f64)> {
    if !(k.is_finite() && k > 0.0) {
        return Vec::new();
    }
    let ok = |a: f64, b: f64| a.is_finite() && b.is_finite() && b > a;
    let mut out = Vec::new();
    let (a, b) = (
        w_lo.max(f_lo / k).max(f64::MIN_POSITIVE),
        w_hi.min(f_hi / k),
    );
    if ok(a, b) {
        out.push((a, b));
    }
    let (a, b) = (
        w_lo.max(-f_hi / k),
        w_hi.min(-f_lo / k).min(-f64::MIN_POSITIVE),
    );
    if ok(a, b) {
        out.push((a, b));
    }
    out
}

/// Where an order line's label goes: above the plot at frequency f when the line leaves through the
/// top edge, else inside the plot at the line's end (f, ω) of highest frequency.
enum OrderLabelAt {
    Header(f64),
    Inside(f64, f64),
}

fn order_label_at(k: f64, f_lo: f64, f_hi: f64, w_lo: f64, w_hi: f64) -> Option<OrderLabelAt> {
    let branches = order_branches(k, f_lo, f_hi, w_lo, w_hi);
    let &(a, b) = branches.first()?;
    if b > 0.0 {
        Some(if b >= w_hi {
            OrderLabelAt::Header(k * b)
        } else {
            OrderLabelAt::Inside(k * b, b)
        })
    } else {
        Some(OrderLabelAt::Inside(-k * a, a))
    }
}

impl WaterfallPainter<'_> {
    fn plot_x(&self) -> (i32, i32) {
        (WF_LEFT, WIDTH as i32 - WF_BAR_W - WF_RIGHT)
    }
    fn w_range(&self) -> (f64, f64) {
        (self.edges[0], self.edges[self.edges.len() - 1])
    }
    fn visible_naturals(&self) -> Vec<&Marker<'_>> {
        self.natural_frequencies
            .iter()
            .filter(|m| m.at.is_finite() && m.at >= self.f_lo && m.at <= self.f_hi)
            .collect()
    }
    /// Labels in the strip above the plot: order lines that leave through the top, natural frequencies.
    /// Labels in the strip above the plot (order lines that leave through the top, natural
    /// frequencies), laid out, and the rows they use.
    fn header_labels(&self) -> (Vec<HeaderLabel>, usize) {
        let (w_lo, w_hi) = self.w_range();
        let (x0, x1) = self.plot_x();
        let x_of = |f: f64| x_to_px(f, self.f_lo, self.f_hi, x0, x1, true);
        let mut out = Vec::new();
        for o in self.orders {
            if let Some(OrderLabelAt::Header(f)) =
                order_label_at(o.hz_per_rad_s, self.f_lo, self.f_hi, w_lo, w_hi)
            {
                if !o.label.is_empty() {
                    out.push(HeaderLabel::new(f, x_of(f), o.label, INK));
                }
            }
        }
        for m in self.visible_naturals() {
            if !m.label.is_empty() {
                out.push(HeaderLabel::new(
                    m.at,
                    x_of(m.at),
                    m.label,
                    NATURAL_FREQ_TEXT,
                ));
            }
        }
        let rows = layout_labels(&mut out, x0 - 40, WIDTH as i32 - WF_BAR_W + 30, 5);
        (out, rows)
    }
    fn header_h(&self) -> i32 {
        strip_height(self.header_labels().1)
    }
    fn t_of(&self, a: f64) -> f64 {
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

    fn paint<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        svg: bool,
    ) -> Result<(), PlotError> {
        let n_speeds = self.rows.len();
        let (w_lo, w_hi) = self.w_range();
        let mut parts = vec![
            format!(
                "{} at {} shaft speed{}",
                self.channel.name,
                n_speeds,
                if n_speeds == 1 { "" } else { "s" }
            ),
            "colour: log₁₀ amplitude".to_string(),
        ];
        if self
            .orders
            .iter()
            .any(|o| !order_branches(o.hz_per_rad_s, self.f_lo, self.f_hi, w_lo, w_hi).is_empty())
        {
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
                (f_lo..f_hi)
                    .log_scale()
                    .with_key_points(fx_major.clone())
                    .with_light_points(fx_minor.clone()),
                Ticked {
                    lo: w_lo,
                    hi: w_hi,
                    ticks: w_ticks.clone(),
                },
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
                .draw_series(
                    cells
                        .into_iter()
                        .map(|(a, b, col)| Rectangle::new([(a, b_lo), (b, b_hi)], col.filled())),
                )
                .map_err(draw_err)?;
        }
        // Thin separators between bands.
        for e in &self.edges[1..self.edges.len() - 1] {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(f_lo, *e), (f_hi, *e)],
                    WHITE.mix(0.55).stroke_width(1),
                )))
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
                let pts: Vec<(i32, i32)> = (0..=120)
                    .map(|i| a + (b - a) * i as f64 / 120.0)
                    .map(|w| chart.backend_coord(&(k * w.abs(), w)))
                    .collect();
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
                .draw_series(DashedLineSeries::new(
                    vec![(m.at, w_lo), (m.at, w_hi)],
                    12,
                    8,
                    NATURAL_FREQ.stroke_width(3),
                ))
                .map_err(draw_err)?;
        }
        // Labels of order lines that leave through the right edge: inside the plot, boxed.
        for (f, w, label) in inside_labels {
            let (x, y) = chart.backend_coord(&(f, w));
            let style = anchored(font(LABEL_SIZE), HPos::Right, VPos::Center);
            let tw = text_width(label, LABEL_SIZE);
            let (x1, y0) = (x - 8, y.clamp(py.start + 14, py.end - 14));
            root.draw(&Rectangle::new(
                [(x1 - tw - 6, y0 - 12), (x1 + 4, y0 + 12)],
                WHITE.mix(0.85).filled(),
            ))
            .map_err(draw_err)?;
            root.draw(&Text::new(label.to_string(), (x1, y0), style))
                .map_err(draw_err)?;
        }
        root.draw(&Rectangle::new(
            [(px.start, py.start), (px.end - 1, py.end - 1)],
            INK.stroke_width(1),
        ))
        .map_err(draw_err)?;
        draw_y_desc(
            root,
            "Shaft speed ω [rad/s]",
            Y_DESC_X,
            (py.start + py.end) / 2,
            py.end - py.start,
        )?;
        draw_x_desc(root, "Frequency f [Hz]", (px.start + px.end) / 2, py.end)?;
        // Header labels.
        let (labels, _) = self.header_labels();
        draw_header_labels(root, &labels, py.start, py.start, |f| {
            chart.backend_coord(&(f, w_hi)).0
        })?;
        self.paint_colour_bar(root, &bar)
    }
}

impl WaterfallPainter<'_> {
    fn paint_colour_bar<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        bar: &DrawingArea<DB, Shift>,
    ) -> Result<(), PlotError> {
        let (lo, hi) = (10f64.powf(self.lo_dec), 10f64.powf(self.hi_dec));
        let (lo, hi) = if hi > lo && lo > 0.0 {
            (lo, hi)
        } else {
            (hi / 10.0, hi)
        };
        let (major, minor) = log_ticks(lo, hi, 12);
        let plain = log_plain(&major);
        let fmt = move |v: &f64| fmt_log_tick(*v, plain);
        let mut chart = ChartBuilder::on(bar)
            .margin_top(4)
            .margin_left(20)
            .margin_right(10)
            .x_label_area_size(WF_X_AXIS_H)
            .right_y_label_area_size(WF_BAR_W - 20 - 10 - 40)
            .build_cartesian_2d(
                0.0..1.0,
                (lo..hi)
                    .log_scale()
                    .with_key_points(major)
                    .with_light_points(minor),
            )
            .map_err(draw_err)?;
        let steps = 256;
        let (l0, l1) = (lo.ln(), hi.ln());
        chart
            .draw_series((0..steps).map(|i| {
                let a = (l0 + (l1 - l0) * i as f64 / steps as f64).exp();
                let b = (l0 + (l1 - l0) * (i + 1) as f64 / steps as f64).exp();
                Rectangle::new(
                    [(0.0, a), (1.0, b)],
                    viridis((i as f64 + 0.5) / steps as f64).filled(),
                )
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
        root.draw(&Rectangle::new(
            [(px.start, py.start), (px.end - 1, py.end - 1)],
            INK.stroke_width(1),
        ))
        .map_err(draw_err)?;
        let label = axis_label(
            &format!("{} amplitude", self.channel.name),
            self.channel.unit,
        );
        draw_y_desc(
            root,
            &label,
            px.end + 125,
            (py.start + py.end) / 2,
            py.end - py.start,
        )?;
        Ok(())
    }
}

/// Decimal places needed to print `v` exactly (up to 4).
fn decimals_needed(v: f64) -> usize {
    for d in 0..4 {
        let s = 10f64.powi(d as i32);
        if ((v * s).round() - v * s).abs() < 1e-6 * s.max(1.0) {
            return d;
        }
    }
    4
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
                assert!(
                    a.row != b.row || !overlap,
                    "{} and {} overlap",
                    a.text,
                    b.text
                );
                // No leader crosses a label below it.
                let (hi, lo) = if a.row > b.row { (a, b) } else { (b, a) };
                if hi.row != lo.row {
                    assert!(
                        !(hi.x > lo.left && hi.x < lo.left + lo.width),
                        "{} crosses {}",
                        hi.text,
                        lo.text
                    );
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
