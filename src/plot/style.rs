//! The pictures' style: page width, type sizes, colours (viridis for magnitudes), and the
//! embedded font every picture is drawn with.

#![allow(clippy::neg_cmp_op_on_partial_ord)] // NaN-aware comparisons reject NaN too

use super::*;

pub(super) const FONT: &str = "sans-serif";
/// Most panels (series) in one stacked picture.
pub const MAX_PANELS: usize = 64;
pub(super) const WIDTH: u32 = 1600;
pub(super) const TITLE_SIZE: f64 = 34.0;
pub(super) const SUBTITLE_SIZE: f64 = 21.0;
pub(super) const DESC_SIZE: f64 = 22.0;
pub(super) const TICK_SIZE: f64 = 19.0;
pub(super) const LABEL_SIZE: f64 = 18.0;
pub(super) const LABEL_ROW_H: i32 = 26;

pub(super) const INK: RGBColor = RGBColor(25, 25, 25);
pub(super) const GREY_TEXT: RGBColor = RGBColor(80, 80, 80);
pub(super) const GRID_MAJOR: RGBColor = RGBColor(205, 205, 205);
pub(super) const GRID_MINOR: RGBColor = RGBColor(236, 236, 236);
pub(super) const SPECTRUM_LINE: RGBColor = RGBColor(22, 60, 125);
pub(super) const MARKER_TIME: RGBColor = RGBColor(70, 70, 70);
pub(super) const NATURAL_FREQ: RGBColor = RGBColor(255, 70, 70);
pub(super) const NATURAL_FREQ_TEXT: RGBColor = RGBColor(200, 30, 30);

/// Line colours of the stacked time histories (a muted "tab10").
pub(super) const SERIES_COLOURS: [RGBColor; 8] = [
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
pub(super) const MARKER_COLOURS: [RGBColor; 8] = [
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
pub(super) const VIRIDIS: [(u8, u8, u8); 11] = [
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
    let lerp = |p: u8, q: u8| (p as f64 + (q as f64 - p as f64) * f).round().clamp(0.0, 255.0) as u8;
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

pub(super) fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font()).color(&INK)
}

pub(super) fn bold(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, size, FontStyle::Bold).into_font()).color(&INK)
}

pub(super) fn anchored<'a>(style: TextStyle<'a>, h: HPos, v: VPos) -> TextStyle<'a> {
    style.pos(Pos::new(h, v))
}

pub(super) static FONTS: OnceLock<Result<(), String>> = OnceLock::new();

/// Registers the embedded DejaVu Sans (regular and bold) as "sans-serif", once per process.
pub(super) fn ensure_fonts() -> Result<(), PlotError> {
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

pub(super) fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Drawing(e.to_string())
}
