//! PayloadLeveler.fmu (one instance per robot) through the importer, as a block: in this
//! process, or in a host process of its own ([`FmuLeveler::isolated`]), FMI 2.0 or FMI 3.0; the
//! block talks to any of them through [`FmuCalls`].

use super::calls::{Description, FmuCalls, OpenFmu, StepIo};
use super::contract::{self, Binding, Bound};
use super::{Block, Ports, Status, leveler_ports};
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

/// Robot `i`'s PayloadLeveler.fmu instance.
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
        to: Option<mpsc::Sender<(f64, f64, [f64; N_IN])>>,
        from: mpsc::Receiver<Result<[f64; 4], String>>,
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
    /// The FMU's variables for levelsim's signals, with their conversions.
    binding: Binding,
    io: StepIo,
    /// The present inputs in the FMU's units (scratch).
    sent: Vec<f64>,
    reals: Vec<f64>,
    flags: Vec<bool>,
    /// The last `piston_length` given \[m\] (the fallback of a missing `piston_target`).
    length: f64,
    name: String,
    t: f64,
    h: f64,
}

impl Stepper {
    fn new(inst: Box<dyn FmuCalls>, binding: Binding, name: String) -> Self {
        let io = StepIo {
            inputs: binding.inputs.iter().flatten().map(|b| b.vr).collect(),
            reals: binding.reals.iter().flatten().map(|b| b.vr).collect(),
            flags: binding.flags.iter().flatten().copied().collect(),
        };
        Self {
            inst,
            sent: Vec::with_capacity(io.inputs.len()),
            reals: vec![0.0; io.reals.len()],
            flags: vec![false; io.flags.len()],
            length: 0.0,
            io,
            binding,
            name,
            t: 0.0,
            h: 0.0,
        }
    }

    /// The inputs the FMU has, in its units.
    fn convert_inputs(&mut self, inputs: &[f64; N_IN]) {
        self.length = inputs[2];
        self.sent.clear();
        for (b, x) in self.binding.inputs.iter().zip(inputs) {
            if let Some(b) = b {
                self.sent.push(b.to_fmu(*x));
            }
        }
    }

    /// The block's outputs from what the FMU answered (`self.reals`, `self.flags`), in
    /// levelsim's units, the missing ones by the contract's fallbacks.
    fn outputs(&self) -> [f64; 4] {
        let mut r = self.reals.iter();
        let mut real = |b: &Option<Bound>, without: f64| match b {
            Some(b) => b.from_fmu(*r.next().expect("one value per bound output")),
            None => without,
        };
        let force = real(&self.binding.reals[0], 0.0);
        // no target: the measured length (finite, as every output must be)
        let target = real(&self.binding.reals[1], self.length);
        let mut f = self.flags.iter();
        let mut flag = |b: &Option<u32>, without: bool| match b {
            Some(_) => *f.next().expect("one value per bound flag"),
            None => without,
        };
        let saturated = flag(&self.binding.flags[0], false);
        let active = flag(&self.binding.flags[1], true);
        [force, target, saturated as u8 as f64, active as u8 as f64]
    }

    fn step(&mut self, inputs: &[f64; N_IN]) -> Result<[f64; 4], Error> {
        let (t, h) = (self.t, self.h);
        self.convert_inputs(inputs);
        if !self
            .inst
            .exchange(&self.io, t, h, &self.sent, &mut self.reals, &mut self.flags)?
        {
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
        Ok(self.outputs())
    }

    fn read(&mut self) -> Result<[f64; 4], Error> {
        self.inst.get_real(&self.io.reals, &mut self.reals)?;
        self.inst.get_boolean(&self.io.flags, &mut self.flags)?;
        Ok(self.outputs())
    }

    /// Set the present inputs (Initialization Mode).
    fn set_inputs(&mut self, inputs: &[f64]) -> Result<(), Error> {
        let mut a = [0.0; N_IN];
        a.copy_from_slice(inputs);
        self.convert_inputs(&a);
        let vrs = self.io.inputs.clone();
        self.inst.set_real(&vrs, &self.sent)
    }
}

/// The contract's `&'static` name for a port name (the ports are the contract's first names).
fn payload_leveler_name(n: &str) -> &'static str {
    contract::CONTRACT
        .iter()
        .find(|s| s.name == n)
        .map_or("", |s| s.name)
}

impl FmuLeveler {
    /// This instance described as `what` (for the summary and metrics).
    pub fn described(mut self, what: String) -> Self {
        self.what = what;
        self
    }

    /// Instantiate and initialise robot `i`'s controller (0-based; named `robot{i+1}`).
    /// `timeout`: run its calls on a watched thread (see `Backend`).
    pub fn new(
        fmu: &OpenFmu,
        s: &Scenario,
        i: usize,
        timeout: Option<Duration>,
    ) -> Result<Self, Error> {
        let name = format!("robot{}", i + 1);
        let inst = fmu.instantiate(&name)?;
        let watch = timeout.map(|t| (t, fmu.unpacked_dir()));
        Self::init(inst, &fmu.description(), fmu.path(), name, s, i, watch)
    }

    /// Robot `i`'s controller in a host process of its own (see [`crate::blocks::isolate`]): an exit,
    /// crash or hang of the FMU is a fault of the run, not the end of levelsim.
    pub fn isolated(fmu: &HostedFmu, s: &Scenario, i: usize) -> Result<Self, Error> {
        let name = format!("robot{}", i + 1);
        let inst = Remote::start(fmu, &name)?;
        Self::init(
            Box::new(inst),
            &fmu.description,
            &fmu.path,
            name,
            s,
            i,
            None,
        )
    }

    /// Initialise `inst` (described by `md`, from `file`) as robot `i`'s controller `name`; `watch` (the
    /// limit and the FMU's unpack folder): step it on a watched thread.
    fn init(
        mut inst: Box<dyn FmuCalls>,
        md: &Description,
        file: &std::path::Path,
        name: String,
        s: &Scenario,
        i: usize,
        watch: Option<(Duration, std::path::PathBuf)>,
    ) -> Result<Self, Error> {
        let c = &s.controller;
        let binding = contract::bind(md, file, &c.map, &c.parameters)?;
        let step_call = format!("{}DoStep", inst.standard().prefix());
        // a set-point other than level needs the FMU's target inputs
        if (c.target_roll_deg != 0.0 || c.target_pitch_deg != 0.0)
            && (binding.inputs[4].is_none() || binding.inputs[5].is_none())
        {
            return Err(Error::Invalid(format!(
                "{}: controller.target_roll_deg / target_pitch_deg ask for a set-point other than level, but {} has no target_roll and target_pitch inputs (map them with controller.map)",
                crate::blocks::calls::file_label(file),
                md.identifier()
            )));
        }
        inst.setup_experiment(0.0, None)?;
        inst.enter_initialization_mode()?;
        let (params, mode) = super::params::leveler_parameters(s, i);
        for (p, value) in params {
            if let Some(b) = binding.parameters.get(p) {
                inst.set_real(&[b.vr], &[b.to_fmu(value)])?;
            }
        }
        if let Some(b) = binding.parameters.get("mode") {
            inst.set_integer(&[b.vr], &[(b.to_fmu(f64::from(mode))).round() as i32])?;
        }
        for &(vr, ty, value) in &binding.own {
            match ty {
                VarType::Real => inst.set_real(&[vr], &[value])?,
                VarType::Boolean => inst.set_boolean(&[vr], &[value != 0.0])?,
                _ => inst.set_integer(&[vr], &[value.round().clamp(-2e9, 2e9) as i32])?,
            }
        }
        let missing = binding.missing.clone();
        let mut stepper = Stepper::new(inst, binding, name.clone());
        stepper.inst.prepare(&stepper.io)?;
        let mut ports = leveler_ports(&name);
        // in Initialization Mode: the initial state's values
        ports.outputs.copy_from_slice(&stepper.read()?);
        // the FMU's names of the ports (a missing input matches nothing; a missing output
        // is its fallback, a constant)
        let fmu_name = |ours: &str| -> Option<String> {
            match c.map.get(ours) {
                Some(m) => m.resolve().ok().map(|r| r.0),
                None => Some(ours.to_string()),
            }
            .filter(|_| !missing.contains(&payload_leveler_name(ours)))
        };
        let fmu_inputs: Vec<String> = ports
            .input_names
            .iter()
            .map(|n| fmu_name(n).unwrap_or_default())
            .collect();
        let initial = ports
            .output_names
            .iter()
            .map(|o| match fmu_name(o) {
                Some(f) => md.initial_dependencies(&f, &fmu_inputs),
                None => Some(Vec::new()),
            })
            .collect();
        let mut warnings = Vec::new();
        let id = md.identifier();
        let lacks = |n: &str| missing.contains(&n);
        if i == 0 {
            if c.leveling
                && c.preview
                && s.plant.lookahead.enabled
                && (lacks(payload_leveler::names::PREVIEW_ROLL_RATE)
                    || lacks(payload_leveler::names::PREVIEW_PITCH_RATE))
            {
                warnings.push(format!(
                    "controller.preview is on, but {id} has no preview_roll_rate and preview_pitch_rate inputs: it runs on feedback alone"
                ));
            }
            if c.load_gain_for(s.robots().len()) > 0.0 && lacks(payload_leveler::names::PISTON_LOAD)
            {
                warnings.push(format!(
                    "load sharing is on for {} robots (controller.load_gain), but {id} has no piston_load input: its pistons will not carry their shares",
                    s.robots().len()
                ));
            }
            if lacks(payload_leveler::names::LEVELING_ACTIVE) {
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

/// Where a leveler's calls run after initialisation: in the master's thread, or (`watch`: the
/// limit and the FMU's unpack folder) on a watched thread of its own.
fn running(stepper: Box<Stepper>, name: &str, watch: Watch) -> Result<Backend, Error> {
    let mut stepper = stepper;
    Ok(match watch {
        None => Backend::Direct(stepper),
        Some((timeout, unpacked)) => {
            let (to, rx) = mpsc::channel::<(f64, f64, [f64; N_IN])>();
            let (tx, from) = mpsc::channel();
            let thread = std::thread::Builder::new()
                .name(format!("fmu-{name}"))
                .spawn(move || {
                    while let Ok((t, h, inputs)) = rx.recv() {
                        stepper.t = t;
                        stepper.h = h;
                        let r = stepper.step(&inputs).map_err(|e| e.to_string());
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
        self.ports.outputs.copy_from_slice(&st.read()?);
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
        self.ports.outputs.copy_from_slice(&st.read()?);
        self.backend = running(st, &self.ports.name, watch)?;
        Ok(())
    }
    fn step(&mut self, t: f64, h: f64) -> Result<Status, Error> {
        let mut inputs = [0.0; N_IN];
        inputs.copy_from_slice(&self.ports.inputs);
        let out = match &mut self.backend {
            Backend::Initializing(_) => {
                return Err(Error::Invalid(format!(
                    "{}: stepped before initialisation ended",
                    self.ports.name
                )));
            }
            Backend::Direct(s) => {
                s.t = t;
                s.h = h;
                s.step(&inputs)?
            }
            Backend::Watched {
                to,
                from,
                timeout,
                hung,
                ..
            } => {
                let name = &self.ports.name;
                if *hung {
                    return Err(Error::Invalid(format!("{name}: the FMU hung earlier")));
                }
                if to
                    .as_ref()
                    .is_none_or(|to| to.send((t, h, inputs)).is_err())
                {
                    return Err(Error::Invalid(format!("{name}: the FMU's thread ended")));
                }
                match from.recv_timeout(*timeout) {
                    Ok(r) => r.map_err(Error::Invalid)?,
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
        };
        self.ports.outputs.copy_from_slice(&out);
        Ok(Status::Continue)
    }
}
