//! A model of the tests' own making: a switch (a tunable Boolean parameter) and a counter of the
//! steps taken while it is on, which panics at a step from t = 100 s (for the panic test).

use fmi_slave::fmi3;
use fmi_slave::fmi_sys::fmi2::fmi2CallbackFunctions;
use fmi_slave::fmi_sys::fmi3::{fmi3Instance, fmi3LogMessageCallback};
use fmi_slave::{
    Capabilities, Causality, Initial, InstantiateContext, LogCategory, ModelFactory, ModelInfo, Slave, StepFailure, Variability, Variable,
    VariableType,
};
use std::ffi::CString;
use std::sync::OnceLock;

pub const SWITCH: u32 = 0;
pub const COUNT: u32 = 1;
pub const RATE: u32 = 2;

pub fn info() -> &'static ModelInfo {
    static INFO: OnceLock<ModelInfo> = OnceLock::new();
    INFO.get_or_init(|| {
        let variable = |name: &str, vr, causality, variability, initial, var_type| Variable {
            name: name.into(),
            value_reference: vr,
            description: String::new(),
            causality,
            variability,
            initial,
            var_type,
            output_dependencies: vec![],
            derivative_of: None,
        };
        ModelInfo {
            model_name: "Toy".into(),
            model_identifier: "Toy".into(),
            description: "a switch and a counter of steps taken while it is on".into(),
            author: String::new(),
            version: "1".into(),
            generation_tool: "test".into(),
            license: String::new(),
            variables: vec![
                variable(
                    "switch",
                    SWITCH,
                    Causality::Parameter,
                    Variability::Tunable,
                    Some(Initial::Exact),
                    VariableType::Boolean { start: Some(false) },
                ),
                variable(
                    "count",
                    COUNT,
                    Causality::Output,
                    Variability::Continuous,
                    Some(Initial::Calculated),
                    VariableType::Real { unit: None, display_unit: None, min: None, max: None, start: None },
                ),
                variable(
                    "rate",
                    RATE,
                    Causality::Input,
                    Variability::Continuous,
                    None,
                    VariableType::Real { unit: None, display_unit: None, min: None, max: None, start: Some(0.0) },
                ),
            ],
            units: vec![],
            log_categories: ["logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal", "logCalls"]
                .iter()
                .map(|n| LogCategory { name: n.to_string(), description: String::new() })
                .collect(),
            default_experiment: None,
            capabilities: Capabilities::default(),
        }
    })
}

#[derive(Default)]
struct Toy {
    switch: bool,
    count: f64,
    /// The input and its slope (the toy only keeps them).
    rate: (f64, f64),
}

impl Slave for Toy {
    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        Ok(if vr == RATE { self.rate.0 } else { self.count })
    }
    fn set_real(&mut self, _vr: u32, value: f64) -> Result<(), String> {
        self.rate.0 = value;
        Ok(())
    }
    fn get_boolean(&mut self, _vr: u32) -> Result<bool, String> {
        Ok(self.switch)
    }
    fn set_boolean(&mut self, _vr: u32, value: bool) -> Result<(), String> {
        self.switch = value;
        Ok(())
    }
    fn set_real_input_derivative(&mut self, _vr: u32, _order: i32, value: f64) -> Result<(), String> {
        self.rate.1 = value;
        Ok(())
    }
    fn exit_initialization_mode(&mut self) -> Result<(), String> {
        Ok(())
    }
    fn do_step(&mut self, t: f64, _h: f64) -> Result<(), StepFailure> {
        if t >= 100.0 {
            panic!("the toy panics at t = {t} s");
        }
        self.count += self.switch as u8 as f64;
        Ok(())
    }
    fn reset(&mut self) {
        *self = Toy::default();
    }
    fn save_state(&self) -> Vec<u8> {
        vec![self.switch as u8]
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), String> {
        self.switch = bytes.first() == Some(&1);
        Ok(())
    }
}

pub fn guid() -> &'static str {
    static GUID: OnceLock<String> = OnceLock::new();
    GUID.get_or_init(|| info().guid())
}

pub const MODELS: &[ModelFactory] =
    &[ModelFactory { info, guid, create: |_: &InstantiateContext| Ok(Box::new(Toy::default())), configured_by: None }];

/// The FMI 2.0 callbacks of these tests: fmi-sys's C logger (Rust cannot define the variadic
/// callback); its messages are not read.
#[allow(dead_code)] // Not every test binary that includes this module speaks FMI 2.0.
pub fn fmi2_callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: Some(fmi_slave::fmi_sys::fmi2::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

/// An FMI 3.0 Co-Simulation instance of the model `guid` names among `models`, without event mode,
/// early return or intermediate update, with `resources` as resourcePath (None: NULL); NULL where it
/// is refused.
pub fn fmi3_co_simulation(
    models: &[ModelFactory],
    guid: &str,
    resources: Option<&str>,
    logging_on: bool,
    log: fmi3LogMessageCallback,
) -> fmi3Instance {
    let (name, token) = (CString::new("toy").unwrap(), CString::new(guid).unwrap());
    let resources = resources.map(|r| CString::new(r).unwrap());
    unsafe {
        fmi3::instantiate_co_simulation(
            models,
            name.as_ptr(),
            token.as_ptr(),
            resources.as_ref().map_or(std::ptr::null(), |r| r.as_ptr()),
            false,
            logging_on,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            log,
            None,
        )
    }
}
