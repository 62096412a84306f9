//! A leveler whose outputs are set from outside the diagram, each step (a controller written
//! in Python: `levelsim.Simulation(scenario, controller="python")`, the Gymnasium and
//! PettingZoo environments). Its inputs are gathered like any leveler's; its outputs
//! (`piston_force`, `piston_target`, `saturated`, `leveling_active`) hold what was last set.
//!
//! The simulation finds it among the diagram's blocks through [`Block::as_external`].

use super::{Block, Ports, Status, leveler_ports};
use crate::Error;

/// Robot `i`'s leveler, driven from outside.
pub struct ExternalLeveler {
    ports: Ports,
}

impl ExternalLeveler {
    /// Robot `i`'s (0-based; named `robot{i+1}`): no force, target 0, not saturated,
    /// start-up not done, until set.
    pub fn new(i: usize) -> Self {
        Self {
            ports: leveler_ports(&format!("robot{}", i + 1)),
        }
    }

    /// Set the outputs: `piston_force` \[N\] and `piston_target` \[m\] (finite, at most 1e6
    /// in size), `saturated`, `leveling_active`.
    pub fn set(
        &mut self,
        force: f64,
        target: f64,
        saturated: bool,
        active: bool,
    ) -> Result<(), Error> {
        for (what, x, unit) in [("piston_force", force, "N"), ("piston_target", target, "m")] {
            if !(x.is_finite() && x.abs() <= 1e6) {
                return Err(Error::Invalid(format!(
                    "{}: {what} = {x} {unit} must be finite and within [-1e6, 1e6]",
                    self.ports.name
                )));
            }
        }
        let out = [
            force,
            target,
            f64::from(u8::from(saturated)),
            f64::from(u8::from(active)),
        ];
        self.ports.outputs.copy_from_slice(&out);
        Ok(())
    }
}

impl Block for ExternalLeveler {
    fn ports(&self) -> &Ports {
        &self.ports
    }
    fn ports_mut(&mut self) -> &mut Ports {
        &mut self.ports
    }
    fn step(&mut self, _t: f64, _h: f64) -> Result<Status, Error> {
        Ok(Status::Continue)
    }
    fn as_external(&mut self) -> Option<&mut ExternalLeveler> {
        Some(self)
    }
    fn describe(&self) -> Option<String> {
        Some("set from Python each step (controller=\"python\"), per robot, in process".into())
    }
}
