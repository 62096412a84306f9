//! The importer's logger as the model code sees it: every refused call's reason, warnings,
//! and (with debug logging on) events.

use crate::Log;
use crate::types::*;
use fmi2_sys::cstring_lossy;
use std::ffi::CString;

/// The importer's log callback: FMI 2.0's variadic logger or FMI 3.0's `fmi3LogMessageCallback`.
#[derive(Clone, Copy)]
enum Callback {
    Fmi2(fmi2CallbackLogger),
    Fmi3(fmi3_sys::fmi3LogMessageCallback),
}

/// The importer's logger, plus the instance name and the debug switches.
pub struct Logger {
    callback: Callback,
    env: fmi2ComponentEnvironment,
    name: CString,
    /// Debug logging (`loggingOn`) enabled.
    pub debug: bool,
    /// Debug categories enabled (`logEvents`, `logCalls`); empty = all when `debug`.
    pub categories: Vec<String>,
}

// SAFETY: the environment pointer is the importer's opaque token; we only hand it back to the
// importer's own logger. FMI 2.0 allows an instance to be used from different threads as long
// as calls do not overlap, which `&mut Instance` guarantees on our side.
unsafe impl Send for Logger {}

impl Logger {
    /// A logger for instance `name` calling `callback` with `env`.
    pub fn new(
        callback: fmi2CallbackLogger,
        env: fmi2ComponentEnvironment,
        name: &str,
        debug: bool,
    ) -> Self {
        Self {
            callback: Callback::Fmi2(callback),
            env,
            name: cstring_lossy(name),
            debug,
            categories: Vec::new(),
        }
    }

    /// A logger for an FMI 3.0 instance `name` calling `callback` with `env`.
    pub fn new_fmi3(
        callback: fmi3_sys::fmi3LogMessageCallback,
        env: fmi3_sys::fmi3InstanceEnvironment,
        name: &str,
        debug: bool,
    ) -> Self {
        Self {
            callback: Callback::Fmi3(callback),
            env,
            name: cstring_lossy(name),
            debug,
            categories: Vec::new(),
        }
    }

    /// Whether the importer gave a callback at all.
    pub fn has_callback(&self) -> bool {
        match self.callback {
            Callback::Fmi2(c) => c.is_some(),
            Callback::Fmi3(c) => c.is_some(),
        }
    }

    fn category_on(&self, category: &str) -> bool {
        match category {
            "logStatusError" | "logStatusWarning" => true,
            _ => {
                self.debug
                    && (self.categories.is_empty() || self.categories.iter().any(|c| c == category))
            }
        }
    }

    /// Log `message` with `status` in `category`, if that category is on.
    pub fn log(&self, status: fmi2Status, category: &str, message: &str) {
        if !self.category_on(category) {
            return;
        }
        let cat = cstring_lossy(category);
        let cb = match self.callback {
            Callback::Fmi2(Some(cb)) => cb,
            Callback::Fmi3(Some(cb)) => {
                // FMI 3.0 passes no instance name: it leads the message instead.
                let msg = cstring_lossy(&format!("{}: {message}", self.name.to_string_lossy()));
                // SAFETY: `cb` is the importer's fmi3LogMessageCallback, given to
                // fmi3InstantiateCoSimulation; both strings are valid NUL-terminated C strings
                // that outlive the call, and the callback takes no format arguments.
                unsafe { cb(self.env, status, cat.as_ptr(), msg.as_ptr()) };
                return;
            }
            Callback::Fmi2(None) | Callback::Fmi3(None) => return,
        };
        let msg = cstring_lossy(message);
        // SAFETY: `cb` is the importer's logger, given to fmi2Instantiate; all strings are valid
        // NUL-terminated C strings that outlive the call; the format "%s" consumes exactly the
        // one `char*` argument passed, so no importer-side formatting reads our text as a format.
        unsafe {
            cb(
                self.env,
                self.name.as_ptr(),
                status,
                cat.as_ptr(),
                c"%s".as_ptr(),
                msg.as_ptr(),
            )
        };
    }

    /// Log a refused call (always).
    pub fn error(&self, message: &str) {
        self.log(fmi2Error, "logStatusError", message);
    }
}

pub(crate) struct ModelLog<'a>(pub(crate) &'a Logger);

impl Log for ModelLog<'_> {
    fn warning(&mut self, message: &str) {
        self.0.log(fmi2Warning, "logStatusWarning", message);
    }
    fn event(&mut self, message: &str) {
        self.0.log(fmi2OK, "logEvents", message);
    }
}
