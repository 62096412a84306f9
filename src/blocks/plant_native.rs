//! The plant-ode world linked in, as a block with TransportPlant.fmu's ports.

use super::{Block, Ports, Status, ports};
use crate::Error;
use plant_ode::Plant;

/// The native plant.
pub struct NativePlant {
    plant: Plant,
    ports: Ports,
}

impl NativePlant {
    /// Wrap a built plant.
    pub fn new(plant: Plant) -> Self {
        let n = plant.robot_count();
        let mut names = Vec::new();
        for i in 1..=n {
            for k in transport_plant::ROBOT_INPUT_NAMES {
                names.push(transport_plant::robot_var(i, k));
            }
        }
        let mut ports = Ports::new("plant", names, ports(transport_plant::output_names(n)));
        transport_plant::output_values(&plant, &mut ports.outputs);
        Self { plant, ports }
    }

    /// The world (for analysis).
    pub fn plant(&self) -> &Plant {
        &self.plant
    }
}

impl Block for NativePlant {
    fn ports(&self) -> &Ports {
        &self.ports
    }
    fn ports_mut(&mut self) -> &mut Ports {
        &mut self.ports
    }
    fn step(&mut self, _t: f64, h: f64) -> Result<Status, Error> {
        for (i, u) in self.ports.inputs.chunks_exact(3).enumerate() {
            self.plant.set_inputs(i, u[0], u[1], u[2]);
        }
        let r = self.plant.step(h);
        transport_plant::output_values(&self.plant, &mut self.ports.outputs);
        Ok(match r {
            Ok(()) => Status::Continue,
            Err(f) => Status::Stop(f.to_string()),
        })
    }
}
