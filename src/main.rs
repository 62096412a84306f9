//! The `levelsim` command line.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// levelsim: keep a payload level while a team of robots carries it over rough ground
/// (FMI 2.0 co-simulation; controller after Yadav, Agrawal & Karlapalem, ICRA 2020 workshop).
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Write PayloadLeveler.fmu (FMI 2.0 Co-Simulation, linux64) into DIR.
    Export {
        /// Output folder.
        #[arg(long, default_value = "target/fmu")]
        out: PathBuf,
        /// Folder holding libPayloadLeveler.so (default: next to this executable).
        #[arg(long)]
        lib_dir: Option<PathBuf>,
    },
    /// Print an FMU's summary (like `fmpy info`).
    Info {
        /// The .fmu file.
        file: PathBuf,
        /// Also load the binary, instantiate and free one instance.
        #[arg(long)]
        load: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("levelsim: error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<(), levelsim::Error> {
    match cli.command {
        Command::Export { out, lib_dir } => {
            let p = levelsim::export::export_payload_leveler(&out, lib_dir.as_deref())?;
            println!("{}", p.display());
            Ok(())
        }
        Command::Info { file, load } => {
            let md = levelsim::importer::Fmu::read_description(&file)?;
            print_out(&levelsim::info::summary(&md));
            if load {
                let fmu = levelsim::importer::Fmu::open(&file)?;
                let inst = fmu.instantiate("levelsim-info", false, false)?;
                drop(inst);
                println!(
                    "\nLoaded {}, instantiated and freed one instance: OK",
                    fmu.identifier
                );
            }
            Ok(())
        }
    }
}

/// Print to stdout; a closed pipe (`| head`) is not an error.
fn print_out(text: &str) {
    use std::io::Write;
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
}
