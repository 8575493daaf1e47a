//! The `shutter-fmu` command line: simulate, modes, spectrum, waterfall, params.
//!
//! Every output file is written atomically; any bad input stops the command with one line naming the
//! problem and a non-zero exit status.

use shutter_model::rotor::drive::SpeedProfile;
use crate::error::{Error, Result};
use crate::io::write_atomically;
use shutter_model::analysis::modes::{self, ModalAnalysis};
use shutter_model::rotor::outputs::{channel_index, CHANNELS, PLATE_CHANNELS};
use shutter_model::rotor::parameters::{Parameters, PARAMETER_TABLE};
use crate::plot::{self, Marker, OrderLine, PlotError, Series};
use shutter_model::rotor::simulation::{Simulation, TimeSeries};
use shutter_model::analysis::spectrum::{amplitude_spectrum, welch_psd, CharacteristicFrequencies, Window};
use shutter_model::analysis::waterfall::{self, WaterfallSettings, PAPER_SPEEDS_RAD_S};
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Parser)]
#[command(name = "shutter-fmu", version, about = "Micro-vibration of the CSST survey-camera shutter: simulate, modes, spectra, waterfalls")]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Simulate a speed profile and write the plate loads and shaft motion as CSV (and a plot).
    Simulate(SimulateArgs),
    /// Linearised natural frequencies, damping ratios and mode shapes at the preload state.
    Modes(ModesArgs),
    /// Amplitude spectrum (or Welch PSD) of channels of a simulate CSV.
    Spectrum(SpectrumArgs),
    /// Waterfall over shaft speed: constant-speed runs, spectra, colour maps with order lines.
    Waterfall(WaterfallArgs),
    /// List every parameter: name, unit, default, allowed range, meaning.
    Params(ParamsArgs),
    /// Zip the FMU binary with its generated modelDescription.xml and documentation into a .fmu.
    Package(PackageArgs),
    /// Plot time histories from a CSV with a time column (simulate's, or an FMU run's).
    Plot(PlotArgs),
    /// The shutter stroke driving the telescope pointing model, without FMI (the chain's reference).
    Chain(ChainArgs),
}

#[derive(Debug, Args)]
struct ChainArgs {
    #[command(flatten)]
    parameters: ParameterArgs,
    /// Output sample interval [s].
    #[arg(long, default_value_t = 1e-3, value_name = "DT", allow_hyphen_values = true)]
    dt: f64,
    /// Coupling step inside each output interval [s] (loads are straight lines between these).
    #[arg(long, default_value_t = 1e-5, value_name = "DT", allow_hyphen_values = true)]
    inner_dt: f64,
    /// Simulated time [s]; default the end of the exposure window.
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    duration: Option<f64>,
    /// CSV output: time, the six loads, LOS, jitter and PSF figures.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

#[derive(Debug, Args)]
struct PlotArgs {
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

#[derive(Debug, Args)]
struct PackageArgs {
    /// Output folder for ShutterMicrovibration.fmu.
    #[arg(long, default_value = "target/fmu", value_name = "DIR")]
    out: PathBuf,
    /// The shared library for this machine; default the libfmu_models built next to this executable.
    #[arg(long, value_name = "FILE")]
    binary: Option<PathBuf>,
    /// Add a library built elsewhere, e.g. --add-binary win64=fmu_models.dll (repeatable).
    #[arg(long = "add-binary", value_name = "PLATFORM=FILE")]
    add_binary: Vec<String>,
    /// Package only the host's library (and --add-binary ones), not the cross builds found in target/.
    #[arg(long)]
    host_only: bool,
    /// Also write TelescopePointing.fmu and the chain's system descriptions: ShutterPointing.ssp
    /// (SSP 1.0, both FMUs inside) and OspSystemStructure.xml (libcosim, beside the FMUs).
    #[arg(long)]
    chain: bool,
}

/// Where parameters come from: defaults (docs/model.md §10), a file, then `--set` assignments.
#[derive(Debug, Args)]
struct ParameterArgs {
    /// Parameter file (.toml or .json) with sections like [bearing] preload = 50.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Override one parameter, e.g. --set bearing.preload=80 (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    assignments: Vec<String>,
}

impl ParameterArgs {
    fn load(&self) -> Result<Parameters> {
        let mut p = match &self.config {
            Some(path) => Parameters::from_file(path)?,
            None => Parameters::default(),
        };
        for a in &self.assignments {
            p.apply_assignment(a)?;
        }
        p.validate()?;
        Ok(p)
    }
}

#[derive(Debug, Args)]
struct SimulateArgs {
    #[command(flatten)]
    parameters: ParameterArgs,
    /// Speed profile: trapezoid (drive.* parameters), constant (ω = drive.speed from t = 0), or
    /// table:FILE (CSV of time [s], speed [rad/s], linearly interpolated).
    #[arg(long, default_value = "trapezoid", value_name = "PROFILE")]
    profile: String,
    /// Set speed [rad/s] (same as --set drive.speed=W).
    #[arg(long, value_name = "W", allow_hyphen_values = true)]
    speed: Option<f64>,
    /// Simulated time [s]; default: the stroke plus 0.3 s, or 2 s at constant speed.
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    duration: Option<f64>,
    /// Output sample interval [s].
    #[arg(long, default_value_t = 1e-4, value_name = "DT", allow_hyphen_values = true)]
    dt: f64,
    /// CSV output: time,Fx,Fy,Fz,Mx,My,Mz, then the shaft and bearing channels (SI units).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Picture of the six plate channels (.png or .svg).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

#[derive(Debug, Args)]
struct ModesArgs {
    #[command(flatten)]
    parameters: ParameterArgs,
    /// Shaft angle α at which the rotating tilt inertia is taken [rad]; default initial.angle.
    #[arg(long, value_name = "RAD", allow_hyphen_values = true)]
    angle: Option<f64>,
    /// Shaft speed for the gyroscopic term [rad/s].
    #[arg(long, default_value_t = 0.0, value_name = "W", allow_hyphen_values = true)]
    speed: f64,
    /// Print JSON (modes and derived bearing values) instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Args)]
struct SpectrumArgs {
    #[command(flatten)]
    parameters: ParameterArgs,
    /// CSV written by `simulate`.
    #[arg(long = "in", value_name = "FILE")]
    input: PathBuf,
    /// Channels to analyse (comma separated); default the six plate channels.
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    channels: Vec<String>,
    /// Analyse from this time on [s] (drop the start transient).
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    from: Option<f64>,
    /// Analyse up to this time [s].
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    to: Option<f64>,
    /// Window: hann or flat-top (flat-top reads amplitudes of off-bin tones correctly).
    #[arg(long, default_value = "hann")]
    window: String,
    /// Welch power spectral density with segments of this many samples instead of an amplitude spectrum.
    #[arg(long, value_name = "SAMPLES")]
    psd: Option<usize>,
    /// Shaft speed for the order markers [rad/s]; default the mean of shaft.speed in the window.
    #[arg(long, value_name = "W", allow_hyphen_values = true)]
    speed: Option<f64>,
    /// CSV output: frequency_hz, then one column per channel.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Picture (.png or .svg).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

#[derive(Debug, Args)]
struct WaterfallArgs {
    #[command(flatten)]
    parameters: ParameterArgs,
    /// Shaft speeds [rad/s], comma separated; default the paper's eight, 0.25 to 2.
    #[arg(long, value_delimiter = ',', value_name = "W,W,...", allow_hyphen_values = true)]
    speeds: Vec<f64>,
    /// What runs at each speed: constant (docs/model.md §9, settling dropped) or stroke (one trapezoid
    /// stroke to that speed, impacts included, like the paper's measurements).
    #[arg(long, default_value = "constant", value_name = "RUN")]
    run: String,
    /// Settling time dropped from each constant-speed run [s].
    #[arg(long, default_value_t = WaterfallSettings::default().settle_s, value_name = "T", allow_hyphen_values = true)]
    settle: f64,
    /// Record length analysed at each speed [s] (frequency resolution = 1/record).
    #[arg(long, default_value_t = WaterfallSettings::default().record_s, value_name = "T", allow_hyphen_values = true)]
    record: f64,
    /// Sample rate of the analysed record [Hz].
    #[arg(long, default_value_t = WaterfallSettings::default().sample_rate_hz, value_name = "HZ", allow_hyphen_values = true)]
    sample_rate: f64,
    /// Window: hann or flat-top.
    #[arg(long, default_value = "hann")]
    window: String,
    /// Picture format: png or svg.
    #[arg(long, default_value = "png")]
    format: String,
    /// Output folder: waterfall_<channel>.<format> and orders.csv.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

#[derive(Debug, Args)]
struct ParamsArgs {
    /// Print a Markdown table instead of plain text.
    #[arg(long)]
    markdown: bool,
}

/// Runs the command line; the caller prints the error and exits non-zero.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Simulate(a) => simulate(a),
        Command::Modes(a) => print_modes(a),
        Command::Spectrum(a) => spectrum(a),
        Command::Waterfall(a) => run_waterfall(a),
        Command::Package(a) => package(a),
        Command::Plot(a) => plot_csv(a),
        Command::Chain(a) => run_chain(a),
        Command::Params(a) => {
            print!("{}", parameter_listing(a.markdown));
            Ok(())
        }
    }
}

fn input_error(message: String) -> Error {
    Error::Input(message)
}

/// Checks before anything is computed or written that a picture path names a supported format (the
/// plotters pick it from the extension), so a run never writes its CSV and then fails on the picture.
fn check_picture_path(path: &Path) -> Result<()> {
    let extension = path.extension().map(|e| e.to_string_lossy().to_string()).unwrap_or_default();
    match extension.to_ascii_lowercase().as_str() {
        "png" | "svg" => Ok(()),
        _ => Err(PlotError::UnsupportedExtension { path: path.to_path_buf(), extension }.into()),
    }
}

fn check_positive(name: &str, value: f64, max: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 && value <= max {
        Ok(())
    } else {
        Err(input_error(format!("{name} = {value} is out of range: allowed 0 < value ≤ {max}")))
    }
}

/// Builds the speed profile named on the command line.
pub fn parse_profile(text: &str, p: &Parameters) -> Result<SpeedProfile> {
    match text {
        "trapezoid" => Ok(SpeedProfile::trapezoid(&p.drive)),
        "constant" => Ok(SpeedProfile::Constant { speed_rad_s: p.drive.speed }),
        _ => match text.strip_prefix("table:") {
            Some(file) => Ok(read_speed_table(Path::new(file))?),
            None => Err(input_error(format!(
                "--profile {text}: unknown profile; allowed trapezoid, constant, table:FILE"
            ))),
        },
    }
}

fn read_speed_table(path: &Path) -> Result<SpeedProfile> {
    let text = std::fs::read_to_string(path).map_err(|e| crate::io::FileError::new(path, e))?;
    let mut points = Vec::new();
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    for (i, record) in reader.records().enumerate() {
        let record = record.map_err(|e| input_error(format!("{}: {e}", path.display())))?;
        let cell = |k: usize| record.get(k).and_then(|s| s.parse::<f64>().ok());
        match (cell(0), cell(1), record.len()) {
            (Some(t), Some(w), 2) => points.push((t, w)),
            // A header line (time,speed) is allowed as the first row.
            _ if i == 0 && points.is_empty() => {}
            _ => {
                return Err(input_error(format!(
                    "{}: row {}: expected two numbers 'time_s,speed_rad_s', found '{}'",
                    path.display(),
                    i + 1,
                    record.iter().collect::<Vec<_>>().join(",")
                )))
            }
        }
    }
    SpeedProfile::table(points).map_err(|e| input_error(format!("{}: {e}", path.display())))
}

fn simulate(a: SimulateArgs) -> Result<()> {
    if let Some(plot_path) = &a.plot {
        check_picture_path(plot_path)?;
    }
    let mut p = a.parameters.load()?;
    if let Some(w) = a.speed {
        p.set("drive.speed", w)?;
    }
    let profile = parse_profile(&a.profile, &p)?;
    let duration = match a.duration {
        Some(d) => d,
        None => profile.end_time().map(|t| t + 0.3).unwrap_or(2.0),
    };
    check_positive("--duration", duration, 1e5)?;
    check_positive("--dt", a.dt, duration)?;
    if duration / a.dt > 5e7 {
        return Err(input_error(format!(
            "--duration {duration} / --dt {} = {:.0} samples is too many: allowed ≤ 5e7",
            a.dt,
            duration / a.dt
        )));
    }
    let corners = profile.corners();
    let started = Instant::now();
    let mut sim = Simulation::new(&p, profile)?;
    let series = sim.run_sampled(duration, a.dt)?;
    let wall = started.elapsed().as_secs_f64();
    write_time_series_csv(&a.out, &series)?;
    if let Some(plot_path) = &a.plot {
        // Label only where the stroke starts and where it starts to stop: the ramps are too short
        // for four readable labels.
        let labels: Vec<&str> = match corners.len() {
            4 => vec!["start", "", "stop", ""],
            n => vec![""; n],
        };
        let markers: Vec<Marker> = corners
            .iter()
            .zip(labels)
            .filter(|(t, _)| **t >= 0.0 && **t <= duration)
            .map(|(t, l)| Marker { at: *t, label: l })
            .collect();
        plot_plate_channels(plot_path, &format!("Plate loads, {} profile, ω_set = {} rad/s", a.profile, p.drive.speed), &series, &markers)?;
    }
    let peak = |range: std::ops::Range<usize>| {
        series.samples.iter().map(|s| {
            let v = s.to_array();
            range.clone().map(|i| v[i] * v[i]).sum::<f64>().sqrt()
        }).fold(0.0, f64::max)
    };
    let min_deflection = series.samples.iter().map(|s| s.min_deflection_m).fold(f64::INFINITY, f64::min);
    println!(
        "simulated {duration} s ({} samples) in {wall:.3} s wall ({:.0}× real time); peak |F| = {:.4e} N, \
         peak |(My, Mz)| = {:.4e} N·m, smallest ball deflection {:.3e} m; wrote {}",
        series.time_s.len(),
        duration / wall.max(1e-9),
        peak(0..3),
        peak(4..6),
        min_deflection,
        a.out.display()
    );
    Ok(())
}

fn plot_plate_channels(path: &Path, title: &str, series: &TimeSeries, markers: &[Marker]) -> Result<()> {
    let columns: Vec<Vec<f64>> = (0..PLATE_CHANNELS).map(|i| series.channel(i)).collect();
    let plotted: Vec<Series> = (0..PLATE_CHANNELS)
        .map(|i| Series { name: CHANNELS[i].name, unit: display_unit(CHANNELS[i].unit), values: &columns[i] })
        .collect();
    plot::plot_time_histories(path, title, &series.time_s, &plotted, markers)?;
    Ok(())
}

/// FMI-style unit strings ("N.m") as a person writes them ("N·m").
fn display_unit(unit: &'static str) -> &'static str {
    match unit {
        "N.m" => "N·m",
        other => other,
    }
}

/// Writes a time series as CSV: `time`, then every channel, full f64 precision.
pub fn write_time_series_csv(path: &Path, series: &TimeSeries) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["time"];
    header.extend(CHANNELS.iter().map(|c| c.name));
    w.write_record(&header).map_err(|e| input_error(e.to_string()))?;
    for (t, s) in series.time_s.iter().zip(&series.samples) {
        let mut row = vec![*t];
        row.extend(s.to_array());
        w.serialize(row).map_err(|e| input_error(e.to_string()))?;
    }
    let bytes = w.into_inner().map_err(|e| input_error(e.to_string()))?;
    write_atomically(path, &bytes)?;
    Ok(())
}

fn print_modes(a: ModesArgs) -> Result<()> {
    let p = a.parameters.load()?;
    let analysis = modes::analyse(&p, a.angle.unwrap_or(p.initial.angle), a.speed)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&analysis).map_err(|e| input_error(e.to_string()))?);
    } else {
        print!("{}", modes_table(&analysis));
    }
    Ok(())
}

fn modes_table(a: &ModalAnalysis) -> String {
    let d = &a.derived;
    let mut s = String::new();
    s += &format!(
        "Hertz constants: inner {:.4e}, outer {:.4e}, ball K_b {:.4e} N/m^1.5\n",
        d.hertz.inner, d.hertz.outer, d.hertz.ball
    );
    s += &format!(
        "preload ball load Q0 {:.4} N, deflection δ0 {:.4e} m, ball stiffness k_b {:.4e} N/m, cage ratio κ_c {:.5}\n",
        d.ball_preload_n, d.preload_deflection_m, d.ball_stiffness_n_per_m, d.cage_ratio
    );
    s += &format!(
        "pair stiffness: axial {:.4e} N/m, radial {:.4e} N/m, tilt {:.4e} N·m/rad\n\n",
        d.pair_axial_stiffness_n_per_m, d.pair_radial_stiffness_n_per_m, d.pair_tilt_stiffness_nm_per_rad
    );
    s += "mode  frequency [Hz]  damping ratio  kind           shape [x, y, z, θy, θz]\n";
    for (i, m) in a.modes.iter().enumerate() {
        let shape: Vec<String> = m.shape.iter().map(|v| format!("{v:+.3}")).collect();
        s += &format!("{:>4}  {:>14.3}  {:>13.4}  {:<13}  [{}]\n", i + 1, m.frequency_hz, m.damping_ratio, m.kind, shape.join(", "));
    }
    s
}

/// A CSV written by `simulate`, read back: the time column and named channels.
struct CsvTable {
    headers: Vec<String>,
    columns: Vec<Vec<f64>>,
}

fn read_csv_table(path: &Path) -> Result<CsvTable> {
    let text = std::fs::read_to_string(path).map_err(|e| crate::io::FileError::new(path, e))?;
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let headers: Vec<String> = reader
        .headers()
        .map_err(|e| input_error(format!("{}: {e}", path.display())))?
        .iter()
        .map(|h| h.trim().to_string())
        .collect();
    if headers.first().map(String::as_str) != Some("time") {
        return Err(input_error(format!("{}: the first column must be 'time' (a CSV written by simulate)", path.display())));
    }
    let mut columns = vec![Vec::new(); headers.len()];
    for (row, record) in reader.records().enumerate() {
        let record = record.map_err(|e| input_error(format!("{}: {e}", path.display())))?;
        for (k, cell) in record.iter().enumerate() {
            let v: f64 = cell.trim().parse().map_err(|_| {
                input_error(format!("{}: row {}, column '{}': '{cell}' is not a number", path.display(), row + 2, headers[k]))
            })?;
            columns[k].push(v);
        }
    }
    Ok(CsvTable { headers, columns })
}

fn spectrum(a: SpectrumArgs) -> Result<()> {
    if let Some(plot_path) = &a.plot {
        check_picture_path(plot_path)?;
    }
    let p = a.parameters.load()?;
    let window: Window = a.window.parse()?;
    let table = read_csv_table(&a.input)?;
    let time = &table.columns[0];
    if time.len() < 2 {
        return Err(input_error(format!("{}: needs at least two rows", a.input.display())));
    }
    let dt = (time[time.len() - 1] - time[0]) / (time.len() - 1) as f64;
    let uniform = time.windows(2).all(|w| ((w[1] - w[0]) - dt).abs() <= 1e-6 * dt);
    if !(dt > 0.0) || !uniform {
        return Err(input_error(format!("{}: the time column must be uniformly spaced and increasing", a.input.display())));
    }
    let from = a.from.unwrap_or(time[0]);
    let to = a.to.unwrap_or(time[time.len() - 1]);
    let selected: Vec<usize> = (0..time.len()).filter(|&i| time[i] >= from && time[i] <= to).collect();
    let (first, last) = match (selected.first(), selected.last()) {
        (Some(f), Some(l)) => (*f, *l + 1),
        _ => return Err(input_error(format!("--from {from} --to {to}: no samples in that window of {}", a.input.display()))),
    };
    let names: Vec<String> = if a.channels.is_empty() {
        CHANNELS[..PLATE_CHANNELS].iter().map(|c| c.name.to_string()).collect()
    } else {
        a.channels.clone()
    };
    let column_of = |name: &str| {
        table.headers.iter().position(|h| h == name).ok_or_else(|| {
            input_error(format!("--channels: no column '{name}' in {}; it has {}", a.input.display(), table.headers[1..].join(", ")))
        })
    };
    let fs = 1.0 / dt;
    let mut frequency = Vec::new();
    let mut values = Vec::new();
    let mut resolution = 0.0;
    for name in &names {
        let signal = &table.columns[column_of(name)?][first..last];
        match a.psd {
            Some(segment) => {
                let psd = welch_psd(signal, fs, segment, window)?;
                resolution = fs / segment as f64;
                frequency = psd.frequency_hz;
                values.push(psd.psd);
            }
            None => {
                let s = amplitude_spectrum(signal, fs, window)?;
                resolution = s.resolution_hz;
                frequency = s.frequency_hz;
                values.push(s.amplitude);
            }
        }
    }
    let speed = match a.speed {
        Some(w) => w,
        None => match table.headers.iter().position(|h| h == "shaft.speed") {
            Some(k) => table.columns[k][first..last].iter().sum::<f64>() / (last - first) as f64,
            None => p.drive.speed,
        },
    };
    if let Some(out) = &a.out {
        let mut w = csv::Writer::from_writer(Vec::new());
        let mut header = vec!["frequency_hz".to_string()];
        header.extend(names.iter().cloned());
        w.write_record(&header).map_err(|e| input_error(e.to_string()))?;
        for (k, f) in frequency.iter().enumerate() {
            let mut row = vec![*f];
            row.extend(values.iter().map(|v| v[k]));
            w.serialize(row).map_err(|e| input_error(e.to_string()))?;
        }
        write_atomically(out, &w.into_inner().map_err(|e| input_error(e.to_string()))?)?;
    }
    if let Some(plot_path) = &a.plot {
        let units: Vec<String> = names
            .iter()
            .map(|n| {
                let unit = channel_index(n).map(|i| display_unit(CHANNELS[i].unit)).unwrap_or("");
                if a.psd.is_some() { format!("{unit}²/Hz") } else { unit.to_string() }
            })
            .collect();
        let series: Vec<Series> =
            names.iter().zip(&units).zip(&values).map(|((n, u), v)| Series { name: n, unit: u, values: v }).collect();
        let (labels, ats) = frequency_markers(&p, speed)?;
        let markers: Vec<Marker> = ats.iter().zip(&labels).map(|(f, l)| Marker { at: *f, label: l }).collect();
        let subtitle = match a.psd {
            Some(n) => format!("{} window, Welch PSD (single-sided, 50 % overlap, {n}-sample segments), Δf = {} Hz", window.label(), short(resolution)),
            None => format!("{} window, single-sided amplitude (peak) spectrum, mean removed, Δf = {} Hz", window.label(), short(resolution)),
        };
        let title = format!("Spectrum of {} from {from:.3} s to {to:.3} s at ω ≈ {speed:.3} rad/s", a.input.display());
        plot::plot_spectra(plot_path, &title, &subtitle, &frequency, &series, &markers)?;
    }
    println!(
        "{} channel(s), {} samples from {from} s to {to} s, Δf = {resolution:.4e} Hz{}",
        names.len(),
        last - first,
        a.out.as_ref().map(|o| format!("; wrote {}", o.display())).unwrap_or_default()
    );
    Ok(())
}

/// A number for a caption: 4 significant digits, plain where that reads well.
fn short(v: f64) -> String {
    if (1e-3..1e4).contains(&v.abs()) {
        format!("{}", (v * 1e4).round() / 1e4)
    } else {
        format!("{v:.3e}")
    }
}

/// Characteristic and natural frequencies as labelled markers.
fn frequency_markers(p: &Parameters, speed: f64) -> Result<(Vec<String>, Vec<f64>)> {
    let b = &p.bearing;
    let cf = CharacteristicFrequencies::new(
        speed.abs(),
        shutter_model::rotor::bearing::cage_ratio(b),
        b.balls,
        b.ball_diameter / b.pitch_diameter * b.contact_angle.cos(),
        p.drive.ripple_order,
    );
    let mut labels = vec!["1× shaft".to_string(), "cage".to_string(), "BPFO".to_string(), "BPFI".to_string()];
    let mut ats = vec![cf.shaft_hz, cf.cage_hz, cf.ball_pass_outer_hz, cf.ball_pass_inner_hz];
    if p.drive.ripple_amplitude > 0.0 {
        labels.push("ripple".into());
        ats.push(cf.ripple_hz);
    }
    for m in modes::analyse(p, p.initial.angle, 0.0)?.modes {
        labels.push(format!("{:.0} Hz {}", m.frequency_hz, m.kind.split(' ').next().unwrap_or("")));
        ats.push(m.frequency_hz);
    }
    Ok((labels, ats))
}

fn run_waterfall(a: WaterfallArgs) -> Result<()> {
    let p = a.parameters.load()?;
    let window: Window = a.window.parse()?;
    let extension = match a.format.as_str() {
        "png" | "svg" => a.format.clone(),
        other => return Err(input_error(format!("--format {other}: allowed png or svg"))),
    };
    let speeds = if a.speeds.is_empty() { PAPER_SPEEDS_RAD_S.to_vec() } else { a.speeds.clone() };
    let run = match a.run.as_str() {
        "constant" => waterfall::WaterfallRun::Constant,
        "stroke" => waterfall::WaterfallRun::Stroke,
        other => return Err(input_error(format!("--run {other}: allowed constant or stroke"))),
    };
    let settings = WaterfallSettings { run, settle_s: a.settle, record_s: a.record, sample_rate_hz: a.sample_rate, window };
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
    std::fs::create_dir_all(&a.out).map_err(|e| crate::io::FileError::new(&a.out, e))?;
    let orders: Vec<OrderLine> =
        result.orders.iter().map(|o| OrderLine { label: &o.label, hz_per_rad_s: o.hz_per_rad_s }).collect();
    // Degenerate modes (the two radial ones) get one line.
    let mut distinct: Vec<f64> = Vec::new();
    for f in &result.natural_frequencies_hz {
        if !distinct.iter().any(|d| (d - f).abs() <= 1e-6 * f.abs()) {
            distinct.push(*f);
        }
    }
    let mode_labels: Vec<String> = distinct.iter().map(|f| format!("{f:.0} Hz")).collect();
    let naturals: Vec<Marker> = distinct.iter().zip(&mode_labels).map(|(f, l)| Marker { at: *f, label: l }).collect();
    // A channel that is zero, or at round-off beside its siblings (Fx next to Fy and Fz, Mx next to My
    // and Mz), has nothing to show: Mx = −I_p ω̇ vanishes at constant speed without ripple, and Fx of a
    // symmetric pair is ~1e-15 N. A colour map of round-off would mislead, so no picture is drawn;
    // decided before any picture is written, and the numbers are still in orders.csv.
    let peak: Vec<f64> = (0..PLATE_CHANNELS)
        .map(|ch| {
            result.amplitude[ch]
                .iter()
                .flat_map(|row| row.iter().zip(&result.frequency_hz).filter(|(_, f)| **f > 0.0).map(|(a, _)| *a))
                .fold(0.0, f64::max)
        })
        .collect();
    let identically_zero: Vec<bool> = (0..PLATE_CHANNELS)
        .map(|ch| {
            let siblings = if ch < 3 { 0..3 } else { 3..6 };
            let largest = siblings.map(|k| peak[k]).fold(0.0, f64::max);
            peak[ch] == 0.0 || peak[ch] < 1e-9 * largest
        })
        .collect();
    let mut written = Vec::new();
    let mut skipped = Vec::new();
    for (ch, spec) in CHANNELS[..PLATE_CHANNELS].iter().enumerate() {
        if identically_zero[ch] {
            skipped.push(spec.name);
            continue;
        }
        let path = a.out.join(format!("waterfall_{}.{extension}", spec.name));
        let title = match settings.run {
            waterfall::WaterfallRun::Constant => format!(
                "Waterfall of {} at constant speeds ({} window, {} s records after {} s settling)",
                spec.name,
                window.label(),
                settings.record_s,
                settings.settle_s
            ),
            waterfall::WaterfallRun::Stroke => format!(
                "Waterfall of {} over trapezoid strokes ({} window, first {} s of each stroke)",
                spec.name,
                window.label(),
                settings.record_s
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
    // The amplitudes along each order line, per speed and channel: the waterfall's numbers.
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["speed_rad_s", "order", "frequency_hz", "Fx", "Fy", "Fz", "Mx", "My", "Mz"])
        .map_err(|e| input_error(e.to_string()))?;
    for (i, speed) in result.speeds_rad_s.iter().enumerate() {
        for order in &result.orders {
            let f = order.hz_per_rad_s * speed.abs();
            let k = nearest_bin(&result.frequency_hz, f);
            let mut row = vec![format!("{speed}"), order.label.clone(), format!("{}", result.frequency_hz[k])];
            row.extend((0..PLATE_CHANNELS).map(|ch| format!("{}", result.amplitude[ch][i][k])));
            w.write_record(&row).map_err(|e| input_error(e.to_string()))?;
        }
    }
    let orders_path = a.out.join("orders.csv");
    write_atomically(&orders_path, &w.into_inner().map_err(|e| input_error(e.to_string()))?)?;
    println!(
        "waterfall over {} speeds in {:.1} s; wrote {} pictures and {} in {}{}",
        speeds.len(),
        started.elapsed().as_secs_f64(),
        written.len(),
        orders_path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default(),
        a.out.display(),
        if skipped.is_empty() {
            String::new()
        } else {
            format!("; no picture of {} (zero or at round-off at every speed)", skipped.join(", "))
        }
    );
    Ok(())
}

fn nearest_bin(frequency: &[f64], f: f64) -> usize {
    let df = if frequency.len() > 1 { frequency[1] - frequency[0] } else { 1.0 };
    ((f / df).round() as usize).min(frequency.len().saturating_sub(1))
}

/// The parameter table with defaults, as plain text or Markdown.
pub fn parameter_listing(markdown: bool) -> String {
    let defaults = Parameters::default();
    let mut s = String::new();
    if markdown {
        s += "| name | unit | default | allowed | meaning |\n|---|---|---|---|---|\n";
    }
    for spec in PARAMETER_TABLE {
        let default = spec.format((spec.get)(&defaults));
        if markdown {
            s += &format!("| `{}` | {} | {} | {} | {} |\n", spec.name, spec.unit, default, spec.allowed(), spec.description);
        } else {
            s += &format!("{:<26} {:<10} {:<14} {:<28} {}\n", spec.name, spec.unit, default, spec.allowed(), spec.description);
        }
    }
    s
}

fn package(a: PackageArgs) -> Result<()> {
    let mut binaries: Vec<(String, PathBuf)> = Vec::new();
    let host = crate::export::fmu::host_platform();
    let library = a.binary.clone().or_else(crate::export::fmu::default_library_path);
    match (host, &library) {
        (Some(platform), Some(path)) if path.exists() || a.binary.is_some() => binaries.push((platform.to_string(), path.clone())),
        (Some(_), Some(path)) if a.add_binary.is_empty() => {
            return Err(input_error(format!(
                "{} not found: build it first with `cargo build --release --workspace`, or pass --binary FILE",
                path.display()
            )))
        }
        _ => {}
    }
    let mut added: Vec<(String, PathBuf)> = Vec::new();
    for spec in &a.add_binary {
        let (platform, file) = spec
            .split_once('=')
            .ok_or_else(|| input_error(format!("--add-binary {spec}: expected PLATFORM=FILE, e.g. win64=fmu_models.dll")))?;
        added.push((platform.to_string(), PathBuf::from(file)));
    }
    // Libraries cross-built beside the host's (scripts/cross-win64.sh), unless given explicitly.
    if let (Some(host_library), false) = (&library, a.host_only) {
        for (platform, path) in crate::export::fmu::cross_built_libraries(host_library) {
            if added.iter().any(|(p, _)| *p == platform) {
                continue;
            }
            if let (Ok(cross), Ok(own)) = (modified(&path), modified(host_library)) {
                if cross < own {
                    eprintln!(
                        "warning: {} is older than {}: if the model changed since, rebuild it with scripts/cross-win64.sh",
                        path.display(),
                        host_library.display()
                    );
                }
            }
            println!("{platform}: {}", path.display());
            binaries.push((platform, path));
        }
    }
    binaries.extend(added);
    let platforms: Vec<&str> = binaries.iter().map(|(p, _)| p.as_str()).collect();
    let mut infos = vec![shutter_fmi::shutter::model_info()];
    if a.chain {
        infos.push(shutter_fmi::pointing::model_info());
    }
    let mut archives = Vec::new();
    for info in &infos {
        let bytes = crate::export::fmu::fmu_archive(info, &binaries)?;
        let path = a.out.join(format!("{}.fmu", info.model_identifier));
        write_atomically(&path, &bytes)?;
        println!("wrote {} ({} {}, GUID {}, platforms {})", path.display(), info.model_identifier, info.version, info.guid(), platforms.join(", "));
        archives.push((format!("{}.fmu", info.model_identifier), bytes));
    }
    if a.chain {
        use crate::export::cosim::{osp_xml, ssd_xml, ssp_archive, Component, Connection, Experiment};
        let components = [Component { name: "shutter", info: infos[0] }, Component { name: "pointing", info: infos[1] }];
        let connections: Vec<Connection> = shutter_model::pointing::LOAD_NAMES
            .iter()
            .map(|n| Connection { from: ("shutter".into(), n.to_string()), to: ("pointing".into(), n.to_string()) })
            .collect();
        let d = infos[1].default_experiment.expect("the pointing model declares its experiment");
        let experiment = Experiment { start_s: d.start_time, stop_s: d.stop_time, step_s: d.step_size };
        let ssd = ssd_xml("ShutterPointing", &components, &connections, experiment)?;
        let ssp = a.out.join("ShutterPointing.ssp");
        write_atomically(&ssp, &ssp_archive(&ssd, &archives)?)?;
        let osp = a.out.join("OspSystemStructure.xml");
        write_atomically(&osp, osp_xml(&components, &connections, experiment)?.as_bytes())?;
        println!("wrote {} and {} (shutter.Fx … Mz → pointing.Fx … Mz)", ssp.display(), osp.display());
    }
    Ok(())
}

fn modified(path: &std::path::Path) -> std::io::Result<std::time::SystemTime> {
    std::fs::metadata(path)?.modified()
}

fn plot_csv(a: PlotArgs) -> Result<()> {
    check_picture_path(&a.out)?;
    let table = read_csv_table(&a.input)?;
    let names: Vec<String> = if a.channels.is_empty() {
        CHANNELS[..PLATE_CHANNELS].iter().map(|c| c.name.to_string()).collect()
    } else {
        a.channels.clone()
    };
    let mut columns = Vec::new();
    for name in &names {
        let k = table.headers.iter().position(|h| h == name).ok_or_else(|| {
            input_error(format!("--channels: no column '{name}' in {}; it has {}", a.input.display(), table.headers[1..].join(", ")))
        })?;
        columns.push(&table.columns[k]);
    }
    let series: Vec<Series> = names
        .iter()
        .zip(&columns)
        .map(|(n, v)| Series { name: n, unit: channel_index(n).map(|i| display_unit(CHANNELS[i].unit)).unwrap_or(""), values: v })
        .collect();
    let title = a.title.clone().unwrap_or_else(|| format!("{}", a.input.display()));
    plot::plot_time_histories(&a.out, &title, &table.columns[0], &series, &[])?;
    println!("wrote {} ({} channels, {} samples)", a.out.display(), names.len(), table.columns[0].len());
    Ok(())
}

fn run_chain(a: ChainArgs) -> Result<()> {
    let shutter = a.parameters.load()?;
    let pointing = shutter_model::pointing::PointingParameters::default();
    let stop = a.duration.unwrap_or(pointing.exposure_start_s + pointing.exposure_duration_s);
    check_positive("--duration", stop, 1e5)?;
    check_positive("--dt", a.dt, stop)?;
    check_positive("--inner-dt", a.inner_dt, a.dt)?;
    let samples = shutter_model::pointing::chain::run(&shutter, &pointing, stop, a.dt, a.inner_dt)?;
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(shutter_model::pointing::chain::CHAIN_COLUMNS).map_err(|e| input_error(e.to_string()))?;
    for s in &samples {
        w.serialize(s.to_row()).map_err(|e| input_error(e.to_string()))?;
    }
    write_atomically(&a.out, &w.into_inner().map_err(|e| input_error(e.to_string()))?)?;
    let last = samples.last().expect("at least the start sample");
    println!(
        "chain over {stop} s: jitter RMS {:.4} mas (x), {:.4} mas (y); PSF R_EE80 {:.5}\" (budget {}\": {}), ellipticity {:.5} (budget {}: {}); wrote {}",
        last.rms_arcsec[0] * 1e3,
        last.rms_arcsec[1] * 1e3,
        last.ree80_arcsec,
        pointing.budget_ree80_arcsec,
        if last.ree80_ok { "pass" } else { "FAIL" },
        last.ellipticity,
        pointing.budget_ellipticity,
        if last.ellipticity_ok { "pass" } else { "FAIL" },
        a.out.display()
    );
    Ok(())
}
