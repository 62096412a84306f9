//! The calls a block makes on one FMU instance ([`FmuCalls`]), whatever the standard: an FMI 2
//! [`fmi2_import::Instance`], an FMI 3 [`fmi3_import::Instance`] ([`Fmi3Calls`]), both in this
//! process, or a [`crate::blocks::isolate::Remote`] whose FMU (of either standard) runs in a
//! host process of its own. A block written against the trait does not know which.
//!
//! [`OpenFmu`] is an FMU of either standard, detected by its `modelDescription.xml`'s
//! `fmiVersion`; [`Description`] its description alone (what the master reads without loading
//! the binary). The trait's calls are named after FMI 2 (`set_real`, `do_step`); on an FMI 3
//! instance they are `fmi3SetFloat64`, `fmi3SetInt32`, `fmi3DoStep`, ...; `setup_experiment`'s
//! start and stop go to `fmi3EnterInitializationMode`.

use crate::Error;
use modeldescription::{ModelDescription, VarType};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The FMI standard an FMU implements.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Standard {
    /// FMI 2.0.
    Fmi2,
    /// FMI 3.0.
    Fmi3,
}

impl Standard {
    /// The prefix of its functions and statuses: `fmi2` or `fmi3`.
    pub fn prefix(self) -> &'static str {
        match self {
            Standard::Fmi2 => "fmi2",
            Standard::Fmi3 => "fmi3",
        }
    }

    /// The standard of the FMU `path`, from its `modelDescription.xml`'s `fmiVersion` (read
    /// without parsing the rest). A version other than 2.0 or 3.x is refused by name.
    pub fn of_file(path: &Path) -> Result<Self, Error> {
        let text = fmi2_import::read_entry(
            path,
            "modelDescription.xml",
            modeldescription::MAX_DESCRIPTION_BYTES,
        )?
        .ok_or_else(|| {
            Error::Import(fmi2_import::ImportError::MissingDescription {
                path: path.to_path_buf(),
            })
        })?;
        match fmi2_import::sniff_version(&text).as_deref() {
            Some("2.0") => Ok(Standard::Fmi2),
            Some(v) if v.starts_with("3.") => Ok(Standard::Fmi3),
            Some(v) => Err(Error::Invalid(format!(
                "{}: fmiVersion is \"{v}\": FMI {v} FMUs are not supported (FMI 2.0 and FMI 3.0 Co-Simulation are)",
                path.display()
            ))),
            None => Err(Error::Invalid(format!(
                "{}: its modelDescription.xml has no fmiVersion attribute",
                path.display()
            ))),
        }
    }
}

impl fmt::Display for Standard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Standard::Fmi2 => "FMI 2.0",
            Standard::Fmi3 => "FMI 3.0",
        })
    }
}

/// The value references one communication step exchanges ([`FmuCalls::exchange`]).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct StepIo {
    /// Real (Float64) inputs set before the step.
    pub inputs: Vec<u32>,
    /// Boolean inputs set before the step.
    pub switches: Vec<u32>,
    /// Real (Float64) outputs read after it.
    pub reals: Vec<u32>,
    /// Boolean outputs read after it.
    pub flags: Vec<u32>,
}

/// One Co-Simulation instance, as the blocks use it (FMI 2 names; see the module's text for
/// FMI 3).
pub trait FmuCalls: Send {
    /// The standard the instance speaks.
    fn standard(&self) -> Standard;
    /// `fmi2SetupExperiment` (FMI 3: kept for `fmi3EnterInitializationMode`).
    fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), Error>;
    /// Enter initialisation mode.
    fn enter_initialization_mode(&mut self) -> Result<(), Error>;
    /// Exit initialisation mode.
    fn exit_initialization_mode(&mut self) -> Result<(), Error>;
    /// `fmi2SetReal` / `fmi3SetFloat64`.
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error>;
    /// `fmi2SetInteger` / `fmi3SetInt32`.
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Error>;
    /// `fmi2SetBoolean` / `fmi3SetBoolean`.
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), Error>;
    /// `fmi2GetReal` / `fmi3GetFloat64` into `out` (as long as `vrs`).
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), Error>;
    /// `fmi2GetBoolean` / `fmi3GetBoolean` into `out` (as long as `vrs`).
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), Error>;
    /// One step; `Ok(false)` if the FMU did not go on: FMI 2 `fmi2Discard`, FMI 3
    /// `fmi3Discard` or `terminateSimulation`.
    fn do_step(&mut self, t: f64, h: f64) -> Result<bool, Error>;
    /// After a `do_step` that returned `false`: why the FMU stopped, if it said.
    fn terminated_reason(&mut self) -> Option<String> {
        None
    }
    /// Announce the value references [`FmuCalls::exchange`] will be given (a remote instance
    /// sends them once instead of every step).
    fn prepare(&mut self, _io: &StepIo) -> Result<(), Error> {
        Ok(())
    }
    /// One communication step: set `io.inputs` to `inputs` and `io.switches` to `switches`,
    /// step `(t, h)`, then read `io.reals` and `io.flags`; `Ok(false)` (nothing read) if the
    /// FMU did not go on. A remote instance makes it one request and one answer.
    #[allow(clippy::too_many_arguments)]
    fn exchange(
        &mut self,
        io: &StepIo,
        t: f64,
        h: f64,
        inputs: &[f64],
        switches: &[bool],
        reals: &mut [f64],
        flags: &mut [bool],
    ) -> Result<bool, Error> {
        self.set_real(&io.inputs, inputs)?;
        if !io.switches.is_empty() {
            self.set_boolean(&io.switches, switches)?;
        }
        if !self.do_step(t, h)? {
            return Ok(false);
        }
        self.get_real(&io.reals, reals)?;
        self.get_boolean(&io.flags, flags)?;
        Ok(true)
    }
}

impl FmuCalls for fmi2_import::Instance {
    fn standard(&self) -> Standard {
        Standard::Fmi2
    }
    fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), Error> {
        Ok(fmi2_import::Instance::setup_experiment(self, start, stop)?)
    }
    fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        Ok(fmi2_import::Instance::enter_initialization_mode(self)?)
    }
    fn exit_initialization_mode(&mut self) -> Result<(), Error> {
        Ok(fmi2_import::Instance::exit_initialization_mode(self)?)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        Ok(fmi2_import::Instance::set_real(self, vrs, values)?)
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Error> {
        Ok(fmi2_import::Instance::set_integer(self, vrs, values)?)
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), Error> {
        Ok(fmi2_import::Instance::set_boolean(self, vrs, values)?)
    }
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), Error> {
        Ok(fmi2_import::Instance::get_real(self, vrs, out)?)
    }
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), Error> {
        Ok(fmi2_import::Instance::get_boolean(self, vrs, out)?)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<bool, Error> {
        Ok(fmi2_import::Instance::do_step(self, t, h)?)
    }
    fn terminated_reason(&mut self) -> Option<String> {
        fmi2_import::Instance::terminated_reason(self)
    }
}

/// An FMI 3 instance as [`FmuCalls`]: the experiment's start and stop kept for
/// `fmi3EnterInitializationMode`, the reason of a stop taken from the FMU's log.
pub struct Fmi3Calls {
    inst: fmi3_import::Instance,
    start: f64,
    stop: Option<f64>,
    reason: Option<String>,
}

impl Fmi3Calls {
    /// Wrap `inst` (instantiated, not yet initialised).
    pub fn new(inst: fmi3_import::Instance) -> Self {
        Self {
            inst,
            start: 0.0,
            stop: None,
            reason: None,
        }
    }
}

impl FmuCalls for Fmi3Calls {
    fn standard(&self) -> Standard {
        Standard::Fmi3
    }
    fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), Error> {
        (self.start, self.stop) = (start, stop);
        Ok(())
    }
    fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        Ok(self.inst.enter_initialization_mode(self.start, self.stop)?)
    }
    fn exit_initialization_mode(&mut self) -> Result<(), Error> {
        Ok(self.inst.exit_initialization_mode()?)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        Ok(self.inst.set::<f64>(vrs, values)?)
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Error> {
        Ok(self.inst.set::<i32>(vrs, values)?)
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), Error> {
        Ok(self.inst.set_boolean(vrs, values)?)
    }
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), Error> {
        Ok(self.inst.get::<f64>(vrs, out)?)
    }
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), Error> {
        Ok(self.inst.get_boolean(vrs, out)?)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<bool, Error> {
        let r = self.inst.do_step(t, h)?;
        // instantiated without early return: a step that returns early is not one of ours
        if r.early_return && !r.terminate {
            return Err(Error::Invalid(format!(
                "{}: fmi3DoStep({t}, {h}) returned early at {} s, which was not allowed (earlyReturnAllowed = false)",
                self.inst.fmu().identifier,
                r.last_successful_time
            )));
        }
        // eventHandlingNeeded is ignored: the instance runs without event mode
        // (eventModeUsed = false), where the FMU handles its events inside the step
        if r.terminate || r.discarded {
            let log: Vec<String> = self
                .inst
                .take_log()
                .into_iter()
                .map(|l| l.message)
                .collect();
            self.reason = Some(if log.is_empty() {
                if r.terminate {
                    format!("terminateSimulation at t = {}", r.last_successful_time)
                } else {
                    format!("fmi3Discard at t = {t}")
                }
            } else {
                log.join("; ")
            });
            return Ok(false);
        }
        Ok(true)
    }
    fn terminated_reason(&mut self) -> Option<String> {
        self.reason.clone()
    }
}

/// An instance whose errors name the FMU file and its standard (`PayloadLeveler.fmu, FMI
/// 3.0: ...`).
struct Named {
    inner: Box<dyn FmuCalls>,
    what: String,
}

impl Named {
    fn wrap<T>(&self, r: Result<T, Error>) -> Result<T, Error> {
        r.map_err(|e| Error::Invalid(format!("{}: {e}", self.what)))
    }
}

impl FmuCalls for Named {
    fn standard(&self) -> Standard {
        self.inner.standard()
    }
    fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), Error> {
        let r = self.inner.setup_experiment(start, stop);
        self.wrap(r)
    }
    fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        let r = self.inner.enter_initialization_mode();
        self.wrap(r)
    }
    fn exit_initialization_mode(&mut self) -> Result<(), Error> {
        let r = self.inner.exit_initialization_mode();
        self.wrap(r)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        let r = self.inner.set_real(vrs, values);
        self.wrap(r)
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Error> {
        let r = self.inner.set_integer(vrs, values);
        self.wrap(r)
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), Error> {
        let r = self.inner.set_boolean(vrs, values);
        self.wrap(r)
    }
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), Error> {
        let r = self.inner.get_real(vrs, out);
        self.wrap(r)
    }
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), Error> {
        let r = self.inner.get_boolean(vrs, out);
        self.wrap(r)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<bool, Error> {
        let r = self.inner.do_step(t, h);
        self.wrap(r)
    }
    fn terminated_reason(&mut self) -> Option<String> {
        self.inner.terminated_reason()
    }
}

/// `path`'s file name (or the whole path), for messages.
pub fn file_label(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |f| f.to_string_lossy().into_owned(),
    )
}

/// An FMU's description, of either standard (read without loading its binary).
#[derive(Debug, Clone)]
pub enum Description {
    /// FMI 2.0.
    Fmi2(Box<ModelDescription>),
    /// FMI 3.0.
    Fmi3(Box<fmi3_import::Fmi3ModelDescription>),
}

impl Description {
    /// Read `path`'s description, of the standard its `fmiVersion` says (and check that the
    /// importer of that standard can drive it).
    pub fn read(path: &Path) -> Result<Self, Error> {
        Ok(match Standard::of_file(path)? {
            Standard::Fmi2 => {
                Description::Fmi2(Box::new(fmi2_import::Fmu::read_description(path)?))
            }
            Standard::Fmi3 => {
                Description::Fmi3(Box::new(fmi3_import::Fmu::read_description(path)?))
            }
        })
    }

    /// The standard.
    pub fn standard(&self) -> Standard {
        match self {
            Description::Fmi2(_) => Standard::Fmi2,
            Description::Fmi3(_) => Standard::Fmi3,
        }
    }

    /// The Co-Simulation model identifier.
    pub fn identifier(&self) -> &str {
        let id = match self {
            Description::Fmi2(md) => md.co_simulation.as_ref().map(|c| &c.model_identifier),
            Description::Fmi3(md) => md.co_simulation.as_ref().map(|c| &c.model_identifier),
        };
        id.map_or("?", String::as_str)
    }

    /// Value reference of the variable `name` of type `t`. FMI 3: Real is Float64, Integer
    /// Int32; a variable of another type (e.g. Float32) is refused by name.
    pub fn vr(&self, name: &str, t: VarType) -> Result<u32, Error> {
        match self {
            Description::Fmi2(md) => Ok(fmi2_import::vr(md, name, t)?),
            Description::Fmi3(md) => vr3(md, name, t),
        }
    }
}

impl Description {
    /// Every variable: name, causality, scalar type (FMI 3's Float64 as Real, Int32 as
    /// Integer; `None` for other types and arrays) and value reference.
    pub fn variables_list(&self) -> Vec<super::contract::Var> {
        use super::contract::Var;
        match self {
            Description::Fmi2(md) => md
                .variables()
                .iter()
                .map(|v| Var {
                    name: v.name.clone(),
                    causality: v.causality,
                    ty: v.var_type(),
                    vr: v.value_reference,
                })
                .collect(),
            Description::Fmi3(md) => md
                .variables()
                .into_iter()
                .map(|v| {
                    use fmi3_import::Fmi3Type as T;
                    let ty = match v.var_type {
                        _ if !v.dimensions.is_empty() => None,
                        T::Float64 => Some(VarType::Real),
                        T::Int32 => Some(VarType::Integer),
                        T::Boolean => Some(VarType::Boolean),
                        T::String => Some(VarType::String),
                        _ => None,
                    };
                    Var {
                        causality: v.causality2(),
                        name: v.name,
                        ty,
                        vr: v.value_reference,
                    }
                })
                .collect(),
        }
    }

    /// In Initialization Mode, the positions in `inputs` (input variable names) of the inputs
    /// the output `output`'s initial value depends on: from `ModelStructure`'s initial unknowns
    /// (an output that is none is its start value: on nothing); `None` where its `dependencies`
    /// attribute is missing (then it depends on every known, as the standards read it).
    pub fn initial_dependencies(&self, output: &str, inputs: &[String]) -> Option<Vec<usize>> {
        let names = match self {
            Description::Fmi2(md) => {
                let index = md.variables().iter().position(|v| v.name == output)?;
                md.initial_dependency_names(index)
            }
            Description::Fmi3(md) => {
                let vars = md.variables();
                let vr = vars.iter().find(|v| v.name == output)?.value_reference;
                md.initial_dependency_names(&vars, vr)
            }
        }?;
        Some(
            names
                .iter()
                .filter_map(|n| inputs.iter().position(|i| i == n))
                .collect(),
        )
    }
}

/// [`Description::vr`] of an FMI 3 description.
fn vr3(md: &fmi3_import::Fmi3ModelDescription, name: &str, t: VarType) -> Result<u32, Error> {
    use fmi3_import::Fmi3Type as T;
    let id = md
        .co_simulation
        .as_ref()
        .map_or("?", |c| c.model_identifier.as_str());
    let want = match t {
        VarType::Real => T::Float64,
        VarType::Integer | VarType::Enumeration => T::Int32,
        VarType::Boolean => T::Boolean,
        VarType::String => T::String,
    };
    let vars = md.variables();
    let Some(v) = vars.iter().find(|v| v.name == name) else {
        return Err(Error::Invalid(format!(
            "{id}: no variable `{name}` (a {want:?} is needed)"
        )));
    };
    if v.var_type != want || !v.dimensions.is_empty() {
        let array = if v.dimensions.is_empty() {
            ""
        } else {
            " array"
        };
        return Err(Error::Invalid(format!(
            "{id}: variable `{name}` is a {:?}{array}; levelsim exchanges it as a scalar {want:?}",
            v.var_type
        )));
    }
    Ok(v.value_reference)
}

/// A loaded FMU of either standard.
#[derive(Clone)]
pub enum OpenFmu {
    /// FMI 2.0.
    Fmi2(Arc<fmi2_import::Fmu>),
    /// FMI 3.0.
    Fmi3(Arc<fmi3_import::Fmu>),
}

impl OpenFmu {
    /// Open `path` with the importer of the standard its `fmiVersion` says.
    pub fn open(path: &Path) -> Result<Self, Error> {
        Ok(match Standard::of_file(path)? {
            Standard::Fmi2 => OpenFmu::Fmi2(fmi2_import::Fmu::open(path)?),
            Standard::Fmi3 => OpenFmu::Fmi3(fmi3_import::Fmu::open(path)?),
        })
    }

    /// Load `path`, already unpacked in `dir` (which its owner removes): an FMU host's.
    pub fn open_unpacked(path: &Path, dir: &Path) -> Result<Self, Error> {
        Ok(match Standard::of_file(path)? {
            Standard::Fmi2 => OpenFmu::Fmi2(fmi2_import::Fmu::open_unpacked(path, dir)?),
            Standard::Fmi3 => OpenFmu::Fmi3(fmi3_import::Fmu::open_unpacked(path, dir)?),
        })
    }

    /// The standard.
    pub fn standard(&self) -> Standard {
        match self {
            OpenFmu::Fmi2(_) => Standard::Fmi2,
            OpenFmu::Fmi3(_) => Standard::Fmi3,
        }
    }

    /// The `.fmu` it came from.
    pub fn path(&self) -> &Path {
        match self {
            OpenFmu::Fmi2(f) => &f.path,
            OpenFmu::Fmi3(f) => &f.path,
        }
    }

    /// The folder it is unpacked to.
    pub fn unpacked_dir(&self) -> PathBuf {
        match self {
            OpenFmu::Fmi2(f) => f.unpacked_dir().to_path_buf(),
            OpenFmu::Fmi3(f) => f.unpacked_dir().to_path_buf(),
        }
    }

    /// Its description.
    pub fn description(&self) -> Description {
        match self {
            OpenFmu::Fmi2(f) => Description::Fmi2(Box::new(f.description.clone())),
            OpenFmu::Fmi3(f) => Description::Fmi3(Box::new(f.description.clone())),
        }
    }

    /// Value reference of `name` of type `t` (see [`Description::vr`]); an error names the
    /// file and the standard.
    pub fn vr(&self, name: &str, t: VarType) -> Result<u32, Error> {
        let r = match self {
            OpenFmu::Fmi2(f) => f.vr(name, t).map_err(Error::from),
            OpenFmu::Fmi3(f) => vr3(&f.description, name, t),
        };
        r.map_err(|e| named(self.path(), self.standard(), e))
    }

    /// A Co-Simulation instance named `name` (logging off, nothing echoed), its errors as the
    /// importer words them.
    pub fn instantiate_raw(&self, name: &str) -> Result<Box<dyn FmuCalls>, Error> {
        Ok(match self {
            OpenFmu::Fmi2(f) => Box::new(f.instantiate(name, false, false)?),
            OpenFmu::Fmi3(f) => Box::new(Fmi3Calls::new(f.instantiate(name, false, false)?)),
        })
    }

    /// [`OpenFmu::instantiate_raw`], every error prefixed with the file and the standard.
    pub fn instantiate(&self, name: &str) -> Result<Box<dyn FmuCalls>, Error> {
        let what = format!("{} ({})", file_label(self.path()), self.standard());
        let inner = self
            .instantiate_raw(name)
            .map_err(|e| Error::Invalid(format!("{what}: {e}")))?;
        Ok(Box::new(Named { inner, what }))
    }
}

/// `e` prefixed with the FMU `file`'s name and its standard.
pub fn named(file: &Path, standard: Standard, e: Error) -> Error {
    Error::Invalid(format!("{} ({standard}): {e}", file_label(file)))
}
