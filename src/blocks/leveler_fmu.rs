//! PayloadLeveler.fmu (one instance per robot) through the importer, as a block: in this
//! process, or in a host process of its own ([`FmuLeveler::isolated`]), FMI 2.0 or FMI 3.0; the
//! block talks to any of them through [`FmuCalls`].

use super::calls::{Description, FmuCalls, OpenFmu, StepIo, named};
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
    vr: LevelerVrs,
    io: StepIo,
    name: String,
    t: f64,
    h: f64,
}

impl Stepper {
    fn step(&mut self, inputs: &[f64; N_IN]) -> Result<[f64; 4], Error> {
        let (t, h) = (self.t, self.h);
        let (mut o, mut f) = ([0.0; 2], [false; 2]);
        if !self.inst.exchange(&self.io, t, h, inputs, &mut o, &mut f)? {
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
        Ok([o[0], o[1], f[0] as u8 as f64, f[1] as u8 as f64])
    }

    fn read(&mut self) -> Result<[f64; 4], Error> {
        let mut o = [0.0; 2];
        self.inst.get_real(&self.vr.reals, &mut o)?;
        let mut f = [false; 2];
        self.inst.get_boolean(&self.vr.flags, &mut f)?;
        Ok([o[0], o[1], f[0] as u8 as f64, f[1] as u8 as f64])
    }
}

impl FmuLeveler {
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
        let vr_of = |n: &str, t| md.vr(n, t).map_err(|e| named(file, md.standard(), e));
        let step_call = format!("{}DoStep", inst.standard().prefix());
        inst.setup_experiment(0.0, None)?;
        inst.enter_initialization_mode()?;
        let (params, mode) = super::params::leveler_parameters(s, i);
        for (p, value) in params {
            inst.set_real(&[vr_of(p, VarType::Real)?], &[value])?;
        }
        inst.set_integer(&[vr_of("mode", VarType::Integer)?], &[mode])?;
        let vr = LevelerVrs::resolve(vr_of)?;
        let io = StepIo {
            inputs: vr.inputs.to_vec(),
            reals: vr.reals.to_vec(),
            flags: vr.flags.to_vec(),
        };
        inst.prepare(&io)?;
        let mut ports = leveler_ports(&name);
        let mut stepper = Stepper {
            inst,
            vr,
            io,
            name: name.clone(),
            t: 0.0,
            h: 0.0,
        };
        // in Initialization Mode: the initial state's values
        ports.outputs.copy_from_slice(&stepper.read()?);
        let initial = ports
            .output_names
            .iter()
            .map(|o| md.initial_dependencies(o, &ports.input_names))
            .collect();
        Ok(Self {
            backend: Backend::Initializing(Some((Box::new(stepper), watch))),
            initial,
            ports,
            step_call,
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
        let vrs = st.io.inputs.clone();
        st.inst.set_real(&vrs, &self.ports.inputs)?;
        self.ports.outputs.copy_from_slice(&st.read()?);
        Ok(())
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
