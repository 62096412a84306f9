//! TeamMotion.fmu's FMU state through the C ABI, on a scenario of the users' default (a file
//! of one's own: compliant stages, so the team law follows its plates, adopts seats and feeds
//! the ball joints' swing forward) with the team turned 30 deg: saved while the team drives,
//! continued, restored and continued again gives the same commands bit for bit; so does a
//! fresh instance restored from the same bytes. The same inputs through the library model show
//! that the state is in use: per robot the low-passed coupling force, the ball offset and its
//! rate all change, and robot 1 (its plate 9.4 cm off its chassis) adopts a seat.

use fmi2_import::{Fmu, Instance};
use levelsim::scenario::Scenario;
use modeldescription::VarType;
use team_motion::input;

/// Communication step [s].
const H: f64 = 0.01;
/// The team's heading \[deg\] (the route runs along it).
const YAW_DEG: f64 = 30.0;

/// A scenario as a user writes one: no `extends`, so the robots get the compliant stage.
fn scenario() -> Scenario {
    let (c, s) = (YAW_DEG.to_radians().cos(), YAW_DEG.to_radians().sin());
    let text = format!(
        r#"
name = "turned-stage"
duration = 30.0
step = 0.002
robots = [[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.5]]
start = [0.0, 0.0, {YAW_DEG}]

[terrain]
kind = "flat"

[path]
waypoints = [[0.0, 0.0], [{x}, {y}]]
speed = 0.08
"#,
        x = 7.0 * c,
        y = 7.0 * s
    );
    let sc = Scenario::from_toml(&text, "turned-stage").unwrap();
    assert!(
        sc.plant.robot.stage_travel[0] > 0.0,
        "a file of one's own gets the stage"
    );
    sc
}

/// The robots as the test integrates them (unicycles under the commands): chassis poses.
#[derive(Clone)]
struct Robots {
    pose: Vec<[f64; 3]>,
}

/// Robot `j`'s sensors at `t` in the order of [`team_motion::INPUTS`] (the last, 1.0, is
/// `leveling_active`): its plate (ball joint) off its chassis, robot 1's by 9.4 cm (what the fit
/// of the payload's pose leaves of it is past the seat's 2 cm dead band), a swinging stage deflection and a coupling force that varies.
fn sensors(p: &[f64; 3], j: usize, t: f64) -> Vec<f64> {
    let (c, s) = (p[2].cos(), p[2].sin());
    let off = if j == 0 {
        [0.08, -0.05]
    } else {
        [0.004, 0.003]
    };
    let mut u = vec![0.0; team_motion::INPUTS.len()];
    u[0] = p[0];
    u[1] = p[1];
    u[input::YAW] = p[2];
    u[input::BALL_X] = p[0] + c * off[0] - s * off[1];
    u[input::BALL_X + 1] = p[1] + s * off[0] + c * off[1];
    let f = 3.0 * (t * (1.0 + j as f64)).sin();
    u[input::COUPLING_FX] = f;
    u[input::COUPLING_FX + 1] = -0.5 * f;
    u[input::PISTON_LENGTH] = 0.1;
    u[input::LOOKAHEAD_OK] = 1.0;
    u[input::STAGE_X] = 0.01 * (0.7 * t + j as f64).sin();
    u[input::STAGE_X + 1] = 0.008 * (0.9 * t).cos();
    u[input::ACTIVE] = 1.0;
    u
}

/// Integrate the commands `o` (`v`, `omega` per robot) over one step.
fn integrate(r: &mut Robots, o: &[f64]) {
    for (j, p) in r.pose.iter_mut().enumerate() {
        let (v, w) = (o[2 * j], o[2 * j + 1]);
        p[0] += v * p[2].cos() * H;
        p[1] += v * p[2].sin() * H;
        p[2] += w * H;
    }
}

fn start(s: &Scenario) -> Robots {
    let yaw = YAW_DEG.to_radians();
    let (c, si) = (yaw.cos(), yaw.sin());
    Robots {
        pose: s
            .robots()
            .iter()
            .map(|r| [c * r[0] - si * r[1], si * r[0] + c * r[1], yaw])
            .collect(),
    }
}

#[test]
fn the_library_team_law_uses_its_whole_state_on_the_users_default() {
    let s = scenario();
    let n = s.robots().len();
    let mut m = team_motion::TeamMotion::new(s.motion_config()).unwrap();
    let mut r = start(&s);
    let k = team_motion::INPUTS.len();
    let mut u = vec![0.0; k * n + team_motion::TEAM_INPUTS.len()];
    let mut o = vec![0.0; 2 * n + team_motion::TEAM_OUTPUTS.len()];
    let mut states = Vec::new();
    for step in 0..1500 {
        let t = step as f64 * H;
        for (j, p) in r.pose.iter().enumerate() {
            u[k * j..k * (j + 1)].copy_from_slice(&sensors(p, j, t));
        }
        assert_eq!(m.step(t, H, &u, &mut o), None, "stopped at {t} s");
        integrate(&mut r, &o);
        if step == 1200 || step == 1499 {
            states.push(m.state());
        }
    }
    let (a, b) = (&states[0], &states[1]);
    // TeamMotion's 6 numbers, then the team law's: 7, then per robot a reverse flag, and the
    // force, the seat, the offset used and its rate (2 each)
    assert_eq!(a.len(), 6 + 7 + 9 * n);
    let moved = |i: usize| a[i].to_bits() != b[i].to_bits();
    let t = 6 + 7;
    let (force, seat, used, rate) = (t + n, t + 3 * n, t + 5 * n, t + 7 * n);
    for j in 0..n {
        for (what, base) in [("force", force), ("offset", used), ("offset rate", rate)] {
            assert!(
                moved(base + 2 * j) && moved(base + 2 * j + 1),
                "robot {}: the {what} did not change ({} -> {})",
                j + 1,
                a[base + 2 * j],
                b[base + 2 * j]
            );
        }
    }
    assert!(
        a[seat].hypot(a[seat + 1]) > 1e-3 && moved(seat),
        "robot 1 adopted no seat: {:?}",
        &a[seat..seat + 2]
    );
}

#[test]
fn team_motion_fmu_state_round_trip_is_bit_identical() {
    let d = tempfile::tempdir().unwrap();
    let s = scenario();
    let path = levelsim::export::export_team_motion(d.path(), &s, None).unwrap();
    let fmu = Fmu::open(&path).unwrap();
    let n = s.robots().len();
    let real = |name: &str| fmu.vr(name, VarType::Real).unwrap();
    // per robot the Real inputs in INPUTS order (all but the last, `leveling_active`)
    let inputs: Vec<Vec<u32>> = (1..=n)
        .map(|i| {
            team_motion::INPUTS[..input::ACTIVE]
                .iter()
                .map(|k| real(&format!("robot[{i}].{k}")))
                .collect()
        })
        .collect();
    let active: Vec<u32> = (1..=n)
        .map(|i| {
            fmu.vr(&format!("robot[{i}].leveling_active"), VarType::Boolean)
                .unwrap()
        })
        .collect();
    let tilt = [real("payload_roll"), real("payload_pitch")];
    let mut outs: Vec<u32> = (1..=n)
        .flat_map(|i| team_motion::OUTPUTS.map(|k| real(&format!("robot[{i}].{k}"))))
        .collect();
    outs.extend(["route_progress", "route_reference", "route_speed"].map(real));
    let ready = |name: &str| -> Instance {
        let mut i = fmu.instantiate(name, false, false).unwrap();
        i.setup_experiment(0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
        i
    };
    let drive = |i: &mut Instance, r: &mut Robots, t0: f64, steps: usize| -> Vec<u64> {
        let mut bits = Vec::new();
        let mut o = vec![0.0; outs.len()];
        for k in 0..steps {
            let t = t0 + k as f64 * H;
            for (j, p) in r.pose.iter().enumerate() {
                i.set_real(&inputs[j], &sensors(p, j, t)[..input::ACTIVE])
                    .unwrap();
            }
            i.set_boolean(&active, &vec![true; n]).unwrap();
            i.set_real(&tilt, &[0.0, 0.0]).unwrap();
            assert!(i.do_step(t, H).unwrap());
            i.get_real(&outs, &mut o).unwrap();
            bits.extend(o.iter().map(|x| x.to_bits()));
            integrate(r, &o);
        }
        bits
    };
    let mut a = ready("a");
    let mut ra = start(&s);
    // past start-up and settle: the team drives when the state is taken
    drive(&mut a, &mut ra, 0.0, 1200);
    let (saved, r_saved) = (a.save_state().unwrap(), ra.clone());
    let first = drive(&mut a, &mut ra, 12.0, 300);
    let speed = f64::from_bits(first[first.len() - 1]);
    assert!(speed > 0.01, "the team drives: reference speed {speed} m/s");
    a.restore_state(&saved).unwrap();
    let mut r = r_saved.clone();
    assert_eq!(
        drive(&mut a, &mut r, 12.0, 300),
        first,
        "restore + continue differs from the first continuation"
    );
    let mut b = ready("b");
    b.restore_state(&saved).unwrap();
    let mut r = r_saved.clone();
    assert_eq!(
        drive(&mut b, &mut r, 12.0, 300),
        first,
        "a fresh instance restored from the state"
    );
    // a state whose checksum is right but whose team-law numbers are not finite (crafted, or
    // written by a broken build) is refused by the model, and the instance is left as it was
    let len = team_motion::TeamMotion::state_len(n) as u64;
    let at = saved
        .windows(8)
        .position(|w| w == len.to_le_bytes())
        .expect("the model's state length in the FMU state")
        + 8;
    // (found it: its first numbers are the start-up's end and the time the team was told to
    // go, times within the 12 s driven, the second after the first)
    let num = |k: usize| f64::from_le_bytes(saved[at + 8 * k..at + 8 * k + 8].try_into().unwrap());
    let (done, go) = (num(0), num(1));
    assert!(
        (0.0..12.0).contains(&done) && go > done && go < 12.0,
        "start-up ended at {done} s, go at {go} s?"
    );
    for k in [6, 6 + 7 + n] {
        let mut bad = saved.clone();
        bad[at + 8 * k..at + 8 * k + 8].copy_from_slice(&f64::NAN.to_le_bytes());
        let body = bad.len() - 8;
        let sum = fmu::bytes::fnv1a64(&bad[..body]);
        bad[body..].copy_from_slice(&sum.to_le_bytes());
        let mut c = ready("c");
        c.restore_state(&saved).unwrap();
        assert!(
            c.restore_state(&bad).is_err(),
            "a NaN as state number {k} was taken"
        );
        let mut r = r_saved.clone();
        assert_eq!(
            drive(&mut c, &mut r, 12.0, 300),
            first,
            "refusing the state changed the instance"
        );
    }
}
