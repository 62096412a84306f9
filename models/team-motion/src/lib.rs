//! The TeamMotion model: the team's route and driving law for all robots at once.
//!
//! Inputs per robot `i` (1-based): `robot[i].x`, `robot[i].y`, `robot[i].yaw` (chassis pose from
//! the plant), `robot[i].ball_x`, `robot[i].ball_y` (where its plate holds the payload: on a
//! tilted chassis this is not above the chassis centre), `robot[i].coupling_fx`,
//! `robot[i].coupling_fy` (the horizontal force it pushes the payload with) and `robot[i].leveling_active` (its
//! leveler finished start-up). The rigid law places the team by the ball joints and steers by
//! the chassis headings; the paper's law uses the chassis poses. Outputs per robot:
//! `robot[i].v`, `robot[i].omega` (to the plant); then the team's [`TEAM_OUTPUTS`]. After the
//! robots' inputs come the team's [`TEAM_INPUTS`]: the payload's roll and pitch (the plant's
//! IMU). The team waits until every leveler has finished start-up, then `settle` seconds more,
//! and then until the payload is level: its tilt (low-passed over [`LEVEL_FILTER_S`]) within
//! `settle_tolerance_deg` of the levelers' set-points. A payload that does not get there within
//! `path.stall_s` is a start-up fault (`startup_not_level`): the team never drives off tilted.
//!
//! One model for the whole team, not one per robot: the rigid-formation law estimates the
//! payload's pose from every robot's position, and its reference waits for the worst-aligned
//! robot; one instance per robot would need all poses anyway and would have to agree on one
//! reference.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

use controller::formation::{FormationLaw, Pose};
use controller::{LeaderFollower, PurePursuit, Route, Team};
use nalgebra::{Isometry2, Point2, Vector2};
use serde::{Deserialize, Serialize};

pub mod fmu_model;
pub use fmu_model::TeamMotionFmu;

/// Per-robot input ports `robot[i].<name>`, in order (all Real but the last, Boolean
/// `leveling_active`; the look-ahead names are the plant's outputs).
pub const INPUTS: [&str; 20] = [
    "x",
    "y",
    "yaw",
    "vx",
    "vy",
    "ball_x",
    "ball_y",
    "coupling_fx",
    "coupling_fy",
    "piston_length",
    "lookahead_h1",
    "lookahead_h2",
    "lookahead_h3",
    "lookahead_h4",
    "lookahead_ok",
    "stage_x",
    "stage_y",
    "lookahead_rise",
    "lookahead_rise_at",
    "leveling_active",
];

/// Positions in one robot's block of [`INPUTS`].
pub mod input {
    /// Chassis yaw \[rad\].
    pub const YAW: usize = 2;
    /// Chassis velocity x [m/s], world frame (y follows).
    pub const VX: usize = 3;
    /// Ball joint x \[m\], world frame (y follows).
    pub const BALL_X: usize = 5;
    /// Coupling force x \[N\], world frame (y follows).
    pub const COUPLING_FX: usize = 7;
    /// Piston length \[m\].
    pub const PISTON_LENGTH: usize = 9;
    /// First look-ahead height \[m\] ([`LOOKAHEAD`] of them).
    pub const LOOKAHEAD_H: usize = 10;
    /// Look-ahead sample good (0/1).
    pub const LOOKAHEAD_OK: usize = 14;
    /// Compliant stage deflection x \[m\], world frame (y follows): the plate less the ball
    /// joint (0 without a stage).
    pub const STAGE_X: usize = 15;
    /// Look-ahead profile: the largest rise within a wheel radius ahead \[m\] (where it tops out
    /// follows).
    pub const RISE: usize = 17;
    /// Leveler start-up done (0/1; the one Boolean, last).
    pub const ACTIVE: usize = 19;
    /// Look-ahead heights per robot.
    pub const LOOKAHEAD: usize = 4;
}
/// Team input ports after every robot's [`INPUTS`]: the payload's roll and pitch \[rad\] (the
/// plant's held IMU outputs of the same names), for the start-up gate.
pub const TEAM_INPUTS: [&str; 2] = ["payload_roll", "payload_pitch"];

/// Time constant of the low-pass filter on the payload's tilt that the start-up gate reads \[s\]
/// (IMU noise does not hold the team; a payload swinging through level does not release it).
pub const LEVEL_FILTER_S: f64 = 0.5;

/// Per-robot output ports `robot[i].<name>`, in order.
pub const OUTPUTS: [&str; 2] = ["v", "omega"];

/// Team outputs after the robots': name, unit, description. All Real but the last two
/// (Boolean in TeamMotion.fmu).
pub const TEAM_OUTPUTS: [(&str, &str, &str); 12] = [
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
        "preview_roll_rate",
        "rad/s",
        "Preview: the payload roll rate the ground ahead is about to cause (look-ahead, read preview_lead ahead); 0 while preview_ok is 0",
    ),
    (
        "preview_pitch_rate",
        "rad/s",
        "Preview: the payload pitch rate the ground ahead is about to cause",
    ),
    (
        "preview_ok",
        "1",
        "1 while every robot's look-ahead sample is good; 0: the levelers run on feedback alone",
    ),
    (
        "governor_speed",
        "m/s",
        "The speed governor's cap (the route speed when nothing limits it)",
    ),
    (
        "governor_limit",
        "1",
        "What the governor limits: 0 nothing, 1 a piston's rate, 2 a piston's stroke ahead",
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
    /// Route progress \[m\].
    pub const PROGRESS: usize = 0;
    /// Reference progress \[m\].
    pub const REFERENCE: usize = 1;
    /// Reference speed [m/s].
    pub const SPEED: usize = 2;
    /// Planned speed [m/s].
    pub const PLANNED_SPEED: usize = 3;
    /// Formation error \[m\].
    pub const FORMATION_ERROR: usize = 4;
    /// Preview roll rate [rad/s].
    pub const PREVIEW_ROLL_RATE: usize = 5;
    /// Preview pitch rate [rad/s].
    pub const PREVIEW_PITCH_RATE: usize = 6;
    /// Preview good (0/1).
    pub const PREVIEW_OK: usize = 7;
    /// Governor cap [m/s].
    pub const GOVERNOR_SPEED: usize = 8;
    /// Governor limit (0 none, 1 rate, 2 stroke).
    pub const GOVERNOR_LIMIT: usize = 9;
    /// Done (0/1).
    pub const DONE: usize = 10;
    /// Driving (0/1).
    pub const DRIVING: usize = 11;
    /// The Real team outputs come first: this many.
    pub const REALS: usize = 10;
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
    /// Straight ahead \[m\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub line: Option<f64>,
    /// Arc radius \[m\] (with `angle_deg`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub arc: Option<f64>,
    /// Arc angle \[deg\], positive to the left.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angle_deg: Option<f64>,
    /// Turn in place by this angle \[deg\], positive to the left.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub turn_deg: Option<f64>,
    /// Turn in place to this world heading \[deg\] (the shorter way).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub turn_to_deg: Option<f64>,
}

/// The team's route and how it drives it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PathSpec {
    /// Waypoints (x, y) \[m\] of the payload centre, in order (the start position is prepended
    /// when the first is more than 5 cm from it); empty and no legs: stand still.
    pub waypoints: Vec<[f64; 2]>,
    /// Legs after the waypoints (or from the start pose).
    pub legs: Vec<LegSpec>,
    /// Arc radius at the polyline's corners \[m\]: the curvature limit; 0 = turn in place at
    /// every corner (so does a corner whose arc does not fit).
    pub corner_radius: f64,
    /// Curvature blending window \[m\] (line-arc joins get a curvature ramp this long).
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
    /// Pure-pursuit look-ahead \[m\] (leader-follower law).
    pub lookahead: f64,
    /// Formation gain [1/s] (both laws: the followers' slot gain, or each robot's slot gain on
    /// the estimated payload).
    pub formation_gain: f64,
    /// Heading gain of every robot [1/s] (rigid law).
    pub heading_gain: f64,
    /// Admittance [m/(s N)]: the speed a robot yields per newton it pushes the payload with
    /// (rigid law; 0 = pure velocity control).
    pub compliance: f64,
    /// Time constant of the low-pass filter on the force the admittance yields to \[s\]
    /// (rigid law; 0 = the raw force of each step).
    pub compliance_time: f64,
    /// Stage centring gain [1/s] (rigid law, with a compliant stage under the plates,
    /// `robot.stage_travel`): each chassis' speed adds this much per metre of its stage's
    /// deflection along its heading.
    pub stage_gain: f64,
    /// Stage steering gain [1/s] (rigid law, with a stage): the sideways velocity per metre of
    /// the stage's deflection across the direction of motion that turns a robot's heading
    /// target towards its plate (at most 5 deg).
    pub stage_steer_gain: f64,
    /// Distance of the payload centre from the route's end at which it counts as reached \[m\].
    pub goal_tolerance: f64,
    /// With a compliant stage: the law adopts a slid plate's offset as the robot's seat on the
    /// payload (`controller::team::SEAT_DEADBAND`, `SEAT_TIME`, `SEAT_MAX`); false keeps the
    /// slots (rigid law).
    pub seats: bool,
    /// With a compliant stage: the law subtracts each ball joint's swing over its chassis
    /// from the chassis command (feed-forward); false drives as on rigid rods (rigid law).
    pub ball_feedforward: bool,
    /// The run stops `stalled` after this long without 2 cm of progress while driving \[s\].
    pub stall_s: f64,
    /// Speed governor ([`controller::preview`]): from the look-ahead, cap the speed where a
    /// piston would need more than `governor_margin` of its top speed, and slow down and stop
    /// before ground that needs more stroke than the pistons have.
    pub governor: bool,
    /// Fraction of the piston's top speed the ground may ask for \[1\].
    pub governor_margin: f64,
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
            compliance_time: controller::team::COMPLIANCE_TIME,
            stage_gain: 1.0,
            stage_steer_gain: 0.2,
            goal_tolerance: 0.05,
            seats: true,
            ball_feedforward: true,
            stall_s: 15.0,
            governor: true,
            governor_margin: 0.6,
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
    /// Robot positions in the payload frame \[m\]; the first is the leader-follower law's leader.
    pub robots: Vec<[f64; 2]>,
    /// Start pose of the payload centre: x, y \[m\], yaw \[deg\].
    pub start: [f64; 3],
    /// Effective track width of a robot (geometric x track factor) \[m\].
    pub track: f64,
    /// Seconds after start-up before the team moves.
    pub settle: f64,
    /// The plant's look-ahead: ray distances ahead of each chassis \[m\] (`lookahead.distances`).
    #[serde(default = "default_lookahead")]
    pub lookahead: [f64; input::LOOKAHEAD],
    /// How far ahead in time the preview reads the ground \[s\] (the piston's lag).
    #[serde(default = "default_lead")]
    pub preview_lead: f64,
    /// Piston top speed [m/s] and stroke \[m\] (what the governor protects).
    #[serde(default = "default_piston")]
    pub piston: [f64; 2],
    /// The payload's tilt from `target_deg` must be within this before the team moves \[deg\]
    /// (the scenario's `settle_tolerance_deg`).
    #[serde(default = "default_settle_tolerance")]
    pub settle_tolerance_deg: f64,
    /// Wait for a level payload before driving (false: the baseline without leveling, which
    /// drives off after `settle` whatever the tilt).
    #[serde(default = "default_wait_level")]
    pub wait_level: bool,
    /// The levelers' set-points: roll, pitch \[deg\] (`controller.target_roll_deg`,
    /// `target_pitch_deg`).
    #[serde(default)]
    pub target_deg: [f64; 2],
    /// The highest step the wheels climb \[m\] (`robot.climb_height`; infinite: no limit) and
    /// how far ahead of a chassis centre the team stops in front of a higher one \[m\] (half
    /// the wheelbase, a wheel radius and 5 cm).
    #[serde(default = "default_climb")]
    pub climb: [f64; 2],
}

fn default_climb() -> [f64; 2] {
    [f64::INFINITY, 0.2]
}

fn default_settle_tolerance() -> f64 {
    0.25
}
fn default_wait_level() -> bool {
    true
}

fn default_lookahead() -> [f64; input::LOOKAHEAD] {
    [0.0, 0.15, 0.3, 0.45]
}
fn default_lead() -> f64 {
    0.5
}
fn default_piston() -> [f64; 2] {
    [0.03, 0.25]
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
            compliance_time: p.compliance_time,
            k_stage: p.stage_gain,
            k_stage_steer: p.stage_steer_gain,
            goal_tolerance: p.goal_tolerance,
            seats: p.seats,
            ball_feedforward: p.ball_feedforward,
            ..Default::default()
        }
    }
}

/// What the governor did, for the stop message.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Governed {
    cap: f64,
    limit: controller::Limit,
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
    /// The payload's roll and pitch, low-passed over [`LEVEL_FILTER_S`] [rad] (NaN: no sample yet).
    level: [f64; 2],
    poses: Vec<Pose>,
    forces: Vec<Vector2<f64>>,
    /// Each ball joint less its chassis centre [m], world frame (the team law's feed-forward).
    offsets: Vec<Vector2<f64>>,
    cmds: Vec<(f64, f64)>,
    /// The preview over the team's slots (`None`: the slots lie on one line).
    preview: Option<controller::Preview>,
    governor: controller::GovernorConfig,
    /// The last cap, held while a look-ahead sample is missing.
    governed: Governed,
    /// The last time \[s\] the governor held the team for the stroke ahead, and why.
    stroke_held: Option<(f64, controller::Limit)>,
    heights: Vec<f64>,
    /// Per robot: the look-ahead profile's rise and where it tops out \[m\].
    rises: Vec<[f64; 2]>,
    lengths: Vec<f64>,
    speeds: Vec<f64>,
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
        let preview = controller::PlaneFit::new(&slots).map(|fit| controller::Preview {
            fit,
            distances: cfg.lookahead.to_vec(),
            lead: cfg.preview_lead,
        });
        let governor = controller::GovernorConfig {
            piston_max_speed: cfg.piston[0],
            stroke: cfg.piston[1],
            margin: cfg.path.governor_margin,
            climb_height: cfg.climb[0],
            stop_distance: cfg.climb[1],
            ..Default::default()
        };
        Ok(Self {
            team,
            paper,
            startup_done: None,
            go_since: None,
            level: [f64::NAN; 2],
            poses: vec![Pose::default(); n],
            forces: Vec::with_capacity(n),
            offsets: Vec::with_capacity(n),
            cmds: Vec::with_capacity(n),
            preview,
            governor,
            governed: Governed {
                cap: f64::INFINITY,
                limit: controller::Limit::None,
            },
            stroke_held: None,
            heights: vec![0.0; n * input::LOOKAHEAD],
            rises: vec![[0.0; 2]; n],
            lengths: vec![0.0; n],
            speeds: vec![0.0; n],
            cfg,
        })
    }

    /// The dynamic state as plain numbers (start-up and go times, NaN = not yet; the paper
    /// law's done flag; the governor's cap; the filtered roll and pitch; then the rigid law's
    /// [`Team::state`]), for FMU state save/restore.
    pub fn state(&self) -> Vec<f64> {
        let mut v = vec![
            self.startup_done.unwrap_or(f64::NAN),
            self.go_since.unwrap_or(f64::NAN),
            self.paper
                .as_ref()
                .map_or(0.0, |p| if p.route.done() { 1.0 } else { 0.0 }),
            self.governed.cap,
            self.level[0],
            self.level[1],
        ];
        v.extend(self.team.state());
        v
    }

    /// How many numbers [`TeamMotion::state`] returns for a team of `robots`.
    pub fn state_len(robots: usize) -> usize {
        6 + controller::team::Team::state_len(robots)
    }

    /// Restore what [`TeamMotion::state`] returned (for the same configuration).
    pub fn set_state(&mut self, x: &[f64]) -> Result<(), String> {
        if x.len() < 6 {
            return Err(format!("motion state: {} numbers is too short", x.len()));
        }
        let t = |v: f64| (!v.is_nan()).then_some(v);
        self.startup_done = t(x[0]);
        self.go_since = t(x[1]);
        if let Some(p) = &mut self.paper {
            p.route.set_done(x[2] != 0.0);
        }
        // the limit is only told in messages; a restored run re-derives it at its next sample
        self.governed.cap = x[3];
        self.level = [x[4], x[5]];
        self.team.set_state(&x[6..])
    }

    /// The payload's filtered tilt from the set-points \[rad\] (NaN before the first step).
    pub fn level_tilt(&self) -> f64 {
        let [tr, tp] = self.cfg.target_deg;
        (self.level[0] - tr.to_radians()).hypot(self.level[1] - tp.to_radians())
    }

    /// One update at time `t` over `dt` \[s\]: `inputs` are the [`INPUTS`] of every robot in
    /// order, then the [`TEAM_INPUTS`]; `outputs` receive every robot's [`OUTPUTS`], then the
    /// [`TEAM_OUTPUTS`]. `Some(reason)` when the team is `stalled` or its start-up never ended
    /// level (the run should stop).
    pub fn step(&mut self, t: f64, dt: f64, inputs: &[f64], outputs: &mut [f64]) -> Option<String> {
        let k = INPUTS.len();
        let n = self.poses.len();
        assert_eq!(
            inputs.len(),
            n * k + TEAM_INPUTS.len(),
            "TeamMotion::step: the inputs of {n} robots and the team"
        );
        let (inputs, team_in) = inputs.split_at(n * k);
        // the payload's tilt, low-passed (the first sample starts the filter)
        let a = if self.level[0].is_nan() {
            1.0
        } else {
            (dt / LEVEL_FILTER_S).min(1.0)
        };
        for (l, x) in self.level.iter_mut().zip(team_in) {
            *l = if l.is_nan() { *x } else { *l + a * (x - *l) };
        }
        let mut all_active = true;
        let mut all_seen = true;
        let rigid = self.paper.is_none();
        let nk = input::LOOKAHEAD;
        for (i, (p, u)) in self
            .poses
            .iter_mut()
            .zip(inputs.chunks_exact(k))
            .enumerate()
        {
            let b = input::BALL_X;
            let st = input::STAGE_X;
            let (x, y) = if !rigid {
                (u[0], u[1])
            } else if u[st] == 0.0 && u[st + 1] == 0.0 {
                (u[b], u[b + 1])
            } else {
                // where the plate holds the payload: the ball joint and the stage's deflection
                (u[b] + u[st], u[b + 1] + u[st + 1])
            };
            let yaw = u[input::YAW];
            *p = Pose { x, y, yaw };
            all_active &= u[input::ACTIVE] != 0.0;
            all_seen &= u[input::LOOKAHEAD_OK] != 0.0;
            self.heights[i * nk..(i + 1) * nk]
                .copy_from_slice(&u[input::LOOKAHEAD_H..input::LOOKAHEAD_H + nk]);
            self.lengths[i] = u[input::PISTON_LENGTH];
            self.rises[i] = [u[input::RISE], u[input::RISE + 1]];
            // the speed it moves at along its heading (a robot held back by an obstacle asks
            // nothing of its piston, whatever it was told)
            self.speeds[i] = u[input::VX] * yaw.cos() + u[input::VX + 1] * yaw.sin();
        }
        // preview and governor: only on good samples (a missing one leaves the levelers on
        // feedback and holds the last cap)
        // (a team without a route previews nothing: it stands, as in an SSP without TeamMotion)
        let seen = all_seen && self.preview.is_some() && self.cfg.path.drives();
        let (roll_rate, pitch_rate) = match (&self.preview, seen) {
            (Some(p), true) => p.limit_rate(
                p.tilt_rate(&self.heights, &self.speeds),
                self.governor.piston_max_speed,
            ),
            _ => (0.0, 0.0),
        };
        // (the stroke check needs the pistons where leveling put them: after start-up)
        if let (Some(p), true, true, true) =
            (&self.preview, seen, self.cfg.path.governor, all_active)
        {
            let (mut cap, mut limit) = p.govern(
                &self.heights,
                &self.lengths,
                self.cfg.path.speed,
                &self.governor,
            );
            // a rise the wheels cannot climb: stop in front of it
            let (c, l) = controller::govern_climb(
                &self.rises,
                self.cfg.path.speed,
                self.cfg.lookahead[input::LOOKAHEAD - 1],
                &self.governor,
            );
            if c <= cap && l != controller::Limit::None {
                (cap, limit) = (c, l);
            }
            self.governed = Governed { cap, limit };
            if matches!(
                limit,
                controller::Limit::Stroke { .. } | controller::Limit::Impassable { .. }
            ) && cap < self.cfg.path.speed
            {
                self.stroke_held = Some((t, limit));
            }
        }
        // (with the governor off the cap stays at its initial infinity)
        let cap = self.governed.cap;
        self.team.set_speed_cap(cap);
        self.forces.clear();
        let f = input::COUPLING_FX;
        self.forces
            .extend(inputs.chunks_exact(k).map(|u| Vector2::new(u[f], u[f + 1])));
        // a compliant stage under the plates (any deflection measured): the chassis follow
        // their plates (without one the law sees no stage, as before it existed)
        let st = input::STAGE_X;
        if inputs
            .chunks_exact(k)
            .any(|u| u[st] != 0.0 || u[st + 1] != 0.0)
        {
            let stage: Vec<Vector2<f64>> = inputs
                .chunks_exact(k)
                .map(|u| Vector2::new(u[st], u[st + 1]))
                .collect();
            self.team.set_stage(&stage);
        } else {
            self.team.set_stage(&[]);
        }
        // each ball joint's offset from its chassis centre: the law feeds its rate forward
        // (a pitching or rolling chassis swings its ball while its wheels stand)
        if rigid {
            self.offsets.clear();
            let b = input::BALL_X;
            self.offsets.extend(
                inputs
                    .chunks_exact(k)
                    .map(|u| Vector2::new(u[b] - u[0], u[b + 1] - u[1])),
            );
            self.team.set_ball_offset(&self.offsets);
        }
        if self.startup_done.is_none() && all_active {
            self.startup_done = Some(t);
        }
        let mut stop = None;
        // start-up, `settle` seconds, then a level payload: only then does the team drive
        let settled = self
            .startup_done
            .filter(|ts| t >= ts + self.cfg.settle - 1e-9);
        if let (Some(ts), true, None) = (settled, self.cfg.path.drives(), self.go_since) {
            let tilt = self.level_tilt();
            let tol = self.cfg.settle_tolerance_deg.to_radians();
            if tilt <= tol || !self.cfg.wait_level {
                self.go_since = Some(t);
                self.team.start_clock(t);
            } else if t - (ts + self.cfg.settle) > self.cfg.path.stall_s {
                stop = Some(format!(
                    "startup_not_level: the levelers finished start-up at {ts:.2} s but {:.1} s later the payload was still tilted {:.2} deg from its set-point (settle_tolerance_deg = {:.2}); the team did not drive off, at t = {t:.2} s (does the ground under the team need more stroke than the pistons have? see the envelope check)",
                    t - ts,
                    tilt.to_degrees(),
                    self.cfg.settle_tolerance_deg
                ));
            }
        }
        let go = self.cfg.path.drives() && self.go_since.is_some();
        let status = match &mut self.paper {
            None => self
                .team
                .update(&self.poses, &self.forces, go, t, dt, &mut self.cmds),
            Some(p) => {
                // the paper's law places robots by their chassis; measure the team by the same
                p.commands(&self.poses, go, &mut self.cmds);
                // the governor scales the whole team's commands
                let f = (cap / self.cfg.path.speed.max(1e-9)).min(1.0);
                if f < 1.0 {
                    for c in &mut self.cmds {
                        *c = (c.0 * f, c.1 * f);
                    }
                }
                if p.route.done() && go {
                    self.team.finish();
                }
                self.team.observe(&self.poses, t)
            }
        };
        if go && !status.done && self.team.stalled_for(t) > self.cfg.path.stall_s {
            let e = status.estimate;
            // the governor held the team for the stroke within the stall window: it stopped
            // the team, the ground did not
            let held = self
                .stroke_held
                .filter(|(at, _)| t - at < self.cfg.path.stall_s)
                .map(|(_, l)| l);
            stop = Some(
                if let Some(controller::Limit::Impassable {
                    robot,
                    at_m,
                    rise_m,
                }) = held
                {
                    let p = &self.poses[robot];
                    format!(
                        "impassable: a {rise_m:.3} m rise {at_m:.2} m ahead of robot {} (at x = {:.2} m, y = {:.2} m), and the wheels climb {:.3} m (robot.climb_height); the team stopped in front of it at x = {:.2} m, y = {:.2} m ({:.2} of {:.2} m along the route), held {:.1} s, at t = {t:.2} s",
                        robot + 1,
                        p.x + at_m * p.yaw.cos(),
                        p.y + at_m * p.yaw.sin(),
                        self.governor.climb_height,
                        e.x,
                        e.y,
                        status.progress_m,
                        self.team.route().length(),
                        self.team.stalled_for(t),
                    )
                } else if let Some(controller::Limit::Stroke {
                    robot,
                    at_m,
                    length_m,
                }) = held
                {
                    format!(
                        "governor_stopped: the ground ahead needs more stroke than the pistons have: robot {} would need a length of {length_m:.3} m {at_m:.2} m ahead (stroke {:.3} m, {:.3} m kept from either end); the team stopped there rather than tilt the payload, at x = {:.2} m, y = {:.2} m ({:.2} of {:.2} m along the route), held {:.1} s, at t = {t:.2} s",
                        robot + 1,
                        self.governor.stroke,
                        self.governor.stroke_margin,
                        e.x,
                        e.y,
                        status.progress_m,
                        self.team.route().length(),
                        self.team.stalled_for(t),
                    )
                } else {
                    // a gate that let go at the last update still names itself: the last one
                    // that held the reference (within the stall window)
                    let held = match (self.team.holding(), self.team.last_held()) {
                        (controller::Hold::Nothing, Some((h, at)))
                            if t - at <= self.team.stalled_for(t) =>
                        {
                            format!(
                                "{h}, last at t = {at:.2} s (at the last update no gate held it)"
                            )
                        }
                        (h, _) => h.to_string(),
                    };
                    format!(
                        "stalled: the team made no progress for {:.1} s while commanded to move, at x = {:.2} m, y = {:.2} m ({:.2} of {:.2} m along the route) at t = {t:.2} s; held by {held}",
                        self.team.stalled_for(t),
                        e.x,
                        e.y,
                        status.progress_m,
                        self.team.route().length(),
                    )
                },
            );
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
            roll_rate,
            pitch_rate,
            if seen { 1.0 } else { 0.0 },
            if cap.is_finite() {
                cap.min(self.cfg.path.speed)
            } else {
                self.cfg.path.speed
            },
            if self.cfg.path.governor && cap < self.cfg.path.speed {
                self.governed.limit.code()
            } else {
                0.0
            },
            if s.done { 1.0 } else { 0.0 },
            if go && !s.done { 1.0 } else { 0.0 },
        ];
        if outputs.len() >= b + team.len() {
            outputs[b..b + team.len()].copy_from_slice(&team);
        }
        stop
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SLOTS: [[f64; 2]; 3] = [[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.5]];

    /// The paper's team on a 3 m straight along +x, `settle` 1 s.
    fn config() -> MotionConfig {
        MotionConfig {
            path: PathSpec {
                waypoints: vec![[0.0, 0.0], [3.0, 0.0]],
                ..Default::default()
            },
            robots: SLOTS.to_vec(),
            start: [0.0, 0.0, 0.0],
            track: 0.22,
            settle: 1.0,
            lookahead: default_lookahead(),
            preview_lead: default_lead(),
            piston: default_piston(),
            settle_tolerance_deg: 0.25,
            wait_level: true,
            target_deg: [0.0, 0.0],
            climb: default_climb(),
        }
    }

    /// Inputs of a team standing at its slots on flat ground (rigid rods), each leveler's
    /// start-up done or not (`active`), the payload tilted `roll` \[rad\].
    fn inputs(active: [bool; 3], roll: f64) -> Vec<f64> {
        let mut v = Vec::new();
        for (p, a) in SLOTS.iter().zip(active) {
            let mut u = [0.0; INPUTS.len()];
            u[0] = p[0];
            u[1] = p[1];
            u[input::BALL_X] = p[0];
            u[input::BALL_X + 1] = p[1];
            u[input::PISTON_LENGTH] = 0.125;
            u[input::LOOKAHEAD_OK] = 1.0;
            u[input::ACTIVE] = if a { 1.0 } else { 0.0 };
            v.extend(u);
        }
        v.extend([roll, 0.0]);
        v
    }

    fn outputs() -> Vec<f64> {
        vec![0.0; 2 * SLOTS.len() + TEAM_OUTPUTS.len()]
    }

    /// The team drives only after every leveler's start-up, `settle` seconds and a level
    /// payload: with one leveler still starting up, or the payload 1 deg off, it stands (every
    /// command 0, `driving` 0); with both done it drives off.
    #[test]
    fn the_team_waits_for_every_leveler_and_a_level_payload() {
        let dt = 0.01;
        let driving = TEAM_OUTPUTS.len() - 1;
        let run = |active: [bool; 3], roll: f64| {
            let mut m = TeamMotion::new(config()).unwrap();
            let mut out = outputs();
            for k in 0..300 {
                let stop = m.step(k as f64 * dt, dt, &inputs(active, roll), &mut out);
                assert_eq!(stop, None);
            }
            out
        };
        for (active, roll) in [
            ([true, false, true], 0.0),
            ([true, true, true], 1f64.to_radians()),
        ] {
            let out = run(active, roll);
            assert!(
                out[..6].iter().all(|x| *x == 0.0) && out[6 + driving] == 0.0,
                "{active:?}, roll {roll}: {out:?}"
            );
        }
        let out = run([true; 3], 0.0);
        assert_eq!(out[6 + driving], 1.0, "{out:?}");
        assert!(out[0] > 0.0 && out[2] > 0.0 && out[4] > 0.0, "{out:?}");
    }

    /// A payload that never levels stops the run `startup_not_level` after `stall_s`, naming
    /// the tilt and the tolerance.
    #[test]
    fn a_payload_that_never_levels_stops_the_run() {
        let mut c = config();
        c.path.stall_s = 2.0;
        let mut m = TeamMotion::new(c).unwrap();
        let mut out = outputs();
        let dt = 0.01;
        let mut stop = None;
        for k in 0..400 {
            stop = m.step(k as f64 * dt, dt, &inputs([true; 3], 0.02), &mut out);
            if stop.is_some() {
                break;
            }
        }
        let s = stop.expect("a stop");
        assert!(
            s.starts_with("startup_not_level") && s.contains("1.15 deg") && s.contains("0.25"),
            "{s}"
        );
    }

    /// The state round-trips: a model restored from another's state at any time answers the
    /// next steps with the same bits; a state cut short is refused.
    #[test]
    fn the_state_round_trips_into_a_new_model() {
        let dt = 0.01;
        let mut a = TeamMotion::new(config()).unwrap();
        let mut out_a = outputs();
        for k in 0..200 {
            a.step(k as f64 * dt, dt, &inputs([true; 3], 0.0), &mut out_a);
        }
        let x = a.state();
        assert_eq!(x.len(), TeamMotion::state_len(SLOTS.len()));
        let mut b = TeamMotion::new(config()).unwrap();
        b.set_state(&x).unwrap();
        assert_eq!(
            b.state().iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            x.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        let mut out_b = outputs();
        for k in 200..300 {
            let u = inputs([true; 3], 0.0);
            a.step(k as f64 * dt, dt, &u, &mut out_a);
            b.step(k as f64 * dt, dt, &u, &mut out_b);
            assert_eq!(
                out_a.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                out_b.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "step {k}"
            );
        }
        assert!(b.set_state(&x[..5]).is_err());
    }

    /// A leg with two kinds is refused naming it; the team law gets the path's keys.
    #[test]
    fn legs_are_checked_and_the_path_keys_reach_the_team_law() {
        let mut c = config();
        c.path.legs = vec![LegSpec {
            line: Some(1.0),
            turn_deg: Some(90.0),
            ..Default::default()
        }];
        let e = c.route().unwrap_err();
        assert!(e.starts_with("path.legs[0]: give exactly one of"), "{e}");
        let mut c = config();
        c.path.seats = false;
        c.path.ball_feedforward = false;
        c.path.stage_gain = 0.7;
        c.path.compliance_time = 0.3;
        let t = c.team_config();
        assert!(!t.seats && !t.ball_feedforward);
        assert_eq!((t.k_stage, t.compliance_time, t.track), (0.7, 0.3, 0.22));
    }
}
