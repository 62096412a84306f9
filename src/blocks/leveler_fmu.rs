//! PayloadLeveler.fmu (one instance per robot) through the importer, as a block.

use super::{Block, Ports, Status, leveler_ports};
use crate::Error;
use crate::scenario::Scenario;
use fmi2_import::{Fmu, Instance};
use modeldescription::VarType;
use std::sync::Arc;

/// Value references of the exchanged PayloadLeveler variables, resolved by name once.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LevelerVrs {
    /// `payload_leveler::INPUTS`.
    pub inputs: [u32; 6],
    /// `payload_leveler::REAL_OUTPUTS`.
    pub reals: [u32; 2],
    /// `payload_leveler::BOOLEAN_OUTPUTS`.
    pub flags: [u32; 2],
}

impl LevelerVrs {
    pub(crate) fn resolve(vr: impl Fn(&str, VarType) -> Result<u32, Error>) -> Result<Self, Error> {
        let mut v = Self {
            inputs: [0; 6],
            reals: [0; 2],
            flags: [0; 2],
        };
        for (slot, name) in v.inputs.iter_mut().zip(payload_leveler::INPUTS) {
            *slot = vr(name, VarType::Real)?;
        }
        for (slot, name) in v.reals.iter_mut().zip(payload_leveler::REAL_OUTPUTS) {
            *slot = vr(name, VarType::Real)?;
        }
        for (slot, name) in v.flags.iter_mut().zip(payload_leveler::BOOLEAN_OUTPUTS) {
            *slot = vr(name, VarType::Boolean)?;
        }
        Ok(v)
    }
}

/// Robot `i`'s PayloadLeveler.fmu instance.
pub struct FmuLeveler {
    inst: Instance,
    vr: LevelerVrs,
    ports: Ports,
}

impl FmuLeveler {
    /// Instantiate and initialise robot `i`'s controller (0-based; named `robot{i+1}`).
    pub fn new(fmu: &Arc<Fmu>, s: &Scenario, i: usize) -> Result<Self, Error> {
        let name = format!("robot{}", i + 1);
        let mut inst = fmu.instantiate(&name, false, false)?;
        inst.setup_experiment(0.0, None)?;
        inst.enter_initialization_mode()?;
        let (params, mode) = super::params::leveler_parameters(s, i);
        for (p, value) in params {
            inst.set_real(&[fmu.vr(p, VarType::Real)?], &[value])?;
        }
        inst.set_integer(&[fmu.vr("mode", VarType::Integer)?], &[mode])?;
        inst.exit_initialization_mode()?;
        let vr = LevelerVrs::resolve(|n, t| Ok(fmu.vr(n, t)?))?;
        let mut b = Self {
            inst,
            vr,
            ports: leveler_ports(&name),
        };
        b.read_outputs()?;
        Ok(b)
    }

    fn read_outputs(&mut self) -> Result<(), Error> {
        let mut o = [0.0; 2];
        self.inst.get_real(&self.vr.reals, &mut o)?;
        let mut f = [false; 2];
        self.inst.get_boolean(&self.vr.flags, &mut f)?;
        self.ports
            .outputs
            .copy_from_slice(&[o[0], o[1], f[0] as u8 as f64, f[1] as u8 as f64]);
        Ok(())
    }
}

impl Block for FmuLeveler {
    fn ports(&self) -> &Ports {
        &self.ports
    }
    fn ports_mut(&mut self) -> &mut Ports {
        &mut self.ports
    }
    fn step(&mut self, t: f64, h: f64) -> Result<Status, Error> {
        self.inst.set_real(&self.vr.inputs, &self.ports.inputs)?;
        if !self.inst.do_step(t, h)? {
            return Err(Error::Invalid(format!(
                "{}: PayloadLeveler discarded the step at t = {t}",
                self.ports.name
            )));
        }
        self.read_outputs()?;
        Ok(Status::Continue)
    }
}
