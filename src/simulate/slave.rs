//! One Co-Simulation FMU as `levelsim simulate` drives it, whatever its FMI version: its
//! variables ([`Var`]), typed values ([`Value`]) and the calls of a run ([`Slave`]). The FMI 2.0
//! side ([`Fmi2Slave`]) is here; the FMI 3.0 side is `fmi3.rs`.

use crate::Error;
use modeldescription::{Causality, Initial, VarType, Variability};
use std::fmt;
use std::path::Path;

/// The type of a variable, as the C API reads and writes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[allow(missing_docs)]
pub enum Kind {
    Float64,
    Float32,
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Boolean,
    String,
    /// FMI 2: through `fmi2GetInteger`; FMI 3: through `fmi3GetInt64`.
    Enumeration,
}

impl Kind {
    /// A floating-point type (interpolated when continuous).
    pub fn is_float(self) -> bool {
        matches!(self, Kind::Float64 | Kind::Float32)
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// A variable of the FMU.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Var {
    /// Its name.
    pub name: String,
    /// Value reference.
    pub vr: u32,
    /// Type.
    pub kind: Kind,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// `initial`, if given.
    pub initial: Option<Initial>,
    /// Has a `start` attribute.
    pub has_start: bool,
    /// In Initialization Mode, the variables (by name) its value depends on: an initial
    /// unknown's declared `dependencies`, `None` where the attribute is missing (on every
    /// known); empty for a variable that is no initial unknown (its start value).
    pub initial_dependencies: Option<Vec<String>>,
}

/// A value of any type (Float32 as the f64 it converts to exactly; integers widened).
#[derive(Debug, Clone, PartialEq)]
#[allow(missing_docs)]
pub enum Value {
    F64(f64),
    I64(i64),
    U64(u64),
    Bool(bool),
    Str(String),
    /// An FMI 3 array variable's values (row-major), read only: written to the CSV as its
    /// values separated by spaces, as fmusim writes them.
    Array(Vec<Value>),
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::F64(x) => write!(f, "{x}"),
            Value::I64(x) => write!(f, "{x}"),
            Value::U64(x) => write!(f, "{x}"),
            Value::Bool(b) => f.write_str(if *b { "1" } else { "0" }),
            Value::Array(v) => {
                for (k, x) in v.iter().enumerate() {
                    if k > 0 {
                        f.write_str(" ")?;
                    }
                    write!(f, "{x}")?;
                }
                Ok(())
            }
            Value::Str(s) => {
                if s.contains([',', '"', '\n', '\r']) {
                    write!(f, "\"{}\"", s.replace('"', "\"\""))
                } else {
                    f.write_str(s)
                }
            }
        }
    }
}

impl Value {
    /// Parse `text` as a value of `kind` (Booleans: true/false/1/0); `None` if it is not one.
    pub fn parse(kind: Kind, text: &str) -> Option<Value> {
        let t = text.trim();
        let int = |lo: i64, hi: i64| {
            t.parse::<i64>()
                .ok()
                .filter(|x| *x >= lo && *x <= hi)
                .map(Value::I64)
        };
        let uint = |hi: u64| t.parse::<u64>().ok().filter(|x| *x <= hi).map(Value::U64);
        match kind {
            Kind::Float64 => t.parse::<f64>().ok().map(Value::F64),
            Kind::Float32 => t.parse::<f32>().ok().map(|x| Value::F64(f64::from(x))),
            Kind::Int8 => int(i8::MIN.into(), i8::MAX.into()),
            Kind::Int16 => int(i16::MIN.into(), i16::MAX.into()),
            Kind::Int32 => int(i32::MIN.into(), i32::MAX.into()),
            Kind::Int64 | Kind::Enumeration => int(i64::MIN, i64::MAX),
            Kind::UInt8 => uint(u8::MAX.into()),
            Kind::UInt16 => uint(u16::MAX.into()),
            Kind::UInt32 => uint(u32::MAX.into()),
            Kind::UInt64 => uint(u64::MAX),
            Kind::Boolean => match t {
                "true" | "True" | "1" => Some(Value::Bool(true)),
                "false" | "False" | "0" => Some(Value::Bool(false)),
                _ => None,
            },
            Kind::String => Some(Value::Str(text.to_string())),
        }
    }

    /// As f64 (for interpolation); integers and Booleans converted.
    pub fn as_f64(&self) -> f64 {
        match self {
            Value::F64(x) => *x,
            Value::I64(x) => *x as f64,
            Value::U64(x) => *x as f64,
            Value::Bool(b) => f64::from(u8::from(*b)),
            Value::Str(_) | Value::Array(_) => f64::NAN,
        }
    }
}

/// What a step did.
#[derive(Debug, Clone, PartialEq)]
pub enum StepEnd {
    /// Reached `t + h`.
    Done,
    /// The FMU asked to stop (FMI 2 `fmi2Discard` + terminated; FMI 3 `terminateSimulation`)
    /// at the time given, with its reason.
    Terminated(f64, String),
}

/// Default experiment: start, stop, step \[s\].
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Experiment {
    /// `startTime`.
    pub start: Option<f64>,
    /// `stopTime`.
    pub stop: Option<f64>,
    /// `stepSize`.
    pub step: Option<f64>,
}

impl From<Option<&modeldescription::DefaultExperiment>> for Experiment {
    fn from(d: Option<&modeldescription::DefaultExperiment>) -> Self {
        d.map(|d| Experiment {
            start: d.start_time,
            stop: d.stop_time,
            step: d.step_size,
        })
        .unwrap_or_default()
    }
}

/// One instance of a Co-Simulation FMU, through its run.
pub trait Slave {
    /// Model identifier.
    fn identifier(&self) -> &str;
    /// Its variables.
    fn vars(&self) -> &[Var];
    /// DefaultExperiment.
    fn experiment(&self) -> Experiment;
    /// `canHandleVariableCommunicationStepSize`.
    fn variable_step(&self) -> bool;
    /// Before initialisation mode (FMI 2: `fmi2SetupExperiment`; FMI 3: kept for
    /// `fmi3EnterInitializationMode`).
    fn setup(&mut self, start: f64, stop: f64) -> Result<(), Error>;
    /// Enter initialisation mode.
    fn enter_initialization(&mut self) -> Result<(), Error>;
    /// Exit initialisation mode (FMI 3: into step mode).
    fn exit_initialization(&mut self) -> Result<(), Error>;
    /// Set variable `vars()[i]` to `value` (of its kind).
    fn set(&mut self, i: usize, value: &Value) -> Result<(), Error>;
    /// Read the variables `idx` (indices into `vars()`), in that order, into `out`.
    fn get(&mut self, idx: &[usize], out: &mut Vec<Value>) -> Result<(), Error>;
    /// One communication step.
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepEnd, Error>;
    /// Set `inputs` (index, value), step `(t, h)`, then read `outputs` into `out` (also after
    /// a step that ended the run): an SSP component's step. A remote slave makes it one
    /// request and one answer.
    fn step_with(
        &mut self,
        inputs: &[(usize, Value)],
        t: f64,
        h: f64,
        outputs: &[usize],
        out: &mut Vec<Value>,
    ) -> Result<StepEnd, Error> {
        self.set_many(inputs)?;
        let end = self.do_step(t, h)?;
        self.get(outputs, out)?;
        Ok(end)
    }
    /// Set each of `values` (index, value), in order (a remote slave: one request).
    fn set_many(&mut self, values: &[(usize, Value)]) -> Result<(), Error> {
        for (i, v) in values {
            self.set(*i, v)?;
        }
        Ok(())
    }
    /// Terminate.
    fn terminate(&mut self) -> Result<(), Error>;
}

/// An FMI 2.0 Co-Simulation FMU through `fmi2-import`.
pub struct Fmi2Slave {
    inst: fmi2_import::Instance,
    vars: Vec<Var>,
}

impl Fmi2Slave {
    /// Open `path` and instantiate it as `instance` (the FMU's messages echoed to stderr).
    pub fn open(path: &Path, instance: &str) -> Result<Self, Error> {
        Self::new(&fmi2_import::Fmu::open(path)?, instance)
    }

    /// Instantiate the loaded `fmu` as `instance` (the FMU's messages echoed to stderr).
    pub fn new(fmu: &std::sync::Arc<fmi2_import::Fmu>, instance: &str) -> Result<Self, Error> {
        let all = fmu.description.variables();
        let vars = all
            .iter()
            .enumerate()
            .filter_map(|(index, v)| {
                let kind = match v.var_type()? {
                    VarType::Real => Kind::Float64,
                    VarType::Integer => Kind::Int32,
                    VarType::Boolean => Kind::Boolean,
                    VarType::String => Kind::String,
                    VarType::Enumeration => Kind::Enumeration,
                };
                let has_start = v.real.as_ref().is_some_and(|r| r.start.is_some())
                    || v.integer.as_ref().is_some_and(|r| r.start.is_some())
                    || v.boolean.as_ref().is_some_and(|r| r.start.is_some())
                    || v.string.as_ref().is_some_and(|r| r.start.is_some())
                    || v.enumeration.as_ref().is_some_and(|r| r.start.is_some());
                Some(Var {
                    name: v.name.clone(),
                    vr: v.value_reference,
                    kind,
                    causality: v.causality,
                    variability: v.variability,
                    initial: v.initial,
                    has_start,
                    initial_dependencies: fmu.description.initial_dependency_names(index),
                })
            })
            .collect();
        let inst = fmu.instantiate(instance, false, true)?;
        Ok(Self { inst, vars })
    }
}

impl Slave for Fmi2Slave {
    fn identifier(&self) -> &str {
        &self.inst.fmu().identifier
    }
    fn vars(&self) -> &[Var] {
        &self.vars
    }
    fn experiment(&self) -> Experiment {
        self.inst
            .fmu()
            .description
            .default_experiment
            .as_ref()
            .into()
    }
    fn variable_step(&self) -> bool {
        self.inst
            .fmu()
            .description
            .co_simulation
            .as_ref()
            .is_some_and(|c| c.can_handle_variable_communication_step_size)
    }
    fn setup(&mut self, start: f64, stop: f64) -> Result<(), Error> {
        Ok(self.inst.setup_experiment(start, Some(stop))?)
    }
    fn enter_initialization(&mut self) -> Result<(), Error> {
        Ok(self.inst.enter_initialization_mode()?)
    }
    fn exit_initialization(&mut self) -> Result<(), Error> {
        Ok(self.inst.exit_initialization_mode()?)
    }
    fn set(&mut self, i: usize, value: &Value) -> Result<(), Error> {
        let vr = [self.vars[i].vr];
        match value {
            Value::F64(x) => self.inst.set_real(&vr, &[*x])?,
            Value::I64(_) | Value::U64(_) => {
                let x = match value {
                    Value::I64(x) => i32::try_from(*x).ok(),
                    Value::U64(x) => i32::try_from(*x).ok(),
                    _ => None,
                };
                let x = x.ok_or_else(|| {
                    Error::Invalid(format!(
                        "{}: {value:?} is out of Integer range",
                        self.vars[i].name
                    ))
                })?;
                self.inst.set_integer(&vr, &[x])?
            }
            Value::Bool(b) => self.inst.set_boolean(&vr, &[*b])?,
            Value::Str(s) => self.inst.set_string(&vr, &[s.as_str()])?,
            Value::Array(_) => {
                return Err(Error::Invalid(format!(
                    "{}: FMI 2.0 has no array variables",
                    self.vars[i].name
                )));
            }
        }
        Ok(())
    }
    fn get(&mut self, idx: &[usize], out: &mut Vec<Value>) -> Result<(), Error> {
        out.clear();
        // the Reals in one call (the usual bulk), the rest one by one
        let reals: Vec<u32> = idx
            .iter()
            .filter(|&&i| self.vars[i].kind == Kind::Float64)
            .map(|&i| self.vars[i].vr)
            .collect();
        let mut rv = vec![0.0; reals.len()];
        self.inst.get_real(&reals, &mut rv)?;
        let mut rv = rv.into_iter();
        for &i in idx {
            let vr = [self.vars[i].vr];
            out.push(match self.vars[i].kind {
                Kind::Float64 => Value::F64(rv.next().unwrap_or(f64::NAN)),
                Kind::Boolean => {
                    let mut b = [false];
                    self.inst.get_boolean(&vr, &mut b)?;
                    Value::Bool(b[0])
                }
                Kind::String => Value::Str(self.inst.get_string(&vr)?.remove(0)),
                _ => {
                    let mut x = [0];
                    self.inst.get_integer(&vr, &mut x)?;
                    Value::I64(x[0].into())
                }
            });
        }
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepEnd, Error> {
        if self.inst.do_step(t, h)? {
            Ok(StepEnd::Done)
        } else {
            match self.inst.terminated_reason() {
                // the time the FMU reached, as fmpy reads it (the Reference FMUs' Stair: 9 s,
                // not the step's start)
                Some(why) => Ok(StepEnd::Terminated(
                    self.inst.last_successful_time().unwrap_or(t),
                    why,
                )),
                None => Err(Error::Invalid(format!(
                    "{}: fmi2DoStep({t}, {h}) returned fmi2Discard without terminating",
                    self.identifier()
                ))),
            }
        }
    }
    fn terminate(&mut self) -> Result<(), Error> {
        Ok(self.inst.terminate()?)
    }
}
