//! The FMU as an importer sees it: `libfmu_models.so` loaded with `dlopen` by the project's importer
//! crate (fmi2-host: libloading through the bindings of fmi-sys), driven only through its exported
//! fmi2* C functions, with a logger callback. The test makes sure the release workspace is built
//! (cargo decides whether anything is stale) and takes the library and the `shutter-fmu` executable
//! from cargo's own artifact report, so CARGO_TARGET_DIR and build.target-dir are respected. The
//! misuse of the C API (every illegal call, bad value and fault) is in crates/fmu-faults.

#![allow(non_upper_case_globals)]

use fmi2_host::sys::*;
use fmi2_host::{Instance, Instantiation, Library};
use shutter_fmi::shutter::{guid, value_reference};
use shutter_model::rotor::drive::SpeedProfile;
use shutter_model::rotor::outputs::{channel_index, CHANNELS, CHANNEL_COUNT, PLATE_CHANNELS};
use shutter_model::{Parameters, Simulation};
use std::ffi::c_char;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

const OK: fmi2Status = fmi2Status_fmi2OK;
const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
const ERROR: fmi2Status = fmi2Status_fmi2Error;

// ---- building and loading ----------------------------------------------------------------------

struct Artifacts {
    library: PathBuf,
    cli: PathBuf,
}

/// Builds the release workspace once per test process (cargo decides whether anything is stale)
/// and takes the FMU library and the `shutter-fmu` executable from cargo's artifact report.
fn artifacts() -> &'static Artifacts {
    static ARTIFACTS: OnceLock<Artifacts> = OnceLock::new();
    ARTIFACTS.get_or_init(|| {
        let built = fmi2_host::build_release(Path::new(env!("CARGO_MANIFEST_DIR")), &[]).unwrap_or_else(|e| panic!("{e}"));
        let find = |target, kind| fmi2_host::find_artifact(&built, target, kind).unwrap_or_else(|e| panic!("{e}")).path.clone();
        Artifacts { library: find("fmu_models", "cdylib"), cli: find("shutter-fmu", "bin") }
    })
}

/// The FMU library, loaded once (dlopen) for the whole process, as an importer would.
fn lib() -> &'static Library {
    static LIB: OnceLock<&'static Library> = OnceLock::new();
    LIB.get_or_init(|| {
        fmi2_host::record_messages();
        Library::load_static(&artifacts().library).unwrap_or_else(|e| panic!("{e}"))
    })
}

/// Messages logged by one instance (by its unique instance name): level and text.
fn log_of(instance: &str) -> Vec<(log::Level, String)> {
    fmi2_host::messages_of(instance).into_iter().map(|m| (m.level, m.text)).collect()
}

fn unique(prefix: &str) -> String {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    format!("{prefix}-{}", COUNTER.fetch_add(1, Ordering::Relaxed))
}

// ---- one FMU instance, through the C functions only ------------------------------------------

fn vr(name: &str) -> u32 {
    value_reference(name).unwrap_or_else(|| panic!("the FMU has no variable '{name}'"))
}

fn output_vrs() -> Vec<u32> {
    CHANNELS.iter().map(|c| vr(c.name)).collect()
}

type Sample = [f64; CHANNEL_COUNT];

/// An instance of the importer crate, addressed by variable names of this model.
struct Fmu {
    instance: Instance<'static>,
}

impl Fmu {
    fn instantiate(name: &str, guid: &str) -> Option<Fmu> {
        Fmu::instantiate_as(name, guid, fmi2Type_fmi2CoSimulation)
    }

    fn instantiate_as(name: &str, guid: &str, kind: fmi2Type) -> Option<Fmu> {
        let how = Instantiation { kind, ..Instantiation::co_simulation(name, guid) };
        Instance::instantiate(lib(), &how).map(|instance| Fmu { instance })
    }

    fn new(prefix: &str) -> Fmu {
        let name = unique(prefix);
        Fmu::instantiate(&name, guid()).unwrap_or_else(|| panic!("fmi2Instantiate returned NULL: {:?}", log_of(&name)))
    }

    /// The raw entry points and component, for the calls the importer crate does not wrap.
    fn raw(&self) -> (&Fmi2Binding, fmi2Component) {
        (self.instance.lib().raw(), self.instance.component())
    }

    fn log(&self) -> Vec<(log::Level, String)> {
        log_of(self.instance.name())
    }

    fn last_log(&self) -> String {
        self.instance.last_message()
    }

    fn setup(&self, start: f64, stop: Option<f64>) -> fmi2Status {
        self.instance.setup_experiment(None, start, stop)
    }

    fn enter_init(&self) -> fmi2Status {
        self.instance.enter_initialization_mode()
    }

    fn exit_init(&self) -> fmi2Status {
        self.instance.exit_initialization_mode()
    }

    fn terminate(&self) -> fmi2Status {
        self.instance.terminate()
    }

    fn reset(&self) -> fmi2Status {
        self.instance.reset()
    }

    fn set_reals(&self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        self.instance.set_real(vrs, values)
    }

    fn set_real(&self, name: &str, value: f64) -> fmi2Status {
        self.set_reals(&[vr(name)], &[value])
    }

    fn get_reals(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        self.instance.get_real(vrs)
    }

    fn get_real(&self, name: &str) -> f64 {
        let (status, v) = self.get_reals(&[vr(name)]);
        assert_eq!(status, OK, "fmi2GetReal({name}): {}", self.last_log());
        v[0]
    }

    fn set_integer(&self, name: &str, value: i32) -> fmi2Status {
        self.instance.set_integer(&[vr(name)], &[value])
    }

    fn get_integer(&self, name: &str) -> i32 {
        let (status, v) = self.instance.get_integer(&[vr(name)]);
        assert_eq!(status, OK, "fmi2GetInteger({name}): {}", self.last_log());
        v[0]
    }

    fn set_derivative(&self, name: &str, order: i32, value: f64) -> fmi2Status {
        self.instance.set_real_input_derivatives(&[vr(name)], &[order], &[value])
    }

    fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        self.instance.do_step(t, h)
    }

    /// All outputs in one fmi2GetReal call, in channel order.
    fn outputs(&self) -> Sample {
        let (status, v) = self.get_reals(&output_vrs());
        assert_eq!(status, OK, "fmi2GetReal(outputs): {}", self.last_log());
        v.try_into().unwrap()
    }

    fn last_successful_time(&self) -> (fmi2Status, f64) {
        self.instance.last_successful_time()
    }

    fn get_state(&self, state: &mut fmi2FMUstate) -> fmi2Status {
        self.instance.get_fmu_state(state)
    }

    fn set_state(&self, state: fmi2FMUstate) -> fmi2Status {
        self.instance.set_fmu_state(state)
    }

    fn free_state(&self, state: &mut fmi2FMUstate) -> fmi2Status {
        self.instance.free_fmu_state(state)
    }

    fn serialize(&self, state: fmi2FMUstate) -> Vec<u8> {
        let bytes = self.instance.serialize_fmu_state(state).unwrap_or_else(|s| panic!("serializing: {s}: {}", self.last_log()));
        assert!(!bytes.is_empty());
        bytes
    }

    fn deserialize(&self, bytes: &[u8], state: &mut fmi2FMUstate) -> fmi2Status {
        self.instance.deserialize_fmu_state(bytes, state)
    }
}

fn ok(status: fmi2Status, fmu: &Fmu, what: &str) {
    assert_eq!(status, OK, "{what} returned {status}: {}", fmu.last_log());
}

fn error(status: fmi2Status, fmu: &Fmu, what: &str) {
    assert_eq!(status, ERROR, "{what} should be fmi2Error, returned {status}; log {:?}", fmu.log());
}

// ---- the experiment --------------------------------------------------------------------------

/// Communication points t₀ = 0, t_{k+1} = t_k + h_k with variable steps, summed as a master does.
fn grid(steps: &[f64], n: usize) -> Vec<f64> {
    let mut t = vec![0.0];
    for k in 0..n {
        let last = *t.last().unwrap();
        t.push(last + steps[k % steps.len()]);
    }
    t
}

/// A piecewise-linear speed signal whose corners are communication points: value and slope of
/// the piece that starts at t.
#[derive(Clone)]
struct Signal {
    corners: Vec<(f64, f64)>,
}

impl Signal {
    fn at(&self, t: f64) -> (f64, f64) {
        let c = &self.corners;
        if t < c[0].0 {
            return (c[0].1, 0.0);
        }
        match c.windows(2).find(|w| w[0].0 <= t && t < w[1].0) {
            Some(w) => {
                let slope = (w[1].1 - w[0].1) / (w[1].0 - w[0].0);
                (w[0].1 + slope * (t - w[0].0), slope)
            }
            None => (c[c.len() - 1].1, 0.0),
        }
    }
}

/// Parameter start values of an experiment (Real and Integer by name) and its speed input.
#[derive(Clone)]
struct Setup {
    reals: Vec<(&'static str, f64)>,
    integers: Vec<(&'static str, i32)>,
    signal: Signal,
}

impl Setup {
    fn parameters(&self) -> Parameters {
        let mut p = Parameters::default();
        for (name, value) in &self.reals {
            p.set(name, *value).unwrap();
        }
        for (name, value) in &self.integers {
            p.set(name, *value as f64).unwrap();
        }
        p
    }
}

/// instantiate → setupExperiment → start values → enter/exit initialisation, as an importer does.
fn start(fmu: &Fmu, setup: &Setup, stop: f64) {
    ok(fmu.setup(0.0, Some(stop)), fmu, "fmi2SetupExperiment");
    ok(fmu.set_integer("drive.source", 0), fmu, "fmi2SetInteger(drive.source)");
    for (name, value) in &setup.integers {
        ok(fmu.set_integer(name, *value), fmu, name);
    }
    for (name, value) in &setup.reals {
        ok(fmu.set_real(name, *value), fmu, name);
    }
    ok(fmu.set_real("omega", setup.signal.at(0.0).0), fmu, "fmi2SetReal(omega)");
    ok(fmu.enter_init(), fmu, "fmi2EnterInitializationMode");
    ok(fmu.exit_init(), fmu, "fmi2ExitInitializationMode");
}

/// One master step at t_k: the input and its slope for the coming step, the outputs at t_k, then
/// fmi2DoStep. Returns the outputs read at t_k.
fn master_step(fmu: &Fmu, signal: &Signal, t: f64, h: f64) -> Sample {
    let (omega, slope) = signal.at(t);
    ok(fmu.set_real("omega", omega), fmu, "fmi2SetReal(omega)");
    ok(fmu.set_derivative("omega", 1, slope), fmu, "fmi2SetRealInputDerivatives");
    let sample = fmu.outputs();
    ok(fmu.do_step(t, h), fmu, &format!("fmi2DoStep({t}, {h})"));
    sample
}

/// Outputs at every communication point of `times` (the last one read after the last step).
fn run_fmu(fmu: &Fmu, signal: &Signal, times: &[f64]) -> Vec<Sample> {
    let mut samples: Vec<Sample> = times.windows(2).map(|w| master_step(fmu, signal, w[0], w[1] - w[0])).collect();
    samples.push(fmu.outputs());
    samples
}

/// The same experiment in the library itself: a speed table through the signal's corners,
/// advanced to the same communication points with the loads' step means, as the FMU advances.
fn run_library(setup: &Setup, times: &[f64]) -> Vec<Sample> {
    let profile = SpeedProfile::table(setup.signal.corners.clone()).unwrap();
    let mut sim = Simulation::new(&setup.parameters(), profile).unwrap();
    let mut samples = vec![sim.outputs().to_array()];
    for &t in &times[1..] {
        sim.advance_to_with_impulse(t).unwrap();
        samples.push(sim.outputs().to_array());
    }
    samples
}

fn full_run(prefix: &str, setup: &Setup, times: &[f64]) -> Vec<Sample> {
    let fmu = Fmu::new(prefix);
    start(&fmu, setup, *times.last().unwrap());
    let samples = run_fmu(&fmu, &setup.signal, times);
    ok(fmu.terminate(), &fmu, "fmi2Terminate");
    samples
}

fn reference_setup() -> (Setup, Vec<f64>) {
    // Alternating 1 ms and 2.5 ms steps; ramp 0 → 0.75 rad/s, hold, ramp down to 0.4 rad/s, hold.
    let times = grid(&[1e-3, 2.5e-3], 200);
    let setup = Setup {
        reals: vec![("blade.mass", 0.8), ("bearing.preload", 60.0)],
        integers: vec![],
        signal: Signal { corners: vec![(times[0], 0.0), (times[40], 0.75), (times[120], 0.75), (times[160], 0.4)] },
    };
    (setup, times)
}

fn assert_agrees_with_library(samples: &[Sample], reference: &[Sample], relative: f64, what: &str) {
    assert_eq!(samples.len(), reference.len());
    for c in 0..CHANNEL_COUNT {
        let peak = reference.iter().map(|s| s[c].abs()).fold(0.0, f64::max);
        let worst = samples.iter().zip(reference).map(|(a, b)| (a[c] - b[c]).abs()).fold(0.0, f64::max);
        assert!(
            worst <= relative * peak.max(f64::MIN_POSITIVE),
            "{what}, {}: FMU and library differ by {worst:e} (peak {peak:e})",
            CHANNELS[c].name
        );
    }
}

fn assert_bit_identical(a: &[Sample], b: &[Sample], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: sample counts");
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        for c in 0..CHANNEL_COUNT {
            assert!(x[c].to_bits() == y[c].to_bits(), "{what}: sample {k}, {}: {:e} != {:e}", CHANNELS[c].name, x[c], y[c]);
        }
    }
}

// ---- 1. lifecycle and agreement with the library ------------------------------------------------

#[test]
fn lifecycle_matches_the_library_simulation() {
    let (setup, times) = reference_setup();
    let fmu = Fmu::new("lifecycle");
    start(&fmu, &setup, 0.35);
    // Start values arrived.
    assert_eq!(fmu.get_real("blade.mass"), 0.8);
    assert_eq!(fmu.get_real("bearing.preload"), 60.0);
    assert_eq!(fmu.get_integer("drive.source"), 0);
    let samples = run_fmu(&fmu, &setup.signal, &times);
    let (status, t_last) = fmu.last_successful_time();
    ok(status, &fmu, "fmi2GetRealStatus");
    assert_eq!(t_last, *times.last().unwrap());
    ok(fmu.terminate(), &fmu, "fmi2Terminate");
    // Outputs stay readable after fmi2Terminate.
    assert_eq!(fmu.outputs(), *samples.last().unwrap());
    drop(fmu); // fmi2FreeInstance

    // The default solver, the library integrating the step means as the FMU does: both hand over
    // between Dormand–Prince and RODAS4 at the same instants, and the runs differ only where the
    // FMU's speed lines (one per step, from the input and its derivative) and the library's table
    // round differently: 1e-8, as for Dormand–Prince alone (measured 9.5e-9).
    assert_agrees_with_library(&samples, &run_library(&setup, &times), 1e-8, "default solver");
    // Dormand–Prince alone steps alike in both runs but for the communication points: 1e-8.
    let mut adaptive = setup.clone();
    adaptive.reals.push(("solver.max_step", 1e-3));
    adaptive.integers.push(("solver.method", 0));
    let samples_adaptive = full_run("lifecycle-adaptive", &adaptive, &times);
    assert_agrees_with_library(&samples_adaptive, &run_library(&adaptive, &times), 1e-8, "adaptive");
    // The run is not trivial: the blade force is there, and the ramps show in Mx = −I_p ω̇.
    let fy = channel_index("Fy").unwrap();
    let mx = channel_index("Mx").unwrap();
    let speed = channel_index("shaft.speed").unwrap();
    let peak_fy = samples.iter().map(|s| s[fy].abs()).fold(0.0, f64::max);
    assert!(peak_fy > 0.04, "peak Fy {peak_fy}");
    // I_p is composed with the setup's blade (0.8 kg), not the default one.
    let ip = setup.parameters().rotor().inertia_polar;
    let ramp_up = 0.75 / times[40];
    assert!((samples[10][mx] + ip * ramp_up).abs() < 1e-12, "Mx during the ramp: {}", samples[10][mx]);
    assert!((samples[40][speed] - 0.75).abs() < 1e-12, "speed at the end of the ramp: {}", samples[40][speed]);
    assert!((samples[200][speed] - 0.4).abs() < 1e-12);
}

/// The step means through the C API, as a master reads them after each fmi2DoStep: before the
/// first step they are the loads themselves; after each step they are the library's impulse over
/// the same step divided by it (docs/model.md §7; the impulse itself is checked against the momentum
/// and a fine quadrature in crates/shutter-model/tests/impulse.rs); an FMU state brings them back.
#[test]
fn step_means_are_the_impulse_of_each_step_over_its_length() {
    let names: Vec<String> = CHANNELS[..PLATE_CHANNELS].iter().map(|c| format!("{}_mean", c.name)).collect();
    let mean_vrs: Vec<u32> = names.iter().map(|n| vr(n)).collect();
    let fmu = Fmu::new("step-means");
    ok(fmu.setup(0.0, Some(0.2)), &fmu, "fmi2SetupExperiment");
    ok(fmu.enter_init(), &fmu, "fmi2EnterInitializationMode");
    ok(fmu.exit_init(), &fmu, "fmi2ExitInitializationMode");
    let means = |fmu: &Fmu| {
        let (status, v) = fmu.get_reals(&mean_vrs);
        ok(status, fmu, "fmi2GetReal(step means)");
        v
    };
    assert_eq!(means(&fmu), fmu.outputs()[..PLATE_CHANNELS].to_vec(), "before the first step");

    // The built-in stroke (the default drive.source) across its first corners at 0.1 and 0.11 s, in
    // steps of 1, 2.5 and 4 ms that a master sums.
    let times = grid(&[1e-3, 2.5e-3, 4e-3], 60);
    let p = Parameters::default();
    let mut sim = Simulation::new(&p, SpeedProfile::trapezoid(&p.drive)).unwrap();
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    let mut kept = Vec::new();
    for (k, w) in times.windows(2).enumerate() {
        let h = w[1] - w[0];
        ok(fmu.do_step(w[0], h), &fmu, "fmi2DoStep");
        let expected: Vec<f64> = sim.advance_to_with_impulse(w[1]).unwrap().iter().map(|j| j / h).collect();
        assert_eq!(means(&fmu), expected, "step {k} to {} s", w[1]);
        if k == 30 {
            ok(fmu.get_state(&mut state), &fmu, "fmi2GetFMUstate");
            kept = expected;
        }
    }
    // The means are not the loads at the point: the fast rings average out over a step.
    let at_end = fmu.outputs();
    assert!(means(&fmu).iter().zip(&at_end).any(|(m, v)| (m - v).abs() > 1e-3 * v.abs()), "{:?}", means(&fmu));
    ok(fmu.set_state(state), &fmu, "fmi2SetFMUstate");
    assert_eq!(means(&fmu), kept, "the means restored with the state");
    ok(fmu.free_state(&mut state), &fmu, "fmi2FreeFMUstate");
}

#[test]
fn output_follows_a_new_input_before_the_step() {
    // shaft.speed is declared to depend on omega (ModelStructure): after fmi2SetReal(omega) an
    // importer reads the new value at once, without a step; Mx follows the input's derivative.
    let (setup, _) = reference_setup();
    let fmu = Fmu::new("feedthrough");
    start(&fmu, &setup, 1.0);
    ok(fmu.set_real("omega", 0.5), &fmu, "fmi2SetReal(omega)");
    ok(fmu.do_step(0.0, 0.01), &fmu, "fmi2DoStep");
    assert_eq!(fmu.get_real("shaft.speed"), 0.5);
    ok(fmu.set_real("omega", 0.6), &fmu, "fmi2SetReal(omega)");
    assert_eq!(fmu.get_real("shaft.speed"), 0.6, "shaft.speed after a new input, before the step");
    ok(fmu.set_derivative("omega", 1, 2.0), &fmu, "fmi2SetRealInputDerivatives");
    let ip = setup.parameters().rotor().inertia_polar;
    assert!((fmu.get_real("Mx") + ip * 2.0).abs() < 1e-15, "Mx = {}", fmu.get_real("Mx"));
    ok(fmu.do_step(0.01, 0.01), &fmu, "fmi2DoStep");
    assert!((fmu.get_real("shaft.speed") - 0.62).abs() < 1e-14);
    // A new value without a derivative is held: setting omega resets its slope to 0 (README), so
    // a master that stops sending derivatives gets a constant input, not the last slope forever.
    ok(fmu.set_real("omega", 0.62), &fmu, "fmi2SetReal(omega) without a derivative");
    assert_eq!(fmu.get_real("Mx"), 0.0, "no drive torque from a held input");
    ok(fmu.do_step(0.02, 0.01), &fmu, "fmi2DoStep");
    assert_eq!(fmu.get_real("shaft.speed"), 0.62, "the held input over the step");
}

// ---- 2. quasi-static imbalance (docs/model.md §11.2) -------------------------------------------------

#[test]
fn quasi_static_imbalance_through_the_fmu() {
    let fmu = Fmu::new("quasistatic");
    ok(fmu.setup(0.0, Some(1.2)), &fmu, "fmi2SetupExperiment");
    ok(fmu.set_integer("drive.source", 0), &fmu, "drive.source");
    ok(fmu.set_real("omega", 0.75), &fmu, "omega");
    ok(fmu.enter_init(), &fmu, "enter");
    ok(fmu.exit_init(), &fmu, "exit");
    let p = Parameters::default();
    let w: f64 = 0.75;
    let force = p.blade.mass * p.blade.radius * w * w;
    let moment = force * p.blade.axial_offset;
    let h = 0.01;
    let mut t = 0.0;
    let mut checked = 0;
    for k in 0..120 {
        ok(fmu.do_step(t, h), &fmu, "fmi2DoStep");
        t += h;
        if k + 1 < 100 {
            continue; // 1 s of settling: the start rings the rocking modes (ζ ≈ 0.03, ~100 Hz)
        }
        let o = fmu.outputs();
        let radial = o[1].hypot(o[2]);
        let tilt = o[4].hypot(o[5]);
        assert!((radial / force - 1.0).abs() < 1e-4, "t = {t}: |(Fy, Fz)| = {radial}, m_p r ω² = {force}");
        assert!((tilt / moment - 1.0).abs() < 1e-4, "t = {t}: |(My, Mz)| = {tilt}, m_p r d ω² = {moment}");
        assert!(o[0].abs() < 1e-4 * force, "t = {t}: Fx = {}", o[0]);
        assert_eq!(o[3], 0.0, "Mx at constant speed");
        assert_eq!(o[12], 0.75, "shaft.speed");
        // The force turns with the blade: it points along e(α).
        let alpha = o[11];
        assert!((o[1] - force * alpha.cos()).abs() < 1e-4 * force, "Fy vs e(α) at t = {t}");
        checked += 1;
    }
    assert_eq!(checked, 21);
}

// ---- 3. fmi2Reset -------------------------------------------------------------------------------

#[test]
fn reset_gives_a_fresh_instance() {
    let times = grid(&[2e-3, 3e-3], 40);
    let setup = Setup {
        reals: vec![("blade.mass", 0.9), ("initial.angle", 0.4)],
        integers: vec![("bearing.balls", 9)],
        signal: Signal { corners: vec![(times[0], 0.2), (times[20], 1.0)] },
    };
    let fmu = Fmu::new("reset");
    start(&fmu, &setup, *times.last().unwrap());
    let first = run_fmu(&fmu, &setup.signal, &times);
    ok(fmu.terminate(), &fmu, "fmi2Terminate");

    ok(fmu.reset(), &fmu, "fmi2Reset");
    // Instantiated again: setupExperiment is allowed, the start values are the defaults again.
    ok(fmu.setup(0.0, Some(*times.last().unwrap())), &fmu, "fmi2SetupExperiment after reset");
    ok(fmu.enter_init(), &fmu, "fmi2EnterInitializationMode");
    assert_eq!(fmu.get_real("blade.mass"), Parameters::default().blade.mass);
    assert_eq!(fmu.get_real("initial.angle"), 0.0);
    assert_eq!(fmu.get_integer("bearing.balls"), 10);
    assert_eq!(fmu.get_integer("drive.source"), shutter_fmi::shutter::DEFAULT_SOURCE);
    assert_eq!(fmu.get_real("omega"), 0.0);
    ok(fmu.reset(), &fmu, "fmi2Reset from initialisation mode");

    start(&fmu, &setup, *times.last().unwrap());
    let second = run_fmu(&fmu, &setup.signal, &times);
    assert_bit_identical(&first, &second, "run after fmi2Reset");

    // From the error state too: an illegal call, then reset, then the same run.
    error(fmu.do_step(123.0, 0.01), &fmu, "fmi2DoStep at a wrong time");
    error(fmu.do_step(*times.last().unwrap(), 0.01), &fmu, "fmi2DoStep in the error state");
    ok(fmu.reset(), &fmu, "fmi2Reset from the error state");
    start(&fmu, &setup, *times.last().unwrap());
    let third = run_fmu(&fmu, &setup.signal, &times);
    assert_bit_identical(&first, &third, "run after fmi2Reset from the error state");
}

// ---- 4. FMU states ------------------------------------------------------------------------------

#[test]
fn fmu_state_round_trips_bit_identically() {
    let times = grid(&[1e-3, 2.5e-3, 1.5e-3], 120);
    let setup = Setup {
        reals: vec![("blade.mass", 1.1), ("drive.ripple_amplitude", 0.05), ("drive.ripple_order", 3.0)],
        integers: vec![],
        signal: Signal { corners: vec![(times[0], 0.0), (times[30], 0.9), (times[90], 0.3)] },
    };
    // t1 = times[60]: run up to it, take a state, run on to the end.
    let (head, tail) = (&times[..=60], &times[60..]);
    let t1 = times[60];

    let a = Fmu::new("state-a");
    start(&a, &setup, *times.last().unwrap());
    for w in head.windows(2) {
        master_step(&a, &setup.signal, w[0], w[1] - w[0]);
    }
    assert_eq!(a.last_successful_time().1, t1);
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    ok(a.get_state(&mut state), &a, "fmi2GetFMUstate");
    assert!(!state.is_null());
    let bytes = a.serialize(state);
    let at_t1 = a.outputs();
    let recorded = run_fmu(&a, &setup.signal, tail);
    assert_ne!(recorded.last().unwrap(), &at_t1, "the run moved on");

    ok(a.set_state(state), &a, "fmi2SetFMUstate");
    assert_eq!(a.last_successful_time().1, t1);
    assert_bit_identical(&[a.outputs()], &[at_t1], "outputs right after fmi2SetFMUstate");
    let again = run_fmu(&a, &setup.signal, tail);
    assert_bit_identical(&recorded, &again, "rerun after fmi2SetFMUstate");
    // The state object itself did not change by being used.
    assert_eq!(a.serialize(state), bytes);

    // Updating a state in place (fmi2GetFMUstate with a non-NULL state of this instance).
    let mut at_end: fmi2FMUstate = std::ptr::null_mut();
    ok(a.get_state(&mut at_end), &a, "fmi2GetFMUstate");
    let end_bytes = a.serialize(at_end);
    assert_ne!(end_bytes, bytes);
    let handle = state;
    ok(a.get_state(&mut state), &a, "fmi2GetFMUstate (update in place)");
    assert_eq!(state, handle, "the same state object is updated");
    assert_eq!(a.serialize(state), end_bytes);
    ok(a.free_state(&mut at_end), &a, "fmi2FreeFMUstate");
    assert!(at_end.is_null());
    let early = state; // a state of instance A, for the foreign-state check below

    let b = Fmu::new("state-b");
    let mut restored: fmi2FMUstate = std::ptr::null_mut();
    ok(b.deserialize(&bytes, &mut restored), &b, "fmi2DeSerializeFMUstate");
    assert!(!restored.is_null());
    ok(b.set_state(restored), &b, "fmi2SetFMUstate in a fresh instance");
    assert_eq!(b.get_real("blade.mass"), 1.1);
    assert_eq!(b.get_integer("drive.source"), 0);
    assert_eq!(b.last_successful_time().1, t1);
    assert_bit_identical(&[b.outputs()], &[at_t1], "outputs right after restoring a serialized state");
    let continued = run_fmu(&b, &setup.signal, tail);
    assert_bit_identical(&recorded, &continued, "continuation in a fresh instance");
    // The serialized form of the restored state is the same bytes.
    assert_eq!(b.serialize(restored), bytes);

    // Corrupted, truncated and foreign states are refused with fmi2Error and a log line.
    let c = Fmu::new("state-c");
    let mut slot: fmi2FMUstate = std::ptr::null_mut();
    let mut flipped = bytes.clone();
    let middle = flipped.len() / 2;
    flipped[middle] ^= 0x20;
    error(c.deserialize(&flipped, &mut slot), &c, "fmi2DeSerializeFMUstate(corrupted)");
    assert!(slot.is_null(), "no state handed out for corrupted bytes");
    assert!(c.last_log().contains("fmi2DeSerializeFMUstate") && c.last_log().contains("corrupt"), "log: {}", c.last_log());

    ok(c.reset(), &c, "fmi2Reset");
    error(c.deserialize(&bytes[..bytes.len() - 7], &mut slot), &c, "fmi2DeSerializeFMUstate(truncated)");
    assert!(slot.is_null());
    assert!(c.last_log().contains("fmi2DeSerializeFMUstate"), "log: {}", c.last_log());

    ok(c.reset(), &c, "fmi2Reset");
    error(c.deserialize(&bytes[..5], &mut slot), &c, "fmi2DeSerializeFMUstate(5 bytes)");
    ok(c.reset(), &c, "fmi2Reset");
    let mut bad_magic = bytes.clone();
    bad_magic[0] ^= 1;
    error(c.deserialize(&bad_magic, &mut slot), &c, "fmi2DeSerializeFMUstate(bad magic)");
    assert!(c.last_log().contains("magic"), "log: {}", c.last_log());

    // A well-formed state (valid checksum) of another model: the GUID in the frame is checked.
    ok(c.reset(), &c, "fmi2Reset");
    let guid_at = 16; // after the magic, the format version and the GUID length
    assert_eq!(&bytes[guid_at..guid_at + guid().len()], guid().as_bytes(), "state layout of state.rs");
    let mut other_model = bytes.clone();
    let digit = guid_at + 1;
    other_model[digit] = if other_model[digit] == b'0' { b'1' } else { b'0' };
    fmi_slave::state::reseal(&mut other_model);
    error(c.deserialize(&other_model, &mut slot), &c, "fmi2DeSerializeFMUstate(other GUID)");
    assert!(c.last_log().contains("GUID"), "log: {}", c.last_log());
    // Control: re-sealing the intact bytes gives the same bytes (the checksum above is right).
    let mut resealed = bytes.clone();
    fmi_slave::state::reseal(&mut resealed);
    assert_eq!(resealed, bytes);

    ok(c.reset(), &c, "fmi2Reset");
    error(c.set_state(early), &c, "fmi2SetFMUstate with another instance's state");
    assert!(c.last_log().contains("not created by this instance"), "log: {}", c.last_log());

    // The intact bytes still work in that instance (positive control).
    ok(c.reset(), &c, "fmi2Reset");
    ok(c.deserialize(&bytes, &mut slot), &c, "fmi2DeSerializeFMUstate(intact)");
    ok(c.set_state(slot), &c, "fmi2SetFMUstate");
    assert_bit_identical(&[c.outputs()], &[at_t1], "third instance");

    for (fmu, s) in [(&a, &mut state), (&b, &mut restored), (&c, &mut slot)] {
        ok(fmu.free_state(s), fmu, "fmi2FreeFMUstate");
        assert!(s.is_null());
    }
    error(a.set_state(early), &a, "fmi2SetFMUstate of a freed state");
}

// ---- 5. independence of instances ---------------------------------------------------------------

#[test]
fn two_instances_interleaved_are_independent() {
    let times = grid(&[1e-3, 2.5e-3], 80);
    let p = Setup {
        reals: vec![("blade.mass", 0.7), ("bearing.preload", 40.0)],
        integers: vec![],
        signal: Signal { corners: vec![(times[0], 0.0), (times[20], 0.6)] },
    };
    let q = Setup {
        reals: vec![("blade.axial_offset", 0.1), ("bearing.preload", 70.0), ("initial.angle", 0.3)],
        integers: vec![("bearing.arrangement", 1)],
        signal: Signal { corners: vec![(times[0], 1.2), (times[50], 0.5)] },
    };
    let stop = *times.last().unwrap();
    let alone_p = full_run("alone-p", &p, &times);
    let alone_q = full_run("alone-q", &q, &times);
    assert_ne!(alone_p.last(), alone_q.last());

    let fp = Fmu::new("pair-p");
    let fq = Fmu::new("pair-q");
    start(&fp, &p, stop);
    start(&fq, &q, stop);
    let (mut sp, mut sq) = (Vec::new(), Vec::new());
    for w in times.windows(2) {
        sp.push(master_step(&fp, &p.signal, w[0], w[1] - w[0]));
        sq.push(master_step(&fq, &q.signal, w[0], w[1] - w[0]));
    }
    sp.push(fp.outputs());
    sq.push(fq.outputs());
    assert_bit_identical(&alone_p, &sp, "instance P interleaved");
    assert_bit_identical(&alone_q, &sq, "instance Q interleaved");
}

// ---- 6. the state machine and argument checks ---------------------------------------------------

/// An instance past fmi2ExitInitializationMode with the input as speed source.
fn stepping(prefix: &str, stop: Option<f64>) -> Fmu {
    let fmu = Fmu::new(prefix);
    ok(fmu.setup(0.0, stop), &fmu, "fmi2SetupExperiment");
    ok(fmu.set_integer("drive.source", 0), &fmu, "drive.source");
    ok(fmu.enter_init(), &fmu, "enter");
    ok(fmu.exit_init(), &fmu, "exit");
    fmu
}

#[test]
fn illegal_calls_are_refused() {
    // doStep before exitInitializationMode.
    let fmu = Fmu::new("sm-early");
    error(fmu.do_step(0.0, 0.01), &fmu, "fmi2DoStep in instantiated");
    let fmu = Fmu::new("sm-init");
    ok(fmu.setup(0.0, None), &fmu, "setup");
    ok(fmu.enter_init(), &fmu, "enter");
    error(fmu.do_step(0.0, 0.01), &fmu, "fmi2DoStep in initialisation mode");
    assert!(fmu.last_log().contains("fmi2DoStep"), "log: {}", fmu.last_log());

    // setupExperiment twice / after initialisation.
    let fmu = stepping("sm-setup", None);
    error(fmu.setup(0.0, None), &fmu, "fmi2SetupExperiment while stepping");

    // setReal on an output.
    let fmu = stepping("sm-output", None);
    error(fmu.set_real("Fy", 1.0), &fmu, "fmi2SetReal(Fy)");
    assert!(fmu.last_log().contains("Fy"), "log: {}", fmu.last_log());
    let fmu = Fmu::new("sm-output-inst");
    error(fmu.set_real("Fy", 1.0), &fmu, "fmi2SetReal(Fy) when instantiated");

    // setReal of a fixed parameter after initialisation.
    let fmu = stepping("sm-fixed", None);
    error(fmu.set_real("blade.mass", 2.0), &fmu, "fmi2SetReal(blade.mass) while stepping");
    assert!(fmu.last_log().contains("blade.mass"), "log: {}", fmu.last_log());
    assert_eq!(fmu.get_real("blade.mass"), Parameters::default().blade.mass, "value unchanged");
    let fmu = stepping("sm-fixed-int", None);
    error(fmu.set_integer("drive.source", 1), &fmu, "fmi2SetInteger(drive.source) while stepping");

    // Calculated parameters cannot be set.
    let fmu = Fmu::new("sm-calculated");
    error(fmu.set_real("derived.ball_stiffness", 1.0), &fmu, "fmi2SetReal(derived.ball_stiffness)");

    // getReal with an unknown value reference, and with an Integer's value reference.
    let fmu = stepping("sm-unknown", None);
    let (status, _) = fmu.get_reals(&[10_000]);
    error(status, &fmu, "fmi2GetReal(10000)");
    assert!(fmu.last_log().contains("10000"), "log: {}", fmu.last_log());
    let fmu = stepping("sm-wrong-type", None);
    let (status, _) = fmu.get_reals(&[vr("drive.source")]);
    error(status, &fmu, "fmi2GetReal(drive.source)");

    // doStep with a communication point other than the last one.
    let fmu = stepping("sm-gap", None);
    ok(fmu.do_step(0.0, 0.01), &fmu, "step");
    error(fmu.do_step(0.02, 0.01), &fmu, "fmi2DoStep with a gap");
    assert!(fmu.last_log().contains("currentCommunicationPoint"), "log: {}", fmu.last_log());
    let fmu = stepping("sm-overlap", None);
    ok(fmu.do_step(0.0, 0.01), &fmu, "step");
    error(fmu.do_step(0.0, 0.01), &fmu, "fmi2DoStep repeating a step");

    // doStep with h ≤ 0 or not finite.
    for h in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let fmu = stepping("sm-h", None);
        error(fmu.do_step(0.0, h), &fmu, &format!("fmi2DoStep(h = {h})"));
        assert!(fmu.last_log().contains("communicationStepSize"), "log: {}", fmu.last_log());
    }

    // A NaN or out-of-range input.
    let fmu = stepping("sm-nan", None);
    error(fmu.set_real("omega", f64::NAN), &fmu, "fmi2SetReal(omega = NaN)");
    assert!(fmu.last_log().contains("omega"), "log: {}", fmu.last_log());
    let fmu = stepping("sm-nan-derivative", None);
    error(fmu.set_derivative("omega", 1, f64::NAN), &fmu, "fmi2SetRealInputDerivatives(NaN)");
    let fmu = stepping("sm-order", None);
    error(fmu.set_derivative("omega", 0, 1.0), &fmu, "fmi2SetRealInputDerivatives(order 0)");
    let fmu = stepping("sm-derivative-of-output", None);
    error(fmu.set_derivative("Fy", 1, 1.0), &fmu, "fmi2SetRealInputDerivatives(Fy)");
    let fmu = stepping("sm-range", None);
    error(fmu.set_real("omega", 51.0), &fmu, "fmi2SetReal(omega = 51)");
    assert!(fmu.last_log().contains("50"), "log: {}", fmu.last_log());

    // A step past the stop time of setupExperiment.
    let fmu = stepping("sm-stop", Some(0.02));
    ok(fmu.do_step(0.0, 0.01), &fmu, "step 1");
    ok(fmu.do_step(0.01, 0.01), &fmu, "step 2 (ends at the stop time)");
    error(fmu.do_step(0.02, 0.01), &fmu, "fmi2DoStep past the stop time");
    assert!(fmu.last_log().contains("stop time"), "log: {}", fmu.last_log());
    let fmu = stepping("sm-stop-big", Some(0.02));
    error(fmu.do_step(0.0, 0.05), &fmu, "one step past the stop time");

    // Status functions: last successful time, no asynchronous stepping.
    let fmu = stepping("sm-status", None);
    ok(fmu.do_step(0.0, 0.01), &fmu, "step");
    ok(fmu.do_step(0.01, 0.015), &fmu, "step");
    let (status, t) = fmu.last_successful_time();
    ok(status, &fmu, "fmi2GetRealStatus(fmi2LastSuccessfulTime)");
    assert_eq!(t, 0.01 + 0.015);
    let mut value: fmi2Status = 99;
    let status = {
        let (raw, c) = fmu.raw();
        unsafe { raw.fmi2GetStatus(c, fmi2StatusKind_fmi2DoStepStatus, &mut value) }
    };
    assert_eq!(status, DISCARD, "fmi2GetStatus(fmi2DoStepStatus)");
    let mut terminated: fmi2Boolean = 7;
    let status = {
        let (raw, c) = fmu.raw();
        unsafe { raw.fmi2GetBooleanStatus(c, fmi2StatusKind_fmi2Terminated, &mut terminated) }
    };
    ok(status, &fmu, "fmi2GetBooleanStatus(fmi2Terminated)");
    assert_eq!(terminated, fmi2False as fmi2Boolean);
    // Discard does not spoil the instance: it still steps.
    ok(fmu.do_step(0.025, 0.01), &fmu, "step after fmi2GetStatus");
    let status = {
        let (raw, c) = fmu.raw();
        unsafe { raw.fmi2CancelStep(c) }
    };
    error(status, &fmu, "fmi2CancelStep");
    assert!(fmu.last_log().contains("fmi2CancelStep"), "log: {}", fmu.last_log());

    // Not provided by this FMU.
    let fmu = stepping("sm-output-derivatives", None);
    let (vrs, order, mut v) = ([vr("Fy")], [1], [0.0]);
    let status = {
        let (raw, c) = fmu.raw();
        unsafe { raw.fmi2GetRealOutputDerivatives(c, vrs.as_ptr(), 1, order.as_ptr(), v.as_mut_ptr()) }
    };
    error(status, &fmu, "fmi2GetRealOutputDerivatives");

    // After an error only reset/free (and getters) are useful; the instance refuses to step.
    let fmu = stepping("sm-after-error", None);
    error(fmu.do_step(0.0, -1.0), &fmu, "bad step");
    error(fmu.do_step(0.0, 0.01), &fmu, "fmi2DoStep in the error state");

    // After fmi2Terminate: no steps.
    let fmu = stepping("sm-terminated", None);
    ok(fmu.do_step(0.0, 0.01), &fmu, "step");
    ok(fmu.terminate(), &fmu, "terminate");
    error(fmu.do_step(0.01, 0.01), &fmu, "fmi2DoStep after fmi2Terminate");
}

#[test]
fn invalid_parameter_is_named_with_its_range() {
    let fmu = Fmu::new("balls");
    ok(fmu.setup(0.0, None), &fmu, "setup");
    error(fmu.set_integer("bearing.balls", 2), &fmu, "fmi2SetInteger(bearing.balls = 2)");
    let message = fmu.last_log();
    assert!(message.contains("bearing.balls"), "log: {message}");
    assert!(message.contains('3') && message.contains("200"), "the allowed range 3…200 in: {message}");
    let errors: Vec<_> = fmu.log().into_iter().filter(|(level, _)| *level == log::Level::Error).collect();
    assert_eq!(errors.len(), 1, "one error line: {errors:?}");

    // Cross-checks come at fmi2ExitInitializationMode: 40 balls do not fit on the pitch circle.
    let fmu = Fmu::new("balls-fit");
    ok(fmu.setup(0.0, None), &fmu, "setup");
    ok(fmu.set_integer("bearing.balls", 40), &fmu, "bearing.balls = 40 (in range)");
    ok(fmu.enter_init(), &fmu, "enter");
    error(fmu.exit_init(), &fmu, "fmi2ExitInitializationMode with 40 balls");
    assert!(fmu.last_log().contains("bearing.balls"), "log: {}", fmu.last_log());

    // A Real parameter out of range, and drive.source out of range.
    let fmu = Fmu::new("contact-angle");
    error(fmu.set_real("bearing.contact_angle", 2.0), &fmu, "bearing.contact_angle = 2 rad");
    assert!(fmu.last_log().contains("bearing.contact_angle"), "log: {}", fmu.last_log());
    let fmu = Fmu::new("source");
    error(fmu.set_integer("drive.source", 2), &fmu, "drive.source = 2");
    assert!(fmu.last_log().contains("drive.source"), "log: {}", fmu.last_log());
}

#[test]
fn wrong_guid_is_refused_and_logged() {
    let name = unique("wrong-guid");
    assert!(Fmu::instantiate(&name, "{00000000-0000-0000-0000-000000000000}").is_none());
    let lines = log_of(&name);
    assert!(lines.iter().any(|(level, m)| *level == log::Level::Error && m.contains("fmuGUID") && m.contains(guid())), "log: {lines:?}");
    // Model Exchange is offered beside Co-Simulation; another interface type is not.
    let lib = lib().raw();
    assert!(Fmu::instantiate_as(&unique("model-exchange"), guid(), fmi2Type_fmi2ModelExchange).is_some());
    let name = unique("unknown-type");
    assert!(Fmu::instantiate_as(&name, guid(), 5).is_none());
    assert!(log_of(&name).iter().any(|(level, m)| *level == log::Level::Error && m.contains("fmuType = 5")), "{:?}", log_of(&name));
    // The version functions.
    let version = unsafe { std::ffi::CStr::from_ptr(lib.fmi2GetVersion()) };
    assert_eq!(version.to_str().unwrap(), "2.0");
    let platform = unsafe { std::ffi::CStr::from_ptr(lib.fmi2GetTypesPlatform() as *const c_char) };
    assert_eq!(platform.to_str().unwrap(), "default");
}

#[test]
fn messages_with_percent_signs_reach_the_logger_intact() {
    // The FMU passes its text through "%s": a '%' in a value must not be read as a directive.
    let fmu = Fmu::new("percent%s%n");
    error(fmu.set_real("omega", -1e300), &fmu, "omega = -1e300");
    assert!(fmu.last_log().contains("omega"), "log: {:?}", fmu.log());
}

// ---- 7. exported symbols ------------------------------------------------------------------------

#[test]
fn exports_exactly_the_fmi2_co_simulation_and_the_fmi3_functions() {
    if !cfg!(target_os = "linux") {
        eprintln!("skipped: the symbol check reads an ELF dynamic symbol table");
        return;
    }
    let library = &artifacts().library;
    let output = match Command::new("nm").args(["-D", "--defined-only"]).arg(library).output() {
        Ok(o) => o,
        Err(e) => {
            eprintln!("skipped: nm is not available ({e})");
            return;
        }
    };
    assert!(output.status.success(), "nm failed: {}", String::from_utf8_lossy(&output.stderr));
    let text = String::from_utf8_lossy(&output.stdout);
    let mut exported: Vec<String> = Vec::new();
    for line in text.lines() {
        let fields: Vec<&str> = line.split_whitespace().collect();
        let (kind, name) = match fields.as_slice() {
            [_, kind, name] => (*kind, *name),
            [kind, name] => (*kind, *name),
            _ => continue,
        };
        // Version definitions of an anonymous version script would be absolute 'A' symbols.
        if kind == "A" {
            continue;
        }
        assert_eq!(kind, "T", "{name} is exported as '{kind}', not as a function: {line}");
        exported.push(name.split('@').next().unwrap().to_string());
    }
    exported.sort();
    // All of FMI 2.0's functions, Co-Simulation and Model Exchange, and all of FMI 3.0's (one library
    // serves both versions and both interfaces).
    let standard = &fmi2_host::standard::CO_SIMULATION_FUNCTIONS;
    let mut expected: Vec<String> = standard
        .iter()
        .chain(&fmi2_host::standard::MODEL_EXCHANGE_FUNCTIONS)
        .chain(&fmi2_host::standard::FMI3_FUNCTIONS)
        .map(|s| s.to_string())
        .collect();
    expected.sort();
    assert_eq!(exported, expected, "nm -D --defined-only output:\n{text}");
    // And every one of them resolves through the dynamic loader.
    let lib = lib().raw();
    assert!(lib.fmi2DoStep.is_ok() && lib.fmi2GetStringStatus.is_ok() && lib.fmi2SetRealInputDerivatives.is_ok());
    assert!(lib.fmi2EnterEventMode.is_ok() && lib.fmi2GetDerivatives.is_ok() && lib.fmi2GetNominalsOfContinuousStates.is_ok());
}

// ---- 7b. Model Exchange through the importer's own host -----------------------------------------

/// The importer's RK4 host (`fmi2_host::exchange`, steps of at most 10 µs, stopping at the stroke's
/// corners, which the FMU announces as time events) integrates the Model Exchange interface of the
/// same binary to the Co-Simulation run: over the stroke's first 0.3 s, the ramp up and its ring
/// included, the plate loads at every millisecond agree to 2e-6 of each load's peak (the
/// Co-Simulation run's own error is about 1e-7 of it); and the host stopped at both corners.
#[test]
fn the_importers_model_exchange_host_integrates_the_stroke_to_the_co_simulation_run() {
    let loads: Vec<u32> = CHANNELS[..PLATE_CHANNELS].iter().map(|c| vr(c.name)).collect();
    let (step, steps) = (1e-3, 300);
    let run = |kind: fmi2Type| -> (Vec<Vec<f64>>, Vec<f64>) {
        let name = unique("interfaces");
        let how = Instantiation { kind, ..Instantiation::co_simulation(&name, guid()) };
        let fmu = Instance::instantiate(lib(), &how).unwrap_or_else(|| panic!("fmi2Instantiate: {:?}", log_of(&name)));
        fmu.expect_ok(fmu.setup_experiment(None, 0.0, None), "fmi2SetupExperiment").unwrap();
        fmu.expect_ok(fmu.enter_initialization_mode(), "fmi2EnterInitializationMode").unwrap();
        fmu.expect_ok(fmu.exit_initialization_mode(), "fmi2ExitInitializationMode").unwrap();
        let mut host = (kind == fmi2Type_fmi2ModelExchange).then(|| fmi2_host::exchange::Integrator::start(&fmu, 0.0, 11, 1e-5).unwrap());
        let mut events = Vec::new();
        let rows = (0..steps)
            .map(|k| {
                let t = k as f64 * step;
                match host.as_mut() {
                    Some(host) => {
                        if let Some(e) = host.next_event_s.filter(|e| *e <= t + step) {
                            events.push(e);
                        }
                        host.advance_to(&fmu, t + step).unwrap()
                    }
                    None => fmu.expect_ok(fmu.do_step(t, step), "fmi2DoStep").unwrap(),
                }
                let (status, values) = fmu.get_real(&loads);
                fmu.expect_ok(status, "fmi2GetReal").unwrap();
                values
            })
            .collect();
        (rows, events)
    };
    let (co_simulation, _) = run(fmi2Type_fmi2CoSimulation);
    let (model_exchange, events) = run(fmi2Type_fmi2ModelExchange);
    let drive = Parameters::default().drive;
    assert_eq!(events, vec![drive.start_time, drive.start_time + drive.accel_time], "the time events of the first 0.3 s");
    for (j, name) in CHANNELS[..PLATE_CHANNELS].iter().map(|c| c.name).enumerate() {
        let peak = co_simulation.iter().map(|r| r[j].abs()).fold(0.0, f64::max);
        let worst = co_simulation.iter().zip(&model_exchange).map(|(a, b)| (a[j] - b[j]).abs()).fold(0.0, f64::max);
        assert!(worst <= 2e-6 * peak.max(1e-12), "{name}: Model Exchange differs by {:.2e} of its peak {peak:.3e}", worst / peak);
    }
}

// ---- 8. packaging -------------------------------------------------------------------------------

#[test]
fn packaging_is_deterministic_and_complete() {
    let Some(platform) = shutter_fmu::export::fmu::host_platform() else {
        eprintln!("skipped: no FMI platform folder for this host");
        return;
    };
    let built = artifacts();
    let dirs = [tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap()];
    let mut archives = Vec::new();
    for dir in &dirs {
        let output = Command::new(&built.cli).arg("package").arg("--out").arg(dir.path()).output().expect("shutter-fmu runs");
        assert!(
            output.status.success(),
            "shutter-fmu package failed: {}{}",
            String::from_utf8_lossy(&output.stdout),
            String::from_utf8_lossy(&output.stderr)
        );
        let path = dir.path().join("ShutterMicrovibration.fmu");
        archives.push(std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())));
    }
    assert!(archives[0] == archives[1], "two packagings differ ({} and {} bytes)", archives[0].len(), archives[1].len());

    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(archives[0].clone())).expect("a zip archive");
    let names: Vec<String> = zip.file_names().map(str::to_string).collect();
    let binary = format!("binaries/{platform}/ShutterMicrovibration.{}", std::env::consts::DLL_EXTENSION);
    for required in ["modelDescription.xml", binary.as_str(), "documentation/index.html"] {
        assert!(names.iter().any(|n| n == required), "{required} missing from the archive: {names:?}");
    }
    let mut read = |name: &str| {
        let mut entry = zip.by_name(name).unwrap();
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut entry, &mut bytes).unwrap();
        bytes
    };
    let xml = String::from_utf8(read("modelDescription.xml")).unwrap();
    assert!(xml.contains(&format!("guid=\"{}\"", guid())), "the GUID the library accepts is in the XML");
    assert!(xml.contains("modelIdentifier=\"ShutterMicrovibration\""));
    assert!(xml.contains("fmiVersion=\"2.0\""));
    let library = read(&binary);
    assert!(library == std::fs::read(&built.library).unwrap(), "the packaged binary is the built library");
    let html = String::from_utf8(read("documentation/index.html")).unwrap();
    assert!(html.contains("ShutterMicrovibration") && html.contains("bearing.preload"));
}

#[test]
fn debug_logging_follows_fmi2_set_debug_logging() {
    let fmu = Fmu::new("debug-logging");
    let infos = |fmu: &Fmu| fmu.log().iter().filter(|(level, _)| *level == log::Level::Info).count();
    let set = |fmu: &Fmu, on: bool, names: &[&str]| fmu.instance.set_debug_logging(on, names);
    // Instantiated with loggingOn = false: calls that succeed are not traced.
    assert_eq!(fmu.setup(0.0, None), OK);
    assert_eq!(infos(&fmu), 0, "{:?}", fmu.log());
    // The call-trace category on: each call leaves an OK line naming the function.
    assert_eq!(set(&fmu, true, &["logCalls"]), OK);
    assert_eq!(fmu.enter_init(), OK);
    assert!(fmu.log().iter().any(|(level, m)| *level == log::Level::Info && m.contains("fmi2EnterInitializationMode")), "{:?}", fmu.log());
    // All categories off (n = 0): nothing more, not even errors.
    assert_eq!(set(&fmu, false, &[]), OK);
    let before = fmu.log().len();
    assert_eq!(fmu.exit_init(), OK);
    assert_eq!(fmu.set_real("Fx", 1.0), ERROR);
    assert_eq!(fmu.log().len(), before, "{:?}", &fmu.log()[before..]);
    // Errors back on (allowed in the error state too): an illegal call is logged again, with its reason.
    assert_eq!(set(&fmu, true, &["logStatusError"]), OK);
    assert_eq!(fmu.set_real("Fy", 1.0), ERROR);
    assert!(fmu.last_log().contains("fmi2SetReal"), "{}", fmu.last_log());
    let fmu = Fmu::new("debug-logging-2");
    assert_eq!(fmu.setup(0.0, None), OK);
    assert_eq!(set(&fmu, false, &["logCalls", "nonsense"]), ERROR);
    assert!(fmu.last_log().contains("nonsense"), "{}", fmu.last_log());
    let fresh = Fmu::new("debug-logging-3");
    assert_eq!(fresh.set_real("Fx", 1.0), ERROR);
    assert!(
        fresh.log().iter().any(|(level, m)| *level == log::Level::Error && m.contains("Fx")),
        "errors are logged by default: {:?}",
        fresh.log()
    );
}

#[test]
fn eight_instances_on_eight_threads_match_their_runs_one_by_one() {
    // No global mutable state in the binary: instances stepped concurrently from their own threads
    // give bit-identical outputs to the same instances run alone.
    let times = grid(&[1e-3, 2.5e-3], 60);
    let setup = |k: usize| Setup {
        reals: vec![("blade.mass", 0.5 + 0.1 * k as f64), ("bearing.preload", 40.0 + 5.0 * k as f64)],
        integers: vec![],
        signal: Signal { corners: vec![(times[0], 0.0), (times[20], 0.3 + 0.1 * k as f64)] },
    };
    let alone: Vec<Vec<Sample>> = (0..8).map(|k| full_run(&format!("alone-{k}"), &setup(k), &times)).collect();
    lib(); // load (and build) once before the threads start
    let together: Vec<Vec<Sample>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..8)
            .map(|k| {
                let times = &times;
                scope.spawn(move || full_run(&format!("thread-{k}"), &setup(k), times))
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("no thread panics")).collect()
    });
    for k in 0..8 {
        assert_bit_identical(&alone[k], &together[k], &format!("instance {k} on its own thread"));
    }
    assert_ne!(alone[0].last(), alone[7].last(), "the eight setups differ");
}

#[test]
fn a_diverging_integration_is_discarded_before_any_non_finite_output() {
    // RK4 with a 5 ms step is far beyond the 1.5 kHz radial modes' stability limit: the step that
    // diverges is discarded with a message, the instance stays at its last communication point, and
    // every output read afterwards is finite.
    let fmu = Fmu::new("diverging");
    ok(fmu.setup(0.0, None), &fmu, "fmi2SetupExperiment");
    ok(fmu.set_integer("solver.method", 1), &fmu, "solver.method");
    ok(fmu.set_real("solver.max_step", 5e-3), &fmu, "solver.max_step");
    ok(fmu.enter_init(), &fmu, "enter");
    ok(fmu.exit_init(), &fmu, "exit");
    let mut t = 0.0;
    let mut status = OK;
    while t < 1.0 && status == OK {
        status = fmu.do_step(t, 0.01);
        if status == OK {
            t += 0.01;
        }
    }
    assert_eq!(status, DISCARD, "the stroke's start impact makes RK4 at 5 ms diverge: {}", fmu.last_log());
    assert!(fmu.last_log().contains("diverged"), "{}", fmu.last_log());
    let (s, last) = fmu.last_successful_time();
    assert_eq!(s, OK);
    assert!((last - t).abs() < 1e-12, "last successful time {last} vs {t}");
    assert!(fmu.outputs().iter().all(|v| v.is_finite()), "{:?}", fmu.outputs());
    // After a discarded step only terminate (or reset, or a state restore) may follow.
    error(fmu.do_step(t, 0.01), &fmu, "fmi2DoStep after a discarded step");
}

/// `package --chain --set`: the values travel as SSP parameter sets (every parameter of each FMU,
/// the set ones changed) and as OSP initial values (only the set ones); the FMUs are not touched.
#[test]
fn the_chain_carries_its_parameter_values_in_parameter_sets() {
    let built = artifacts();
    let dir = tempfile::tempdir().unwrap();
    let package = |extra: &[&str]| {
        Command::new(&built.cli).args(["package", "--chain", "--host-only", "--out"]).arg(dir.path()).args(extra).output().unwrap()
    };
    let output = package(&["--set", "blade.mass=2", "--set", "bearing.arrangement=DF", "--set", "budget.ree80=0.2"]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let ssp = std::fs::read(dir.path().join("ShutterPointing.ssp")).unwrap();
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(ssp)).unwrap();
    let mut read = |name: &str| {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut zip.by_name(name).unwrap_or_else(|e| panic!("{name}: {e}")), &mut text).unwrap();
        text
    };
    let (shutter, pointing, ssd) = (read("resources/shutter.ssv"), read("resources/pointing.ssv"), read("SystemStructure.ssd"));
    let parameter = |set: &str, name: &str| {
        let at = set.find(&format!("<ssv:Parameter name=\"{name}\">")).unwrap_or_else(|| panic!("no {name} in\n{set}"));
        set[at..].lines().nth(1).unwrap().trim().to_string()
    };
    assert_eq!(parameter(&shutter, "blade.mass"), r#"<ssv:Real value="2" unit="kg"/>"#);
    assert_eq!(parameter(&shutter, "bearing.arrangement"), r#"<ssv:Integer value="1"/>"#);
    assert_eq!(parameter(&shutter, "bearing.preload"), r#"<ssv:Real value="50" unit="N"/>"#, "the others keep their start values");
    assert_eq!(parameter(&pointing, "budget.ree80"), r#"<ssv:Real value="0.2" unit="arcsec"/>"#);
    // Every parameter, and only parameters (no outputs, no calculated parameters).
    let count = |set: &str| set.matches("<ssv:Parameter ").count();
    let parameters = |info: &fmi_slave::ModelInfo| info.variables.iter().filter(|v| v.causality == fmi_slave::Causality::Parameter).count();
    assert_eq!(count(&shutter), parameters(shutter_fmi::shutter::model_info()));
    assert_eq!(count(&pointing), parameters(shutter_fmi::pointing::model_info()));
    assert!(!shutter.contains("derived.") && !shutter.contains("\"Fx\""));
    assert!(
        ssd.contains(r#"<ssd:ParameterBinding source="resources/shutter.ssv"/>"#) && ssd.contains(r#"source="resources/pointing.ssv""#)
    );
    let osp = std::fs::read_to_string(dir.path().join("OspSystemStructure.xml")).unwrap();
    assert_eq!(osp.matches("<InitialValue ").count(), 3, "{osp}");
    assert!(osp.contains("<InitialValue variable=\"blade.mass\">"));

    // Refused with the reason, before anything is written.
    for (assignment, needle) in [
        ("blade.masses=2", "no parameter of that name"),
        ("Fx=1", "not a parameter"),
        ("derived.ball_stiffness=1", "not a parameter"),
        ("blade.mass=-1", "blade.mass"),
        ("bearing.balls=10.5", "integer"),
        ("bearing.balls=20", "do not go together"),
        ("bearing.arrangement=XY", "DB"),
        ("mode[2].damping_ratio=1.5", "mode[2].damping_ratio"),
        ("blade.mass", "NAME=VALUE"),
    ] {
        let output = package(&["--set", assignment]);
        let message = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success() && message.contains(needle), "--set {assignment}: {message}");
    }
    let alone =
        Command::new(&built.cli).args(["package", "--host-only", "--set", "blade.mass=2", "--out"]).arg(dir.path()).output().unwrap();
    assert!(!alone.status.success() && String::from_utf8_lossy(&alone.stderr).contains("--chain"));
}
