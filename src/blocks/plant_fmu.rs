//! TransportPlant.fmu (FMI 2.0 or 3.0) through the importer, as a block.

use super::calls::{FmuCalls, OpenFmu};
use super::{Block, Ports, Status, ports};
use crate::Error;
use modeldescription::VarType;

/// TransportPlant.fmu.
pub struct FmuPlant {
    inst: Box<dyn FmuCalls>,
    vr_in: Vec<u32>,
    vr_out: Vec<u32>,
    ports: Ports,
}

impl FmuPlant {
    /// Instantiate and initialise `fmu` (exported for a plant of `n` robots).
    pub fn new(fmu: &OpenFmu, n: usize) -> Result<Self, Error> {
        let mut inst = fmu.instantiate("plant")?;
        inst.setup_experiment(0.0, None)?;
        inst.enter_initialization_mode()?;
        inst.exit_initialization_mode()?;
        let mut input_names = Vec::new();
        for i in 1..=n {
            for k in transport_plant::ROBOT_INPUT_NAMES {
                input_names.push(transport_plant::robot_var(i, k));
            }
        }
        let output_names = ports(transport_plant::output_names(n));
        let vrs = |names: &[String]| {
            names
                .iter()
                .map(|name| fmu.vr(name, VarType::Real))
                .collect::<Result<Vec<_>, _>>()
        };
        let vr_in = vrs(&input_names)?;
        let vr_out = vrs(&output_names)?;
        let mut ports = Ports::new("plant", input_names, output_names);
        inst.get_real(&vr_out, &mut ports.outputs)?;
        Ok(Self {
            inst,
            vr_in,
            vr_out,
            ports,
        })
    }
}

impl Block for FmuPlant {
    fn ports(&self) -> &Ports {
        &self.ports
    }
    fn ports_mut(&mut self) -> &mut Ports {
        &mut self.ports
    }
    fn step(&mut self, t: f64, h: f64) -> Result<Status, Error> {
        self.inst.set_real(&self.vr_in, &self.ports.inputs)?;
        let ok = self.inst.do_step(t, h)?;
        self.inst.get_real(&self.vr_out, &mut self.ports.outputs)?;
        if ok {
            Ok(Status::Continue)
        } else {
            Ok(Status::Stop(self.inst.terminated_reason().unwrap_or_else(
                || format!("TransportPlant discarded the step at t = {t}"),
            )))
        }
    }
}
