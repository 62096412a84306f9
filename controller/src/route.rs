//! Route following for the team: the leader tracks a polyline by pure pursuit, the followers
//! keep their slots with the [`FormationLaw`].
//!
//! Pure pursuit: find the point of the polyline closest to the leader, walk `lookahead` metres
//! along the polyline from there to the goal point `g`, and steer onto the circle through the
//! leader that is tangent to its heading and passes through `g`: with `g` at `(lx, ly)` in the
//! leader's frame and `D = |g|`, the curvature is `2 ly / D^2`, so `omega = 2 v ly / D^2`
//! (clamped to `omega_max`). The route ends when the leader is within `goal_tolerance` of the
//! last point; from then on every command is zero.

use crate::formation::{FormationLaw, Pose};
use nalgebra::Vector2;

/// A polyline route (x, y) \[m\] in the world frame, followed by pure pursuit.
#[derive(Debug, Clone, PartialEq)]
pub struct PurePursuit {
    /// Route points \[m\], world frame.
    pub path: Vec<Vector2<f64>>,
    /// Commanded speed [m/s].
    pub speed: f64,
    /// Look-ahead distance along the route \[m\].
    pub lookahead: f64,
    /// Yaw-rate limit [rad/s].
    pub omega_max: f64,
    /// Distance to the last point at which the route counts as done \[m\].
    pub goal_tolerance: f64,
    done: bool,
    /// The segment the leader was last nearest to (searches run forward from it).
    segment: std::cell::Cell<usize>,
}

impl PurePursuit {
    /// A follower for `path` at `speed` with `lookahead`.
    pub fn new(path: Vec<Vector2<f64>>, speed: f64, lookahead: f64) -> Self {
        Self {
            path,
            speed,
            lookahead,
            omega_max: 0.5,
            goal_tolerance: 0.05,
            done: false,
            segment: std::cell::Cell::new(0),
        }
    }

    /// True once the leader reached the last point.
    pub fn done(&self) -> bool {
        self.done
    }

    /// Set whether the route is done (a restored state).
    pub fn set_done(&mut self, done: bool) {
        self.done = done;
    }

    /// True if there is a route to follow (two points or more).
    pub fn has_route(&self) -> bool {
        self.path.len() >= 2
    }

    /// Command `(v, omega)` [m/s, rad/s] for the leader at `pose`; zero when there is no route or
    /// it is done.
    pub fn command(&mut self, pose: &Pose) -> (f64, f64) {
        if !self.has_route() || self.done {
            return (0.0, 0.0);
        }
        let end = *self.path.last().expect("two points");
        // near the end point *and* on the last segment: a closed route starts at its end
        if (end.x - pose.x).hypot(end.y - pose.y) < self.goal_tolerance
            && self.nearest_segment(pose.x, pose.y) + 2 >= self.path.len()
        {
            self.done = true;
            return (0.0, 0.0);
        }
        let goal = self.lookahead_point(pose.x, pose.y);
        let (dx, dy) = (goal.x - pose.x, goal.y - pose.y);
        let (c, s) = (pose.yaw.cos(), pose.yaw.sin());
        let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
        let dist = lx.hypot(ly).max(1e-6);
        let v = self.speed;
        let omega = (2.0 * v * ly / (dist * dist)).clamp(-self.omega_max, self.omega_max);
        (v, omega)
    }

    /// Index of the segment nearest to `(x, y)` among those the leader has reached (the
    /// search runs from the last one it was on, so a route crossing itself is followed in
    /// order).
    fn nearest_segment(&self, x: f64, y: f64) -> usize {
        self.closest(x, y).1
    }

    fn closest(&self, x: f64, y: f64) -> (f64, usize, f64) {
        let p = &self.path;
        let mut best = (f64::INFINITY, 0usize, 0.0f64);
        let lo = self.segment.get().min(p.len() - 2);
        // at most 2 m of route ahead of the last segment is searched
        let mut ahead = 0.0;
        for k in lo..p.len() - 1 {
            let (a, b) = (p[k], p[k + 1]);
            let (ux, uy) = (b.x - a.x, b.y - a.y);
            let len2 = (ux * ux + uy * uy).max(1e-12);
            let t = (((x - a.x) * ux + (y - a.y) * uy) / len2).clamp(0.0, 1.0);
            let (px, py) = (a.x + t * ux, a.y + t * uy);
            let d = (px - x).hypot(py - y);
            if d < best.0 {
                best = (d, k, t);
            }
            ahead += len2.sqrt();
            if ahead > 2.0 && k > best.1 {
                break;
            }
        }
        self.segment.set(best.1);
        best
    }

    /// The goal point: the closest point of the route to `(x, y)`, moved `lookahead` along it.
    pub fn lookahead_point(&self, x: f64, y: f64) -> Vector2<f64> {
        let p = &self.path;
        let best = self.closest(x, y);
        let (_, mut k, t) = best;
        let (a, b) = (p[k], p[k + 1]);
        let mut q = Vector2::new(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y));
        let mut left = self.lookahead;
        loop {
            let b = p[k + 1];
            let seg = (b.x - q.x).hypot(b.y - q.y);
            if seg >= left || k + 2 >= p.len() {
                let f = if seg > 1e-12 {
                    (left / seg).min(1.0)
                } else {
                    0.0
                };
                return Vector2::new(q.x + f * (b.x - q.x), q.y + f * (b.y - q.y));
            }
            left -= seg;
            q = b;
            k += 1;
        }
    }
}

/// The paper's team law: robot 0 leads along a [`PurePursuit`] route, every other robot keeps
/// its slot (offset from the leader in the leader's frame \[m\]) with a [`FormationLaw`].
#[derive(Debug, Clone, PartialEq)]
pub struct LeaderFollower {
    /// The leader's route.
    pub route: PurePursuit,
    /// The followers' law.
    pub law: FormationLaw,
    /// Slot of every robot (the leader's is (0, 0)) \[m\].
    pub slots: Vec<(f64, f64)>,
}

impl LeaderFollower {
    /// Commands `(v, omega)` for every robot at `poses` into `out`; `go` = false holds everyone.
    pub fn commands(&mut self, poses: &[Pose], go: bool, out: &mut Vec<(f64, f64)>) {
        out.clear();
        let n = poses.len();
        if !go || !self.route.has_route() || self.route.done() {
            out.resize(n, (0.0, 0.0));
            return;
        }
        let leader = poses[0];
        let (v, omega) = self.route.command(&leader);
        if self.route.done() {
            out.resize(n, (0.0, 0.0));
            return;
        }
        out.push((v, omega));
        for (j, f) in poses.iter().enumerate().skip(1) {
            out.push(
                self.law
                    .follower_command(&leader, v, omega, self.slots[j], f),
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn route(points: &[(f64, f64)]) -> PurePursuit {
        PurePursuit::new(
            points.iter().map(|&(x, y)| Vector2::new(x, y)).collect(),
            0.1,
            0.5,
        )
    }

    #[test]
    fn goal_point_walks_along_the_polyline_around_a_corner() {
        let r = route(&[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)]);
        // from (0.8, 0): 0.2 to the corner, then 0.3 up the second leg
        let g = r.lookahead_point(0.8, 0.0);
        assert!(
            (g.x - 1.0).abs() < 1e-12 && (g.y - 0.3).abs() < 1e-12,
            "{g}"
        );
        // beyond the end: the last point
        let g = r.lookahead_point(1.0, 0.9);
        assert!(
            (g.x - 1.0).abs() < 1e-12 && (g.y - 1.0).abs() < 1e-12,
            "{g}"
        );
    }

    #[test]
    fn pure_pursuit_curvature_is_two_ly_over_d_squared() {
        let mut r = route(&[(0.0, 0.0), (10.0, 0.0)]);
        // leader 0.3 m left of a straight route, heading along it: goal at (0.5, -0.3) in its frame
        let (v, w) = r.command(&Pose {
            x: 0.0,
            y: 0.3,
            yaw: 0.0,
        });
        let (lx, ly) = (0.5, -0.3);
        assert_eq!(v, 0.1);
        let want = 2.0 * 0.1 * ly / (lx * lx + ly * ly);
        assert!((w - want).abs() < 1e-12, "{w} vs {want}");
        assert!(w < 0.0, "steers right, back onto the route");
    }

    #[test]
    fn route_ends_at_the_last_point_and_stays_ended() {
        let mut r = route(&[(0.0, 0.0), (1.0, 0.0)]);
        let at_end = Pose {
            x: 0.97,
            y: 0.0,
            yaw: 0.0,
        };
        assert_eq!(r.command(&at_end), (0.0, 0.0));
        assert!(r.done());
        let back = Pose::default();
        assert_eq!(r.command(&back), (0.0, 0.0), "done is final");
    }

    #[test]
    fn team_holds_when_not_go_and_followers_get_the_formation_law() {
        let mut t = LeaderFollower {
            route: route(&[(0.0, 0.0), (5.0, 0.0)]),
            law: FormationLaw::default(),
            slots: vec![(0.0, 0.0), (-1.0, 0.5)],
        };
        let poses = [
            Pose::default(),
            Pose {
                x: -1.0,
                y: 0.5,
                yaw: 0.0,
            },
        ];
        let mut out = Vec::new();
        t.commands(&poses, false, &mut out);
        assert_eq!(out, vec![(0.0, 0.0); 2]);
        t.commands(&poses, true, &mut out);
        assert_eq!(out[0], (0.1, 0.0));
        // follower in its slot, leader straight: it drives at the leader's speed, no turn
        assert!(
            (out[1].0 - 0.1).abs() < 1e-12 && out[1].1.abs() < 1e-12,
            "{out:?}"
        );
    }
}
