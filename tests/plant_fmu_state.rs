//! TransportPlant.fmu's FMU state through the C ABI. In its own test binary: the FMU's copy of
//! plant-ode shares ODE's per-process state with nothing else stepping concurrently.

use levelsim::scenario::Scenario;

/// A plant of the users' default (a file of one's own: compliant stages with their brake), the
/// team turned 30 deg on the heightmap's ground.
fn turned_stage() -> Scenario {
    let text = r#"
name = "turned-stage"
duration = 30.0
step = 0.002
robots = [[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.5]]
start = [0.0, 0.0, 30.0]

[terrain]
kind = "procedural"
size_x = 12.0
size_y = 12.0
center_x = 2.0
center_y = 1.0
cell = 0.05
amplitude = 0.03
wavelength = 3.0
waves = 6
seed = 3
flat_radius = 1.3
flat_blend = 0.5

[path]
waypoints = [[0.0, 0.0], [6.0, 3.46]]
"#;
    let s = Scenario::from_toml(text, "turned-stage").unwrap();
    assert!(s.plant.robot.stage_travel[0] > 0.0 && s.plant.robot.stage_brake);
    s
}

/// TransportPlant.fmu's FMU state, on the users' default plant (stages and their brake) turned
/// 30 deg: saved while the robots stand after a drive (every stage braked where the drive left
/// it, deflected), the run continued (standing, then driving off: the brake releases),
/// restored and continued again gives the same outputs bit for bit; the same state serialised
/// and loaded into a second, fresh instance continues the same way; a corrupted state (a
/// flipped byte anywhere, garbage, a cut or a longer state) is refused, and the instance that
/// refused it is unchanged.
#[test]
fn transport_plant_fmu_state_round_trip_is_bit_identical() {
    use fmi2_import::{Fmu, Instance};
    use modeldescription::VarType;
    let d = tempfile::tempdir().unwrap();
    let s = turned_stage();
    let path = levelsim::export::export_transport_plant(d.path(), &s, None).unwrap();
    let fmu = Fmu::open(&path).unwrap();
    let n = s.robots().len();
    let r = |name: &str| fmu.vr(name, VarType::Real).unwrap();
    let mut inputs = Vec::new();
    for i in 1..=n {
        for k in ["piston_force", "v", "omega"] {
            inputs.push(r(&format!("robot[{i}].{k}")));
        }
    }
    let outs: Vec<u32> = transport_plant::output_names(n)
        .iter()
        .map(|x| r(x))
        .collect();
    let ready = |name: &str| -> Instance {
        let mut i = fmu.instantiate(name, false, false).unwrap();
        i.setup_experiment(0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
        i
    };
    // every robot drives and turns a little, pistons pushed with different forces, except
    // from 1.0 s to 1.8 s, where every robot is told to stand (the brakes lock)
    let standing = |t: f64| (1.0 - 1e-9..1.8 - 1e-9).contains(&t);
    let drive = |i: &mut Instance, t0: f64, steps: usize| -> Vec<u64> {
        let mut bits = Vec::new();
        let mut o = vec![0.0; outs.len()];
        for k in 0..steps {
            let t = t0 + k as f64 * 0.01;
            let go = if standing(t) { 0.0 } else { 1.0 };
            let u: Vec<f64> = (0..n)
                .flat_map(|j| {
                    [
                        20.0 + 5.0 * j as f64,
                        0.05 * go,
                        0.02 * (j as f64 - 1.0) * go,
                    ]
                })
                .collect();
            i.set_real(&inputs, &u).unwrap();
            assert!(i.do_step(t, 0.01).unwrap());
            i.get_real(&outs, &mut o).unwrap();
            bits.extend(o.iter().map(|x| x.to_bits()));
        }
        bits
    };
    let mut a = ready("a");
    let before = drive(&mut a, 0.0, 150);
    let saved = a.save_state().unwrap();
    let first = drive(&mut a, 1.5, 100);
    // the stages are in use: deflected while braked (standing, 1.2 s to 1.8 s, each held
    // where it is), and moving again once the team drives off
    let stage: Vec<usize> = (0..n)
        .flat_map(|j| {
            let b = transport_plant::ROBOT_BASE + j * transport_plant::ROBOT_STRIDE;
            [
                b + transport_plant::robot_out::STAGE_X,
                b + transport_plant::robot_out::STAGE_X + 1,
            ]
        })
        .collect();
    let at = |bits: &[u64], row: usize| -> Vec<f64> {
        stage
            .iter()
            .map(|&k| f64::from_bits(bits[row * outs.len() + k]))
            .collect()
    };
    let (braked, later) = (at(&before, 125), at(&before, 149));
    assert!(
        braked.iter().any(|x| x.abs() > 1e-4),
        "no stage deflected: {braked:?}"
    );
    // (the brake holds within 0.1 mm: `a_standing_robots_brake_holds_its_stage`)
    let held = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-4);
    assert!(
        held(&braked, &later),
        "the braked stages moved while standing: {braked:?} -> {later:?}"
    );
    assert!(held(&at(&first, 0), &later), "the state restored no brake");
    assert!(
        !held(&at(&first, 99), &later),
        "the stages never moved again"
    );
    a.restore_state(&saved).unwrap();
    let again = drive(&mut a, 1.5, 100);
    assert_eq!(
        first, again,
        "restore + continue differs from the first continuation"
    );
    // the outputs moved: the comparison is not of constants
    assert_ne!(first[..outs.len()], first[first.len() - outs.len()..]);
    let mut b = ready("b");
    b.restore_state(&saved).unwrap();
    assert_eq!(
        drive(&mut b, 1.5, 100),
        first,
        "a fresh instance restored from the state"
    );
    // garbage and truncated states are refused and leave the instance as it was: an instance
    // restored from the good state, offered every bad one, still continues as `first` did
    let mut c = ready("c");
    c.restore_state(&saved).unwrap();
    let mut o0 = vec![0.0; outs.len()];
    c.get_real(&outs, &mut o0).unwrap();
    let mut bad: Vec<(String, Vec<u8>)> = Vec::new();
    for k in [
        0,
        1,
        7,
        8,
        saved.len() / 3,
        saved.len() / 2,
        saved.len() - 1,
    ] {
        let mut b = saved.clone();
        b[k] ^= 0x01;
        bad.push((format!("byte {k} flipped"), b));
    }
    for n in [0, 1, 8, saved.len() / 2, saved.len() - 1] {
        bad.push((format!("cut to {n} bytes"), saved[..n].to_vec()));
    }
    let mut longer = saved.clone();
    longer.push(0);
    bad.push(("one byte more".into(), longer));
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let garbage: Vec<u8> = (0..saved.len())
        .map(|_| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed as u8
        })
        .collect();
    bad.push(("garbage of the same length".into(), garbage));
    for (what, b) in &bad {
        assert!(
            c.restore_state(b).is_err(),
            "a state with {what} is refused"
        );
        let mut o = vec![0.0; outs.len()];
        c.get_real(&outs, &mut o).unwrap();
        assert!(
            o.iter().zip(&o0).all(|(x, y)| x.to_bits() == y.to_bits()),
            "refusing a state with {what} changed the outputs"
        );
    }
    assert_eq!(
        drive(&mut c, 1.5, 100),
        first,
        "the instance continues as before after the refusals"
    );
}
