//! `simulate`: one run of a speed profile, written as a CSV time series and, if asked, a picture of
//! the six plate channels.

use super::{check_positive, decimal, display_unit, input_error, ParameterArgs};
use crate::error::Result;
use crate::io::tables::{read_speed_table, write_time_series};
use crate::plot::{self, check_picture_path, Marker, Series};
use clap::Args;
use shutter_model::rotor::bearing::{static_ball_load_limit_n, STATIC_RATING_CONTACT_STRESS_PA};
use shutter_model::rotor::drive::SpeedProfile;
use shutter_model::rotor::outputs::{Outputs, CHANNELS, PLATE_CHANNELS};
use shutter_model::rotor::parameters::Parameters;
use shutter_model::rotor::reads::NominalSource;
use shutter_model::{Simulation, TimeSeries};
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Instant;

#[derive(Debug, Args)]
pub(super) struct SimulateArgs {
    #[command(flatten)]
    parameters: ParameterArgs,
    /// Speed profile: trapezoid (drive.* parameters), constant (ω = drive.speed from t = 0), or
    /// table:FILE (CSV of time and speed, linearly interpolated; a header time_s|time_ms,
    /// speed_rad_s|speed_rpm|speed_deg_s names the units, none means s and rad/s).
    #[arg(long, default_value = "trapezoid", value_name = "PROFILE")]
    profile: ProfileChoice,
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
    /// Land on every sample as a co-simulation master steps the FMU, and add the columns
    /// Fx_mean … Mz_mean: each load averaged over the interval that ends at the sample, integrated
    /// by the solver (the FMU's outputs of the same names at a communication step of --dt).
    #[arg(long)]
    step_means: bool,
    /// Picture of the six plate channels (.png or .svg).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// Write a CSV larger than 1 GB (up to 2e7 rows); without it such a run is refused before it starts.
    #[arg(long)]
    force: bool,
}

/// The longest run [s] (a day, at the drive's slowest: more is a unit mistake).
const MAX_DURATION_S: f64 = 1e5;
/// CSV size above which a run needs --force [bytes].
const LARGE_OUTPUT_BYTES: f64 = 1e9;
/// Rows never written, --force or not: the series is held in memory (15 channels and the time, 8
/// bytes each) before it is written.
const MAX_ROWS: f64 = 2e7;
/// Bytes of one CSV cell: Rust's shortest round-trip form of an f64 in SI units (-1.2345678901234567e-5)
/// and its separator, measured on the default stroke's CSV (20.6).
const BYTES_PER_CELL: f64 = 21.0;

/// A profile's own length plus 0.3 s for the ring-down, or 2 s where it has none (constant speed).
fn default_duration(choice: &ProfileChoice, profile: &SpeedProfile) -> Result<f64> {
    let Some(end) = profile.end_time() else {
        return Ok(2.0);
    };
    let duration = end + 0.3;
    if check_positive("duration", duration, MAX_DURATION_S).is_err() {
        return Err(input_error(format!(
            "the {choice} profile ends at {} s, so its run (the end + 0.3 s) = {} s is too long: allowed ≤ {MAX_DURATION_S} s; \
             check the table's time unit, or give --duration",
            decimal(end),
            decimal(duration)
        )));
    }
    Ok(duration)
}

/// Refuses a run whose CSV would be larger than 1 GB (unless --force) or 2e7 rows, before it starts.
fn check_output_size(duration: f64, dt: f64, columns: usize, force: bool) -> Result<()> {
    let rows = (duration / dt).floor() + 1.0;
    let bytes = rows * columns as f64 * BYTES_PER_CELL;
    let size = format!("--duration {} / --dt {} = {rows:.3e} rows, about {}", decimal(duration), decimal(dt), human_bytes(bytes));
    if rows > MAX_ROWS {
        return Err(input_error(format!("{size}: too many, allowed ≤ {MAX_ROWS:.0e} rows; use a larger --dt or a shorter --duration")));
    }
    if bytes > LARGE_OUTPUT_BYTES && !force {
        return Err(input_error(format!(
            "{size} of CSV: allowed ≤ {} without --force; use a larger --dt, a shorter --duration, or --force",
            human_bytes(LARGE_OUTPUT_BYTES)
        )));
    }
    Ok(())
}

fn human_bytes(bytes: f64) -> String {
    match bytes {
        b if b >= 1e9 => format!("{:.1} GB", b / 1e9),
        b if b >= 1e6 => format!("{:.1} MB", b / 1e6),
        b => format!("{:.0} kB", b / 1e3),
    }
}

/// The speed profile named on the command line (`table:FILE` is read when the run starts).
#[derive(Debug, Clone, PartialEq)]
enum ProfileChoice {
    Trapezoid,
    Constant,
    Table(PathBuf),
}

impl FromStr for ProfileChoice {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        match text {
            "trapezoid" => Ok(Self::Trapezoid),
            "constant" => Ok(Self::Constant),
            _ => match text.strip_prefix("table:") {
                Some(file) if !file.is_empty() => Ok(Self::Table(PathBuf::from(file))),
                _ => Err("unknown profile; allowed trapezoid, constant, table:FILE".into()),
            },
        }
    }
}

impl fmt::Display for ProfileChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Trapezoid => write!(f, "trapezoid"),
            Self::Constant => write!(f, "constant"),
            Self::Table(path) => write!(f, "table:{}", path.display()),
        }
    }
}

impl ProfileChoice {
    /// The profile, and the warnings of a table that looks like it is in other units.
    fn profile(&self, p: &Parameters) -> Result<(SpeedProfile, Vec<String>)> {
        match self {
            Self::Trapezoid => Ok((SpeedProfile::trapezoid(&p.drive), vec![])),
            Self::Constant => Ok((SpeedProfile::Constant { speed_rad_s: p.drive.speed }, vec![])),
            Self::Table(path) => read_speed_table(path).map(|t| (t.profile, t.warnings)),
        }
    }

    /// Warnings for parameters set (by `--set`, `--config` or `--speed`) to a value this profile's
    /// run does not read ([`unread_parameters`]).
    fn unread_warnings(&self, p: &Parameters) -> Vec<String> {
        let source = match self {
            Self::Trapezoid => NominalSource::Trapezoid,
            Self::Constant => NominalSource::Constant,
            Self::Table(_) => NominalSource::External,
        };
        let not_the_stroke = match self {
            Self::Table(_) => format!("--profile {self} takes its speeds from the table"),
            _ => format!("--profile {self} does not read it, only --profile trapezoid does"),
        };
        super::unread_warnings(p, source, &not_the_stroke)
    }
}

pub(super) fn run(a: SimulateArgs) -> Result<()> {
    if let Some(plot_path) = &a.plot {
        check_picture_path(plot_path)?;
    }
    let mut p = a.parameters.load()?;
    if let Some(w) = a.speed {
        p.set("drive.speed", w)?;
    }
    let (profile, mut warnings) = a.profile.profile(&p)?;
    warnings.extend(a.profile.unread_warnings(&p));
    let duration = match a.duration {
        Some(d) => {
            check_positive("--duration", d, MAX_DURATION_S)?;
            d
        }
        None => default_duration(&a.profile, &profile)?,
    };
    check_positive("--dt", a.dt, duration)?;
    let columns = 1 + CHANNELS.len() + if a.step_means { PLATE_CHANNELS } else { 0 };
    check_output_size(duration, a.dt, columns, a.force)?;
    let corners = profile.corners();
    let started = Instant::now();
    let mut sim = Simulation::new(&p, profile)?;
    let series = if a.step_means { sim.run_stepped(duration, a.dt)? } else { sim.run_sampled(duration, a.dt)? };
    let wall = started.elapsed().as_secs_f64();
    write_time_series(&a.out, &series)?;
    // Once the run is written: a run that fails says one line, its error.
    for warning in &warnings {
        eprintln!("{warning}");
    }
    if let Some(plot_path) = &a.plot {
        // Label only where the stroke starts and where it starts to stop: the ramps are too short
        // for four readable labels.
        let labels: Vec<&str> = match corners.len() {
            4 => vec!["start", "", "stop", ""],
            n => vec![""; n],
        };
        let markers: Vec<Marker> =
            corners.iter().zip(labels).filter(|(t, _)| **t >= 0.0 && **t <= duration).map(|(t, l)| Marker { at: *t, label: l }).collect();
        let title = format!("Plate loads, {} profile, ω_set = {} rad/s", a.profile, p.drive.speed);
        plot_plate_channels(plot_path, &title, &series, &markers)?;
    }
    let peak = |range: std::ops::Range<usize>| {
        series
            .samples
            .iter()
            .map(|s| {
                let v = s.to_array();
                range.clone().map(|i| v[i] * v[i]).sum::<f64>().sqrt()
            })
            .fold(0.0, f64::max)
    };
    let smallest_deflection = worst_sample(&series, |s| s.min_deflection_m, |a, b| a < b);
    warn_of_bearing_limits(&p, &series, smallest_deflection);
    report!(
        "simulated {} s ({} samples) in {wall:.3} s wall ({}× real time); peak |F| = {:.4e} N, \
         peak |(My, Mz)| = {:.4e} N·m, smallest ball deflection {:.3e} m; wrote {}",
        decimal(duration),
        series.time_s.len(),
        // Whole multiples are enough where it is fast; a slow run needs its digits.
        match duration / wall.max(1e-9) {
            fast if fast >= 10.0 => format!("{fast:.0}"),
            slow => format!("{slow:.2}"),
        },
        peak(0..3),
        peak(4..6),
        smallest_deflection.map_or(f64::INFINITY, |(_, d)| d),
        a.out.display()
    );
    Ok(())
}

/// The run's results stand, but a real bearing would not have followed them: say so when a ball
/// lost contact (it would rattle, and the cage would skid) or carried more than its static capacity
/// (the races would dent).
fn warn_of_bearing_limits(p: &Parameters, series: &TimeSeries, smallest_deflection: Option<(f64, f64)>) {
    if let Some((t, deflection)) = smallest_deflection {
        if deflection <= 0.0 {
            eprintln!(
                "warning: balls lost contact (smallest ball deflection {deflection:.3e} m, at t = {} s): the preload does not \
                 hold the shaft there; raise bearing.preload or ease the profile",
                decimal(t)
            );
        }
    }
    let limit = static_ball_load_limit_n(&p.bearing);
    if let Some((t, load)) = worst_sample(series, |s| s.max_ball_load_n, |a, b| a > b) {
        if load > limit {
            eprintln!(
                "warning: the largest ball load {load:.4e} N (at t = {} s) exceeds the balls' static capacity {limit:.4e} N \
                 (Hertz stress {:.1} GPa, the ISO 76 rating's): the races would dent, and the model no longer describes them",
                decimal(t),
                STATIC_RATING_CONTACT_STRESS_PA / 1e9
            );
        }
    }
}

/// The (time, value) of the sample whose `pick` is the worst, `worse(a, b)` saying a is worse than b.
fn worst_sample(series: &TimeSeries, pick: fn(&Outputs) -> f64, worse: fn(f64, f64) -> bool) -> Option<(f64, f64)> {
    series.time_s.iter().zip(&series.samples).map(|(t, s)| (*t, pick(s))).reduce(|a, b| if worse(b.1, a.1) { b } else { a })
}

fn plot_plate_channels(path: &Path, title: &str, series: &TimeSeries, markers: &[Marker]) -> Result<()> {
    let columns: Vec<Vec<f64>> = (0..PLATE_CHANNELS).map(|i| series.channel(i)).collect();
    let plotted: Vec<Series> =
        (0..PLATE_CHANNELS).map(|i| Series { name: CHANNELS[i].name, unit: display_unit(CHANNELS[i].unit), values: &columns[i] }).collect();
    plot::plot_time_histories(path, title, &series.time_s, &plotted, markers)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_large_output_needs_force_and_a_huge_one_is_refused_even_with_it() {
        let columns = 1 + CHANNELS.len();
        // 1000 s at 0.1 ms: 1e7 + 1 rows of 16 cells, 3.4 GB.
        assert!(check_output_size(1000.0, 1e-4, columns, false).is_err());
        assert!(check_output_size(1000.0, 1e-4, columns, true).is_ok());
        // Just under 1 GB: (rows) × 16 × 21 B ≤ 1e9 needs rows ≤ 2.976e6.
        assert!(check_output_size(297.0, 1e-4, columns, false).is_ok());
        assert!(check_output_size(298.0, 1e-4, columns, false).is_err());
        // With the six step means, 22 cells a row: rows ≤ 2.164e6.
        assert!(check_output_size(216.0, 1e-4, columns + 6, false).is_ok());
        assert!(check_output_size(217.0, 1e-4, columns + 6, false).is_err());
        // 2e7 rows is the most, --force or not: 2000 s at 0.1 ms is one row more.
        assert!(check_output_size(1999.9999, 1e-4, columns, true).is_ok());
        assert!(check_output_size(2000.0, 1e-4, columns, true).is_err());
    }
}
