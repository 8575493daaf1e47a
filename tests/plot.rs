//! Pictures: time histories, spectra and waterfalls written as PNG and SVG (src/plot/).
//!
//! Set `SHUTTER_PLOT_DIR=/some/dir` to keep the example pictures of `gallery` for inspection.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use shutter_fmu::plot::{plot_spectra, plot_time_histories, plot_waterfall, Marker, OrderLine, PlotError, Series};

const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];

fn assert_png(path: &Path) -> Vec<u8> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(bytes.len() > 10_000, "{} is suspiciously small: {} bytes", path.display(), bytes.len());
    assert_eq!(bytes[..8], PNG_SIGNATURE, "{} is not a PNG", path.display());
    // IHDR: width and height, big endian, at bytes 16..24.
    let width = u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]);
    let height = u32::from_be_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]);
    assert_eq!(width, 1600, "{}", path.display());
    assert!(height >= 400, "{}: height {height}", path.display());
    bytes
}

fn assert_svg(path: &Path, texts: &[&str]) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(text.contains("<svg"), "{} is not an SVG", path.display());
    for t in texts {
        assert!(text.contains(t), "{} lacks the text {t:?}", path.display());
    }
    text
}

/// No temporary files (".shutter-fmu-*") may be left behind in `dir`.
fn assert_no_temp_files(dir: &Path) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().to_string();
        assert!(!name.starts_with(".shutter-fmu-"), "temporary file {name} left behind");
    }
}

struct TimeData {
    t: Vec<f64>,
    channels: Channels,
}

/// 20 s at 500 Hz: a decaying 98 Hz ring-down after each drive-ramp corner plus a slow 0.12 Hz sine.
fn time_data() -> TimeData {
    let dt = 1.0 / 500.0;
    let t: Vec<f64> = (0..10_001).map(|i| i as f64 * dt).collect();
    let corners = [1.0, 3.0, 15.0, 17.0];
    let channel = |amp: f64, slow: f64, phase: f64| -> Vec<f64> {
        t.iter()
            .map(|&t| {
                let mut v = slow * (2.0 * PI * 0.12 * t + phase).sin();
                for &c in &corners {
                    if t >= c {
                        let tau = t - c;
                        v += amp * (-tau / 0.4).exp() * (2.0 * PI * 98.0 * tau + phase).sin();
                    }
                }
                v
            })
            .collect()
    };
    TimeData {
        channels: vec![
            ("Fx", "N", channel(2.0e-3, 4.0e-4, 0.0)),
            ("Fy", "N", channel(1.5e-3, 3.0e-4, 0.7)),
            ("Fz", "N", channel(0.6, 0.1, 1.1)),
            ("Mx", "N·m", channel(4.0e-5, 1.0e-5, 0.3)),
            ("My", "N·m", channel(3.0e-5, 8.0e-6, 1.9)),
            ("Mz", "N·m", channel(250.0, 80.0, 2.5)),
        ],
        t,
    }
}

fn time_markers() -> Vec<Marker<'static>> {
    vec![
        Marker { at: 1.0, label: "ramp-up start" },
        Marker { at: 3.0, label: "ramp-up end" },
        Marker { at: 15.0, label: "ramp-down start" },
        Marker { at: 17.0, label: "stop" },
    ]
}

fn lorentz(f: f64, f0: f64, width: f64) -> f64 {
    1.0 / (1.0 + ((f - f0) / width).powi(2))
}

/// Δf = 0.01 Hz up to 1500 Hz: peaks at shaft 1× (0.0637 Hz), cage, BPFO, the 98 and 120 Hz modes and
/// a 1450 Hz radial mode, on a falling noise floor.
type Channels = Vec<(&'static str, &'static str, Vec<f64>)>;

fn spectrum_data() -> (Vec<f64>, Channels) {
    let df = 0.01;
    let f: Vec<f64> = (0..=150_000).map(|k| k as f64 * df).collect();
    let peaks = [(0.0637, 1.0), (0.0255, 0.3), (0.48, 0.2), (98.0, 3.0), (120.0, 1.2), (1450.0, 0.4)];
    let make = |scale: f64| -> Vec<f64> {
        f.iter()
            .map(|&f| {
                let floor = 1e-6 / (1.0 + f / 10.0);
                let p: f64 = peaks.iter().map(|(f0, a)| a * lorentz(f, *f0, 0.004 + f0 * 0.002)).sum();
                scale * (floor + p)
            })
            .collect()
    };
    let channels = vec![("Fx", "N", make(1e-3)), ("Fz", "N", make(0.05)), ("Mz", "N·m", make(2e-5))];
    (f, channels)
}

fn spectrum_markers() -> Vec<Marker<'static>> {
    vec![
        Marker { at: 0.0255, label: "cage" },
        Marker { at: 0.0637, label: "shaft 1×" },
        Marker { at: 0.127, label: "2×" },
        Marker { at: 0.48, label: "BPFO" },
        Marker { at: 98.0, label: "f₁ = 98 Hz" },
        Marker { at: 120.0, label: "f₂ = 120 Hz" },
        Marker { at: 1450.0, label: "radial 1450 Hz" },
    ]
}

const KAPPA_CAGE: f64 = 0.4;
const BALLS: f64 = 12.0;

fn waterfall_data() -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
    let speeds = vec![0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0];
    let df = 0.005;
    let f: Vec<f64> = (0..=300_000).map(|k| k as f64 * df).collect();
    let amplitude = speeds
        .iter()
        .map(|&w| {
            let fs = w / (2.0 * PI);
            f.iter()
                .map(|&f| {
                    let floor = 1e-9 * (1.0 + w) / (1.0 + f);
                    let orders = 1e-4 * w * w * lorentz(f, fs, 0.004)
                        + 3e-5 * w * w * lorentz(f, 2.0 * fs, 0.004)
                        + 1e-5 * lorentz(f, KAPPA_CAGE * fs, 0.003)
                        + 5e-6 * w * lorentz(f, BALLS * KAPPA_CAGE * fs, 0.006);
                    let modes = 2e-5 * w * lorentz(f, 98.0, 0.8) + 8e-6 * w * lorentz(f, 120.0, 1.0);
                    floor + orders + modes
                })
                .collect()
        })
        .collect();
    (speeds, f, amplitude)
}

fn orders() -> Vec<OrderLine<'static>> {
    vec![
        OrderLine { label: "cage κc", hz_per_rad_s: KAPPA_CAGE / (2.0 * PI) },
        OrderLine { label: "1×", hz_per_rad_s: 1.0 / (2.0 * PI) },
        OrderLine { label: "2×", hz_per_rad_s: 2.0 / (2.0 * PI) },
        OrderLine { label: "BPFO Zκc", hz_per_rad_s: BALLS * KAPPA_CAGE / (2.0 * PI) },
    ]
}

fn naturals() -> Vec<Marker<'static>> {
    vec![Marker { at: 98.0, label: "98 Hz (rocking)" }, Marker { at: 120.0, label: "120 Hz (axial)" }]
}

fn write_time(path: &Path) -> Result<(), PlotError> {
    let d = time_data();
    let series: Vec<Series> = d.channels.iter().map(|(n, u, v)| Series { name: n, unit: u, values: v }).collect();
    plot_time_histories(path, "Interface loads at the mounting plate", &d.t, &series, &time_markers())
}

fn write_spectra(path: &Path) -> Result<(), PlotError> {
    let (f, ch) = spectrum_data();
    let series: Vec<Series> = ch.iter().map(|(n, u, v)| Series { name: n, unit: u, values: v }).collect();
    plot_spectra(
        path,
        "Interface load spectra at 0.4 rad/s",
        "Hann window, single-sided amplitude (peak) spectrum, Δf = 0.01 Hz",
        &f,
        &series,
        &spectrum_markers(),
    )
}

fn write_waterfall(path: &Path) -> Result<(), PlotError> {
    let (speeds, f, a) = waterfall_data();
    let channel = Series { name: "Fx", unit: "N", values: &[] };
    plot_waterfall(path, "Waterfall of the plate force Fx", &channel, &speeds, &f, &a, &orders(), &naturals())
}

fn gallery_dir() -> (Option<tempfile::TempDir>, PathBuf) {
    match std::env::var_os("SHUTTER_PLOT_DIR") {
        Some(d) => {
            let d = PathBuf::from(d);
            std::fs::create_dir_all(&d).unwrap();
            (None, d)
        }
        None => {
            let t = tempfile::tempdir().unwrap();
            let p = t.path().to_path_buf();
            (Some(t), p)
        }
    }
}

#[test]
fn gallery() {
    let (_keep, dir) = gallery_dir();
    write_time(&dir.join("time_histories.png")).unwrap();
    write_spectra(&dir.join("spectra.png")).unwrap();
    write_waterfall(&dir.join("waterfall.png")).unwrap();
    for name in ["time_histories.png", "spectra.png", "waterfall.png"] {
        assert_png(&dir.join(name));
    }
    write_time(&dir.join("time_histories.svg")).unwrap();
    write_spectra(&dir.join("spectra.svg")).unwrap();
    write_waterfall(&dir.join("waterfall.svg")).unwrap();
}

#[test]
fn time_histories_png_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("th.png");
    let svg = dir.path().join("th.svg");
    write_time(&png).unwrap();
    write_time(&svg).unwrap();
    let bytes = assert_png(&png);
    assert!(bytes.len() > 30_000);
    let text = assert_svg(&svg, &["Interface loads at the mounting plate", "Fx [N]", "Mz [N·m]", "Time t [s]", "ramp-up end", "×10"]);
    // Decimation keeps the SVG reasonably small even for 10 001 samples × 6 channels.
    assert!(text.len() < 3_000_000, "SVG is {} bytes", text.len());
    assert_no_temp_files(dir.path());
}

#[test]
fn spectra_png_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("sp.png");
    let svg = dir.path().join("sp.svg");
    write_spectra(&png).unwrap();
    write_spectra(&svg).unwrap();
    assert_png(&png);
    assert_svg(
        &svg,
        &[
            "Interface load spectra at 0.4 rad/s",
            "Hann window, single-sided amplitude (peak) spectrum",
            "Frequency f [Hz]",
            "Fx amplitude [N]",
            "Mz amplitude [N·m]",
            "BPFO",
            "shaft 1×",
            "1000",
        ],
    );
    assert_no_temp_files(dir.path());
}

#[test]
fn waterfall_png_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("wf.png");
    let svg = dir.path().join("wf.svg");
    write_waterfall(&png).unwrap();
    write_waterfall(&svg).unwrap();
    assert_png(&png);
    let text = assert_svg(
        &svg,
        &[
            "Waterfall of the plate force Fx",
            "Frequency f [Hz]",
            "Shaft speed ω [rad/s]",
            "Fx amplitude [N]",
            "1×",
            "BPFO Zκc",
            "98 Hz (rocking)",
            "10⁻",
        ],
    );
    assert!(text.len() < 5_000_000, "SVG is {} bytes", text.len());
    assert_no_temp_files(dir.path());
}

#[test]
fn uppercase_extension_is_accepted() {
    let dir = tempfile::tempdir().unwrap();
    let t = [0.0, 1.0, 2.0];
    let v = [0.0, 1.0, 0.0];
    let s = [Series { name: "Fx", unit: "N", values: &v }];
    plot_time_histories(&dir.path().join("a.PNG"), "x", &t, &s, &[]).unwrap();
    plot_time_histories(&dir.path().join("a.Svg"), "x", &t, &s, &[]).unwrap();
    assert_png(&dir.path().join("a.PNG"));
}

#[test]
fn unsupported_extension_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let t = [0.0, 1.0];
    let v = [1.0, 2.0];
    let s = [Series { name: "Fx", unit: "N", values: &v }];
    for (name, ext) in [("plot.jpg", "jpg"), ("plot.pdf", "pdf")] {
        let err = plot_time_histories(&dir.path().join(name), "t", &t, &s, &[]).unwrap_err();
        assert!(matches!(err, PlotError::UnsupportedExtension { .. }), "{err:?}");
        let msg = err.to_string();
        assert!(msg.contains(ext) && msg.contains(".png") && msg.contains(".svg"), "{msg}");
    }
    let err = plot_spectra(&dir.path().join("noext"), "t", "", &t, &s, &[]).unwrap_err();
    assert!(err.to_string().contains(".png"), "{err}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "nothing may be written");
}

#[test]
fn mismatched_lengths_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    let t = [0.0, 1.0, 2.0];
    let v = [1.0, 2.0];
    let s = [Series { name: "Fy", unit: "N", values: &v }];
    let msg = plot_time_histories(&dir.path().join("a.png"), "t", &t, &s, &[]).unwrap_err().to_string();
    assert!(msg.contains("Fy") && msg.contains('2') && msg.contains('3'), "{msg}");
    let msg = plot_spectra(&dir.path().join("a.svg"), "t", "", &t, &s, &[]).unwrap_err().to_string();
    assert!(msg.contains("Fy") && msg.contains('2') && msg.contains('3'), "{msg}");

    let ch = Series { name: "Fx", unit: "N", values: &[] };
    let f = [0.1, 1.0, 10.0];
    // Rows ≠ speeds.
    let err = plot_waterfall(&dir.path().join("w.png"), "w", &ch, &[1.0, 2.0], &f, &[vec![1.0; 3]], &[], &[]).unwrap_err();
    assert!(matches!(err, PlotError::LengthMismatch { expected: 2, found: 1, .. }), "{err:?}");
    // A row ≠ frequencies.
    let err = plot_waterfall(&dir.path().join("w.png"), "w", &ch, &[1.0, 2.0], &f, &[vec![1.0; 3], vec![1.0; 4]], &[], &[]).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("row 1") && msg.contains('4') && msg.contains('3'), "{msg}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn empty_inputs_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("e.png");
    let v = [1.0];
    let s = [Series { name: "Fx", unit: "N", values: &v }];
    assert!(matches!(plot_time_histories(&p, "t", &[0.0], &[], &[]), Err(PlotError::Empty(_))));
    assert!(matches!(plot_time_histories(&p, "t", &[], &[], &[]), Err(PlotError::Empty(_))));
    assert!(matches!(plot_spectra(&p, "t", "", &[], &s, &[]), Err(PlotError::Empty(_))));
    assert!(matches!(plot_spectra(&p, "t", "", &[1.0], &[], &[]), Err(PlotError::Empty(_))));
    let ch = Series { name: "Fx", unit: "N", values: &[] };
    assert!(matches!(plot_waterfall(&p, "w", &ch, &[], &[1.0], &[], &[], &[]), Err(PlotError::Empty(_))));
    assert!(matches!(plot_waterfall(&p, "w", &ch, &[1.0], &[], &[vec![]], &[], &[]), Err(PlotError::Empty(_))));
    // Nothing positive on a log axis.
    assert!(matches!(plot_spectra(&p, "t", "", &[0.0], &s, &[]), Err(PlotError::InvalidData(_))));
    assert!(matches!(plot_waterfall(&p, "w", &ch, &[1.0], &[1.0, 2.0], &[vec![0.0, -1.0]], &[], &[]), Err(PlotError::InvalidData(_))));
    assert!(!p.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn failed_plot_keeps_existing_file_and_leaves_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["old.png", "old.svg"] {
        let p = dir.path().join(name);
        std::fs::write(&p, b"previous picture").unwrap();
        let t = [0.0, 1.0, 2.0];
        let short = [1.0];
        let s = [Series { name: "Fx", unit: "N", values: &short }];
        assert!(plot_time_histories(&p, "t", &t, &s, &[]).is_err());
        assert!(plot_spectra(&p, "t", "", &t, &s, &[]).is_err());
        let ch = Series { name: "Fx", unit: "N", values: &[] };
        assert!(plot_waterfall(&p, "w", &ch, &[1.0], &[1.0, 2.0], &[vec![0.0, 0.0]], &[], &[]).is_err());
        assert_eq!(std::fs::read(&p).unwrap(), b"previous picture");
    }
    // A target that cannot be replaced (a directory of that name) fails as a file error, after the
    // picture was drawn, and leaves no temporary file behind.
    let blocked = dir.path().join("blocked.png");
    std::fs::create_dir(&blocked).unwrap();
    std::fs::write(blocked.join("keep"), b"x").unwrap();
    let t = [0.0, 1.0];
    let v = [0.0, 1.0];
    let err = plot_time_histories(&blocked, "t", &t, &[Series { name: "Fx", unit: "N", values: &v }], &[]).unwrap_err();
    assert!(matches!(err, PlotError::File(_)), "{err:?}");
    assert!(err.to_string().contains("blocked.png"), "{err}");
    assert!(blocked.join("keep").exists());
    assert_no_temp_files(dir.path());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);
    // A successful plot replaces the old file.
    let p = dir.path().join("old.png");
    plot_time_histories(&p, "t", &t, &[Series { name: "Fx", unit: "N", values: &v }], &[]).unwrap();
    assert_eq!(std::fs::read(&p).unwrap()[..8], PNG_SIGNATURE);
}

#[test]
fn many_series_and_markers() {
    let dir = tempfile::tempdir().unwrap();
    let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.01).collect();
    let v: Vec<f64> = t.iter().map(|t| (7.0 * t).sin()).collect();
    let names: Vec<String> = (0..65).map(|i| format!("ch{i}")).collect();
    let series: Vec<Series> = names.iter().map(|n| Series { name: n, unit: "N", values: &v }).collect();
    let labels: Vec<String> = (0..150).map(|i| format!("m{i}")).collect();
    let markers: Vec<Marker> = labels.iter().enumerate().map(|(i, l)| Marker { at: 0.01 * i as f64, label: l }).collect();
    let p = dir.path().join("many.png");
    let err = plot_time_histories(&p, "too many", &t, &series, &markers).unwrap_err();
    assert!(err.to_string().contains("65"), "{err}");
    plot_time_histories(&p, "many", &t, &series[..20], &markers).unwrap();
    assert_png(&p);
    // Twelve panels: axis titles shrink to fit their panel (kept for inspection only).
    if let Some(d) = std::env::var_os("SHUTTER_PLOT_DIR") {
        let names: Vec<String> = (0..12).map(|i| format!("channel {i}")).collect();
        let s12: Vec<Series> = names.iter().map(|n| Series { name: n, unit: "N·m", values: &v }).collect();
        plot_spectra(
            &Path::new(&d).join("spectra_12.png"),
            "twelve",
            "sub",
            &t[1..],
            &s12.iter().map(|s| Series { values: &s.values[1..], ..*s }).collect::<Vec<_>>(),
            &[],
        )
        .unwrap();
    }
    let f: Vec<f64> = (1..200).map(|i| i as f64).collect();
    let a: Vec<f64> = f.iter().map(|f| 1.0 / f).collect();
    let fm: Vec<Marker> = labels.iter().enumerate().map(|(i, l)| Marker { at: 1.0 + i as f64, label: l }).collect();
    let s = [Series { name: "Fx", unit: "N", values: &a }];
    plot_spectra(&dir.path().join("many.svg"), "many", "", &f, &s, &fm).unwrap();
    assert_no_temp_files(dir.path());
}

#[test]
fn awkward_values_do_not_panic() {
    let dir = tempfile::tempdir().unwrap();
    let nan = f64::NAN;
    let inf = f64::INFINITY;
    // Time histories: NaNs, infinities, a constant channel, an all-NaN channel, NaN times, markers
    // outside the range or NaN, a single sample.
    let t = [0.0, 0.1, nan, 0.3, 0.4, 0.5];
    let a = [1.0, nan, 2.0, inf, -1.0, 0.5];
    let c = [3.0; 6];
    let n = [nan; 6];
    let s = [
        Series { name: "a", unit: "N", values: &a },
        Series { name: "c", unit: "", values: &c },
        Series { name: "n", unit: "N", values: &n },
    ];
    let m = [Marker { at: nan, label: "nan" }, Marker { at: 9.0, label: "out" }, Marker { at: 0.2, label: "" }];
    for ext in ["png", "svg"] {
        let p = dir.path().join(format!("th.{ext}"));
        plot_time_histories(&p, "", &t, &s, &m).unwrap();
        plot_time_histories(&p, "one", &[1.0], &[Series { name: "x", unit: "m", values: &[2.0] }], &[]).unwrap();
        plot_time_histories(&p, "big", &[0.0, 1.0], &[Series { name: "x", unit: "m", values: &[-1e308, 1e308] }], &[]).unwrap();
        plot_time_histories(&p, "tiny", &[0.0, 1e-300], &[Series { name: "x", unit: "m", values: &[0.0, 1e-300] }], &[]).unwrap();
    }
    assert!(matches!(
        plot_time_histories(&dir.path().join("x.png"), "", &[nan, nan], &[Series { name: "x", unit: "m", values: &[1.0, 2.0] }], &[]),
        Err(PlotError::InvalidData(_))
    ));

    // Spectra: negative/zero/NaN frequencies, zero and negative amplitudes, huge ranges, one bin.
    let f = [-1.0, 0.0, nan, 1e-3, 1.0, 1e3, 1e6, inf];
    let a1 = [1.0, 1.0, 1.0, 1e-30, 0.0, -5.0, 1e30, 1.0];
    let a2 = [nan; 8];
    let a3 = [1.0; 8];
    let s = [
        Series { name: "a", unit: "N", values: &a1 },
        Series { name: "nan", unit: "N", values: &a2 },
        Series { name: "flat", unit: "N", values: &a3 },
    ];
    let m = [Marker { at: -1.0, label: "neg" }, Marker { at: 1.0, label: "one" }, Marker { at: 1.0, label: "one again" }];
    for ext in ["png", "svg"] {
        let p = dir.path().join(format!("sp.{ext}"));
        plot_spectra(&p, "awkward", "sub", &f, &s, &m).unwrap();
        plot_spectra(&p, "one bin", "", &[5.0], &[Series { name: "x", unit: "m", values: &[1.0] }], &m).unwrap();
        plot_spectra(&p, "narrow", "", &[5.0, 5.1], &[Series { name: "x", unit: "m", values: &[1.0, 1.1] }], &[]).unwrap();
        plot_spectra(&p, "extreme", "", &[1e-300, 1e300], &[Series { name: "x", unit: "m", values: &[1e-300, 1e300] }], &[]).unwrap();
    }

    // Waterfall: unsorted, duplicate and NaN speeds, NaN amplitudes, a single speed, orders and
    // natural frequencies outside the range or NaN, a non-monotonic frequency grid.
    let ch = Series { name: "Fx", unit: "N", values: &[] };
    let f = [10.0, 0.0, 1.0, nan, 100.0, 5.0];
    let rows = vec![vec![1.0, 2.0, nan, 3.0, 0.0, 1e-12]; 4];
    let o = [
        OrderLine { label: "1×", hz_per_rad_s: 1.0 / (2.0 * PI) },
        OrderLine { label: "neg", hz_per_rad_s: -1.0 },
        OrderLine { label: "nan", hz_per_rad_s: nan },
        OrderLine { label: "huge", hz_per_rad_s: 1e9 },
        OrderLine { label: "", hz_per_rad_s: 30.0 },
    ];
    let nf = [Marker { at: 50.0, label: "50" }, Marker { at: 1e9, label: "out" }, Marker { at: nan, label: "nan" }];
    for ext in ["png", "svg"] {
        let p = dir.path().join(format!("wf.{ext}"));
        plot_waterfall(&p, "awkward", &ch, &[2.0, 1.0, nan, 1.0], &f, &rows, &o, &nf).unwrap();
        plot_waterfall(&p, "one speed", &ch, &[0.0], &f, &rows[..1], &o, &nf).unwrap();
        plot_waterfall(&p, "one bin", &ch, &[1.0, 2.0], &[3.0], &[vec![1.0], vec![2.0]], &o, &nf).unwrap();
        plot_waterfall(&p, "negative speeds", &ch, &[-2.0, -1.0], &[1.0, 2.0], &[vec![1.0, 2.0], vec![2.0, 1.0]], &o, &nf).unwrap();
    }
    assert!(plot_waterfall(&dir.path().join("x.png"), "", &ch, &[nan], &[1.0], &[vec![1.0]], &[], &[]).is_err());
    assert!(plot_waterfall(&dir.path().join("x.png"), "", &ch, &[-1e308, 1e308], &[1.0], &[vec![1.0], vec![1.0]], &[], &[]).is_err());
    assert_no_temp_files(dir.path());
}

/// Crowded labels, few channels, uneven speeds and order lines that leave through the right edge.
#[test]
fn gallery_crowded() {
    let (_keep, dir) = gallery_dir();
    let (f, ch) = spectrum_data();
    let series = [Series { name: "Fy", unit: "N", values: &ch[0].2 }];
    let markers = [
        Marker { at: 0.0255, label: "cage" },
        Marker { at: 0.0637, label: "1×" },
        Marker { at: 0.127, label: "2×" },
        Marker { at: 0.191, label: "3×" },
        Marker { at: 0.30, label: "BPFO" },
        Marker { at: 0.33, label: "BPFI" },
        Marker { at: 0.36, label: "2·BPFO" },
        Marker { at: 98.0, label: "rocking 98 Hz" },
        Marker { at: 103.0, label: "rocking' 103 Hz" },
        Marker { at: 120.0, label: "axial 120 Hz" },
        Marker { at: 125.0, label: "125 Hz" },
        Marker { at: 1450.0, label: "radial 1450 Hz" },
        Marker { at: 1480.0, label: "radial' 1480 Hz" },
    ];
    plot_spectra(
        &dir.join("spectra_crowded.png"),
        "Plate force Fy, crowded markers",
        "Flat-top window, single-sided amplitude (peak) spectrum, Δf = 0.01 Hz",
        &f,
        &series,
        &markers,
    )
    .unwrap();
    assert_png(&dir.join("spectra_crowded.png"));

    let d = time_data();
    let series = [Series { name: "Fz", unit: "N", values: &d.channels[2].2 }];
    let markers = [
        Marker { at: 1.0, label: "ramp-up start" },
        Marker { at: 1.3, label: "jerk limit" },
        Marker { at: 3.0, label: "ramp-up end" },
        Marker { at: 3.1, label: "settled" },
        Marker { at: 20.0, label: "end of run" },
    ];
    plot_time_histories(&dir.join("time_one.png"), "Axial plate force during a shutter stroke", &d.t, &series, &markers).unwrap();

    let (_, f, _) = waterfall_data();
    let speeds = [0.1, 0.25, 0.5, 1.0, 2.0, 2.2];
    let amplitude: Vec<Vec<f64>> = speeds
        .iter()
        .map(|&w| {
            let fs = w / (2.0 * PI);
            f.iter()
                .map(|&f| {
                    1e-6 / (1.0 + f) + 1e-3 * lorentz(f, fs, 0.003) + 1e-4 * lorentz(f, 98.0, 1.0) + 1e-4 * lorentz(f, 300.0 * fs, 0.5)
                })
                .collect()
        })
        .collect();
    let channel = Series { name: "My", unit: "N·m", values: &[] };
    let mut o = orders();
    o.push(OrderLine { label: "ripple nr=3000", hz_per_rad_s: 3000.0 / (2.0 * PI) });
    o.push(OrderLine { label: "300×", hz_per_rad_s: 300.0 / (2.0 * PI) });
    plot_waterfall(&dir.join("waterfall_uneven.png"), "Waterfall of My, uneven speeds", &channel, &speeds, &f, &amplitude, &o, &naturals())
        .unwrap();

    // Both turning directions: order lines follow f = k·|ω|.
    let speeds = [-2.0, -1.0, -0.5, 0.5, 1.0, 2.0];
    let amplitude: Vec<Vec<f64>> = speeds
        .iter()
        .map(|&w: &f64| {
            let fs = w.abs() / (2.0 * PI);
            f.iter().map(|&f| 1e-7 / (1.0 + f) + 1e-4 * lorentz(f, fs, 0.003) + 3e-5 * lorentz(f, 120.0, 1.0)).collect()
        })
        .collect();
    let channel = Series { name: "Fz", unit: "N", values: &[] };
    plot_waterfall(
        &dir.join("waterfall_reversing.png"),
        "Waterfall of Fz, both directions",
        &channel,
        &speeds,
        &f,
        &amplitude,
        &o,
        &naturals(),
    )
    .unwrap();
}
