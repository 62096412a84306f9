//! The FMI 3.0 edge through its Rust ABI (the generic bodies the macro wraps), with a toy model:
//! typed access by FMI 3.0 value reference, `fmi3DoStep`'s flags, refusals with their logged
//! reasons, FMU states, and the XML of the same table.

use super::ffi;
use super::types::*;
use crate::bytes::{Reader, Writer};
use crate::{
    BooleanVar, Error, IntegerVar, Log, Model, ModelError, ModelMeta, RealVar, Spec, StepOutcome,
    Store, VarTable,
};
use std::ffi::{CStr, CString};
use std::path::Path;
use std::sync::Mutex;

struct Toy {
    v: Vars,
    integral: f64,
}

#[derive(Clone, Copy)]
struct Vars {
    u: RealVar,
    gain: IntegerVar,
    enable: BooleanVar,
    y: RealVar,
    steps: IntegerVar,
    positive: BooleanVar,
}

fn table() -> (VarTable, Vars) {
    let mut t = VarTable::new();
    let u = t
        .real(
            "u",
            Spec::INPUT,
            0.0,
            Some("m"),
            (Some(-10.0), Some(10.0)),
            "1 panics, 3 discards, 4 stops",
        )
        .unwrap();
    let gain = t
        .integer("gain", Spec::PARAMETER, 2, (Some(0), Some(5)), "")
        .unwrap();
    t.string("label", Spec::PARAMETER, "toy", "a string")
        .unwrap();
    let enable = t.boolean("enable", Spec::INPUT_DISCRETE, true, "").unwrap();
    let y = t
        .real(
            "y",
            Spec::OUTPUT,
            0.0,
            None,
            (None, None),
            "gain * integral of u",
        )
        .unwrap();
    let steps = t
        .integer("steps", Spec::OUTPUT_DISCRETE, 0, (None, None), "")
        .unwrap();
    let positive = t
        .boolean("positive", Spec::OUTPUT_DISCRETE, false, "")
        .unwrap();
    // y depends on u here, to see the list reach both edges
    t.step_dependencies("y", &["u"]).unwrap();
    // y's initial value is its start whatever is set; steps and positive declare nothing
    t.initial_dependencies("y", &[]).unwrap();
    (
        t,
        Vars {
            u,
            gain,
            enable,
            y,
            steps,
            positive,
        },
    )
}

impl Model for Toy {
    const IDENTIFIER: &'static str = "Toy3";
    type Config = ();
    fn config(_: Option<&Path>) -> Result<(), ModelError> {
        Ok(())
    }
    fn meta(_: &()) -> ModelMeta {
        ModelMeta {
            model_name: "Toy3".into(),
            description: "toy".into(),
            default_step: 0.1,
            default_stop: 1.0,
        }
    }
    fn table(_: &()) -> Result<VarTable, Error> {
        Ok(table().0)
    }
    fn new(_: &(), _: &VarTable) -> Result<Self, ModelError> {
        Ok(Toy {
            v: table().1,
            integral: 0.0,
        })
    }
    fn initialize(&mut self, _: &mut Store, _: f64, _: &mut dyn Log) -> Result<(), ModelError> {
        Ok(())
    }
    fn do_step(
        &mut self,
        s: &mut Store,
        _: f64,
        h: f64,
        _: &mut dyn Log,
    ) -> Result<StepOutcome, ModelError> {
        let u = s.real(self.v.u);
        match u as i32 {
            1 => panic!("toy panics on purpose"),
            3 => return Err(ModelError::Discard("toy discard".into())),
            _ => {}
        }
        if s.boolean(self.v.enable) {
            self.integral += u * h;
        }
        s.set_real(self.v.y, f64::from(s.integer(self.v.gain)) * self.integral);
        s.set_integer(self.v.steps, s.integer(self.v.steps) + 1);
        s.set_boolean(self.v.positive, self.integral > 0.0);
        if u as i32 == 4 {
            return Ok(StepOutcome::Terminate("payload fell".into()));
        }
        Ok(StepOutcome::Continue)
    }
    fn save(&self, out: &mut Writer) {
        out.f64(self.integral);
    }
    fn restore(&mut self, input: &mut Reader<'_>) -> Result<(), Error> {
        self.integral = input.f64()?;
        Ok(())
    }
}

// FMI 3.0 value references: 0 time, then the table's order + 1.
const U: u32 = 1;
const GAIN: u32 = 2;
const LABEL: u32 = 3;
const ENABLE: u32 = 4;
const Y: u32 = 5;
const STEPS: u32 = 6;
const POSITIVE: u32 = 7;

struct Env(Mutex<Vec<(fmi3Status, String, String)>>);

unsafe extern "C" fn log(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    cat: fmi3String,
    msg: fmi3String,
) {
    // SAFETY: env is the &Env the test passed; strings are valid for the call.
    let env = unsafe { &*(env as *const Env) };
    let (cat, msg) = unsafe { (CStr::from_ptr(cat), CStr::from_ptr(msg)) };
    env.0.lock().unwrap().push((
        status,
        cat.to_string_lossy().into(),
        msg.to_string_lossy().into(),
    ));
}

impl Env {
    fn last(&self) -> String {
        self.0
            .lock()
            .unwrap()
            .last()
            .map(|m| m.2.clone())
            .unwrap_or_default()
    }
}

fn token() -> CString {
    CString::new(table().0.guid(Toy::IDENTIFIER)).unwrap()
}

fn instantiate(env: &Env, event_mode: u8) -> fmi3Instance {
    let name = c"toy";
    let tok = token();
    // SAFETY: valid strings and a logger that outlives the instance.
    unsafe {
        ffi::instantiate_co_simulation::<Toy>(
            name.as_ptr(),
            tok.as_ptr(),
            std::ptr::null(),
            0,
            0,
            event_mode,
            1,
            std::ptr::null(),
            0,
            env as *const Env as *mut _,
            Some(log),
            None,
        )
    }
}

/// Instantiated, initialised (u = 2, stop time 10), in Step Mode.
fn ready(env: &Env) -> fmi3Instance {
    let c = instantiate(env, 0);
    assert!(!c.is_null(), "{}", env.last());
    unsafe {
        assert_eq!(
            ffi::enter_initialization_mode::<Toy>(c, 0, 0.0, 0.0, 1, 10.0),
            fmi3OK
        );
        assert_eq!(
            ffi::set_float64::<Toy>(c, [U].as_ptr(), 1, [2.0].as_ptr(), 1),
            fmi3OK
        );
        assert_eq!(ffi::exit_initialization_mode::<Toy>(c), fmi3OK);
    }
    c
}

struct Flags {
    status: fmi3Status,
    event: bool,
    terminate: bool,
    early: bool,
    last: f64,
}

fn step(c: fmi3Instance, t: f64, h: f64) -> Flags {
    let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
    // SAFETY: valid out pointers.
    let status = unsafe {
        ffi::do_step::<Toy>(
            c,
            t,
            h,
            1,
            &mut event,
            &mut terminate,
            &mut early,
            &mut last,
        )
    };
    Flags {
        status,
        event,
        terminate,
        early,
        last,
    }
}

fn get_f64(c: fmi3Instance, vrs: &[u32]) -> (fmi3Status, Vec<f64>) {
    let mut v = vec![f64::NAN; vrs.len()];
    // SAFETY: arrays of the passed lengths.
    let s = unsafe { ffi::get_float64::<Toy>(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), v.len()) };
    (s, v)
}

#[test]
fn typed_access_by_global_value_reference_and_honest_do_step_flags() {
    let env = Env(Mutex::new(Vec::new()));
    let c = ready(&env);
    let f = step(c, 0.0, 0.5);
    assert_eq!(
        (f.status, f.event, f.terminate, f.early, f.last),
        (fmi3OK, false, false, false, 0.5)
    );
    // time (vr 0) and y = gain * integral = 2 * (2 * 0.5), in one call
    assert_eq!(get_f64(c, &[0, Y, U]), (fmi3OK, vec![0.5, 2.0, 2.0]));
    let (mut steps, mut gain) = ([0i32], [0i32]);
    let mut flags = [false; 2];
    let mut label: [fmi3String; 1] = [std::ptr::null()];
    unsafe {
        assert_eq!(
            ffi::get_int32::<Toy>(c, [STEPS].as_ptr(), 1, steps.as_mut_ptr(), 1),
            fmi3OK
        );
        assert_eq!(
            ffi::get_int32::<Toy>(c, [GAIN].as_ptr(), 1, gain.as_mut_ptr(), 1),
            fmi3OK
        );
        assert_eq!(
            ffi::get_boolean::<Toy>(c, [POSITIVE, ENABLE].as_ptr(), 2, flags.as_mut_ptr(), 2),
            fmi3OK
        );
        assert_eq!(
            ffi::get_string::<Toy>(c, [LABEL].as_ptr(), 1, label.as_mut_ptr(), 1),
            fmi3OK
        );
        assert_eq!(CStr::from_ptr(label[0]).to_str().unwrap(), "toy");
        // switch the integration off through a Boolean input
        assert_eq!(
            ffi::set_boolean::<Toy>(c, [ENABLE].as_ptr(), 1, [0u8].as_ptr(), 1),
            fmi3OK
        );
    }
    assert_eq!((steps[0], gain[0], flags), (1, 2, [true, true]));
    let f = step(c, 0.5, 0.25);
    assert_eq!((f.status, f.last), (fmi3OK, 0.75));
    assert_eq!(get_f64(c, &[Y]).1, vec![2.0]);
    unsafe {
        assert_eq!(ffi::terminate::<Toy>(c), fmi3OK);
        ffi::free_instance::<Toy>(c);
    }
}

#[test]
fn a_model_that_stops_or_discards_says_so_in_the_flags() {
    let env = Env(Mutex::new(Vec::new()));
    let c = ready(&env);
    unsafe {
        assert_eq!(
            ffi::set_float64::<Toy>(c, [U].as_ptr(), 1, [4.0].as_ptr(), 1),
            fmi3OK
        )
    };
    let f = step(c, 0.0, 0.1);
    // the step was done, then the model asked to stop
    assert_eq!(
        (f.status, f.terminate, f.early, f.last),
        (fmi3Warning, true, false, 0.1)
    );
    assert!(
        env.last()
            .contains("fmi3DoStep: the model asks to stop at t = 0.1: payload fell"),
        "{}",
        env.last()
    );
    // no further step; the reason names the FMI 3.0 call and state
    assert_eq!(step(c, 0.1, 0.1).status, fmi3Error);
    assert!(
        env.last()
            .starts_with("toy: fmi3DoStep: not allowed in state StepMode after"),
        "{}",
        env.last()
    );
    unsafe { assert_eq!(ffi::terminate::<Toy>(c), fmi3OK) };
    unsafe { ffi::free_instance::<Toy>(c) };

    let c = ready(&env);
    unsafe {
        assert_eq!(
            ffi::set_float64::<Toy>(c, [U].as_ptr(), 1, [3.0].as_ptr(), 1),
            fmi3OK
        )
    };
    let f = step(c, 0.0, 0.1);
    assert_eq!(
        (f.status, f.terminate, f.early, f.last),
        (fmi3Discard, true, false, 0.0)
    );
    assert!(
        env.last().contains("discarded: toy discard"),
        "{}",
        env.last()
    );
    unsafe { ffi::free_instance::<Toy>(c) };

    // a panic in the model is fmi3Error with the reason, not an unwind into C
    let c = ready(&env);
    unsafe {
        assert_eq!(
            ffi::set_float64::<Toy>(c, [U].as_ptr(), 1, [1.0].as_ptr(), 1),
            fmi3OK
        )
    };
    assert_eq!(step(c, 0.0, 0.1).status, fmi3Error);
    assert!(
        env.last().contains("toy panics on purpose"),
        "{}",
        env.last()
    );
    unsafe { ffi::free_instance::<Toy>(c) };
}

#[test]
fn refusals_are_fmi3_errors_with_a_logged_reason() {
    let env = Env(Mutex::new(Vec::new()));
    let c = ready(&env);
    let refused = |s: fmi3Status, want: &str| {
        assert_eq!(s, fmi3Error, "expected a refusal containing `{want}`");
        assert!(
            env.last().contains(want),
            "`{}` does not contain `{want}`",
            env.last()
        );
    };
    let mut out = [0.0f64; 2];
    let mut b = [false];
    let mut i64s = [0i64];
    unsafe {
        refused(
            ffi::get_float64::<Toy>(c, [POSITIVE].as_ptr(), 1, out.as_mut_ptr(), 1),
            "fmi3GetFloat64: value reference 7 is not a Float64 variable of Toy3: it is `positive` (Boolean)",
        );
        refused(
            ffi::get_float64::<Toy>(c, [99].as_ptr(), 1, out.as_mut_ptr(), 1),
            "it is no variable (valid: 0..=7)",
        );
        refused(
            ffi::get_float64::<Toy>(c, [U, Y].as_ptr(), 2, out.as_mut_ptr(), 1),
            "nValues = 1 but nValueReferences = 2",
        );
        refused(
            ffi::get_boolean::<Toy>(c, [0].as_ptr(), 1, b.as_mut_ptr(), 1),
            "it is `time` (Float64, the independent variable)",
        );
        refused(
            ffi::set_float64::<Toy>(c, [0].as_ptr(), 1, [1.0].as_ptr(), 1),
            "`time` (value reference 0) is the independent variable",
        );
        refused(
            ffi::set_float64::<Toy>(c, [Y].as_ptr(), 1, [1.0].as_ptr(), 1),
            "fmi3SetFloat64: cannot set `y`",
        );
        refused(
            ffi::set_float64::<Toy>(c, [U].as_ptr(), 1, [f64::NAN].as_ptr(), 1),
            "fmi3SetFloat64: `u` = NaN is not a finite number",
        );
        refused(
            ffi::set_float64::<Toy>(c, [U].as_ptr(), 1, [11.0].as_ptr(), 1),
            "is outside [-10, 10]",
        );
        refused(
            ffi::set_int32::<Toy>(c, [GAIN].as_ptr(), 1, [3].as_ptr(), 1),
            "fixed parameter, settable only before fmi3ExitInitializationMode",
        );
        refused(
            ffi::set_boolean::<Toy>(c, [ENABLE].as_ptr(), 1, [2u8].as_ptr(), 1),
            "values[0] is the byte 2",
        );
        refused(
            ffi::get_float64::<Toy>(c, std::ptr::null(), 1, out.as_mut_ptr(), 1),
            "`valueReferences` is NULL with a count of 1",
        );
        // types no variable has: nothing asked, nothing to do; anything asked, refused
        assert_eq!(
            ffi::no_such_type::<Toy>(
                c,
                std::ptr::null(),
                0,
                "fmi3GetInt64",
                "Int64",
                crate::instance::mask::GET
            ),
            fmi3OK
        );
        refused(
            ffi::no_such_type::<Toy>(
                c,
                [STEPS].as_ptr(),
                1,
                "fmi3GetInt64",
                "Int64",
                crate::instance::mask::GET,
            ),
            "fmi3GetInt64: Toy3 has no Int64 variables; value reference 6 is `steps` (Int32)",
        );
        let _ = &mut i64s;
        refused(
            ffi::unsupported::<Toy>(
                c,
                "fmi3EnterEventMode",
                crate::instance::mask::FMU_STATE,
                "has no event mode",
            ),
            "fmi3EnterEventMode: Toy3 has no event mode",
        );
        // the values did not change
        assert_eq!(get_f64(c, &[U]).1, vec![2.0]);
        // state machine words are FMI 3.0's
        refused(
            ffi::enter_initialization_mode::<Toy>(c, 0, 0.0, 0.0, 0, 0.0),
            "fmi3EnterInitializationMode: not allowed in state StepMode",
        );
        ffi::free_instance::<Toy>(c);
    }
    // instantiation: event mode asked for, wrong token, Model Exchange
    assert!(instantiate(&env, 1).is_null());
    assert!(
        env.last()
            .contains("eventModeUsed = true, but Toy3 has no event mode"),
        "{}",
        env.last()
    );
    let bad = c"{0}";
    let c = unsafe {
        ffi::instantiate_co_simulation::<Toy>(
            c"x".as_ptr(),
            bad.as_ptr(),
            std::ptr::null(),
            0,
            0,
            0,
            0,
            std::ptr::null(),
            0,
            &env as *const Env as *mut _,
            Some(log),
            None,
        )
    };
    assert!(c.is_null());
    assert!(
        env.last()
            .contains("fmi3InstantiateCoSimulation: GUID `{0}` does not match"),
        "{}",
        env.last()
    );
    let c = unsafe {
        ffi::instantiate_other::<Toy>(
            "fmi3InstantiateModelExchange",
            c"x".as_ptr(),
            0,
            &env as *const Env as *mut _,
            Some(log),
        )
    };
    assert!(c.is_null());
    assert!(
        env.last().contains("Co-Simulation FMU only"),
        "{}",
        env.last()
    );
    // no logger at all is allowed in FMI 3.0
    let tok = token();
    let c = unsafe {
        ffi::instantiate_co_simulation::<Toy>(
            c"quiet".as_ptr(),
            tok.as_ptr(),
            std::ptr::null(),
            0,
            0,
            0,
            0,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            None,
            None,
        )
    };
    assert!(!c.is_null());
    unsafe { ffi::free_instance::<Toy>(c) };
}

#[test]
fn fmu_states_restore_and_serialise_bit_identically() {
    let env = Env(Mutex::new(Vec::new()));
    let c = ready(&env);
    let run = |c, t0: f64| -> Vec<f64> {
        (0..5)
            .flat_map(|k| {
                let t = t0 + 0.1 * k as f64;
                assert_eq!(step(c, t, 0.1).status, fmi3OK, "{}", env.last());
                get_f64(c, &[0, Y]).1
            })
            .collect()
    };
    run(c, 0.0);
    let t0 = get_f64(c, &[0]).1[0];
    let mut s: fmi3FMUState = std::ptr::null_mut();
    unsafe { assert_eq!(ffi::get_fmu_state::<Toy>(c, &mut s), fmi3OK) };
    let a = run(c, t0);
    unsafe { assert_eq!(ffi::set_fmu_state::<Toy>(c, s), fmi3OK) };
    let b = run(c, t0);
    assert_eq!(a, b);
    let mut size = 0usize;
    unsafe {
        assert_eq!(
            ffi::serialized_fmu_state_size::<Toy>(c, s, &mut size),
            fmi3OK
        )
    };
    let mut bytes = vec![0u8; size];
    unsafe {
        assert_eq!(
            ffi::serialize_fmu_state::<Toy>(c, s, bytes.as_mut_ptr(), size),
            fmi3OK
        );
        assert_eq!(ffi::free_fmu_state::<Toy>(c, &mut s), fmi3OK);
        assert!(s.is_null());
    }
    let mut s2: fmi3FMUState = std::ptr::null_mut();
    unsafe {
        assert_eq!(
            ffi::deserialize_fmu_state::<Toy>(c, bytes.as_ptr(), size, &mut s2),
            fmi3OK
        );
        assert_eq!(ffi::set_fmu_state::<Toy>(c, s2), fmi3OK);
    }
    assert_eq!(run(c, t0), a);
    // a corrupted byte is refused with the reason
    bytes[size / 2] ^= 1;
    let mut s3: fmi3FMUState = std::ptr::null_mut();
    unsafe {
        assert_eq!(
            ffi::deserialize_fmu_state::<Toy>(c, bytes.as_ptr(), size, &mut s3),
            fmi3Error
        );
        assert!(
            env.last()
                .contains("fmi3DeserializeFMUState: FMU state: checksum mismatch"),
            "{}",
            env.last()
        );
        assert_eq!(ffi::free_fmu_state::<Toy>(c, &mut s2), fmi3OK);
        // reset: back to Instantiated with the start values
        assert_eq!(ffi::reset::<Toy>(c), fmi3OK);
        assert_eq!(
            ffi::enter_initialization_mode::<Toy>(c, 0, 0.0, 0.0, 0, 0.0),
            fmi3OK
        );
        assert_eq!(ffi::exit_initialization_mode::<Toy>(c), fmi3OK);
    }
    assert_eq!(get_f64(c, &[0, U, Y]).1, vec![0.0, 0.0, 0.0]);
    unsafe { ffi::free_instance::<Toy>(c) };
}

#[test]
fn dependencies_agree_between_the_c_edge_and_the_xml() {
    let env = Env(Mutex::new(Vec::new()));
    let c = ready(&env);
    let mut n = 9usize;
    let (mut e1, mut ind, mut e2, mut k) = ([9usize], [9u32], [9usize], [9i32]);
    unsafe {
        assert_eq!(
            ffi::get_number_of_variable_dependencies::<Toy>(c, Y, &mut n),
            fmi3OK
        );
        assert_eq!(n, 1);
        assert_eq!(
            ffi::get_variable_dependencies::<Toy>(
                c,
                Y,
                e1.as_mut_ptr(),
                ind.as_mut_ptr(),
                e2.as_mut_ptr(),
                k.as_mut_ptr(),
                1
            ),
            fmi3OK
        );
        assert_eq!(
            ffi::get_number_of_variable_dependencies::<Toy>(c, U, &mut n),
            fmi3Error
        );
        assert!(env.last().contains("not an output"), "{}", env.last());
        ffi::free_instance::<Toy>(c);
    }
    assert_eq!((e1[0], ind[0], e2[0], k[0]), (0, U, 0, fmi3Dependent));
    let md = super::describe::describe::<Toy>(&()).unwrap();
    let xml = md.to_xml().unwrap();
    assert!(
        xml.contains("<Float64 name=\"time\" valueReference=\"0\""),
        "{xml}"
    );
    assert!(
        xml.contains("<Float64 name=\"u\" valueReference=\"1\""),
        "{xml}"
    );
    assert!(
        xml.contains("<Int32 name=\"gain\" valueReference=\"2\""),
        "{xml}"
    );
    assert!(xml.contains("<String name=\"label\" valueReference=\"3\" description=\"a string\" causality=\"parameter\" variability=\"fixed\">\n      <Start value=\"toy\"/>"), "{xml}");
    assert!(
        xml.contains("<Output valueReference=\"5\" dependencies=\"1\"/>"),
        "{xml}"
    );
    assert!(
        xml.contains("<Output valueReference=\"6\" dependencies=\"\"/>"),
        "{xml}"
    );
    assert!(
        xml.contains("<InitialUnknown valueReference=\"5\" dependencies=\"\"/>"),
        "{xml}"
    );
    assert!(
        xml.contains("<InitialUnknown valueReference=\"6\"/>"),
        "{xml}"
    );
    assert!(
        xml.contains(&format!(
            "instantiationToken=\"{}\"",
            token().to_str().unwrap()
        )),
        "{xml}"
    );
    assert!(
        xml.contains("canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\""),
        "{xml}"
    );
}
