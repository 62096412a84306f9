//! `levelsim run`: step a scenario to its end, write `run.csv`, `metrics.json` and the plots
//! (the writers are in [`crate::output`]).

use crate::Error;
use crate::output::Staged;
pub use crate::output::csv::{CsvWriter, csv_header, csv_row};
pub use crate::output::metrics::{Metrics, MetricsAccumulator, summary};
use crate::output::series::Series;
use crate::scenario::Scenario;
use crate::sim::{Options, Simulation};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// The format of the per-step table.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Format {
    /// `run.csv` (shortest round-trip numbers: the same run gives the same bytes).
    #[default]
    Csv,
    /// `run.arrow`: an Arrow IPC file (Feather v2), the same columns as Float64.
    Arrow,
}

/// Where the rows go: one of the formats behind one interface.
enum Sink {
    Csv(CsvWriter, Vec<f64>),
    Arrow(Box<crate::output::arrow::ArrowWriter>, Vec<f64>),
}

impl Sink {
    fn row(&mut self, row: &crate::sim::Row<'_>) -> Result<(), Error> {
        match self {
            Sink::Csv(w, buf) => {
                crate::output::csv::row_values(row, buf);
                w.values(buf)
            }
            Sink::Arrow(w, buf) => {
                crate::output::csv::row_values(row, buf);
                w.row(buf)
            }
        }
    }
    fn finish(&mut self) -> Result<(), Error> {
        match self {
            Sink::Csv(w, _) => w.flush(),
            Sink::Arrow(w, _) => w.finish().map(|_| ()),
        }
    }
}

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
    /// The table's format (`run.csv` or `run.arrow`).
    pub format: Format,
    /// Also write `run.mcap` (Foxglove schemas, see [`crate::output::mcap`]).
    pub mcap: bool,
    /// Also write `replay.html` (see [`crate::output::replay`]).
    pub replay: bool,
}

/// Run `scenario` to its end (or a fault); always writes complete, flushed files.
///
/// Nothing is written before the options are checked and the simulation is built; `run.csv`
/// (or `run.arrow`), `run.mcap`, `replay.html` and `metrics.json` are written under temporary
/// names ([`Staged`]) and renamed into place at the end, `metrics.json` last. A write that
/// fails mid-run (a full disk) still puts the table's complete rows under its name.
pub fn run(mut scenario: Scenario, opts: &RunOptions) -> Result<Metrics, Error> {
    // every path made absolute before any FMU is loaded: an FMU that calls chdir() must not
    // move where the run's files go (run.csv and metrics.json landed in its new folder)
    let abs = |p: &Path| {
        // (a file's parent folder is "" for a bare file name: the working directory)
        let p = if p.as_os_str().is_empty() {
            Path::new(".")
        } else {
            p
        };
        std::path::absolute(p).map_err(|e| Error::io(p, e))
    };
    let mut opts = opts.clone();
    opts.out = abs(&opts.out)?;
    if let Some(d) = &opts.sim.fmu_dir {
        opts.sim.fmu_dir = Some(abs(d)?);
    }
    if let Some(d) = &scenario.base_dir {
        scenario.base_dir = Some(abs(d)?);
    }
    let opts = &opts;
    let every = row_stride(opts.output_interval, scenario.step)?;
    let n = scenario.robots().len();
    let columns = crate::output::csv::columns(n);
    let mut replay = if opts.replay {
        // three.js must be there before the run, not found missing after it
        crate::output::replay::viewer_dir()?;
        Some((crate::output::replay::Frames::new(&columns, n)?, Vec::new()))
    } else {
        None
    };
    let duration = scenario.duration;
    let name = scenario.name.clone();
    let wall = Instant::now();
    let mut sim = Simulation::new(scenario, &opts.sim)?;
    for w in sim.warnings() {
        eprintln!("levelsim: warning: {name}: {w}");
    }
    // the first file touched
    std::fs::create_dir_all(&opts.out).map_err(|e| Error::io(&opts.out, e))?;
    let (mut table, mut sink) = match opts.format {
        Format::Csv => {
            let st = Staged::new(&opts.out.join("run.csv"));
            let w = CsvWriter::create_as(st.tmp(), st.path(), &csv_header(n))?;
            (st, Sink::Csv(w, Vec::new()))
        }
        Format::Arrow => {
            let st = Staged::new(&opts.out.join("run.arrow"));
            let w = crate::output::arrow::ArrowWriter::create(st.tmp(), &columns)?;
            (st, Sink::Arrow(Box::new(w), Vec::new()))
        }
    };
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
    let mut acc = accumulator(&sim);
    let mut series = Series::default();
    let mut mcap_file = Staged::new(&opts.out.join("run.mcap"));
    let mut mcap = if opts.mcap {
        let sc = &sim.scenario;
        let ground = sc.plant.terrain.ground(sc.base_dir.as_deref()).ok();
        Some(crate::output::mcap::McapWriter::create(
            mcap_file.tmp(),
            sc,
            ground,
            columns.clone(),
        )?)
    } else {
        None
    };
    let stop = crate::interrupt_flag();
    let driven = drive(&mut sim, duration, &mut acc, stop, |row, last, steps| {
        if steps.is_multiple_of(every) || last {
            sink.row(row)?;
        }
        if let Some((frames, buf)) = &mut replay {
            crate::output::csv::row_values(row, buf);
            frames.push(buf, last);
        }
        if let Some(m) = &mut mcap {
            m.row(row, last)?;
        }
        series.push(row);
        if let Some(b) = &bar {
            b.set_position((row.time * 10.0) as u64);
        }
        Ok(())
    })
    .and_then(|f| sink.finish().map(|()| f));
    let fault = match driven {
        Ok(f) => f,
        Err(e) => {
            // the table keeps its complete rows (the error says how far they go)
            let _ = table.commit();
            return Err(e);
        }
    };
    table.commit()?;
    if let Some(m) = &mut mcap {
        m.finish()?;
        mcap_file.commit()?;
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let metrics = finish(&acc, name, &sim, wall, fault);
    if let Some((frames, _)) = &replay {
        let sc = &sim.scenario;
        let ground = sc.plant.terrain.ground(sc.base_dir.as_deref()).ok();
        let mut html = Staged::new(&opts.out.join("replay.html"));
        crate::output::replay::write_html(
            html.tmp(),
            sc,
            ground.as_ref(),
            frames,
            metrics.fault.as_deref(),
            crate::output::plots::Marks {
                startup_s: sim.startup_done,
            },
        )?;
        html.commit()?;
    }
    let mut mfile = Staged::new(&opts.out.join("metrics.json"));
    let json = serde_json::to_string_pretty(&metrics).map_err(|e| Error::Invalid(e.to_string()))?;
    std::fs::write(mfile.tmp(), json + "\n").map_err(|e| Error::io(mfile.path(), e))?;
    mfile.commit()?;
    if opts.plots {
        let sc = &sim.scenario;
        let ground = sc.plant.terrain.ground(sc.base_dir.as_deref()).ok();
        let marks = crate::output::plots::Marks {
            startup_s: sim.startup_done,
        };
        let extras = crate::output::plots::PathExtras {
            route: sc.route_points(),
            payload_size: (sc.plant.payload.size[0], sc.plant.payload.size[1]),
        };
        crate::output::plots::write_all(&opts.out, &series, n, ground.as_ref(), marks, &extras)?;
    }
    Ok(metrics)
}

/// The metrics accumulator for `sim`'s scenario.
/// The metrics accumulator of `sim`'s scenario (push every step's row; [`metrics_of`] at
/// the end), as `levelsim run` uses it.
pub fn accumulator(sim: &Simulation) -> MetricsAccumulator {
    let sc = &sim.scenario;
    MetricsAccumulator::new(
        sc.step,
        (
            sc.controller.target_roll_deg,
            sc.controller.target_pitch_deg,
        ),
        sc.settle_tolerance_deg,
        sim.plant_outputs().payload_pos,
        sc.path.drives(),
    )
    .with_shares(sc.load_shares().unwrap_or_default())
}

/// Rows every this many communication steps for `--output-interval` `interval` [s] (metrics
/// still see every step): `interval` must be a positive multiple of `step`.
fn row_stride(interval: Option<f64>, step: f64) -> Result<u64, Error> {
    match interval {
        None => Ok(1),
        Some(dt) => {
            let k = (dt / step).round();
            if !(1.0..=1e12).contains(&k) || (k * step - dt).abs() > 1e-9 * dt.max(1.0) {
                return Err(Error::Invalid(format!(
                    "--output-interval {dt} s must be a positive multiple of the step ({step} s)"
                )));
            }
            Ok(k as u64)
        }
    }
}

/// Step `sim` to `duration`, feeding every step to `acc` and to `on_row(row, last, steps)`;
/// returns why the run stopped early, if it did. A block that fails mid-run (an FMU returning
/// fmi2Error, fmi2Fatal or fmi2Discard, or hanging) ends the run like a plant fault; so does
/// `stop` turning true (Ctrl-C: the CLI's handler sets [`crate::interrupt_flag`]).
fn drive(
    sim: &mut Simulation,
    duration: f64,
    acc: &mut MetricsAccumulator,
    stop_flag: &AtomicBool,
    mut on_row: impl FnMut(&crate::sim::Row<'_>, bool, u64) -> Result<(), Error>,
) -> Result<Option<String>, Error> {
    let startup_bound = sim.scenario.startup_bound();
    // `end_after_goal`: the time the run ends once the team has reached its goal
    let mut end_at = f64::INFINITY;
    while sim.time() < duration - 1e-9 && sim.time() < end_at - 1e-9 {
        let f = match sim.step() {
            Ok(f) => f,
            Err(e) => return Ok(Some(format!("t = {:.3} s: {e}", sim.time()))),
        };
        if let Some(after) = sim.scenario.end_after_goal
            && end_at.is_infinite()
            && sim.motion_outputs().done
        {
            end_at = sim.time() + after;
        }
        let row = sim.row();
        let last = f.is_some() || sim.time() >= duration - 1e-9 || sim.time() >= end_at - 1e-9;
        on_row(&row, last, sim.steps())?;
        acc.push(&row, sim.startup_done);
        if f.is_some() {
            return Ok(f);
        }
        if sim.startup_done.is_none() && sim.time() > startup_bound {
            return Ok(Some(sim.scenario.startup_failure(sim.time())));
        }
        if stop_flag.load(Ordering::Relaxed) {
            return Ok(Some(format!(
                "interrupted (Ctrl-C) at t = {:.3} s",
                row.time
            )));
        }
    }
    Ok(None)
}

/// Run `scenario` to its end (or a fault) and return its metrics, writing no files (for
/// sweeps). The same numbers as [`run`]; Ctrl-C ([`crate::interrupt_flag`]) stops it.
pub fn metrics_only(scenario: Scenario, sim_opts: &Options) -> Result<Metrics, Error> {
    metrics_until(scenario, sim_opts, crate::interrupt_flag())
}

/// [`metrics_only`], stopped (fault `interrupted ...`) when `stop` turns true.
pub fn metrics_until(
    scenario: Scenario,
    sim_opts: &Options,
    stop: &AtomicBool,
) -> Result<Metrics, Error> {
    execute(scenario, sim_opts, stop, |_, _, _| Ok(()))
}

/// Build `scenario`'s simulation, [`drive`] it to its end with `on_row` and return its metrics
/// (what [`metrics_until`] and [`run_to_table`] share; [`run`] also needs the simulation for
/// its writers).
fn execute(
    scenario: Scenario,
    sim_opts: &Options,
    stop: &AtomicBool,
    on_row: impl FnMut(&crate::sim::Row<'_>, bool, u64) -> Result<(), Error>,
) -> Result<Metrics, Error> {
    let duration = scenario.duration;
    let name = scenario.name.clone();
    let wall = Instant::now();
    let mut sim = Simulation::new(scenario, sim_opts)?;
    let mut acc = accumulator(&sim);
    let fault = drive(&mut sim, duration, &mut acc, stop, on_row)?;
    Ok(finish(&acc, name, &sim, wall, fault))
}

/// run.csv's table in memory: the column names and the values, row after row.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// The run.csv columns ([`crate::output::csv::columns`]).
    pub columns: Vec<String>,
    /// `rows x columns.len()` values, row-major: exactly the numbers run.csv holds.
    pub values: Vec<f64>,
}

/// Run `scenario` like [`run`], keeping the rows in memory instead of writing files (the Python
/// binding's `levelsim.run`): the same rows as run.csv (every `output_interval` seconds and the
/// last, or every step) and the same metrics. `stop` turning true ends it `interrupted`.
pub fn run_to_table(
    scenario: Scenario,
    sim_opts: &Options,
    output_interval: Option<f64>,
    stop: &AtomicBool,
) -> Result<(Metrics, Table), Error> {
    let every = row_stride(output_interval, scenario.step)?;
    let n = scenario.robots().len();
    let columns = crate::output::csv::columns(n);
    let rows_hint = (scenario.duration / scenario.step / every as f64).ceil();
    let mut values = Vec::with_capacity((rows_hint.clamp(0.0, 1e7) as usize + 1) * columns.len());
    let mut buf = Vec::new();
    let metrics = execute(scenario, sim_opts, stop, |row, last, steps| {
        if steps.is_multiple_of(every) || last {
            crate::output::csv::row_values(row, &mut buf);
            values.extend_from_slice(&buf);
        }
        Ok(())
    })?;
    Ok((metrics, Table { columns, values }))
}

/// The metrics of a finished `sim` (its accumulator `acc`, started at `wall`).
pub fn metrics_of(
    acc: &MetricsAccumulator,
    sim: &Simulation,
    wall: Instant,
    fault: Option<String>,
) -> Metrics {
    finish(acc, sim.scenario.name.clone(), sim, wall, fault)
}

/// The metrics of a finished `sim`.
fn finish(
    acc: &MetricsAccumulator,
    name: String,
    sim: &Simulation,
    wall: Instant,
    fault: Option<String>,
) -> Metrics {
    let mut m = acc.finish(
        name,
        sim.startup_done,
        sim.time(),
        sim.plant_outputs().payload_pos,
        wall.elapsed().as_secs_f64(),
        fault,
    );
    m.controller = sim.controller().to_string();
    m.plant = sim.plant_description();
    m.motion = sim.motion_description();
    m.ground = sim
        .scenario
        .plant
        .terrain
        .describe(sim.scenario.base_dir.as_deref(), &sim.scenario.plant.limits);
    m.robot = sim.scenario.robot_model();
    if let Some((rise, robot, x, y)) = sim.scenario.route_max_rise() {
        m.route_max_rise_m = Some(rise);
        // (no rise at all, flat or falling ground: no place to name)
        m.route_max_rise_at =
            (robot > 0).then(|| format!("robot {robot} at x = {x:.2}, y = {y:.2} m"));
    }
    m.notes = sim.scenario.notes.clone();
    m.scenario_source = sim.scenario.source.clone();
    m.overrides = sim
        .scenario
        .overrides
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect();
    m
}

/// Default output folder of a scenario.
pub fn default_out(name: &str) -> PathBuf {
    Path::new("out").join(name)
}
