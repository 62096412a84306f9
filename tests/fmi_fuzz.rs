//! Call-sequence fuzzing (proptest) of PayloadLeveler.so through its C ABI against a model of
//! the FMI 2.0 CS state machine: every call allowed by the model must succeed, every other one
//! must return fmi2Error (never crash), and a refused call must change nothing. Plus arbitrary
//! bytes into the modelDescription parser and into fmi2DeSerializeFMUstate.

use fmi2_import::{Fmu, Instance};
use fmi2_sys::*;
use proptest::prelude::*;
use std::sync::{Arc, OnceLock};

fn fmu() -> Arc<Fmu> {
    static F: OnceLock<std::path::PathBuf> = OnceLock::new();
    let p = F.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("levelsim-fuzz-{}", std::process::id()));
        levelsim::export::export_payload_leveler(&d, None).expect("build the workspace first")
    });
    Fmu::open(p).unwrap()
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum S {
    Instantiated,
    Init,
    Step,
    Terminated,
    /// After the model refused its parameters in fmi2ExitInitializationMode.
    Error,
}

/// The default `mean_length` [m]: a stroke below it is refused when initialisation ends.
const MEAN_LENGTH: f64 = 0.125;
/// The `stroke` variable's minimum [m].
const STROKE_MIN: f64 = 1e-6;

/// Everything observable of an instance: its serialised FMU state (state machine, time, every
/// variable, the model's internals), its Reals where fmi2GetReal is allowed, and the last
/// successful time where fmi2GetRealStatus is allowed.
fn observe(f: &Fmu, c: fmi2Component, n_real: u32) -> (Vec<u8>, Vec<u64>, Option<u64>) {
    let a = f.api;
    // SAFETY: live component; buffers sized as the FMU says.
    unsafe {
        let mut p: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!((a.get_fmu_state)(c, &mut p), fmi2OK);
        let mut n = 0usize;
        assert_eq!((a.serialized_fmu_state_size)(c, p, &mut n), fmi2OK);
        let mut bytes = vec![0u8; n];
        assert_eq!(
            (a.serialize_fmu_state)(c, p, bytes.as_mut_ptr() as *mut fmi2Byte, n),
            fmi2OK
        );
        (a.free_fmu_state)(c, &mut p);
        let vrs: Vec<u32> = (0..n_real).collect();
        let mut reals = vec![0.0; vrs.len()];
        // (fmi2Warning: in Initialization Mode with values that do not fit together yet, the
        // values as they stand)
        let got = (a.get_real)(c, vrs.as_ptr(), vrs.len(), reals.as_mut_ptr());
        let reals = if got == fmi2OK || got == fmi2Warning {
            reals.iter().map(|x| x.to_bits()).collect()
        } else {
            Vec::new()
        };
        let mut t = 0.0;
        let last =
            ((a.get_real_status)(c, fmi2LastSuccessfulTime, &mut t) == fmi2OK).then(|| t.to_bits());
        (bytes, reals, last)
    }
}

#[derive(Debug, Clone)]
enum Op {
    Setup,
    Enter,
    Exit,
    Step(bool),
    Terminate,
    Reset,
    GetReal(u32),
    SetInput(f64),
    SetNan,
    SetFixed(f64),
    SetOutput,
    StateRoundTrip,
    DeserializeGarbage(Vec<u8>),
    CancelStep,
    GetStatus,
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        Just(Op::Setup),
        Just(Op::Enter),
        Just(Op::Exit),
        any::<bool>().prop_map(Op::Step),
        Just(Op::Terminate),
        Just(Op::Reset),
        (0u32..40).prop_map(Op::GetReal),
        (-1.0f64..1.0).prop_map(Op::SetInput),
        Just(Op::SetNan),
        // strokes on both sides of the default mean_length (0.125 m), and below the minimum
        prop_oneof![(0.0f64..0.5), (0.0f64..2e-6)].prop_map(Op::SetFixed),
        Just(Op::SetOutput),
        Just(Op::StateRoundTrip),
        proptest::collection::vec(any::<u8>(), 0..64).prop_map(Op::DeserializeGarbage),
        Just(Op::CancelStep),
        Just(Op::GetStatus),
    ]
}

fn run_sequence(f: &Arc<Fmu>, ops: &[Op]) -> Result<(), TestCaseError> {
    let inst: Instance = f.instantiate("fuzz", false, false).unwrap();
    let c = inst.raw();
    let a = f.api;
    let vr = |n: &str| f.description.variable(n).unwrap().value_reference;
    let (roll, stroke_vr, force) = (vr("payload_roll"), vr("stroke"), vr("piston_force"));
    let n_real = f
        .description
        .variables()
        .iter()
        .filter(|v| v.real.is_some())
        .count() as u32;
    let mut s = S::Instantiated;
    let mut t = 0.0f64;
    let mut stroke = 0.25f64;
    for o in ops {
        inst.take_log();
        let seen = observe(f, c, n_real);
        inst.take_log();
        // SAFETY: live component; every pointer passed is valid for the count given.
        let st = unsafe {
            match o {
                Op::Setup => (a.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0),
                Op::Enter => (a.enter_initialization_mode)(c),
                Op::Exit => (a.exit_initialization_mode)(c),
                Op::Step(good) => (a.do_step)(c, if *good { t } else { t + 1.0 }, 0.001, 1),
                Op::Terminate => (a.terminate)(c),
                Op::Reset => (a.reset)(c),
                Op::GetReal(v) => {
                    let mut x = 0.0;
                    (a.get_real)(c, v, 1, &mut x)
                }
                Op::SetInput(x) => (a.set_real)(c, &roll, 1, x),
                Op::SetNan => (a.set_real)(c, &roll, 1, &f64::NAN),
                Op::SetFixed(x) => (a.set_real)(c, &stroke_vr, 1, x),
                Op::SetOutput => (a.set_real)(c, &force, 1, &1.0),
                Op::StateRoundTrip => {
                    let mut p: fmi2FMUstate = std::ptr::null_mut();
                    let g = (a.get_fmu_state)(c, &mut p);
                    let r = if g == fmi2OK {
                        (a.set_fmu_state)(c, p)
                    } else {
                        g
                    };
                    (a.free_fmu_state)(c, &mut p);
                    r
                }
                Op::DeserializeGarbage(b) => {
                    let mut p: fmi2FMUstate = std::ptr::null_mut();
                    let r = (a.deserialize_fmu_state)(
                        c,
                        b.as_ptr() as *const fmi2Byte,
                        b.len(),
                        &mut p,
                    );
                    if !p.is_null() {
                        (a.free_fmu_state)(c, &mut p);
                    }
                    r
                }
                Op::CancelStep => (a.cancel_step)(c),
                Op::GetStatus => {
                    let mut x = 0.0;
                    (a.get_real_status)(c, fmi2LastSuccessfulTime, &mut x)
                }
            }
        };
        // the model of the standard
        let expect_ok = match o {
            Op::Setup => s == S::Instantiated,
            Op::Enter => s == S::Instantiated,
            Op::Exit => s == S::Init && stroke >= MEAN_LENGTH,
            Op::Step(good) => *good && s == S::Step,
            Op::Terminate => s == S::Step,
            Op::Reset => true,
            Op::GetReal(v) => *v < n_real && s != S::Instantiated,
            Op::SetInput(_) => matches!(s, S::Instantiated | S::Init | S::Step),
            Op::SetNan | Op::SetOutput | Op::DeserializeGarbage(_) | Op::CancelStep => false,
            Op::SetFixed(x) => matches!(s, S::Instantiated | S::Init) && *x >= STROKE_MIN,
            Op::StateRoundTrip => true,
            Op::GetStatus => matches!(s, S::Step | S::Terminated),
        };
        // the model refuses its parameters: fmi2Error and the Error state, by the standard
        let model_error = matches!(o, Op::Exit) && s == S::Init && stroke < MEAN_LENGTH;
        // in Initialization Mode with a stroke below the mean length the initial values cannot
        // be computed yet: a getter answers the values as they stand, with fmi2Warning
        let warns = matches!(o, Op::GetReal(_)) && s == S::Init && stroke < MEAN_LENGTH;
        prop_assert!(
            st == fmi2OK || st == fmi2Error || (warns && st == fmi2Warning),
            "status {st} for {o:?}"
        );
        prop_assert_eq!(
            st == fmi2Warning,
            warns && expect_ok,
            "{:?} in {:?} gave {}",
            o,
            s,
            st
        );
        let st = if st == fmi2Warning { fmi2OK } else { st };
        prop_assert_eq!(st == fmi2OK, expect_ok, "{:?} in {:?} gave {}", o, s, st);
        if st == fmi2OK {
            match o {
                Op::Enter => s = S::Init,
                Op::Exit => s = S::Step,
                Op::Step(_) => t += 0.001,
                Op::Terminate => s = S::Terminated,
                Op::Reset => {
                    s = S::Instantiated;
                    t = 0.0;
                    stroke = 0.25;
                }
                Op::SetFixed(x) => stroke = *x,
                _ => {}
            }
        } else if model_error {
            let log = inst.take_log();
            prop_assert!(
                log.iter().any(|r| r.message.contains("mean_length")),
                "the refusal names the parameter: {:?}",
                log
            );
            s = S::Error;
        } else {
            // a refused call says why (through the logger) and changes nothing the importer
            // can observe
            prop_assert!(
                !inst.take_log().is_empty(),
                "{:?} refused without a logged reason",
                o
            );
            let now = observe(f, c, n_real);
            prop_assert!(now == seen, "{:?} was refused but changed the instance", o);
        }
        // after every call the instance is in the state the model says: fmi2GetReal and
        // fmi2GetRealStatus, allowed in some states only, answer as they may there
        let (_, reals, last) = observe(f, c, n_real);
        prop_assert_eq!(
            !reals.is_empty(),
            s != S::Instantiated,
            "after {:?} (model state {:?}): fmi2GetReal answered {}",
            o,
            s,
            !reals.is_empty()
        );
        prop_assert_eq!(
            last.is_some(),
            matches!(s, S::Step | S::Terminated),
            "after {:?} (model state {:?}): fmi2GetRealStatus answered {}",
            o,
            s,
            last.is_some()
        );
        let _ = t;
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn random_call_sequences_follow_the_state_machine(ops in proptest::collection::vec(op(), 1..40)) {
        let f = fmu();
        run_sequence(&f, &ops)?;
    }

    #[test]
    fn model_description_parser_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = modeldescription::ModelDescription::from_xml(&text);
    }

    #[test]
    fn mutated_descriptions_never_panic(pos in 0usize..4000, byte in any::<u8>(), cut in 0usize..4000) {
        const XML: &str = include_str!("../modeldescription/tests/fixtures/bouncing_ball.xml");
        let mut b = XML.as_bytes().to_vec();
        let p = pos % b.len();
        b[p] = byte;
        b.truncate(cut.max(p + 1).min(b.len()));
        let _ = modeldescription::ModelDescription::from_xml(&String::from_utf8_lossy(&b));
    }
}

#[test]
fn refused_calls_log_a_reason() {
    let f = fmu();
    let inst = f.instantiate("why", false, false).unwrap();
    // SAFETY: live component.
    let st = unsafe { (f.api.do_step)(inst.raw(), 0.0, 0.001, 1) };
    assert_eq!(st, fmi2Error);
    let log = inst.take_log();
    assert!(
        log.iter()
            .any(|r| r.status == fmi2Error && r.message.contains("fmi2DoStep")),
        "{log:?}"
    );
}
