//! FMI 2.0 Co-Simulation importer: unzip an `.fmu`, parse its `modelDescription.xml`, load
//! `binaries/linux64/<modelIdentifier>.so`, resolve all 34 functions, and drive instances.
//!
//! [`Fmu`] owns the unpacked folder and the library; [`Instance`] owns one `fmi2Component` and
//! frees it on drop (git2-rs style). Messages logged by the FMU are collected per instance
//! (the variadic logger is a small C shim, `logger.c`).

use fmu::types::*;
use modeldescription::{ModelDescription, VarType};
use std::ffi::{CStr, CString};
use std::io::Read;
use std::os::raw::{c_char, c_int};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Largest total unpacked size accepted [bytes].
pub const MAX_UNPACKED_BYTES: u64 = 2 << 30;

/// Everything that can go wrong importing or driving an FMU.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// Not a readable zip.
    #[error("{path}: not a valid FMU archive (zip): {reason}")]
    BadZip {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// A zip entry would land outside the unpack folder, or is too big.
    #[error("{path}: refusing zip entry `{entry}`: {reason}")]
    UnsafeEntry {
        /// The file.
        path: PathBuf,
        /// The entry name.
        entry: String,
        /// Why.
        reason: String,
    },
    /// The archive has no `modelDescription.xml`.
    #[error("{path}: no modelDescription.xml at the archive root")]
    MissingDescription {
        /// The file.
        path: PathBuf,
    },
    /// The description is broken.
    #[error("{path}: {source}")]
    Description {
        /// The file.
        path: PathBuf,
        /// The parse error.
        source: modeldescription::Error,
    },
    /// Not FMI 2.0.
    #[error("{path}: fmiVersion is \"{version}\"; only FMI 2.0 is supported")]
    WrongVersion {
        /// The file.
        path: PathBuf,
        /// What it says.
        version: String,
    },
    /// No Co-Simulation interface.
    #[error("{path}: the FMU offers no Co-Simulation interface{}", if *.model_exchange { " (Model Exchange only)" } else { "" })]
    NotCoSimulation {
        /// The file.
        path: PathBuf,
        /// True if it has Model Exchange.
        model_exchange: bool,
    },
    /// The binary for this platform is missing.
    #[error("{path}: missing binary {binary}")]
    MissingBinary {
        /// The file.
        path: PathBuf,
        /// Expected binary path inside the archive.
        binary: String,
    },
    /// dlopen failed.
    #[error("{path}: cannot load {binary}: {reason}")]
    Load {
        /// The FMU.
        path: PathBuf,
        /// The shared library (inside the FMU).
        binary: String,
        /// dlerror.
        reason: String,
    },
    /// A function is missing from the binary.
    #[error("{binary}: missing symbol {symbol}")]
    MissingSymbol {
        /// The shared library.
        binary: PathBuf,
        /// The function.
        symbol: String,
    },
    /// fmi2Instantiate returned NULL.
    #[error("{model}: fmi2Instantiate failed{}", fmt_log(.log))]
    Instantiate {
        /// Model identifier.
        model: String,
        /// What the FMU logged.
        log: Vec<LogRecord>,
    },
    /// A call returned an error status.
    #[error("{model}.{function}: {status}{}", fmt_log(.log))]
    Call {
        /// Model identifier (or instance name).
        model: String,
        /// The function.
        function: &'static str,
        /// Status name.
        status: &'static str,
        /// What the FMU logged during the call.
        log: Vec<LogRecord>,
    },
    /// A variable name is not in the description.
    #[error("{model}: no variable `{name}`{}", .expected.map(|t| format!(" of type {t}")).unwrap_or_default())]
    UnknownVariable {
        /// Model identifier.
        model: String,
        /// The name.
        name: String,
        /// The expected type.
        expected: Option<VarType>,
    },
    /// IO.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

fn fmt_log(log: &[LogRecord]) -> String {
    if log.is_empty() {
        String::new()
    } else {
        let msgs: Vec<_> = log.iter().map(|r| r.message.as_str()).collect();
        format!(": {}", msgs.join("; "))
    }
}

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

unsafe fn lossy(p: *const c_char) -> String {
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

macro_rules! api {
    ($($field:ident : $ty:ty = $sym:literal),* $(,)?) => {
        /// All 34 resolved functions.
        #[allow(non_snake_case, missing_docs)]
        #[derive(Clone, Copy)]
        pub struct Api { $(pub $field: $ty,)* }
        impl Api {
            fn load(lib: &libloading::Library, binary: &Path) -> Result<Self, ImportError> {
                Ok(Self { $($field: {
                    // SAFETY: the symbol is an FMI 2.0 function whose C signature is `$ty`
                    // (fmi2FunctionTypes.h); the library stays loaded as long as `Fmu` lives,
                    // and `Api` copies never outlive it (they live inside `Fmu`).
                    let s: libloading::Symbol<$ty> = unsafe { lib.get($sym.as_bytes()) }
                        .map_err(|_| ImportError::MissingSymbol {
                            binary: binary.to_path_buf(),
                            symbol: $sym.to_string(),
                        })?;
                    *s
                },)* })
            }
        }
    };
}

api! {
    get_types_platform: fmi2GetTypesPlatformTYPE = "fmi2GetTypesPlatform",
    get_version: fmi2GetVersionTYPE = "fmi2GetVersion",
    set_debug_logging: fmi2SetDebugLoggingTYPE = "fmi2SetDebugLogging",
    instantiate: fmi2InstantiateTYPE = "fmi2Instantiate",
    free_instance: fmi2FreeInstanceTYPE = "fmi2FreeInstance",
    setup_experiment: fmi2SetupExperimentTYPE = "fmi2SetupExperiment",
    enter_initialization_mode: fmi2ComponentFnTYPE = "fmi2EnterInitializationMode",
    exit_initialization_mode: fmi2ComponentFnTYPE = "fmi2ExitInitializationMode",
    terminate: fmi2ComponentFnTYPE = "fmi2Terminate",
    reset: fmi2ComponentFnTYPE = "fmi2Reset",
    get_real: fmi2GetRealTYPE = "fmi2GetReal",
    get_integer: fmi2GetIntegerTYPE = "fmi2GetInteger",
    get_boolean: fmi2GetBooleanTYPE = "fmi2GetBoolean",
    get_string: fmi2GetStringTYPE = "fmi2GetString",
    set_real: fmi2SetRealTYPE = "fmi2SetReal",
    set_integer: fmi2SetIntegerTYPE = "fmi2SetInteger",
    set_boolean: fmi2SetBooleanTYPE = "fmi2SetBoolean",
    set_string: fmi2SetStringTYPE = "fmi2SetString",
    get_fmu_state: fmi2GetFMUstateTYPE = "fmi2GetFMUstate",
    set_fmu_state: fmi2SetFMUstateTYPE = "fmi2SetFMUstate",
    free_fmu_state: fmi2FreeFMUstateTYPE = "fmi2FreeFMUstate",
    serialized_fmu_state_size: fmi2SerializedFMUstateSizeTYPE = "fmi2SerializedFMUstateSize",
    serialize_fmu_state: fmi2SerializeFMUstateTYPE = "fmi2SerializeFMUstate",
    deserialize_fmu_state: fmi2DeSerializeFMUstateTYPE = "fmi2DeSerializeFMUstate",
    get_directional_derivative: fmi2GetDirectionalDerivativeTYPE = "fmi2GetDirectionalDerivative",
    set_real_input_derivatives: fmi2SetRealInputDerivativesTYPE = "fmi2SetRealInputDerivatives",
    get_real_output_derivatives: fmi2GetRealOutputDerivativesTYPE = "fmi2GetRealOutputDerivatives",
    do_step: fmi2DoStepTYPE = "fmi2DoStep",
    cancel_step: fmi2ComponentFnTYPE = "fmi2CancelStep",
    get_status: fmi2GetStatusTYPE = "fmi2GetStatus",
    get_real_status: fmi2GetRealStatusTYPE = "fmi2GetRealStatus",
    get_integer_status: fmi2GetIntegerStatusTYPE = "fmi2GetIntegerStatus",
    get_boolean_status: fmi2GetBooleanStatusTYPE = "fmi2GetBooleanStatus",
    get_string_status: fmi2GetStringStatusTYPE = "fmi2GetStringStatus",
}

/// An unpacked, loaded FMU.
pub struct Fmu {
    /// Where the FMU came from.
    pub path: PathBuf,
    /// Parsed description.
    pub description: ModelDescription,
    /// The model identifier (CoSimulation).
    pub identifier: String,
    /// The resolved functions.
    pub api: Api,
    /// Unpacked `resources/` (may not exist).
    pub resources: PathBuf,
    // Order matters: the library must be unloaded before the folder is removed.
    _lib: libloading::Library,
    _dir: tempfile::TempDir,
}

/// Unpack `path` into `dir`, refusing entries that escape it or are too large.
pub fn unpack(path: &Path, dir: &Path) -> Result<(), ImportError> {
    unpack_with_limit(path, dir, MAX_UNPACKED_BYTES)
}

/// [`unpack`] with a limit on the total unpacked size [bytes].
pub fn unpack_with_limit(path: &Path, dir: &Path, limit: u64) -> Result<(), ImportError> {
    let file = std::fs::File::open(path).map_err(|source| ImportError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let bad = |reason: String| ImportError::BadZip {
        path: path.to_path_buf(),
        reason,
    };
    let mut zip = zip::ZipArchive::new(file).map_err(|e| bad(e.to_string()))?;
    let mut total: u64 = 0;
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i).map_err(|e| bad(e.to_string()))?;
        let name = entry.name().map_err(|e| bad(e.to_string()))?.to_string();
        let unsafe_entry = |reason: &str| ImportError::UnsafeEntry {
            path: path.to_path_buf(),
            entry: name.clone(),
            reason: reason.to_string(),
        };
        let escapes = name.starts_with('/')
            || name.contains('\\')
            || name.split('/').any(|c| c == "..")
            || name.contains('\0');
        let rel = match entry.enclosed_name() {
            Some(rel) if !escapes => rel,
            _ => return Err(unsafe_entry("its path leaves the unpack folder")),
        };
        total = total.saturating_add(entry.size());
        if total > limit {
            return Err(unsafe_entry(&format!(
                "unpacked size exceeds {limit} bytes"
            )));
        }
        let out = dir.join(rel);
        if entry.is_dir() {
            std::fs::create_dir_all(&out).map_err(|source| ImportError::Io {
                path: out.clone(),
                source,
            })?;
            continue;
        }
        if let Some(parent) = out.parent() {
            std::fs::create_dir_all(parent).map_err(|source| ImportError::Io {
                path: parent.to_path_buf(),
                source,
            })?;
        }
        let mut f = std::fs::File::create(&out).map_err(|source| ImportError::Io {
            path: out.clone(),
            source,
        })?;
        // Read at most the declared size + 1, so a lying header cannot fill the disk.
        let declared = entry.size();
        let copied = std::io::copy(&mut (&mut entry).take(declared + 1), &mut f)
            .map_err(|e| bad(format!("entry `{name}`: {e}")))?;
        if copied > declared {
            return Err(unsafe_entry("is larger than its header says"));
        }
    }
    Ok(())
}

impl Fmu {
    /// Open an `.fmu`: unpack to a temporary folder, parse, check, load.
    pub fn open(path: &Path) -> Result<Arc<Self>, ImportError> {
        let dir = tempfile::Builder::new()
            .prefix("levelsim-fmu-")
            .tempdir()
            .map_err(|source| ImportError::Io {
                path: std::env::temp_dir(),
                source,
            })?;
        unpack(path, dir.path())?;
        Self::from_unpacked(path, dir)
    }

    /// Parse and check only (no binary loaded): for `levelsim info`.
    pub fn read_description(path: &Path) -> Result<ModelDescription, ImportError> {
        let dir = tempfile::tempdir().map_err(|source| ImportError::Io {
            path: std::env::temp_dir(),
            source,
        })?;
        unpack(path, dir.path())?;
        let md = Self::parse(path, dir.path())?;
        Ok(md)
    }

    fn parse(path: &Path, dir: &Path) -> Result<ModelDescription, ImportError> {
        let xml_path = dir.join("modelDescription.xml");
        if !xml_path.is_file() {
            return Err(ImportError::MissingDescription {
                path: path.to_path_buf(),
            });
        }
        let text = std::fs::read_to_string(&xml_path).map_err(|source| ImportError::Io {
            path: xml_path.clone(),
            source,
        })?;
        // Check the version before the schema: an FMI 3 file fails the FMI 2 schema in
        // confusing ways.
        if let Some(v) = sniff_version(&text)
            && v != "2.0"
        {
            return Err(ImportError::WrongVersion {
                path: path.to_path_buf(),
                version: v,
            });
        }
        let md = ModelDescription::from_xml_named(
            &text,
            &format!("{}!modelDescription.xml", path.display()),
        )
        .map_err(|source| ImportError::Description {
            path: path.to_path_buf(),
            source,
        })?;
        if md.fmi_version != "2.0" {
            return Err(ImportError::WrongVersion {
                path: path.to_path_buf(),
                version: md.fmi_version.clone(),
            });
        }
        if md.co_simulation.is_none() {
            return Err(ImportError::NotCoSimulation {
                path: path.to_path_buf(),
                model_exchange: md.model_exchange.is_some(),
            });
        }
        Ok(md)
    }

    fn from_unpacked(path: &Path, dir: tempfile::TempDir) -> Result<Arc<Self>, ImportError> {
        let md = Self::parse(path, dir.path())?;
        let identifier = md
            .co_simulation
            .as_ref()
            .map(|c| c.model_identifier.clone())
            .unwrap_or_default();
        let rel = format!("binaries/linux64/{identifier}.so");
        let binary = dir.path().join(&rel);
        if !binary.is_file() {
            return Err(ImportError::MissingBinary {
                path: path.to_path_buf(),
                binary: rel,
            });
        }
        // SAFETY: loading a shared library runs its initialisers; an FMU binary is trusted
        // code by the nature of FMI (the user chose to simulate it).
        let lib = unsafe { libloading::Library::new(&binary) }.map_err(|e| {
            // libloading puts dlerror()'s text in the error's source
            let mut reason = e.to_string();
            let mut src = std::error::Error::source(&e);
            while let Some(s) = src {
                reason.push_str(&format!(": {s}"));
                src = s.source();
            }
            ImportError::Load {
                path: path.to_path_buf(),
                binary: rel.clone(),
                reason,
            }
        })?;
        let api = Api::load(&lib, &binary)?;
        Ok(Arc::new(Self {
            path: path.to_path_buf(),
            description: md,
            identifier,
            api,
            resources: dir.path().join("resources"),
            _lib: lib,
            _dir: dir,
        }))
    }

    /// Value reference of the variable `name` of type `t` (Enumeration counts as Integer).
    pub fn vr(&self, name: &str, t: VarType) -> Result<u32, ImportError> {
        self.description
            .variable(name)
            .filter(|v| {
                v.var_type() == Some(t)
                    || (t == VarType::Integer && v.var_type() == Some(VarType::Enumeration))
            })
            .map(|v| v.value_reference)
            .ok_or_else(|| ImportError::UnknownVariable {
                model: self.identifier.clone(),
                name: name.to_string(),
                expected: Some(t),
            })
    }

    /// Create an instance (Co-Simulation). `echo` prints the FMU's messages to stderr.
    pub fn instantiate(
        self: &Arc<Self>,
        name: &str,
        logging_on: bool,
        echo: bool,
    ) -> Result<Instance, ImportError> {
        let env = LogEnv::new(echo);
        let callbacks = env.callbacks();
        let cname = fmu::instance::cstring_lossy(name);
        let guid = fmu::instance::cstring_lossy(&self.description.guid);
        let uri = fmu::instance::cstring_lossy(&fmu::uri::path_to_file_uri(&self.resources));
        // SAFETY: all strings are valid C strings alive for the call; `callbacks` is a valid
        // struct (the FMU may copy it); its environment (`env`) is boxed and moves into the
        // returned Instance, so it outlives the component.
        let c = unsafe {
            (self.api.instantiate)(
                cname.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                uri.as_ptr(),
                &callbacks,
                fmi2False,
                logging_on as fmi2Boolean,
            )
        };
        if c.is_null() {
            return Err(ImportError::Instantiate {
                model: self.identifier.clone(),
                log: env.take(),
            });
        }
        Ok(Instance {
            fmu: Arc::clone(self),
            c,
            env,
            name: name.to_string(),
        })
    }
}

fn sniff_version(xml: &str) -> Option<String> {
    let i = xml.find("fmiVersion")?;
    let rest = &xml[i + "fmiVersion".len()..];
    let rest = rest.trim_start().strip_prefix('=')?.trim_start();
    let q = rest.chars().next()?;
    if q != '"' && q != '\'' {
        return None;
    }
    let end = rest[1..].find(q)?;
    Some(rest[1..1 + end].to_string())
}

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
        let owned: Vec<CString> = values
            .iter()
            .map(|v| fmu::instance::cstring_lossy(v))
            .collect();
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sniffs_versions() {
        assert_eq!(
            sniff_version(r#"<a fmiVersion="3.0">"#).as_deref(),
            Some("3.0")
        );
        assert_eq!(
            sniff_version(r#"<a fmiVersion = '2.0'>"#).as_deref(),
            Some("2.0")
        );
        assert_eq!(sniff_version("<a>"), None);
    }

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
