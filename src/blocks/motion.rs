//! The team's motion as a block: [`team_motion::TeamMotion`] (the route and the team's driving
//! law, rigid formation or the paper's leader-follower). Inputs per robot `i`: `robot[i].x`,
//! `robot[i].y`, `robot[i].yaw` (from the plant) and `robot[i].leveling_active` (from its
//! leveler), then the payload's roll and pitch (the start-up gate); outputs `robot[i].v`, `robot[i].omega` (to the plant), then the team's outputs
//! ([`team_motion::TEAM_OUTPUTS`]: route progress, reference, speeds, formation error, done).

use super::{Block, Ports, Status};
use crate::Error;
use crate::scenario::Scenario;
use team_motion::{INPUTS, OUTPUTS, TEAM_INPUTS, TEAM_OUTPUTS, TeamMotion};

/// Route following and the team law for the whole team.
pub struct Motion {
    model: TeamMotion,
    ports: Ports,
}

impl Motion {
    /// From the scenario's `[path]`, robots, start pose and `settle`.
    pub fn new(s: &Scenario) -> Result<Self, Error> {
        let n = s.robots().len();
        let model = TeamMotion::new(s.motion_config()).map_err(|message| Error::Scenario {
            source_name: s.name.clone(),
            message,
        })?;
        let mut input_names = Vec::new();
        let mut output_names = Vec::new();
        for i in 1..=n {
            input_names.extend(INPUTS.iter().map(|k| transport_plant::robot_var(i, k)));
            output_names.extend(OUTPUTS.iter().map(|k| transport_plant::robot_var(i, k)));
        }
        input_names.extend(TEAM_INPUTS.iter().map(|k| k.to_string()));
        output_names.extend(TEAM_OUTPUTS.iter().map(|o| o.0.to_string()));
        Ok(Self {
            model,
            ports: Ports::new("motion", input_names, output_names),
        })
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
    fn step(&mut self, t: f64, h: f64) -> Result<Status, Error> {
        let Ports {
            inputs, outputs, ..
        } = &mut self.ports;
        Ok(match self.model.step(t, h, inputs, outputs) {
            Some(reason) => Status::Stop(reason),
            None => Status::Continue,
        })
    }
}
