//! The C edge: generic bodies of the 34 `fmi2*` functions. [`crate::export_fmi2!`] wraps each
//! in a `#[no_mangle] extern "C"` function for one model type.
//!
//! Every function here: checks its pointers, turns them into slices, calls the safe
//! [`Instance`] method inside `catch_unwind`, logs the reason of a refusal through the importer's
//! logger, and returns the FMI status. No panic crosses into C.
//!
//! # Safety
//! The callers (the importer) must pass either NULL or pointers valid for the counts they pass,
//! as the FMI standard requires. NULL pointers, counts with NULL arrays, and instance pointers
//! that are not live instances of this model (checked by a magic number) are refused; a dangling
//! pointer to freed memory cannot be detected by any FMU and is the caller's error.
#![allow(clippy::missing_safety_doc, non_snake_case)]

use crate::Model;
use crate::instance::{INSTANCE_MAGIC, Instance, Logger, STATE_MAGIC, SavedState, api_text};
use crate::types::*;
use std::ffi::CStr;
use std::os::raw::c_char;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Largest array count accepted in one call (a larger count is almost surely corrupt).
pub const MAX_COUNT: usize = 1 << 24;

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

/// The live instance behind `c`, or None for NULL, misaligned or foreign pointers.
pub(crate) unsafe fn instance<M: Model>(c: fmi2Component) -> Option<*mut Instance<M>> {
    if c.is_null() || !(c as usize).is_multiple_of(std::mem::align_of::<Instance<M>>()) {
        return None;
    }
    // SAFETY: `c` is non-null and aligned; the importer passes a pointer it got from our
    // fmi2Instantiate (the standard's contract). `Instance` is repr(C) with `magic: u64` first,
    // so reading a u64 there is in bounds for any live instance; the value tells live instances
    // from freed ones (zeroed) and from pointers of other models' layouts.
    let magic = unsafe { std::ptr::read(c as *const u64) };
    (magic == INSTANCE_MAGIC).then_some(c as *mut Instance<M>)
}

/// Run `f` on the instance behind `c`; log failures (in the words of the instance's interface,
/// [`crate::instance::api_text`]); never unwind.
pub(crate) unsafe fn with<M: Model>(
    c: fmi2Component,
    f: impl FnOnce(&mut Instance<M>) -> Result<fmi2Status, (fmi2Status, String)>,
) -> fmi2Status {
    // SAFETY: forwarded contract of this module (see the module docs).
    let Some(p) = (unsafe { instance::<M>(c) }) else {
        return fmi2Error;
    };
    // SAFETY: the magic matched, so `p` is a live `Instance<M>` of this library; the importer
    // does not call into one instance concurrently (FMI rule), so this is the only reference.
    let r = catch_unwind(AssertUnwindSafe(|| f(unsafe { &mut *p })));
    // SAFETY: the closure (and its borrow) is gone; `p` is still live.
    let inst = unsafe { &mut *p };
    match r {
        Ok(Ok(s)) => s,
        Ok(Err((status, message))) => {
            let category = if status == fmi2Warning || status == fmi2Discard {
                "logStatusWarning"
            } else {
                "logStatusError"
            };
            let _ = catch_unwind(AssertUnwindSafe(|| {
                inst.logger
                    .log(status, category, &api_text(inst.api, &message))
            }));
            status
        }
        Err(panic) => {
            inst.state = crate::instance::state::ERROR;
            let msg = format!("internal error (panic): {}", panic_message(panic.as_ref()));
            let _ = catch_unwind(AssertUnwindSafe(|| inst.logger.error(&msg)));
            fmi2Error
        }
    }
}

pub(crate) fn refused(m: String) -> (fmi2Status, String) {
    (fmi2Error, m)
}

/// `&[T]` from a C array; NULL is allowed only for `n == 0`.
pub(crate) unsafe fn slice_in<'a, T>(
    p: *const T,
    n: usize,
    function: &str,
    what: &str,
) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(format!("{function}: `{what}` is NULL with a count of {n}"));
    }
    if n > MAX_COUNT {
        return Err(format!("{function}: count {n} is larger than {MAX_COUNT}"));
    }
    if !(p as usize).is_multiple_of(std::mem::align_of::<T>()) {
        return Err(format!("{function}: `{what}` is not aligned"));
    }
    // SAFETY: non-null, aligned, count bounded; the caller guarantees `n` readable elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// `&mut [T]` from a C array; NULL is allowed only for `n == 0`.
pub(crate) unsafe fn slice_out<'a, T>(
    p: *mut T,
    n: usize,
    function: &str,
    what: &str,
) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(format!("{function}: `{what}` is NULL with a count of {n}"));
    }
    if n > MAX_COUNT {
        return Err(format!("{function}: count {n} is larger than {MAX_COUNT}"));
    }
    if !(p as usize).is_multiple_of(std::mem::align_of::<T>()) {
        return Err(format!("{function}: `{what}` is not aligned"));
    }
    // SAFETY: non-null, aligned, count bounded; the caller guarantees `n` writable elements that
    // nothing else references during the call.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// A Rust string from a C string (None for NULL or invalid UTF-8).
pub(crate) unsafe fn c_str<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        return None;
    }
    // SAFETY: non-null; the caller passes a NUL-terminated string (FMI contract).
    unsafe { CStr::from_ptr(p) }.to_str().ok()
}

static TYPES_PLATFORM: &CStr = c"default";
static VERSION: &CStr = c"2.0";

/// `fmi2GetTypesPlatform`.
pub fn get_types_platform() -> *const c_char {
    TYPES_PLATFORM.as_ptr()
}

/// `fmi2GetVersion`.
pub fn get_version() -> *const c_char {
    VERSION.as_ptr()
}

/// `fmi2SetDebugLogging`.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            const F: &str = "fmi2SetDebugLogging";
            let cats = slice_in(categories, n, F, "categories").map_err(refused)?;
            let mut names = Vec::with_capacity(cats.len());
            for (i, &p) in cats.iter().enumerate() {
                names.push(
                    c_str(p)
                        .ok_or_else(|| {
                            refused(format!("{F}: categories[{i}] is NULL or not UTF-8"))
                        })?
                        .to_string(),
                );
            }
            inst.set_debug_logging(on != fmi2False, names)
                .map_err(refused)?;
            Ok(fmi2OK)
        })
    }
}

/// `fmi2Instantiate`.
pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let r = catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-null; the importer passes a valid fmi2CallbackFunctions. We copy it, so
        // it need not outlive this call.
        let cb: fmi2CallbackFunctions = unsafe { std::ptr::read(functions) };
        // SAFETY: NULL or a NUL-terminated string (FMI contract).
        let name = unsafe { c_str(instance_name) };
        let logger = Logger::new(
            cb.logger,
            cb.componentEnvironment,
            name.unwrap_or("?"),
            logging_on != fmi2False,
        );
        if cb.logger.is_none() {
            // Nobody to tell why; the standard requires a logger.
            return std::ptr::null_mut();
        }
        let Some(name) = name.filter(|n| !n.is_empty()) else {
            logger.error("fmi2Instantiate: instanceName is NULL, empty or not UTF-8");
            return std::ptr::null_mut();
        };
        if fmu_type != fmi2CoSimulation {
            logger.error(&format!(
                "fmi2Instantiate: fmuType {fmu_type} requested, but {} supports only \
                 fmi2CoSimulation (1)",
                M::IDENTIFIER
            ));
            return std::ptr::null_mut();
        }
        // SAFETY: NULL or a NUL-terminated string (FMI contract).
        let Some(guid) = (unsafe { c_str(guid) }) else {
            logger.error("fmi2Instantiate: fmuGUID is NULL or not UTF-8");
            return std::ptr::null_mut();
        };
        // SAFETY: NULL or a NUL-terminated string (FMI contract).
        let resources = match unsafe { c_str(resource_location) } {
            None => None,
            Some("") => None,
            Some(uri) => match fmi2_sys::file_uri_to_path(uri) {
                Ok(p) => Some(p),
                Err(e) => {
                    logger.log(
                        fmi2Warning,
                        "logStatusWarning",
                        &format!("fmi2Instantiate: {e}; continuing without resources"),
                    );
                    None
                }
            },
        };
        match Instance::<M>::new(name, guid, resources, logger) {
            Ok(inst) => Box::into_raw(Box::new(inst)) as fmi2Component,
            Err(_) => std::ptr::null_mut(),
        }
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    // SAFETY: module contract.
    let Some(p) = (unsafe { instance::<M>(c) }) else {
        return;
    };
    // SAFETY: live instance (magic matched); zero the magic so a second free is refused.
    unsafe { (*p).magic = 0 };
    // SAFETY: `c` came from Box::into_raw in `instantiate` (the magic matched) and is freed once:
    // the magic is now zero, so a second free is refused above.
    let boxed = unsafe { Box::from_raw(c as *mut Instance<M>) };
    let _ = catch_unwind(AssertUnwindSafe(move || drop(boxed)));
}

/// `fmi2SetupExperiment`.
pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start: fmi2Real,
    stop_defined: fmi2Boolean,
    stop: fmi2Real,
) -> fmi2Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            inst.setup_experiment(
                (tolerance_defined != fmi2False).then_some(tolerance),
                start,
                (stop_defined != fmi2False).then_some(stop),
            )
            .map_err(refused)?;
            Ok(fmi2OK)
        })
    }
}

/// `fmi2EnterInitializationMode`.
pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |i| {
            i.enter_initialization_mode()
                .map(|_| fmi2OK)
                .map_err(refused)
        })
    }
}

/// `fmi2ExitInitializationMode`.
pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: module contract.
    unsafe { with::<M>(c, |i| i.exit_initialization_mode().map(|_| fmi2OK)) }
}

/// `fmi2Terminate`.
pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: module contract.
    unsafe { with::<M>(c, |i| i.terminate().map(|_| fmi2OK).map_err(refused)) }
}

/// `fmi2Reset`.
pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: module contract.
    unsafe { with::<M>(c, |i| i.reset().map(|_| fmi2OK).map_err(refused)) }
}

macro_rules! getter {
    ($fname:ident, $cname:literal, $t:ty, $method:ident) => {
        #[doc = concat!("`", $cname, "`.")]
        pub unsafe fn $fname<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut $t,
        ) -> fmi2Status {
            // SAFETY: module contract.
            unsafe {
                with::<M>(c, |inst| {
                    let vrs = slice_in(vr, nvr, $cname, "vr").map_err(refused)?;
                    let out = slice_out(value, nvr, $cname, "value").map_err(refused)?;
                    inst.$method(vrs, out).map_err(refused)?;
                    // values that are not the initial state's yet (logged as a warning)
                    Ok(if inst.take_get_warning() {
                        fmi2Warning
                    } else {
                        fmi2OK
                    })
                })
            }
        }
    };
}

getter!(get_real, "fmi2GetReal", fmi2Real, get_real);
getter!(get_integer, "fmi2GetInteger", fmi2Integer, get_integer);
getter!(get_boolean, "fmi2GetBoolean", fmi2Boolean, get_boolean);
getter!(get_string, "fmi2GetString", fmi2String, get_string);

macro_rules! setter {
    ($fname:ident, $cname:literal, $t:ty, $method:ident) => {
        #[doc = concat!("`", $cname, "`.")]
        pub unsafe fn $fname<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const $t,
        ) -> fmi2Status {
            // SAFETY: module contract.
            unsafe {
                with::<M>(c, |inst| {
                    let vrs = slice_in(vr, nvr, $cname, "vr").map_err(refused)?;
                    let vals = slice_in(value, nvr, $cname, "value").map_err(refused)?;
                    inst.$method(vrs, vals).map_err(refused)?;
                    Ok(fmi2OK)
                })
            }
        }
    };
}

setter!(set_real, "fmi2SetReal", fmi2Real, set_real);
setter!(set_integer, "fmi2SetInteger", fmi2Integer, set_integer);
setter!(set_boolean, "fmi2SetBoolean", fmi2Boolean, set_boolean);

/// `fmi2SetString`.
pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            const F: &str = "fmi2SetString";
            let vrs = slice_in(vr, nvr, F, "vr").map_err(refused)?;
            let vals = slice_in(value, nvr, F, "value").map_err(refused)?;
            let owned: Vec<Option<String>> =
                vals.iter().map(|&p| c_str(p).map(str::to_string)).collect();
            inst.set_string(vrs, &owned).map_err(refused)?;
            Ok(fmi2OK)
        })
    }
}

/// The saved state behind `s`, or None.
unsafe fn saved<'a>(s: fmi2FMUstate) -> Option<&'a mut SavedState> {
    if s.is_null() || !(s as usize).is_multiple_of(std::mem::align_of::<SavedState>()) {
        return None;
    }
    // SAFETY: non-null, aligned; a pointer we returned from fmi2GetFMUstate (FMI contract);
    // `SavedState` is repr(C) with the magic first.
    let magic = unsafe { std::ptr::read(s as *const u64) };
    if magic != STATE_MAGIC {
        return None;
    }
    // SAFETY: the magic matched: a live SavedState we allocated.
    Some(unsafe { &mut *(s as *mut SavedState) })
}

/// `fmi2GetFMUstate`.
pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            const F: &str = "fmi2GetFMUstate";
            inst.allowed(F, crate::instance::mask::FMU_STATE)
                .map_err(refused)?;
            if state.is_null() {
                return Err(refused(format!("{F}: FMUstate is NULL")));
            }
            let bytes = inst.serialize();
            let current = std::ptr::read(state);
            if current.is_null() {
                let b = Box::new(SavedState {
                    magic: STATE_MAGIC,
                    bytes,
                });
                std::ptr::write(state, Box::into_raw(b) as fmi2FMUstate);
            } else {
                let s = saved(current).ok_or_else(|| {
                    refused(format!(
                        "{F}: *FMUstate is neither NULL nor a state of this FMU"
                    ))
                })?;
                s.bytes = bytes;
            }
            Ok(fmi2OK)
        })
    }
}

/// `fmi2SetFMUstate`.
pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            const F: &str = "fmi2SetFMUstate";
            inst.allowed(F, crate::instance::mask::FMU_STATE)
                .map_err(refused)?;
            let s = saved(state).ok_or_else(|| {
                refused(format!("{F}: FMUstate is NULL or not a state of this FMU"))
            })?;
            let bytes = s.bytes.clone();
            inst.deserialize(&bytes)
                .map_err(|e| refused(format!("{F}: {e}")))?;
            Ok(fmi2OK)
        })
    }
}

/// `fmi2FreeFMUstate`.
pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            const F: &str = "fmi2FreeFMUstate";
            inst.allowed(F, crate::instance::mask::FMU_STATE)
                .map_err(refused)?;
            if state.is_null() {
                return Err(refused(format!("{F}: FMUstate is NULL")));
            }
            let current = std::ptr::read(state);
            if current.is_null() {
                return Ok(fmi2OK); // freeing NULL is a no-op, as free(NULL)
            }
            let s = saved(current)
                .ok_or_else(|| refused(format!("{F}: *FMUstate is not a state of this FMU")))?;
            s.magic = 0;
            drop(Box::from_raw(current as *mut SavedState));
            std::ptr::write(state, std::ptr::null_mut());
            Ok(fmi2OK)
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            const F: &str = "fmi2SerializedFMUstateSize";
            inst.allowed(F, crate::instance::mask::FMU_STATE)
                .map_err(refused)?;
            let s = saved(state).ok_or_else(|| {
                refused(format!("{F}: FMUstate is NULL or not a state of this FMU"))
            })?;
            if size.is_null() {
                return Err(refused(format!("{F}: size is NULL")));
            }
            std::ptr::write(size, s.bytes.len());
            Ok(fmi2OK)
        })
    }
}

/// `fmi2SerializeFMUstate`.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    out: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            const F: &str = "fmi2SerializeFMUstate";
            inst.allowed(F, crate::instance::mask::FMU_STATE)
                .map_err(refused)?;
            let s = saved(state).ok_or_else(|| {
                refused(format!("{F}: FMUstate is NULL or not a state of this FMU"))
            })?;
            if size < s.bytes.len() {
                return Err(refused(format!(
                    "{F}: buffer of {size} bytes is smaller than the state ({} bytes)",
                    s.bytes.len()
                )));
            }
            let buf =
                slice_out(out as *mut u8, s.bytes.len(), F, "serializedState").map_err(refused)?;
            buf.copy_from_slice(&s.bytes);
            Ok(fmi2OK)
        })
    }
}

/// `fmi2DeSerializeFMUstate`.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    data: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            const F: &str = "fmi2DeSerializeFMUstate";
            inst.allowed(F, crate::instance::mask::FMU_STATE)
                .map_err(refused)?;
            if state.is_null() {
                return Err(refused(format!("{F}: FMUstate is NULL")));
            }
            let bytes = slice_in(data as *const u8, size, F, "serializedState").map_err(refused)?;
            // Validate by restoring into a scratch copy of the current state.
            let current = inst.serialize();
            if let Err(e) = inst.deserialize(bytes) {
                return Err(refused(format!("{F}: {e}")));
            }
            inst.deserialize(&current)
                .map_err(|e| refused(format!("{F}: internal: {e}")))?;
            let existing = std::ptr::read(state);
            if let Some(s) = saved(existing) {
                s.bytes = bytes.to_vec();
            } else {
                let b = Box::new(SavedState {
                    magic: STATE_MAGIC,
                    bytes: bytes.to_vec(),
                });
                std::ptr::write(state, Box::into_raw(b) as fmi2FMUstate);
            }
            Ok(fmi2OK)
        })
    }
}

/// An optional capability this layer does not provide: refused (with the reason) in the states
/// the function is allowed in, and as a wrong-state call elsewhere.
pub(crate) unsafe fn unsupported<M: Model>(
    c: fmi2Component,
    function: &str,
    mask: u32,
    why: &str,
) -> fmi2Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            inst.allowed(function, mask).map_err(refused)?;
            Err(refused(format!("{function}: {} {why}", M::IDENTIFIER)))
        })
    }
}

/// `fmi2GetDirectionalDerivative`: not provided (`providesDirectionalDerivative="false"`).
pub unsafe fn get_directional_derivative<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: module contract.
    unsafe {
        unsupported::<M>(
            c,
            "fmi2GetDirectionalDerivative",
            crate::instance::mask::DIRECTIONAL_DERIVATIVE,
            "does not provide directional derivatives (providesDirectionalDerivative=\"false\")",
        )
    }
}

/// `fmi2SetRealInputDerivatives`: not supported (`canInterpolateInputs="false"`).
pub unsafe fn set_real_input_derivatives<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: module contract.
    unsafe {
        unsupported::<M>(
            c,
            "fmi2SetRealInputDerivatives",
            crate::instance::mask::SET_REAL_INPUT_DERIVATIVES,
            "cannot interpolate inputs (canInterpolateInputs=\"false\")",
        )
    }
}

/// `fmi2GetRealOutputDerivatives`: not supported (`maxOutputDerivativeOrder="0"`).
pub unsafe fn get_real_output_derivatives<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: module contract.
    unsafe {
        unsupported::<M>(
            c,
            "fmi2GetRealOutputDerivatives",
            crate::instance::mask::GET_REAL_OUTPUT_DERIVATIVES,
            "provides no output derivatives (maxOutputDerivativeOrder=\"0\")",
        )
    }
}

/// `fmi2DoStep`.
pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    // SAFETY: module contract.
    unsafe { with::<M>(c, |inst| inst.do_step(t, h).map(|_| fmi2OK)) }
}

/// `fmi2CancelStep`.
pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            inst.allowed("fmi2CancelStep", crate::instance::mask::CANCEL_STEP)
                .map_err(refused)?;
            Ok(fmi2OK)
        })
    }
}

/// `fmi2GetStatus`.
pub unsafe fn get_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            if value.is_null() {
                return Err(refused("fmi2GetStatus: value is NULL".into()));
            }
            let v = inst.get_status(kind)?;
            std::ptr::write(value, v);
            Ok(fmi2OK)
        })
    }
}

macro_rules! status_getter {
    ($fname:ident, $cname:literal, $t:ty, $method:ident, $conv:expr) => {
        #[doc = concat!("`", $cname, "`.")]
        pub unsafe fn $fname<M: Model>(
            c: fmi2Component,
            kind: fmi2StatusKind,
            value: *mut $t,
        ) -> fmi2Status {
            // SAFETY: module contract.
            unsafe {
                with::<M>(c, |inst| {
                    if value.is_null() {
                        return Err(refused(concat!($cname, ": value is NULL").into()));
                    }
                    let v = inst.$method(kind)?;
                    std::ptr::write(value, $conv(v));
                    Ok(fmi2OK)
                })
            }
        }
    };
}

status_getter!(
    get_real_status,
    "fmi2GetRealStatus",
    fmi2Real,
    get_real_status,
    |v| v
);
status_getter!(
    get_integer_status,
    "fmi2GetIntegerStatus",
    fmi2Integer,
    get_integer_status,
    |v| v
);
status_getter!(
    get_boolean_status,
    "fmi2GetBooleanStatus",
    fmi2Boolean,
    get_boolean_status,
    |v: bool| v as fmi2Boolean
);
status_getter!(
    get_string_status,
    "fmi2GetStringStatus",
    fmi2String,
    get_string_status,
    |v| v
);
