//! The `levelsim` command line: parses the arguments and dispatches; every command is one file
//! in `commands/` (its arguments and its body), over the `levelsim` library.

mod commands;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// levelsim: keep a payload level while a team of robots carries it over rough ground
/// (FMI 2.0 co-simulation; controller after Yadav, Agrawal & Karlapalem, ICRA 2020 workshop).
#[derive(Parser)]
#[command(version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario (built-in name or .toml file): writes DIR/run.csv, DIR/metrics.json and
    /// PNG plots, prints a one-line summary. Exits non-zero if the run stopped on a fault or ended before the route did.
    Run(commands::run::Args),
    /// List the built-in scenarios (`--keys`: every key a scenario file takes, with its default).
    Scenarios(commands::scenarios::Args),
    /// An FMU host process (`--isolate`): serves one FMU's calls on stdin/stdout.
    #[command(hide = true)]
    FmuHost(commands::fmu_host::Args),
    /// A sweep's worker process: one JSON case per stdin line, one JSON outcome per stdout line.
    #[command(hide = true)]
    SweepWorker(commands::sweep_worker::Args),
    /// Run a sweep (a base scenario and axes of overrides) in parallel: DIR/sweep.csv has one
    /// row per run (its overrides and every metric, the same bytes whatever --jobs), and
    /// DIR/timing.csv the wall times. A run that fails is a row with its error; Ctrl-C keeps
    /// the finished rows.
    Sweep(commands::sweep::Args),
    /// Write DIR/replay.html for a finished run (its run.csv and metrics.json).
    Replay(commands::replay::Args),
    /// Two finished runs side by side (e.g. a run against its -uncontrolled baseline): their
    /// payload tilt and piston lengths overlaid (DIR/compare_tilt.png, compare_pistons.png; A
    /// solid, B dashed) and their metrics in one table (printed and DIR/compare.md).
    Compare(commands::compare::Args),
    /// Accuracy against speed: a converged reference (physics step halved and iterations
    /// doubled until the differences shrink and the last pair is within 0.01 deg of payload tilt,
    /// 0.5 mm of piston length and 5 mm of position), then a grid of
    /// physics settings (step, iterations, over-relaxation, communication step), each compared
    /// with it; writes DIR/frontier.csv and DIR/frontier.png.
    Frontier(commands::frontier::Args),
    /// Measurement cases for bench/run (prints one JSON object).
    #[command(hide = true)]
    Bench(commands::bench::Args),
    /// Write the closed loop of a scenario as an SSP package (SystemStructure.ssd +
    /// TransportPlant.fmu + PayloadLeveler.fmu, + TeamMotion.fmu when it drives) to
    /// DIR/<scenario>.ssp.
    Ssp(commands::ssp::Args),
    /// Step the bare plant of a scenario open-loop (every piston pushed by one constant force,
    /// robots still) and write its outputs under the TransportPlant.fmu variable names: the
    /// reference the plant FMU is compared with.
    Plant(commands::plant::Args),
    /// Write PayloadLeveler.fmu, TransportPlant.fmu and TeamMotion.fmu (FMI 2.0 CS, linux64; with
    /// `--fmi-version 3`: FMI 3.0 CS, x86_64-linux) into DIR.
    Export(commands::export::Args),
    /// Simulate any FMI 2.0 or 3.0 Co-Simulation FMU on its own, as fmpy's simulate_fmu and
    /// fmusim do, or an SSP's system (its components' FMUs wired by its connections, initialised
    /// in the order of their declared dependencies): writes a CSV `time,<outputs...>` with a
    /// row at the start time (the initial state) and one per output interval; FMI 3 array
    /// outputs are written space-separated. Inputs from --input: continuous Float64/Float32
    /// inputs are interpolated linearly between rows, every other input (discrete or tunable
    /// Reals, integers, Booleans, enumerations, strings) holds the last row's value at or
    /// before t. Refused, by name: Model Exchange only FMUs, FMI 1.0, clocks, event mode,
    /// arrays of unknown size, setting an array.
    Simulate(commands::simulate::Args),
    /// Print an FMU's summary (like `fmpy info`); FILE is an .fmu or a modelDescription.xml.
    Info(commands::info::Args),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                e.exit();
            }
            // one prefix for every error, an argument's too (clap's own is `error: `)
            let text = e.render().to_string();
            eprint!(
                "levelsim: error: {}",
                text.strip_prefix("error: ").unwrap_or(&text)
            );
            return ExitCode::from(2);
        }
    };
    // an FMU that calls exit() mid-run must not end levelsim with success
    let guard = fmi2_import::ExitGuard::arm();
    let result = run(cli);
    drop(guard);
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("levelsim: error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<(), levelsim::Error> {
    match cli.command {
        Command::Run(a) => commands::run::exec(a),
        Command::Scenarios(a) => commands::scenarios::exec(a),
        Command::FmuHost(a) => commands::fmu_host::exec(a),
        Command::SweepWorker(a) => commands::sweep_worker::exec(a),
        Command::Sweep(a) => commands::sweep::exec(a),
        Command::Replay(a) => commands::replay::exec(a),
        Command::Compare(a) => commands::compare::exec(a),
        Command::Frontier(a) => commands::frontier::exec(a),
        Command::Bench(a) => commands::bench::exec(a),
        Command::Ssp(a) => commands::ssp::exec(a),
        Command::Plant(a) => commands::plant::exec(a),
        Command::Export(a) => commands::export::exec(a),
        Command::Simulate(a) => commands::simulate::exec(a),
        Command::Info(a) => commands::info::exec(a),
    }
}
