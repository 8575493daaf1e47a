//! The shutter adapter's Model Exchange side, driven in-process through the `Slave` and `Exchange`
//! traits the way the `fmi-slave` layer drives them behind fmi2GetDerivatives and its kin: a host
//! of the test's own (classic RK4 that stops at the model's time events) integrates it. What the
//! host reads is checked against the variables of the same instance and against a Co-Simulation
//! instance, FMU states go round trip, and omega_dot gives Co-Simulation the slope it names.

use fmi_slave::{InstantiateContext, Slave};
use shutter_fmi::{shutter, MODELS};
use shutter_model::rotor::parameters::Parameters;

const STATES: usize = 11;

fn instantiate(model_exchange: bool) -> Box<dyn Slave> {
    let factory = MODELS.iter().find(|m| (m.guid)() == shutter::guid()).expect("the shutter is hosted");
    let context = InstantiateContext { instance_name: "model exchange test".into(), resource_dir: None, model_exchange };
    (factory.create)(&context).expect("instantiates")
}

fn vr(name: &str) -> u32 {
    shutter::value_reference(name).unwrap_or_else(|| panic!("no variable {name}"))
}

fn initialise(slave: &mut dyn Slave) {
    slave.setup_experiment(0.0, None, None).unwrap();
    slave.enter_initialization_mode().unwrap();
    slave.exit_initialization_mode().unwrap();
}

/// The host's view of a model with `N` states: its time, its state vector, the next time event
/// the model announced.
#[derive(Clone)]
struct Host<const N: usize> {
    time_s: f64,
    x: [f64; N],
    next_event_s: Option<f64>,
}

/// The shutter's host.
type ShutterHost = Host<STATES>;

impl<const N: usize> Host<N> {
    /// Takes over an initialised instance: handles the event at the start, reads the start state.
    fn start(slave: &mut dyn Slave) -> Self {
        let exchange = slave.exchange().expect("a Model Exchange instance has its exchange side");
        let update = exchange.update_discrete_states().unwrap();
        let mut x = [0.0; N];
        exchange.get_continuous_states(&mut x).unwrap();
        Host { time_s: 0.0, x, next_event_s: update.next_time_event_s }
    }

    fn derivatives(slave: &mut dyn Slave, t: f64, x: &[f64; N]) -> [f64; N] {
        let exchange = slave.exchange().unwrap();
        exchange.set_time(t).unwrap();
        exchange.set_continuous_states(x).unwrap();
        let mut dx = [0.0; N];
        exchange.get_derivatives(&mut dx).unwrap();
        dx
    }

    /// RK4 at steps of at most `h` to `t_end`, stopping at each time event and handling it.
    fn advance(&mut self, slave: &mut dyn Slave, t_end: f64, h: f64) {
        while self.time_s < t_end {
            let stop = self.next_event_s.filter(|e| *e < t_end).unwrap_or(t_end);
            let n = ((stop - self.time_s) / h).ceil().max(1.0) as usize;
            let step = (stop - self.time_s) / n as f64;
            for k in 0..n {
                let t = self.time_s + k as f64 * step;
                let y = self.x;
                let axpy = |a: f64, d: &[f64; N]| -> [f64; N] { std::array::from_fn(|i| y[i] + a * d[i]) };
                let k1 = Self::derivatives(slave, t, &y);
                let k2 = Self::derivatives(slave, t + step / 2.0, &axpy(step / 2.0, &k1));
                let k3 = Self::derivatives(slave, t + step / 2.0, &axpy(step / 2.0, &k2));
                let k4 = Self::derivatives(slave, t + step, &axpy(step, &k3));
                self.x = std::array::from_fn(|i| y[i] + step / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
            }
            self.time_s = stop;
            let exchange = slave.exchange().unwrap();
            exchange.set_time(stop).unwrap();
            exchange.set_continuous_states(&self.x).unwrap();
            if Some(stop) == self.next_event_s {
                self.next_event_s = exchange.update_discrete_states().unwrap().next_time_event_s;
            }
        }
    }
}

/// 5 ms into the stroke's ramp, the variables an importer reads are the host's state and
/// derivatives in the order the description gives them: shaft.angle and shaft.x … shaft.theta_z
/// are states 0 … 5, shaft.velocity.x … the velocities 6 … 10; shaft.speed is the angle's derivative
/// and der(shaft.velocity.x) … are the velocities'.
#[test]
fn the_variables_an_importer_reads_are_the_hosts_state_and_derivatives() {
    let drive = Parameters::default().drive;
    let mut slave = instantiate(true);
    initialise(&mut *slave);
    let mut host = ShutterHost::start(&mut *slave);
    assert_eq!(host.next_event_s, Some(drive.start_time), "the ramp's start is the first time event");
    host.advance(&mut *slave, drive.start_time + 5e-3, 2e-6);
    assert_eq!(host.next_event_s, Some(drive.start_time + drive.accel_time), "the ramp's end is next");
    let dx = ShutterHost::derivatives(&mut *slave, host.time_s, &host.x);
    let names = ["shaft.x", "shaft.y", "shaft.z", "shaft.theta_y", "shaft.theta_z"];
    assert_eq!(slave.get_real(vr("shaft.angle")).unwrap(), host.x[0]);
    assert_eq!(slave.get_real(vr("shaft.speed")).unwrap(), dx[0]);
    for (i, name) in names.iter().enumerate() {
        assert_eq!(slave.get_real(vr(name)).unwrap(), host.x[1 + i], "{name}");
        let velocity = name.replacen("shaft.", "shaft.velocity.", 1);
        assert_eq!(slave.get_real(vr(&velocity)).unwrap(), host.x[6 + i], "{velocity}");
        assert_eq!(dx[1 + i], host.x[6 + i], "the derivative of {name} is its velocity");
        assert_eq!(slave.get_real(vr(&format!("der({velocity})"))).unwrap(), dx[6 + i], "der({velocity})");
    }
    assert!(host.x[1..6].iter().any(|v| *v != 0.0), "the ramp moves the shaft: {:?}", &host.x[1..6]);
    let mut nominals = [0.0; STATES];
    slave.exchange().unwrap().get_nominals(&mut nominals).unwrap();
    assert_eq!(nominals[0], 1.0, "a radian for the angle");
    assert!(nominals[1..].iter().all(|n| *n > 0.0 && *n < 1.0), "micrometres and their rates: {nominals:?}");
}

/// An FMU state taken on the ramp continues bit-identically, in the same instance and as bytes in a
/// fresh one; neither interface takes the other's states.
#[test]
fn a_model_exchange_state_continues_bit_identically_and_only_in_model_exchange() {
    let drive = Parameters::default().drive;
    let mut slave = instantiate(true);
    initialise(&mut *slave);
    let mut host = ShutterHost::start(&mut *slave);
    let t1 = drive.start_time + 2e-3;
    host.advance(&mut *slave, t1, 2e-6);
    let bytes = slave.save_state();
    let snapshot = slave.snapshot();
    let (x1, event1) = (host.x, host.next_event_s);
    host.advance(&mut *slave, t1 + 1e-3, 2e-6);
    let reference = (host.x, slave.get_real(vr("Fy")).unwrap());

    slave.restore_snapshot(&*snapshot).unwrap();
    let mut again = ShutterHost { time_s: t1, x: x1, next_event_s: event1 };
    again.advance(&mut *slave, t1 + 1e-3, 2e-6);
    assert_eq!((again.x, slave.get_real(vr("Fy")).unwrap()), reference, "restored in the same instance");

    let mut fresh = instantiate(true);
    initialise(&mut *fresh);
    fresh.restore_state(&bytes).unwrap();
    let mut continued = ShutterHost { time_s: t1, x: x1, next_event_s: event1 };
    let mut x = [0.0; STATES];
    fresh.exchange().unwrap().get_continuous_states(&mut x).unwrap();
    assert_eq!(x, x1, "the state comes back with the bytes");
    continued.advance(&mut *fresh, t1 + 1e-3, 2e-6);
    assert_eq!((continued.x, fresh.get_real(vr("Fy")).unwrap()), reference, "deserialised into a fresh instance");

    let mut co_simulation = instantiate(false);
    initialise(&mut *co_simulation);
    let message = co_simulation.restore_state(&bytes).unwrap_err();
    assert!(message.contains("state is of a Model Exchange run"), "{message}");
    co_simulation.do_step(0.0, 1e-3).unwrap();
    let message = fresh.restore_state(&co_simulation.save_state()).unwrap_err();
    assert!(message.contains("state is of a Co-Simulation run"), "{message}");
    assert!(co_simulation.exchange().is_none(), "a Co-Simulation instance has no exchange side");
}

/// In Co-Simulation, omega_dot is the slope of omega's line over the step: the same run as the
/// slope set by fmi2SetRealInputDerivatives, in either order of setting omega and omega_dot; set to
/// 0, omega is held.
#[test]
fn omega_dot_is_the_co_simulation_slope_of_the_input_line() {
    let (speed, slope, h) = (0.4, 30.0, 1e-3);
    let run = |set: &dyn Fn(&mut dyn Slave)| {
        let mut slave = instantiate(false);
        slave.set_integer(vr("drive.source"), shutter::SOURCE_INPUT).unwrap();
        initialise(&mut *slave);
        set(&mut *slave);
        slave.do_step(0.0, h).unwrap();
        (slave.get_real(vr("shaft.speed")).unwrap(), slave.get_real(vr("Mx")).unwrap(), slave.get_real(vr("Fy")).unwrap())
    };
    let by_derivative = run(&|s| {
        s.set_real(vr("omega"), speed).unwrap();
        s.set_real_input_derivative(vr("omega"), 1, slope).unwrap();
    });
    let dot_after = run(&|s| {
        s.set_real(vr("omega"), speed).unwrap();
        s.set_real(vr("omega_dot"), slope).unwrap();
    });
    let dot_before = run(&|s| {
        s.set_real(vr("omega_dot"), slope).unwrap();
        s.set_real(vr("omega"), speed).unwrap();
    });
    assert_eq!(dot_after, by_derivative);
    assert_eq!(dot_before, by_derivative);
    let (end_speed, mx, _) = by_derivative;
    assert!((end_speed - (speed + slope * h)).abs() <= 1e-12, "ω at the step's end {end_speed}");
    let inertia_polar = Parameters::default().rotor().inertia_polar;
    assert!((mx + inertia_polar * slope).abs() <= 1e-6 * inertia_polar * slope, "Mx {mx} against −I_p ω̇");
    let held = run(&|s| {
        s.set_real(vr("omega_dot"), 0.0).unwrap();
        s.set_real(vr("omega"), speed).unwrap();
    });
    assert_eq!(held.0, speed, "omega held");
}

fn exchange_instance(source: i32) -> (Box<dyn Slave>, ShutterHost) {
    let drive = Parameters::default().drive;
    let mut slave = instantiate(true);
    slave.set_integer(vr("drive.source"), source).unwrap();
    initialise(&mut *slave);
    if source == shutter::SOURCE_INPUT {
        slave.set_real(vr("omega"), 0.3).unwrap();
        slave.set_real(vr("omega_dot"), 40.0).unwrap();
    }
    let mut host = ShutterHost::start(&mut *slave);
    // On the ramp, the shaft ringing: every state matters.
    host.advance(&mut *slave, drive.start_time + 3e-3, 2e-6);
    (slave, host)
}

/// The state derivatives' sensitivities to the states are the analytic Jacobian, in the FMI order:
/// column by column they are the host's own central differences of fmi2GetDerivatives (steps of
/// 1e-6 of each nominal) to 1e-5 of the column's largest entry, and asking changes nothing.
#[test]
fn directional_derivatives_of_the_derivatives_are_the_differenced_jacobian() {
    let (mut slave, host) = exchange_instance(shutter::SOURCE_TRAPEZOID);
    let info = shutter::model_info();
    let states = info.continuous_states();
    let derivatives: Vec<u32> =
        states.iter().map(|s| info.variables.iter().find(|v| v.derivative_of == Some(*s)).unwrap().value_reference).collect();
    let mut nominals = [0.0; STATES];
    slave.exchange().unwrap().get_nominals(&mut nominals).unwrap();
    let before = ShutterHost::derivatives(&mut *slave, host.time_s, &host.x);
    for j in 0..STATES {
        let mut column = [0.0; STATES];
        slave.exchange().unwrap().directional_derivative(&derivatives, &[states[j]], &[1.0], &mut column).unwrap();
        let h = 1e-6 * nominals[j];
        let shifted = |d: f64| {
            let mut x = host.x;
            x[j] += d;
            x
        };
        let (ahead, behind) = (
            ShutterHost::derivatives(&mut *slave, host.time_s, &shifted(h)),
            ShutterHost::derivatives(&mut *slave, host.time_s, &shifted(-h)),
        );
        let largest = column.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        for i in 0..STATES {
            let differenced = (ahead[i] - behind[i]) / (2.0 * h);
            assert!((column[i] - differenced).abs() <= 1e-5 * largest.max(1e-12), "∂ẋ{i}/∂x{j}: {} against {differenced}", column[i]);
        }
    }
    assert_eq!(ShutterHost::derivatives(&mut *slave, host.time_s, &host.x), before);
    // A seed over several states is the sum of their columns.
    let (mut pair, mut first, mut second) = ([0.0; STATES], [0.0; STATES], [0.0; STATES]);
    let exchange = slave.exchange().unwrap();
    exchange.directional_derivative(&derivatives, &[states[1], states[6]], &[2.0, -3.0], &mut pair).unwrap();
    exchange.directional_derivative(&derivatives, &[states[1]], &[1.0], &mut first).unwrap();
    exchange.directional_derivative(&derivatives, &[states[6]], &[1.0], &mut second).unwrap();
    for i in 0..STATES {
        assert!((pair[i] - (2.0 * first[i] - 3.0 * second[i])).abs() <= 1e-12 * pair[i].abs().max(1.0), "row {i}");
    }
}

/// The outputs' sensitivities to the inputs, by differences: the drive's reaction Mx = −I_p ω̇ has
/// ∂Mx/∂omega_dot = −I_p; the speed (no ripple) follows omega one to one; the radial loads do not
/// follow either at once. The host's state, time and line are as they were.
#[test]
fn directional_derivatives_of_the_outputs_follow_the_inputs_closed_forms() {
    let (mut slave, host) = exchange_instance(shutter::SOURCE_INPUT);
    let outputs = [vr("Mx"), vr("shaft.speed"), vr("Fy")];
    let before = (ShutterHost::derivatives(&mut *slave, host.time_s, &host.x), slave.get_real(vr("Mx")).unwrap());
    let exchange = slave.exchange().unwrap();
    let (mut by_rate, mut by_speed) = ([0.0; 3], [0.0; 3]);
    exchange.directional_derivative(&outputs, &[vr("omega_dot")], &[1.0], &mut by_rate).unwrap();
    exchange.directional_derivative(&outputs, &[vr("omega")], &[1.0], &mut by_speed).unwrap();
    let inertia_polar = Parameters::default().rotor().inertia_polar;
    assert!((by_rate[0] + inertia_polar).abs() <= 1e-8 * inertia_polar, "∂Mx/∂omega_dot = {}", by_rate[0]);
    assert!((by_speed[1] - 1.0).abs() <= 1e-8, "∂shaft.speed/∂omega = {}", by_speed[1]);
    assert!(by_rate[2].abs() <= 1e-9 && by_speed[2].abs() <= 1e-9, "Fy follows the state: {} {}", by_rate[2], by_speed[2]);
    assert_eq!((ShutterHost::derivatives(&mut *slave, host.time_s, &host.x), slave.get_real(vr("Mx")).unwrap()), before);
    // What is neither: a parameter as the unknown.
    let message =
        slave.exchange().unwrap().directional_derivative(&[vr("bearing.preload")], &[vr("omega")], &[1.0], &mut [0.0]).unwrap_err();
    assert!(message.contains("bearing.preload"), "{message}");
}

// ---- the pointing model ---------------------------------------------------------------------

fn pointing_instance(model_exchange: bool, loads: &[(&str, f64)]) -> Box<dyn Slave> {
    let factory = MODELS.iter().find(|m| (m.guid)() == shutter_fmi::pointing::guid()).expect("the pointing model is hosted");
    let context = InstantiateContext { instance_name: "pointing exchange test".into(), resource_dir: None, model_exchange };
    let mut slave = (factory.create)(&context).expect("instantiates");
    for (name, value) in loads {
        slave.set_real(shutter_fmi::pointing::value_reference(name).unwrap(), *value).unwrap();
    }
    initialise(&mut *slave);
    slave
}

/// The pointing model in Model Exchange under held loads (a step of Fy and My at t = 0 ringing
/// every mode), integrated by the test's RK4 at 10 µs, reads the Co-Simulation instance's LOS,
/// jitter and R_EE80 after 0.3 s of the exposure to 1e-6 of each; its states are its variables; and
/// an FMU state continues bit-identically.
#[test]
fn the_pointing_model_in_model_exchange_reads_the_co_simulation_figures() {
    let loads = [("Fy", 0.5), ("My", 0.2), ("Mz", -0.1)];
    let names = ["los.x", "los.y", "jitter.rms_x", "jitter.rms_y", "psf.ree80"];
    let vr = |name: &str| shutter_fmi::pointing::value_reference(name).unwrap_or_else(|| panic!("{name}"));
    let mut stepped = pointing_instance(false, &loads);
    for k in 0..300 {
        stepped.do_step(k as f64 * 1e-3, 1e-3).unwrap();
    }
    let mut exchanged = pointing_instance(true, &loads);
    // 4 mode slots: η and η̇ of each, and the window's 5 integrals.
    let mut host = Host::<13>::start(&mut *exchanged);
    assert_eq!(host.next_event_s, Some(2.42), "the exposure (0 to 2.42 s) is open from the start; its end is the event");
    host.advance(&mut *exchanged, 0.3, 1e-5);
    let x = host.x;
    for name in names {
        let (a, b) = (exchanged.get_real(vr(name)).unwrap(), stepped.get_real(vr(name)).unwrap());
        assert!((a - b).abs() <= 1e-6 * b.abs(), "{name}: Model Exchange {a}, Co-Simulation {b}");
    }
    assert!(stepped.get_real(vr("jitter.rms_x")).unwrap() > 1e-6, "the loads move the LOS");
    assert_eq!(exchanged.get_real(vr("mode[2].eta")).unwrap(), x[1]);
    assert_eq!(exchanged.get_real(vr("mode[2].eta_rate")).unwrap(), x[4 + 1]);
    assert_eq!(exchanged.get_real(vr("exposure.los_integral_x")).unwrap(), x[8]);
    // The Co-Simulation instance shows the same states, from its exact stepping.
    let integral = stepped.get_real(vr("exposure.los_integral_x")).unwrap();
    assert!((integral - x[8]).abs() <= 1e-6 * x[8].abs(), "∫ los.x: stepped {integral}, integrated {}", x[8]);

    let bytes = exchanged.save_state();
    let mut ahead = host.clone();
    ahead.advance(&mut *exchanged, 0.31, 1e-5);
    let mut fresh = pointing_instance(true, &loads);
    fresh.restore_state(&bytes).unwrap();
    host.advance(&mut *fresh, 0.31, 1e-5);
    assert_eq!(host.x, ahead.x, "continued from the bytes");
    assert!(stepped.restore_state(&bytes).unwrap_err().contains("Model Exchange run"));
}
