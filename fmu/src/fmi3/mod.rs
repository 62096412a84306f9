//! The FMI 3.0 Co-Simulation edge, beside the FMI 2.0 one: the same [`Model`](crate::Model)s, variable tables,
//! state machine ([`crate::instance`]), checks, FMU states and logger, reached through the
//! `fmi3*` C functions that [`crate::export_fmi3!`] generates, and a `modelDescription.xml`
//! with `fmiVersion="3.0"` written from the same table ([`describe`]).
//!
//! What differs from FMI 2.0 and how it maps:
//! - value references are unique over all variables: `0` is the independent variable `time`
//!   (read-only, Float64), and the variable at position `i` of the table (0-based) is `i + 1`
//!   (so FMI 3.0 value references are the FMI 2.0 `ModelStructure` indices);
//! - types: Real is `Float64`, Integer `Int32`, Boolean `Boolean` (C `bool`), String `String`;
//!   the other typed calls (Float32, Int8..UInt64, Binary, Clock) exist and refuse any value
//!   reference with the reason (no variable of that type);
//! - `fmi3EnterInitializationMode` takes what `fmi2SetupExperiment` took;
//! - `fmi3DoStep` never returns early (`earlyReturn = false`, `lastSuccessfulTime` = the FMU's
//!   time after the call) and has no event mode (`eventHandlingNeeded = false`); a model that
//!   asks to stop gives `fmi3Warning` with `terminateSimulation = true` after the step is done;
//!   a model that discards a step gives `fmi3Discard` with `terminateSimulation = true` and the
//!   time unchanged;
//! - everything outside Co-Simulation in Step Mode (Model Exchange, Scheduled Execution, event
//!   mode, clocks, configuration mode, derivatives) returns `fmi3Error` (or NULL from the
//!   instantiate functions) with the reason logged.

pub mod describe;
pub mod ffi;

#[doc(hidden)]
pub mod __macro;

#[cfg(test)]
mod tests;

use crate::table::{VarDef, VarTable};
use modeldescription::VarType;

/// Value reference of the independent variable `time`.
pub const TIME_VR: u32 = 0;

/// The FMI 3.0 value reference of the table's variable at `index` (0-based).
pub fn value_reference(index: usize) -> u32 {
    index as u32 + 1
}

/// The table's variable behind FMI 3.0 value reference `vr` (None for `time` and unknown ones).
pub fn variable(table: &VarTable, vr: u32) -> Option<&VarDef> {
    vr.checked_sub(1).and_then(|i| table.vars().get(i as usize))
}

/// The FMI 3.0 name of a table type.
pub fn type_name(t: VarType) -> &'static str {
    match t {
        VarType::Real => "Float64",
        VarType::Integer => "Int32",
        VarType::Boolean => "Boolean",
        VarType::String => "String",
        VarType::Enumeration => "Enumeration",
    }
}

/// What FMI 3.0 value reference `vr` is, for refusals: "`name` (Float64)", or "no variable".
pub fn what_is(table: &VarTable, vr: u32) -> String {
    if vr == TIME_VR {
        return "`time` (Float64, the independent variable)".into();
    }
    match variable(table, vr) {
        Some(v) => format!("`{}` ({})", v.name, type_name(v.var_type())),
        None => format!("no variable (valid: 0..={})", table.vars().len()),
    }
}

/// The FMI 3.0 C types (from `fmi3-sys`, shared with importers).
pub use fmi3_sys as types;
