//! Waterfalls (docs/model.md §9): the ridges sit on the order lines, and the order lines are where the
//! characteristic frequencies say.

use shutter_model::analysis::spectrum::{CharacteristicFrequencies, Window};
use shutter_model::analysis::waterfall::{
    check, compute, order_amplitude, order_lines, tracking_period_hz, Order, Waterfall, WaterfallRun, WaterfallSettings, PAPER_SPEEDS_RAD_S,
};
use shutter_model::rotor::bearing::cage_ratio;
use shutter_model::rotor::parameters::Parameters;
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
    let settings =
        WaterfallSettings { run: WaterfallRun::Constant, settle_s: 1.0, record_s: 2.0 * PI, sample_rate_hz: 64.0, window: Window::Hann };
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
    assert!((wf.natural_frequencies_hz[1] - 119.71).abs() < 0.02, "{}", wf.natural_frequencies_hz[1]);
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

/// A waterfall of made-up numbers: speeds of 1 and 2 rev/s, a 0.5 Hz grid of 8 bins (0 … 3.5 Hz),
/// the amplitude of each channel, speed and bin given by `amplitude_of`.
fn synthetic(amplitude_of: impl Fn(usize, usize, usize) -> f64) -> Waterfall {
    let speeds_rad_s = vec![2.0 * PI, 4.0 * PI];
    let bins = 8;
    Waterfall {
        amplitude: (0..6)
            .map(|ch| (0..speeds_rad_s.len()).map(|i| (0..bins).map(|k| amplitude_of(ch, i, k)).collect()).collect())
            .collect(),
        speeds_rad_s,
        frequency_hz: (0..bins).map(|k| 0.5 * k as f64).collect(),
        orders: [("1×", 1.0), ("2.6×", 2.6), ("10×", 10.0)]
            .map(|(label, per_rev)| Order { label: label.into(), hz_per_rad_s: per_rev / (2.0 * PI) })
            .to_vec(),
        natural_frequencies_hz: vec![3.0, 5.0, 5.0 * (1.0 + 1e-9), 5.0 * (1.0 + 1e-3), 7.0, 1e3, 1e3 * (1.0 + 1e-7)],
        settings: WaterfallSettings::default(),
        order_amplitudes: Vec::new(),
    }
}

#[test]
fn repeated_natural_frequencies_are_listed_once() {
    // Equal to 1e-6 of the frequency (the two radial modes of a symmetric rotor) is one line, at 5 Hz
    // as at 1 kHz; 1e-3 apart is two.
    assert_eq!(synthetic(|_, _, _| 0.0).distinct_natural_frequencies_hz(), [3.0, 5.0, 5.0 * (1.0 + 1e-3), 7.0, 1e3]);
}

#[test]
fn an_order_is_read_at_its_own_frequency_over_whole_periods() {
    // 0.119 Hz (1× at 0.75 rad/s) between the 0.100 and 0.125 Hz bins of a 40 s record at 64 Hz,
    // beside its 2× line ten times stronger and an offset: each read at its amplitude.
    let (fs, n) = (64.0, 40 * 64);
    let f1 = 0.75 / (2.0 * PI);
    let x: Vec<f64> =
        (0..n).map(|i| i as f64 / fs).map(|t| 3.0 + 0.0658 * (2.0 * PI * f1 * t + 0.3).sin() + 0.658 * (4.0 * PI * f1 * t).cos()).collect();
    let (one, periods) = order_amplitude(&x, fs, f1, f1);
    assert_eq!(periods, 4, "40 s hold 4.77 revolutions at 0.119 Hz");
    assert!((one / 0.0658 - 1.0).abs() < 1e-3, "{one}");
    let (two, periods) = order_amplitude(&x, fs, 2.0 * f1, f1);
    assert_eq!(periods, 4);
    assert!((two / 0.658 - 1.0).abs() < 1e-3, "{two}");
    // Over whole periods of the 2× line itself the 1× line, 4.5 of its cycles, would leak in.
    let (biased, _) = order_amplitude(&x, fs, 2.0 * f1, 2.0 * f1);
    assert!((biased / 0.658 - 1.0).abs() > 1e-3, "{biased}");
    // Shorter than a period: read over the whole record, and said so.
    assert_eq!(order_amplitude(&x[..64], fs, f1, f1).1, 0);
}

#[test]
fn the_1x_order_is_the_quasi_static_imbalance_force_at_all_eight_speeds() {
    // Far below the modes the plate reads the blade's rotating imbalance, m_p r ω², in Fy and Fz.
    let p = Parameters::default();
    let speeds = [0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0];
    let wf = compute(&p, &speeds, &WaterfallSettings::default(), &|| {}).unwrap();
    for row in wf.order_amplitudes.iter().filter(|r| r.order == "1× shaft") {
        let want = p.blade.mass * p.blade.radius * row.speed_rad_s * row.speed_rad_s;
        for ch in [1, 2] {
            let got = row.amplitude[ch];
            assert!((got / want - 1.0).abs() < 0.005, "ω = {}: channel {ch} reads {got}, m_p r ω² = {want}", row.speed_rad_s);
        }
        assert!((row.frequency_hz - row.speed_rad_s / (2.0 * PI)).abs() < 1e-15 && row.periods >= 1);
    }
}

#[test]
fn the_cage_order_of_a_cage_only_rotor_is_the_cages_imbalance_force() {
    // Without the blade's imbalance the plate reads the two cages' U_b (κ_c ω)², in phase.
    let mut p = Parameters::default();
    p.set("blade.mass", 0.0).unwrap();
    p.set("bearing.cage_imbalance", 1e-4).unwrap();
    let kappa = shutter_model::rotor::bearing::cage_ratio(&p.bearing);
    let wf = compute(&p, &[1.0, 2.0], &WaterfallSettings::default(), &|| {}).unwrap();
    for row in wf.order_amplitudes.iter().filter(|r| r.order.starts_with("cage")) {
        let cage = kappa * row.speed_rad_s;
        let want = 2.0 * 1e-4 * cage * cage;
        assert!(row.periods >= 2, "{row:?}");
        for ch in [1, 2] {
            let got = row.amplitude[ch];
            assert!((got / want - 1.0).abs() < 0.005, "ω = {}: channel {ch} reads {got}, 2 U_b (κ_c ω)² = {want}", row.speed_rad_s);
        }
    }
}

#[test]
fn a_channel_at_round_off_beside_its_siblings_has_nothing_to_show() {
    // Peaks above DC: forces Fx 1e-10, Fy 1, Fz 0.5; moments Mx 1e-11 with a DC bin of 5 (DC is not
    // a spectrum line), My exactly 1e-9 of Mz, Mz 1e-3. Fx is below 1e-9 of Fy: round-off. Mx and
    // My are measured against their own sibling Mz, so they stay, though far below the forces; My
    // sits on the threshold, which is still shown. Counting DC, Mx's 5 would hide My.
    let peaks = [1e-10, 1.0, 0.5, 1e-11, 1e-9 * 1e-3, 1e-3];
    let wf = synthetic(|ch, i, k| match (ch, k) {
        (3, 0) => 5.0,
        (_, 4) if i == 1 => peaks[ch],
        (_, 2) => 0.5 * peaks[ch],
        _ => 0.0,
    });
    let shown: Vec<bool> = (0..6).map(|ch| !wf.is_round_off(ch)).collect();
    assert_eq!(shown, [false, true, true, true, true, true]);
}

#[test]
fn the_settings_limits_and_the_record_each_speed_gets() {
    // The shortest record (16 samples) with no settling is allowed, and each run gives exactly the
    // record asked for: 16 samples at 64 Hz, so bins every 64/16 = 4 Hz up to Nyquist. At 10 rad/s
    // the ball pass (3.72 × 10/2π = 5.9 Hz) lies above the first bin.
    let p = Parameters::default();
    let short = WaterfallSettings { settle_s: 0.0, record_s: 0.25, sample_rate_hz: 64.0, ..WaterfallSettings::default() };
    let wf = compute(&p, &[10.0], &short, &|| {}).unwrap();
    assert_eq!(wf.frequency_hz.len(), 16 / 2 + 1);
    assert_eq!(wf.frequency_hz[1] - wf.frequency_hz[0], 4.0);
    assert!(compute(&p, &[10.0], &WaterfallSettings { settle_s: -1e-9, ..short }, &|| {}).is_err(), "settling before t = 0");
    // At 1 rad/s every order lies below 4 Hz, in the DC bin: refused, with the record that would
    // resolve the highest one (1/f of the ball pass), and that record is accepted.
    let ball_pass_hz = order_lines(&p).iter().map(|o| o.hz_per_rad_s).fold(0.0, f64::max);
    let needed_s = 1.0 / ball_pass_hz;
    let e = compute(&p, &[10.0, 1.0], &short, &|| {}).unwrap_err().to_string();
    assert!(e.contains("DC bin") && e.contains(&format!("need record length ≥ {needed_s:.4} s")), "{e}");
    let resolved = WaterfallSettings { record_s: needed_s * 1.01, ..short };
    assert!(check(&p, &[1.0], &resolved).is_ok());
    assert!(check(&p, &[1.0], &WaterfallSettings { record_s: needed_s * 0.99, ..short }).is_err());
    // Speeds are 0 < |ω| ≤ 50: a standing shaft has no waterfall line.
    let e = compute(&p, &[0.0], &short, &|| {}).unwrap_err().to_string();
    assert!(e.contains("speed") && e.contains("= 0"), "{e}");
    assert!(compute(&p, &[-50.0], &short, &|| {}).is_ok());
    // Messages show the value given: a speed beyond the range in the negative direction is named
    // as it was written, and a settling time of 0 is within "0 ≤ value".
    let e = check(&p, &[-60.0], &short).unwrap_err().to_string();
    assert!(e.contains("= -60") && e.contains("-50 ≤ value ≤ 50"), "{e}");
    let e = check(&p, &[1.0], &WaterfallSettings { settle_s: -1.0, ..resolved }).unwrap_err().to_string();
    assert!(e.contains("settle time [s] = -1 ") && e.contains("0 ≤ value"), "{e}");
    // Each setting is refused by its own name, at and beyond each end of its range.
    for record_s in [0.0, -1.0, f64::NAN, 1.0001e4] {
        let e = check(&p, &[1.0], &WaterfallSettings { record_s, ..resolved }).unwrap_err().to_string();
        assert!(e.contains("record length [s]") && e.contains("0 < value ≤ 10000"), "{record_s}: {e}");
    }
    for sample_rate_hz in [0.0, -64.0, f64::INFINITY, 1.0001e6] {
        let e = check(&p, &[1.0], &WaterfallSettings { sample_rate_hz, ..resolved }).unwrap_err().to_string();
        assert!(e.contains("sample rate [Hz]") && e.contains("0 < value ≤ 1e6"), "{sample_rate_hz}: {e}");
    }
    assert!(check(&p, &[1.0], &WaterfallSettings { record_s: 1e4, sample_rate_hz: 64.0, ..resolved }).is_ok());
}

#[test]
fn shaft_orders_are_tracked_over_revolutions_and_the_others_over_their_own_periods() {
    let p = Parameters::default();
    let w = -0.75; // either direction
    let revolution = 0.75 / (2.0 * PI);
    for order in order_lines(&p) {
        let own = order.hz_per_rad_s * 0.75;
        let period = tracking_period_hz(order.hz_per_rad_s, w);
        if order.label.ends_with("shaft") {
            assert_eq!(period, revolution, "{}", order.label);
        } else {
            assert_eq!(period, own, "{}", order.label);
        }
    }
    // An order a hair off a whole one is its own; half an order is not the shaft's either; the
    // ripple's whole n_r is.
    for k in [2.0000001, 0.5] {
        let hz_per_rad_s = k / (2.0 * PI);
        assert_eq!(tracking_period_hz(hz_per_rad_s, w), hz_per_rad_s * 0.75, "{k}×");
    }
    assert_eq!(tracking_period_hz(7.0 / (2.0 * PI), w), revolution);
}
