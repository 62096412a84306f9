//! The generic FMI layer with a toy model that panics or fails on demand: a panic inside model
//! code must come back as fmi2Error with a logged reason, never unwind into C.

use fmi2_import::LogEnv;
use fmi2_sys::*;
use fmu::bytes::{Reader, Writer};
use fmu::{Error, Log, Model, ModelError, ModelMeta, RealVar, Spec, StepOutcome, Store, VarTable};
use std::ffi::CString;
use std::path::Path;

struct Toy {
    u: RealVar,
}

fn table() -> (VarTable, RealVar) {
    let mut t = VarTable::new();
    let u = t
        .real(
            "u",
            Spec::INPUT,
            0.0,
            None,
            (None, None),
            "1 panics, 2 fails, 3 discards, 4 stops",
        )
        .unwrap();
    t.real("y", Spec::OUTPUT, 0.0, None, (None, None), "")
        .unwrap();
    (t, u)
}

impl Model for Toy {
    const IDENTIFIER: &'static str = "Toy";
    type Config = ();
    fn config(_: Option<&Path>) -> Result<(), ModelError> {
        Ok(())
    }
    fn meta(_: &()) -> ModelMeta {
        ModelMeta {
            model_name: "Toy".into(),
            description: String::new(),
            default_step: 0.1,
            default_stop: 1.0,
        }
    }
    fn table(_: &()) -> Result<VarTable, Error> {
        Ok(table().0)
    }
    fn new(_: &(), _: &VarTable) -> Result<Self, ModelError> {
        Ok(Toy { u: table().1 })
    }
    fn initialize(&mut self, _: &mut Store, _: f64, _: &mut dyn Log) -> Result<(), ModelError> {
        Ok(())
    }
    fn do_step(
        &mut self,
        s: &mut Store,
        _: f64,
        _: f64,
        log: &mut dyn Log,
    ) -> Result<StepOutcome, ModelError> {
        match s.real(self.u) as i32 {
            1 => panic!("toy model panics on purpose"),
            2 => Err(ModelError::Error("toy failure".into())),
            3 => Err(ModelError::Discard("toy discard".into())),
            4 => Ok(StepOutcome::Terminate("payload fell".into())),
            _ => {
                log.warning("toy warning");
                Ok(StepOutcome::Continue)
            }
        }
    }
    fn save(&self, _: &mut Writer) {}
    fn restore(&mut self, _: &mut Reader<'_>) -> Result<(), Error> {
        Ok(())
    }
}

fn instantiate(env: &LogEnv) -> fmi2Component {
    let cb = env.callbacks();
    let name = CString::new("toy").unwrap();
    let guid = CString::new(table().0.guid("Toy")).unwrap();
    // SAFETY: valid strings and callbacks; `env` outlives the component in each test.
    unsafe {
        fmu::ffi::instantiate::<Toy>(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        )
    }
}

fn ready(env: &LogEnv) -> fmi2Component {
    let c = instantiate(env);
    assert!(!c.is_null());
    // SAFETY: live toy component.
    unsafe {
        assert_eq!(
            fmu::ffi::setup_experiment::<Toy>(c, 0, 0.0, 0.0, 0, 0.0),
            fmi2OK
        );
        assert_eq!(fmu::ffi::enter_initialization_mode::<Toy>(c), fmi2OK);
        assert_eq!(fmu::ffi::exit_initialization_mode::<Toy>(c), fmi2OK);
    }
    c
}

fn set_u(c: fmi2Component, u: f64) {
    // SAFETY: live component, one value.
    assert_eq!(
        unsafe { fmu::ffi::set_real::<Toy>(c, [0].as_ptr(), 1, [u].as_ptr()) },
        fmi2OK
    );
}

#[test]
fn a_panic_in_the_model_becomes_fmi2error_with_a_reason() {
    let env = LogEnv::new(false);
    let c = ready(&env);
    set_u(c, 1.0);
    // SAFETY: live component.
    let s = unsafe { fmu::ffi::do_step::<Toy>(c, 0.0, 0.1, 1) };
    assert_eq!(s, fmi2Error);
    let log = env.take();
    assert!(
        log.iter()
            .any(|r| r.message.contains("panic") && r.message.contains("on purpose")),
        "{log:?}"
    );
    // the instance is in Error state: stepping is refused, reset recovers it
    // SAFETY: live component.
    unsafe {
        assert_eq!(fmu::ffi::do_step::<Toy>(c, 0.0, 0.1, 1), fmi2Error);
        assert!(
            env.take()
                .iter()
                .any(|r| r.message.contains("not allowed in state Error"))
        );
        assert_eq!(fmu::ffi::reset::<Toy>(c), fmi2OK);
        fmu::ffi::free_instance::<Toy>(c);
    }
}

#[test]
fn model_failures_map_to_status_and_state() {
    let env = LogEnv::new(false);
    let c = ready(&env);
    // SAFETY: live component; plain values and out-pointers.
    unsafe {
        set_u(c, 0.0);
        assert_eq!(fmu::ffi::do_step::<Toy>(c, 0.0, 0.1, 1), fmi2OK);
        assert!(
            env.take()
                .iter()
                .any(|r| r.status == fmi2Warning && r.message == "toy warning")
        );
        set_u(c, 3.0);
        assert_eq!(fmu::ffi::do_step::<Toy>(c, 0.1, 0.1, 1), fmi2Discard);
        assert!(env.take().iter().any(|r| r.message.contains("toy discard")));
        // StepFailed: terminate allowed, step not
        assert_eq!(fmu::ffi::do_step::<Toy>(c, 0.1, 0.1, 1), fmi2Error);
        assert_eq!(fmu::ffi::terminate::<Toy>(c), fmi2OK);
        assert_eq!(fmu::ffi::reset::<Toy>(c), fmi2OK);
        fmu::ffi::free_instance::<Toy>(c);

        let c = ready(&env);
        set_u(c, 4.0);
        assert_eq!(fmu::ffi::do_step::<Toy>(c, 0.0, 0.1, 1), fmi2Discard);
        let mut b = 0;
        assert_eq!(
            fmu::ffi::get_boolean_status::<Toy>(c, fmi2Terminated, &mut b),
            fmi2OK
        );
        assert_eq!(b, 1);
        let mut p: fmi2String = std::ptr::null();
        assert_eq!(
            fmu::ffi::get_string_status::<Toy>(c, fmi2PendingStatus, &mut p),
            fmi2OK
        );
        assert_eq!(
            std::ffi::CStr::from_ptr(p).to_str().unwrap(),
            "payload fell"
        );
        fmu::ffi::free_instance::<Toy>(c);

        let c = ready(&env);
        set_u(c, 2.0);
        assert_eq!(fmu::ffi::do_step::<Toy>(c, 0.0, 0.1, 1), fmi2Error);
        assert!(env.take().iter().any(|r| r.message.contains("toy failure")));
        fmu::ffi::free_instance::<Toy>(c);
    }
}

#[test]
fn description_of_the_toy_is_valid() {
    let md = fmu::describe::<Toy>(&()).unwrap();
    let xml = md.to_xml().unwrap();
    // the written text says what the model declares (a round trip alone cannot see an
    // attribute the writer drops): root, CoSimulation, default experiment, each variable
    // the start tag that begins with `start`: up to its first `>` outside a quoted value
    let start_tag = |start: &str| -> &str {
        let i = xml
            .find(start)
            .unwrap_or_else(|| panic!("no {start} in\n{xml}"));
        let mut quote = None;
        let end = xml[i..]
            .char_indices()
            .find(|&(_, ch)| match (quote, ch) {
                (None, '"' | '\'') => {
                    quote = Some(ch);
                    false
                }
                (Some(q), _) if ch == q => {
                    quote = None;
                    false
                }
                (None, '>') => true,
                _ => false,
            })
            .unwrap()
            .0;
        &xml[i..=i + end]
    };
    // the whole element: its start tag, and its content and end tag unless it is empty
    let element = |start: &str| -> String {
        let tag = start_tag(start);
        if tag.ends_with("/>") {
            return tag.to_string();
        }
        let name = tag[1..].split([' ', '>', '\n']).next().unwrap();
        let i = xml.find(tag).unwrap();
        let close = format!("</{name}>");
        let j = xml[i..].find(&close).unwrap() + close.len();
        xml[i..i + j].to_string()
    };
    for want in [
        r#"fmiVersion="2.0""#,
        r#"modelName="Toy""#,
        r#"variableNamingConvention="structured""#,
    ] {
        let root = start_tag("<fmiModelDescription");
        assert!(
            root.contains(want),
            "the root's start tag lacks {want}: {root}"
        );
    }
    let cs = start_tag("<CoSimulation");
    for want in [
        r#"modelIdentifier="Toy""#,
        r#"canGetAndSetFMUstate="true""#,
        r#"canSerializeFMUstate="true""#,
        r#"canHandleVariableCommunicationStepSize="true""#,
    ] {
        assert!(cs.contains(want), "CoSimulation lacks {want}: {cs}");
    }
    let de = element("<DefaultExperiment");
    assert!(
        de.contains(r#"stepSize="0.1""#) && de.contains(r#"stopTime="1""#),
        "{de}"
    );
    let u = element(r#"<ScalarVariable name="u""#);
    assert_eq!(u.matches("<ScalarVariable").count(), 1, "one element: {u}");
    for want in [
        r#"valueReference="0""#,
        r#"causality="input""#,
        r#"description="1 panics, 2 fails, 3 discards, 4 stops""#,
        r#"<Real start="0"/>"#,
    ] {
        assert!(u.contains(want), "u lacks {want}: {u}");
    }
    let y = element(r#"<ScalarVariable name="y""#);
    for want in [r#"valueReference="1""#, r#"causality="output""#, "<Real"] {
        assert!(y.contains(want), "y lacks {want}: {y}");
    }
    let back = modeldescription::ModelDescription::from_xml(&xml).unwrap();
    assert_eq!(back, md);
    assert_eq!(back.guid, table().0.guid("Toy"));
    let outputs = back.model_structure.outputs.unwrap();
    assert_eq!(outputs.unknowns[0].index, 2);
    assert_eq!(outputs.unknowns[0].dependencies.as_deref(), Some(""));
}
