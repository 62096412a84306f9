//! The FMI 2 calls a block makes on one instance ([`Fmi2Calls`]): an
//! [`fmi2_import::Instance`] in this process, or a [`crate::blocks::isolate::Remote`] whose FMU runs in
//! a host process of its own. A block written against the trait does not know which.

use crate::Error;
use fmi2_import::Instance;

/// The value references one communication step exchanges ([`Fmi2Calls::exchange`]).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct StepIo {
    /// Real inputs set before `fmi2DoStep`.
    pub inputs: Vec<u32>,
    /// Real outputs read after it.
    pub reals: Vec<u32>,
    /// Boolean outputs read after it.
    pub flags: Vec<u32>,
}

/// One FMI 2 Co-Simulation instance, as the blocks use it.
pub trait Fmi2Calls: Send {
    /// `fmi2SetupExperiment`.
    fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), Error>;
    /// `fmi2EnterInitializationMode`.
    fn enter_initialization_mode(&mut self) -> Result<(), Error>;
    /// `fmi2ExitInitializationMode`.
    fn exit_initialization_mode(&mut self) -> Result<(), Error>;
    /// `fmi2SetReal`.
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error>;
    /// `fmi2SetInteger`.
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Error>;
    /// `fmi2GetReal` into `out` (as long as `vrs`).
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), Error>;
    /// `fmi2GetBoolean` into `out` (as long as `vrs`).
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), Error>;
    /// `fmi2DoStep`; `Ok(false)` if the FMU discarded the step.
    fn do_step(&mut self, t: f64, h: f64) -> Result<bool, Error>;
    /// Announce the value references [`Fmi2Calls::exchange`] will be given (a remote instance
    /// sends them once instead of every step).
    fn prepare(&mut self, _io: &StepIo) -> Result<(), Error> {
        Ok(())
    }
    /// One communication step: `fmi2SetReal(io.inputs, inputs)`, `fmi2DoStep(t, h)`, then
    /// `fmi2GetReal(io.reals)` and `fmi2GetBoolean(io.flags)`; `Ok(false)` (nothing read) if
    /// the step was discarded. A remote instance makes it one request and one answer.
    fn exchange(
        &mut self,
        io: &StepIo,
        t: f64,
        h: f64,
        inputs: &[f64],
        reals: &mut [f64],
        flags: &mut [bool],
    ) -> Result<bool, Error> {
        self.set_real(&io.inputs, inputs)?;
        if !self.do_step(t, h)? {
            return Ok(false);
        }
        self.get_real(&io.reals, reals)?;
        self.get_boolean(&io.flags, flags)?;
        Ok(true)
    }
}

impl Fmi2Calls for Instance {
    fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), Error> {
        Ok(Instance::setup_experiment(self, start, stop)?)
    }
    fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        Ok(Instance::enter_initialization_mode(self)?)
    }
    fn exit_initialization_mode(&mut self) -> Result<(), Error> {
        Ok(Instance::exit_initialization_mode(self)?)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        Ok(Instance::set_real(self, vrs, values)?)
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Error> {
        Ok(Instance::set_integer(self, vrs, values)?)
    }
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), Error> {
        Ok(Instance::get_real(self, vrs, out)?)
    }
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), Error> {
        Ok(Instance::get_boolean(self, vrs, out)?)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<bool, Error> {
        Ok(Instance::do_step(self, t, h)?)
    }
}
