//! The compliant stage under the plates (release profile): a team on rough ground whose light
//! plate slides and whose formation gate then stalls it with rigid rods completes the route
//! with a stage (`robot.stage_travel`) and the team law following its plates
//! (`path.stage_gain`).

use levelsim::scenario::{ControllerImpl, Scenario};
use levelsim::sim::{Options, Simulation};

/// `bench/fractal.toml` at RMS 4 cm, seed 3 (the campaign's rough class: rigid rods stall it
/// at about 3 m), with `robot` keys added.
fn rough(robot: &str) -> Scenario {
    rough_seed(robot, 3)
}

/// [`rough`] on the terrain of seed `seed`.
fn rough_seed(robot: &str, seed: u64) -> Scenario {
    let text = format!(
        r#"
name = "rough-stage"
duration = 140.0
step = 0.002
robots = [[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.5]]

[robot]
{robot}

[terrain]
kind = "fractal"
size_x = 12.0
size_y = 5.0
center_x = 4.0
cell = 0.05
rms = 0.04
correlation_length = 1.0
hurst = 0.8
seed = {seed}
flat_radius = 1.3
flat_blend = 0.5

[path]
waypoints = [[0.0, 0.0], [7.5, 0.0]]
speed = 0.08
"#
    );
    Scenario::from_toml(&text, "rough-stage").unwrap()
}

/// Run to the route's end or a stop: (the stop, done, the largest plate slide \[m\]).
fn drive(s: Scenario) -> (Option<String>, bool, f64) {
    let (stop, done, slide, _) = drive_timed(s);
    (stop, done, slide)
}

/// [`drive`], with the time it ended at \[s\].
fn drive_timed(s: Scenario) -> (Option<String>, bool, f64, f64) {
    let opts = Options {
        controller: Some(ControllerImpl::Library),
        ..Default::default()
    };
    let mut sim = Simulation::new(s, &opts).unwrap();
    let mut slide = 0.0f64;
    while sim.time() < 140.0 - 1e-9 {
        if let Some(stop) = sim.step().unwrap() {
            return (Some(stop), false, slide, sim.time());
        }
        let p = sim.plant_outputs();
        slide = p.robots.iter().map(|r| r.plate_slide).fold(slide, f64::max);
        if sim.motion_outputs().done {
            return (None, true, slide, sim.time());
        }
    }
    (None, false, slide, sim.time())
}

const STAGE: &str = "stage_travel = [0.05, 0.05]\nstage_stiffness = 50.0\nstage_damping = 5.0";
/// The paper's rigid rods (the stage is on by default).
const RIGID: &str = "stage_travel = [0.0, 0.0]";

#[test]
fn a_team_that_stalls_on_rigid_rods_completes_with_the_stage() {
    let (stop, done, slide) = drive(rough(RIGID));
    eprintln!("rigid rods: {stop:?}, done {done}, plate slide up to {slide:.3} m");
    assert!(
        !done && stop.is_some(),
        "the rigid team got through: this ground shows nothing"
    );
    // stopped as the docs say: the light plate slid and the formation gate held the team
    let stop = stop.unwrap();
    assert!(
        stop.starts_with("stalled") && stop.contains("held by the formation gate"),
        "{stop}"
    );
    let (stop, done, slide) = drive(rough(STAGE));
    eprintln!("stage: {stop:?}, done {done}, plate slide up to {slide:.3} m");
    assert!(
        done,
        "with the stage the team did not complete: {stop:?} (plate slide up to {slide:.3} m)"
    );
    assert!(slide < 0.01, "a plate slid {slide:.3} m with the stage");
}

/// The campaign's 4 cm seed 11 (`bench/campaign.toml`): before the pose feedback's turn was
/// bounded (`controller::team::FEEDBACK_TURN`) robot 3 yawed on a bump, the heading gate
/// stopped the reference, the robots pivoted and the payload slid off robot 1's light plate
/// at 43.7 s (with `path.compliance_time` 0.2 s; with today's 0.05 s and the bound taken out
/// it runs out of time, 140 s, with a plate slid 4.7 cm); now the team completes at full
/// speed (in 96.9 s; 7.5 m at 0.08 m/s alone is 94 s) with its plates in place.
#[test]
fn a_yawing_team_on_rough_ground_completes_at_speed_without_sliding() {
    let (stop, done, slide, t) = drive_timed(rough_seed(STAGE, 11));
    eprintln!("seed 11: {stop:?}, done {done} at {t:.2} s, plate slide up to {slide:.4} m");
    assert!(
        done,
        "the team did not complete: {stop:?} at {t:.2} s (plate slide up to {slide:.3} m)"
    );
    assert!(t < 110.0, "completed only at {t:.2} s: gates held it");
    assert!(slide < 0.01, "a plate slid {slide:.3} m");
}

/// The stage's brake on the slide it was built for: the paper's tilt-5-5 (the team standing
/// on a plane of roll and pitch 5 deg, levelling the payload from 7 deg) on the compliant
/// stage. Unbraked, the carriages roll downhill under the levelling payload and robot 1's
/// light plate slides off its ball joint within the first second (`payload_sliding` at
/// 0.99 s); braked (the default) the stages hold while the robots stand and the plate slides
/// no more than on the paper's rigid rods (3.1 cm against 3.0, measured: the payload levelling
/// over the plates).
#[test]
fn the_brake_holds_the_stages_of_a_team_standing_on_a_slope() {
    let run = |travel: [f64; 2], brake: bool| {
        let mut s = Scenario::load("tilt-5-5").unwrap();
        s.plant.robot.stage_travel = travel;
        s.plant.robot.stage_brake = brake;
        s.duration = 8.0;
        let opts = Options {
            controller: Some(ControllerImpl::Library),
            ..Default::default()
        };
        let mut sim = Simulation::new(s, &opts).unwrap();
        let mut slide = 0.0f64;
        while sim.time() < 8.0 - 1e-9 {
            if let Some(stop) = sim.step().unwrap() {
                return (Some(stop), slide, sim.time());
            }
            let p = sim.plant_outputs();
            slide = p.robots.iter().map(|r| r.plate_slide).fold(slide, f64::max);
        }
        (None, slide, sim.time())
    };
    // the rigid rods' own slide while the payload levels (3.0 cm, measured), the bar
    let (stop, rigid, _) = run([0.0, 0.0], true);
    assert!(stop.is_none(), "rigid rods: {stop:?}");
    let (stop, slide, t) = run([0.05, 0.05], true);
    assert!(
        stop.is_none() && slide < rigid + 0.005,
        "braked: {stop:?} at {t:.3} s, plate slide up to {slide:.3} m (rigid rods {rigid:.3} m)"
    );
    let (stop, _, t) = run([0.05, 0.05], false);
    let stop = stop.unwrap_or_default();
    assert!(
        stop.starts_with("payload_sliding") && t < 2.0,
        "unbraked: {stop:?} at {t:.3} s"
    );
}
