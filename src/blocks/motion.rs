//! The team's motion as a block: the leader follows the scenario's route by pure pursuit, the
//! followers keep their slots ([`controller::LeaderFollower`]). Inputs per robot `i`:
//! `robot[i].x`, `robot[i].y`, `robot[i].yaw` (from the plant) and `robot[i].leveling_active`
//! (from its leveler); outputs `robot[i].v`, `robot[i].omega` (to the plant). The team waits
//! until every leveler has finished start-up, then `settle` seconds more.

use super::{Block, Ports, Status};
use crate::Error;
use crate::scenario::Scenario;
use controller::formation::{FormationLaw, Pose};
use controller::{LeaderFollower, PurePursuit};
use nalgebra::{Isometry2, Point2, Vector2};

/// Per-robot input ports, in order.
pub const INPUTS: [&str; 4] = ["x", "y", "yaw", "leveling_active"];
/// Per-robot output ports, in order.
pub const OUTPUTS: [&str; 2] = ["v", "omega"];

/// Route following + formation for the whole team.
pub struct Motion {
    team: LeaderFollower,
    settle: f64,
    startup_done: Option<f64>,
    ports: Ports,
    poses: Vec<Pose>,
    cmds: Vec<(f64, f64)>,
}

impl Motion {
    /// From the scenario: the leader (robot 1) follows the route shifted by its own offset from
    /// the payload centre (turned by the start yaw); slots are the robots' offsets from it.
    pub fn new(s: &Scenario) -> Self {
        let n = s.robots().len();
        let start = Isometry2::rotation(s.plant.start[2].to_radians());
        let off = s.robots()[0];
        let shift = start * Vector2::new(off[0], off[1]);
        let path = s
            .path
            .waypoints
            .iter()
            .map(|w| (Point2::new(w[0], w[1]) + shift).coords)
            .collect();
        let slots = s
            .robots()
            .iter()
            .map(|p| (p[0] - off[0], p[1] - off[1]))
            .collect();
        let mut input_names = Vec::new();
        let mut output_names = Vec::new();
        for i in 1..=n {
            input_names.extend(INPUTS.iter().map(|k| transport_plant::robot_var(i, k)));
            output_names.extend(OUTPUTS.iter().map(|k| transport_plant::robot_var(i, k)));
        }
        Self {
            team: LeaderFollower {
                route: PurePursuit::new(path, s.path.speed, s.path.lookahead),
                law: FormationLaw {
                    k: s.path.formation_gain,
                    ..Default::default()
                },
                slots,
            },
            settle: s.settle,
            startup_done: None,
            ports: Ports::new("motion", input_names, output_names),
            poses: vec![Pose::default(); n],
            cmds: Vec::with_capacity(n),
        }
    }
}

impl Block for Motion {
    fn ports(&self) -> &Ports {
        &self.ports
    }
    fn ports_mut(&mut self) -> &mut Ports {
        &mut self.ports
    }
    fn feedthrough(&self) -> bool {
        true
    }
    fn step(&mut self, t: f64, _h: f64) -> Result<Status, Error> {
        let k = INPUTS.len();
        let mut all_active = true;
        for (p, u) in self.poses.iter_mut().zip(self.ports.inputs.chunks_exact(k)) {
            *p = Pose {
                x: u[0],
                y: u[1],
                yaw: u[2],
            };
            all_active &= u[3] != 0.0;
        }
        if self.startup_done.is_none() && all_active {
            self.startup_done = Some(t);
        }
        let go = self.startup_done.is_some_and(|ts| t >= ts + self.settle);
        self.team.commands(&self.poses, go, &mut self.cmds);
        for (o, c) in self.ports.outputs.chunks_exact_mut(2).zip(&self.cmds) {
            o[0] = c.0;
            o[1] = c.1;
        }
        Ok(Status::Continue)
    }
}
