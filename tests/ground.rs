//! Ground an engineer names (ISO 8608 classes, slopes) in whole runs, and ground that a route
//! leaves, refused before the run with the ground's extent.

use levelsim::scenario::Scenario;
use levelsim::sim::{Options, Simulation};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn fractal_with(overrides: &[(&str, &str)]) -> Scenario {
    let o: Vec<(String, String)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    Scenario::load_with(&format!("{ROOT}/bench/fractal.toml"), &o).unwrap()
}

/// A route or a start off the sampled ground is refused by `Simulation::new` (every entry
/// point: `run`, sweeps, Python) naming where the team leaves, the robot and the extent; before,
/// the run drove off the edge and ended `physics blew up` or `tipped over`. The route that stays
/// on the ground builds.
#[test]
fn a_route_or_start_off_the_ground_is_refused_before_the_run() {
    let cases = [
        (
            ("path.waypoints", "[[0.0, 0.0], [12.0, 0.0]]"),
            "the team leaves the ground 9.30 m along the route: robot 3",
        ),
        (
            ("start", "[-2.5, 0.0, 0.0]"),
            "the team leaves the ground at the start pose: robot 1",
        ),
    ];
    for ((k, v), want) in cases {
        let e = match Simulation::new(fractal_with(&[(k, v)]), &Options::default()) {
            Ok(_) => panic!("{k} = {v} was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(e.contains(want), "{k}: {e}");
        assert!(
            e.contains("which spans x -2.00 to 10.00 m, y -2.50 to 2.50 m"),
            "{k}: {e}"
        );
    }
    Simulation::new(fractal_with(&[]), &Options::default()).expect("on the ground");
}

/// The CLI says the same with exit 1 and writes nothing.
#[test]
fn the_cli_refuses_a_route_off_the_ground_without_writing() {
    let out = std::env::temp_dir().join(format!("levelsim-ground-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_levelsim"))
        .args(["run", &format!("{ROOT}/bench/fractal.toml"), "--set"])
        .arg("path.waypoints=[[0.0, 0.0], [12.0, 0.0]]")
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("levelsim: error: fractal: terrain: the team leaves the ground"),
        "{err}"
    );
    assert!(!out.join("run.csv").exists() && !out.join("metrics.json").exists());
}

/// ISO 8608 class D ground under the fractal bench's team and route: the run completes, and
/// metrics.json names the ground with its class and its profiles' RMS height over the band
/// (`sqrt(Gd(n0) n0^2 (1/n1 - 1/n2))` = 11.0 mm for 0.2-12 m).
#[test]
fn an_iso8608_run_completes_and_names_its_class() {
    let out = std::env::temp_dir().join(format!("levelsim-ground-iso-{}", std::process::id()));
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_levelsim"))
        .args(["run", &format!("{ROOT}/bench/fractal.toml")])
        .args(["--set", "terrain={kind = \"iso8608\", size_x = 12.0, size_y = 5.0, center_x = 4.0, class = \"D\", seed = 1, flat_radius = 1.3, flat_blend = 0.5}"])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["status"], "ok");
    let t = m["ground"].as_str().unwrap();
    assert!(
        t.starts_with(
            "iso8608: class D (Gd(n0) 1024e-6 m^3, w 2), wavelengths 0.2-12 m: profile RMS 11.0 mm"
        ),
        "{t}"
    );
    let tilt = m["tilt_driving_max_deg"].as_f64().unwrap();
    assert!(tilt < 0.2, "class D tilt max while driving {tilt} deg");
}

/// The fractal bench's team and route on flat ground with a step of `height` [m] across the
/// route at x = 1.5 m, sampled over its area; `extra` more `--set` overrides. Returns the exit
/// code and metrics.json.
fn step_run(name: &str, height: f64, extra: &[&str]) -> (Option<i32>, serde_json::Value) {
    let out = std::env::temp_dir().join(format!("levelsim-ground-{name}-{}", std::process::id()));
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_levelsim"));
    c.args(["run", &format!("{ROOT}/bench/fractal.toml")])
        .arg("--set")
        .arg(format!(
            "terrain={{kind = \"flat\", features = [{{kind = \"step\", at = [1.5, 0.0], height = {height}, direction_deg = 0.0}}], features_area = {{x = [-2.0, 6.0], y = [-2.5, 2.5], cell = 0.02}}}}"
        ))
        .args(["--set", "path.waypoints=[[0.0, 0.0], [3.0, 0.0]]"])
        .args(["--set", "duration=70.0"]);
    for e in extra {
        c.args(["--set", e]);
    }
    let o = c.arg("--out").arg(&out).output().unwrap();
    let m = serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap())
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&o.stderr)));
    (o.status.code(), m)
}

/// A step 1.5x what the wheels climb (5.25 cm; `robot.climb_height` defaults to 0.7 of the 5 cm
/// wheel radius, 3.5 cm) stops the team in front of it with `impassable` naming the rise, where
/// it is and the limit, the payload level (no sliding, no tipping); 0.5x (1.75 cm) is driven
/// over. With the limit lifted (`robot.climb_height = 1`, the behaviour before it existed) a 6
/// cm step ends `payload_sliding` in the climb.
#[test]
fn a_step_the_wheels_cannot_climb_stops_the_team_in_front_of_it() {
    let (code, m) = step_run("high", 0.0525, &[]);
    let fault = m["fault"].as_str().unwrap_or_default();
    assert_eq!(code, Some(1), "{m}");
    assert!(
        fault.starts_with("impassable: a 0.052 m rise")
            && fault.contains("(at x = 1.50 m")
            && fault.contains("the wheels climb 0.035 m (robot.climb_height)"),
        "{fault}"
    );
    assert!(
        m["tilt_driving_max_deg"].as_f64().unwrap() < 0.05,
        "the payload stayed level: {m}"
    );
    // the route's survey before the run saw it too: the step's height, where the route
    // crosses it (what the suite's passable verdict reads)
    let survey = |m: &serde_json::Value, h: f64| {
        let rise = m["route_max_rise_m"].as_f64().unwrap();
        assert!(
            (rise - h).abs() < 1e-3,
            "survey {rise} for a {h} m step: {m}"
        );
        let at = m["route_max_rise_at"].as_str().unwrap();
        let x: f64 = at
            .split("x = ")
            .nth(1)
            .unwrap()
            .split(',')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(at.starts_with("robot ") && (1.45..1.6).contains(&x), "{at}");
    };
    survey(&m, 0.0525);
    let (code, m) = step_run("low", 0.0175, &[]);
    assert_eq!(code, Some(0), "{m}");
    assert_eq!(m["status"], "ok");
    survey(&m, 0.0175);
    let (_, m) = step_run("unlimited", 0.06, &["robot.climb_height=1.0"]);
    let fault = m["fault"].as_str().unwrap_or_default();
    assert!(fault.starts_with("payload_sliding"), "{fault}");
}

/// `end_after_goal` ends a run that long after the team reaches its goal: the same drive, bit
/// for bit (time to goal, tilt while driving, speed ratio), `status = ok`, and a shorter run;
/// without it the run goes on to `duration`.
#[test]
fn end_after_goal_ends_the_run_once_the_team_has_arrived() {
    let run = |name: &str, extra: &[&str]| -> serde_json::Value {
        let out =
            std::env::temp_dir().join(format!("levelsim-ground-{name}-{}", std::process::id()));
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_levelsim"));
        c.args(["run", &format!("{ROOT}/bench/suite.toml"), "--no-plots"])
            .args(["--set", "terrain={kind = \"flat\"}"])
            .args(["--set", "path.waypoints=[[0.0, 0.0], [2.0, 0.0]]"])
            .args(["--set", "duration=60.0"]);
        for e in extra {
            c.args(["--set", e]);
        }
        let o = c.arg("--out").arg(&out).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap()
    };
    let short = run("end-short", &["end_after_goal=2.0"]);
    let long = run("end-long", &["end_after_goal=1e6"]);
    assert_eq!(long["sim_s"], 60.0);
    let s = short["sim_s"].as_f64().unwrap();
    assert!(s < 50.0, "ended at {s} s");
    for k in [
        "time_to_goal_s",
        "tilt_driving_p95_deg",
        "tilt_driving_max_deg",
        "mean_speed_ratio",
        "piston_energy_j",
    ] {
        assert_eq!(short[k], long[k], "{k}");
    }
    assert_eq!(short["status"], "ok");
    // flat ground: the route's survey finds no rise, and names no place
    assert_eq!(short["route_max_rise_m"], 0.0, "{short}");
    assert!(short["route_max_rise_at"].is_null(), "{short}");
    // it ended 2 s (to the step) after the goal: start-up, settle and the drive before it
    let goal = s - 2.0;
    assert!(goal > short["time_to_goal_s"].as_f64().unwrap(), "{short}");
}

/// A start pose whose ground tilts one robot's chassis so far that the ball joints would spread
/// more than a quarter of the plate from the team's mean (a curb under robot 3's front wheels
/// only: 8 cm over its 0.2 m wheelbase) is refused before the run, naming the robot, how far and
/// the limit: on the suite's DEM windows such starts ended `payload_sliding` within 3 s (0.059-
/// 0.066 m by the same estimate; none of those that started and did not slide was above 0.040).
/// A 3 cm curb there is accepted, and so is a uniform slope (every chassis tilts alike).
#[test]
fn a_start_that_tilts_one_chassis_off_its_plate_is_refused_before_the_run() {
    let curb = |h: f64| {
        format!(
            "{{kind = \"flat\", features = [{{kind = \"curb\", at = [0.55, 0.5], height = {h}, direction_deg = 0.0, across = 0.2, length = 0.4}}], features_area = {{x = [-2.0, 9.0], y = [-2.5, 2.5], cell = 0.01}}}}"
        )
    };
    let high = curb(0.08);
    let e = match Simulation::new(fractal_with(&[("terrain", &high)]), &Options::default()) {
        Ok(_) => panic!("an 8 cm curb under one robot's front wheels was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        e.contains("tilts the chassis unequally: robot 3's ball joint swings")
            && e.contains("from the team's mean, more than 0.040 m (0.5 of half the 0.16 m plate"),
        "{e}"
    );
    let low = curb(0.03);
    Simulation::new(fractal_with(&[("terrain", &low)]), &Options::default())
        .unwrap_or_else(|e| panic!("a 3 cm curb: {e}"));
    let slope = "{kind = \"slope\", grade_deg = 5.0, direction_deg = 45.0}";
    Simulation::new(fractal_with(&[("terrain", slope)]), &Options::default())
        .unwrap_or_else(|e| panic!("a uniform 5 deg slope: {e}"));
}
