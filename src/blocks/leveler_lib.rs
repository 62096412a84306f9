//! PayloadLeveler called as a Rust library (the same model code the FMU runs), as a block.

use super::leveler_fmu::LevelerVrs;
use super::{Block, Ports, Status, leveler_ports};
use crate::Error;
use crate::scenario::Scenario;
use fmu::{Model, Store, VarTable};
use payload_leveler::PayloadLeveler;

/// Robot `i`'s controller, in process.
pub struct LibLeveler {
    model: PayloadLeveler,
    store: Store,
    vr: LevelerVrs,
    ports: Ports,
}

struct NoLog;
impl fmu::Log for NoLog {
    fn warning(&mut self, _: &str) {}
    fn event(&mut self, _: &str) {}
}

impl LibLeveler {
    /// Robot `i`'s controller (0-based; named `robot{i+1}`).
    pub fn new(s: &Scenario, i: usize) -> Result<Self, Error> {
        let table: VarTable =
            PayloadLeveler::table(&()).map_err(|e| Error::Invalid(e.to_string()))?;
        let mut store = table.start_store();
        let vr = |n: &str| {
            table
                .by_name(n)
                .map(|v| v.vr)
                .ok_or_else(|| Error::Invalid(format!("no variable {n}")))
        };
        let (params, mode) = super::params::leveler_parameters(s, i);
        for (name, value) in params {
            store.reals[vr(name)? as usize] = value;
        }
        store.integers[vr("mode")? as usize] = mode;
        let mut model =
            PayloadLeveler::new(&(), &table).map_err(|e| Error::Invalid(e.to_string()))?;
        model
            .initialize(&mut store, 0.0, &mut NoLog)
            .map_err(|e| Error::Invalid(e.to_string()))?;
        let mut b = Self {
            vr: LevelerVrs::resolve(|n, _| vr(n))?,
            model,
            store,
            ports: leveler_ports(&format!("robot{}", i + 1)),
        };
        b.read_outputs();
        Ok(b)
    }

    fn write_inputs(&mut self) {
        for (vr, v) in self.vr.inputs.iter().zip(&self.ports.inputs) {
            self.store.reals[*vr as usize] = *v;
        }
    }

    fn read_outputs(&mut self) {
        let (r, f) = (&self.store.reals, &self.store.booleans);
        let o = [
            r[self.vr.reals[0] as usize],
            r[self.vr.reals[1] as usize],
            f[self.vr.flags[0] as usize] as u8 as f64,
            f[self.vr.flags[1] as usize] as u8 as f64,
        ];
        self.ports.outputs.copy_from_slice(&o);
    }
}

impl Block for LibLeveler {
    fn describe(&self) -> Option<String> {
        Some("PayloadLeveler called as levelsim's library, per robot, in process".into())
    }
    fn ports(&self) -> &Ports {
        &self.ports
    }
    fn ports_mut(&mut self) -> &mut Ports {
        &mut self.ports
    }
    /// The model's own initial dependencies (PayloadLeveler's table): the target on the
    /// measured length, nothing else on an input.
    fn initial_dependencies(&self) -> Vec<Option<Vec<usize>>> {
        let length = payload_leveler::INPUTS
            .iter()
            .position(|n| *n == payload_leveler::names::PISTON_LENGTH);
        (0..self.ports.outputs.len())
            .map(|o| {
                Some(if o == 1 {
                    length.into_iter().collect()
                } else {
                    Vec::new()
                })
            })
            .collect()
    }
    /// As the FMU's Initialization Mode: the initial state from the inputs given (the same
    /// `initialize` the FMU runs at its exit; it resets nothing but the start-up).
    fn update_initial(&mut self) -> Result<(), Error> {
        self.write_inputs();
        self.model
            .initialize(&mut self.store, 0.0, &mut NoLog)
            .map_err(|e| Error::Invalid(format!("{}: {e}", self.ports.name)))?;
        self.read_outputs();
        Ok(())
    }
    fn step(&mut self, t: f64, h: f64) -> Result<Status, Error> {
        self.write_inputs();
        self.model
            .do_step(&mut self.store, t, h, &mut NoLog)
            .map_err(|e| Error::Invalid(format!("{}: {e}", self.ports.name)))?;
        self.read_outputs();
        Ok(Status::Continue)
    }
}
