//! The compliant stage's law (`robot.stage_travel`, `stage_stiffness`, `stage_damping`): a
//! horizontal force `F` on the payload, carried by the team's stages in parallel, deflects each
//! by `F / (n k)` once the damper has settled, and no stage goes past its travel however hard
//! the push; without travel the plate sits on the ball joint (deflection 0).

use controller::Pid;
use plant_ode::{Plant, PlantConfig, Terrain};

const PAPER: [[f64; 2]; 3] = [[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.5]];
const DT: f64 = 0.002;

fn config(travel: [f64; 2], k: f64) -> PlantConfig {
    let &(_, step, iterations, sor) = plant_ode::config::PRESETS
        .iter()
        .find(|p| p.0 == "default")
        .unwrap();
    let mut cfg = PlantConfig {
        terrain: Terrain::Flat.into(),
        robots: PAPER.to_vec(),
        robot: Default::default(),
        payload: Default::default(),
        imu: Default::default(),
        actuator: Default::default(),
        lookahead: Default::default(),
        physics: plant_ode::PhysicsSpec {
            step,
            iterations,
            sor,
            ..Default::default()
        },
        start: [0.0, 0.0, 0.0],
        initial_length: 0.125,
        faults: Default::default(),
        limits: Default::default(),
    };
    cfg.robot.stage_travel = travel;
    cfg.robot.stage_stiffness = k;
    cfg.robot.stage_damping = 0.1 * k;
    // these stand and push: the brake (on by default) would hold every stage where it is
    // (`a_standing_robots_brake_holds_its_stage`)
    cfg.robot.stage_brake = false;
    cfg
}

/// The plant of `cfg` and a piston PID per robot.
fn team(cfg: PlantConfig) -> (Plant, Vec<Pid>) {
    let plant = Plant::new(cfg, None).unwrap();
    let pid = (0..plant.robot_count())
        .map(|_| Pid {
            force_bias: 21.0,
            force_max: 150.0,
            ..Default::default()
        })
        .collect();
    (plant, pid)
}

/// Stand for `seconds` with the pistons held at 0.125 m and the payload pushed with `push`
/// \[N\] (world frame) from `from` \[s\] on; returns the plant.
fn stand(cfg: PlantConfig, push: [f64; 3], from: f64, seconds: f64) -> Plant {
    let (mut plant, mut pid) = team(cfg);
    for _ in 0..(seconds / DT).round() as usize {
        for (i, p) in pid.iter_mut().enumerate() {
            let s = plant.robot(i);
            let f = p.update(0.125, s.piston_length, s.piston_velocity, DT);
            plant.set_inputs(i, f, 0.0, 0.0);
        }
        if plant.time() >= from {
            plant.push_payload(push);
        }
        plant.step(DT).unwrap_or_else(|e| panic!("fault: {e}"));
    }
    plant
}

/// Each robot's stage deflection [m] (world frame, x and y).
fn deflections(plant: &Plant) -> Vec<[f64; 2]> {
    (0..plant.robot_count())
        .map(|i| plant.robot(i).stage)
        .collect()
}

/// With the brake (the default), a robot commanded to stand holds its stage where it is: the
/// push that deflects free stages by 2 cm moves them by less than 0.1 mm. Without it, a payload
/// on soft stages slid down `tilt-5-5`'s 7 deg start (robot 1's plate 8 cm in 1 s).
#[test]
fn a_standing_robots_brake_holds_its_stage() {
    let mut cfg = config([0.05, 0.05], 50.0);
    cfg.robot.stage_brake = true;
    let plant = stand(cfg, [3.0, 0.0, 0.0], 3.0, 8.0);
    for (i, d) in deflections(&plant).iter().enumerate() {
        assert!(
            d[0].hypot(d[1]) < 1e-4,
            "robot {i}: stage at {:.2} mm with the brake on",
            d[0].hypot(d[1]) * 1e3
        );
    }
}

/// The deflections are in the world frame: the same push gives the same world deflection
/// with the team turned 40 deg (in the chassis' frame it would be turned by 40 deg, 23 % off
/// along the push and 64 % of it across).
#[test]
fn a_push_on_the_payload_deflects_every_stage_by_its_share_over_k() {
    let k = 50.0;
    for (push, axis, yaw) in [
        ([3.0, 0.0, 0.0], 0, 0.0),
        ([0.0, -3.0, 0.0], 1, 0.0),
        ([3.0, 0.0, 0.0], 0, 40.0),
        ([0.0, -3.0, 0.0], 1, 40.0),
    ] {
        let mut cfg = config([0.05, 0.05], k);
        cfg.start[2] = yaw;
        let plant = stand(cfg, push, 3.0, 8.0);
        let d = deflections(&plant);
        let mean = d.iter().map(|d| d[axis]).sum::<f64>() / d.len() as f64;
        let want = push[axis] / (d.len() as f64 * k);
        assert!(
            (mean - want).abs() < 0.1 * want.abs(),
            "push {push:?} N at yaw {yaw} deg: mean stage deflection {:.2} cm, F/(n k) = {:.2} cm (all: {d:?})",
            mean * 100.0,
            want * 100.0
        );
        // across the push no net force: the stages' mean stays at centre (they may deflect
        // either way: the push at the payload's centre is off the stages' centroid, a torque)
        let other = d.iter().map(|d| d[1 - axis]).sum::<f64>() / d.len() as f64;
        assert!(
            other.abs() < 0.001,
            "across the push at yaw {yaw} deg: mean {other} m ({d:?})"
        );
        for i in 0..3 {
            assert!(plant.plate_slide(i) < 0.002, "plate {i} slid");
        }
    }
}

#[test]
fn no_stage_goes_past_its_travel() {
    let (travel, k) = (0.02, 50.0);
    // 3 x 50 N/m x 2 cm = 3 N would be the springs' whole force at the stops: push harder,
    // along each axis (the stops of x and of y)
    for (push, axis) in [([0.0, 6.0, 0.0], 1), ([-6.0, 0.0, 0.0], 0)] {
        let plant = stand(config([travel, travel], k), push, 3.0, 8.0);
        let d = deflections(&plant);
        for (i, d) in d.iter().enumerate() {
            let x = d[axis].abs();
            assert!(
                x > 0.9 * travel && x < travel + 1e-3,
                "robot {i}, push {push:?} N: {:.2} cm, travel {:.2} cm",
                d[axis] * 100.0,
                travel * 100.0
            );
        }
    }
}

#[test]
fn without_travel_the_plate_sits_on_the_ball_joint() {
    let plant = stand(config([0.0, 0.0], 50.0), [0.0, 3.0, 0.0], 3.0, 5.0);
    assert!(deflections(&plant).iter().all(|d| *d == [0.0, 0.0]));
}

/// Step `plant` for `seconds` with the pistons held at 0.125 m, every robot told `omega`
/// \[rad/s\] (0: stand, the brake holds; otherwise the brake is released) and the payload
/// pushed with `push` \[N\].
fn hold(plant: &mut Plant, pid: &mut [Pid], omega: f64, push: [f64; 3], seconds: f64) {
    for _ in 0..(seconds / DT).round() as usize {
        for (i, p) in pid.iter_mut().enumerate() {
            let s = plant.robot(i);
            let f = p.update(0.125, s.piston_length, s.piston_velocity, DT);
            plant.set_inputs(i, f, 0.0, omega);
        }
        plant.push_payload(push);
        plant.step(DT).unwrap_or_else(|e| panic!("fault: {e}"));
    }
}

/// The brake locks a stage where it is, deflected or not, and its lock is part of the plant's
/// state: a push deflects the released stages (a robot told to turn at 1e-9 rad/s), the robots
/// are told to stand and the push ends: the stages stay where they were (free, the springs
/// would centre them); saved there, released and moved, then restored: locked again, the same
/// as the first continuation bit for bit; released for good, they centre.
#[test]
fn the_brake_locks_where_the_stage_is_and_its_lock_is_restored() {
    let mut cfg = config([0.05, 0.05], 50.0);
    cfg.robot.stage_brake = true;
    let (mut plant, mut pid) = team(cfg);
    let mean_x = |p: &Plant| deflections(p).iter().map(|d| d[0]).sum::<f64>() / 3.0;
    hold(&mut plant, &mut pid, 0.0, [0.0; 3], 3.0);
    hold(&mut plant, &mut pid, 1e-9, [3.0, 0.0, 0.0], 5.0);
    let pushed = mean_x(&plant);
    assert!(
        pushed > 0.015,
        "released and pushed: {:.2} cm",
        pushed * 100.0
    );
    hold(&mut plant, &mut pid, 0.0, [0.0; 3], 3.0);
    let held = mean_x(&plant);
    assert!(
        (held - pushed).abs() < 1e-3,
        "braked, push gone: {:.2} cm, locked at {:.2} cm",
        held * 100.0,
        pushed * 100.0
    );
    let saved = plant.save();
    let pid_saved = pid.clone();
    hold(&mut plant, &mut pid, 0.0, [0.0; 3], 1.0);
    let first: Vec<[f64; 2]> = deflections(&plant);
    let first_state = plant.save();
    // released and moved, then restored into the locked state
    hold(&mut plant, &mut pid, 1e-9, [0.0; 3], 2.0);
    plant.restore(&saved).unwrap();
    pid = pid_saved;
    hold(&mut plant, &mut pid, 0.0, [0.0; 3], 1.0);
    assert_eq!(
        deflections(&plant),
        first,
        "restored: not the first continuation"
    );
    assert_eq!(plant.save(), first_state);
    hold(&mut plant, &mut pid, 1e-9, [0.0; 3], 5.0);
    let free = mean_x(&plant);
    assert!(
        free.abs() < 0.005,
        "released, no push: {:.2} cm",
        free * 100.0
    );
}

/// A driving robot's brake holds its stage while its plate is unloaded
/// (`plant_ode::world::UNLOADED_SHARE`): five robots (a square and one at its centre) drive at
/// 1 cm/s on flat ground with the payload pushed 3 N along +x (every stage deflects about F /
/// (n k) = 1.2 cm), then the centre robot's piston drops 2 cm and its plate leaves the payload.
/// Its stage stays where the load left it and its plate stays where it was on the payload
/// (released, as before the rule, the free plate swings on the stage's spring and slides 4.9 cm
/// across under the payload); the loaded robots' stages stay free.
#[test]
fn an_unloaded_plates_stage_stays_braked_while_it_drives() {
    let mut cfg = config([0.05, 0.05], 50.0);
    cfg.robot.stage_brake = true;
    cfg.robots = vec![
        [0.5, 0.5],
        [0.5, -0.5],
        [-0.5, 0.5],
        [-0.5, -0.5],
        [0.0, 0.0],
    ];
    cfg.payload.size = [1.4, 1.4, 0.02];
    let share = cfg.payload.mass * cfg.physics.gravity / 5.0;
    let (mut plant, mut pid) = team(cfg);
    let (mut before, mut slid) = ([0.0; 2], 0.0f64);
    for k in 0..(8.0 / DT).round() as usize {
        let t = plant.time();
        if k == (4.0 / DT).round() as usize {
            before = plant.robot(4).stage;
        }
        for (i, p) in pid.iter_mut().enumerate() {
            let s = plant.robot(i);
            let target = if i == 4 && t >= 4.0 { 0.105 } else { 0.125 };
            let f = p.update(target, s.piston_length, s.piston_velocity, DT);
            plant.set_inputs(i, f, 0.01, 0.0);
        }
        plant.push_payload([3.0, 0.0, 0.0]);
        plant
            .step(DT)
            .unwrap_or_else(|e| panic!("fault at {t:.3} s: {e}"));
        slid = slid.max(plant.plate_slide(4));
    }
    // (released, it swung between +2.0 and -0.9 cm and the plate slid up to 4.9 cm; then the
    // swinging plate caught the payload again and carried 10-18 N)
    assert!(
        slid < 0.008,
        "the centre robot's unloaded plate slid {:.2} cm under the payload",
        slid * 100.0
    );
    let centre = plant.robot(4);
    assert!(
        centre.piston_load < 0.2 * share,
        "the centre robot still carries {:.1} N",
        centre.piston_load
    );
    assert!(
        before[0] > 0.008,
        "the push deflected the centre robot's stage only {:.2} cm",
        before[0] * 100.0
    );
    assert!(
        (centre.stage[0] - before[0]).abs() < 0.002,
        "the centre robot's unloaded stage moved from {:.2} to {:.2} cm",
        before[0] * 100.0,
        centre.stage[0] * 100.0
    );
    for i in 0..4 {
        let d = plant.robot(i).stage[0];
        assert!(
            d > 0.008,
            "robot {}'s loaded stage at {:.2} cm",
            i + 1,
            d * 100.0
        );
    }
}
