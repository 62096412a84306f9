//! TeamLeveler.fmu (`controller.leveler = "team"`, docs/team-leveler.md): the heightmap route
//! with three robots and a pentagon of five through levelsim's run, the FMU's state through
//! the C ABI (saved while the plan levels, continued, restored, continued: the same forces
//! and targets bit for bit, also in a fresh instance from the serialised bytes), and what a
//! scenario cannot ask of it.

mod common;
use common::exe;
use fmi2_import::{Fmu, Instance};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, OnceLock};

fn run(args: &[&str], out: &Path) -> (bool, String) {
    let o = Command::new(exe())
        .arg("run")
        .args(args)
        .arg("--out")
        .arg(out)
        .arg("--no-plots")
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    (o.status.success(), text)
}

fn metrics(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap()
}

#[test]
fn the_team_leveler_drives_the_heightmap_route_level() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("hm");
    let (ok, text) = run(&["heightmap", "--set", "controller.leveler=team"], &out);
    assert!(ok, "{text}");
    let m = metrics(&out);
    assert_eq!(m["status"], "ok", "{text}");
    assert_eq!(m["route_completed"], true, "{text}");
    let ctrl = m["controller"].as_str().unwrap();
    assert_eq!(
        ctrl,
        "TeamLeveler.fmu exported by levelsim, FMI 2.0, one for the team of 3, in process"
    );
    // the bound on heightmap (measured: max 0.0015 deg, p95 0.0007; the paper law: 0.0064, 0.0042)
    let max = m["tilt_driving_max_deg"].as_f64().unwrap();
    assert!(max <= 0.006, "tilt driving max {max} deg: {text}");
    let csv = std::fs::read_to_string(out.join("run.csv")).unwrap();
    assert!(csv.lines().count() > 50_000);
}

#[test]
fn the_team_leveler_carries_a_pentagon_sharing_the_load() {
    let d = tempfile::tempdir().unwrap();
    // a regular pentagon of 0.8 m radius under a 1.8 m payload (as tests/team_controller.rs)
    let robots: Vec<String> = (0..5)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 5.0;
            format!("[{:.4}, {:.4}]", 0.8 * a.cos(), 0.8 * a.sin())
        })
        .collect();
    let file = d.path().join("pentagon.toml");
    std::fs::write(
        &file,
        format!(
            "name = \"pentagon-team\"\nextends = \"heightmap\"\nrobots = [{}]\n\n[payload]\nsize = [1.8, 1.8, 0.02]\n\n[controller]\nleveler = \"team\"\n",
            robots.join(", ")
        ),
    )
    .unwrap();
    let out = d.path().join("out");
    let (ok, text) = run(&[file.to_str().unwrap()], &out);
    assert!(ok, "{text}");
    let m = metrics(&out);
    assert_eq!(m["route_completed"], true, "{text}");
    assert!(
        m["controller"]
            .as_str()
            .unwrap()
            .contains("one for the team of 5"),
        "{text}"
    );
    let max = m["tilt_driving_max_deg"].as_f64().unwrap();
    assert!(max < 0.05, "tilt driving max {max} deg: {text}");
    // the load term (five robots: on by default) gives every piston its share
    let err = m["load_share_error_p95"].as_f64().unwrap();
    assert!(err < 0.2, "load share error p95 {err}: {text}");
}

#[test]
fn a_scenario_cannot_ask_for_the_team_leveler_and_another_controller() {
    let d = tempfile::tempdir().unwrap();
    let (ok, text) = run(
        &[
            "heightmap",
            "--set",
            "controller.leveler=team",
            "--set",
            "controller.fmu=mine.fmu",
        ],
        &d.path().join("a"),
    );
    assert!(!ok);
    assert!(
        text.contains("controller.leveler = \"team\" is levelsim's TeamLeveler.fmu")
            && text.contains("mine.fmu"),
        "{text}"
    );
    let (ok, text) = run(
        &[
            "heightmap",
            "--set",
            "controller.leveler=team",
            "--controller",
            "library",
        ],
        &d.path().join("b"),
    );
    assert!(!ok);
    assert!(text.contains("runs as TeamLeveler.fmu"), "{text}");
    // a communication step longer than the plan's update period (the IMU's)
    let (ok, text) = run(
        &[
            "heightmap",
            "--set",
            "controller.leveler=team",
            "--set",
            "step=0.04",
        ],
        &d.path().join("c"),
    );
    assert!(!ok);
    assert!(
        text.contains("is shorter than the communication step 0.04 s"),
        "{text}"
    );
    // the SSP is written with one PayloadLeveler per robot: refused, not written wrong
    let file = d.path().join("team.toml");
    std::fs::write(
        &file,
        "name = \"team-ssp\"\nextends = \"heightmap\"\n\n[controller]\nleveler = \"team\"\n",
    )
    .unwrap();
    let o = Command::new(exe())
        .args(["ssp", file.to_str().unwrap(), "--out"])
        .arg(d.path().join("ssp"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        text.contains("an SSP with a team controller is not written yet"),
        "{text}"
    );
    assert!(!d.path().join("ssp").join("team-ssp.ssp").exists());
}

fn fmu_path() -> PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("levelsim-test-tl-{}", std::process::id()));
        levelsim::export::export_team_leveler(&dir, None)
            .expect("export TeamLeveler.fmu (build the cdylib: cargo build --release --workspace)")
    })
    .clone()
}

fn vr(f: &Fmu, name: &str) -> u32 {
    f.description.variable(name).unwrap().value_reference
}

fn ready(f: &Arc<Fmu>, name: &str) -> Instance {
    let mut i = f.instantiate(name, false, false).unwrap();
    i.setup_experiment(0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    i
}

/// Step `n` times from `t0` (2 ms) with the payload tilting and the pistons near their
/// targets: every robot's (force, target) per step, and the QP's iterations.
fn drive(i: &mut Instance, f: &Fmu, t0: f64, n: usize) -> (Vec<[f64; 6]>, Vec<i32>) {
    let ins: Vec<u32> = ["payload_roll", "payload_pitch", "preview_pitch_rate"]
        .iter()
        .map(|n| vr(f, n))
        .collect();
    let len: Vec<u32> = (1..=3)
        .map(|k| vr(f, &format!("robot[{k}].piston_length")))
        .collect();
    let outs: Vec<u32> = (1..=3)
        .flat_map(|k| {
            [
                vr(f, &format!("robot[{k}].piston_force")),
                vr(f, &format!("robot[{k}].piston_target")),
            ]
        })
        .collect();
    let (mut rows, mut iters) = (Vec::new(), Vec::new());
    let mut target = [0.125; 6];
    for k in 0..n {
        let t = t0 + k as f64 * 0.002;
        let kk = (t * 500.0).round();
        i.set_real(
            &ins,
            &[
                0.01 * (0.01 * kk).sin(),
                0.02 * (0.013 * kk).cos(),
                0.003 * (0.02 * kk).sin(),
            ],
        )
        .unwrap();
        // the pistons lag their targets
        let l: Vec<f64> = (0..3)
            .map(|r| target[2 * r + 1] + 0.0005 * (0.05 * kk + r as f64).sin())
            .collect();
        i.set_real(&len, &l).unwrap();
        assert!(i.do_step(t, 0.002).unwrap());
        let mut o = [0.0; 6];
        i.get_real(&outs, &mut o).unwrap();
        target = o;
        rows.push(o);
        let mut it = [0];
        i.get_integer(&[vr(f, "qp_iterations")], &mut it).unwrap();
        iters.push(it[0]);
    }
    (rows, iters)
}

fn bits(v: &[[f64; 6]]) -> Vec<u64> {
    v.iter().flat_map(|x| x.map(f64::to_bits)).collect()
}

#[test]
fn the_team_levelers_fmu_state_round_trip_is_bit_identical() {
    let f = Fmu::open(&fmu_path()).unwrap();
    let mut i = ready(&f, "a");
    // start-up (the pistons start at the mean: levelling at once), then the plan levels
    let (_, iters) = drive(&mut i, &f, 0.0, 300);
    let mut active = [false];
    i.get_boolean(&[vr(&f, "robot[1].leveling_active")], &mut active)
        .unwrap();
    assert!(active[0], "the plan must be levelling in what is saved");
    assert!(
        iters.iter().any(|&k| k > 0),
        "no QP was solved before the save"
    );
    let saved = i.save_state().unwrap();
    let (a, ia) = drive(&mut i, &f, 0.6, 400);
    i.restore_state(&saved).unwrap();
    let (b, ib) = drive(&mut i, &f, 0.6, 400);
    assert!(bits(&a) == bits(&b), "restored run differs");
    assert_eq!(ia, ib);
    // the targets move (the state holds a plan that is in use)
    let spread = a.iter().map(|o| o[1]).fold(f64::NEG_INFINITY, f64::max)
        - a.iter().map(|o| o[1]).fold(f64::INFINITY, f64::min);
    assert!(spread > 1e-4, "targets spread {spread} m");
    // a fresh instance from the serialised bytes takes the same steps
    let mut j = ready(&f, "b");
    j.restore_state(&saved).unwrap();
    let (c, _) = drive(&mut j, &f, 0.6, 400);
    assert!(
        bits(&a) == bits(&c),
        "a fresh instance from the state differs"
    );
    // and a state of another layout is refused
    assert!(i.restore_state(&saved[..saved.len() - 9]).is_err());
}
