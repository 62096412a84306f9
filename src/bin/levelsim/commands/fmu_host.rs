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
    // the FMU calls of `levelsim run`'s blocks, and the slave of `levelsim simulate`
    levelsim::blocks::isolate::host(
        &fmu,
        &dir,
        &mut levelsim::simulate::isolated::SlaveServer::default(),
    )
}
