//! `simulate`: one run of a speed profile, written as a CSV time series and, if asked, a picture of
//! the six plate channels.

use super::{check_positive, display_unit, input_error, ParameterArgs};
use crate::error::Result;
use crate::io::tables::{read_speed_table, write_time_series};
use crate::plot::{self, check_picture_path, Marker, Series};
use clap::Args;
use shutter_model::rotor::drive::SpeedProfile;
use shutter_model::rotor::outputs::{CHANNELS, PLATE_CHANNELS};
use shutter_model::rotor::parameters::Parameters;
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
    /// table:FILE (CSV of time [s], speed [rad/s], linearly interpolated).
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
    /// Picture of the six plate channels (.png or .svg).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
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
    fn profile(&self, p: &Parameters) -> Result<SpeedProfile> {
        match self {
            Self::Trapezoid => Ok(SpeedProfile::trapezoid(&p.drive)),
            Self::Constant => Ok(SpeedProfile::Constant { speed_rad_s: p.drive.speed }),
            Self::Table(path) => read_speed_table(path),
        }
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
    let profile = a.profile.profile(&p)?;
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
    write_time_series(&a.out, &series)?;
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
    let plotted: Vec<Series> =
        (0..PLATE_CHANNELS).map(|i| Series { name: CHANNELS[i].name, unit: display_unit(CHANNELS[i].unit), values: &columns[i] }).collect();
    plot::plot_time_histories(path, title, &series.time_s, &plotted, markers)?;
    Ok(())
}
