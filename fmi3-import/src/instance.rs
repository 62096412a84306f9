//! One live `fmi3Instance` ([`Instance`]): typed calls that check every status, the FMU's log
//! collected per instance (the logger callback), and `fmi3FreeInstance` on drop.

use crate::types::*;
use crate::{Api, Error, Fmu};
use std::ffi::{CStr, CString};
use std::os::raw::c_char;
use std::sync::{Arc, Mutex};

/// One message logged by an FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct LogRecord {
    /// Status.
    pub status: fmi3Status,
    /// Category.
    pub category: String,
    /// Text.
    pub message: String,
}

/// The instance environment: the messages of one instance.
struct LogEnv {
    records: Mutex<Vec<LogRecord>>,
    echo: bool,
}

impl LogEnv {
    fn take(&self) -> Vec<LogRecord> {
        std::mem::take(&mut *self.records.lock().unwrap_or_else(|p| p.into_inner()))
    }
}

/// An owned copy of a C string (lossy UTF-8); NULL gives "".
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string.
unsafe fn lossy(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: non-null and NUL-terminated (the caller's promise).
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// `fmi3LogMessageCallback`: never unwinds into the FMU.
unsafe extern "C" fn log_message(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    let _ = std::panic::catch_unwind(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: `env` is the `LogEnv` we passed to fmi3InstantiateCoSimulation; it is boxed
        // and outlives the instance. The strings are the FMU's, valid for this call.
        let (env, category, message) =
            unsafe { (&*(env as *const LogEnv), lossy(category), lossy(message)) };
        if env.echo {
            eprintln!("[{}] {category}: {message}", status_name(status));
        }
        env.records
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .push(LogRecord {
                status,
                category,
                message,
            });
    });
}

/// The plain-data types with `fmi3Get<T>`/`fmi3Set<T>` (Booleans and strings have their own
/// methods).
pub trait Scalar: Copy + Default {
    /// The getter.
    fn getter(api: &Api) -> (fmi3GetTYPE<Self>, &'static str);
    /// The setter.
    fn setter(api: &Api) -> (fmi3SetTYPE<Self>, &'static str);
}

macro_rules! scalar {
    ($($t:ty: $get:ident $gs:literal, $set:ident $ss:literal;)*) => {$(
        impl Scalar for $t {
            fn getter(api: &Api) -> (fmi3GetTYPE<Self>, &'static str) { (api.$get, $gs) }
            fn setter(api: &Api) -> (fmi3SetTYPE<Self>, &'static str) { (api.$set, $ss) }
        }
    )*};
}

scalar! {
    f32: get_float32 "fmi3GetFloat32", set_float32 "fmi3SetFloat32";
    f64: get_float64 "fmi3GetFloat64", set_float64 "fmi3SetFloat64";
    i8: get_int8 "fmi3GetInt8", set_int8 "fmi3SetInt8";
    i16: get_int16 "fmi3GetInt16", set_int16 "fmi3SetInt16";
    i32: get_int32 "fmi3GetInt32", set_int32 "fmi3SetInt32";
    i64: get_int64 "fmi3GetInt64", set_int64 "fmi3SetInt64";
    u16: get_uint16 "fmi3GetUInt16", set_uint16 "fmi3SetUInt16";
    u32: get_uint32 "fmi3GetUInt32", set_uint32 "fmi3SetUInt32";
    u64: get_uint64 "fmi3GetUInt64", set_uint64 "fmi3SetUInt64";
}

/// What `fmi3DoStep` reported.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepResult {
    /// `eventHandlingNeeded`.
    pub event_handling_needed: bool,
    /// `terminateSimulation`.
    pub terminate: bool,
    /// `earlyReturn`.
    pub early_return: bool,
    /// `lastSuccessfulTime` \[s\].
    pub last_successful_time: f64,
    /// The call returned `fmi3Discard` (the step was not done; `terminate` says whether the
    /// FMU can go on).
    pub discarded: bool,
}

/// One live `fmi3Instance`; freed on drop.
pub struct Instance {
    fmu: Arc<Fmu>,
    c: fmi3Instance,
    env: Box<LogEnv>,
    name: String,
}

// SAFETY: an FMI 3 instance may be used from any thread as long as calls do not overlap;
// `&mut self` on every call guarantees that.
unsafe impl Send for Instance {}

impl Instance {
    pub(crate) fn new(
        fmu: Arc<Fmu>,
        name: &str,
        logging_on: bool,
        echo: bool,
    ) -> Result<Self, Error> {
        let env = Box::new(LogEnv {
            records: Mutex::new(Vec::new()),
            echo,
        });
        let cstr = |s: &str| CString::new(s.replace('\0', "")).unwrap_or_default();
        let cname = cstr(name);
        let token = cstr(&fmu.description.instantiation_token);
        // FMI 3: the resource path is a native path ending in a separator
        let mut res = fmu.resources.display().to_string();
        res.push('/');
        let res = cstr(&res);
        let env_ptr = &*env as *const LogEnv as fmi3InstanceEnvironment;
        // SAFETY: all strings are valid C strings alive for the call; `env_ptr` points to the
        // boxed LogEnv, which moves into the returned Instance and so outlives the instance;
        // no intermediate variables are required (NULL, 0).
        let c = unsafe {
            (fmu.api.instantiate_co_simulation)(
                cname.as_ptr(),
                token.as_ptr(),
                res.as_ptr(),
                fmi3False,
                logging_on as fmi3Boolean,
                fmi3False,
                fmi3False,
                std::ptr::null(),
                0,
                env_ptr,
                Some(log_message),
                None,
            )
        };
        if c.is_null() {
            return Err(Error::Instantiate {
                model: fmu.identifier.clone(),
                log: env.take(),
            });
        }
        Ok(Self {
            fmu,
            c,
            env,
            name: name.to_string(),
        })
    }

    /// The FMU this instance belongs to.
    pub fn fmu(&self) -> &Arc<Fmu> {
        &self.fmu
    }

    /// The messages logged since the last call to this.
    pub fn take_log(&self) -> Vec<LogRecord> {
        self.env.take()
    }

    fn check(&self, function: &'static str, s: fmi3Status) -> Result<fmi3Status, Error> {
        if s == fmi3OK || s == fmi3Warning {
            Ok(s)
        } else {
            Err(Error::Call {
                model: format!("{} ({})", self.fmu.identifier, self.name),
                function,
                status: status_name(s),
                log: self.env.take(),
            })
        }
    }

    /// `fmi3EnterInitializationMode` (no tolerance).
    pub fn enter_initialization_mode(
        &mut self,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), Error> {
        // SAFETY: live instance; plain values.
        let s = unsafe {
            (self.fmu.api.enter_initialization_mode)(
                self.c,
                fmi3False,
                0.0,
                start,
                stop.is_some() as fmi3Boolean,
                stop.unwrap_or(0.0),
            )
        };
        self.check("fmi3EnterInitializationMode", s).map(|_| ())
    }

    /// `fmi3ExitInitializationMode` (then in step mode: no event mode is used).
    pub fn exit_initialization_mode(&mut self) -> Result<(), Error> {
        // SAFETY: live instance.
        let s = unsafe { (self.fmu.api.exit_initialization_mode)(self.c) };
        self.check("fmi3ExitInitializationMode", s).map(|_| ())
    }

    /// `fmi3Terminate`.
    pub fn terminate(&mut self) -> Result<(), Error> {
        // SAFETY: live instance.
        let s = unsafe { (self.fmu.api.terminate)(self.c) };
        self.check("fmi3Terminate", s).map(|_| ())
    }

    /// `fmi3DoStep` (`noSetFMUStatePriorToCurrentPoint` true); `fmi3Discard` is no error here
    /// but [`StepResult::discarded`].
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<StepResult, Error> {
        let (mut event, mut term, mut early, mut last) = (0u8, 0u8, 0u8, t);
        // SAFETY: live instance; the four out-pointers point to locals.
        let s = unsafe {
            (self.fmu.api.do_step)(
                self.c, t, h, fmi3True, &mut event, &mut term, &mut early, &mut last,
            )
        };
        let discarded = s == fmi3Discard;
        if !discarded {
            self.check("fmi3DoStep", s)?;
        }
        Ok(StepResult {
            event_handling_needed: event != 0,
            terminate: term != 0,
            early_return: early != 0,
            last_successful_time: last,
            discarded,
        })
    }

    /// `fmi3Get<T>` of scalars into `out` (same length as `vrs`).
    pub fn get<T: Scalar>(&mut self, vrs: &[u32], out: &mut [T]) -> Result<(), Error> {
        assert_eq!(vrs.len(), out.len(), "get: vrs and out differ in length");
        let (f, name) = T::getter(&self.fmu.api);
        // SAFETY: both arrays hold `vrs.len()` elements (scalars: one value each).
        let s = unsafe { f(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len()) };
        self.check(name, s).map(|_| ())
    }

    /// `fmi3Get<T>` of one variable's `out.len()` values (an array, row-major; or a scalar).
    pub fn get_values<T: Scalar>(&mut self, vr: u32, out: &mut [T]) -> Result<(), Error> {
        let (f, name) = T::getter(&self.fmu.api);
        // SAFETY: one value reference; `out` holds the `out.len()` values asked for.
        let s = unsafe { f(self.c, &vr, 1, out.as_mut_ptr(), out.len()) };
        self.check(name, s).map(|_| ())
    }

    /// `fmi3GetBoolean` of one variable's `out.len()` values.
    pub fn get_boolean_values(&mut self, vr: u32, out: &mut [bool]) -> Result<(), Error> {
        let mut raw = vec![0u8; out.len()];
        // SAFETY: one value reference; `raw` holds the `raw.len()` bytes asked for.
        let s = unsafe { (self.fmu.api.get_boolean)(self.c, &vr, 1, raw.as_mut_ptr(), raw.len()) };
        self.check("fmi3GetBoolean", s)?;
        for (o, r) in out.iter_mut().zip(&raw) {
            *o = *r != 0;
        }
        Ok(())
    }

    /// `fmi3GetUInt8` of one variable's `out.len()` values.
    pub fn get_uint8_values(&mut self, vr: u32, out: &mut [u8]) -> Result<(), Error> {
        // SAFETY: one value reference; `out` holds the `out.len()` values asked for.
        let s = unsafe { (self.fmu.api.get_uint8)(self.c, &vr, 1, out.as_mut_ptr(), out.len()) };
        self.check("fmi3GetUInt8", s).map(|_| ())
    }

    /// `fmi3Set<T>` of scalars.
    pub fn set<T: Scalar>(&mut self, vrs: &[u32], values: &[T]) -> Result<(), Error> {
        assert_eq!(
            vrs.len(),
            values.len(),
            "set: vrs and values differ in length"
        );
        let (f, name) = T::setter(&self.fmu.api);
        // SAFETY: both arrays hold `vrs.len()` elements.
        let s = unsafe {
            f(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        };
        self.check(name, s).map(|_| ())
    }

    /// `fmi3GetUInt8` (`u8` is also the Boolean's C type here, so it is not a [`Scalar`]).
    pub fn get_uint8(&mut self, vrs: &[u32], out: &mut [u8]) -> Result<(), Error> {
        assert_eq!(vrs.len(), out.len());
        // SAFETY: both arrays hold `vrs.len()` elements.
        let s = unsafe {
            (self.fmu.api.get_uint8)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len())
        };
        self.check("fmi3GetUInt8", s).map(|_| ())
    }

    /// `fmi3SetUInt8`.
    pub fn set_uint8(&mut self, vrs: &[u32], values: &[u8]) -> Result<(), Error> {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays hold `vrs.len()` elements.
        let s = unsafe {
            (self.fmu.api.set_uint8)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        };
        self.check("fmi3SetUInt8", s).map(|_| ())
    }

    /// `fmi3GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), Error> {
        assert_eq!(vrs.len(), out.len());
        let mut raw = vec![0u8; vrs.len()];
        // SAFETY: both arrays hold `vrs.len()` bytes (C bool is one byte).
        let s = unsafe {
            (self.fmu.api.get_boolean)(self.c, vrs.as_ptr(), vrs.len(), raw.as_mut_ptr(), raw.len())
        };
        self.check("fmi3GetBoolean", s)?;
        for (o, r) in out.iter_mut().zip(&raw) {
            *o = *r != 0;
        }
        Ok(())
    }

    /// `fmi3SetBoolean`.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), Error> {
        assert_eq!(vrs.len(), values.len());
        let raw: Vec<u8> = values.iter().map(|&b| b as u8).collect();
        // SAFETY: both arrays hold `vrs.len()` bytes.
        let s = unsafe {
            (self.fmu.api.set_boolean)(self.c, vrs.as_ptr(), vrs.len(), raw.as_ptr(), raw.len())
        };
        self.check("fmi3SetBoolean", s).map(|_| ())
    }

    /// `fmi3GetString` (copied out).
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, Error> {
        let mut raw: Vec<fmi3String> = vec![std::ptr::null(); vrs.len()];
        // SAFETY: both arrays hold `vrs.len()` elements.
        let s = unsafe {
            (self.fmu.api.get_string)(self.c, vrs.as_ptr(), vrs.len(), raw.as_mut_ptr(), raw.len())
        };
        self.check("fmi3GetString", s)?;
        // SAFETY: the FMU returned C strings valid until its next call; copied at once.
        Ok(raw.into_iter().map(|p| unsafe { lossy(p) }).collect())
    }

    /// `fmi3SetString`.
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), Error> {
        assert_eq!(vrs.len(), values.len());
        let owned: Vec<CString> = values
            .iter()
            .map(|v| CString::new(v.replace('\0', "")).unwrap_or_default())
            .collect();
        let ptrs: Vec<fmi3String> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: both arrays hold `vrs.len()` elements; strings alive for the call.
        let s = unsafe {
            (self.fmu.api.set_string)(self.c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr(), ptrs.len())
        };
        self.check("fmi3SetString", s).map(|_| ())
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: `c` is live and freed exactly once, here; `env` is dropped after this.
        unsafe { (self.fmu.api.free_instance)(self.c) };
    }
}
