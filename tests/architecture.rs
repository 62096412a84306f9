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
            "fmi3-import",
            "modeldescription",
        ] {
            assert!(
                !deps.iter().any(|d| d == fmi),
                "{manifest} depends on {fmi}: {deps:?}"
            );
        }
    }
    // the importers and the exporter share only the -sys crates (and the XML types)
    for importer in ["fmi2-import/Cargo.toml", "fmi3-import/Cargo.toml"] {
        let deps = dependencies(importer);
        assert!(!deps.iter().any(|d| d == "fmu"), "{importer}: {deps:?}");
    }
    let deps = dependencies("fmu/Cargo.toml");
    for importer in ["fmi2-import", "fmi3-import"] {
        assert!(!deps.iter().any(|d| d == importer), "fmu: {deps:?}");
    }
}

#[test]
fn control_laws_and_models_forbid_unsafe() {
    for lib in [
        "controller/src/lib.rs",
        "models/payload-leveler/src/lib.rs",
        "models/transport-plant/src/lib.rs",
        "models/team-motion/src/lib.rs",
        "models/team-leveler/src/lib.rs",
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

/// The first segment of every `crate::` path in `text`'s code (comments dropped): `crate::m`,
/// `use crate::{m::x, n::{y, z}}`, also when the group spans lines.
fn crate_paths(text: &str) -> Vec<String> {
    let code: String = text
        .lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n");
    // the entries of a `{...}` group at its top level (nested groups kept whole)
    fn entries(group: &str) -> (Vec<String>, usize) {
        let (mut out, mut depth, mut start) = (Vec::new(), 0usize, 0usize);
        for (i, c) in group.char_indices() {
            match c {
                '{' => depth += 1,
                '}' if depth == 0 => {
                    out.push(group[start..i].to_string());
                    return (out, i);
                }
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    out.push(group[start..i].to_string());
                    start = i + 1;
                }
                _ => {}
            }
        }
        out.push(group[start..].to_string());
        (out, group.len())
    }
    let first = |p: &str| {
        p.trim()
            .split(|c: char| !(c.is_alphanumeric() || c == '_'))
            .next()
            .unwrap_or("")
            .to_string()
    };
    let mut found = Vec::new();
    let mut rest = code.as_str();
    while let Some(k) = rest.find("crate::") {
        rest = &rest[k + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            let (list, end) = entries(group);
            found.extend(list.iter().map(|e| first(e)));
            rest = &group[end..];
        } else {
            found.push(first(rest));
        }
    }
    found.retain(|m| !m.is_empty());
    found
}

#[test]
fn the_module_parser_sees_groups_over_several_lines() {
    let text = "use crate::{\n    alpha::X,\n    beta::{y, z},\n    gamma,\n};\n// crate::delta\nfn f() { crate::epsilon::g(); }";
    assert_eq!(crate_paths(text), ["alpha", "beta", "gamma", "epsilon"]);
}

/// Each crate's top-level modules (a file or a folder under `src/`) and the others they name
/// as `crate::m` in code (comments and doc links are not imports).
fn module_imports(
    src: &Path,
) -> std::collections::BTreeMap<String, std::collections::BTreeSet<String>> {
    fn walk(dir: &Path, files: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, files);
            } else if p.extension().is_some_and(|x| x == "rs") {
                files.push(p);
            }
        }
    }
    let mut files = Vec::new();
    walk(src, &mut files);
    let mut map: std::collections::BTreeMap<_, std::collections::BTreeSet<String>> =
        Default::default();
    for f in files {
        let rel = f.strip_prefix(src).unwrap();
        let top = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy()
            .trim_end_matches(".rs")
            .to_string();
        if ["lib", "main", "bin"].contains(&top.as_str()) {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap();
        let entry = map.entry(top.clone()).or_default();
        for m in crate_paths(&text) {
            if m != top && m.chars().next().is_some_and(char::is_lowercase) {
                entry.insert(m);
            }
        }
    }
    map
}

/// No two modules of a crate import each other (directly or through others): each crate's
/// modules form a layering a reader can follow from the bottom up.
#[test]
fn no_module_imports_itself_through_others() {
    for src in [
        "src",
        "plant-ode/src",
        "controller/src",
        "fmi2-import/src",
        "modeldescription/src",
        "models/team-motion/src",
        "models/payload-leveler/src",
        "models/transport-plant/src",
    ] {
        let map = module_imports(&Path::new(env!("CARGO_MANIFEST_DIR")).join(src));
        // depth-first search for a cycle, reporting its path
        fn visit(
            m: &str,
            map: &std::collections::BTreeMap<String, std::collections::BTreeSet<String>>,
            path: &mut Vec<String>,
            done: &mut std::collections::BTreeSet<String>,
        ) -> Option<Vec<String>> {
            if let Some(k) = path.iter().position(|p| p == m) {
                let mut c = path[k..].to_vec();
                c.push(m.to_string());
                return Some(c);
            }
            if done.contains(m) {
                return None;
            }
            path.push(m.to_string());
            for n in map.get(m).into_iter().flatten() {
                if let Some(c) = visit(n, map, path, done) {
                    return Some(c);
                }
            }
            path.pop();
            done.insert(m.to_string());
            None
        }
        let mut done = Default::default();
        for m in map.keys() {
            if let Some(c) = visit(m, &map, &mut Vec::new(), &mut done) {
                panic!("{src}: an import circle: {}", c.join(" -> "));
            }
        }
    }
}
