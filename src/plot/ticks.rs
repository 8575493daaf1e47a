//! Numbers on axes: padded ranges, linear and logarithmic ticks, their labels, and the lines
//! between finite samples (decimated for long series).

#![allow(clippy::neg_cmp_op_on_partial_ord)] // NaN-aware comparisons reject NaN too

use super::*;

/// A linear axis over [lo, hi] with explicitly chosen tick positions (plotters' own `WithKeyPoints`
/// over `RangedCoordf64` has no default label formatting, so mesh labels could not be customised).
pub(super) struct Ticked {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) ticks: Vec<f64>,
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

pub(super) fn finite_min_max(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let mut out: Option<(f64, f64)> = None;
    for v in values.into_iter().filter(|v| v.is_finite()) {
        out = Some(match out {
            None => (v, v),
            Some((a, b)) => (a.min(v), b.max(v)),
        });
    }
    out
}

pub(super) fn positive_min_max(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    finite_min_max(values.into_iter().filter(|v| *v > 0.0))
}

/// A non-degenerate, finite linear range around [lo, hi], padded by `pad` of its span.
pub(super) fn padded_range(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() && lo <= hi { (lo, hi) } else { (-1.0, 1.0) };
    let span = hi - lo;
    if !(span > 0.0) || !span.is_finite() {
        let half = if lo == 0.0 { 1.0 } else { (lo.abs() * 0.1).min(f64::MAX / 4.0) };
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
pub(super) fn linear_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, f64) {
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
pub(super) fn linear_label_format(ticks: &[f64], step: f64, allow_exponent: bool) -> (usize, i32) {
    let max_abs = ticks.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut e3 = 0;
    if allow_exponent && max_abs > 0.0 && max_abs.is_finite() && !(1e-2..1e4).contains(&max_abs) {
        e3 = ((max_abs.log10() / 3.0).floor() as i32 * 3).clamp(-300, 300);
    }
    let scaled_step = step / 10f64.powi(e3);
    let decimals =
        if scaled_step > 0.0 && scaled_step.is_finite() { (-(scaled_step.log10() + 1e-9).floor()).clamp(0.0, 10.0) as usize } else { 3 };
    (decimals, e3)
}

/// Fixed-point label with a typographic minus sign ("−0.2"), never "−0".
pub(super) fn fmt_fixed(v: f64, decimals: usize) -> String {
    let s = format!("{:.*}", decimals, v);
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        Some(rest) => format!("−{rest}"),
        None => s,
    }
}

pub(super) fn superscript(n: i32) -> String {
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
pub(super) fn fmt_trim(v: f64) -> String {
    let s = format!("{:.6}", v);
    let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Label of a tick on a log axis: plain decimals when every tick is between 1e-3 and 1e5, else 10ⁿ.
pub(super) fn fmt_log_tick(v: f64, plain: bool) -> String {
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

pub(super) fn log_plain(ticks: &[f64]) -> bool {
    ticks.iter().all(|&t| (1e-3 * (1.0 - 1e-9)..1e5).contains(&t))
}

/// Major (labelled) and minor ticks of a log axis over [lo, hi] (0 < lo < hi), at most `max_major`
/// labels.
pub(super) fn log_ticks(lo: f64, hi: f64, max_major: usize) -> (Vec<f64>, Vec<f64>) {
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
        let majors: Vec<f64> = (k0..=k1).filter(|k| k.rem_euclid(stride) == 0).map(|k| 10f64.powi(k)).collect();
        let majors = if majors.len() >= 2 { majors } else { (k0..=k1).map(|k| 10f64.powi(k)).collect() };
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
            minors = (k0..=k1).map(|k| 10f64.powi(k)).filter(|v| !majors.contains(v)).collect();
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
    (t.into_iter().filter(|v| *v > 0.0 && inside(*v)).collect(), vec![])
}

/// Contiguous runs of drawable points; a point that is not drawable breaks the line.
pub(super) fn segments(points: impl Iterator<Item = Option<(f64, f64)>>) -> Vec<Vec<(f64, f64)>> {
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
pub(super) fn decimate(points: Vec<(f64, f64)>, column: impl Fn(f64) -> i64, columns: usize) -> Vec<(f64, f64)> {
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
