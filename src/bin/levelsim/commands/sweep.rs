//! Run a sweep (a base scenario and axes of overrides) in parallel: DIR/sweep.csv has one
//! row per run (its overrides and every metric, the same bytes whatever --jobs), and
//! DIR/timing.csv the wall times. A run that fails is a row with its error; Ctrl-C keeps
//! the finished rows.

use levelsim::Error;
use std::path::PathBuf;

/// `levelsim sweep`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The sweep file (TOML: `scenario`, `[set]`, `[axes]`, `[[cases]]`).
    pub file: PathBuf,
    /// Worker processes, each running one run at a time (default: one per core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Output folder.
    #[arg(long, default_value = "out/sweep")]
    pub out: PathBuf,
}

/// Run the command.
pub fn exec(args: Args) -> Result<(), Error> {
    let Args { file, jobs, out } = args;
    let _ = ctrlc::set_handler(|| {
        levelsim::interrupt_flag().store(true, std::sync::atomic::Ordering::Relaxed)
    });
    let jobs = jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, std::num::NonZero::get));
    let max = levelsim::sweep::max_jobs();
    if jobs == 0 {
        return Err(Error::Invalid(format!(
            "--jobs 0 must be in [1, {max}] (4 per core)"
        )));
    }
    let jobs = if jobs > max {
        eprintln!(
            "levelsim: warning: --jobs {jobs} capped at {max} (4 per core: more workers only queue for the cores)"
        );
        max
    } else {
        jobs
    };
    let exe = std::env::current_exe().map_err(|e| Error::io(&file, e))?;
    let runner = levelsim::sweep::Runner::cli(exe);
    let (done, total) = levelsim::sweep::sweep(&file, &runner, jobs, &out, true)?;
    super::print_out(&format!(
        "sweep: {done} of {total} runs on {jobs} worker process(es); wrote {}\n",
        out.join("sweep.csv").display()
    ));
    if done < total {
        return Err(Error::Invalid(format!(
            "interrupted (Ctrl-C): {} runs not done; sweep.csv has the finished rows",
            total - done
        )));
    }
    Ok(())
}
