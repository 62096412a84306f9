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
        if self
            .fault
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .is_some()
        {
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
        (0..sim.scenario.robots().len())
            .map(|i| {
                let d = PyDict::new(py);
                for (k, v) in sim.leveler_outputs_named(i).unwrap_or_default() {
                    d.set_item(k, v)?;
                }
                Ok(d)
            })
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

/// What a world's thread is asked to do.
enum WorldCmd {
    /// Build a new simulation of this scenario (an episode's start).
    Reset(Box<Scenario>),
    /// Set every piston's force [N] (and start-up done), step once.
    Step(Vec<f64>),
    /// The episode's metrics so far, as JSON.
    Metrics,
}

/// A world's answer: its observation after the command, or its metrics.
enum WorldReply {
    Obs(WorldObs),
    Metrics(String),
    Failed(String),
}

/// One world's observation: `[roll, pitch, lengths.., velocities..]`, the tilt from the
/// set-point [deg], the fault that ended it (if any), whether the run is over, its time [s].
struct WorldObs {
    obs: Vec<f64>,
    tilt_deg: f64,
    fault: Option<String>,
    done: bool,
    time: f64,
}

/// One world on its thread: its simulation (built by the first `Reset`) and its metrics.
struct World {
    sim: Option<levelsim::sim::Simulation>,
    acc: Option<levelsim::run::MetricsAccumulator>,
    fault: Option<String>,
    wall: Instant,
}

impl World {
    fn new() -> Self {
        Self {
            sim: None,
            acc: None,
            fault: None,
            wall: Instant::now(),
        }
    }

    fn observe(&mut self) -> Result<WorldObs, String> {
        let sim = self.sim.as_mut().ok_or("reset the world first")?;
        let n = sim.scenario.robots().len();
        let mut obs = vec![0.0; 2 + 2 * n];
        let mut tilt = 0.0;
        for i in 0..n {
            let x = sim
                .leveler_inputs(i)
                .map_err(|e| e.to_string())?
                .unwrap_or_default();
            let get = |k: &str| x.iter().find(|(n, _)| n == k).map_or(0.0, |p| p.1);
            if i == 0 {
                obs[0] = get("payload_roll");
                obs[1] = get("payload_pitch");
                tilt = (get("payload_roll") - get("target_roll"))
                    .hypot(get("payload_pitch") - get("target_pitch"))
                    .to_degrees();
            }
            obs[2 + i] = get("piston_length");
            obs[2 + n + i] = get("piston_velocity");
        }
        let done = self.fault.is_some()
            || sim.time() >= sim.scenario.duration - 1e-9
            || sim.motion_outputs().done;
        Ok(WorldObs {
            obs,
            tilt_deg: tilt,
            fault: self.fault.clone(),
            done,
            time: sim.time(),
        })
    }

    fn serve(&mut self, cmd: WorldCmd) -> WorldReply {
        let r = match cmd {
            WorldCmd::Reset(sc) => levelsim::sim::Simulation::new(
                *sc,
                &levelsim::sim::Options {
                    external_controller: true,
                    ..Default::default()
                },
            )
            .map_err(|e| e.to_string())
            .and_then(|sim| {
                self.acc = Some(levelsim::run::accumulator(&sim));
                self.sim = Some(sim);
                self.fault = None;
                self.wall = Instant::now();
                self.observe()
            }),
            WorldCmd::Step(forces) => self.step(&forces),
            WorldCmd::Metrics => {
                return match (&self.sim, &self.acc) {
                    (Some(sim), Some(acc)) => {
                        let m = levelsim::run::metrics_of(acc, sim, self.wall, self.fault.clone());
                        match serde_json::to_string(&m) {
                            Ok(j) => WorldReply::Metrics(j),
                            Err(e) => WorldReply::Failed(e.to_string()),
                        }
                    }
                    _ => WorldReply::Failed("reset the world first".into()),
                };
            }
        };
        match r {
            Ok(o) => WorldReply::Obs(o),
            Err(e) => WorldReply::Failed(e),
        }
    }

    fn step(&mut self, forces: &[f64]) -> Result<WorldObs, String> {
        let sim = self.sim.as_mut().ok_or("reset the world first")?;
        if self.fault.is_some() || sim.time() >= sim.scenario.duration - 1e-9 {
            return Err("the episode is over: reset the world".into());
        }
        for (i, f) in forces.iter().enumerate() {
            sim.set_leveler_outputs(i, *f, None, false, true)
                .map_err(|e| e.to_string())?;
        }
        let r = sim.step();
        if let Some(acc) = &mut self.acc {
            acc.push(&sim.row(), sim.startup_done);
        }
        match r {
            Ok(None) => {}
            Ok(Some(f)) => self.fault = Some(f),
            Err(e) => self.fault = Some(e.to_string()),
        }
        self.observe()
    }
}

/// Many simulations of one scenario, each on a thread of its own, stepped together with the
/// GIL released (see `levelsim.gym.LevelingVectorEnv`).
#[pyclass(module = "levelsim._levelsim")]
struct Worlds {
    /// World 0, served by the calling thread itself (while the others run on theirs).
    first: Mutex<World>,
    /// Worlds 1.. : where their threads take commands and leave answers.
    slots: Vec<std::sync::Arc<Slot>>,
    /// One caller at a time.
    calls: Mutex<()>,
    threads: Vec<std::thread::JoinHandle<()>>,
}

/// A world's thread's mailbox. A step of a world takes tens of microseconds, about what a
/// thread's wake-up costs on a virtual machine: both sides spin for a while (yielding now and
/// then) before they sleep, so that stepping N worlds on N cores costs about one world's time.
struct Slot {
    cmd: Mutex<Option<WorldCmd>>,
    reply: Mutex<Option<WorldReply>>,
    /// A command waits (the thread's side), an answer waits (the caller's).
    has_cmd: std::sync::atomic::AtomicBool,
    has_reply: std::sync::atomic::AtomicBool,
    /// The thread sleeps on `wake` after spinning `SPIN` without a command.
    wake: Condvar,
    /// The caller sleeps on `answered` after spinning `SPIN` without an answer.
    answered: Condvar,
    /// Closed: the thread ends.
    closed: std::sync::atomic::AtomicBool,
}

/// How long a side spins before it sleeps.
const SPIN: Duration = Duration::from_millis(2);

impl Slot {
    fn new() -> Self {
        Self {
            cmd: Mutex::new(None),
            reply: Mutex::new(None),
            has_cmd: AtomicBool::new(false),
            has_reply: AtomicBool::new(false),
            wake: Condvar::new(),
            answered: Condvar::new(),
            closed: AtomicBool::new(false),
        }
    }

    /// The caller: hand over a command.
    fn send(&self, c: WorldCmd) {
        *self.cmd.lock().unwrap_or_else(|p| p.into_inner()) = Some(c);
        self.has_cmd.store(true, Ordering::Release);
        self.wake.notify_one();
    }

    /// The caller: wait for the answer (spinning for `SPIN`, yielding now and then, then
    /// sleeping until it is left).
    fn recv(&self) -> WorldReply {
        let t0 = Instant::now();
        let mut k = 0u32;
        while !self.has_reply.load(Ordering::Acquire) && t0.elapsed() < SPIN {
            k += 1;
            if k.is_multiple_of(64) {
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
        }
        let g = self.reply.lock().unwrap_or_else(|p| p.into_inner());
        let mut g = self
            .answered
            .wait_while(g, |r| r.is_none())
            .unwrap_or_else(|p| p.into_inner());
        self.has_reply.store(false, Ordering::Relaxed);
        g.take()
            .unwrap_or_else(|| WorldReply::Failed("no answer".into()))
    }

    /// The thread: the next command, `None` once closed.
    fn next(&self) -> Option<WorldCmd> {
        let t0 = Instant::now();
        let mut k = 0u32;
        loop {
            if self.has_cmd.swap(false, Ordering::Acquire) {
                return self.cmd.lock().unwrap_or_else(|p| p.into_inner()).take();
            }
            if self.closed.load(Ordering::Acquire) {
                return None;
            }
            k += 1;
            if t0.elapsed() < SPIN {
                if k.is_multiple_of(64) {
                    std::thread::yield_now();
                } else {
                    std::hint::spin_loop();
                }
                continue;
            }
            // sleep until a command (or the close) is handed over
            let g = self.cmd.lock().unwrap_or_else(|p| p.into_inner());
            let _g = self
                .wake
                .wait_while(g, |c| c.is_none() && !self.closed.load(Ordering::Acquire))
                .unwrap_or_else(|p| p.into_inner());
        }
    }

    /// The thread: leave the answer (under the lock the caller's sleep checks).
    fn answer(&self, r: WorldReply) {
        let mut g = self.reply.lock().unwrap_or_else(|p| p.into_inner());
        *g = Some(r);
        self.has_reply.store(true, Ordering::Release);
        drop(g);
        self.answered.notify_one();
    }
}

/// One world's observation as Python values: `(obs, tilt_deg, fault, done, time)`.
type ObsTuple = (Vec<f64>, f64, Option<String>, bool, f64);

impl Worlds {
    /// Send `cmds` (world index, command) and wait for each answer, GIL released.
    fn ask(&self, py: Python<'_>, cmds: Vec<(usize, WorldCmd)>) -> PyResult<Vec<WorldReply>> {
        let n = self.slots.len() + 1;
        for (i, _) in &cmds {
            if *i >= n {
                return Err(PyValueError::new_err(format!(
                    "world {i}: there are {n} worlds (0 to {})",
                    n - 1
                )));
            }
        }
        let mut seen = vec![false; n];
        for (i, _) in &cmds {
            if std::mem::replace(&mut seen[*i], true) {
                return Err(PyValueError::new_err(format!(
                    "world {i} named twice in one call"
                )));
            }
        }
        Ok(py.detach(|| {
            let _one = self.calls.lock().unwrap_or_else(|p| p.into_inner());
            let order: Vec<usize> = cmds.iter().map(|c| c.0).collect();
            let mut own = None;
            for (i, c) in cmds {
                if i == 0 {
                    own = Some(c);
                } else {
                    self.slots[i - 1].send(c);
                }
            }
            // world 0 here, meanwhile the others on their threads
            // (a panic is an answer, as on the worlds' threads: the others' answers are still
            // collected below, so no call is left one answer behind)
            let mut own = own.map(|c| {
                let mut w = self.first.lock().unwrap_or_else(|p| p.into_inner());
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| w.serve(c)))
                    .unwrap_or_else(|_| WorldReply::Failed("world 0: it panicked".into()))
            });
            order
                .into_iter()
                .map(|i| match i {
                    0 => own
                        .take()
                        .unwrap_or_else(|| WorldReply::Failed("world 0: no answer".into())),
                    i => self.slots[i - 1].recv(),
                })
                .collect()
        }))
    }

    fn obs(replies: Vec<WorldReply>) -> PyResult<Vec<ObsTuple>> {
        replies
            .into_iter()
            .map(|r| match r {
                WorldReply::Obs(o) => Ok((o.obs, o.tilt_deg, o.fault, o.done, o.time)),
                WorldReply::Failed(e) => Err(PyValueError::new_err(e)),
                WorldReply::Metrics(_) => Err(PyRuntimeError::new_err("unexpected metrics")),
            })
            .collect()
    }
}

#[pymethods]
impl Worlds {
    /// `count` worlds, none built yet (`reset` builds them).
    #[new]
    fn new(count: usize) -> PyResult<Self> {
        if !(1..=1024).contains(&count) {
            return Err(PyValueError::new_err(format!(
                "count = {count}: 1 to 1024 worlds"
            )));
        }
        let (mut slots, mut threads) = (Vec::new(), Vec::new());
        for k in 1..count {
            let slot = std::sync::Arc::new(Slot::new());
            let mine = std::sync::Arc::clone(&slot);
            let t = std::thread::Builder::new()
                .name(format!("world-{k}"))
                .spawn(move || {
                    let mut w = World::new();
                    while let Some(cmd) = mine.next() {
                        // a panic is an answer too (the caller waits for one)
                        let r =
                            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| w.serve(cmd)))
                                .unwrap_or_else(|_| {
                                    WorldReply::Failed(format!("world {k}: it panicked"))
                                });
                        mine.answer(r);
                    }
                })
                .map_err(|e| {
                    PyRuntimeError::new_err(format!("cannot start a world's thread: {e}"))
                })?;
            slots.push(slot);
            threads.push(t);
        }
        Ok(Self {
            first: Mutex::new(World::new()),
            slots,
            calls: Mutex::new(()),
            threads,
        })
    }

    /// Number of worlds.
    fn __len__(&self) -> usize {
        self.slots.len() + 1
    }

    /// Start a new episode in each world of `worlds` (indices), from `scenario` with
    /// `overrides` and that world's `seed`: their observations.
    fn reset(
        &self,
        py: Python<'_>,
        worlds: Vec<usize>,
        scenario: &str,
        overrides: Vec<(String, Bound<'_, PyAny>)>,
        seeds: Vec<Option<u64>>,
    ) -> PyResult<Vec<ObsTuple>> {
        if seeds.len() != worlds.len() {
            return Err(PyValueError::new_err(format!(
                "{} worlds but {} seeds",
                worlds.len(),
                seeds.len()
            )));
        }
        let mut cmds = Vec::new();
        for (&i, seed) in worlds.iter().zip(seeds) {
            let mut case = case_of(&overrides)?;
            if let Some(s) = seed {
                case.push(("seed".to_string(), s.to_string()));
            }
            let sc = Scenario::load_with(scenario, &case).map_err(py_err)?;
            cmds.push((i, WorldCmd::Reset(Box::new(sc))));
        }
        Self::obs(self.ask(py, cmds)?)
    }

    /// Step the worlds once with their pistons' forces [N] (`forces[k]`: robot 1 first), every
    /// world in order or those of `worlds` (indices): their observations, in that order.
    #[pyo3(signature = (forces, worlds=None))]
    fn step(
        &self,
        py: Python<'_>,
        forces: Vec<Vec<f64>>,
        worlds: Option<Vec<usize>>,
    ) -> PyResult<Vec<ObsTuple>> {
        let worlds = worlds.unwrap_or_else(|| (0..=self.slots.len()).collect());
        if forces.len() != worlds.len() {
            return Err(PyValueError::new_err(format!(
                "{} force lists for {} worlds",
                forces.len(),
                worlds.len()
            )));
        }
        let cmds = worlds
            .into_iter()
            .zip(forces)
            .map(|(i, f)| (i, WorldCmd::Step(f)))
            .collect();
        Self::obs(self.ask(py, cmds)?)
    }

    /// World `i`'s episode metrics so far (metrics.json's keys), as JSON.
    fn metrics_json(&self, py: Python<'_>, i: usize) -> PyResult<String> {
        match self.ask(py, vec![(i, WorldCmd::Metrics)])?.pop() {
            Some(WorldReply::Metrics(j)) => Ok(j),
            Some(WorldReply::Failed(e)) => Err(PyValueError::new_err(e)),
            _ => Err(PyRuntimeError::new_err("unexpected answer")),
        }
    }
}

impl Drop for Worlds {
    fn drop(&mut self) {
        for s in &self.slots {
            s.closed.store(true, Ordering::Release);
            // under the lock its sleep checks, so the close cannot slip between check and wait
            let _g = s.cmd.lock().unwrap_or_else(|p| p.into_inner());
            s.wake.notify_one();
        }
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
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
    m.add_class::<Worlds>()?;
    m.add("FaultError", m.py().get_type::<FaultError>())?;
    m.add("METRIC_COLUMNS", levelsim::sweep::METRIC_COLUMNS.to_vec())?;
    Ok(())
}
