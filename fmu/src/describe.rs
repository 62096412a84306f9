//! `modelDescription.xml` written from the model's [`VarTable`]: the same table that serves
//! get/set, so the XML cannot disagree with the binary.

use crate::{Error, Model, VarTable};
use modeldescription as md;
use modeldescription::{Causality, Initial, VarType};

/// SI exponents of the units our models use (name, kg, m, s, rad). An unknown unit is an error,
/// so every unit in the XML has a definition.
const UNITS: &[(&str, i32, i32, i32, i32)] = &[
    ("1", 0, 0, 0, 0),
    ("m", 0, 1, 0, 0),
    ("m/s", 0, 1, -1, 0),
    ("m/s2", 0, 1, -2, 0),
    ("s", 0, 0, 1, 0),
    ("Hz", 0, 0, -1, 0),
    ("1/s", 0, 0, -1, 0),
    ("m/(s.N)", -1, 0, 1, 0),
    ("kg", 1, 0, 0, 0),
    ("N", 1, 1, -2, 0),
    ("N/m", 1, 0, -2, 0),
    ("N.s/m", 1, 0, -1, 0),
    ("N/(m.s)", 1, 0, -3, 0),
    ("rad", 0, 0, 0, 1),
    ("rad/s", 0, 0, -1, 1),
];

pub(crate) fn unit_definition(name: &str) -> Result<md::Unit, Error> {
    let &(_, kg, m, s, rad) = UNITS
        .iter()
        .find(|u| u.0 == name)
        .ok_or_else(|| Error::Table(format!("unit `{name}` has no SI definition")))?;
    let nz = |x: i32| (x != 0).then_some(x);
    let display_units = match name {
        "rad" => vec![md::DisplayUnit {
            name: "deg".into(),
            factor: Some(180.0 / std::f64::consts::PI),
            offset: None,
        }],
        "rad/s" => vec![md::DisplayUnit {
            name: "deg/s".into(),
            factor: Some(180.0 / std::f64::consts::PI),
            offset: None,
        }],
        _ => vec![],
    };
    Ok(md::Unit {
        name: name.into(),
        base_unit: Some(md::BaseUnit {
            kg: nz(kg),
            m: nz(m),
            s: nz(s),
            rad: nz(rad),
            ..Default::default()
        }),
        display_units,
    })
}

/// Log categories every exported FMU offers.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logStatusError",
        "Refused calls and failures (always logged)",
    ),
    ("logStatusWarning", "Warnings (always logged)"),
    ("logEvents", "Model events (debug logging)"),
    ("logCalls", "Every fmi2 call (debug logging)"),
];

/// The definitions of the units of `table`'s variables and of `extra`, sorted by name.
pub(crate) fn unit_definitions(table: &VarTable, extra: &[&str]) -> Result<Vec<md::Unit>, Error> {
    let mut units: Vec<&str> = table.vars().iter().filter_map(|v| v.unit).collect();
    units.extend_from_slice(extra);
    units.sort_unstable();
    units.dedup();
    units.iter().map(|u| unit_definition(u)).collect()
}

/// The `displayUnit` of a unit (degrees for radians), in both versions' XML.
pub(crate) fn display_unit(unit: Option<&str>) -> Option<String> {
    match unit {
        Some("rad") => Some("deg".into()),
        Some("rad/s") => Some("deg/s".into()),
        _ => None,
    }
}

/// The `initial` attribute written for `v` (implied ones left out), in both versions' XML.
pub(crate) fn written_initial(v: &crate::VarDef) -> Option<Initial> {
    match (v.causality, v.initial()) {
        // `initial` is implied for these; writing it is allowed but we keep the default.
        (Causality::Parameter, _) | (Causality::Input, _) => None,
        (_, i) => i,
    }
}

/// Whether `v` is an initial unknown (`ModelStructure/InitialUnknowns`).
pub(crate) fn is_initial_unknown(v: &crate::VarDef) -> bool {
    (v.causality == Causality::Output && v.initial() != Some(Initial::Exact))
        || v.causality == Causality::CalculatedParameter
}

/// `<LogCategories>` (descriptions naming the calls as `fmi` + `version`, e.g. "fmi3").
pub(crate) fn log_categories(version: &str) -> md::LogCategories {
    md::LogCategories {
        categories: LOG_CATEGORIES
            .iter()
            .map(|(n, d)| md::Category {
                name: (*n).into(),
                description: Some(d.replace("fmi2", version)),
            })
            .collect(),
    }
}

/// `<DefaultExperiment>` from the model's meta.
pub(crate) fn default_experiment(meta: &crate::ModelMeta) -> md::DefaultExperiment {
    md::DefaultExperiment {
        start_time: Some(0.0),
        stop_time: Some(meta.default_stop),
        tolerance: None,
        step_size: Some(meta.default_step),
    }
}

/// The model description of `M` with configuration `config`.
pub fn describe<M: Model>(config: &M::Config) -> Result<md::ModelDescription, Error> {
    let table = M::table(config)?;
    let meta = M::meta(config);
    description_from_table::<M>(&table, &meta)
}

pub(crate) fn description_from_table<M: Model>(
    table: &VarTable,
    meta: &crate::ModelMeta,
) -> Result<md::ModelDescription, Error> {
    let unit_definitions = unit_definitions(table, &[])?;

    let mut variables = Vec::new();
    for v in table.vars() {
        let start = v.has_start();
        let mut sv = md::ScalarVariable {
            name: v.name.clone(),
            value_reference: v.vr,
            description: Some(v.description.clone()).filter(|d| !d.is_empty()),
            causality: v.causality,
            variability: v.variability,
            initial: written_initial(v),
            ..Default::default()
        };
        match &v.start {
            crate::Value::Real(x) => {
                sv.real = Some(md::RealVar {
                    unit: v.unit.map(str::to_string),
                    display_unit: display_unit(v.unit),
                    min: v.min,
                    max: v.max,
                    start: start.then_some(*x),
                    ..Default::default()
                })
            }
            crate::Value::Integer(x) => {
                sv.integer = Some(md::IntegerVar {
                    min: v.min.map(|m| m as i32),
                    max: v.max.map(|m| m as i32),
                    start: start.then_some(*x),
                    ..Default::default()
                })
            }
            crate::Value::Boolean(x) => {
                sv.boolean = Some(md::BooleanVar {
                    start: start.then_some(*x),
                    ..Default::default()
                })
            }
            crate::Value::String(x) => {
                sv.string = Some(md::StringVar {
                    start: start.then(|| x.clone()),
                    ..Default::default()
                })
            }
        }
        variables.push(sv);
    }

    let mut outputs = Vec::new();
    let mut initial_unknowns = Vec::new();
    let one_based = |deps: &[usize]| {
        deps.iter()
            .map(|d| (d + 1).to_string())
            .collect::<Vec<_>>()
            .join(" ")
    };
    for (i, v) in table.vars().iter().enumerate() {
        if v.causality == Causality::Output {
            outputs.push(md::Unknown {
                index: i as u32 + 1,
                dependencies: Some(one_based(&v.step_dependencies)),
                dependencies_kind: None,
            });
        }
        if is_initial_unknown(v) {
            // Stated even when empty (a missing attribute means "depends on every known", FMI
            // 2.0, 2.2.8, which makes a master see an algebraic loop through every FMU); missing
            // only where the model declared nothing.
            let deps = v.initial_dependencies.as_deref();
            initial_unknowns.push(md::Unknown {
                index: i as u32 + 1,
                dependencies: deps.map(one_based),
                dependencies_kind: deps
                    .filter(|d| !d.is_empty())
                    .map(|d| vec!["dependent"; d.len()].join(" ")),
            });
        }
    }

    let desc = md::ModelDescription {
        fmi_version: "2.0".into(),
        model_name: meta.model_name.clone(),
        guid: table.guid(M::IDENTIFIER),
        description: Some(meta.description.clone()),
        author: Some("levelsim".into()),
        version: Some(env!("CARGO_PKG_VERSION").into()),
        generation_tool: Some(format!("levelsim fmu {}", env!("CARGO_PKG_VERSION"))),
        variable_naming_convention: Some("structured".into()),
        number_of_event_indicators: Some(0),
        co_simulation: Some(md::CoSimulation {
            model_identifier: M::IDENTIFIER.into(),
            can_handle_variable_communication_step_size: true,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            ..Default::default()
        }),
        unit_definitions: (!unit_definitions.is_empty()).then_some(md::UnitDefinitions {
            units: unit_definitions,
        }),
        log_categories: Some(log_categories("fmi2")),
        default_experiment: Some(default_experiment(meta)),
        model_variables: md::ModelVariables { variables },
        model_structure: md::ModelStructure {
            outputs: (!outputs.is_empty()).then_some(md::Unknowns { unknowns: outputs }),
            derivatives: None,
            initial_unknowns: (!initial_unknowns.is_empty()).then_some(md::Unknowns {
                unknowns: initial_unknowns,
            }),
        },
        ..Default::default()
    };
    desc.validate("<generated>")?;
    // Our own rule on top of the standard's: value references unique per type.
    for t in [
        VarType::Real,
        VarType::Integer,
        VarType::Boolean,
        VarType::String,
    ] {
        let mut seen = std::collections::HashSet::new();
        for v in desc.variables().iter().filter(|v| v.var_type() == Some(t)) {
            if !seen.insert(v.value_reference) {
                return Err(Error::Table(format!(
                    "value reference {} used twice for {t}",
                    v.value_reference
                )));
            }
        }
    }
    Ok(desc)
}
