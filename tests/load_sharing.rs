//! Load sharing of teams of more than three robots (release profile): the levelers' load term
//! makes every piston carry its static share ([`controller::sharing`]) while the plane law
//! keeps the payload level (teams of 3 to 8 checked against their shares); without it a square
//! rocks on three legs. Teams that cannot hold the payload are refused before anything runs; a
//! triangle is untouched.

use levelsim::scenario::{ControllerImpl, Scenario};
use levelsim::sim::{Options, Simulation};

fn library() -> Options {
    Options {
        controller: Some(ControllerImpl::Library),
        ..Default::default()
    }
}

fn set(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
    pairs
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

/// Each robot's mean piston load [N] over the `secs` after `t0`.
fn mean_loads(sim: &mut Simulation, t0: f64, secs: f64) -> Vec<f64> {
    let stop = sim.run_until(t0).unwrap();
    assert_eq!(stop, None, "stopped before {t0} s");
    let n = sim.plant_outputs().robots.len();
    let steps = (secs / sim.scenario.step).round() as usize;
    let mut mean = vec![0.0; n];
    for _ in 0..steps {
        let stop = sim.step().unwrap();
        assert_eq!(stop, None, "stopped before {} s", t0 + secs);
        for (m, r) in mean.iter_mut().zip(&sim.plant_outputs().robots) {
            *m += r.piston_load / steps as f64;
        }
    }
    mean
}

#[test]
fn four_robots_standing_on_a_plank_carry_their_shares_within_10_percent() {
    let s = Scenario::load("plank").unwrap();
    let shares = s.load_shares().unwrap();
    // the plank's square is symmetric about the payload's centre: a quarter each
    let w = s.plant.payload.mass * s.plant.physics.gravity;
    for f in &shares {
        assert!((f - w / 4.0).abs() < 1e-9, "{shares:?}");
    }
    let mut sim = Simulation::new(s, &library()).unwrap();
    let loads = mean_loads(&mut sim, 19.0, 1.0);
    for (i, (f, share)) in loads.iter().zip(&shares).enumerate() {
        assert!(
            (f - share).abs() < 0.1 * share,
            "robot {}: {f:.2} N, its share is {share:.2} N (all: {loads:?})",
            i + 1
        );
    }
    // and the payload stays level in pitch on the 6 deg plank
    let p = sim.plant_outputs().payload_rpy.1.to_degrees();
    assert!(p.abs() < 0.1, "payload pitch {p} deg");
}

/// Teams of 3 to 8 robots (on an irregular ellipse, so that no two shares are alike) standing
/// on rolling ground (2 cm, no flat patch: every robot at its own height and slope; the users'
/// default compliant stage) under the
/// hexagon's payload (2.2 x 2.0 m, 12 kg): their static shares balance the payload's weight
/// and its moments about the centre, and after start-up and settling every piston carries its
/// share within 10 % while the payload is level (on a plane the plane law alone gets the
/// shares too, so the ground is uneven: there, without the load term, a square's loads are up
/// to 69 % off). Measured: 1.2 % at worst for 3 robots, 1.1-4.9 % for 4-8. (At 3 cm, 7 robots'
/// robot 5 plate slides off during start-up, on rigid rods and on the stage alike: issue 37's.)
#[test]
fn teams_of_three_to_eight_robots_standing_on_rolling_ground_carry_their_shares() {
    for n in 3..=8usize {
        let robots: Vec<String> = (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64 + 0.25 * (k as f64).sin();
                format!("[{:.4}, {:.4}]", 0.85 * a.cos() + 0.05, 0.75 * a.sin())
            })
            .collect();
        let text = format!(
            r#"
name = "team-{n}"
duration = 16.0
step = 0.002
robots = [{}]
[payload]
mass = 12.0
size = [2.2, 2.0, 0.02]
[terrain]
kind = "procedural"
size_x = 6.0
size_y = 6.0
cell = 0.05
amplitude = 0.02
wavelength = 2.0
waves = 6
seed = 5
flat_radius = 0.0
"#,
            robots.join(", ")
        );
        let s = Scenario::from_toml(&text, &format!("team-{n}")).unwrap();
        let shares = s.load_shares().unwrap();
        let xy = s.robots().to_vec();
        // statics of the shares: they carry the weight, and no moment about the centre
        let w = s.plant.payload.mass * s.plant.physics.gravity;
        let sum: f64 = shares.iter().sum();
        let (mx, my) = shares.iter().zip(&xy).fold((0.0, 0.0), |(mx, my), (f, p)| {
            (mx + f * p[1], my + f * p[0])
        });
        assert!((sum - w).abs() < 1e-6 * w, "{n} robots: shares {shares:?}");
        assert!(
            mx.abs() < 1e-6 * w && my.abs() < 1e-6 * w,
            "{n}: moments {mx} {my}"
        );
        let mut sim = Simulation::new(s, &library()).unwrap();
        let loads = mean_loads(&mut sim, 14.0, 1.0);
        let worst = loads
            .iter()
            .zip(&shares)
            .map(|(f, s)| (f - s).abs() / s)
            .fold(0.0, f64::max);
        eprintln!(
            "{n} robots: worst load off its share {:.1} %",
            100.0 * worst
        );
        for (i, (f, share)) in loads.iter().zip(&shares).enumerate() {
            assert!(
                (f - share).abs() < 0.1 * share,
                "{n} robots, robot {}: {f:.2} N, its share is {share:.2} N (all: {loads:?}, shares {shares:?})",
                i + 1
            );
        }
        let (r, p, _) = sim.plant_outputs().payload_rpy;
        assert!(
            r.to_degrees().abs() < 0.1 && p.to_degrees().abs() < 0.1,
            "{n} robots: payload roll {} pitch {} deg",
            r.to_degrees(),
            p.to_degrees()
        );
    }
}

/// The issue's failure, shown on the square driving the heightmap route (first 60 s: start-up,
/// settle, and the first 3.5 m of rolling ground): with the load term off (`load_gain = 0`, the
/// plane law alone) a leg unloads (the payload rests on three of four robots) and the payload
/// rocks; with the term on (the default for four robots) every piston keeps most of its share
/// and the payload stays level.
#[test]
fn a_square_rocks_without_its_load_term_and_not_with_it() {
    let run = |gain: &str| {
        let s = Scenario::load_with(
            "square",
            &set(&[("duration", "60.0"), ("controller.load_gain", gain)]),
        )
        .unwrap();
        let d = tempfile::tempdir().unwrap();
        let opts = levelsim::run::RunOptions {
            out: d.path().to_path_buf(),
            progress: false,
            plots: false,
            output_interval: None,
            format: Default::default(),
            mcap: false,
            replay: false,
            sim: library(),
        };
        levelsim::run::run(s, &opts).unwrap()
    };
    let off = run("0.0");
    let on = run("-1.0");
    let (f_off, f_on) = (
        off.min_load_fraction.unwrap(),
        on.min_load_fraction.unwrap(),
    );
    let (e_off, e_on) = (
        off.load_share_error_p95.unwrap(),
        on.load_share_error_p95.unwrap(),
    );
    let (t_off, t_on) = (
        off.tilt_driving_max_deg.unwrap(),
        on.tilt_driving_max_deg.unwrap(),
    );
    eprintln!(
        "off: min {f_off:.3} err p95 {e_off:.3} tilt max {t_off:.4}; on: min {f_on:.3} err p95 {e_on:.3} tilt max {t_on:.4}"
    );
    assert!(
        f_off < 0.3,
        "without the load term a leg should unload: {f_off}"
    );
    assert!(e_off > 0.3, "{e_off}");
    assert!(
        f_on > 0.3,
        "with it every leg keeps 30 % of its share: {f_on}"
    );
    assert!(e_on < 0.3, "{e_on}");
    assert!(t_on < t_off, "tilt max {t_on} (on) vs {t_off} (off)");
}

#[test]
fn teams_that_cannot_hold_the_payload_are_refused_before_the_run() {
    let bad = [
        (
            "[[-0.6, 0.0], [-0.2, 0.0], [0.2, 0.0], [0.6, 0.0]]",
            "one line",
        ),
        (
            "[[0.1, 0.5], [0.1, -0.5], [0.6, 0.5], [0.6, -0.5]]",
            "outside the robots' polygon",
        ),
    ];
    for (robots, needle) in bad {
        let e = Scenario::load_with("square", &set(&[("robots", robots)]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("robots") && e.contains(needle), "{robots}: {e}");
    }
}

/// Three robots: the load term is off by default (the lever rule fixes the loads whatever the
/// lengths), so every triangle's leveler gets `load_gain = 0` and runs the plane law alone, bit
/// for bit (`tests/golden.rs` checks the numbers of tilt-5-0 against the file from before load
/// sharing; the controller's unit tests check that gain 0 ignores the load input).
#[test]
fn a_triangle_gets_no_load_term_and_a_square_does() {
    for (name, n, on) in [
        ("heightmap", 3, false),
        ("tilt-5-0", 3, false),
        ("square", 4, true),
        ("hexagon", 6, true),
    ] {
        let s = Scenario::load(name).unwrap();
        assert_eq!(s.robots().len(), n);
        for i in 0..n {
            let (p, _) = levelsim::blocks::params::leveler_parameters(&s, i);
            let gain = p.iter().find(|(k, _)| *k == "load_gain").unwrap().1;
            assert_eq!(gain > 0.0, on, "{name} robot {}: load_gain {gain}", i + 1);
        }
    }
}
