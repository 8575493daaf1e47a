//! The chain without FMI (`shutter_model::pointing::chain`): what the co-simulation engines are checked against.

use shutter_model::pointing::chain::{run, CHAIN_COLUMNS};
use shutter_model::pointing::{encircled_energy_radius, optical_covariance, PointingParameters};
use shutter_model::rotor::drive::SpeedProfile;
use shutter_model::rotor::outputs::channel_index;
use shutter_model::{Parameters, Simulation};

#[test]
fn no_disturbance_gives_no_line_of_sight_and_no_jitter() {
    let mut shutter = Parameters::default();
    shutter.blade.mass = 0.0;
    shutter.bearing.cage_imbalance = 0.0;
    let pointing = PointingParameters::default();
    let samples = run(&shutter, &pointing, 0.5, 1e-3, 1e-4).unwrap();
    // Zero up to what the shutter's round-off leaves on the plate (the cancelling 19 N ball loads and
    // the adaptive solver's tolerance give ≲ 1e-7 N): 1e-9 mas, against ~2 mas for the default stroke.
    for s in &samples {
        assert!(s.los_arcsec.iter().all(|v| v.abs() < 1e-12), "t = {}: {:?}", s.time_s, s.los_arcsec);
        assert!(s.rms_arcsec.iter().all(|v| v.abs() < 1e-12), "t = {}: {:?}", s.time_s, s.rms_arcsec);
    }
    // Only the optics remain: R_EE80 is the optical one, the image round.
    let last = samples.last().unwrap();
    let optics = encircled_energy_radius(optical_covariance(pointing.optics_ree80_arcsec), 0.8);
    assert!((last.ree80_arcsec - optics).abs() < 1e-12 && last.ellipticity.abs() < 1e-9);
}

#[test]
fn doubling_the_blade_imbalance_doubles_the_quasi_static_line_of_sight() {
    // Slow ramps (0.3 s, no impulse to speak of) and a long hold: at t = 1.6 s the line of sight is
    // the quasi-static response to m_p r ω², which is linear in m_p; the Hertz contacts are linear to
    // ~(Δ/δ₀) ≈ 1e-3 at these loads.
    let mut base = Parameters::default();
    base.drive.accel_time = 0.3;
    base.drive.decel_time = 0.3;
    base.bearing.cage_imbalance = 0.0;
    let mut double = base.clone();
    double.blade.mass *= 2.0;
    let pointing = PointingParameters::default();
    let at = |p: &Parameters| run(p, &pointing, 1.6, 1e-3, 1e-4).unwrap().last().unwrap().los_arcsec;
    let (one, two) = (at(&base), at(&double));
    for i in 0..2 {
        assert!(one[i].abs() > 1e-6, "a measurable quasi-static LOS: {one:?}");
        assert!((two[i] / one[i] - 2.0).abs() < 1e-2, "LOS {i}: {} vs {}", two[i], one[i]);
    }
}

/// The samples fall on the output grid, from 0 to the stop time, and carry the shutter's plate loads
/// there: those of the shutter simulated alone and sampled on the same grid (to the adaptive
/// solver's tolerance, which stops on different points in the two runs).
#[test]
fn the_samples_are_on_the_output_grid_with_the_shutters_plate_loads() {
    let shutter = Parameters::default();
    let (stop, output, inner) = (0.2, 2e-3, 2.5e-4);
    let samples = run(&shutter, &PointingParameters::default(), stop, output, inner).unwrap();
    assert_eq!(samples.len(), 101);
    let alone = Simulation::new(&shutter, SpeedProfile::trapezoid(&shutter.drive)).unwrap().run_sampled(stop, output).unwrap();
    let names = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];
    let channels: Vec<Vec<f64>> = names.iter().map(|n| alone.channel(channel_index(n).unwrap())).collect();
    let peaks: Vec<f64> = channels.iter().map(|c| c.iter().fold(0.0f64, |m, v| m.max(v.abs()))).collect();
    for (k, s) in samples.iter().enumerate() {
        assert!((s.time_s - k as f64 * output).abs() <= 1e-12, "sample {k} at {} s", s.time_s);
        for (j, (channel, peak)) in channels.iter().zip(&peaks).enumerate() {
            assert!(
                (s.loads[j] - channel[k]).abs() <= 1e-5 * peak,
                "{} at {} s: {} in the chain, {} alone",
                names[j],
                s.time_s,
                s.loads[j],
                channel[k]
            );
        }
    }
}

/// The loads reach the pointing model as straight lines between inner samples, which it integrates
/// exactly: the line of sight converges as h² in the inner step (a load held over each step, or a
/// wrong slope, converges as h or not at all).
#[test]
fn the_line_of_sight_converges_as_the_square_of_the_inner_step() {
    let shutter = Parameters::default();
    let pointing = PointingParameters::default();
    let (stop, output) = (0.12, 4e-3);
    let los =
        |inner: f64| -> Vec<f64> { run(&shutter, &pointing, stop, output, inner).unwrap().iter().flat_map(|s| s.los_arcsec).collect() };
    let reference = los(2.5e-5);
    let error = |inner: f64| los(inner).iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let (coarse, fine) = (error(4e-4), error(2e-4));
    let peak = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(fine < 1e-2 * peak, "LOS error {fine} arcsec at 0.2 ms against a peak of {peak}");
    let order = (coarse / fine).log2();
    assert!((1.7..2.3).contains(&order), "the LOS error falls from {coarse} to {fine} arcsec when the step halves: order {order}");
}

/// A CSV row is the sample in the order of CHAIN_COLUMNS.
#[test]
fn a_row_is_the_sample_in_column_order() {
    let samples = run(&Parameters::default(), &PointingParameters::default(), 0.3, 1e-3, 1e-4).unwrap();
    // A sample during a ramp, where every field is distinct from 0.
    let s = samples
        .iter()
        .find(|s| s.loads.iter().chain(&s.los_arcsec).chain(&s.rms_arcsec).all(|v| *v != 0.0))
        .expect("a sample during the start ramp");
    let row = s.to_row();
    let at = |name: &str| row[CHAIN_COLUMNS.iter().position(|c| *c == name).unwrap()];
    assert_eq!(at("time"), s.time_s);
    for (j, name) in ["Fx", "Fy", "Fz", "Mx", "My", "Mz"].iter().enumerate() {
        assert_eq!(at(name), s.loads[j], "{name}");
    }
    assert_eq!([at("los.x"), at("los.y")], s.los_arcsec);
    assert_eq!([at("jitter.rms_x"), at("jitter.rms_y")], s.rms_arcsec);
    assert_eq!([at("psf.ree80"), at("psf.ellipticity")], [s.ree80_arcsec, s.ellipticity]);
    assert_eq!([at("psf.ree80_ok"), at("psf.ellipticity_ok")], [s.ree80_ok as u8 as f64, s.ellipticity_ok as u8 as f64]);
}

#[test]
fn bad_chain_steps_are_refused() {
    let shutter = Parameters::default();
    let pointing = PointingParameters::default();
    for (stop, output, inner, what) in [
        (0.1, 1e-3, 3e-4, "1 ms is not a multiple of 0.3 ms"),
        (0.1, 1e-3, 1e-3 / 3.0 * (1.0 + 1e-6), "1 ms is three inner steps but for 1e-9 s"),
        (-1.0, 1e-3, 1e-4, "a negative stop time"),
        (0.0, 1e-3, 1e-4, "a stop time of 0"),
        (f64::NAN, 1e-3, 1e-4, "a stop time of NaN"),
        (0.1, 0.0, 1e-4, "an output step of 0"),
        (0.1, 1e-3, 0.0, "an inner step of 0"),
        (0.1, -1e-3, -1e-4, "negative steps"),
    ] {
        let message = match run(&shutter, &pointing, stop, output, inner) {
            Ok(samples) => panic!("{what}: accepted, {} samples", samples.len()),
            Err(e) => e.to_string(),
        };
        assert!(message.contains("multiple of the inner step"), "{what}: {message}");
    }
    // The inner step may be the output step itself.
    assert_eq!(run(&shutter, &pointing, 0.01, 1e-3, 1e-3).unwrap().len(), 11);
}

/// The figures of a study are those of the recorded chain: its last sample's pointing figures, and
/// the largest |F| and |M| over its samples when the record keeps every coupling step.
#[test]
fn the_figures_are_the_recorded_chains_peaks_and_last_values() {
    use shutter_model::pointing::chain::figures;
    let shutter = Parameters::default();
    let pointing = PointingParameters::default();
    let (stop, step) = (0.3, 2.5e-4);
    let samples = run(&shutter, &pointing, stop, step, step).unwrap();
    let f = figures(&shutter, &pointing, stop, step).unwrap();
    let last = samples.last().unwrap();
    assert_eq!(f.rms_arcsec, last.rms_arcsec);
    assert_eq!(
        (f.ree80_arcsec, f.ellipticity, f.ree80_ok, f.ellipticity_ok),
        (last.ree80_arcsec, last.ellipticity, last.ree80_ok, last.ellipticity_ok)
    );
    let norm = |v: &[f64]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let peak_force = samples.iter().map(|s| norm(&s.loads[..3])).fold(0.0, f64::max);
    let peak_moment = samples.iter().map(|s| norm(&s.loads[3..])).fold(0.0, f64::max);
    assert_eq!((f.peak_force_n, f.peak_moment_n_m), (peak_force, peak_moment));
    assert!(peak_force > 5.0 && peak_moment > 1.0, "the start impact is in the first 0.3 s");
    // A stop time off the coupling grid is refused, not rounded.
    assert!(figures(&shutter, &pointing, 0.3001, step).unwrap_err().to_string().contains("multiple of the step"));
}
