//! TransportPlant.fmu (FMI 2.0 or 3.0) through the importer, as a block: in this process, or
//! in a host process of its own ([`crate::blocks::isolate`]); one step is one
//! [`FmuCalls::exchange`] (one request to a host).

use super::calls::{Description, FmuCalls, StepIo};
use super::{Block, Ports, Status, ports};
use crate::Error;
use modeldescription::VarType;

/// TransportPlant.fmu.
pub struct FmuPlant {
    inst: Box<dyn FmuCalls>,
    io: StepIo,
    ports: Ports,
    /// Per output, its initial dependencies on the inputs (from the FMU's ModelStructure).
    initial: Vec<Option<Vec<usize>>>,
    /// What runs (the file, in process or isolated, the standard), for the metrics.
    what: String,
}

impl FmuPlant {
    /// Take `inst`, an instance named `plant` of a TransportPlant.fmu described by `md`
    /// (exported for a plant of `n` robots), into Initialization Mode;
    /// [`crate::sim::Diagram`] takes it through initialisation.
    pub fn new(mut inst: Box<dyn FmuCalls>, md: &Description, n: usize) -> Result<Self, Error> {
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
                .map(|name| md.vr(name, VarType::Real))
                .collect::<Result<Vec<_>, _>>()
        };
        let io = StepIo {
            inputs: vrs(&input_names)?,
            reals: vrs(&output_names)?,
            ..StepIo::default()
        };
        inst.prepare(&io)?;
        let initial = output_names
            .iter()
            .map(|o| md.initial_dependencies(o, &input_names))
            .collect();
        let mut ports = Ports::new("plant", input_names, output_names);
        // in Initialization Mode: the initial state's values
        inst.get_real(&io.reals, &mut ports.outputs)?;
        Ok(Self {
            inst,
            io,
            ports,
            initial,
            what: String::new(),
        })
    }
}

impl FmuPlant {
    /// Say what the block runs (its file, isolation and standard; metrics' `plant`).
    pub fn described(mut self, what: String) -> Self {
        self.what = what;
        self
    }
}

impl Block for FmuPlant {
    fn ports(&self) -> &Ports {
        &self.ports
    }
    fn ports_mut(&mut self) -> &mut Ports {
        &mut self.ports
    }
    fn describe(&self) -> Option<String> {
        Some(self.what.clone())
    }
    fn initial_dependencies(&self) -> Vec<Option<Vec<usize>>> {
        self.initial.clone()
    }
    fn update_initial(&mut self) -> Result<(), Error> {
        self.inst.set_real(&self.io.inputs, &self.ports.inputs)?;
        self.inst.get_real(&self.io.reals, &mut self.ports.outputs)
    }
    fn exit_initialization(&mut self) -> Result<(), Error> {
        self.inst.exit_initialization_mode()?;
        self.inst.get_real(&self.io.reals, &mut self.ports.outputs)
    }
    fn step(&mut self, t: f64, h: f64) -> Result<Status, Error> {
        let ok = self.inst.exchange(
            &self.io,
            t,
            h,
            &self.ports.inputs,
            &[],
            &mut self.ports.outputs,
            &mut [],
        )?;
        if ok {
            Ok(Status::Continue)
        } else {
            // the state the step failed in, for the last row (allowed after fmi2Discard)
            self.inst
                .get_real(&self.io.reals, &mut self.ports.outputs)?;
            Ok(Status::Stop(self.inst.terminated_reason().unwrap_or_else(
                || format!("TransportPlant discarded the step at t = {t}"),
            )))
        }
    }
}
