//! `levelsim ssp`: the closed loop of a scenario as an SSP 1.0 package (SystemStructure.ssd +
//! the FMUs), for other FMI tools (fmpy's `simulate_ssp`, libcosim's `from_ssp_file`).
//!
//! Components: `plant` (TransportPlant.fmu exported for the scenario), `robot1..N`
//! (PayloadLeveler.fmu, parameters bound inline) and, when the scenario drives, `motion`
//! (TeamMotion.fmu exported for the scenario: its route is in its resources). Connections:
//! [`wiring::closed_loop`] (per robot i: `plant.payload_roll/payload_pitch -> robot{i}.*`,
//! `plant.robot[i].piston_length/piston_velocity -> robot{i}.*`,
//! `robot{i}.piston_force -> plant.robot[i].piston_force`; driving: the chassis poses, ball
//! joints and coupling forces and `robot{i}.leveling_active` (Boolean) into `motion`, its
//! `robot[i].v/omega` into the plant).

use crate::Error;
use crate::scenario::Scenario;
use crate::wiring;
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Plant outputs declared as connectors although nothing reads them: what other tools record.
const RECORDED: [&str; 2] = ["payload_true_roll", "payload_true_pitch"];

/// The SystemStructure.ssd text: components, their connectors and the connections of
/// [`wiring::closed_loop`] (the same table the levelsim master steps).
pub fn system_structure(s: &Scenario) -> String {
    let n = s.robots().len();
    let drives = s.path.drives();
    let conns = wiring::closed_loop(n, drives);
    // connectors per component, in first-use order: (name, kind)
    let mut connectors: Vec<(String, Vec<(String, &str)>)> = vec![("plant".into(), Vec::new())];
    for i in 1..=n {
        connectors.push((wiring::leveler_block(i), Vec::new()));
    }
    if drives {
        connectors.push(("motion".into(), Vec::new()));
    }
    let mut add = |block: &str, port: &str, kind: &'static str| {
        if let Some((_, list)) = connectors.iter_mut().find(|(b, _)| b == block)
            && !list.iter().any(|(p, _)| p == port)
        {
            list.push((port.to_string(), kind));
        }
    };
    for k in RECORDED {
        add("plant", k, "output");
    }
    for c in &conns {
        add(&c.from.block, &c.from.port, "output");
        add(&c.to.block, &c.to.port, "input");
    }
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="{}" generationTool="levelsim {}">"#,
        esc(&s.name),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(x, r#"  <ssd:System name="{}">"#, esc(&s.name));
    let _ = writeln!(x, "    <ssd:Elements>");
    for (k, (block, list)) in connectors.iter().enumerate() {
        let source = match block.as_str() {
            "plant" => "TransportPlant.fmu",
            "motion" => "TeamMotion.fmu",
            _ => "PayloadLeveler.fmu",
        };
        let _ = writeln!(
            x,
            r#"      <ssd:Component name="{}" type="application/x-fmu-sharedlibrary" source="resources/{source}">"#,
            esc(block)
        );
        let _ = writeln!(x, "        <ssd:Connectors>");
        for (port, kind) in list {
            // the start-up flag is the one Boolean the loop exchanges
            let ty = if port.ends_with(payload_leveler::names::LEVELING_ACTIVE) {
                "Boolean"
            } else {
                "Real"
            };
            let _ = writeln!(
                x,
                r#"          <ssd:Connector name="{}" kind="{kind}"><ssc:{ty}/></ssd:Connector>"#,
                esc(port)
            );
        }
        let _ = writeln!(x, "        </ssd:Connectors>");
        if k > 0 && k <= n {
            write_parameters(&mut x, s, k - 1);
        }
        let _ = writeln!(x, "      </ssd:Component>");
    }
    let _ = writeln!(x, "    </ssd:Elements>");
    let _ = writeln!(x, "    <ssd:Connections>");
    for c in &conns {
        let _ = writeln!(
            x,
            r#"      <ssd:Connection startElement="{}" startConnector="{}" endElement="{}" endConnector="{}"/>"#,
            esc(&c.from.block),
            esc(&c.from.port),
            esc(&c.to.block),
            esc(&c.to.port)
        );
    }
    let _ = writeln!(x, "    </ssd:Connections>");
    let _ = writeln!(x, "  </ssd:System>");
    let _ = writeln!(
        x,
        r#"  <ssd:DefaultExperiment startTime="0" stopTime="{:?}"/>"#,
        s.duration
    );
    let _ = writeln!(x, "</ssd:SystemStructureDescription>");
    x
}

/// Robot `i`'s (0-based) PayloadLeveler parameters as an inline ParameterBinding.
fn write_parameters(x: &mut String, s: &Scenario, i: usize) {
    let (params, mode) = crate::blocks::params::leveler_parameters(s, i);
    let _ = writeln!(x, "        <ssd:ParameterBindings>");
    let _ = writeln!(x, "          <ssd:ParameterBinding>");
    let _ = writeln!(x, "            <ssd:ParameterValues>");
    let _ = writeln!(
        x,
        r#"              <ssv:ParameterSet version="1.0" name="{}">"#,
        wiring::leveler_block(i + 1)
    );
    let _ = writeln!(x, "                <ssv:Parameters>");
    for (name, value) in params {
        // `{:?}` prints the shortest text that reads back to the same f64
        let _ = writeln!(
            x,
            r#"                  <ssv:Parameter name="{name}"><ssv:Real value="{value:?}"/></ssv:Parameter>"#
        );
    }
    let _ = writeln!(
        x,
        r#"                  <ssv:Parameter name="mode"><ssv:Integer value="{mode}"/></ssv:Parameter>"#
    );
    let _ = writeln!(x, "                </ssv:Parameters>");
    let _ = writeln!(x, "              </ssv:ParameterSet>");
    let _ = writeln!(x, "            </ssd:ParameterValues>");
    let _ = writeln!(x, "          </ssd:ParameterBinding>");
    let _ = writeln!(x, "        </ssd:ParameterBindings>");
}

/// Write `out/<scenario>.ssp` (zip) and return its path.
pub fn export(s: &Scenario, out: &Path) -> Result<PathBuf, Error> {
    if let Some(f) = &s.controller.fmu {
        return Err(Error::Invalid(format!(
            "{}: controller.fmu = \"{f}\": the SSP is written with levelsim's PayloadLeveler.fmu; an SSP with a controller of your own (its names, its map) is not written yet: wire it in the SSD by hand, or drop controller.fmu",
            s.name
        )));
    }
    if s.controller.serves_team() {
        return Err(Error::Invalid(format!(
            "{}: one controller for the team (controller.leveler = \"team\" or topology = \"team\"): the SSP is written with one PayloadLeveler.fmu per robot; an SSP with a team controller is not written yet (run it with levelsim run, or wire TeamLeveler.fmu in the SSD by hand)",
            s.name
        )));
    }
    let name = s.file_name()?;
    let fmus = tempfile::tempdir().map_err(|e| Error::io(&std::env::temp_dir(), e))?;
    let lev = crate::export::export_payload_leveler(fmus.path(), None)?;
    let plant = crate::export::export_transport_plant(fmus.path(), s, None)?;
    let motion = if s.path.drives() {
        Some(crate::export::export_team_motion(fmus.path(), s, None)?)
    } else {
        None
    };
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let path = out.join(format!("{name}.ssp"));
    let file = std::fs::File::create(&path).map_err(|e| Error::io(&path, e))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default());
    let zerr =
        |e: zip::result::ZipError| Error::Invalid(format!("writing {}: {e}", path.display()));
    zip.start_file("SystemStructure.ssd", opts).map_err(zerr)?;
    zip.write_all(system_structure(s).as_bytes())
        .map_err(|e| Error::io(&path, e))?;
    let mut parts = vec![
        ("resources/PayloadLeveler.fmu", &lev),
        ("resources/TransportPlant.fmu", &plant),
    ];
    if let Some(m) = &motion {
        parts.push(("resources/TeamMotion.fmu", m));
    }
    for (name, p) in parts {
        let bytes = std::fs::read(p).map_err(|e| Error::io(p, e))?;
        zip.start_file(
            name,
            opts.compression_method(zip::CompressionMethod::Stored),
        )
        .map_err(zerr)?;
        zip.write_all(&bytes).map_err(|e| Error::io(&path, e))?;
    }
    zip.finish().map_err(zerr)?;
    Ok(path)
}
