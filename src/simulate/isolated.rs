//! `levelsim simulate`'s FMUs out of process (the default; `--no-isolate` loads them here):
//! each FMU, or each SSP component, is a [`Slave`] in a host process of its own (`levelsim
//! fmu-host`, [`crate::blocks::isolate`]), so that an `exit()`, a crash or a hang inside it
//! (`--step-timeout`) ends the host only and becomes a named fault. [`SlaveServer`] is the
//! host's side (the requests from [`crate::blocks::isolate::op::EXTRA`] on), [`RemoteSlave`]
//! the master's. Values keep their type across the pipe (an Int64 or UInt64 exactly).

use super::slave::{Experiment, Slave, StepEnd, Value, Var};
use crate::Error;
use crate::blocks::calls::OpenFmu;
use crate::blocks::isolate::{Dec, Enc, Extra, HostedFmu, Remote, op::EXTRA};

/// The requests.
mod req {
    use super::EXTRA;
    /// Instantiate the slave (its instance name); answers its [`super::SlaveInfo`] as JSON.
    pub const OPEN: u8 = EXTRA;
    /// `setup(start, stop)`.
    pub const SETUP: u8 = EXTRA + 1;
    /// Enter Initialization Mode.
    pub const ENTER: u8 = EXTRA + 2;
    /// Exit Initialization Mode.
    pub const EXIT: u8 = EXTRA + 3;
    /// `set(index, value)`.
    pub const SET: u8 = EXTRA + 4;
    /// `get(indices)`: answers the values.
    pub const GET: u8 = EXTRA + 5;
    /// `do_step(t, h)`: answers 0 (done) or 1, the time and the reason (terminated).
    pub const STEP: u8 = EXTRA + 6;
    /// Terminate.
    pub const TERMINATE: u8 = EXTRA + 7;
    /// `set_many(values)`: a count, then (index, value) pairs.
    pub const SET_MANY: u8 = EXTRA + 8;
    /// `step_with`: [`SET_MANY`]'s values, `t`, `h`, the output indices; answers as [`STEP`]
    /// does, then the outputs as [`GET`] does.
    pub const STEP_WITH: u8 = EXTRA + 9;
}

/// (index, value) pairs: a count, then each.
fn put_pairs(enc: &mut Enc, values: &[(usize, Value)]) {
    enc.u32(values.len() as u32);
    for (i, v) in values {
        put(enc.u32(*i as u32), v);
    }
}

/// A variable index from a request, checked against the slave's `n` variables.
fn below(i: u32, n: usize) -> Result<usize, String> {
    let i = i as usize;
    if i < n {
        Ok(i)
    } else {
        Err(format!("variable index {i} of {n}"))
    }
}

/// What [`put_pairs`] wrote, each index below `n`.
fn take_pairs(d: &mut Dec<'_>, n: usize) -> Result<Vec<(usize, Value)>, String> {
    let k = d.count(6)?;
    (0..k)
        .map(|_| Ok((below(d.u32()?, n)?, take(d, false)?)))
        .collect()
}

/// Output indices, each below `n`.
fn take_indices(d: &mut Dec<'_>, n: usize) -> Result<Vec<usize>, String> {
    d.u32s()?.into_iter().map(|i| below(i, n)).collect()
}

/// A step's end on the wire: 0, or 1, the time and the reason.
fn put_end(enc: &mut Enc, end: &StepEnd) {
    match end {
        StepEnd::Done => enc.u8(0),
        StepEnd::Terminated(at, why) => enc.u8(1).f64(*at).str(why),
    };
}

/// What [`put_end`] wrote.
fn take_end(d: &mut Dec<'_>) -> Result<StepEnd, String> {
    Ok(match d.u8()? {
        0 => StepEnd::Done,
        _ => StepEnd::Terminated(d.f64()?, d.str()?),
    })
}

/// Values: a count, then each.
fn put_values(enc: &mut Enc, values: &[Value]) {
    enc.u32(values.len() as u32);
    for v in values {
        put(enc, v);
    }
}

/// What [`put_values`] wrote, `want` of them, into `out`.
fn take_values(d: &mut Dec<'_>, want: usize, out: &mut Vec<Value>) -> Result<(), String> {
    out.clear();
    let n = d.count(2)?;
    if n != want {
        return Err(format!("{n} values where {want} were asked for"));
    }
    for _ in 0..n {
        out.push(take(d, false)?);
    }
    Ok(())
}

/// What a slave is, sent once by its host.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SlaveInfo {
    /// The model identifier.
    pub identifier: String,
    /// Its variables.
    pub vars: Vec<Var>,
    /// Its DefaultExperiment.
    pub experiment: Experiment,
    /// `canHandleVariableCommunicationStepSize`.
    pub variable_step: bool,
}

/// `fmu` (loaded) instantiated as `instance`, as the slave of its standard.
pub fn slave_of(fmu: &OpenFmu, instance: &str) -> Result<Box<dyn Slave + Send>, Error> {
    Ok(match fmu {
        OpenFmu::Fmi2(f) => Box::new(super::slave::Fmi2Slave::new(f, instance)?),
        OpenFmu::Fmi3(f) => Box::new(super::fmi3::Fmi3Slave::new(f, instance)?),
    })
}

/// A value on the wire: a type byte and its payload (an array: its items, scalars only).
fn put(enc: &mut Enc, v: &Value) {
    match v {
        Value::F64(x) => enc.u8(0).f64(*x),
        Value::I64(x) => enc.u8(1).i64(*x),
        Value::U64(x) => enc.u8(2).u64(*x),
        Value::Bool(b) => enc.u8(3).u8(*b as u8),
        Value::Str(s) => enc.u8(4).str(s),
        Value::Array(items) => {
            // scalars only (an FMI 3 array holds no array): the count is what is written
            let scalars = || items.iter().filter(|x| !matches!(x, Value::Array(_)));
            enc.u8(5).u32(scalars().count() as u32);
            for x in scalars() {
                put(enc, x);
            }
            enc
        }
    };
}

/// The value [`put`] wrote; `nested`: inside an array (which holds no array).
fn take(d: &mut Dec<'_>, nested: bool) -> Result<Value, String> {
    Ok(match d.u8()? {
        0 => Value::F64(d.f64()?),
        1 => Value::I64(d.i64()?),
        2 => Value::U64(d.u64()?),
        3 => Value::Bool(d.u8()? != 0),
        4 => Value::Str(d.str()?),
        5 if !nested => {
            let n = d.count(2)?;
            Value::Array((0..n).map(|_| take(d, true)).collect::<Result<_, _>>()?)
        }
        t => return Err(format!("a value of unknown type {t}")),
    })
}

/// The host's side: one slave, made by the first request (`OPEN`).
#[derive(Default)]
pub struct SlaveServer {
    slave: Option<Box<dyn Slave + Send>>,
    values: Vec<Value>,
}

impl Extra for SlaveServer {
    fn serve(
        &mut self,
        fmu: &OpenFmu,
        op: u8,
        d: &mut Dec<'_>,
        enc: &mut Enc,
    ) -> Result<(), String> {
        let e = |e: Error| e.to_string();
        if op == req::OPEN {
            let s = slave_of(fmu, &d.str()?).map_err(e)?;
            let info = SlaveInfo {
                identifier: s.identifier().to_string(),
                vars: s.vars().to_vec(),
                experiment: s.experiment(),
                variable_step: s.variable_step(),
            };
            let json = serde_json::to_string(&info).map_err(|e| e.to_string())?;
            self.slave = Some(s);
            enc.start(0).str(&json);
            return Ok(());
        }
        let s = self
            .slave
            .as_mut()
            .ok_or_else(|| format!("request {op} before the slave was opened"))?;
        let n = s.vars().len();
        let values = &mut self.values;
        match op {
            req::SETUP => {
                let (start, stop) = (d.f64()?, d.f64()?);
                s.setup(start, stop).map_err(e)?;
                enc.start(0);
            }
            req::ENTER => {
                s.enter_initialization().map_err(e)?;
                enc.start(0);
            }
            req::EXIT => {
                s.exit_initialization().map_err(e)?;
                enc.start(0);
            }
            req::SET => {
                let i = below(d.u32()?, n)?;
                let v = take(d, false)?;
                s.set(i, &v).map_err(e)?;
                enc.start(0);
            }
            req::SET_MANY => {
                let pairs = take_pairs(d, n)?;
                s.set_many(&pairs).map_err(e)?;
                enc.start(0);
            }
            req::GET => {
                let idx = take_indices(d, n)?;
                s.get(&idx, values).map_err(e)?;
                put_values(enc.start(0), values);
            }
            req::STEP => {
                let (t, h) = (d.f64()?, d.f64()?);
                let end = s.do_step(t, h).map_err(e)?;
                put_end(enc.start(0), &end);
            }
            req::STEP_WITH => {
                let pairs = take_pairs(d, n)?;
                let (t, h) = (d.f64()?, d.f64()?);
                let idx = take_indices(d, n)?;
                let end = s.step_with(&pairs, t, h, &idx, values).map_err(e)?;
                put_end(enc.start(0), &end);
                put_values(enc, values);
            }
            req::TERMINATE => {
                s.terminate().map_err(e)?;
                enc.start(0);
            }
            other => return Err(format!("unknown request {other}")),
        }
        Ok(())
    }
}

/// The master's side: a slave in a host process, every call under the host's watchdog.
pub struct RemoteSlave {
    remote: Remote,
    info: SlaveInfo,
}

impl RemoteSlave {
    /// Start a host for `fmu` and instantiate the slave there as `instance`.
    pub fn start(fmu: &HostedFmu, instance: &str) -> Result<Self, Error> {
        let mut remote = Remote::connect(fmu, instance)?;
        let call = match fmu.description.standard() {
            crate::blocks::calls::Standard::Fmi2 => "fmi2Instantiate",
            crate::blocks::calls::Standard::Fmi3 => "fmi3InstantiateCoSimulation",
        };
        let json = remote
            .request(req::OPEN, call, |e| {
                e.str(instance);
            })?
            .str();
        let info = json
            .map_err(|e| e.to_string())
            .and_then(|j| serde_json::from_str::<SlaveInfo>(&j).map_err(|e| e.to_string()));
        match info {
            Ok(info) => Ok(Self { remote, info }),
            Err(e) => Err(remote.malformed(call, e)),
        }
    }

    /// The FMI function `name` in the slave's standard's words (`fmi2DoStep`, `fmi3DoStep`).
    fn fmi(&self, name: &str) -> String {
        use crate::blocks::calls::FmuCalls as _;
        format!("{}{name}", self.remote.standard().prefix())
    }

    /// A request with no answer but success.
    fn plain(&mut self, op: u8, call: &str, args: impl FnOnce(&mut Enc)) -> Result<(), Error> {
        self.remote.request(op, call, args).map(|_| ())
    }
}

impl Slave for RemoteSlave {
    fn identifier(&self) -> &str {
        &self.info.identifier
    }
    fn vars(&self) -> &[Var] {
        &self.info.vars
    }
    fn experiment(&self) -> Experiment {
        self.info.experiment
    }
    fn variable_step(&self) -> bool {
        self.info.variable_step
    }
    fn setup(&mut self, start: f64, stop: f64) -> Result<(), Error> {
        self.plain(req::SETUP, "the experiment's set-up", |e| {
            e.f64(start).f64(stop);
        })
    }
    fn enter_initialization(&mut self) -> Result<(), Error> {
        let call = self.fmi("EnterInitializationMode");
        self.plain(req::ENTER, &call, |_| {})
    }
    fn exit_initialization(&mut self) -> Result<(), Error> {
        let call = self.fmi("ExitInitializationMode");
        self.plain(req::EXIT, &call, |_| {})
    }
    fn set(&mut self, i: usize, value: &Value) -> Result<(), Error> {
        let call = format!("setting `{}`", self.info.vars[i].name);
        self.plain(req::SET, &call, |e| {
            put(e.u32(i as u32), value);
        })
    }
    fn get(&mut self, idx: &[usize], out: &mut Vec<Value>) -> Result<(), Error> {
        let call = "getting the outputs";
        let ids: Vec<u32> = idx.iter().map(|&i| i as u32).collect();
        let mut d = self.remote.request(req::GET, call, |e| {
            e.u32s(&ids);
        })?;
        let r = take_values(&mut d, idx.len(), out);
        r.map_err(|e| self.remote.malformed(call, e))
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepEnd, Error> {
        let call = format!("{} at t = {t}", self.fmi("DoStep"));
        let mut d = self.remote.request(req::STEP, &call, |e| {
            e.f64(t).f64(h);
        })?;
        let r = take_end(&mut d);
        r.map_err(|e| self.remote.malformed(&call, e))
    }
    fn set_many(&mut self, values: &[(usize, Value)]) -> Result<(), Error> {
        if values.is_empty() {
            return Ok(());
        }
        let call = format!("setting {} inputs", values.len());
        self.plain(req::SET_MANY, &call, |e| put_pairs(e, values))
    }
    fn step_with(
        &mut self,
        inputs: &[(usize, Value)],
        t: f64,
        h: f64,
        outputs: &[usize],
        out: &mut Vec<Value>,
    ) -> Result<StepEnd, Error> {
        let call = format!(
            "{} at t = {t} (one request with its inputs and outputs)",
            self.fmi("DoStep")
        );
        let ids: Vec<u32> = outputs.iter().map(|&i| i as u32).collect();
        let mut d = self.remote.request(req::STEP_WITH, &call, |e| {
            put_pairs(e, inputs);
            e.f64(t).f64(h).u32s(&ids);
        })?;
        let r = take_end(&mut d).and_then(|end| {
            take_values(&mut d, outputs.len(), out)?;
            Ok(end)
        });
        r.map_err(|e| self.remote.malformed(&call, e))
    }
    fn terminate(&mut self) -> Result<(), Error> {
        let call = self.fmi("Terminate");
        self.plain(req::TERMINATE, &call, |_| {})
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_keep_their_type_and_bits_across_the_pipe() {
        let vals = [
            Value::F64(f64::NAN),
            Value::F64(-0.0),
            Value::I64(9_007_199_254_740_993),
            Value::U64(u64::MAX),
            Value::Bool(true),
            Value::Str("a,b\n\"c\"".into()),
            Value::Array(vec![Value::I64(-1), Value::F64(2.5)]),
        ];
        let mut enc = Enc::default();
        enc.start(0);
        for v in &vals {
            put(&mut enc, v);
        }
        let bytes = enc.payload().to_vec();
        let mut d = Dec::new(&bytes);
        for v in &vals {
            let got = take(&mut d, false).unwrap();
            match (v, &got) {
                (Value::F64(a), Value::F64(b)) => assert_eq!(a.to_bits(), b.to_bits()),
                _ => assert_eq!(v, &got),
            }
        }
        // an unknown type and an array inside an array are refused
        assert!(take(&mut Dec::new(&[9]), false).is_err());
        assert!(take(&mut Dec::new(&[5, 1, 0, 0, 0, 5, 0, 0, 0, 0]), false).is_err());
    }
}
