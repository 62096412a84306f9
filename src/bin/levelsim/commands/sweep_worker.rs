//! A sweep's worker process: one JSON case per stdin line, one JSON outcome per stdout line.

use levelsim::Error;

/// `levelsim sweep-worker`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The base scenario (a built-in or a file).
    pub base: String,
}

/// Run the command.
pub fn exec(args: Args) -> Result<(), Error> {
    let Args { base } = args;
    levelsim::sweep::worker(&base)
}
