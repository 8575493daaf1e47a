//! What the harness knows of the models the FMU binary hosts: only their interfaces (as an importer
//! reads them from modelDescription.xml), nothing of their physics.

use fmi2_host::standard::State;
use fmi_slave::{BaseType, Causality, Initial, ModelInfo, Variability, Variable};
use std::sync::OnceLock;

pub struct Model {
    pub info: &'static ModelInfo,
    pub guid: &'static str,
    /// The variables of each base type, to draw valid value references from.
    pub reals: Vec<&'static Variable>,
    pub integers: Vec<&'static Variable>,
    pub booleans: Vec<&'static Variable>,
    /// One past the largest value reference: the smallest unknown one.
    pub end_vr: u32,
}

impl Model {
    pub fn of_type(&self, base: BaseType) -> &[&'static Variable] {
        match base {
            BaseType::Real => &self.reals,
            BaseType::Integer => &self.integers,
            BaseType::Boolean => &self.booleans,
            BaseType::String => &[],
        }
    }

    /// The variable of that base type with that value reference, if any.
    pub fn variable(&self, vr: u32, base: BaseType) -> Option<&'static Variable> {
        self.of_type(base).iter().copied().find(|v| v.value_reference == vr)
    }
}

/// Every model of `shutter_fmi::MODELS`, in its order.
pub fn models() -> &'static [Model] {
    static MODELS: OnceLock<Vec<Model>> = OnceLock::new();
    MODELS.get_or_init(|| {
        shutter_fmi::MODELS
            .iter()
            .map(|factory| {
                let info = (factory.info)();
                let typed = |base| info.variables.iter().filter(|v| v.var_type.kind() == base).collect::<Vec<_>>();
                Model {
                    info,
                    guid: (factory.guid)(),
                    reals: typed(BaseType::Real),
                    integers: typed(BaseType::Integer),
                    booleans: typed(BaseType::Boolean),
                    end_vr: info.variables.iter().map(|v| v.value_reference + 1).max().unwrap_or(0),
                }
            })
            .collect()
    })
}

/// Whether FMI 2.0 (§4.2.4, the fmi2SetXXX rows of the state table) forbids setting `v` in `state`
/// for certain. Where the standard leaves room (inputs before initialisation), it does not.
pub fn never_settable(v: &Variable, state: State) -> bool {
    if v.variability == Variability::Constant {
        return true;
    }
    // Without an `initial` attribute, outputs, locals and calculated parameters are calculated.
    let initial = v.initial.or(match v.causality {
        Causality::Parameter => Some(Initial::Exact),
        Causality::Input => None,
        Causality::Output | Causality::Local | Causality::CalculatedParameter => Some(Initial::Calculated),
    });
    if initial == Some(Initial::Calculated) {
        return true;
    }
    match state {
        State::Instantiated => false,
        State::InitializationMode => !(v.causality == Causality::Input || initial == Some(Initial::Exact)),
        State::StepComplete => {
            !(v.causality == Causality::Input || (v.causality == Causality::Parameter && v.variability == Variability::Tunable))
        }
        // Setting anything is not allowed in the other states at all: the state table says so.
        _ => true,
    }
}

/// Whether reading `v` can only fail through a bad call: an importer can always read back the
/// inputs and parameters an FMU holds; outputs and calculated values may fail to compute.
pub fn always_readable(v: &Variable) -> bool {
    matches!(v.causality, Causality::Input | Causality::Parameter)
}

/// The declared [min, max] of a variable, as Reals (unbounded sides are infinite).
pub fn bounds(v: &Variable) -> (f64, f64) {
    use fmi_slave::VariableType::*;
    match v.var_type {
        Real { min, max, .. } => (min.unwrap_or(f64::NEG_INFINITY), max.unwrap_or(f64::INFINITY)),
        Integer { min, max, .. } => (min.map_or(f64::NEG_INFINITY, f64::from), max.map_or(f64::INFINITY, f64::from)),
        Boolean { .. } => (0.0, 1.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shutter(name: &str) -> &'static Variable {
        models()[0].info.variables.iter().find(|v| v.name == name).expect("a shutter variable")
    }

    #[test]
    fn the_state_table_decides_what_can_never_be_set() {
        let (input, parameter, output) = (shutter("omega"), shutter("shaft.mass"), shutter("shaft.speed"));
        let calculated = shutter("derived.cage_ratio");
        assert!(never_settable(output, State::Instantiated) && never_settable(calculated, State::InitializationMode));
        // A fixed parameter is set before or during initialisation, never while stepping.
        assert!(!never_settable(parameter, State::Instantiated) && !never_settable(parameter, State::InitializationMode));
        assert!(never_settable(parameter, State::StepComplete));
        assert!(!never_settable(input, State::StepComplete) && never_settable(input, State::Terminated));
    }
}
