//! `levelsim info`: a summary of an FMU, in the layout of `fmpy info`.

use modeldescription::{ModelDescription, VarType};
use std::fmt::Write;

/// The summary text.
pub fn summary(md: &ModelDescription) -> String {
    let mut s = String::new();
    let opt = |o: &Option<String>| o.clone().unwrap_or_default();
    let _ = writeln!(s, "\nModel Info\n");
    let _ = writeln!(s, "  FMI Version        {}", md.fmi_version);
    let _ = writeln!(
        s,
        "  FMI Type           {}",
        match (&md.model_exchange, &md.co_simulation) {
            (Some(_), Some(_)) => "Model Exchange, Co-Simulation",
            (None, Some(_)) => "Co-Simulation",
            (Some(_), None) => "Model Exchange",
            _ => "-",
        }
    );
    let _ = writeln!(s, "  Model Name         {}", md.model_name);
    let _ = writeln!(s, "  Description        {}", opt(&md.description));
    let _ = writeln!(s, "  GUID               {}", md.guid);
    let _ = writeln!(s, "  Generation Tool    {}", opt(&md.generation_tool));
    if let Some(cs) = &md.co_simulation {
        let _ = writeln!(s, "  Model Identifier   {}", cs.model_identifier);
        let _ = writeln!(
            s,
            "  FMU State          get/set {}, serialize {}",
            cs.can_get_and_set_fmu_state, cs.can_serialize_fmu_state
        );
    }
    if let Some(de) = &md.default_experiment {
        let _ = writeln!(
            s,
            "  Default Experiment start {} s, stop {} s, step {} s",
            de.start_time.unwrap_or(0.0),
            de.stop_time.map_or("-".into(), |x| x.to_string()),
            de.step_size.map_or("-".into(), |x| x.to_string())
        );
    }
    let _ = writeln!(s, "\nVariables (input, output)\n");
    let _ = writeln!(
        s,
        "  {:<28} {:<10} {:<10} {:>12} {:<8} Description",
        "Name", "Causality", "Type", "Start", "Unit"
    );
    for v in md.variables() {
        let start = match v.var_type() {
            Some(VarType::Real) => v.real.as_ref().and_then(|r| r.start).map(|x| x.to_string()),
            Some(VarType::Integer) => v
                .integer
                .as_ref()
                .and_then(|r| r.start)
                .map(|x| x.to_string()),
            Some(VarType::Boolean) => v
                .boolean
                .as_ref()
                .and_then(|r| r.start)
                .map(|x| x.to_string()),
            Some(VarType::String) => v.string.as_ref().and_then(|r| r.start.clone()),
            Some(VarType::Enumeration) => v
                .enumeration
                .as_ref()
                .and_then(|r| r.start)
                .map(|x| x.to_string()),
            None => None,
        };
        let _ = writeln!(
            s,
            "  {:<28} {:<10} {:<10} {:>12} {:<8} {}",
            v.name,
            format!("{:?}", v.causality).to_lowercase(),
            v.var_type().map_or("?".into(), |t| t.to_string()),
            start.unwrap_or_default(),
            v.unit().unwrap_or(""),
            v.description.clone().unwrap_or_default()
        );
    }
    s
}
