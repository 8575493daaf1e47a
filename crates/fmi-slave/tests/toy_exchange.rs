//! FMI 2.0 Model Exchange through the layer's C entry points, with a model of the tests' own: one
//! continuous state that decays, x' = −k·x, whose rate k steps from 1/s to 2/s at a time event at
//! t = 1 s. A host that stops at the event integrates it to the closed form; the calls are refused
//! outside the states FMI 2.0 allows them in, and arrays of the wrong length are refused.

mod toy;

use fmi_slave::fmi_sys::fmi2::*;
use fmi_slave::{
    fmi2, Capabilities, Causality, EventUpdate, Exchange, Initial, InstantiateContext, LogCategory, ModelFactory, ModelInfo, Slave,
    StepFailure, Variability, Variable, VariableType,
};
use std::ffi::CString;
use std::sync::OnceLock;

const X: u32 = 0;
/// A tunable Boolean parameter the model only keeps: changeable at events, not between them.
const LABEL: u32 = 1;
/// der(x), the state's derivative.
const DER_X: u32 = 2;
const EVENT_S: f64 = 1.0;

fn info() -> &'static ModelInfo {
    static INFO: OnceLock<ModelInfo> = OnceLock::new();
    INFO.get_or_init(|| ModelInfo {
        model_name: "Decay".into(),
        model_identifier: "Decay".into(),
        description: "x' = -k x, k from 1/s to 2/s at t = 1 s".into(),
        author: String::new(),
        version: "1".into(),
        generation_tool: "test".into(),
        license: String::new(),
        variables: vec![
            Variable {
                name: "x".into(),
                value_reference: X,
                description: String::new(),
                causality: Causality::Output,
                variability: Variability::Continuous,
                initial: Some(Initial::Exact),
                var_type: VariableType::Real { unit: None, display_unit: None, min: None, max: None, start: Some(1.0) },
                output_dependencies: vec![],
                derivative_of: None,
            },
            Variable {
                name: "label".into(),
                value_reference: LABEL,
                description: String::new(),
                causality: Causality::Parameter,
                variability: Variability::Tunable,
                initial: Some(Initial::Exact),
                var_type: VariableType::Boolean { start: Some(false) },
                output_dependencies: vec![],
                derivative_of: None,
            },
            Variable {
                name: "der(x)".into(),
                value_reference: DER_X,
                description: String::new(),
                causality: Causality::Local,
                variability: Variability::Continuous,
                initial: Some(Initial::Calculated),
                var_type: VariableType::Real { unit: None, display_unit: None, min: None, max: None, start: None },
                output_dependencies: vec![],
                derivative_of: Some(X),
            },
        ],
        units: vec![],
        log_categories: ["logStatusError", "logStatusFatal"]
            .iter()
            .map(|n| LogCategory { name: n.to_string(), description: String::new() })
            .collect(),
        default_experiment: None,
        capabilities: Capabilities { model_exchange: true, ..Capabilities::default() },
    })
}

fn guid() -> &'static str {
    static GUID: OnceLock<String> = OnceLock::new();
    GUID.get_or_init(|| info().guid())
}

#[derive(Default)]
struct Decay {
    time_s: f64,
    x: f64,
    /// The rate in use: the model's discrete state, changed only at the event.
    rate_per_s: f64,
}

impl Decay {
    fn start() -> Self {
        Decay { time_s: 0.0, x: 1.0, rate_per_s: 1.0 }
    }
}

impl Exchange for Decay {
    fn continuous_state_count(&self) -> usize {
        1
    }
    fn set_time(&mut self, time_s: f64) -> Result<(), String> {
        self.time_s = time_s;
        Ok(())
    }
    fn set_continuous_states(&mut self, states: &[f64]) -> Result<(), String> {
        self.x = states[0];
        Ok(())
    }
    fn get_continuous_states(&mut self, states: &mut [f64]) -> Result<(), String> {
        states[0] = self.x;
        Ok(())
    }
    fn get_derivatives(&mut self, derivatives: &mut [f64]) -> Result<(), String> {
        derivatives[0] = -self.rate_per_s * self.x;
        Ok(())
    }
    fn get_nominals(&mut self, nominals: &mut [f64]) -> Result<(), String> {
        nominals[0] = 1.0;
        Ok(())
    }
    fn update_discrete_states(&mut self) -> Result<EventUpdate, String> {
        self.rate_per_s = if self.time_s >= EVENT_S { 2.0 } else { 1.0 };
        Ok(EventUpdate { next_time_event_s: (self.time_s < EVENT_S).then_some(EVENT_S), ..EventUpdate::default() })
    }
}

impl Slave for Decay {
    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        Ok(if vr == DER_X { -self.rate_per_s * self.x } else { self.x })
    }
    fn set_real(&mut self, _vr: u32, value: f64) -> Result<(), String> {
        self.x = value;
        Ok(())
    }
    fn set_real_input_derivative(&mut self, _vr: u32, _order: i32, _value: f64) -> Result<(), String> {
        Err("no inputs".into())
    }
    fn set_boolean(&mut self, _vr: u32, _value: bool) -> Result<(), String> {
        Ok(())
    }
    fn get_boolean(&mut self, _vr: u32) -> Result<bool, String> {
        Ok(false)
    }
    fn exit_initialization_mode(&mut self) -> Result<(), String> {
        Ok(())
    }
    fn do_step(&mut self, _t: f64, _h: f64) -> Result<(), StepFailure> {
        Err(StepFailure::Error("a Model Exchange model takes no steps".into()))
    }
    fn reset(&mut self) {
        *self = Decay::start();
    }
    fn exchange(&mut self) -> Option<&mut dyn Exchange> {
        Some(self)
    }
    fn save_state(&self) -> Vec<u8> {
        [self.time_s, self.x, self.rate_per_s].iter().flat_map(|v| v.to_le_bytes()).collect()
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), String> {
        let v: Vec<f64> = bytes.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
        [self.time_s, self.x, self.rate_per_s] = v.try_into().map_err(|_| "three numbers".to_string())?;
        Ok(())
    }
}

const MODELS: &[ModelFactory] =
    &[ModelFactory { info, guid, create: |_: &InstantiateContext| Ok(Box::new(Decay::start())), configured_by: None }];

fn instantiate(models: &[ModelFactory], guid: &str, kind: fmi2Type) -> fmi2Component {
    let (name, token, callbacks) = (CString::new("decay").unwrap(), CString::new(guid).unwrap(), toy::fmi2_callbacks());
    unsafe { fmi2::instantiate(models, name.as_ptr(), kind, token.as_ptr(), std::ptr::null(), &callbacks, 0, 0) }
}

/// One call on an instance, for a table of calls.
type Call = fn(fmi2Component) -> fmi2Status;

const OK: fmi2Status = fmi2Status_fmi2OK;
const ERROR: fmi2Status = fmi2Status_fmi2Error;

/// Instantiated for Model Exchange and initialised: in Event Mode at t = 0.
fn in_event_mode() -> fmi2Component {
    let c = instantiate(MODELS, guid(), fmi2Type_fmi2ModelExchange);
    assert!(!c.is_null());
    unsafe {
        assert_eq!(fmi2::setup_experiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(fmi2::enter_initialization_mode(c), OK);
        assert_eq!(fmi2::exit_initialization_mode(c), OK);
    }
    c
}

fn new_discrete_states(c: fmi2Component) -> fmi2EventInfo {
    let mut info = fmi2EventInfo {
        newDiscreteStatesNeeded: 1,
        terminateSimulation: 1,
        nominalsOfContinuousStatesChanged: 1,
        valuesOfContinuousStatesChanged: 1,
        nextEventTimeDefined: 0,
        nextEventTime: -1.0,
    };
    assert_eq!(unsafe { fmi2::new_discrete_states(c, &mut info) }, OK);
    info
}

/// Classic RK4 of the one state from `x0` at `t0` to `t_end` in `n` steps, as a fixed-step host
/// runs it: `derivative(t, x)` asks the model at (t, x), `accept(t, x)` hands it each accepted step.
fn rk4(x0: f64, (t0, t_end): (f64, f64), n: usize, derivative: impl Fn(f64, f64) -> f64, accept: impl Fn(f64, f64)) {
    let (h, mut x) = ((t_end - t0) / n as f64, x0);
    for k in 0..n {
        let t = t0 + k as f64 * h;
        let k1 = derivative(t, x);
        let k2 = derivative(t + h / 2.0, x + h / 2.0 * k1);
        let k3 = derivative(t + h / 2.0, x + h / 2.0 * k2);
        let k4 = derivative(t + h, x + h * k3);
        x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        accept(t + h, x);
    }
}

/// [`rk4`] through FMI 2.0 from `t0` to `t_end`.
fn integrate(c: fmi2Component, t0: f64, t_end: f64, n: usize) {
    let mut x = [0.0];
    assert_eq!(unsafe { fmi2::get_continuous_states(c, x.as_mut_ptr(), 1) }, OK);
    let set = |t: f64, x: f64| unsafe {
        assert_eq!(fmi2::set_time(c, t), OK);
        assert_eq!(fmi2::set_continuous_states(c, &x, 1), OK);
    };
    let derivative = |t: f64, x: f64| {
        set(t, x);
        let mut dx = [f64::NAN];
        assert_eq!(unsafe { fmi2::get_derivatives(c, dx.as_mut_ptr(), 1) }, OK);
        dx[0]
    };
    let accept = |t: f64, x: f64| {
        set(t, x);
        let (mut enter, mut terminate) = (1, 1);
        assert_eq!(unsafe { fmi2::completed_integrator_step(c, 1, &mut enter, &mut terminate) }, OK);
        assert_eq!((enter, terminate), (0, 0), "no step events, no termination");
    };
    rk4(x[0], (t0, t_end), n, derivative, accept);
}

#[test]
fn a_host_that_stops_at_the_time_event_integrates_the_closed_form() {
    let c = in_event_mode();
    let mut nominal = [0.0];
    assert_eq!(unsafe { fmi2::get_nominals_of_continuous_states(c, nominal.as_mut_ptr(), 1) }, OK);
    assert_eq!(nominal, [1.0]);
    let first = new_discrete_states(c);
    assert_eq!((first.nextEventTimeDefined, first.nextEventTime), (1, EVENT_S), "the time event is announced");
    assert_eq!((first.newDiscreteStatesNeeded, first.terminateSimulation, first.valuesOfContinuousStatesChanged), (0, 0, 0));
    assert_eq!(unsafe { fmi2::enter_continuous_time_mode(c) }, OK);
    integrate(c, 0.0, EVENT_S, 1000);
    assert_eq!(unsafe { fmi2::enter_event_mode(c) }, OK);
    let second = new_discrete_states(c);
    assert_eq!(second.nextEventTimeDefined, 0, "no event after the last one");
    assert_eq!(unsafe { fmi2::enter_continuous_time_mode(c) }, OK);
    integrate(c, EVENT_S, 2.0, 1000);
    let mut x = 0.0;
    assert_eq!(unsafe { fmi2::get_real(c, &X, 1, &mut x) }, OK);
    let exact = (-1.0f64 - 2.0).exp();
    assert!((x - exact).abs() < 1e-12, "x(2) = {x}, closed form {exact}");
    assert_eq!(unsafe { fmi2::terminate(c) }, OK);
    unsafe { fmi2::free_instance(c) };
}

/// The experiment's start reaches the model before the first event update, which importers
/// (fmpy among them) ask for before any fmi2SetTime: started at 1.5 s, past the event, the model
/// announces none and decays at its later rate; one that still thought it was at 0 s would
/// announce an event in the past.
#[test]
fn the_start_time_is_the_models_before_the_first_event_update() {
    let c = instantiate(MODELS, guid(), fmi2Type_fmi2ModelExchange);
    unsafe {
        assert_eq!(fmi2::setup_experiment(c, 0, 0.0, 1.5, 0, 0.0), OK);
        assert_eq!(fmi2::enter_initialization_mode(c), OK);
        assert_eq!(fmi2::exit_initialization_mode(c), OK);
    }
    assert_eq!(new_discrete_states(c).nextEventTimeDefined, 0);
    assert_eq!(unsafe { fmi2::enter_continuous_time_mode(c) }, OK);
    integrate(c, 1.5, 2.0, 500);
    let mut x = 0.0;
    assert_eq!(unsafe { fmi2::get_real(c, &X, 1, &mut x) }, OK);
    // x(1.5) = 1 (the start value), then the rate of 2/s for 0.5 s.
    let exact = (-1.0f64).exp();
    assert!((x - exact).abs() < 1e-12, "x(2) = {x}, closed form {exact}");
    unsafe { fmi2::free_instance(c) };
}

#[test]
fn the_model_exchange_calls_are_refused_outside_their_states_and_with_wrong_lengths() {
    // Each refusal moves the instance to Error, so each gets a fresh one.
    let refused: [(&str, Call); 6] = [
        ("states set in Event Mode", |c| unsafe { fmi2::set_continuous_states(c, &0.5, 1) }),
        ("a step of Co-Simulation", |c| unsafe { fmi2::do_step(c, 0.0, 0.1, 1) }),
        ("a completed step in Event Mode", |c| {
            let (mut a, mut b) = (0, 0);
            unsafe { fmi2::completed_integrator_step(c, 1, &mut a, &mut b) }
        }),
        ("two derivatives of one state", |c| {
            let mut two = [0.0; 2];
            unsafe { fmi2::get_derivatives(c, two.as_mut_ptr(), 2) }
        }),
        ("an event indicator the model does not have", |c| {
            let mut one = [0.0];
            unsafe { fmi2::get_event_indicators(c, one.as_mut_ptr(), 1) }
        }),
        ("a time that is not finite", |c| unsafe { fmi2::set_time(c, f64::NAN) }),
    ];
    for (what, call) in refused {
        let c = in_event_mode();
        assert_eq!(call(c), ERROR, "{what}");
        unsafe { fmi2::free_instance(c) };
    }
    let (mut x, mut dx) = ([0.0], [0.0]);
    // A tunable parameter changes at an event, not between events (FMI 2.0 §3.2.3).
    let c = in_event_mode();
    assert_eq!(unsafe { fmi2::set_boolean(c, &LABEL, 1, &1) }, OK, "in Event Mode");
    assert_eq!(unsafe { fmi2::enter_continuous_time_mode(c) }, OK);
    assert_eq!(unsafe { fmi2::set_boolean(c, &LABEL, 1, &0) }, ERROR, "in Continuous-Time Mode");
    unsafe { fmi2::free_instance(c) };
    // A state that is not finite, in Continuous-Time Mode where states may be set.
    let c = in_event_mode();
    new_discrete_states(c);
    assert_eq!(unsafe { fmi2::enter_continuous_time_mode(c) }, OK);
    assert_eq!(unsafe { fmi2::new_discrete_states(c, &mut new_discrete_states_scratch()) }, ERROR, "no event update outside Event Mode");
    unsafe { fmi2::free_instance(c) };
    let c = in_event_mode();
    assert_eq!(unsafe { fmi2::enter_continuous_time_mode(c) }, OK);
    assert_eq!(unsafe { fmi2::set_continuous_states(c, &f64::INFINITY, 1) }, ERROR);
    unsafe { fmi2::free_instance(c) };
    // Before initialisation, only the nominals may be read.
    let c = instantiate(MODELS, guid(), fmi2Type_fmi2ModelExchange);
    assert_eq!(unsafe { fmi2::get_nominals_of_continuous_states(c, x.as_mut_ptr(), 1) }, OK);
    assert_eq!(unsafe { fmi2::get_derivatives(c, dx.as_mut_ptr(), 1) }, ERROR);
    unsafe { fmi2::free_instance(c) };
}

fn new_discrete_states_scratch() -> fmi2EventInfo {
    fmi2EventInfo {
        newDiscreteStatesNeeded: 0,
        terminateSimulation: 0,
        nominalsOfContinuousStatesChanged: 0,
        valuesOfContinuousStatesChanged: 0,
        nextEventTimeDefined: 0,
        nextEventTime: 0.0,
    }
}

#[test]
fn a_co_simulation_model_is_not_instantiated_for_model_exchange_nor_a_co_simulation_instance_integrated() {
    assert!(instantiate(toy::MODELS, toy::guid(), fmi2Type_fmi2ModelExchange).is_null());
    let c = instantiate(MODELS, guid(), fmi2Type_fmi2CoSimulation);
    assert!(!c.is_null());
    unsafe {
        assert_eq!(fmi2::setup_experiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(fmi2::enter_initialization_mode(c), OK);
        assert_eq!(fmi2::exit_initialization_mode(c), OK);
        assert_eq!(fmi2::set_time(c, 0.5), ERROR, "fmi2SetTime is Model Exchange's");
        fmi2::free_instance(c);
    }
    assert!(instantiate(MODELS, guid(), 7).is_null(), "an fmuType that is neither");
}

mod fmi3_exchange {
    //! The same model through FMI 3.0's Model Exchange functions.

    use super::{guid, EVENT_S, MODELS, X};
    use fmi_slave::fmi3;
    use fmi_slave::fmi_sys::fmi3::*;
    use std::ffi::{c_void, CString};

    unsafe extern "C" fn quiet(_env: *mut c_void, _status: fmi3Status, _category: fmi3String, _message: fmi3String) {}

    const OK: fmi3Status = fmi3Status_fmi3OK;
    const ERROR: fmi3Status = fmi3Status_fmi3Error;

    fn instance() -> fmi3Instance {
        let (name, token, resources) =
            (CString::new("decay").unwrap(), CString::new(guid()).unwrap(), CString::new("/resources/").unwrap());
        let c = unsafe {
            fmi3::instantiate_model_exchange(
                MODELS,
                name.as_ptr(),
                token.as_ptr(),
                resources.as_ptr(),
                false,
                std::ptr::null_mut(),
                Some(quiet),
            )
        };
        assert!(!c.is_null());
        c
    }

    /// (next event defined, next event time) of an event update.
    fn update(c: fmi3Instance) -> (bool, f64) {
        let (mut need, mut stop, mut nominals, mut values, mut defined, mut next) = (true, true, true, true, false, -1.0);
        assert_eq!(
            unsafe { fmi3::update_discrete_states(c, &mut need, &mut stop, &mut nominals, &mut values, &mut defined, &mut next) },
            OK
        );
        assert_eq!((need, stop, nominals, values), (false, false, false, false));
        (defined, next)
    }

    /// [`super::rk4`] through FMI 3.0 from `t0` to `t_end`.
    fn integrate(c: fmi3Instance, t0: f64, t_end: f64, n: usize) {
        let mut x = [0.0];
        assert_eq!(unsafe { fmi3::get_continuous_states(c, x.as_mut_ptr(), 1) }, OK);
        let set = |t: f64, x: f64| unsafe {
            assert_eq!(fmi3::set_time(c, t), OK);
            assert_eq!(fmi3::set_continuous_states(c, &x, 1), OK);
        };
        let derivative = |t: f64, x: f64| {
            set(t, x);
            let mut dx = [f64::NAN];
            assert_eq!(unsafe { fmi3::get_continuous_state_derivatives(c, dx.as_mut_ptr(), 1) }, OK);
            dx[0]
        };
        let accept = |t: f64, x: f64| {
            set(t, x);
            let (mut enter, mut terminate) = (true, true);
            assert_eq!(unsafe { fmi3::completed_integrator_step(c, true, &mut enter, &mut terminate) }, OK);
            assert_eq!((enter, terminate), (false, false));
        };
        super::rk4(x[0], (t0, t_end), n, derivative, accept);
    }

    #[test]
    fn a_host_that_stops_at_the_time_event_integrates_the_closed_form_through_fmi3() {
        let c = instance();
        let (mut states, mut indicators) = (0, 7);
        unsafe {
            assert_eq!(fmi3::get_number_of_continuous_states(c, &mut states), OK);
            assert_eq!(fmi3::get_number_of_event_indicators(c, &mut indicators), OK);
            assert_eq!((states, indicators), (1, 0));
            assert_eq!(fmi3::enter_initialization_mode(c, false, 0.0, 0.0, false, 0.0), OK);
            assert_eq!(fmi3::exit_initialization_mode(c), OK);
            assert_eq!(
                fmi3::enter_event_mode(c),
                ERROR,
                "initialization ends in Event Mode; FMI 3.0 enters it from Continuous-Time Mode only"
            );
            fmi3::free_instance(c);
        }
        let c = instance();
        unsafe {
            assert_eq!(fmi3::enter_initialization_mode(c, false, 0.0, 0.0, false, 0.0), OK);
            assert_eq!(fmi3::exit_initialization_mode(c), OK);
        }
        assert_eq!(update(c), (true, EVENT_S));
        assert_eq!(unsafe { fmi3::enter_continuous_time_mode(c) }, OK);
        integrate(c, 0.0, EVENT_S, 1000);
        assert_eq!(unsafe { fmi3::enter_event_mode(c) }, OK);
        assert!(!update(c).0, "no event after the last one");
        assert_eq!(unsafe { fmi3::enter_continuous_time_mode(c) }, OK);
        integrate(c, EVENT_S, 2.0, 1000);
        let mut x = 0.0;
        assert_eq!(unsafe { fmi3::get_float64(c, &X, 1, &mut x, 1) }, OK);
        let exact = (-3.0f64).exp();
        assert!((x - exact).abs() < 1e-12, "x(2) = {x}, closed form {exact}");
        assert_eq!(unsafe { fmi3::terminate(c) }, OK);
        unsafe { fmi3::free_instance(c) };
    }

    #[test]
    fn a_co_simulation_instance_refuses_the_model_exchange_calls() {
        let c = super::toy::fmi3_co_simulation(MODELS, guid(), Some("/resources/"), false, Some(quiet));
        assert!(!c.is_null());
        let mut n = 9;
        assert_eq!(unsafe { fmi3::get_number_of_continuous_states(c, &mut n) }, ERROR);
        assert_eq!(n, 9, "nothing written on a refusal");
        unsafe { fmi3::free_instance(c) };
    }
}

/// The description declares Model Exchange beside Co-Simulation, from the same variables: der(x)
/// names x as its state (FMI 2.0 by 1-based index, FMI 3.0 by value reference), is the one
/// derivative of ModelStructure, and is computed at initialisation; x, given exactly, is not.
#[test]
fn the_description_declares_model_exchange_and_the_state_derivative() {
    assert_eq!(info().continuous_states(), [X]);
    let fmi2 = info().model_description_xml();
    let me = fmi2.find("<ModelExchange modelIdentifier=\"Decay\"").expect("a ModelExchange element");
    assert!(me < fmi2.find("<CoSimulation").unwrap(), "ModelExchange comes first (the XSD's order)");
    let der = &fmi2[fmi2.find("name=\"der(x)\"").unwrap()..];
    assert!(der[..der.find("</ScalarVariable>").unwrap()].contains("derivative=\"1\""), "{der}");
    let structure = &fmi2[fmi2.find("<ModelStructure>").unwrap()..];
    let derivatives = &structure[structure.find("<Derivatives>").unwrap()..structure.find("</Derivatives>").unwrap()];
    assert_eq!(derivatives.matches("<Unknown ").count(), 1, "{derivatives}");
    assert!(derivatives.contains("<Unknown index=\"3\"/>"), "{derivatives}");
    let initial = &structure[structure.find("<InitialUnknowns>").unwrap()..];
    assert!(initial.contains("<Unknown index=\"3\"/>") && !initial.contains("index=\"1\""), "{initial}");

    let fmi3 = info().model_description_xml_fmi3();
    assert!(fmi3.find("<ModelExchange modelIdentifier=\"Decay\"").unwrap() < fmi3.find("<CoSimulation").unwrap());
    let der = &fmi3[fmi3.find("name=\"der(x)\"").unwrap()..];
    assert!(der[..der.find("/>").unwrap()].contains("derivative=\"0\""), "{der}");
    assert!(fmi3.contains("<ContinuousStateDerivative valueReference=\"2\"/>"), "{fmi3}");
    assert!(fmi3.contains("<InitialUnknown valueReference=\"2\"/>"), "{fmi3}");
    // A Co-Simulation model declares no Model Exchange.
    assert!(!toy::info().model_description_xml().contains("ModelExchange"));
}

/// A slave that could integrate is not instantiated for Model Exchange under a description that
/// does not declare it, even one that lists its state; nor under one whose states it does not have.
#[test]
fn model_exchange_needs_a_description_that_declares_it_with_the_models_states() {
    fn undeclared() -> &'static ModelInfo {
        static INFO: OnceLock<ModelInfo> = OnceLock::new();
        INFO.get_or_init(|| ModelInfo { capabilities: Capabilities { model_exchange: false, ..info().capabilities }, ..info().clone() })
    }
    fn undeclared_guid() -> &'static str {
        static GUID: OnceLock<String> = OnceLock::new();
        GUID.get_or_init(|| undeclared().guid())
    }
    const UNDECLARED: &[ModelFactory] = &[ModelFactory {
        info: undeclared,
        guid: undeclared_guid,
        create: |_: &InstantiateContext| Ok(Box::new(Decay::start())),
        configured_by: None,
    }];
    assert!(instantiate(UNDECLARED, undeclared_guid(), fmi2Type_fmi2ModelExchange).is_null());
    let c = instantiate(UNDECLARED, undeclared_guid(), fmi2Type_fmi2CoSimulation);
    assert!(!c.is_null(), "Co-Simulation it is");
    unsafe { fmi2::free_instance(c) };
    // Declared, but listing no state for the model's one.
    fn stateless() -> &'static ModelInfo {
        static INFO: OnceLock<ModelInfo> = OnceLock::new();
        INFO.get_or_init(|| ModelInfo {
            variables: info().variables.iter().filter(|v| v.derivative_of.is_none()).cloned().collect(),
            ..info().clone()
        })
    }
    fn stateless_guid() -> &'static str {
        static GUID: OnceLock<String> = OnceLock::new();
        GUID.get_or_init(|| stateless().guid())
    }
    const STATELESS: &[ModelFactory] = &[ModelFactory {
        info: stateless,
        guid: stateless_guid,
        create: |_: &InstantiateContext| Ok(Box::new(Decay::start())),
        configured_by: None,
    }];
    assert!(stateless().capabilities.model_exchange && stateless().continuous_states().is_empty());
    assert!(instantiate(STATELESS, stateless_guid(), fmi2Type_fmi2ModelExchange).is_null());
}
