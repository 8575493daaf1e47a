//! `plot`: time histories of named channels of any CSV with a time column.

use super::display_unit;
use super::spectrum::channels_or_plate;
use crate::error::Result;
use crate::io::tables::TimeTable;
use crate::plot::{self, check_picture_path, Series};
use clap::Args;
use shutter_model::rotor::outputs::{channel_index, CHANNELS};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub(super) struct PlotArgs {
    /// CSV whose first column is `time` [s].
    #[arg(long = "in", value_name = "FILE")]
    input: PathBuf,
    /// Channels to plot (comma separated); default the six plate channels.
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    channels: Vec<String>,
    /// Picture (.png or .svg).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Title of the picture.
    #[arg(long)]
    title: Option<String>,
}

pub(super) fn run(a: PlotArgs) -> Result<()> {
    check_picture_path(&a.out)?;
    let table = TimeTable::read(&a.input)?;
    let names = channels_or_plate(&a.channels);
    let columns = names.iter().map(|name| table.column(name, &a.input, "--channels")).collect::<Result<Vec<_>>>()?;
    let series: Vec<Series> = names
        .iter()
        .zip(&columns)
        .map(|(n, v)| Series { name: n, unit: channel_index(n).map(|i| display_unit(CHANNELS[i].unit)).unwrap_or(""), values: v })
        .collect();
    let title = a.title.clone().unwrap_or_else(|| format!("{}", a.input.display()));
    plot::plot_time_histories(&a.out, &title, table.time_s(), &series, &[])?;
    report!("wrote {} ({} channels, {} samples)", a.out.display(), names.len(), table.time_s().len());
    Ok(())
}
