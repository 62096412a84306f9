//! The plant as TransportPlant.fmu against the linked-in plant. In its own test binary: ODE's
//! random seed is per process, and the FMU carries its own copy of plant-ode, so no other world
//! may step concurrently for the comparison to be bit-exact.

mod common;
use levelsim::run::{RunOptions, run};
use levelsim::scenario::{ControllerImpl, PlantImpl, Scenario};

/// The tests here compare worlds bit for bit: one at a time (ODE's reordering seed is per
/// process).
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn opts(out: &std::path::Path, plant: PlantImpl) -> RunOptions {
    common::run_options_with(out, ControllerImpl::Fmu, plant)
}

fn numbers(path: &std::path::Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

#[test]
fn native_plant_and_plant_fmu_give_the_same_csv() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let mut s = Scenario::load("heightmap").unwrap();
    s.duration = 8.0;
    let d = tempfile::tempdir().unwrap();
    run(s.clone(), &opts(&d.path().join("n"), PlantImpl::Native)).unwrap();
    run(s, &opts(&d.path().join("f"), PlantImpl::Fmu)).unwrap();
    let a = numbers(&d.path().join("n/run.csv"));
    let b = numbers(&d.path().join("f/run.csv"));
    assert_eq!(a.len(), b.len());
    let mut worst: f64 = 0.0;
    for (ra, rb) in a.iter().zip(&b) {
        for (x, y) in ra.iter().zip(rb) {
            worst = worst.max((x - y).abs());
        }
    }
    assert!(worst <= 1e-9, "largest difference {worst}");
}

/// TeamMotion.fmu against the library motion block under Gauss-Seidel (the FMU steps first,
/// on the plant's outputs at t, as the feed-through library block is evaluated): the same run,
/// byte for byte, on a driving scenario.
#[test]
fn team_motion_fmu_and_library_give_the_same_csv_under_gauss_seidel() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let d = tempfile::tempdir().unwrap();
    let mut s = Scenario::load("s-bend").unwrap();
    s.duration = 12.0;
    let mut csv = Vec::new();
    for motion in [
        levelsim::scenario::MotionImpl::Library,
        levelsim::scenario::MotionImpl::Fmu,
    ] {
        let out = d.path().join(format!("{motion:?}"));
        let mut o = opts(&out, PlantImpl::Native);
        o.sim.controller = Some(ControllerImpl::Library);
        o.sim.motion = Some(motion);
        let m = run(s.clone(), &o).unwrap();
        assert_eq!(
            m.route_completed,
            Some(false),
            "12 s is too short for the route"
        );
        assert!(m.distance_m > 0.2, "the team drove: {} m", m.distance_m);
        csv.push(std::fs::read(out.join("run.csv")).unwrap());
    }
    assert!(csv[0] == csv[1], "library and FMU motion differ");
}

/// The robot as built (issue 38: the MEMS IMU with its filter, the DC-screw drives) rides in
/// TransportPlant.fmu too: its `[imu]` and `[actuator]` travel in the FMU's plant.toml, and
/// the run through the FMU is the linked-in run byte for byte.
#[test]
fn the_device_models_run_the_same_through_the_plant_fmu() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let over: Vec<(String, String)> = [
        ("imu.model", "\"mems\""),
        ("imu.rate", "200"),
        ("imu.latency", "0.02"),
        ("actuator.model", "\"dc-screw\""),
        ("duration", "8"),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    let s = Scenario::load_with("heightmap", &over).unwrap();
    let d = tempfile::tempdir().unwrap();
    run(s.clone(), &opts(&d.path().join("n"), PlantImpl::Native)).unwrap();
    run(s, &opts(&d.path().join("f"), PlantImpl::Fmu)).unwrap();
    let a = std::fs::read(d.path().join("n/run.csv")).unwrap();
    let b = std::fs::read(d.path().join("f/run.csv")).unwrap();
    assert!(a == b, "the plant FMU's run differs from the linked-in one");
    // and the models made a difference (the ideal robot's run is another)
    let ideal = Scenario::load_with("heightmap", &over[4..]).unwrap();
    run(ideal, &opts(&d.path().join("i"), PlantImpl::Native)).unwrap();
    assert!(std::fs::read(d.path().join("i/run.csv")).unwrap() != a);
}
