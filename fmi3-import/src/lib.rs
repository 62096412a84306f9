//! FMI 3.0 Co-Simulation importer, the sibling of `fmi2-import`: unzip an `.fmu` (with
//! `fmi2-import`'s archive checks), read its FMI 3 `modelDescription.xml`
//! (`modeldescription::fmi3_reader`), load `binaries/x86_64-linux/<modelIdentifier>.so`, resolve
//! the functions a Co-Simulation run calls, and drive instances. A missing binary or a failed
//! `dlopen` is `fmi2-import`'s error (the same checks, shared).
//!
//! [`Fmu`] owns the unpacked folder and the library; [`Instance`] owns one `fmi3Instance` and
//! frees it on drop. FMI 3's logger is not variadic, so the callback is Rust ([`instance`]).
//! Refused, each with its own error: FMI 1/2 descriptions, Model-Exchange- or
//! Scheduled-Execution-only FMUs, FMUs with clocks, array variables whose size the description
//! does not give ([`array_len`]) and event mode (which this importer does not drive). unsafe code lives in `api` and `instance` (the `dlopen` is
//! `fmi2_import::load_binary`); each block has a `// SAFETY:` line.

pub mod api;
pub mod instance;
pub mod types;

pub use api::Api;
pub use instance::{Instance, LogRecord, Scalar, StepResult};
pub use modeldescription::fmi3_reader::{Fmi3ModelDescription, Fmi3Type, Fmi3Variable};

use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The platform folder of FMI 3 binaries this importer loads.
pub const PLATFORM: &str = "x86_64-linux";

/// Everything that can go wrong importing or driving an FMI 3 FMU.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Unzipping or reading the archive (the FMI 2 importer's checks).
    #[error(transparent)]
    Archive(#[from] fmi2_import::ImportError),
    /// The archive has no `modelDescription.xml`.
    #[error("{path}: no modelDescription.xml at the archive root")]
    MissingDescription {
        /// The file.
        path: PathBuf,
    },
    /// The description says FMI 3 (`fmiVersion` 3.x) but does not read as one.
    #[error(
        "{path}: fmiVersion is 3.x but the modelDescription.xml is not a valid FMI 3 one: {source}"
    )]
    Description {
        /// The file.
        path: PathBuf,
        /// The parse error.
        source: modeldescription::Error,
    },
    /// The FMU needs something this importer does not do.
    #[error("{path}: not supported: {what}")]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What (names the interface, variable or feature).
        what: String,
    },
    /// A function is missing from the binary.
    #[error("{binary}: missing symbol {symbol}")]
    MissingSymbol {
        /// The shared library.
        binary: PathBuf,
        /// The function.
        symbol: String,
    },
    /// fmi3InstantiateCoSimulation returned NULL.
    #[error("{model}: fmi3InstantiateCoSimulation failed{}", fmt_log(.log))]
    Instantiate {
        /// Model identifier.
        model: String,
        /// What the FMU logged.
        log: Vec<LogRecord>,
    },
    /// A call returned an error status.
    #[error("{model}.{function}: {status}{}", fmt_log(.log))]
    Call {
        /// Model identifier (and instance name).
        model: String,
        /// The function.
        function: &'static str,
        /// Status name.
        status: &'static str,
        /// What the FMU logged during the call.
        log: Vec<LogRecord>,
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

/// The number of values of `v` in `md`: the product of its dimensions, each a fixed `start`
/// or the start value of the structural parameter it names (1 for a scalar). `Err` says why the
/// size is unknown.
pub fn array_len(md: &Fmi3ModelDescription, v: &Fmi3Variable) -> Result<usize, String> {
    let mut n: usize = 1;
    for (k, d) in v.dimensions.iter().enumerate() {
        let size = match (d.start, d.value_reference) {
            (Some(s), _) => s,
            (None, Some(vr)) => {
                let vars = md.variables();
                let p = vars.iter().find(|p| p.value_reference == vr).ok_or_else(|| {
                    format!(
                        "variable `{}`: dimension {} names value reference {vr}, which no variable has",
                        v.name,
                        k + 1
                    )
                })?;
                p.start
                    .as_deref()
                    .and_then(|s| s.trim().parse::<u64>().ok())
                    .ok_or_else(|| {
                        format!(
                            "variable `{}`: dimension {} is `{}`, which has no integer start value",
                            v.name,
                            k + 1,
                            p.name
                        )
                    })?
            }
            (None, None) => {
                return Err(format!(
                    "variable `{}`: dimension {} has neither start nor valueReference",
                    v.name,
                    k + 1
                ));
            }
        };
        n = usize::try_from(size)
            .ok()
            .and_then(|s| n.checked_mul(s))
            .filter(|&n| n <= 1 << 24)
            .ok_or_else(|| format!("variable `{}`: more than 2^24 values", v.name))?;
    }
    Ok(n)
}

/// An unpacked, loaded FMI 3 FMU.
pub struct Fmu {
    /// Where the FMU came from.
    pub path: PathBuf,
    /// Parsed description.
    pub description: Fmi3ModelDescription,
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
    /// Parse and check the description only (nothing loaded): for `levelsim info`.
    pub fn read_description(path: &Path) -> Result<Fmi3ModelDescription, Error> {
        let text = fmi2_import::read_entry(
            path,
            "modelDescription.xml",
            modeldescription::MAX_DESCRIPTION_BYTES,
        )?;
        let text = text.ok_or_else(|| Error::MissingDescription {
            path: path.to_path_buf(),
        })?;
        Self::parse(path, &text)
    }

    /// Parse `text` and check that this importer can drive the FMU.
    pub fn parse(path: &Path, text: &str) -> Result<Fmi3ModelDescription, Error> {
        let md = Fmi3ModelDescription::from_xml(
            text,
            &format!("{}!modelDescription.xml", path.display()),
        )
        .map_err(|source| Error::Description {
            path: path.to_path_buf(),
            source,
        })?;
        let unsupported = |what: String| Error::Unsupported {
            path: path.to_path_buf(),
            what,
        };
        let Some(cs) = &md.co_simulation else {
            let only = match (&md.model_exchange, &md.scheduled_execution) {
                (Some(_), Some(_)) => " (it offers Model Exchange and Scheduled Execution)",
                (Some(_), None) => " (Model Exchange only)",
                (None, Some(_)) => " (Scheduled Execution only)",
                _ => "",
            };
            return Err(unsupported(format!(
                "the FMU offers no Co-Simulation interface{only}"
            )));
        };
        if cs.needs_execution_tool {
            return Err(unsupported(
                "CoSimulation@needsExecutionTool=\"true\"".into(),
            ));
        }
        for v in md.variables() {
            if v.var_type == Fmi3Type::Clock {
                return Err(unsupported(format!(
                    "variable `{}` is a Clock (clocks and event mode are not supported)",
                    v.name
                )));
            }
            // arrays: their sizes are known from the description (a fixed `start` or a
            // structural parameter's start value)
            if !v.dimensions.is_empty() {
                array_len(&md, &v).map_err(unsupported)?;
            }
        }
        Ok(md)
    }

    /// Open an `.fmu`: unpack to a temporary folder, parse, check, load.
    pub fn open(path: &Path) -> Result<Arc<Self>, Error> {
        let dir = tempfile::Builder::new()
            .prefix("levelsim-fmu3-")
            .tempdir()
            .map_err(|source| Error::Io {
                path: std::env::temp_dir(),
                source,
            })?;
        fmi2_import::unpack(path, dir.path())?;
        let p = dir.path().to_path_buf();
        Self::from_unpacked(path, &p, Some(dir))
    }

    /// Load an FMU already unpacked (by `fmi2_import::unpack`) in `dir`, which stays where it
    /// is when the FMU is dropped (its owner removes it): an FMU host process loads the folder
    /// its parent unpacked. `path` names the `.fmu` in errors.
    pub fn open_unpacked(path: &Path, dir: &Path) -> Result<Arc<Self>, Error> {
        Self::from_unpacked(path, dir, None)
    }

    fn from_unpacked(
        path: &Path,
        dir_path: &Path,
        dir: Option<tempfile::TempDir>,
    ) -> Result<Arc<Self>, Error> {
        let xml = dir_path.join("modelDescription.xml");
        if !xml.is_file() {
            return Err(Error::MissingDescription {
                path: path.to_path_buf(),
            });
        }
        let text =
            std::fs::read_to_string(&xml).map_err(|source| Error::Io { path: xml, source })?;
        let md = Self::parse(path, &text)?;
        let identifier = md
            .co_simulation
            .as_ref()
            .map(|c| c.model_identifier.clone())
            .unwrap_or_default();
        let rel = format!("binaries/{PLATFORM}/{identifier}.so");
        let (lib, binary) = fmi2_import::load_binary(path, dir_path, &rel)?;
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

    /// The folder the FMU was unpacked to.
    pub fn unpacked_dir(&self) -> &Path {
        &self.dir_path
    }

    /// Create a Co-Simulation instance (no event mode, no early return). `echo` prints the
    /// FMU's messages to stderr.
    pub fn instantiate(
        self: &Arc<Self>,
        name: &str,
        logging_on: bool,
        echo: bool,
    ) -> Result<Instance, Error> {
        Instance::new(Arc::clone(self), name, logging_on, echo)
    }
}
