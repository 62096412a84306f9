//! The sensor and drive models against the physical laws they stand for, in the ODE world
//! (release profile: `tests/run`): the MEMS accelerometer on a slope, the DC-screw drive's
//! force-speed line, its first-order lag, its backlash and its latency. The models' own
//! arithmetic is tested beside them (`plant-ode/src/imu.rs`, `drive.rs`,
//! `controller/src/attitude.rs`).

use plant_ode::{ActuatorModel, ActuatorSpec, Plant, PlantConfig, Terrain};

const PAPER: [[f64; 2]; 3] = [[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.5]];

/// The paper's three rigid robots (no stage), standing, pistons at mid-stroke.
fn config(terrain: Terrain) -> PlantConfig {
    let mut cfg = PlantConfig {
        terrain: terrain.into(),
        robots: PAPER.to_vec(),
        robot: Default::default(),
        payload: Default::default(),
        imu: Default::default(),
        actuator: Default::default(),
        lookahead: Default::default(),
        physics: Default::default(),
        start: [0.0, 0.0, 0.0],
        initial_length: 0.125,
        faults: Default::default(),
        limits: Default::default(),
    };
    cfg.robot.stage_travel = [0.0, 0.0];
    cfg
}

/// A DC-screw drive with `f` applied to the preset.
fn screw(f: impl FnOnce(&mut ActuatorSpec)) -> ActuatorSpec {
    let mut a = ActuatorSpec {
        model: ActuatorModel::DcScrew,
        ..Default::default()
    };
    f(&mut a);
    a
}

/// Step the standing plant for `seconds` at `dt` with every piston's force from `force(t, i)`;
/// returns robot 1's (t, true length, velocity, axial load) per step.
fn run(
    plant: &mut Plant,
    seconds: f64,
    force: impl Fn(f64, usize) -> f64,
) -> Vec<(f64, f64, f64, f64)> {
    let dt = plant.config().physics.step;
    let g = plant.config().physics.gravity;
    let (plate, rod) = (
        plant.config().robot.plate_mass,
        plant.config().robot.rod_mass,
    );
    let t0 = plant.time();
    let n = (seconds / dt).round() as usize;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let t = plant.time() - t0;
        for i in 0..3 {
            plant.set_inputs(i, force(t, i), 0.0, 0.0);
        }
        plant.step(dt).unwrap_or_else(|e| panic!("fault: {e}"));
        let s = plant.robot(0);
        let load = s.piston_load + (plate + rod) * g;
        out.push((
            plant.time() - t0,
            plant.true_piston_length(0),
            s.piston_velocity,
            load,
        ));
    }
    out
}

#[test]
fn the_accelerometer_at_rest_on_a_5_deg_slope_reads_g_sin_5_deg_along_its_axis() {
    let mut cfg = config(Terrain::Tilted {
        roll_deg: 0.0,
        pitch_deg: 5.0,
    });
    cfg.imu = plant_ode::ImuSpec::error_free_mems(100.0);
    // self-locking drives at zero duty hold the pistons where they are
    cfg.actuator = screw(|_| {});
    let mut plant = Plant::new(cfg, None).unwrap();
    run(&mut plant, 4.0, |_, _| 0.0);
    let (_, pitch, _) = plant.payload_orientation();
    assert!(
        (pitch.to_degrees() - 5.0).abs() < 0.3,
        "payload pitch {}",
        pitch.to_degrees()
    );
    let f = plant.imu_specific_force().expect("a MEMS IMU");
    let g = 9.81;
    // positive pitch lowers the nose: the x axis points down the slope, gravity's reaction
    // (up) has the component -g sin(pitch) along it. The payload on its three pistons is not
    // perfectly still (its contacts' micro-motion reads as about 0.01 m/s2 at 100 Hz): 0.02
    // m/s2, 0.1 deg of tilt (a sign or frame error is 1.7 m/s2 off, a missing gravity 0.86)
    assert!(
        (f[0] + g * pitch.sin()).abs() < 0.02,
        "f_x {} vs {}",
        f[0],
        -g * pitch.sin()
    );
    assert!(
        (f[0] + g * 5f64.to_radians().sin()).abs() < 0.06,
        "f_x {} vs -g sin 5 deg",
        f[0]
    );
    assert!((f[2] - g * pitch.cos()).abs() < 0.02, "f_z {}", f[2]);
    assert!(f[1].abs() < 0.02, "f_y {}", f[1]);
    // the filter's pitch is the payload's
    let (_, imu_pitch) = plant.imu();
    assert!((imu_pitch - pitch).abs() < 2e-3, "{imu_pitch} vs {pitch}");
}

#[test]
fn the_drive_moves_on_its_force_speed_line() {
    // a back-drivable screw (the line alone), no lag or latency: at full duty the rod's
    // steady speed is v0 (1 - F_load / F_stall), for two payloads
    for payload in [5.0, 25.0] {
        let mut cfg = config(Terrain::Flat);
        cfg.payload.mass = payload;
        cfg.initial_length = 0.02;
        cfg.actuator = screw(|a| {
            a.efficiency = 0.9;
            a.time_constant = 0.0;
            a.latency = 0.0;
            a.backlash = 0.0;
            a.current_limit_force = 1000.0;
        });
        let spec = cfg.actuator.clone();
        let mut plant = Plant::new(cfg, None).unwrap();
        let tr = run(&mut plant, 2.0, |_, _| spec.stall_force);
        // the last 0.5 s, all robots rising together
        let tail = &tr[tr.len() * 3 / 4..];
        let v = tail.iter().map(|x| x.2).sum::<f64>() / tail.len() as f64;
        let load = tail.iter().map(|x| x.3).sum::<f64>() / tail.len() as f64;
        let want = spec.no_load_speed * (1.0 - load / spec.stall_force);
        assert!(load > 10.0, "load {load}");
        assert!(
            (v / want - 1.0).abs() < 0.03,
            "payload {payload} kg: load {load:.1} N, v {v:.5} vs line {want:.5} m/s"
        );
    }
}

#[test]
fn the_drive_step_response_has_its_time_constant() {
    let tau = 0.05;
    let mut cfg = config(Terrain::Flat);
    cfg.actuator = screw(|a| {
        a.efficiency = 0.9;
        a.time_constant = tau;
        a.latency = 0.0;
        a.backlash = 0.0;
    });
    let spec = cfg.actuator.clone();
    let mut plant = Plant::new(cfg, None).unwrap();
    // hold with the load's own force (the rod at rest on the line), then a step of 50 N more
    let settle = run(&mut plant, 2.0, |_, _| 0.0);
    let _ = settle;
    let hold = |p: &Plant| p.robot(0).piston_load + 0.5 * 9.81;
    let f0 = hold(&plant);
    let pre = run(&mut plant, 1.0, |_, _| f0);
    let v_pre = pre.last().unwrap().2;
    let tr = run(&mut plant, 8.0 * tau, |_, _| f0 + 50.0);
    let v_end = tr.last().unwrap().2;
    let want_end = spec.no_load_speed * 50.0 / spec.stall_force;
    assert!(
        ((v_end - v_pre) / want_end - 1.0).abs() < 0.1,
        "{v_end} {v_pre} {want_end}"
    );
    // the time to 63 % of the change
    let t63 = tr
        .iter()
        .find(|x| x.2 - v_pre >= (1.0 - (-1f64).exp()) * (v_end - v_pre))
        .unwrap()
        .0;
    assert!(
        (t63 / tau - 1.0).abs() < 0.1,
        "63 % at {t63} s, tau {tau} s"
    );
}

#[test]
fn a_command_reverse_shows_the_backlash_dead_band() {
    let b = 0.001;
    let mut cfg = config(Terrain::Flat);
    cfg.actuator = screw(|a| {
        a.time_constant = 0.0;
        a.latency = 0.0;
        a.backlash = b;
    });
    let spec = cfg.actuator.clone();
    let mut plant = Plant::new(cfg, None).unwrap();
    let half = 0.5 * spec.stall_force;
    let out = run(&mut plant, 0.5, |_, _| half);
    assert!(
        out.last().unwrap().2 > 0.005,
        "not extending: {:?}",
        out.last()
    );
    let back = run(&mut plant, 0.3, |_, _| -half);
    let len0 = back[0].1;
    // the rod stands while the nut crosses the band at the unloaded half speed
    let moved = back.iter().find(|x| x.1 < len0 - 1e-5).unwrap().0;
    let want = b / (0.5 * spec.no_load_speed);
    let h = plant.config().physics.step;
    assert!(
        (moved - want).abs() <= 3.0 * h,
        "the rod moved back after {moved} s, want {want} s"
    );
}

#[test]
fn a_command_latency_shifts_the_response_by_exactly_it() {
    let start = |latency: f64| {
        let mut cfg = config(Terrain::Flat);
        cfg.actuator = screw(|a| {
            a.latency = latency;
            a.backlash = 0.0;
        });
        let mut plant = Plant::new(cfg, None).unwrap();
        run(&mut plant, 1.0, |_, _| 0.0);
        let tr = run(&mut plant, 1.0, |_, _| 200.0);
        let l0 = tr[0].1;
        tr.iter().find(|x| x.1 > l0 + 1e-3).unwrap().0
    };
    let (a, b) = (start(0.0), start(0.05));
    assert!(
        (b - a - 0.05).abs() < 1.5e-3,
        "1 mm reached at {a} s and {b} s"
    );
}

#[test]
fn the_encoder_quantises_the_length_the_controller_reads() {
    let mut cfg = config(Terrain::Flat);
    cfg.actuator = screw(|a| a.encoder_resolution = 1e-3);
    let mut plant = Plant::new(cfg, None).unwrap();
    run(&mut plant, 0.5, |_, _| 60.0);
    let s = plant.robot(0).piston_length;
    assert!((s * 1e3 - (s * 1e3).round()).abs() < 1e-9, "{s}");
    assert!((s - plant.true_piston_length(0)).abs() <= 0.5e-3 + 1e-12);
}

#[test]
fn the_motion_commands_link_delays_them_and_loses_some() {
    // the time robot 1 has moved 2 mm after all are told to drive at 0.05 m/s
    let moved = |delay: f64, loss: f64| {
        let mut cfg = config(Terrain::Flat);
        cfg.actuator = screw(|_| {});
        cfg.robot.command_delay = delay;
        cfg.robot.command_loss = loss;
        let mut plant = Plant::new(cfg, None).unwrap();
        run(&mut plant, 1.0, |_, _| 0.0);
        let x0 = plant.robot(0).x;
        let dt = plant.config().physics.step;
        for k in 0..2000 {
            for i in 0..3 {
                plant.set_inputs(i, 0.0, 0.05, 0.0);
            }
            plant.step(dt).unwrap();
            if plant.robot(0).x > x0 + 2e-3 {
                return k as f64 * dt;
            }
        }
        f64::INFINITY
    };
    let (a, b) = (moved(0.0, 0.0), moved(0.2, 0.0));
    assert!((b - a - 0.2).abs() < 1.5e-3, "moved at {a} s and {b} s");
    // a lossy link: a command gets through after a few tries, so a little later, never sooner
    let c = moved(0.0, 0.9);
    assert!(c >= a && c.is_finite(), "{a} {c}");
}
