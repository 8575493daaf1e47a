//! `spectrum`: the amplitude spectrum (or Welch PSD) of channels of a time-series CSV, written as CSV
//! and drawn with the characteristic and natural frequencies marked.

use super::{display_unit, input_error, ParameterArgs, WindowChoice};
use crate::error::Result;
use crate::io::tables::{write_table, TimeTable};
use crate::plot::{self, check_picture_path, Marker, Series};
use clap::{Args, ValueEnum};
use shutter_model::analysis::modes;
use shutter_model::analysis::spectrum::{
    amplitude_spectrum, sample_rate_of, stroke_events, welch_psd, CharacteristicFrequencies, Window, RMS_BANDS_HZ,
};
use shutter_model::rotor::outputs::{channel_index, CHANNELS, PLATE_CHANNELS};
use shutter_model::rotor::parameters::Parameters;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub(super) struct SpectrumArgs {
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
    /// Analyse the record around one impact of a stroke instead: `start` (where the shaft leaves
    /// rest) or `stop` (where it is back at rest), found in its shaft.speed column.
    #[arg(long, value_enum, conflicts_with_all = ["from", "to"], ignore_case = true)]
    event: Option<EventChoice>,
    /// With --event: the length of the record analysed, from 20 ms before the impact [s].
    #[arg(long, value_name = "S", default_value_t = 0.3, requires = "event", allow_hyphen_values = true)]
    span: f64,
    /// Window (flat-top reads amplitudes of off-bin tones correctly); default Hann, or uniform (no
    /// taper) around an --event, so that the impact at the record's start is not tapered away.
    #[arg(long, value_enum, ignore_case = true)]
    window: Option<WindowChoice>,
    /// Welch power spectral density with segments of this many samples instead of an amplitude spectrum.
    #[arg(long, value_name = "SAMPLES")]
    psd: Option<usize>,
    /// Shaft speed for the order markers [rad/s]; default the mean of shaft.speed in the window.
    #[arg(long, value_name = "W", allow_hyphen_values = true)]
    speed: Option<f64>,
    /// CSV output: frequency_hz, then one column per channel (with --psd, then each channel's
    /// cumulative RMS).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// With --psd: a picture of each channel's cumulative RMS over frequency (.png or .svg).
    #[arg(long, value_name = "FILE", requires = "psd")]
    cumulative_plot: Option<PathBuf>,
    /// Picture (.png or .svg).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum EventChoice {
    /// Where the shaft leaves rest: the start impact.
    Start,
    /// Where it is back at rest: the stop impact.
    Stop,
}

/// Time analysed before an event, so that the impact is inside the record.
const EVENT_LEAD_S: f64 = 0.02;

/// The channels named, or the six plate channels.
pub(super) fn channels_or_plate(named: &[String]) -> Vec<String> {
    if named.is_empty() {
        CHANNELS[..PLATE_CHANNELS].iter().map(|c| c.name.to_string()).collect()
    } else {
        named.to_vec()
    }
}

pub(super) fn run(a: SpectrumArgs) -> Result<()> {
    for path in a.plot.iter().chain(&a.cumulative_plot) {
        check_picture_path(path)?;
    }
    let p = a.parameters.load()?;
    let window = a.window.map_or(if a.event.is_some() { Window::Uniform } else { Window::Hann }, Window::from);
    let table = TimeTable::read(&a.input)?;
    let time = table.time_s();
    let fs = sample_rate_of(time).map_err(|e| input_error(format!("{}: {e}", a.input.display())))?;
    let end = time[time.len() - 1];
    let (from, to, event) = match a.event {
        None => (a.from.unwrap_or(time[0]), a.to.unwrap_or(end), None),
        Some(choice) => {
            let speed = table.find("shaft.speed").ok_or_else(|| {
                input_error(format!("--event needs the shaft.speed column of `simulate`; {} has none", a.input.display()))
            })?;
            let (start, stop) = stroke_events(time, speed).ok_or_else(|| {
                input_error(format!(
                    "--event: the shaft in {} does not leave rest and come back to it: no stroke's impacts to find",
                    a.input.display()
                ))
            })?;
            let (name, at) = if choice == EventChoice::Start { ("start", start) } else { ("stop", stop) };
            let from = (at - EVENT_LEAD_S).max(time[0]);
            let longest = end - from;
            if !(a.span.is_finite() && a.span > EVENT_LEAD_S && a.span <= longest) {
                return Err(input_error(format!(
                    "--span {}: the record after the {name} impact at {} s allows {} s < --span ≤ {} s",
                    a.span,
                    short(at),
                    EVENT_LEAD_S,
                    short(longest)
                )));
            }
            (from, from + a.span, Some((name, at)))
        }
    };
    let selected: Vec<usize> = (0..time.len()).filter(|&i| time[i] >= from && time[i] <= to).collect();
    let (first, last) = match (selected.first(), selected.last()) {
        (Some(f), Some(l)) => (*f, *l + 1),
        _ => return Err(input_error(format!("--from {from} --to {to}: no samples in that window of {}", a.input.display()))),
    };
    let names = channels_or_plate(&a.channels);
    let mut frequency = Vec::new();
    let mut values = Vec::new();
    let mut resolution = 0.0;
    // With --psd: each channel's cumulative RMS, its band RMS and its time-domain RMS.
    let mut cumulative: Vec<Vec<f64>> = Vec::new();
    let mut bands: Vec<(Vec<f64>, f64)> = Vec::new();
    for name in &names {
        let signal = &table.column(name, &a.input, "--channels")?[first..last];
        match a.psd {
            Some(segment) => {
                let psd = welch_psd(signal, fs, segment, window)?;
                resolution = fs / segment as f64;
                cumulative.push(psd.cumulative_rms());
                let mean = signal.iter().sum::<f64>() / signal.len() as f64;
                let rms = (signal.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / signal.len() as f64).sqrt();
                bands.push((RMS_BANDS_HZ.iter().map(|(lo, hi)| psd.band_rms(*lo, *hi)).collect(), rms));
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
    let speed = match (a.speed, table.find("shaft.speed")) {
        (Some(w), _) if !(w.is_finite() && w.abs() <= 50.0) => {
            return Err(input_error(format!("--speed = {w} is out of range: allowed -50 ≤ value ≤ 50 [rad/s], as drive.speed")))
        }
        (Some(w), _) => w,
        (None, Some(column)) => column[first..last].iter().sum::<f64>() / (last - first) as f64,
        (None, None) => p.drive.speed,
    };
    if let Some(out) = &a.out {
        let cumulative_names: Vec<String> = names.iter().take(cumulative.len()).map(|n| format!("{n}_cumulative_rms")).collect();
        let header: Vec<&str> = std::iter::once("frequency_hz")
            .chain(names.iter().map(String::as_str))
            .chain(cumulative_names.iter().map(String::as_str))
            .collect();
        let rows = frequency.iter().enumerate().map(|(k, f)| {
            std::iter::once(*f).chain(values.iter().map(|v| v[k])).chain(cumulative.iter().map(|c| c[k])).collect::<Vec<f64>>()
        });
        write_table(out, &header, rows)?;
    }
    if let Some(path) = &a.cumulative_plot {
        let units: Vec<&str> = names.iter().map(|n| channel_index(n).map(|i| display_unit(CHANNELS[i].unit)).unwrap_or("")).collect();
        let series: Vec<Series> =
            names.iter().zip(&units).zip(&cumulative).map(|((n, u), v)| Series { name: n, unit: u, values: v }).collect();
        let title = format!("Cumulative RMS of {} from {} s to {} s", a.input.display(), short(from), short(to));
        let subtitle = format!(
            "√(Σ PSD·Δf) up to each frequency; {} window, Welch, Δf = {} Hz; its end is the record's RMS (mean removed)",
            window.label(),
            short(resolution)
        );
        plot::plot_cumulative_rms(path, &title, &subtitle, &frequency, &series)?;
    }
    if let Some(plot_path) = &a.plot {
        let units: Vec<String> = names
            .iter()
            .map(|n| {
                let unit = channel_index(n).map(|i| display_unit(CHANNELS[i].unit)).unwrap_or("");
                if a.psd.is_some() {
                    format!("{unit}²/Hz")
                } else {
                    unit.to_string()
                }
            })
            .collect();
        let series: Vec<Series> = names.iter().zip(&units).zip(&values).map(|((n, u), v)| Series { name: n, unit: u, values: v }).collect();
        let (labels, ats) = frequency_markers(&p, speed)?;
        let markers: Vec<Marker> = ats.iter().zip(&labels).map(|(f, l)| Marker { at: *f, label: l }).collect();
        let subtitle = match a.psd {
            Some(n) => format!(
                "{} window, Welch PSD (single-sided, 50 % overlap, {n}-sample segments), Δf = {} Hz",
                window.label(),
                short(resolution)
            ),
            None => {
                format!("{} window, single-sided amplitude (peak) spectrum, mean removed, Δf = {} Hz", window.label(), short(resolution))
            }
        };
        let title = match event {
            Some((name, at)) => {
                format!("Spectrum of {} around the {name} impact at {at:.3} s ({from:.3} s to {to:.3} s)", a.input.display())
            }
            None => format!("Spectrum of {} from {from:.3} s to {to:.3} s at ω ≈ {speed:.3} rad/s", a.input.display()),
        };
        if a.psd.is_some() {
            plot::plot_psd(plot_path, &title, &subtitle, &frequency, &series, &markers)?;
        } else {
            plot::plot_spectra(plot_path, &title, &subtitle, &frequency, &series, &markers)?;
        }
    }
    if let Some((name, at)) = event {
        report!("{name} impact at {} s", short(at));
    }
    if !bands.is_empty() {
        report!("band RMS       0–10 Hz     10–100 Hz   100–1000 Hz  ≥ 1 kHz     total       time-domain RMS");
        for (name, (band, rms)) in names.iter().zip(&bands) {
            let total = band.iter().map(|b| b * b).sum::<f64>().sqrt();
            let cells: Vec<String> = band.iter().chain([&total, rms]).map(|v| format!("{v:<11.4e}")).collect();
            report!("{name:<14} {}", cells.join(" "));
            // Parseval: the PSD holds the record's variance, unless content lies below one segment's
            // resolution, which each segment's mean removal takes out.
            if *rms > 0.0 && (total / rms - 1.0).abs() > 0.01 {
                report!(
                    "  {name}: the PSD holds {:.1} % of the record's variance; the rest lies below Δf = {} Hz (one segment): use longer segments",
                    100.0 * (total / rms).powi(2),
                    short(resolution)
                );
            }
        }
    }
    report!(
        "{} channel(s), {} samples from {} s to {} s, Δf = {resolution:.4e} Hz{}",
        names.len(),
        last - first,
        short(from),
        short(to),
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
    let cf = CharacteristicFrequencies::of_shutter(p, speed.abs());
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
