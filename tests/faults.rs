//! Faults during a run and injected faults: a run that goes wrong stops with a clear message and
//! a non-zero exit, leaving complete files; injected faults degrade leveling gracefully.

mod common;
use common::{complete_csv, exe, run_options as opts};
use levelsim::run::run;
use levelsim::scenario::Scenario;
use std::path::Path;

/// The run's files are complete: run.csv (`common::complete_csv`) and a metrics.json with the
/// simulated time. Returns the rows.
fn assert_complete(dir: &Path) -> usize {
    let (rows, _) = complete_csv(&std::fs::read_to_string(dir.join("run.csv")).unwrap());
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    assert!(m["sim_s"].as_f64().unwrap() > 0.0);
    rows
}

const FALLING: &str = r#"
name = "falling"
description = "payload on slippery plates on a 5 deg slope (tan 5 deg = 0.087 > mu), not leveled: it must slide (off)"
duration = 30.0
robots = [[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.5]]
[terrain]
kind = "tilted"
roll_deg = 5.0
pitch_deg = 0.0
[payload]
mu = 0.05
[controller]
leveling = false
"#;

#[test]
fn a_falling_payload_stops_the_run_with_complete_files_and_non_zero_exit() {
    let d = tempfile::tempdir().unwrap();
    let s = Scenario::from_toml(FALLING, "falling.toml").unwrap();
    let m = run(s, &opts(&d.path().join("api"))).unwrap();
    let fault = m.fault.clone().expect("the run must stop on a fault");
    // on slippery plates it slides before it falls: the sliding check catches it first
    assert!(
        fault.contains("payload_sliding") || fault.contains("payload fell"),
        "{fault}"
    );
    assert!(m.sim_s < 30.0);
    let rows = assert_complete(&d.path().join("api"));
    assert_eq!(rows as u64, m.steps);
    // the CLI: non-zero exit and the reason on stderr
    let f = d.path().join("falling.toml");
    std::fs::write(&f, FALLING).unwrap();
    let out = std::process::Command::new(exe())
        .args(["run", "--no-plots", "--out"])
        .arg(d.path().join("cli"))
        .arg(&f)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("run stopped"), "{err}");
    assert_complete(&d.path().join("cli"));
}

#[test]
fn ctrl_c_stops_cleanly() {
    let d = tempfile::tempdir().unwrap();
    let child = std::process::Command::new(exe())
        .args([
            "run",
            "heightmap",
            "--no-plots",
            "--controller",
            "library",
            "--out",
        ])
        .arg(d.path())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // wait until the run is under way (rows being written to run.csv's temporary name, see
    // output::Staged), then interrupt
    let mut started = false;
    for _ in 0..400 {
        std::thread::sleep(std::time::Duration::from_millis(25));
        if std::fs::metadata(d.path().join(".run.csv.partial"))
            .map(|m| m.len() > 100_000)
            .unwrap_or(false)
        {
            started = true;
            break;
        }
    }
    assert!(started, "the run never started writing its rows");
    let pid = child.id().to_string();
    assert!(
        std::process::Command::new("kill")
            .args(["-INT", &pid])
            .status()
            .unwrap()
            .success()
    );
    let out = child.wait_with_output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("interrupted"), "{err}");
    let rows = assert_complete(d.path());
    assert!(rows > 100);
}

#[test]
fn injected_faults_degrade_leveling_gracefully() {
    let cases = [
        (
            "stuck",
            "[faults]\nstuck_piston = { robot = 2, at = 20.0 }\n",
        ),
        (
            "slow",
            "[faults]\nslow_piston = { robot = 1, max_speed = 0.005 }\n",
        ),
        ("dropout", "[faults]\nimu_dropout = [[20.0, 26.0]]\n"),
        ("noise", "[imu]\nnoise = 0.002\nbias = [0.003, -0.002]\n"),
    ];
    let base = levelsim::scenario::BUILTIN
        .iter()
        .find(|b| b.0 == "heightmap")
        .unwrap()
        .1;
    let d = tempfile::tempdir().unwrap();
    let clean = {
        let mut s = Scenario::load("heightmap").unwrap();
        s.duration = 45.0;
        run(s, &opts(&d.path().join("clean"))).unwrap()
    };
    let column = |dir: &Path, name: &str| -> Vec<(f64, f64)> {
        let text = std::fs::read_to_string(dir.join("run.csv")).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let k = header.iter().position(|h| *h == name).unwrap();
        lines
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                (f[0].parse().unwrap(), f[k].parse().unwrap())
            })
            .collect()
    };
    let max_speed = |xs: &[(f64, f64)]| {
        xs.windows(2)
            .map(|w| ((w[1].1 - w[0].1) / (w[1].0 - w[0].0)).abs())
            .fold(0.0, f64::max)
    };
    for (name, extra) in cases {
        let text = format!("{base}\n{extra}").replace("duration = 90.0", "duration = 45.0");
        let s = Scenario::from_toml(&text, name).unwrap();
        let dir = d.path().join(name);
        let m = run(s, &opts(&dir)).unwrap();
        assert_eq!(m.fault, None, "{name}");
        assert!(
            m.tilt_max_deg.unwrap() < 2.0,
            "{name}: max tilt {}",
            m.tilt_max_deg.unwrap()
        );
        assert!(
            m.tilt_rms_deg.unwrap() >= clean.tilt_rms_deg.unwrap() * 0.99,
            "{name}: a fault cannot improve leveling"
        );
        // and the fault did what it says
        match name {
            "stuck" => {
                let l = column(&dir, "r2_length");
                let after: Vec<f64> = l
                    .iter()
                    .filter(|(t, _)| *t >= 20.001)
                    .map(|x| x.1)
                    .collect();
                let spread = after.iter().cloned().fold(f64::MIN, f64::max)
                    - after.iter().cloned().fold(f64::MAX, f64::min);
                assert!(
                    spread < 1e-4,
                    "stuck piston moved {spread} m after t = 20 s"
                );
                let before = &l[..l.iter().position(|(t, _)| *t >= 20.0).unwrap()];
                assert!(
                    max_speed(before) > 1e-3,
                    "robot 2's piston moved before it stuck"
                );
            }
            "slow" => {
                // the speed limit binds where the piston drives (moves the way its force
                // pushes); a load larger than the force back-drives it, which the actuator
                // model does not limit. After the first 0.5 s (the payload settling).
                let driven = |dir: &Path| {
                    let l = column(dir, "r1_length");
                    let f = column(dir, "r1_force");
                    l.windows(2)
                        .zip(&f)
                        .filter(|(w, _)| w[0].0 > 0.5)
                        .map(|(w, f)| (w[1].1 - w[0].1) / (w[1].0 - w[0].0) * f.1.signum())
                        .fold(0.0, f64::max)
                };
                // QuickStep solves the motor's velocity row iteratively: at the default
                // preset's 20 iterations it overshoots by up to about 8 % (measured 0.00538 m/s
                // per step); with the solver converged (400 iterations: 0.00500 per step) the
                // limit holds to 0.5 % and binds (the piston drives at it)
                let v = driven(&dir);
                assert!(
                    v <= 0.005 * 1.1,
                    "slow piston drove at {v} m/s (limit 0.005, 20 iterations)"
                );
                let mut s = Scenario::from_toml(&text, name).unwrap();
                s.duration = 8.0;
                s.plant.physics.iterations = 400;
                let conv = d.path().join("slow-converged");
                let _ = run(s, &opts(&conv));
                let v = driven(&conv);
                assert!(
                    (0.005 * 0.995..=0.005 * 1.005).contains(&v),
                    "slow piston drove at {v} m/s with the solver converged (limit 0.005)"
                );
                let v_clean = driven(&d.path().join("clean"));
                assert!(
                    v_clean > 0.006,
                    "the limit binds: the clean run drives at {v_clean} m/s"
                );
            }
            "dropout" => {
                let imu = column(&dir, "imu_pitch_deg");
                let inside: Vec<f64> = imu
                    .iter()
                    .filter(|(t, _)| *t >= 20.0 && *t < 26.0)
                    .map(|x| x.1)
                    .collect();
                assert!(inside.len() > 2500, "{} rows in the dropout", inside.len());
                assert!(
                    inside.iter().all(|x| *x == inside[0]),
                    "IMU changed during the dropout"
                );
                let after: Vec<f64> = imu
                    .iter()
                    .filter(|(t, _)| *t >= 26.1 && *t < 27.0)
                    .map(|x| x.1)
                    .collect();
                assert!(
                    after.iter().any(|x| *x != inside[0]),
                    "IMU resumed after the dropout"
                );
            }
            "noise" => {
                let imu = column(&dir, "imu_roll_deg");
                let truth = column(&dir, "payload_roll_deg");
                let mean_err =
                    imu.iter().zip(&truth).map(|(a, b)| a.1 - b.1).sum::<f64>() / imu.len() as f64;
                // bias 0.003 rad = 0.172 deg on roll (noise averages out; held samples lag)
                assert!(
                    (mean_err - 0.003f64.to_degrees()).abs() < 0.03,
                    "IMU roll bias {mean_err} deg"
                );
                // and -0.002 rad = -0.115 deg on pitch: each bias on its own axis
                let imu = column(&dir, "imu_pitch_deg");
                let truth = column(&dir, "payload_pitch_deg");
                let mean_err =
                    imu.iter().zip(&truth).map(|(a, b)| a.1 - b.1).sum::<f64>() / imu.len() as f64;
                assert!(
                    (mean_err - (-0.002f64).to_degrees()).abs() < 0.03,
                    "IMU pitch bias {mean_err} deg"
                );
            }
            _ => unreachable!(),
        }
    }
}

/// A payload the pistons cannot lift: start-up never ends, and the run says so (a named
/// fault with the force needed against force_max) instead of reporting NaN with exit 0.
#[test]
fn a_payload_the_pistons_cannot_lift_ends_startup_failed() {
    let d = tempfile::tempdir().unwrap();
    let mut s = Scenario::load("tilt-5-0").unwrap();
    s.plant.payload.mass = 500.0;
    s.duration = 30.0;
    // the documented bound from the scenario's own values (not `Scenario::startup_bound`, the
    // code under test): ramp to the mean length at the start-up rate, a full stroke at the
    // slowest piston's speed (no slow-piston fault here), and 5 s
    let (c, rb) = (&s.controller, &s.plant.robot);
    assert!(s.plant.faults.slow_piston.is_none());
    let bound = c.mean_length / c.startup_rate + rb.stroke / rb.piston_max_speed + 5.0;
    let m = run(s, &opts(&d.path().join("heavy"))).unwrap();
    let f = m.fault.expect("a fault");
    assert!(
        f.starts_with("startup_failed") && f.contains("1640 N") && f.contains("force_max is 200 N"),
        "{f}"
    );
    assert!(f.contains(&format!("(bound {bound:.1} s")), "{f}");
    assert!(
        (m.sim_s - bound).abs() < 0.01,
        "stopped at {} s, bound {bound} s",
        m.sim_s
    );
    assert_eq!(m.tilt_rms_deg, None);
    assert_complete(&d.path().join("heavy"));
}

/// A step the wheels cannot climb (20 cm high, wheels of 5 cm radius) across the route. With
/// the governor off the team stops against it, the reference waits, and after `stall_s`
/// without progress the run stops `stalled` with where and how long. With the governor on (the
/// default) the look-ahead's profile sees a rise higher than the wheels climb (and more stroke
/// than the pistons have): the team slows and stops in front of it, nothing saturates, and the
/// run stops `impassable` (before the climb limit existed: `governor_stopped`, for the stroke).
/// Both: complete files and (CLI) a non-zero exit. Without the governor the front robot's
/// push against the step makes the light robot 1's plate slide: with ray wheels (the default)
/// its admittance keeps backing it off and the slide reaches half the plate at 35.9 s
/// (`payload_sliding`), so the stall detector is given 3 s (`path.stall_s`; the team stops
/// making progress at 1.79 m about 31 s in, and the stall is named at 34.2 s).
#[test]
fn a_step_the_wheels_cannot_climb_ends_stalled_or_governor_stopped() {
    let d = tempfile::tempdir().unwrap();
    let file = d.path().join("wall.toml");
    std::fs::write(
        &file,
        r#"extends = "heightmap"
name = "wall"
duration = 80.0
[terrain]
kind = "planks"
planks = [{ x = 2.6, y = 0.0, z = 0.2, length = 0.4, width = 4.0, pitch_deg = 0.0 }]
[path]
stall_s = 15.0
"#,
    )
    .unwrap();
    for (governor, expect) in [
        (
            false,
            "stalled: the team made no progress for 3.0 s while commanded to move",
        ),
        (
            true,
            "impassable: a 0.200 m rise 0.21 m ahead of robot 3 (at x = 2.40 m",
        ),
    ] {
        let out = d.path().join(format!("out-{governor}"));
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_levelsim"))
            .args(["run", file.to_str().unwrap(), "--no-plots", "--set"])
            .arg(format!("path.governor={governor}"))
            .args(["--set", "path.stall_s=3"])
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "exit 0: {err}");
        assert!(err.contains(expect), "governor {governor}: {err}");
        let m: levelsim::run::Metrics =
            serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap())
                .unwrap();
        assert_eq!(m.route_completed, Some(false));
        let fault = m.fault.unwrap();
        assert!(fault.contains("along the route"), "{fault}");
        if !governor {
            // held by the formation gate: the front robot against the step, the others waiting
            assert!(fault.contains("held by the formation gate"), "{fault}");
        }
        // stopped at the step (the front robot's nose at its near edge, 2.4 m), not before
        assert!(
            governor || m.distance_m > 1.5,
            "stopped at {} m",
            m.distance_m
        );
        assert!(m.sim_s < 80.0, "stopped early: {}", m.sim_s);
        if governor {
            assert_eq!(m.saturated_s, 0.0, "the governor let a piston saturate");
            // it stopped in front of the step (the front robot 0.5 m ahead of the centre,
            // the step's near edge at 2.4 m), not against it
            assert!(m.distance_m < 1.9 - 0.1, "stopped at {} m", m.distance_m);
        }
        assert_complete(&out);
    }
}

/// A run that ends before its route does exits non-zero and says so.
#[test]
fn a_run_shorter_than_its_route_exits_non_zero() {
    let d = tempfile::tempdir().unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_levelsim"))
        .args([
            "run",
            "heightmap",
            "--no-plots",
            "--set",
            "duration=20",
            "--out",
        ])
        .arg(d.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("route_not_completed"), "{err}");
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("ROUTE NOT COMPLETED"), "{out}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("metrics.json")).unwrap())
            .unwrap();
    assert_eq!(m["status"], "route_not_completed", "{m}");
}
