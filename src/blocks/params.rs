//! A scenario's PayloadLeveler parameters (one instance per robot), by variable name: what the
//! FMU and library blocks set before initialisation and the SSP writer binds.

use crate::scenario::{Mode, Scenario};

/// Parameters of one PayloadLeveler instance, by variable name.
pub fn leveler_parameters(s: &Scenario, i: usize) -> (Vec<(&'static str, f64)>, i32) {
    let c = &s.controller;
    let robots = s.robots();
    let n = robots.len() as f64;
    let (cx, cy) = if c.centroid {
        (
            robots.iter().map(|p| p[0]).sum::<f64>() / n,
            robots.iter().map(|p| p[1]).sum::<f64>() / n,
        )
    } else {
        (0.0, 0.0)
    };
    // the scenario's checks refused a team without shares before anything is built
    let share = s.load_shares().map_or(0.0, |f| f[i]);
    let load_gain = c.load_gain_for(robots.len());
    let bias = if c.force_bias < 0.0 && load_gain > 0.0 {
        // the piston's own share (the load term's goal) plus its plate and rod
        share
            + (s.plant.robot.plate_mass
                + s.plant.robot.rod_mass
                + s.plant.robot.stage_carriages_mass())
                * s.plant.physics.gravity
    } else if c.force_bias < 0.0 {
        (s.plant.payload.mass / n
            + s.plant.robot.plate_mass
            + s.plant.robot.rod_mass
            + s.plant.robot.stage_carriages_mass())
            * s.plant.physics.gravity
    } else {
        c.force_bias
    };
    let lever = robots
        .iter()
        .map(|p| (p[0] - cx).hypot(p[1] - cy))
        .fold(0.0, f64::max)
        .max(1e-6);
    let max_err = if c.max_tilt_error < 0.0 && c.gain > 0.0 {
        s.plant.robot.piston_max_speed / s.plant.imu.rate / (c.gain * lever)
    } else {
        c.max_tilt_error.max(0.0)
    };
    let mode = match c.mode {
        Mode::Paper => 0,
        Mode::Measured => 1,
    };
    (
        vec![
            ("robot_x", robots[i][0]),
            ("robot_y", robots[i][1]),
            ("centroid_x", cx),
            ("centroid_y", cy),
            ("stroke", s.plant.robot.stroke),
            ("mean_length", c.mean_length),
            ("kp", c.kp),
            ("ki", c.ki),
            ("kd", c.kd),
            ("force_max", c.force_max),
            ("force_bias", bias),
            ("leveling_gain", if c.leveling { c.gain } else { 0.0 }),
            ("update_period", 1.0 / s.plant.imu.rate),
            ("startup_rate", c.startup_rate),
            ("max_tilt_error", max_err),
            (
                "preview_gain",
                if c.leveling && c.preview && s.plant.lookahead.enabled {
                    1.0
                } else {
                    0.0
                },
            ),
            ("load_share", share),
            ("load_gain", load_gain),
            ("load_offset_max", c.load_offset_max),
        ],
        mode,
    )
}

/// What a controller may plan with beyond PayloadLeveler's parameters, by variable name (set
/// when the FMU has the variable): the pistons' speed limit [m/s] and how far ahead in time
/// the preview rate is \[s\] (`controller.preview_lead`).
pub fn planning_parameters(s: &Scenario) -> Vec<(&'static str, f64)> {
    vec![
        ("piston_max_speed", s.plant.robot.piston_max_speed),
        ("preview_lead", s.controller.preview_lead),
    ]
}
