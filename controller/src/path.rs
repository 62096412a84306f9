//! Routes for the payload: polylines with rounded corners, arcs and turns in place, as one
//! curvature-continuous reference `P(u)` (planar pose of the payload centre: x, y \[m\], yaw \[rad\]).
//!
//! # Parameter
//! `u` \[m\] runs along the route. On a driving leg it is the arc length of the payload centre's
//! path (`|dc/du| = 1`, `dpsi/du = kappa`). On a turn in place the centre stands still
//! (`dc/du = 0`) and `dpsi/du = +-1/rho`, `rho` = the distance of the farthest robot from the
//! payload centre: `u` is then the arc length of that robot's circle, so "metres along the route
//! at the route's speed" means the same wheel speed on both kinds of leg.
//!
//! # Building
//! 1. Legs: a polyline (waypoints) becomes straight lines joined at each corner by an arc of
//!    `corner_radius` (tangent length `R tan(|phi|/2)` for a turn of `phi`); a corner whose arc
//!    does not fit between its neighbours (or any corner when `corner_radius = 0`) becomes a turn
//!    in place. Explicit legs (`Line`, `Arc`, `TurnTo`) follow.
//! 2. Sampling every [`DU`] metres: per sample the heading, whether the centre translates, and
//!    `kappa = dpsi/du`.
//! 3. Blending: `|dc/du|` and `kappa(u)` are averaged over a window of `transition` metres (a
//!    box filter whose window shrinks near the route's ends; the total turn is kept exactly). Line-to-arc joins then have a
//!    curvature ramp (a clothoid-like transition) instead of a jump, and a turn in place is
//!    entered and left on a short curve where translation fades out as rotation fades in: every
//!    attachment point's velocity direction turns continuously, so no robot has to pivot under
//!    the payload (a skid-steer robot pivots badly under load). The blended route stays within
//!    about `transition^2 kappa / 24` of the line-arc route (a turn in place cuts its corner by
//!    about `transition / 4`); its end is the end of the blended route. `transition = 0` keeps
//!    the sharp joins: the robots then stop and pivot there.
//! 4. Integration: `psi_{k+1} = psi_k + kappa_k DU`, `c_{k+1} = c_k + DU (cos, sin)(psi_k +
//!    kappa_k DU / 2)` on driving samples.

use nalgebra::Vector2;
use std::f64::consts::PI;

/// Sample spacing along the route \[m\].
pub const DU: f64 = 0.01;
/// Most samples a route may have (20 km at [`DU`]).
pub const MAX_SAMPLES: usize = 2_000_000;

/// One leg of a route, from the pose where the previous one ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Leg {
    /// Straight ahead for this many metres (> 0).
    Line(f64),
    /// An arc of `radius` \[m\] (> 0) through `angle` \[rad\] (positive: to the left).
    Arc {
        /// Radius \[m\].
        radius: f64,
        /// Signed angle \[rad\], positive = left (counter-clockwise).
        angle: f64,
    },
    /// Turn in place by this signed angle \[rad\].
    Turn(f64),
    /// Turn in place to this world heading \[rad\] (the shorter way).
    TurnTo(f64),
}

/// How to build a route.
#[derive(Debug, Clone, PartialEq)]
pub struct RouteSpec {
    /// Start pose of the payload centre: x, y \[m\], yaw \[rad\].
    pub start: (f64, f64, f64),
    /// Polyline waypoints \[m\], world frame; the start position is prepended when the first
    /// waypoint is more than 5 cm from it.
    pub waypoints: Vec<Vector2<f64>>,
    /// Radius of the arcs at the polyline's corners \[m\]; 0 = turn in place at every corner.
    pub corner_radius: f64,
    /// Legs after the polyline (or from the start pose).
    pub legs: Vec<Leg>,
    /// Curvature blending window \[m\]; 0 = none.
    pub transition: f64,
    /// Radius that converts turns in place into `u` \[m\] (the farthest robot's distance).
    pub rho: f64,
}

/// One sample of the reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Payload centre \[m\], world frame.
    pub c: Vector2<f64>,
    /// Payload yaw \[rad\] (continuous, not wrapped).
    pub yaw: f64,
    /// `|dc/du|`: 1 on driving legs, 0 on turns in place.
    pub translate: f64,
    /// `dpsi/du` [rad/m].
    pub kappa: f64,
}

/// A sampled reference route `P(u)`, `u` in `[0, length]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    samples: Vec<Sample>,
    /// See [`RouteSpec::rho`].
    pub rho: f64,
}

/// Why a route cannot be built.
#[derive(Debug, Clone, PartialEq)]
pub enum RouteError {
    /// A leg has a non-positive or non-finite length, radius or angle.
    BadLeg(usize, String),
    /// More than [`MAX_SAMPLES`] samples.
    TooLong(f64),
}

impl std::fmt::Display for RouteError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RouteError::BadLeg(k, m) => write!(f, "path.legs[{k}]: {m}"),
            RouteError::TooLong(l) => write!(
                f,
                "the route is {l:.0} m long; at most {:.0} m are supported",
                MAX_SAMPLES as f64 * DU
            ),
        }
    }
}

impl std::error::Error for RouteError {}

/// `a` wrapped to `(-pi, pi]`.
pub fn wrap(a: f64) -> f64 {
    let r = (a + PI).rem_euclid(2.0 * PI) - PI;
    if r <= -PI { r + 2.0 * PI } else { r }
}

/// The legs a polyline from `start` through `pts` turns into (see the module docs).
fn polyline_legs(start: (f64, f64, f64), pts: &[Vector2<f64>], radius: f64) -> Vec<Leg> {
    let mut p: Vec<Vector2<f64>> = Vec::with_capacity(pts.len() + 1);
    let s = Vector2::new(start.0, start.1);
    if pts.first().is_none_or(|f| (f - s).norm() > 0.05) {
        p.push(s);
    }
    for q in pts {
        // repeated points carry no direction
        if p.last().is_none_or(|l| (q - l).norm() > 1e-9) {
            p.push(*q);
        }
    }
    let mut legs = Vec::new();
    if p.len() < 2 {
        return legs;
    }
    let dirs: Vec<f64> = p
        .windows(2)
        .map(|w| (w[1].y - w[0].y).atan2(w[1].x - w[0].x))
        .collect();
    let lens: Vec<f64> = p.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
    let first = wrap(dirs[0] - start.2);
    if first.abs() > 1e-3 {
        legs.push(Leg::Turn(first));
    }
    let last = lens.len() - 1;
    // tangent length used at the start of each segment (by the corner before it)
    let mut used_start = 0.0;
    for k in 0..lens.len() {
        if k == last {
            legs.push(Leg::Line(lens[k] - used_start));
            break;
        }
        let phi = wrap(dirs[k + 1] - dirs[k]);
        let room_here = lens[k] - used_start;
        let room_next = if k + 1 == last {
            lens[k + 1]
        } else {
            lens[k + 1] / 2.0
        };
        let t = radius * (phi.abs() / 2.0).tan();
        if phi.abs() < 1e-9 {
            legs.push(Leg::Line(room_here));
            used_start = 0.0;
        } else if radius > 0.0 && phi.abs() < 0.95 * PI && t <= room_here && t <= room_next {
            legs.push(Leg::Line(room_here - t));
            legs.push(Leg::Arc { radius, angle: phi });
            used_start = t;
        } else {
            legs.push(Leg::Line(room_here));
            legs.push(Leg::Turn(phi));
            used_start = 0.0;
        }
    }
    legs.retain(|l| !matches!(l, Leg::Line(x) if *x <= 1e-9));
    legs
}

impl Route {
    /// Build the route (see the module docs).
    pub fn new(spec: &RouteSpec) -> Result<Self, RouteError> {
        let rho = if spec.rho.is_finite() && spec.rho > 1e-3 {
            spec.rho
        } else {
            1.0
        };
        // (no waypoints: no polyline legs; `polyline_legs` needs two points)
        let mut legs = polyline_legs(spec.start, &spec.waypoints, spec.corner_radius.max(0.0));
        let n_poly = legs.len();
        legs.extend_from_slice(&spec.legs);
        // heading after each leg, to resolve TurnTo
        let mut yaw = spec.start.2;
        // per sample: (translate, kappa)
        let mut raw: Vec<(f64, f64)> = Vec::new();
        let mut total = 0.0;
        for (k, leg) in legs.iter().enumerate() {
            let user = k.checked_sub(n_poly);
            let bad = |m: String| RouteError::BadLeg(user.unwrap_or(0), m);
            let (len, translate, kappa, turn) = match *leg {
                Leg::Line(l) => {
                    if !(l > 0.0 && l.is_finite()) {
                        return Err(bad(format!("line length {l} m must be > 0")));
                    }
                    (l, 1.0, 0.0, 0.0)
                }
                Leg::Arc { radius, angle } => {
                    if !(radius > 0.0 && radius.is_finite()) {
                        return Err(bad(format!("arc radius {radius} m must be > 0")));
                    }
                    if !(angle.abs() > 0.0 && angle.is_finite()) {
                        return Err(bad(format!("arc angle {angle} rad must be non-zero")));
                    }
                    (radius * angle.abs(), 1.0, angle.signum() / radius, angle)
                }
                Leg::Turn(a) | Leg::TurnTo(a) => {
                    if !a.is_finite() {
                        return Err(bad(format!("turn angle {a} rad is not finite")));
                    }
                    let a = if let Leg::TurnTo(h) = *leg {
                        wrap(h - yaw)
                    } else {
                        a
                    };
                    if a.abs() < 1e-6 {
                        continue;
                    }
                    (rho * a.abs(), 0.0, a.signum() / rho, a)
                }
            };
            yaw += turn;
            total += len;
            if total / DU > MAX_SAMPLES as f64 {
                return Err(RouteError::TooLong(total));
            }
            let m = (len / DU).round().max(1.0) as usize;
            // keep the leg's total turn exact despite rounding its length to whole samples
            let kappa = if turn != 0.0 {
                turn / (m as f64 * DU)
            } else {
                kappa
            };
            raw.extend(std::iter::repeat_n((translate, kappa), m));
        }
        let blended = blend(&raw, spec.transition);
        let mut samples = Vec::with_capacity(raw.len() + 1);
        let mut c = Vector2::new(spec.start.0, spec.start.1);
        let mut yaw = spec.start.2;
        for &(tr, k) in &blended {
            samples.push(Sample {
                c,
                yaw,
                translate: tr,
                kappa: k,
            });
            let mid = yaw + 0.5 * k * DU;
            c += tr * DU * Vector2::new(mid.cos(), mid.sin());
            yaw += k * DU;
        }
        let last = samples.last().copied();
        samples.push(Sample {
            c,
            yaw,
            translate: last.map_or(0.0, |s| s.translate),
            kappa: 0.0,
        });
        Ok(Self { samples, rho })
    }

    /// Length \[m\] in `u`.
    pub fn length(&self) -> f64 {
        (self.samples.len() - 1) as f64 * DU
    }

    /// True if the route has no length (stand still).
    pub fn is_empty(&self) -> bool {
        self.samples.len() < 2
    }

    /// The samples (every [`DU`] metres; the last is the end pose).
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// Index of the sample at or before `u`.
    pub fn index(&self, u: f64) -> usize {
        ((u / DU).floor().max(0.0) as usize).min(self.samples.len() - 1)
    }

    /// Pose at `u` (clamped to the route): centre \[m\] and yaw \[rad\], linear between samples.
    pub fn pose(&self, u: f64) -> (Vector2<f64>, f64) {
        let k = self.index(u);
        let s = &self.samples[k];
        if k + 1 >= self.samples.len() {
            return (s.c, s.yaw);
        }
        let f = (u / DU - k as f64).clamp(0.0, 1.0);
        let n = &self.samples[k + 1];
        (s.c + f * (n.c - s.c), s.yaw + f * (n.yaw - s.yaw))
    }

    /// The reference twist per unit `u` at `u`: centre velocity [m/m] (world) and yaw rate
    /// [rad/m].
    pub fn rate(&self, u: f64) -> (Vector2<f64>, f64) {
        let k = self.index(u);
        let s = &self.samples[k];
        if k + 1 >= self.samples.len() {
            return (Vector2::zeros(), 0.0);
        }
        let mid = s.yaw + 0.5 * s.kappa * DU;
        (s.translate * Vector2::new(mid.cos(), mid.sin()), s.kappa)
    }

    /// The `u` in `[lo, hi]` whose pose is nearest to `(c, yaw)`: distance^2 + (rho dyaw)^2.
    pub fn project(&self, c: Vector2<f64>, yaw: f64, lo: f64, hi: f64) -> f64 {
        let (a, b) = (self.index(lo), self.index(hi.max(lo)));
        let mut best = (f64::INFINITY, a);
        for k in a..=b {
            let s = &self.samples[k];
            let dy = self.rho * wrap(yaw - s.yaw);
            let d = (s.c - c).norm_squared() + dy * dy;
            if d < best.0 {
                best = (d, k);
            }
        }
        best.1 as f64 * DU
    }
}

/// `(translate, kappa)` per sample blended by a symmetric box filter of `width` metres (each
/// sample spread over its window, which shrinks near the route's ends, so the route keeps its
/// start, its length of travel and its total turn): line-arc joins
/// get a curvature ramp, and the joins of a turn in place with the legs around it become a
/// short curve on which translation fades out while rotation fades in, so no robot's direction
/// jumps and none has to pivot there.
fn blend(raw: &[(f64, f64)], width: f64) -> Vec<(f64, f64)> {
    let half = ((width / DU) / 2.0).round() as usize;
    let n = raw.len();
    if half == 0 || n == 0 {
        return raw.to_vec();
    }
    // prefix sums for the moving averages
    let mut pre = vec![(0.0, 0.0); n + 1];
    for (j, r) in raw.iter().enumerate() {
        pre[j + 1] = (pre[j].0 + r.0, pre[j].1 + r.1);
    }
    let mut out: Vec<(f64, f64)> = (0..n)
        .map(|j| {
            let h = half.min(j).min(n - 1 - j);
            let (a, b) = (j - h, j + h + 1);
            let w = (b - a) as f64;
            ((pre[b].0 - pre[a].0) / w, (pre[b].1 - pre[a].1) / w)
        })
        .collect();
    // the shrunk windows at the ends lose (or gain) a little turn: give it back on the
    // samples that turn, in proportion, so the route's total turn is exact
    let lost: f64 = pre[n].1 - out.iter().map(|o| o.1).sum::<f64>();
    let weight: f64 = raw.iter().map(|r| r.1.abs()).sum();
    if lost.abs() > 1e-9 && weight > 0.0 {
        for (o, r) in out.iter_mut().zip(raw) {
            o.1 += lost * r.1.abs() / weight;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(wp: &[(f64, f64)], r: f64, legs: Vec<Leg>, tr: f64) -> RouteSpec {
        RouteSpec {
            start: (0.0, 0.0, 0.0),
            waypoints: wp.iter().map(|&(x, y)| Vector2::new(x, y)).collect(),
            corner_radius: r,
            legs,
            transition: tr,
            rho: 1.0,
        }
    }

    #[test]
    fn straight_line_is_exact() {
        let r = Route::new(&spec(&[(0.0, 0.0), (3.0, 0.0)], 1.0, vec![], 0.5)).unwrap();
        assert!((r.length() - 3.0).abs() < 1e-9);
        let (c, yaw) = r.pose(1.234);
        assert!((c.x - 1.234).abs() < 1e-9 && c.y.abs() < 1e-12 && yaw == 0.0);
        let (end, _) = r.pose(10.0);
        assert!((end.x - 3.0).abs() < 1e-9);
    }

    #[test]
    fn corner_becomes_an_arc_and_ends_near_the_last_waypoint() {
        for tr in [0.0, 0.6] {
            let r = Route::new(&spec(
                &[(0.0, 0.0), (4.0, 0.0), (4.0, 4.0)],
                1.5,
                vec![],
                tr,
            ))
            .unwrap();
            // 2.5 + quarter circle (2.356) + 2.5
            let want = 5.0 + 1.5 * PI / 2.0;
            assert!(
                (r.length() - want).abs() < 0.011,
                "{} vs {want}",
                r.length()
            );
            let (end, yaw) = r.pose(r.length());
            assert!((yaw - PI / 2.0).abs() < 1e-9, "turn kept exactly: {yaw}");
            // transition^2 kappa / 24 = 0.01 m, on both joins
            let tol = if tr == 0.0 { 0.005 } else { 0.03 };
            assert!(
                (end - Vector2::new(4.0, 4.0)).norm() < tol,
                "{end} (tr {tr})"
            );
            let kmax = r
                .samples()
                .iter()
                .map(|s| s.kappa.abs())
                .fold(0.0, f64::max);
            assert!(kmax <= 1.0 / 1.5 + 1e-9, "curvature limit kept: {kmax}");
            if tr > 0.0 {
                // no jump: neighbours differ by at most 1/R per window
                let jump = r
                    .samples()
                    .windows(2)
                    .map(|w| (w[1].kappa - w[0].kappa).abs())
                    .fold(0.0, f64::max);
                assert!(jump < 0.02, "curvature ramps: {jump}");
            }
        }
    }

    #[test]
    fn sharp_corner_or_zero_radius_turns_in_place() {
        // without blending: a pure turn about the corner
        let r = Route::new(&spec(
            &[(0.0, 0.0), (2.0, 0.0), (2.0, 2.0)],
            0.0,
            vec![],
            0.0,
        ))
        .unwrap();
        let turning: Vec<&Sample> = r.samples().iter().filter(|s| s.translate == 0.0).collect();
        assert!(!turning.is_empty());
        assert!(
            turning
                .iter()
                .all(|s| (s.c - Vector2::new(2.0, 0.0)).norm() < 1e-9)
        );
        // blended over 0.5 m: translation fades out and back in without a jump, the pure
        // rotation stays within transition / 4 of the corner, and the turn is kept
        let b = Route::new(&spec(
            &[(0.0, 0.0), (2.0, 0.0), (2.0, 2.0)],
            0.0,
            vec![],
            0.5,
        ))
        .unwrap();
        let steps = b
            .samples()
            .windows(2)
            .map(|w| (w[1].translate - w[0].translate).abs())
            .fold(0.0, f64::max);
        assert!(steps <= 1.0 / 51.0 + 1e-12, "translation ramps: {steps}");
        let pure: Vec<&Sample> = b.samples().iter().filter(|s| s.translate < 1e-12).collect();
        assert!(!pure.is_empty());
        assert!(
            pure.iter()
                .all(|s| (s.c - Vector2::new(2.0, 0.0)).norm() < 0.5 / 4.0 + 0.01)
        );
        let (end, yaw) = b.pose(b.length());
        // (the blended corner moves the end by a centimetre or two)
        assert!(
            (yaw - PI / 2.0).abs() < 1e-9 && (end - Vector2::new(2.0, 2.0)).norm() < 0.03,
            "{end} {yaw}"
        );
        assert!((r.length() - (4.0 + PI / 2.0)).abs() < 0.011);
        let (end, yaw) = r.pose(r.length());
        assert!((end - Vector2::new(2.0, 2.0)).norm() < 1e-9 && (yaw - PI / 2.0).abs() < 1e-9);
        // a radius that does not fit the 0.3 m legs also turns in place
        let r = Route::new(&spec(
            &[(0.0, 0.0), (0.3, 0.0), (0.3, 0.3)],
            2.0,
            vec![],
            0.0,
        ))
        .unwrap();
        assert!(r.samples().iter().any(|s| s.translate == 0.0));
    }

    #[test]
    fn legs_arc_and_turn_to() {
        let legs = vec![
            Leg::Line(1.0),
            Leg::Arc {
                radius: 1.0,
                angle: PI,
            },
            Leg::TurnTo(0.0),
            Leg::Line(1.0),
        ];
        let r = Route::new(&spec(&[], 0.0, legs, 0.0)).unwrap();
        let (end, yaw) = r.pose(r.length());
        // after the U: at (1, 2) heading -x; turn to 0 (shorter way: either, |pi|), then +x
        // each leg is a whole number of samples: within DU / 2 of its length
        assert!((end - Vector2::new(2.0, 2.0)).norm() < 0.005, "{end}");
        assert!(wrap(yaw).abs() < 1e-9);
        let e = Route::new(&spec(&[], 0.0, vec![Leg::Line(-1.0)], 0.0)).unwrap_err();
        assert!(e.to_string().contains("path.legs[0]"), "{e}");
        assert!(Route::new(&spec(&[], 0.0, vec![Leg::Line(3e4)], 0.0)).is_err());
    }

    #[test]
    fn projection_finds_u_on_lines_and_turns() {
        let r = Route::new(&spec(
            &[(0.0, 0.0), (2.0, 0.0), (2.0, 2.0)],
            0.0,
            vec![],
            0.0,
        ))
        .unwrap();
        let u = r.project(Vector2::new(1.0, 0.02), 0.0, 0.0, r.length());
        assert!((u - 1.0).abs() < 0.011, "{u}");
        // half-way through the turn at the corner
        let u = r.project(Vector2::new(2.0, 0.0), PI / 4.0, 0.0, r.length());
        assert!((u - (2.0 + PI / 4.0)).abs() < 0.011, "{u}");
    }

    #[test]
    fn wrap_is_in_range() {
        for a in [-7.0, -PI, 0.0, PI, 3.5, 100.0] {
            let w = wrap(a);
            assert!(w > -PI - 1e-12 && w <= PI + 1e-12);
            assert!(
                ((a - w) / (2.0 * PI)).fract().abs() < 1e-9
                    || ((a - w) / (2.0 * PI)).fract().abs() > 1.0 - 1e-9
            );
        }
    }
}
