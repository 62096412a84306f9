//! Test FMUs with closed-form answers, for `levelsim simulate` (and fmpy on the same FMUs):
//! - [`Lag`]: a first-order lag `dx/dt = (u - x) / tau`, stepped exactly for the input held over
//!   the step: `x(t + h) = u(t) + (x(t) - u(t)) exp(-h / tau)`; `x(0) = x0`;
//! - [`Counter`]: `n` grows by `increment` every step while `enabled`; `n(0) = start`; with
//!   `stop_at` > 0 the step at whose end `n >= stop_at` asks to stop (FMI 2: `fmi2Discard` with
//!   `fmi2Terminated`, the time advanced);
//! - [`Feedthrough`]: one input and one output of every FMI 2 type (Real continuous and
//!   discrete, Integer, Boolean, String); after a step each output is the value its input had
//!   during the step (and after initialisation, the initial input).
//!
//! All state is in the store (the outputs), so the layer's state save/restore covers it.
#![forbid(unsafe_code)]

use fmu::bytes::{Reader, Writer};
use fmu::{
    BooleanVar, Error, IntegerVar, Log, Model, ModelError, ModelMeta, RealVar, Spec, StepOutcome,
    Store, StringVar, VarTable,
};
use std::path::Path;

fn by_name(t: &VarTable, name: &str) -> Result<u32, ModelError> {
    t.by_name(name)
        .map(|d| d.vr)
        .ok_or_else(|| ModelError::Error(format!("no variable `{name}`")))
}

fn meta(name: &str, description: &str) -> ModelMeta {
    ModelMeta {
        model_name: name.into(),
        description: description.into(),
        default_step: 0.01,
        default_stop: 2.0,
    }
}

/// First-order lag.
pub struct Lag {
    u: RealVar,
    tau: RealVar,
    x0: RealVar,
    x: RealVar,
}

impl Model for Lag {
    const IDENTIFIER: &'static str = "Lag";
    type Config = ();

    fn config(_: Option<&Path>) -> Result<(), ModelError> {
        Ok(())
    }
    fn meta(_: &()) -> ModelMeta {
        meta(
            "Lag",
            "first-order lag dx/dt = (u - x) / tau, exact for u held over each step (a test FMU)",
        )
    }
    fn table(_: &()) -> Result<VarTable, Error> {
        let mut t = VarTable::new();
        t.real("u", Spec::INPUT, 0.0, None, (None, None), "input")?;
        t.real(
            "tau",
            Spec::PARAMETER,
            0.5,
            Some("s"),
            (Some(1e-6), None),
            "time constant",
        )?;
        t.real(
            "x0",
            Spec::PARAMETER,
            0.0,
            None,
            (None, None),
            "x at the start",
        )?;
        t.real(
            "x",
            Spec::OUTPUT,
            0.0,
            None,
            (None, None),
            "the lagged input",
        )?;
        t.initial_dependencies("x", &["x0"])?;
        Ok(t)
    }
    fn new(_: &(), t: &VarTable) -> Result<Self, ModelError> {
        Ok(Self {
            u: RealVar(by_name(t, "u")?),
            tau: RealVar(by_name(t, "tau")?),
            x0: RealVar(by_name(t, "x0")?),
            x: RealVar(by_name(t, "x")?),
        })
    }
    fn initialize(&mut self, s: &mut Store, _: f64, _: &mut dyn Log) -> Result<(), ModelError> {
        s.set_real(self.x, s.real(self.x0));
        Ok(())
    }
    fn do_step(
        &mut self,
        s: &mut Store,
        _: f64,
        h: f64,
        _: &mut dyn Log,
    ) -> Result<StepOutcome, ModelError> {
        let (u, x) = (s.real(self.u), s.real(self.x));
        s.set_real(self.x, u + (x - u) * (-h / s.real(self.tau)).exp());
        Ok(StepOutcome::Continue)
    }
    fn save(&self, _: &mut Writer) {}
    fn restore(&mut self, _: &mut Reader<'_>) -> Result<(), Error> {
        Ok(())
    }
}

/// Step counter.
pub struct Counter {
    enabled: BooleanVar,
    increment: IntegerVar,
    start: IntegerVar,
    n: IntegerVar,
    stop_at: IntegerVar,
}

impl Model for Counter {
    const IDENTIFIER: &'static str = "Counter";
    type Config = ();

    fn config(_: Option<&Path>) -> Result<(), ModelError> {
        Ok(())
    }
    fn meta(_: &()) -> ModelMeta {
        meta(
            "Counter",
            "n grows by `increment` every step while `enabled` (a test FMU)",
        )
    }
    fn table(_: &()) -> Result<VarTable, Error> {
        let mut t = VarTable::new();
        t.boolean(
            "enabled",
            Spec::INPUT_DISCRETE,
            true,
            "count the steps while true",
        )?;
        t.integer(
            "increment",
            Spec::TUNABLE,
            1,
            (Some(-1000), Some(1000)),
            "added per step",
        )?;
        t.integer("start", Spec::PARAMETER, 0, (None, None), "n at the start")?;
        t.integer("n", Spec::OUTPUT_DISCRETE, 0, (None, None), "the count")?;
        t.integer(
            "stop_at",
            Spec::PARAMETER,
            0,
            (None, None),
            "ask to stop once n >= stop_at (0: never)",
        )?;
        t.initial_dependencies("n", &["start"])?;
        Ok(t)
    }
    fn new(_: &(), t: &VarTable) -> Result<Self, ModelError> {
        Ok(Self {
            enabled: BooleanVar(by_name(t, "enabled")?),
            increment: IntegerVar(by_name(t, "increment")?),
            start: IntegerVar(by_name(t, "start")?),
            n: IntegerVar(by_name(t, "n")?),
            stop_at: IntegerVar(by_name(t, "stop_at")?),
        })
    }
    fn initialize(&mut self, s: &mut Store, _: f64, _: &mut dyn Log) -> Result<(), ModelError> {
        s.set_integer(self.n, s.integer(self.start));
        Ok(())
    }
    fn do_step(
        &mut self,
        s: &mut Store,
        _: f64,
        _: f64,
        _: &mut dyn Log,
    ) -> Result<StepOutcome, ModelError> {
        if s.boolean(self.enabled) {
            let n = s
                .integer(self.n)
                .checked_add(s.integer(self.increment))
                .ok_or_else(|| ModelError::Error("n overflows".into()))?;
            s.set_integer(self.n, n);
        }
        let stop = s.integer(self.stop_at);
        if stop > 0 && s.integer(self.n) >= stop {
            return Ok(StepOutcome::Terminate(format!(
                "n reached stop_at = {stop}"
            )));
        }
        Ok(StepOutcome::Continue)
    }
    fn save(&self, _: &mut Writer) {}
    fn restore(&mut self, _: &mut Reader<'_>) -> Result<(), Error> {
        Ok(())
    }
}

/// One input and output of every type.
pub struct Feedthrough {
    real: (RealVar, RealVar),
    real_discrete: (RealVar, RealVar),
    int: (IntegerVar, IntegerVar),
    boolean: (BooleanVar, BooleanVar),
    string: (StringVar, StringVar),
}

impl Feedthrough {
    fn copy(&self, s: &mut Store) {
        s.set_real(self.real.1, s.real(self.real.0));
        s.set_real(self.real_discrete.1, s.real(self.real_discrete.0));
        s.set_integer(self.int.1, s.integer(self.int.0));
        s.set_boolean(self.boolean.1, s.boolean(self.boolean.0));
        let v = s.string(self.string.0).to_string();
        s.set_string(self.string.1, &v);
    }
}

impl Model for Feedthrough {
    const IDENTIFIER: &'static str = "Feedthrough";
    type Config = ();

    fn config(_: Option<&Path>) -> Result<(), ModelError> {
        Ok(())
    }
    fn meta(_: &()) -> ModelMeta {
        meta(
            "Feedthrough",
            "every output is its input over the last step (a test FMU)",
        )
    }
    fn table(_: &()) -> Result<VarTable, Error> {
        let mut t = VarTable::new();
        let r = (None, None);
        t.real("real_in", Spec::INPUT, 0.0, None, r, "continuous Real")?;
        t.real(
            "real_discrete_in",
            Spec::INPUT_DISCRETE,
            0.0,
            None,
            r,
            "discrete Real",
        )?;
        t.integer("int_in", Spec::INPUT_DISCRETE, 0, (None, None), "Integer")?;
        t.boolean("bool_in", Spec::INPUT_DISCRETE, false, "Boolean")?;
        t.string("string_in", Spec::INPUT_DISCRETE, "", "String")?;
        t.real("real_out", Spec::OUTPUT, 0.0, None, r, "real_in")?;
        t.real(
            "real_discrete_out",
            Spec::OUTPUT_DISCRETE,
            0.0,
            None,
            r,
            "real_discrete_in",
        )?;
        t.integer("int_out", Spec::OUTPUT_DISCRETE, 0, (None, None), "int_in")?;
        t.boolean("bool_out", Spec::OUTPUT_DISCRETE, false, "bool_in")?;
        t.string("string_out", Spec::OUTPUT_DISCRETE, "", "string_in")?;
        // in Initialization Mode each output is its input (`initialize` copies them)
        for k in ["real", "real_discrete", "int", "bool", "string"] {
            t.initial_dependencies(&format!("{k}_out"), &[&format!("{k}_in")])?;
        }
        Ok(t)
    }
    fn new(_: &(), t: &VarTable) -> Result<Self, ModelError> {
        let v = |n: &str| by_name(t, n);
        Ok(Self {
            real: (RealVar(v("real_in")?), RealVar(v("real_out")?)),
            real_discrete: (
                RealVar(v("real_discrete_in")?),
                RealVar(v("real_discrete_out")?),
            ),
            int: (IntegerVar(v("int_in")?), IntegerVar(v("int_out")?)),
            boolean: (BooleanVar(v("bool_in")?), BooleanVar(v("bool_out")?)),
            string: (StringVar(v("string_in")?), StringVar(v("string_out")?)),
        })
    }
    fn initialize(&mut self, s: &mut Store, _: f64, _: &mut dyn Log) -> Result<(), ModelError> {
        self.copy(s);
        Ok(())
    }
    fn do_step(
        &mut self,
        s: &mut Store,
        _: f64,
        _: f64,
        _: &mut dyn Log,
    ) -> Result<StepOutcome, ModelError> {
        self.copy(s);
        Ok(StepOutcome::Continue)
    }
    fn save(&self, _: &mut Writer) {}
    fn restore(&mut self, _: &mut Reader<'_>) -> Result<(), Error> {
        Ok(())
    }
}
