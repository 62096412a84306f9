//! The FMI 3.0 side of `levelsim simulate`: a [`Slave`] over `fmi3-import`.

use super::slave::{Experiment, Kind, Slave, StepEnd, Value, Var};
use crate::Error;
use fmi3_import::{Fmi3Type, Instance};
use std::path::Path;

/// An FMI 3.0 Co-Simulation FMU.
pub struct Fmi3Slave {
    inst: Instance,
    vars: Vec<Var>,
    /// Per variable: its number of values (1: a scalar; more: an array).
    lens: Vec<usize>,
    /// Per variable: a structural parameter that sizes an array (not settable here).
    sizes_arrays: Vec<bool>,
    start_stop: (f64, f64),
}

fn kind(t: Fmi3Type) -> Option<Kind> {
    Some(match t {
        Fmi3Type::Float64 => Kind::Float64,
        Fmi3Type::Float32 => Kind::Float32,
        Fmi3Type::Int8 => Kind::Int8,
        Fmi3Type::UInt8 => Kind::UInt8,
        Fmi3Type::Int16 => Kind::Int16,
        Fmi3Type::UInt16 => Kind::UInt16,
        Fmi3Type::Int32 => Kind::Int32,
        Fmi3Type::UInt32 => Kind::UInt32,
        Fmi3Type::Int64 => Kind::Int64,
        Fmi3Type::UInt64 => Kind::UInt64,
        Fmi3Type::Boolean => Kind::Boolean,
        Fmi3Type::String => Kind::String,
        Fmi3Type::Enumeration => Kind::Enumeration,
        // Binary variables are neither set nor recorded (as in fmpy); clocks are refused
        // by the importer
        Fmi3Type::Binary | Fmi3Type::Clock => return None,
    })
}

impl Fmi3Slave {
    /// Open `path` and instantiate it as `instance` (the FMU's messages echoed to stderr).
    pub fn open(path: &Path, instance: &str) -> Result<Self, Error> {
        Self::new(&fmi3_import::Fmu::open(path)?, instance)
    }

    /// Instantiate the loaded `fmu` as `instance` (the FMU's messages echoed to stderr).
    pub fn new(fmu: &std::sync::Arc<fmi3_import::Fmu>, instance: &str) -> Result<Self, Error> {
        let path = fmu.path.as_path();
        let md = &fmu.description;
        let all = md.variables();
        let sizing: Vec<u32> = all
            .iter()
            .flat_map(|v| v.dimensions.iter().filter_map(|d| d.value_reference))
            .collect();
        let (mut vars, mut lens, mut sizes_arrays) = (Vec::new(), Vec::new(), Vec::new());
        for v in &all {
            let Some(kind) = kind(v.var_type) else {
                continue;
            };
            // the importer has checked that every array's size is known
            let n =
                fmi3_import::array_len(md, v).map_err(|what| fmi3_import::Error::Unsupported {
                    path: path.to_path_buf(),
                    what,
                })?;
            vars.push(Var {
                name: v.name.clone(),
                vr: v.value_reference,
                kind,
                causality: v.causality2(),
                variability: v.variability,
                initial: v.initial,
                has_start: v.start.is_some(),
                initial_dependencies: md.initial_dependency_names(&all, v.value_reference),
            });
            lens.push(n);
            sizes_arrays.push(sizing.contains(&v.value_reference));
        }
        let inst = fmu.instantiate(instance, false, true)?;
        Ok(Self {
            inst,
            vars,
            lens,
            sizes_arrays,
            start_stop: (0.0, 0.0),
        })
    }
}

impl Fmi3Slave {
    /// The values of the array variable `vars[i]`.
    fn get_array(&mut self, i: usize) -> Result<Value, Error> {
        let (vr, n) = (self.vars[i].vr, self.lens[i]);
        macro_rules! all {
            ($t:ty, $wrap:expr) => {{
                let mut x = vec![<$t>::default(); n];
                self.inst.get_values::<$t>(vr, &mut x)?;
                x.into_iter().map($wrap).collect()
            }};
        }
        let values: Vec<Value> = match self.vars[i].kind {
            Kind::Float64 => all!(f64, Value::F64),
            Kind::Float32 => all!(f32, |x: f32| Value::F64(f64::from(x))),
            Kind::Int8 => all!(i8, |x: i8| Value::I64(x.into())),
            Kind::Int16 => all!(i16, |x: i16| Value::I64(x.into())),
            Kind::Int32 => all!(i32, |x: i32| Value::I64(x.into())),
            Kind::Int64 | Kind::Enumeration => all!(i64, Value::I64),
            Kind::UInt8 => {
                let mut x = vec![0u8; n];
                self.inst.get_uint8_values(vr, &mut x)?;
                x.into_iter().map(|x| Value::U64(x.into())).collect()
            }
            Kind::UInt16 => all!(u16, |x: u16| Value::U64(x.into())),
            Kind::UInt32 => all!(u32, |x: u32| Value::U64(x.into())),
            Kind::UInt64 => all!(u64, Value::U64),
            Kind::Boolean => {
                let mut x = vec![false; n];
                self.inst.get_boolean_values(vr, &mut x)?;
                x.into_iter().map(Value::Bool).collect()
            }
            Kind::String => {
                return Err(Error::Invalid(format!(
                    "{}: String arrays are not supported",
                    self.vars[i].name
                )));
            }
        };
        Ok(Value::Array(values))
    }
}

fn range<T: TryFrom<i64>>(name: &str, x: i64) -> Result<T, Error> {
    T::try_from(x).map_err(|_| {
        Error::Invalid(format!(
            "{name}: {x} is out of range for {}",
            std::any::type_name::<T>()
        ))
    })
}

fn urange<T: TryFrom<u64>>(name: &str, x: u64) -> Result<T, Error> {
    T::try_from(x).map_err(|_| {
        Error::Invalid(format!(
            "{name}: {x} is out of range for {}",
            std::any::type_name::<T>()
        ))
    })
}

impl Slave for Fmi3Slave {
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
        self.start_stop = (start, stop);
        Ok(())
    }
    fn enter_initialization(&mut self) -> Result<(), Error> {
        let (start, stop) = self.start_stop;
        Ok(self.inst.enter_initialization_mode(start, Some(stop))?)
    }
    fn exit_initialization(&mut self) -> Result<(), Error> {
        Ok(self.inst.exit_initialization_mode()?)
    }
    fn set(&mut self, i: usize, value: &Value) -> Result<(), Error> {
        let v = &self.vars[i];
        let (vr, name) = ([v.vr], v.name.as_str());
        if self.lens[i] != 1 {
            return Err(Error::Invalid(format!(
                "{name} is an array of {} values: setting arrays (--start-value, --input) is not supported; its start value is used",
                self.lens[i]
            )));
        }
        if self.sizes_arrays[i] {
            return Err(Error::Invalid(format!(
                "{name} is a structural parameter that sizes arrays: changing it needs configuration mode, which is not supported"
            )));
        }
        let mismatch = || {
            Error::Invalid(format!(
                "{name}: {value:?} is not a {} value",
                self.vars[i].kind
            ))
        };
        let r = match (v.kind, value) {
            (Kind::Float64, Value::F64(x)) => self.inst.set(&vr, &[*x]),
            (Kind::Float32, Value::F64(x)) => self.inst.set(&vr, &[*x as f32]),
            (Kind::Int8, Value::I64(x)) => self.inst.set::<i8>(&vr, &[range(name, *x)?]),
            (Kind::Int16, Value::I64(x)) => self.inst.set::<i16>(&vr, &[range(name, *x)?]),
            (Kind::Int32, Value::I64(x)) => self.inst.set::<i32>(&vr, &[range(name, *x)?]),
            (Kind::Int64 | Kind::Enumeration, Value::I64(x)) => self.inst.set(&vr, &[*x]),
            (Kind::UInt8, Value::U64(x)) => self.inst.set_uint8(&vr, &[urange(name, *x)?]),
            (Kind::UInt16, Value::U64(x)) => self.inst.set::<u16>(&vr, &[urange(name, *x)?]),
            (Kind::UInt32, Value::U64(x)) => self.inst.set::<u32>(&vr, &[urange(name, *x)?]),
            (Kind::UInt64, Value::U64(x)) => self.inst.set(&vr, &[*x]),
            (Kind::Boolean, Value::Bool(b)) => self.inst.set_boolean(&vr, &[*b]),
            (Kind::String, Value::Str(s)) => self.inst.set_string(&vr, &[s.as_str()]),
            _ => return Err(mismatch()),
        };
        Ok(r?)
    }
    fn get(&mut self, idx: &[usize], out: &mut Vec<Value>) -> Result<(), Error> {
        out.clear();
        // the Float64s in one call, the rest one by one
        let f64s: Vec<u32> = idx
            .iter()
            .filter(|&&i| self.vars[i].kind == Kind::Float64 && self.lens[i] == 1)
            .map(|&i| self.vars[i].vr)
            .collect();
        let mut fv = vec![0.0f64; f64s.len()];
        self.inst.get(&f64s, &mut fv)?;
        let mut fv = fv.into_iter();
        for &i in idx {
            if self.lens[i] != 1 {
                out.push(self.get_array(i)?);
                continue;
            }
            let vr = [self.vars[i].vr];
            macro_rules! one {
                ($t:ty, $wrap:expr) => {{
                    let mut x = [<$t>::default()];
                    self.inst.get::<$t>(&vr, &mut x)?;
                    $wrap(x[0])
                }};
            }
            out.push(match self.vars[i].kind {
                Kind::Float64 => Value::F64(fv.next().unwrap_or(f64::NAN)),
                Kind::Float32 => one!(f32, |x: f32| Value::F64(f64::from(x))),
                Kind::Int8 => one!(i8, |x: i8| Value::I64(x.into())),
                Kind::Int16 => one!(i16, |x: i16| Value::I64(x.into())),
                Kind::Int32 => one!(i32, |x: i32| Value::I64(x.into())),
                Kind::Int64 | Kind::Enumeration => one!(i64, Value::I64),
                Kind::UInt8 => {
                    let mut x = [0u8];
                    self.inst.get_uint8(&vr, &mut x)?;
                    Value::U64(x[0].into())
                }
                Kind::UInt16 => one!(u16, |x: u16| Value::U64(x.into())),
                Kind::UInt32 => one!(u32, |x: u32| Value::U64(x.into())),
                Kind::UInt64 => one!(u64, Value::U64),
                Kind::Boolean => {
                    let mut b = [false];
                    self.inst.get_boolean(&vr, &mut b)?;
                    Value::Bool(b[0])
                }
                Kind::String => Value::Str(self.inst.get_string(&vr)?.remove(0)),
            });
        }
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepEnd, Error> {
        let r = self.inst.do_step(t, h)?;
        if r.discarded && !r.terminate {
            return Err(Error::Invalid(format!(
                "{}: fmi3DoStep({t}, {h}) returned fmi3Discard without terminateSimulation (retrying a step is not supported)",
                self.identifier()
            )));
        }
        if r.terminate {
            let why = self
                .inst
                .take_log()
                .into_iter()
                .map(|l| l.message)
                .collect::<Vec<_>>()
                .join("; ");
            return Ok(StepEnd::Terminated(
                r.last_successful_time,
                if why.is_empty() {
                    "terminateSimulation".into()
                } else {
                    why
                },
            ));
        }
        if r.early_return {
            return Err(Error::Invalid(format!(
                "{}: fmi3DoStep({t}, {h}) returned early at {} s, which was not allowed",
                self.identifier(),
                r.last_successful_time
            )));
        }
        if r.event_handling_needed {
            return Err(Error::Invalid(format!(
                "{}: fmi3DoStep({t}, {h}) needs event handling; event mode is not supported",
                self.identifier()
            )));
        }
        Ok(StepEnd::Done)
    }
    fn terminate(&mut self) -> Result<(), Error> {
        Ok(self.inst.terminate()?)
    }
}
