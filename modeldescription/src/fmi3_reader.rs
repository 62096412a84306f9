//! Reading an FMI 3.0 `modelDescription.xml` (`fmi3ModelDescription.xsd`), for importers: root
//! attributes, `CoSimulation` (and whether `ModelExchange` / `ScheduledExecution` are offered),
//! `DefaultExperiment`, and `ModelVariables` with every variable type (`Float32`, `Float64`,
//! `Int8` ... `UInt64`, `Boolean`, `String`, `Binary`, `Enumeration`, `Clock`), their
//! dimensions (arrays) and start values. Attributes and elements not modelled here are ignored,
//! as the standard asks tools to do. Writing FMI 3 descriptions is not this file's job.
//!
//! ```
//! use modeldescription::fmi3_reader::{Fmi3ModelDescription, Fmi3Type};
//! let xml = r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="{1}">
//!   <CoSimulation modelIdentifier="m"/>
//!   <ModelVariables>
//!     <Float64 name="time" valueReference="0" causality="independent"/>
//!     <Int32 name="n" valueReference="1" causality="output"/>
//!   </ModelVariables>
//! </fmiModelDescription>"#;
//! let md = Fmi3ModelDescription::from_xml(xml, "<string>").unwrap();
//! assert_eq!(md.variables()[1].var_type, Fmi3Type::Int32);
//! ```

use crate::{Causality, DefaultExperiment, Error, Initial, Result, Variability};
use serde::Deserialize;

/// `<fmiModelDescription>` of FMI 3.0 (the parts an importer uses).
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct Fmi3ModelDescription {
    /// `3.0` (or a later 3.x).
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    /// Name of the model.
    #[serde(rename = "@modelName")]
    pub model_name: String,
    /// The token passed to `fmi3Instantiate*`.
    #[serde(rename = "@instantiationToken")]
    pub instantiation_token: String,
    /// Free text.
    #[serde(rename = "@description", default)]
    pub description: Option<String>,
    /// Tool that generated the XML.
    #[serde(rename = "@generationTool", default)]
    pub generation_tool: Option<String>,
    /// Timestamp.
    #[serde(rename = "@generationDateAndTime", default)]
    pub generation_date_and_time: Option<String>,
    /// Model Exchange, if offered (only its presence matters here).
    #[serde(rename = "ModelExchange", default)]
    pub model_exchange: Option<Fmi3Interface>,
    /// Co-Simulation, if offered.
    #[serde(rename = "CoSimulation", default)]
    pub co_simulation: Option<Fmi3CoSimulation>,
    /// Scheduled Execution, if offered (only its presence matters here).
    #[serde(rename = "ScheduledExecution", default)]
    pub scheduled_execution: Option<Fmi3Interface>,
    /// Default experiment (same attributes as in FMI 2).
    #[serde(rename = "DefaultExperiment", default)]
    pub default_experiment: Option<DefaultExperiment>,
    /// The variables.
    #[serde(rename = "ModelVariables", default)]
    pub model_variables: Fmi3ModelVariables,
    /// `<ModelStructure>`: outputs and initial unknowns with their dependencies.
    #[serde(rename = "ModelStructure", default)]
    pub model_structure: Fmi3ModelStructure,
}

/// `<ModelStructure>` of FMI 3.0 (the parts a master orders its exchange by).
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct Fmi3ModelStructure {
    /// `<Output>` elements.
    #[serde(rename = "Output", default)]
    pub outputs: Vec<Fmi3Dependency>,
    /// `<InitialUnknown>` elements.
    #[serde(rename = "InitialUnknown", default)]
    pub initial_unknowns: Vec<Fmi3Dependency>,
}

/// An `<Output>` or `<InitialUnknown>`: a variable and what it depends on.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct Fmi3Dependency {
    /// The unknown's value reference.
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    /// Space-separated value references, or absent (then it depends on every known).
    #[serde(rename = "@dependencies", default)]
    pub dependencies: Option<String>,
}

impl Fmi3Dependency {
    /// The value references it depends on; `None`: not stated, or not a list of value
    /// references (either way: on every known, the safe reading).
    pub fn value_references(&self) -> Option<Vec<u32>> {
        let d = self.dependencies.as_ref()?;
        d.split_whitespace().map(|t| t.parse().ok()).collect()
    }
}

/// `<ModelExchange>` or `<ScheduledExecution>`: the identifier.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct Fmi3Interface {
    /// Library name.
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
}

/// `<CoSimulation>` of FMI 3.0.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct Fmi3CoSimulation {
    /// Library name and function prefix (`binaries/<platform>/<modelIdentifier>.so`).
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    /// Needs an external tool.
    #[serde(rename = "@needsExecutionTool", default)]
    pub needs_execution_tool: bool,
    /// Can change the communication step between steps.
    #[serde(rename = "@canHandleVariableCommunicationStepSize", default)]
    pub can_handle_variable_communication_step_size: bool,
    /// `fmi3GetFMUState`/`fmi3SetFMUState` work.
    #[serde(rename = "@canGetAndSetFMUState", default)]
    pub can_get_and_set_fmu_state: bool,
    /// `fmi3SerializeFMUState` works.
    #[serde(rename = "@canSerializeFMUState", default)]
    pub can_serialize_fmu_state: bool,
    /// Has an event mode (clocks, events in Co-Simulation).
    #[serde(rename = "@hasEventMode", default)]
    pub has_event_mode: bool,
    /// Can return early from `fmi3DoStep`.
    #[serde(rename = "@canReturnEarlyAfterIntermediateUpdate", default)]
    pub can_return_early_after_intermediate_update: bool,
    /// Fixed internal step \[s\], if any.
    #[serde(rename = "@fixedInternalStepSize", default)]
    pub fixed_internal_step_size: Option<f64>,
}

/// `<ModelVariables>`: the variables in document order.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct Fmi3ModelVariables {
    /// The variables.
    #[serde(rename = "$value", default)]
    pub variables: Vec<Fmi3Element>,
}

/// The type of an FMI 3 variable (its element name).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[allow(missing_docs)]
pub enum Fmi3Type {
    #[default]
    Float64,
    Float32,
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Boolean,
    String,
    Binary,
    Enumeration,
    Clock,
}

impl Fmi3Type {
    /// The element name (`Float64`, `Int32`, ...).
    pub fn element(self) -> &'static str {
        use Fmi3Type as T;
        match self {
            T::Float64 => "Float64",
            T::Float32 => "Float32",
            T::Int8 => "Int8",
            T::UInt8 => "UInt8",
            T::Int16 => "Int16",
            T::UInt16 => "UInt16",
            T::Int32 => "Int32",
            T::UInt32 => "UInt32",
            T::Int64 => "Int64",
            T::UInt64 => "UInt64",
            T::Boolean => "Boolean",
            T::String => "String",
            T::Binary => "Binary",
            T::Enumeration => "Enumeration",
            T::Clock => "Clock",
        }
    }

    /// A floating-point type.
    pub fn is_float(self) -> bool {
        matches!(self, Fmi3Type::Float32 | Fmi3Type::Float64)
    }

    /// An integer type (enumerations included).
    pub fn is_integer(self) -> bool {
        !self.is_float()
            && !matches!(
                self,
                Fmi3Type::Boolean | Fmi3Type::String | Fmi3Type::Binary | Fmi3Type::Clock
            )
    }
}

impl Fmi3Causality {
    /// The FMI 3 causality of an FMI 2 one.
    pub fn from2(c: Causality) -> Self {
        match c {
            Causality::Parameter => Fmi3Causality::Parameter,
            Causality::CalculatedParameter => Fmi3Causality::CalculatedParameter,
            Causality::Input => Fmi3Causality::Input,
            Causality::Output => Fmi3Causality::Output,
            Causality::Local => Fmi3Causality::Local,
            Causality::Independent => Fmi3Causality::Independent,
        }
    }

    /// The attribute's word.
    pub fn name(self) -> &'static str {
        match self {
            Fmi3Causality::Parameter => "parameter",
            Fmi3Causality::CalculatedParameter => "calculatedParameter",
            Fmi3Causality::StructuralParameter => "structuralParameter",
            Fmi3Causality::Input => "input",
            Fmi3Causality::Output => "output",
            Fmi3Causality::Local => "local",
            Fmi3Causality::Independent => "independent",
        }
    }
}

/// Causality of an FMI 3 variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "camelCase")]
#[allow(missing_docs)]
pub enum Fmi3Causality {
    Parameter,
    CalculatedParameter,
    StructuralParameter,
    Input,
    Output,
    #[default]
    Local,
    Independent,
}

/// `<Dimension>` of an array variable.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct Fmi3Dimension {
    /// Fixed size.
    #[serde(rename = "@start", default)]
    pub start: Option<u64>,
    /// Size given by a structural parameter.
    #[serde(rename = "@valueReference", default)]
    pub value_reference: Option<u32>,
}

/// `<Start value=".."/>` of a String or Binary variable.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct Fmi3Start {
    /// The value.
    #[serde(rename = "@value", default)]
    pub value: String,
}

/// The attributes and children every variable element has (as read).
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct Fmi3Raw {
    /// Name.
    #[serde(rename = "@name")]
    pub name: String,
    /// Value reference (unique across all types in FMI 3).
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    /// Description.
    #[serde(rename = "@description", default)]
    pub description: Option<String>,
    /// Causality (default local).
    #[serde(rename = "@causality", default)]
    pub causality: Fmi3Causality,
    /// Variability (default: continuous for floats, discrete otherwise).
    #[serde(rename = "@variability", default)]
    pub variability: Option<Variability>,
    /// `initial`.
    #[serde(rename = "@initial", default)]
    pub initial: Option<Initial>,
    /// Start value as written (arrays: space separated).
    #[serde(rename = "@start", default)]
    pub start: Option<String>,
    /// Unit (floats).
    #[serde(rename = "@unit", default)]
    pub unit: Option<String>,
    /// Display unit (floats).
    #[serde(rename = "@displayUnit", default)]
    pub display_unit: Option<String>,
    /// Lower bound as written (numbers).
    #[serde(rename = "@min", default)]
    pub min: Option<String>,
    /// Upper bound as written (numbers).
    #[serde(rename = "@max", default)]
    pub max: Option<String>,
    /// Declared type.
    #[serde(rename = "@declaredType", default)]
    pub declared_type: Option<String>,
    /// Dimensions (an array if any).
    #[serde(rename = "Dimension", default)]
    pub dimensions: Vec<Fmi3Dimension>,
    /// Start values of String and Binary variables.
    #[serde(rename = "Start", default)]
    pub starts: Vec<Fmi3Start>,
}

/// One element of `<ModelVariables>`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[allow(missing_docs)]
pub enum Fmi3Element {
    Float32(Fmi3Raw),
    Float64(Fmi3Raw),
    Int8(Fmi3Raw),
    UInt8(Fmi3Raw),
    Int16(Fmi3Raw),
    UInt16(Fmi3Raw),
    Int32(Fmi3Raw),
    UInt32(Fmi3Raw),
    Int64(Fmi3Raw),
    UInt64(Fmi3Raw),
    Boolean(Fmi3Raw),
    String(Fmi3Raw),
    Binary(Fmi3Raw),
    Enumeration(Fmi3Raw),
    Clock(Fmi3Raw),
}

/// An FMI 3.0 variable: its type and attributes, with the defaults of the standard applied. The
/// one FMI 3 variable description: the reader gives it ([`Fmi3ModelDescription::variables`]),
/// the writer writes it ([`crate::fmi3::Fmi3ModelDescription::to_xml`]), the exporter builds it
/// from its variable table and `levelsim simulate` drives an FMU by it.
#[derive(Debug, Clone, PartialEq)]
pub struct Fmi3Variable {
    /// The element name.
    pub var_type: Fmi3Type,
    /// Name.
    pub name: String,
    /// Value reference.
    pub value_reference: u32,
    /// Description.
    pub description: Option<String>,
    /// Causality.
    pub causality: Fmi3Causality,
    /// Variability (defaulted by type).
    pub variability: Variability,
    /// `initial`.
    pub initial: Option<Initial>,
    /// Start value as text (the attribute, or the `<Start>` children joined by spaces).
    pub start: Option<String>,
    /// Unit.
    pub unit: Option<String>,
    /// Display unit.
    pub display_unit: Option<String>,
    /// Lower bound (numbers; as f64).
    pub min: Option<f64>,
    /// Upper bound (numbers; as f64).
    pub max: Option<f64>,
    /// Array dimensions (empty: a scalar).
    pub dimensions: Vec<Fmi3Dimension>,
}

impl Fmi3Variable {
    /// The FMI 2 causality closest to this one (a structural parameter is a parameter).
    pub fn causality2(&self) -> Causality {
        match self.causality {
            Fmi3Causality::Parameter | Fmi3Causality::StructuralParameter => Causality::Parameter,
            Fmi3Causality::CalculatedParameter => Causality::CalculatedParameter,
            Fmi3Causality::Input => Causality::Input,
            Fmi3Causality::Output => Causality::Output,
            Fmi3Causality::Local => Causality::Local,
            Fmi3Causality::Independent => Causality::Independent,
        }
    }
}

impl Fmi3Element {
    fn split(&self) -> (Fmi3Type, &Fmi3Raw) {
        use Fmi3Element as E;
        use Fmi3Type as T;
        match self {
            E::Float32(r) => (T::Float32, r),
            E::Float64(r) => (T::Float64, r),
            E::Int8(r) => (T::Int8, r),
            E::UInt8(r) => (T::UInt8, r),
            E::Int16(r) => (T::Int16, r),
            E::UInt16(r) => (T::UInt16, r),
            E::Int32(r) => (T::Int32, r),
            E::UInt32(r) => (T::UInt32, r),
            E::Int64(r) => (T::Int64, r),
            E::UInt64(r) => (T::UInt64, r),
            E::Boolean(r) => (T::Boolean, r),
            E::String(r) => (T::String, r),
            E::Binary(r) => (T::Binary, r),
            E::Enumeration(r) => (T::Enumeration, r),
            E::Clock(r) => (T::Clock, r),
        }
    }
}

impl Fmi3ModelDescription {
    /// Parse `xml`; `source_name` (a file name) goes into errors.
    pub fn from_xml(xml: &str, source_name: &str) -> Result<Self> {
        let mut de = quick_xml::de::Deserializer::from_str(xml);
        let md: Self = serde_path_to_error::deserialize(&mut de).map_err(|e| Error::Parse {
            source_name: source_name.to_string(),
            path: e.path().to_string(),
            message: e.inner().to_string(),
        })?;
        if !md.fmi_version.starts_with("3.") {
            return Err(Error::Invalid {
                source_name: source_name.to_string(),
                element: "fmiModelDescription.@fmiVersion".into(),
                message: format!("is \"{}\", expected 3.x", md.fmi_version),
            });
        }
        let mut seen = std::collections::HashSet::new();
        for v in md.variables() {
            if !seen.insert(v.name.clone()) {
                return Err(Error::Invalid {
                    source_name: source_name.to_string(),
                    element: format!("ModelVariables.{:?}[@name={}]", v.var_type, v.name),
                    message: "the name is used twice".into(),
                });
            }
        }
        Ok(md)
    }

    /// In Initialization Mode, the names of the variables the variable with value reference
    /// `vr` depends on: an initial unknown's `dependencies`; `None` where the attribute is
    /// missing or not a list of value references (on every known); empty for a variable that
    /// is no initial unknown (its start value). `vars` are [`Self::variables`].
    pub fn initial_dependency_names(&self, vars: &[Fmi3Variable], vr: u32) -> Option<Vec<String>> {
        let Some(u) = self
            .model_structure
            .initial_unknowns
            .iter()
            .find(|u| u.value_reference == vr)
        else {
            return Some(Vec::new());
        };
        Some(
            u.value_references()?
                .iter()
                .filter_map(|&d| vars.iter().find(|v| v.value_reference == d))
                .map(|v| v.name.clone())
                .collect(),
        )
    }

    /// The variables in document order, defaults applied.
    pub fn variables(&self) -> Vec<Fmi3Variable> {
        self.model_variables
            .variables
            .iter()
            .map(|e| {
                let (t, r) = e.split();
                let start = r.start.clone().or_else(|| {
                    (!r.starts.is_empty()).then(|| {
                        r.starts
                            .iter()
                            .map(|s| s.value.as_str())
                            .collect::<Vec<_>>()
                            .join(" ")
                    })
                });
                Fmi3Variable {
                    var_type: t,
                    name: r.name.clone(),
                    value_reference: r.value_reference,
                    description: r.description.clone(),
                    causality: r.causality,
                    variability: r.variability.unwrap_or(
                        if matches!(t, Fmi3Type::Float32 | Fmi3Type::Float64) {
                            Variability::Continuous
                        } else {
                            Variability::Discrete
                        },
                    ),
                    initial: r.initial,
                    start,
                    unit: r.unit.clone(),
                    display_unit: r.display_unit.clone(),
                    min: r.min.as_deref().and_then(|x| x.trim().parse().ok()),
                    max: r.max.as_deref().and_then(|x| x.trim().parse().ok()),
                    dimensions: r.dimensions.clone(),
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Lag" instantiationToken="{abc}" generationTool="t">
  <CoSimulation modelIdentifier="Lag3" canHandleVariableCommunicationStepSize="true" hasEventMode="false"/>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="u" valueReference="1" causality="input" start="0"/>
    <Float64 name="tau" valueReference="2" causality="parameter" variability="fixed" start="0.5" unit="s"/>
    <Float64 name="x" valueReference="3" causality="output"/>
    <UInt16 name="n" valueReference="4" causality="output"/>
    <String name="s" valueReference="5" causality="parameter" variability="fixed"><Start value="hi"/></String>
    <Float32 name="a" valueReference="6" causality="output"><Dimension start="3"/></Float32>
  </ModelVariables>
  <ModelStructure><Output valueReference="3"/><Output valueReference="4"/></ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn reads_variables_with_the_standards_defaults() {
        let md = Fmi3ModelDescription::from_xml(XML, "x.xml").unwrap();
        assert_eq!(md.instantiation_token, "{abc}");
        let cs = md.co_simulation.as_ref().unwrap();
        assert_eq!(cs.model_identifier, "Lag3");
        assert!(cs.can_handle_variable_communication_step_size);
        assert_eq!(md.default_experiment.as_ref().unwrap().stop_time, Some(2.0));
        let v = md.variables();
        assert_eq!(v.len(), 7);
        assert_eq!(v[2].var_type, Fmi3Type::Float64);
        assert_eq!(v[2].start.as_deref(), Some("0.5"));
        assert_eq!(v[2].variability, Variability::Fixed);
        assert_eq!(v[3].variability, Variability::Continuous);
        assert_eq!(v[4].var_type, Fmi3Type::UInt16);
        assert_eq!(v[4].variability, Variability::Discrete);
        assert_eq!(v[5].start.as_deref(), Some("hi"));
        assert_eq!(v[6].dimensions[0].start, Some(3));
        assert_eq!(v[1].causality2(), Causality::Input);
    }

    #[test]
    fn refuses_fmi2_and_duplicate_names() {
        let e = Fmi3ModelDescription::from_xml(&XML.replace("\"3.0\"", "\"2.0\""), "x.xml")
            .unwrap_err();
        assert!(e.to_string().contains("expected 3.x"), "{e}");
        let e = Fmi3ModelDescription::from_xml(&XML.replace("name=\"n\"", "name=\"x\""), "x.xml")
            .unwrap_err();
        assert!(e.to_string().contains("used twice"), "{e}");
    }
}
