//! What a run writes: `run.csv` ([`csv`]), `metrics.json` ([`metrics`]: the accumulator
//! and the summary line), the in-memory series ([`series`]) and the PNG plots ([`plots`]).

pub mod arrow;
pub mod csv;
pub mod mcap;
pub mod metrics;
pub mod plots;
pub mod replay;
pub mod series;

use crate::Error;
use std::path::{Path, PathBuf};

/// A result file written under a temporary name beside its final one (`.run.csv.partial` for
/// `run.csv`) and renamed into place by [`Staged::commit`], so that a run that fails to start,
/// or dies, never leaves a half-written file under the final name (nor truncates an older
/// run's). Dropped uncommitted, the temporary file is removed. (A run that stops on a fault
/// commits its complete rows so far: they then replace an older file of that name.)
#[derive(Debug)]
pub struct Staged {
    tmp: PathBuf,
    path: PathBuf,
    done: bool,
}

impl Staged {
    /// Stage `path` (its folder must exist when the file is written).
    pub fn new(path: &Path) -> Self {
        let name = path
            .file_name()
            .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
        Self {
            tmp: path.with_file_name(format!(".{name}.partial")),
            path: path.to_path_buf(),
            done: false,
        }
    }

    /// Where to write.
    pub fn tmp(&self) -> &Path {
        &self.tmp
    }

    /// The final name.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Rename the written file to its final name (once; later calls do nothing).
    pub fn commit(&mut self) -> Result<(), Error> {
        if self.done {
            return Ok(());
        }
        std::fs::rename(&self.tmp, &self.path).map_err(|e| Error::io(&self.path, e))?;
        self.done = true;
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}
