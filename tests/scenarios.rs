//! Whole runs of the built-in scenarios (release profile; needs the FMU libraries built:
//! `tests/run` builds the workspace first).

mod common;
use levelsim::run::{RunOptions, run};
use levelsim::scenario::{ControllerImpl, Exchange, PlantImpl, Scenario};
use levelsim::sim::{Options, Simulation};

/// The controller as a library (same numbers as the FMU, see the CSV test) for speed.
fn library() -> Options {
    Options {
        controller: Some(ControllerImpl::Library),
        ..Default::default()
    }
}

fn opts(out: &std::path::Path, controller: ControllerImpl, plant: PlantImpl) -> RunOptions {
    common::run_options_with(out, controller, plant)
}

/// Steady-state lengths on a plane with unit normal n (pistons along the chassis normal, payload
/// level): L_i - L_j = n_x (x_i - x_j) + n_y (y_i - y_j) exactly, and the centroid form keeps
/// the mean at mean_length.
#[test]
fn static_tilts_settle_at_the_exact_geometry() {
    static_tilts_at(None);
}

/// The same geometry at the `default` and `fast` physics presets.
#[test]
fn static_tilts_settle_at_the_exact_geometry_at_the_faster_presets() {
    static_tilts_at(Some("default"));
    static_tilts_at(Some("fast"));
}

fn static_tilts_at(fidelity: Option<&str>) {
    for name in ["tilt-5-0", "tilt-0-5", "tilt-5-5", "tilt-0-0"] {
        let overrides: Vec<(String, String)> = fidelity
            .map(|f| ("physics.fidelity".to_string(), format!("\"{f}\"")))
            .into_iter()
            .collect();
        let s = Scenario::load_with(name, &overrides).unwrap();
        let name = format!("{name} at {}", fidelity.unwrap_or("the scenario's physics"));
        let (roll, pitch) = match &s.plant.terrain.kind {
            plant_ode::Terrain::Tilted {
                roll_deg,
                pitch_deg,
            } => (roll_deg.to_radians(), pitch_deg.to_radians()),
            _ => unreachable!(),
        };
        let normal = controller::frame::euler_rotation(roll, pitch, 0.0) * nalgebra::Vector3::z();
        let n = [normal.x, normal.y];
        let robots = s.robots().to_vec();
        let mean = s.controller.mean_length;
        let k = robots.len() as f64;
        let (cx, cy) = (
            robots.iter().map(|p| p[0]).sum::<f64>() / k,
            robots.iter().map(|p| p[1]).sum::<f64>() / k,
        );
        let mut sim = Simulation::new(s, &library()).unwrap();
        assert_eq!(sim.run_until(20.0).unwrap(), None);
        let out = sim.plant_outputs();
        for (i, p) in robots.iter().enumerate() {
            let expected = mean + n[0] * (p[0] - cx) + n[1] * (p[1] - cy);
            let got = out.robots[i].piston_length;
            assert!(
                (got - expected).abs() < 2e-3,
                "{name}: robot {} length {got:.4} m, geometry says {expected:.4} m",
                i + 1
            );
        }
        let (pr, pp, _) = out.payload_rpy;
        assert!(
            pr.abs().max(pp.abs()).to_degrees() < 0.05,
            "{name}: payload not level"
        );
    }
}

/// On one plank of pitch 6 deg the robots stand tilted with it; a level payload needs the
/// pistons (along the chassis normal n) to differ by n_x (x_i - x_j): front minus back
/// = sin(6 deg) * 1.0 m = 0.1045 m, and left and right alike.
#[test]
fn plank_settles_level_in_pitch_at_the_plank_geometry() {
    let s = Scenario::load("plank").unwrap();
    let pitch = match &s.plant.terrain.kind {
        plant_ode::Terrain::Planks { planks } => planks[0].pitch_deg.to_radians(),
        _ => unreachable!(),
    };
    let robots = s.robots().to_vec();
    let mut sim = Simulation::new(s, &library()).unwrap();
    assert_eq!(sim.run_until(20.0).unwrap(), None);
    let out = sim.plant_outputs();
    let p = out.payload_rpy.1.to_degrees();
    assert!(p.abs() < 0.1, "payload pitch {p} deg");
    let len = |i: usize| out.robots[i].piston_length;
    for i in 0..robots.len() {
        for j in 0..robots.len() {
            let want = pitch.sin() * (robots[i][0] - robots[j][0]);
            let got = len(i) - len(j);
            assert!(
                (got - want).abs() < 2e-3,
                "robots {} - {}: {got:.4} m, the plank says {want:.4} m",
                i + 1,
                j + 1
            );
        }
    }
}

#[test]
fn same_scenario_twice_gives_identical_csv_bytes_and_fmu_equals_library() {
    let mut s = Scenario::load("heightmap").unwrap();
    s.duration = 10.0;
    let d = tempfile::tempdir().unwrap();
    let a = d.path().join("a");
    let b = d.path().join("b");
    let c = d.path().join("c");
    run(s.clone(), &opts(&a, ControllerImpl::Fmu, PlantImpl::Native)).unwrap();
    run(s.clone(), &opts(&b, ControllerImpl::Fmu, PlantImpl::Native)).unwrap();
    run(s, &opts(&c, ControllerImpl::Library, PlantImpl::Native)).unwrap();
    let ra = std::fs::read(a.join("run.csv")).unwrap();
    assert!(ra.len() > 100_000);
    assert!(
        ra == std::fs::read(b.join("run.csv")).unwrap(),
        "two runs differ"
    );
    assert!(
        ra == std::fs::read(c.join("run.csv")).unwrap(),
        "FMU and library controllers differ"
    );
}

#[test]
fn heightmap_meets_its_goals_and_beats_the_baseline() {
    let d = tempfile::tempdir().unwrap();
    let m = run(
        Scenario::load("heightmap").unwrap(),
        &opts(
            &d.path().join("c"),
            ControllerImpl::Library,
            PlantImpl::Native,
        ),
    )
    .unwrap();
    let u = run(
        Scenario::load("heightmap-uncontrolled").unwrap(),
        &opts(
            &d.path().join("u"),
            ControllerImpl::Library,
            PlantImpl::Native,
        ),
    )
    .unwrap();
    assert_eq!(m.fault, None);
    assert!(m.distance_m > 5.0, "the team moved only {} m", m.distance_m);
    assert!(
        m.tilt_rms_deg.unwrap() <= 0.15,
        "rms {}",
        m.tilt_rms_deg.unwrap()
    );
    assert!(
        m.tilt_max_deg.unwrap() <= 0.5,
        "max {}",
        m.tilt_max_deg.unwrap()
    );
    assert!(
        u.tilt_rms_deg.unwrap() >= 10.0 * m.tilt_rms_deg.unwrap(),
        "baseline {} vs {}",
        u.tilt_rms_deg.unwrap(),
        m.tilt_rms_deg.unwrap()
    );
    assert_eq!(m.saturated_s, 0.0);
    assert_eq!(
        m.route_completed,
        Some(true),
        "heightmap finishes its route"
    );
}

/// The curved routes with the rigid-formation law: the route is done at the planned speed,
/// no robot skids (heading within 5 deg of its own motion, 95 % of the time; 15 deg at most),
/// and the payload stays level.
#[test]
fn curved_routes_are_driven_without_skidding() {
    for name in ["s-bend", "u-turn"] {
        let d = tempfile::tempdir().unwrap();
        let m = run(
            Scenario::load(name).unwrap(),
            &opts(d.path(), ControllerImpl::Library, PlantImpl::Native),
        )
        .unwrap();
        assert_eq!(m.fault, None, "{name}");
        assert_eq!(m.route_completed, Some(true), "{name}");
        let ratio = m.mean_speed_ratio.unwrap();
        assert!(ratio >= 0.9, "{name}: speed ratio {ratio}");
        let (p95, max) = (m.slip_angle_p95_deg.unwrap(), m.slip_angle_max_deg.unwrap());
        assert!(
            p95 <= 5.0 && max <= 15.0,
            "{name}: slip p95 {p95} max {max}"
        );
        let tilt = m.tilt_max_deg.unwrap();
        assert!(tilt <= 0.5, "{name}: tilt max {tilt}");
        assert!(m.formation_error_max_m.unwrap() < 0.05, "{name}");
        assert!(m.time_to_goal_s.unwrap() > 0.0, "{name}");
        // the new columns are there and the progress reaches the route's length
        let csv = std::fs::read_to_string(d.path().join("run.csv")).unwrap();
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        for c in [
            "r1_cmd_v",
            "r3_cmd_omega",
            "r2_wheel_left",
            "payload_yaw_deg",
            "route_progress_m",
        ] {
            assert!(header.contains(&c), "{name}: column {c}");
        }
        let k = header
            .iter()
            .position(|h| *h == "route_progress_m")
            .unwrap();
        let last: f64 = csv
            .lines()
            .last()
            .unwrap()
            .split(',')
            .nth(k)
            .unwrap()
            .parse()
            .unwrap();
        let len = Scenario::load(name).unwrap().route().unwrap().length();
        assert!(
            (last - len).abs() < 0.06,
            "{name}: progress {last} of {len}"
        );
    }
}

/// A turn in place: the route blends the stop-turn-go into one curve (no robot pivots under
/// the payload at a standstill), and the team gets round and on with the payload level. Its
/// slip is the known weak spot (robots near the moving centre of rotation turn fast while
/// they barely move); this checks what it does reach.
#[test]
fn turn_in_place_gets_round_with_the_payload_level() {
    let d = tempfile::tempdir().unwrap();
    let s = Scenario::load("turn-in-place").unwrap();
    let end_yaw = s.route().unwrap().pose(f64::INFINITY).1;
    assert!((end_yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    let m = run(
        s,
        &opts(d.path(), ControllerImpl::Library, PlantImpl::Native),
    )
    .unwrap();
    assert_eq!(m.fault, None);
    assert_eq!(m.route_completed, Some(true));
    assert!(m.tilt_max_deg.unwrap() <= 0.5);
    assert!(m.coupling_force_max_n.unwrap() < 40.0);
}

/// `rough` asks more of the pistons than they have. Without the governor they saturate and the
/// payload tilts; with it (the default) the team slows and stops in front of that ground:
/// nothing saturates, and the run says why it stopped (`governor_stopped`).
#[test]
fn rough_terrain_saturates_without_the_governor_and_stops_in_front_of_it_with_it() {
    let s = Scenario::load("rough").unwrap();
    assert!(s.envelope_warning().is_some());
    let d = tempfile::tempdir().unwrap();
    let mut off = s.clone();
    off.path.governor = false;
    let m = run(
        off,
        &opts(d.path(), ControllerImpl::Library, PlantImpl::Native),
    )
    .unwrap();
    assert!(m.saturated_s > 1.0, "saturated {} s", m.saturated_s);
    let json = std::fs::read_to_string(d.path().join("metrics.json")).unwrap();
    assert!(json.contains("\"saturated_s\""));
    let m = run(
        s,
        &opts(d.path(), ControllerImpl::Library, PlantImpl::Native),
    )
    .unwrap();
    assert_eq!(m.saturated_s, 0.0, "saturated with the governor");
    let f = m.fault.unwrap_or_default();
    assert!(f.starts_with("governor_stopped"), "{f}");
    assert!(m.governor_limited_s.unwrap() > 1.0);
    assert!(m.tilt_max_deg.unwrap() < 0.5, "{:?}", m.tilt_max_deg);
}

#[test]
fn jacobi_and_gauss_seidel_both_level_the_payload() {
    for ex in [Exchange::GaussSeidel, Exchange::Jacobi] {
        let s = Scenario::load("tilt-5-0").unwrap();
        let mut sim = Simulation::new(
            s,
            &Options {
                exchange: Some(ex),
                ..library()
            },
        )
        .unwrap();
        sim.run_until(15.0).unwrap();
        let (r, p, _) = sim.plant_outputs().payload_rpy;
        assert!(r.abs().max(p.abs()).to_degrees() < 0.05, "{ex:?}");
    }
}

/// Rigid-body statics: standing level on flat ground, each piston carries its lever-rule share
/// of the payload's weight plus its own plate and rod. The triangle (-0.5, 1), (-0.5, -1),
/// (0.5, 0.5) under a payload centred at (0, 0) is statically determinate: sum F = W,
/// sum F x = 0, sum F y = 0 give F = (W/8, 3W/8, W/2).
#[test]
fn steady_piston_forces_are_the_lever_rule_shares_of_the_weight() {
    let s = Scenario::load("tilt-0-0").unwrap();
    let g = s.plant.physics.gravity;
    let w = s.plant.payload.mass * g;
    let own = (s.plant.robot.plate_mass + s.plant.robot.rod_mass) * g;
    // solve the 3 x 3 system independently of the expected numbers above
    let r = s.robots().to_vec();
    let m = nalgebra::Matrix3::new(
        1.0, 1.0, 1.0, r[0][0], r[1][0], r[2][0], r[0][1], r[1][1], r[2][1],
    );
    let share = m.lu().solve(&nalgebra::Vector3::new(w, 0.0, 0.0)).unwrap();
    assert!((share - nalgebra::Vector3::new(w / 8.0, 3.0 * w / 8.0, w / 2.0)).norm() < 1e-12);
    let mut sim = Simulation::new(s, &library()).unwrap();
    assert_eq!(sim.run_until(15.0).unwrap(), None);
    // average over the last second
    let mut mean = [0.0; 3];
    let steps = 1000;
    for _ in 0..steps {
        sim.step().unwrap();
        for (m, c) in mean.iter_mut().zip(sim.controller_outputs()) {
            *m += c.force / steps as f64;
        }
    }
    for i in 0..3 {
        let want = share[i] + own;
        assert!(
            (mean[i] - want).abs() < 0.01 * w,
            "robot {}: piston force {:.3} N, statics say {want:.3} N",
            i + 1,
            mean[i]
        );
    }
}

/// The terrain: on `rugged` (slopes near 20 deg under the robots, inside the stroke) the
/// feedback law alone is always late and tilts the payload past a degree; the look-ahead's
/// preview with the governor (the default) keeps it within 0.5 deg while the team still drives
/// at 60 % or more of its planned speed, and nothing saturates.
#[test]
fn rugged_preview_and_governor_keep_the_payload_level_where_feedback_tilts_it() {
    let d = tempfile::tempdir().unwrap();
    let o = opts(d.path(), ControllerImpl::Library, PlantImpl::Native);
    let best = run(Scenario::load("rugged").unwrap(), &o).unwrap();
    let feedback = run(Scenario::load("rugged-feedback").unwrap(), &o).unwrap();
    eprintln!(
        "rugged: tilt max {:?}, ratio {:?}; feedback: tilt max {:?}",
        best.tilt_max_deg, best.mean_speed_ratio, feedback.tilt_max_deg
    );
    assert_eq!(best.fault, None);
    assert_eq!(best.route_completed, Some(true));
    assert!(best.tilt_max_deg.unwrap() <= 0.5, "{:?}", best.tilt_max_deg);
    assert!(best.mean_speed_ratio.unwrap() >= 0.6);
    assert_eq!(best.saturated_s, 0.0);
    assert!(
        best.governor_limited_s.unwrap() > 0.0,
        "the governor never acted"
    );
    assert_eq!(best.preview_fallback_s, Some(0.0));
    // the baseline shows the problem the preview solves
    assert!(
        feedback.tilt_max_deg.unwrap() > 1.0,
        "{:?}",
        feedback.tilt_max_deg
    );
    assert_eq!(feedback.governor_limited_s, Some(0.0));
}

/// Look-ahead dropouts: while samples are missing the team drives on and the levelers run on
/// feedback alone (preview_ok 0 in run.csv, no preview rate), and `preview_fallback_s` says
/// for how long.
#[test]
fn lookahead_dropouts_fall_back_to_feedback_and_are_counted() {
    let d = tempfile::tempdir().unwrap();
    // 40 s of heightmap with one look-ahead key set
    let heightmap_with = |key: &str, value: &str| {
        let s = Scenario::load_with(
            "heightmap",
            &[("duration".into(), "40".into()), (key.into(), value.into())],
        )
        .unwrap();
        run(
            s,
            &opts(d.path(), ControllerImpl::Library, PlantImpl::Native),
        )
        .unwrap()
    };
    let m = heightmap_with("lookahead.dropout", "[[20.0, 25.0]]");
    let fallback = m.preview_fallback_s.unwrap();
    // 5 s without samples; the held ok flag turns at the samples around the window's edges
    assert!((4.9..=5.1).contains(&fallback), "fallback {fallback} s");
    let text = std::fs::read_to_string(d.path().join("run.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (t, ok, rate) = (
        col("time"),
        col("preview_ok"),
        col("preview_pitch_rate_dps"),
    );
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let time: f64 = f[t].parse().unwrap();
        if (20.1..24.9).contains(&time) {
            assert_eq!(f[ok], "0", "at {time} s");
            assert_eq!(f[rate].parse::<f64>().unwrap(), 0.0, "at {time} s");
        }
        if (26.0..39.0).contains(&time) {
            assert_eq!(f[ok], "1", "at {time} s");
        }
    }
    // random dropouts: counted, and the run still levels
    let m = heightmap_with("lookahead.dropout_probability", "0.2");
    assert!(
        m.preview_fallback_s.unwrap() > 1.0,
        "{:?}",
        m.preview_fallback_s
    );
    assert!(m.tilt_max_deg.unwrap() < 0.1, "{:?}", m.tilt_max_deg);
}
