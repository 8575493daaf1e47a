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

mod panel;
mod spectra;
mod study;
mod style;
mod ticks;
mod time;
mod waterfall;

pub use spectra::{plot_cumulative_rms, plot_psd, plot_spectra};
pub use study::{plot_distribution, plot_sensitivity, Distribution, DistributionPanel, SensitivityBlock, MAX_CELL_PANELS};
pub use style::{viridis, MAX_PANELS};
pub use time::plot_time_histories;
pub use waterfall::plot_waterfall;
// The parts are one module in several files: each sees the others' items.
use panel::*;
use spectra::*;
use style::*;
use ticks::*;
use time::*;

/// Error of a plot.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The target's extension does not select a supported picture format.
    #[error("cannot plot to {path}: unsupported file extension {extension:?}; use one of .png, .svg")]
    UnsupportedExtension { path: PathBuf, extension: String },
    /// Something required is empty (no samples, no series, no speeds...).
    #[error("nothing to plot: {0}")]
    Empty(String),
    /// Two pieces of data that must have the same length do not.
    #[error("length mismatch: {what} has {found} values but {expected} were expected")]
    LengthMismatch { what: String, expected: usize, found: usize },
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

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Format {
    Png,
    Svg,
}

/// Checks that `path` names a format the pictures are written in (from its extension), so a caller
/// can refuse it before anything is computed or written.
pub fn check_picture_path(path: &Path) -> Result<(), PlotError> {
    format_of(path).map(|_| ())
}

pub(super) fn format_of(path: &Path) -> Result<Format, PlotError> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_string()).unwrap_or_default();
    match ext.to_ascii_lowercase().as_str() {
        "png" => Ok(Format::Png),
        "svg" => Ok(Format::Svg),
        _ => Err(PlotError::UnsupportedExtension { path: path.to_path_buf(), extension: ext }),
    }
}

/// Something that paints a whole picture onto a (white) root area of any backend.
pub(super) trait Painter {
    fn size(&self) -> (u32, u32);
    /// `svg`: the backend draws thick lines natively (SVG); otherwise they are built from 1 px lines.
    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, svg: bool) -> Result<(), PlotError>;
}

pub(super) fn render<P: Painter>(path: &Path, format: Format, painter: &P) -> Result<(), PlotError> {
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
