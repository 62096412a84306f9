//! `levelsim._levelsim`: the Python binding, a thin layer over the `levelsim` crate. The Python
//! package (`python/levelsim/__init__.py`) builds the public API on it: `Run`, numpy columns,
//! pandas, sweeps on Dask.
//!
//! Every call that steps a simulation releases the GIL; long ones run on a helper thread while
//! the calling thread checks for Python signals every 50 ms, so Ctrl-C (KeyboardInterrupt)
//! stops a run within one step and is raised once it has stopped.
//!
//! No unsafe code: the FFI edge here is PyO3's.
#![forbid(unsafe_code)]

use levelsim::Error;
use levelsim::scenario::Scenario;
use levelsim::sweep::{Case, Outcome};
use pyo3::create_exception;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

create_exception!(
    _levelsim,
    FaultError,
    PyRuntimeError,
    "A run stopped by a fault (the plant's, a stall, a block that failed): the fault's text."
);

/// A levelsim error as the Python exception a user expects: scenario and value errors are
/// `ValueError` (the CLI's message, with line and column where the file has them), a missing
/// file `FileNotFoundError`, other IO `OSError`, the rest `RuntimeError`.
fn py_err(e: Error) -> PyErr {
    match &e {
        Error::Scenario { .. } | Error::Invalid(_) => PyValueError::new_err(e.to_string()),
        Error::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(e.to_string())
        }
        Error::Io { .. } => PyOSError::new_err(e.to_string()),
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}

/// A Python value as a TOML value (bool, int, float, str, and lists and dicts of them: a dict
/// replaces a whole table, `{"kind": "slope", "grade_deg": 5.0}` for `terrain`).
fn toml_value(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    toml_value_at(v, 0)
}

/// [`toml_value`] of a value `depth` lists or dicts deep (bounded: a list nested thousands deep
/// would overflow the stack here and in TOML's own code).
fn toml_value_at(v: &Bound<'_, PyAny>, depth: usize) -> PyResult<toml::Value> {
    let max = levelsim::scenario::file::MAX_VALUE_DEPTH;
    if depth > max {
        return Err(PyValueError::new_err(format!(
            "override value nested more than {max} lists or dicts deep"
        )));
    }
    // bool before int: a Python bool is an int
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.extract()?;
        return Ok(toml::Value::Array(
            items
                .iter()
                .map(|x| toml_value_at(x, depth + 1))
                .collect::<PyResult<_>>()?,
        ));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!("override table key {k} is not a str"))
            })?;
            t.insert(key, toml_value_at(&x, depth + 1)?);
        }
        return Ok(toml::Value::Table(t));
    }
    // numpy scalars and other numbers
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    Err(PyTypeError::new_err(format!(
        "override value {} ({}) is not a bool, int, float, str or list or dict of them",
        v.repr()?,
        v.get_type().name()?
    )))
}

/// Overrides `[(dotted key, value)]` as the CLI's `--set KEY=VALUE` pairs.
fn case_of(pairs: &[(String, Bound<'_, PyAny>)]) -> PyResult<Case> {
    pairs
        .iter()
        .map(|(k, v)| Ok((k.clone(), levelsim::sweep::text(&toml_value(v)?))))
        .collect()
}

/// Run `work` on a helper thread with the GIL released; meanwhile this thread checks for Python
/// signals every 50 ms. A signal's exception (KeyboardInterrupt) sets the flag `work` is given,
/// and is raised once `work` has returned.
fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> T + Send,
) -> PyResult<T> {
    let stop = AtomicBool::new(false);
    let done = (Mutex::new(false), Condvar::new());
    let mut raised: Option<PyErr> = None;
    let out = std::thread::scope(|s| {
        let worker = s.spawn(|| {
            // tells the waiting thread when `work` ends, returning or panicking
            let _signal = Done(&done);
            work(&stop)
        });
        loop {
            let finished = py.detach(|| {
                let (m, c) = &done;
                let g = m.lock().unwrap_or_else(|p| p.into_inner());
                let (g, _) = c
                    .wait_timeout_while(g, Duration::from_millis(50), |d| !*d)
                    .unwrap_or_else(|p| p.into_inner());
                *g
            });
            if finished {
                break;
            }
            if raised.is_none()
                && let Err(e) = py.check_signals()
            {
                stop.store(true, Ordering::Relaxed);
                raised = Some(e);
            }
        }
        worker.join()
    });
    if let Some(e) = raised {
        return Err(e);
    }
    out.map_err(|_| PyRuntimeError::new_err("levelsim: the run panicked (a bug; please report it)"))
}

/// Sets the flag and wakes the waiter when dropped.
struct Done<'a>(&'a (Mutex<bool>, Condvar));

impl Drop for Done<'_> {
    fn drop(&mut self) {
        let (m, c) = self.0;
        *m.lock().unwrap_or_else(|p| p.into_inner()) = true;
        c.notify_all();
    }
}

/// The built-in scenario names.
#[pyfunction]
fn scenarios() -> Vec<String> {
    Scenario::builtin_names()
}

/// Look for the models' libraries in `dir` first (the package folder); once per process.
#[pyfunction]
fn set_library_dir(dir: PathBuf) -> bool {
    levelsim::export::set_library_dir(dir)
}

/// What `run` returns: metrics JSON, run.csv's column names, the values, a warning.
type RunResult = (String, Vec<String>, Py<PyBytes>, Option<String>);

/// An outcome as `(kind, text)`: `("ran", metrics JSON)` or `("failed", message)`.
type OutcomePair = (String, String);

/// Load a scenario with overrides (and `fidelity`, as `--fidelity` does).
fn load(
    scenario: &str,
    overrides: &[(String, Bound<'_, PyAny>)],
    fidelity: Option<&str>,
) -> PyResult<Scenario> {
    let mut case = case_of(overrides)?;
    if let Some(f) = fidelity {
        case.push(Scenario::fidelity_override(f));
    }
    Scenario::load_with(scenario, &case).map_err(py_err)
}

/// Run a scenario in memory: `(metrics JSON, run.csv column names, the values as native f64
/// bytes, row-major, warning or None)`.
#[pyfunction]
#[pyo3(signature = (scenario, overrides, fidelity=None, output_interval=None))]
fn run(
    py: Python<'_>,
    scenario: &str,
    overrides: Vec<(String, Bound<'_, PyAny>)>,
    fidelity: Option<&str>,
    output_interval: Option<f64>,
) -> PyResult<RunResult> {
    let sc = load(scenario, &overrides, fidelity)?;
    let warning = sc.envelope_warning().map(|w| format!("{}: {w}", sc.name));
    let (metrics, table) = interruptible(py, |stop| {
        levelsim::run::run_to_table(
            sc,
            &levelsim::sim::Options::default(),
            output_interval,
            stop,
        )
    })?
    .map_err(py_err)?;
    let json =
        serde_json::to_string(&metrics).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let bytes = PyBytes::new_with(py, table.values.len() * 8, |buf| {
        for (b, v) in buf.chunks_exact_mut(8).zip(&table.values) {
            b.copy_from_slice(&v.to_ne_bytes());
        }
        Ok(())
    })?;
    Ok((json, table.columns, bytes.unbind(), warning))
}

/// An outcome as `("ran", metrics JSON)` or `("failed", message)`.
fn outcome(o: Outcome) -> PyResult<OutcomePair> {
    Ok(match o {
        Outcome::Ran(m) => (
            "ran".into(),
            serde_json::to_string(&*m).map_err(|e| PyRuntimeError::new_err(e.to_string()))?,
        ),
        Outcome::Failed(e) => ("failed".into(), e),
    })
}

/// One sweep run in this process: `("ran", metrics JSON)` or `("failed", message)`.
#[pyfunction]
fn run_case(
    py: Python<'_>,
    base: &str,
    case: Vec<(String, Bound<'_, PyAny>)>,
) -> PyResult<OutcomePair> {
    let case = case_of(&case)?;
    let o = interruptible(py, |stop| levelsim::sweep::run_one(base, &case, stop))?;
    outcome(o)
}

/// Many runs on `jobs` worker processes (`program args.. BASE`, the sweep worker protocol):
/// per case `None` (not run: interrupted, or its worker died) or an outcome as in `run_case`;
/// and the error that ended a worker, if one did.
#[pyfunction]
fn run_cases(
    py: Python<'_>,
    base: &str,
    cases: Vec<Vec<(String, Bound<'_, PyAny>)>>,
    jobs: usize,
    program: PathBuf,
    args: Vec<String>,
) -> PyResult<(Vec<Option<OutcomePair>>, Option<String>)> {
    let cases: Vec<Case> = cases.iter().map(|c| case_of(c)).collect::<PyResult<_>>()?;
    let runner = levelsim::sweep::Runner::Processes { program, args };
    let (results, failure) = interruptible(py, |stop| {
        levelsim::sweep::run_cases(base, &cases, &runner, jobs, stop, &|_| {})
    })?;
    let results = results
        .into_iter()
        .map(|r| r.map(outcome).transpose())
        .collect::<PyResult<_>>()?;
    Ok((results, failure.map(|e| e.to_string())))
}

/// The worker side of `run_cases` (`python -m levelsim._worker BASE`): cases on stdin, answers
/// on stdout, until stdin closes.
#[pyfunction]
fn sweep_worker(py: Python<'_>, base: &str) -> PyResult<()> {
    py.detach(|| levelsim::sweep::worker(base)).map_err(py_err)
}

/// A co-simulation stepped from Python (see `levelsim.Simulation`).
#[pyclass(module = "levelsim._levelsim")]
struct Simulation {
    sim: Mutex<levelsim::sim::Simulation>,
    fault: Mutex<Option<String>>,
    /// The metrics of the steps so far (locked after `sim`, never before).
    acc: Mutex<levelsim::run::MetricsAccumulator>,
    wall: Instant,
}

impl Simulation {
    fn lock(&self) -> std::sync::MutexGuard<'_, levelsim::sim::Simulation> {
        self.sim.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Raise the fault that stopped the run, if one did.
    fn check(&self) -> PyResult<()> {
        match &*self.fault.lock().unwrap_or_else(|p| p.into_inner()) {
            Some(f) => Err(FaultError::new_err(f.clone())),
            None => Ok(()),
        }
    }

    /// Keep and raise `f`.
    fn stopped(&self, f: String) -> PyErr {
        *self.fault.lock().unwrap_or_else(|p| p.into_inner()) = Some(f.clone());
        FaultError::new_err(f)
    }
}

/// `{port name: value}` of a block's outputs.
fn outputs<'py>(py: Python<'py>, b: &dyn levelsim::blocks::Block) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let p = b.ports();
    for (n, v) in p.output_names.iter().zip(&p.outputs) {
        d.set_item(n, *v)?;
    }
    Ok(d)
}

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (scenario, overrides, fidelity=None, external=false))]
    fn new(
        py: Python<'_>,
        scenario: &str,
        overrides: Vec<(String, Bound<'_, PyAny>)>,
        fidelity: Option<&str>,
        external: bool,
    ) -> PyResult<Self> {
        let sc = load(scenario, &overrides, fidelity)?;
        let opts = levelsim::sim::Options {
            external_controller: external,
            ..Default::default()
        };
        let sim = py
            .detach(|| levelsim::sim::Simulation::new(sc, &opts))
            .map_err(py_err)?;
        let acc = levelsim::run::accumulator(&sim);
        Ok(Self {
            sim: Mutex::new(sim),
            fault: Mutex::new(None),
            acc: Mutex::new(acc),
            wall: Instant::now(),
        })
    }

    /// One communication step (the scenario's `step`); refused once the scenario's duration
    /// is reached.
    fn step(&self, py: Python<'_>) -> PyResult<()> {
        self.check()?;
        let r = py.detach(|| {
            let mut sim = self.lock();
            if sim.time() >= sim.scenario.duration - 1e-9 {
                return Err(format!(
                    "the run is done: the scenario's duration {} s is reached",
                    sim.scenario.duration
                ));
            }
            let r = sim.step();
            let mut acc = self.acc.lock().unwrap_or_else(|p| p.into_inner());
            acc.push(&sim.row(), sim.startup_done);
            Ok(r)
        });
        match r {
            Err(done) => Err(PyRuntimeError::new_err(done)),
            Ok(Ok(None)) => Ok(()),
            Ok(Ok(Some(f))) => Err(self.stopped(f)),
            Ok(Err(e)) => Err(self.stopped(e.to_string())),
        }
    }

    /// True once the run is over: the scenario's duration reached, the route completed, or a
    /// fault.
    #[getter]
    fn done(&self) -> bool {
        if self.fault.lock().unwrap_or_else(|p| p.into_inner()).is_some() {
            return true;
        }
        let sim = self.lock();
        sim.time() >= sim.scenario.duration - 1e-9 || sim.motion_outputs().done
    }

    /// Every robot's PayloadLeveler parameters as levelsim gives its own leveler (by name;
    /// `mode` as 0.0 or 1.0).
    fn controller_parameters<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let sim = self.lock();
        (0..sim.scenario.robots().len())
            .map(|i| {
                let (params, mode) = levelsim::blocks::params::leveler_parameters(&sim.scenario, i);
                let d = PyDict::new(py);
                for (n, v) in params {
                    d.set_item(n, v)?;
                }
                d.set_item("mode", f64::from(mode))?;
                Ok(d)
            })
            .collect()
    }

    /// Warnings made when the blocks were built (a feature the controller cannot take).
    fn build_warnings(&self) -> Vec<String> {
        self.lock().warnings().to_vec()
    }

    /// The metrics of the steps so far (metrics.json's keys), as JSON.
    fn metrics_json(&self) -> PyResult<String> {
        let sim = self.lock();
        let acc = self.acc.lock().unwrap_or_else(|p| p.into_inner());
        let fault = self.fault.lock().unwrap_or_else(|p| p.into_inner()).clone();
        let m = levelsim::run::metrics_of(&acc, &sim, self.wall, fault);
        serde_json::to_string(&m).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// Every robot's leveler inputs as the next step gives them, by port name.
    fn controller_inputs<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let mut sim = self.lock();
        (0..sim.scenario.robots().len())
            .map(|i| {
                let d = PyDict::new(py);
                for (n, v) in sim.leveler_inputs(i).map_err(py_err)?.unwrap_or_default() {
                    d.set_item(n, v)?;
                }
                Ok(d)
            })
            .collect()
    }

    /// Set robot `i`'s (0-based) leveler outputs for the next step (an external controller).
    #[pyo3(signature = (i, force, target=None, saturated=false, active=false))]
    fn set_leveler_outputs(
        &self,
        i: usize,
        force: f64,
        target: Option<f64>,
        saturated: bool,
        active: bool,
    ) -> PyResult<()> {
        self.lock()
            .set_leveler_outputs(i, force, target, saturated, active)
            .map_err(py_err)
    }

    /// Step until `t` [s]; Python signals are checked every 50 ms.
    fn run_until(&self, py: Python<'_>, t: f64) -> PyResult<()> {
        if !t.is_finite() {
            return Err(PyValueError::new_err(format!(
                "run_until: t = {t} s is not a finite time"
            )));
        }
        let end = self.lock().scenario.duration;
        if t > end + 1e-9 {
            return Err(PyValueError::new_err(format!(
                "run_until: t = {t} s is past the scenario's duration {end} s (override `duration` to run longer)"
            )));
        }
        self.check()?;
        loop {
            let r = py.detach(|| {
                let mut sim = self.lock();
                let t0 = Instant::now();
                let mut acc = self.acc.lock().unwrap_or_else(|p| p.into_inner());
                while sim.time() < t - 1e-9 {
                    let r = sim.step();
                    acc.push(&sim.row(), sim.startup_done);
                    match r {
                        Ok(None) => {}
                        Ok(Some(f)) => return Err(f),
                        Err(e) => return Err(e.to_string()),
                    }
                    if t0.elapsed() > Duration::from_millis(50) {
                        return Ok(false);
                    }
                }
                Ok(true)
            });
            match r {
                Ok(true) => return Ok(()),
                Ok(false) => py.check_signals()?,
                Err(f) => return Err(self.stopped(f)),
            }
        }
    }

    /// Simulated time [s].
    #[getter]
    fn time(&self) -> f64 {
        self.lock().time()
    }

    /// Communication steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.lock().steps()
    }

    /// The scenario's communication step [s].
    #[getter]
    fn step_size(&self) -> f64 {
        self.lock().scenario.step
    }

    /// The fault that stopped the run, or None.
    #[getter]
    fn fault(&self) -> Option<String> {
        self.fault.lock().unwrap_or_else(|p| p.into_inner()).clone()
    }

    /// The plant's outputs now, by FMU variable name.
    fn plant_outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        outputs(py, self.lock().plant_block())
    }

    /// Each robot's leveler outputs (robot 1 first), by FMU variable name.
    fn controller_outputs<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let sim = self.lock();
        sim.leveler_blocks()
            .into_iter()
            .map(|b| outputs(py, b))
            .collect()
    }

    /// The run.csv row of now, by column.
    fn row<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let sim = self.lock();
        let cols = levelsim::output::csv::columns(sim.scenario.robots().len());
        let mut v = Vec::new();
        levelsim::output::csv::row_values(&sim.row(), &mut v);
        let d = PyDict::new(py);
        for (c, x) in cols.iter().zip(v) {
            d.set_item(c, x)?;
        }
        Ok(d)
    }

    /// Set every leveler's desired payload roll and pitch [rad], from the next step on.
    fn set_target(&self, roll: f64, pitch: f64) -> PyResult<()> {
        self.lock().set_target(roll, pitch).map_err(py_err)
    }
}

#[pymodule]
fn _levelsim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(set_library_dir, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(run_case, m)?)?;
    m.add_function(wrap_pyfunction!(run_cases, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_worker, m)?)?;
    m.add_class::<Simulation>()?;
    m.add("FaultError", m.py().get_type::<FaultError>())?;
    m.add("METRIC_COLUMNS", levelsim::sweep::METRIC_COLUMNS.to_vec())?;
    Ok(())
}
