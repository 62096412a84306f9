//! One live `fmi2Component` ([`Instance`]): typed calls that check every status, collect the
//! FMU's log, and free the component on drop.

use crate::logger::{LogEnv, LogRecord, lossy};
use crate::{Fmu, ImportError};
use fmi2_sys::*;
use std::ffi::CString;
use std::sync::Arc;

/// One live `fmi2Component`; freed on drop.
pub struct Instance {
    fmu: Arc<Fmu>,
    c: fmi2Component,
    env: Box<LogEnv>,
    name: String,
}

// SAFETY: FMI 2.0 allows an instance to be used from any thread as long as calls do not overlap;
// `&mut self` on every call guarantees that. Our own FMUs keep no thread-local state.
unsafe impl Send for Instance {}

impl Instance {
    pub(crate) fn new(fmu: Arc<Fmu>, c: fmi2Component, env: Box<LogEnv>, name: &str) -> Self {
        Self {
            fmu,
            c,
            env,
            name: name.to_string(),
        }
    }

    /// The FMU this instance belongs to.
    pub fn fmu(&self) -> &Arc<Fmu> {
        &self.fmu
    }

    /// The raw component, for tests of the C API.
    pub fn raw(&self) -> fmi2Component {
        self.c
    }

    /// The messages logged since the last call to this.
    pub fn take_log(&self) -> Vec<LogRecord> {
        self.env.take()
    }

    fn check(&self, function: &'static str, s: fmi2Status) -> Result<fmi2Status, ImportError> {
        if s == fmi2OK || s == fmi2Warning {
            Ok(s)
        } else {
            Err(ImportError::Call {
                model: format!("{} ({})", self.fmu.identifier, self.name),
                function,
                status: status_name(s),
                log: self.env.take(),
            })
        }
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), ImportError> {
        // SAFETY: live component; plain values.
        let s = unsafe {
            (self.fmu.api.setup_experiment)(
                self.c,
                fmi2False,
                0.0,
                start,
                stop.is_some() as fmi2Boolean,
                stop.unwrap_or(0.0),
            )
        };
        self.check("fmi2SetupExperiment", s).map(|_| ())
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<(), ImportError> {
        // SAFETY: live component.
        let s = unsafe { (self.fmu.api.enter_initialization_mode)(self.c) };
        self.check("fmi2EnterInitializationMode", s).map(|_| ())
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Result<(), ImportError> {
        // SAFETY: live component.
        let s = unsafe { (self.fmu.api.exit_initialization_mode)(self.c) };
        self.check("fmi2ExitInitializationMode", s).map(|_| ())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), ImportError> {
        // SAFETY: live component.
        let s = unsafe { (self.fmu.api.terminate)(self.c) };
        self.check("fmi2Terminate", s).map(|_| ())
    }

    /// `fmi2Reset`.
    pub fn reset(&mut self) -> Result<(), ImportError> {
        // SAFETY: live component.
        let s = unsafe { (self.fmu.api.reset)(self.c) };
        self.check("fmi2Reset", s).map(|_| ())
    }

    /// `fmi2DoStep`; `Ok(false)` if the FMU discarded the step (asked to stop).
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<bool, ImportError> {
        // SAFETY: live component; plain values.
        let s = unsafe { (self.fmu.api.do_step)(self.c, t, h, fmi2True) };
        if s == fmi2Discard {
            return Ok(false);
        }
        self.check("fmi2DoStep", s).map(|_| true)
    }

    /// Why the FMU asked to stop (`fmi2GetStringStatus(fmi2PendingStatus)` of our FMUs), if it
    /// said (`fmi2GetBooleanStatus(fmi2Terminated)`).
    pub fn terminated_reason(&mut self) -> Option<String> {
        let mut b: fmi2Boolean = 0;
        // SAFETY: live component; valid out-pointer.
        let s = unsafe { (self.fmu.api.get_boolean_status)(self.c, fmi2Terminated, &mut b) };
        if s != fmi2OK || b == 0 {
            return None;
        }
        let mut p: fmi2String = std::ptr::null();
        // SAFETY: live component; valid out-pointer; the string is copied at once.
        let s = unsafe { (self.fmu.api.get_string_status)(self.c, fmi2PendingStatus, &mut p) };
        // SAFETY: NULL or a C string owned by the FMU until its next call.
        Some(if s == fmi2OK {
            unsafe { lossy(p) }
        } else {
            "terminated".into()
        })
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)` (after a discarded step: the time the FMU
    /// reached), if the FMU answers it.
    pub fn last_successful_time(&mut self) -> Option<f64> {
        let mut t: fmi2Real = f64::NAN;
        // SAFETY: live component; valid out-pointer.
        let s = unsafe { (self.fmu.api.get_real_status)(self.c, fmi2LastSuccessfulTime, &mut t) };
        (s == fmi2OK && t.is_finite()).then_some(t)
    }

    /// `fmi2GetReal` into `out` (same length as `vrs`).
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), ImportError> {
        assert_eq!(
            vrs.len(),
            out.len(),
            "get_real: vrs and out differ in length"
        );
        // SAFETY: both arrays hold `vrs.len()` elements.
        let s =
            unsafe { (self.fmu.api.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        self.check("fmi2GetReal", s).map(|_| ())
    }

    /// `fmi2SetReal`.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), ImportError> {
        assert_eq!(
            vrs.len(),
            values.len(),
            "set_real: vrs and values differ in length"
        );
        // SAFETY: both arrays hold `vrs.len()` elements.
        let s =
            unsafe { (self.fmu.api.set_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check("fmi2SetReal", s).map(|_| ())
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), ImportError> {
        assert_eq!(vrs.len(), out.len());
        // SAFETY: both arrays hold `vrs.len()` elements.
        let s = unsafe {
            (self.fmu.api.get_integer)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        };
        self.check("fmi2GetInteger", s).map(|_| ())
    }

    /// `fmi2SetInteger`.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), ImportError> {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays hold `vrs.len()` elements.
        let s =
            unsafe { (self.fmu.api.set_integer)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check("fmi2SetInteger", s).map(|_| ())
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), ImportError> {
        assert_eq!(vrs.len(), out.len());
        // fmi2Boolean is an int: convert through a buffer (on the stack for the usual few values,
        // as the master reads two flags per controller every step).
        let mut small = [0 as fmi2Boolean; 16];
        let mut large = Vec::new();
        let raw: &mut [fmi2Boolean] = if vrs.len() <= small.len() {
            &mut small[..vrs.len()]
        } else {
            large.resize(vrs.len(), 0);
            &mut large
        };
        // SAFETY: both arrays hold `vrs.len()` elements.
        let s = unsafe {
            (self.fmu.api.get_boolean)(self.c, vrs.as_ptr(), vrs.len(), raw.as_mut_ptr())
        };
        self.check("fmi2GetBoolean", s)?;
        for (o, r) in out.iter_mut().zip(raw.iter()) {
            *o = *r != fmi2False;
        }
        Ok(())
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), ImportError> {
        assert_eq!(vrs.len(), values.len());
        let raw: Vec<fmi2Boolean> = values.iter().map(|&b| b as fmi2Boolean).collect();
        // SAFETY: both arrays hold `vrs.len()` elements.
        let s =
            unsafe { (self.fmu.api.set_boolean)(self.c, vrs.as_ptr(), vrs.len(), raw.as_ptr()) };
        self.check("fmi2SetBoolean", s).map(|_| ())
    }

    /// `fmi2GetString` (copied out).
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, ImportError> {
        let mut raw: Vec<fmi2String> = vec![std::ptr::null(); vrs.len()];
        // SAFETY: both arrays hold `vrs.len()` elements.
        let s =
            unsafe { (self.fmu.api.get_string)(self.c, vrs.as_ptr(), vrs.len(), raw.as_mut_ptr()) };
        self.check("fmi2GetString", s)?;
        // SAFETY: the FMU returned C strings valid until its next call; copied at once.
        Ok(raw.into_iter().map(|p| unsafe { lossy(p) }).collect())
    }

    /// `fmi2SetString`.
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), ImportError> {
        assert_eq!(vrs.len(), values.len());
        let owned: Vec<CString> = values.iter().map(|v| cstring_lossy(v)).collect();
        let ptrs: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: both arrays hold `vrs.len()` elements; strings alive for the call.
        let s =
            unsafe { (self.fmu.api.set_string)(self.c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr()) };
        self.check("fmi2SetString", s).map(|_| ())
    }

    /// `fmi2GetFMUstate` + `fmi2SerializeFMUstate` + `fmi2FreeFMUstate`: the state as bytes.
    pub fn save_state(&mut self) -> Result<Vec<u8>, ImportError> {
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: `st` is a valid out-pointer.
        let s = unsafe { (self.fmu.api.get_fmu_state)(self.c, &mut st) };
        self.check("fmi2GetFMUstate", s)?;
        let mut size = 0usize;
        // SAFETY: `st` came from the FMU; `size` is a valid out-pointer.
        let s = unsafe { (self.fmu.api.serialized_fmu_state_size)(self.c, st, &mut size) };
        let r = self.check("fmi2SerializedFMUstateSize", s).and_then(|_| {
            let mut buf = vec![0u8; size];
            // SAFETY: `buf` holds `size` bytes.
            let s = unsafe {
                (self.fmu.api.serialize_fmu_state)(
                    self.c,
                    st,
                    buf.as_mut_ptr() as *mut fmi2Byte,
                    size,
                )
            };
            self.check("fmi2SerializeFMUstate", s).map(|_| buf)
        });
        // SAFETY: `st` came from the FMU and is freed once.
        unsafe { (self.fmu.api.free_fmu_state)(self.c, &mut st) };
        r
    }

    /// `fmi2DeSerializeFMUstate` + `fmi2SetFMUstate` + `fmi2FreeFMUstate`.
    pub fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ImportError> {
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: `bytes` holds `len` bytes; `st` is a valid out-pointer.
        let s = unsafe {
            (self.fmu.api.deserialize_fmu_state)(
                self.c,
                bytes.as_ptr() as *const fmi2Byte,
                bytes.len(),
                &mut st,
            )
        };
        self.check("fmi2DeSerializeFMUstate", s)?;
        // SAFETY: `st` came from the FMU.
        let s = unsafe { (self.fmu.api.set_fmu_state)(self.c, st) };
        let r = self.check("fmi2SetFMUstate", s).map(|_| ());
        // SAFETY: freed once.
        unsafe { (self.fmu.api.free_fmu_state)(self.c, &mut st) };
        r
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: `c` is live and freed exactly once, here; `env` is dropped after this.
        unsafe { (self.fmu.api.free_instance)(self.c) };
    }
}
