//! The importer refuses bad FMUs with an error naming the file and the problem, and writes
//! nothing outside its temporary folder.

use fmi2_import::{Fmu, ImportError, unpack_with_limit};
use std::io::Write;
use std::path::{Path, PathBuf};

fn leveler() -> PathBuf {
    static P: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    P.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("levelsim-imp-{}", std::process::id()));
        levelsim::export::export_payload_leveler(&dir, None)
            .expect("export (build the workspace first)")
    })
    .clone()
}

/// Entries of the real FMU, optionally changed.
fn entries(src: &Path) -> Vec<(String, Vec<u8>)> {
    let mut z = zip::ZipArchive::new(std::fs::File::open(src).unwrap()).unwrap();
    (0..z.len())
        .map(|i| {
            let mut e = z.by_index(i).unwrap();
            let mut b = Vec::new();
            std::io::copy(&mut e, &mut b).unwrap();
            (e.name().unwrap().to_string(), b)
        })
        .collect()
}

fn write_zip(path: &Path, entries: &[(String, Vec<u8>)]) {
    let mut z = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    for (n, b) in entries {
        z.start_file(n.as_str(), zip::write::SimpleFileOptions::default())
            .unwrap();
        z.write_all(b).unwrap();
    }
    z.finish().unwrap();
}

fn variant(name: &str, f: impl FnOnce(&mut Vec<(String, Vec<u8>)>)) -> PathBuf {
    let mut e = entries(&leveler());
    f(&mut e);
    let p = std::env::temp_dir().join(format!("levelsim-imp-{}-{name}.fmu", std::process::id()));
    write_zip(&p, &e);
    p
}

fn xml_edit(e: &mut [(String, Vec<u8>)], from: &str, to: &str) {
    let x = e
        .iter_mut()
        .find(|(n, _)| n == "modelDescription.xml")
        .unwrap();
    let s = String::from_utf8(x.1.clone()).unwrap();
    assert!(s.contains(from), "{from}");
    x.1 = s.replacen(from, to, 1).into_bytes();
}

fn err(p: &Path) -> (ImportError, String) {
    let e = Fmu::open(p).err().expect("must be refused");
    let m = e.to_string();
    (e, m)
}

#[test]
fn empty_and_truncated_archives() {
    let p = std::env::temp_dir().join(format!("levelsim-imp-{}-empty.fmu", std::process::id()));
    std::fs::write(&p, b"").unwrap();
    let (e, m) = err(&p);
    assert!(
        matches!(e, ImportError::BadZip { .. }) && m.contains("empty.fmu"),
        "{m}"
    );
    let bytes = std::fs::read(leveler()).unwrap();
    let t = std::env::temp_dir().join(format!("levelsim-imp-{}-trunc.fmu", std::process::id()));
    std::fs::write(&t, &bytes[..bytes.len() / 2]).unwrap();
    let (e, m) = err(&t);
    assert!(
        matches!(e, ImportError::BadZip { .. }) && m.contains("trunc.fmu"),
        "{m}"
    );
}

#[test]
fn missing_or_broken_description() {
    let p = variant("noxml", |e| e.retain(|(n, _)| n != "modelDescription.xml"));
    let (e, m) = err(&p);
    assert!(
        matches!(e, ImportError::MissingDescription { .. }) && m.contains("noxml.fmu"),
        "{m}"
    );
    let p = variant("broken", |e| {
        xml_edit(e, "<ModelVariables>", "<ModelVariables><oops")
    });
    let (e, m) = err(&p);
    assert!(
        matches!(e, ImportError::Description { .. }) && m.contains("broken.fmu"),
        "{m}"
    );
}

#[test]
fn wrong_version_and_model_exchange_only() {
    let p = variant("fmi3", |e| {
        xml_edit(e, r#"fmiVersion="2.0""#, r#"fmiVersion="3.0""#)
    });
    let (e, m) = err(&p);
    assert!(
        matches!(e, ImportError::WrongVersion { .. }) && m.contains("3.0"),
        "{m}"
    );
    let p = variant("me", |e| xml_edit(e, "<CoSimulation", "<ModelExchange"));
    let (e, m) = err(&p);
    assert!(
        matches!(
            e,
            ImportError::NotCoSimulation {
                model_exchange: true,
                ..
            }
        ),
        "{m}"
    );
    assert!(m.contains("Model Exchange only"), "{m}");
}

#[test]
fn missing_binary_symbol_and_wrong_guid() {
    let p = variant("nobin", |e| e.retain(|(n, _)| !n.starts_with("binaries/")));
    let (e, m) = err(&p);
    assert!(
        matches!(e, ImportError::MissingBinary { .. })
            && m.contains("binaries/linux64/PayloadLeveler.so"),
        "{m}"
    );
    // a real shared library that is not an FMU
    let libc = [
        "/lib/x86_64-linux-gnu/libm.so.6",
        "/usr/lib/x86_64-linux-gnu/libm.so.6",
    ]
    .into_iter()
    .find(|p| Path::new(p).exists())
    .unwrap();
    let p = variant("nosym", |e| {
        let so = e.iter_mut().find(|(n, _)| n.ends_with(".so")).unwrap();
        so.1 = std::fs::read(libc).unwrap();
    });
    let (e, m) = err(&p);
    assert!(
        matches!(e, ImportError::MissingSymbol { .. }) && m.contains("fmi2"),
        "{m}"
    );
    let p = variant("guid", |e| xml_edit(e, r#"guid="{"#, r#"guid="{0"#));
    let fmu = Fmu::open(&p).unwrap();
    let e = fmu
        .instantiate("x", false, false)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("GUID"), "{e}");
}

#[test]
fn entries_that_escape_or_are_too_big_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let outside = d.path().join("evil.txt");
    let p = d.path().join("slip.fmu");
    write_zip(
        &p,
        &[
            ("modelDescription.xml".into(), b"x".to_vec()),
            ("../evil.txt".into(), b"pwned".to_vec()),
        ],
    );
    let unpack_dir = d.path().join("u");
    std::fs::create_dir(&unpack_dir).unwrap();
    let e = unpack_with_limit(&p, &unpack_dir, 1 << 20)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("../evil.txt") && e.contains("leaves the unpack folder"),
        "{e}"
    );
    assert!(!outside.exists(), "wrote outside the unpack folder");
    let p = d.path().join("abs.fmu");
    write_zip(&p, &[("/tmp/levelsim-abs-evil".into(), b"pwned".to_vec())]);
    assert!(unpack_with_limit(&p, &unpack_dir, 1 << 20).is_err());
    assert!(!Path::new("/tmp/levelsim-abs-evil").exists());
    let p = d.path().join("big.fmu");
    write_zip(&p, &[("modelDescription.xml".into(), vec![b' '; 4096])]);
    let e = unpack_with_limit(&p, &unpack_dir, 1000)
        .unwrap_err()
        .to_string();
    assert!(e.contains("exceeds 1000 bytes"), "{e}");
}

#[test]
fn cli_info_exits_non_zero_naming_the_file() {
    let exe = std::env::current_exe().unwrap();
    let bin = exe.parent().unwrap().parent().unwrap().join("levelsim");
    let p = variant("cli-fmi3", |e| {
        xml_edit(e, r#"fmiVersion="2.0""#, r#"fmiVersion="3.0""#)
    });
    let out = std::process::Command::new(&bin)
        .args(["info", "--load"])
        .arg(&p)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cli-fmi3.fmu") && err.contains("fmiVersion"),
        "{err}"
    );
    let ok = std::process::Command::new(&bin)
        .args(["info", "--load"])
        .arg(leveler())
        .output()
        .unwrap();
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    assert!(String::from_utf8_lossy(&ok.stdout).contains("instantiated and freed"));
}

#[test]
fn two_copies_of_one_fmu_and_two_fmus_stay_independent() {
    let d = tempfile::tempdir().unwrap();
    let a = d.path().join("a.fmu");
    let b = d.path().join("b.fmu");
    std::fs::copy(leveler(), &a).unwrap();
    std::fs::copy(leveler(), &b).unwrap();
    let fa = Fmu::open(&a).unwrap();
    let fb = Fmu::open(&b).unwrap();
    let mut ia = fa.instantiate("a", false, false).unwrap();
    let mut ib = fb.instantiate("b", false, false).unwrap();
    for (i, x) in [(&mut ia, 0.5), (&mut ib, -0.5)] {
        i.setup_experiment(0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.set_real(
            &[fa.vr("robot_x", modeldescription::VarType::Real).unwrap()],
            &[x],
        )
        .unwrap();
        i.set_integer(
            &[fa.vr("mode", modeldescription::VarType::Integer).unwrap()],
            &[1],
        )
        .unwrap();
        i.exit_initialization_mode().unwrap();
    }
    let vin = [
        fa.vr("payload_pitch", modeldescription::VarType::Real)
            .unwrap(),
        fa.vr("piston_length", modeldescription::VarType::Real)
            .unwrap(),
    ];
    let vt = [fa
        .vr("piston_target", modeldescription::VarType::Real)
        .unwrap()];
    let (mut ta, mut tb) = ([0.0], [0.0]);
    for k in 0..50 {
        let t = k as f64 * 0.001;
        ia.set_real(&vin, &[0.02, 0.125]).unwrap();
        ib.set_real(&vin, &[0.02, 0.125]).unwrap();
        ia.do_step(t, 0.001).unwrap();
        ib.do_step(t, 0.001).unwrap();
    }
    ia.get_real(&vt, &mut ta).unwrap();
    ib.get_real(&vt, &mut tb).unwrap();
    assert!(
        (ta[0] - (0.125 + 0.01)).abs() < 1e-12 && (tb[0] - (0.125 - 0.01)).abs() < 1e-12,
        "{ta:?} {tb:?}"
    );
    // and a second, different FMU in the same process
    let plant_dir = d.path().join("plant");
    let sc = levelsim::scenario::Scenario::load("tilt-0-0").unwrap();
    let pf = Fmu::open(&levelsim::export::export_transport_plant(&plant_dir, &sc, None).unwrap())
        .unwrap();
    let mut pi = pf.instantiate("plant", false, false).unwrap();
    pi.setup_experiment(0.0, None).unwrap();
    pi.enter_initialization_mode().unwrap();
    // the String parameter: served from the instance's own buffer, settable before init
    let sv = pf
        .vr("scenario", modeldescription::VarType::String)
        .unwrap();
    assert_eq!(pi.get_string(&[sv]).unwrap(), vec![String::new()]);
    pi.set_string(&[sv], &["tilt-0-0"]).unwrap();
    assert_eq!(pi.get_string(&[sv]).unwrap(), vec!["tilt-0-0".to_string()]);
    pi.exit_initialization_mode().unwrap();
    let e = pi.set_string(&[sv], &["rough"]).unwrap_err().to_string();
    assert!(e.contains("fixed parameter"), "{e}");
    assert!(pi.do_step(0.0, 0.01).unwrap());
    // a step that is not a multiple of the physics step is discarded with a reason
    assert!(!pi.do_step(0.01, 0.0015).unwrap());
    ia.do_step(0.05, 0.001).unwrap();
}
