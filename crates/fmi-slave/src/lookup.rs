//! From a value reference and a base type to the variable's row, in a few nanoseconds: every
//! fmi2Get/fmi2Set goes through it for each value. Built once per model for the process, not per
//! instance, so that fmi2Instantiate does not pay for it.

use crate::description::{BaseType, ModelInfo, Phase};
use std::collections::BTreeMap;
use std::sync::{Mutex, OnceLock};

/// No variable of that type at that value reference.
const NONE: u32 = u32::MAX;
/// Value references up to this are looked up in a table indexed by them (ours are 0..n); a model
/// with sparser ones falls back to an ordered map.
const DENSE_LIMIT: u32 = 1 << 16;

#[derive(Debug)]
pub(crate) struct VariableLookup {
    rows: Rows,
    /// For each row, bit p: settable in phase p ([`Phase`] as u8), so that fmi2Set* does not work
    /// the rules of FMI 2.0 §4.2.4 out again for every value.
    settable: Vec<u8>,
    /// The continuous states' value references, in their order.
    states: Vec<u32>,
}

#[derive(Debug)]
enum Rows {
    /// `[vr][base type]` → row, or NONE.
    Dense(Vec<[u32; 4]>),
    Sparse(BTreeMap<(u32, u8), u32>),
}

const PHASES: [Phase; 4] = [Phase::Instantiated, Phase::Initialization, Phase::Stepping, Phase::ContinuousTime];

impl VariableLookup {
    fn new(info: &ModelInfo) -> Self {
        let largest = info.variables.iter().map(|v| v.value_reference).max().unwrap_or(0);
        let rows = if largest < DENSE_LIMIT {
            let mut rows = vec![[NONE; 4]; largest as usize + 1];
            for (i, v) in info.variables.iter().enumerate() {
                rows[v.value_reference as usize][v.var_type.kind() as usize] = i as u32;
            }
            Rows::Dense(rows)
        } else {
            Rows::Sparse(info.variables.iter().enumerate().map(|(i, v)| ((v.value_reference, v.var_type.kind() as u8), i as u32)).collect())
        };
        let settable =
            info.variables.iter().map(|v| PHASES.iter().filter(|p| v.settable_in(**p)).fold(0, |m, p| m | 1 << *p as u8)).collect();
        VariableLookup { rows, settable, states: info.continuous_states() }
    }

    /// Whether `vr` is one of the model's continuous states.
    #[inline]
    pub fn is_state(&self, vr: u32) -> bool {
        self.states.contains(&vr)
    }

    /// Whether the variable of `row` may be set in `phase`.
    #[inline]
    pub fn settable(&self, row: usize, phase: Phase) -> bool {
        self.settable.get(row).is_some_and(|m| m & (1 << phase as u8) != 0)
    }

    /// The row of the variable with this value reference and base type.
    #[inline]
    pub fn row(&self, vr: u32, base: BaseType) -> Option<usize> {
        let i = match &self.rows {
            Rows::Dense(rows) => rows.get(vr as usize).map_or(NONE, |r| r[base as usize]),
            Rows::Sparse(map) => map.get(&(vr, base as u8)).copied().unwrap_or(NONE),
        };
        (i != NONE).then_some(i as usize)
    }

    /// The lookup of a model's interface, built at its first instance. Interfaces are `'static` and
    /// few (one per model of the binary), so each is built once and kept, keyed by its address.
    pub fn of(info: &'static ModelInfo) -> &'static VariableLookup {
        static BUILT: OnceLock<Mutex<Vec<(usize, &'static VariableLookup)>>> = OnceLock::new();
        let key = info as *const ModelInfo as usize;
        let mut built = BUILT.get_or_init(Default::default).lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some((_, lookup)) = built.iter().find(|(k, _)| *k == key) {
            return lookup;
        }
        let lookup: &'static VariableLookup = Box::leak(Box::new(VariableLookup::new(info)));
        built.push((key, lookup));
        lookup
    }
}
