//! Physics checks of the ODE world (release profile: `tests/run`).

use controller::Pid;
use plant_ode::{Ground, LOOKAHEAD_POINTS, Plank, Plant, PlantConfig, Terrain, WheelContact};

const PAPER: [[f64; 2]; 3] = [[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.5]];

/// The paper's rigid robot (no compliant stage: these tests are about the rigid plant; a soft
/// stage lets the payload lag a chassis that starts off, 1 cm after 1 s at 0.08 m/s).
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

fn pids(n: usize) -> Vec<Pid> {
    (0..n)
        .map(|_| Pid {
            force_bias: 21.0,
            ..Default::default()
        })
        .collect()
}

/// Hold every piston at `target` for `seconds`; returns the max payload tilt [deg] over the
/// last `window` seconds.
fn hold(plant: &mut Plant, target: f64, seconds: f64, window: f64, v: f64) -> f64 {
    let mut pid = pids(plant.robot_count());
    let mut worst: f64 = 0.0;
    let dt = 0.001;
    let n = (seconds / dt).round() as usize;
    for k in 0..n {
        for (i, p) in pid.iter_mut().enumerate() {
            let s = plant.robot(i);
            let f = p.update(target, s.piston_length, s.piston_velocity, dt);
            plant.set_inputs(i, f, v, 0.0);
        }
        plant.step(dt).unwrap_or_else(|e| panic!("fault: {e}"));
        if (k as f64) * dt >= seconds - window {
            let (r, p, _) = plant.payload_orientation();
            worst = worst.max(r.hypot(p).to_degrees());
        }
    }
    worst
}

#[test]
fn flat_ground_with_pistons_at_the_mean_keeps_the_payload_level() {
    let mut plant = Plant::new(config(Terrain::Flat), None).unwrap();
    let worst = hold(&mut plant, 0.125, 6.0, 2.0, 0.0);
    let (r, p, _) = plant.payload_orientation();
    eprintln!("final roll {} pitch {} deg", r.to_degrees(), p.to_degrees());
    for i in 0..3 {
        let s = plant.robot(i);
        assert!(
            (s.piston_length - 0.125).abs() < 1e-3,
            "robot {i} length {}",
            s.piston_length
        );
    }
    assert!(worst < 0.01, "payload tilt {worst} deg");
}

#[test]
fn tilted_plane_payload_follows_the_ground() {
    for (roll, pitch) in [(5.0, 0.0), (0.0, 5.0)] {
        let mut plant = Plant::new(
            config(Terrain::Tilted {
                roll_deg: roll,
                pitch_deg: pitch,
            }),
            None,
        )
        .unwrap();
        hold(&mut plant, 0.125, 6.0, 1.0, 0.0);
        let (r, p, _) = plant.payload_orientation();
        assert!(
            (r.to_degrees() - roll).abs() < 0.2,
            "roll {} vs ground {roll}",
            r.to_degrees()
        );
        assert!(
            (p.to_degrees() - pitch).abs() < 0.2,
            "pitch {} vs ground {pitch}",
            p.to_degrees()
        );
        for i in 0..3 {
            let s = plant.robot(i);
            assert!(
                (s.roll.to_degrees() - roll).abs() < 0.3
                    && (s.pitch.to_degrees() - pitch).abs() < 0.3
            );
        }
    }
}

#[test]
fn a_constant_force_drives_the_piston_to_its_stroke_limit() {
    let mut plant = Plant::new(config(Terrain::Flat), None).unwrap();
    let stroke = plant.config().robot.stroke;
    let vmax = plant.config().robot.piston_max_speed;
    let mut max_speed: f64 = 0.0;
    for _ in 0..12_000 {
        for i in 0..3 {
            plant.set_inputs(i, 80.0, 0.0, 0.0);
        }
        plant.step(0.001).unwrap();
        max_speed = max_speed.max(plant.robot(0).piston_velocity);
    }
    for i in 0..3 {
        let s = plant.robot(i);
        assert!(
            (s.piston_length - stroke).abs() < 2e-3,
            "robot {i} at {} m",
            s.piston_length
        );
        assert!(
            s.piston_velocity.abs() < 1e-3,
            "robot {i} still moving at {} m/s",
            s.piston_velocity
        );
    }
    assert!(
        max_speed <= vmax * 1.05,
        "piston ran at {max_speed} m/s, limit {vmax}"
    );
    // and retracting with a negative force reaches 0
    for _ in 0..12_000 {
        for i in 0..3 {
            plant.set_inputs(i, -80.0, 0.0, 0.0);
        }
        plant.step(0.001).unwrap();
    }
    assert!(
        plant.robot(0).piston_length.abs() < 2e-3,
        "{}",
        plant.robot(0).piston_length
    );
}

fn procedural() -> Terrain {
    Terrain::Procedural {
        size_x: 12.0,
        size_y: 6.0,
        center_x: 4.0,
        center_y: 0.0,
        cell: 0.05,
        amplitude: 0.03,
        wavelength: 3.0,
        waves: 6,
        seed: 7,
        flat_radius: 0.0,
        flat_blend: 1.0,
        flat_center: [0.0, 0.0],
        direction_deg: 0.0,
        direction_spread_deg: 180.0,
    }
}

/// Drive the team straight along +x at `v` for `seconds` with heading and lane feedback,
/// pistons held at the mean; returns the IMU trace and checks wheels stay on the ground.
fn drive(seconds: f64, v: f64) -> Vec<(f64, f64)> {
    let mut plant = Plant::new(config(procedural()), None).unwrap();
    let mut pid = pids(3);
    let mut trace = Vec::new();
    let dt = 0.001;
    let lanes: Vec<f64> = PAPER.iter().map(|p| p[1]).collect();
    for k in 0..(seconds / dt) as usize {
        let go = if k as f64 * dt > 2.0 { v } else { 0.0 };
        for i in 0..3 {
            let s = plant.robot(i);
            let f = pid[i].update(0.125, s.piston_length, s.piston_velocity, dt);
            let omega = -2.0 * s.yaw - 2.0 * (s.y - lanes[i]);
            plant.set_inputs(i, f, go, omega);
        }
        plant
            .step(dt)
            .unwrap_or_else(|e| panic!("fault at step {k}: {e}"));
        trace.push(plant.imu());
        if k % 100 == 0 {
            for i in 0..3 {
                // wheel centres one radius (0.05 m) above the ground: sunk by at most 2 mm,
                // and, once dropped onto the ground (1 s), at least three of four wheels touching
                // (within 1 cm)
                let mut touching = 0;
                for w in plant.wheel_positions(i) {
                    let gap = w[2] - plant.ground().height(w[0], w[1]) - 0.05;
                    assert!(
                        gap > -0.002,
                        "robot {i} wheel sank {} mm into the ground at t = {}",
                        -gap * 1e3,
                        plant.time()
                    );
                    touching += (gap < 0.01) as usize;
                }
                assert!(
                    plant.time() < 1.0 || touching >= 3,
                    "robot {i} has {touching} wheels on the ground at t = {}",
                    plant.time()
                );
            }
        }
    }
    let p = plant.payload_position();
    assert!(
        p[0] > v * (seconds - 2.0) * 0.8,
        "team only reached x = {}",
        p[0]
    );
    trace
}

#[test]
fn team_drives_60_s_over_the_heightfield_without_blowing_up_or_dropping_the_payload() {
    let trace = drive(60.0, 0.08);
    let max = trace.iter().map(|(r, p)| r.hypot(*p)).fold(0.0, f64::max);
    assert!(
        max.to_degrees() > 0.1,
        "terrain should tilt the uncontrolled payload"
    );
    assert!(max.to_degrees() < 20.0);
}

#[test]
fn same_seed_gives_bit_identical_sensor_traces() {
    let a = drive(5.0, 0.08);
    let b = drive(5.0, 0.08);
    assert_eq!(a.len(), b.len());
    assert!(
        a.iter()
            .zip(&b)
            .all(|(x, y)| x.0.to_bits() == y.0.to_bits() && x.1.to_bits() == y.1.to_bits())
    );
}

#[test]
fn png_heightmap_terrain_is_read_like_gazebo() {
    // a 5 x 3 grayscale image, 50 gray levels per column (x) plus 20 per row: row 0 must be
    // the +y edge (as Gazebo reads a heightmap image), column 0 the -x edge
    let d = std::env::temp_dir().join(format!("levelsim-png-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let path = d.join("ramp.png");
    let (w, h) = (5u32, 3u32);
    let mut px = Vec::new();
    for row in 0..h {
        for x in 0..w {
            px.push((50 * x + 20 * row) as u8);
        }
    }
    let f = std::fs::File::create(&path).unwrap();
    let mut enc = png::Encoder::new(std::io::BufWriter::new(f), w, h);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Eight);
    enc.write_header().unwrap().write_image_data(&px).unwrap();
    let t = Terrain::Png {
        path: "ramp.png".into(),
        size_x: 2.0,
        size_y: 1.0,
        height: 0.2,
        center_x: 0.0,
        center_y: 0.0,
    };
    let g = t.ground(Some(&d)).unwrap();
    let gray = |v: f64| 0.2 * v / 255.0;
    // corners: row 0 at y = +0.5, row 2 at y = -0.5; column 0 at x = -1, column 4 at x = +1
    assert!((g.height(-1.0, 0.5) - gray(0.0)).abs() < 1e-12);
    assert!((g.height(1.0, 0.5) - gray(200.0)).abs() < 1e-12);
    assert!((g.height(-1.0, -0.5) - gray(40.0)).abs() < 1e-12);
    assert!((g.height(1.0, -0.5) - gray(240.0)).abs() < 1e-12);
    // the middle row and column
    assert!((g.height(0.0, 0.0) - gray(120.0)).abs() < 1e-12);
    // between grid points (x = -0.75, y = 0.25: the middle of the first cell), on this
    // planar image any interpolation gives the mean of the cell's corners 0, 50, 20, 70
    assert!((g.height(-0.75, 0.25) - gray(35.0)).abs() < 1e-12);
    // and a missing file is an error naming it
    let bad = Terrain::Png {
        path: "nope.png".into(),
        size_x: 1.0,
        size_y: 1.0,
        height: 1.0,
        center_x: 0.0,
        center_y: 0.0,
    };
    let e = bad.ground(Some(&d)).unwrap_err().to_string();
    assert!(e.contains("nope.png"), "{e}");
}

#[test]
fn imu_is_sampled_at_its_rate_and_held_between_samples() {
    let trace = drive(3.0, 0.08);
    let mut changes = 0;
    for k in 1..trace.len() {
        if (k + 1) % 20 == 0 {
            if trace[k] != trace[k - 1] {
                changes += 1;
            }
        } else {
            assert_eq!(
                trace[k],
                trace[k - 1],
                "IMU changed between samples at step {k}"
            );
        }
    }
    assert!(changes > 50, "only {changes} of 150 samples changed");
}

/// A saved `PlantState` restores bit for bit: read back at once it is the same state, and
/// the world continues from it exactly as it did the first time (ODE's quaternion
/// renormalisation on `dBodySetQuaternion` is made idempotent by the plant); with wheel bodies
/// and with ray wheels (whose state is the chassis' alone).
#[test]
fn plant_state_restores_bit_for_bit() {
    for wheels in [WheelContact::Smooth, WheelContact::Ray] {
        let mut cfg = config(procedural());
        cfg.physics.wheel_contact = wheels;
        restores_bit_for_bit(cfg);
    }
}

fn restores_bit_for_bit(cfg: PlantConfig) {
    let mut plant = Plant::new(cfg.clone(), None).unwrap();
    let drive = |p: &mut Plant, steps: usize| -> Vec<u64> {
        let mut bits = Vec::new();
        for _ in 0..steps {
            for i in 0..3 {
                p.set_inputs(i, 25.0 + i as f64, 0.05, 0.01 * i as f64);
            }
            p.step(0.001).unwrap();
            let st = p.save();
            bits.extend(st.bodies.iter().flatten().map(|x| x.to_bits()));
        }
        bits
    };
    drive(&mut plant, 500);
    let saved = plant.save();
    plant.restore(&saved).unwrap();
    assert_eq!(plant.save(), saved, "read back at once: the same state");
    let first = drive(&mut plant, 300);
    plant.restore(&saved).unwrap();
    let again = drive(&mut plant, 300);
    assert!(
        first == again,
        "the continuation from a restored state differs"
    );
    // and into a second world built from the same configuration
    let mut other = Plant::new(cfg, None).unwrap();
    other.restore(&saved).unwrap();
    assert!(
        drive(&mut other, 300) == first,
        "a fresh world restored from the state differs"
    );
    // a state of another plant is refused
    let mut wrong = saved.clone();
    wrong.bodies.pop();
    assert!(other.restore(&wrong).is_err());
}

/// ODE's own error paths: a mass ODE refuses, and a world whose step trips one of ODE's
/// internal assertions, come back as errors with ODE's message instead of aborting the
/// process (ODE's default handlers abort); the poisoned world is never stepped again.
#[test]
fn ode_internal_errors_are_faults_not_aborts() {
    use nalgebra::{Rotation3, Vector3};
    use plant_ode::ode::Ode;
    let mut ode = Ode::new(9.81, 20, 0.001, 1);
    let e = ode
        .add_body_box(
            -1.0,
            [0.1, 0.1, 0.1],
            Vector3::zeros(),
            &Rotation3::identity(),
        )
        .unwrap_err();
    assert!(e.contains("dMassCheck") || e.contains("mass"), "{e}");
    assert!(ode.is_poisoned());
    assert!(ode.step().is_err(), "a poisoned world is not stepped");
    drop(ode);

    // a spin so fast that the integrated quaternion overflows: ODE asserts in its step
    let mut ode = Ode::new(9.81, 20, 0.001, 1);
    let b = ode
        .add_body_box(
            1.0,
            [0.1, 0.1, 0.1],
            Vector3::zeros(),
            &Rotation3::identity(),
        )
        .unwrap();
    let mut s = ode.body_state(b);
    s[10] = 1e300;
    s[11] = -1e300;
    ode.set_body_state(b, &s);
    let e = ode.step().unwrap_err();
    assert!(e.contains("ODE error"), "{e}");
    assert!(ode.is_poisoned());
    // the next world in this process is unaffected
    let mut fresh = Ode::new(9.81, 20, 0.001, 1);
    fresh
        .add_body_box(
            1.0,
            [0.1, 0.1, 0.1],
            Vector3::zeros(),
            &Rotation3::identity(),
        )
        .unwrap();
    fresh.step().unwrap();
}

/// A 16-bit grayscale PNG keeps its 16 bits: heights come back within 1/65535 of the range
/// (with 8 bits they would be stairs of 1/256).
#[test]
fn sixteen_bit_png_round_trip() {
    let d = tempfile_dir("png16");
    let path = d.join("fine.png");
    let (w, h) = (257u32, 3u32);
    // a ramp that steps by 255 levels of 65535 per column: 8 bits could not tell them apart
    let levels: Vec<u16> = (0..w).map(|x| (x * 255) as u16).collect();
    let mut data = Vec::new();
    for _ in 0..h {
        for l in &levels {
            data.extend_from_slice(&l.to_be_bytes());
        }
    }
    let f = std::fs::File::create(&path).unwrap();
    let mut enc = png::Encoder::new(std::io::BufWriter::new(f), w, h);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Sixteen);
    enc.write_header().unwrap().write_image_data(&data).unwrap();
    let height = 0.25;
    let t = Terrain::Png {
        path: "fine.png".into(),
        size_x: 12.8,
        size_y: 1.0,
        height,
        center_x: 0.0,
        center_y: 0.0,
    };
    let g = t.ground(Some(&d)).unwrap();
    let dx = 12.8 / (w - 1) as f64;
    let mut distinct = std::collections::HashSet::new();
    for (i, l) in levels.iter().enumerate() {
        let x = -6.4 + i as f64 * dx;
        let want = height * f64::from(*l) / 65535.0;
        let got = g.height(x, 0.0);
        assert!(
            (got - want).abs() <= height / 65535.0,
            "column {i}: {got} vs {want}"
        );
        distinct.insert(got.to_bits());
    }
    assert_eq!(distinct.len(), levels.len(), "every column its own height");
}

fn tempfile_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("levelsim-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Where robot `i`'s look-ahead rays land: `distances[k]` ahead of the chassis centre along
/// its horizontal heading.
fn ray_points(plant: &Plant, i: usize) -> [(f64, f64); LOOKAHEAD_POINTS] {
    let pose = plant.robot_pose(i);
    let x = pose.rotation * nalgebra::Vector3::x();
    let h = nalgebra::Vector2::new(x.x, x.y).normalize();
    let d = plant.config().lookahead.distances;
    let c = pose.translation.vector;
    std::array::from_fn(|k| (c.x + h.x * d[k], c.y + h.y * d[k]))
}

/// Largest twist `|h00 + h11 - h01 - h10| / 2` of a grid cell: how far a surface of two
/// triangles per cell (ODE's heightfield) can lie from the bilinear one through the same
/// samples, anywhere.
fn grid_twist(g: &Ground) -> f64 {
    let Ground::Grid(g) = g else { return 0.0 };
    let mut m: f64 = 0.0;
    for j in 0..g.ny - 1 {
        for i in 0..g.nx - 1 {
            let at = |a: usize, b: usize| g.h[b * g.nx + a];
            m = m.max((at(i, j) + at(i + 1, j + 1) - at(i + 1, j) - at(i, j + 1)).abs() / 2.0);
        }
    }
    m
}

/// Look-ahead rays read the ground: exactly on planes and planks, and on a heightfield within
/// the grid's interpolation error of the terrain's own (bilinear) height; while the team drives,
/// and reverses, every sample lands where the heading points.
#[test]
fn lookahead_rays_read_the_ground() {
    let tilted = Terrain::Tilted {
        roll_deg: 4.0,
        pitch_deg: -6.0,
    };
    let planks = Terrain::Planks {
        planks: vec![Plank {
            x: 0.8,
            y: 0.5,
            z: 0.05,
            length: 2.0,
            width: 1.5,
            pitch_deg: -5.0,
            roll_deg: 0.0,
        }],
    };
    for (name, terrain) in [
        ("tilted", tilted),
        ("planks", planks),
        ("grid", procedural()),
    ] {
        let mut cfg = config(terrain);
        cfg.lookahead.distances = [0.0, 0.2, 0.4, 0.6];
        cfg.start = [0.0, 0.0, 30.0];
        let mut plant = Plant::new(cfg, None).unwrap();
        let tol = 1e-6 + grid_twist(plant.ground());
        let mut worst: f64 = 0.0;
        let mut pid = pids(3);
        let dt = 0.02;
        for step in 0..200 {
            // forward at 30 deg, then backwards: the rays point along the travel direction
            let (v, w) = if step < 100 { (0.1, 0.0) } else { (-0.08, 0.0) };
            for (i, p) in pid.iter_mut().enumerate() {
                let s = plant.robot(i);
                let f = p.update(0.125, s.piston_length, s.piston_velocity, dt);
                plant.set_inputs(i, f, v, w);
            }
            plant.step(dt).unwrap_or_else(|e| panic!("{name}: {e}"));
            for i in 0..3 {
                let s = plant.robot(i);
                assert!(
                    s.lookahead_ok,
                    "{name}: robot {i} lost its sample at step {step}"
                );
                let mut pts = ray_points(&plant, i);
                if v < 0.0 {
                    // reversing: the rays look behind
                    let c = plant.robot_pose(i).translation.vector;
                    for p in &mut pts {
                        *p = (2.0 * c.x - p.0, 2.0 * c.y - p.1);
                    }
                }
                for (k, &(x, y)) in pts.iter().enumerate() {
                    let e = (s.lookahead[k] - plant.ground().height(x, y)).abs();
                    worst = worst.max(e);
                }
            }
        }
        eprintln!("{name}: largest ray error {worst:.2e} m (bound {tol:.2e} m)");
        assert!(
            worst <= tol,
            "{name}: ray height off by {worst} m (bound {tol} m)"
        );
    }
}

/// Noise has the configured spread; dropout windows and a dropout probability clear
/// `lookahead_ok` and hold the last heights; a plant without the sensor reports nothing.
#[test]
fn lookahead_noise_and_dropouts() {
    let mut cfg = config(Terrain::Flat);
    cfg.lookahead.noise = 0.01;
    cfg.lookahead.dropout = vec![[0.5, 0.7]];
    cfg.lookahead.dropout_probability = 0.2;
    let mut plant = Plant::new(cfg.clone(), None).unwrap();
    let (mut sum2, mut n, mut lost, mut in_window_ok) = (0.0, 0usize, 0usize, 0usize);
    let mut pid = pids(3);
    let dt = 0.02;
    for step in 0..500 {
        let before: Vec<_> = (0..3).map(|i| plant.robot(i).lookahead).collect();
        for (i, p) in pid.iter_mut().enumerate() {
            let s = plant.robot(i);
            let f = p.update(0.125, s.piston_length, s.piston_velocity, dt);
            plant.set_inputs(i, f, 0.0, 0.0);
        }
        plant.step(dt).unwrap();
        // the sample is taken at the step's last physics step, at the plant's time
        let t = plant.time();
        for (i, b) in before.iter().enumerate() {
            let s = plant.robot(i);
            if s.lookahead_ok {
                if (0.5..0.7).contains(&t) {
                    in_window_ok += 1;
                }
                for h in s.lookahead {
                    sum2 += h * h;
                    n += 1;
                }
            } else {
                lost += 1;
                assert_eq!(
                    &s.lookahead, b,
                    "a lost sample holds the last heights (step {step})"
                );
            }
        }
    }
    let sd = (sum2 / n as f64).sqrt();
    eprintln!("noise sd {sd:.4} m over {n} heights, {lost} of 1500 samples lost");
    assert!((0.009..0.011).contains(&sd), "noise sd {sd}");
    // 20 % of 1500, plus the window's 10 samples per robot
    assert!((230..=370).contains(&lost), "{lost} samples lost");
    assert_eq!(in_window_ok, 0, "a sample inside a dropout window");
    cfg.lookahead.enabled = false;
    let plant = Plant::new(cfg, None).unwrap();
    assert!(!plant.robot(0).lookahead_ok);
}

/// The heights the viewers place robots and plates at (`RobotSpec::chassis_centre_height`,
/// `plate_centre_above_chassis`) are the world's: on flat ground at rest, and with the pistons
/// at several lengths.
#[test]
fn robot_geometry_heights_match_the_world() {
    let mut plant = Plant::new(config(Terrain::Flat), None).unwrap();
    for target in [0.125, 0.05, 0.2] {
        hold(&mut plant, target, 3.0, 0.1, 0.0);
        for i in 0..3 {
            let spec = &plant.config().robot;
            let pose = plant.robot_pose(i);
            let len = plant.robot(i).piston_length;
            // the chassis sinks into the soft contacts by about a millimetre
            let cz = pose.translation.vector.z;
            assert!(
                (cz - spec.chassis_centre_height()).abs() < 3e-3,
                "robot {i}: chassis at {cz} m, geometry says {}",
                spec.chassis_centre_height()
            );
            let local = pose.inverse_transform_point(&plant.plate_position(i).into());
            let want = spec.plate_centre_above_chassis(len);
            assert!(
                (local.z - want).abs() < 1e-3 && local.x.hypot(local.y) < 1e-3,
                "robot {i} at length {len}: plate at {local} in the chassis frame, geometry says z = {want}"
            );
        }
    }
}

/// Worlds step on threads at once (each its own QuickStep seed, per thread, no lock) exactly as
/// each alone: the payload's pose after 2 s of driving over rough ground, bit for bit.
#[test]
fn worlds_on_two_threads_at_once_step_as_each_alone() {
    fn run(seed: u64) -> Vec<[u64; 6]> {
        let mut cfg = config(procedural());
        cfg.physics.seed = seed;
        let mut plant = Plant::new(cfg, None).unwrap();
        let mut pid = pids(plant.robot_count());
        let mut poses = Vec::new();
        for _ in 0..1000 {
            for (i, p) in pid.iter_mut().enumerate() {
                let s = plant.robot(i);
                let f = p.update(0.125, s.piston_length, s.piston_velocity, 0.002);
                plant.set_inputs(i, f, 0.15, 0.0);
            }
            plant.step(0.002).unwrap();
            let p = plant.payload_pose();
            let (r, q, y) = plant.payload_orientation();
            let t = p.translation.vector;
            poses.push([t.x, t.y, t.z, r, q, y].map(f64::to_bits));
        }
        poses
    }
    let alone = [run(3), run(4)];
    for _ in 0..3 {
        let both = std::thread::scope(|s| {
            let a = s.spawn(|| run(3));
            let b = s.spawn(|| run(4));
            [a.join().unwrap(), b.join().unwrap()]
        });
        assert!(
            both == alone,
            "a world on a thread beside another stepped differently"
        );
    }
    assert!(
        alone[0] != alone[1],
        "two seeds, one trajectory: the seed is not used"
    );
}

/// The MEMS IMU (Mahony, a latency and a lossy link), the DC-screw drives (lag, latency,
/// backlash) and the motion commands' lossy, delayed link restore bit for bit too: their queues, filters and bias processes are in the
/// state.
#[test]
fn plant_state_with_the_device_models_restores_bit_for_bit() {
    let mut cfg = config(procedural());
    cfg.imu.model = plant_ode::ImuModel::Mems;
    cfg.imu.filter = plant_ode::ImuFilter::Mahony;
    cfg.imu.rate = 200.0;
    cfg.imu.latency = 0.02;
    cfg.imu.link_loss = 0.1;
    cfg.actuator.model = plant_ode::ActuatorModel::DcScrew;
    cfg.robot.command_delay = 0.01;
    cfg.robot.command_loss = 0.2;
    restores_bit_for_bit(cfg.clone());
    // and the IMU's readings continue the same way
    let mut plant = Plant::new(cfg, None).unwrap();
    let run = |p: &mut Plant| -> Vec<u64> {
        (0..400)
            .flat_map(|_| {
                for i in 0..3 {
                    p.set_inputs(i, 30.0, 0.05, 0.0);
                }
                p.step(0.001).unwrap();
                let (r, q) = p.imu();
                [r.to_bits(), q.to_bits(), p.robot(0).piston_length.to_bits()]
            })
            .collect()
    };
    run(&mut plant);
    let saved = plant.save();
    let a = run(&mut plant);
    plant.restore(&saved).unwrap();
    assert!(
        a == run(&mut plant),
        "the IMU or a drive continued otherwise"
    );
}
