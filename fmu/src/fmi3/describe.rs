//! `modelDescription.xml` with `fmiVersion="3.0"`, written from the model's [`VarTable`] (the
//! same table that serves the FMI 2.0 XML and both C edges).

use super::{TIME_VR, value_reference};
use crate::describe::{
    default_experiment, display_unit, is_initial_unknown, log_categories, unit_definitions,
    written_initial,
};
use crate::{Error, Model, ModelMeta, Value, VarTable};
use modeldescription as md;
use modeldescription::fmi3::{
    DependencyKind, Fmi3Causality, Fmi3CoSimulation, Fmi3ModelDescription, Fmi3Type, Fmi3Unknown,
    Fmi3Variable, xs_double,
};
use modeldescription::{Causality, Variability};

/// The FMI 3.0 model description of `M` with configuration `config`.
pub fn describe<M: Model>(config: &M::Config) -> Result<Fmi3ModelDescription, Error> {
    let table = M::table(config)?;
    let meta = M::meta(config);
    description_from_table::<M>(&table, &meta)
}

pub(crate) fn description_from_table<M: Model>(
    table: &VarTable,
    meta: &ModelMeta,
) -> Result<Fmi3ModelDescription, Error> {
    let unit_definitions = unit_definitions(table, &["s"])?; // "s": time's
    let mut variables = vec![Fmi3Variable {
        var_type: Fmi3Type::Float64,
        name: "time".into(),
        value_reference: TIME_VR,
        description: Some("Simulation time".into()),
        causality: Fmi3Causality::Independent,
        variability: Variability::Continuous,
        initial: None,
        start: None,
        unit: Some("s".into()),
        display_unit: None,
        min: None,
        max: None,
        dimensions: Vec::new(),
    }];
    if table.by_name("time").is_some() {
        return Err(Error::Table(
            "a variable is named `time`, the name of FMI 3.0's independent variable".into(),
        ));
    }
    for (i, v) in table.vars().iter().enumerate() {
        let has_start = v.has_start();
        let (var_type, start) = match &v.start {
            Value::Real(x) => (Fmi3Type::Float64, xs_double(*x)),
            Value::Integer(x) => (Fmi3Type::Int32, x.to_string()),
            Value::Boolean(x) => (Fmi3Type::Boolean, x.to_string()),
            Value::String(x) => (Fmi3Type::String, x.clone()),
        };
        variables.push(Fmi3Variable {
            var_type,
            name: v.name.clone(),
            value_reference: value_reference(i),
            description: Some(v.description.clone()).filter(|d| !d.is_empty()),
            causality: Fmi3Causality::from2(v.causality),
            variability: v.variability,
            initial: written_initial(v),
            start: has_start.then_some(start),
            unit: v.unit.map(str::to_string),
            display_unit: display_unit(v.unit),
            min: v.min,
            max: v.max,
            dimensions: Vec::new(),
        });
    }

    let mut outputs = Vec::new();
    let mut initial_unknowns = Vec::new();
    // FMI 2.0's 0-based table index + 1 is FMI 3.0's value reference (see the module docs).
    let vrs = |deps: &[usize]| deps.iter().map(|&d| value_reference(d)).collect::<Vec<_>>();
    for (i, v) in table.vars().iter().enumerate() {
        let vr = value_reference(i);
        if v.causality == Causality::Output {
            outputs.push(Fmi3Unknown {
                value_reference: vr,
                dependencies: Some(vrs(&v.step_dependencies)),
                dependencies_kind: None,
            });
        }
        if is_initial_unknown(v) {
            // stated where the model declared them, even when empty (missing: on every known)
            let deps = v.initial_dependencies.as_deref();
            initial_unknowns.push(Fmi3Unknown {
                value_reference: vr,
                dependencies: deps.map(vrs),
                dependencies_kind: deps
                    .filter(|d| !d.is_empty())
                    .map(|d| vec![DependencyKind::Dependent; d.len()]),
            });
        }
    }

    let desc = Fmi3ModelDescription {
        model_name: meta.model_name.clone(),
        instantiation_token: table.guid(M::IDENTIFIER),
        description: Some(meta.description.clone()),
        author: Some("levelsim".into()),
        version: Some(env!("CARGO_PKG_VERSION").into()),
        generation_tool: Some(format!("levelsim fmu {}", env!("CARGO_PKG_VERSION"))),
        generation_date_and_time: None,
        variable_naming_convention: Some("structured".into()),
        co_simulation: Fmi3CoSimulation {
            model_identifier: M::IDENTIFIER.into(),
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            can_handle_variable_communication_step_size: true,
            has_event_mode: false,
            might_return_early_from_do_step: false,
            provides_intermediate_update: false,
        },
        unit_definitions: Some(md::UnitDefinitions {
            units: unit_definitions,
        }),
        log_categories: Some(log_categories("fmi3")),
        default_experiment: Some(default_experiment(meta)),
        variables,
        outputs,
        initial_unknowns,
    };
    desc.validate("<generated>")?;
    Ok(desc)
}
