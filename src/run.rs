//! `levelsim run`: step a scenario to its end, write `run.csv`, `metrics.json` and the plots.

use crate::Error;
use crate::scenario::Scenario;
use crate::sim::{Options, Row, Simulation};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The numbers of one run (`metrics.json`). Tilt = sqrt(roll^2 + pitch^2) of the true payload
/// orientation relative to the desired one, from the end of start-up on.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Metrics {
    /// Scenario name.
    pub scenario: String,
    /// RMS payload tilt after start-up [deg].
    pub tilt_rms_deg: f64,
    /// Max payload tilt after start-up [deg].
    pub tilt_max_deg: f64,
    /// Time with at least one piston target clamped [s].
    pub saturated_s: f64,
    /// Time from the end of start-up until the tilt stays below the tolerance [s]; null if it
    /// never does.
    pub settling_s: Option<f64>,
    /// Time at which every controller had finished start-up [s]; null if never.
    pub startup_s: Option<f64>,
    /// Simulated time [s].
    pub sim_s: f64,
    /// Wall time [s] (not part of the determinism guarantee).
    pub wall_s: f64,
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
    /// Communication steps.
    pub steps: u64,
    /// Tilt tolerance used for settling [deg].
    pub settle_tolerance_deg: f64,
    /// Distance the payload travelled [m].
    pub distance_m: f64,
    /// Why the run stopped early, if it did.
    pub fault: Option<String>,
}

/// CSV header for `n` robots.
pub fn csv_header(n: usize) -> String {
    let mut h = vec![
        "time".to_string(),
        "payload_roll_deg".into(),
        "payload_pitch_deg".into(),
    ];
    for i in 1..=n {
        for k in [
            "length",
            "target",
            "force",
            "roll_deg",
            "pitch_deg",
            "x",
            "y",
            "yaw_deg",
        ] {
            h.push(format!("r{i}_{k}"));
        }
    }
    h.push("imu_roll_deg".into());
    h.push("imu_pitch_deg".into());
    h.push("payload_x".into());
    h.push("payload_y".into());
    h.push("payload_z".into());
    for i in 1..=n {
        h.push(format!("r{i}_saturated"));
    }
    h.join(",")
}

/// One CSV line (shortest round-trip formatting: same numbers, same bytes).
pub fn csv_row(r: &Row<'_>) -> String {
    use std::fmt::Write as _;
    let d = f64::to_degrees;
    let mut s = String::with_capacity(512);
    let _ = write!(
        s,
        "{},{},{}",
        r.time,
        d(r.plant.payload_rpy.0),
        d(r.plant.payload_rpy.1)
    );
    for (rb, c) in r.plant.robots.iter().zip(r.ctrl) {
        let _ = write!(
            s,
            ",{},{},{},{},{},{},{},{}",
            rb.piston_length,
            c.target,
            c.force,
            d(rb.roll),
            d(rb.pitch),
            rb.x,
            rb.y,
            d(rb.yaw)
        );
    }
    let p = &r.plant;
    let _ = write!(
        s,
        ",{},{},{},{},{}",
        d(p.imu.0),
        d(p.imu.1),
        p.payload_pos[0],
        p.payload_pos[1],
        p.payload_pos[2]
    );
    for c in r.ctrl {
        let _ = write!(s, ",{}", c.saturated as u8);
    }
    s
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
}

/// Run `scenario` to its end (or a fault); always writes complete, flushed files.
pub fn run(scenario: Scenario, opts: &RunOptions) -> Result<Metrics, Error> {
    std::fs::create_dir_all(&opts.out).map_err(|e| Error::io(&opts.out, e))?;
    let csv_path = opts.out.join("run.csv");
    let file = std::fs::File::create(&csv_path).map_err(|e| Error::io(&csv_path, e))?;
    let mut csv = std::io::BufWriter::with_capacity(1 << 20, file);
    let n = scenario.robots.len();
    writeln!(csv, "{}", csv_header(n)).map_err(|e| Error::io(&csv_path, e))?;
    let duration = scenario.duration;
    let settle_tol = scenario.settle_tolerance_deg;
    let (tr, tp) = (
        scenario.controller.target_roll_deg,
        scenario.controller.target_pitch_deg,
    );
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
    let mut series = Series::default();
    let (mut sum2, mut count, mut max_tilt) = (0.0f64, 0u64, 0.0f64);
    let mut saturated_s = 0.0;
    let mut last_violation: Option<f64> = None;
    let mut fault = None;
    let start_pos = sim.plant_outputs().payload_pos;
    let h = sim.scenario.step;
    let stop_flag = crate::interrupt_flag();
    while sim.time() < duration - 1e-9 {
        let f = sim.step()?;
        let row = sim.row();
        writeln!(csv, "{}", csv_row(&row)).map_err(|e| Error::io(&csv_path, e))?;
        if row.ctrl.iter().any(|c| c.saturated) {
            saturated_s += h;
        }
        let tilt = (row.plant.payload_rpy.0.to_degrees() - tr)
            .hypot(row.plant.payload_rpy.1.to_degrees() - tp);
        if let Some(ts) = sim.startup_done
            && row.time > ts
        {
            sum2 += tilt * tilt;
            count += 1;
            max_tilt = max_tilt.max(tilt);
            if tilt > settle_tol {
                last_violation = Some(row.time);
            }
        }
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
    csv.flush().map_err(|e| Error::io(&csv_path, e))?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let wall_s = wall.elapsed().as_secs_f64();
    let end = sim.plant_outputs().payload_pos;
    let settling_s = match (sim.startup_done, last_violation) {
        (None, _) => None,
        (Some(_), None) => Some(0.0),
        (Some(ts), Some(tv)) if tv < sim.time() - 1e-9 => Some(tv - ts),
        _ => None,
    };
    let metrics = Metrics {
        scenario: name,
        tilt_rms_deg: if count > 0 {
            (sum2 / count as f64).sqrt()
        } else {
            f64::NAN
        },
        tilt_max_deg: if count > 0 { max_tilt } else { f64::NAN },
        saturated_s,
        settling_s,
        startup_s: sim.startup_done,
        sim_s: sim.time(),
        wall_s,
        real_time_factor: sim.time() / wall_s.max(1e-9),
        steps: (sim.time() / h).round() as u64,
        settle_tolerance_deg: settle_tol,
        distance_m: (end[0] - start_pos[0]).hypot(end[1] - start_pos[1]),
        fault,
    };
    let mpath = opts.out.join("metrics.json");
    let json = serde_json::to_string_pretty(&metrics).map_err(|e| Error::Invalid(e.to_string()))?;
    std::fs::write(&mpath, json + "\n").map_err(|e| Error::io(&mpath, e))?;
    if opts.plots {
        crate::plots::write_all(&opts.out, &series, n)?;
    }
    Ok(metrics)
}

/// The one-line summary.
pub fn summary(m: &Metrics) -> String {
    let settle = m.settling_s.map_or("never".into(), |s| format!("{s:.2} s"));
    let mut s = format!(
        "{}: payload tilt after start-up: rms {:.3} deg, max {:.3} deg; saturated {:.2} s; settling {settle}; start-up {}; {:.1} s simulated in {:.1} s ({:.1}x real time)",
        m.scenario,
        m.tilt_rms_deg,
        m.tilt_max_deg,
        m.saturated_s,
        m.startup_s.map_or("never".into(), |s| format!("{s:.2} s")),
        m.sim_s,
        m.wall_s,
        m.real_time_factor
    );
    if let Some(f) = &m.fault {
        s.push_str(&format!("; STOPPED: {f}"));
    }
    s
}

/// Down-sampled signals for the plots (every 10 ms).
#[derive(Debug, Default)]
pub struct Series {
    /// Time [s].
    pub t: Vec<f64>,
    /// Payload roll, pitch [deg].
    pub payload: Vec<(f64, f64)>,
    /// Piston lengths [m] per robot.
    pub lengths: Vec<Vec<f64>>,
    /// Robot roll, pitch [deg].
    pub robot_tilt: Vec<Vec<(f64, f64)>>,
    /// Robot x, y [m].
    pub xy: Vec<Vec<(f64, f64)>>,
}

impl Series {
    fn push(&mut self, r: &Row<'_>) {
        let k = (r.time * 1000.0).round() as u64;
        if !k.is_multiple_of(10) {
            return;
        }
        if self.lengths.is_empty() {
            let n = r.plant.robots.len();
            self.lengths = vec![Vec::new(); n];
            self.robot_tilt = vec![Vec::new(); n];
            self.xy = vec![Vec::new(); n];
        }
        self.t.push(r.time);
        self.payload.push((
            r.plant.payload_rpy.0.to_degrees(),
            r.plant.payload_rpy.1.to_degrees(),
        ));
        for (i, rb) in r.plant.robots.iter().enumerate() {
            self.lengths[i].push(rb.piston_length);
            self.robot_tilt[i].push((rb.roll.to_degrees(), rb.pitch.to_degrees()));
            self.xy[i].push((rb.x, rb.y));
        }
    }
}

/// Default output folder of a scenario.
pub fn default_out(name: &str) -> PathBuf {
    Path::new("out").join(name)
}
