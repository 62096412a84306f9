//! PayloadLeveler.so through its C ABI: the normal lifecycle, and every misuse the FMI layer must
//! refuse with fmi2Error and a logged reason (never a crash).
//!
//! Needs `libPayloadLeveler.so` built: `tests/run` builds the workspace first.

use fmi2_import::{Fmu, Instance, LogEnv};
use fmi2_sys::*;
use std::ffi::CString;
use std::path::PathBuf;
use std::ptr::{null, null_mut};
use std::sync::{Arc, OnceLock};

fn fmu_path() -> PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("levelsim-test-fmu-{}", std::process::id()));
        levelsim::export::export_payload_leveler(&dir, None).expect(
            "export PayloadLeveler.fmu (build the cdylib first: cargo build --release --workspace)",
        )
    })
    .clone()
}

fn open() -> Arc<Fmu> {
    Fmu::open(&fmu_path()).expect("open PayloadLeveler.fmu")
}

fn vr(f: &Fmu, name: &str) -> u32 {
    f.description.variable(name).unwrap().value_reference
}

fn ready(f: &Arc<Fmu>, name: &str) -> Instance {
    let mut i = f.instantiate(name, false, false).unwrap();
    i.setup_experiment(0.0, Some(10.0)).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    i
}

/// The instance's log must contain `needle` (a reason was given).
fn logged(i: &Instance, needle: &str) {
    let log = i.take_log();
    assert!(
        log.iter()
            .any(|r| r.message.contains(needle) && r.status == fmi2Error),
        "expected a logged error containing {needle:?}, got {log:#?}"
    );
}

#[test]
fn normal_lifecycle_and_correction_sign() {
    let f = open();
    let mut i = f.instantiate("lev", false, false).unwrap();
    i.setup_experiment(0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.set_real(&[vr(&f, "robot_x")], &[0.5]).unwrap();
    i.set_integer(&[vr(&f, "mode")], &[1]).unwrap();
    i.exit_initialization_mode().unwrap();
    let inputs = [vr(&f, "payload_pitch"), vr(&f, "piston_length")];
    let outs = [vr(&f, "piston_target"), vr(&f, "piston_force")];
    let mut t = 0.0;
    let mut o = [0.0; 2];
    for _ in 0..100 {
        i.set_real(&inputs, &[0.02, 0.125]).unwrap();
        assert!(i.do_step(t, 0.001).unwrap());
        t += 0.001;
        i.get_real(&outs, &mut o).unwrap();
    }
    assert!(
        (o[0] - (0.125 + 0.02 * 0.5)).abs() < 1e-12,
        "target {}",
        o[0]
    );
    assert!(o[1] > 0.0, "force {}", o[1]);
    let mut b = [false];
    i.get_boolean(&[vr(&f, "leveling_active")], &mut b).unwrap();
    assert!(b[0]);
    i.terminate().unwrap();
    assert!(
        i.take_log().is_empty(),
        "a clean run logs nothing with logging off"
    );
}

#[test]
fn instantiate_checks_guid_type_callbacks_and_name() {
    let f = open();
    let env = LogEnv::new(false);
    let cb = env.callbacks();
    let name = CString::new("x").unwrap();
    let guid = CString::new(f.description.guid.clone()).unwrap();
    let bad_guid = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
    let uri = CString::new("file:///nonexistent/resources").unwrap();
    let inst = f.api.instantiate;
    // SAFETY: valid C strings and callbacks; NULL where the test says so.
    unsafe {
        assert!(
            inst(
                name.as_ptr(),
                fmi2CoSimulation,
                bad_guid.as_ptr(),
                uri.as_ptr(),
                &cb,
                0,
                0
            )
            .is_null()
        );
        assert!(env.take().iter().any(|r| r.message.contains("GUID")));
        assert!(
            inst(
                name.as_ptr(),
                fmi2ModelExchange,
                guid.as_ptr(),
                uri.as_ptr(),
                &cb,
                0,
                0
            )
            .is_null()
        );
        assert!(env.take().iter().any(|r| r.message.contains("fmuType")));
        assert!(inst(name.as_ptr(), 7, guid.as_ptr(), uri.as_ptr(), &cb, 0, 0).is_null());
        assert!(
            inst(
                null(),
                fmi2CoSimulation,
                guid.as_ptr(),
                uri.as_ptr(),
                &cb,
                0,
                0
            )
            .is_null()
        );
        assert!(
            env.take()
                .iter()
                .any(|r| r.message.contains("instanceName"))
        );
        assert!(
            inst(
                name.as_ptr(),
                fmi2CoSimulation,
                null(),
                uri.as_ptr(),
                &cb,
                0,
                0
            )
            .is_null()
        );
        assert!(env.take().iter().any(|r| r.message.contains("fmuGUID")));
        assert!(
            inst(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                uri.as_ptr(),
                null(),
                0,
                0
            )
            .is_null()
        );
        let mut no_logger = cb;
        no_logger.logger = None;
        assert!(
            inst(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                uri.as_ptr(),
                &no_logger,
                0,
                0
            )
            .is_null()
        );
        // A resource location that is not a file URI: a warning, and the leveler (which needs no
        // resources) still instantiates.
        let http = CString::new("http://example.com/r").unwrap();
        let c = inst(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            http.as_ptr(),
            &cb,
            0,
            0,
        );
        assert!(!c.is_null());
        assert!(
            env.take()
                .iter()
                .any(|r| r.status == fmi2Warning && r.message.contains("not a file: URI"))
        );
        (f.api.free_instance)(c);
        // NULL resource location is fine too.
        let c = inst(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            null(),
            &cb,
            0,
            0,
        );
        assert!(!c.is_null());
        (f.api.free_instance)(c);
    }
}

#[test]
fn null_component_is_refused_by_every_function() {
    let f = open();
    let a = &f.api;
    let mut st: fmi2FMUstate = null_mut();
    let mut x = 0.0;
    let mut n = 0usize;
    let mut s = 0;
    let mut p: fmi2String = null();
    let vr = 0u32;
    let mut r = 0.0f64;
    let mut iv = 0i32;
    let mut bv = 0i32;
    let c: fmi2Component = null_mut();
    // SAFETY: every call gets a NULL component, which the FMU must refuse without touching the
    // other (valid) pointers.
    unsafe {
        let e = fmi2Error;
        assert_eq!((a.set_debug_logging)(c, 1, 0, null()), e);
        assert_eq!((a.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), e);
        assert_eq!((a.enter_initialization_mode)(c), e);
        assert_eq!((a.exit_initialization_mode)(c), e);
        assert_eq!((a.terminate)(c), e);
        assert_eq!((a.reset)(c), e);
        assert_eq!((a.get_real)(c, &vr, 1, &mut r), e);
        assert_eq!((a.get_integer)(c, &vr, 1, &mut iv), e);
        assert_eq!((a.get_boolean)(c, &vr, 1, &mut bv), e);
        assert_eq!((a.get_string)(c, &vr, 1, &mut p), e);
        assert_eq!((a.set_real)(c, &vr, 1, &r), e);
        assert_eq!((a.set_integer)(c, &vr, 1, &iv), e);
        assert_eq!((a.set_boolean)(c, &vr, 1, &bv), e);
        assert_eq!((a.set_string)(c, &vr, 1, &p), e);
        assert_eq!((a.get_fmu_state)(c, &mut st), e);
        assert_eq!((a.set_fmu_state)(c, st), e);
        assert_eq!((a.free_fmu_state)(c, &mut st), e);
        assert_eq!((a.serialized_fmu_state_size)(c, st, &mut n), e);
        assert_eq!((a.serialize_fmu_state)(c, st, null_mut(), 0), e);
        assert_eq!((a.deserialize_fmu_state)(c, null(), 0, &mut st), e);
        assert_eq!(
            (a.get_directional_derivative)(c, null(), 0, null(), 0, null(), null_mut()),
            e
        );
        assert_eq!(
            (a.set_real_input_derivatives)(c, null(), 0, null(), null()),
            e
        );
        assert_eq!(
            (a.get_real_output_derivatives)(c, null(), 0, null(), null_mut()),
            e
        );
        assert_eq!((a.do_step)(c, 0.0, 0.001, 1), e);
        assert_eq!((a.cancel_step)(c), e);
        assert_eq!((a.get_status)(c, 0, &mut s), e);
        assert_eq!((a.get_real_status)(c, 2, &mut x), e);
        assert_eq!((a.get_integer_status)(c, 0, &mut iv), e);
        assert_eq!((a.get_boolean_status)(c, 3, &mut bv), e);
        assert_eq!((a.get_string_status)(c, 1, &mut p), e);
        (a.free_instance)(c); // no-op, no crash
        // A pointer that is not an instance (a stack variable with the wrong magic).
        let mut fake = [0u64; 8];
        let fc = fake.as_mut_ptr() as fmi2Component;
        assert_eq!((a.do_step)(fc, 0.0, 0.001, 1), e);
        (a.free_instance)(fc);
        assert!(!(a.get_version)().is_null());
        assert_eq!(
            std::ffi::CStr::from_ptr((a.get_version)())
                .to_str()
                .unwrap(),
            "2.0"
        );
        assert_eq!(
            std::ffi::CStr::from_ptr((a.get_types_platform)())
                .to_str()
                .unwrap(),
            "default"
        );
    }
}

#[test]
fn calls_in_the_wrong_state_are_refused_with_a_reason() {
    let f = open();
    let mut i = f.instantiate("s", false, false).unwrap();
    let c = i.raw();
    let a = f.api;
    let mut x = [0.0];
    // SAFETY: live component, valid pointers.
    unsafe {
        assert_eq!((a.do_step)(c, 0.0, 0.001, 1), fmi2Error);
        logged(&i, "not allowed in state Instantiated");
        assert_eq!((a.get_real)(c, [0].as_ptr(), 1, x.as_mut_ptr()), fmi2Error);
        logged(&i, "fmi2GetReal: not allowed in state Instantiated");
        assert_eq!((a.exit_initialization_mode)(c), fmi2Error);
        logged(&i, "fmi2ExitInitializationMode");
        assert_eq!((a.terminate)(c), fmi2Error);
        logged(&i, "fmi2Terminate");
    }
    i.setup_experiment(0.0, Some(1.0)).unwrap();
    i.enter_initialization_mode().unwrap();
    // SAFETY: as above.
    unsafe {
        assert_eq!((a.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), fmi2Error);
        logged(
            &i,
            "fmi2SetupExperiment: not allowed in state InitializationMode",
        );
        assert_eq!((a.enter_initialization_mode)(c), fmi2Error);
        logged(&i, "fmi2EnterInitializationMode");
        assert_eq!((a.do_step)(c, 0.0, 0.001, 1), fmi2Error);
        logged(&i, "fmi2DoStep");
    }
    i.exit_initialization_mode().unwrap();
    i.terminate().unwrap();
    // SAFETY: as above.
    unsafe {
        assert_eq!((a.do_step)(c, 0.0, 0.001, 1), fmi2Error);
        logged(&i, "not allowed in state Terminated");
        assert_eq!((a.terminate)(c), fmi2Error);
        logged(&i, "fmi2Terminate");
        assert_eq!((a.set_real)(c, [0].as_ptr(), 1, [1.0].as_ptr()), fmi2Error);
        logged(&i, "fmi2SetReal: not allowed in state Terminated");
        // Getters still work after terminate.
        assert_eq!((a.get_real)(c, [0].as_ptr(), 1, x.as_mut_ptr()), fmi2OK);
        assert_eq!((a.cancel_step)(c), fmi2Error);
        logged(&i, "fmi2CancelStep");
    }
    // Reset brings it back.
    i.reset().unwrap();
    i.setup_experiment(0.0, None).unwrap();
}

#[test]
fn bad_value_references_types_values_and_pointers_are_refused() {
    let f = open();
    let i = ready(&f, "v");
    let c = i.raw();
    let a = f.api;
    let roll = vr(&f, "payload_roll");
    let stroke = vr(&f, "stroke");
    let force = vr(&f, "piston_force");
    let sat = vr(&f, "saturated");
    let mut x = [0.0f64; 4];
    // SAFETY: live component; each call passes the pointers and counts the test states.
    unsafe {
        assert_eq!(
            (a.get_real)(c, [9999].as_ptr(), 1, x.as_mut_ptr()),
            fmi2Error
        );
        logged(&i, "value reference 9999 is not a Real variable");
        // vr of the Boolean `saturated` used with SetBoolean and a non-boolean value
        assert_eq!(
            (a.set_boolean)(c, [sat].as_ptr(), 1, [2].as_ptr()),
            fmi2Error
        );
        logged(&i, "cannot set `saturated`");
        // Integer vr 5 does not exist (only `mode`): wrong type named in the reason
        assert_eq!((a.set_integer)(c, [5].as_ptr(), 1, [1].as_ptr()), fmi2Error);
        logged(&i, "is not a Integer variable");
        assert_eq!(
            (a.get_string)(c, [0].as_ptr(), 1, [null(); 1].as_mut_ptr()),
            fmi2Error
        );
        logged(&i, "is not a String variable");
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(
                (a.set_real)(c, [roll].as_ptr(), 1, [bad].as_ptr()),
                fmi2Error
            );
            logged(&i, "is not a finite number");
        }
        // a refused call changes nothing, not even the valid values before the bad one
        assert_eq!(
            (a.set_real)(c, [roll, roll].as_ptr(), 2, [0.3, f64::NAN].as_ptr()),
            fmi2Error
        );
        i.take_log();
        assert_eq!((a.get_real)(c, [roll].as_ptr(), 1, x.as_mut_ptr()), fmi2OK);
        assert_eq!(x[0], 0.0);
        // fixed parameter after initialization
        assert_eq!(
            (a.set_real)(c, [stroke].as_ptr(), 1, [0.3].as_ptr()),
            fmi2Error
        );
        logged(&i, "fixed parameter");
        // output
        assert_eq!(
            (a.set_real)(c, [force].as_ptr(), 1, [1.0].as_ptr()),
            fmi2Error
        );
        logged(&i, "causality is Output");
        // NULL arrays with non-zero counts
        assert_eq!((a.set_real)(c, null(), 1, [1.0].as_ptr()), fmi2Error);
        logged(&i, "`vr` is NULL");
        assert_eq!((a.set_real)(c, [roll].as_ptr(), 1, null()), fmi2Error);
        logged(&i, "`value` is NULL");
        assert_eq!((a.get_real)(c, [roll].as_ptr(), 1, null_mut()), fmi2Error);
        logged(&i, "`value` is NULL");
        // huge count
        assert_eq!(
            (a.get_real)(c, [roll].as_ptr(), usize::MAX, x.as_mut_ptr()),
            fmi2Error
        );
        logged(&i, "is larger than");
        // zero counts with NULL are fine
        assert_eq!((a.get_real)(c, null(), 0, null_mut()), fmi2OK);
        assert_eq!((a.set_real)(c, null(), 0, null()), fmi2OK);
        // unknown log category
        let cat = CString::new("logNope").unwrap();
        assert_eq!(
            (a.set_debug_logging)(c, 1, 1, [cat.as_ptr()].as_ptr()),
            fmi2Error
        );
        logged(&i, "unknown log category");
        assert_eq!((a.set_debug_logging)(c, 1, 1, null()), fmi2Error);
        logged(&i, "`categories` is NULL");
    }
    // out-of-range Integer parameter before init, on a fresh instance
    let mut j = f.instantiate("w", false, false).unwrap();
    // (the importer moves the logged reason into its error)
    let e = j
        .set_integer(&[vr(&f, "mode")], &[7])
        .unwrap_err()
        .to_string();
    assert!(e.contains("`mode` = 7 is outside [0, 1]"), "{e}");
    let e = j.set_real(&[stroke], &[-1.0]).unwrap_err().to_string();
    assert!(e.contains("`stroke` = -1 is outside"), "{e}");
    drop(i);
}

#[test]
fn do_step_checks_time_step_and_stop_time() {
    let f = open();
    let i = ready(&f, "t");
    let c = i.raw();
    let a = f.api;
    // SAFETY: live component.
    unsafe {
        assert_eq!((a.do_step)(c, 0.5, 0.001, 1), fmi2Error);
        logged(&i, "is not the FMU's time 0");
        assert_eq!((a.do_step)(c, 0.0, 0.0, 1), fmi2Error);
        logged(&i, "must be > 0");
        assert_eq!((a.do_step)(c, 0.0, -0.1, 1), fmi2Error);
        logged(&i, "must be > 0");
        assert_eq!((a.do_step)(c, 0.0, f64::NAN, 1), fmi2Error);
        logged(&i, "must be finite");
        assert_eq!((a.do_step)(c, 0.0, 11.0, 1), fmi2Error);
        logged(&i, "stop time 10");
        // within tolerance of the FMU's time is accepted
        assert_eq!((a.do_step)(c, 1e-12, 0.5, 1), fmi2OK);
        let mut t = 0.0;
        assert_eq!(
            (a.get_real_status)(c, fmi2LastSuccessfulTime, &mut t),
            fmi2OK
        );
        assert!((t - 0.5).abs() < 1e-9);
        let mut b = 1;
        assert_eq!((a.get_boolean_status)(c, fmi2Terminated, &mut b), fmi2OK);
        assert_eq!(b, 0);
        let mut s = 0;
        assert_eq!((a.get_status)(c, fmi2DoStepStatus, &mut s), fmi2Discard);
        assert_eq!(
            (a.get_directional_derivative)(c, null(), 0, null(), 0, null(), null_mut()),
            fmi2Error
        );
        logged(&i, "providesDirectionalDerivative");
        assert_eq!(
            (a.set_real_input_derivatives)(c, null(), 0, null(), null()),
            fmi2Error
        );
        logged(&i, "canInterpolateInputs");
        assert_eq!(
            (a.get_real_output_derivatives)(c, null(), 0, null(), null_mut()),
            fmi2Error
        );
        logged(&i, "maxOutputDerivativeOrder");
    }
}

/// An initialised instance whose piston sits at `(x, y)` in the payload frame (so the plane
/// law gives it its own, non-zero corrections).
fn ready_at(f: &Arc<Fmu>, name: &str, x: f64, y: f64) -> Instance {
    let mut i = f.instantiate(name, false, false).unwrap();
    i.setup_experiment(0.0, Some(10.0)).unwrap();
    i.enter_initialization_mode().unwrap();
    i.set_real(&[vr(f, "robot_x"), vr(f, "robot_y")], &[x, y])
        .unwrap();
    i.exit_initialization_mode().unwrap();
    i
}

/// Step `n` times from `t0` with a tilting payload and the piston around the mean length
/// (0.125 m), so start-up ends and the plane law acts; returns (force, target) per step.
fn drive(i: &mut Instance, f: &Fmu, t0: f64, n: usize) -> Vec<[f64; 2]> {
    let ins = [
        vr(f, "payload_roll"),
        vr(f, "payload_pitch"),
        vr(f, "piston_length"),
    ];
    let outs = [vr(f, "piston_force"), vr(f, "piston_target")];
    let mut res = Vec::new();
    for k in 0..n {
        let t = t0 + k as f64 * 0.001;
        let kk = (t * 1000.0).round();
        i.set_real(
            &ins,
            &[
                0.01 * (0.01 * kk).sin(),
                0.02 * (0.013 * kk).cos(),
                0.125 + 0.001 * (0.02 * kk).sin(),
            ],
        )
        .unwrap();
        assert!(i.do_step(t, 0.001).unwrap());
        let mut o = [0.0; 2];
        i.get_real(&outs, &mut o).unwrap();
        res.push(o);
    }
    res
}

fn leveling_active(i: &mut Instance, f: &Fmu) -> bool {
    let mut b = [false];
    i.get_boolean(&[vr(f, "leveling_active")], &mut b).unwrap();
    b[0]
}

#[test]
fn fmu_state_round_trip_is_bit_identical_and_reset_restores_start() {
    let f = open();
    let mut i = ready_at(&f, "st", 0.4, -0.7);
    let first = drive(&mut i, &f, 0.0, 500);
    assert!(
        leveling_active(&mut i, &f),
        "the law must be active in what is saved"
    );
    let saved = i.save_state().unwrap();
    let a = drive(&mut i, &f, 0.5, 300);
    i.restore_state(&saved).unwrap();
    let b = drive(&mut i, &f, 0.5, 300);
    let bits = |v: &Vec<[f64; 2]>| {
        v.iter()
            .flat_map(|x| x.map(f64::to_bits))
            .collect::<Vec<_>>()
    };
    assert!(bits(&a) == bits(&b), "restored run differs");
    let targets: Vec<f64> = a.iter().map(|o| o[1]).collect();
    assert!(
        targets.iter().any(|&x| (x - 0.125).abs() > 1e-4),
        "the plane law moved the target off the mean length"
    );
    // garbage and truncated states are refused and change nothing: the instance goes on
    // exactly as from the state it had before the refusals
    let before = i.save_state().unwrap();
    let mut bad_id = saved.clone();
    bad_id[8] ^= 0xff; // the identifier's length prefix
    let mut bad_model = saved.clone();
    let k = saved.len() - 8 - 5; // inside the model's own section (before the checksum)
    bad_model[k] ^= 0x10;
    for garbage in [
        b"not a state".to_vec(),
        saved[..saved.len() - 3].to_vec(),
        bad_id,
        bad_model,
    ] {
        assert!(i.restore_state(&garbage).is_err());
    }
    let after_refusals = drive(&mut i, &f, 0.8, 200);
    i.restore_state(&before).unwrap();
    let from_before = drive(&mut i, &f, 0.8, 200);
    assert!(
        bits(&after_refusals) == bits(&from_before),
        "a refused restore changed the instance"
    );
    // reset: start values and time
    i.reset().unwrap();
    let mut x = [1.0];
    i.setup_experiment(0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.get_real(&[vr(&f, "payload_roll")], &mut x).unwrap();
    assert_eq!(x[0], 0.0);
    // parameters are back at their start values too
    i.get_real(&[vr(&f, "robot_x")], &mut x).unwrap();
    assert_eq!(x[0], payload_leveler::names::DEFAULT_ROBOT[0]);
    i.set_real(&[vr(&f, "robot_x"), vr(&f, "robot_y")], &[0.4, -0.7])
        .unwrap();
    i.exit_initialization_mode().unwrap();
    let again = drive(&mut i, &f, 0.0, 500);
    assert!(bits(&first) == bits(&again), "after reset the run differs");
    // FMU state pointers: NULL and foreign ones are refused
    let c = i.raw();
    let api = f.api;
    let mut fake = [0u64; 4];
    // SAFETY: live component; a NULL and a fake state pointer, which must be refused.
    unsafe {
        assert_eq!((api.set_fmu_state)(c, null_mut()), fmi2Error);
        assert_eq!(
            (api.set_fmu_state)(c, fake.as_mut_ptr() as fmi2FMUstate),
            fmi2Error
        );
        let mut st: fmi2FMUstate = null_mut();
        assert_eq!((api.free_fmu_state)(c, &mut st), fmi2OK);
        assert_eq!((api.get_fmu_state)(c, &mut st), fmi2OK);
        let mut size = 0;
        assert_eq!((api.serialized_fmu_state_size)(c, st, &mut size), fmi2OK);
        let mut small = vec![0 as fmi2Byte; size - 1];
        assert_eq!(
            (api.serialize_fmu_state)(c, st, small.as_mut_ptr(), size - 1),
            fmi2Error
        );
        // re-getting into the same state overwrites it in place
        let before = st;
        assert_eq!((api.get_fmu_state)(c, &mut st), fmi2OK);
        assert_eq!(st, before);
        assert_eq!((api.free_fmu_state)(c, &mut st), fmi2OK);
        assert!(st.is_null());
    }
}

#[test]
fn instances_on_threads_match_sequential_results() {
    let f = open();
    // each instance its own piston position: results that went to the wrong instance differ
    let at = |k: usize| (0.1 * k as f64 - 0.8, 0.7 - 0.09 * k as f64);
    let seq: Vec<_> = (0..16)
        .map(|k| {
            let (x, y) = at(k);
            let mut i = ready_at(&f, &format!("seq{k}"), x, y);
            let r = drive(&mut i, &f, 0.0, 300);
            assert!(
                leveling_active(&mut i, &f),
                "instance {k} never left start-up"
            );
            r
        })
        .collect();
    for a in 0..16 {
        for b in a + 1..16 {
            assert_ne!(
                seq[a], seq[b],
                "instances {a} and {b} gave the same results"
            );
        }
    }
    let handles: Vec<_> = (0..16)
        .map(|k| {
            let f = Arc::clone(&f);
            let (x, y) = at(k);
            // create on this thread, step and free on another
            let mut i = ready_at(&f, &format!("par{k}"), x, y);
            std::thread::spawn(move || drive(&mut i, &f, 0.0, 300))
        })
        .collect();
    for (k, h) in handles.into_iter().enumerate() {
        assert_eq!(h.join().unwrap(), seq[k], "instance {k}");
    }
}

#[test]
fn debug_logging_reports_events_through_the_environment() {
    let f = open();
    let mut i = f.instantiate("dbg", true, false).unwrap();
    i.setup_experiment(0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    i.set_real(&[vr(&f, "piston_length")], &[0.125]).unwrap();
    i.do_step(0.0, 0.001).unwrap();
    let log = i.take_log();
    assert!(
        log.iter()
            .any(|r| r.category == "logCalls" && r.message == "fmi2DoStep")
    );
    assert!(
        log.iter()
            .any(|r| r.category == "logEvents" && r.message.contains("start-up done"))
    );
    assert!(log.iter().all(|r| r.instance == "dbg"));
}

#[test]
fn binaries_export_exactly_the_34_fmi2_and_75_fmi3_functions() {
    // (TransportPlant: and `dRand`, see below)
    // one library serves the FMI 2.0 and the FMI 3.0 FMU (`export_fmi2!` + `export_fmi3!`)
    for id in ["PayloadLeveler", "TransportPlant", "TeamMotion"] {
        let lib = levelsim::export::find_library(id, None).expect("build the workspace first");
        let out = std::process::Command::new("nm")
            .args(["-D", "--defined-only"])
            .arg(&lib)
            .output()
            .expect("nm (binutils)");
        assert!(out.status.success());
        let mut syms: Vec<String> = String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter_map(|l| l.split_whitespace().nth(2).map(str::to_string))
            .collect();
        syms.sort();
        let mut want: Vec<String> = FMI2_CS_FUNCTIONS
            .iter()
            .chain(fmu::fmi3::types::FMI3_FUNCTIONS.iter())
            .map(|s| s.to_string())
            .collect();
        // and the plant's ODE generator (plant-ode/src/ode.rs): ODE binds QuickStep's draws to
        // it, so that instances step on a master's threads at once, each with its own seed
        if id == "TransportPlant" {
            want.push("dRand".into());
        }
        want.sort();
        assert_eq!(syms, want, "{id}: exported symbols");
    }
}

/// In Initialization Mode a getter answers the initial state computed from what is set; while
/// the values set do not fit together yet (a stroke below the mean length), it answers the
/// values as they stand with `fmi2Warning` and says why, and once they fit it answers the
/// initial state with `fmi2OK`; values that still do not fit at exit are refused there.
#[test]
fn a_getter_in_initialization_mode_warns_while_the_values_do_not_fit() {
    let f = open();
    let mut i = f.instantiate("w", false, false).unwrap();
    i.setup_experiment(0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    let (stroke, target) = (vr(&f, "stroke"), [vr(&f, "piston_target")]);
    let get = |i: &Instance| {
        let mut out = [f64::NAN];
        // SAFETY: a live instance of this FMU; one value reference and one slot.
        let s = unsafe { (f.api.get_real)(i.raw(), target.as_ptr(), 1, out.as_mut_ptr()) };
        (s, out[0])
    };
    i.set_real(&[stroke], &[0.1]).unwrap();
    let (s, _) = get(&i);
    assert_eq!(s, fmi2Warning);
    assert!(
        i.take_log()
            .iter()
            .any(|r| r.status == fmi2Warning && r.message.contains("cannot be computed")),
        "the warning says why"
    );
    i.set_real(&[stroke], &[0.25]).unwrap();
    // the initial target: the measured length (start: the mean, 0.125 m) within the stroke
    assert_eq!(get(&i), (fmi2OK, 0.125));
    i.set_real(&[stroke], &[0.1]).unwrap();
    assert!(i.exit_initialization_mode().is_err());
}
