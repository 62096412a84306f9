//! levelsim: co-simulation of a multi-robot team keeping a payload level.
//!
//! The root package is the master: [`scenario`] reads what to run, [`blocks`] makes the
//! blocks (importing FMUs with `fmi2-import`, or linking the models in), [`wiring`] says which
//! output feeds which input, [`sim`] steps them, [`run`] and [`output`] write the results.
//! [`export`] packages our own models as FMUs, [`ssp`] writes the loop for other FMI tools.
//! See `ARCHITECTURE.md`.

pub mod bench;
pub mod blocks;
pub mod compare;
pub mod export;
pub mod frontier;
pub mod info;
pub mod output;
pub mod run;
pub mod scenario;
pub mod sim;
pub mod simulate;
pub mod ssp;
pub mod sweep;
pub mod wiring;

use std::path::{Path, PathBuf};

/// Errors of the master and CLI.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// An FMU's shared library was not built or not found.
    #[error("{file} not found (searched: {}); build it with `cargo build --release --workspace`, or point LEVELSIM_FMU_LIB_DIR at it", .searched.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))]
    LibraryNotFound {
        /// The file name.
        file: String,
        /// Folders searched.
        searched: Vec<PathBuf>,
    },
    /// Import failure.
    #[error(transparent)]
    Import(#[from] fmi2_import::ImportError),
    /// Import failure of an FMI 3 FMU.
    #[error(transparent)]
    Import3(#[from] fmi3_import::Error),
    /// A scenario file is wrong (the message has the line and column, or the field).
    #[error("{source_name}: {message}")]
    Scenario {
        /// The file.
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// Anything else that is invalid, with the reason.
    #[error("{0}")]
    Invalid(String),
}

impl Error {
    /// An IO error at `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Set by Ctrl-C (the CLI installs the handler): a running `run` stops, flushes and reports.
pub fn interrupt_flag() -> &'static std::sync::atomic::AtomicBool {
    static FLAG: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
    &FLAG
}
