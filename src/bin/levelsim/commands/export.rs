//! Write PayloadLeveler.fmu and TransportPlant.fmu (FMI 2.0 CS, linux64) into DIR.

use levelsim::Error;
use std::path::PathBuf;

/// `levelsim export`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = "target/fmu")]
    pub out: PathBuf,
    /// Folder holding libPayloadLeveler.so / libTransportPlant.so / libTeamMotion.so (default: next to this
    /// executable).
    #[arg(long)]
    pub lib_dir: Option<PathBuf>,
    /// Scenario whose plant TransportPlant.fmu carries and whose route TeamMotion.fmu
    /// drives (it fixes the robot count).
    #[arg(long, default_value = "heightmap")]
    pub scenario: String,
}

/// Run the command.
pub fn exec(args: Args) -> Result<(), Error> {
    let Args {
        out,
        lib_dir,
        scenario,
    } = args;
    let p = levelsim::export::export_payload_leveler(&out, lib_dir.as_deref())?;
    println!("{}", p.display());
    let sc = levelsim::scenario::Scenario::load(&scenario)?;
    let p = levelsim::export::export_transport_plant(&out, &sc, lib_dir.as_deref())?;
    println!("{}", p.display());
    let p = levelsim::export::export_team_motion(&out, &sc, lib_dir.as_deref())?;
    println!("{}", p.display());
    Ok(())
}
