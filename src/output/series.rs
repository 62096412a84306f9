//! Down-sampled signals kept in memory for the plots.

use crate::sim::Row;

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
    /// Add a row (kept every 10 ms).
    pub fn push(&mut self, r: &Row<'_>) {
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
