//! Rules of the architecture that a change could break silently: the physics knows nothing of
//! FMI, the control laws do no IO and no unsafe, and the wiring the master steps is the one the
//! SSP writer writes.

use std::path::Path;

fn dependencies(manifest: &str) -> Vec<String> {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(manifest)).unwrap();
    let t: toml::Table = toml::from_str(&text).unwrap();
    ["dependencies", "build-dependencies"]
        .iter()
        .filter_map(|k| t.get(*k).and_then(|v| v.as_table()))
        .flat_map(|d| d.keys().cloned())
        .collect()
}

#[test]
fn the_physics_and_the_laws_know_nothing_of_fmi() {
    for manifest in ["plant-ode/Cargo.toml", "controller/Cargo.toml"] {
        let deps = dependencies(manifest);
        for fmi in [
            "fmu",
            "fmi2-sys",
            "fmi3-sys",
            "fmi2-import",
            "modeldescription",
        ] {
            assert!(
                !deps.iter().any(|d| d == fmi),
                "{manifest} depends on {fmi}: {deps:?}"
            );
        }
    }
    // the importer and the exporter share only fmi2-sys
    assert!(
        !dependencies("fmi2-import/Cargo.toml")
            .iter()
            .any(|d| d == "fmu")
    );
    assert!(
        !dependencies("fmu/Cargo.toml")
            .iter()
            .any(|d| d == "fmi2-import")
    );
}

#[test]
fn control_laws_and_models_forbid_unsafe() {
    for lib in [
        "controller/src/lib.rs",
        "models/payload-leveler/src/lib.rs",
        "models/transport-plant/src/lib.rs",
    ] {
        let text =
            std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(lib)).unwrap();
        assert!(text.contains("#![forbid(unsafe_code)]"), "{lib}");
    }
    // and the laws do no IO
    for entry in
        std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("controller/src")).unwrap()
    {
        let p = entry.unwrap().path();
        let text = std::fs::read_to_string(&p).unwrap();
        for io in ["std::fs", "std::io", "std::net", "println!", "eprintln!"] {
            assert!(!text.contains(io), "{} uses {io}", p.display());
        }
    }
}

#[test]
fn the_ssp_connections_are_the_wiring_table() {
    for (name, drives) in [("tilt-5-0", false), ("s-bend", true)] {
        let s = levelsim::scenario::Scenario::load(name).unwrap();
        let ssd = levelsim::ssp::system_structure(&s);
        let table = levelsim::wiring::closed_loop(s.robots().len(), drives);
        let written = ssd.matches("<ssd:Connection ").count();
        assert_eq!(written, table.len(), "{name}");
        for c in &table {
            let line = format!(
                r#"<ssd:Connection startElement="{}" startConnector="{}" endElement="{}" endConnector="{}"/>"#,
                c.from.block, c.from.port, c.to.block, c.to.port
            );
            assert!(ssd.contains(&line), "{name}: missing {line}");
        }
        assert_eq!(
            ssd.contains("source=\"resources/TeamMotion.fmu\""),
            drives,
            "{name}"
        );
        // the start-up flag is typed Boolean at both ends
        if drives {
            assert!(ssd.contains(
                r#"<ssd:Connector name="robot[1].leveling_active" kind="input"><ssc:Boolean/>"#
            ));
            assert!(
                ssd.contains(
                    r#"<ssd:Connector name="leveling_active" kind="output"><ssc:Boolean/>"#
                )
            );
        }
    }
}
