//! TransportPlant.fmu's FMU state through the C ABI. In its own test binary: the FMU's copy of
//! plant-ode shares ODE's per-process state with nothing else stepping concurrently.

use levelsim::scenario::Scenario;

/// TransportPlant.fmu's FMU state: saved mid-run (robots driving, pistons pushed), the run
/// continued, restored and continued again gives the same outputs bit for bit; the same state
/// serialised and loaded into a second, fresh instance continues the same way; a corrupted
/// state (a flipped byte anywhere, garbage, a cut or a longer state) is refused, and the
/// instance that refused it is unchanged.
#[test]
fn transport_plant_fmu_state_round_trip_is_bit_identical() {
    use fmi2_import::{Fmu, Instance};
    use modeldescription::VarType;
    let d = tempfile::tempdir().unwrap();
    let s = Scenario::load("heightmap").unwrap();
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
    // every robot drives and turns a little, pistons pushed with different forces
    let drive = |i: &mut Instance, t0: f64, steps: usize| -> Vec<u64> {
        let mut bits = Vec::new();
        let mut o = vec![0.0; outs.len()];
        for k in 0..steps {
            let t = t0 + k as f64 * 0.01;
            let u: Vec<f64> = (0..n)
                .flat_map(|j| [20.0 + 5.0 * j as f64, 0.05, 0.02 * (j as f64 - 1.0)])
                .collect();
            i.set_real(&inputs, &u).unwrap();
            assert!(i.do_step(t, 0.01).unwrap());
            i.get_real(&outs, &mut o).unwrap();
            bits.extend(o.iter().map(|x| x.to_bits()));
        }
        bits
    };
    let mut a = ready("a");
    drive(&mut a, 0.0, 150);
    let saved = a.save_state().unwrap();
    let first = drive(&mut a, 1.5, 100);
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
