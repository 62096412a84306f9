//! The payload-leveling controller of Yadav, Agrawal & Karlapalem (ICRA 2020 workshop), as plain
//! data and pure functions: no IO, no FFI of its own, no allocation in the update paths but
//! [`team_leveler`]'s. That one (the team's model-predictive leveler) solves its QP with OSQP,
//! C code bundled by the `osqp` crate (built with cmake): quiet (`verbose` off), it reads the
//! clock for its own timings (the report's solve time) and nothing else of the outside.
//!
//! Data flow for one robot: payload IMU (roll, pitch) -> [`leveling::Leveler`] (piston length
//! target from this robot's row of the plane law) -> [`pid::Pid`] (piston force) -> plant.
//! The team moves along a [`path::Route`] with [`team`] (the rigid-formation law: every chassis
//! follows its own attachment point) or, as in the paper, [`route`] (the leader's pure pursuit)
//! and [`formation`] (the followers' slot-keeping law), over [`kinematics`] (skid steer).
//! [`envelope`] tells which payload tilts a formation can cancel at all; [`preview`] turns a
//! look-ahead of the ground into a feed-forward tilt rate and a speed cap; [`team_leveler`] is
//! one leveler for the whole team (a QP per update over the plane model and the limits).
//!
//! # Frame convention (REP-103)
//! x forward, y left, z up. Roll `phi` about x, pitch `theta` about y, yaw `psi` about z, all
//! right-handed, composed as ZYX Euler angles: `R = Rz(psi) Ry(theta) Rx(phi)`. A point at
//! `(x, y)` in the payload frame is then at height `z = -sin(theta) x + cos(theta) sin(phi) y`
//! relative to the payload origin: positive pitch lowers the front, positive roll raises the left.
//! See [`frame::point_height`].
//!
//! Units: SI throughout (m, rad, N, s). Degrees only appear in reports, never here.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod attitude;
pub mod envelope;
pub mod formation;
pub mod frame;
pub mod kinematics;
pub mod leveling;
pub mod path;
pub mod pid;
pub mod preview;
pub mod route;
pub mod sharing;
pub mod team;
pub mod team_leveler;

pub use envelope::Envelope;
pub use formation::{FormationLaw, Pose};
pub use kinematics::SkidSteer;
pub use leveling::{Leveler, LevelerConfig, LevelingMode, Phase};
pub use path::{Leg, Route, RouteSpec};
pub use pid::Pid;
pub use preview::{GovernorConfig, Limit, PlaneFit, Preview, govern_climb};
pub use route::{LeaderFollower, PurePursuit};
pub use sharing::{ShareError, shares};
pub use team::{Hold, Team, TeamConfig, TeamStatus};
