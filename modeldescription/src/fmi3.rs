//! FMI 3.0 `modelDescription.xml`: the types of the parts our Co-Simulation exports write, and
//! their writer (`fmiVersion="3.0"`).
//!
//! FMI 3.0 is not FMI 2.0 with new names: every variable is its own element named after its type
//! (`<Float64>`, `<Int32>`, `<Boolean>`, `<String>`, ...), value references are unique over all
//! variables, a String's start value is a `<Start value=".."/>` child, the `ModelStructure` lists
//! `<Output>`/`<InitialUnknown>` by value reference (their `dependencies` are value references
//! too), and the root carries an `instantiationToken` instead of a `guid`. So it has its own
//! description and a small hand-written writer; its variables are the reader's
//! [`Fmi3Variable`] (one FMI 3 variable description for reading, writing and simulating); units,
//! log categories and the default experiment are the FMI 2.0 types, which FMI 3.0 keeps as they
//! were.

use crate::{
    DefaultExperiment, Error, Initial, LogCategories, Result, UnitDefinitions, Variability,
};
use std::fmt::Write as _;

pub use crate::fmi3_reader::{Fmi3Causality, Fmi3Dimension, Fmi3Type, Fmi3Variable};

/// `<CoSimulation>` of FMI 3.0 (the capability flags our exports state).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Fmi3CoSimulation {
    /// Name of the shared library (without extension).
    pub model_identifier: String,
    /// `fmi3GetFMUState`/`fmi3SetFMUState` work.
    pub can_get_and_set_fmu_state: bool,
    /// `fmi3SerializeFMUState` works.
    pub can_serialize_fmu_state: bool,
    /// The step size may change between steps.
    pub can_handle_variable_communication_step_size: bool,
    /// `hasEventMode`.
    pub has_event_mode: bool,
    /// `mightReturnEarlyFromDoStep`.
    pub might_return_early_from_do_step: bool,
    /// `providesIntermediateUpdate`.
    pub provides_intermediate_update: bool,
}

/// `<Output>` or `<InitialUnknown>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Fmi3Unknown {
    /// The variable's value reference.
    pub value_reference: u32,
    /// Value references it depends on directly (`None`: not stated, i.e. on everything;
    /// `Some(empty)`: on nothing).
    pub dependencies: Option<Vec<u32>>,
    /// `dependenciesKind`, one per dependency (`None`: not stated).
    pub dependencies_kind: Option<Vec<DependencyKind>>,
}

/// One entry of `dependenciesKind` (FMI 3.0, 2.4.8).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DependencyKind {
    /// `dependent`: no particular structure.
    Dependent,
    /// `constant`: a constant factor.
    Constant,
    /// `fixed`: a factor fixed after initialisation.
    Fixed,
    /// `tunable`: a factor that changes at tunable parameters' changes.
    Tunable,
    /// `discrete`: a factor that changes at events.
    Discrete,
}

impl DependencyKind {
    /// The attribute's word.
    pub fn as_str(self) -> &'static str {
        match self {
            DependencyKind::Dependent => "dependent",
            DependencyKind::Constant => "constant",
            DependencyKind::Fixed => "fixed",
            DependencyKind::Tunable => "tunable",
            DependencyKind::Discrete => "discrete",
        }
    }
}

/// `<fmiModelDescription fmiVersion="3.0">` of a Co-Simulation FMU.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Fmi3ModelDescription {
    /// `modelName`.
    pub model_name: String,
    /// `instantiationToken` (passed to `fmi3InstantiateCoSimulation`).
    pub instantiation_token: String,
    /// Free text.
    pub description: Option<String>,
    /// Author.
    pub author: Option<String>,
    /// Model version.
    pub version: Option<String>,
    /// Tool that generated the XML.
    pub generation_tool: Option<String>,
    /// `generationDateAndTime` (xs:dateTime).
    pub generation_date_and_time: Option<String>,
    /// `flat` or `structured`.
    pub variable_naming_convention: Option<String>,
    /// Co-Simulation capabilities.
    pub co_simulation: Fmi3CoSimulation,
    /// Units (the FMI 2.0 types: FMI 3.0 kept them).
    pub unit_definitions: Option<UnitDefinitions>,
    /// Log categories.
    pub log_categories: Option<LogCategories>,
    /// Default experiment.
    pub default_experiment: Option<DefaultExperiment>,
    /// The variables, in order.
    pub variables: Vec<Fmi3Variable>,
    /// `<Output>` elements, in the order of the variables.
    pub outputs: Vec<Fmi3Unknown>,
    /// `<InitialUnknown>` elements.
    pub initial_unknowns: Vec<Fmi3Unknown>,
}

/// An xs:double that reads back to the same bits (`INF`, `-INF`, `NaN` as XML Schema spells them).
pub fn xs_double(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x == f64::INFINITY {
        "INF".into()
    } else if x == f64::NEG_INFINITY {
        "-INF".into()
    } else {
        format!("{x:?}")
    }
}

fn esc(s: &str) -> std::borrow::Cow<'_, str> {
    quick_xml::escape::escape(s)
}

fn variability_name(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

fn initial_name(i: Initial) -> &'static str {
    match i {
        Initial::Exact => "exact",
        Initial::Approx => "approx",
        Initial::Calculated => "calculated",
    }
}

impl Fmi3ModelDescription {
    /// Check what the writer relies on: unique names and value references, start values of the
    /// variable's type, `ModelStructure` entries pointing at existing variables (outputs at
    /// outputs, every output listed, in variable order), non-Float64 variables not continuous.
    pub fn validate(&self, source_name: &str) -> Result<()> {
        let invalid = |element: String, message: String| Error::Invalid {
            source_name: source_name.to_string(),
            element,
            message,
        };
        let mut names = std::collections::HashSet::new();
        let mut by_vr = std::collections::HashMap::new();
        for (i, v) in self.variables.iter().enumerate() {
            let el = format!(
                "ModelVariables.{}[{i}] (`{}`)",
                v.var_type.element(),
                v.name
            );
            if v.name.is_empty() {
                return Err(invalid(el, "@name is empty".into()));
            }
            if !names.insert(v.name.as_str()) {
                return Err(invalid(el, format!("@name `{}` is not unique", v.name)));
            }
            if by_vr.insert(v.value_reference, v).is_some() {
                return Err(invalid(
                    el,
                    format!(
                        "@valueReference {} is used twice (FMI 3.0: unique over all variables)",
                        v.value_reference
                    ),
                ));
            }
            if let Some(start) = &v.start {
                let t = v.var_type;
                let each = || start.split_whitespace();
                let ok = match t {
                    _ if t.is_float() => each()
                        .all(|x| x.parse::<f64>().is_ok() || ["INF", "-INF", "NaN"].contains(&x)),
                    _ if t.is_integer() => {
                        each().all(|x| x.parse::<i64>().is_ok() || x.parse::<u64>().is_ok())
                    }
                    Fmi3Type::Boolean => each().all(|x| ["true", "false", "1", "0"].contains(&x)),
                    _ => true,
                };
                if !ok {
                    return Err(invalid(
                        el,
                        format!("start {start:?} is not a {}", t.element()),
                    ));
                }
            }
            if !v.var_type.is_float() && v.variability == Variability::Continuous {
                return Err(invalid(el, "only Float variables may be continuous".into()));
            }
        }
        let check = |what: &str, list: &[Fmi3Unknown], outputs: bool| -> Result<()> {
            let mut last = None;
            for (k, u) in list.iter().enumerate() {
                let el = format!("ModelStructure.{what}[{k}]");
                let Some(v) = by_vr.get(&u.value_reference) else {
                    return Err(invalid(
                        el,
                        format!("@valueReference {} is no variable", u.value_reference),
                    ));
                };
                if outputs && v.causality != Fmi3Causality::Output {
                    return Err(invalid(el, format!("`{}` is not an output", v.name)));
                }
                let pos = self
                    .variables
                    .iter()
                    .position(|x| x.value_reference == u.value_reference);
                if last.is_some() && pos <= last {
                    return Err(invalid(el, "not in the order of ModelVariables".into()));
                }
                last = pos;
                for d in u.dependencies.iter().flatten() {
                    if !by_vr.contains_key(d) {
                        return Err(invalid(el, format!("dependency {d} is no variable")));
                    }
                }
                if let Some(kinds) = &u.dependencies_kind {
                    let n = u.dependencies.as_ref().map(Vec::len);
                    if n != Some(kinds.len()) {
                        return Err(invalid(
                            el,
                            format!(
                                "{} dependenciesKind entries for {} dependencies",
                                kinds.len(),
                                n.map_or("no".to_string(), |n| n.to_string())
                            ),
                        ));
                    }
                }
            }
            Ok(())
        };
        check("Output", &self.outputs, true)?;
        check("InitialUnknown", &self.initial_unknowns, false)?;
        for v in &self.variables {
            if v.causality == Fmi3Causality::Output
                && !self
                    .outputs
                    .iter()
                    .any(|u| u.value_reference == v.value_reference)
            {
                return Err(invalid(
                    "ModelStructure".into(),
                    format!("output `{}` has no <Output> element", v.name),
                ));
            }
        }
        Ok(())
    }

    /// Serialise to a complete XML document (UTF-8, indented, with declaration), after
    /// [`Fmi3ModelDescription::validate`].
    pub fn to_xml(&self) -> Result<String> {
        self.validate("<generated>")?;
        let mut x = String::from(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription\n  fmiVersion=\"3.0\"",
        );
        let attr = |x: &mut String, name: &str, value: Option<&str>| {
            if let Some(v) = value {
                let _ = write!(x, "\n  {name}=\"{}\"", esc(v));
            }
        };
        attr(&mut x, "modelName", Some(&self.model_name));
        attr(
            &mut x,
            "instantiationToken",
            Some(&self.instantiation_token),
        );
        attr(&mut x, "description", self.description.as_deref());
        attr(&mut x, "author", self.author.as_deref());
        attr(&mut x, "version", self.version.as_deref());
        attr(&mut x, "generationTool", self.generation_tool.as_deref());
        attr(
            &mut x,
            "generationDateAndTime",
            self.generation_date_and_time.as_deref(),
        );
        attr(
            &mut x,
            "variableNamingConvention",
            self.variable_naming_convention.as_deref(),
        );
        x.push_str(">\n");

        let cs = &self.co_simulation;
        let _ = writeln!(
            x,
            "  <CoSimulation modelIdentifier=\"{}\" canGetAndSetFMUState=\"{}\" canSerializeFMUState=\"{}\" \
             canHandleVariableCommunicationStepSize=\"{}\" hasEventMode=\"{}\" mightReturnEarlyFromDoStep=\"{}\" \
             providesIntermediateUpdate=\"{}\"/>",
            esc(&cs.model_identifier),
            cs.can_get_and_set_fmu_state,
            cs.can_serialize_fmu_state,
            cs.can_handle_variable_communication_step_size,
            cs.has_event_mode,
            cs.might_return_early_from_do_step,
            cs.provides_intermediate_update
        );

        if let Some(ud) = &self.unit_definitions {
            x.push_str("  <UnitDefinitions>\n");
            for u in &ud.units {
                let _ = write!(x, "    <Unit name=\"{}\">", esc(&u.name));
                if let Some(b) = &u.base_unit {
                    x.push_str("\n      <BaseUnit");
                    for (n, e) in [
                        ("kg", b.kg),
                        ("m", b.m),
                        ("s", b.s),
                        ("A", b.a),
                        ("K", b.k),
                        ("mol", b.mol),
                        ("cd", b.cd),
                        ("rad", b.rad),
                    ] {
                        if let Some(e) = e {
                            let _ = write!(x, " {n}=\"{e}\"");
                        }
                    }
                    if let Some(f) = b.factor {
                        let _ = write!(x, " factor=\"{}\"", xs_double(f));
                    }
                    if let Some(o) = b.offset {
                        let _ = write!(x, " offset=\"{}\"", xs_double(o));
                    }
                    x.push_str("/>");
                }
                for d in &u.display_units {
                    let _ = write!(x, "\n      <DisplayUnit name=\"{}\"", esc(&d.name));
                    if let Some(f) = d.factor {
                        let _ = write!(x, " factor=\"{}\"", xs_double(f));
                    }
                    if let Some(o) = d.offset {
                        let _ = write!(x, " offset=\"{}\"", xs_double(o));
                    }
                    x.push_str("/>");
                }
                x.push_str("\n    </Unit>\n");
            }
            x.push_str("  </UnitDefinitions>\n");
        }

        if let Some(lc) = &self.log_categories {
            x.push_str("  <LogCategories>\n");
            for c in &lc.categories {
                let _ = write!(x, "    <Category name=\"{}\"", esc(&c.name));
                if let Some(d) = &c.description {
                    let _ = write!(x, " description=\"{}\"", esc(d));
                }
                x.push_str("/>\n");
            }
            x.push_str("  </LogCategories>\n");
        }

        if let Some(de) = &self.default_experiment {
            x.push_str("  <DefaultExperiment");
            for (n, v) in [
                ("startTime", de.start_time),
                ("stopTime", de.stop_time),
                ("tolerance", de.tolerance),
                ("stepSize", de.step_size),
            ] {
                if let Some(v) = v {
                    let _ = write!(x, " {n}=\"{}\"", xs_double(v));
                }
            }
            x.push_str("/>\n");
        }

        x.push_str("  <ModelVariables>\n");
        for v in &self.variables {
            let el = v.var_type.element();
            let _ = write!(
                x,
                "    <{el} name=\"{}\" valueReference=\"{}\"",
                esc(&v.name),
                v.value_reference
            );
            if let Some(d) = &v.description {
                let _ = write!(x, " description=\"{}\"", esc(d));
            }
            let _ = write!(
                x,
                " causality=\"{}\" variability=\"{}\"",
                v.causality.name(),
                variability_name(v.variability)
            );
            if let Some(i) = v.initial {
                let _ = write!(x, " initial=\"{}\"", initial_name(i));
            }
            if let Some(u) = &v.unit {
                let _ = write!(x, " unit=\"{}\"", esc(u));
            }
            if let Some(u) = &v.display_unit {
                let _ = write!(x, " displayUnit=\"{}\"", esc(u));
            }
            let bound = |x: &mut String, n: &str, b: Option<f64>| {
                if let Some(b) = b {
                    let _ = if v.var_type.is_integer() {
                        write!(x, " {n}=\"{}\"", b as i64)
                    } else {
                        write!(x, " {n}=\"{}\"", xs_double(b))
                    };
                }
            };
            bound(&mut x, "min", v.min);
            bound(&mut x, "max", v.max);
            // a String's or Binary's start is a <Start> child; an array's size its <Dimension>s
            let child_start = matches!(v.var_type, Fmi3Type::String | Fmi3Type::Binary);
            if let (Some(s), false) = (&v.start, child_start) {
                let _ = write!(x, " start=\"{}\"", esc(s));
            }
            let mut children = String::new();
            for d in &v.dimensions {
                match (d.start, d.value_reference) {
                    (Some(n), _) => {
                        let _ = writeln!(children, "      <Dimension start=\"{n}\"/>");
                    }
                    (None, Some(r)) => {
                        let _ = writeln!(children, "      <Dimension valueReference=\"{r}\"/>");
                    }
                    (None, None) => {}
                }
            }
            if let (Some(s), true) = (&v.start, child_start) {
                let _ = writeln!(children, "      <Start value=\"{}\"/>", esc(s));
            }
            if children.is_empty() {
                x.push_str("/>\n");
            } else {
                let _ = write!(x, ">\n{children}    </{el}>\n");
            }
        }
        x.push_str("  </ModelVariables>\n");

        x.push_str("  <ModelStructure>\n");
        for (el, list) in [
            ("Output", &self.outputs),
            ("InitialUnknown", &self.initial_unknowns),
        ] {
            for u in list {
                let _ = write!(x, "    <{el} valueReference=\"{}\"", u.value_reference);
                if let Some(d) = &u.dependencies {
                    let list: Vec<String> = d.iter().map(u32::to_string).collect();
                    let _ = write!(x, " dependencies=\"{}\"", list.join(" "));
                }
                if let Some(k) = &u.dependencies_kind {
                    let list: Vec<&str> = k.iter().map(|k| k.as_str()).collect();
                    let _ = write!(x, " dependenciesKind=\"{}\"", list.join(" "));
                }
                x.push_str("/>\n");
            }
        }
        x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
        Ok(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn var(
        name: &str,
        vr: u32,
        t: Fmi3Type,
        c: Fmi3Causality,
        v: Variability,
        start: Option<String>,
    ) -> Fmi3Variable {
        Fmi3Variable {
            var_type: t,
            name: name.into(),
            value_reference: vr,
            description: None,
            causality: c,
            variability: v,
            initial: None,
            start,
            unit: None,
            display_unit: None,
            min: None,
            max: None,
            dimensions: Vec::new(),
        }
    }

    fn small() -> Fmi3ModelDescription {
        Fmi3ModelDescription {
            model_name: "m & <n>".into(),
            instantiation_token: "{1}".into(),
            co_simulation: Fmi3CoSimulation {
                model_identifier: "m".into(),
                ..Default::default()
            },
            variables: vec![
                var(
                    "time",
                    0,
                    Fmi3Type::Float64,
                    Fmi3Causality::Independent,
                    Variability::Continuous,
                    None,
                ),
                var(
                    "k",
                    1,
                    Fmi3Type::Float64,
                    Fmi3Causality::Parameter,
                    Variability::Fixed,
                    Some(xs_double(1e-7)),
                ),
                var(
                    "s",
                    2,
                    Fmi3Type::String,
                    Fmi3Causality::Parameter,
                    Variability::Fixed,
                    Some("a\"b".into()),
                ),
                var(
                    "y",
                    3,
                    Fmi3Type::Boolean,
                    Fmi3Causality::Output,
                    Variability::Discrete,
                    None,
                ),
            ],
            outputs: vec![Fmi3Unknown {
                value_reference: 3,
                dependencies: Some(vec![]),
                dependencies_kind: None,
            }],
            ..Default::default()
        }
    }

    /// One description for writing and reading: what the writer writes, the reader reads
    /// back as the same variables (bounds, display unit and a String's `<Start>` included).
    #[test]
    fn the_written_variables_read_back_as_themselves() {
        let mut md = small();
        md.variables[1].min = Some(-2.5);
        md.variables[1].max = Some(1e300);
        md.variables[1].unit = Some("rad".into());
        md.variables[1].display_unit = Some("deg".into());
        md.validate("t").unwrap();
        let xml = md.to_xml().unwrap();
        let back = crate::fmi3_reader::Fmi3ModelDescription::from_xml(&xml, "t").unwrap();
        assert_eq!(back.variables(), md.variables, "{xml}");
        // a start that is not of the variable's type is refused
        md.variables[1].start = Some("fast".into());
        assert!(md.validate("t").is_err());
    }

    #[test]
    fn writes_typed_elements_string_starts_as_children_and_escapes() {
        let x = small().to_xml().unwrap();
        assert!(x.contains("fmiVersion=\"3.0\""), "{x}");
        assert!(x.contains("modelName=\"m &amp; &lt;n&gt;\""), "{x}");
        assert!(x.contains("<Float64 name=\"k\" valueReference=\"1\" causality=\"parameter\" variability=\"fixed\" start=\"1e-7\"/>"), "{x}");
        assert!(x.contains("<Start value=\"a&quot;b\"/>"), "{x}");
        assert!(
            x.contains("<Output valueReference=\"3\" dependencies=\"\"/>"),
            "{x}"
        );
        assert_eq!("1e-7".parse::<f64>().unwrap(), 1e-7);
    }

    #[test]
    fn refuses_shared_value_references_unlisted_outputs_and_continuous_booleans() {
        let mut m = small();
        m.variables[2].value_reference = 1;
        assert!(m.to_xml().unwrap_err().to_string().contains("used twice"));
        let mut m = small();
        m.outputs.clear();
        assert!(m.to_xml().unwrap_err().to_string().contains("no <Output>"));
        let mut m = small();
        m.variables[3].variability = Variability::Continuous;
        assert!(m.to_xml().unwrap_err().to_string().contains("continuous"));
    }
}
