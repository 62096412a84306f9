//! Simulate any FMI 2.0 or 3.0 Co-Simulation FMU on its own, as fmpy's simulate_fmu and
//! fmusim do (the loop, the input rules and the CSV are the library's `levelsim::simulate`).

use levelsim::Error;
pub use levelsim::simulate::Args;

/// Run the command.
pub fn exec(args: Args) -> Result<(), Error> {
    super::print_out(&format!("{}\n", levelsim::simulate::run_args(&args)?));
    Ok(())
}
