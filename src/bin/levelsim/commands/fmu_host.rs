//! An FMU host process (`--isolate`): serves one FMU's calls on stdin/stdout.

use levelsim::Error;
use std::path::PathBuf;

/// `levelsim fmu-host`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The .fmu (for messages).
    pub fmu: PathBuf,
    /// The folder its parent unpacked it to.
    pub dir: PathBuf,
}

/// Run the command.
pub fn exec(args: Args) -> Result<(), Error> {
    let Args { fmu, dir } = args;
    levelsim::blocks::isolate::host(&fmu, &dir)
}
