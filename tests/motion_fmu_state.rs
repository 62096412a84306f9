//! TeamMotion.fmu's FMU state through the C ABI: saved while the team drives (the team law's
//! reference, speed, reversing flags and low-passed coupling forces all in use), continued,
//! restored and continued again gives the same commands bit for bit; so does a fresh instance
//! restored from the same bytes.

use fmi2_import::{Fmu, Instance};
use levelsim::scenario::Scenario;
use modeldescription::VarType;

/// Communication step [s].
const H: f64 = 0.01;

/// The robots as the test integrates them (unicycles under the FMU's commands).
#[derive(Clone)]
struct Robots {
    pose: Vec<[f64; 3]>,
}

#[test]
fn team_motion_fmu_state_round_trip_is_bit_identical() {
    let d = tempfile::tempdir().unwrap();
    let s = Scenario::load("heightmap").unwrap();
    let path = levelsim::export::export_team_motion(d.path(), &s, None).unwrap();
    let fmu = Fmu::open(&path).unwrap();
    let slots: Vec<(f64, f64)> = s.robots().iter().map(|r| (r[0], r[1])).collect();
    let n = slots.len();
    let real = |name: &str| fmu.vr(name, VarType::Real).unwrap();
    // per robot the Real inputs in INPUTS order (all but the last, `leveling_active`)
    let inputs: Vec<Vec<u32>> = (1..=n)
        .map(|i| {
            team_motion::INPUTS[..team_motion::input::ACTIVE]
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
    // each step: the robots' sensors from their poses, a coupling force that varies in time
    // (the admittance's filter has a state of its own), a step, the commands integrated
    let drive = |i: &mut Instance, r: &mut Robots, t0: f64, steps: usize| -> Vec<u64> {
        let mut bits = Vec::new();
        let mut o = vec![0.0; outs.len()];
        for k in 0..steps {
            let t = t0 + k as f64 * H;
            for (j, p) in r.pose.iter().enumerate() {
                let f = 3.0 * (t * (1.0 + j as f64)).sin();
                let mut u = vec![0.0; team_motion::input::ACTIVE];
                u[0] = p[0];
                u[1] = p[1];
                u[team_motion::input::YAW] = p[2];
                u[team_motion::input::BALL_X] = p[0];
                u[team_motion::input::BALL_X + 1] = p[1];
                u[team_motion::input::COUPLING_FX] = f;
                u[team_motion::input::COUPLING_FX + 1] = -0.5 * f;
                u[team_motion::input::PISTON_LENGTH] = 0.1;
                u[team_motion::input::LOOKAHEAD_OK] = 1.0;
                i.set_real(&inputs[j], &u).unwrap();
            }
            i.set_boolean(&active, &vec![true; n]).unwrap();
            i.set_real(&tilt, &[0.0, 0.0]).unwrap();
            assert!(i.do_step(t, H).unwrap());
            i.get_real(&outs, &mut o).unwrap();
            bits.extend(o.iter().map(|x| x.to_bits()));
            for (j, p) in r.pose.iter_mut().enumerate() {
                let (v, w) = (o[2 * j], o[2 * j + 1]);
                p[0] += v * p[2].cos() * H;
                p[1] += v * p[2].sin() * H;
                p[2] += w * H;
            }
        }
        bits
    };
    let mut a = ready("a");
    let mut ra = Robots {
        pose: slots.iter().map(|&(x, y)| [x, y, 0.0]).collect(),
    };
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
    let mut r = r_saved;
    assert_eq!(
        drive(&mut b, &mut r, 12.0, 300),
        first,
        "a fresh instance restored from the state"
    );
}
