//! Waterfalls (docs/model.md §9): the ridges sit on the order lines, and the order lines are where the
//! characteristic frequencies say.

use shutter_model::rotor::bearing::cage_ratio;
use shutter_model::rotor::parameters::Parameters;
use shutter_model::analysis::spectrum::{CharacteristicFrequencies, Window};
use shutter_model::analysis::waterfall::{compute, order_lines, WaterfallRun, WaterfallSettings, PAPER_SPEEDS_RAD_S};
use std::f64::consts::PI;
use std::sync::atomic::{AtomicUsize, Ordering};

#[test]
fn order_lines_follow_the_characteristic_frequencies() {
    let mut p = Parameters::default();
    p.drive.ripple_amplitude = 0.02;
    p.drive.ripple_order = 6.0;
    let b = &p.bearing;
    let orders = order_lines(&p);
    for w in PAPER_SPEEDS_RAD_S {
        let cf = CharacteristicFrequencies::new(w, cage_ratio(b), b.balls, b.ball_diameter / b.pitch_diameter * b.contact_angle.cos(), 6.0);
        let at = |label: &str| orders.iter().find(|o| o.label.starts_with(label)).unwrap().hz_per_rad_s * w;
        assert!((at("1×") - cf.shaft_hz).abs() < 1e-15);
        assert!((at("2×") - 2.0 * cf.shaft_hz).abs() < 1e-15);
        assert!((at("cage") - cf.cage_hz).abs() < 1e-15);
        assert!((at("BPFO") - cf.ball_pass_outer_hz).abs() < 1e-15);
        assert!((at("ripple") - cf.ripple_hz).abs() < 1e-15);
    }
    assert!(order_lines(&Parameters::default()).iter().all(|o| !o.label.starts_with("ripple")), "no ripple line without ripple");
}

#[test]
fn the_imbalance_ridge_lies_on_the_one_times_order_line() {
    // Speeds 1 and 2 rad/s with a record of one revolution at 1 rad/s (two at 2 rad/s): the 1× line
    // falls on bin 1 and bin 2, where a Hann window reads the amplitude m_p r ω² exactly.
    let p = Parameters::default();
    let speeds = [1.0, 2.0];
    let settings = WaterfallSettings { run: WaterfallRun::Constant, settle_s: 1.0, record_s: 2.0 * PI, sample_rate_hz: 64.0, window: Window::Hann };
    let finished = AtomicUsize::new(0);
    let wf = compute(&p, &speeds, &settings, &|| {
        finished.fetch_add(1, Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(finished.load(Ordering::Relaxed), speeds.len(), "progress reported once per speed");
    let one_x = wf.orders.iter().find(|o| o.label.starts_with("1×")).unwrap().hz_per_rad_s;
    let df = wf.frequency_hz[1] - wf.frequency_hz[0];
    for (i, w) in speeds.iter().enumerate() {
        for ch in [1, 2] {
            let row = &wf.amplitude[ch][i];
            let k = (1..row.len()).max_by(|a, b| row[*a].total_cmp(&row[*b])).unwrap();
            assert!((wf.frequency_hz[k] - one_x * w).abs() < 0.5 * df, "ridge at {} Hz, 1× at {} Hz", wf.frequency_hz[k], one_x * w);
            let expected = p.blade.mass * p.blade.radius * w * w;
            // The record is 2π s sampled at 64 Hz: 402 samples, 1e-3 off an exact revolution.
            assert!((row[k] - expected).abs() < 2e-3 * expected, "amplitude {} vs {expected}", row[k]);
        }
    }
    // The natural frequencies of §8 come with it, for the vertical lines.
    assert_eq!(wf.natural_frequencies_hz.len(), 5);
    assert!((wf.natural_frequencies_hz[1] - 120.0).abs() < 0.1);
}

#[test]
fn bad_waterfall_settings_are_refused_with_the_value() {
    let p = Parameters::default();
    let base = WaterfallSettings::default();
    let cases = [
        (WaterfallSettings { record_s: -1.0, ..base }, "record"),
        (WaterfallSettings { sample_rate_hz: 0.0, ..base }, "sample rate"),
        (WaterfallSettings { record_s: 0.001, sample_rate_hz: 100.0, ..base }, "samples"),
    ];
    for (settings, word) in cases {
        let e = compute(&p, &[1.0], &settings, &|| {}).unwrap_err().to_string();
        assert!(e.contains(word), "{e}");
    }
    let e = compute(&p, &[80.0], &base, &|| {}).unwrap_err().to_string();
    assert!(e.contains("80"), "{e}");
    assert!(compute(&p, &[], &base, &|| {}).is_err());
}
