//! FMI 2.0 Co-Simulation importer: unzip an `.fmu`, parse its `modelDescription.xml`, load
//! `binaries/linux64/<modelIdentifier>.so`, resolve all 34 functions, and drive instances.
//!
//! [`Fmu`] owns the unpacked folder and the library; [`Instance`] owns one `fmi2Component` and
//! frees it on drop (git2-rs style). Messages logged by the FMU are collected per instance
//! (the variadic logger is a small C shim, `logger.c`).

//!
//! Files: [`archive`] (unzip with checks), [`api`] (the 34-function table), [`logger`] (the C
//! shim and per-instance log), [`instance`] (one component), [`exit_guard`] (an `exit()` from an
//! FMU is a failure), [`host`] (process set-up of an FMU host: stdout kept for the protocol,
//! death with the parent). unsafe code lives in `api`, `logger`, `instance`, `exit_guard`,
//! `host` and the `dlopen` in this file; each block has a `// SAFETY:` line.

pub mod api;
pub mod archive;
pub mod exit_guard;
pub mod host;
pub mod instance;
pub mod logger;

pub use api::Api;
pub use archive::{MAX_UNPACKED_BYTES, read_entry, unpack, unpack_with_limit};
pub use exit_guard::ExitGuard;
pub use instance::Instance;
pub use logger::{LogEnv, LogRecord};

use fmi2_sys::*;
use modeldescription::{ModelDescription, VarType};
use std::path::{Path, PathBuf};
use std::sync::Arc;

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
    /// The unpack folder; `None` when it belongs to someone else ([`Fmu::open_unpacked`]).
    _dir: Option<tempfile::TempDir>,
    dir_path: PathBuf,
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
        let p = dir.path().to_path_buf();
        Self::from_unpacked(path, &p, Some(dir))
    }

    /// Load an FMU already unpacked (by [`unpack`]) in `dir`, which stays where it is when the
    /// FMU is dropped (its owner removes it): an FMU host process loads the folder its parent
    /// unpacked, so the folder goes even when the host is killed. `path` names the `.fmu` in
    /// errors.
    pub fn open_unpacked(path: &Path, dir: &Path) -> Result<Arc<Self>, ImportError> {
        Self::from_unpacked(path, dir, None)
    }

    /// Parse and check only (no binary loaded, nothing unpacked but the XML): for
    /// `levelsim info`.
    pub fn read_description(path: &Path) -> Result<ModelDescription, ImportError> {
        let text = read_entry(
            path,
            "modelDescription.xml",
            modeldescription::MAX_DESCRIPTION_BYTES,
        )?;
        Self::parse(path, text)
    }

    fn parse(path: &Path, text: Option<String>) -> Result<ModelDescription, ImportError> {
        let Some(text) = text else {
            return Err(ImportError::MissingDescription {
                path: path.to_path_buf(),
            });
        };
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

    fn from_unpacked(
        path: &Path,
        dir_path: &Path,
        dir: Option<tempfile::TempDir>,
    ) -> Result<Arc<Self>, ImportError> {
        let xml = dir_path.join("modelDescription.xml");
        let limit = modeldescription::MAX_DESCRIPTION_BYTES;
        if xml.metadata().is_ok_and(|m| m.len() > limit) {
            return Err(ImportError::UnsafeEntry {
                path: path.to_path_buf(),
                entry: "modelDescription.xml".into(),
                reason: format!("unpacked size exceeds {limit} bytes"),
            });
        }
        let text = if xml.is_file() {
            Some(
                std::fs::read_to_string(&xml)
                    .map_err(|source| ImportError::Io { path: xml, source })?,
            )
        } else {
            None
        };
        let md = Self::parse(path, text)?;
        let identifier = md
            .co_simulation
            .as_ref()
            .map(|c| c.model_identifier.clone())
            .unwrap_or_default();
        let rel = format!("binaries/linux64/{identifier}.so");
        let (lib, binary) = load_binary(path, dir_path, &rel)?;
        let api = Api::load(&lib, &binary)?;
        Ok(Arc::new(Self {
            path: path.to_path_buf(),
            description: md,
            identifier,
            api,
            resources: dir_path.join("resources"),
            _lib: lib,
            _dir: dir,
            dir_path: dir_path.to_path_buf(),
        }))
    }

    /// The folder the FMU was unpacked to (removed when the last reference to it is dropped).
    pub fn unpacked_dir(&self) -> &Path {
        &self.dir_path
    }

    /// Value reference of the variable `name` of type `t` (Enumeration counts as Integer).
    pub fn vr(&self, name: &str, t: VarType) -> Result<u32, ImportError> {
        vr(&self.description, name, t)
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
        let cname = cstring_lossy(name);
        let guid = cstring_lossy(&self.description.guid);
        let uri = cstring_lossy(&path_to_file_uri(&self.resources));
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
        Ok(Instance::new(Arc::clone(self), c, env, name))
    }
}

/// Value reference of the variable `name` of type `t` in `md` (Enumeration counts as Integer):
/// [`Fmu::vr`] without a loaded binary.
pub fn vr(md: &ModelDescription, name: &str, t: VarType) -> Result<u32, ImportError> {
    md.variable(name)
        .filter(|v| {
            v.var_type() == Some(t)
                || (t == VarType::Integer && v.var_type() == Some(VarType::Enumeration))
        })
        .map(|v| v.value_reference)
        .ok_or_else(|| ImportError::UnknownVariable {
            model: md
                .co_simulation
                .as_ref()
                .map(|c| c.model_identifier.clone())
                .unwrap_or_default(),
            name: name.to_string(),
            expected: Some(t),
        })
}

/// `dlopen` the FMU binary `rel` (e.g. `binaries/linux64/M.so`) of the FMU `path` unpacked in
/// `dir`; returns the library and its full path. (Shared with the FMI 3 importer.)
pub fn load_binary(
    path: &Path,
    dir: &Path,
    rel: &str,
) -> Result<(libloading::Library, PathBuf), ImportError> {
    let binary = dir.join(rel);
    if !binary.is_file() {
        return Err(ImportError::MissingBinary {
            path: path.to_path_buf(),
            binary: rel.to_string(),
        });
    }
    let reason_of = |e: libloading::Error| {
        // libloading puts dlerror()'s text in the error's source
        let mut reason = e.to_string();
        let mut src = std::error::Error::source(&e);
        while let Some(s) = src {
            reason.push_str(&format!(": {s}"));
            src = s.source();
        }
        reason
    };
    let fail = |reason: String| ImportError::Load {
        path: path.to_path_buf(),
        binary: rel.to_string(),
        reason,
    };
    // SAFETY: loading a shared library runs its initialisers; an FMU binary is trusted
    // code by the nature of FMI (the user chose to simulate it).
    let lib = match unsafe { libloading::Library::new(&binary) } {
        Ok(l) => l,
        Err(e) => {
            let reason = reason_of(e);
            // an FMU that expects the Python runtime in the process (pythonfmu's export
            // library leaves the Python C API to its host, as a Python master provides it)
            if !(reason.contains("undefined symbol: Py")
                || reason.contains("undefined symbol: _Py"))
            {
                return Err(fail(reason));
            }
            let py = python_runtime().map_err(|why| fail(format!("{reason} ({why})")))?;
            // SAFETY: as above; the Python runtime is now in the process for its symbols
            unsafe { libloading::Library::new(&binary) }
                .map_err(|e| fail(format!("{} (with {} loaded)", reason_of(e), py.display())))?
        }
    };
    Ok((lib, binary))
}

/// The Python runtime (`libpython3.*.so`) loaded into the process with its symbols global,
/// once: `LEVELSIM_LIBPYTHON` if set; else, in a virtual environment (`VIRTUAL_ENV`), the
/// runtime of its Python version by soname (the dynamic loader's search), else the newest
/// `libpython3.N.so.1.0` in the system's library folders. `Err` says what was looked for.
fn python_runtime() -> Result<PathBuf, String> {
    static LOADED: std::sync::OnceLock<Result<PathBuf, String>> = std::sync::OnceLock::new();
    LOADED
        .get_or_init(|| {
            let mut candidates: Vec<PathBuf> = Vec::new();
            if let Some(p) = std::env::var_os("LEVELSIM_LIBPYTHON") {
                candidates.push(PathBuf::from(p));
            } else {
                // the virtual environment's version: its lib/python3.N folder
                if let Some(v) = std::env::var_os("VIRTUAL_ENV")
                    && let Ok(rd) = std::fs::read_dir(Path::new(&v).join("lib"))
                {
                    for e in rd.flatten() {
                        let n = e.file_name().to_string_lossy().into_owned();
                        if let Some(minor) = n.strip_prefix("python3.") {
                            candidates.push(PathBuf::from(format!("libpython3.{minor}.so.1.0")));
                        }
                    }
                }
                let mut found: Vec<(u32, PathBuf)> = Vec::new();
                for d in ["/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib64", "/usr/lib", "/usr/local/lib"] {
                    let Ok(rd) = std::fs::read_dir(d) else {
                        continue;
                    };
                    for e in rd.flatten() {
                        let n = e.file_name().to_string_lossy().into_owned();
                        let minor = n
                            .strip_prefix("libpython3.")
                            .and_then(|r| r.strip_suffix(".so.1.0"))
                            .and_then(|m| m.parse::<u32>().ok());
                        if let Some(m) = minor {
                            found.push((m, e.path()));
                        }
                    }
                }
                found.sort();
                candidates.extend(found.into_iter().rev().map(|f| f.1));
            }
            let mut tried = Vec::new();
            for path in candidates {
                // SAFETY: the system's Python runtime, loaded with its symbols global so that
                // the FMU binary loaded next resolves the Python C API against it; kept for
                // good (never unloaded: the FMU's code refers to it)
                match unsafe {
                    libloading::os::unix::Library::open(
                        Some(&path),
                        libloading::os::unix::RTLD_NOW | libloading::os::unix::RTLD_GLOBAL,
                    )
                } {
                    Ok(lib) => {
                        std::mem::forget(lib);
                        return Ok(path);
                    }
                    Err(e) => tried.push(format!("{}: {e}", path.display())),
                }
            }
            Err(if tried.is_empty() {
                "it needs the Python runtime, and no libpython3.N.so.1.0 was found in the library folders: install it (Debian: libpython3.11) or set LEVELSIM_LIBPYTHON to its path".to_string()
            } else {
                format!("it needs the Python runtime, and none loaded: {}; set LEVELSIM_LIBPYTHON to its path", tried.join("; "))
            })
        })
        .clone()
}

/// The `fmiVersion` attribute of a modelDescription.xml, read without parsing the rest.
pub fn sniff_version(xml: &str) -> Option<String> {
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
}
