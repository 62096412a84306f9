//! A generic FMI 2.0 and FMI 3.0 Co-Simulation export layer.
//!
//! A model implements the small, safe [`Model`] trait and declares its variables in one
//! [`VarTable`]. [`export_fmi2!`] then generates all 34 `fmi2*` C functions for it, and
//! [`describe`](fn@describe) writes the matching `modelDescription.xml` from the same table;
//! [`export_fmi3!`] and [`fmi3::describe::describe`] do the same for FMI 3.0 ([`fmi3`]). Both
//! macros go into one library: the symbol sets do not overlap, and one binary serves both FMUs.
//!
//! What the layer does for every model (in the style of the Reference FMUs):
//! - a state machine with, per function, the set of states it may be called in
//!   ([`instance::mask`]); every refused call returns `fmi2Error`, logs a plain reason through the
//!   importer's logger (with its `componentEnvironment`) and changes nothing;
//! - checks of NULL pointers, value references, variable types, causality/variability rules,
//!   NaN/inf, bounds, communication points and the stop time;
//! - FMU state get/set/free and (de)serialisation;
//! - no global state: every instance is independent and may move between threads;
//! - no panic crosses the C boundary (`catch_unwind` around every entry point).
#![warn(missing_docs)]

pub mod bytes;
pub mod describe;
pub mod ffi;
pub mod fmi3;
pub mod instance;
pub mod logger;
pub mod states;
pub mod table;

/// The FMI 2.0 C types (from `fmi2-sys`, shared with the importer).
pub use fmi2_sys as types;

pub use describe::describe;
/// The causality of a variable (from `modeldescription`), for models that read their table.
pub use modeldescription::Causality;
pub use table::{BooleanVar, IntegerVar, RealVar, Spec, Store, StringVar, Value, VarDef, VarTable};

use std::path::Path;

/// Errors of the layer itself (tables, URIs, saved states).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The variable table is inconsistent.
    #[error("variable table: {0}")]
    Table(String),
    /// The resource location is not a usable file URI.
    #[error(transparent)]
    Uri(#[from] fmi2_sys::UriError),
    /// A saved or serialised FMU state does not fit this instance.
    #[error("FMU state: {0}")]
    State(String),
    /// The model description could not be written.
    #[error(transparent)]
    Description(#[from] modeldescription::Error),
}

/// How a model reports a failure; maps to the FMI status returned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// `fmi2Discard`: this step could not be done (the instance stays usable for
    /// `fmi2GetBooleanStatus(fmi2Terminated)`, getters and `fmi2Terminate`).
    #[error("{0}")]
    Discard(String),
    /// `fmi2Error`: the instance cannot continue.
    #[error("{0}")]
    Error(String),
    /// `fmi2Fatal`: the model's state is corrupted; no function but `fmi2FreeInstance` may be
    /// called on any instance of it any more.
    #[error("{0}")]
    Fatal(String),
}

/// What a successful step reports.
#[derive(Debug, Clone, PartialEq)]
pub enum StepOutcome {
    /// Go on.
    Continue,
    /// The model asks the master to stop (e.g. the payload fell): `fmi2DoStep` returns
    /// `fmi2Discard` and `fmi2GetBooleanStatus(fmi2Terminated)` gives true.
    Terminate(String),
}

/// Fixed facts about a model, for the XML.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelMeta {
    /// `modelName`.
    pub model_name: String,
    /// `description`.
    pub description: String,
    /// `DefaultExperiment@stepSize` \[s\].
    pub default_step: f64,
    /// `DefaultExperiment@stopTime` \[s\].
    pub default_stop: f64,
}

/// Log sink handed to model code.
pub trait Log {
    /// A warning (always logged).
    fn warning(&mut self, message: &str);
    /// An event (logged when debug logging is on).
    fn event(&mut self, message: &str);
}

/// A model the layer can export. All methods are safe Rust; the layer does every FFI check.
pub trait Model: Send + Sized + 'static {
    /// `modelIdentifier`: the shared library's name and the FMU's file name.
    const IDENTIFIER: &'static str;
    /// Configuration fixed at instantiation (e.g. read from `resources/`); it decides the table.
    type Config: Clone + Send + 'static;

    /// Read the configuration; `resources` is the unpacked `resources/` folder, if any.
    fn config(resources: Option<&Path>) -> Result<Self::Config, ModelError>;
    /// Name, description, default experiment.
    fn meta(config: &Self::Config) -> ModelMeta;
    /// The variable table. Must be deterministic for a given config.
    fn table(config: &Self::Config) -> Result<VarTable, Error>;
    /// A model in its start state.
    fn new(config: &Self::Config, table: &VarTable) -> Result<Self, ModelError>;
    /// Compute the initial state and outputs from the parameters and inputs in `store`. Called
    /// at `fmi2ExitInitializationMode`, and before a getter in Initialization Mode reads a value
    /// after something was set (so that outputs are valid in Initialization Mode): it must
    /// give the same result however often it is called on the same store. Dependencies of
    /// the outputs (in Initialization Mode and at communication points) are declared in the
    /// table ([`VarTable::initial_dependencies`], [`VarTable::step_dependencies`]).
    fn initialize(
        &mut self,
        store: &mut Store,
        time: f64,
        log: &mut dyn Log,
    ) -> Result<(), ModelError>;
    /// `fmi2DoStep` from `time` to `time + h` \[s\] with the inputs in `store`; write outputs.
    fn do_step(
        &mut self,
        store: &mut Store,
        time: f64,
        h: f64,
        log: &mut dyn Log,
    ) -> Result<StepOutcome, ModelError>;
    /// Append the model's internal state (everything not in the store) to `out`.
    fn save(&self, out: &mut bytes::Writer);
    /// Restore what [`Model::save`] wrote.
    fn restore(&mut self, input: &mut bytes::Reader<'_>) -> Result<(), Error>;
}

/// Generate the 34 `fmi2*` functions of an FMI 2.0 CS binary for the model type `$model`.
/// Invoke once, in a `cdylib` crate whose library name is the model identifier.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        $crate::__export_fmi2_impl!($model);
    };
}

/// Generate every `fmi3*` function of an FMI 3.0 CS binary for the model type `$model` (in a
/// private module, so it can stand beside [`export_fmi2!`] in the same `cdylib`).
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        $crate::__export_fmi3_impl!($model);
    };
}

#[doc(hidden)]
pub mod __macro;
