//! TeamMotion.fmu (FMI 2.0 or 3.0) through the importer, as a block. Unlike the library block it is a stepped
//! block (not feed-through): `fmi2DoStep(t, h)` computes the commands from the inputs at `t`,
//! as any FMI master sees it. Under Gauss-Seidel (it steps first, on the plant's outputs at `t`)
//! the loop is the library's; under Jacobi the plant gets the commands one step later, as in
//! fmpy's and libcosim's runs of the SSP.

use super::calls::{FmuCalls, OpenFmu};
use super::{Block, Ports, Status};
use crate::Error;
use modeldescription::VarType;
use team_motion::{INPUTS, OUTPUTS, TEAM_INPUTS, TEAM_OUTPUTS, team_out};

/// TeamMotion.fmu.
pub struct FmuMotion {
    inst: Box<dyn FmuCalls>,
    /// Real inputs (all of [`INPUTS`] but `leveling_active`), robot by robot, then the
    /// [`TEAM_INPUTS`].
    vr_real_in: Vec<u32>,
    /// `robot[i].leveling_active`.
    vr_bool_in: Vec<u32>,
    /// Real outputs: every robot's `v`, `omega`, then the Real team outputs.
    vr_real_out: Vec<u32>,
    /// `route_done`, `route_driving`.
    vr_bool_out: Vec<u32>,
    real_in: Vec<f64>,
    bool_in: Vec<bool>,
    bool_out: Vec<bool>,
    ports: Ports,
    /// Per output, its initial dependencies on the inputs (from the FMU's ModelStructure).
    initial: Vec<Option<Vec<usize>>>,
}

impl FmuMotion {
    /// Instantiate `fmu` (exported for a team of `n` robots) and enter Initialization Mode;
    /// [`crate::sim::Diagram`] takes it through initialisation.
    pub fn new(fmu: &OpenFmu, n: usize) -> Result<Self, Error> {
        let mut inst = fmu.instantiate("motion")?;
        inst.setup_experiment(0.0, None)?;
        inst.enter_initialization_mode()?;
        let vr = |name: &str, t| fmu.vr(name, t);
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
        let md = fmu.description();
        let initial = output_names
            .iter()
            .map(|o| md.initial_dependencies(o, &input_names))
            .collect();
        let mut b = Self {
            initial,
            inst,
            real_in: vec![0.0; vr_real_in.len()],
            bool_in: vec![false; vr_bool_in.len()],
            bool_out: vec![false; 2],
            vr_real_in,
            vr_bool_in,
            vr_real_out,
            vr_bool_out,
            ports: Ports::new("motion", input_names, output_names),
        };
        b.read()?;
        Ok(b)
    }

    fn write_inputs(&mut self) -> Result<(), Error> {
        let k = INPUTS.len();
        let n = self.bool_in.len();
        let (robots, team) = self.ports.inputs.split_at(n * k);
        for (i, u) in robots.chunks_exact(k).enumerate() {
            self.real_in[(k - 1) * i..(k - 1) * (i + 1)].copy_from_slice(&u[..k - 1]);
            self.bool_in[i] = u[k - 1] != 0.0;
        }
        self.real_in[(k - 1) * n..].copy_from_slice(team);
        self.inst.set_real(&self.vr_real_in, &self.real_in)?;
        self.inst.set_boolean(&self.vr_bool_in, &self.bool_in)
    }

    fn read(&mut self) -> Result<(), Error> {
        let m = self.vr_real_out.len();
        self.inst
            .get_real(&self.vr_real_out, &mut self.ports.outputs[..m])?;
        self.inst
            .get_boolean(&self.vr_bool_out, &mut self.bool_out)?;
        for (o, f) in self.ports.outputs[m..].iter_mut().zip(&self.bool_out) {
            *o = if *f { 1.0 } else { 0.0 };
        }
        Ok(())
    }
}

impl Block for FmuMotion {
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
        self.write_inputs()?;
        self.read()
    }
    fn exit_initialization(&mut self) -> Result<(), Error> {
        self.inst.exit_initialization_mode()?;
        self.read()
    }
    fn step(&mut self, t: f64, h: f64) -> Result<Status, Error> {
        self.write_inputs()?;
        let ok = self.inst.do_step(t, h)?;
        self.read()?;
        if ok {
            Ok(Status::Continue)
        } else {
            Ok(Status::Stop(self.inst.terminated_reason().unwrap_or_else(
                || format!("TeamMotion discarded the step at t = {t}"),
            )))
        }
    }
}
