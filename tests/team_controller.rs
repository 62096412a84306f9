//! One controller FMU for the whole team (`controller.topology = "team"`, docs/controller.md):
//! TeamPlane (tests/fmus/lag3-c/teamplane.c, a centralised plane law in C, FMI 3.0, its own
//! names and millimetres) drives the heightmap route with three robots and a pentagon of five
//! through `controller.map`'s name templates (`F{i}`), isolated, with the run's metrics, plots
//! and replay; a map that does not fit the topology, or an FMU that lacks a robot's signals, is
//! refused with every problem listed.

mod common;
use common::exe;
use std::path::{Path, PathBuf};
use std::process::Command;

/// TeamPlane.fmu in `dir`.
fn team_fmu(dir: &Path) -> PathBuf {
    let path = dir.join("TeamPlane.fmu");
    let so = std::fs::read(lag3_c::TEAMPLANE_LIBRARY).unwrap();
    let md = lag3_c::teamplane_model_description();
    common::write_zip(
        &path,
        &[
            ("modelDescription.xml", md.as_bytes()),
            ("binaries/x86_64-linux/TeamPlane.so", &so),
        ],
    );
    path
}

/// levelsim's names to TeamPlane's: the shared signals by name, each robot's by a template.
const MAP: &str = r#"
[controller]
fmu = "TeamPlane.fmu"
topology = "team"

[controller.map]
robots = "n"
payload_roll = "roll"
payload_pitch = "pitch"
piston_length = { name = "z{i}", unit = "mm" }
piston_velocity = { name = "zdot{i}", unit = "mm" }
piston_load = "load{i}"
piston_force = "F{i}"
piston_target = { name = "zref{i}", unit = "mm" }
saturated = "sat{i}"
leveling_active = "ready"
robot_x = "px{i}"
robot_y = "py{i}"
load_share = "share{i}"
force_bias = "bias{i}"
force_max = "fmax"
leveling_gain = "gain"
mean_length = "mean"
update_period = "period"
startup_rate = "ramp"
load_gain = "kload"
max_tilt_error = "max_err"
"#;

/// A scenario file in `dir` (with TeamPlane.fmu beside it): `head` then `controller`.
fn scenario(dir: &Path, head: &str, controller: &str) -> PathBuf {
    team_fmu(dir);
    let p = dir.join("team.toml");
    std::fs::write(&p, format!("{head}\n{controller}")).unwrap();
    p
}

fn run(file: &Path, out: &Path, more: &[&str]) -> (bool, String) {
    let o = Command::new(exe())
        .arg("run")
        .arg(file)
        .args(more)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    (o.status.success(), text)
}

/// The run in `out` completed the route with the team controller named, its files written;
/// returns metrics.json.
fn completed(out: &Path, text: &str, robots: usize) -> serde_json::Value {
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["status"], "ok", "{text}");
    assert_eq!(m["route_completed"], true, "{text}");
    let ctrl = m["controller"].as_str().unwrap();
    assert!(
        ctrl.starts_with("TeamPlane from ")
            && ctrl.contains("FMI 3.0")
            && ctrl.contains(&format!("one for the team of {robots}"))
            && ctrl.ends_with("isolated"),
        "{ctrl}"
    );
    assert!(
        text.contains(ctrl),
        "the summary names the controller: {text}"
    );
    for f in ["run.csv", "replay.html", "robot_tilt.png", "path.png"] {
        assert!(out.join(f).is_file(), "{f} missing: {text}");
    }
    m
}

#[test]
fn a_team_controller_fmu_drives_three_robots_over_the_heightmap() {
    let d = tempfile::tempdir().unwrap();
    let file = scenario(
        d.path(),
        "name = \"team-heightmap\"\nextends = \"heightmap\"",
        MAP,
    );
    let out = d.path().join("out");
    let (ok, text) = run(&file, &out, &["--replay"]);
    assert!(ok, "{text}");
    let m = completed(&out, &text, 3);
    // measured: max 0.016 deg after start-up, driving p95 0.013 (feedback alone: TeamPlane
    // takes no preview)
    let tilt = m["tilt_max_deg"].as_f64().unwrap();
    assert!(tilt < 0.05, "tilt after start-up {tilt} deg: {text}");
    // the team's one FMU set every robot's piston: run.csv has each robot's own target, in
    // metres, which its piston tracks (and the robots' differ: the ground under them does)
    let csv = std::fs::read_to_string(out.join("run.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: String| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no {name} in {header:?}"))
    };
    let mut targets = Vec::new();
    for line in csv.lines().skip(1).step_by(500).skip(20) {
        let row: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        for i in 1..=3 {
            let (target, length) = (
                row[col(format!("r{i}_target"))],
                row[col(format!("r{i}_length"))],
            );
            assert!(
                (0.02..0.23).contains(&target) && (target - length).abs() < 0.005,
                "robot {i}: target {target} m, length {length} m"
            );
            targets.push(target);
        }
    }
    assert!(
        targets
            .chunks(3)
            .any(|t| (t[0] - t[1]).abs() > 0.005 || (t[1] - t[2]).abs() > 0.005),
        "every robot's target the same: {targets:?}"
    );
}

#[test]
fn a_team_controller_fmu_drives_five_robots_carrying_their_shares() {
    let d = tempfile::tempdir().unwrap();
    // a regular pentagon of 0.8 m radius under a 1.8 m payload, along the heightmap route
    let robots: Vec<String> = (0..5)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 5.0;
            format!("[{:.4}, {:.4}]", 0.8 * a.cos(), 0.8 * a.sin())
        })
        .collect();
    let head = format!(
        "name = \"team-pentagon\"\nextends = \"heightmap\"\nrobots = [{}]\n\n[payload]\nsize = [1.8, 1.8, 0.02]\n",
        robots.join(", ")
    );
    let file = scenario(d.path(), &head, MAP);
    let out = d.path().join("out");
    let (ok, text) = run(&file, &out, &["--replay"]);
    assert!(ok, "{text}");
    let m = completed(&out, &text, 5);
    // measured: max 0.012 deg after start-up; load vs share error p95 6.2 %
    let tilt = m["tilt_max_deg"].as_f64().unwrap();
    assert!(tilt < 0.05, "tilt after start-up {tilt} deg: {text}");
    // the load term ran in the FMU: each piston near its share once leveled (without it a
    // five-legged team rocks between support triangles: tens of per cent)
    let p95 = m["load_share_error_p95"].as_f64().unwrap();
    assert!(p95 < 0.15, "load error p95 {p95}: {text}");
}

#[test]
fn a_team_map_that_does_not_fit_or_a_missing_robot_signal_is_refused_whole() {
    let d = tempfile::tempdir().unwrap();
    // every robot writing one variable, a shared signal numbered, and no force for robots
    // beyond TeamPlane's eight is not testable here; a force template that names nothing
    let bad = MAP
        .replace(
            "piston_length = { name = \"z{i}\", unit = \"mm\" }",
            "piston_length = { name = \"z\", unit = \"mm\" }",
        )
        .replace("payload_roll = \"roll\"", "payload_roll = \"roll{i}\"")
        .replace("piston_force = \"F{i}\"", "piston_force = \"force{i}\"");
    let file = scenario(
        d.path(),
        "name = \"team-bad\"\nextends = \"heightmap\"",
        &bad,
    );
    let (ok, text) = run(&file, &d.path().join("out"), &[]);
    assert!(!ok, "{text}");
    for want in [
        "topology = \"team\", 3 robots",
        "controller.map.piston_length: `z` has no robot's number {i}: every robot would set the FMU's one variable",
        "controller.map.payload_roll: `roll{i}` has the robot's number {i}, but `payload_roll` is the team's one signal",
        "required output `piston_force` of robot 1 (mapped to `force1`), Real [N]: no such variable",
        "required output `piston_force` of robot 3 (mapped to `force3`), Real [N]: no such variable",
        "its outputs: ready (Boolean), F1 (Real)",
    ] {
        assert!(text.contains(want), "wanted `{want}` in\n{text}");
    }
    // a template that does not fit is one problem, not one per robot
    assert!(!text.contains("mapped to `z`"), "{text}");
    // one force for every robot: refused too (a Boolean may be the team's, a force may not)
    let file = scenario(
        d.path(),
        "name = \"team-one-force\"\nextends = \"heightmap\"",
        &MAP.replace("piston_force = \"F{i}\"", "piston_force = \"F1\""),
    );
    let (ok, text) = run(&file, &d.path().join("out1"), &[]);
    assert!(
        !ok && text.contains("controller.map.piston_force: `F1` has no robot's number {i}"),
        "{text}"
    );
    // a team without a map: every robot's required signals by their default names
    let file = scenario(
        d.path(),
        "name = \"team-unmapped\"\nextends = \"heightmap\"",
        "[controller]\nfmu = \"TeamPlane.fmu\"\ntopology = \"team\"\n",
    );
    let (ok, text) = run(&file, &d.path().join("out2"), &[]);
    assert!(!ok, "{text}");
    for want in [
        "required input `payload_roll`, Real [rad]: no such variable",
        "required output `piston_force` of robot 2 (mapped to `robot[2].piston_force`), Real [N]: no such variable",
    ] {
        assert!(text.contains(want), "wanted `{want}` in\n{text}");
    }
    // a team topology without an FMU of one's own
    let (ok, text) = run(
        Path::new("heightmap"),
        &d.path().join("out3"),
        &["--set", "controller.topology=team"],
    );
    assert!(
        !ok && text.contains("needs a team controller: levelsim's, controller.leveler = \"team\""),
        "{text}"
    );
}
