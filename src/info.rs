//! `levelsim info`: a summary of an FMU, in the layout of `fmpy info`.

use modeldescription::{ModelDescription, VarType};
use std::fmt::Write;

/// The facts at the top of a summary, whatever the FMI version.
struct Head<'a> {
    version: &'a str,
    kinds: String,
    name: &'a str,
    description: Option<&'a str>,
    /// (label padded to the column, value): the GUID (FMI 2) or instantiation token (FMI 3).
    token: (&'a str, &'a str),
    tool: Option<&'a str>,
    date: Option<&'a str>,
    /// Co-Simulation: identifier, get/set state, serialise state.
    cs: Option<(&'a str, bool, bool)>,
    experiment: Option<&'a modeldescription::DefaultExperiment>,
}

fn head(s: &mut String, h: &Head<'_>) {
    let _ = writeln!(s, "\nModel Info\n");
    let _ = writeln!(s, "  FMI Version        {}", h.version);
    let _ = writeln!(s, "  FMI Type           {}", h.kinds);
    let _ = writeln!(s, "  Model Name         {}", h.name);
    let _ = writeln!(s, "  Description        {}", h.description.unwrap_or(""));
    let _ = writeln!(s, "  {} {}", h.token.0, h.token.1);
    let _ = writeln!(s, "  Generation Tool    {}", h.tool.unwrap_or(""));
    let _ = writeln!(s, "  Generation Date    {}", h.date.unwrap_or(""));
    if let Some((id, get_set, serialize)) = h.cs {
        let _ = writeln!(s, "  Model Identifier   {id}");
        let _ = writeln!(
            s,
            "  FMU State          get/set {get_set}, serialize {serialize}"
        );
    }
    if let Some(de) = h.experiment {
        let mut e = format!("start {} s", de.start_time.unwrap_or(0.0));
        if let Some(x) = de.stop_time {
            let _ = write!(e, ", stop {x} s");
        }
        if let Some(x) = de.step_size {
            let _ = write!(e, ", step {x} s");
        }
        let _ = writeln!(s, "  Default Experiment {e}");
    }
}

/// The summary text.
pub fn summary(md: &ModelDescription) -> String {
    let mut s = String::new();
    head(
        &mut s,
        &Head {
            version: &md.fmi_version,
            kinds: match (&md.model_exchange, &md.co_simulation) {
                (Some(_), Some(_)) => "Model Exchange, Co-Simulation".into(),
                (None, Some(_)) => "Co-Simulation".into(),
                (Some(_), None) => "Model Exchange".into(),
                _ => "-".into(),
            },
            name: &md.model_name,
            description: md.description.as_deref(),
            token: ("GUID              ", &md.guid),
            tool: md.generation_tool.as_deref(),
            date: md.generation_date_and_time.as_deref(),
            cs: md.co_simulation.as_ref().map(|c| {
                (
                    c.model_identifier.as_str(),
                    c.can_get_and_set_fmu_state,
                    c.can_serialize_fmu_state,
                )
            }),
            experiment: md.default_experiment.as_ref(),
        },
    );
    // one table per causality, columns as wide as their widest entry
    let rows: Vec<[String; 6]> = md
        .variables()
        .iter()
        .map(|v| {
            [
                v.name.clone(),
                format!("{:?}", v.causality).to_lowercase(),
                v.var_type().map_or("?".into(), |t| t.to_string()),
                start_value(v).unwrap_or_default(),
                v.unit().unwrap_or("").to_string(),
                v.description.clone().unwrap_or_default(),
            ]
        })
        .collect();
    tables(&mut s, &rows);
    s
}

/// The variables, one table per causality, columns as wide as their widest entry (rows: name,
/// causality, type, start, unit, description).
fn tables(s: &mut String, rows: &[[String; 6]]) {
    let header = ["Name", "Causality", "Type", "Start", "Unit", "Description"];
    let width = |k: usize| {
        rows.iter()
            .map(|r| r[k].chars().count())
            .chain([header[k].len()])
            .max()
            .unwrap_or(0)
    };
    let w: Vec<usize> = (0..5).map(width).collect();
    for (title, causalities) in [
        (
            "Parameters",
            &["parameter", "calculatedparameter", "structuralparameter"][..],
        ),
        ("Inputs", &["input"][..]),
        ("Outputs", &["output"][..]),
        ("Other variables", &["local", "independent"][..]),
    ] {
        let these: Vec<&[String; 6]> = rows
            .iter()
            .filter(|r| causalities.contains(&r[1].as_str()))
            .collect();
        if these.is_empty() {
            continue;
        }
        let _ = writeln!(s, "\n{title} ({})\n", these.len());
        let line = |r: [&str; 6]| {
            format!(
                "  {:<w0$}  {:<w1$}  {:<w2$}  {:>w3$}  {:<w4$}  {}",
                r[0],
                r[1],
                r[2],
                r[3],
                r[4],
                r[5],
                w0 = w[0],
                w1 = w[1],
                w2 = w[2],
                w3 = w[3],
                w4 = w[4]
            )
        };
        let _ = writeln!(s, "{}", line(header).trim_end());
        for r in these {
            let _ = writeln!(
                s,
                "{}",
                line([&r[0], &r[1], &r[2], &r[3], &r[4], &r[5]]).trim_end()
            );
        }
    }
}

/// The text of `file`'s description (a modelDescription.xml, or the entry of an `.fmu`) if it
/// is FMI 3.x; `None` for any other version (read by the FMI 2 path, which names it).
pub fn fmi3_text(file: &std::path::Path, is_xml: bool) -> Result<Option<String>, crate::Error> {
    let limit = modeldescription::MAX_DESCRIPTION_BYTES;
    let text = if is_xml {
        use std::io::Read;
        let mut t = String::new();
        let f = std::fs::File::open(file).map_err(|e| crate::Error::io(file, e))?;
        f.take(limit + 1)
            .read_to_string(&mut t)
            .map_err(|e| crate::Error::io(file, e))?;
        Some(t)
    } else {
        fmi2_import::read_entry(file, "modelDescription.xml", limit)?
    };
    Ok(text.filter(|t| fmi2_import::sniff_version(t).is_some_and(|v| v.starts_with("3."))))
}

/// The summary of an FMI 3.0 description (the layout of [`summary`]).
pub fn summary3(md: &fmi3_import::Fmi3ModelDescription) -> String {
    let mut s = String::new();
    let kinds: Vec<&str> = [
        (md.model_exchange.is_some(), "Model Exchange"),
        (md.co_simulation.is_some(), "Co-Simulation"),
        (md.scheduled_execution.is_some(), "Scheduled Execution"),
    ]
    .iter()
    .filter(|(has, _)| *has)
    .map(|(_, n)| *n)
    .collect();
    head(
        &mut s,
        &Head {
            version: &md.fmi_version,
            kinds: kinds.join(", "),
            name: &md.model_name,
            description: md.description.as_deref(),
            token: ("Instantiation Token", &md.instantiation_token),
            tool: md.generation_tool.as_deref(),
            date: md.generation_date_and_time.as_deref(),
            cs: md.co_simulation.as_ref().map(|c| {
                (
                    c.model_identifier.as_str(),
                    c.can_get_and_set_fmu_state,
                    c.can_serialize_fmu_state,
                )
            }),
            experiment: md.default_experiment.as_ref(),
        },
    );
    let rows: Vec<[String; 6]> = md
        .variables()
        .iter()
        .map(|v| {
            [
                v.name.clone(),
                format!("{:?}", v.causality).to_lowercase(),
                format!("{:?}", v.var_type),
                v.start.clone().unwrap_or_default(),
                v.unit.clone().unwrap_or_default(),
                v.description.clone().unwrap_or_default(),
            ]
        })
        .collect();
    tables(&mut s, &rows);
    s
}

/// `levelsim info` of an FMI 3 `.fmu` or modelDescription.xml: the summary, and with `load` the
/// binary loaded, one instance made and freed.
pub fn fmi3_info(
    file: &std::path::Path,
    xml: Option<&str>,
    load: bool,
) -> Result<String, crate::Error> {
    let md = match xml {
        Some(text) => fmi3_import::Fmu::parse(file, text)?,
        None => fmi3_import::Fmu::read_description(file)?,
    };
    let mut s = summary3(&md);
    if load {
        let fmu = fmi3_import::Fmu::open(file)?;
        let inst = fmu.instantiate("levelsim-info", false, false)?;
        drop(inst);
        let _ = writeln!(
            s,
            "\nLoaded {}, instantiated and freed one instance: OK",
            fmu.identifier
        );
    }
    Ok(s)
}

/// A variable's start value as text, if it has one.
fn start_value(v: &modeldescription::ScalarVariable) -> Option<String> {
    match v.var_type() {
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
    }
}

#[cfg(test)]
mod tests {
    use modeldescription::ModelDescription;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{g}" generationDateAndTime="2026-12-16T19:40:05Z">
  <CoSimulation modelIdentifier="M"/>
  <DefaultExperiment startTime="0" stopTime="10"/>
  <ModelVariables>
    <ScalarVariable name="k" valueReference="1" causality="parameter" variability="fixed"><Real start="2"/></ScalarVariable>
    <ScalarVariable name="k2" valueReference="2" causality="calculatedParameter" variability="fixed" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="u" valueReference="3" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="a_much_longer_output_name_than_28_columns" valueReference="4" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="4"/></Outputs></ModelStructure>
</fmiModelDescription>"#;

    /// Parameters are not listed as inputs or outputs; a long causality or name does not push
    /// the columns out of line; a missing step size is left out, not printed as "-".
    #[test]
    fn summary_groups_by_causality_and_aligns_its_columns() {
        let md = ModelDescription::from_xml(XML).unwrap();
        let s = super::summary(&md);
        assert!(s.contains("Generation Date    2026-12-16T19:40:05Z"), "{s}");
        assert!(
            s.contains("Default Experiment start 0 s, stop 10 s\n"),
            "{s}"
        );
        let between = |a: &str, b: &str| {
            let i = s.find(a).unwrap_or_else(|| panic!("{a} in {s}"));
            let j = s.find(b).unwrap_or_else(|| panic!("{b} in {s}"));
            s[i..j].to_string()
        };
        let p = between("Parameters (2)", "Inputs (1)");
        assert!(
            p.contains(" k ") && p.contains("calculatedparameter") && !p.contains(" u "),
            "{p}"
        );
        assert!(between("Inputs (1)", "Outputs (1)").contains(" u "));
        // every row's Type column starts at the same offset
        let kinds = [
            "Causality",
            "parameter",
            "calculatedparameter",
            "input",
            "output",
        ];
        let lines: Vec<&str> = s
            .lines()
            .filter(|l| {
                l.split_whitespace()
                    .nth(1)
                    .is_some_and(|c| kinds.contains(&c))
            })
            .collect();
        // where the third column (Type) starts
        let at: Vec<usize> = lines
            .iter()
            .map(|l| {
                let c = l.split_whitespace().nth(2).unwrap();
                l.find(&format!(" {c}")).unwrap()
            })
            .collect();
        assert!(at.windows(2).all(|w| w[0] == w[1]), "{lines:#?}");
        assert_eq!(lines.len(), 4 + 3, "{s}");
    }
}
