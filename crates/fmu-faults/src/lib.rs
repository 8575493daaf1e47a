//! A test-only FMU binary: the ShutterMicrovibration model with one extra parameter, `fault.site`,
//! that makes the model panic inside a chosen callback (or leak memory in every step). It proves that the layer turns a panic
//! anywhere in a model into fmi2Fatal and a log line, leaves the host process running and the other
//! instances untouched, and still frees the faulted instance. It is never packaged into an FMU.

pub mod panic_sites;

use fmi_slave::{Causality, Initial, InstantiateContext, ModelFactory, ModelInfo, Slave, StepFailure, Variability, Variable, VariableType};
use shutter_fmi::shutter;
use std::sync::OnceLock;

/// Where the model misbehaves once `fault.site` names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(i32)]
pub enum Site {
    None = 0,
    SetupExperiment = 1,
    EnterInitializationMode = 2,
    ExitInitializationMode = 3,
    DoStep = 4,
    GetReal = 5,
    SetReal = 6,
    GetInteger = 7,
    SetInteger = 8,
    SetRealInputDerivative = 9,
    SaveState = 10,
    RestoreState = 11,
    Reset = 12,
    /// In the model's destructor, i.e. inside fmi2FreeInstance.
    Drop = 13,
    /// Not a panic: every fmi2DoStep leaks 1 KiB, to show that the leak checks catch leaks.
    LeakInDoStep = 14,
}

impl Site {
    /// The sites that panic.
    pub const ALL: [Site; 13] = [
        Site::SetupExperiment,
        Site::EnterInitializationMode,
        Site::ExitInitializationMode,
        Site::DoStep,
        Site::GetReal,
        Site::SetReal,
        Site::GetInteger,
        Site::SetInteger,
        Site::SetRealInputDerivative,
        Site::SaveState,
        Site::RestoreState,
        Site::Reset,
        Site::Drop,
    ];

    fn from_i32(v: i32) -> Option<Site> {
        [Site::None, Site::LeakInDoStep].into_iter().chain(Site::ALL).find(|s| *s as i32 == v)
    }
}

/// Value reference of `fault.site`: one past the model's largest, so it never collides.
pub fn site_value_reference() -> u32 {
    shutter::model_info().variables.iter().map(|v| v.value_reference).max().unwrap_or(0) + 1
}

/// An instance whose name starts with this panics inside the model's constructor (fmi2Instantiate).
pub const PANIC_IN_INSTANTIATE: &str = "panic-in-instantiate";

pub fn model_info() -> &'static ModelInfo {
    static INFO: OnceLock<ModelInfo> = OnceLock::new();
    INFO.get_or_init(|| {
        let mut info = shutter::model_info().clone();
        info.model_identifier = "ShutterFaultInjection".into();
        info.model_name = "ShutterFaultInjection".into();
        info.description = format!("TEST ONLY: {} — panics where fault.site says", info.description);
        info.variables.push(Variable {
            name: "fault.site".into(),
            value_reference: site_value_reference(),
            description: "where the model misbehaves: 0 nowhere, else a fmu_faults::Site".into(),
            causality: Causality::Parameter,
            variability: Variability::Tunable,
            initial: Some(Initial::Exact),
            var_type: VariableType::Integer { min: Some(0), max: Some(Site::LeakInDoStep as i32), start: Some(0), labels: vec![] },
            output_dependencies: vec![],
            derivative_of: None,
        });
        info
    })
}

pub fn guid() -> &'static str {
    static GUID: OnceLock<String> = OnceLock::new();
    GUID.get_or_init(|| model_info().guid())
}

pub const FACTORY: ModelFactory = ModelFactory { info: model_info, guid, create, configured_by: None };

fn create(context: &InstantiateContext) -> Result<Box<dyn Slave>, String> {
    if context.instance_name.starts_with(PANIC_IN_INSTANTIATE) {
        panic!("injected fault in the model's constructor of '{}'", context.instance_name);
    }
    Ok(Box::new(Faulty { inner: (shutter::FACTORY.create)(context)?, site: Site::None }))
}

/// The shutter model, panicking at `site`.
struct Faulty {
    inner: Box<dyn Slave>,
    site: Site,
}

impl Faulty {
    fn trip(&self, here: Site) {
        if self.site == here {
            match here {
                // A payload that is neither &str nor String: the layer must still report it.
                Site::SetReal => std::panic::panic_any(0xDEAD_u32),
                _ => panic!("injected fault at {here:?}"),
            }
        }
    }
}

impl Slave for Faulty {
    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        self.trip(Site::GetReal);
        self.inner.get_real(vr)
    }
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        self.trip(Site::SetReal);
        self.inner.set_real(vr, value)
    }
    fn get_integer(&mut self, vr: u32) -> Result<i32, String> {
        if vr == site_value_reference() {
            return Ok(self.site as i32);
        }
        self.trip(Site::GetInteger);
        self.inner.get_integer(vr)
    }
    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), String> {
        if vr == site_value_reference() {
            self.site = Site::from_i32(value).ok_or_else(|| format!("fault.site = {value}: allowed 0..={}", Site::LeakInDoStep as i32))?;
            return Ok(());
        }
        self.trip(Site::SetInteger);
        self.inner.set_integer(vr, value)
    }
    fn set_real_input_derivative(&mut self, vr: u32, order: i32, value: f64) -> Result<(), String> {
        self.trip(Site::SetRealInputDerivative);
        self.inner.set_real_input_derivative(vr, order, value)
    }
    fn setup_experiment(&mut self, start: f64, stop: Option<f64>, tolerance: Option<f64>) -> Result<(), String> {
        self.trip(Site::SetupExperiment);
        self.inner.setup_experiment(start, stop, tolerance)
    }
    fn enter_initialization_mode(&mut self) -> Result<(), String> {
        self.trip(Site::EnterInitializationMode);
        self.inner.enter_initialization_mode()
    }
    fn exit_initialization_mode(&mut self) -> Result<(), String> {
        self.trip(Site::ExitInitializationMode);
        self.inner.exit_initialization_mode()
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure> {
        self.trip(Site::DoStep);
        if self.site == Site::LeakInDoStep {
            // black_box: an allocation nobody reads could be optimised away.
            std::hint::black_box(Box::leak(vec![0u8; 1024].into_boxed_slice()));
        }
        self.inner.do_step(t, h)
    }
    fn reset(&mut self) {
        self.trip(Site::Reset);
        self.inner.reset();
        self.site = Site::None;
    }
    fn save_state(&self) -> Vec<u8> {
        self.trip(Site::SaveState);
        let mut bytes = self.inner.save_state();
        bytes.extend_from_slice(&(self.site as i32).to_le_bytes());
        bytes
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), String> {
        self.trip(Site::RestoreState);
        let (inner, site) = bytes.split_at(bytes.len().checked_sub(4).ok_or("state too short for fault.site")?);
        let site = i32::from_le_bytes(site.try_into().expect("4 bytes"));
        self.inner.restore_state(inner)?;
        self.site = Site::from_i32(site).ok_or("state holds an unknown fault.site")?;
        Ok(())
    }
}

impl Drop for Faulty {
    fn drop(&mut self) {
        if self.site == Site::Drop && !std::thread::panicking() {
            panic!("injected fault in the model's destructor");
        }
    }
}

/// The test binary hosts the fault model beside the product's, so both can be compared in one load.
pub const MODELS: &[ModelFactory] = &[FACTORY];

fmi_slave::export_fmi2!(crate::MODELS);
