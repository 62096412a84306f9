//! A controller FMU of one's own in `levelsim run` (`controller.fmu`, `controller.map`,
//! docs/controller.md): an FMU with other names runs through the map, bit for bit as ours
//! isolated; without the map it is refused with every missing required signal listed beside
//! the FMU's own variables; the controller that ran is named in the summary and metrics.json; an
//! `.fmu` in `--fmu-dir` that nothing took is named in a warning.

mod common;
use common::exe;
use std::path::Path;
use std::process::Command;

/// levelsim's own PayloadLeveler (its library) described under other names, as another
/// tool's controller would be: `roll`, `pitch`, `z` (the piston length), `F` (the force), in
/// `dir/MyLeveler.fmu`.
fn renamed_leveler(dir: &Path) -> std::path::PathBuf {
    renamed_leveler_with(dir, &[])
}

/// [`renamed_leveler`] with `more` renamed too (levelsim's name, the FMU's).
fn renamed_leveler_with(dir: &Path, more: &[(&str, &str)]) -> std::path::PathBuf {
    let mut md = fmu::describe::<payload_leveler::PayloadLeveler>(&()).unwrap();
    md.model_name = "MyLeveler".into();
    for v in &mut md.model_variables.variables {
        let new = match v.name.as_str() {
            "payload_roll" => "roll",
            "payload_pitch" => "pitch",
            "piston_length" => "z",
            "piston_force" => "F",
            n => match more.iter().find(|m| m.0 == n) {
                Some(m) => m.1,
                None => continue,
            },
        };
        v.name = new.into();
    }
    let lib = levelsim::export::find_library("PayloadLeveler", None)
        .expect("build the workspace first (cargo build --release --workspace)");
    let p = levelsim::export::write_fmu(dir, &md, &lib, &[], &[]).unwrap();
    let to = dir.join("MyLeveler.fmu");
    std::fs::rename(p, &to).unwrap();
    to
}

fn run(args: &[&str], out: &Path) -> (bool, String, Option<serde_json::Value>) {
    let o = Command::new(exe())
        .args(["run", "tilt-5-0", "--no-plots", "--set", "duration=7"])
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    let m = std::fs::read_to_string(out.join("metrics.json"))
        .ok()
        .map(|t| serde_json::from_str(&t).unwrap());
    (o.status.success(), text, m)
}

const MAP: [&str; 8] = [
    "--set",
    "controller.map.payload_roll=\"roll\"",
    "--set",
    "controller.map.payload_pitch=\"pitch\"",
    "--set",
    "controller.map.piston_length=\"z\"",
    "--set",
    "controller.map.piston_force=\"F\"",
];

#[test]
fn a_controller_with_its_own_names_runs_through_the_map_as_ours() {
    let d = tempfile::tempdir().unwrap();
    let fmu = renamed_leveler(d.path());
    let fmu_set = format!("controller.fmu=\"{}\"", fmu.display());
    // ours, isolated: the reference
    let (ok, text, m) = run(
        &["--controller", "fmu", "--isolate"],
        &d.path().join("ours"),
    );
    assert!(ok, "{text}");
    let m = m.unwrap();
    assert_eq!(
        m["controller"], "PayloadLeveler.fmu exported by levelsim, FMI 2.0, per robot, isolated",
        "{m}"
    );
    // the renamed one through the map: the same bytes, named as what ran
    let mut args = vec!["--set", fmu_set.as_str()];
    args.extend(MAP);
    let (ok, text, m) = run(&args, &d.path().join("mine"));
    assert!(ok, "{text}");
    let c = m.unwrap()["controller"].as_str().unwrap().to_string();
    assert!(
        c.contains("MyLeveler.fmu") && c.contains("FMI 2.0") && c.contains("per robot, isolated"),
        "{c}"
    );
    assert!(text.contains(&format!("controller: {c}")), "{text}");
    let csv = |n: &str| std::fs::read(d.path().join(n).join("run.csv")).unwrap();
    assert!(csv("ours").len() > 1000);
    assert!(
        csv("ours") == csv("mine"),
        "run.csv differs through the map"
    );
    // the map with a unit the FMU does not want changes the run (the conversion is applied):
    // the controller then reads the tilt in degrees where it computes in radians
    let mut args = vec!["--set", fmu_set.as_str()];
    args.extend(MAP);
    args.extend([
        "--set",
        "controller.map.payload_roll={ name = \"roll\", unit = \"deg\" }",
    ]);
    let (_, text, _) = run(&args, &d.path().join("deg"));
    let deg = std::fs::read(d.path().join("deg").join("run.csv")).unwrap_or_default();
    assert!(
        deg != csv("ours"),
        "a converted input changed nothing: {text}"
    );
}

#[test]
fn a_controller_without_the_contracts_names_is_refused_with_every_one_listed() {
    let d = tempfile::tempdir().unwrap();
    let fmu = renamed_leveler(d.path());
    let fmu_set = format!("controller.fmu=\"{}\"", fmu.display());
    let (ok, text, _) = run(&["--set", &fmu_set], &d.path().join("out"));
    assert!(!ok);
    for needle in [
        "MyLeveler.fmu (FMI 2.0): PayloadLeveler does not meet levelsim's controller contract",
        "required input `payload_roll`, Real [rad]: no such variable",
        "required input `payload_pitch`, Real [rad]: no such variable",
        "required output `piston_force`, Real [N]: no such variable",
        "its inputs: roll (Real), pitch (Real), z (Real)",
        "its outputs: F (Real)",
        "controller.map",
    ] {
        assert!(text.contains(needle), "missing `{needle}` in:\n{text}");
    }
    // a mistyped mapping and a parameter that names nothing, in the same refusal
    let (ok, text, _) = run(
        &[
            "--set",
            &fmu_set,
            "--set",
            "controller.map.payload_roll=\"kp\"",
            "--set",
            "controller.parameters.gain_x=2",
        ],
        &d.path().join("out2"),
    );
    assert!(!ok);
    assert!(
        text.contains(
            "required input `payload_roll` (mapped to `kp`), Real [rad]: `kp` is a parameter Real"
        ) && text.contains("controller.parameters.gain_x: no such variable")
            && text.contains("required input `payload_pitch`"),
        "{text}"
    );
    // a map key that is not a signal
    let (ok, text, _) = run(
        &["--set", &fmu_set, "--set", "controller.map.roll=\"roll\""],
        &d.path().join("out3"),
    );
    assert!(
        !ok && text.contains("controller.map.roll: not one of levelsim's controller signals"),
        "{text}"
    );
}

#[test]
fn an_unused_fmu_in_the_folder_is_named_and_the_controller_that_ran_with_it() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("fmus");
    std::fs::create_dir_all(&dir).unwrap();
    renamed_leveler(&dir);
    let (ok, text, m) = run(&["--fmu-dir", dir.to_str().unwrap()], &d.path().join("out"));
    assert!(ok, "{text}");
    assert!(
        text.contains("levelsim: warning: tilt-5-0: MyLeveler.fmu in --fmu-dir")
            && text.contains("not used")
            && text.contains("controller.fmu"),
        "{text}"
    );
    let c = m.unwrap()["controller"].as_str().unwrap().to_string();
    assert!(
        c.starts_with("PayloadLeveler.fmu exported by levelsim"),
        "{c}"
    );
}

/// A controller without the optional outputs runs on their fallbacks: no `piston_target` is
/// the measured length the controller was given (a finite value: the run does not stop
/// `non_finite_output`), no
/// `leveling_active` is start-up done at once (the team still waits for a level payload).
#[test]
fn a_controller_without_the_optional_outputs_runs_on_their_fallbacks() {
    let d = tempfile::tempdir().unwrap();
    let fmu = renamed_leveler_with(
        d.path(),
        &[
            ("piston_target", "internal_target"),
            ("leveling_active", "internal_active"),
        ],
    );
    let fmu_set = format!("controller.fmu=\"{}\"", fmu.display());
    let mut args = vec!["--set", fmu_set.as_str()];
    args.extend(MAP);
    let (ok, text, m) = run(&args, &d.path().join("out"));
    assert!(ok, "{text}");
    assert!(
        text.contains("has no leveling_active output: the team takes start-up as done at once"),
        "{text}"
    );
    assert_eq!(m.unwrap()["startup_s"], 0.002);
    let csv = std::fs::read_to_string(d.path().join("out").join("run.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    // the length the controller was given for the step: the row before's
    let (t, l) = (col("r1_target"), col("r1_length"));
    let rows: Vec<Vec<&str>> = lines.map(|x| x.split(',').collect()).collect();
    assert!(rows.len() > 1000);
    for w in rows.windows(2) {
        assert_eq!(w[1][t], w[0][l], "{:?}", w[1]);
    }
}
