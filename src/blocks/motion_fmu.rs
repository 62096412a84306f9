//! TeamMotion.fmu (FMI 2.0 or 3.0) through the importer, as a block. Unlike the library block it is a stepped
//! block (not feed-through): `fmi2DoStep(t, h)` computes the commands from the inputs at `t`,
//! as any FMI master sees it. Under Gauss-Seidel (it steps first, on the plant's outputs at `t`)
//! the loop is the library's; under Jacobi the plant gets the commands one step later, as in
//! fmpy's and libcosim's runs of the SSP. It runs in this process or in a host process of its
//! own ([`crate::blocks::isolate`]); one step is one [`FmuCalls::exchange`].

use super::calls::{Description, FmuCalls, StepIo};
use super::{Block, Ports, Status};
use crate::Error;
use modeldescription::VarType;
use team_motion::{INPUTS, OUTPUTS, TEAM_INPUTS, TEAM_OUTPUTS, team_out};

/// TeamMotion.fmu.
pub struct FmuMotion {
    inst: Box<dyn FmuCalls>,
    /// Real inputs (all of [`INPUTS`] but `leveling_active`), robot by robot, then the
    /// [`TEAM_INPUTS`]; Boolean inputs: `robot[i].leveling_active`; Real outputs: every robot's
    /// `v`, `omega`, then the Real team outputs; Boolean outputs: `route_done`,
    /// `route_driving`.
    io: StepIo,
    real_in: Vec<f64>,
    bool_in: Vec<bool>,
    bool_out: Vec<bool>,
    ports: Ports,
    /// Per output, its initial dependencies on the inputs (from the FMU's ModelStructure).
    initial: Vec<Option<Vec<usize>>>,
    /// What runs (the file, in process or isolated, the standard), for the metrics.
    what: String,
}

impl FmuMotion {
    /// Take `inst`, an instance named `motion` of a TeamMotion.fmu described by `md`
    /// (exported for a team of `n` robots), into Initialization Mode;
    /// [`crate::sim::Diagram`] takes it through initialisation.
    pub fn new(mut inst: Box<dyn FmuCalls>, md: &Description, n: usize) -> Result<Self, Error> {
        inst.setup_experiment(0.0, None)?;
        inst.enter_initialization_mode()?;
        let vr = |name: &str, t| md.vr(name, t);
        let (mut input_names, mut output_names) = (Vec::new(), Vec::new());
        let (mut vr_real_in, mut vr_bool_in, mut vr_real_out) =
            (Vec::new(), Vec::new(), Vec::new());
        for i in 1..=n {
            for k in INPUTS {
                let name = transport_plant::robot_var(i, k);
                if k == INPUTS[team_motion::input::ACTIVE] {
                    vr_bool_in.push(vr(&name, VarType::Boolean)?);
                } else {
                    vr_real_in.push(vr(&name, VarType::Real)?);
                }
                input_names.push(name);
            }
            for k in OUTPUTS {
                let name = transport_plant::robot_var(i, k);
                vr_real_out.push(vr(&name, VarType::Real)?);
                output_names.push(name);
            }
        }
        for name in TEAM_INPUTS {
            vr_real_in.push(vr(name, VarType::Real)?);
            input_names.push(name.to_string());
        }
        for (name, _, _) in &TEAM_OUTPUTS[..team_out::REALS] {
            vr_real_out.push(vr(name, VarType::Real)?);
        }
        let vr_bool_out = vec![
            vr(TEAM_OUTPUTS[team_out::DONE].0, VarType::Boolean)?,
            vr(TEAM_OUTPUTS[team_out::DRIVING].0, VarType::Boolean)?,
        ];
        output_names.extend(TEAM_OUTPUTS.iter().map(|o| o.0.to_string()));
        let initial = output_names
            .iter()
            .map(|o| md.initial_dependencies(o, &input_names))
            .collect();
        let io = StepIo {
            inputs: vr_real_in,
            switches: vr_bool_in,
            reals: vr_real_out,
            flags: vr_bool_out,
        };
        inst.prepare(&io)?;
        let mut b = Self {
            initial,
            what: String::new(),
            inst,
            real_in: vec![0.0; io.inputs.len()],
            bool_in: vec![false; io.switches.len()],
            bool_out: vec![false; 2],
            io,
            ports: Ports::new("motion", input_names, output_names),
        };
        b.read()?;
        Ok(b)
    }

    /// The ports' inputs into `real_in` and `bool_in`.
    fn gather_inputs(&mut self) {
        let k = INPUTS.len();
        let n = self.bool_in.len();
        let (robots, team) = self.ports.inputs.split_at(n * k);
        for (i, u) in robots.chunks_exact(k).enumerate() {
            self.real_in[(k - 1) * i..(k - 1) * (i + 1)].copy_from_slice(&u[..k - 1]);
            self.bool_in[i] = u[k - 1] != 0.0;
        }
        self.real_in[(k - 1) * n..].copy_from_slice(team);
    }

    fn write_inputs(&mut self) -> Result<(), Error> {
        self.gather_inputs();
        self.inst.set_real(&self.io.inputs, &self.real_in)?;
        self.inst.set_boolean(&self.io.switches, &self.bool_in)
    }

    fn read(&mut self) -> Result<(), Error> {
        let m = self.io.reals.len();
        self.inst
            .get_real(&self.io.reals, &mut self.ports.outputs[..m])?;
        self.inst.get_boolean(&self.io.flags, &mut self.bool_out)?;
        self.flags_to_ports();
        Ok(())
    }

    /// The Boolean outputs as 0/1 on their ports.
    fn flags_to_ports(&mut self) {
        let m = self.io.reals.len();
        for (o, f) in self.ports.outputs[m..].iter_mut().zip(&self.bool_out) {
            *o = if *f { 1.0 } else { 0.0 };
        }
    }
}

impl FmuMotion {
    /// Say what the block runs (its file, isolation and standard; metrics' `motion`).
    pub fn described(mut self, what: String) -> Self {
        self.what = what;
        self
    }
}

impl Block for FmuMotion {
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
        self.write_inputs()?;
        self.read()
    }
    fn exit_initialization(&mut self) -> Result<(), Error> {
        self.inst.exit_initialization_mode()?;
        self.read()
    }
    fn step(&mut self, t: f64, h: f64) -> Result<Status, Error> {
        self.gather_inputs();
        let m = self.io.reals.len();
        let ok = self.inst.exchange(
            &self.io,
            t,
            h,
            &self.real_in,
            &self.bool_in,
            &mut self.ports.outputs[..m],
            &mut self.bool_out,
        )?;
        if ok {
            self.flags_to_ports();
            Ok(Status::Continue)
        } else {
            // the state the step failed in, for the last row
            self.read()?;
            Ok(Status::Stop(self.inst.terminated_reason().unwrap_or_else(
                || format!("TeamMotion discarded the step at t = {t}"),
            )))
        }
    }
}
