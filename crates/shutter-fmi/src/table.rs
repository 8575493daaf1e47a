//! The variable table of a model: one row per variable, numbered by position (the value reference),
//! each carrying what the adapter does with it (its role) and the variable as modelDescription.xml
//! declares it. Both models build theirs with this, so their interfaces follow one convention.

use fmi_slave::{Causality, Initial, ModelInfo, Variability, Variable, VariableType};
use std::sync::OnceLock;

/// One variable of a model and the role its adapter gives it.
pub(crate) struct Row<R> {
    pub role: R,
    pub variable: Variable,
    /// For a state derivative: the name of the state it is the derivative of, resolved to its
    /// value reference when the table numbers its rows.
    derivative_of: Option<String>,
}

impl<R> Row<R> {
    fn new(role: R, name: impl Into<String>, description: impl Into<String>, causality: Causality, var_type: VariableType) -> Self {
        let (variability, initial) = match causality {
            Causality::Input | Causality::Output => (Variability::Continuous, None),
            Causality::CalculatedParameter => (Variability::Fixed, Some(Initial::Calculated)),
            _ => (Variability::Fixed, Some(Initial::Exact)),
        };
        Self {
            role,
            variable: Variable {
                name: name.into(),
                // Set by the table: the row's position.
                value_reference: 0,
                description: description.into(),
                causality,
                variability,
                initial,
                var_type,
                output_dependencies: Vec::new(),
                derivative_of: None,
            },
            derivative_of: None,
        }
    }

    /// Declares this Real the time derivative of the continuous state `state` (a row of the same
    /// table): Model Exchange's importer integrates it.
    pub fn derivative_of(mut self, state: impl Into<String>) -> Self {
        self.derivative_of = Some(state.into());
        self
    }

    /// A continuous local of the model's state, computed from the start state at initialisation.
    pub fn state(role: R, name: impl Into<String>, description: impl Into<String>, var_type: VariableType) -> Self {
        let mut row = Self::new(role, name, description, Causality::Local, var_type);
        row.variable.variability = Variability::Continuous;
        row.variable.initial = Some(Initial::Calculated);
        row
    }

    /// A continuous input.
    pub fn input(role: R, name: impl Into<String>, description: impl Into<String>, var_type: VariableType) -> Self {
        Self::new(role, name, description, Causality::Input, var_type)
    }

    /// An output: continuous if Real, discrete otherwise (FMI 2.0 allows only Reals to be
    /// continuous); `depends_on` are the value references of inputs it follows at once.
    pub fn output(role: R, name: impl Into<String>, description: impl Into<String>, var_type: VariableType, depends_on: Vec<u32>) -> Self {
        let mut row = Self::new(role, name, description, Causality::Output, var_type);
        if !matches!(row.variable.var_type, VariableType::Real { .. }) {
            row.variable.variability = Variability::Discrete;
        }
        row.variable.output_dependencies = depends_on;
        row
    }

    /// A fixed parameter with an exact start value.
    pub fn parameter(role: R, name: impl Into<String>, description: impl Into<String>, var_type: VariableType) -> Self {
        Self::new(role, name, description, Causality::Parameter, var_type)
    }

    /// A fixed parameter that picks one of `labels` by index 0 … n − 1.
    pub fn choice(role: R, name: impl Into<String>, description: impl Into<String>, labels: &[&str], start: i32) -> Self {
        let last = labels.len() as i32 - 1;
        Self::parameter(
            role,
            name,
            description,
            VariableType::Integer {
                min: Some(0),
                max: Some(last),
                start: Some(start),
                labels: labels.iter().map(|l| l.to_string()).collect(),
            },
        )
    }

    /// A quantity computed from the parameters.
    pub fn calculated(role: R, name: impl Into<String>, description: impl Into<String>, var_type: VariableType) -> Self {
        Self::new(role, name, description, Causality::CalculatedParameter, var_type)
    }
}

/// The choice `value` names among `labels`, or the error naming the value and the allowed ones.
pub(crate) fn check_choice(name: &str, value: i32, labels: &[&str]) -> Result<usize, String> {
    match usize::try_from(value).ok().filter(|&i| i < labels.len()) {
        Some(index) => Ok(index),
        None => {
            let options: Vec<String> = labels.iter().enumerate().map(|(i, l)| format!("{i} ({l})")).collect();
            Err(format!("{name} = {value} is out of range: allowed {}", options.join(" or ")))
        }
    }
}

/// A model's rows in value-reference order.
pub(crate) struct VariableTable<R> {
    rows: Vec<Row<R>>,
}

impl<R> VariableTable<R> {
    /// Numbers the rows: the value reference of each is its position; and names each derivative's
    /// state by its value reference.
    pub fn new(mut rows: Vec<Row<R>>) -> Self {
        for (vr, row) in rows.iter_mut().enumerate() {
            row.variable.value_reference = vr as u32;
        }
        let position = |name: &str, rows: &[Row<R>]| rows.iter().position(|row| row.variable.name == name);
        for i in 0..rows.len() {
            if let Some(state) = rows[i].derivative_of.clone() {
                let vr = position(&state, &rows)
                    .unwrap_or_else(|| panic!("{} is the derivative of {state}, which has no row", rows[i].variable.name));
                rows[i].variable.derivative_of = Some(vr as u32);
            }
        }
        Self { rows }
    }

    pub fn role(&self, vr: u32) -> Option<&R> {
        self.rows.get(vr as usize).map(|row| &row.role)
    }

    pub fn value_reference(&self, name: &str) -> Option<u32> {
        self.rows.iter().position(|row| row.variable.name == name).map(|i| i as u32)
    }

    pub fn variables(&self) -> Vec<Variable> {
        self.rows.iter().map(|row| row.variable.clone()).collect()
    }
}

/// The public face of a model's adapter, the same for every model: `model_info`, `guid`,
/// `value_reference` and the binary's `FACTORY`, from its [`Interface`] and the function that makes
/// a fresh slave for an instantiation.
macro_rules! model_entry_points {
    ($interface:ident, $new_slave:expr) => {
        /// The model's interface, from which modelDescription.xml, the GUID and the documentation come.
        pub fn model_info() -> &'static fmi_slave::ModelInfo {
            $interface.info()
        }

        pub fn guid() -> &'static str {
            $interface.guid()
        }

        /// Value reference of a variable by name (tests, the packager's documentation).
        pub fn value_reference(name: &str) -> Option<u32> {
            $interface.table().value_reference(name)
        }

        /// The binary's entry for this model.
        pub const FACTORY: fmi_slave::ModelFactory = fmi_slave::ModelFactory { info: model_info, guid, create, configured_by: None };

        fn create(context: &fmi_slave::InstantiateContext) -> Result<Box<dyn fmi_slave::Slave>, String> {
            let new_slave: fn(&fmi_slave::InstantiateContext) -> _ = $new_slave;
            Ok(Box::new(new_slave(context)))
        }
    };
}
pub(crate) use model_entry_points;

/// What makes a model's interface: its identifier, description, rows and default stop time.
pub(crate) struct Definition<R> {
    pub identifier: &'static str,
    pub description: String,
    pub rows: Vec<Row<R>>,
    pub stop_time_s: f64,
    /// In Model Exchange, the adapter answers fmi2GetDirectionalDerivative.
    pub directional_derivatives: bool,
}

/// A model's interface, built once on first use: the table, the ModelInfo (modelDescription.xml,
/// documentation) and the GUID it hashes to.
pub(crate) struct Interface<R: 'static> {
    define: fn() -> Definition<R>,
    built: OnceLock<(VariableTable<R>, ModelInfo)>,
    guid: OnceLock<String>,
}

impl<R: Send + Sync> Interface<R> {
    pub const fn new(define: fn() -> Definition<R>) -> Self {
        Self { define, built: OnceLock::new(), guid: OnceLock::new() }
    }

    fn built(&'static self) -> &'static (VariableTable<R>, ModelInfo) {
        self.built.get_or_init(|| {
            let d = (self.define)();
            let table = VariableTable::new(d.rows);
            let info = crate::project_model_info(d.identifier, &d.description, table.variables(), d.stop_time_s, d.directional_derivatives);
            (table, info)
        })
    }

    pub fn table(&'static self) -> &'static VariableTable<R> {
        &self.built().0
    }

    pub fn info(&'static self) -> &'static ModelInfo {
        &self.built().1
    }

    pub fn guid(&'static self) -> &'static str {
        self.guid.get_or_init(|| self.info().guid())
    }
}
