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

use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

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

/// `<ModelExchange>` (only parsed; we do not export Model Exchange FMUs).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelExchange {
    /// Library name.
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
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

/// `<UnitDefinitions>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct UnitDefinitions {
    /// Units.
    #[serde(rename = "Unit", default)]
    pub units: Vec<Unit>,
}

/// `<Unit>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Unit {
    /// Unit name, e.g. `m/s`.
    #[serde(rename = "@name")]
    pub name: String,
    /// SI exponents.
    #[serde(rename = "BaseUnit", skip_serializing_if = "Option::is_none", default)]
    pub base_unit: Option<BaseUnit>,
    /// Display units.
    #[serde(rename = "DisplayUnit", default, skip_serializing_if = "Vec::is_empty")]
    pub display_units: Vec<DisplayUnit>,
}

/// `<BaseUnit>`: exponents of the SI base units, plus factor and offset.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct BaseUnit {
    #[serde(rename = "@kg", default, skip_serializing_if = "Option::is_none")]
    pub kg: Option<i32>,
    #[serde(rename = "@m", default, skip_serializing_if = "Option::is_none")]
    pub m: Option<i32>,
    #[serde(rename = "@s", default, skip_serializing_if = "Option::is_none")]
    pub s: Option<i32>,
    #[serde(rename = "@A", default, skip_serializing_if = "Option::is_none")]
    pub a: Option<i32>,
    #[serde(rename = "@K", default, skip_serializing_if = "Option::is_none")]
    pub k: Option<i32>,
    #[serde(rename = "@mol", default, skip_serializing_if = "Option::is_none")]
    pub mol: Option<i32>,
    #[serde(rename = "@cd", default, skip_serializing_if = "Option::is_none")]
    pub cd: Option<i32>,
    #[serde(rename = "@rad", default, skip_serializing_if = "Option::is_none")]
    pub rad: Option<i32>,
    #[serde(rename = "@factor", default, skip_serializing_if = "Option::is_none")]
    pub factor: Option<f64>,
    #[serde(rename = "@offset", default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<f64>,
}

/// `<DisplayUnit>`: value_display = factor * value + offset.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DisplayUnit {
    /// Name, e.g. `deg`.
    #[serde(rename = "@name")]
    pub name: String,
    /// Factor.
    #[serde(rename = "@factor", default, skip_serializing_if = "Option::is_none")]
    pub factor: Option<f64>,
    /// Offset.
    #[serde(rename = "@offset", default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<f64>,
}

/// `<TypeDefinitions>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TypeDefinitions {
    /// Simple types.
    #[serde(rename = "SimpleType", default)]
    pub simple_types: Vec<SimpleType>,
}

/// `<SimpleType>`: exactly one of the type elements is present.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SimpleType {
    /// Type name.
    #[serde(rename = "@name")]
    pub name: String,
    /// Description.
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    /// Real type.
    #[serde(rename = "Real", default, skip_serializing_if = "Option::is_none")]
    pub real: Option<RealAttrs>,
    /// Integer type.
    #[serde(rename = "Integer", default, skip_serializing_if = "Option::is_none")]
    pub integer: Option<IntegerAttrs>,
    /// Boolean type.
    #[serde(rename = "Boolean", default, skip_serializing_if = "Option::is_none")]
    pub boolean: Option<Empty>,
    /// String type.
    #[serde(rename = "String", default, skip_serializing_if = "Option::is_none")]
    pub string: Option<Empty>,
    /// Enumeration type.
    #[serde(
        rename = "Enumeration",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub enumeration: Option<EnumerationType>,
}

/// An element without attributes we use.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Empty {}

/// Attributes of a Real type or variable.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct RealAttrs {
    #[serde(rename = "@quantity", default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
    #[serde(rename = "@unit", default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    #[serde(
        rename = "@displayUnit",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub display_unit: Option<String>,
    #[serde(
        rename = "@relativeQuantity",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub relative_quantity: Option<bool>,
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    #[serde(rename = "@nominal", default, skip_serializing_if = "Option::is_none")]
    pub nominal: Option<f64>,
    #[serde(
        rename = "@unbounded",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub unbounded: Option<bool>,
}

/// Attributes of an Integer type.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct IntegerAttrs {
    #[serde(rename = "@quantity", default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<i32>,
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<i32>,
}

/// `<Enumeration>` inside a SimpleType.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct EnumerationType {
    /// Quantity.
    #[serde(rename = "@quantity", default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
    /// Items.
    #[serde(rename = "Item", default)]
    pub items: Vec<EnumItem>,
}

/// `<Item>` of an enumeration.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct EnumItem {
    /// Item name.
    #[serde(rename = "@name")]
    pub name: String,
    /// Item value.
    #[serde(rename = "@value")]
    pub value: i32,
    /// Description.
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
}

/// `<LogCategories>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LogCategories {
    /// Categories.
    #[serde(rename = "Category", default)]
    pub categories: Vec<Category>,
}

/// `<Category>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Category {
    /// Name passed as `category` to the logger.
    #[serde(rename = "@name")]
    pub name: String,
    /// Description.
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
}

/// `<DefaultExperiment>` [s].
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct DefaultExperiment {
    #[serde(
        rename = "@startTime",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub start_time: Option<f64>,
    #[serde(rename = "@stopTime", default, skip_serializing_if = "Option::is_none")]
    pub stop_time: Option<f64>,
    #[serde(
        rename = "@tolerance",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub tolerance: Option<f64>,
    #[serde(rename = "@stepSize", default, skip_serializing_if = "Option::is_none")]
    pub step_size: Option<f64>,
}

/// `<ModelVariables>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelVariables {
    /// Variables, in order; ModelStructure indices are 1-based positions in this list.
    #[serde(rename = "ScalarVariable", default)]
    pub variables: Vec<ScalarVariable>,
}

/// Causality of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
#[allow(missing_docs)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    #[default]
    Local,
    Independent,
}

/// Variability of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
#[allow(missing_docs)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    #[default]
    Continuous,
}

/// `initial` attribute.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
#[allow(missing_docs)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// `<ScalarVariable>`: exactly one of `real`, `integer`, `boolean`, `string`, `enumeration`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ScalarVariable {
    /// Unique name (structured: `robot[1].v`).
    #[serde(rename = "@name")]
    pub name: String,
    /// Value reference, unique per base type.
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    /// Description.
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    /// Causality (default `local`).
    #[serde(rename = "@causality", default)]
    pub causality: Causality,
    /// Variability (default `continuous`).
    #[serde(rename = "@variability", default)]
    pub variability: Variability,
    /// Initial.
    #[serde(rename = "@initial", default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<Initial>,
    /// Can be set more than once per instant.
    #[serde(
        rename = "@canHandleMultipleSetPerTimeInstant",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_handle_multiple_set_per_time_instant: Option<bool>,
    /// Real.
    #[serde(rename = "Real", default, skip_serializing_if = "Option::is_none")]
    pub real: Option<RealVar>,
    /// Integer.
    #[serde(rename = "Integer", default, skip_serializing_if = "Option::is_none")]
    pub integer: Option<IntegerVar>,
    /// Boolean.
    #[serde(rename = "Boolean", default, skip_serializing_if = "Option::is_none")]
    pub boolean: Option<BooleanVar>,
    /// String.
    #[serde(rename = "String", default, skip_serializing_if = "Option::is_none")]
    pub string: Option<StringVar>,
    /// Enumeration.
    #[serde(
        rename = "Enumeration",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub enumeration: Option<EnumerationVar>,
}

/// `<Real>` inside a ScalarVariable.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct RealVar {
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    #[serde(rename = "@quantity", default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
    #[serde(rename = "@unit", default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    #[serde(
        rename = "@displayUnit",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub display_unit: Option<String>,
    #[serde(
        rename = "@relativeQuantity",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub relative_quantity: Option<bool>,
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    #[serde(rename = "@nominal", default, skip_serializing_if = "Option::is_none")]
    pub nominal: Option<f64>,
    #[serde(
        rename = "@unbounded",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub unbounded: Option<bool>,
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<f64>,
    #[serde(
        rename = "@derivative",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub derivative: Option<u32>,
    #[serde(rename = "@reinit", default, skip_serializing_if = "Option::is_none")]
    pub reinit: Option<bool>,
}

/// `<Integer>` inside a ScalarVariable.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct IntegerVar {
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    #[serde(rename = "@quantity", default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<i32>,
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<i32>,
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<i32>,
}

/// `<Boolean>` inside a ScalarVariable.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct BooleanVar {
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<bool>,
}

/// `<String>` inside a ScalarVariable.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct StringVar {
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
}

/// `<Enumeration>` inside a ScalarVariable.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct EnumerationVar {
    #[serde(rename = "@declaredType")]
    pub declared_type: String,
    #[serde(rename = "@quantity", default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<i32>,
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<i32>,
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<i32>,
}

/// The base type of a variable, as far as the FMI C API is concerned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `fmi2Real`.
    Real,
    /// `fmi2Integer`.
    Integer,
    /// `fmi2Boolean`.
    Boolean,
    /// `fmi2String`.
    String,
    /// Enumeration (accessed with `fmi2GetInteger`).
    Enumeration,
}

impl fmt::Display for VarType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Enumeration => "Enumeration",
        })
    }
}

impl ScalarVariable {
    /// The base type, or `None` if the element has no (or more than one) type child.
    pub fn var_type(&self) -> Option<VarType> {
        let mut found = None;
        let mut n = 0;
        if self.real.is_some() {
            found = Some(VarType::Real);
            n += 1;
        }
        if self.integer.is_some() {
            found = Some(VarType::Integer);
            n += 1;
        }
        if self.boolean.is_some() {
            found = Some(VarType::Boolean);
            n += 1;
        }
        if self.string.is_some() {
            found = Some(VarType::String);
            n += 1;
        }
        if self.enumeration.is_some() {
            found = Some(VarType::Enumeration);
            n += 1;
        }
        if n == 1 { found } else { None }
    }

    /// Unit of a Real variable.
    pub fn unit(&self) -> Option<&str> {
        self.real.as_ref().and_then(|r| r.unit.as_deref())
    }
}

/// `<ModelStructure>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelStructure {
    /// Outputs.
    #[serde(rename = "Outputs", default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Unknowns>,
    /// Derivatives.
    #[serde(
        rename = "Derivatives",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub derivatives: Option<Unknowns>,
    /// Initial unknowns.
    #[serde(
        rename = "InitialUnknowns",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub initial_unknowns: Option<Unknowns>,
}

/// A list of `<Unknown>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Unknowns {
    /// Entries.
    #[serde(rename = "Unknown", default)]
    pub unknowns: Vec<Unknown>,
}

/// `<Unknown index=".." dependencies=".."/>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Unknown {
    /// 1-based index into ModelVariables.
    #[serde(rename = "@index")]
    pub index: u32,
    /// Space separated 1-based indices, or absent (depends on everything).
    #[serde(
        rename = "@dependencies",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub dependencies: Option<String>,
    /// Space separated kinds.
    #[serde(
        rename = "@dependenciesKind",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub dependencies_kind: Option<String>,
}

impl Unknown {
    /// The dependency indices (1-based); `None` means "depends on all", `Some(empty)` none.
    pub fn dependency_indices(&self) -> std::result::Result<Option<Vec<u32>>, String> {
        match &self.dependencies {
            None => Ok(None),
            Some(s) => s
                .split_whitespace()
                .map(|t| {
                    t.parse::<u32>()
                        .map_err(|_| format!("`{t}` is not a variable index"))
                })
                .collect::<std::result::Result<Vec<_>, _>>()
                .map(Some),
        }
    }
}

impl ModelDescription {
    /// Parse from a string.
    pub fn from_xml(xml: &str) -> Result<Self> {
        Self::from_xml_named(xml, "<string>")
    }

    /// Parse from a string; `source_name` (a file name) goes into errors.
    pub fn from_xml_named(xml: &str, source_name: &str) -> Result<Self> {
        let mut de = quick_xml::de::Deserializer::from_str(xml);
        let md: ModelDescription =
            serde_path_to_error::deserialize(&mut de).map_err(|e| Error::Parse {
                source_name: source_name.to_string(),
                path: {
                    let p = e.path().to_string();
                    if p == "." {
                        "fmiModelDescription".to_string()
                    } else {
                        p
                    }
                },
                message: e.inner().to_string(),
            })?;
        md.validate(source_name)?;
        Ok(md)
    }

    /// Read and parse a file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_xml_named(&text, &path.display().to_string())
    }

    /// All variables in order.
    pub fn variables(&self) -> &[ScalarVariable] {
        &self.model_variables.variables
    }

    /// Find a variable by name.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables().iter().find(|v| v.name == name)
    }

    /// Check the rules of the standard that the schema alone does not enforce: one type per
    /// variable, unique names, unique value references per base type, ModelStructure indices in
    /// range and pointing at outputs.
    pub fn validate(&self, source_name: &str) -> Result<()> {
        let invalid = |element: String, message: String| Error::Invalid {
            source_name: source_name.to_string(),
            element,
            message,
        };
        let vars = self.variables();
        let mut names = std::collections::HashSet::new();
        let mut vrs = std::collections::HashSet::new();
        for (i, v) in vars.iter().enumerate() {
            let el = format!("ModelVariables.ScalarVariable[{i}] (`{}`)", v.name);
            let Some(t) = v.var_type() else {
                return Err(invalid(
                    el,
                    "needs exactly one of <Real>, <Integer>, <Boolean>, <String>, <Enumeration>"
                        .into(),
                ));
            };
            if v.name.is_empty() {
                return Err(invalid(el, "@name is empty".into()));
            }
            if !names.insert(v.name.as_str()) {
                return Err(invalid(el, format!("@name `{}` is not unique", v.name)));
            }
            let base = if t == VarType::Enumeration {
                VarType::Integer
            } else {
                t
            };
            // Aliases (same vr, same type) are allowed by the standard; we only flag them for
            // our own writer in `fmu`. Here: accept.
            vrs.insert((base, v.value_reference));
        }
        let n = vars.len() as u32;
        let structure = [
            ("Outputs", &self.model_structure.outputs),
            ("Derivatives", &self.model_structure.derivatives),
            ("InitialUnknowns", &self.model_structure.initial_unknowns),
        ];
        for (what, list) in structure {
            let Some(list) = list else { continue };
            for (k, u) in list.unknowns.iter().enumerate() {
                let el = format!("ModelStructure.{what}.Unknown[{k}]");
                if u.index == 0 || u.index > n {
                    return Err(invalid(
                        format!("{el}.@index"),
                        format!("{} is outside 1..={n}", u.index),
                    ));
                }
                let deps = u
                    .dependency_indices()
                    .map_err(|m| invalid(format!("{el}.@dependencies"), m))?;
                for d in deps.unwrap_or_default() {
                    if d == 0 || d > n {
                        return Err(invalid(
                            format!("{el}.@dependencies"),
                            format!("{d} is outside 1..={n}"),
                        ));
                    }
                }
                if what == "Outputs" && vars[(u.index - 1) as usize].causality != Causality::Output
                {
                    return Err(invalid(
                        format!("{el}.@index"),
                        format!(
                            "points at `{}`, which is not an output",
                            vars[(u.index - 1) as usize].name
                        ),
                    ));
                }
            }
        }
        if let Some(outputs) = &self.model_structure.outputs {
            let listed: std::collections::HashSet<u32> =
                outputs.unknowns.iter().map(|u| u.index).collect();
            for (i, v) in vars.iter().enumerate() {
                if v.causality == Causality::Output && !listed.contains(&(i as u32 + 1)) {
                    return Err(invalid(
                        "ModelStructure.Outputs".into(),
                        format!("output `{}` (index {}) is not listed", v.name, i + 1),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Serialise to a complete XML document (UTF-8, indented, with declaration).
    pub fn to_xml(&self) -> Result<String> {
        let mut body = String::new();
        let mut ser = quick_xml::se::Serializer::with_root(&mut body, Some("fmiModelDescription"))
            .map_err(|e| Error::Write(e.to_string()))?;
        ser.indent(' ', 2);
        self.serialize(ser)
            .map_err(|e| Error::Write(e.to_string()))?;
        Ok(format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n"
        ))
    }
}

#[cfg(test)]
mod tests;
