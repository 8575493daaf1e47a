//! Numerical faults: parameter sets that the integration cannot follow. Each must end in fmi2Discard
//! (the instance stays at its last communication point, fmi2StepFailed) with a message saying why,
//! before any non-finite output; and none may hang.

use crate::common::*;
use fmi2_host::standard::State;
use fmi2_host::{status_name, Instance, DISCARD, OK};

struct Case {
    what: &'static str,
    reals: &'static [(&'static str, f64)],
    integers: &'static [(&'static str, i32)],
    /// Words the discard message must contain.
    words: &'static [&'static str],
}

const CASES: [Case; 4] = [
    Case {
        what: "RK4 at 5 ms, 25× its stability limit",
        reals: &[("solver.max_step", 5e-3)],
        integers: &[("solver.method", 1)],
        words: &["diverged", "solver.max_step"],
    },
    Case {
        what: "bearings 10⁶ times too soft at full speed, RK4 at 1 ms",
        reals: &[("bearing.hertz_constant", 1e4), ("drive.speed", 50.0), ("drive.accel_time", 0.01), ("solver.max_step", 1e-3)],
        integers: &[("solver.method", 1)],
        words: &["diverged"],
    },
    Case {
        what: "a 10 t blade 10 m out at full speed: the shaft leaves its bearings",
        reals: &[("blade.mass", 1e4), ("blade.radius", 10.0), ("drive.speed", 50.0), ("drive.accel_time", 0.01)],
        integers: &[],
        words: &["diverged"],
    },
    Case {
        what: "the same blade with the stiff Rosenbrock solver",
        reals: &[("blade.mass", 1e4), ("blade.radius", 10.0), ("drive.speed", 50.0), ("drive.accel_time", 0.01), ("solver.max_step", 0.1)],
        integers: &[("solver.method", 2)],
        words: &["diverged"],
    },
];

fn outputs_are_finite(fmu: &Instance) -> bool {
    let (status, values) = fmu.get_real(&shutter_model::rotor::outputs::CHANNELS.map(|c| vr(c.name)));
    status == OK && values.iter().all(|v| v.is_finite())
}

#[test]
fn an_integration_that_cannot_be_followed_is_discarded_with_a_message_and_finite_outputs() {
    for case in &CASES {
        let fmu = in_state_with(shutter(), State::StepComplete, "numerics", &|f: &Instance| {
            for (name, value) in case.reals {
                expect(f.set_real(&[vr(name)], &[*value]), OK, f, name);
            }
            for (name, value) in case.integers {
                expect(f.set_integer(&[vr(name)], &[*value]), OK, f, name);
            }
        });
        let (h, mut t) = (1e-2, 0.0);
        let mut status = OK;
        while status == OK && t < 1.0 {
            status = fmu.do_step(t, h);
            if status == OK {
                t += h;
                assert!(outputs_are_finite(&fmu), "{}: non-finite outputs at {t} s before any discard", case.what);
            }
        }
        assert_eq!(status, DISCARD, "{}: {} at {t} s; {:?}", case.what, status_name(status), fmu.messages());
        let message = fmu.last_message();
        for word in case.words {
            assert!(message.contains(word), "{}: '{word}' not in: {message}", case.what);
        }
        assert!(outputs_are_finite(&fmu), "{}: outputs after the discard", case.what);
        assert_eq!(machine_state(&fmu), State::StepFailed);
        let (s, last) = fmu.last_successful_time();
        assert!(s == OK && last == t, "{}: the last successful time {last} is the last communication point {t}", case.what);
        // A master may roll back: the instance is still usable after fmi2Reset.
        expect(fmu.reset(), OK, &fmu, "fmi2Reset after the discard");
    }
}

#[test]
fn extreme_but_valid_inertias_give_an_error_from_the_modal_analysis_not_a_hang() {
    // Found by the fuzzer: a tilt inertia of 5e-324 kg·m² (then rotor.inertia_radial, now composed:
    // a massless blade and a shaft part of that transverse inertia) is inside (0, 1e4], but makes the
    // mass-normalised stiffness infinite, and the eigenvalue iteration on it never returned.
    let fmu = instantiate(shutter(), "modal-extreme");
    let names = [vr("blade.mass"), vr("blade.inertia_normal"), vr("shaft.inertia_transverse")];
    expect(fmu.set_real(&names, &[0.0, 0.0, 5e-324]), OK, &fmu, "a sub-normal inertia");
    expect(fmu.setup_experiment(None, 0.0, None), OK, &fmu, "setup");
    expect(fmu.enter_initialization_mode(), OK, &fmu, "enter");
    let (status, _) = fmu.get_real(&[vr("derived.natural_frequency[1]")]);
    expect(status, fmi2_host::ERROR, &fmu, "the first natural frequency");
    assert!(fmu.last_message().contains("no modal analysis"), "{}", fmu.last_message());
}

#[test]
fn a_pointing_step_too_long_for_its_quadrature_is_discarded_with_the_longest_allowed() {
    // Found by a review of the fuzzer's budget: at the 10⁵ Hz frequency limit a 100 s step inside a
    // long exposure asked for 64 GB of quadrature nodes and aborted the process.
    let info = shutter_fmi::pointing::model_info();
    let vr_of = |name: &str| info.variable_by_name(name).unwrap_or_else(|| panic!("{name}")).value_reference;
    let fmu = instantiate(pointing(), "pointing-long-step");
    expect(fmu.set_real(&[vr_of("mode[1].frequency")], &[1e5]), OK, &fmu, "a 100 kHz mode");
    expect(fmu.set_real(&[vr_of("exposure.duration")], &[1e3]), OK, &fmu, "a 1000 s exposure");
    expect(fmu.setup_experiment(None, 0.0, None), OK, &fmu, "setup");
    expect(fmu.enter_initialization_mode(), OK, &fmu, "enter");
    expect(fmu.exit_initialization_mode(), OK, &fmu, "exit");
    expect(fmu.do_step(0.0, 100.0), DISCARD, &fmu, "a 100 s step");
    assert!(fmu.last_message().contains("quadrature panels"), "{}", fmu.last_message());
    expect(fmu.reset(), OK, &fmu, "the instance recovers");
}
