//! The master as a library: build a simulation from a built-in scenario, step it, read signals.
//! `cargo run --release --example step_api` (after `cargo build --release --workspace`).

use levelsim::scenario::{ControllerImpl, Scenario};
use levelsim::sim::{Options, Simulation};

fn main() -> Result<(), levelsim::Error> {
    // Any scenario file works too: Scenario::load("my.toml").
    let mut scenario = Scenario::load("tilt-5-0")?;
    scenario.duration = 12.0;
    let opts = Options {
        // the same controller code as PayloadLeveler.fmu, called directly
        controller: Some(ControllerImpl::Library),
        ..Default::default()
    };
    let mut sim = Simulation::new(scenario, &opts)?;
    while sim.time() < 12.0 - 1e-9 {
        if let Some(fault) = sim.step()? {
            eprintln!("stopped: {fault}");
            break;
        }
        let t = sim.time();
        if ((t * 1000.0).round() as u64).is_multiple_of(2000) {
            let y = sim.plant_outputs();
            let u = sim.controller_outputs();
            println!(
                "t = {t:5.1} s  payload roll {:+.3} deg  pistons {:.4} {:.4} {:.4} m  forces {:+.1} {:+.1} {:+.1} N",
                y.payload_rpy.0.to_degrees(),
                y.robots[0].piston_length,
                y.robots[1].piston_length,
                y.robots[2].piston_length,
                u[0].force,
                u[1].force,
                u[2].force
            );
        }
    }
    println!("start-up finished at {:?} s", sim.startup_done);
    Ok(())
}
