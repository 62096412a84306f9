//! Write the closed loop of a scenario as an SSP package (SystemStructure.ssd +
//! TransportPlant.fmu + PayloadLeveler.fmu, + TeamMotion.fmu when it drives) to
//! DIR/<scenario>.ssp.

use levelsim::Error;
use std::path::PathBuf;

/// `levelsim ssp`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Built-in scenario name or file.
    pub scenario: String,
    /// Output folder.
    #[arg(long, default_value = "out/ssp")]
    pub out: PathBuf,
}

/// Run the command.
pub fn exec(args: Args) -> Result<(), Error> {
    let Args { scenario, out } = args;
    let sc = levelsim::scenario::Scenario::load(&scenario)?;
    let p = levelsim::ssp::export(&sc, &out)?;
    println!("{}", p.display());
    Ok(())
}
