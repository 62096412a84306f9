//! `levelsim simulate FILE.ssp`: the system of an SSP through the master of `levelsim run`
//! ([`crate::sim::Diagram`]): each component an FMU [`Slave`] (FMI 2.0 or 3.0) behind a block
//! (`Component`) whose ports are its connectors, the SSD's connections the connection table,
//! Jacobi (the default, as fmpy's `simulate_ssp` and libcosim step) or Gauss-Seidel (the
//! components in the SSD's order) exchange. The CSV has a row at the start time after
//! initialisation and then one per output interval, its columns named as fmpy's
//! `simulate_ssp` names them: the system's own output connectors by name, then
//! `component.connector` for every connector, components in the SSD's order.

use super::slave::{Kind, Slave, Value};
use super::ssd::{Connector, Ssd};
use super::{Options, Outcome, auto_interval, enter_initialisation, output_every, start_value};
use crate::Error;
use crate::blocks::{Block, Ports, Status};
use crate::scenario::Exchange;
use crate::sim::Diagram;
use crate::wiring::{Connection, Endpoint};
use modeldescription::Causality;
use std::path::Path;
use std::sync::{Arc, Mutex};

/// The kind given to a variable a connection names but its component does not declare.
const UNDECLARED: &str = "(undeclared)";

/// Largest SSD or SSV read from a package \[bytes\].
const MAX_XML_BYTES: u64 = 64 << 20;

type Shared = Arc<Mutex<Box<dyn Slave + Send>>>;

/// A component's output values as read (exact: an Int64 as itself), after its latest step
/// and before it: the master's ports carry `f64`s, which hold an integer exactly only up to
/// 2^53, so an integer input takes its value from here, the one its port's `f64` stands for.
#[derive(Default)]
struct Exact {
    now: Vec<Value>,
    before: Vec<Value>,
    /// Steps done.
    steps: u64,
}

type SharedExact = Arc<Mutex<Exact>>;

/// One SSP component as a block of the master: input ports are its connected input
/// connectors, output ports all its other connectors (read from the FMU after every step).
struct Component {
    slave: Shared,
    ports: Ports,
    /// Per input port, the variable's index in the slave.
    inputs: Vec<usize>,
    /// Per output port, the variable's index in the slave.
    outputs: Vec<usize>,
    /// Its outputs, exact.
    exact: SharedExact,
    /// Per input port, its source's exact outputs and port.
    sources: Vec<Option<(SharedExact, usize)>>,
    /// Jacobi exchange (every input the outputs at `t`), else Gauss-Seidel (the newest).
    jacobi: bool,
}

impl Component {
    fn write_inputs(&mut self) -> Result<(), Error> {
        let mut s = lock(&self.slave);
        let values = self.input_values(s.as_ref());
        s.set_many(&values)
    }

    /// The input ports' values as the slave's variables take them (an integer exact).
    fn input_values(&self, s: &dyn Slave) -> Vec<(usize, Value)> {
        let mine = lock_exact(&self.exact).steps;
        let mut out = Vec::with_capacity(self.inputs.len());
        for ((&i, &x), src) in self
            .inputs
            .iter()
            .zip(&self.ports.inputs)
            .zip(&self.sources)
        {
            let k = s.vars()[i].kind;
            let mut v = value_of(k, x);
            if matches!(v, Value::I64(_) | Value::U64(_))
                && let Some((src, p)) = src
            {
                let e = lock_exact(src);
                // Jacobi: a source that has already stepped this round gave its port the
                // value from before that step
                let from = if self.jacobi && e.steps > mine {
                    &e.before
                } else {
                    &e.now
                };
                // the source's value as this input's type takes it (an Int64 into a UInt64
                // input when it is not negative, ...), if it is the one the port stands for
                let as_mine = |e: &Value| match (e, &v) {
                    (Value::I64(a), Value::I64(_)) => Some(Value::I64(*a)),
                    (Value::U64(a), Value::U64(_)) => Some(Value::U64(*a)),
                    (Value::I64(a), Value::U64(_)) => u64::try_from(*a).ok().map(Value::U64),
                    (Value::U64(a), Value::I64(_)) => i64::try_from(*a).ok().map(Value::I64),
                    _ => None,
                };
                if let Some(exact) = from.get(*p)
                    && exact.as_f64() == x
                    && let Some(e) = as_mine(exact)
                {
                    v = e;
                }
            }
            out.push((i, v));
        }
        out
    }

    fn read(&mut self) -> Result<(), Error> {
        let mut s = lock(&self.slave);
        let mut e = lock_exact(&self.exact);
        let e = &mut *e;
        s.get(&self.outputs, &mut e.now)?;
        for (o, v) in self.ports.outputs.iter_mut().zip(&e.now) {
            *o = v.as_f64();
        }
        Ok(())
    }
}

fn lock_exact(e: &SharedExact) -> std::sync::MutexGuard<'_, Exact> {
    e.lock().unwrap_or_else(|p| p.into_inner())
}

fn lock(s: &Shared) -> std::sync::MutexGuard<'_, Box<dyn Slave + Send>> {
    s.lock().unwrap_or_else(|p| p.into_inner())
}

/// The value of kind `k` a port's `f64` stands for (Booleans as 0 / 1, integers exact).
fn value_of(k: Kind, x: f64) -> Value {
    match k {
        Kind::Float64 | Kind::Float32 => Value::F64(x),
        Kind::Boolean => Value::Bool(x != 0.0),
        Kind::UInt8 | Kind::UInt16 | Kind::UInt32 | Kind::UInt64 => Value::U64(x as u64),
        _ => Value::I64(x as i64),
    }
}

impl Block for Component {
    fn ports(&self) -> &Ports {
        &self.ports
    }
    fn ports_mut(&mut self) -> &mut Ports {
        &mut self.ports
    }
    fn step(&mut self, t: f64, h: f64) -> Result<Status, Error> {
        self.step_inner(t, h)
            .map_err(|e| named(&self.ports.name, e))
    }
    fn initial_dependencies(&self) -> Vec<Option<Vec<usize>>> {
        let s = lock(&self.slave);
        let vars = s.vars();
        self.outputs
            .iter()
            .map(|&o| {
                let deps = vars[o].initial_dependencies.as_ref()?;
                Some(
                    self.inputs
                        .iter()
                        .enumerate()
                        .filter(|(_, i)| deps.contains(&vars[**i].name))
                        .map(|(p, _)| p)
                        .collect(),
                )
            })
            .collect()
    }
    fn update_initial(&mut self) -> Result<(), Error> {
        self.write_inputs()
            .and_then(|()| self.read())
            .map_err(|e| named(&self.ports.name, e))
    }
    fn exit_initialization(&mut self) -> Result<(), Error> {
        let exited = lock(&self.slave).exit_initialization();
        exited
            .and_then(|()| self.read())
            .map_err(|e| named(&self.ports.name, e))
    }
}

/// `e`, said to be of component `name`.
fn named(name: &str, e: Error) -> Error {
    Error::Invalid(format!("component `{name}`: {e}"))
}

impl Component {
    fn step_inner(&mut self, t: f64, h: f64) -> Result<Status, Error> {
        let end = {
            let mut s = lock(&self.slave);
            let inputs = self.input_values(s.as_ref());
            let mut e = lock_exact(&self.exact);
            let e = &mut *e;
            e.before = std::mem::take(&mut e.now);
            e.steps += 1;
            // one request to an isolated component: inputs, the step, the outputs
            let end = s.step_with(&inputs, t, h, &self.outputs, &mut e.now)?;
            for (o, v) in self.ports.outputs.iter_mut().zip(&e.now) {
                *o = v.as_f64();
            }
            end
        };
        Ok(match end {
            super::slave::StepEnd::Done => Status::Continue,
            super::slave::StepEnd::Terminated(at, why) => Status::Stop(format!(
                "{}: the FMU ended the run at {at} s: {why}",
                self.ports.name
            )),
        })
    }
}

/// What a type element of the SSD accepts.
fn type_fits(ty: &str, k: Kind) -> bool {
    match ty {
        "Real" => k.is_float(),
        "Integer" => {
            !matches!(k, Kind::Boolean | Kind::String | Kind::Enumeration) && !k.is_float()
        }
        "Boolean" => k == Kind::Boolean,
        "String" => k == Kind::String,
        "Enumeration" => k == Kind::Enumeration,
        other => other == k.to_string(),
    }
}

/// The class a connection must keep: floating point, integer (incl. enumerations), Boolean.
fn class(k: Kind) -> &'static str {
    match k {
        Kind::Float64 | Kind::Float32 => "floating-point",
        Kind::Boolean => "Boolean",
        Kind::String => "String",
        _ => "integer",
    }
}

/// A file of the package named by `source` (`resources/X.fmu`, `./resources/X.fmu`), inside
/// `dir`; `None` if it escapes the package or is not a plain path.
fn inside(dir: &Path, source: &str) -> Option<std::path::PathBuf> {
    let rel = source.strip_prefix("./").unwrap_or(source);
    let bad = rel.is_empty()
        || rel.starts_with('/')
        || rel.contains(':')
        || rel.contains('\\')
        || rel.split('/').any(|c| c == "..");
    (!bad).then(|| dir.join(rel))
}

/// Run the SSP `file` as `opts` says, its CSV to `path` ([`super::Table`]).
pub fn simulate_ssp(file: &Path, opts: &Options, path: &Path) -> Result<(Outcome, String), Error> {
    if opts.input.is_some() {
        return Err(Error::Invalid(format!(
            "{}: --input applies to an FMU; an SSP's components take their inputs from its connections",
            file.display()
        )));
    }
    let text =
        fmi2_import::read_entry(file, "SystemStructure.ssd", MAX_XML_BYTES)?.ok_or_else(|| {
            Error::Invalid(format!(
                "{}: the package has no SystemStructure.ssd",
                file.display()
            ))
        })?;
    let mut read = |p: &str| {
        let p = p.strip_prefix("./").unwrap_or(p);
        fmi2_import::read_entry(file, p, MAX_XML_BYTES)?.ok_or_else(|| {
            Error::Invalid(format!(
                "{}: the parameter set `{p}` a ParameterBinding names is not in the package",
                file.display()
            ))
        })
    };
    let mut ssd = Ssd::parse(&text, &mut read)?;
    // a connection may name a variable its component does not declare as a connector (libcosim
    // and others accept that): it is connected, and has no column
    for cn in ssd.connections.clone() {
        for (e, k) in [&cn.from, &cn.to] {
            if let Some(c) = ssd.components.iter_mut().find(|c| &c.name == e)
                && !c.connectors.iter().any(|x| &x.name == k)
            {
                c.connectors.push(Connector {
                    name: k.clone(),
                    kind: UNDECLARED.to_string(),
                    ty: None,
                    unit: None,
                });
            }
        }
    }
    // one name, one component (the CSV's columns and the connections name them)
    let mut seen = std::collections::HashSet::new();
    for c in &ssd.components {
        if !seen.insert(c.name.as_str()) {
            return Err(Error::Invalid(format!(
                "{}: two components are named `{}`; each needs a name of its own",
                file.display(),
                c.name
            )));
        }
    }
    if ssd.components.is_empty() {
        return Err(Error::Invalid(format!(
            "{}: the system `{}` has no components",
            file.display(),
            ssd.name
        )));
    }
    let dir = tempfile::tempdir().map_err(|e| Error::io(&std::env::temp_dir(), e))?;
    fmi2_import::unpack(file, dir.path())?;

    // the FMUs, and every connector checked against its variable
    let mut opener = super::Opener::new(opts)?;
    let mut slaves: Vec<Box<dyn Slave + Send>> = Vec::new();
    let mut kinds: Vec<Vec<Option<(usize, Kind)>>> = Vec::new();
    for c in &ssd.components {
        let path = inside(dir.path(), &c.source)
            .filter(|p| p.is_file())
            .ok_or_else(|| {
                Error::Invalid(format!(
                    "{}: component `{}`: its source `{}` is not a file in the package",
                    file.display(),
                    c.name,
                    c.source
                ))
            })?;
        let s = opener.open(&path, &c.name).map_err(|e| named(&c.name, e))?;
        let mut k = Vec::new();
        for con in &c.connectors {
            k.push(check_connector(s.as_ref(), &c.name, con)?);
        }
        kinds.push(k);
        slaves.push(s);
    }
    // looked up by name (a system of many connections: a linear search per end was quadratic)
    let by_name: std::collections::HashMap<&str, usize> = ssd
        .components
        .iter()
        .enumerate()
        .map(|(i, c)| (c.name.as_str(), i))
        .collect();
    let connector_index: Vec<std::collections::HashMap<&str, usize>> = ssd
        .components
        .iter()
        .map(|c| {
            let mut m = std::collections::HashMap::new();
            for (k, x) in c.connectors.iter().enumerate() {
                // the first of a name, as a linear search finds it
                m.entry(x.name.as_str()).or_insert(k);
            }
            m
        })
        .collect();
    // (component, connector index) of one end of a connection
    let end = |(e, k): &(String, String), text: &str| -> Result<(usize, usize), Error> {
        let ci = *by_name.get(e.as_str()).ok_or_else(|| {
            Error::Invalid(format!(
                "SystemStructure.ssd: connection {text}: no component `{e}`"
            ))
        })?;
        let ki = connector_index[ci]
            .get(k.as_str())
            .copied()
            .ok_or_else(|| {
                Error::Invalid(format!(
                    "SystemStructure.ssd: connection {text}: component `{e}` has no connector `{k}`"
                ))
            })?;
        Ok((ci, ki))
    };
    let mut fed: Vec<Vec<bool>> = ssd
        .components
        .iter()
        .map(|c| vec![false; c.connectors.len()])
        .collect();
    // per connection: (start, end) as (component, connector index)
    let mut links = Vec::new();
    for cn in &ssd.connections {
        let text = format!("{}.{} -> {}.{}", cn.from.0, cn.from.1, cn.to.0, cn.to.1);
        let (a, b) = (end(&cn.from, &text)?, end(&cn.to, &text)?);
        let var = |(c, k): (usize, usize)| {
            kinds[c][k].ok_or_else(|| {
                Error::Invalid(format!(
                    "SystemStructure.ssd: connection {text}: `{}.{}` is a String; String connections are not supported by `levelsim simulate`",
                    ssd.components[c].name, ssd.components[c].connectors[k].name
                ))
            })
        };
        let ((ia, ka), (ib, kb)) = (var(a)?, var(b)?);
        let (sa, sb) = (&slaves[a.0].vars()[ia], &slaves[b.0].vars()[ib]);
        if sa.causality == Causality::Input {
            return Err(Error::Invalid(format!(
                "SystemStructure.ssd: connection {text}: its start `{}` is an input of the FMU, not an output",
                sa.name
            )));
        }
        if sb.causality != Causality::Input {
            return Err(Error::Invalid(format!(
                "SystemStructure.ssd: connection {text}: its end `{}` is {:?} in the FMU, not an input",
                sb.name, sb.causality
            )));
        }
        if class(ka) != class(kb) {
            return Err(Error::Invalid(format!(
                "SystemStructure.ssd: connection {text}: type mismatch: {ka} -> {kb} (a connection keeps its type; SSP transformations are not supported)"
            )));
        }
        let (ua, ub) = (
            &ssd.components[a.0].connectors[a.1].unit,
            &ssd.components[b.0].connectors[b.1].unit,
        );
        if let (Some(ua), Some(ub)) = (ua, ub)
            && ua != ub
        {
            return Err(Error::Invalid(format!(
                "SystemStructure.ssd: connection {text}: unit conversion from `{ua}` to `{ub}` is not supported by `levelsim simulate`"
            )));
        }
        if std::mem::replace(&mut fed[b.0][b.1], true) {
            return Err(Error::Invalid(format!(
                "SystemStructure.ssd: connection {text}: `{}.{}` has two sources",
                cn.to.0, cn.to.1
            )));
        }
        links.push((a, b));
    }

    // the experiment
    let start = ssd.start.unwrap_or(0.0);
    let stop = opts.stop_time.or(ssd.stop).unwrap_or(start + 1.0);
    if !(stop > start && stop.is_finite()) {
        return Err(Error::Invalid(format!(
            "--stop-time {stop} must be finite and after the start time {start} s"
        )));
    }
    // the step the SSD's DefaultExperiment gives in an OSP annotation, else the coarsest one a
    // component's DefaultExperiment asks for (SSP 1.0's DefaultExperiment has none)
    let step = opts
        .step
        .or(ssd.step)
        .or_else(|| {
            slaves
                .iter()
                .filter_map(|s| s.experiment().step)
                .reduce(f64::max)
        })
        .unwrap_or_else(|| auto_interval(stop - start));
    let (step, every) = output_every(opts, step)?;
    super::check_bounds(start, stop, step, every)?;

    // start values: the parameter bindings, then --start-value COMPONENT.NAME=VALUE
    let mut starts: Vec<Vec<(usize, Value)>> = vec![Vec::new(); slaves.len()];
    for (ci, c) in ssd.components.iter().enumerate() {
        for p in &c.parameters {
            let what = format!(
                "{}: component `{}`: parameter `{}`",
                p.origin, c.name, p.name
            );
            let (i, v) = start_value(slaves[ci].as_ref(), &p.name, &p.value, &what)?;
            let k = slaves[ci].vars()[i].kind;
            if !type_fits(&p.ty, k) {
                return Err(Error::Invalid(format!(
                    "{what}: type mismatch: an ssv:{} value for a {k} variable",
                    p.ty
                )));
            }
            starts[ci].push((i, v));
        }
    }
    for kv in &opts.start_values {
        let (name, text) = kv.split_once('=').ok_or_else(|| {
            Error::Invalid(format!("--start-value {kv}: expected COMPONENT.NAME=VALUE"))
        })?;
        let name = name.trim();
        let ci = (0..slaves.len())
            .filter(|&ci| name.starts_with(&format!("{}.", ssd.components[ci].name)))
            .max_by_key(|&ci| ssd.components[ci].name.len())
            .ok_or_else(|| {
                Error::Invalid(format!(
                    "--start-value {kv}: no component of the SSP is named by `{name}` (COMPONENT.NAME=VALUE; components: {})",
                    ssd.components.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
                ))
            })?;
        let var = &name[ssd.components[ci].name.len() + 1..];
        let sv = start_value(
            slaves[ci].as_ref(),
            var,
            text,
            &format!("--start-value {kv}"),
        )?;
        starts[ci].push(sv);
    }
    // every component enters Initialization Mode with its values; the master (`Diagram::new`)
    // takes values across the connections in the order of their declared initial dependencies,
    // then every component leaves it
    for ((s, st), c) in slaves.iter_mut().zip(starts).zip(&ssd.components) {
        enter_initialisation(s.as_mut(), start, stop, st, Vec::new())
            .map_err(|e| named(&c.name, e))?;
    }

    // the blocks and the connection table
    let shared: Vec<Shared> = slaves
        .into_iter()
        .map(|s| Arc::new(Mutex::new(s)))
        .collect();
    let mut blocks: Vec<Box<dyn Block>> = Vec::new();
    // per component, per connector: Some(output port) for the ones read from the FMU, and
    // Some(input port) for the connected inputs
    let mut out_port: Vec<Vec<Option<usize>>> = Vec::new();
    let mut in_port: Vec<Vec<Option<usize>>> = Vec::new();
    let exacts: Vec<SharedExact> = (0..ssd.components.len())
        .map(|_| Default::default())
        .collect();
    let mut layouts = Vec::new();
    for (ci, c) in ssd.components.iter().enumerate() {
        let (mut inames, mut onames, mut inputs, mut outputs) = (vec![], vec![], vec![], vec![]);
        let (mut outs_of, mut ins_of) = (Vec::new(), Vec::new());
        for (ki, con) in c.connectors.iter().enumerate() {
            match kinds[ci][ki] {
                Some((i, _)) if fed[ci][ki] => {
                    ins_of.push(Some(inames.len()));
                    inames.push(con.name.clone());
                    inputs.push(i);
                    outs_of.push(None);
                }
                Some((i, _)) => {
                    outs_of.push(Some(onames.len()));
                    onames.push(con.name.clone());
                    outputs.push(i);
                    ins_of.push(None);
                }
                None => {
                    outs_of.push(None);
                    ins_of.push(None);
                }
            }
        }
        layouts.push((inames, onames, inputs, outputs));
        out_port.push(outs_of);
        in_port.push(ins_of);
    }
    let mut sources: Vec<Vec<Option<(SharedExact, usize)>>> =
        layouts.iter().map(|l| vec![None; l.0.len()]).collect();
    for &((a, ka), (b, kb)) in &links {
        if let (Some(p), Some(q)) = (out_port[a][ka], in_port[b][kb]) {
            sources[b][q] = Some((exacts[a].clone(), p));
        }
    }
    let jacobi = opts.exchange.unwrap_or(Exchange::Jacobi) == Exchange::Jacobi;
    for (ci, ((c, (inames, onames, inputs, outputs)), srcs)) in
        ssd.components.iter().zip(layouts).zip(sources).enumerate()
    {
        let mut b = Component {
            slave: shared[ci].clone(),
            ports: Ports::new(&c.name, inames, onames),
            inputs,
            outputs,
            exact: exacts[ci].clone(),
            sources: srcs,
            jacobi,
        };
        b.read()?;
        blocks.push(Box::new(b));
    }
    let table: Vec<Connection> = ssd
        .connections
        .iter()
        .map(|c| Connection {
            from: Endpoint {
                block: c.from.0.clone(),
                port: c.from.1.clone(),
            },
            to: Endpoint {
                block: c.to.0.clone(),
                port: c.to.1.clone(),
            },
        })
        .collect();
    let mut diagram = Diagram::new(blocks, &table)?;

    // the columns: (name, component, output port of the value, kind)
    let source_of = |ci: usize, ki: usize| {
        links
            .iter()
            .find(|(_, b)| *b == (ci, ki))
            .map_or((ci, ki), |(a, _)| *a)
    };
    let mut cols: Vec<(String, usize, usize, Kind)> = Vec::new();
    for (name, (e, k)) in &ssd.outputs {
        let text = format!("{e}.{k} -> {name}");
        let (ci, ki) = end(&(e.clone(), k.clone()), &text)?;
        let (ci, ki) = source_of(ci, ki);
        if let (Some(p), Some((_, kind))) = (out_port[ci][ki], kinds[ci][ki]) {
            cols.push((name.clone(), ci, p, kind));
        }
    }
    for (ci, c) in ssd.components.iter().enumerate() {
        for (ki, con) in c.connectors.iter().enumerate() {
            let (sc, sk) = source_of(ci, ki);
            if con.kind == UNDECLARED {
                continue;
            }
            if let (Some(p), Some((_, kind))) = (out_port[sc][sk], kinds[ci][ki]) {
                cols.push((format!("{}.{}", c.name, con.name), sc, p, kind));
            }
        }
    }
    let names: Vec<&str> = ssd.components.iter().map(|c| c.name.as_str()).collect();
    let mut table = super::Table::create(path, cols.iter().map(|c| c.0.as_str()))?;
    let row = |d: &Diagram, t: f64, table: &mut super::Table| {
        table.row(
            t,
            cols.iter().map(|&(_, ci, p, kind)| {
                let x = d
                    .block(names[ci])
                    .map_or(f64::NAN, |b| b.ports().outputs[p]);
                let v = value_of(kind, x);
                // an integer column as the FMU gave it (beyond 2^53 an f64 would round it)
                match (&v, lock_exact(&exacts[ci]).now.get(p)) {
                    (Value::I64(_) | Value::U64(_), Some(e @ (Value::I64(_) | Value::U64(_)))) => {
                        e.clone()
                    }
                    _ => v,
                }
            }),
        )
    };
    let exchange = opts.exchange.unwrap_or(Exchange::Jacobi);
    let result = (|| {
        row(&diagram, start, &mut table)?;
        let mut n: u64 = 0;
        loop {
            let time = start + n as f64 * step;
            if time > stop || super::input::isclose(time, stop) {
                break;
            }
            super::interrupted(time)?;
            let next = start + (n + 1) as f64 * step;
            if next > stop && !super::input::isclose(next, stop) {
                break;
            }
            let fault = diagram.step(time, step, exchange)?;
            n += 1;
            if let Some(why) = fault {
                row(&diagram, next, &mut table)?;
                return Ok(Some((next, why)));
            }
            if n.is_multiple_of(every) {
                row(&diagram, next, &mut table)?;
            }
        }
        Ok(None)
    })();
    drop(diagram);
    let result = result.and_then(|t| {
        for (s, c) in shared.iter().zip(&ssd.components) {
            lock(s).terminate().map_err(|e| named(&c.name, e))?;
        }
        Ok(t)
    });
    let (terminated, rows) = table.close(result)?;
    let summary = format!("{} ({} components)", ssd.name, shared.len());
    Ok((Outcome { rows, terminated }, summary))
}

/// Check connector `con` of component `comp` against the FMU `s`: the variable's index and
/// kind, `None` for a String (recorded by no column, connected by no connection).
fn check_connector(
    s: &dyn Slave,
    comp: &str,
    con: &Connector,
) -> Result<Option<(usize, Kind)>, Error> {
    let i = s
        .vars()
        .iter()
        .position(|v| v.name == con.name)
        .ok_or_else(|| {
            Error::Invalid(format!(
                "SystemStructure.ssd: component `{comp}`: connector `{}`: the FMU {} has no variable `{}`",
                con.name,
                s.identifier(),
                con.name
            ))
        })?;
    let k = s.vars()[i].kind;
    if let Some(ty) = &con.ty
        && !type_fits(ty, k)
    {
        return Err(Error::Invalid(format!(
            "SystemStructure.ssd: component `{comp}`: connector `{}` is declared {ty} but the FMU's variable is {k}: type mismatch",
            con.name
        )));
    }
    Ok((k != Kind::String).then_some((i, k)))
}
