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
    /// Per output, its initial dependencies on the inputs (from the FMU's ModelStructure).
    initial: Vec<Option<Vec<usize>>>,
}

impl FmuPlant {
    /// Instantiate `fmu` (exported for a plant of `n` robots) and enter Initialization Mode;
    /// [`crate::sim::Diagram`] takes it through initialisation.
    pub fn new(fmu: &OpenFmu, n: usize) -> Result<Self, Error> {
        let mut inst = fmu.instantiate("plant")?;
        inst.setup_experiment(0.0, None)?;
        inst.enter_initialization_mode()?;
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
        let md = fmu.description();
        let initial = output_names
            .iter()
            .map(|o| md.initial_dependencies(o, &input_names))
            .collect();
        let mut ports = Ports::new("plant", input_names, output_names);
        // in Initialization Mode: the initial state's values
        inst.get_real(&vr_out, &mut ports.outputs)?;
        Ok(Self {
            inst,
            vr_in,
            vr_out,
            ports,
            initial,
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
    fn initial_dependencies(&self) -> Vec<Option<Vec<usize>>> {
        self.initial.clone()
    }
    fn update_initial(&mut self) -> Result<(), Error> {
        self.inst.set_real(&self.vr_in, &self.ports.inputs)?;
        self.inst.get_real(&self.vr_out, &mut self.ports.outputs)
    }
    fn exit_initialization(&mut self) -> Result<(), Error> {
        self.inst.exit_initialization_mode()?;
        self.inst.get_real(&self.vr_out, &mut self.ports.outputs)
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
