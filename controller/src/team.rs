//! The rigid-formation team law: every robot's chassis follows the velocity of its own
//! attachment point on the one rigid payload.
//!
//! # Derivation
//! The payload is a rigid body; robot `i` holds it at `r_i` (payload frame, \[m\]) through a ball
//! joint on a piston fixed to its chassis centre, so (horizontally) the chassis centre *is* the
//! attachment point and the chassis yaw is free. A planar twist of the payload, centre velocity
//! `v_c` and yaw rate `omega_c`, moves attachment point `i` at
//!
//! `p_i' = v_c + omega_c J R(psi) r_i`     (`J` = +90 deg rotation),
//!
//! so a skid-steer robot (which cannot move sideways) can carry its share without skidding only
//! if its heading is aligned with `p_i'` and its speed is `|p_i'|`: `theta_i = atan2(p_i')`,
//! `v_i = |p_i'|`, `omega_i = d theta_i / dt`. Where `|p_i'|` is small (the point is near the
//! instantaneous centre of rotation) the robot pivots in place to the direction the point will
//! move in. A robot may also drive backwards (heading `atan2(p_i') + pi`) when that is the nearer
//! alignment: reversing is not slip.
//!
//! The route ([`crate::path::Route`]) gives `P(u)` and the twist per unit `u`
//! `(c'(u), psi'(u))`; the reference advances at `u' = s`. Per robot the point direction per unit
//! `u` is `d_i(u) = c'(u) + psi'(u) J R(psi(u)) r_i`.
//!
//! ## Feedback
//! The team's pose is estimated from the robots' positions by a least-squares rigid fit of the
//! slots `r_i` (2-D Kabsch: yaw `= atan2(sum r_i x q_i, sum r_i . q_i)` over centred points). Pose
//! error `e = P(u) - P_est` (centre and yaw) corrects the whole team's twist, so robots never
//! fight each other: `v_c = s c'(u) + k_pose e_c`, `omega_c = s psi'(u) + k_yaw e_psi`. Each
//! robot adds its own formation error `e_i` (its slot on the estimated payload minus its
//! position) with `k_formation`, to its speed only: the commanded point velocity is
//! `w_i = v_c + omega_c J R r_i + k_f e_i`, `v_i = w_i . h_i` (the component along the
//! heading). The heading target is the direction of the rigid part,
//! `max(s, s_min) d_i + (v_c - s c') + (omega_c - s psi') J R r_i` (dominated by the route's
//! direction even while the reference waits): a robot turned against the rigid payload to
//! close its own slot error would only push the others (and the payload slides on its plates).
//! `omega_i = s d theta_i/du + k_heading (theta_i* - theta_i)`; a robot more than `align_stop`
//! off its target has its speed faded out (zero at twice that): it pivots first.
//!
//! ## Speed
//! The reference speed `s` is planned per sample along the route: at most the route's speed,
//! at most `omega_max / |d theta_i/du|` and `wheel_max / (|d_i| + |d theta_i/du| W/2)` for every
//! robot (a skid-steer side's rim speed is `|v| + |omega| W/2`), zero where some robot's direction
//! jumps (a turn in place begins or ends), then limited by `accel` forwards and backwards (it
//! stops at the end). While running, `s` rises at most by `accel` per second and is scaled by two
//! gates in `[0, 1]`: heading (every robot whose point moves must be within `align_go` of its
//! target; at `align_stop` the reference waits while the robots pivot) and lag (the reference
//! waits for a team more than `lag_go` behind it, stopping at `lag_stop`), and formation (a
//! robot 2 cm or more from its seat on the estimated payload, blocked or slipping, slows the
//! whole team, pose feedback included, to a stop at 4 cm; a robot's seat is its slot plus the
//! part of its offset beyond 2 cm, adopted over [`SEAT_TIME`] while the team drives and at most
//! [`SEAT_MAX`]: a plate that slid on the payload is not waited for). Pose feedback is capped at half the
//! route's speed. So the reference never
//! runs away from a team that cannot follow, and a team that makes no progress is seen as
//! stalled ([`Team::stalled_for`]).

use crate::path::{DU, Route, wrap};
use nalgebra::{Rotation2, Vector2};

/// What held the reference speed down at the last update: the smallest of the law's gates (or
/// the speed cap), with the value that set it. A stall names it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Hold {
    /// Nothing: the reference ran at its planned speed.
    #[default]
    Nothing,
    /// The heading gate: robot `robot` (0-based) was `error_rad` off its heading target.
    Heading {
        /// Robot index (0-based).
        robot: usize,
        /// Heading error \[rad\].
        error_rad: f64,
        /// The gate's value \[1\] (0 = the reference waits).
        gate: f64,
    },
    /// The lag gate: the team was `lag_m` behind the reference.
    Lag {
        /// Lag \[m\].
        lag_m: f64,
        /// The gate's value \[1\].
        gate: f64,
    },
    /// The formation gate: a robot was `error_m` from its seat on the estimated payload (its
    /// slot plus what the law adopted of a slid plate's offset, at most [`SEAT_MAX`]).
    Formation {
        /// Largest seat error \[m\].
        error_m: f64,
        /// The gate's value \[1\].
        gate: f64,
    },
    /// The speed cap (a governor's) below the planned speed.
    SpeedCap {
        /// The cap [m/s].
        cap_m_s: f64,
    },
}

impl std::fmt::Display for Hold {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Hold::Nothing => write!(f, "no gate (the reference ran at its planned speed)"),
            Hold::Heading {
                robot,
                error_rad,
                gate,
            } => write!(
                f,
                "the heading gate at {gate:.2}: robot {} was {:.1} deg off its heading target",
                robot + 1,
                error_rad.to_degrees()
            ),
            Hold::Lag { lag_m, gate } => write!(
                f,
                "the lag gate at {gate:.2}: the team was {lag_m:.3} m behind the reference"
            ),
            Hold::Formation { error_m, gate } => write!(
                f,
                "the formation gate at {gate:.2}: a robot was {:.1} cm from its seat on the payload (its slot, plus with a compliant stage up to {:.1} cm adopted of a slid plate: blocked or slipping)",
                error_m * 100.0,
                SEAT_MAX * 100.0
            ),
            Hold::SpeedCap { cap_m_s } => {
                write!(f, "the speed cap: {cap_m_s:.4} m/s (the governor)")
            }
        }
    }
}

/// Settings of the rigid-formation law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeamConfig {
    /// Route speed [m/s] (in `u`).
    pub speed: f64,
    /// Acceleration limit of the reference [m/s^2].
    pub accel: f64,
    /// Robot yaw-rate limit [rad/s].
    pub omega_max: f64,
    /// Rim-speed limit of a skid-steer side [m/s].
    pub wheel_max: f64,
    /// Effective track width (geometric x track factor) \[m\].
    pub track: f64,
    /// Team pose gain [1/s].
    pub k_pose: f64,
    /// Team yaw gain [1/s].
    pub k_yaw: f64,
    /// Per-robot formation gain [1/s].
    pub k_formation: f64,
    /// Heading gain [1/s].
    pub k_heading: f64,
    /// Heading error below which the reference runs at full speed \[rad\].
    pub align_go: f64,
    /// Heading error at which the reference waits \[rad\].
    pub align_stop: f64,
    /// Lag behind the reference below which it runs at full speed \[m\].
    pub lag_go: f64,
    /// Lag at which the reference waits \[m\].
    pub lag_stop: f64,
    /// Distance of the centre to the route's end at which it counts as reached \[m\].
    pub goal_tolerance: f64,
    /// Admittance: velocity a robot yields per newton it pushes the payload with [m/(s N)].
    pub compliance: f64,
    /// Time constant of the low-pass filter on the force the admittance yields to \[s\] (a
    /// force sensor's bandwidth; 0 = the raw force of each update). Yielding to the raw
    /// constraint force closes a loop through the stiff payload coupling within one update:
    /// with the plant's step refined it rang at the update rate (signs alternating every 2 ms,
    /// 6-16 N at 0.5 ms where 1 ms showed 0.1 N; measured on heightmap).
    pub compliance_time: f64,
    /// Stage centring gain [1/s]: with a compliant stage under the plates
    /// ([`Team::set_stage`]), each chassis' speed along its heading adds this much per metre
    /// of the stage's deflection (so its stage stays off its end stops; across the heading
    /// see `k_stage_steer`).
    pub k_stage: f64,
    /// Stage steering gain [1/s]: the sideways velocity per metre of the stage's deflection
    /// across the direction of motion that turns a robot's heading target towards its plate
    /// (at most 5 deg).
    pub k_stage_steer: f64,
    /// With a compliant stage: adopt a slid plate's offset as the robot's seat (see
    /// [`SEAT_DEADBAND`]); false keeps every robot's slot as it is (the formation gate then
    /// judges the raw offset, as on rigid rods). Default true.
    pub seats: bool,
    /// With a compliant stage: subtract each ball joint's swing over its chassis from the
    /// chassis command (see [`Team::set_ball_offset`]); false drives the chassis as on rigid
    /// rods. Default true.
    pub ball_feedforward: bool,
}

impl Default for TeamConfig {
    fn default() -> Self {
        Self {
            speed: 0.08,
            accel: 0.05,
            omega_max: 0.6,
            wheel_max: 0.3,
            track: 0.22,
            k_pose: 0.5,
            k_yaw: 0.5,
            k_formation: 0.5,
            k_heading: 2.0,
            align_go: 3f64.to_radians(),
            align_stop: 10f64.to_radians(),
            lag_go: 0.10,
            lag_stop: 0.25,
            goal_tolerance: 0.05,
            compliance: 2e-3,
            compliance_time: COMPLIANCE_TIME,
            k_stage: 1.0,
            k_stage_steer: 0.2,
            seats: true,
            ball_feedforward: true,
        }
    }
}

/// A robot's pose: position \[m\] and heading \[rad\], world frame.
pub use crate::formation::Pose;

/// Commands and status of one update.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TeamStatus {
    /// Reference progress `u` \[m\].
    pub reference_m: f64,
    /// The team's progress (its estimated pose projected on the route) \[m\].
    pub progress_m: f64,
    /// Reference speed `s` [m/s].
    pub speed: f64,
    /// Planned speed at the team's progress [m/s] (the route's own limits, no gates).
    pub planned_speed: f64,
    /// Largest distance of a robot from its slot on the estimated payload \[m\] (from its slot:
    /// with a compliant stage the formation gate judges the distance from its seat instead,
    /// [`Hold::Formation`]).
    pub formation_error_m: f64,
    /// Estimated payload centre \[m\] and yaw \[rad\].
    pub estimate: Pose,
    /// True once the team reached the end of the route (final).
    pub done: bool,
}

/// The team law's state.
#[derive(Debug, Clone, PartialEq)]
pub struct Team {
    route: Route,
    cfg: TeamConfig,
    slots: Vec<Vector2<f64>>,
    plan: Vec<f64>,
    u: f64,
    s: f64,
    progress: f64,
    best: (f64, f64),
    reverse: Vec<bool>,
    formation: f64,
    done: bool,
    /// Cap on the reference speed [m/s] (a speed governor's; infinite: none).
    speed_cap: f64,
    /// Per-robot working values of one update (kept to reuse the allocation).
    scratch: Vec<(f64, Vector2<f64>, Vector2<f64>, f64)>,
    /// What held the reference at the last update (diagnostic; not part of the state).
    hold: Hold,
    /// The last gate (or cap) that held the reference and when \[s\] (diagnostic, as `hold`).
    last_hold: Option<(Hold, f64)>,
    /// Each robot's compliant-stage deflection \[m\], world frame (where its plate holds the
    /// payload less its ball joint); empty: no stage.
    stage: Vec<Vector2<f64>>,
    /// Each robot's filtered coupling force \[N\], world frame (the admittance's input).
    force: Vec<Vector2<f64>>,
    /// Each robot's adopted seat \[m\], payload frame: the part of its offset from its slot
    /// beyond [`SEAT_DEADBAND`] that the law has taken as where its plate now holds the payload
    /// (see [`SEAT_TIME`]).
    seat: Vec<Vector2<f64>>,
    /// Each robot's ball joint less its chassis centre \[m\], world frame, as last given by
    /// [`Team::set_ball_offset`] (NaN: none yet), and the one the last update used.
    offset: Vec<Vector2<f64>>,
    offset_used: Vec<Vector2<f64>>,
    /// Each robot's filtered rate of that offset [m/s] (the feed-forward's input).
    offset_rate: Vec<Vector2<f64>>,
}

/// Time constant of the filter on the rate of each ball joint's offset from its chassis \[s\]
/// (see [`Team::set_ball_offset`]).
pub const OFFSET_RATE_TIME: f64 = 0.1;

/// The default [`TeamConfig::compliance_time`] \[s\].
pub const COMPLIANCE_TIME: f64 = 0.05;

/// A robot's offset from its slot up to which the law keeps its slot as it is \[m\] (the
/// formation gate starts closing here). Beyond it, while a team on compliant stages drives
/// ([`Team::set_stage`]; on rigid rods never), the law adopts the
/// rest of the offset as the robot's seat on the payload (time constant [`SEAT_TIME`], at most
/// [`SEAT_MAX`]): a plate that slid on the payload holds it where it now is, and nothing but
/// sliding it back could close that offset, which a skid-steer standing still cannot do across
/// its heading. Without this, a braked start-up (the rigid rod: the light plate slides 3-4 cm
/// while the payload levels on rough ground) left the formation gate nearly shut (issue 24:
/// with the stage and its brake but no seats, 10 of 24 runs on 12 windows of real topography
/// did not complete, 8 of them crawling out of time).
pub const SEAT_DEADBAND: f64 = 0.02;
/// Time constant of the seat's adoption \[s\] (well inside the stall detector's 15 s).
pub const SEAT_TIME: f64 = 2.0;
/// The most the law adopts as a robot's seat \[m\]: a robot still held back past
/// `SEAT_DEADBAND + SEAT_MAX` plus the formation gate's 2 cm (7.5 cm: blocked, not a slid
/// plate) stops the team before its plate reaches half the plate's width (8 cm, where the plant
/// stops the run `payload_sliding`). (2.5 cm until 2026-12-25: plates that slid 5-6 cm in
/// start-up on the suite's real ground, and stayed there, then kept the gate half shut for the
/// whole route: three runs of four and six robots out of time at speed ratios 0.31-0.55.)
pub const SEAT_MAX: f64 = 0.035;

impl Team {
    /// The law for robots at `slots` (payload frame \[m\]) along `route`.
    pub fn new(route: Route, slots: &[(f64, f64)], cfg: TeamConfig) -> Self {
        let slots: Vec<Vector2<f64>> = slots.iter().map(|&(x, y)| Vector2::new(x, y)).collect();
        let plan = plan_speed(&route, &slots, &cfg);
        let n = slots.len();
        Self {
            reverse: vec![false; slots.len()],
            route,
            cfg,
            slots,
            plan,
            u: 0.0,
            s: 0.0,
            progress: 0.0,
            best: (0.0, 0.0),
            formation: 0.0,
            done: false,
            speed_cap: f64::INFINITY,
            scratch: Vec::new(),
            hold: Hold::Nothing,
            last_hold: None,
            stage: Vec::new(),
            force: vec![Vector2::zeros(); n],
            seat: vec![Vector2::zeros(); n],
            offset: vec![Vector2::repeat(f64::NAN); n],
            offset_used: vec![Vector2::repeat(f64::NAN); n],
            offset_rate: vec![Vector2::zeros(); n],
        }
    }

    /// Each robot's compliant-stage deflection \[m\], world frame (where its plate holds the
    /// payload less its ball joint), for the next updates; empty: no stage. The robots' poses
    /// given to [`Team::update`] are then where the plates hold the payload.
    pub fn set_stage(&mut self, stage: &[Vector2<f64>]) {
        self.stage.clear();
        self.stage.extend_from_slice(stage);
    }

    /// Each robot's ball joint less its chassis centre \[m\], world frame, for the next update
    /// (the robots' poses given to [`Team::update`] are their ball joints, or plates). A chassis
    /// that pitches or rolls swings its ball joint (0.3 m up, 10 deg: 5 cm) while its wheels
    /// stand; the law subtracts the offset's rate (filtered over [`OFFSET_RATE_TIME`]) from what
    /// it commands the chassis, so the ball stays on its path instead of dragging the plate
    /// until the formation feedback catches up (feed-forward, not lag). Used with a compliant
    /// stage ([`Team::set_stage`]); on rigid rods, or never given: no feed-forward (on rigid
    /// rods it was measured to change no outcome: the swing that slides a plate is across the
    /// heading, where a skid-steer cannot follow).
    pub fn set_ball_offset(&mut self, offset: &[Vector2<f64>]) {
        for (o, n) in self.offset.iter_mut().zip(offset) {
            *o = *n;
        }
    }

    /// Cap the reference speed at `cap` [m/s] from the next update on (a governor's; NaN or
    /// infinite: no cap). The cap may stop the team (0); it is not part of [`Team::state`].
    pub fn set_speed_cap(&mut self, cap: f64) {
        self.speed_cap = if cap >= 0.0 { cap } else { f64::INFINITY };
    }

    /// The route.
    pub fn route(&self) -> &Route {
        &self.route
    }

    /// The planned speed per sample [m/s].
    pub fn plan(&self) -> &[f64] {
        &self.plan
    }

    /// Planned speed at `u` [m/s].
    pub fn planned_at(&self, u: f64) -> f64 {
        self.plan[self.route.index(u).min(self.plan.len() - 1)]
    }

    /// True once the team reached the end.
    pub fn done(&self) -> bool {
        self.done
    }

    /// The law's dynamic state as plain numbers (reference, speed, progress, stall clock,
    /// formation error, done, then each robot's reversing flag, then each robot's filtered
    /// coupling force x, y, then each robot's seat x, y, then each robot's ball offset as the
    /// last update used it x, y and its filtered rate x, y), for FMU state save/restore.
    pub fn state(&self) -> Vec<f64> {
        let mut v = vec![
            self.u,
            self.s,
            self.progress,
            self.best.0,
            self.best.1,
            self.formation,
            if self.done { 1.0 } else { 0.0 },
        ];
        v.extend(self.reverse.iter().map(|&r| if r { 1.0 } else { 0.0 }));
        v.extend(self.force.iter().flat_map(|f| [f.x, f.y]));
        v.extend(self.seat.iter().flat_map(|a| [a.x, a.y]));
        v.extend(self.offset_used.iter().flat_map(|a| [a.x, a.y]));
        v.extend(self.offset_rate.iter().flat_map(|a| [a.x, a.y]));
        v
    }

    /// How many numbers [`Team::state`] returns for a team of `robots`.
    pub fn state_len(robots: usize) -> usize {
        7 + 9 * robots
    }

    /// Restore what [`Team::state`] returned (for the same route and robots).
    pub fn set_state(&mut self, x: &[f64]) -> Result<(), String> {
        let n = Self::state_len(self.reverse.len());
        let robots = self.reverse.len();
        let base = 7 + 5 * robots;
        // (the used offsets are NaN before the first offset was given; everything else finite)
        let (used, rates) = x.split_at(x.len().min(base + 2 * robots));
        if x.len() != n
            || used[..base].iter().any(|v| !v.is_finite())
            || used[base..].iter().any(|v| v.is_infinite())
            || rates.iter().any(|v| !v.is_finite())
        {
            return Err(format!(
                "team state: {} finite numbers expected, got {}",
                n,
                x.len()
            ));
        }
        self.u = x[0].clamp(0.0, self.route.length());
        self.s = x[1];
        self.progress = x[2];
        self.best = (x[3], x[4]);
        self.formation = x[5];
        self.done = x[6] != 0.0;
        for (r, v) in self.reverse.iter_mut().zip(&x[7..]) {
            *r = *v != 0.0;
        }
        for (f, v) in self.force.iter_mut().zip(x[7 + robots..].chunks_exact(2)) {
            *f = Vector2::new(v[0], v[1]);
        }
        for (a, v) in self
            .seat
            .iter_mut()
            .zip(x[7 + 3 * robots..].chunks_exact(2))
        {
            *a = Vector2::new(v[0], v[1]);
        }
        for (a, v) in self.offset_used.iter_mut().zip(x[base..].chunks_exact(2)) {
            *a = Vector2::new(v[0], v[1]);
        }
        for (a, v) in self
            .offset_rate
            .iter_mut()
            .zip(x[base + 2 * robots..].chunks_exact(2))
        {
            *a = Vector2::new(v[0], v[1]);
        }
        Ok(())
    }

    /// Follow each robot's seat over `dt` \[s\] towards the part of its offset from its slot
    /// (payload frame, the estimate at `ce`, `re`) beyond [`SEAT_DEADBAND`], at most
    /// [`SEAT_MAX`]; returns the largest distance of a robot from its seat \[m\].
    fn adopt_seats(
        &mut self,
        robots: &[Pose],
        ce: Vector2<f64>,
        re: Rotation2<f64>,
        dt: f64,
    ) -> f64 {
        let b = dt / (SEAT_TIME + dt);
        let mut worst = 0.0f64;
        for ((r, p), a) in self.slots.iter().zip(robots).zip(self.seat.iter_mut()) {
            let off = re.inverse() * (Vector2::new(p.x, p.y) - ce) - r;
            // a non-finite pose is skipped (it would stay in the seat for good)
            if !(off.x.is_finite() && off.y.is_finite()) {
                continue;
            }
            let beyond = off * (1.0 - SEAT_DEADBAND / off.norm().max(SEAT_DEADBAND));
            *a += b * (beyond - *a);
            if a.norm() > SEAT_MAX {
                *a *= SEAT_MAX / a.norm();
            }
            worst = worst.max((off - *a).norm());
        }
        worst
    }

    /// Seconds since the team's progress last grew by 2 cm, at time `t` \[s\].
    pub fn stalled_for(&self, t: f64) -> f64 {
        t - self.best.1
    }

    /// What held the reference speed down at the last update (named by a stall).
    pub fn holding(&self) -> Hold {
        self.hold
    }

    /// The last gate (or speed cap) that held the reference, and the time \[s\] of that update
    /// (`None`: nothing has held it yet): what to name when a team that made no progress was
    /// held by nothing at the very last update.
    pub fn last_held(&self) -> Option<(Hold, f64)> {
        self.last_hold
    }

    /// Restart the stall clock at `t` (when the team is told to go).
    pub fn start_clock(&mut self, t: f64) {
        self.best = (self.progress, t);
    }

    /// Least-squares rigid fit of the slots to the robots' positions: payload centre and yaw.
    pub fn estimate(&self, robots: &[Pose]) -> Pose {
        let n = robots.len().min(self.slots.len());
        if n == 0 {
            return Pose::default();
        }
        let q = robots[..n].iter().map(|p| Vector2::new(p.x, p.y));
        let qm = q.clone().sum::<Vector2<f64>>() / n as f64;
        let rm = self.slots[..n].iter().sum::<Vector2<f64>>() / n as f64;
        let (mut cross, mut dot) = (0.0, 0.0);
        for (r, p) in self.slots[..n].iter().zip(q) {
            let (a, b) = (r - rm, p - qm);
            cross += a.perp(&b);
            dot += a.dot(&b);
        }
        let yaw = if n >= 2 && cross.hypot(dot) > 1e-12 {
            cross.atan2(dot)
        } else {
            robots[0].yaw
        };
        let c = qm - Rotation2::new(yaw) * rm;
        Pose {
            x: c.x,
            y: c.y,
            yaw,
        }
    }

    /// Measure the team at `robots` at time `t` \[s\] without commanding it: its estimated pose,
    /// progress along the route and formation error (the stall clock runs). For laws of
    /// their own (the leader-follower law), whose progress is measured the same way.
    pub fn observe(&mut self, robots: &[Pose], t: f64) -> TeamStatus {
        let est = self.measure(robots, t);
        self.u = self.progress;
        TeamStatus {
            reference_m: self.u,
            progress_m: self.progress,
            speed: 0.0,
            planned_speed: self.planned_at(self.progress),
            formation_error_m: self.formation,
            estimate: est,
            done: self.done,
        }
    }

    /// Mark the route as done (a law of its own decided it).
    pub fn finish(&mut self) {
        self.done = true;
    }

    fn measure(&mut self, robots: &[Pose], t: f64) -> Pose {
        let est = self.estimate(robots);
        let ce = Vector2::new(est.x, est.y);
        let len = self.route.length();
        // the team's progress: nearest pose near the reference (a figure eight crosses itself)
        let lo = (self.progress - 0.5).max(0.0);
        let hi = (self.u + 0.5).min(len);
        self.progress = self.route.project(ce, est.yaw, lo, hi);
        if self.progress > self.best.0 + 0.02 {
            self.best = (self.progress, t);
        }
        let re = Rotation2::new(est.yaw);
        self.formation = 0.0;
        for (r, p) in self.slots.iter().zip(robots) {
            self.formation = self
                .formation
                .max((ce + re * r - Vector2::new(p.x, p.y)).norm());
        }
        est
    }

    /// Commands `(v, omega)` [m/s, rad/s] for every robot at `robots` into `out`, advancing the
    /// reference by `dt` \[s\] at time `t` \[s\]; `forces` are the horizontal forces \[N\] (world
    /// frame) each robot pushes the payload with (empty: none measured); `go` = false holds the
    /// team (the reference waits).
    pub fn update(
        &mut self,
        robots: &[Pose],
        forces: &[Vector2<f64>],
        go: bool,
        t: f64,
        dt: f64,
        out: &mut Vec<(f64, f64)>,
    ) -> TeamStatus {
        let cfg = self.cfg;
        let est = self.measure(robots, t);
        let ce = Vector2::new(est.x, est.y);
        let re = Rotation2::new(est.yaw);
        let formation = self.formation;
        let len = self.route.length();
        let (cref, yref) = self.route.pose(self.u);
        if !self.done && !self.route.is_empty() && self.u >= len - 1e-9 {
            let (cend, yend) = self.route.pose(len);
            if (cend - ce).norm() < cfg.goal_tolerance
                && wrap(yend - est.yaw).abs() < 2f64.to_radians()
            {
                self.done = true;
            }
        }
        let status = |s: &Self, speed| TeamStatus {
            reference_m: s.u,
            progress_m: s.progress,
            speed,
            planned_speed: s.planned_at(s.progress),
            formation_error_m: formation,
            estimate: est,
            done: s.done,
        };
        // the admittance's force, low-passed (backward Euler: stable for any update step)
        let a = if cfg.compliance_time > 0.0 {
            dt / (cfg.compliance_time + dt)
        } else {
            1.0
        };
        for (i, f) in self.force.iter_mut().enumerate() {
            let raw = forces.get(i).copied().unwrap_or_else(Vector2::zeros);
            // a non-finite sample is skipped (it would stay in the filter for good)
            if raw.x.is_finite() && raw.y.is_finite() {
                *f += a * (raw - *f);
            }
        }
        // the ball joints' offsets from their chassis: rate, low-passed (a first sample, a
        // non-finite one or an update of no length leaves the rate as it is)
        let c = dt / (OFFSET_RATE_TIME + dt);
        for ((prev, now), rate) in self
            .offset_used
            .iter_mut()
            .zip(&self.offset)
            .zip(self.offset_rate.iter_mut())
        {
            let ok = |v: &Vector2<f64>| v.x.is_finite() && v.y.is_finite();
            if ok(prev) && ok(now) && dt > 0.0 {
                *rate += c * ((*now - *prev) / dt - *rate);
            }
            if ok(now) {
                *prev = *now;
            }
        }
        out.clear();
        if !go || self.done || self.route.is_empty() {
            out.resize(robots.len(), (0.0, 0.0));
            self.s = 0.0;
            return status(self, 0.0);
        }
        let (dc, dpsi) = self.route.rate(self.u);
        // each robot's seat: the part of its offset from its slot (payload frame) beyond the
        // dead band, adopted slowly and bounded (a plate that slid stays where it slid to)
        // (with a compliant stage only: on rigid rods the law is as it was, and a slid plate
        // holds the team by the formation gate, a stall rather than a plate driven off)
        // (rigid rods: no seats, the formation error itself, bit for bit as before seats existed)
        let staged = !self.stage.is_empty();
        let seated = if staged && cfg.seats {
            self.adopt_seats(robots, ce, re, dt)
        } else {
            formation
        };
        // the twist's feedback part (world frame): team pose error, then per robot its seat
        // a robot that cannot follow (blocked, slipping) opens the formation: the whole team
        // then waits, pose feedback included, rather than push the payload off its plate
        let g_form = ((0.04 - seated) / 0.02).clamp(0.0, 1.0);
        // pose feedback, at most half the route's speed
        let cap = |v: Vector2<f64>, m: f64| if v.norm() > m { v * (m / v.norm()) } else { v };
        let fb_c = g_form * cap(cfg.k_pose * (cref - ce), 0.5 * cfg.speed);
        let fb_yaw = g_form
            * (cfg.k_yaw * wrap(yref - est.yaw)).clamp(
                -0.5 * cfg.speed / self.route.rho,
                0.5 * cfg.speed / self.route.rho,
            );
        let rot_ref = Rotation2::new(yref);
        let (dc2, dpsi2) = self.route.rate(self.u + DU);
        let (_, yref2) = self.route.pose(self.u + DU);
        let rot_ref2 = Rotation2::new(yref2);
        let s_dir = self.s.max(0.5 * cfg.speed);
        let at_stop = self.planned_at(self.u) < 1e-9;
        let mut worst_align = 0.0f64;
        let mut worst_robot = 0;
        // per robot: heading error, feedback velocity, direction per unit u, heading rate per u
        let mut targets = std::mem::take(&mut self.scratch);
        targets.clear();
        for (i, (r, p)) in self.slots.iter().zip(robots).enumerate() {
            let rr = re * (r + self.seat[i]);
            let d_here = dc + dpsi * perp(rot_ref * r);
            let d2 = dc2 + dpsi2 * perp(rot_ref2 * r);
            // the direction jumps here (a turn in place begins or ends; the plan stops the
            // reference at such a sample): steer for the next leg's direction already, so the
            // robots pivot while the reference waits, and feed no rate forward across the jump
            let jump = d_here.norm() > 1e-3
                && d2.norm() > 1e-3
                && wrap(d2.y.atan2(d2.x) - d_here.y.atan2(d_here.x)).abs() > 2f64.to_radians()
                || (d_here.norm() > 0.1) != (d2.norm() > 0.1);
            let d = if jump && at_stop { d2 } else { d_here };
            let e_i = cfg.k_formation * (ce + rr - Vector2::new(p.x, p.y));
            // the team's correction is one rigid twist (robots cannot fight over it); the
            // robot's own slot error only sets its speed along its heading, never its heading
            // (turning a robot against the rigid payload only pushes the others)
            // admittance: yield to the force this robot pushes the payload with
            let yield_v = -cfg.compliance * self.force[i];
            let team_fb = fb_c + fb_yaw * perp(rr);
            let mut fb = team_fb + e_i + yield_v;
            let q = bounded_turn(s_dir * d + team_fb, d);
            // the chassis follows its plate: the stage's deflection, closed by speed along the
            // heading and by heading across it (the heading target turned towards the plate, at
            // most `STAGE_STEER`; the heading gate judges that target)
            let mut steer = 0.0;
            if let Some(st) = self.stage.get(i) {
                fb += cfg.k_stage * st;
                if q.norm() > 1e-6 {
                    // the deflection across the direction of motion, as a sideways velocity
                    let n = perp(q / q.norm());
                    // against the route's speed, not the reference's: a slowing reference
                    // must not turn the heading target further (the heading gate would slow
                    // it more, down to a dead stop within a few updates)
                    steer = (cfg.k_stage_steer * st.dot(&n))
                        .atan2(q.norm().max(cfg.speed))
                        .clamp(-STAGE_STEER, STAGE_STEER);
                }
            }
            let here = p.yaw;
            let mut target = if q.norm() > 1e-6 {
                q.y.atan2(q.x)
            } else {
                here
            };
            // drive backwards when that is the nearer alignment (with 20 deg of hysteresis)
            let fwd = wrap(target - here).abs();
            let back = wrap(target + std::f64::consts::PI - here).abs();
            if self.reverse[i] {
                if fwd + 20f64.to_radians() < back {
                    self.reverse[i] = false;
                }
            } else if back + 20f64.to_radians() < fwd {
                self.reverse[i] = true;
            }
            if self.reverse[i] {
                target += std::f64::consts::PI;
            }
            let err = if steer == 0.0 {
                wrap(target - here)
            } else {
                wrap(target + steer - here)
            };
            // points that barely move (near the centre of rotation) need no alignment
            if d.norm() > 0.1 && err.abs() > worst_align {
                worst_align = err.abs();
                worst_robot = i;
            }
            let dtheta = if !jump && d.norm() > 1e-3 && d2.norm() > 1e-3 {
                wrap(d2.y.atan2(d2.x) - d.y.atan2(d.x)) / DU
            } else {
                0.0
            };
            targets.push((err, fb, d, dtheta));
        }
        let gate = |x: f64, go: f64, stop: f64| ((stop - x) / (stop - go)).clamp(0.0, 1.0);
        let lag = (self.u - self.progress).max(0.0);
        let (g_align, g_lag) = (
            gate(worst_align, cfg.align_go, cfg.align_stop),
            gate(lag, cfg.lag_go, cfg.lag_stop),
        );
        let g = g_align.min(g_lag).min(g_form);
        let creep = 0.1 * cfg.speed;
        let planned = self.planned_at(self.u).max(creep);
        let want = (planned * g).min(self.speed_cap);
        self.hold = if g >= 1.0 && self.speed_cap >= planned {
            Hold::Nothing
        } else if self.speed_cap < planned * g {
            Hold::SpeedCap {
                cap_m_s: self.speed_cap,
            }
        } else if g == g_align {
            Hold::Heading {
                robot: worst_robot,
                error_rad: worst_align,
                gate: g_align,
            }
        } else if g == g_lag {
            Hold::Lag {
                lag_m: lag,
                gate: g_lag,
            }
        } else {
            Hold::Formation {
                error_m: seated,
                gate: g_form,
            }
        };
        if self.hold != Hold::Nothing {
            self.last_hold = Some((self.hold, t));
        }
        self.s = want.min(self.s + cfg.accel * dt).max(0.0);
        let s = self.s;
        for ((p, &(err, fb, d, ff)), rate) in robots.iter().zip(&targets).zip(&self.offset_rate) {
            // the chassis moves so that its ball joint moves as asked: less the ball's own
            // swing over the chassis
            let w = if staged && cfg.ball_feedforward {
                s * d + fb - rate
            } else {
                s * d + fb
            };
            let h = Vector2::new(p.yaw.cos(), p.yaw.sin());
            // a robot far off its heading target pivots first: driving along a wrong heading
            // only pushes the payload sideways
            let aligned = gate(err.abs(), cfg.align_stop, 2.0 * cfg.align_stop);
            let v = (aligned * w.dot(&h)).clamp(-cfg.wheel_max, cfg.wheel_max);
            let omega = (s * ff + cfg.k_heading * err).clamp(-cfg.omega_max, cfg.omega_max);
            out.push((v, omega));
        }
        self.scratch = targets;
        self.u = (self.u + s * dt).min(len);
        status(self, s)
    }
}

/// The most a robot's heading target turns to follow its plate on a compliant stage \[rad\].
const STAGE_STEER: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// The most the team's pose feedback turns a robot's direction of motion away from the
/// route's \[rad\] (see the private `bounded_turn`).
pub const FEEDBACK_TURN: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// The direction of motion `q` (the route's `d` per unit of progress plus the team's pose
/// feedback) turned back to within [`FEEDBACK_TURN`] of `d`, its length kept; `q` as it is
/// where `d` is short (a point near the centre of rotation) or `q` points more than 90 deg
/// away from `d` (the team backs up to its reference).
///
/// Why: the feedback is at most half the route's speed while the reference's own part slows
/// to that when a gate holds it, so a team that yawed a few degrees turned the light robot's
/// heading target 30-90 deg off the route (measured on the campaign's 4 cm ground, seed 7: with the
/// payload 2-4 deg off its yaw, robot 1's heading error swung between 10 and 95 deg for the
/// 15 s the team stood before it stalled); the heading gate then held the
/// reference and the robots pivoted in place, which yawed the payload more (stalls, plates
/// at their stops, `payload_sliding`). Bounded, the heading gate judges only what the route
/// and the stage ask, and the team corrects its pose while it drives.
///
/// Known edge: the rule is discontinuous at 90 deg (89.9 deg is turned back to 5 deg, 90.1 deg
/// passes), so a correction crossing 90 deg moves the heading target by up to 85 deg at once.
fn bounded_turn(q: Vector2<f64>, d: Vector2<f64>) -> Vector2<f64> {
    if d.norm() <= 0.1 || q.norm() <= 1e-6 {
        return q;
    }
    let ang = wrap(q.y.atan2(q.x) - d.y.atan2(d.x));
    if ang.abs() <= FEEDBACK_TURN || ang.abs() >= std::f64::consts::FRAC_PI_2 {
        return q;
    }
    Rotation2::new(ang.clamp(-FEEDBACK_TURN, FEEDBACK_TURN)) * (d / d.norm()) * q.norm()
}

/// `J v`: `v` turned by +90 deg.
fn perp(v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

/// The planned reference speed per sample (see the module docs).
fn plan_speed(route: &Route, slots: &[Vector2<f64>], cfg: &TeamConfig) -> Vec<f64> {
    let smp = route.samples();
    let n = smp.len();
    let dir = |k: usize, r: &Vector2<f64>| {
        let (dc, dpsi) = route.rate(k as f64 * DU + 0.5 * DU);
        dc + dpsi * perp(Rotation2::new(smp[k].yaw) * r)
    };
    let mut plan = vec![cfg.speed; n];
    if n == 0 {
        return plan;
    }
    for (k, slot_limit) in plan.iter_mut().enumerate().take(n.saturating_sub(1)) {
        let mut lim = cfg.speed;
        for r in slots {
            let d = dir(k, r);
            let dn = d.norm();
            let dth = if k + 1 < n - 1 {
                let d2 = dir(k + 1, r);
                if dn > 1e-3 && d2.norm() > 1e-3 {
                    let a = wrap(d2.y.atan2(d2.x) - d.y.atan2(d.x));
                    if a.abs() > 5f64.to_radians() || (d2.norm() - dn).abs() > 0.5 {
                        // a jump in direction or speed: stop here and pivot
                        lim = 0.0;
                    }
                    a.abs() / DU
                } else {
                    if (dn > 0.1) != (d2.norm() > 0.1) {
                        lim = 0.0;
                    }
                    0.0
                }
            } else {
                0.0
            };
            if dth > 0.0 {
                lim = lim.min(cfg.omega_max / dth);
            }
            let rim = dn + dth * cfg.track / 2.0;
            if rim > 1e-9 {
                lim = lim.min(cfg.wheel_max / rim);
            }
        }
        *slot_limit = lim;
    }
    plan[n - 1] = 0.0;
    // acceleration limits: backwards (to stop in time), then forwards (from rest)
    for k in (0..n - 1).rev() {
        plan[k] = plan[k].min((plan[k + 1].powi(2) + 2.0 * cfg.accel * DU).sqrt());
    }
    plan[0] = 0.0f64.max(plan[0].min((2.0 * cfg.accel * DU).sqrt()));
    for k in 1..n {
        plan[k] = plan[k].min((plan[k - 1].powi(2) + 2.0 * cfg.accel * DU).sqrt());
    }
    plan
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::{Leg, RouteSpec};
    use std::f64::consts::PI;

    const SLOTS: [(f64, f64); 3] = [(-0.5, 1.0), (-0.5, -1.0), (0.5, 0.5)];

    fn route(waypoints: &[(f64, f64)], corner: f64, legs: Vec<Leg>) -> Route {
        let rho = SLOTS.iter().map(|s| s.0.hypot(s.1)).fold(0.0, f64::max);
        Route::new(&RouteSpec {
            start: (0.0, 0.0, 0.0),
            waypoints: waypoints.iter().map(|&(x, y)| Vector2::new(x, y)).collect(),
            corner_radius: corner,
            legs,
            transition: 1.0,
            rho,
        })
        .unwrap()
    }

    /// A drive of [`drive`]: the largest slip-free violation (the largest distance of a robot
    /// from its slot on the fitted body) \[m\], the largest heading error against its attachment
    /// point's velocity while that moves faster than 1 cm/s \[rad\], the time to the goal \[s\],
    /// done, the team, the fitted pose at the end, and per step the fitted pose and the
    /// centre's speed [m/s].
    struct Drive {
        formation: f64,
        slip: f64,
        t: f64,
        done: bool,
        team: Team,
        end: Pose,
        path: Vec<(Pose, f64)>,
    }

    /// Ideal unicycles carrying a rigid body: each robot integrates its own command; the
    /// "payload" is the rigid fit.
    fn drive(r: Route, t_max: f64) -> Drive {
        let mut team = Team::new(r, &SLOTS, TeamConfig::default());
        let mut poses: Vec<Pose> = SLOTS
            .iter()
            .map(|&(x, y)| Pose { x, y, yaw: 0.0 })
            .collect();
        let dt = 0.01;
        let mut out = Vec::new();
        let (mut formation, mut slip) = (0.0f64, 0.0f64);
        let mut t = 0.0;
        let mut prev_est = team.estimate(&poses);
        let mut path = Vec::new();
        let mut done = false;
        while t < t_max {
            let st = team.update(&poses, &[], true, t, dt, &mut out);
            if st.done {
                done = true;
                break;
            }
            formation = formation.max(st.formation_error_m);
            for (p, &(v, w)) in poses.iter_mut().zip(&out) {
                *p = p.step(v, w, dt);
            }
            t += dt;
            // the attachment points' velocities of the fitted rigid body vs each heading
            let est = team.estimate(&poses);
            let (dx, dy) = (est.x - prev_est.x, est.y - prev_est.y);
            let dyaw = wrap(est.yaw - prev_est.yaw);
            for (s, p) in SLOTS.iter().zip(&poses) {
                let r = Rotation2::new(est.yaw) * Vector2::new(s.0, s.1);
                let vel = (Vector2::new(dx, dy) + dyaw * perp(r)) / dt;
                if vel.norm() > 0.01 {
                    let a = wrap(vel.y.atan2(vel.x) - p.yaw);
                    // reversing is not slip
                    let a = a.abs().min(PI - a.abs());
                    slip = slip.max(a);
                }
            }
            path.push((est, dx.hypot(dy) / dt));
            prev_est = est;
        }
        Drive {
            formation,
            slip,
            t,
            done,
            end: team.estimate(&poses),
            team,
            path,
        }
    }

    #[test]
    fn straight_line_runs_at_speed_and_stops_at_the_end() {
        let Drive {
            formation: form,
            slip,
            t,
            done,
            team,
            end,
            path,
        } = drive(route(&[(0.0, 0.0), (4.0, 0.0)], 1.0, vec![]), 200.0);
        assert!(done, "reached the goal");
        // 4 m at 0.08 m/s plus about speed / accel (1.6 s) for the two ramps: never faster
        // than the route's speed (the last goal_tolerance = 5 cm may be left out), and not
        // more than 3 s slower
        assert!(t > (4.0 - 0.05) / 0.08 && t < 4.0 / 0.08 + 3.0, "{t}");
        assert!(form < 0.01 && slip < 1f64.to_radians(), "{form} {slip}");
        assert!(team.plan().iter().all(|&v| v <= 0.08 + 1e-12));
        // at the planned speed: from 1 m to 3 m (the ramps of 0.064 m each are done) the
        // centre moves at 0.08 m/s, straight along x
        let cruise: Vec<f64> = path
            .iter()
            .filter(|(p, _)| p.x > 1.0 && p.x < 3.0)
            .map(|&(_, v)| v)
            .collect();
        assert!(cruise.len() > 2000, "{} samples", cruise.len());
        assert!(
            cruise.iter().all(|v| (v - 0.08).abs() < 0.08 * 0.02),
            "cruise speeds {:?}",
            (
                cruise.iter().cloned().fold(f64::MAX, f64::min),
                cruise.iter().cloned().fold(0.0, f64::max)
            )
        );
        assert!(
            path.iter()
                .all(|(p, _)| p.y.abs() < 0.01 && p.yaw.abs() < 0.01)
        );
        // and it stops at the end: within the goal tolerance of (4, 0)
        assert!((end.x - 4.0).hypot(end.y) <= 0.05 + 1e-9, "{end:?}");
    }

    #[test]
    fn arc_s_bend_and_u_turn_keep_the_rigid_body() {
        let cases = [
            (
                "arc",
                route(
                    &[],
                    0.0,
                    vec![
                        Leg::Line(1.0),
                        Leg::Arc {
                            radius: 2.5,
                            angle: PI / 2.0,
                        },
                        Leg::Line(1.0),
                    ],
                ),
            ),
            (
                "s-bend",
                route(
                    &[],
                    0.0,
                    vec![
                        Leg::Line(1.0),
                        Leg::Arc {
                            radius: 2.5,
                            angle: PI / 3.0,
                        },
                        Leg::Arc {
                            radius: 2.5,
                            angle: -PI / 3.0,
                        },
                        Leg::Line(1.0),
                    ],
                ),
            ),
            (
                "u-turn",
                route(
                    &[],
                    0.0,
                    vec![
                        Leg::Line(1.0),
                        Leg::Arc {
                            radius: 2.5,
                            angle: PI,
                        },
                        Leg::Line(1.0),
                    ],
                ),
            ),
        ];
        for (name, r) in cases {
            let len = r.length();
            let Drive {
                formation: form,
                slip,
                t,
                done,
                ..
            } = drive(r, 600.0);
            assert!(done, "{name}: not done after {t} s");
            assert!(form < 0.02, "{name}: formation error {form}");
            assert!(
                slip < 5f64.to_radians(),
                "{name}: slip {} deg",
                slip.to_degrees()
            );
            assert!(t < 1.3 * len / 0.08 + 5.0, "{name}: {t} s for {len} m");
        }
    }

    #[test]
    fn turn_in_place_pivots_then_rotates_about_the_centre() {
        let r = route(&[], 0.0, vec![Leg::Turn(PI / 2.0)]);
        let Drive {
            formation: form,
            slip,
            t,
            done,
            end,
            path,
            ..
        } = drive(r, 300.0);
        assert!(done, "{t}");
        assert!(form < 0.02, "{form}");
        assert!(slip < 10f64.to_radians(), "{}", slip.to_degrees());
        // the payload turned by the leg's 90 deg about its centre: the centre (the origin of
        // the slots, at (0, 0) at the start) stays put all the way, the heading ends at 90 deg
        let wander = path.iter().map(|(p, _)| p.x.hypot(p.y)).fold(0.0, f64::max);
        assert!(wander < 0.05, "the centre wandered {wander} m");
        assert!(end.x.hypot(end.y) < 0.05, "{end:?}");
        assert!((end.yaw - PI / 2.0).abs() < 2f64.to_radians(), "{end:?}");
        // and it rotated on the way (not a jump at the end): a quarter and three quarters
        // of the turn are passed in order
        let when = |a: f64| path.iter().position(|(p, _)| p.yaw >= a).unwrap();
        assert!(when(PI / 8.0) < when(3.0 * PI / 8.0));
    }

    #[test]
    fn estimate_recovers_a_rigid_pose() {
        let team = Team::new(
            route(&[(0.0, 0.0), (1.0, 0.0)], 0.0, vec![]),
            &SLOTS,
            TeamConfig::default(),
        );
        let (c, yaw) = (Vector2::new(1.5, -2.0), 0.7);
        let poses: Vec<Pose> = SLOTS
            .iter()
            .map(|&(x, y)| {
                let p = c + Rotation2::new(yaw) * Vector2::new(x, y);
                Pose {
                    x: p.x,
                    y: p.y,
                    yaw: 0.0,
                }
            })
            .collect();
        let e = team.estimate(&poses);
        assert!(
            (e.x - 1.5).abs() < 1e-12 && (e.y + 2.0).abs() < 1e-12 && (e.yaw - 0.7).abs() < 1e-12
        );
    }

    #[test]
    fn a_team_that_cannot_move_holds_the_reference_and_stalls() {
        let mut team = Team::new(
            route(&[(0.0, 0.0), (4.0, 0.0)], 0.0, vec![]),
            &SLOTS,
            TeamConfig::default(),
        );
        let poses: Vec<Pose> = SLOTS
            .iter()
            .map(|&(x, y)| Pose { x, y, yaw: 0.0 })
            .collect();
        let mut out = Vec::new();
        team.start_clock(0.0);
        let mut st = TeamStatus::default();
        for k in 0..3000 {
            st = team.update(&poses, &[], true, k as f64 * 0.01, 0.01, &mut out);
        }
        assert!(
            st.reference_m <= 0.25 + 0.01,
            "reference waits: {}",
            st.reference_m
        );
        assert!(team.stalled_for(30.0) > 29.0);
        // what held it: the team stands at the start while the reference ran 0.25 m ahead
        match team.holding() {
            Hold::Lag { lag_m, gate } => {
                assert!(
                    (lag_m - st.reference_m).abs() < 0.02 && gate < 0.05,
                    "{lag_m} {gate}"
                );
            }
            h => panic!("held by {h}"),
        }
        assert!(team.holding().to_string().starts_with("the lag gate"));
        // a robot turned 90 deg off its heading holds it by the heading gate
        let mut team = Team::new(
            route(&[(0.0, 0.0), (4.0, 0.0)], 0.0, vec![]),
            &SLOTS,
            TeamConfig::default(),
        );
        let mut turned = poses.clone();
        turned[1].yaw = std::f64::consts::FRAC_PI_2;
        team.start_clock(0.0);
        for k in 0..50 {
            team.update(&turned, &[], true, k as f64 * 0.01, 0.01, &mut out);
        }
        match team.holding() {
            Hold::Heading {
                robot, error_rad, ..
            } => {
                assert_eq!(robot, 1);
                assert!(
                    (error_rad - std::f64::consts::FRAC_PI_2).abs() < 0.05,
                    "{error_rad}"
                );
            }
            h => panic!("held by {h}"),
        }
    }

    /// A team yawed 3 deg off its straight route, just started (the reference at rest):
    /// the pose feedback turns no robot's heading target more than [`FEEDBACK_TURN`] off the
    /// route, so the heading gate does not hold the reference (unbounded, robot 1 at
    /// (-0.5, 1) was sent 30+ deg off and the team stood while the robots pivoted), and the
    /// team, driving, takes its yaw out.
    #[test]
    fn a_yawed_team_drives_with_bounded_heading_targets_and_corrects_its_yaw() {
        let r = route(&[(0.0, 0.0), (6.0, 0.0)], 0.0, vec![]);
        let mut team = Team::new(r, &SLOTS, TeamConfig::default());
        let yaw0 = -3f64.to_radians();
        let mut poses: Vec<Pose> = SLOTS
            .iter()
            .map(|&(x, y)| {
                let p = Rotation2::new(yaw0) * Vector2::new(x, y);
                Pose {
                    x: p.x,
                    y: p.y,
                    yaw: yaw0,
                }
            })
            .collect();
        team.start_clock(0.0);
        let mut out = Vec::new();
        let dt = 0.01;
        team.update(&poses, &[], true, 0.0, dt, &mut out);
        match team.holding() {
            Hold::Heading { error_rad, .. } => assert!(
                error_rad <= FEEDBACK_TURN - yaw0 + 1e-9,
                "heading target {:.1} deg off",
                error_rad.to_degrees()
            ),
            Hold::Nothing => {}
            h => panic!("held by {h}"),
        }
        for k in 1..3000 {
            team.update(&poses, &[], true, k as f64 * dt, dt, &mut out);
            for (p, &(v, w)) in poses.iter_mut().zip(&out) {
                *p = p.step(v, w, dt);
            }
        }
        let e = team.estimate(&poses);
        assert!(e.x > 1.5, "the team drove: {:.2} m", e.x);
        assert!(
            e.yaw.abs() < 0.5f64.to_radians(),
            "yaw {:.2} deg",
            e.yaw.to_degrees()
        );
    }

    #[test]
    fn bounded_turn_keeps_short_backward_and_near_directions() {
        let d = Vector2::new(1.0, 0.0);
        let q = Vector2::new(0.04, 0.03);
        let b = bounded_turn(q, d);
        assert!((b.norm() - q.norm()).abs() < 1e-12);
        assert!((b.y.atan2(b.x) - FEEDBACK_TURN).abs() < 1e-12);
        let near = Vector2::new(0.08, 0.001);
        assert_eq!(bounded_turn(near, d), near);
        let back = Vector2::new(-0.01, 0.03);
        assert_eq!(bounded_turn(back, d), back);
        assert_eq!(bounded_turn(q, Vector2::new(0.05, 0.0)), q);
    }

    /// A gate that let go at the very last update is still named: the last one that held.
    #[test]
    fn the_last_gate_that_held_is_remembered() {
        let mut team = Team::new(
            route(&[(0.0, 0.0), (4.0, 0.0)], 0.0, vec![]),
            &SLOTS,
            TeamConfig::default(),
        );
        let mut poses: Vec<Pose> = SLOTS
            .iter()
            .map(|&(x, y)| Pose { x, y, yaw: 0.0 })
            .collect();
        assert_eq!(team.last_held(), None);
        poses[1].yaw = std::f64::consts::FRAC_PI_2;
        let mut out = Vec::new();
        team.start_clock(0.0);
        team.update(&poses, &[], true, 0.0, 0.01, &mut out);
        poses[1].yaw = 0.0;
        team.update(&poses, &[], true, 0.01, 0.01, &mut out);
        assert_eq!(team.holding(), Hold::Nothing);
        match team.last_held() {
            Some((Hold::Heading { robot: 1, .. }, t)) => assert_eq!(t, 0.0),
            h => panic!("{h:?}"),
        }
    }

    fn team_at_rest() -> Team {
        Team::new(
            route(&[(0.0, 0.0), (5.0, 0.0)], 1.0, vec![]),
            &SLOTS,
            TeamConfig::default(),
        )
    }

    /// The robots' poses: each at its slot plus `off[i]` (payload frame = world frame).
    fn at_slots(off: [(f64, f64); 3]) -> Vec<Pose> {
        SLOTS
            .iter()
            .zip(off)
            .map(|(s, o)| Pose {
                x: s.0 + o.0,
                y: s.1 + o.1,
                yaw: 0.0,
            })
            .collect()
    }

    /// The ball-offset feed-forward: with a compliant stage, a ball joint swinging over its
    /// chassis at `r` [m/s] along the heading takes `r` off that chassis' speed command once
    /// the rate's filter has settled (the other robots' commands unchanged, bit for bit);
    /// switched off (`ball_feedforward = false`) or on rigid rods the offset changes nothing.
    #[test]
    fn the_ball_offsets_rate_is_taken_off_its_chassis_command() {
        let r = 0.01;
        let dt = 0.01;
        let run = |cfg: TeamConfig, staged: bool, swing: bool| -> Vec<(f64, f64)> {
            let mut team = Team::new(route(&[(0.0, 0.0), (5.0, 0.0)], 1.0, vec![]), &SLOTS, cfg);
            let poses = at_slots([(0.0, 0.0); 3]);
            let mut out = Vec::new();
            team.start_clock(0.0);
            for k in 0..200 {
                if staged {
                    team.set_stage(&[Vector2::zeros(); 3]);
                }
                let x = if swing { r * k as f64 * dt } else { 0.0 };
                team.set_ball_offset(&[Vector2::new(x, 0.0), Vector2::zeros(), Vector2::zeros()]);
                team.update(&poses, &[], true, k as f64 * dt, dt, &mut out);
            }
            out
        };
        let on = TeamConfig::default();
        let (still, swinging) = (run(on, true, false), run(on, true, true));
        assert!(
            (swinging[0].0 - (still[0].0 - r)).abs() < 1e-6,
            "robot 1's command {} with the swing, {} without: want {r} less",
            swinging[0].0,
            still[0].0
        );
        assert_eq!(swinging[1..], still[1..], "the other robots' commands");
        let off = TeamConfig {
            ball_feedforward: false,
            ..on
        };
        assert_eq!(run(off, true, true), run(off, true, false), "switched off");
        assert_eq!(run(on, false, true), run(on, false, false), "rigid rods");
    }

    /// The seats switch: with `seats = false` a staged team adopts nothing of an offset past
    /// the dead band (its slots stay as they are); with the default it does.
    #[test]
    fn the_seats_switch_keeps_the_slots() {
        // robot 2 8 cm off its slot: about 5 cm off it on the payload estimated from all three
        let poses = at_slots([(0.0, 0.0), (0.0, 0.08), (0.0, 0.0)]);
        let seat = |cfg: TeamConfig| {
            let mut team = Team::new(route(&[(0.0, 0.0), (5.0, 0.0)], 1.0, vec![]), &SLOTS, cfg);
            let mut out = Vec::new();
            team.start_clock(0.0);
            for k in 0..100 {
                team.set_stage(&[Vector2::zeros(); 3]);
                team.update(&poses, &[], true, k as f64 * 0.01, 0.01, &mut out);
            }
            team.seat[1]
        };
        assert!(seat(TeamConfig::default()).norm() > 1e-3);
        let off = TeamConfig {
            seats: false,
            ..TeamConfig::default()
        };
        assert_eq!(seat(off), Vector2::zeros());
    }

    /// The seats: an offset inside the 2 cm dead band adopts nothing; beyond it the part past
    /// the band is adopted with the time constant SEAT_TIME (63 % after SEAT_TIME) and at most
    /// SEAT_MAX; a robot whose pose is not finite keeps its seat.
    #[test]
    fn seats_adopt_the_offset_past_the_dead_band_over_their_time_and_up_to_their_cap() {
        let (ce, re) = (Vector2::zeros(), Rotation2::identity());
        let dt = 0.01;
        let mut team = team_at_rest();
        // robot 1: 1.5 cm (inside), robot 2: 3.5 cm along y (1.5 cm past), robot 3: 1 m (capped)
        let poses = at_slots([(0.015, 0.0), (0.0, 0.035), (1.0, 0.0)]);
        let steps = (SEAT_TIME / dt).round() as usize;
        for _ in 0..steps {
            team.adopt_seats(&poses, ce, re, dt);
        }
        assert_eq!(team.seat[0], Vector2::zeros(), "inside the dead band");
        let past = 0.035 - SEAT_DEADBAND;
        let want = past * (1.0 - (-1.0f64).exp());
        assert!(
            team.seat[1].x.abs() < 1e-12 && (team.seat[1].y - want).abs() < 0.01 * want,
            "after SEAT_TIME: {:?}, want {want} along y",
            team.seat[1]
        );
        for _ in 0..20 * steps {
            team.adopt_seats(&poses, ce, re, dt);
        }
        assert!((team.seat[1].y - past).abs() < 1e-6, "{:?}", team.seat[1]);
        assert!(
            (team.seat[2].norm() - SEAT_MAX).abs() < 1e-12,
            "capped: {:?}",
            team.seat[2]
        );
        // a pose that is not finite is skipped: the seat stays where it was
        let held = team.seat[1];
        let mut bad = poses.clone();
        bad[1].x = f64::NAN;
        team.adopt_seats(&bad, ce, re, dt);
        assert_eq!(team.seat[1], held);
    }

    /// A state with a number that is not finite where it must be is refused, and the team is
    /// left as it was; the used offsets may be NaN (none given yet), not infinite.
    #[test]
    fn set_state_refuses_numbers_that_are_not_finite_and_changes_nothing() {
        let mut team = team_at_rest();
        let good = team.state();
        let n = SLOTS.len();
        let used = 7 + 5 * n..7 + 7 * n;
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for k in 0..good.len() {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut x = good.clone();
                x[k] = bad;
                let allowed = bad.is_nan() && used.contains(&k);
                let r = team.set_state(&x);
                assert_eq!(r.is_ok(), allowed, "number {k} = {bad}: {r:?}");
                if !allowed {
                    assert_eq!(
                        bits(&team.state()),
                        bits(&good),
                        "number {k} = {bad} changed it"
                    );
                }
                team.set_state(&good).unwrap();
            }
        }
        assert!(team.set_state(&good[..good.len() - 1]).is_err());
    }
}
