//! `levelsim sweep SWEEP.toml`: many runs of one base scenario, in parallel on worker
//! threads, one row of `sweep.csv` per run.
//!
//! ```toml
//! scenario = "tilt-5-0"              # the base: a built-in or a file (relative to this file)
//! [set]                              # overrides for every run (dotted scenario keys)
//! duration = 5.0
//! [axes]                             # the cartesian product of these lists (keys sorted)
//! "controller.gain" = [0.2, 0.3, 0.4]
//! seed = [1, 2]
//! [[cases]]                          # and/or explicit runs, each a table of overrides
//! "controller.kp" = 2000.0
//! ```
//!
//! Every run builds its own world, in a worker process of its own (`levelsim sweep-worker`:
//! ODE's constraint reordering draws from one process-wide seed, so worlds in one process step
//! one at a time), so the runs are parallel and the rows the same, byte for byte, whatever the
//! number of jobs. `sweep.csv` leaves out the
//! wall-clock metrics for that reason (they are in `timing.csv`). A run that fails is a row with
//! its error; Ctrl-C stops taking new runs and keeps the finished rows.

use crate::Error;
use crate::run::{Metrics, metrics_until};
use crate::scenario::Scenario;
use crate::sim::Options;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// A sweep file.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// The base scenario.
    pub scenario: String,
    /// Overrides for every run.
    #[serde(default)]
    pub set: toml::Table,
    /// Cartesian product of these value lists.
    #[serde(default)]
    pub axes: toml::Table,
    /// Explicit runs.
    #[serde(default)]
    pub cases: Vec<toml::Table>,
}

/// One run: its overrides, as (dotted key, TOML value text).
pub type Case = Vec<(String, String)>;

/// Largest number of runs one sweep file may make.
pub const MAX_RUNS: usize = 100_000;

/// A TOML value as `--set` text (strings bare, everything else as TOML writes it).
pub fn text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Flatten a table of overrides (`"a.b" = 1` or `[a] b = 1`) into dotted pairs.
fn flatten(prefix: &str, t: &toml::Table, out: &mut Vec<(String, String)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(inner) => flatten(&key, inner, out),
            v => out.push((key, text(v))),
        }
    }
}

impl SweepFile {
    /// Read a sweep file.
    pub fn load(path: &Path) -> Result<Self, Error> {
        let t = crate::scenario::read_file(path, "a sweep file")?;
        toml::from_str(&t).map_err(|e| Error::Scenario {
            source_name: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// The axes' names, sorted (TOML tables are read sorted), then the keys of the explicit
    /// cases (the sweep.csv columns after `run`).
    pub fn axis_names(&self) -> Vec<String> {
        let mut keys: Vec<String> = self.axes.keys().cloned().collect();
        for c in &self.cases {
            let mut pairs = Vec::new();
            flatten("", c, &mut pairs);
            for (k, _) in pairs {
                if !keys.contains(&k) {
                    keys.push(k);
                }
            }
        }
        keys
    }

    /// Every run's overrides: the fixed `set`, then one point of the product of `axes`
    /// (keys sorted, the last varies fastest), then the explicit `cases`.
    pub fn cases(&self) -> Result<Vec<Case>, Error> {
        let mut fixed = Vec::new();
        flatten("", &self.set, &mut fixed);
        let mut axes: Vec<(String, Vec<String>)> = Vec::new();
        for (k, v) in &self.axes {
            let list = v.as_array().ok_or_else(|| {
                Error::Invalid(format!("sweep: axes.{k} must be a list of values"))
            })?;
            if list.is_empty() {
                return Err(Error::Invalid(format!("sweep: axes.{k} is empty")));
            }
            axes.push((k.clone(), list.iter().map(text).collect()));
        }
        // no axes: no product (an empty product is 1, a run that is not there)
        let product: f64 = if axes.is_empty() {
            0.0
        } else {
            axes.iter().map(|(_, l)| l.len() as f64).product()
        };
        if product + self.cases.len() as f64 > MAX_RUNS as f64 {
            return Err(Error::Invalid(format!(
                "sweep: {product} + {} runs exceed the limit of {MAX_RUNS}",
                self.cases.len()
            )));
        }
        let mut out = Vec::new();
        if !axes.is_empty() {
            for n in 0..product as usize {
                // mixed-radix digits of n, the last axis fastest
                let mut c = fixed.clone();
                let mut rest = n;
                let mut point = vec![String::new(); axes.len()];
                for (k, (_, list)) in axes.iter().enumerate().rev() {
                    point[k] = list[rest % list.len()].clone();
                    rest /= list.len();
                }
                for ((name, _), v) in axes.iter().zip(point) {
                    c.push((name.clone(), v));
                }
                out.push(c);
            }
        }
        for t in &self.cases {
            let mut c = fixed.clone();
            flatten("", t, &mut c);
            out.push(c);
        }
        if out.is_empty() {
            out.push(fixed);
        }
        Ok(out)
    }
}

/// The outcome of one run.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// It ran (possibly to a fault, which its metrics name).
    Ran(Box<Metrics>),
    /// It could not start (a scenario error): the message.
    Failed(String),
}

/// Where the runs of a sweep execute.
#[derive(Debug, Clone)]
pub enum Runner {
    /// Threads of this process. ODE's constraint reordering draws from one process-wide random
    /// seed, so worlds step one at a time under a lock (deterministic, not faster).
    Threads,
    /// Worker processes, each with its own ODE: truly parallel, and the same rows as
    /// [`Runner::Threads`]. Each is `program args.. BASE` speaking the line protocol of
    /// [`worker`]: the CLI starts itself (`levelsim sweep-worker`), the Python package its
    /// interpreter (`python -m levelsim._worker`).
    Processes {
        /// The program.
        program: PathBuf,
        /// Its arguments before the base scenario.
        args: Vec<String>,
    },
}

impl Runner {
    /// Worker processes of the `levelsim` executable `exe` (`levelsim sweep-worker BASE`).
    pub fn cli(exe: PathBuf) -> Self {
        Runner::Processes {
            program: exe,
            // `--`: a base named like a flag (`--help`) is the base, not an option
            args: vec!["sweep-worker".into(), "--".into()],
        }
    }
}

/// The most worker processes a sweep starts: 4 per core (more only queue for the cores and
/// cost a process each).
pub fn max_jobs() -> usize {
    4 * std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
}

/// One run of `base` with the overrides `case`, in this process (what a sweep's worker does
/// per case); `stop` turning true ends it `interrupted`.
pub fn run_one(base: &str, case: &Case, stop: &AtomicBool) -> Outcome {
    match Scenario::load_with(base, case) {
        Err(e) => Outcome::Failed(e.to_string()),
        Ok(s) => match metrics_until(s, &Options::default(), stop) {
            Ok(m) => Outcome::Ran(Box::new(m)),
            Err(e) => Outcome::Failed(e.to_string()),
        },
    }
}

/// Run every case on `jobs` workers; `progress` is called after each finished run with the
/// number finished. Unfinished runs (`stop` turned true (Ctrl-C), or a worker that died) are
/// `None`; a worker that died other than by a stop is the error returned beside the results.
pub fn run_cases(
    base: &str,
    cases: &[Case],
    runner: &Runner,
    jobs: usize,
    stop: &AtomicBool,
    progress: &(dyn Fn(usize) + Sync),
) -> (Vec<Option<Outcome>>, Option<Error>) {
    let jobs = jobs.min(max_jobs());
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Outcome>>> = Mutex::new(vec![None; cases.len()]);
    let failure: Mutex<Option<Error>> = Mutex::new(None);
    let store = |k: usize, outcome: Outcome| {
        // an interrupted run is not a result
        let interrupted = matches!(&outcome, Outcome::Ran(m)
            if m.fault.as_deref().is_some_and(|f| f.starts_with("interrupted")));
        if !interrupted {
            results.lock().expect("results")[k] = Some(outcome);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
        }
    };
    // the worker processes, so that a stop ends the runs they are in (a notebook's Ctrl-C
    // reaches this process only, not its children)
    let children: Mutex<Vec<std::sync::Arc<Mutex<std::process::Child>>>> = Mutex::new(Vec::new());
    let running = AtomicUsize::new(jobs.clamp(1, cases.len().max(1)));
    std::thread::scope(|scope| {
        if matches!(runner, Runner::Processes { .. }) {
            scope.spawn(|| {
                while running.load(Ordering::Relaxed) > 0 {
                    if stop.load(Ordering::Relaxed) {
                        for c in children.lock().expect("children").iter() {
                            let _ = c.lock().expect("child").kill();
                        }
                        break;
                    }
                    std::thread::sleep(std::time::Duration::from_millis(20));
                }
            });
        }
        for _ in 0..jobs.clamp(1, cases.len().max(1)) {
            scope.spawn(|| {
                let _done = Finished(&running);
                let mut worker = match runner {
                    Runner::Threads => None,
                    Runner::Processes { program, args } => match Worker::start(program, args, base)
                    {
                        Ok(w) => {
                            children.lock().expect("children").push(w.child.clone());
                            Some(w)
                        }
                        Err(e) => {
                            failure.lock().expect("failure").get_or_insert(e);
                            return;
                        }
                    },
                };
                loop {
                    if stop.load(Ordering::Relaxed) {
                        break;
                    }
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= cases.len() {
                        break;
                    }
                    let outcome = match &mut worker {
                        None => run_one(base, &cases[k], stop),
                        Some(w) => match w.run(&cases[k]) {
                            Ok(o) => o,
                            Err(e) => {
                                // Ctrl-C reaches the workers too; give this process's handler
                                // a moment before calling it a failure
                                std::thread::sleep(std::time::Duration::from_millis(200));
                                if !stop.load(Ordering::Relaxed) {
                                    failure.lock().expect("failure").get_or_insert(e);
                                }
                                break;
                            }
                        },
                    };
                    store(k, outcome);
                }
            });
        }
    });
    (
        results.into_inner().expect("results"),
        failure.into_inner().expect("failure"),
    )
}

/// Counts a worker thread out when it ends (however it ends).
struct Finished<'a>(&'a AtomicUsize);

impl Drop for Finished<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::Relaxed);
    }
}

/// A `levelsim sweep-worker` child: one JSON request line in, one JSON answer line out.
struct Worker {
    /// Shared with the stop watcher, which kills it when the sweep stops.
    child: std::sync::Arc<Mutex<std::process::Child>>,
    stdin: Option<std::process::ChildStdin>,
    stdout: std::io::BufReader<std::process::ChildStdout>,
}

impl Worker {
    fn start(exe: &Path, args: &[String], base: &str) -> Result<Self, Error> {
        use std::process::{Command, Stdio};
        let mut child = Command::new(exe)
            .args(args)
            .arg(base)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| Error::io(exe, e))?;
        let stdin = child.stdin.take().expect("piped");
        let stdout = std::io::BufReader::new(child.stdout.take().expect("piped"));
        Ok(Self {
            child: std::sync::Arc::new(Mutex::new(child)),
            stdin: Some(stdin),
            stdout,
        })
    }

    fn run(&mut self, case: &Case) -> Result<Outcome, Error> {
        use std::io::{BufRead, Write};
        let bad = |m: String| Error::Invalid(format!("sweep worker: {m}"));
        let line = serde_json::to_string(case).map_err(|e| bad(e.to_string()))?;
        let stdin = self.stdin.as_mut().expect("open until drop");
        writeln!(stdin, "{line}").map_err(|e| bad(e.to_string()))?;
        stdin.flush().map_err(|e| bad(e.to_string()))?;
        let mut answer = String::new();
        if self
            .stdout
            .read_line(&mut answer)
            .map_err(|e| bad(e.to_string()))?
            == 0
        {
            return Err(bad("it ended without an answer".into()));
        }
        let a: WorkerAnswer = serde_json::from_str(&answer).map_err(|e| bad(e.to_string()))?;
        Ok(match a {
            WorkerAnswer::Ran(m) => Outcome::Ran(m),
            WorkerAnswer::Failed(e) => Outcome::Failed(e),
        })
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        // closing stdin ends the worker's loop; then it exits
        drop(self.stdin.take());
        let _ = self.child.lock().map(|mut c| c.wait());
    }
}

/// A worker's answer line.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
enum WorkerAnswer {
    Ran(Box<Metrics>),
    Failed(String),
}

/// The worker side (`levelsim sweep-worker BASE`): read a case per stdin line, answer a line
/// per case on stdout, until stdin closes.
pub fn worker(base: &str) -> Result<(), Error> {
    use std::io::{BufRead, Write};
    // Ctrl-C in a terminal reaches the workers too: the current run ends "interrupted" and is
    // answered (the sweep drops it), instead of the worker dying mid-answer
    let _ = ctrlc::set_handler(|| crate::interrupt_flag().store(true, Ordering::Relaxed));
    let stdin = std::io::stdin();
    let mut out = std::io::stdout().lock();
    for line in stdin.lock().lines() {
        let line = line.map_err(|e| Error::Invalid(format!("sweep worker: {e}")))?;
        let case: Case = serde_json::from_str(&line)
            .map_err(|e| Error::Invalid(format!("sweep worker: {e}")))?;
        let answer = match run_one(base, &case, crate::interrupt_flag()) {
            Outcome::Ran(m) => WorkerAnswer::Ran(m),
            Outcome::Failed(e) => WorkerAnswer::Failed(e),
        };
        let text = serde_json::to_string(&answer)
            .map_err(|e| Error::Invalid(format!("sweep worker: {e}")))?;
        writeln!(out, "{text}").map_err(|e| Error::Invalid(format!("sweep worker: {e}")))?;
        out.flush()
            .map_err(|e| Error::Invalid(format!("sweep worker: {e}")))?;
    }
    Ok(())
}

/// A CSV field: quoted when it holds a comma, a quote or a line break.
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The metrics columns of sweep.csv (the metrics.json keys without the wall clock).
pub const METRIC_COLUMNS: [&str; 27] = [
    "tilt_rms_deg",
    "tilt_max_deg",
    "saturated_s",
    "settling_s",
    "startup_s",
    "sim_s",
    "steps",
    "settle_tolerance_deg",
    "distance_m",
    "scenario",
    "fault",
    "route_completed",
    "time_to_goal_s",
    "mean_speed_ratio",
    "slip_angle_p95_deg",
    "slip_angle_max_deg",
    "coupling_force_p95_n",
    "coupling_force_max_n",
    "formation_error_max_m",
    "preview_fallback_s",
    "governor_limited_s",
    "tilt_driving_p95_deg",
    "tilt_driving_max_deg",
    "load_share_error_p95",
    "min_load_fraction",
    "piston_energy_j",
    "route_max_rise_m",
];

/// `sweep.csv` (and `timing.csv`) text for the finished runs.
pub fn tables(axes: &[String], cases: &[Case], results: &[Option<Outcome>]) -> (String, String) {
    // no axes: no empty column between `run` and `status`
    let mut header = vec!["run".to_string()];
    header.extend(axes.iter().map(|a| field(a)));
    header.extend(
        ["status", "error"]
            .into_iter()
            .chain(METRIC_COLUMNS)
            .map(String::from),
    );
    let mut csv = header.join(",");
    csv.push('\n');
    let mut timing = String::from("run,wall_s,real_time_factor\n");
    let num = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
    for (k, r) in results.iter().enumerate() {
        let Some(r) = r else { continue };
        let mut row = vec![k.to_string()];
        for a in axes {
            row.push(field(
                cases[k]
                    .iter()
                    .rev()
                    .find(|(key, _)| key == a)
                    .map_or("", |(_, v)| v.as_str()),
            ));
        }
        match r {
            Outcome::Failed(e) => {
                row.push("error".into());
                row.push(field(e));
                row.extend(std::iter::repeat_n(String::new(), METRIC_COLUMNS.len()));
            }
            Outcome::Ran(m) => {
                row.push(if m.fault.is_some() { "fault" } else { "ok" }.into());
                row.push(String::new());
                row.extend([
                    num(m.tilt_rms_deg),
                    num(m.tilt_max_deg),
                    m.saturated_s.to_string(),
                    num(m.settling_s),
                    num(m.startup_s),
                    m.sim_s.to_string(),
                    m.steps.to_string(),
                    m.settle_tolerance_deg.to_string(),
                    m.distance_m.to_string(),
                    field(&m.scenario),
                    field(m.fault.as_deref().unwrap_or("")),
                    m.route_completed.map_or(String::new(), |b| b.to_string()),
                    num(m.time_to_goal_s),
                    num(m.mean_speed_ratio),
                    num(m.slip_angle_p95_deg),
                    num(m.slip_angle_max_deg),
                    num(m.coupling_force_p95_n),
                    num(m.coupling_force_max_n),
                    num(m.formation_error_max_m),
                    num(m.preview_fallback_s),
                    num(m.governor_limited_s),
                    num(m.tilt_driving_p95_deg),
                    num(m.tilt_driving_max_deg),
                    num(m.load_share_error_p95),
                    num(m.min_load_fraction),
                    num(m.piston_energy_j),
                    num(m.route_max_rise_m),
                ]);
                timing.push_str(&format!("{k},{},{}\n", m.wall_s, m.real_time_factor));
            }
        }
        csv.push_str(&row.join(","));
        csv.push('\n');
    }
    (csv, timing)
}

/// Run the sweep file at `path` with `jobs` workers into `out`; returns (finished, total).
pub fn sweep(
    path: &Path,
    runner: &Runner,
    jobs: usize,
    out: &Path,
    progress: bool,
) -> Result<(usize, usize), Error> {
    let file = SweepFile::load(path)?;
    let base = match path.parent() {
        Some(d) if !Scenario::builtin_names().contains(&file.scenario) => {
            let p = PathBuf::from(&file.scenario);
            if p.is_relative() {
                d.join(p).display().to_string()
            } else {
                file.scenario.clone()
            }
        }
        _ => file.scenario.clone(),
    };
    if !Scenario::builtin_names().contains(&base) && !Path::new(&base).is_file() {
        return Err(Error::Invalid(format!(
            "{}: scenario: `{}` is neither a built-in scenario ({}) nor a file",
            path.display(),
            file.scenario,
            Scenario::builtin_names().join(", ")
        )));
    }
    let cases = file.cases()?;
    let axes = file.axis_names();
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let bar = progress.then(|| {
        let b = indicatif::ProgressBar::new(cases.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("sweep [{bar:40}] {pos}/{len} runs {elapsed}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let tick = |n: usize| {
        if let Some(b) = &bar {
            b.set_position(n as u64);
        }
    };
    let (results, failure) = run_cases(&base, &cases, runner, jobs, crate::interrupt_flag(), &tick);
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let (csv, timing) = tables(&axes, &cases, &results);
    let p = out.join("sweep.csv");
    std::fs::write(&p, csv).map_err(|e| Error::io(&p, e))?;
    let p = out.join("timing.csv");
    std::fs::write(&p, timing).map_err(|e| Error::io(&p, e))?;
    if let Some(e) = failure {
        return Err(e);
    }
    Ok((results.iter().filter(|r| r.is_some()).count(), cases.len()))
}

#[cfg(test)]
mod tests {
    /// A worker's metrics reach the sweep as the same doubles: its answer is JSON, and
    /// serde_json's default float parser can be a unit in the last place off
    /// (`float_roundtrip` makes it exact; sweep.csv was off in the 17th digit without it).
    #[test]
    fn worker_answers_keep_every_bit_of_the_metrics() {
        // 1.9154757030272302 came back as ...305 before float_roundtrip
        let awkward = [
            1.9154757030272302,
            3.8436218164629965,
            0.1 + 0.2,
            1e-300,
            5e-324,
        ];
        for v in awkward {
            let answer: Vec<Option<f64>> = vec![Some(v), None, Some(-v)];
            let text = serde_json::to_string(&answer).unwrap();
            let back: Vec<Option<f64>> = serde_json::from_str(&text).unwrap();
            let bits =
                |a: &[Option<f64>]| a.iter().map(|x| x.map(f64::to_bits)).collect::<Vec<_>>();
            assert_eq!(bits(&back), bits(&answer), "{text}");
        }
    }
}
