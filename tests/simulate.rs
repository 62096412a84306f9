//! `levelsim simulate` on the test FMUs (tests/fmus/simple: Lag, Counter, Feedthrough over the
//! FMI 2 export layer; tests/fmus/lag3-c: Lag3, FMI 3 in C) against their closed forms, and its
//! named refusals. The FMUs are packaged into `<target>/tmp/test-fmus/`, where the Python test
//! (tests/python/test_simulate.py) takes them for fmpy. Needs the cdylibs built
//! (`cargo build --release --workspace`).

mod common;
use common::{exe, write_zip};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

/// The folder with Lag.fmu, Counter.fmu, Feedthrough.fmu (FMI 2) and Lag3.fmu (FMI 3).
fn fmus() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("test-fmus");
        std::fs::create_dir_all(&dir).unwrap();
        for (id, md) in [
            ("Lag", fmu::describe::<simple_fmus::Lag>(&()).unwrap()),
            (
                "Counter",
                fmu::describe::<simple_fmus::Counter>(&()).unwrap(),
            ),
            (
                "Feedthrough",
                fmu::describe::<simple_fmus::Feedthrough>(&()).unwrap(),
            ),
        ] {
            let lib = levelsim::export::find_library(id, None)
                .expect("build the workspace first (cargo build --release --workspace)");
            levelsim::export::write_fmu(&dir, &md, &lib, &[], &[]).unwrap();
        }
        let so = std::fs::read(lag3_c::LIBRARY).unwrap();
        write_zip(
            &dir.join("Lag3.fmu"),
            &[
                ("modelDescription.xml", lag3_c::MODEL_DESCRIPTION.as_bytes()),
                ("binaries/x86_64-linux/Lag3.so", &so),
            ],
        );
        dir
    })
}

/// A copy of `fmu` with its modelDescription.xml passed through `edit`.
fn edited(fmu: &str, name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let src = fmus().join(fmu);
    let mut a = zip::ZipArchive::new(std::fs::File::open(&src).unwrap()).unwrap();
    let mut entries = Vec::new();
    for i in 0..a.len() {
        let mut f = a.by_index(i).unwrap();
        let name = f.name().unwrap().to_string();
        let mut data = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut data).unwrap();
        if name == "modelDescription.xml" {
            data = edit(String::from_utf8(data).unwrap()).into_bytes();
        }
        entries.push((name, data));
    }
    let dir = tempfile::tempdir().unwrap().keep();
    let out = dir.join(name);
    let refs: Vec<(&str, &[u8])> = entries
        .iter()
        .map(|(n, d)| (n.as_str(), d.as_slice()))
        .collect();
    write_zip(&out, &refs);
    out
}

fn simulate(fmu: &Path, args: &[&str]) -> (Output, Vec<String>, Vec<Vec<String>>) {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out.csv");
    let o = Command::new(exe())
        .arg("simulate")
        .arg(fmu)
        .arg("--output")
        .arg(&out)
        .args(args)
        .output()
        .unwrap();
    let text = std::fs::read_to_string(&out).unwrap_or_default();
    let mut lines = text.lines();
    let header = lines
        .next()
        .map(|h| h.split(',').map(str::to_string).collect())
        .unwrap_or_default();
    let rows = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (o, header, rows)
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "levelsim simulate failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

fn f(s: &str) -> f64 {
    s.parse().unwrap()
}

fn input_file(text: &str) -> PathBuf {
    let p = tempfile::tempdir().unwrap().keep().join("in.csv");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn lag_with_a_constant_input_is_one_minus_exp() {
    for fmu in ["Lag.fmu", "Lag3.fmu"] {
        let (o, h, rows) = simulate(
            &fmus().join(fmu),
            &["--start-value", "u=1", "--start-value", "tau=0.25"],
        );
        ok(&o);
        // the DefaultExperiment: 2 s in steps of 0.01 s, a row at t = 0
        assert_eq!(rows.len(), 201, "{fmu}");
        assert_eq!(h[0], "time");
        let x = col(&h, "x");
        for (k, r) in rows.iter().enumerate() {
            let t = k as f64 * 0.01;
            assert!((f(&r[0]) - t).abs() < 1e-12, "{fmu}: time {}", r[0]);
            let want = 1.0 - (-t / 0.25).exp();
            assert!(
                (f(&r[x]) - want).abs() < 1e-12,
                "{fmu} t = {t}: x {} vs {want}",
                r[x]
            );
        }
    }
}

#[test]
fn lag3_reports_every_type_it_has() {
    let (o, h, rows) = simulate(
        &fmus().join("Lag3.fmu"),
        &[
            "--start-value",
            "x0=2",
            "--stop-time",
            "0.5",
            "--step",
            "0.1",
        ],
    );
    ok(&o);
    assert_eq!(h, ["time", "x", "n", "x32"]);
    assert_eq!(rows.len(), 6);
    for (k, r) in rows.iter().enumerate() {
        let want = 2.0 * (-(k as f64) * 0.1 / 0.5).exp();
        assert!((f(&r[1]) - want).abs() < 1e-12, "row {k}: {r:?}");
        assert_eq!(r[2], k.to_string());
        assert_eq!(f(&r[3]), f64::from(f(&r[1]) as f32), "row {k}: {r:?}");
    }
}

#[test]
fn lag_follows_an_interpolated_ramp_step_by_step() {
    // u rises from 0 to 2 over 1 s, then holds; rows every 0.1 s over steps of 0.05 s
    let inp = input_file("time,u\n0,0\n1,2\n");
    for fmu in ["Lag.fmu", "Lag3.fmu"] {
        let (o, h, rows) = simulate(
            &fmus().join(fmu),
            &[
                "--input",
                inp.to_str().unwrap(),
                "--stop-time",
                "1.5",
                "--step",
                "0.05",
                "--output-interval",
                "0.1",
            ],
        );
        ok(&o);
        assert_eq!(rows.len(), 16, "{fmu}");
        let x = col(&h, "x");
        let mut want = 0.0f64;
        for k in 0..30 {
            let t = k as f64 * 0.05;
            if k % 2 == 0 {
                let r = &rows[k / 2];
                assert!((f(&r[0]) - t).abs() < 1e-12);
                assert!(
                    (f(&r[x]) - want).abs() < 1e-12,
                    "{fmu} t = {t}: {} vs {want}",
                    r[x]
                );
            }
            let u = (2.0 * t).min(2.0);
            want = u + (want - u) * (-0.05f64 / 0.5).exp();
        }
    }
}

#[test]
fn counter_counts_while_enabled_and_holds_the_boolean() {
    // disabled from t = 0.3 (a repeated time: the step change) until 0.6
    let inp = input_file("time,enabled\n0,1\n0.3,1\n0.3,0\n0.6,0\n0.6,true\n");
    let (o, h, rows) = simulate(
        &fmus().join("Counter.fmu"),
        &[
            "--input",
            inp.to_str().unwrap(),
            "--start-value",
            "start=5",
            "--start-value",
            "increment=2",
            "--stop-time",
            "1",
            "--step",
            "0.1",
        ],
    );
    ok(&o);
    assert_eq!(h, ["time", "n"]);
    let n: Vec<i64> = rows.iter().map(|r| r[1].parse().unwrap()).collect();
    // steps from t = 0, 0.1, 0.2 count; 0.3, 0.4, 0.5 do not; 0.6 .. 0.9 count
    assert_eq!(n, [5, 7, 9, 11, 11, 11, 11, 13, 15, 17, 19]);
}

#[test]
fn feedthrough_passes_every_type_interpolating_only_the_continuous_real() {
    let inp = input_file(
        "time,real_in,real_discrete_in,int_in,bool_in,string_in\n\
         0,0,0,0,false,a\n\
         1,10,10,10,true,\"b,c\"\n",
    );
    let (o, h, rows) = simulate(
        &fmus().join("Feedthrough.fmu"),
        &[
            "--input",
            inp.to_str().unwrap(),
            "--stop-time",
            "1.5",
            "--step",
            "0.25",
        ],
    );
    ok(&o);
    assert_eq!(
        h,
        [
            "time",
            "real_out",
            "real_discrete_out",
            "int_out",
            "bool_out",
            "string_out"
        ]
    );
    // the row at t holds what the inputs were at t - 0.25 (at t = 0: the initial inputs)
    let text: Vec<String> = rows.iter().map(|r| r.join(",")).collect();
    assert_eq!(
        text,
        [
            "0,0,0,0,0,a",
            "0.25,0,0,0,0,a",
            "0.5,2.5,0,0,0,a",
            "0.75,5,0,0,0,a",
            // the string has a comma: quoted, so the naive split here sees two fields
            "1,7.5,0,0,0,a",
            "1.25,10,10,10,1,\"b,c\"",
            "1.5,10,10,10,1,\"b,c\"",
        ]
    );
}

#[test]
fn refusals_name_what_is_not_supported() {
    let err = |fmu: &Path, args: &[&str]| {
        let (o, _, _) = simulate(fmu, args);
        assert!(!o.status.success(), "{} {args:?} succeeded", fmu.display());
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let lag = fmus().join("Lag.fmu");
    let e = err(&lag, &["--start-value", "speed=1"]);
    assert!(e.contains("no variable `speed`"), "{e}");
    let e = err(&lag, &["--start-value", "tau=fast"]);
    assert!(e.contains("`fast` is not a Float64 value"), "{e}");
    let e = err(&lag, &["--start-value", "x=1"]);
    assert!(e.contains("`x`") && e.contains("cannot be set"), "{e}");
    let e = err(
        &lag,
        &["--input", input_file("time,x\n0,1\n").to_str().unwrap()],
    );
    assert!(e.contains("column `x`") && e.contains("only inputs"), "{e}");
    let e = err(&lag, &["--step", "0.01", "--output-interval", "0.015"]);
    assert!(e.contains("multiple of the step"), "{e}");
    let e = err(&fmus().join("Counter.fmu"), &["--start-value", "start=1.5"]);
    assert!(e.contains("not a Int32 value"), "{e}");

    let me = edited("Lag.fmu", "LagME.fmu", |x| {
        x.replace("<CoSimulation", "<ModelExchange")
            .replace("</CoSimulation>", "</ModelExchange>")
    });
    let e = err(&me, &[]);
    assert!(e.contains("Model Exchange only"), "{e}");
    let v1 = edited("Lag.fmu", "Lag1.fmu", |x| {
        x.replace("fmiVersion=\"2.0\"", "fmiVersion=\"1.0\"")
    });
    let e = err(&v1, &[]);
    assert!(e.contains("FMI 1.0"), "{e}");
    let me3 = edited("Lag3.fmu", "Lag3ME.fmu", |x| {
        x.replace("<CoSimulation", "<ModelExchange")
            .replace("</CoSimulation>", "</ModelExchange>")
    });
    let e = err(&me3, &[]);
    assert!(e.contains("Model Exchange only"), "{e}");
    let clock = edited("Lag3.fmu", "Lag3Clock.fmu", |x| {
        x.replace(
            "</ModelVariables>",
            "<Clock name=\"tick\" valueReference=\"9\" causality=\"input\" intervalVariability=\"constant\"/></ModelVariables>",
        )
    });
    let e = err(&clock, &[]);
    assert!(e.contains("`tick` is a Clock"), "{e}");
    let ssp = tempfile::tempdir().unwrap().keep().join("x.ssp");
    std::fs::write(&ssp, b"").unwrap();
    let e = err(&ssp, &[]);
    assert!(e.contains("x.ssp") && e.contains("zip"), "{e}");
}

#[test]
fn info_reads_fmi3() {
    let o = Command::new(exe())
        .args(["info", "--load"])
        .arg(fmus().join("Lag3.fmu"))
        .output()
        .unwrap();
    ok(&o);
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.contains("FMI Version        3.0"), "{s}");
    assert!(s.contains("x32") && s.contains("Float32"), "{s}");
    assert!(s.contains("instantiated and freed one instance: OK"), "{s}");
}

/// An SSP of the test FMUs with a closed-form answer, written here: `src` (Feedthrough, FMI 2:
/// `real_in` = 1 and `bool_in` = true bound inline, `int_in` fed back from the counter), `count`
/// (Counter, FMI 2: `start` = 3 inline, `increment` = 2 from `resources/count.ssv`), `lag`
/// (Lag, FMI 2: u = src.real_out, tau = 0.25) and `lag3` (Lag3, FMI 3: u = lag.x, tau = 0.5 from
/// `resources/lag3.ssv`). `edit` changes the SSD text; `skip` leaves a file out.
fn test_ssp(name: &str, edit: impl Fn(String) -> String, skip: &str) -> PathBuf {
    let conn = |k: &str, ty: &str, kind: &str| {
        format!(r#"<ssd:Connector name="{k}" kind="{kind}"><ssc:{ty}/></ssd:Connector>"#)
    };
    let real = |name: &str, v: &str| {
        format!(r#"<ssv:Parameter name="{name}"><ssv:Real value="{v}"/></ssv:Parameter>"#)
    };
    let inline = |params: &str| {
        format!(
            r#"<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>{params}</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>"#
        )
    };
    let from_ssv = |file: &str| {
        format!(
            r#"<ssd:ParameterBindings><ssd:ParameterBinding type="application/x-ssp-parameter-set" source="resources/{file}"/></ssd:ParameterBindings>"#
        )
    };
    let ssd = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="small">
  <ssd:System name="small">
    <ssd:Elements>
      <ssd:Component name="src" type="application/x-fmu-sharedlibrary" source="resources/Feedthrough.fmu">
        <ssd:Connectors>{}{}{}{}</ssd:Connectors>
        {}
      </ssd:Component>
      <ssd:Component name="count" source="resources/Counter.fmu">
        <ssd:Connectors>{}{}</ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="c"><ssv:Parameters><ssv:Parameter name="start"><ssv:Integer value="3"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>
          <ssd:ParameterBinding source="resources/count.ssv"/>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="lag" source="resources/Lag.fmu">
        <ssd:Connectors>{}{}</ssd:Connectors>
        {}
      </ssd:Component>
      <ssd:Component name="lag3" source="resources/Lag3.fmu">
        <ssd:Connectors>{}{}{}</ssd:Connectors>
        {}
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="src" startConnector="real_out" endElement="lag" endConnector="u"/>
      <ssd:Connection startElement="src" startConnector="bool_out" endElement="count" endConnector="enabled"/>
      <ssd:Connection startElement="count" startConnector="n" endElement="src" endConnector="int_in"/>
      <ssd:Connection startElement="lag" startConnector="x" endElement="lag3" endConnector="u"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1"/>
</ssd:SystemStructureDescription>
"#,
        conn("int_in", "Integer", "input"),
        conn("real_out", "Real", "output"),
        conn("bool_out", "Boolean", "output"),
        conn("int_out", "Integer", "output"),
        inline(&format!(
            r#"{}<ssv:Parameter name="bool_in"><ssv:Boolean value="true"/></ssv:Parameter>"#,
            real("real_in", "1")
        )),
        conn("enabled", "Boolean", "input"),
        conn("n", "Integer", "output"),
        conn("u", "Real", "input"),
        conn("x", "Real", "output"),
        inline(&real("tau", "0.25")),
        conn("u", "Real", "input"),
        conn("x", "Real", "output"),
        conn("n", "UInt32", "output"),
        from_ssv("lag3.ssv"),
    );
    let ssv = |params: &str| {
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="set"><ssv:Parameters>{params}</ssv:Parameters></ssv:ParameterSet>"#
        )
    };
    let count_ssv =
        ssv(r#"<ssv:Parameter name="increment"><ssv:Integer value="2"/></ssv:Parameter>"#);
    let lag3_ssv = ssv(&real("tau", "0.5"));
    let ssd = edit(ssd);
    let files: Vec<(String, Vec<u8>)> = ["Feedthrough", "Counter", "Lag", "Lag3"]
        .iter()
        .map(|m| {
            (
                format!("resources/{m}.fmu"),
                std::fs::read(fmus().join(format!("{m}.fmu"))).unwrap(),
            )
        })
        .chain([
            ("SystemStructure.ssd".to_string(), ssd.into_bytes()),
            ("resources/count.ssv".to_string(), count_ssv.into_bytes()),
            ("resources/lag3.ssv".to_string(), lag3_ssv.into_bytes()),
        ])
        .filter(|(n, _)| n != skip)
        .collect();
    let out = tempfile::tempdir().unwrap().keep().join(name);
    let refs: Vec<(&str, &[u8])> = files
        .iter()
        .map(|(n, d)| (n.as_str(), d.as_slice()))
        .collect();
    write_zip(&out, &refs);
    out
}

#[test]
fn an_ssp_of_the_test_fmus_follows_its_closed_form_in_either_exchange() {
    let ssp = test_ssp("small.ssp", |s| s, "");
    let h = 0.01f64;
    for exchange in ["jacobi", "gauss-seidel"] {
        let (o, head, rows) = simulate(&ssp, &["--step", "0.01", "--exchange", exchange]);
        ok(&o);
        // the columns as fmpy's simulate_ssp names them: component.connector, in the SSD's order
        assert_eq!(
            head,
            [
                "time",
                "src.int_in",
                "src.real_out",
                "src.bool_out",
                "src.int_out",
                "count.enabled",
                "count.n",
                "lag.u",
                "lag.x",
                "lag3.u",
                "lag3.x",
                "lag3.n"
            ],
            "{exchange}"
        );
        // the DefaultExperiment's 1 s, a row at t = 0
        assert_eq!(rows.len(), 101, "{exchange}");
        let (a1, a2) = ((-h / 0.25).exp(), (-h / 0.5).exp());
        let (mut x, mut y) = (0.0f64, 0.0f64);
        for (k, r) in rows.iter().enumerate() {
            let t = k as f64 * h;
            let at = |c: &str| r[col(&head, c)].as_str();
            assert!((f(at("time")) - t).abs() < 1e-12, "{exchange}: time {r:?}");
            // the counter: 3, then +2 each step (enabled by the Feedthrough's held Boolean)
            let n = 3 + 2 * k as i64;
            assert_eq!(at("count.n"), n.to_string(), "{exchange} row {k}");
            assert_eq!(at("count.enabled"), "1");
            assert_eq!(at("src.int_in"), n.to_string(), "{exchange} row {k}");
            // the Feedthrough's int_out: the count it was fed for the step before (in either
            // order: src steps before count, so it reads the count at t); at t = 0 the count's
            // initial value, which the master took across the connection in Initialization
            // Mode (the Feedthrough declares its outputs' initial dependency on its inputs)
            let fed = 3 + 2 * (k as i64 - 1).max(0);
            assert_eq!(at("src.int_out"), fed.to_string(), "{exchange} row {k}");
            assert_eq!(at("lag3.n"), k.to_string());
            // the lag of a held 1: exact; the FMI 3 lag of the lag: its recurrence, on x at t
            // (Jacobi) or at t + h (Gauss-Seidel: lag steps before lag3)
            assert!(
                (f(at("lag.x")) - (1.0 - (-t / 0.25).exp())).abs() < 1e-12,
                "{exchange} row {k}: {r:?}"
            );
            assert!(
                (f(at("lag3.x")) - y).abs() < 1e-12,
                "{exchange} row {k}: lag3.x {} vs {y}",
                at("lag3.x")
            );
            assert_eq!(at("lag3.u"), at("lag.x"));
            let x_next = 1.0 + (x - 1.0) * a1;
            let u = if exchange == "jacobi" { x } else { x_next };
            y = u + (y - u) * a2;
            x = x_next;
        }
    }
}

#[test]
fn an_ssp_takes_output_interval_stop_time_and_component_start_values() {
    let ssp = test_ssp("small.ssp", |s| s, "");
    let (o, h, full) = simulate(&ssp, &["--step", "0.01", "--stop-time", "0.5"]);
    ok(&o);
    assert_eq!(full.len(), 51);
    let (o, h2, thin) = simulate(
        &ssp,
        &[
            "--step",
            "0.01",
            "--stop-time",
            "0.5",
            "--output-interval",
            "0.05",
        ],
    );
    ok(&o);
    assert_eq!(h, h2);
    let every5: Vec<_> = full.iter().step_by(5).cloned().collect();
    assert_eq!(thin, every5);
    // --start-value COMPONENT.NAME=VALUE wins over the SSD's binding (lag's tau 0.25)
    let (o, h, rows) = simulate(&ssp, &["--step", "0.01", "--start-value", "lag.tau=0.5"]);
    ok(&o);
    let x = col(&h, "lag.x");
    for (k, r) in rows.iter().enumerate() {
        let want = 1.0 - (-(k as f64) * 0.01 / 0.5).exp();
        assert!(
            (f(&r[x]) - want).abs() < 1e-12,
            "row {k}: {} vs {want}",
            r[x]
        );
    }
}

#[test]
fn a_connection_may_name_a_variable_its_component_does_not_declare() {
    // as libcosim's examples do: lag's input `u` is connected but not among its connectors
    let ssp = test_ssp(
        "undeclared.ssp",
        |s| {
            s.replacen(
                r#"<ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>"#,
                "",
                1,
            )
        },
        "",
    );
    let (o, head, rows) = simulate(&ssp, &["--step", "0.01"]);
    ok(&o);
    assert!(!head.iter().any(|h| h == "lag.u"), "{head:?}");
    let x = col(&head, "lag.x");
    for (k, r) in rows.iter().enumerate() {
        let want = 1.0 - (-(k as f64) * 0.01 / 0.25).exp();
        assert!((f(&r[x]) - want).abs() < 1e-12, "row {k}: {r:?}");
    }
}

#[test]
fn an_ssp_it_cannot_run_is_refused_by_name() {
    let refused = |name: &str,
                   edit: &dyn Fn(String) -> String,
                   skip: &str,
                   args: &[&str],
                   needle: &[&str]| {
        let ssp = test_ssp(name, edit, skip);
        let (o, _, _) = simulate(&ssp, args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{name}: ran");
        for n in needle {
            assert!(err.contains(n), "{name}: {err}");
        }
    };
    let same = |s: String| s;
    refused(
        "two-names.ssp",
        &|s| {
            s.replace(
                r#"<ssd:Component name="count""#,
                r#"<ssd:Component name="lag""#,
            )
        },
        "",
        &[],
        &["two components are named `lag`; each needs a name of its own"],
    );
    refused(
        "missing-source.ssp",
        &same,
        "resources/Lag3.fmu",
        &[],
        &[
            "component `lag3`",
            "resources/Lag3.fmu",
            "not a file in the package",
        ],
    );
    refused(
        "missing-ssv.ssp",
        &same,
        "resources/count.ssv",
        &[],
        &["resources/count.ssv", "not in the package"],
    );
    refused(
        "unknown-variable.ssp",
        &|s| {
            s.replace(
                r#"endElement="lag" endConnector="u"/>"#,
                r#"endElement="lag" endConnector="v"/>"#,
            )
        },
        "",
        &[],
        &["component `lag`", "the FMU Lag has no variable `v`"],
    );
    refused(
        "undeclared-variable.ssp",
        &|s| {
            s.replacen(
                r#"<ssd:Connector name="u" kind="input">"#,
                r#"<ssd:Connector name="w" kind="input">"#,
                1,
            )
            .replace(
                r#"endElement="lag" endConnector="u"/>"#,
                r#"endElement="lag" endConnector="w"/>"#,
            )
        },
        "",
        &[],
        &["component `lag`", "connector `w`", "has no variable `w`"],
    );
    refused(
        "type-mismatch.ssp",
        &|s| {
            s.replace(
                r#"startElement="src" startConnector="bool_out" endElement="count""#,
                r#"startElement="lag" startConnector="x" endElement="count""#,
            )
        },
        "",
        &[],
        &[
            "lag.x -> count.enabled",
            "type mismatch: Float64 -> Boolean",
        ],
    );
    refused(
        "declared-type.ssp",
        &|s| {
            s.replace(
                r#"<ssd:Connector name="n" kind="output"><ssc:Integer/>"#,
                r#"<ssd:Connector name="n" kind="output"><ssc:Real/>"#,
            )
        },
        "",
        &[],
        &[
            "component `count`",
            "connector `n` is declared Real",
            "Int32: type mismatch",
        ],
    );
    refused(
        "parameter-type.ssp",
        &|s| s.replace(r#"<ssv:Integer value="3"/>"#, r#"<ssv:Real value="3.5"/>"#),
        "",
        &[],
        &["parameter `start`", "`3.5` is not a Int32 value"],
    );
    refused(
        "transformation.ssp",
        &|s| {
            s.replace(r#"endElement="lag3" endConnector="u"/>"#, r#"endElement="lag3" endConnector="u"><ssc:LinearTransformation factor="2" offset="0"/></ssd:Connection>"#)
        },
        "",
        &[],
        &[
            "LinearTransformation on connection lag.x -> lag3.u",
            "not supported",
        ],
    );
    refused(
        "units.ssp",
        &|s| {
            s.replace(r#"<ssd:Connector name="x" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters><ssv:Parameter name="tau">"#, r#"<ssd:Connector name="x" kind="output"><ssc:Real unit="m"/></ssd:Connector></ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters><ssv:Parameter name="tau">"#).replacen(r#"<ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector><ssd:Connector name="x" kind="output"><ssc:Real/></ssd:Connector><ssd:Connector name="n""#, r#"<ssd:Connector name="u" kind="input"><ssc:Real unit="mm"/></ssd:Connector><ssd:Connector name="x" kind="output"><ssc:Real/></ssd:Connector><ssd:Connector name="n""#, 1)
        },
        "",
        &[],
        &["unit conversion from `m` to `mm`"],
    );
    refused(
        "nested.ssp",
        &|s| {
            s.replace(
                "<ssd:Elements>",
                r#"<ssd:Elements><ssd:System name="inner"/>"#,
            )
        },
        "",
        &[],
        &["nested ssd:System `inner`", "not supported"],
    );
    refused(
        "start-value.ssp",
        &same,
        "",
        &["--start-value", "nobody.tau=1"],
        &["no component of the SSP is named by `nobody.tau`"],
    );
    refused(
        "start-value2.ssp",
        &same,
        "",
        &["--start-value", "lag.nothing=1"],
        &["has no variable `nothing`"],
    );
    refused(
        "input.ssp",
        &same,
        "",
        &["--input", "in.csv"],
        &["--input applies to an FMU"],
    );
    // --exchange means nothing for one FMU
    let (o, _, _) = simulate(&fmus().join("Lag.fmu"), &["--exchange", "jacobi"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--exchange applies to an SSP"));
}

/// Issue 41's rows for `levelsim simulate FILE.fmu`: `--output` a folder or the model itself
/// is refused (the model untouched); a stop time or step beyond the bounds is refused naming
/// them (no panic, no hang); a name with a comma is a quoted CSV field (RFC 4180); the CSV
/// lands where asked whatever the working folder is.
#[test]
fn simulate_refuses_what_it_cannot_write_and_bounds_its_steps() {
    let d = tempfile::tempdir().unwrap();
    let lag = d.path().join("Lag.fmu");
    std::fs::copy(fmus().join("Lag.fmu"), &lag).unwrap();
    let before = std::fs::read(&lag).unwrap();
    let run = |args: &[&str]| {
        let o = Command::new(exe())
            .current_dir(d.path())
            .arg("simulate")
            .arg(&lag)
            .args(args)
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (code, err) = run(&["--output", d.path().to_str().unwrap()]);
    assert!(
        code == Some(1) && err.contains("a folder; give the CSV file's path"),
        "{err}"
    );
    let (code, err) = run(&["--output", "Lag.fmu"]);
    assert!(
        code == Some(1) && err.contains("that is the model"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(&lag).unwrap(),
        before,
        "the model was overwritten"
    );
    for (args, want) in [
        (
            &["--step", "1e-300"][..],
            "in steps of 1e-300 s is 2.000e300 steps: at most 2e9",
        ),
        (&["--stop-time", "1e300"][..], "stop time 1e300 s"),
        (
            &["--stop-time", "1e6", "--step", "0.01"][..],
            "CSV rows: at most 5e7",
        ),
    ] {
        let (code, err) = run(args);
        assert!(code == Some(1) && err.contains(want), "{args:?}: {err}");
    }
    // a name with a comma: one quoted field, the rows as wide as the header
    let comma = edited("Lag.fmu", "Comma.fmu", |s| {
        s.replace("name=\"x\"", "name=\"x,1\"")
    });
    let out = d.path().join("comma.csv");
    let o = Command::new(exe())
        .arg("simulate")
        .arg(&comma)
        .args(["--output", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    let header = text.lines().next().unwrap();
    assert!(header.contains("\"x,1\""), "{header}");
}

/// A component whose output is not finite stops an SSP's run as a fault: exit 1 naming
/// `non_finite_output`, the rows so far written (before, the same run exited 0).
#[test]
fn a_non_finite_component_output_fails_the_ssp_run_and_keeps_its_rows() {
    // lag follows src's real_in, -1.7e308; lag3 starts at +1.7e308 and follows lag: its
    // x - u overflows, and its output is not finite within a step
    let ssp = test_ssp(
        "nan.ssp",
        |s| {
            s.replace(
                r#"name="real_in"><ssv:Real value="1"/>"#,
                r#"name="real_in"><ssv:Real value="-1.7e308"/>"#,
            )
        },
        "",
    );
    let (o, header, rows) = simulate(&ssp, &["--start-value", "lag3.x0=1.7e308"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("non_finite_output"), "{err}");
    assert!(!header.is_empty() && !rows.is_empty(), "{err}");
}

#[test]
fn an_int64_beyond_2_pow_53_crosses_the_pipe_and_the_ssp_connections_exactly() {
    // Relay64 (tests/fmus/lag3-c/relay64.c): y = u + k after step k, yy = uu
    let d = tempfile::tempdir().unwrap();
    let so = std::fs::read(lag3_c::RELAY64_LIBRARY).unwrap();
    let fmu = d.path().join("Relay64.fmu");
    write_zip(
        &fmu,
        &[
            (
                "modelDescription.xml",
                lag3_c::RELAY64_MODEL_DESCRIPTION.as_bytes(),
            ),
            ("binaries/x86_64-linux/Relay64.so", &so),
        ],
    );
    // 2^53 + 1 (an f64 holds 2^53), and the largest UInt64
    let (big, top) = ("9007199254740993", "18446744073709551615");
    let (o, header, rows) = simulate(
        &fmu,
        &[
            "--start-value",
            &format!("u={big}"),
            "--start-value",
            &format!("uu={top}"),
        ],
    );
    ok(&o);
    let b: i128 = big.parse().unwrap();
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(
            r[col(&header, "y")],
            (b + k as i128).to_string(),
            "alone, row {k}"
        );
        assert_eq!(r[col(&header, "yy")], top);
    }
    // a -> b -> c through the SSP's connections, in either exchange
    let comp = |n: &str| {
        format!(
            r#"<ssd:Component name="{n}" source="resources/Relay64.fmu"><ssd:Connectors><ssd:Connector name="u" kind="input"><ssc:Int64/></ssd:Connector><ssd:Connector name="y" kind="output"><ssc:Int64/></ssd:Connector><ssd:Connector name="uu" kind="input"><ssc:UInt64/></ssd:Connector><ssd:Connector name="yy" kind="output"><ssc:UInt64/></ssd:Connector></ssd:Connectors></ssd:Component>"#
        )
    };
    let link = |a: &str, x: &str, b: &str, u: &str| {
        format!(
            r#"<ssd:Connection startElement="{a}" startConnector="{x}" endElement="{b}" endConnector="{u}"/>"#
        )
    };
    let ssd = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="chain">
  <ssd:System name="chain"><ssd:Elements>{}{}{}</ssd:Elements><ssd:Connections>{}{}{}{}</ssd:Connections></ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="0.5"/>
</ssd:SystemStructureDescription>
"#,
        comp("a"),
        comp("b"),
        comp("c"),
        link("a", "y", "b", "u"),
        link("b", "y", "c", "u"),
        link("a", "yy", "b", "uu"),
        link("b", "yy", "c", "uu"),
    );
    let ssp = d.path().join("chain.ssp");
    let bytes = std::fs::read(&fmu).unwrap();
    write_zip(
        &ssp,
        &[
            ("SystemStructure.ssd", ssd.as_bytes()),
            ("resources/Relay64.fmu", &bytes),
        ],
    );
    for (exchange, isolation) in [
        ("jacobi", None),
        ("gauss-seidel", None),
        ("jacobi", Some("--no-isolate")),
    ] {
        let mut args = vec!["--exchange", exchange, "--step", "0.1", "--start-value"];
        let (u, uu) = (format!("a.u={big}"), format!("a.uu={top}"));
        args.extend([u.as_str(), "--start-value", uu.as_str()]);
        args.extend(isolation);
        let (o, header, rows) = simulate(&ssp, &args);
        ok(&o);
        // the chain's outputs row by row: Gauss-Seidel (a, b, c in order) passes each new value
        // on within the step, Jacobi the values from before it
        let (mut ay, mut by, mut cy) = (b, b, b);
        assert_eq!(rows.len(), 6, "{exchange}");
        for (k, r) in rows.iter().enumerate() {
            if k > 0 {
                let k = k as i128;
                if exchange == "gauss-seidel" {
                    ay = b + k;
                    by = ay + k;
                    cy = by + k;
                } else {
                    (ay, by, cy) = (b + k, ay + k, by + k);
                }
            }
            for (c, want) in [("a.y", ay), ("b.y", by), ("c.y", cy)] {
                assert_eq!(
                    r[col(&header, c)],
                    want.to_string(),
                    "{exchange} {isolation:?}: {c} in row {k}"
                );
            }
            assert_eq!(r[col(&header, "c.yy")], top, "{exchange} {isolation:?}");
        }
    }
}
