//! One FMU instance: the FMI 2.0 Co-Simulation state machine over a [`Model`], in safe Rust.
//! [`crate::ffi`] turns C pointers into the slices these methods take.

use crate::Log as _;
use crate::bytes::{Reader, Writer};
pub use crate::logger::Logger;
use crate::logger::ModelLog;
pub use crate::states::{mask, state};
use crate::table::{Store, VarDef, VarTable};
use crate::types::*;
use crate::{Model, ModelError, StepOutcome};
use modeldescription::{Causality, VarType, Variability};
use std::ffi::CString;
use std::path::PathBuf;

/// Magic number at the start of every live instance (a cheap guard against foreign pointers).
pub const INSTANCE_MAGIC: u64 = 0x4C56_4C53_494D_4649; // "LVLSIMFI"
/// Magic number of a saved FMU state.
pub const STATE_MAGIC: u64 = 0x4C56_4C53_5354_4154; // "LVLSSTAT"
const SERIAL_HEADER: &[u8; 8] = b"LVLSIMS1";

/// An FMU state from `fmi2GetFMUstate`: the serialised bytes of an instance.
#[repr(C)]
pub struct SavedState {
    /// [`STATE_MAGIC`].
    pub magic: u64,
    /// The serialised state (the same bytes `fmi2SerializeFMUstate` gives).
    pub bytes: Vec<u8>,
}

/// Which C interface an instance was created through: the calls and their refusals are named
/// in that interface's words (`fmi2GetReal` or `fmi3GetFloat64`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Api {
    /// FMI 2.0 Co-Simulation (`fmi2Instantiate`).
    Fmi2,
    /// FMI 3.0 Co-Simulation (`fmi3InstantiateCoSimulation`, [`crate::fmi3`]).
    Fmi3,
}

/// One instance.
#[repr(C)]
pub struct Instance<M: Model> {
    /// [`INSTANCE_MAGIC`] while alive (zeroed on free).
    pub magic: u64,
    /// Current state (one bit of [`state`]).
    pub state: u32,
    /// The logger.
    pub logger: Logger,
    /// The interface this instance was created through.
    pub api: Api,
    name: String,
    guid: String,
    config: M::Config,
    table: VarTable,
    store: Store,
    model: M,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    tolerance: Option<f64>,
    terminated_by_model: Option<String>,
    string_cache: Vec<CString>,
    status_string: CString,
    /// In Initialization Mode: something was set since the initial values were last computed
    /// (a getter recomputes them first, [`Model::initialize`]).
    initial_stale: bool,
    /// The last getter answered values that are not the initial state's (they could not be
    /// computed yet): its C edge returns a warning status ([`Instance::take_get_warning`]).
    get_warned: bool,
    /// Unpacked `resources/` folder, if the importer gave one.
    pub resources: Option<PathBuf>,
}

/// `text` (a call's name or a refusal naming FMI 2.0 calls) in the words of `api`: for FMI 3.0
/// `fmi2GetReal` becomes `fmi3GetFloat64`, `fmi2SetupExperiment` the
/// `fmi3EnterInitializationMode` that takes its arguments, `StepComplete` `StepMode`, and so on.
/// The state machine and its checks are one, so the refusals are written once.
pub fn api_text(api: Api, text: &str) -> String {
    match api {
        Api::Fmi2 => text.to_string(),
        Api::Fmi3 => {
            const WORDS: &[(&str, &str)] = &[
                ("fmi2Instantiate", "fmi3InstantiateCoSimulation"),
                ("fmi2SetupExperiment", "fmi3EnterInitializationMode"),
                ("fmi2GetReal", "fmi3GetFloat64"),
                ("fmi2SetReal", "fmi3SetFloat64"),
                ("fmi2GetInteger", "fmi3GetInt32"),
                ("fmi2SetInteger", "fmi3SetInt32"),
                ("FMUstate", "FMUState"),
                ("fmi2DeSerialize", "fmi3Deserialize"),
                ("fmi2", "fmi3"),
                ("StepComplete", "StepMode"),
                (
                    "StepFailed",
                    "StepMode after a discarded or terminating step",
                ),
                ("StepCanceled", "StepCanceled (never in FMI 3.0)"),
            ];
            let mut out = text.to_string();
            for (from, to) in WORDS {
                if out.contains(from) {
                    out = out.replace(from, to);
                }
            }
            out
        }
    }
}

/// What `fmi2Instantiate` failed on (already logged through the importer's logger).
#[derive(Debug)]
pub struct InstantiateError(pub String);

type R = Result<(), String>;

impl<M: Model> Instance<M> {
    /// `fmi2Instantiate` after the FFI checks: `guid` must match the table's.
    pub fn new(
        name: &str,
        guid: &str,
        resources: Option<PathBuf>,
        logger: Logger,
    ) -> Result<Self, InstantiateError> {
        Self::new_with_api(Api::Fmi2, name, guid, resources, logger)
    }

    /// `fmi2Instantiate` or `fmi3InstantiateCoSimulation` (as `api` says) after the FFI checks:
    /// `guid` (FMI 3.0: the `instantiationToken`) must match the table's.
    pub fn new_with_api(
        api: Api,
        name: &str,
        guid: &str,
        resources: Option<PathBuf>,
        logger: Logger,
    ) -> Result<Self, InstantiateError> {
        let fail = |logger: &Logger, m: String| {
            let m = api_text(api, &m);
            logger.error(&m);
            InstantiateError(m)
        };
        let config = M::config(resources.as_deref()).map_err(|e| {
            fail(
                &logger,
                format!("fmi2Instantiate: cannot configure {}: {e}", M::IDENTIFIER),
            )
        })?;
        let table =
            M::table(&config).map_err(|e| fail(&logger, format!("fmi2Instantiate: {e}")))?;
        let expected = table.guid(M::IDENTIFIER);
        if guid != expected {
            return Err(fail(
                &logger,
                format!(
                    "fmi2Instantiate: GUID `{guid}` does not match this binary's `{expected}` \
                     (modelDescription.xml and binary come from different builds?)"
                ),
            ));
        }
        let model =
            M::new(&config, &table).map_err(|e| fail(&logger, format!("fmi2Instantiate: {e}")))?;
        let store = table.start_store();
        let n_strings = table.count(VarType::String);
        Ok(Self {
            magic: INSTANCE_MAGIC,
            state: state::INSTANTIATED,
            logger,
            api,
            name: name.to_string(),
            guid: expected,
            config,
            table,
            store,
            model,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            terminated_by_model: None,
            string_cache: vec![CString::default(); n_strings],
            status_string: CString::default(),
            initial_stale: false,
            get_warned: false,
            resources,
        })
    }

    /// Instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Current simulation time \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The variable table.
    pub fn table(&self) -> &VarTable {
        &self.table
    }

    /// Why the model asked to stop, if it did (`fmi2Terminated`, FMI 3.0's `terminateSimulation`).
    pub fn terminated_by_model(&self) -> Option<&str> {
        self.terminated_by_model.as_deref()
    }

    /// Check that `function` may be called now; log and refuse otherwise.
    pub fn allowed(&self, function: &str, mask: u32) -> R {
        if self.state & mask != 0 {
            if self.logger.debug {
                self.logger
                    .log(fmi2OK, "logCalls", &api_text(self.api, function));
            }
            Ok(())
        } else {
            Err(format!(
                "{function}: not allowed in state {} (allowed in: {})",
                state::name(self.state),
                state::names(mask)
            ))
        }
    }

    /// `fmi2SetDebugLogging`.
    pub fn set_debug_logging(&mut self, on: bool, categories: Vec<String>) -> R {
        self.allowed("fmi2SetDebugLogging", mask::SET_DEBUG_LOGGING)?;
        for c in &categories {
            if !crate::describe::LOG_CATEGORIES.iter().any(|(n, _)| n == c) {
                return Err(format!(
                    "fmi2SetDebugLogging: unknown log category `{c}` (known: {})",
                    crate::describe::LOG_CATEGORIES
                        .iter()
                        .map(|c| c.0)
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
        }
        self.logger.debug = on;
        self.logger.categories = categories;
        Ok(())
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> R {
        self.allowed("fmi2SetupExperiment", mask::SETUP_EXPERIMENT)?;
        if !start.is_finite() {
            return Err(format!(
                "fmi2SetupExperiment: startTime {start} is not finite"
            ));
        }
        if let Some(stop) = stop
            && (!stop.is_finite() || stop < start)
        {
            return Err(format!(
                "fmi2SetupExperiment: stopTime {stop} is not a finite time >= startTime {start}"
            ));
        }
        if let Some(tol) = tolerance
            && !(tol.is_finite() && tol > 0.0)
        {
            return Err(format!(
                "fmi2SetupExperiment: tolerance {tol} is not positive"
            ));
        }
        self.tolerance = tolerance;
        self.start_time = start;
        self.stop_time = stop;
        self.time = start;
        Ok(())
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> R {
        self.allowed(
            "fmi2EnterInitializationMode",
            mask::ENTER_INITIALIZATION_MODE,
        )?;
        self.state = state::INITIALIZATION;
        self.initial_stale = true;
        Ok(())
    }

    /// Values were set (`changed`: one of them differs from before): in Initialization Mode,
    /// the initial values are then to be recomputed (a value set again to what it was changes
    /// nothing, so TransportPlant does not rebuild its world for it).
    fn touch(&mut self, changed: bool) {
        if changed && self.state == state::INITIALIZATION {
            self.initial_stale = true;
        }
    }

    /// In Initialization Mode, compute the initial values from what is set now, if anything
    /// was set since they were last computed: the outputs a getter returns in Initialization
    /// Mode are those of the initial state (FMI 2.0, 2.2.8; FMI 3.0, 2.4.8). Values that do not
    /// fit together yet (a master may set the rest later) are not a refusal: the getter answers
    /// the values as they stand and logs why, and the next getter tries again;
    /// `ExitInitializationMode` is where such values are refused.
    fn refresh_initial(&mut self, function: &str) {
        if self.state != state::INITIALIZATION || !self.initial_stale {
            return;
        }
        let mut log = ModelLog(&self.logger);
        match self.model.initialize(&mut self.store, self.time, &mut log) {
            Ok(()) => self.initial_stale = false,
            Err(e) => {
                self.get_warned = true;
                log.warning(&api_text(
                self.api,
                &format!(
                    "{function}: the initial values cannot be computed from the values set so far ({e}); the outputs keep their last values until they can"
                ),
                ))
            }
        }
    }

    /// Whether the last getter answered values that are not the initial state's (logged): its
    /// C edge then returns `fmi2Warning` / `fmi3Warning`. Reading clears it.
    pub fn take_get_warning(&mut self) -> bool {
        std::mem::take(&mut self.get_warned)
    }

    /// `fmi2ExitInitializationMode`. A model error here moves to `Error`.
    pub fn exit_initialization_mode(&mut self) -> Result<(), (fmi2Status, String)> {
        self.allowed("fmi2ExitInitializationMode", mask::EXIT_INITIALIZATION_MODE)
            .map_err(|m| (fmi2Error, m))?;
        let mut log = ModelLog(&self.logger);
        let result = if self.initial_stale {
            self.model.initialize(&mut self.store, self.time, &mut log)
        } else {
            Ok(()) // computed for a getter, and nothing was set since
        };
        match result {
            Ok(()) => {
                self.initial_stale = false;
                self.state = state::STEP_COMPLETE;
                Ok(())
            }
            Err(e) => {
                self.state = state::ERROR;
                Err((fmi2Error, format!("fmi2ExitInitializationMode: {e}")))
            }
        }
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> R {
        self.allowed("fmi2Terminate", mask::TERMINATE)?;
        self.state = state::TERMINATED;
        Ok(())
    }

    /// `fmi2Reset`: back to the start values and time, state `Instantiated`.
    pub fn reset(&mut self) -> R {
        self.allowed("fmi2Reset", mask::RESET)?;
        let model = M::new(&self.config, &self.table).map_err(|e| format!("fmi2Reset: {e}"))?;
        self.model = model;
        self.store = self.table.start_store();
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.tolerance = None;
        self.terminated_by_model = None;
        self.initial_stale = false;
        self.state = state::INSTANTIATED;
        Ok(())
    }

    fn var(&self, function: &str, t: VarType, vr: u32) -> Result<&VarDef, String> {
        self.table.lookup(t, vr).ok_or_else(|| {
            let other: Vec<String> = [
                VarType::Real,
                VarType::Integer,
                VarType::Boolean,
                VarType::String,
            ]
            .into_iter()
            .filter(|&o| o != t)
            .filter_map(|o| {
                self.table
                    .lookup(o, vr)
                    .map(|v| format!("{o} `{}`", v.name))
            })
            .collect();
            let hint = if other.is_empty() {
                String::new()
            } else {
                format!(
                    "; value reference {vr} of another type is {}",
                    other.join(", ")
                )
            };
            format!(
                "{function}: value reference {vr} is not a {t} variable of {} (valid: 0..{}){hint}",
                M::IDENTIFIER,
                self.table.count(t)
            )
        })
    }

    /// Check that variable `v` may be set now.
    fn settable(&self, function: &str, v: &VarDef) -> R {
        let ok = match (v.causality, v.variability) {
            (_, Variability::Constant) => false,
            (Causality::Parameter, Variability::Fixed) => {
                self.state & (state::INSTANTIATED | state::INITIALIZATION) != 0
            }
            (Causality::Parameter, Variability::Tunable) | (Causality::Input, _) => true,
            _ => false,
        };
        if ok {
            return Ok(());
        }
        let why = match (v.causality, v.variability) {
            (_, Variability::Constant) => "it is a constant".to_string(),
            (Causality::Parameter, Variability::Fixed) => format!(
                "it is a fixed parameter, settable only before fmi2ExitInitializationMode (state is {})",
                state::name(self.state)
            ),
            (c, _) => format!("its causality is {c:?}, which cannot be set"),
        };
        Err(format!("{function}: cannot set `{}`: {why}", v.name))
    }

    fn check_get(&mut self, function: &str, t: VarType, vrs: &[u32]) -> R {
        self.allowed(function, mask::GET)?;
        for &vr in vrs {
            self.var(function, t, vr)?;
        }
        self.refresh_initial(function);
        Ok(())
    }

    /// `fmi2GetReal`.
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> R {
        self.check_get("fmi2GetReal", VarType::Real, vrs)?;
        for (o, &vr) in out.iter_mut().zip(vrs) {
            *o = self.store.reals[vr as usize];
        }
        Ok(())
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> R {
        self.check_get("fmi2GetInteger", VarType::Integer, vrs)?;
        for (o, &vr) in out.iter_mut().zip(vrs) {
            *o = self.store.integers[vr as usize];
        }
        Ok(())
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [fmi2Boolean]) -> R {
        self.check_get("fmi2GetBoolean", VarType::Boolean, vrs)?;
        for (o, &vr) in out.iter_mut().zip(vrs) {
            *o = self.store.booleans[vr as usize] as fmi2Boolean;
        }
        Ok(())
    }

    /// `fmi2GetString`: pointers stay valid until the same variable is read again, or the
    /// instance is freed.
    pub fn get_string(&mut self, vrs: &[u32], out: &mut [fmi2String]) -> R {
        self.check_get("fmi2GetString", VarType::String, vrs)?;
        for (o, &vr) in out.iter_mut().zip(vrs) {
            let i = vr as usize;
            if self.string_cache[i].as_bytes() != self.store.strings[i].as_bytes() {
                self.string_cache[i] = cstring_lossy(&self.store.strings[i]);
            }
            *o = self.string_cache[i].as_ptr();
        }
        Ok(())
    }

    /// `fmi2SetReal`: all-or-nothing (a refused call changes no value).
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> R {
        const F: &str = "fmi2SetReal";
        self.allowed(F, mask::SET)?;
        for (&vr, &x) in vrs.iter().zip(values) {
            let v = self.var(F, VarType::Real, vr)?;
            self.settable(F, v)?;
            if !x.is_finite() {
                return Err(format!("{F}: `{}` = {x} is not a finite number", v.name));
            }
            if v.min.is_some_and(|m| x < m) || v.max.is_some_and(|m| x > m) {
                return Err(format!(
                    "{F}: `{}` = {x} is outside [{}, {}]",
                    v.name,
                    v.min.unwrap_or(f64::NEG_INFINITY),
                    v.max.unwrap_or(f64::INFINITY)
                ));
            }
        }
        // (only Initialization Mode cares: no comparison on a step's sets)
        let changed = self.state == state::INITIALIZATION
            && vrs
                .iter()
                .zip(values)
                .any(|(&vr, x)| self.store.reals[vr as usize].to_bits() != x.to_bits());
        for (&vr, &x) in vrs.iter().zip(values) {
            self.store.reals[vr as usize] = x;
        }
        self.touch(changed);
        Ok(())
    }

    /// `fmi2SetInteger`.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> R {
        const F: &str = "fmi2SetInteger";
        self.allowed(F, mask::SET)?;
        for (&vr, &x) in vrs.iter().zip(values) {
            let v = self.var(F, VarType::Integer, vr)?;
            self.settable(F, v)?;
            let xf = f64::from(x);
            if v.min.is_some_and(|m| xf < m) || v.max.is_some_and(|m| xf > m) {
                return Err(format!(
                    "{F}: `{}` = {x} is outside [{}, {}]",
                    v.name,
                    v.min.map_or("-inf".into(), |m| m.to_string()),
                    v.max.map_or("inf".into(), |m| m.to_string())
                ));
            }
        }
        // (only Initialization Mode cares: no comparison on a step's sets)
        let changed = self.state == state::INITIALIZATION
            && vrs
                .iter()
                .zip(values)
                .any(|(&vr, &x)| self.store.integers[vr as usize] != x);
        for (&vr, &x) in vrs.iter().zip(values) {
            self.store.integers[vr as usize] = x;
        }
        self.touch(changed);
        Ok(())
    }

    /// `fmi2SetBoolean`: only `fmi2True` (1) and `fmi2False` (0) are accepted.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[fmi2Boolean]) -> R {
        const F: &str = "fmi2SetBoolean";
        self.allowed(F, mask::SET)?;
        for (&vr, &x) in vrs.iter().zip(values) {
            let v = self.var(F, VarType::Boolean, vr)?;
            self.settable(F, v)?;
            if x != fmi2True && x != fmi2False {
                return Err(format!(
                    "{F}: `{}` = {x} is neither fmi2True (1) nor fmi2False (0)",
                    v.name
                ));
            }
        }
        // (only Initialization Mode cares: no comparison on a step's sets)
        let changed = self.state == state::INITIALIZATION
            && vrs
                .iter()
                .zip(values)
                .any(|(&vr, &x)| self.store.booleans[vr as usize] != (x == fmi2True));
        for (&vr, &x) in vrs.iter().zip(values) {
            self.store.booleans[vr as usize] = x == fmi2True;
        }
        self.touch(changed);
        Ok(())
    }

    /// `fmi2SetString` (values already converted from C; `None` = a NULL pointer).
    pub fn set_string(&mut self, vrs: &[u32], values: &[Option<String>]) -> R {
        const F: &str = "fmi2SetString";
        self.allowed(F, mask::SET)?;
        for (&vr, x) in vrs.iter().zip(values) {
            let v = self.var(F, VarType::String, vr)?;
            self.settable(F, v)?;
            if x.is_none() {
                return Err(format!(
                    "{F}: value for `{}` is a NULL pointer or not UTF-8",
                    v.name
                ));
            }
        }
        // (only Initialization Mode cares: no comparison on a step's sets)
        let changed = self.state == state::INITIALIZATION
            && vrs.iter().zip(values).any(|(&vr, x)| {
                x.as_deref().unwrap_or_default() != self.store.strings[vr as usize]
            });
        for (&vr, x) in vrs.iter().zip(values) {
            self.store.strings[vr as usize] = x.clone().unwrap_or_default();
        }
        self.touch(changed);
        Ok(())
    }

    /// `fmi2DoStep`.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), (fmi2Status, String)> {
        const F: &str = "fmi2DoStep";
        let refuse = |m: String| (fmi2Error, m);
        self.allowed(F, mask::DO_STEP).map_err(refuse)?;
        if !t.is_finite() || !h.is_finite() {
            return Err(refuse(format!(
                "{F}: currentCommunicationPoint {t} and communicationStepSize {h} must be finite"
            )));
        }
        if h <= 0.0 {
            return Err(refuse(format!(
                "{F}: communicationStepSize {h} must be > 0"
            )));
        }
        let tol = 1e-9 * self.time.abs().max(1.0);
        if (t - self.time).abs() > tol {
            return Err(refuse(format!(
                "{F}: currentCommunicationPoint {t} is not the FMU's time {} (tolerance {tol:e})",
                self.time
            )));
        }
        if let Some(stop) = self.stop_time
            && t + h > stop + 1e-9 * stop.abs().max(1.0)
        {
            return Err(refuse(format!(
                "{F}: step to {} would pass the stop time {stop}",
                t + h
            )));
        }
        let mut log = ModelLog(&self.logger);
        match self.model.do_step(&mut self.store, t, h, &mut log) {
            Ok(StepOutcome::Continue) => {
                self.time = t + h;
                Ok(())
            }
            Ok(StepOutcome::Terminate(why)) => {
                self.time = t + h;
                self.state = state::STEP_FAILED;
                let m = format!("{F}: the model asks to stop at t = {}: {why}", t + h);
                self.terminated_by_model = Some(why);
                Err((fmi2Discard, m))
            }
            Err(ModelError::Discard(m)) => {
                self.state = state::STEP_FAILED;
                Err((fmi2Discard, format!("{F}: step from {t} discarded: {m}")))
            }
            Err(ModelError::Error(m)) => {
                self.state = state::ERROR;
                Err((fmi2Error, format!("{F}: step from {t} failed: {m}")))
            }
            Err(ModelError::Fatal(m)) => {
                self.state = state::FATAL;
                Err((fmi2Fatal, format!("{F}: step from {t} failed fatally: {m}")))
            }
        }
    }

    /// `fmi2GetStatus`.
    pub fn get_status(&self, kind: fmi2StatusKind) -> Result<fmi2Status, (fmi2Status, String)> {
        self.allowed("fmi2GetStatus", mask::GET_STATUS)
            .map_err(|m| (fmi2Error, m))?;
        Err((
            fmi2Discard,
            if kind == fmi2DoStepStatus || kind == fmi2PendingStatus {
                "fmi2GetStatus: no asynchronous step is pending (fmi2DoStep never returns fmi2Pending)".into()
            } else {
                format!("fmi2GetStatus: status kind {kind} is not a fmi2Status-valued kind")
            },
        ))
    }

    /// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime`.
    pub fn get_real_status(&self, kind: fmi2StatusKind) -> Result<f64, (fmi2Status, String)> {
        self.allowed("fmi2GetRealStatus", mask::GET_STATUS)
            .map_err(|m| (fmi2Error, m))?;
        if kind == fmi2LastSuccessfulTime {
            Ok(self.time)
        } else {
            Err((
                fmi2Discard,
                format!(
                    "fmi2GetRealStatus: status kind {kind} is not Real-valued (use fmi2LastSuccessfulTime = 2)"
                ),
            ))
        }
    }

    /// `fmi2GetIntegerStatus`: no Integer-valued kinds exist in FMI 2.0.
    pub fn get_integer_status(&self, kind: fmi2StatusKind) -> Result<i32, (fmi2Status, String)> {
        self.allowed("fmi2GetIntegerStatus", mask::GET_STATUS)
            .map_err(|m| (fmi2Error, m))?;
        Err((
            fmi2Discard,
            format!(
                "fmi2GetIntegerStatus: status kind {kind}: FMI 2.0 defines no Integer-valued status"
            ),
        ))
    }

    /// `fmi2GetBooleanStatus`: `fmi2Terminated`.
    pub fn get_boolean_status(&self, kind: fmi2StatusKind) -> Result<bool, (fmi2Status, String)> {
        self.allowed("fmi2GetBooleanStatus", mask::GET_STATUS)
            .map_err(|m| (fmi2Error, m))?;
        if kind == fmi2Terminated {
            Ok(self.terminated_by_model.is_some())
        } else {
            Err((
                fmi2Discard,
                format!(
                    "fmi2GetBooleanStatus: status kind {kind} is not Boolean-valued (use fmi2Terminated = 3)"
                ),
            ))
        }
    }

    /// `fmi2GetStringStatus`: `fmi2PendingStatus` gives the reason the model stopped, or "".
    pub fn get_string_status(
        &mut self,
        kind: fmi2StatusKind,
    ) -> Result<fmi2String, (fmi2Status, String)> {
        self.allowed("fmi2GetStringStatus", mask::GET_STATUS)
            .map_err(|m| (fmi2Error, m))?;
        if kind == fmi2PendingStatus {
            self.status_string =
                cstring_lossy(self.terminated_by_model.as_deref().unwrap_or_default());
            Ok(self.status_string.as_ptr())
        } else {
            Err((
                fmi2Discard,
                format!(
                    "fmi2GetStringStatus: status kind {kind} is not String-valued (use fmi2PendingStatus = 1)"
                ),
            ))
        }
    }

    /// Serialise the whole instance state.
    pub fn serialize(&self) -> Vec<u8> {
        let mut w = Writer::default();
        w.buf.extend_from_slice(SERIAL_HEADER);
        w.str(M::IDENTIFIER);
        w.str(&self.guid);
        w.u64(self.state as u64);
        w.f64(self.time);
        w.f64(self.start_time);
        w.bool(self.stop_time.is_some());
        w.f64(self.stop_time.unwrap_or(0.0));
        w.bool(self.tolerance.is_some());
        w.f64(self.tolerance.unwrap_or(0.0));
        w.bool(self.terminated_by_model.is_some());
        w.str(self.terminated_by_model.as_deref().unwrap_or_default());
        w.f64s(&self.store.reals);
        w.u64(self.store.integers.len() as u64);
        for &x in &self.store.integers {
            w.i32(x);
        }
        w.u64(self.store.booleans.len() as u64);
        for &x in &self.store.booleans {
            w.bool(x);
        }
        w.u64(self.store.strings.len() as u64);
        for x in &self.store.strings {
            w.str(x);
        }
        let mut m = Writer::default();
        self.model.save(&mut m);
        w.bytes(&m.buf);
        // a checksum over everything before it: a corrupted byte anywhere is refused
        let sum = crate::bytes::fnv1a64(&w.buf);
        w.u64(sum);
        w.buf
    }

    /// Restore a state from [`Instance::serialize`]'s bytes; all-or-nothing.
    pub fn deserialize(&mut self, bytes: &[u8]) -> Result<(), crate::Error> {
        use crate::Error::State as E;
        if bytes.len() < 16 || &bytes[..8] != SERIAL_HEADER {
            return Err(E("not a levelsim FMU state (bad header)".into()));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        let sum = u64::from_le_bytes(sum.try_into().expect("8 bytes"));
        if crate::bytes::fnv1a64(body) != sum {
            return Err(E(
                "checksum mismatch: the state was truncated or corrupted".into()
            ));
        }
        let mut r = Reader::new(&body[8..]);
        let id = r.str()?;
        if id != M::IDENTIFIER {
            return Err(E(format!("state of `{id}`, not of `{}`", M::IDENTIFIER)));
        }
        let guid = r.str()?;
        if guid != self.guid {
            return Err(E(format!(
                "state of GUID {guid}, this instance is {}",
                self.guid
            )));
        }
        let st = r.u64()? as u32;
        if st.count_ones() != 1 || st > state::FATAL {
            return Err(E(format!("invalid state bits {st:#x}")));
        }
        let time = r.f64()?;
        let start_time = r.f64()?;
        let has_stop = r.bool()?;
        let stop = r.f64()?;
        let has_tol = r.bool()?;
        let tol = r.f64()?;
        let has_term = r.bool()?;
        let term = r.str()?.to_string();
        let reals = r.f64s_exact(self.store.reals.len(), "Real values")?;
        let n = r.u64()?;
        if n != self.store.integers.len() as u64 {
            return Err(E(format!(
                "{n} Integer values, expected {}",
                self.store.integers.len()
            )));
        }
        let integers = (0..n).map(|_| r.i32()).collect::<Result<Vec<_>, _>>()?;
        let n = r.u64()?;
        if n != self.store.booleans.len() as u64 {
            return Err(E(format!(
                "{n} Boolean values, expected {}",
                self.store.booleans.len()
            )));
        }
        let booleans = (0..n).map(|_| r.bool()).collect::<Result<Vec<_>, _>>()?;
        let n = r.u64()?;
        if n != self.store.strings.len() as u64 {
            return Err(E(format!(
                "{n} String values, expected {}",
                self.store.strings.len()
            )));
        }
        let strings = (0..n)
            .map(|_| r.str().map(str::to_string))
            .collect::<Result<Vec<_>, _>>()?;
        let model_bytes = r.bytes()?;
        if !r.at_end() {
            return Err(E("trailing bytes after the state".into()));
        }
        // Restore the model into a fresh copy first, so a bad model state changes nothing.
        let mut model = M::new(&self.config, &self.table).map_err(|e| E(e.to_string()))?;
        let mut mr = Reader::new(model_bytes);
        model.restore(&mut mr)?;
        if !mr.at_end() {
            return Err(E("trailing bytes after the model state".into()));
        }
        self.model = model;
        self.state = st;
        self.time = time;
        self.start_time = start_time;
        self.stop_time = has_stop.then_some(stop);
        self.tolerance = has_tol.then_some(tol);
        self.terminated_by_model = has_term.then_some(term);
        self.initial_stale = st == state::INITIALIZATION;
        self.store = Store {
            reals,
            integers,
            booleans,
            strings,
        };
        Ok(())
    }
}
