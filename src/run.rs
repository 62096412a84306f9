//! `levelsim run`: step a scenario to its end, write `run.csv`, `metrics.json` and the plots
//! (the writers are in [`crate::output`]).

use crate::Error;
pub use crate::output::csv::{CsvWriter, csv_header, csv_row};
pub use crate::output::metrics::{Metrics, MetricsAccumulator, summary};
use crate::output::series::Series;
use crate::scenario::Scenario;
use crate::sim::{Options, Simulation};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Settings of one run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Show a progress bar (only drawn on a terminal).
    pub progress: bool,
    /// Write PNG plots.
    pub plots: bool,
    /// Block choices.
    pub sim: Options,
    /// Write a CSV row every this many seconds (a multiple of the step) instead of every
    /// step; the metrics are still computed on every step, and the last row is always written.
    pub output_interval: Option<f64>,
}

/// Run `scenario` to its end (or a fault); always writes complete, flushed files.
pub fn run(scenario: Scenario, opts: &RunOptions) -> Result<Metrics, Error> {
    std::fs::create_dir_all(&opts.out).map_err(|e| Error::io(&opts.out, e))?;
    let csv_path = opts.out.join("run.csv");
    let n = scenario.robots().len();
    let mut csv = CsvWriter::create(&csv_path, &csv_header(n))?;
    // rows every `every` communication steps (metrics still see every step)
    let every = match opts.output_interval {
        None => 1,
        Some(dt) => {
            let k = (dt / scenario.step).round();
            if !(1.0..=1e12).contains(&k) || (k * scenario.step - dt).abs() > 1e-9 * dt.max(1.0) {
                return Err(Error::Invalid(format!(
                    "--output-interval {dt} s must be a positive multiple of the step ({} s)",
                    scenario.step
                )));
            }
            k as u64
        }
    };
    let duration = scenario.duration;
    let name = scenario.name.clone();
    let wall = Instant::now();
    let mut sim = Simulation::new(scenario, &opts.sim)?;
    let bar = if opts.progress {
        let b = indicatif::ProgressBar::new((duration * 10.0).round() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{msg} [{bar:40}] {pos}/{len} (0.1 s) {elapsed}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b.set_message(name.clone());
        Some(b)
    } else {
        None
    };
    let sc = &sim.scenario;
    let mut acc = MetricsAccumulator::new(
        sc.step,
        (
            sc.controller.target_roll_deg,
            sc.controller.target_pitch_deg,
        ),
        sc.settle_tolerance_deg,
        sim.plant_outputs().payload_pos,
    );
    let mut series = Series::default();
    let mut fault = None;
    let stop_flag = crate::interrupt_flag();
    while sim.time() < duration - 1e-9 {
        // a block that fails mid-run (an FMU returning fmi2Error, fmi2Fatal or fmi2Discard,
        // or hanging) ends the run like a plant fault: the files are completed
        let f = match sim.step() {
            Ok(f) => f,
            Err(e) => {
                fault = Some(format!("t = {:.3} s: {e}", sim.time()));
                break;
            }
        };
        let row = sim.row();
        let last = f.is_some() || sim.time() >= duration - 1e-9;
        if sim.steps().is_multiple_of(every) || last {
            csv.row(&csv_row(&row))?;
        }
        acc.push(&row, sim.startup_done);
        series.push(&row);
        if let Some(b) = &bar {
            b.set_position((row.time * 10.0) as u64);
        }
        if let Some(f) = f {
            fault = Some(f);
            break;
        }
        if stop_flag.load(std::sync::atomic::Ordering::Relaxed) {
            fault = Some(format!("interrupted (Ctrl-C) at t = {:.3} s", row.time));
            break;
        }
    }
    csv.flush()?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let metrics = acc.finish(
        name,
        sim.startup_done,
        sim.time(),
        sim.plant_outputs().payload_pos,
        wall.elapsed().as_secs_f64(),
        fault,
    );
    let mpath = opts.out.join("metrics.json");
    let json = serde_json::to_string_pretty(&metrics).map_err(|e| Error::Invalid(e.to_string()))?;
    std::fs::write(&mpath, json + "\n").map_err(|e| Error::io(&mpath, e))?;
    if opts.plots {
        crate::output::plots::write_all(&opts.out, &series, n)?;
    }
    Ok(metrics)
}

/// Default output folder of a scenario.
pub fn default_out(name: &str) -> PathBuf {
    Path::new("out").join(name)
}
