//! `metrics.json` ([`Metrics`], keys in the README) and the accumulator that computes them
//! on every step, and the one-line summary.

use crate::sim::Row;
use serde::Serialize;

/// The numbers of one run (`metrics.json`). Tilt = sqrt(roll^2 + pitch^2) of the true payload
/// orientation relative to the desired one, from the end of start-up on.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct Metrics {
    /// Scenario name.
    pub scenario: String,
    /// RMS payload tilt after start-up [deg]; null if start-up did not end within the run.
    pub tilt_rms_deg: Option<f64>,
    /// Max payload tilt after start-up [deg]; null if start-up did not end within the run.
    pub tilt_max_deg: Option<f64>,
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

/// Accumulates the metrics over a run, one row at a time (every communication step).
#[derive(Debug, Clone)]
pub struct MetricsAccumulator {
    h: f64,
    target_deg: (f64, f64),
    settle_tol: f64,
    sum2: f64,
    count: u64,
    max_tilt: f64,
    saturated_s: f64,
    last_violation: Option<f64>,
    start_pos: [f64; 3],
}

impl MetricsAccumulator {
    /// For a run with communication step `h` [s], desired roll and pitch [deg], settling
    /// tolerance [deg], starting with the payload at `start_pos` [m].
    pub fn new(h: f64, target_deg: (f64, f64), settle_tol: f64, start_pos: [f64; 3]) -> Self {
        Self {
            h,
            target_deg,
            settle_tol,
            sum2: 0.0,
            count: 0,
            max_tilt: 0.0,
            saturated_s: 0.0,
            last_violation: None,
            start_pos,
        }
    }

    /// Add the row after a step; `startup_done` is the end of start-up, if reached.
    pub fn push(&mut self, row: &Row<'_>, startup_done: Option<f64>) {
        if row.ctrl.iter().any(|c| c.saturated) {
            self.saturated_s += self.h;
        }
        let (tr, tp) = self.target_deg;
        let tilt = (row.plant.payload_rpy.0.to_degrees() - tr)
            .hypot(row.plant.payload_rpy.1.to_degrees() - tp);
        if let Some(ts) = startup_done
            && row.time > ts
        {
            self.sum2 += tilt * tilt;
            self.count += 1;
            self.max_tilt = self.max_tilt.max(tilt);
            if tilt > self.settle_tol {
                self.last_violation = Some(row.time);
            }
        }
    }

    /// The metrics of the run that ended at `sim_s` with the payload at `end_pos`.
    pub fn finish(
        &self,
        scenario: String,
        startup_done: Option<f64>,
        sim_s: f64,
        end_pos: [f64; 3],
        wall_s: f64,
        fault: Option<String>,
    ) -> Metrics {
        let settling_s = match (startup_done, self.last_violation) {
            (None, _) => None,
            (Some(_), None) => Some(0.0),
            (Some(ts), Some(tv)) if tv < sim_s - 1e-9 => Some(tv - ts),
            _ => None,
        };
        let start = self.start_pos;
        Metrics {
            scenario,
            tilt_rms_deg: (self.count > 0).then(|| (self.sum2 / self.count as f64).sqrt()),
            tilt_max_deg: (self.count > 0).then_some(self.max_tilt),
            saturated_s: self.saturated_s,
            settling_s,
            startup_s: startup_done,
            sim_s,
            wall_s,
            real_time_factor: sim_s / wall_s.max(1e-9),
            steps: (sim_s / self.h).round() as u64,
            settle_tolerance_deg: self.settle_tol,
            distance_m: (end_pos[0] - start[0]).hypot(end_pos[1] - start[1]),
            fault,
        }
    }
}

/// The one-line summary.
pub fn summary(m: &Metrics) -> String {
    let settle = m.settling_s.map_or("never".into(), |s| format!("{s:.2} s"));
    let tilt = match (m.tilt_rms_deg, m.tilt_max_deg) {
        (Some(r), Some(x)) => {
            format!("payload tilt after start-up: rms {r:.3} deg, max {x:.3} deg")
        }
        _ => format!(
            "start-up not finished within the run ({:.2} s): no tilt after start-up to report",
            m.sim_s
        ),
    };
    let mut s = format!(
        "{}: {tilt}; saturated {:.2} s; settling {settle}; start-up {}; {:.1} s simulated in {:.1} s ({:.1}x real time)",
        m.scenario,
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
