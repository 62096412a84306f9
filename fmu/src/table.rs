//! The variable table: the one source of truth for an FMU's variables. The same table serves
//! `fmi2Get*`/`fmi2Set*` (through [`Store`]) and writes `modelDescription.xml`
//! (through [`crate::describe`](fn@crate::describe)).

use crate::Error;
use modeldescription::{Causality, Initial, VarType, Variability};

/// A start (or current) value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `fmi2Real`.
    Real(f64),
    /// `fmi2Integer`.
    Integer(i32),
    /// `fmi2Boolean`.
    Boolean(bool),
    /// `fmi2String`.
    String(String),
}

impl Value {
    /// Base type of the value.
    pub fn var_type(&self) -> VarType {
        match self {
            Value::Real(_) => VarType::Real,
            Value::Integer(_) => VarType::Integer,
            Value::Boolean(_) => VarType::Boolean,
            Value::String(_) => VarType::String,
        }
    }
}

/// One variable.
#[derive(Debug, Clone, PartialEq)]
pub struct VarDef {
    /// Name (structured naming: `robot[1].v`).
    pub name: String,
    /// Value reference, unique per base type (assigned by the table: the index among the
    /// variables of that type).
    pub vr: u32,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Start value (also fixes the type).
    pub start: Value,
    /// SI unit of a Real, e.g. `m/s`.
    pub unit: Option<&'static str>,
    /// Lower bound (Real/Integer); `fmi2Set*` refuses values below it.
    pub min: Option<f64>,
    /// Upper bound.
    pub max: Option<f64>,
    /// Human description, with the meaning of the sign where it matters.
    pub description: String,
    /// An output's direct dependencies at communication points (`ModelStructure/Outputs`):
    /// 0-based table indices of the inputs it reads without a step in between (feed-through).
    /// Empty: the output changes only through a step (a sampled model).
    pub step_dependencies: Vec<usize>,
    /// An initial unknown's dependencies in Initialization Mode
    /// (`ModelStructure/InitialUnknowns`): 0-based table indices of the inputs and parameters
    /// its initial value is computed from; empty: on none of them. `None` (not declared, the
    /// default): on every known, as the standards read a missing `dependencies` attribute; a
    /// master then sees an algebraic loop through every connection into this FMU, so every
    /// model of ours declares them.
    pub initial_dependencies: Option<Vec<usize>>,
}

impl VarDef {
    /// Base type.
    pub fn var_type(&self) -> VarType {
        self.start.var_type()
    }

    /// The `initial` attribute the standard implies for this causality/variability.
    pub fn initial(&self) -> Option<Initial> {
        match (self.causality, self.variability) {
            (Causality::Parameter, _) => Some(Initial::Exact),
            (Causality::Input, _) | (Causality::Independent, _) => None,
            (Causality::Output, Variability::Constant) => Some(Initial::Exact),
            (Causality::Output, _) => Some(Initial::Calculated),
            (Causality::CalculatedParameter, _) => Some(Initial::Calculated),
            (Causality::Local, Variability::Constant) => Some(Initial::Exact),
            (Causality::Local, _) => Some(Initial::Calculated),
        }
    }

    /// Whether the start value goes into the XML (the standard forbids it for `calculated`).
    pub fn has_start(&self) -> bool {
        self.initial() != Some(Initial::Calculated)
    }
}

/// Typed handle of a Real variable (its value reference).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RealVar(pub u32);
/// Typed handle of an Integer variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IntegerVar(pub u32);
/// Typed handle of a Boolean variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BooleanVar(pub u32);
/// Typed handle of a String variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StringVar(pub u32);

/// An ordered table of variables. Build it with the `real`/`integer`/`boolean`/`string` methods;
/// each returns the typed handle the model uses to read and write the [`Store`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VarTable {
    vars: Vec<VarDef>,
    /// Per base type: value reference -> index in `vars`.
    by_type: [Vec<usize>; 4],
}

fn type_slot(t: VarType) -> usize {
    match t {
        VarType::Real => 0,
        VarType::Integer | VarType::Enumeration => 1,
        VarType::Boolean => 2,
        VarType::String => 3,
    }
}

/// Builder arguments shared by all types.
#[derive(Debug, Clone, Copy)]
pub struct Spec {
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
}

impl Spec {
    /// `causality="parameter" variability="fixed"`.
    pub const PARAMETER: Spec = Spec {
        causality: Causality::Parameter,
        variability: Variability::Fixed,
    };
    /// `causality="parameter" variability="tunable"`.
    pub const TUNABLE: Spec = Spec {
        causality: Causality::Parameter,
        variability: Variability::Tunable,
    };
    /// `causality="input" variability="continuous"`.
    pub const INPUT: Spec = Spec {
        causality: Causality::Input,
        variability: Variability::Continuous,
    };
    /// `causality="input" variability="discrete"`.
    pub const INPUT_DISCRETE: Spec = Spec {
        causality: Causality::Input,
        variability: Variability::Discrete,
    };
    /// `causality="output" variability="continuous"`.
    pub const OUTPUT: Spec = Spec {
        causality: Causality::Output,
        variability: Variability::Continuous,
    };
    /// `causality="output" variability="discrete"`.
    pub const OUTPUT_DISCRETE: Spec = Spec {
        causality: Causality::Output,
        variability: Variability::Discrete,
    };
    /// `causality="local" variability="continuous"`.
    pub const LOCAL: Spec = Spec {
        causality: Causality::Local,
        variability: Variability::Continuous,
    };
}

impl VarTable {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    fn push(&mut self, mut def: VarDef) -> Result<u32, Error> {
        if self.vars.iter().any(|v| v.name == def.name) {
            return Err(Error::Table(format!(
                "duplicate variable name `{}`",
                def.name
            )));
        }
        if def.name.is_empty() {
            return Err(Error::Table("empty variable name".into()));
        }
        let slot = type_slot(def.var_type());
        let vr = self.by_type[slot].len() as u32;
        def.vr = vr;
        self.by_type[slot].push(self.vars.len());
        self.vars.push(def);
        Ok(vr)
    }

    /// Add a Real variable with an SI unit.
    #[allow(clippy::too_many_arguments)]
    pub fn real(
        &mut self,
        name: &str,
        spec: Spec,
        start: f64,
        unit: Option<&'static str>,
        range: (Option<f64>, Option<f64>),
        description: &str,
    ) -> Result<RealVar, Error> {
        self.push(VarDef {
            name: name.into(),
            vr: 0,
            causality: spec.causality,
            variability: spec.variability,
            start: Value::Real(start),
            unit,
            min: range.0,
            max: range.1,
            description: description.into(),
            step_dependencies: Vec::new(),
            initial_dependencies: None,
        })
        .map(RealVar)
    }

    /// Add an Integer variable.
    pub fn integer(
        &mut self,
        name: &str,
        spec: Spec,
        start: i32,
        range: (Option<i32>, Option<i32>),
        description: &str,
    ) -> Result<IntegerVar, Error> {
        self.push(VarDef {
            name: name.into(),
            vr: 0,
            causality: spec.causality,
            variability: spec.variability,
            start: Value::Integer(start),
            unit: None,
            min: range.0.map(f64::from),
            max: range.1.map(f64::from),
            description: description.into(),
            step_dependencies: Vec::new(),
            initial_dependencies: None,
        })
        .map(IntegerVar)
    }

    /// Add a Boolean variable.
    pub fn boolean(
        &mut self,
        name: &str,
        spec: Spec,
        start: bool,
        description: &str,
    ) -> Result<BooleanVar, Error> {
        self.push(VarDef {
            name: name.into(),
            vr: 0,
            causality: spec.causality,
            variability: spec.variability,
            start: Value::Boolean(start),
            unit: None,
            min: None,
            max: None,
            description: description.into(),
            step_dependencies: Vec::new(),
            initial_dependencies: None,
        })
        .map(BooleanVar)
    }

    /// Add a String variable.
    pub fn string(
        &mut self,
        name: &str,
        spec: Spec,
        start: &str,
        description: &str,
    ) -> Result<StringVar, Error> {
        self.push(VarDef {
            name: name.into(),
            vr: 0,
            causality: spec.causality,
            variability: spec.variability,
            start: Value::String(start.into()),
            unit: None,
            min: None,
            max: None,
            description: description.into(),
            step_dependencies: Vec::new(),
            initial_dependencies: None,
        })
        .map(StringVar)
    }

    /// All variables, in the order of `ModelVariables`.
    pub fn vars(&self) -> &[VarDef] {
        &self.vars
    }

    /// The variable of base type `t` with value reference `vr`.
    pub fn lookup(&self, t: VarType, vr: u32) -> Option<&VarDef> {
        self.by_type[type_slot(t)]
            .get(vr as usize)
            .map(|&i| &self.vars[i])
    }

    /// Number of variables of base type `t`.
    pub fn count(&self, t: VarType) -> usize {
        self.by_type[type_slot(t)].len()
    }

    /// Find by name.
    pub fn by_name(&self, name: &str) -> Option<&VarDef> {
        self.vars.iter().find(|v| v.name == name)
    }

    /// The 0-based index (position in `ModelVariables`) of the variable called `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.vars.iter().position(|v| v.name == name)
    }

    fn known_indices(
        &self,
        unknown: &str,
        knowns: &[&str],
        initial: bool,
    ) -> Result<Vec<usize>, Error> {
        let mut out = Vec::with_capacity(knowns.len());
        for k in knowns {
            let i = self.index_of(k).ok_or_else(|| {
                Error::Table(format!(
                    "`{unknown}` depends on `{k}`, which is no variable"
                ))
            })?;
            let v = &self.vars[i];
            let ok = match v.causality {
                Causality::Input => true,
                Causality::Parameter => initial,
                _ => false,
            };
            if !ok {
                return Err(Error::Table(format!(
                    "`{unknown}` depends on `{k}` (causality {:?}); {} are knowns",
                    v.causality,
                    if initial {
                        "inputs and parameters"
                    } else {
                        "inputs"
                    }
                )));
            }
            out.push(i);
        }
        out.sort_unstable();
        out.dedup();
        Ok(out)
    }

    /// Declare the inputs the output `output` depends on directly at communication points
    /// (feed-through; written to `ModelStructure/Outputs`). Without a call: none.
    pub fn step_dependencies(&mut self, output: &str, inputs: &[&str]) -> Result<(), Error> {
        let i = self.index_of(output).ok_or_else(|| {
            Error::Table(format!("dependencies of `{output}`, which is no variable"))
        })?;
        if self.vars[i].causality != Causality::Output {
            return Err(Error::Table(format!(
                "dependencies of `{output}`: it is not an output"
            )));
        }
        self.vars[i].step_dependencies = self.known_indices(output, inputs, false)?;
        Ok(())
    }

    /// Declare the inputs and parameters the initial unknown `unknown` is computed from in
    /// Initialization Mode (written to `ModelStructure/InitialUnknowns`; `&[]`: none). Without
    /// a call: on every known (no `dependencies` attribute).
    pub fn initial_dependencies(&mut self, unknown: &str, knowns: &[&str]) -> Result<(), Error> {
        let i = self.index_of(unknown).ok_or_else(|| {
            Error::Table(format!(
                "initial dependencies of `{unknown}`, which is no variable"
            ))
        })?;
        if !crate::describe::is_initial_unknown(&self.vars[i]) {
            return Err(Error::Table(format!(
                "initial dependencies of `{unknown}`: it is not an initial unknown"
            )));
        }
        self.vars[i].initial_dependencies = Some(self.known_indices(unknown, knowns, true)?);
        Ok(())
    }

    /// A fresh store holding every start value.
    pub fn start_store(&self) -> Store {
        let mut s = Store::default();
        for &i in &self.by_type[0] {
            if let Value::Real(x) = self.vars[i].start {
                s.reals.push(x);
            }
        }
        for &i in &self.by_type[1] {
            if let Value::Integer(x) = self.vars[i].start {
                s.integers.push(x);
            }
        }
        for &i in &self.by_type[2] {
            if let Value::Boolean(x) = self.vars[i].start {
                s.booleans.push(x);
            }
        }
        for &i in &self.by_type[3] {
            if let Value::String(x) = &self.vars[i].start {
                s.strings.push(x.clone());
            }
        }
        s
    }

    /// A stable fingerprint of the table (names, types, causalities, variabilities, starts,
    /// units) as a GUID-shaped string. The XML and `fmi2Instantiate` both use it, so a binary
    /// and a modelDescription from different builds of a changed model do not match.
    pub fn guid(&self, model_identifier: &str) -> String {
        // FNV-1a, 128 bits from two differently seeded 64-bit lanes.
        let mut a: u64 = 0xcbf29ce484222325;
        let mut b: u64 = 0x84222325cbf29ce4;
        let mut feed = |bytes: &[u8]| {
            for &x in bytes {
                a = (a ^ x as u64).wrapping_mul(0x100000001b3);
                b = (b ^ (x as u64).rotate_left(3)).wrapping_mul(0x100000001b3);
            }
            a = (a ^ 0xff).wrapping_mul(0x100000001b3);
        };
        feed(model_identifier.as_bytes());
        for v in &self.vars {
            feed(v.name.as_bytes());
            feed(
                format!(
                    "{:?}{:?}{:?}{:?}",
                    v.causality, v.variability, v.start, v.unit
                )
                .as_bytes(),
            );
            feed(format!("{:?}{:?}", v.min, v.max).as_bytes());
            feed(format!("{:?}{:?}", v.step_dependencies, v.initial_dependencies).as_bytes());
        }
        format!(
            "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
            (a >> 32) as u32,
            (a >> 16) as u16,
            a as u16,
            (b >> 48) as u16,
            b & 0xffff_ffff_ffff
        )
    }
}

/// Current values of all variables, indexed by value reference per type. The model reads its
/// inputs and parameters here and writes its outputs here; `fmi2Get*`/`fmi2Set*` read and write
/// the same vectors.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Store {
    /// Reals by value reference.
    pub reals: Vec<f64>,
    /// Integers by value reference.
    pub integers: Vec<i32>,
    /// Booleans by value reference.
    pub booleans: Vec<bool>,
    /// Strings by value reference.
    pub strings: Vec<String>,
}

impl Store {
    /// Read a Real.
    pub fn real(&self, v: RealVar) -> f64 {
        self.reals[v.0 as usize]
    }
    /// Write a Real.
    pub fn set_real(&mut self, v: RealVar, x: f64) {
        self.reals[v.0 as usize] = x;
    }
    /// Read an Integer.
    pub fn integer(&self, v: IntegerVar) -> i32 {
        self.integers[v.0 as usize]
    }
    /// Write an Integer.
    pub fn set_integer(&mut self, v: IntegerVar, x: i32) {
        self.integers[v.0 as usize] = x;
    }
    /// Read a Boolean.
    pub fn boolean(&self, v: BooleanVar) -> bool {
        self.booleans[v.0 as usize]
    }
    /// Write a Boolean.
    pub fn set_boolean(&mut self, v: BooleanVar, x: bool) {
        self.booleans[v.0 as usize] = x;
    }
    /// Read a String.
    pub fn string(&self, v: StringVar) -> &str {
        &self.strings[v.0 as usize]
    }
    /// Write a String.
    pub fn set_string(&mut self, v: StringVar, x: &str) {
        x.clone_into(&mut self.strings[v.0 as usize]);
    }
}
