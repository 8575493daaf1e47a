//! `waterfall`: constant-speed runs (or strokes) over a list of shaft speeds, a colour map per plate
//! channel with the order lines and natural frequencies, and the amplitudes along the order lines as
//! `orders.csv`.

use super::{display_unit, ParameterArgs, WindowChoice};
use crate::error::{Error, Result};
use crate::io::tables::write_table;
use crate::io::{create_folder, write_atomically, FileError};
use crate::plot::{self, Marker, OrderLine, Series};
use clap::{Args, ValueEnum};
use shutter_model::analysis::spectrum::Window;
use shutter_model::analysis::waterfall::{self, WaterfallRun, WaterfallSettings, PAPER_SPEEDS_RAD_S};
use shutter_model::rotor::outputs::{CHANNELS, PLATE_CHANNELS};
use shutter_model::rotor::parameters::Parameters;
use shutter_model::rotor::reads::NominalSource;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Args)]
pub(super) struct WaterfallArgs {
    #[command(flatten)]
    parameters: ParameterArgs,
    /// Shaft speeds [rad/s], comma separated; default the paper's eight, 0.25 to 2.
    #[arg(long, value_delimiter = ',', value_name = "W,W,...", allow_hyphen_values = true)]
    speeds: Vec<f64>,
    /// What runs at each speed.
    #[arg(long, value_enum, default_value = "constant", value_name = "RUN")]
    run: RunChoice,
    /// Settling time dropped from each constant-speed run [s].
    #[arg(long, default_value_t = WaterfallSettings::default().settle_s, value_name = "T", allow_hyphen_values = true)]
    settle: f64,
    /// Record length analysed at each speed [s] (frequency resolution = 1/record).
    #[arg(long, default_value_t = WaterfallSettings::default().record_s, value_name = "T", allow_hyphen_values = true)]
    record: f64,
    /// Sample rate of the analysed record [Hz].
    #[arg(long, default_value_t = WaterfallSettings::default().sample_rate_hz, value_name = "HZ", allow_hyphen_values = true)]
    sample_rate: f64,
    /// Window; default Hann at constant speed, uniform (none) over strokes, whose records start and
    /// end at rest.
    #[arg(long, value_enum, ignore_case = true)]
    window: Option<WindowChoice>,
    /// Picture format.
    #[arg(long, value_enum, default_value = "png")]
    format: PictureFormat,
    /// Output folder: waterfall_<channel>.<format> and orders.csv.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum RunChoice {
    /// Constant speed, the settling time dropped (docs/model.md §9).
    Constant,
    /// One trapezoid stroke to that speed, impacts included, like the paper's measurements.
    Stroke,
}

/// Warnings for parameters set to a value the waterfall's runs do not read: `drive.speed`, which each
/// run replaces by its speed of `--speeds`, and what the run's profile leaves unread
/// (shutter-model's `rotor::reads`).
fn unread_warnings(p: &Parameters, run: WaterfallRun) -> Vec<String> {
    let (source, profile) = match run {
        WaterfallRun::Constant => (NominalSource::Constant, "--run constant"),
        WaterfallRun::Stroke => (NominalSource::Trapezoid, "--run stroke"),
    };
    let mut warnings = Vec::new();
    let default_speed = Parameters::default().drive.speed;
    if p.drive.speed != default_speed {
        warnings.push(format!(
            "warning: drive.speed = {} is not used: waterfall runs at each speed of --speeds (default the paper's eight); \
             give the speed there",
            super::decimal(p.drive.speed)
        ));
    }
    warnings.extend(super::unread_warnings(
        p,
        source,
        &format!("{profile} runs at constant speed and does not read it, only --run stroke does"),
    ));
    warnings
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum PictureFormat {
    Png,
    Svg,
}

impl PictureFormat {
    fn extension(self) -> &'static str {
        match self {
            Self::Png => "png",
            Self::Svg => "svg",
        }
    }
}

pub(super) fn run(a: WaterfallArgs) -> Result<()> {
    let p = a.parameters.load()?;
    let speeds = if a.speeds.is_empty() { PAPER_SPEEDS_RAD_S.to_vec() } else { a.speeds.clone() };
    let run = match a.run {
        RunChoice::Constant => WaterfallRun::Constant,
        RunChoice::Stroke => WaterfallRun::Stroke,
    };
    let window = a.window.map_or(run.default_window(), Window::from);
    let settings = WaterfallSettings { run, settle_s: a.settle, record_s: a.record, sample_rate_hz: a.sample_rate, window };
    // Before the long computation: bad settings, and an --out that cannot be a folder, are said
    // now, not after it.
    waterfall::check(&p, &speeds, &settings)?;
    for warning in unread_warnings(&p, run) {
        eprintln!("{warning}");
    }
    if a.out.exists() && !a.out.is_dir() {
        return Err(Error::Input(format!(
            "--out {}: is a file; waterfall writes a folder (waterfall_<channel>.{} pictures and orders.csv)",
            a.out.display(),
            a.format.extension()
        )));
    }
    let bar = if a.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(speeds.len() as u64).with_style(
            indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} speeds, {elapsed} elapsed, eta {eta}")
                .expect("valid progress template")
                .progress_chars("=> "),
        )
    };
    bar.set_message("waterfall");
    let started = Instant::now();
    let result = waterfall::compute(&p, &speeds, &settings, &|| bar.inc(1))?;
    bar.finish_and_clear();
    create_folder(&a.out)?;
    let earlier = WrittenPictures::read(&a.out);
    let orders: Vec<OrderLine> = result.orders.iter().map(|o| OrderLine { label: &o.label, hz_per_rad_s: o.hz_per_rad_s }).collect();
    let distinct = result.distinct_natural_frequencies_hz();
    let mode_labels: Vec<String> = distinct.iter().map(|f| format!("{f:.0} Hz")).collect();
    let naturals: Vec<Marker> = distinct.iter().zip(&mode_labels).map(|(f, l)| Marker { at: *f, label: l }).collect();
    let mut written = Vec::new();
    let mut skipped = Vec::new();
    for (ch, spec) in CHANNELS[..PLATE_CHANNELS].iter().enumerate() {
        // No colour map of round-off (its numbers are still in orders.csv).
        if result.is_round_off(ch) {
            skipped.push(spec.name);
            continue;
        }
        let path = a.out.join(format!("waterfall_{}.{}", spec.name, a.format.extension()));
        let title = match settings.run {
            WaterfallRun::Constant => format!(
                "Waterfall of {} at constant speeds ({} window, {} s records after {} s settling)",
                spec.name,
                window.label(),
                settings.record_s,
                settings.settle_s
            ),
            WaterfallRun::Stroke => format!(
                "Waterfall of {} over strokes (first {} s, {} window{})",
                spec.name,
                settings.record_s,
                window.label(),
                if window == Window::Uniform { ": rest to rest" } else { "" }
            ),
        };
        plot::plot_waterfall(
            &path,
            &title,
            &Series { name: spec.name, unit: display_unit(spec.unit), values: &[] },
            &result.speeds_rad_s,
            &result.frequency_hz,
            &result.amplitude[ch],
            &orders,
            &naturals,
        )?;
        written.push(path);
    }
    let header: Vec<&str> =
        ["speed_rad_s", "order", "frequency_hz", "periods"].into_iter().chain(CHANNELS[..PLATE_CHANNELS].iter().map(|c| c.name)).collect();
    let rows = result.order_amplitudes.iter().cloned().map(|r| {
        let mut row = vec![format!("{}", r.speed_rad_s), r.order, format!("{}", r.frequency_hz), format!("{}", r.periods)];
        row.extend(r.amplitude.iter().map(|v| format!("{v}")));
        row
    });
    let orders_path = a.out.join("orders.csv");
    write_table(&orders_path, &header, rows)?;
    let removed = earlier.remove_all_but(&a.out, &written)?;
    WrittenPictures::of(&written).write(&a.out)?;
    report!(
        "waterfall over {} speeds in {:.1} s; wrote {} pictures and {} in {}{}{}",
        speeds.len(),
        started.elapsed().as_secs_f64(),
        written.len(),
        orders_path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default(),
        a.out.display(),
        if skipped.is_empty() {
            String::new()
        } else {
            format!("; no picture of {} (zero or at round-off at every speed)", skipped.join(", "))
        },
        if removed.is_empty() { String::new() } else { format!("; removed the earlier run's {}", removed.join(", ")) }
    );
    Ok(())
}

/// The pictures a waterfall wrote into its folder, kept there as a list so that a re-run can take
/// away the ones it no longer draws (a channel now at round-off, another format) and nothing else:
/// a file the command did not write is never removed.
struct WrittenPictures {
    names: Vec<String>,
}

impl WrittenPictures {
    const FILE: &'static str = ".waterfall-pictures";

    fn of(paths: &[PathBuf]) -> Self {
        Self { names: paths.iter().filter_map(|p| p.file_name()).map(|n| n.to_string_lossy().into_owned()).collect() }
    }

    /// The list an earlier run left; none if there is none.
    fn read(dir: &Path) -> Self {
        let text = std::fs::read_to_string(dir.join(Self::FILE)).unwrap_or_default();
        // Only plain names of waterfall pictures: a list edited to name other files removes nothing else.
        let names = text.lines().filter(|n| n.starts_with("waterfall_") && !n.contains(['/', '\\'])).map(str::to_string).collect();
        Self { names }
    }

    fn write(&self, dir: &Path) -> Result<()> {
        let mut text = self.names.join("\n");
        text.push('\n');
        Ok(write_atomically(&dir.join(Self::FILE), text.as_bytes())?)
    }

    /// Removes the listed pictures that are not among `kept`; returns their names.
    fn remove_all_but(&self, dir: &Path, kept: &[PathBuf]) -> Result<Vec<String>> {
        let kept = Self::of(kept);
        let mut removed = Vec::new();
        for name in self.names.iter().filter(|n| !kept.names.contains(n)) {
            let path = dir.join(name);
            match std::fs::remove_file(&path) {
                Ok(()) => removed.push(name.clone()),
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(FileError::new(&path, e).into()),
            }
        }
        Ok(removed)
    }
}
