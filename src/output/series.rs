//! Down-sampled signals kept in memory for the plots.

use crate::sim::Row;

/// Most points kept: past it, every other point is dropped and the spacing doubles, so the
/// memory of a run of any length is bounded (about 2.5 MB for 3 robots).
pub const MAX_POINTS: usize = 20_000;

/// Down-sampled signals for the plots (every 10 ms, coarser for long runs).
#[derive(Debug, Default)]
pub struct Series {
    /// Spacing of the kept points in units of 10 ms (1, 2, 4, ...; 0 = not started).
    every: u64,
    /// Time \[s\].
    pub t: Vec<f64>,
    /// Payload roll, pitch \[deg\].
    pub payload: Vec<(f64, f64)>,
    /// Piston lengths \[m\] per robot.
    pub lengths: Vec<Vec<f64>>,
    /// Robot roll, pitch \[deg\].
    pub robot_tilt: Vec<Vec<(f64, f64)>>,
    /// Robot x, y \[m\].
    pub xy: Vec<Vec<(f64, f64)>>,
    /// The payload centre x, y \[m\] and yaw \[rad\].
    pub payload_pose: Vec<(f64, f64, f64)>,
    /// Per robot: its target was clamped at some step since the previous kept point.
    pub saturated: Vec<Vec<bool>>,
    /// Saturation seen since the last kept point, per robot.
    pending: Vec<bool>,
}

impl Series {
    /// Add a row (kept on the current spacing).
    pub fn push(&mut self, r: &Row<'_>) {
        let k = (r.time * 1000.0).round() as u64;
        self.every = self.every.max(1);
        self.pending.resize(r.ctrl.len(), false);
        for (p, c) in self.pending.iter_mut().zip(r.ctrl) {
            *p |= c.saturated;
        }
        if !k.is_multiple_of(10 * self.every) {
            return;
        }
        if self.t.len() >= MAX_POINTS {
            self.thin();
        }
        if self.lengths.is_empty() {
            let n = r.plant.robots.len();
            self.lengths = vec![Vec::new(); n];
            self.robot_tilt = vec![Vec::new(); n];
            self.xy = vec![Vec::new(); n];
            self.saturated = vec![Vec::new(); n];
        }
        self.t.push(r.time);
        self.payload_pose.push((
            r.plant.payload_pos[0],
            r.plant.payload_pos[1],
            r.plant.payload_rpy.2,
        ));
        self.payload.push((
            r.plant.payload_rpy.0.to_degrees(),
            r.plant.payload_rpy.1.to_degrees(),
        ));
        for (i, rb) in r.plant.robots.iter().enumerate() {
            self.lengths[i].push(rb.piston_length);
            self.robot_tilt[i].push((rb.roll.to_degrees(), rb.pitch.to_degrees()));
            self.xy[i].push((rb.x, rb.y));
            self.saturated[i].push(self.pending.get(i).copied().unwrap_or(false));
        }
        self.pending.iter_mut().for_each(|p| *p = false);
    }

    /// Double the spacing: keep the points on the coarser grid.
    fn thin(&mut self) {
        self.every *= 2;
        let step = 10 * self.every;
        let keep: Vec<bool> = self
            .t
            .iter()
            .map(|t| ((t * 1000.0).round() as u64).is_multiple_of(step))
            .collect();
        fn apply<T>(v: &mut Vec<T>, keep: &[bool]) {
            let mut k = 0;
            v.retain(|_| {
                k += 1;
                keep[k - 1]
            });
        }
        apply(&mut self.t, &keep);
        apply(&mut self.payload, &keep);
        apply(&mut self.payload_pose, &keep);
        for v in &mut self.lengths {
            apply(v, &keep);
        }
        for v in &mut self.robot_tilt {
            apply(v, &keep);
        }
        for v in &mut self.xy {
            apply(v, &keep);
        }
        // a dropped point's saturation moves to the next kept point
        for v in &mut self.saturated {
            let mut carry = false;
            for (x, k) in v.iter_mut().zip(&keep) {
                carry |= *x;
                if *k {
                    *x = carry;
                    carry = false;
                }
            }
            apply(v, &keep);
        }
    }
}
