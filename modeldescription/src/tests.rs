use super::*;

const BALL: &str = include_str!("../tests/fixtures/bouncing_ball.xml");
const VENDOR: &str = include_str!("../tests/fixtures/vendor_mixed.xml");

#[test]
fn parses_reference_fmu_style_file() {
    let md = ModelDescription::from_xml(BALL).unwrap();
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.model_name, "BouncingBall");
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(cs.model_identifier, "BouncingBall");
    assert!(cs.can_get_and_set_fmu_state && cs.can_serialize_fmu_state);
    assert!(!cs.can_interpolate_inputs);
    assert!(md.model_exchange.is_some());
    assert_eq!(md.variables().len(), 8);
    let g = md.variable("g").unwrap();
    assert_eq!(g.causality, Causality::Parameter);
    assert_eq!(g.variability, Variability::Fixed);
    assert_eq!(g.real.as_ref().unwrap().start, Some(-9.81));
    assert_eq!(md.variable("v_min").unwrap().causality, Causality::Local);
    let units = &md.unit_definitions.as_ref().unwrap().units;
    assert_eq!(units[1].base_unit.as_ref().unwrap().s, Some(-1));
    let ms = &md.model_structure;
    assert_eq!(ms.outputs.as_ref().unwrap().unknowns.len(), 2);
    let der = &ms.derivatives.as_ref().unwrap().unknowns;
    assert_eq!(der[0].dependency_indices().unwrap(), Some(vec![4]));
    assert_eq!(der[1].dependency_indices().unwrap(), Some(vec![]));
    assert_eq!(md.default_experiment.as_ref().unwrap().stop_time, Some(3.0));
    assert_eq!(md.log_categories.as_ref().unwrap().categories.len(), 2);
}

#[test]
fn parses_vendor_file_and_ignores_annotations() {
    let md = ModelDescription::from_xml(VENDOR).unwrap();
    let v = md.variables();
    assert_eq!(v.len(), 6);
    assert_eq!(v[1].var_type(), Some(VarType::Enumeration));
    assert_eq!(
        v[2].string.as_ref().unwrap().start.as_deref(),
        Some("tank & valve")
    );
    assert_eq!(v[3].var_type(), Some(VarType::Boolean));
    assert_eq!(v[5].integer.as_ref().unwrap().max, Some(10));
    assert_eq!(v[0].value_reference, 16777216);
    let du = &md.unit_definitions.as_ref().unwrap().units[0].display_units[0];
    assert_eq!(du.name, "deg");
    let cs = md.co_simulation.unwrap();
    assert!(cs.can_interpolate_inputs);
    assert_eq!(cs.max_output_derivative_order, 1);
    let en = md.type_definitions.unwrap().simple_types[0]
        .enumeration
        .clone()
        .unwrap();
    assert_eq!(en.items[1].name, "SteadyState");
}

/// Every attribute of an XML text: (element path with sibling indices, attribute, value).
fn attributes(xml: &str) -> Vec<(String, String, String)> {
    use quick_xml::events::Event;
    let mut r = quick_xml::Reader::from_str(xml);
    let mut path: Vec<String> = Vec::new();
    // per depth: how many children of each name were seen
    let mut seen: Vec<std::collections::HashMap<String, usize>> = vec![Default::default()];
    let mut out = Vec::new();
    loop {
        let ev = r.read_event().unwrap();
        let (e, empty) = match &ev {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                path.pop();
                seen.pop();
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let name = e.name().0.to_string();
        let k = seen.last_mut().unwrap().entry(name.clone()).or_insert(0);
        path.push(format!("{name}[{k}]"));
        *k += 1;
        for a in e.attributes() {
            let a = a.unwrap();
            out.push((
                path.join("/"),
                a.key.0.to_string(),
                a.normalized_value(quick_xml::XmlVersion::Explicit1_0)
                    .unwrap()
                    .into_owned(),
            ));
        }
        if empty {
            path.pop();
        } else {
            seen.push(Default::default());
        }
    }
    out
}

/// Equal as FMI values: numbers numerically (`0.0` = `0`, `1e-06` = `1.0e-6`), else as text.
fn same_value(a: &str, b: &str) -> bool {
    match (a.parse::<f64>(), b.parse::<f64>()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

/// What the crate deliberately does not model: vendor annotations and unknown attributes.
const NOT_MODELLED: &[&str] = &[
    "VendorAnnotations",
    "/Annotations[",
    "vendorSpecific",
    "unknownExtra",
];

#[test]
fn writing_keeps_every_attribute_of_the_source() {
    for (name, src) in [("bouncing_ball", BALL), ("vendor_mixed", VENDOR)] {
        let xml = ModelDescription::from_xml(src).unwrap().to_xml().unwrap();
        let written = attributes(&xml);
        let mut checked = 0;
        for (path, attr, value) in attributes(src) {
            if NOT_MODELLED.iter().any(|n| path.contains(n) || attr == *n) {
                continue;
            }
            let got = written
                .iter()
                .find(|(p, a, _)| *p == path && *a == attr)
                .unwrap_or_else(|| {
                    panic!("{name}: {path} @{attr}=\"{value}\" was dropped:\n{xml}")
                });
            assert!(
                same_value(&got.2, &value),
                "{name}: {path} @{attr}: wrote \"{}\", source has \"{value}\"",
                got.2
            );
            checked += 1;
        }
        assert!(checked > 40, "{name}: only {checked} attributes compared");
    }
}

#[test]
fn round_trip_is_lossless() {
    for src in [BALL, VENDOR] {
        let md = ModelDescription::from_xml(src).unwrap();
        let xml = md.to_xml().unwrap();
        let again = ModelDescription::from_xml(&xml).unwrap();
        assert_eq!(md, again, "round trip changed the description:\n{xml}");
        // and writing is deterministic
        assert_eq!(xml, again.to_xml().unwrap());
    }
}

fn parse_err(xml: &str) -> String {
    ModelDescription::from_xml(xml).unwrap_err().to_string()
}

#[test]
fn errors_name_the_attribute_at_fault() {
    let bad_vr = BALL.replace(
        r#"name="g" valueReference="5""#,
        r#"name="g" valueReference="five""#,
    );
    let e = parse_err(&bad_vr);
    assert!(
        e.contains("ScalarVariable") && e.contains("valueReference"),
        "{e}"
    );

    let bad_causality = BALL.replace(
        r#"causality="output" variability="continuous" initial="exact">
      <Real declaredType="Position""#,
        r#"causality="sideways" variability="continuous" initial="exact">
      <Real declaredType="Position""#,
    );
    let e = parse_err(&bad_causality);
    assert!(e.contains("causality"), "{e}");

    let no_guid = BALL.replace(r#"guid="{1AE5E10D-9521-4DE3-80B9-D0EAAA7D5AF1}""#, "");
    let e = parse_err(&no_guid);
    assert!(e.contains("guid"), "{e}");

    let bad_start = BALL.replace(r#"start="-9.81""#, r#"start="minus nine""#);
    let e = parse_err(&bad_start);
    assert!(e.contains("Real") && e.contains("start"), "{e}");
}

#[test]
fn errors_for_broken_structure() {
    let e = parse_err("<fmiModelDescription fmiVersion=\"2.0\"");
    assert!(e.contains("invalid modelDescription"), "{e}");
    let e = parse_err(&BALL.replace(
        r#"<Unknown index="4"/>
    </Outputs>"#,
        r#"<Unknown index="40"/>
    </Outputs>"#,
    ));
    assert!(
        e.contains("Outputs.Unknown[1].@index") && e.contains("40"),
        "{e}"
    );
    let e = parse_err(&BALL.replace(
        r#"<Unknown index="4"/>
    </Outputs>"#,
        r#"<Unknown index="6"/>
    </Outputs>"#,
    ));
    assert!(e.contains("not an output"), "{e}");
    let e = parse_err(&BALL.replace(
        r#"<Real declaredType="Velocity" start="0" reinit="true"/>"#,
        "",
    ));
    assert!(e.contains("exactly one of"), "{e}");
    let e = parse_err(&BALL.replace(r#"name="e""#, r#"name="g""#));
    assert!(e.contains("not unique"), "{e}");
    let e = parse_err(&BALL.replace(r#"dependencies="4""#, r#"dependencies="4 x""#));
    assert!(e.contains("dependencies") && e.contains("`x`"), "{e}");
}

#[test]
fn arbitrary_bytes_never_panic() {
    // A small deterministic fuzz pass (the proptest/cargo-fuzz harness lives in `tests/`).
    let mut seed: u64 = 0x9E3779B97F4A7C15;
    let base = BALL.as_bytes();
    assert!(BALL.is_ascii());
    let (mut accepted, mut refused, mut cut_refused) = (0, 0, 0);
    let mut mutants = std::collections::HashSet::new();
    for _ in 0..2000 {
        let mut bytes = base.to_vec();
        for _ in 0..1 + seed % 8 {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            let pos = (seed as usize) % bytes.len();
            // replacements stay text (ASCII from XML's own alphabet), so every mutant reaches
            // the parser instead of failing UTF-8 decoding
            const ALPHABET: &[u8] = b"<>/=\"' &;#?!-_.:09azAZ\n";
            bytes[pos] = ALPHABET[((seed >> 32) as usize) % ALPHABET.len()];
        }
        let text = std::str::from_utf8(&bytes).expect("mutants are text");
        mutants.insert(text.to_string());
        match ModelDescription::from_xml(text) {
            // what the reader accepts, the writer writes and the reader reads back the same
            Ok(md) => {
                let again = ModelDescription::from_xml(&md.to_xml().unwrap()).unwrap();
                assert_eq!(again, md, "an accepted mutant does not round-trip:\n{text}");
                accepted += 1;
            }
            Err(e) => {
                assert!(!e.to_string().is_empty(), "a refusal without a message");
                refused += 1;
            }
        }
        let cut = (seed as usize) % base.len();
        let refused_cut =
            ModelDescription::from_xml(&BALL[..BALL.floor_char_boundary(cut)]).is_err();
        // a document cut before its closing tag is incomplete: it must be refused
        if cut < BALL.rfind("</fmiModelDescription>").unwrap() {
            assert!(refused_cut, "a document cut at {cut} was accepted");
            cut_refused += 1;
        }
    }
    // the mutants were many different texts, not all harmless nor all fatal
    assert!(mutants.len() > 1900, "{} distinct mutants", mutants.len());
    assert!(
        refused > 100 && accepted > 10,
        "{accepted} accepted, {refused} refused"
    );
    assert!(
        cut_refused > 1900,
        "{cut_refused} cuts before the closing tag"
    );
}
