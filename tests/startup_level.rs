//! Start-up that ends level (release profile): the team drives off only once the payload is
//! within `settle_tolerance_deg` of level, whatever the ground under it; a payload that cannot
//! get there is a named start-up fault, not a drive off tilted.

use levelsim::scenario::{ControllerImpl, Scenario};
use levelsim::sim::{Options, Simulation};

fn library() -> Options {
    Options {
        controller: Some(ControllerImpl::Library),
        ..Default::default()
    }
}

/// The heightmap team on seeded fractal ground with no flat pad under it (a sloped, uneven
/// start), a 3 m route, and `settle = 0.1 s` (the old gate: start-up, then 0.1 s, then go).
fn sloped_uneven_start(extra: &str) -> Scenario {
    let text = format!(
        r#"
name = "sloped-uneven-start"
duration = 40.0
step = 0.002
robots = [[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.5]]
settle = 0.1
{extra}

[terrain]
kind = "fractal"
size_x = 8.0
size_y = 5.0
cell = 0.05
rms = 0.05
correlation_length = 1.5
hurst = 0.8
seed = 7
flat_radius = 0.0

[path]
waypoints = [[0.0, 0.0], [3.0, 0.0]]
speed = 0.08
"#
    );
    Scenario::from_toml(&text, "sloped-uneven-start").unwrap()
}

fn tilt_deg(sim: &Simulation) -> f64 {
    let (r, p, _) = sim.plant_outputs().payload_rpy;
    r.hypot(p).to_degrees()
}

/// Step until the team is told to drive; returns (time, tilt then [deg], largest tilt after
/// start-up before it [deg]).
fn until_driving(sim: &mut Simulation, t_max: f64) -> (f64, f64, f64) {
    let mut worst = 0.0f64;
    while sim.time() < t_max {
        assert_eq!(sim.step().unwrap(), None, "the run stopped before driving");
        if sim.startup_done.is_some() {
            worst = worst.max(tilt_deg(sim));
        }
        if sim.motion_outputs().driving {
            return (sim.time(), tilt_deg(sim), worst);
        }
    }
    panic!("the team never drove within {t_max} s");
}

#[test]
fn the_team_drives_off_only_once_the_payload_is_level() {
    let s = sloped_uneven_start("");
    let tol = s.settle_tolerance_deg;
    let mut sim = Simulation::new(s, &library()).unwrap();
    let (t, tilt, worst) = until_driving(&mut sim, 40.0);
    eprintln!(
        "start-up ended at {:.2} s, tilt up to {worst:.2} deg after it; drove at {t:.2} s at {tilt:.3} deg",
        sim.startup_done.unwrap()
    );
    // the start is not level: the payload stood tilted after start-up (else the test shows
    // nothing)
    assert!(
        worst > 2.0 * tol,
        "the start was level already: {worst:.2} deg at most after start-up"
    );
    assert!(
        tilt <= tol,
        "the team drove off at t = {t:.2} s with the payload tilted {tilt:.2} deg (tolerance {tol} deg)"
    );
    let ts = sim.startup_done.unwrap();
    assert!(t > ts + 0.1, "drove at {t:.2} s, start-up ended {ts:.2} s");
}

#[test]
fn a_payload_that_never_levels_is_a_named_start_up_fault() {
    // a leveler whose plane law has no gain finishes start-up but never levels (the wait is
    // path.stall_s = 2 s after settle)
    let mut s = sloped_uneven_start("");
    s.controller.gain = 0.0;
    s.path.stall_s = 2.0;
    let mut sim = Simulation::new(s, &library()).unwrap();
    let stop = sim.run_until(40.0).unwrap().expect("the run must stop");
    assert!(
        stop.starts_with("startup_not_level:"),
        "stopped with: {stop}"
    );
    assert!(!sim.motion_outputs().driving);
    assert!(sim.motion_outputs().progress_m.abs() < 0.02, "it drove");
}
