//! Preview: what the ground ahead will ask of the pistons, from a look-ahead terrain sensor
//! (ground heights at a few distances ahead of every robot), for a feed-forward in the leveler
//! and a speed governor in the team's motion.
//!
//! # The level-payload condition
//! Robot `i`'s piston stands on its chassis, whose top follows the ground under it: `z_i = h_i +
//! const`. The payload rests on the piston tops `z_i + L_i`, so it is level (at height `c`) when
//! `L_i = c - h_i`. Only the part of the heights that *tilts* the plane through the supports
//! matters: the common part moves `c`, which is free. Fit the plane `h_i ~ a + g . (r_i - r_c)`
//! over the robots' slots `r_i` (payload frame, centroid `r_c`; least squares, exact for three
//! robots); the pistons must then take up `-g . (r_i - r_c)` each, a set of lengths that sums to
//! zero (the centroid law's mean length holds).
//!
//! # Feed-forward
//! Held pistons under a ground whose fitted gradient changes at `g'` tilt the payload: the
//! plane through the tops rises by `g' . r` at `r`, and since a tilt `(roll, pitch)` raises the
//! point `r` by `-pitch x + roll y` ([`crate::frame`]), the ground tilts the payload at
//! `(roll', pitch') = (g'_y, -g'_x)`. That is the signal [`Preview::tilt_rate`] gives every
//! leveler: each turns it into its own piston rate with its own row of the plane law, `L_i' =
//! pitch' (x_i - x_c) - roll' (y_i - y_c) = -g' . (r_i - r_c)`, exactly the rate that keeps the
//! payload level. A robot driving at `|v_i|` sees its ground change at `h_i' = |v_i| dh_i/ds`;
//! the slope is read at `s = |v_i| lead` ahead, so the target leads by `lead` seconds (the
//! piston's tracking lag) and the piston arrives on time.
//!
//! # Governor
//! The same rates scale with speed: at speed `v` robot `i` needs `|v p_i|` of piston speed, `p_i
//! = g_s . (r_i - r_c)` with `g_s` the fitted gradient of the slopes. [`Preview::govern`] caps the
//! speed so that, over every segment of the look-ahead, no piston needs more than `margin` of its
//! top speed; and it predicts each piston's length where the team will be, `L_i(d) = L_i -
//! (g_d . (r_i - r_c))` with `g_d` the gradient of `h(d) - h(0)`: where that leaves the stroke
//! (less a margin), it slows the team in proportion to the distance left and stops it one
//! look-ahead step before the point (a [`Limit::Stroke`]: the payload would tilt there).
//!
//! Units: m, s, rad. Heights are world `z`; slots are payload-frame `(x, y)`.

use nalgebra::{Matrix2, Vector2};

/// Least-squares plane fit over fixed slots.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneFit {
    /// Slots relative to their centroid \[m\], payload frame.
    rel: Vec<Vector2<f64>>,
    /// `(sum r r^T)^-1` over the relative slots [1/m^2].
    inv: Matrix2<f64>,
}

impl PlaneFit {
    /// The fit for robots at `slots` (payload frame) \[m\]; `None` if they lie on one line.
    pub fn new(slots: &[(f64, f64)]) -> Option<Self> {
        let n = slots.len() as f64;
        if slots.len() < 3 {
            return None;
        }
        let c = slots
            .iter()
            .fold(Vector2::zeros(), |a, s| a + Vector2::new(s.0, s.1))
            / n;
        let rel: Vec<Vector2<f64>> = slots.iter().map(|s| Vector2::new(s.0, s.1) - c).collect();
        let m = rel
            .iter()
            .fold(Matrix2::zeros(), |a, r| a + r * r.transpose());
        // collinear slots: a singular (or nearly) moment matrix
        let scale = m.trace().max(1e-12);
        if m.determinant() < 1e-9 * scale * scale {
            return None;
        }
        Some(Self {
            inv: m.try_inverse()?,
            rel,
        })
    }

    /// Number of robots.
    pub fn len(&self) -> usize {
        self.rel.len()
    }

    /// True if there are no robots (never, for a fit that was built).
    pub fn is_empty(&self) -> bool {
        self.rel.is_empty()
    }

    /// Gradient `(d/dx, d/dy)` of the least-squares plane through `f(i)` at the slots [unit of
    /// `f` per m].
    pub fn gradient(&self, f: impl Fn(usize) -> f64) -> Vector2<f64> {
        let b = self
            .rel
            .iter()
            .enumerate()
            .fold(Vector2::zeros(), |a, (i, r)| a + r * f(i));
        self.inv * b
    }

    /// The tilting part of a plane of gradient `g` at slot `i`: `g . (r_i - r_c)`.
    pub fn at(&self, g: &Vector2<f64>, i: usize) -> f64 {
        g.dot(&self.rel[i])
    }
}

/// Slope `dh/ds` of a profile sampled at increasing `distances` (piecewise linear) at `s` \[m\]:
/// the segment that holds `s` (the first before the first point, the last beyond the last).
pub fn slope_at(distances: &[f64], heights: &[f64], s: f64) -> f64 {
    let k = distances.len().min(heights.len());
    if k < 2 {
        return 0.0;
    }
    let j = (1..k - 1).find(|&j| s < distances[j]).unwrap_or(k - 1);
    let ds = distances[j] - distances[j - 1];
    if ds > 1e-9 {
        (heights[j] - heights[j - 1]) / ds
    } else {
        0.0
    }
}

/// What limits the governed speed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Limit {
    /// Nothing: the route's own speed.
    #[default]
    None,
    /// A piston would need more than `margin` of its top speed (robot index, 0-based, and
    /// where, m ahead).
    PistonRate {
        /// Robot (0-based).
        robot: usize,
        /// Start of the look-ahead segment [m ahead].
        at_m: f64,
    },
    /// A rise ahead higher than the wheels climb (robot, where it tops out, its height \[m\]).
    Impassable {
        /// Robot (0-based).
        robot: usize,
        /// Distance ahead of its chassis centre \[m\].
        at_m: f64,
        /// The rise \[m\].
        rise_m: f64,
    },
    /// A piston would leave its stroke there (robot, where, the length it would need \[m\]).
    Stroke {
        /// Robot (0-based).
        robot: usize,
        /// Distance ahead \[m\].
        at_m: f64,
        /// The length it would need \[m\].
        length_m: f64,
    },
}

impl Limit {
    /// Code for an FMU output: 0 none, 1 piston rate, 2 stroke, 3 a rise the wheels cannot
    /// climb.
    pub fn code(&self) -> f64 {
        match self {
            Limit::None => 0.0,
            Limit::PistonRate { .. } => 1.0,
            Limit::Stroke { .. } => 2.0,
            Limit::Impassable { .. } => 3.0,
        }
    }
}

/// The governor's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GovernorConfig {
    /// Piston top speed [m/s].
    pub piston_max_speed: f64,
    /// Fraction of the top speed the ground may ask for \[1\] (the rest is left to feedback).
    pub margin: f64,
    /// Piston stroke \[m\].
    pub stroke: f64,
    /// Lengths within this of either end count as out of the stroke \[m\].
    pub stroke_margin: f64,
    /// The highest rise the wheels climb \[m\] (infinite: no limit).
    pub climb_height: f64,
    /// How far ahead of a chassis centre a rise the wheels cannot climb stops the team \[m\]
    /// (its front wheels short of it).
    pub stop_distance: f64,
}

impl Default for GovernorConfig {
    fn default() -> Self {
        Self {
            piston_max_speed: 0.03,
            margin: 0.6,
            stroke: 0.25,
            stroke_margin: 0.01,
            climb_height: f64::INFINITY,
            stop_distance: 0.2,
        }
    }
}

/// The preview: plane fit over the team plus the look-ahead geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct Preview {
    /// The fit over the robots' slots.
    pub fit: PlaneFit,
    /// Look-ahead distances \[m\], increasing (the sensor's).
    pub distances: Vec<f64>,
    /// How far ahead in time the slope is read \[s\] (the piston's lag).
    pub lead: f64,
}

impl Preview {
    /// The ground-caused tilt rate `(roll', pitch')` [rad/s] at `t + lead`: `heights[i * K + k]`
    /// is robot `i`'s height at `distances[k]` ahead (`K` distances), `speeds[i]` its speed
    /// [m/s] (the sign is the sensor's business: it looks the way the robot drives).
    pub fn tilt_rate(&self, heights: &[f64], speeds: &[f64]) -> (f64, f64) {
        let k = self.distances.len();
        let g = self.fit.gradient(|i| {
            let v = speeds[i].abs();
            v * slope_at(&self.distances, &heights[i * k..(i + 1) * k], v * self.lead)
        });
        (g.y, -g.x)
    }

    /// `rate` scaled down (direction kept) so that no piston is asked to move faster than
    /// `max_speed` [m/s]: ground that rises faster than that (a step) gets the pistons' best.
    pub fn limit_rate(&self, rate: (f64, f64), max_speed: f64) -> (f64, f64) {
        let g = Vector2::new(-rate.1, rate.0);
        let need = (0..self.fit.len())
            .map(|i| self.fit.at(&g, i).abs())
            .fold(0.0, f64::max);
        if need > max_speed && need > 0.0 {
            let f = max_speed / need;
            (rate.0 * f, rate.1 * f)
        } else {
            rate
        }
    }

    /// The speed cap [m/s] for a team whose route speed is `speed`: `heights` as in
    /// [`Preview::tilt_rate`], `lengths[i]` robot `i`'s piston length \[m\] now.
    pub fn govern(
        &self,
        heights: &[f64],
        lengths: &[f64],
        speed: f64,
        cfg: &GovernorConfig,
    ) -> (f64, Limit) {
        let k = self.distances.len();
        let n = self.fit.len();
        let d = &self.distances;
        let mut cap = f64::INFINITY;
        let mut limit = Limit::None;
        // piston rate: per segment, the plane part of the slopes
        for j in 1..k {
            let ds = d[j] - d[j - 1];
            if ds <= 1e-9 {
                continue;
            }
            let g = self
                .fit
                .gradient(|i| (heights[i * k + j] - heights[i * k + j - 1]) / ds);
            for i in 0..n {
                let need = self.fit.at(&g, i).abs();
                if need > 1e-12 {
                    let c = cfg.margin * cfg.piston_max_speed / need;
                    if c < cap {
                        cap = c;
                        limit = Limit::PistonRate {
                            robot: i,
                            at_m: d[j - 1],
                        };
                    }
                }
            }
        }
        // stroke: the lengths the level payload needs where the team will be
        let (lo, hi) = (cfg.stroke_margin, cfg.stroke - cfg.stroke_margin);
        'ahead: for j in 1..k {
            let g = self.fit.gradient(|i| heights[i * k + j] - heights[i * k]);
            for (i, len) in lengths.iter().enumerate().take(n) {
                let l = len - self.fit.at(&g, i);
                if !(lo..=hi).contains(&l) {
                    // slow in proportion to the distance left; stop one step before it
                    let span = (d[k - 1] - d[1]).max(1e-9);
                    let c = speed * ((d[j] - d[1]) / span).clamp(0.0, 1.0);
                    if c <= cap {
                        cap = c;
                        limit = Limit::Stroke {
                            robot: i,
                            at_m: d[j],
                            length_m: l,
                        };
                    }
                    break 'ahead;
                }
            }
        }
        (cap, limit)
    }
}

/// The cap [m/s] for ground the wheels cannot climb: `rises[i]` is robot `i`'s look-ahead
/// profile (the largest rise within a wheel radius ahead, and where it tops out \[m\]); a rise
/// above `cfg.climb_height` slows the team in proportion to the distance left to
/// `cfg.stop_distance` over `reach` (the profile's length) and stops it there
/// ([`Limit::Impassable`]); `speed` is the route speed.
pub fn govern_climb(
    rises: &[[f64; 2]],
    speed: f64,
    reach: f64,
    cfg: &GovernorConfig,
) -> (f64, Limit) {
    let mut cap = f64::INFINITY;
    let mut limit = Limit::None;
    for (i, &[rise, at]) in rises.iter().enumerate() {
        if rise > cfg.climb_height {
            let span = (reach - cfg.stop_distance).max(1e-9);
            let c = speed * ((at - cfg.stop_distance) / span).clamp(0.0, 1.0);
            if c <= cap {
                cap = c;
                limit = Limit::Impassable {
                    robot: i,
                    at_m: at,
                    rise_m: rise,
                };
            }
        }
    }
    (cap, limit)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{point_height, point_height_linear};

    const SLOTS: [(f64, f64); 3] = [(-0.5, 1.0), (-0.5, -1.0), (0.5, 0.5)];
    const D: [f64; 4] = [0.0, 0.15, 0.3, 0.45];

    fn preview(lead: f64) -> Preview {
        Preview {
            fit: PlaneFit::new(&SLOTS).unwrap(),
            distances: D.to_vec(),
            lead,
        }
    }

    #[test]
    fn plane_fit_recovers_a_plane_and_refuses_a_line() {
        let fit = PlaneFit::new(&SLOTS).unwrap();
        let g = fit.gradient(|i| 0.3 + 0.2 * SLOTS[i].0 - 0.1 * SLOTS[i].1);
        assert!((g - Vector2::new(0.2, -0.1)).norm() < 1e-12);
        // the tilting part sums to zero
        let s: f64 = (0..3).map(|i| fit.at(&g, i)).sum();
        assert!(s.abs() < 1e-12);
        assert!(PlaneFit::new(&[(0.0, 0.0), (1.0, 1.0), (2.0, 2.0)]).is_none());
        // four robots: least squares, exact on a plane
        let four = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
        let fit = PlaneFit::new(&four).unwrap();
        let g = fit.gradient(|i| 0.05 * four[i].0 + 0.02 * four[i].1);
        assert!((g - Vector2::new(0.05, 0.02)).norm() < 1e-12);
    }

    #[test]
    fn slope_is_read_on_the_segment_that_holds_the_distance() {
        let h = [0.0, 0.03, 0.03, 0.0];
        assert!((slope_at(&D, &h, 0.05) - 0.2).abs() < 1e-12);
        assert!(slope_at(&D, &h, 0.2).abs() < 1e-12);
        assert!((slope_at(&D, &h, 0.4) + 0.2).abs() < 1e-12);
        assert!((slope_at(&D, &h, 9.0) + 0.2).abs() < 1e-12);
        assert_eq!(slope_at(&D[..1], &h[..1], 0.1), 0.0);
    }

    /// The feed-forward cancels the tilt the ground would cause: three robots drive up ramps of
    /// different slopes; each piston integrates its own row of the plane law applied to the
    /// preview's tilt rate, and the plane through the piston tops stays level.
    #[test]
    fn feed_forward_keeps_the_tops_level_on_ramps() {
        let p = preview(0.0);
        let slopes = [0.2, -0.1, 0.05];
        let v = 0.08;
        let heights: Vec<f64> = (0..3)
            .flat_map(|i| D.iter().map(move |d| slopes[i] * d))
            .collect();
        let (rr, pr) = p.tilt_rate(&heights, &[v; 3]);
        // a tilt rate turned into piston rates by each robot's row, about the centroid
        let c = SLOTS
            .iter()
            .fold((0.0, 0.0), |a, s| (a.0 + s.0 / 3.0, a.1 + s.1 / 3.0));
        let piston_rate: Vec<f64> = SLOTS
            .iter()
            .map(|s| pr * (s.0 - c.0) - rr * (s.1 - c.1))
            .collect();
        // after 1 s: ground rose by v * slope under each robot; tops at h + L
        let tops: Vec<f64> = (0..3).map(|i| v * slopes[i] + piston_rate[i]).collect();
        // all tops equal (a level payload), and the pistons' mean did not move
        assert!((tops[0] - tops[1]).abs() < 1e-12 && (tops[1] - tops[2]).abs() < 1e-12);
        assert!(piston_rate.iter().sum::<f64>().abs() < 1e-12);
        // the preview's tilt is the tilt the held pistons would get: a payload tilted by it
        // (for 1 s) rises at each robot by the ground's tilting part there
        let g = p.fit.gradient(|i| v * slopes[i]);
        for (i, s) in SLOTS.iter().enumerate() {
            let rise = point_height(s.0 - c.0, s.1 - c.1, rr, pr);
            assert!((rise - p.fit.at(&g, i)).abs() < 1e-4, "robot {i}");
        }
    }

    #[test]
    fn a_step_asks_at_most_the_pistons_top_speed() {
        let p = preview(0.5);
        // robot 3 sees a 10 cm step 5 cm ahead: a huge rate, scaled to 3 cm/s at most
        let h: Vec<f64> = (0..3)
            .flat_map(|i| {
                D.iter()
                    .map(move |d| if i == 2 && *d > 0.0 { 0.1 } else { 0.0 })
            })
            .collect();
        let raw = p.tilt_rate(&h, &[0.08; 3]);
        let (r, q) = p.limit_rate(raw, 0.03);
        let g = Vector2::new(-q, r);
        let fastest = (0..3).map(|i| p.fit.at(&g, i).abs()).fold(0.0, f64::max);
        assert!((fastest - 0.03).abs() < 1e-12, "{fastest}");
        // same direction
        assert!((r * raw.1 - q * raw.0).abs() < 1e-12);
        // slow ground passes unchanged
        assert_eq!(p.limit_rate((1e-4, -2e-4), 0.03), (1e-4, -2e-4));
    }

    #[test]
    fn lead_reads_the_slope_further_ahead() {
        // flat for 0.15 m, then a ramp: with no lead nothing yet, with a lead the ramp
        let h: Vec<f64> = (0..3)
            .flat_map(|i| {
                let s = if i == 2 { 0.3 } else { 0.0 };
                D.iter().map(move |d| s * (d - 0.15).max(0.0))
            })
            .collect();
        assert_eq!(preview(0.0).tilt_rate(&h, &[0.08; 3]), (0.0, 0.0));
        // a lead that reads 8 cm ahead (1 s at 8 cm/s) is still on the flat
        assert_eq!(preview(1.0).tilt_rate(&h, &[0.08; 3]), (0.0, 0.0));
        // 2.5 s reads 20 cm ahead: robot 3's ground rises at 0.08 m/s x 0.3 = 24 mm/s there,
        // the others' not at all. The three points fix the plane: tilting the payload by the
        // rate raises each robot's point (about the centroid) by its ground's rise less the
        // mean rise (the pistons' mean does not move)
        let (r, p) = preview(2.5).tilt_rate(&h, &[0.08; 3]);
        let rise = [0.0, 0.0, 0.08 * 0.3];
        let mean = rise.iter().sum::<f64>() / 3.0;
        let c = SLOTS
            .iter()
            .fold((0.0, 0.0), |a, s| (a.0 + s.0 / 3.0, a.1 + s.1 / 3.0));
        for (i, s) in SLOTS.iter().enumerate() {
            let z = point_height_linear(s.0 - c.0, s.1 - c.1, r, p);
            assert!(
                (z - (rise[i] - mean)).abs() < 1e-12,
                "robot {i}: {z} against {}",
                rise[i] - mean
            );
        }
        // further ahead on the same ramp: the same rate (the slope is what is read)
        let far = preview(5.0).tilt_rate(&h, &[0.08; 3]);
        assert!(
            (far.0 - r).abs() < 1e-12 && (far.1 - p).abs() < 1e-12,
            "{far:?}"
        );
    }

    #[test]
    fn governor_caps_the_piston_rate_and_stops_short_of_the_stroke() {
        let p = preview(0.5);
        let cfg = GovernorConfig::default();
        // robot 3 climbs at tan 20 deg, the others on the flat
        let s = 20f64.to_radians().tan();
        let h: Vec<f64> = (0..3)
            .flat_map(|i| D.iter().map(move |d| if i == 2 { s * d } else { 0.0 }))
            .collect();
        let (cap, limit) = p.govern(&h, &[0.125; 3], 0.08, &cfg);
        assert!(
            matches!(limit, Limit::PistonRate { robot: 2, .. }),
            "{limit:?}"
        );
        // at the cap the fastest piston runs at margin x top speed
        let fit = &p.fit;
        let g = fit.gradient(|i| if i == 2 { s } else { 0.0 });
        let need = (0..3).map(|i| fit.at(&g, i).abs()).fold(0.0, f64::max);
        assert!((cap * need - cfg.margin * cfg.piston_max_speed).abs() < 1e-12);
        // flat ground: no limit
        let (cap, limit) = p.govern(&[0.0; 12], &[0.125; 3], 0.08, &cfg);
        assert_eq!((cap, limit), (f64::INFINITY, Limit::None));
        // robot 3's piston at 5 cm and a ramp of slope 0.25 ahead of it: its piston would
        // need 5 cm - 2/3 of the rise, below the 1 cm margin from 0.3 m ahead on
        let ramp = |slope: f64| -> Vec<f64> {
            (0..3)
                .flat_map(|i| D.iter().map(move |d| if i == 2 { slope * d } else { 0.0 }))
                .collect()
        };
        let lengths = [0.125, 0.125, 0.05];
        let (cap, limit) = p.govern(&ramp(0.25), &lengths, 0.08, &cfg);
        assert!(
            matches!(limit, Limit::Stroke { robot: 2, at_m, .. } if at_m == 0.3),
            "{limit:?}"
        );
        assert!((cap - 0.04).abs() < 1e-12, "half speed 0.3 m ahead: {cap}");
        // steeper: out of the stroke at the nearest point ahead: stop
        let (cap, limit) = p.govern(&ramp(0.5), &lengths, 0.08, &cfg);
        assert!(matches!(limit, Limit::Stroke { robot: 2, .. }), "{limit:?}");
        assert_eq!(cap, 0.0);
    }
}
