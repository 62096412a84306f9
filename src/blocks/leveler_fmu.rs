//! A controller FMU through the importer, as a block: PayloadLeveler.fmu or a foreign one
//! bound by the contract ([`contract`]), one instance per robot (block `robot{i}`) or one for
//! the whole team (block [`contract::TEAM_CONTROLLER`], `topology = "team"`); in this
//! process, or in a host process of its own ([`FmuLeveler::isolated`]), FMI 2.0 or FMI 3.0; the
//! block talks to any of them through [`FmuCalls`].

use super::calls::{Description, FmuCalls, OpenFmu, StepIo};
use super::contract::{self, Binding, Layout, Serves};
use super::{Block, Ports, Status};
use crate::Error;
use crate::blocks::isolate::{HostedFmu, Remote};
use crate::scenario::Scenario;
use modeldescription::VarType;
use std::sync::mpsc;
use std::time::Duration;

/// Number of exchanged inputs.
const N_IN: usize = payload_leveler::INPUTS.len();

/// Value references of the exchanged PayloadLeveler variables, resolved by name once.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LevelerVrs {
    /// `payload_leveler::INPUTS`.
    pub inputs: [u32; N_IN],
    /// `payload_leveler::REAL_OUTPUTS`.
    pub reals: [u32; 2],
    /// `payload_leveler::BOOLEAN_OUTPUTS`.
    pub flags: [u32; 2],
}

impl LevelerVrs {
    pub(crate) fn resolve(vr: impl Fn(&str, VarType) -> Result<u32, Error>) -> Result<Self, Error> {
        let mut v = Self {
            inputs: [0; N_IN],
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

/// Robot `i`'s controller instance, or the team's.
pub struct FmuLeveler {
    backend: Backend,
    ports: Ports,
    /// Per output, its initial dependencies on the inputs (from the FMU's ModelStructure).
    initial: Vec<Option<Vec<usize>>>,
    /// `fmi2DoStep` or `fmi3DoStep`, for messages.
    step_call: String,
    /// What runs (file, standard, topology, isolation).
    what: String,
    /// Features the scenario asks for that the FMU cannot take.
    warnings: Vec<String>,
}

/// A step limit and the FMU's unpack folder: step on a watched thread (`None`: directly).
type Watch = Option<(Duration, std::path::PathBuf)>;

/// Where the instance's calls run.
enum Backend {
    /// In Initialization Mode, in the master's thread (a placeholder only while it is being
    /// replaced: `None`); [`Block::exit_initialization`] moves it to `Direct` or `Watched`.
    Initializing(Option<(Box<Stepper>, Watch)>),
    /// In the master's thread (FMUs levelsim exported itself), or in a host process of its own
    /// (an FMU from elsewhere, isolated: [`Remote`] has its own watchdog).
    Direct(Box<Stepper>),
    /// On a thread of its own, each step under a watchdog (an FMU from elsewhere): a step
    /// that does not return within `timeout` stops the run; the hung thread is abandoned.
    Watched {
        /// `None` once dropped (which ends the thread's loop).
        to: Option<mpsc::Sender<(f64, f64, Vec<f64>)>>,
        from: mpsc::Receiver<Result<Vec<f64>, String>>,
        timeout: Duration,
        hung: bool,
        /// Joined on drop, so that the instance is freed and the FMU's unpack folder removed
        /// before the process ends (not left behind in the temporary folder).
        thread: Option<std::thread::JoinHandle<()>>,
        /// The FMU's unpack folder: removed on drop if the thread hangs (and so never drops
        /// its FMU); the mapped library stays valid while its file is unlinked.
        unpacked: std::path::PathBuf,
    },
}

impl Drop for FmuLeveler {
    fn drop(&mut self) {
        if let Backend::Watched {
            to,
            hung,
            thread,
            unpacked,
            ..
        } = &mut self.backend
        {
            drop(to.take());
            if *hung {
                let _ = std::fs::remove_dir_all(&*unpacked);
            } else if let Some(t) = thread.take() {
                // not in a step (the last one returned), so it ends at once
                let _ = t.join();
            }
        }
    }
}

/// The instance and what one step does with it.
struct Stepper {
    inst: Box<dyn FmuCalls>,
    /// The FMU's variables for the block's ports, with their conversions.
    binding: Binding,
    io: StepIo,
    /// The present inputs in the FMU's units (scratch).
    sent: Vec<f64>,
    reals: Vec<f64>,
    flags: Vec<bool>,
    /// Per output port: the input port of the same robot's `piston_length` (the fallback of
    /// a missing `piston_target`).
    length_port: Vec<Option<usize>>,
    /// The last inputs given, levelsim's units.
    given: Vec<f64>,
    name: String,
    t: f64,
    h: f64,
}

impl Stepper {
    fn new(inst: Box<dyn FmuCalls>, binding: Binding, name: String) -> Self {
        let is_flag = |k: usize| binding.layout.outputs[k].signal.ty == VarType::Boolean;
        let io = StepIo {
            inputs: binding.inputs.iter().flatten().map(|b| b.vr).collect(),
            switches: Vec::new(),
            reals: (0..binding.outputs.len())
                .filter(|&k| !is_flag(k))
                .filter_map(|k| binding.outputs[k].map(|b| b.vr))
                .collect(),
            flags: (0..binding.outputs.len())
                .filter(|&k| is_flag(k))
                .filter_map(|k| binding.outputs[k].map(|b| b.vr))
                .collect(),
        };
        let length_port = binding
            .layout
            .outputs
            .iter()
            .map(|p| binding.input_port(payload_leveler::names::PISTON_LENGTH, p.robot))
            .collect();
        Self {
            inst,
            sent: Vec::with_capacity(io.inputs.len()),
            reals: vec![0.0; io.reals.len()],
            flags: vec![false; io.flags.len()],
            given: vec![0.0; binding.inputs.len()],
            length_port,
            io,
            binding,
            name,
            t: 0.0,
            h: 0.0,
        }
    }

    /// The inputs the FMU has, in its units.
    fn convert_inputs(&mut self, inputs: &[f64]) {
        self.given.copy_from_slice(inputs);
        self.sent.clear();
        for (b, x) in self.binding.inputs.iter().zip(inputs) {
            if let Some(b) = b {
                self.sent.push(b.to_fmu(*x));
            }
        }
    }

    /// The block's outputs from what the FMU answered (`self.reals`, `self.flags`), in
    /// levelsim's units, the missing ones by the contract's fallbacks.
    fn outputs(&self, out: &mut [f64]) {
        let (mut r, mut f) = (self.reals.iter(), self.flags.iter());
        for (k, (port, b)) in self
            .binding
            .layout
            .outputs
            .iter()
            .zip(&self.binding.outputs)
            .enumerate()
        {
            out[k] = match (port.signal.ty, b) {
                (VarType::Boolean, Some(_)) => {
                    f64::from(u8::from(*f.next().expect("one value per bound flag")))
                }
                (_, Some(b)) => b.from_fmu(*r.next().expect("one value per bound output")),
                // the fallbacks: no force; no target: the measured length (finite, as every
                // output must be); not saturated; start-up done
                (_, None) => match port.signal.name {
                    payload_leveler::names::PISTON_TARGET => {
                        self.length_port[k].map_or(0.0, |p| self.given[p])
                    }
                    payload_leveler::names::LEVELING_ACTIVE => 1.0,
                    _ => 0.0,
                },
            };
        }
    }

    fn step(&mut self, inputs: &[f64], out: &mut [f64]) -> Result<(), Error> {
        let (t, h) = (self.t, self.h);
        self.convert_inputs(inputs);
        if !self.inst.exchange(
            &self.io,
            t,
            h,
            &self.sent,
            &[],
            &mut self.reals,
            &mut self.flags,
        )? {
            let p = self.inst.standard().prefix();
            let why = self
                .inst
                .terminated_reason()
                .unwrap_or_else(|| format!("it returned {p}Discard (or asked to terminate)"));
            return Err(Error::Invalid(format!(
                "{}: {p}DoStep at t = {t} did not complete: {why}",
                self.name
            )));
        }
        self.outputs(out);
        Ok(())
    }

    fn read(&mut self, out: &mut [f64]) -> Result<(), Error> {
        self.inst.get_real(&self.io.reals, &mut self.reals)?;
        self.inst.get_boolean(&self.io.flags, &mut self.flags)?;
        self.outputs(out);
        Ok(())
    }

    /// Set the present inputs (Initialization Mode).
    fn set_inputs(&mut self, inputs: &[f64]) -> Result<(), Error> {
        self.convert_inputs(inputs);
        let vrs = self.io.inputs.clone();
        self.inst.set_real(&vrs, &self.sent)
    }
}

impl FmuLeveler {
    /// This instance described as `what` (for the summary and metrics).
    pub fn described(mut self, what: String) -> Self {
        self.what = what;
        self
    }

    /// Instantiate and initialise the controller of robot `i` (0-based; block `robot{i+1}`),
    /// or with `Serves::Team` the team's (block [`contract::TEAM_CONTROLLER`]; `i` is
    /// then 0). `timeout`: run its calls on a watched thread (see `Backend`).
    pub fn new(
        fmu: &OpenFmu,
        s: &Scenario,
        i: usize,
        serves: Serves,
        timeout: Option<Duration>,
    ) -> Result<Self, Error> {
        let name = block_name(i, serves);
        let inst = fmu.instantiate(&name)?;
        let watch = timeout.map(|t| (t, fmu.unpacked_dir()));
        Self::init(
            inst,
            &fmu.description(),
            fmu.path(),
            name,
            s,
            i,
            serves,
            watch,
        )
    }

    /// The same in a host process of its own (see [`crate::blocks::isolate`]): an exit,
    /// crash or hang of the FMU is a fault of the run, not the end of levelsim.
    pub fn isolated(
        fmu: &HostedFmu,
        s: &Scenario,
        i: usize,
        serves: Serves,
    ) -> Result<Self, Error> {
        let name = block_name(i, serves);
        let inst = Remote::start(fmu, &name)?;
        Self::init(
            Box::new(inst),
            &fmu.description,
            &fmu.path,
            name,
            s,
            i,
            serves,
            None,
        )
    }

    /// Initialise `inst` (described by `md`, from `file`) as robot `i`'s controller (or the
    /// team's) `name`; `watch` (the limit and the FMU's unpack folder): step it on a watched
    /// thread.
    #[allow(clippy::too_many_arguments)]
    fn init(
        mut inst: Box<dyn FmuCalls>,
        md: &Description,
        file: &std::path::Path,
        name: String,
        s: &Scenario,
        i: usize,
        serves: Serves,
        watch: Option<(Duration, std::path::PathBuf)>,
    ) -> Result<Self, Error> {
        use payload_leveler::names as lev;
        let c = &s.controller;
        let binding = contract::bind(md, file, &c.map, &c.parameters, serves)?;
        let step_call = format!("{}DoStep", inst.standard().prefix());
        // a set-point other than level needs the FMU's target inputs
        if (c.target_roll_deg != 0.0 || c.target_pitch_deg != 0.0)
            && [lev::TARGET_ROLL, lev::TARGET_PITCH].iter().any(|n| {
                binding
                    .input_port(n, None)
                    .is_none_or(|k| binding.inputs[k].is_none())
            })
        {
            return Err(Error::Invalid(format!(
                "{}: controller.target_roll_deg / target_pitch_deg ask for a set-point other than level, but {} has no target_roll and target_pitch inputs (map them with controller.map)",
                crate::blocks::calls::file_label(file),
                md.identifier()
            )));
        }
        inst.setup_experiment(0.0, None)?;
        inst.enter_initialization_mode()?;
        // robot k's parameters (a shared one: this instance's robot's, or robot 1's for a team)
        let robots = s.robots().len();
        let per_robot: Vec<(Vec<(&'static str, f64)>, i32)> = match serves {
            Serves::Robot => vec![super::params::leveler_parameters(s, i)],
            Serves::Team(n) => (0..n)
                .map(|k| super::params::leveler_parameters(s, k))
                .collect(),
        };
        let limits = super::params::planning_parameters(s);
        for p in &binding.parameters {
            let (values, mode) = &per_robot[p.robot.unwrap_or(0)];
            let b = &p.bound;
            if p.name == "mode" {
                inst.set_integer(&[b.vr], &[(b.to_fmu(f64::from(*mode))).round() as i32])?;
            } else if p.name == contract::ROBOTS {
                inst.set_integer(&[b.vr], &[robots as i32])?;
            } else if let Some(&(_, value)) =
                values.iter().chain(&limits).find(|(n, _)| *n == p.name)
            {
                inst.set_real(&[b.vr], &[b.to_fmu(value)])?;
            }
        }
        for &(vr, ty, value) in &binding.own {
            match ty {
                VarType::Real => inst.set_real(&[vr], &[value])?,
                VarType::Boolean => inst.set_boolean(&[vr], &[value != 0.0])?,
                _ => inst.set_integer(&[vr], &[value.round().clamp(-2e9, 2e9) as i32])?,
            }
        }
        let missing = binding.missing.clone();
        let layout: &Layout = &binding.layout;
        let mut ports = Ports::new(
            &name,
            Layout::names(&layout.inputs),
            Layout::names(&layout.outputs),
        );
        // the FMU's names of the ports (a missing input matches nothing; a missing output
        // is its fallback, a constant)
        let fmu_inputs: Vec<String> = binding
            .input_names
            .iter()
            .map(|n| n.clone().unwrap_or_default())
            .collect();
        let initial = binding
            .output_names
            .iter()
            .map(|o| match o {
                Some(f) => md.initial_dependencies(f, &fmu_inputs),
                None => Some(Vec::new()),
            })
            .collect();
        let mut stepper = Stepper::new(inst, binding, name.clone());
        stepper.inst.prepare(&stepper.io)?;
        // in Initialization Mode: the initial state's values
        stepper.read(&mut ports.outputs)?;
        let mut warnings = Vec::new();
        let id = md.identifier();
        let lacks = |n: &str| missing.contains(&n);
        if i == 0 {
            if c.leveling
                && c.preview
                && s.plant.lookahead.enabled
                && (lacks(lev::PREVIEW_ROLL_RATE) || lacks(lev::PREVIEW_PITCH_RATE))
            {
                warnings.push(format!(
                    "controller.preview is on, but {id} has no preview_roll_rate and preview_pitch_rate inputs: it runs on feedback alone"
                ));
            }
            if c.load_gain_for(robots) > 0.0 && lacks(lev::PISTON_LOAD) {
                warnings.push(format!(
                    "load sharing is on for {robots} robots (controller.load_gain), but {id} has no piston_load input: its pistons will not carry their shares"
                ));
            }
            if lacks(lev::LEVELING_ACTIVE) {
                warnings.push(format!(
                    "{id} has no leveling_active output: the team takes start-up as done at once, and drives after `settle` seconds once the payload is level within settle_tolerance_deg"
                ));
            }
        }
        Ok(Self {
            backend: Backend::Initializing(Some((Box::new(stepper), watch))),
            initial,
            ports,
            step_call,
            what: String::new(),
            warnings,
        })
    }
}

/// The block's name: `robot{i+1}`, or the team controller's.
fn block_name(i: usize, serves: Serves) -> String {
    match serves {
        Serves::Robot => contract::leveler_block(i + 1),
        Serves::Team(_) => contract::TEAM_CONTROLLER.to_string(),
    }
}

/// Where a leveler's calls run after initialisation: in the master's thread, or (`watch`: the
/// limit and the FMU's unpack folder) on a watched thread of its own.
fn running(
    stepper: Box<Stepper>,
    name: &str,
    watch: Watch,
    outputs: usize,
) -> Result<Backend, Error> {
    let mut stepper = stepper;
    Ok(match watch {
        None => Backend::Direct(stepper),
        Some((timeout, unpacked)) => {
            let (to, rx) = mpsc::channel::<(f64, f64, Vec<f64>)>();
            let (tx, from) = mpsc::channel();
            let thread = std::thread::Builder::new()
                .name(format!("fmu-{name}"))
                .spawn(move || {
                    while let Ok((t, h, inputs)) = rx.recv() {
                        stepper.t = t;
                        stepper.h = h;
                        let mut out = vec![0.0; outputs];
                        let r = stepper
                            .step(&inputs, &mut out)
                            .map(|()| out)
                            .map_err(|e| e.to_string());
                        let failed = r.is_err();
                        if tx.send(r).is_err() || failed {
                            break;
                        }
                    }
                })
                .map_err(|e| Error::Invalid(format!("{name}: cannot start its thread: {e}")))?;
            Backend::Watched {
                to: Some(to),
                from,
                timeout,
                hung: false,
                thread: Some(thread),
                unpacked,
            }
        }
    })
}

impl Block for FmuLeveler {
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
        let Backend::Initializing(Some((st, _))) = &mut self.backend else {
            return Err(Error::Invalid(format!(
                "{}: not in Initialization Mode",
                self.ports.name
            )));
        };
        st.set_inputs(&self.ports.inputs)?;
        st.read(&mut self.ports.outputs)?;
        Ok(())
    }
    fn describe(&self) -> Option<String> {
        Some(self.what.clone())
    }
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }
    fn exit_initialization(&mut self) -> Result<(), Error> {
        let Backend::Initializing(pending) = &mut self.backend else {
            return Err(Error::Invalid(format!(
                "{}: not in Initialization Mode",
                self.ports.name
            )));
        };
        let Some((mut st, watch)) = pending.take() else {
            return Err(Error::Invalid(format!(
                "{}: its initialisation failed earlier",
                self.ports.name
            )));
        };
        st.inst.exit_initialization_mode()?;
        st.read(&mut self.ports.outputs)?;
        self.backend = running(st, &self.ports.name, watch, self.ports.outputs.len())?;
        Ok(())
    }
    fn step(&mut self, t: f64, h: f64) -> Result<Status, Error> {
        let Ports {
            name,
            inputs,
            outputs,
            ..
        } = &mut self.ports;
        match &mut self.backend {
            Backend::Initializing(_) => {
                return Err(Error::Invalid(format!(
                    "{name}: stepped before initialisation ended"
                )));
            }
            Backend::Direct(s) => {
                s.t = t;
                s.h = h;
                s.step(inputs, outputs)?;
            }
            Backend::Watched {
                to,
                from,
                timeout,
                hung,
                ..
            } => {
                if *hung {
                    return Err(Error::Invalid(format!("{name}: the FMU hung earlier")));
                }
                if to
                    .as_ref()
                    .is_none_or(|to| to.send((t, h, inputs.clone())).is_err())
                {
                    return Err(Error::Invalid(format!("{name}: the FMU's thread ended")));
                }
                match from.recv_timeout(*timeout) {
                    Ok(r) => outputs.copy_from_slice(&r.map_err(Error::Invalid)?),
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        *hung = true;
                        return Err(Error::Invalid(format!(
                            "{name}: {} at t = {t} did not return within {} s (the FMU hangs; its thread is abandoned)",
                            self.step_call,
                            timeout.as_secs_f64()
                        )));
                    }
                    Err(mpsc::RecvTimeoutError::Disconnected) => {
                        return Err(Error::Invalid(format!("{name}: the FMU's thread ended")));
                    }
                }
            }
        }
        Ok(Status::Continue)
    }
}
