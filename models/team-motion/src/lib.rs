//! The TeamMotion model: the team's route and driving law for all robots at once.
//!
//! Inputs per robot `i` (1-based): `robot[i].x`, `robot[i].y`, `robot[i].yaw` (chassis pose from
//! the plant), `robot[i].ball_x`, `robot[i].ball_y` (where its plate holds the payload: on a
//! tilted chassis this is not above the chassis centre), `robot[i].coupling_fx`,
//! `robot[i].coupling_fy` (the horizontal force it pushes the payload with) and `robot[i].leveling_active` (its
//! leveler finished start-up). The rigid law places the team by the ball joints and steers by
//! the chassis headings; the paper's law uses the chassis poses. Outputs per robot:
//! `robot[i].v`, `robot[i].omega` (to the plant); then the team's [`TEAM_OUTPUTS`]. The team
//! waits until every leveler has finished start-up, then `settle` seconds more.
//!
//! One model for the whole team, not one per robot: the rigid-formation law estimates the
//! payload's pose from every robot's position, and its reference waits for the worst-aligned
//! robot; one instance per robot would need all poses anyway and would have to agree on one
//! reference.

use controller::formation::{FormationLaw, Pose};
use controller::{LeaderFollower, PurePursuit, Route, Team};
use nalgebra::{Isometry2, Point2, Vector2};
use serde::{Deserialize, Serialize};

pub mod fmu_model;
pub use fmu_model::TeamMotionFmu;

/// Per-robot input ports `robot[i].<name>`, in order.
pub const INPUTS: [&str; 8] = [
    "x",
    "y",
    "yaw",
    "ball_x",
    "ball_y",
    "coupling_fx",
    "coupling_fy",
    "leveling_active",
];
/// Per-robot output ports `robot[i].<name>`, in order.
pub const OUTPUTS: [&str; 2] = ["v", "omega"];

/// Team outputs after the robots': name, unit, description.
pub const TEAM_OUTPUTS: [(&str, &str, &str); 7] = [
    (
        "route_progress",
        "m",
        "The team's progress along the route (estimated payload pose projected on it)",
    ),
    (
        "route_reference",
        "m",
        "The reference's progress along the route",
    ),
    ("route_speed", "m/s", "The reference's speed"),
    (
        "route_planned_speed",
        "m/s",
        "The route's planned speed at the team's progress (curvature, wheel-speed and acceleration limits)",
    ),
    (
        "formation_error",
        "m",
        "Largest distance of a robot from its slot on the estimated payload",
    ),
    (
        "route_done",
        "1",
        "1 once the team reached the end of the route",
    ),
    (
        "route_driving",
        "1",
        "1 while the team is told to drive (start-up and settle over, route not done)",
    ),
];

/// Offsets of [`TEAM_OUTPUTS`] after the `2 n` robot outputs.
pub mod team_out {
    /// Route progress [m].
    pub const PROGRESS: usize = 0;
    /// Reference progress [m].
    pub const REFERENCE: usize = 1;
    /// Reference speed [m/s].
    pub const SPEED: usize = 2;
    /// Planned speed [m/s].
    pub const PLANNED_SPEED: usize = 3;
    /// Formation error [m].
    pub const FORMATION_ERROR: usize = 4;
    /// Done (0/1).
    pub const DONE: usize = 5;
    /// Driving (0/1).
    pub const DRIVING: usize = 6;
}

/// How the team drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum MotionLaw {
    /// Rigid formation: every chassis follows its own attachment point's velocity
    /// ([`controller::team`]).
    #[default]
    Rigid,
    /// The paper's law: the leader follows the route by pure pursuit, the followers keep their
    /// slots as free unicycles ([`controller::route`], [`controller::formation`]).
    LeaderFollower,
}

/// One leg of a route after the waypoints (exactly one of `line`, `arc`, `turn_deg`,
/// `turn_to_deg`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct LegSpec {
    /// Straight ahead [m].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub line: Option<f64>,
    /// Arc radius [m] (with `angle_deg`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub arc: Option<f64>,
    /// Arc angle [deg], positive to the left.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angle_deg: Option<f64>,
    /// Turn in place by this angle [deg], positive to the left.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub turn_deg: Option<f64>,
    /// Turn in place to this world heading [deg] (the shorter way).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub turn_to_deg: Option<f64>,
}

/// The team's route and how it drives it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PathSpec {
    /// Waypoints (x, y) [m] of the payload centre, in order (the start position is prepended
    /// when the first is more than 5 cm from it); empty and no legs: stand still.
    pub waypoints: Vec<[f64; 2]>,
    /// Legs after the waypoints (or from the start pose).
    pub legs: Vec<LegSpec>,
    /// Arc radius at the polyline's corners [m]: the curvature limit; 0 = turn in place at
    /// every corner (so does a corner whose arc does not fit).
    pub corner_radius: f64,
    /// Curvature blending window [m] (line-arc joins get a curvature ramp this long).
    pub transition: f64,
    /// Speed [m/s] (of the payload centre; on turns in place, of the farthest robot).
    pub speed: f64,
    /// Acceleration limit [m/s^2] (rigid law).
    pub accel: f64,
    /// Robot yaw-rate limit [rad/s] (rigid law).
    pub omega_max: f64,
    /// Rim-speed limit of a skid-steer side [m/s] (rigid law).
    pub wheel_max: f64,
    /// Team law.
    pub law: MotionLaw,
    /// Pure-pursuit look-ahead [m] (leader-follower law).
    pub lookahead: f64,
    /// Formation gain [1/s] (both laws: the followers' slot gain, or each robot's slot gain on
    /// the estimated payload).
    pub formation_gain: f64,
    /// Heading gain of every robot [1/s] (rigid law).
    pub heading_gain: f64,
    /// Admittance [m/(s N)]: the speed a robot yields per newton it pushes the payload with
    /// (rigid law; 0 = pure velocity control).
    pub compliance: f64,
    /// Distance of the payload centre from the route's end at which it counts as reached [m].
    pub goal_tolerance: f64,
    /// The run stops `stalled` after this long without 2 cm of progress while driving [s].
    pub stall_s: f64,
}

impl Default for PathSpec {
    fn default() -> Self {
        Self {
            waypoints: Vec::new(),
            legs: Vec::new(),
            corner_radius: 1.5,
            transition: 1.0,
            speed: 0.08,
            accel: 0.05,
            omega_max: 0.6,
            wheel_max: 0.3,
            law: MotionLaw::Rigid,
            lookahead: 0.6,
            formation_gain: 1.0,
            heading_gain: 2.0,
            compliance: 2e-3,
            goal_tolerance: 0.05,
            stall_s: 15.0,
        }
    }
}

impl PathSpec {
    /// True if the team drives at all.
    pub fn drives(&self) -> bool {
        !self.waypoints.is_empty() || !self.legs.is_empty()
    }
}

/// What the model needs: the route settings and the team's geometry (TeamMotion.fmu reads it
/// from `resources/motion.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionConfig {
    /// `[path]`.
    pub path: PathSpec,
    /// Robot positions in the payload frame [m]; the first is the leader-follower law's leader.
    pub robots: Vec<[f64; 2]>,
    /// Start pose of the payload centre: x, y [m], yaw [deg].
    pub start: [f64; 3],
    /// Effective track width of a robot (geometric x track factor) [m].
    pub track: f64,
    /// Seconds after start-up before the team moves.
    pub settle: f64,
}

impl MotionConfig {
    /// The route of the payload centre ([`controller::path`]); `Err` names the leg.
    pub fn route(&self) -> Result<Route, String> {
        let p = &self.path;
        let mut legs = Vec::with_capacity(p.legs.len());
        for (k, l) in p.legs.iter().enumerate() {
            let given = [
                l.line.is_some(),
                l.arc.is_some(),
                l.turn_deg.is_some(),
                l.turn_to_deg.is_some(),
            ];
            if given.iter().filter(|g| **g).count() != 1
                || (l.arc.is_some() != l.angle_deg.is_some())
            {
                return Err(format!(
                    "path.legs[{k}]: give exactly one of line = METRES, arc = RADIUS with angle_deg = DEG, turn_deg = DEG, turn_to_deg = DEG"
                ));
            }
            legs.push(match (l.line, l.arc, l.turn_deg, l.turn_to_deg) {
                (Some(x), ..) => controller::Leg::Line(x),
                (_, Some(r), ..) => controller::Leg::Arc {
                    radius: r,
                    angle: l.angle_deg.unwrap_or(0.0).to_radians(),
                },
                (_, _, Some(a), _) => controller::Leg::Turn(a.to_radians()),
                (.., Some(h)) => controller::Leg::TurnTo(h.to_radians()),
                _ => unreachable!("one kind checked above"),
            });
        }
        let rho = self
            .robots
            .iter()
            .map(|r| r[0].hypot(r[1]))
            .fold(0.0, f64::max);
        Route::new(&controller::RouteSpec {
            start: (self.start[0], self.start[1], self.start[2].to_radians()),
            waypoints: p
                .waypoints
                .iter()
                .map(|w| Vector2::new(w[0], w[1]))
                .collect(),
            corner_radius: p.corner_radius,
            legs,
            transition: p.transition,
            rho,
        })
        .map_err(|e| e.to_string())
    }

    /// The rigid law's settings.
    pub fn team_config(&self) -> controller::TeamConfig {
        let p = &self.path;
        controller::TeamConfig {
            speed: p.speed,
            accel: p.accel,
            omega_max: p.omega_max,
            wheel_max: p.wheel_max,
            track: self.track,
            k_formation: p.formation_gain,
            k_heading: p.heading_gain,
            compliance: p.compliance,
            goal_tolerance: p.goal_tolerance,
            ..Default::default()
        }
    }
}

/// The model's state.
#[derive(Debug, Clone)]
pub struct TeamMotion {
    cfg: MotionConfig,
    team: Team,
    /// The paper's law, when it is the one chosen.
    paper: Option<LeaderFollower>,
    startup_done: Option<f64>,
    go_since: Option<f64>,
    poses: Vec<Pose>,
    forces: Vec<Vector2<f64>>,
    cmds: Vec<(f64, f64)>,
}

impl TeamMotion {
    /// The model for `cfg`; `Err` if its route cannot be built.
    pub fn new(cfg: MotionConfig) -> Result<Self, String> {
        let route = cfg.route()?;
        let slots: Vec<(f64, f64)> = cfg.robots.iter().map(|p| (p[0], p[1])).collect();
        let team = Team::new(route, &slots, cfg.team_config());
        let paper = (cfg.path.law == MotionLaw::LeaderFollower).then(|| {
            // the leader (robot 1) follows its own slot along the route, every 5 cm
            let off = cfg.robots[0];
            let r = team.route();
            let step = (0.05 / controller::path::DU).round().max(1.0) as usize;
            let mut path: Vec<Vector2<f64>> = Vec::new();
            let n = r.samples().len();
            for k in (0..n).step_by(step).chain(std::iter::once(n - 1)) {
                let s = r.samples()[k];
                let p = Isometry2::new(s.c, s.yaw) * Point2::new(off[0], off[1]);
                if path.last().is_none_or(|l| (l - p.coords).norm() > 1e-6) {
                    path.push(p.coords);
                }
            }
            let slots = cfg
                .robots
                .iter()
                .map(|p| (p[0] - off[0], p[1] - off[1]))
                .collect();
            LeaderFollower {
                route: PurePursuit::new(path, cfg.path.speed, cfg.path.lookahead),
                law: FormationLaw {
                    k: cfg.path.formation_gain,
                    ..Default::default()
                },
                slots,
            }
        });
        let n = cfg.robots.len();
        Ok(Self {
            team,
            paper,
            startup_done: None,
            go_since: None,
            poses: vec![Pose::default(); n],
            forces: Vec::with_capacity(n),
            cmds: Vec::with_capacity(n),
            cfg,
        })
    }

    /// The dynamic state as plain numbers (start-up and go times, NaN = not yet; the paper
    /// law's done flag; then the rigid law's [`Team::state`]), for FMU state save/restore.
    pub fn state(&self) -> Vec<f64> {
        let mut v = vec![
            self.startup_done.unwrap_or(f64::NAN),
            self.go_since.unwrap_or(f64::NAN),
            self.paper
                .as_ref()
                .map_or(0.0, |p| if p.route.done() { 1.0 } else { 0.0 }),
        ];
        v.extend(self.team.state());
        v
    }

    /// Restore what [`TeamMotion::state`] returned (for the same configuration).
    pub fn set_state(&mut self, x: &[f64]) -> Result<(), String> {
        if x.len() < 3 {
            return Err(format!("motion state: {} numbers is too short", x.len()));
        }
        let t = |v: f64| (!v.is_nan()).then_some(v);
        self.startup_done = t(x[0]);
        self.go_since = t(x[1]);
        if let Some(p) = &mut self.paper {
            p.route.set_done(x[2] != 0.0);
        }
        self.team.set_state(&x[3..])
    }

    /// One update at time `t` over `dt` [s]: `inputs` are the [`INPUTS`] of every robot in
    /// order, `outputs` receive every robot's [`OUTPUTS`], then the [`TEAM_OUTPUTS`].
    /// `Some(reason)` when the team is `stalled` (the run should stop).
    pub fn step(&mut self, t: f64, dt: f64, inputs: &[f64], outputs: &mut [f64]) -> Option<String> {
        let k = INPUTS.len();
        let mut all_active = true;
        let rigid = self.paper.is_none();
        for (p, u) in self.poses.iter_mut().zip(inputs.chunks_exact(k)) {
            let (x, y) = if rigid { (u[3], u[4]) } else { (u[0], u[1]) };
            *p = Pose { x, y, yaw: u[2] };
            all_active &= u[7] != 0.0;
        }
        self.forces.clear();
        self.forces
            .extend(inputs.chunks_exact(k).map(|u| Vector2::new(u[5], u[6])));
        if self.startup_done.is_none() && all_active {
            self.startup_done = Some(t);
        }
        let go = self.cfg.path.drives()
            && self
                .startup_done
                .is_some_and(|ts| t >= ts + self.cfg.settle - 1e-9);
        if go && self.go_since.is_none() {
            self.go_since = Some(t);
            self.team.start_clock(t);
        }
        let mut stop = None;
        let status = match &mut self.paper {
            None => self
                .team
                .update(&self.poses, &self.forces, go, t, dt, &mut self.cmds),
            Some(p) => {
                // the paper's law places robots by their chassis; measure the team by the same
                p.commands(&self.poses, go, &mut self.cmds);
                if p.route.done() && go {
                    self.team.finish();
                }
                self.team.observe(&self.poses, t)
            }
        };
        if go && !status.done && self.team.stalled_for(t) > self.cfg.path.stall_s {
            let e = status.estimate;
            stop = Some(format!(
                "stalled: the team made no progress for {:.1} s while commanded to move, at x = {:.2} m, y = {:.2} m ({:.2} of {:.2} m along the route) at t = {t:.2} s",
                self.team.stalled_for(t),
                e.x,
                e.y,
                status.progress_m,
                self.team.route().length()
            ));
        }
        for (o, c) in outputs.chunks_exact_mut(2).zip(&self.cmds) {
            o[0] = c.0;
            o[1] = c.1;
        }
        let b = 2 * self.poses.len();
        let s = &status;
        let team = [
            s.progress_m,
            s.reference_m,
            s.speed,
            s.planned_speed,
            s.formation_error_m,
            if s.done { 1.0 } else { 0.0 },
            if go && !s.done { 1.0 } else { 0.0 },
        ];
        if outputs.len() >= b + team.len() {
            outputs[b..b + team.len()].copy_from_slice(&team);
        }
        stop
    }
}
