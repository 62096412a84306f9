//! The FMU's logger: a C shim (`logger.c`, C-variadic, which stable Rust cannot define) formats
//! each message and hands it to [`LogEnv`], which collects it per instance. Also the
//! `allocateMemory`/`freeMemory` callbacks.

use fmi2_sys::*;
use std::ffi::CStr;
use std::os::raw::{c_char, c_int};
use std::sync::Mutex;

/// One message logged by an FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct LogRecord {
    /// Instance name it gave.
    pub instance: String,
    /// Status.
    pub status: fmi2Status,
    /// Category.
    pub category: String,
    /// Formatted text.
    pub message: String,
}

/// Receives the messages of one instance (its address is the `componentEnvironment`).
#[repr(C)]
pub struct LogEnv {
    sink: unsafe extern "C" fn(*mut LogEnv, *const c_char, c_int, *const c_char, *const c_char),
    records: Mutex<Vec<LogRecord>>,
    echo: bool,
}

unsafe extern "C" {
    /// The C shim in `logger.c`.
    fn levelsim_fmi2_logger(
        env: fmi2ComponentEnvironment,
        instance: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    );
}

/// An owned copy of a C string (lossy UTF-8); NULL gives "".
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string.
pub(crate) unsafe fn lossy(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: non-null, NUL-terminated (the shim passes its own buffers, the FMU its own
        // C strings).
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

unsafe extern "C" fn log_sink(
    env: *mut LogEnv,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: `env` is the Box<LogEnv> the Instance owns and passed as componentEnvironment;
        // it lives as long as the instance. Only `records` is touched, through its Mutex.
        let env = unsafe { &*env };
        // SAFETY: C strings from the shim/FMU, or NULL.
        let rec = unsafe {
            LogRecord {
                instance: lossy(instance),
                status,
                category: lossy(category),
                message: lossy(message),
            }
        };
        if env.echo {
            eprintln!(
                "[{}] {} {}: {}",
                rec.instance,
                status_name(rec.status),
                rec.category,
                rec.message
            );
        }
        if let Ok(mut r) = env.records.lock() {
            r.push(rec);
        }
    });
}

impl LogEnv {
    /// A new, empty log.
    pub fn new(echo: bool) -> Box<Self> {
        Box::new(Self {
            sink: log_sink,
            records: Mutex::new(Vec::new()),
            echo,
        })
    }
    /// Take the messages logged so far.
    pub fn take(&self) -> Vec<LogRecord> {
        self.records
            .lock()
            .map(|mut r| std::mem::take(&mut *r))
            .unwrap_or_default()
    }
    /// The callback struct to pass to `fmi2Instantiate`, with this log as environment.
    pub fn callbacks(&self) -> fmi2CallbackFunctions {
        fmi2CallbackFunctions {
            logger: Some(levelsim_fmi2_logger),
            allocateMemory: Some(alloc_cb),
            freeMemory: Some(free_cb),
            stepFinished: None,
            componentEnvironment: self as *const LogEnv as *mut std::os::raw::c_void,
        }
    }
}

unsafe extern "C" fn alloc_cb(n: usize, size: usize) -> *mut std::os::raw::c_void {
    // SAFETY: plain calloc, as the standard specifies.
    unsafe { libc_calloc(n, size) }
}
unsafe extern "C" fn free_cb(p: *mut std::os::raw::c_void) {
    // SAFETY: `p` came from `alloc_cb` (calloc) or is NULL.
    unsafe { libc_free(p) }
}
unsafe extern "C" {
    #[link_name = "calloc"]
    fn libc_calloc(n: usize, size: usize) -> *mut std::os::raw::c_void;
    #[link_name = "free"]
    fn libc_free(p: *mut std::os::raw::c_void);
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CString;

    #[test]
    fn shim_formats_variadic_messages() {
        let env = LogEnv::new(false);
        let cb = env.callbacks();
        let logger = cb.logger.unwrap();
        // SAFETY: calling our own shim with a format and matching arguments.
        unsafe {
            logger(
                cb.componentEnvironment,
                c"inst".as_ptr(),
                fmi2Error,
                c"cat".as_ptr(),
                c"%s = %d (%.2f)".as_ptr(),
                c"x".as_ptr(),
                42 as c_int,
                0.5f64,
            );
            let long = "y".repeat(5000);
            let long_c = CString::new(long.clone()).unwrap();
            logger(
                cb.componentEnvironment,
                c"inst".as_ptr(),
                fmi2OK,
                c"cat".as_ptr(),
                c"%s".as_ptr(),
                long_c.as_ptr(),
            );
        }
        let recs = env.take();
        assert_eq!(recs[0].message, "x = 42 (0.50)");
        assert_eq!(recs[0].status, fmi2Error);
        assert_eq!(recs[0].instance, "inst");
        assert_eq!(recs[1].message.len(), 5000);
    }
}
