//! `levelsim simulate`: any FMI 2.0 or 3.0 Co-Simulation FMU on its own, as fmpy's
//! simulate_fmu and fmusim run one, or an SSP's system through the master (the loop, the input
//! rules and the CSV are the library's `levelsim::simulate`).

use levelsim::Error;
use levelsim::simulate::{Options, run_file};
use std::path::PathBuf;

/// The flags of `levelsim simulate`.
// (the field docs are clap's --help text, printed as written: `[s]` stays unescaped there)
#[allow(rustdoc::broken_intra_doc_links)]
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// The .fmu (FMI 2.0 or 3.0 Co-Simulation) or .ssp (a system of such FMUs).
    pub file: PathBuf,
    /// Input CSV: first column the time [s], then one column per input (or tunable
    /// parameter) by name; a repeated time is a step change (default: none, the inputs keep
    /// their start values).
    #[arg(long)]
    pub input: Option<PathBuf>,
    /// Set a variable before initialisation, parsed by its type (Booleans true/false/1/0);
    /// repeatable; in an SSP, COMPONENT.NAME=VALUE (after the SSP's parameter bindings). An
    /// unknown name, a constant or a calculated variable is refused (default: none, the
    /// model's own start values).
    #[arg(long = "start-value", value_name = "NAME=VALUE")]
    pub start_value: Vec<String>,
    /// Stop time [s] (default: the DefaultExperiment's stopTime, else start + 1 s).
    #[arg(long, value_name = "T")]
    pub stop_time: Option<f64>,
    /// Communication step [s] (default: the DefaultExperiment's stepSize, else fmpy's
    /// automatic interval: 500 to 1000 steps).
    #[arg(long, value_name = "S")]
    pub step: Option<f64>,
    /// Output interval [s], a multiple of the step (default: the step).
    #[arg(long, value_name = "S")]
    pub output_interval: Option<f64>,
    /// Output CSV (default: FILE's stem + `_out.csv`, beside it).
    #[arg(long)]
    pub output: Option<PathBuf>,
    /// An SSP's exchange order: jacobi (default: every component steps on the outputs at t,
    /// as fmpy's simulate_ssp and libcosim do) or gauss-seidel (the components in the order of
    /// the SSD's Elements, each on the newest outputs).
    #[arg(long, value_enum, value_name = "ORDER", hide_possible_values = true)]
    pub exchange: Option<levelsim::scenario::Exchange>,
    /// Load the FMUs into levelsim's own process (faster; a crash inside one takes levelsim
    /// with it, a hang is not caught). Default: each FMU, each SSP component, in a host
    /// process of its own: its exit(), crash or hang is a named fault, exit 1, the rows so far
    /// kept.
    #[arg(long)]
    pub no_isolate: bool,
    /// Longest one call into an isolated FMU may take [s] (default 60).
    #[arg(long, value_name = "S")]
    pub step_timeout: Option<f64>,
}

/// Run the command.
pub fn exec(a: Args) -> Result<(), Error> {
    // Ctrl-C ends the run between steps: the rows so far kept, the unpack folders and the
    // FMU hosts (in process groups of their own, which the terminal's signal does not reach)
    // ended as after any fault
    // ended as after any fault; a second Ctrl-C (an FMU hung in process, or a host within its
    // --step-timeout) exits at once with 130
    let _ = ctrlc::set_handler(|| {
        if levelsim::interrupt_flag().swap(true, std::sync::atomic::Ordering::Relaxed) {
            std::process::exit(130);
        }
    });
    let opts = Options {
        input: a.input,
        start_values: a.start_value,
        stop_time: a.stop_time,
        step: a.step,
        output_interval: a.output_interval,
        exchange: a.exchange,
        no_isolate: a.no_isolate,
        step_timeout: a.step_timeout,
    };
    super::print_out(&format!(
        "{}\n",
        run_file(&a.file, &opts, a.output.as_deref())?
    ));
    Ok(())
}
