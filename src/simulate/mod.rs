//! `levelsim simulate FILE.fmu`: any FMI 2.0 or 3.0 Co-Simulation FMU on its own, the way
//! fmpy's `simulate_fmu` and fmusim run one: instantiate, start values, initialise with the
//! inputs at the start time, then fixed communication steps with the inputs of [`input`]
//! applied before each; a CSV row `time,<outputs...>` after initialisation and then one per
//! output interval.
//!
//! Files: [`slave`] (the variables, values and calls of one FMU, and the FMI 2 side), [`fmi3`]
//! (the FMI 3 side), [`input`] (the input CSV and its interpolation rule).

pub mod fmi3;
pub mod input;
pub mod isolated;
pub mod slave;
pub mod ssd;
pub mod system;

use crate::Error;
use input::{Input, isclose};
use modeldescription::{Causality, Initial, Variability};
use slave::{Slave, StepEnd, Value};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What to run.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Input CSV.
    pub input: Option<PathBuf>,
    /// `NAME=VALUE` start values.
    pub start_values: Vec<String>,
    /// Stop time \[s\] (default: DefaultExperiment's stopTime, else start + 1 s).
    pub stop_time: Option<f64>,
    /// Communication step \[s\] (default: DefaultExperiment's stepSize, else as fmpy's
    /// `auto_interval`).
    pub step: Option<f64>,
    /// Output interval \[s\], a multiple of the step (default: the step).
    pub output_interval: Option<f64>,
    /// An SSP's exchange order (default: Jacobi); refused for an FMU.
    pub exchange: Option<crate::scenario::Exchange>,
    /// Load the FMUs in this process (`--no-isolate`); default: each FMU (each SSP
    /// component) in a host process of its own ([`isolated`]).
    pub no_isolate: bool,
    /// Longest one call into an isolated FMU may take \[s\] (`--step-timeout`; default 60).
    pub step_timeout: Option<f64>,
}

impl Options {
    /// The watchdog's limit on one call, checked.
    fn timeout(&self) -> Result<std::time::Duration, Error> {
        let t = self.step_timeout.unwrap_or(60.0);
        use crate::blocks::factory::{MAX_STEP_TIMEOUT, MIN_STEP_TIMEOUT};
        plant_ode::check_range("--step-timeout", t, MIN_STEP_TIMEOUT, MAX_STEP_TIMEOUT, "s")
            .map_err(Error::Invalid)?;
        Ok(std::time::Duration::from_secs_f64(t))
    }
}

/// FMUs a run opens, each unpacked once (an SSP's components of one source share it) for the
/// host processes of its instances; in process (`--no-isolate`) each instance as before.
pub struct Opener {
    isolate: bool,
    timeout: std::time::Duration,
    hosted: std::collections::HashMap<PathBuf, crate::blocks::isolate::HostedFmu>,
}

impl Opener {
    /// As `opts` says (`--no-isolate`, `--step-timeout`).
    pub fn new(opts: &Options) -> Result<Self, Error> {
        Ok(Self {
            isolate: !opts.no_isolate,
            timeout: opts.timeout()?,
            hosted: Default::default(),
        })
    }

    /// `file` (an `.fmu`) instantiated as `instance`: in a host process of its own, or here.
    pub fn open(&mut self, file: &Path, instance: &str) -> Result<Box<dyn Slave + Send>, Error> {
        if !self.isolate {
            return open_as(file, instance);
        }
        let key = std::fs::canonicalize(file).unwrap_or_else(|_| file.to_path_buf());
        let h = match self.hosted.entry(key) {
            std::collections::hash_map::Entry::Occupied(o) => o.into_mut(),
            std::collections::hash_map::Entry::Vacant(v) => v.insert(
                crate::blocks::isolate::HostedFmu::new(file, None, self.timeout)?,
            ),
        };
        Ok(Box::new(isolated::RemoteSlave::start(h, instance)?))
    }
}

/// The result: the rows written, and whether the FMU ended the run early (with its reason).
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Rows written.
    pub rows: usize,
    /// The FMU asked to stop at this time, saying why.
    pub terminated: Option<(f64, String)>,
}

/// The CSV as a run makes it: `time,<columns...>` and each row streamed to a staged file
/// (`.NAME.partial` beside the output, [`crate::output::Staged`]), renamed into place when the
/// run ends, also when it ends on a fault or Ctrl-C (then it holds the rows so far and replaces
/// an older file of that name, as a finished run would). Memory does not grow with the rows.
pub struct Table {
    staged: crate::output::Staged,
    out: std::io::BufWriter<std::fs::File>,
    rows: usize,
    /// The time of the last row \[s\].
    last: f64,
    line: String,
}

impl Table {
    /// Start the CSV at `path` with the header `time` and `columns` (quoted as
    /// [`csv_field`] says).
    pub fn create<'a>(
        path: &Path,
        columns: impl IntoIterator<Item = &'a str>,
    ) -> Result<Self, Error> {
        let staged = crate::output::Staged::new(path);
        let f = std::fs::File::create(staged.tmp()).map_err(|e| Error::io(path, e))?;
        let mut t = Self {
            staged,
            out: std::io::BufWriter::with_capacity(1 << 16, f),
            rows: 0,
            last: f64::NAN,
            line: String::from("time"),
        };
        for c in columns {
            t.line.push(',');
            t.line.push_str(&csv_field(c));
        }
        t.line.push('\n');
        t.flush_line()?;
        Ok(t)
    }

    fn flush_line(&mut self) -> Result<(), Error> {
        use std::io::Write as _;
        self.out
            .write_all(self.line.as_bytes())
            .map_err(|e| Error::io(self.staged.path(), e))?;
        self.line.clear();
        Ok(())
    }

    /// One row: the time \[s\] and the values.
    pub fn row<V: std::fmt::Display>(
        &mut self,
        t: f64,
        values: impl IntoIterator<Item = V>,
    ) -> Result<(), Error> {
        let _ = write!(self.line, "{t}");
        for v in values {
            let _ = write!(self.line, ",{v}");
        }
        self.line.push('\n');
        self.flush_line()?;
        self.rows += 1;
        self.last = t;
        Ok(())
    }

    /// Rows written so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// End the table after the run's `result`: the file renamed into place either way; an
    /// error of the run says where its rows so far are.
    pub fn close<T>(mut self, result: Result<T, Error>) -> Result<(T, usize), Error> {
        use std::io::Write as _;
        let path = self.staged.path().to_path_buf();
        let kept = self
            .out
            .flush()
            .map_err(|e| Error::io(&path, e))
            .and_then(|()| self.staged.commit());
        match (result, kept) {
            (Ok(v), Ok(())) => Ok((v, self.rows)),
            (Ok(_), Err(e)) => Err(e),
            (Err(e), Ok(())) if self.rows == 0 => Err(Error::Invalid(format!(
                "{e}; no row was written ({} has the header)",
                path.display()
            ))),
            (Err(e), Ok(())) => Err(Error::Invalid(format!(
                "{e}; the {} rows up to t = {} s are in {}",
                self.rows,
                self.last,
                path.display()
            ))),
            (Err(e), Err(w)) => Err(Error::Invalid(format!(
                "{e}; and its rows could not be kept: {w}"
            ))),
        }
    }
}

/// The fault of a run that Ctrl-C stopped at `t` \[s\], if it did (the CLI's handler sets
/// [`crate::interrupt_flag`]).
fn interrupted(t: f64) -> Result<(), Error> {
    if crate::interrupt_flag().load(std::sync::atomic::Ordering::Relaxed) {
        return Err(Error::Invalid(format!("interrupted (Ctrl-C) at t = {t} s")));
    }
    Ok(())
}

/// A CSV header field as RFC 4180 writes it: quoted (and its quotes doubled) when it holds a
/// comma, a quote or a line break (`y[1,2]`, a name with a newline), as it is otherwise.
pub fn csv_field(name: &str) -> std::borrow::Cow<'_, str> {
    if name.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", name.replace('"', "\"\"")).into()
    } else {
        name.into()
    }
}

/// The most communication steps and CSV rows one `levelsim simulate` takes (the `[limits]`
/// of a run: `physics_steps`, `output_rows`); a stop time and step beyond them are refused
/// before anything runs.
pub const MAX_STEPS: f64 = 2e9;
/// See [`MAX_STEPS`].
pub const MAX_ROWS: f64 = 5e7;

/// The stop time, step and output interval checked against [`MAX_STEPS`] and [`MAX_ROWS`].
pub fn check_bounds(start: f64, stop: f64, step: f64, every: u64) -> Result<(), Error> {
    // a number as written, or with an exponent when it is very large or small
    let num = |x: f64| {
        if x == 0.0 || (1e-4..=1e9).contains(&x.abs()) {
            format!("{x}")
        } else {
            format!("{x:e}")
        }
    };
    let steps = (stop - start) / step;
    if steps.is_nan() || steps > MAX_STEPS {
        return Err(Error::Invalid(format!(
            "from {} s to the stop time {} s in steps of {} s is {steps:.3e} steps: at most {MAX_STEPS:e} (raise the step or lower the stop time)",
            num(start),
            num(stop),
            num(step)
        )));
    }
    let rows = steps / every as f64;
    if rows.is_nan() || rows > MAX_ROWS {
        return Err(Error::Invalid(format!(
            "{steps:.3e} steps with a row every {every} of them is {rows:.3e} CSV rows: at most {MAX_ROWS:e} (give --output-interval)"
        )));
    }
    Ok(())
}

/// Open `file` (an `.fmu`) as the slave of its FMI version.
pub fn open(file: &Path) -> Result<Box<dyn Slave + Send>, Error> {
    open_as(file, "levelsim-simulate")
}

/// [`open`], the instance named `instance` (an SSP's component name).
pub fn open_as(file: &Path, instance: &str) -> Result<Box<dyn Slave + Send>, Error> {
    // the one sniffer of the FMI version (also the run's FMU blocks')
    Ok(match crate::blocks::calls::Standard::of_file(file)? {
        crate::blocks::calls::Standard::Fmi3 => Box::new(fmi3::Fmi3Slave::open(file, instance)?),
        crate::blocks::calls::Standard::Fmi2 => Box::new(slave::Fmi2Slave::open(file, instance)?),
    })
}

/// fmpy's `auto_interval(t)`: a round interval giving 500 to 1000 steps over `t`.
pub fn auto_interval(t: f64) -> f64 {
    let mut h = 10f64.powf(t.log10().round_ties_even() - 3.0);
    let n = t / h;
    if n >= 2500.0 {
        h *= 5.0;
    } else if n >= 2000.0 {
        h *= 4.0;
    } else if n >= 1000.0 {
        h *= 2.0;
    } else if n <= 200.0 {
        h /= 5.0;
    } else if n <= 250.0 {
        h /= 4.0;
    } else if n <= 500.0 {
        h /= 2.0;
    }
    h
}

/// Parse `--start-value NAME=VALUE`s against the slave's variables: (index, value).
fn start_values(s: &dyn Slave, given: &[String]) -> Result<Vec<(usize, Value)>, Error> {
    let mut out = Vec::new();
    for kv in given {
        let (name, text) = kv
            .split_once('=')
            .ok_or_else(|| Error::Invalid(format!("--start-value {kv}: expected NAME=VALUE")))?;
        out.push(start_value(
            s,
            name.trim(),
            text,
            &format!("--start-value {kv}"),
        )?);
    }
    Ok(out)
}

/// The start value `text` for the variable `name` of `s` (`what` says where it was given, for
/// errors): (index, value). Unknown names, constants, calculated variables and values not of
/// the variable's type are refused.
fn start_value(s: &dyn Slave, name: &str, text: &str, what: &str) -> Result<(usize, Value), Error> {
    let i = s
        .vars()
        .iter()
        .position(|v| v.name == name)
        .ok_or_else(|| {
            Error::Invalid(format!(
                "{what}: {} has no variable `{name}`",
                s.identifier()
            ))
        })?;
    let v = &s.vars()[i];
    if v.variability == Variability::Constant {
        return Err(Error::Invalid(format!(
            "{what}: `{name}` is a constant; it cannot be set"
        )));
    }
    if !v.has_start && v.causality != Causality::Input {
        return Err(Error::Invalid(format!(
            "{what}: `{name}` ({:?} {:?}) has no start value: it is calculated by the FMU and cannot be set",
            v.causality, v.variability
        )));
    }
    let value = Value::parse(v.kind, text).ok_or_else(|| {
        Error::Invalid(format!(
            "{what}: `{text}` is not a {} value (the type of `{name}`)",
            v.kind
        ))
    })?;
    if v.kind.is_float() && !value.as_f64().is_finite() {
        return Err(Error::Invalid(format!("{what}: `{name}` must be finite")));
    }
    Ok((i, value))
}

/// Initialise `s` as fmpy does: start values settable when instantiated, then the rest in
/// initialisation mode, then `inputs` (the inputs at the start time).
fn initialise(
    s: &mut dyn Slave,
    start: f64,
    stop: f64,
    starts: Vec<(usize, Value)>,
    inputs: Vec<(usize, Value)>,
) -> Result<(), Error> {
    enter_initialisation(s, start, stop, starts, inputs)?;
    s.exit_initialization()
}

/// [`initialise`] up to Initialization Mode, with its values set (an SSP's components stay
/// there while the master takes values across the connections).
fn enter_initialisation(
    s: &mut dyn Slave,
    start: f64,
    stop: f64,
    starts: Vec<(usize, Value)>,
    inputs: Vec<(usize, Value)>,
) -> Result<(), Error> {
    s.setup(start, stop)?;
    let (early, late): (Vec<_>, Vec<_>) = starts.into_iter().partition(|(i, _)| {
        let v = &s.vars()[*i];
        v.causality == Causality::Input || (v.initial != Some(Initial::Calculated) && v.has_start)
    });
    s.set_many(&early)?;
    s.enter_initialization()?;
    s.set_many(&late)?;
    s.set_many(&inputs)?;
    Ok(())
}

fn positive(name: &str, x: f64) -> Result<f64, Error> {
    if !(x > 0.0 && x.is_finite()) {
        return Err(Error::Invalid(format!(
            "{name} {x} must be a positive finite number of seconds"
        )));
    }
    Ok(x)
}

/// The step checked, and the steps per output row (`--output-interval` / step).
fn output_every(opts: &Options, step: f64) -> Result<(f64, u64), Error> {
    let step = positive("--step", step)?;
    let every = match opts.output_interval {
        None => 1,
        Some(o) => {
            let o = positive("--output-interval", o)?;
            let k = (o / step).round();
            if !(k >= 1.0 && isclose(k * step, o)) {
                return Err(Error::Invalid(format!(
                    "--output-interval {o} must be a multiple of the step {step} s"
                )));
            }
            k as u64
        }
    };
    Ok((step, every))
}

/// Run `slave` as `opts` says, its CSV to `path` ([`Table`]).
pub fn simulate(s: &mut dyn Slave, opts: &Options, path: &Path) -> Result<Outcome, Error> {
    let ex = s.experiment();
    let start = ex.start.unwrap_or(0.0);
    let stop = opts.stop_time.or(ex.stop).unwrap_or(start + 1.0);
    if !(stop > start && stop.is_finite()) {
        return Err(Error::Invalid(format!(
            "--stop-time {stop} must be finite and after the start time {start} s"
        )));
    }
    let (step, every) = output_every(
        opts,
        opts.step
            .or(ex.step)
            .unwrap_or_else(|| auto_interval(stop - start)),
    )?;
    check_bounds(start, stop, step, every)?;
    let input = match &opts.input {
        Some(p) => Input::read(p, s.vars())?,
        None => Input::default(),
    };
    let starts = start_values(s, &opts.start_values)?;
    let outputs: Vec<usize> = (0..s.vars().len())
        .filter(|&i| s.vars()[i].causality == Causality::Output && s.vars()[i].name != "time")
        .collect();
    initialise(s, start, stop, starts, input.values_at(start))?;

    let names: Vec<String> = outputs.iter().map(|&i| s.vars()[i].name.clone()).collect();
    let mut table = Table::create(path, names.iter().map(String::as_str))?;
    let mut values = Vec::new();
    let mut row = |s: &mut dyn Slave, t: f64, table: &mut Table| -> Result<(), Error> {
        s.get(&outputs, &mut values)?;
        table.row(t, &values)
    };
    let result = (|| {
        row(s, start, &mut table)?;
        let variable = s.variable_step();
        let mut time = start;
        let mut n: u64 = 0;
        // the loop of fmpy's simulateCS: communication points start + n * step (shortened to
        // an input event when the FMU can vary its step), the last one at the stop time
        loop {
            if time > stop || isclose(time, stop) {
                break;
            }
            interrupted(time)?;
            let regular = start + (n + 1) as f64 * step;
            let mut next = regular;
            let event = input.next_event(time);
            if variable && next > event && !isclose(next, event) {
                next = event;
            }
            if next > stop && !isclose(next, stop) {
                if variable {
                    next = stop;
                } else {
                    break;
                }
            }
            s.set_many(&input.values_at(time))?;
            match s.do_step(time, next - time)? {
                StepEnd::Done => time = next,
                StepEnd::Terminated(at, why) => {
                    row(s, at, &mut table)?;
                    s.terminate()?;
                    return Ok(Some((at, why)));
                }
            }
            if isclose(time, regular) {
                n += 1;
                if n.is_multiple_of(every) {
                    row(s, time, &mut table)?;
                }
            } else {
                row(s, time, &mut table)?;
            }
        }
        s.terminate()?;
        Ok(None)
    })();
    let (terminated, rows) = table.close(result)?;
    Ok(Outcome { rows, terminated })
}

/// The CLI: run `file` and write the CSV to `output` (default: `<file stem>_out.csv` beside
/// it); returns the summary line.
pub fn run_file(file: &Path, opts: &Options, output: Option<&Path>) -> Result<String, Error> {
    let is = |ext: &str| {
        file.extension()
            .is_some_and(|e| e.eq_ignore_ascii_case(ext))
    };
    let default_output = || {
        let stem = file.file_stem().unwrap_or_default().to_string_lossy();
        file.with_file_name(format!("{stem}_out.csv"))
    };
    let path = output.map(Path::to_path_buf).unwrap_or_else(default_output);
    // where the CSV goes, resolved before any FMU runs (one that changes the working folder
    // does not move it); never a folder, never one of the inputs
    let path = std::path::absolute(&path).map_err(|e| Error::io(&path, e))?;
    if path.is_dir() {
        return Err(Error::Invalid(format!(
            "--output {}: a folder; give the CSV file's path",
            path.display()
        )));
    }
    let same = |p: &Path| match (std::fs::canonicalize(p), std::fs::canonicalize(&path)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    for (what, p) in [
        ("the model", Some(file)),
        ("--input", opts.input.as_deref()),
    ] {
        if let Some(p) = p
            && same(p)
        {
            return Err(Error::Invalid(format!(
                "--output {}: that is {what} ({}); the CSV would overwrite it",
                path.display(),
                p.display()
            )));
        }
    }
    let (out, what) = if is("ssp") {
        system::simulate_ssp(file, opts, &path)?
    } else {
        if opts.exchange.is_some() {
            return Err(Error::Invalid(format!(
                "{}: --exchange applies to an SSP (the order its components exchange values in); one FMU has no exchange",
                file.display()
            )));
        }
        let mut opener = Opener::new(opts)?;
        let mut s = opener.open(file, "levelsim-simulate")?;
        let out = simulate(s.as_mut(), opts, &path)?;
        (out, s.identifier().to_string())
    };
    let mut line = format!("{what}: {} rows; wrote {}", out.rows, path.display());
    if let Some((t, why)) = &out.terminated {
        // a component's non-finite output stopped it: a fault, the rows so far kept
        if why.starts_with("non_finite_output") {
            return Err(Error::Invalid(format!(
                "{line}; the run stopped at {t} s: {why}"
            )));
        }
        let _ = write!(line, " (the run ended at {t} s: {why})");
    }
    Ok(line)
}
