//! FMI 2.0 `modelDescription.xml`: types, writer and parser.
//!
//! The types follow the FMI 2.0.x schema (`fmi2ModelDescription.xsd`) for the parts that
//! Co-Simulation FMUs use: root attributes, `CoSimulation` (and `ModelExchange`, parsed so that an
//! importer can tell a Model-Exchange-only FMU apart), `UnitDefinitions`, `TypeDefinitions`,
//! `LogCategories`, `DefaultExperiment`, `ModelVariables` with the four basic types plus
//! `Enumeration`, and `ModelStructure` (`Outputs`, `Derivatives`, `InitialUnknowns`).
//!
//! Attributes this crate does not model (vendor extensions) are ignored when parsing, as the
//! standard asks tools to do. Parse errors carry the path of the element or attribute at fault,
//! e.g. `ModelVariables.ScalarVariable[3].@valueReference`.
//!
//! ```
//! use modeldescription::ModelDescription;
//! let xml = r#"<?xml version="1.0" encoding="UTF-8"?>
//! <fmiModelDescription fmiVersion="2.0" modelName="m" guid="{1}">
//!   <CoSimulation modelIdentifier="m"/>
//!   <ModelVariables>
//!     <ScalarVariable name="x" valueReference="0" causality="output"><Real/></ScalarVariable>
//!   </ModelVariables>
//!   <ModelStructure><Outputs><Unknown index="1"/></Outputs></ModelStructure>
//! </fmiModelDescription>"#;
//! let md = ModelDescription::from_xml(xml).unwrap();
//! assert_eq!(md.variables()[0].name, "x");
//! let again = ModelDescription::from_xml(&md.to_xml().unwrap()).unwrap();
//! assert_eq!(md, again);
//! ```
#![warn(missing_docs)]

pub mod fmi3;
pub mod fmi3_reader;
mod io;
mod structure;
mod types;
mod variables;

pub use structure::*;
pub use types::*;
pub use variables::*;

use serde::{Deserialize, Serialize};

/// Largest `modelDescription.xml` read \[bytes\]: 64 MiB (ours, with 256 robots, is a few MB).
pub const MAX_DESCRIPTION_BYTES: u64 = 64 << 20;

/// Everything that can go wrong reading or writing a model description.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The XML is not well formed, or does not match the FMI 2.0 schema at `path`.
    #[error("{source_name}: invalid modelDescription at `{path}`: {message}")]
    Parse {
        /// File name (or `<string>`).
        source_name: String,
        /// Element/attribute path, e.g. `ModelVariables.ScalarVariable[2].@causality`.
        path: String,
        /// What the parser said.
        message: String,
    },
    /// The XML parsed, but breaks a rule of the standard.
    #[error("{source_name}: {element}: {message}")]
    Invalid {
        /// File name (or `<string>`).
        source_name: String,
        /// Element or attribute at fault.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// Could not read the file.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// Serialisation failed.
    #[error("cannot write modelDescription: {0}")]
    Write(String),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, Error>;

fn is_false(b: &bool) -> bool {
    !*b
}

/// `<fmiModelDescription>`, the root element.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename = "fmiModelDescription")]
pub struct ModelDescription {
    /// Always `"2.0"` for the FMUs this crate writes; the parser accepts any and leaves the check
    /// to the caller, who can then name the version in the error.
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    /// Name of the model.
    #[serde(rename = "@modelName")]
    pub model_name: String,
    /// Fingerprint that must be passed to `fmi2Instantiate`.
    #[serde(rename = "@guid")]
    pub guid: String,
    /// Free text.
    #[serde(
        rename = "@description",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub description: Option<String>,
    /// Author.
    #[serde(rename = "@author", skip_serializing_if = "Option::is_none", default)]
    pub author: Option<String>,
    /// Model version.
    #[serde(rename = "@version", skip_serializing_if = "Option::is_none", default)]
    pub version: Option<String>,
    /// Copyright.
    #[serde(
        rename = "@copyright",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub copyright: Option<String>,
    /// License.
    #[serde(rename = "@license", skip_serializing_if = "Option::is_none", default)]
    pub license: Option<String>,
    /// Tool that generated the XML.
    #[serde(
        rename = "@generationTool",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub generation_tool: Option<String>,
    /// Timestamp (left out by our writer, so that exports are reproducible).
    #[serde(
        rename = "@generationDateAndTime",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub generation_date_and_time: Option<String>,
    /// `flat` or `structured`.
    #[serde(
        rename = "@variableNamingConvention",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub variable_naming_convention: Option<String>,
    /// Number of event indicators (Model Exchange).
    #[serde(
        rename = "@numberOfEventIndicators",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub number_of_event_indicators: Option<u32>,
    /// Model Exchange capabilities, if the FMU supports it.
    #[serde(
        rename = "ModelExchange",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub model_exchange: Option<ModelExchange>,
    /// Co-Simulation capabilities, if the FMU supports it.
    #[serde(
        rename = "CoSimulation",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub co_simulation: Option<CoSimulation>,
    /// Units.
    #[serde(
        rename = "UnitDefinitions",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub unit_definitions: Option<UnitDefinitions>,
    /// Simple types.
    #[serde(
        rename = "TypeDefinitions",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub type_definitions: Option<TypeDefinitions>,
    /// Log categories.
    #[serde(
        rename = "LogCategories",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub log_categories: Option<LogCategories>,
    /// Default experiment.
    #[serde(
        rename = "DefaultExperiment",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub default_experiment: Option<DefaultExperiment>,
    /// The variables.
    #[serde(rename = "ModelVariables", default)]
    pub model_variables: ModelVariables,
    /// Outputs, derivatives and initial unknowns.
    #[serde(rename = "ModelStructure", default)]
    pub model_structure: ModelStructure,
}

/// `<CoSimulation>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CoSimulation {
    /// Name of the shared library (without extension) and prefix of the functions.
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    /// Needs an external tool.
    #[serde(
        rename = "@needsExecutionTool",
        default,
        skip_serializing_if = "is_false"
    )]
    pub needs_execution_tool: bool,
    /// Can change the step size between steps.
    #[serde(rename = "@canHandleVariableCommunicationStepSize", default)]
    pub can_handle_variable_communication_step_size: bool,
    /// Can interpolate inputs (needs `fmi2SetRealInputDerivatives`).
    #[serde(rename = "@canInterpolateInputs", default)]
    pub can_interpolate_inputs: bool,
    /// Max output derivative order.
    #[serde(rename = "@maxOutputDerivativeOrder", default)]
    pub max_output_derivative_order: u32,
    /// Can run asynchronously (the standard's spelling).
    #[serde(rename = "@canRunAsynchronuously", default)]
    pub can_run_asynchronuously: bool,
    /// Only one instance per process.
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess", default)]
    pub can_be_instantiated_only_once_per_process: bool,
    /// Does not use the importer's allocator.
    #[serde(rename = "@canNotUseMemoryManagementFunctions", default)]
    pub can_not_use_memory_management_functions: bool,
    /// `fmi2GetFMUstate`/`fmi2SetFMUstate` work.
    #[serde(rename = "@canGetAndSetFMUstate", default)]
    pub can_get_and_set_fmu_state: bool,
    /// `fmi2SerializeFMUstate` works.
    #[serde(rename = "@canSerializeFMUstate", default)]
    pub can_serialize_fmu_state: bool,
    /// Directional derivatives available.
    #[serde(rename = "@providesDirectionalDerivative", default)]
    pub provides_directional_derivative: bool,
    /// Source files, if shipped.
    #[serde(
        rename = "SourceFiles",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub source_files: Option<SourceFiles>,
}

/// `<ModelExchange>` (read and written back whole, so that a description passes through
/// unchanged; we do not export Model Exchange FMUs ourselves).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelExchange {
    /// Library name.
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    /// Needs an external tool.
    #[serde(rename = "@needsExecutionTool", default)]
    pub needs_execution_tool: bool,
    /// `fmi2CompletedIntegratorStep` need not be called.
    #[serde(rename = "@completedIntegratorStepNotNeeded", default)]
    pub completed_integrator_step_not_needed: bool,
    /// Only one instance per process.
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess", default)]
    pub can_be_instantiated_only_once_per_process: bool,
    /// Does not use the importer's allocator.
    #[serde(rename = "@canNotUseMemoryManagementFunctions", default)]
    pub can_not_use_memory_management_functions: bool,
    /// `fmi2GetFMUstate`/`fmi2SetFMUstate` work.
    #[serde(rename = "@canGetAndSetFMUstate", default)]
    pub can_get_and_set_fmu_state: bool,
    /// `fmi2SerializeFMUstate` works.
    #[serde(rename = "@canSerializeFMUstate", default)]
    pub can_serialize_fmu_state: bool,
    /// Directional derivatives available.
    #[serde(rename = "@providesDirectionalDerivative", default)]
    pub provides_directional_derivative: bool,
    /// Source files, if shipped.
    #[serde(
        rename = "SourceFiles",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub source_files: Option<SourceFiles>,
}

/// `<SourceFiles>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SourceFiles {
    /// Files.
    #[serde(rename = "File", default)]
    pub files: Vec<SourceFile>,
}

/// `<File name=".."/>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SourceFile {
    /// Path relative to `sources/`.
    #[serde(rename = "@name")]
    pub name: String,
}

#[cfg(test)]
mod tests;
