//! The physical laws the wheel-ground contact and the pistons claim (README, "The plant's
//! physics"): a parked robot holds on a slope below atan(mu) and slides above it, turning in
//! place takes the skid-steer's scrub torque, and a piston loaded past its force cap
//! back-drives to its stop. The slopes are sampled terrain (a 16-bit PNG ramp), so the wheels
//! touch it through the smooth contact; the turn is on a flat sampled terrain. Every law is
//! checked for both wheel models: wheel bodies on hinge motors (`smooth`) and wheels without
//! bodies (`ray`), and a ray-wheeled team drives its commanded speed and turns.

use controller::Pid;
use plant_ode::{Plant, PlantConfig, Terrain, WheelContact};

/// The wheel models every law is checked for.
const WHEELS: [WheelContact; 2] = [WheelContact::Smooth, WheelContact::Ray];

const PAPER: [[f64; 2]; 3] = [[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.5]];
const DT: f64 = 0.002;

/// A `size` x `size` m ramp rising along +x at `slope_deg` (or flat for 0), as a 16-bit PNG in a
/// fresh folder; the terrain refers to it.
fn ramp(name: &str, slope_deg: f64, size: f64) -> (std::path::PathBuf, Terrain) {
    let d = std::env::temp_dir().join(format!("levelsim-wheels-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let n = (size / 0.05).round() as u32 + 1;
    let height = (size * slope_deg.to_radians().tan()).max(0.01);
    let mut data = Vec::new();
    for _ in 0..n {
        for x in 0..n {
            let level = if slope_deg == 0.0 {
                0
            } else {
                (f64::from(x) / f64::from(n - 1) * 65535.0).round() as u16
            };
            data.extend_from_slice(&level.to_be_bytes());
        }
    }
    let f = std::fs::File::create(d.join("ramp.png")).unwrap();
    let mut enc = png::Encoder::new(std::io::BufWriter::new(f), n, n);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Sixteen);
    enc.write_header().unwrap().write_image_data(&data).unwrap();
    let t = Terrain::Png {
        path: "ramp.png".into(),
        size_x: size,
        size_y: size,
        height,
        center_x: 0.0,
        center_y: 0.0,
    };
    (d, t)
}

fn config(terrain: Terrain, yaw_deg: f64, wheels: WheelContact) -> PlantConfig {
    let mut cfg = PlantConfig {
        terrain: terrain.into(),
        robots: PAPER.to_vec(),
        robot: Default::default(),
        payload: Default::default(),
        imu: Default::default(),
        actuator: Default::default(),
        lookahead: Default::default(),
        physics: preset("default"),
        start: [0.0, 0.0, yaw_deg],
        initial_length: 0.125,
        faults: Default::default(),
        limits: Default::default(),
    };
    cfg.physics.wheel_contact = wheels;
    cfg
}

/// Step `seconds` with every piston held at its initial length by a PID (`force_max` [N]) and
/// every robot commanded (v, omega).
fn run(plant: &mut Plant, seconds: f64, force_max: f64, v: f64, omega: f64) {
    let targets = vec![0.125; plant.robot_count()];
    run_to(plant, &targets, seconds, force_max, v, omega);
}

/// [`run`] with piston `i` held at `targets[i]` [m].
fn run_to(plant: &mut Plant, targets: &[f64], seconds: f64, force_max: f64, v: f64, omega: f64) {
    let mut pid: Vec<Pid> = (0..plant.robot_count())
        .map(|_| Pid {
            force_bias: 21.0_f64.min(force_max),
            force_max,
            ..Default::default()
        })
        .collect();
    for _ in 0..(seconds / DT).round() as usize {
        for (i, p) in pid.iter_mut().enumerate() {
            let s = plant.robot(i);
            let f = p.update(targets[i], s.piston_length, s.piston_velocity, DT);
            plant.set_inputs(i, f, v, omega);
        }
        plant.step(DT).unwrap_or_else(|e| panic!("fault: {e}"));
    }
}

fn positions(plant: &Plant) -> Vec<[f64; 2]> {
    (0..plant.robot_count())
        .map(|i| {
            let s = plant.robot(i);
            [s.x, s.y]
        })
        .collect()
}

/// Largest chassis displacement [m] over `seconds` of standing still on a slope rising along
/// world +x, after 4 s in which the pistons level the payload. The team is compact along the
/// slope (0.3 m, so 8 cm of height at 15 deg, inside the stroke) whatever its heading.
/// `wheel_mu` is the wheels' own coefficient (the contact's is its geometric mean with the
/// terrain's 1).
fn creep(
    physics: &str,
    wheels: WheelContact,
    slope_deg: f64,
    yaw_deg: f64,
    wheel_mu: f64,
    seconds: f64,
) -> f64 {
    let (d, t) = ramp(
        &format!("{physics}-{wheels:?}-{slope_deg}-{yaw_deg}-{wheel_mu}"),
        slope_deg,
        6.0,
    );
    let mut cfg = config(t, yaw_deg, wheels);
    cfg.robot.wheel_mu = wheel_mu;
    cfg.physics = plant_ode::PhysicsSpec {
        wheel_contact: wheels,
        ..preset(physics)
    };
    // payload frame: x along the heading; up the slope is payload +x at yaw 0, -y at yaw 90;
    // a payload 0.6 m along the slope, so that its level edges stay clear of the ground
    let t = cfg.payload.size[2];
    (cfg.robots, cfg.payload.size) = if yaw_deg == 0.0 {
        (
            vec![[-0.15, 0.4], [-0.15, -0.4], [0.15, 0.0]],
            [0.6, 1.1, t],
        )
    } else {
        (vec![[0.4, 0.15], [-0.4, 0.15], [0.0, -0.15]], [1.1, 0.6, t])
    };
    let mut plant = Plant::new(cfg, Some(&d)).unwrap();
    // level: each piston shorter by its ground's height above the team's mean
    let h: Vec<f64> = (0..3)
        .map(|i| {
            let s = plant.robot(i);
            plant.ground().height(s.x, s.y)
        })
        .collect();
    let mean = h.iter().sum::<f64>() / 3.0;
    let targets: Vec<f64> = h.iter().map(|h| 0.125 - (h - mean)).collect();
    run_to(&mut plant, &targets, 4.0, 60.0, 0.0, 0.0);
    let before = positions(&plant);
    run_to(&mut plant, &targets, seconds, 60.0, 0.0, 0.0);
    let after = positions(&plant);
    for i in 0..3 {
        let s = plant.robot(i);
        eprintln!(
            "robot {i}: wheels {:.5} {:.5} rad/s, v {:.6} {:.6} m/s",
            s.wheel_left, s.wheel_right, s.vx, s.vy
        );
    }
    before
        .iter()
        .zip(&after)
        .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]))
        .fold(0.0, f64::max)
}

/// The physics preset `name` (the scenario layer's `[physics] fidelity`, same table).
fn preset(name: &str) -> plant_ode::PhysicsSpec {
    let &(_, step, iterations, sor) = plant_ode::config::PRESETS
        .iter()
        .find(|p| p.0 == name)
        .unwrap();
    plant_ode::PhysicsSpec {
        step,
        iterations,
        sor,
        ..Default::default()
    }
}

/// Parked on a 15 deg slope with mu 1 (atan(mu) = 45 deg), facing up the slope and across it:
/// wheels at rest stick (their slip compliance scales with their rolling speed, zero here).
/// At the `reference` preset: QuickStep's unconverged rows let a robot on wheel bodies creep at
/// coarser settings (README, "The plant's physics": 7.1 mm in 10 s at `default`); on ray wheels
/// (no hinge rows) it holds at `default` too.
#[test]
fn parked_on_a_15_deg_slope_a_robot_creeps_less_than_1_mm_in_10_s() {
    // ray wheels also at `default` (0.3 mm measured; wheel bodies creep 7.1 mm there)
    let cases = [
        (WheelContact::Smooth, "reference"),
        (WheelContact::Ray, "reference"),
        (WheelContact::Ray, "default"),
    ];
    for (wheels, physics) in cases {
        for yaw in [0.0, 90.0] {
            let c = creep(physics, wheels, 15.0, yaw, 1.0, 10.0);
            eprintln!(
                "{wheels:?} at {physics}, heading {yaw} deg: creep {:.4} mm in 10 s",
                c * 1e3
            );
            assert!(
                c < 1e-3,
                "{wheels:?} at {physics}, heading {yaw} deg: crept {c} m in 10 s"
            );
        }
    }
}

/// Past atan(mu) the same team slides: mu 0.2 and 0.25 (atan = 14 deg) on the 15 deg slope
/// (measured: about 1 m and 0.58 m in 1.5 s); at mu 0.5 (27 deg) and 1 it holds (4 cm and 2
/// cm of settling). tan 15 deg = 0.27 lies between 0.25 and 0.5, so a contact whose mu came
/// out halved or doubled fails one side. A contact's mu is the geometric mean of its two
/// surfaces' (the terrain's is 1), so the wheels get 0.04, 0.0625, 0.25 and 1. Sliding robots
/// soon tear the payload off a plate (a fault, which ends the sliding runs), so the test
/// watches the first 1.5 s; a holding team must not fault at all.
#[test]
fn past_atan_mu_a_parked_robot_slides() {
    for (wheels, wheel_mu, slides) in WHEELS.into_iter().flat_map(|w| {
        [
            (w, 0.04, true),
            (w, 0.0625, true),
            (w, 0.25, false),
            (w, 1.0, false),
        ]
    }) {
        let (d, t) = ramp(&format!("slide-{wheels:?}-{wheel_mu}"), 15.0, 6.0);
        let mut cfg = config(t, 90.0, wheels);
        cfg.robot.wheel_mu = wheel_mu;
        let size_z = cfg.payload.size[2];
        (cfg.robots, cfg.payload.size) = (
            vec![[0.4, 0.15], [-0.4, 0.15], [0.0, -0.15]],
            [1.1, 0.6, size_z],
        );
        let mut plant = Plant::new(cfg, Some(&d)).unwrap();
        let start = positions(&plant);
        let mut pid: Vec<Pid> = (0..3)
            .map(|_| Pid {
                force_bias: 21.0,
                force_max: 60.0,
                ..Default::default()
            })
            .collect();
        'run: for k in 0..(1.5 / DT).round() as usize {
            for (i, p) in pid.iter_mut().enumerate() {
                let s = plant.robot(i);
                let f = p.update(0.125, s.piston_length, s.piston_velocity, DT);
                plant.set_inputs(i, f, 0.0, 0.0);
            }
            if let Err(f) = plant.step(DT) {
                assert!(
                    slides,
                    "{wheels:?} mu {wheel_mu}: a fault at {:.3} s while it should hold: {f}",
                    k as f64 * DT
                );
                break 'run;
            }
        }
        // downhill is world -x
        let moved = start
            .iter()
            .zip(positions(&plant))
            .map(|(a, b)| a[0] - b[0])
            .fold(f64::NEG_INFINITY, f64::max);
        eprintln!(
            "{wheels:?}: contact mu {:.2} on 15 deg: slid {moved:.4} m downhill in 1.5 s",
            wheel_mu.sqrt()
        );
        if slides {
            // (sin 15 - 0.2 cos 15) g = 0.64 m/s2: 0.7 m in 1.5 s if nothing held it
            assert!(
                moved > 0.3,
                "{wheels:?} mu {wheel_mu}: moved only {moved} m"
            );
        } else {
            // settling onto the slope from the start pose only (the creep test measures the
            // standing still)
            assert!(moved < 0.05, "{wheels:?} mu {wheel_mu}: moved {moved} m");
        }
    }
}

/// Yaw rate [rad/s] of each robot turning in place (v = 0, omega = 0.5 rad/s) on flat
/// sampled ground with the wheel motors' torque limited to `torque` [N m], over 0.7 s after
/// 0.5 s (turning robots also shift a little, and the payload couples them: a longer turn
/// slides the payload off a plate).
fn turn_rates(torque: f64, wheels: WheelContact) -> Vec<f64> {
    let (d, t) = ramp(&format!("flat-{wheels:?}-{torque}"), 0.0, 6.0);
    let mut cfg = config(t, 0.0, wheels);
    cfg.robot.wheel_torque = torque;
    let mut plant = Plant::new(cfg, Some(&d)).unwrap();
    run(&mut plant, 0.5, 60.0, 0.0, 0.5);
    let yaw0: Vec<f64> = (0..3).map(|i| plant.robot(i).yaw).collect();
    run(&mut plant, 0.7, 60.0, 0.0, 0.5);
    (0..3)
        .map(|i| {
            let mut dy = plant.robot(i).yaw - yaw0[i];
            dy = (dy + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            dy / 0.7
        })
        .collect()
}

/// The scrub estimate: a skid-steer turning in place slides every wheel sideways at the
/// Coulomb limit (mu N, friction box) at lever arm a = wheelbase / 2, so the wheels' driving
/// forces at lever arm b = track / 2 must make mu W a: each of the four wheel motors needs
/// tau = mu W a r / (4 b), W the robot's whole normal load (its own weight plus its lever-rule
/// share of the payload). With a torque cap 20 % below the estimate the robot must not turn;
/// 20 % above it, it must.
#[test]
fn turning_in_place_takes_the_scrub_friction_torque() {
    let cfg = config(Terrain::Flat, 0.0, WheelContact::Smooth);
    let rb = &cfg.robot;
    let g = cfg.physics.gravity;
    let own = rb.mass + 4.0 * rb.wheel_mass + rb.rod_mass + rb.plate_mass;
    // lever rule: barycentric coordinates of the payload centre (0, 0) in the triangle
    let [a, b, c] = PAPER;
    let det = (b[1] - c[1]) * (a[0] - c[0]) + (c[0] - b[0]) * (a[1] - c[1]);
    let l1 = ((b[1] - c[1]) * (0.0 - c[0]) + (c[0] - b[0]) * (0.0 - c[1])) / det;
    let l2 = ((c[1] - a[1]) * (0.0 - c[0]) + (a[0] - c[0]) * (0.0 - c[1])) / det;
    let shares = [l1, l2, 1.0 - l1 - l2];
    let estimate: Vec<f64> = shares
        .iter()
        .map(|s| {
            let w = (own + s * cfg.payload.mass) * g;
            rb.wheel_mu * w * (rb.wheelbase / 2.0) * rb.wheel_radius / (4.0 * rb.track / 2.0)
        })
        .collect();
    eprintln!("scrub torque estimate per wheel: {estimate:.3?} N m");
    let (lo, hi) = (
        estimate.iter().cloned().fold(f64::INFINITY, f64::min),
        estimate.iter().cloned().fold(0.0, f64::max),
    );
    for wheels in WHEELS {
        let stalled = turn_rates(0.8 * lo, wheels);
        let turning = turn_rates(1.2 * hi, wheels);
        eprintln!("{wheels:?}: yaw rates at 0.8 x: {stalled:.3?}, at 1.2 x: {turning:.3?} rad/s");
        for (i, w) in stalled.iter().enumerate() {
            assert!(
                w.abs() < 0.05,
                "{wheels:?}: robot {i} turned at {w} rad/s below the estimate"
            );
        }
        for (i, w) in turning.iter().enumerate() {
            assert!(
                *w > 0.1,
                "{wheels:?}: robot {i} turned only at {w} rad/s above the estimate"
            );
        }
    }
}

/// A piston whose force cap is below its load back-drives to its lower stop (no brake holds
/// it); with the cap above the load it holds its length.
#[test]
fn a_piston_loaded_past_its_force_cap_back_drives_to_its_stop() {
    let (d, t) = ramp("cap", 0.0, 6.0);
    for wheels in WHEELS {
        let mut plant = Plant::new(config(t.clone(), 0.0, wheels), Some(&d)).unwrap();
        // each piston carries its share of the 5 kg payload plus its plate: about 15-25 N
        run(&mut plant, 3.0, 8.0, 0.0, 0.0);
        for i in 0..3 {
            let l = plant.robot(i).piston_length;
            assert!(
                l < 0.01,
                "{wheels:?}: robot {i}: length {l} m with an 8 N cap"
            );
        }
        let mut plant = Plant::new(config(t.clone(), 0.0, wheels), Some(&d)).unwrap();
        run(&mut plant, 3.0, 60.0, 0.0, 0.0);
        for i in 0..3 {
            let l = plant.robot(i).piston_length;
            assert!(
                (l - 0.125).abs() < 1e-3,
                "{wheels:?}: robot {i}: length {l} m with a 60 N cap"
            );
        }
    }
}

/// The team's chassis speeds along their headings and yaw rates, averaged over `seconds` after
/// 1 s of driving at (v, omega) from rest, pistons held.
fn drive(
    cfg: PlantConfig,
    dir: Option<&std::path::Path>,
    v: f64,
    omega: f64,
    seconds: f64,
) -> Vec<[f64; 2]> {
    let mut plant = Plant::new(cfg, dir).unwrap();
    run(&mut plant, 1.0, 60.0, v, omega);
    let a: Vec<_> = (0..3).map(|i| plant.robot(i)).collect();
    run(&mut plant, seconds, 60.0, v, omega);
    (0..3)
        .map(|i| {
            let b = plant.robot(i);
            let yaw = 0.5 * (a[i].yaw + b.yaw);
            let dist = (b.x - a[i].x) * yaw.cos() + (b.y - a[i].y) * yaw.sin();
            let mut dy = b.yaw - a[i].yaw;
            dy = (dy + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            [dist / seconds, dy / seconds]
        })
        .collect()
}

/// A team on ray wheels drives at its commanded speed (0.1 m/s, within 1 %) on a flat plane
/// (ODE's sphere-plane collider) and on flat sampled ground (the smooth contact), and turns
/// (0.1 m/s and 0.2 rad/s: the same yaw rate as on wheel bodies within 20 %).
#[test]
fn a_ray_wheeled_team_drives_its_commanded_speed_and_turns() {
    let (d, flat) = ramp("drive", 0.0, 6.0);
    for terrain in [Terrain::Flat, flat] {
        let cfg = config(terrain.clone(), 0.0, WheelContact::Ray);
        let straight = drive(cfg.clone(), Some(&d), 0.1, 0.0, 3.0);
        eprintln!("{terrain:?}: straight {straight:.5?}");
        for (i, [v, w]) in straight.iter().enumerate() {
            assert!(
                (v - 0.1).abs() < 1e-3 && w.abs() < 0.01,
                "robot {i}: {v} m/s, {w} rad/s for 0.1 m/s straight on"
            );
        }
        let turning = drive(cfg, Some(&d), 0.1, 0.2, 1.0);
        let bodies = drive(
            config(terrain.clone(), 0.0, WheelContact::Smooth),
            Some(&d),
            0.1,
            0.2,
            1.0,
        );
        eprintln!(
            "{terrain:?}: turning (v, yaw rate) ray {turning:.4?}, wheel bodies {bodies:.4?}"
        );
        for (i, (r, b)) in turning.iter().zip(&bodies).enumerate() {
            // the commanded 0.2 rad/s within 30 % (measured: 16 % to 23 % fast on either wheel
            // model: the payload couples the robots of a turning team), and the wheel bodies'
            // rate within 20 %
            assert!(
                (r[1] - 0.2).abs() < 0.06 && (r[1] - b[1]).abs() < 0.2 * b[1].abs(),
                "robot {i}: yaw rate {} rad/s on ray wheels, {} on wheel bodies",
                r[1],
                b[1]
            );
        }
    }
}
