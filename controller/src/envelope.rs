//! Reachable-tilt envelope of a formation: which payload tilts the pistons can cancel.
//!
//! To cancel a tilt `(roll, pitch)` robot i needs `dL_i = pitch x_i - roll y_i` (see
//! [`crate::leveling`]) plus any common heave `h`. All lengths must stay in `[0, stroke]`, so a
//! tilt is reachable iff `max_i dL_i - min_i dL_i <= stroke` (choose `h` to centre them).
//! For pure roll or pure pitch this gives the paper's bounds
//! `|pitch| <= stroke / (max x - min x)` and `|roll| <= stroke / (max y - min y)` (small angle).

/// The pure-roll and pure-pitch limits of a formation \[rad\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Envelope {
    /// Largest cancellable pure roll \[rad\] (`atan(stroke / (max y - min y))`).
    pub roll_max: f64,
    /// Largest cancellable pure pitch \[rad\] (`atan(stroke / (max x - min x))`).
    pub pitch_max: f64,
}

impl Envelope {
    /// Envelope of pistons at `points` (x, y) \[m\] in the payload frame with a stroke \[m\].
    /// A formation with no spread along an axis has an infinite limit about the other axis (it
    /// also cannot *sense-correct* that axis; see [`Envelope::controllable`]).
    pub fn of(points: &[(f64, f64)], stroke: f64) -> Self {
        let spread = |f: fn(&(f64, f64)) -> f64| {
            let lo = points.iter().map(f).fold(f64::INFINITY, f64::min);
            let hi = points.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
            hi - lo
        };
        let dx = spread(|p| p.0);
        let dy = spread(|p| p.1);
        Self {
            roll_max: (stroke / dy).atan(),
            pitch_max: (stroke / dx).atan(),
        }
    }

    /// Stroke left over \[m\] after cancelling `(roll, pitch)` \[rad\] with the best heave: negative
    /// means out of reach by that much.
    pub fn margin(points: &[(f64, f64)], stroke: f64, roll: f64, pitch: f64) -> f64 {
        let dl = points
            .iter()
            .map(|&(x, y)| pitch.tan() * x - roll.tan() * y);
        let (lo, hi) = dl.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), d| {
            (lo.min(d), hi.max(d))
        });
        stroke - (hi - lo)
    }

    /// True if the tilt `(roll, pitch)` \[rad\] can be cancelled.
    pub fn reachable(points: &[(f64, f64)], stroke: f64, roll: f64, pitch: f64) -> bool {
        Self::margin(points, stroke, roll, pitch) >= 0.0
    }

    /// True if the points span a plane (not all on one line), so both roll and pitch can be
    /// controlled.
    pub fn controllable(points: &[(f64, f64)]) -> bool {
        if points.len() < 3 {
            return false;
        }
        let (x0, y0) = points[0];
        let scale = points
            .iter()
            .map(|&(x, y)| (x - x0).hypot(y - y0))
            .fold(0.0, f64::max);
        points.iter().any(|&(x1, y1)| {
            points.iter().any(|&(x2, y2)| {
                ((x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)).abs() > 1e-9 * scale * scale
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAPER: [(f64, f64); 3] = [(-0.5, 1.0), (-0.5, -1.0), (0.5, 0.5)];

    #[test]
    fn paper_layout_limits() {
        let e = Envelope::of(&PAPER, 0.25);
        // about 7 degrees of roll (the note), 14 of pitch
        assert!(
            (e.roll_max.to_degrees() - 7.125).abs() < 0.01,
            "{}",
            e.roll_max.to_degrees()
        );
        assert!((e.pitch_max.to_degrees() - 14.036).abs() < 0.01);
    }

    #[test]
    fn reachable_matches_the_pure_axis_limits() {
        let e = Envelope::of(&PAPER, 0.25);
        assert!(Envelope::reachable(&PAPER, 0.25, e.roll_max * 0.99, 0.0));
        assert!(!Envelope::reachable(&PAPER, 0.25, e.roll_max * 1.01, 0.0));
        assert!(Envelope::reachable(&PAPER, 0.25, 0.0, -e.pitch_max * 0.99));
        assert!(!Envelope::reachable(&PAPER, 0.25, 0.0, -e.pitch_max * 1.01));
        // combined tilts can be worse than either alone
        let r = e.roll_max * 0.8;
        let p = e.pitch_max * 0.8;
        assert!(
            !Envelope::reachable(&PAPER, 0.25, r, -p) || !Envelope::reachable(&PAPER, 0.25, r, p)
        );
    }

    #[test]
    fn collinear_formations_are_not_controllable() {
        assert!(Envelope::controllable(&PAPER));
        assert!(!Envelope::controllable(&[
            (0.0, 0.0),
            (1.0, 1.0),
            (2.0, 2.0)
        ]));
        assert!(!Envelope::controllable(&[(0.0, 0.0), (1.0, 0.0)]));
    }
}
