//! Run a scenario (built-in name or .toml file): writes DIR/run.csv, DIR/metrics.json and
//! PNG plots, prints a one-line summary. Exits non-zero if the run stopped on a fault or ended before the route did.

use levelsim::Error;
use levelsim::scenario::{ControllerImpl, Exchange, MotionImpl, PlantImpl};
use std::path::PathBuf;

/// `levelsim run`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Built-in scenario name (see `levelsim scenarios`) or a scenario file.
    pub scenario: String,
    /// Output folder (default: out/<scenario>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Plant: the linked-in ODE world, or TransportPlant.fmu through the importer (default:
    /// the scenario's `plant`, else native).
    #[arg(long, value_enum)]
    pub plant: Option<PlantImpl>,
    /// Controller: PayloadLeveler.fmu per robot, or the same model as a Rust library
    /// (default: the scenario's `controller_impl`, else fmu).
    #[arg(long, value_enum)]
    pub controller: Option<ControllerImpl>,
    /// Order of exchange within a step (default: the scenario's `exchange`, else
    /// gauss-seidel).
    #[arg(long, value_enum)]
    pub exchange: Option<Exchange>,
    /// The team's motion: the model as a Rust library (default), or TeamMotion.fmu.
    #[arg(long, value_enum)]
    pub motion: Option<MotionImpl>,
    /// Physics preset (`[physics] fidelity`): reference | default | fast (default: the
    /// scenario's `physics.fidelity`, else `default`); a physics step or iteration count the scenario
    /// gives itself still wins.
    #[arg(long, value_parser = ["reference", "default", "fast"])]
    pub fidelity: Option<String>,
    /// Skip the PNG plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Folder to take the FMUs from and export them to: a PayloadLeveler.fmu found there is
    /// used as it is (e.g. another build); so are TransportPlant.fmu and TeamMotion.fmu
    /// (ours must carry this scenario's plant and route), else they are exported per scenario
    /// to DIR/<scenario>/. FMI 2.0 or FMI 3.0, by each FMU's fmiVersion. Default: a temporary
    /// folder.
    #[arg(long)]
    pub fmu_dir: Option<PathBuf>,
    /// Longest one fmi2DoStep of an FMU taken from --fmu-dir may take [s]; a hung FMU
    /// stops the run with its instance name (default 60).
    #[arg(long)]
    pub step_timeout: Option<f64>,
    /// Run every FMU instance (PayloadLeveler.fmu, TransportPlant.fmu, TeamMotion.fmu) in a
    /// host process of its own, also the ones levelsim exports itself (the default for an FMU
    /// found in --fmu-dir): an exit(), crash or hang inside the FMU stops the run with a named
    /// fault.
    #[arg(long, conflicts_with = "no_isolate")]
    pub isolate: bool,
    /// Run the FMUs found in --fmu-dir in levelsim's own process (faster; an exit() inside
    /// one still exits 1, a crash takes levelsim with it).
    #[arg(long)]
    pub no_isolate: bool,
    /// A TOML file with a `[limits]` table (terrain_cells, robots, physics_steps,
    /// output_rows): the bounds for this run. A scenario file cannot raise its own
    /// `[limits]` above the defaults; this file (or `--set limits.KEY=...`) can.
    #[arg(long, value_name = "FILE")]
    pub limits: Option<PathBuf>,
    /// Write a CSV row every S seconds (a multiple of the step) instead of every step
    /// (default: every step); the metrics still see every step.
    #[arg(long, value_name = "S")]
    pub output_interval: Option<f64>,
    /// The per-step table: `csv` (run.csv) or `arrow` (run.arrow, an Arrow IPC file that
    /// pandas.read_feather and polars.read_ipc read; same columns).
    #[arg(long, value_parser = ["csv", "arrow"], default_value = "csv")]
    pub format: String,
    /// Also write DIR/run.mcap for Foxglove: frame transforms (/tf), the scene with the
    /// terrain (/scene) and every run.csv column (/signals), at 20 Hz.
    #[arg(long)]
    pub mcap: bool,
    /// Also write DIR/replay.html: the run in 3D in the browser (one self-contained file,
    /// three.js inlined; works offline).
    #[arg(long)]
    pub replay: bool,
    /// Override a scenario key (dotted, as in the file), e.g. `--set controller.gain=0.4`
    /// or `--set duration=30`; repeatable. The value is TOML (a number, true/false, an
    /// array) or else a string; it goes through the same checks as the file (default: none,
    /// the scenario as written).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Run the command.
pub fn exec(args: Args) -> Result<(), Error> {
    let Args {
        scenario,
        out,
        plant,
        controller,
        exchange,
        motion,
        fidelity,
        no_plots,
        fmu_dir,
        step_timeout,
        isolate,
        no_isolate,
        limits,
        output_interval,
        format,
        mcap,
        replay,
        set,
    } = args;
    use levelsim::scenario::Scenario;
    let overrides = set
        .iter()
        .map(|kv| {
            kv.split_once('=')
                .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
                .ok_or_else(|| Error::Invalid(format!("--set {kv}: expected KEY=VALUE")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut overrides = overrides;
    if let Some(f) = fidelity {
        overrides.push(Scenario::fidelity_override(&f));
    }
    overrides.extend(levelsim::scenario::limits_file(limits.as_deref())?);
    let sc = Scenario::load_with(&scenario, &overrides)?;
    if let Some(w) = sc.check_raised_limits(&overrides)? {
        eprintln!("levelsim: warning: {}: {w}", sc.name);
    }
    if let Some(w) = sc.envelope_warning() {
        eprintln!("levelsim: warning: {}: {w}", sc.name);
    }
    let out = out.unwrap_or_else(|| levelsim::run::default_out(&sc.name));
    let _ = ctrlc::set_handler(|| {
        levelsim::interrupt_flag().store(true, std::sync::atomic::Ordering::Relaxed)
    });
    let opts = levelsim::run::RunOptions {
        out: out.clone(),
        progress: true,
        plots: !no_plots,
        output_interval,
        mcap,
        replay,
        format: if format == "arrow" {
            levelsim::run::Format::Arrow
        } else {
            levelsim::run::Format::Csv
        },
        sim: levelsim::sim::Options {
            fmu_dir,
            plant,
            controller,
            exchange,
            motion,
            step_timeout,
            isolate: (isolate || no_isolate).then_some(isolate),
            external_controller: false,
        },
    };
    let m = levelsim::run::run(sc, &opts)?;
    super::print_out(&format!(
        "{}\nwrote {}\n",
        levelsim::run::summary(&m),
        out.display()
    ));
    match (&m.fault, m.route_completed) {
        (Some(f), _) => Err(Error::Invalid(format!("run stopped: {f}"))),
        (None, _) if m.startup_s.is_none() => Err(Error::Invalid(format!(
            "startup_not_done: the run ended at {:.1} s before start-up did (the metrics after start-up are empty; raise `duration`)",
            m.sim_s
        ))),
        (None, Some(false)) => Err(Error::Invalid(format!(
            "route_not_completed: the run ended at {:.1} s before the team reached the end of its route (raise `duration`)",
            m.sim_s
        ))),
        _ => Ok(()),
    }
}
