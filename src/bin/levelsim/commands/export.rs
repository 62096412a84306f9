//! Write PayloadLeveler.fmu, TeamLeveler.fmu, TransportPlant.fmu and TeamMotion.fmu (FMI 2.0 CS, linux64; with
//! `--fmi-version 3`: FMI 3.0 CS, x86_64-linux) into DIR.

use levelsim::Error;
use levelsim::export::{self as ex, FmiVersion};
use std::path::PathBuf;

/// `levelsim export`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = "target/fmu")]
    pub out: PathBuf,
    /// Folder holding libPayloadLeveler.so / libTeamLeveler.so / libTransportPlant.so / libTeamMotion.so (default: next to this
    /// executable).
    #[arg(long)]
    pub lib_dir: Option<PathBuf>,
    /// Scenario whose plant TransportPlant.fmu carries and whose route TeamMotion.fmu
    /// drives (it fixes the robot count).
    #[arg(long, default_value = "heightmap")]
    pub scenario: String,
    /// FMI version of the FMUs: 2 (FMI 2.0, the default) or 3 (FMI 3.0 Co-Simulation).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3))]
    pub fmi_version: u8,
}

/// Run the command.
pub fn exec(args: Args) -> Result<(), Error> {
    let Args {
        out,
        lib_dir,
        scenario,
        fmi_version,
    } = args;
    let v = FmiVersion::from_number(fmi_version)?;
    let p = ex::export_payload_leveler_as(&out, lib_dir.as_deref(), v)?;
    println!("{}", p.display());
    let p = ex::export_team_leveler_as(&out, lib_dir.as_deref(), v)?;
    println!("{}", p.display());
    let sc = levelsim::scenario::Scenario::load(&scenario)?;
    let p = ex::export_transport_plant_as(&out, &sc, lib_dir.as_deref(), v)?;
    println!("{}", p.display());
    let p = ex::export_team_motion_as(&out, &sc, lib_dir.as_deref(), v)?;
    println!("{}", p.display());
    Ok(())
}
