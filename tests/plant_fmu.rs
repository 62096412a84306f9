//! The plant as TransportPlant.fmu against the linked-in plant. In its own test binary: ODE's
//! random seed is per process, and the FMU carries its own copy of plant-ode, so no other world
//! may step concurrently for the comparison to be bit-exact.

use levelsim::run::{RunOptions, run};
use levelsim::scenario::{ControllerImpl, PlantImpl, Scenario};
use levelsim::sim::Options;

fn opts(out: &std::path::Path, plant: PlantImpl) -> RunOptions {
    RunOptions {
        out: out.to_path_buf(),
        progress: false,
        plots: false,
        output_interval: None,
        sim: Options {
            fmu_dir: None,
            plant: Some(plant),
            controller: Some(ControllerImpl::Fmu),
            exchange: None,
            motion: None,
            step_timeout: None,
        },
    }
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
